// Batch runs panel: compose an event timeline (or upload one), submit a run, list runs with
// progress and verdict, open a finished run as a replay in the same plots / 3D / automaton
// views, and download its trace as CSV or JSON. Owns the composer and the run list; the
// server is reached through `actions`, the replay through `actions.openReplay`.

import { h, panel, notify, guarded } from '../ui.js';

const POLL_MS = 700;

export function mountBatch(root, { bus, actions }) {
  const body = panel(root, 'Batch runs');
  const scenarioSel = h('select', { id: 'batch-scenario' });
  const duration = h('input', { type: 'number', id: 'batch-duration', value: 20, min: 1, max: 600, step: 1, title: 'sim seconds' });
  const seed = h('input', { type: 'number', id: 'batch-seed', value: 1, min: 0, step: 1 });
  const timeline = h('textarea', { class: 'timeline', id: 'batch-timeline', spellcheck: 'false', placeholder: 'one event per line:  <t_s> <kind> [args]  (or upload a TOML/JSON timeline)\n2 set right\n6 stain 0.45 -0.25 0.10 0.15\n9 push 0 30 0 0.3\n12 clear right' });
  const upload = h('input', { type: 'file', accept: '.json,.toml,.txt,.events,.csv', style: { display: 'none' } });
  const uploadBtn = h('button', { onclick: () => upload.click(), title: 'load a timeline file' }, 'upload…');
  const addBtn = h('button', { title: 'append an event at the given time' }, '+ event');
  const evKind = h('select', { id: 'batch-event-kind' });
  const evT = h('input', { type: 'number', value: 1, step: 0.5, min: 0, title: 'time [s]' });
  const submit = h('button', { class: 'primary', id: 'batch-submit' }, 'submit run');
  const listBody = h('tbody', { id: 'batch-list' });
  body.append(
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'scenario'), scenarioSel, h('label', { class: 'muted' }, 'dur [s]'), duration, h('label', { class: 'muted' }, 'seed'), seed),
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'at'), evT, evKind, addBtn, uploadBtn, upload, h('span', { style: { flex: 1 } }), submit),
    timeline,
    h('table', { class: 'grid' }, h('thead', {}, h('tr', {}, ...['run', 'scenario', 'status', '', 'verdict', ''].map((t) => h('th', {}, t)))), listBody),
  );

  // Default to the live scenario until the user picks another one.
  let picked = false;
  scenarioSel.onchange = () => (picked = true);
  bus.on('scenarios', (list) => {
    const cur = picked ? scenarioSel.value : bus.get('scenario')?.name;
    scenarioSel.replaceChildren(...(list ?? []).map((s) => h('option', { value: s.name }, s.name)));
    if (cur) scenarioSel.value = cur;
  });
  bus.on('scenario', (sc) => {
    if (sc?.name && !picked && [...scenarioSel.options].some((o) => o.value === sc.name)) scenarioSel.value = sc.name;
    const kinds = actions.timelineKinds(sc);
    evKind.replaceChildren(...kinds.map((k) => h('option', { value: k.template }, k.label)));
    // An example in this scenario's own events.
    const example = kinds.filter((k) => !/^clear /.test(k.template)).slice(0, 4).map((k, i) => `${[2, 6, 9, 12][i]} ${k.template}`);
    timeline.placeholder = ['one event per line:  <t_s> <kind> [args]  (or upload a TOML/JSON timeline)', ...example].join('\n');
  });

  addBtn.onclick = () => {
    const line = `${Number(evT.value)} ${evKind.value}`;
    timeline.value = `${timeline.value.replace(/\s*$/, '')}${timeline.value.trim() ? '\n' : ''}${line}`;
    evT.value = String(Number(evT.value) + 2);
  };
  upload.onchange = async () => {
    const f = upload.files?.[0];
    if (!f) return;
    timeline.value = await f.text();
    upload.value = '';
  };

  submit.onclick = () => guarded('batch run', async () => {
    submit.disabled = true;
    try {
      // The server parses the timeline (composer lines, TOML or JSON); its errors read
      // `timeline:<line>:<column>: ...`.
      const res = await actions.submitRun({ scenario: scenarioSel.value || bus.get('scenario')?.name, timeline: timeline.value, duration: Number(duration.value), seed: Number(seed.value) });
      notify(`run ${res.id} queued`, { level: 'info' });
      await refresh();
    } finally {
      submit.disabled = false;
    }
  });

  const runs = new Map();
  async function refresh() {
    const list = await actions.listRuns().catch(() => null);
    if (!list) return;
    for (const r of list) runs.set(String(r.id), r);
    render(list);
  }
  function render(list) {
    listBody.replaceChildren(...list.slice(0, 40).map((r) => {
      const p = Math.max(0, Math.min(1, r.progress ?? (r.status === 'done' ? 1 : 0)));
      const verdict = r.summary?.verdict ?? r.verdict ?? '';
      const done = r.status === 'done';
      return h('tr', { dataset: { run: r.id, status: r.status } },
        h('td', { class: 'mono' }, String(r.id).slice(0, 8)),
        h('td', {}, r.scenario ?? r.request?.scenario ?? (r.request?.scenario_toml ? 'inline' : '')),
        h('td', { class: `st-${r.status}` }, r.status),
        h('td', {}, h('div', { class: 'progress' }, h('div', { style: { width: `${(p * 100).toFixed(0)}%` } }))),
        h('td', { class: `verdict-${verdict}`, title: r.error ?? JSON.stringify(r.summary ?? {}) }, verdict || (r.error ? 'error' : '')),
        h('td', { style: { whiteSpace: 'nowrap' } },
          h('button', { disabled: !done, class: 'open-replay', title: 'open in the plots, 3D and automaton views', onclick: () => actions.openReplay(r.id) }, '▶ replay'), ' ',
          done ? h('a', { href: actions.traceUrl(r.id, 'csv'), download: `run-${r.id}.csv`, style: { color: 'var(--accent)' } }, 'csv') : '', ' ',
          done ? h('a', { href: actions.traceUrl(r.id, 'json'), download: `run-${r.id}.json`, style: { color: 'var(--accent)' } }, 'json') : '', ' ',
          done ? h('a', { href: actions.traceUrl(r.id, 'mcap'), download: `run-${r.id}.mcap`, class: 'mcap-download', title: 'the run as an MCAP recording: open it in Foxglove (README)', style: { color: 'var(--accent)' } }, 'mcap') : '',
          ' ', h('button', { title: 'delete', onclick: () => guarded('delete run', async () => { await actions.deleteRun(r.id); refresh(); }) }, '×')));
    }));
    if (!list.length) listBody.append(h('tr', {}, h('td', { colspan: 6, class: 'muted' }, 'no runs yet')));
  }
  // Poll fast while something is queued or running, slowly otherwise.
  let timer = null;
  async function poll() {
    await refresh();
    const active = [...runs.values()].some((r) => r.status === 'queued' || r.status === 'running');
    timer = setTimeout(poll, active ? POLL_MS : 4000);
  }
  poll();
  return { refresh, runs, stop: () => clearTimeout(timer) };
}
