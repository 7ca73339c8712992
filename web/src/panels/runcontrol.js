// Run control (top bar): the live session's run controls, built from the server's vocabulary
// (the description's control words: pause/resume, step, reset, speed, with their arguments and
// ranges), real-time factor and loop lateness, connection state, sim time and the data source
// (live / replay). Owns these controls only; commands go through `actions`.

import { h, fmt } from '../ui.js';
import { isTyping } from './scene3d.js';

/** Speed factors the selector offers, within the `speed` word's range (plus "max" if it takes it). */
const FACTORS = [0.1, 0.25, 0.5, 1, 2, 5, 10, 25, 100];
/** Ticks of one `step` press: one planner period at 100 Hz, within the word's range. */
const STEP_TICKS = 10;

export function mountRunControl(root, { bus, actions }) {
  const conn = h('span', { class: 'stat', id: 'conn-state' }, h('span', { class: 'dot connecting' }), 'connecting');
  const group = h('div', { class: 'group' });
  const pauseBtn = h('button', { id: 'btn-pause', onclick: () => words.has(paused ? 'resume' : 'pause') && actions.control(paused ? 'resume' : 'pause') }, 'pause');
  const stepBtn = h('button', { id: 'btn-step', onclick: () => actions.control('step', stepArgs) }, 'step');
  const resetBtn = h('button', { id: 'btn-reset', onclick: () => actions.control('reset') }, 'reset');
  const speed = h('select', { id: 'speed', onchange: () => actions.control('speed', { factor: speed.value === 'max' ? 'max' : Number(speed.value) }) });
  let words = new Map();
  let stepArgs = {};
  // The controls of the served vocabulary: known words get their widget, any other control
  // word without required arguments a plain button.
  bus.on('scenario', (sc) => {
    const controls = sc?.controls ?? [];
    const key = controls.map((w) => w.wire).join();
    if (key === [...words.keys()].join()) return;
    words = new Map(controls.map((w) => [w.wire, w]));
    const parts = [];
    if (words.has('pause') || words.has('resume')) {
      pauseBtn.title = `${words.get('pause')?.help ?? ''} / ${words.get('resume')?.help ?? ''} (Space)`;
      parts.push(pauseBtn);
    }
    const step = words.get('step');
    if (step) {
      const t = step.args?.find((a) => a.name === 'ticks');
      const n = Math.min(Math.max(STEP_TICKS, t?.min ?? 1), t?.max ?? STEP_TICKS);
      stepArgs = t ? { ticks: n } : {};
      stepBtn.textContent = step.label;
      stepBtn.title = `${step.help}: ${n} ${t?.unit ?? 'ticks'} (S)`;
      parts.push(stepBtn);
    }
    const reset = words.get('reset');
    if (reset) {
      resetBtn.textContent = reset.label;
      resetBtn.title = reset.help;
      parts.push(resetBtn);
    }
    const sp = words.get('speed');
    const f = sp?.args?.find((a) => a.name === 'factor');
    if (sp && f) {
      const keep = speed.value || '1';
      const inRange = FACTORS.filter((x) => x >= (f.min ?? 0) && x <= (f.max ?? Infinity));
      speed.replaceChildren(...inRange.map((x) => h('option', { value: String(x) }, `${x}×`)),
        ...(f.type === 'number_or_max' ? [h('option', { value: 'max' }, 'max')] : []));
      speed.value = [...speed.options].some((o) => o.value === keep) ? keep : '1';
      speed.title = sp.help;
      parts.push(speed);
    }
    for (const w of controls) {
      if (['pause', 'resume', 'step', 'reset', 'speed'].includes(w.wire) || (w.args ?? []).some((a) => a.default == null)) continue;
      parts.push(h('button', { dataset: { control: w.wire }, title: w.help, onclick: () => actions.control(w.wire) }, w.label));
    }
    group.replaceChildren(...parts);
  });
  const simT = h('span', { class: 'stat', id: 'sim-time' }, 't ', h('b', {}, '—'));
  const rtf = h('span', { class: 'stat', id: 'rtf', title: 'real-time factor (sim s per wall s)' }, 'RTF ', h('b', {}, '—'));
  const late = h('span', { class: 'stat', id: 'lateness', title: 'loop tick lateness p50 / p99 / max, overruns' }, 'late ', h('b', {}, '—'));
  const rate = h('span', { class: 'stat', id: 'frame-rate', title: 'telemetry frames per second; dropped frames' }, h('b', {}, '—'), ' Hz');
  const source = h('span', { class: 'badge live', id: 'source' }, 'live');
  const flags = h('span', { id: 'status-flags', class: 'row' });
  const backLive = h('button', { style: { display: 'none' }, onclick: () => actions.goLive() }, 'back to live');
  root.append(group, simT, rtf, late, rate, flags, source, backLive, conn);

  let paused = false;
  let count = 0;
  let lastSeq = null;
  let dropped = 0;
  setInterval(() => {
    rate.firstChild.textContent = `${count}`;
    rate.title = `telemetry frames per second; ${dropped} dropped so far`;
    count = 0;
  }, 1000);

  bus.on('conn', (c) => {
    conn.replaceChildren(h('span', { class: `dot ${c.state}` }), c.state === 'open' ? 'connected' : c.state === 'connecting' ? 'connecting…' : `disconnected — retry in ${(c.retryMs / 1000).toFixed(1)} s`);
    conn.title = c.reason ?? '';
  });
  bus.on('session', (s) => {
    if (!s) return;
    paused = !!s.paused;
    pauseBtn.textContent = words.get(paused ? 'resume' : 'pause')?.label ?? (paused ? 'resume' : 'pause');
    pauseBtn.classList.toggle('on', paused);
    stepBtn.disabled = !paused;
    const v = s.speed === 'max' ? 'max' : String(s.speed ?? 1);
    if (s.speed !== undefined && speed.value !== v) {
      if (![...speed.options].some((o) => o.value === v)) speed.append(h('option', { value: v }, `${v}×`));
      speed.value = v;
    }
  });
  bus.on('source', (s) => {
    const replay = s?.kind === 'replay';
    source.textContent = replay ? `replay ${s.runId}` : 'live';
    source.className = `badge ${replay ? 'replay' : 'live'}`;
    backLive.style.display = replay ? '' : 'none';
    for (const b of [pauseBtn, stepBtn, resetBtn, speed]) b.disabled = replay;
  });
  // Status flags of the loop (server/runtime frame.rs): alarming ones red, others muted.
  const ALARM = new Set(['deadlock', 'unsafe', 'qp_fallback', 'deadline_missed', 'non_finite', 'faulted']);
  let flagKey = '';
  bus.on('frame', (f) => {
    const fl = (f.flags ?? []).filter((x) => x !== 'gripper_closed' && x !== 'replanned');
    const k = fl.join();
    if (k !== flagKey) {
      flagKey = k;
      flags.replaceChildren(...fl.map((x) => h('span', { class: 'badge', style: ALARM.has(x) ? { borderColor: 'var(--bad)', color: 'var(--bad)' } : {} }, x.replace(/_/g, ' '))));
    }
  });
  bus.on('frame', (f) => {
    count++;
    if (Number.isFinite(f.seq)) {
      if (lastSeq !== null && f.seq > lastSeq + 1) dropped += f.seq - lastSeq - 1;
      lastSeq = f.seq;
    }
    simT.lastChild.textContent = Number.isFinite(f.t_s) ? `${f.t_s.toFixed(2)} s` : '—';
    const L = f.loop;
    if (L) {
      rtf.lastChild.textContent = fmt(L.rtf, 2);
      late.lastChild.textContent = `${fmt(L.late_p50_us, 0)} / ${fmt(L.late_p99_us, 0)} / ${fmt(L.late_max_us, 0)} µs${L.overruns ? ` · ${L.overruns} overruns` : ''}`;
    }
  });

  window.addEventListener('keydown', (e) => {
    if (isTyping(e)) return;
    if (e.key === ' ') {
      e.preventDefault();
      pauseBtn.click();
    } else if (e.key === 's' && paused) stepBtn.click();
  });
}
