// The operator page (issue 15 §3, App. C.4): a run's settings, the run live
// or at once, its plots and measures, the history with search, overlays,
// the comparison of two sets and their export. The API is under /api/.
'use strict';

const $ = (s) => document.querySelector(s);

// What the page measured of itself: draws of the live plots, samples and
// batches received, frames a second over the last second (window.flexarmStats).
const freshStats = () => ({ draws: 0, samples: 0, batches: 0, fps: 0, firstCycle: null, lastCycle: null, gaps: 0 });
const stats = freshStats();
window.flexarmStats = stats;

let arm = null;
let defaultExperiment = '';
const plots = {};

function joints() { return arm.joints.length; }

// The estimate's flexible coordinates as the plot shows them (mm): the
// reduced model's δ2y, δ2z, δ3y, δ3z (q = [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z],
// eq 6.26), or any arm's q beyond its joints.
function estimateLabels(count) {
  if (count === 7) return ['δ2y', 'δ2z', 'δ3y', 'δ3z'];
  return Array.from({ length: Math.max(0, count - joints()) }, (_, k) => `q${k + joints()}`);
}

function makePlots(channels, estimates = 0) {
  const angleSeries = [];
  for (let j = 0; j < joints(); j++) {
    angleSeries.push({ label: `θ${j + 1}`, colour: COLOURS[j] }, { label: `θ${j + 1} desired`, colour: COLOURS[j], dashed: true });
  }
  const tipSeries = [];
  const names = ['a2y', 'a2z', 'a3y', 'a3z'];
  for (let c = 0; c < channels; c++) tipSeries.push({ label: names[c] || `a${c}`, colour: COLOURS[c + 3] });
  const voltSeries = [];
  for (let j = 0; j < joints(); j++) voltSeries.push({ label: `u${j + 1}`, colour: COLOURS[j] });
  const estimateSeries = estimateLabels(estimates).map((label, k) => ({ label: `${label} (mm)`, colour: COLOURS[k + 3] }));
  for (const [key, series] of [['angles', angleSeries], ['tip', tipSeries], ['volts', voltSeries], ['estimates', estimateSeries]]) {
    if (!plots[key]) plots[key] = new TimePlot($(`#chart-${key}`), series);
    else plots[key].reset(series);
  }
  $('#chart-tip').previousElementSibling.textContent = channels > 0
    ? 'tip accelerometers (m/s², band-passed)' : 'tip accelerometers: n/a — this controller reads none';
}

// Columns of a run: time, joint angles and references, volts,
// accelerations, the estimated coordinates (null where none: the fallback drove).
function emptyColumns(channels, estimates = 0) {
  const n = joints();
  return { t: [], angles: Array.from({ length: n }, () => []), reference: Array.from({ length: n }, () => []),
    volts: Array.from({ length: n }, () => []), accel: Array.from({ length: channels }, () => []),
    estimates: Array.from({ length: estimates }, () => []) };
}

function showColumns(c) {
  const angles = [c.t];
  c.angles.forEach((a, j) => angles.push(a, c.reference[j]));
  plots.angles.set(angles);
  plots.tip.set([c.t, ...c.accel]);
  plots.volts.set([c.t, ...c.volts]);
  const first = c.estimates.length - estimateLabels(c.estimates.length).length;
  plots.estimates.set([c.t, ...c.estimates.slice(first).map((q) => q.map((v) => (v === null ? null : 1000 * v)))]);
}

function showEstimatesNote(controller, count) {
  $('#estimates-note').textContent = count > 0 ? ''
    : `n/a: ${controller} estimates nothing (it reads the encoders only)`;
}

let armView = null;
let watching = null;

// An event of the run going on, newest first: a state change, a fault and what the loop did.
function showEvent(e) {
  const item = document.createElement('li');
  if (e.event === 'state') item.textContent = `${fmt(e.time_s, 3)} s: ${e.from} → ${e.to}`;
  else if (e.event === 'fault') {
    item.className = 'error';
    item.textContent = `${fmt(e.fault.time_s, 3)} s: ${e.fault.cause.kind}${e.fault.cause.channel !== undefined ? ` (channel ${e.fault.cause.channel})` : ''}` +
      ` — ${e.fell_back ? 'the fallback PD took over' : 'the arm was stopped'}`;
  } else item.textContent = `${fmt(e.time_s, 3)} s: ${e.event}`;
  $('#events').prepend(item);
}

