// Teach panel: record demonstrations by guiding the TCP in teach mode (drag the robot in the
// 3D view), learn a motion from 1-4 recorded demos with progress, and bind it to a controllable
// proposition of the spec. Owns the teach workflow UI; all calls go through `actions.teach`.
// When the server has no teach endpoints, the panel says so and stays disabled.

import { h, panel, notify, guarded } from '../ui.js';

export function mountTeach(root, { bus, actions }) {
  const body = panel(root, 'Teach');
  const state = { available: null, mode: false, recording: false, demos: [], job: null };
  const status = h('div', { id: 'teach-status', class: 'muted' }, 'checking the server…');
  const modeBtn = h('button', { id: 'teach-mode', title: 'soft impedance: drag the robot in the 3D view to guide the TCP' }, 'teach mode');
  const recBtn = h('button', { id: 'teach-record', disabled: true }, '● record');
  const demoList = h('tbody', { id: 'teach-demos' });
  const motionName = h('input', { type: 'text', id: 'teach-name', value: 'learned_1', size: 12 });
  const learnBtn = h('button', { id: 'teach-learn', class: 'primary', disabled: true }, 'learn from selected');
  const progress = h('div', { class: 'progress', style: { flex: 1 } }, h('div', { style: { width: '0%' } }));
  const motionSel = h('select', { id: 'teach-motion' });
  const propSel = h('select', { id: 'teach-prop' });
  const bindBtn = h('button', { id: 'teach-bind', disabled: true }, 'bind');
  body.append(
    status,
    h('div', { class: 'row' }, modeBtn, recBtn, h('span', { class: 'muted', id: 'teach-rec-info' }, '')),
    h('table', { class: 'grid' }, h('thead', {}, h('tr', {}, h('th', {}, ''), h('th', {}, 'demo'), h('th', {}, 'samples'), h('th', {}, 'duration'), h('th', {}, ''))), demoList),
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'motion'), motionName, learnBtn),
    h('div', { class: 'row' }, h('span', { class: 'muted', id: 'teach-job' }, 'no learning job'), progress),
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'bind'), motionSel, h('span', { class: 'muted' }, 'to'), propSel, bindBtn),
  );
  const recInfo = body.querySelector('#teach-rec-info');
  const jobInfo = body.querySelector('#teach-job');

  let probed = null;
  async function refresh() {
    let res;
    try {
      probed ??= await actions.teach.available().catch(() => false);
      if (!probed) throw Object.assign(new Error('no /api/teach paths in /api/openapi.json'), { status: 404 });
      res = await actions.teach.state();
      if (!res || typeof res !== 'object' || !('teach_mode' in res)) throw Object.assign(new Error('unexpected reply to GET /api/teach'), { status: 404 });
    } catch (err) {
      state.available = false;
      status.className = 'pending';
      status.textContent = err.status === 404 || err.status === 405
        ? 'pending: this server has no teach endpoints yet (proposed protocol in web/NEEDS.md)'
        : `teach unavailable: ${err.message}`;
      for (const b of [modeBtn, recBtn, learnBtn, bindBtn]) b.disabled = true;
      return;
    }
    state.available = true;
    state.mode = !!res.teach_mode;
    state.recording = !!res.recording;
    state.demos = res.demos ?? [];
    status.className = 'muted';
    status.textContent = state.mode ? 'teach mode: drag the robot in the 3D view to guide the TCP' : 'teach mode off';
    modeBtn.disabled = false;
    modeBtn.classList.toggle('on', state.mode);
    recBtn.disabled = !state.mode;
    recBtn.textContent = state.recording ? '■ stop' : '● record';
    recBtn.classList.toggle('on', state.recording);
    recInfo.textContent = state.recording ? `${res.recording_samples ?? 0} samples` : '';
    const selected = new Set([...demoList.querySelectorAll('input:checked')].map((c) => c.value));
    demoList.replaceChildren(...state.demos.map((d) => h('tr', {},
      h('td', {}, h('input', { type: 'checkbox', value: d.id, checked: selected.has(String(d.id)), onchange: updateLearn })),
      h('td', { class: 'mono' }, String(d.id)),
      h('td', {}, String(d.samples ?? '')),
      h('td', {}, d.duration_s != null ? `${d.duration_s.toFixed(1)} s` : ''),
      h('td', {}, h('button', { onclick: () => guarded('delete demo', async () => { await actions.teach.deleteDemo(d.id); refresh(); }) }, '×')))));
    if (!state.demos.length) demoList.append(h('tr', {}, h('td', { colspan: 5, class: 'muted' }, 'no demonstrations recorded')));
    motionSel.replaceChildren(...(res.motions ?? []).map((m) => h('option', { value: m.name ?? m }, m.name ?? m)));
    bindBtn.disabled = !(res.motions ?? []).length;
    updateLearn();
    if (res.job) showJob(res.job);
  }

  function updateLearn() {
    const n = demoList.querySelectorAll('input:checked').length;
    learnBtn.disabled = !state.available || n < 1 || n > 4;
    learnBtn.title = n > 4 ? 'at most 4 demos' : '';
  }

  function showJob(job) {
    state.job = job;
    progress.firstChild.style.width = `${Math.round((job.progress ?? 0) * 100)}%`;
    jobInfo.textContent = `${job.motion ?? ''}: ${job.status}${job.error ? ` — ${job.error}` : ''}${job.status === 'done' && job.fit_error != null ? ` (fit error ${job.fit_error})` : ''}`;
  }

  modeBtn.onclick = () => guarded('teach mode', async () => { await actions.teach.mode(!state.mode); refresh(); });
  recBtn.onclick = () => guarded('record demo', async () => {
    if (state.recording) await actions.teach.stopRecording();
    else await actions.teach.startRecording();
    refresh();
  });
  learnBtn.onclick = () => guarded('learn', async () => {
    const demos = [...demoList.querySelectorAll('input:checked')].map((c) => c.value);
    const job = await actions.teach.learn(motionName.value.trim(), demos);
    showJob(job);
    const tick = async () => {
      const j = await actions.teach.job(job.id).catch((e) => ({ status: 'failed', error: e.message }));
      showJob(j);
      if (j.status === 'queued' || j.status === 'running') setTimeout(tick, 500);
      else refresh();
    };
    tick();
  });
  bindBtn.onclick = () => guarded('bind motion', async () => {
    await actions.teach.bind(motionSel.value, propSel.value);
    notify(`bound ${motionSel.value} to ${propSel.value}`, { level: 'info' });
  });

  bus.on('scenario', (sc) => {
    propSel.replaceChildren(...(sc?.propositions ?? []).filter((p) => p.kind === 'controllable').map((p) => h('option', { value: p.name }, p.name)));
  });
  refresh();
  let timer = setInterval(() => { if (state.available && (state.recording || state.mode)) refresh(); }, 1000);
  return { state, refresh, stop: () => clearInterval(timer) };
}
