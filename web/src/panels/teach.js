// Teach panel: record demonstrations by guiding the TCP in teach mode (drag the robot in the
// 3D view; the tilt sliders turn the tool, which the robot then holds, so demos carry that
// orientation), learn a motion from 1-32 recorded demos with progress, and bind it to a
// controllable proposition of the spec. Owns the teach workflow UI and the demo paths it hands to the 3D
// view ('teach-paths' on the bus); all calls go through `actions.teach`. When the server has
// no teach endpoints, the panel says so and stays disabled.

import { h, panel, notify, guarded } from '../ui.js';

// the server's MAX_TEACH_DEMOS (server/runtime/src/learned.rs)
const MAX_LEARN_DEMOS = 32;
const DEMO_COLORS = [0xf5b14c, 0x4fb3ff, 0x3ecf8e, 0xff5d5d];
const PATH_MIN_STEP_M = 0.002;
const PATH_MAX_POINTS = 4000;
const hex = (c) => `#${c.toString(16).padStart(6, '0')}`;

export function mountTeach(root, { bus, actions }) {
  const body = panel(root, 'Teach');
  const state = { available: null, mode: false, recording: false, demos: [], motions: [], job: null, bound: null, samples: 0, tilt: null };
  const status = h('div', { id: 'teach-status', class: 'muted' }, 'checking the server…');
  const modeBtn = h('button', { id: 'teach-mode', title: 'soft impedance: drag the robot in the 3D view to guide the TCP' }, 'teach mode');
  const recBtn = h('button', { id: 'teach-record', disabled: true }, '● record');
  // The tool tilt (degrees about base x and y, the server's ±45 °): sent as the slider moves
  // (at most one request in flight, the latest value wins).
  const tiltX = h('input', { type: 'range', id: 'teach-tilt-x', min: -45, max: 45, step: 1, value: 0, disabled: true, title: 'tilt the tool about base x (°)' });
  const tiltY = h('input', { type: 'range', id: 'teach-tilt-y', min: -45, max: 45, step: 1, value: 0, disabled: true, title: 'tilt the tool about base y (°)' });
  const tiltInfo = h('span', { class: 'muted mono', id: 'teach-tilt-info' }, 'tool down');
  const demoList = h('tbody', { id: 'teach-demos' });
  const motionName = h('input', { type: 'text', id: 'teach-name', value: 'learned_1', size: 12 });
  const learnBtn = h('button', { id: 'teach-learn', class: 'primary', disabled: true }, 'learn from selected');
  const bar = h('div', { style: { width: '0%' } });
  const progress = h('div', { class: 'progress', id: 'teach-progress', style: { flex: 1 } }, bar);
  const motionSel = h('select', { id: 'teach-motion' });
  const propSel = h('select', { id: 'teach-prop' });
  const bindBtn = h('button', { id: 'teach-bind', disabled: true }, 'bind');
  const boundInfo = h('div', { id: 'teach-bound', class: 'muted' }, '');
  body.append(
    status,
    h('div', { class: 'row' }, modeBtn, recBtn, h('span', { class: 'muted', id: 'teach-rec-info' }, '')),
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'tool tilt x'), tiltX, h('label', { class: 'muted' }, 'y'), tiltY, tiltInfo),
    h('table', { class: 'grid' }, h('thead', {}, h('tr', {}, h('th', {}, ''), h('th', {}, 'demo'), h('th', {}, 'samples'), h('th', {}, 'duration'), h('th', {}, ''))), demoList),
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'motion'), motionName, learnBtn),
    h('div', { class: 'row' }, h('span', { class: 'muted', id: 'teach-job' }, 'no learning job'), progress),
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'bind'), motionSel, h('span', { class: 'muted' }, 'to'), propSel, bindBtn),
    boundInfo,
  );
  const recInfo = body.querySelector('#teach-rec-info');
  const jobInfo = body.querySelector('#teach-job');

  // The TCP path of the recording in progress, from the live frames: shown while recording and
  // kept for a demo whose server entry carries no path of its own.
  let recPath = [];
  const clientPaths = new Map(); // demo id → [[x, y, z], ...]
  bus.on('frame', (f) => {
    const flags = f.flags ?? [];
    const recording = flags.includes('recording');
    if ((recording || state.recording) && Array.isArray(f.tcp)) {
      const last = recPath[recPath.length - 1];
      if (!last || Math.hypot(f.tcp[0] - last[0], f.tcp[1] - last[1], f.tcp[2] - last[2]) >= PATH_MIN_STEP_M) {
        if (recPath.length < PATH_MAX_POINTS) recPath.push([f.tcp[0], f.tcp[1], f.tcp[2]]);
        if (recPath.length % 5 === 0) emitPaths();
      }
    }
    // Teach mode switched elsewhere (another client): catch up, at most every 2 s.
    if (state.available && flags.includes('teach') && !state.mode && !pendingRefresh && performance.now() - lastRefresh > 2000) refresh();
  });
  let pendingRefresh = false;
  let lastRefresh = 0;

  function pathOf(d) {
    return Array.isArray(d.path_m) && d.path_m.length > 1 ? d.path_m : clientPaths.get(String(d.id));
  }
  function selectedIds() {
    return new Set([...demoList.querySelectorAll('input:checked')].map((c) => c.value));
  }
  function emitPaths() {
    const sel = selectedIds();
    const paths = state.demos.map((d, i) => ({ id: d.id, path_m: pathOf(d), color: DEMO_COLORS[i % DEMO_COLORS.length], selected: sel.has(String(d.id)) }));
    if (state.recording && recPath.length > 1) paths.push({ id: 'recording', path_m: recPath, color: 0xffffff });
    bus.emit('teach-paths', paths);
  }

  async function refresh() {
    pendingRefresh = true;
    lastRefresh = performance.now();
    let res;
    try {
      res = await actions.teach.state();
      if (!res || typeof res !== 'object' || !('teach_mode' in res)) throw Object.assign(new Error('unexpected reply to GET /api/teach'), { status: 404 });
    } catch (err) {
      state.available = false;
      status.className = 'pending';
      status.textContent = `teach unavailable: ${err.message}`;
      for (const b of [modeBtn, recBtn, learnBtn, bindBtn]) b.disabled = true;
      return;
    } finally {
      pendingRefresh = false;
    }
    state.available = true;
    state.mode = !!res.teach_mode;
    state.recording = !!res.recording;
    state.samples = res.recording_samples ?? res.samples ?? 0;
    state.demos = Array.isArray(res.demos) ? res.demos : [];
    state.motions = Array.isArray(res.motions) ? res.motions : [];
    status.className = state.mode ? 'teach-on' : 'muted';
    status.textContent = state.mode
      ? (state.recording ? 'recording: drag the robot in the 3D view along the motion, then stop' : 'teach mode: the robot is compliant; record, then drag it in the 3D view')
      : 'teach mode off: the session runs the spec';
    modeBtn.disabled = false;
    modeBtn.classList.toggle('on', state.mode);
    recBtn.disabled = !state.mode;
    tiltX.disabled = tiltY.disabled = !state.mode;
    if (!state.mode) {
      // leaving teach mode frees the tool: the sliders start from tool down next time
      tiltX.value = tiltY.value = '0';
      state.tilt = null;
      tiltInfo.textContent = 'tool down';
    }
    recBtn.textContent = state.recording ? '■ stop' : '● record';
    recBtn.classList.toggle('on', state.recording);
    recInfo.textContent = state.recording ? `${state.samples} samples` : '';
    const selected = selectedIds();
    demoList.replaceChildren(...state.demos.map((d, i) => h('tr', { dataset: { demo: d.id } },
      h('td', {}, h('input', { type: 'checkbox', value: d.id, checked: selected.has(String(d.id)), onchange: () => { updateLearn(); emitPaths(); } })),
      h('td', { class: 'mono' }, h('span', { style: { color: hex(DEMO_COLORS[i % DEMO_COLORS.length]) } }, '━ '), String(d.id)),
      h('td', {}, String(d.samples ?? '')),
      h('td', {}, Number.isFinite(d.duration_s) ? `${d.duration_s.toFixed(1)} s` : ''),
      h('td', {}, h('button', { title: 'delete this demo', onclick: () => guarded('delete demo', async () => { await actions.teach.deleteDemo(d.id); refresh(); }) }, '×')))));
    if (!state.demos.length) demoList.append(h('tr', {}, h('td', { colspan: 5, class: 'muted' }, 'no demonstrations recorded')));
    const cur = motionSel.value;
    motionSel.replaceChildren(...state.motions.map((m) => {
      const name = m.name ?? String(m);
      const facts = [m.kind, Number.isFinite(m.fit_error) ? `fit ${(m.fit_error * 1000).toFixed(1)} mm` : null, m.bound_to ? `→ ${m.bound_to}` : null].filter(Boolean);
      return h('option', { value: name, selected: name === cur, title: Number.isFinite(m.rollout_rms_m) ? `roll-out RMS ${(m.rollout_rms_m * 1000).toFixed(1)} mm over ${m.demos ?? '?'} demos` : '' }, `${name}${facts.length ? ` (${facts.join(', ')})` : ''}`);
    }));
    bindBtn.disabled = !state.motions.length || !propSel.value;
    updateLearn();
    if (res.job && (!state.job || res.job.id === state.job.id)) showJob(res.job);
    emitPaths();
  }

  function updateLearn() {
    const n = selectedIds().size;
    learnBtn.disabled = !state.available || n < 1 || n > MAX_LEARN_DEMOS;
    learnBtn.title = n > MAX_LEARN_DEMOS ? `at most ${MAX_LEARN_DEMOS} demos` : n < 1 ? `select 1-${MAX_LEARN_DEMOS} demos` : '';
  }

  function showJob(job) {
    state.job = job;
    bar.style.width = `${Math.round((job.progress ?? 0) * 100)}%`;
    const fit = job.status === 'done' && Number.isFinite(job.fit_error) ? ` (fit error ${(job.fit_error * 1000).toFixed(1)} mm)` : '';
    const line = job.status === 'running' && job.last_line ? ` — ${String(job.last_line).slice(0, 60)}` : '';
    jobInfo.textContent = `${job.motion ?? ''}: ${job.status}${job.status === 'running' ? ` ${Math.round((job.progress ?? 0) * 100)} %` : ''}${line}${job.error ? ` — ${job.error}` : ''}${fit}`;
  }

  let tiltBusy = false;
  let tiltPending = false;
  async function sendTilt() {
    if (tiltBusy) { tiltPending = true; return; }
    tiltBusy = true;
    try {
      do {
        tiltPending = false;
        const want = [Number(tiltX.value), Number(tiltY.value)];
        const res = await guarded('tool tilt', () => actions.teach.tool(want));
        if (res?.tilt_deg) {
          state.tilt = res.tilt_deg;
          tiltInfo.textContent = `${res.tilt_deg[0]}°, ${res.tilt_deg[1]}° (held)`;
        }
      } while (tiltPending);
    } finally {
      tiltBusy = false;
    }
  }
  tiltX.oninput = sendTilt;
  tiltY.oninput = sendTilt;

  modeBtn.onclick = () => guarded('teach mode', async () => { await actions.teach.mode(!state.mode); await refresh(); });
  recBtn.onclick = () => guarded('record demo', async () => {
    if (state.recording) {
      const demo = await actions.teach.stopRecording();
      if (demo?.id != null) clientPaths.set(String(demo.id), recPath);
      state.recording = false;
      recPath = [];
    } else {
      recPath = [];
      await actions.teach.startRecording();
      state.recording = true;
    }
    await refresh();
  });
  learnBtn.onclick = () => guarded('learn', async () => {
    const demos = [...selectedIds()].map((id) => state.demos.find((d) => String(d.id) === id)?.id ?? id);
    const job = await actions.teach.learn(motionName.value.trim(), demos);
    showJob(job);
    const tick = async () => {
      const j = await actions.teach.job(job.id).catch((e) => ({ ...state.job, status: 'failed', error: e.message }));
      showJob(j);
      if (j.status === 'queued' || j.status === 'running') setTimeout(tick, 250);
      else {
        if (j.status === 'failed') notify(`learning ${j.motion ?? ''} failed: ${j.error ?? 'unknown error'}`, { key: 'teach-learn' });
        await refresh();
        if (j.status === 'done' && j.motion) motionSel.value = j.motion;
      }
    };
    tick();
  });
  bindBtn.onclick = () => guarded('bind motion', async () => {
    const motion = motionSel.value;
    const prop = propSel.value;
    await actions.teach.bind(motion, prop);
    state.bound = { motion, prop };
    boundInfo.textContent = `${prop} now tracks ${motion}: the session runs it whenever the planner picks ${prop}`;
    notify(`bound ${motion} to ${prop}`, { level: 'info', key: 'teach-bind' });
    await refresh();
  });

  bus.on('scenario', (sc) => {
    const cur = propSel.value;
    propSel.replaceChildren(...(sc?.propositions ?? []).filter((p) => p.kind === 'controllable').map((p) => h('option', { value: p.name, selected: p.name === cur }, `${p.name} (${p.source || p.behaviour || ''})`)));
    bindBtn.disabled = !state.motions.length || !propSel.value;
  });
  refresh();
  const timer = setInterval(() => { if (state.available && (state.recording || state.mode || state.job?.status === 'running')) refresh(); }, 1000);
  return { state, refresh, clientPaths, sendTilt, stop: () => clearInterval(timer) };
}