// A run going on: its batches over the WebSocket, drawn at the screen's rate.
function watch(live, controller) {
  const socket = new WebSocket(`ws://${location.host}/api/live/${live}/ws`);
  let columns = null;
  let armPoints = null;
  $('#events').textContent = '';
  let dirty = false, frames = 0, since = performance.now();
  $('#estop').disabled = false;
  $('#estop').onclick = () => fetch(`/api/live/${live}/estop`, { method: 'POST' });
  panel(live);
  const frame = (now) => {
    if (dirty) {
      showColumns(columns);
      const last = columns.t.length - 1;
      armView.draw(columns.angles.map((a) => a[last]), armPoints);
      dirty = false; stats.draws += 1; frames += 1;
    }
    if (now - since >= 1000) { stats.fps = (frames * 1000) / (now - since); frames = 0; since = now; }
    if (watching === live) requestAnimationFrame(frame);
  };
  watching = live;
  requestAnimationFrame(frame);
  socket.onmessage = async (m) => {
    const b = JSON.parse(m.data);
    if (b.done) {
      watching = null;
      panel(null);
      $('#estop').disabled = true; $('#go').disabled = false;
      $('#state').className = b.ending || 'stopped';
      $('#state').textContent = b.ending ? `ended: ${b.ending}` : 'failed';
      if (b.error) $('#error').textContent = b.error;
      await history();
      if (b.run) await openRun(b.run);
      return;
    }
    if (b.event) { showEvent(b.event); return; }
    if (!columns) {
      // The first batch says how many accelerometer channels and estimates the run has.
      columns = emptyColumns(b.accelerations_m_s2.length, b.estimates.length);
      makePlots(b.accelerations_m_s2.length, b.estimates.length);
      showEstimatesNote(controller, b.estimates.length);
    }
    if (stats.lastCycle !== null && b.cycle !== stats.lastCycle + 1) stats.gaps += 1;
    if (stats.firstCycle === null) stats.firstCycle = b.cycle;
    stats.lastCycle = b.cycle + b.t.length - 1;
    stats.batches += 1; stats.samples += b.t.length;
    columns.t.push(...b.t);
    b.angles_rad.forEach((a, j) => { columns.angles[j].push(...a); columns.reference[j].push(...b.reference_rad[j]); columns.volts[j].push(...b.volts_v[j]); });
    b.accelerations_m_s2.forEach((a, c) => columns.accel[c].push(...a));
    b.estimates.forEach((q, k) => columns.estimates[k].push(...q));
    armPoints = b.arm_m;
    dirty = true;
    const state = b.fallback ? 'fallback' : b.state;
    $('#state').className = state;
    $('#state').textContent = `${b.state}${b.fallback ? ' — on the fallback PD' : ''}`;
    $('#live-stats').textContent = `live run ${live}: t = ${b.t[b.t.length - 1].toFixed(2)} s · ${stats.samples} samples in ${stats.batches} batches` +
      ` · ${stats.fps.toFixed(0)} frames/s drawn${stats.gaps ? ` · ${stats.gaps} batches missed (this page fell behind)` : ''}${b.lost ? ` · ${b.lost} frames dropped by the runtime` : ''}`;
  };
}

// App. C.2's panel for run `live` (null: no run going, the buttons off).
function panel(live) {
  const send = (command) => live !== null && api(`/api/live/${live}/command`, {
    method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(command),
  }).catch((err) => { $('#error').textContent = err.message; });
  document.querySelectorAll('[data-command]').forEach((b) => {
    b.disabled = live === null;
    b.onclick = () => send(b.dataset.command);
  });
  const jog = $('#jog');
  jog.textContent = '';
  for (let j = 0; j < joints(); j++) {
    for (const direction of [-1, 1]) {
      const b = document.createElement('button');
      b.type = 'button'; b.disabled = live === null;
      b.textContent = `θ${j + 1} ${direction < 0 ? '−' : '+'}`;
      b.onpointerdown = () => send({ jog: { joint: j, direction } });
      b.onpointerup = b.onpointerleave = () => send({ jog: { joint: j, direction: 0 } });
      jog.append(b);
    }
  }
}

