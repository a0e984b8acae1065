// What every script of the page shares: a request to the API (its
// refusal, {error, field}, thrown as an Error naming the field), HTML
// escaping, and following a background job (the comparison of Chapter 11,
// an identification) to its end with a progress bar.
'use strict';

// A refusal's JSON ({error, field}) as an Error naming the field.
function refusal(body) {
  return new Error(body.field ? `${body.field}: ${body.error}` : body.error);
}

// The API's answer as JSON, or its refusal thrown.
async function api(url, options) {
  const response = await fetch(url, options);
  const body = await response.json();
  if (!response.ok) throw refusal(body);
  return body;
}

// `value` as text safe inside HTML.
function escapeHtml(value) {
  return String(value).replace(/[&<>"]/g, (c) => `&#${c.charCodeAt(0)};`);
}

// Polls job `id` (GET /api/jobs/ID) every half second until it ends,
// showing its fraction in `bar` and `describe(job)` in `status`; its last status.
async function followJob(id, bar, status, describe) {
  bar.hidden = false;
  for (;;) {
    const job = await api(`/api/jobs/${id}`);
    bar.value = job.fraction;
    status.textContent = describe(job);
    if (job.state !== 'running') return job;
    await new Promise((done) => setTimeout(done, 500));
  }
}
