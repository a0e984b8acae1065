// The motion builder (issue 15 §3): a motion from primitives — joint steps,
// holds, lines and circles (two arcs) of the tip — as the motion file's keys
// (docs/motion-file.md), checked and previewed by POST /api/motions/preview
// before it runs: the joint angles, the tip's path from above and the side,
// each joint's limit margins and peaks, or where and why it fails.
'use strict';

const builder = (() => {
  const $ = (s) => document.querySelector(s);
  let segments = [];
  let arm = null;
  let anglesPlot = null;
  let lastPreview = null;

  const EXAMPLES = {
    // crates/flexarm-model/motions/line.toml
    line: { angles: 'operator', start: [40, 40, 40], segments: [
      { kind: 'line', duration_s: 2, to: [1.1, 0.3, 0.6] }, { kind: 'hold', duration_s: 1 }] },
    // crates/flexarm-model/motions/circle.toml
    circle: { angles: 'model', start: [0, 40, -50], segments: [
      { kind: 'line', duration_s: 1, to: [1.35, 0, 0.6] },
      { kind: 'arc', duration_s: 2, through: [1.2, 0.15, 0.6], to: [1.05, 0, 0.6] },
      { kind: 'arc', duration_s: 2, through: [1.2, -0.15, 0.6], to: [1.35, 0, 0.6] }] },
  };

  const start = () => [0, 1, 2].map((j) => Number($(`#start${j}`).value));

  // Model angles (rad) of angles in the file's convention (deg): Appendix C.3.
  const toModelRad = (deg) => ($('#angles').value === 'operator' ? [deg[0], 90 - deg[1], -deg[2]] : deg)
    .map((d) => (d * Math.PI) / 180);

  // The rigid tip (m, base frame) at model angles θ (rad).
  const tipOf = (t) => {
    const reach = Math.cos(t[1]) * arm.upper_arm_m + Math.cos(t[1] + t[2]) * arm.forearm_m;
    const height = Math.sin(t[1]) * arm.upper_arm_m + Math.sin(t[1] + t[2]) * arm.forearm_m;
    return [Math.cos(t[0]) * reach, Math.sin(t[0]) * reach, height];
  };

  // Where the motion's last segment leaves the tip, and its last joint target (deg) if a step.
  function end() {
    let tip = tipOf(toModelRad(start()));
    let angles = start();
    for (const s of segments) {
      if (s.kind === 'step') { angles = s.to.slice(); tip = tipOf(toModelRad(angles)); }
      if (s.kind === 'line' || s.kind === 'arc') tip = s.to.slice();
    }
    return { tip, angles };
  }

  const round = (v) => Math.round(v * 1000) / 1000;

  function add(kind) {
    const { tip, angles } = end();
    if (kind === 'step') segments.push({ kind, duration_s: 1, to: [angles[0] + 10, angles[1], angles[2]] });
    if (kind === 'hold') segments.push({ kind, duration_s: 1 });
    if (kind === 'line') segments.push({ kind, duration_s: 1, to: [round(tip[0] - 0.1), round(tip[1]), round(tip[2])] });
    if (kind === 'circle') {
      // A horizontal circle through the tip, its centre r towards the base: two half circles.
      const r = Number($('#circle-radius').value);
      const c = [tip[0] - r, tip[1], tip[2]];
      segments.push({ kind: 'arc', duration_s: 2, through: [c[0], c[1] + r, c[2]].map(round), to: [c[0] - r, c[1], c[2]].map(round) });
      segments.push({ kind: 'arc', duration_s: 2, through: [c[0], c[1] - r, c[2]].map(round), to: tip.map(round) });
    }
    render();
  }

  function load(name) {
    const e = EXAMPLES[name];
    $('#angles').value = e.angles;
    e.start.forEach((v, j) => { $(`#start${j}`).value = v; });
    segments = e.segments.map((s) => JSON.parse(JSON.stringify(s)));
    $('#use-motion').checked = true;
    render();
  }

  const triple = (values, onChange, step) => values.map((v, i) => {
    const input = document.createElement('input');
    input.type = 'number'; input.step = step; input.value = v;
    input.onchange = () => onChange(i, Number(input.value));
    return input;
  });

  function render() {
    const body = $('#segments tbody');
    body.textContent = '';
    segments.forEach((s, i) => {
      const row = body.insertRow();
      row.insertCell().textContent = i;
      const kind = row.insertCell(); kind.className = 'l'; kind.textContent = s.kind;
      const duration = document.createElement('input');
      duration.type = 'number'; duration.step = '0.1'; duration.value = s.duration_s;
      duration.onchange = () => { s.duration_s = Number(duration.value); };
      row.insertCell().append(duration);
      const to = row.insertCell(); to.className = 'l';
      if (s.to) to.append(...triple(s.to, (k, v) => { s.to[k] = v; }, s.kind === 'step' ? '1' : '0.01'), s.kind === 'step' ? ' deg' : ' m');
      const through = row.insertCell(); through.className = 'l';
      if (s.through) through.append(...triple(s.through, (k, v) => { s.through[k] = v; }, '0.01'));
      const remove = document.createElement('button');
      remove.type = 'button'; remove.textContent = 'remove';
      remove.onclick = () => { segments.splice(i, 1); render(); };
      row.insertCell().append(remove);
    });
  }

  // The motion as the motion file's keys.
  function spec() {
    return {
      angles: $('#angles').value,
      start_deg: start(),
      segment: segments.map((s) => {
        const out = { kind: s.kind, duration_s: s.duration_s };
        if (s.kind === 'step') out.to_deg = s.to;
        if (s.kind === 'line' || s.kind === 'arc') out.to_m = s.to;
        if (s.kind === 'arc') out.through_m = s.through;
        return out;
      }),
    };
  }

  const fixed = (v, d = 2) => (Number.isFinite(v) ? v.toFixed(d) : 'n/a');

  function show(p) {
    lastPreview = p;
    const result = $('#check-result');
    if (p.ok) {
      result.className = 'ok';
      result.textContent = `✓ within the limits at ${p.report.points} checked points; the motion lasts ${fixed(p.end_s)} s, moves until ${fixed(p.manoeuvre_end_s)} s`;
    } else {
      result.className = 'error';
      const f = p.failure;
      result.textContent = `✗ ${f.segment !== null ? `segment ${f.segment}` : 'the motion'}${f.time_s !== null ? ` at t = ${fixed(f.time_s, 3)} s` : ''}: ${f.reason}`;
    }
    const joints = p.angles_deg.length;
    const series = [];
    for (let j = 0; j < joints; j++) series.push({ label: `θ${j + 1}`, colour: COLOURS[j] });
    if (!anglesPlot) anglesPlot = new TimePlot($('#preview-angles'), series, 390, 200);
    anglesPlot.set([p.time_s, ...p.angles_deg]);
    const failedAt = p.failure && p.failure.tip_m;
    drawPath($('#preview-top'), p.tip_m, 0, 1, failedAt);
    drawPath($('#preview-side'), p.tip_m, 0, 2, failedAt);
    const table = $('#limits');
    table.textContent = '';
    const head = table.insertRow();
    ['joint', 'range (deg)', 'closest to lower (deg)', 'closest to upper (deg)', 'peak speed (rad/s)', 'peak volts (V) / limit'].forEach((h) => {
      const th = document.createElement('th'); th.textContent = h; head.append(th);
    });
    for (let j = 0; j < joints; j++) {
      const r = p.report ? p.report.joints[j] : null;
      const row = table.insertRow();
      [
        r ? r.joint : `θ${j + 1}`,
        `${fixed(p.lower_limit_deg[j], 0)} … ${fixed(p.upper_limit_deg[j], 0)}`,
        r ? fixed(r.lower_margin_deg, 1) : 'n/a: not checked to the end',
        r ? fixed(r.upper_margin_deg, 1) : 'n/a: not checked to the end',
        r ? fixed(r.velocity_rad_s, 3) : 'n/a',
        r ? `${fixed(r.voltage_v, 2)} / ${fixed(r.voltage_limit_v, 0)}` : 'n/a',
      ].forEach((text) => { row.insertCell().textContent = text; });
    }
  }

  async function preview() {
    const result = $('#check-result');
    result.className = ''; result.textContent = 'checking…';
    try {
      const p = await api('/api/motions/preview', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(spec()) });
      show(p);
      return p;
    } catch (err) {
      result.className = 'error'; result.textContent = `✗ ${err.message}`;
      return null;
    }
  }

  function init(armInfo) {
    arm = armInfo;
    document.querySelectorAll('[data-add]').forEach((b) => { b.onclick = () => { add(b.dataset.add); $('#use-motion').checked = true; }; });
    document.querySelectorAll('[data-example]').forEach((b) => { b.onclick = () => load(b.dataset.example); });
    $('#check').onclick = preview;
    render();
  }

  return { init, spec, preview, add, load, segments: () => segments, lastPreview: () => lastPreview };
})();