// A stored run's frames (frames.csv) as columns.
async function framesOf(id) {
  const text = await (await fetch(`/api/runs/${id}/frames.csv`)).text();
  const lines = text.split('\n').filter((l) => l && !l.startsWith('#'));
  const head = lines[0].split(',');
  const rows = lines.slice(1).map((l) => l.split(','));
  const col = (name) => head.indexOf(name);
  const channels = head.filter((h) => h.startsWith('acceleration_m_s2_')).length;
  const estimates = head.filter((h) => h.startsWith('estimated_q_')).length;
  const c = emptyColumns(channels, estimates);
  const est = Array.from({ length: estimates }, (_, k) => col(`estimated_q_${k}`));
  const [t, ang, ref, volt] = [col('time_s'), [], [], []];
  for (let j = 0; j < joints(); j++) { ang.push(col(`angle_rad_${j}`)); ref.push(col(`reference_rad_${j}`)); volt.push(col(`volts_v_${j}`)); }
  const acc = Array.from({ length: channels }, (_, k) => col(`acceleration_m_s2_${k}`));
  for (const r of rows) {
    c.t.push(Number(r[t]));
    for (let j = 0; j < joints(); j++) { c.angles[j].push(Number(r[ang[j]])); c.reference[j].push(Number(r[ref[j]])); c.volts[j].push(Number(r[volt[j]])); }
    acc.forEach((k, i) => c.accel[i].push(Number(r[k])));
    est.forEach((k, i) => c.estimates[i].push(r[k] === '' ? null : Number(r[k])));
  }
  return { columns: c, channels, estimates };
}

const fmt = (v, d = 3) => (v === null || v === undefined ? 'n/a' : Number(v).toFixed(d));
// A missing value's text: "n/a: why" (a reason that says n/a already is kept as it is).
const na = (note) => (String(note).startsWith('n/a') ? String(note) : `n/a: ${note}`);
function measureText(run, key) {
  const m = (run.measures || []).find((x) => x.key === key);
  if (!m) return 'n/a: not measured in this test';
  return m.value === null ? na(m.note) : fmt(m.value, 2);
}

async function openRun(id) {
  const run = await api(`/api/runs/${id}`);
  const { columns, channels, estimates } = await framesOf(id);
  makePlots(channels, estimates);
  showColumns(columns);
  showEstimatesNote(run.controller, estimates);
  // The arm at the last cycle with a whole estimate, deflected by it.
  // (The stopping cycle, which no controller drove, has none: look back for one.)
  let last = columns.t.length - 1;
  const whole = (k) => columns.estimates.every((e) => e[k] !== null);
  if (columns.estimates.length === 7) while (last > 0 && !whole(last)) last -= 1;
  const q = columns.estimates.map((e) => e[last]);
  const theta = columns.angles.map((a) => a[last]);
  let points = null;
  if (q.length === 7 && whole(last)) {
    points = await api('/api/arm/points', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ q }) });
  }
  if (last >= 0) armView.draw(theta, points);
  $('#shown-run').textContent = `— run ${id}: ${run.controller}, ${run.test}, ${run.ending}`;
  $('#run-section').dataset.run = id;
  const table = $('#measures');
  table.textContent = '';
  for (const m of run.measures || []) {
    const row = table.insertRow();
    const label = row.insertCell(); label.className = 'l'; label.textContent = m.label;
    const value = row.insertCell();
    value.textContent = m.value === null ? na(m.note) : fmt(m.value, 3);
    if (m.value === null) value.className = 'na';
  }
  const faults = (run.outcome && run.outcome.faults) || [];
  if (faults.length > 0) {
    const row = table.insertRow();
    row.insertCell().textContent = 'faults';
    row.insertCell().textContent = faults.map((f) => `${f.cause.kind} at ${fmt(f.time_s, 3)} s`).join('; ');
  }
}

