// The page's reports section (issue 15 §3): starts the comparison of
// Chapter 11, shows its progress, lists the stored reports (each opens in
// the frame below or in a new tab) and draws the modal map of the thesis
// arm. Plain JavaScript over /api/reports, /api/jobs and /api/modal-map.svg;
// everything is inside one function so that it shares no name with the
// page's own script.
(() => {
  'use strict';
  const byId = (id) => document.getElementById(id);
  const section = byId('reports');
  if (!section) return;

  section.innerHTML = `
<h2>Comparison of Chapter 11 and modal maps</h2>
<form id="reports-compare">
 <fieldset><legend>Compare the controllers (the report of <code>flexarm compare</code>)</legend>
  <label>repeats <input name="repeats" type="number" min="1" max="20" value="5"></label><br>
  <span id="reports-controllers"></span><br>
  <label>payload changes (kg, comma-separated) <input name="payloads_kg" value="0, 0.5" size="12"></label><br>
  <label>duration per run (s, empty: the tests' own) <input name="duration_s" type="number" min="0.1" max="60" step="0.1"></label><br>
  <button type="submit" id="reports-go">Run the comparison</button>
  <progress id="reports-progress" max="1" value="0" hidden></progress>
  <span id="reports-status"></span> <span id="reports-error" style="color:#b00"></span>
 </fieldset>
</form>
<h3>Stored reports</h3>
<table id="reports-list"><thead><tr><th>id</th><th>made</th><th>controllers</th><th>repeats</th><th>payloads (kg)</th>
 <th>open</th><th>tables</th></tr></thead><tbody></tbody></table>
<iframe id="reports-frame" title="the report shown" style="width:100%;height:40em;border:1px solid #ccc" hidden></iframe>
<form id="reports-map">
 <fieldset><legend>Modal map of the thesis arm (Figures 5.10-5.12)</legend>
  <label>shoulder θ2 FROM:TO:STEP (deg) <input name="shoulder" value="0:90:30"></label><br>
  <label>elbow θ3 FROM:TO:STEP (deg) <input name="elbow" value="-90:90:15"></label><br>
  <label><input name="locked" type="checkbox"> joints locked</label><br>
  <button type="submit" id="reports-map-go">Draw</button>
  <a id="reports-map-csv" href="#" hidden>as CSV</a>
  <span id="reports-map-error" style="color:#b00"></span>
 </fieldset>
</form>
<div><img id="reports-map-img" alt="the modal map" hidden style="max-width:100%"></div>`;

  const text = escapeHtml;

  const list = async () => {
    const reports = await api('/api/reports');
    byId('reports-list').tBodies[0].innerHTML = reports.map((r) => {
      const q = r.request || {};
      const made = new Date(r.created_unix_s * 1000).toLocaleString();
      const tables = ['table_11_2', 'table_11_3']
        .map((t) => `<a href="/api/reports/${r.id}/${t}.csv">${t}.csv</a>`).join(' ');
      return `<tr><td>${r.id}</td><td>${text(made)}</td><td>${text((q.controllers || []).join(', '))}</td>` +
        `<td>${text(q.repeats ?? '')}</td><td>${text((q.payloads_kg || []).join(', '))}</td>` +
        `<td><button type="button" data-report="${r.id}">show</button> ` +
        `<a href="/api/reports/${r.id}" target="_blank" rel="noopener">new tab</a></td><td>${tables}</td></tr>`;
    }).join('');
  };
  byId('reports-list').addEventListener('click', (event) => {
    const id = event.target.dataset && event.target.dataset.report;
    if (!id) return;
    const frame = byId('reports-frame');
    frame.src = `/api/reports/${id}`;
    frame.hidden = false;
  });

  const follow = (id) => followJob(id, byId('reports-progress'), byId('reports-status'), (job) => `${job.runs_done} of ${job.runs_total} runs`);

  byId('reports-compare').onsubmit = async (event) => {
    event.preventDefault();
    const form = event.target;
    byId('reports-error').textContent = '';
    const request = {
      repeats: Number(form.repeats.value),
      controllers: [...form.querySelectorAll('input[name=controller]:checked')].map((c) => c.value),
      payloads_kg: form.payloads_kg.value.split(',').map((p) => p.trim()).filter((p) => p !== '').map(Number),
    };
    if (form.duration_s.value !== '') request.duration_s = Number(form.duration_s.value);
    byId('reports-go').disabled = true;
    try {
      const started = await api('/api/reports/compare', {
        method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(request),
      });
      const job = await follow(started.job);
      if (job.state === 'failed') throw new Error(job.error);
      byId('reports-status').textContent = `report ${job.report} stored`;
      await list();
      const frame = byId('reports-frame');
      frame.src = `/api/reports/${job.report}`;
      frame.hidden = false;
    } catch (err) {
      byId('reports-error').textContent = err.message;
    }
    byId('reports-progress').hidden = true;
    byId('reports-go').disabled = false;
  };

  byId('reports-map').onsubmit = async (event) => {
    event.preventDefault();
    const form = event.target;
    const query = new URLSearchParams({
      shoulder: form.shoulder.value, elbow: form.elbow.value, locked: String(form.locked.checked),
    });
    const img = byId('reports-map-img');
    byId('reports-map-error').textContent = '';
    byId('reports-map-go').disabled = true;
    try {
      // Fetched first so that a refusal shows its reason instead of a broken image.
      const response = await fetch(`/api/modal-map.svg?${query}`);
      if (!response.ok) throw refusal(await response.json());
      const svg = await response.blob();
      if (img.src.startsWith('blob:')) URL.revokeObjectURL(img.src);
      img.src = URL.createObjectURL(svg);
      img.hidden = false;
      byId('reports-map-csv').href = `/api/modal-map.csv?${query}`;
      byId('reports-map-csv').hidden = false;
    } catch (err) {
      byId('reports-map-error').textContent = err.message;
    }
    byId('reports-map-go').disabled = false;
  };

  (async () => {
    try {
      const controllers = await api('/api/controllers');
      const defaults = ['pd', 'pd-high', 'gs-lqr', 'mrac', 'inv-gs'];
      byId('reports-controllers').innerHTML = 'controllers ' + controllers.map((c) =>
        `<label><input type="checkbox" name="controller" value="${text(c.key)}"` +
        `${defaults.includes(c.key) ? ' checked' : ''}> ${text(c.key)}</label>`).join(' ');
      await list();
    } catch (err) {
      byId('reports-error').textContent = err.message;
    }
  })();
})();
