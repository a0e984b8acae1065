// The page's identification section (issue 15 §2): starts the modal test
// of §5.1 on the simulated arm, shows its progress, lists the stored
// identifications (each opens in the frame below, in a new tab, or as its
// result JSON). Plain JavaScript over /api/identify, /api/jobs and
// /api/identifications; everything is inside one function so that it
// shares no name with the page's other scripts.
(() => {
  'use strict';
  const byId = (id) => document.getElementById(id);
  const section = byId('identify');
  if (!section) return;

  section.innerHTML = `
<h2>Identification: the modal test of §5.1</h2>
<form id="identify-form">
 <fieldset><legend>Modal test of the simulated arm (<code>flexarm modal-test</code>), beside the plant's own modes</legend>
  <label>θ1, θ2, θ3 (deg) <input name="at_deg" value="0, 0, 0" size="14"></label><br>
  <label>held by <select name="hold"><option value="brakes">the brakes</option><option value="pd">the low-gain PD</option></select></label>
  <label>excited by <select name="excitation"><option value="random">a random shaker</option><option value="hammer">hammer blows</option></select></label>
  <label>along <select name="direction"><option value="yz">y and z</option><option value="y">y (in the arm's plane)</option><option value="z">z (out of it)</option></select></label><br>
  <label>record (s, 40-600) <input name="duration_s" type="number" min="40" max="600" step="1" value="120"></label>
  <label>seed <input name="seed" type="number" min="0" step="1" value="1"></label><br>
  <button type="submit" id="identify-go">Run the modal test</button>
  <progress id="identify-progress" max="1" value="0" hidden></progress>
  <span id="identify-status"></span> <span id="identify-error" style="color:#b00"></span>
 </fieldset>
</form>
<h3>Stored identifications</h3>
<table id="identify-list"><thead><tr><th>id</th><th>made</th><th>kind</th><th>θ (deg)</th><th>hold</th>
 <th>excitation</th><th>along</th><th>record (s)</th><th>open</th></tr></thead><tbody></tbody></table>
<iframe id="identify-frame" title="the identification shown" style="width:100%;height:40em;border:1px solid #ccc" hidden></iframe>`;

  const text = escapeHtml;
  const show = (id) => {
    const frame = byId('identify-frame');
    frame.src = `/api/identifications/${id}`;
    frame.hidden = false;
  };

  const list = async () => {
    const stored = await api('/api/identifications');
    byId('identify-list').tBodies[0].innerHTML = stored.map((r) => {
      const q = r.request || {};
      const made = new Date(r.created_unix_s * 1000).toLocaleString();
      return `<tr><td>${r.id}</td><td>${text(made)}</td><td>${text(r.kind)}</td>` +
        `<td>${text((q.at_deg || []).join(', '))}</td><td>${text(q.hold ?? '')}</td>` +
        `<td>${text(q.excitation ?? '')}</td><td>${text(q.direction ?? '')}</td><td>${text(q.duration_s ?? '')}</td>` +
        `<td><button type="button" data-identification="${r.id}">show</button> ` +
        `<a href="/api/identifications/${r.id}" target="_blank" rel="noopener">new tab</a> ` +
        `<a href="/api/identifications/${r.id}/result">JSON</a></td></tr>`;
    }).join('');
  };
  byId('identify-list').addEventListener('click', (event) => {
    const id = event.target.dataset && event.target.dataset.identification;
    if (id) show(id);
  });

  const follow = (id) => followJob(id, byId('identify-progress'), byId('identify-status'), (job) => `${Math.round(100 * job.fraction)} % of the record simulated`);

  byId('identify-form').onsubmit = async (event) => {
    event.preventDefault();
    const form = event.target;
    byId('identify-error').textContent = '';
    const request = {
      at_deg: form.at_deg.value.split(',').map((a) => a.trim()).filter((a) => a !== '').map(Number),
      hold: form.hold.value,
      excitation: form.excitation.value,
      direction: form.direction.value,
      duration_s: Number(form.duration_s.value),
      seed: Number(form.seed.value),
    };
    byId('identify-go').disabled = true;
    try {
      const started = await api('/api/identify/modal-test', {
        method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(request),
      });
      const job = await follow(started.job);
      if (job.state === 'failed') throw new Error(job.error);
      byId('identify-status').textContent = `identification ${job.identification} stored`;
      await list();
      show(job.identification);
    } catch (err) {
      byId('identify-error').textContent = err.message;
    }
    byId('identify-progress').hidden = true;
    byId('identify-go').disabled = false;
  };

  list().catch((err) => { byId('identify-error').textContent = err.message; });
})();