function filterQuery() {
  const q = new URLSearchParams({ limit: '200' });
  for (const key of ['controller', 'test', 'ending', 'faulted', 'text']) {
    const v = $(`#f-${key}`).value;
    if (v) q.set(key, v);
  }
  return q;
}

async function history() {
  const runs = await api(`/api/runs?${filterQuery()}`);
  const body = $('#history tbody');
  body.textContent = '';
  for (const r of runs) {
    const row = body.insertRow();
    row.dataset.id = r.id;
    for (const set of ['a', 'b']) {
      const box = document.createElement('input');
      box.type = 'checkbox'; box.className = `set-${set}`; box.value = r.id;
      box.onchange = exportLinks;
      row.insertCell().append(box);
    }
    [r.id, r.controller, r.test, r.ending, r.fault_count, measureText(r, 'theta2_max_deg'), measureText(r, 'delta_z_max_mm')].forEach((v, i) => {
      const cell = row.insertCell(); cell.textContent = v;
      if (i >= 1 && i <= 3) cell.className = 'l';
    });
    const open = document.createElement('button');
    open.type = 'button'; open.textContent = 'open'; open.className = 'open';
    open.onclick = () => openRun(r.id);
    row.insertCell().append(open);
  }
  $('#history-count').textContent = `${runs.length} run${runs.length === 1 ? '' : 's'}${runs.length === 200 ? ' (the newest 200)' : ''}`;
  exportLinks();
  return runs;
}

const ticked = (set) => [...document.querySelectorAll(`.set-${set}:checked`)].map((c) => Number(c.value));

function exportLinks() {
  const [a, b] = [ticked('a'), ticked('b')];
  for (const format of ['csv', 'json', 'html']) {
    const link = $(`#export-${format}`);
    if (a.length === 0) { link.removeAttribute('href'); continue; }
    link.href = `/api/export?a=${a.join(',')}${b.length ? `&b=${b.join(',')}` : ''}&format=${format}`;
  }
}

let overlayPlot = null;
async function overlay() {
  const ids = [...new Set([...ticked('a'), ...ticked('b')])];
  if (ids.length === 0) { $('#compare-error').textContent = 'tick runs in A or B to overlay them'; return; }
  const runs = await Promise.all(ids.map(framesOf));
  // One time axis at 1 ms from 0 to the longest run; each run's nearest sample before each instant.
  const end = Math.max(...runs.map((r) => r.columns.t[r.columns.t.length - 1]));
  const times = Array.from({ length: Math.floor(end * 1000) + 1 }, (_, k) => k / 1000);
  const data = [times];
  const series = [];
  runs.forEach((r, i) => {
    const t = r.columns.t;
    let k = 0;
    const index = times.map((x) => { while (k + 1 < t.length && t[k + 1] <= x + 1e-9) k += 1; return x <= t[t.length - 1] + 1e-9 ? k : -1; });
    for (let j = 0; j < joints(); j++) {
      data.push(index.map((n) => (n < 0 ? null : r.columns.angles[j][n])));
      series.push({ label: `run ${ids[i]} θ${j + 1}`, colour: COLOURS[(i * joints() + j) % COLOURS.length], dashed: i % 2 === 1 });
    }
  });
  if (!overlayPlot) overlayPlot = new TimePlot($('#chart-overlay'), series, 800, 260);
  else overlayPlot.reset(series);
  overlayPlot.set(data);
  $('#chart-overlay').dataset.runs = ids.join(',');
}

async function compare() {
  $('#compare-error').textContent = '';
  try {
    const stored = await api('/api/compare', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ a: ticked('a'), b: ticked('b') }) });
    const rows = stored.rows;
    $('#compare-stored').textContent = `comparison ${stored.id} kept in the history`;
    const side = (s) => (s.stats ? `${fmt(s.stats.mean)} ± ${fmt(s.stats.std)} (${s.entered}, ${s.excluded})` : `n/a: no value (${s.entered}, ${s.excluded})`);
    const body = $('#comparison tbody');
    body.textContent = '';
    for (const r of rows) {
      const row = body.insertRow();
      const label = row.insertCell(); label.className = 'l'; label.textContent = r.label;
      row.insertCell().textContent = side(r.a);
      row.insertCell().textContent = side(r.b);
      row.insertCell().textContent = r.welch ? fmt(r.welch.t, 2) : 'n/a';
      row.insertCell().textContent = r.welch ? r.welch.p_value.toPrecision(3) : r.note;
    }
  } catch (err) { $('#compare-error').textContent = err.message; }
}

// The run request from the form (the server checks every field).
function request() {
  const r = { controller: $('#controller').value };
  if ($('#use-motion').checked) r.motion = builder.spec(); else r.test = $('#test').value;
  if ($('#shaper').value) r.shaper = { kind: $('#shaper').value, modes: Number($('#shaper-modes').value), hold: $('#shaper-hold').value };
  if ($('#experiment').value !== defaultExperiment) r.experiment = $('#experiment').value;
  const plant = $('#plant').value;
  if (plant.startsWith('remote:')) r.remote_plant = plant.slice('remote:'.length);
  else if (plant) r.plant = plant;
  if ($('#duration').value) r.duration_s = Number($('#duration').value);
  r.payload_delta_kg = Number($('#payload').value);
  if ($('#seed').value) r.seed = Number($('#seed').value);
  if ($('#fault').checked) r.fault = { at_time_s: Number($('#fault-time').value), fault: { kind: 'accelerometer-dead', channel: 3 } };
  r.ideal_converters = $('#ideal').checked;
  return r;
}

async function go() {
  const r = request();
  Object.assign(stats, freshStats());
  $('#error').textContent = ''; $('#go').disabled = true;
  $('#state').className = 'running'; $('#state').textContent = 'starting…';
  const post = { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(r) };
  try {
    if ($('#live').checked) {
      const started = await api('/api/live', post);
      watch(started.live, r.controller);
      return;
    }
    const run = await api('/api/runs', post);
    $('#state').className = run.ending; $('#state').textContent = `ended: ${run.ending}`;
    await history(); await openRun(run.id);
  } catch (err) {
    $('#error').textContent = err.message;
    $('#state').className = ''; $('#state').textContent = 'no run going';
  }
  $('#go').disabled = false;
}

let controllers = [];
(async () => {
  const started = performance.now();
  [controllers, arm] = await Promise.all([api('/api/controllers'), api('/api/arm')]);
  $('#arm-name').textContent = `· ${arm.name}`;
  for (const select of ['#controller', '#f-controller']) {
    for (const c of controllers) { const o = document.createElement('option'); o.textContent = c.key; $(select).append(o); }
  }
  $('#controller').value = 'gs-lqr';
  for (const k of arm.shapers) { const o = document.createElement('option'); o.textContent = k; $('#shaper').append(o); }
  for (const p of arm.plants) { const o = document.createElement('option'); o.textContent = p; $('#plant').append(o); }
  for (const a of arm.remote_plants) {
    const o = document.createElement('option'); o.value = `remote:${a}`; o.textContent = `the remote plant at ${a}`; $('#plant').append(o);
  }
  defaultExperiment = arm.experiment_toml;
  $('#experiment').value = defaultExperiment;
  $('#experiment-reset').onclick = () => { $('#experiment').value = defaultExperiment; };
  armView = new ArmView($('#arm3d'), arm.upper_arm_m, arm.forearm_m);
  armView.draw([0, Math.PI / 2, 0], null);
  $('#exaggeration').onchange = () => {
    armView.exaggeration = Math.max(1, Math.min(1000, Number($('#exaggeration').value) || 1));
    armView.redraw();
  };
  panel(null);
  builder.init(arm);
  $('#go').onclick = go;
  $('#overlay').onclick = overlay;
  $('#compare').onclick = compare;
  $('#f-apply').onclick = history;
  $('#f-text').onkeydown = (e) => { if (e.key === 'Enter') history(); };
  makePlots(4);
  const runs = await history();
  if (runs.length > 0) await openRun(runs[0].id);
  window.flexarmLoadedMs = performance.now() - started;
  document.body.dataset.ready = 'yes';
})();
