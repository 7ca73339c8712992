// Sweeps panel: start a sweep (one scenario over a seed range, a shipped timeline or random
// events), follow its progress (done/total, runs/s, ETA), see its statistics (verdict counts,
// deadline misses, QP failures, histograms of minimum safety margins and reach times) and open
// any of its worst runs as a replay. Owns the sweep form, the sweep list and the histograms;
// the server is reached through `actions`, the replay through `actions.openReplay`. The body
// it sends is `rtlplan sweep`'s vocabulary (runs, seed, duration_s, events, random_events).

import { h, panel, notify, guarded } from '../ui.js';

const POLL_MS = 800;
const SVG = 'http://www.w3.org/2000/svg';

function svg(tag, attrs = {}) {
  const el = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
  return el;
}

/** A bar chart of a Distribution's histogram (edges, counts), labelled with its quantiles. */
function histogram(title, dist, unit) {
  const box = h('div', { class: 'sweep-hist', dataset: { hist: title } });
  const counts = dist?.histogram_counts ?? [];
  const edges = dist?.histogram_edges ?? [];
  if (!counts.length) {
    box.append(h('div', { class: 'muted' }, `${title}: no values`));
    return box;
  }
  const W = 260, H = 70, max = Math.max(...counts);
  const s = svg('svg', { viewBox: `0 0 ${W} ${H + 12}`, width: '100%', role: 'img' });
  const bw = W / counts.length;
  counts.forEach((c, i) => {
    const bh = max > 0 ? (c / max) * H : 0;
    const r = svg('rect', { x: i * bw + 0.5, y: H - bh, width: Math.max(bw - 1, 1), height: bh, fill: 'var(--accent)' });
    const t = svg('title');
    t.textContent = `[${edges[i]?.toFixed(4)}, ${edges[i + 1]?.toFixed(4)}] ${unit}: ${c}`;
    r.append(t);
    s.append(r);
  });
  const lo = svg('text', { x: 0, y: H + 11, 'font-size': 9, fill: 'currentColor' });
  lo.textContent = `${edges[0]?.toFixed(3)}`;
  const hi = svg('text', { x: W, y: H + 11, 'font-size': 9, fill: 'currentColor', 'text-anchor': 'end' });
  hi.textContent = `${edges[edges.length - 1]?.toFixed(3)} ${unit}`;
  s.append(lo, hi);
  const q = (x) => (x === null || x === undefined ? '–' : Number(x).toFixed(3));
  box.append(h('div', { class: 'muted' }, `${title} (n=${dist.count}): p05 ${q(dist.p05)} · p50 ${q(dist.p50)} · p95 ${q(dist.p95)} ${unit}`), s);
  return box;
}

export function mountSweeps(root, { bus, actions }) {
  const body = panel(root, 'Sweeps');
  const scenarioSel = h('select', { id: 'sweep-scenario' });
  const runs = h('input', { type: 'number', id: 'sweep-runs', value: 20, min: 1, step: 1, title: 'number of runs (seeds seed .. seed+runs-1)' });
  const seed = h('input', { type: 'number', id: 'sweep-seed', value: 0, min: 0, step: 1, title: 'first seed' });
  const duration = h('input', { type: 'number', id: 'sweep-duration', value: 20, min: 1, max: 600, step: 1, title: 'sim seconds per run' });
  const events = h('select', { id: 'sweep-events' },
    h('option', { value: 'random' }, 'random events'),
    h('option', { value: 'none' }, 'no events'),
    h('option', { value: 'whiteboard_fig6' }, 'timeline whiteboard_fig6'),
    h('option', { value: 'mannequin_fig7' }, 'timeline mannequin_fig7'));
  const rate = h('input', { type: 'number', id: 'sweep-rate', value: 0.5, min: 0.01, max: 10, step: 0.1, title: 'random events per simulated second (empty: the generator\'s mix)' });
  const keep = h('input', { type: 'number', id: 'sweep-keep', value: 3, min: 0, max: 20, step: 1, title: 'worst runs per statistic kept with their traces' });
  const start = h('button', { class: 'primary', id: 'sweep-start' }, 'start sweep');
  const list = h('div', { id: 'sweep-list' });
  const detail = h('div', { id: 'sweep-detail' });
  body.append(
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'scenario'), scenarioSel, h('label', { class: 'muted' }, 'runs'), runs, h('label', { class: 'muted' }, 'seed'), seed),
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'dur [s]'), duration, events, h('label', { class: 'muted' }, 'rate/s'), rate),
    h('div', { class: 'row' }, h('label', { class: 'muted' }, 'keep worst'), keep, h('span', { style: { flex: 1 } }), start),
    list, detail,
  );
  bus.on('scenarios', (l) => {
    const cur = scenarioSel.value || bus.get('scenario')?.name;
    scenarioSel.replaceChildren(...(l ?? []).map((s) => h('option', { value: s.name }, s.name)));
    if (cur) scenarioSel.value = cur;
  });

  let selected = null;
  const sweeps = new Map();
  start.onclick = () => guarded('sweep', async () => {
    const req = {
      scenario: scenarioSel.value || bus.get('scenario')?.name,
      runs: Number(runs.value),
      seed: Number(seed.value),
      duration_s: Number(duration.value),
      keep_worst: Number(keep.value),
    };
    if (events.value === 'random') req.random_events = rate.value ? { rate_per_s: Number(rate.value) } : {};
    else if (events.value !== 'none') req.events = events.value;
    start.disabled = true;
    try {
      const res = await actions.startSweep(req);
      notify(`sweep ${res.id} started`, { level: 'info' });
      selected = res.id;
      await refresh();
    } finally {
      start.disabled = false;
    }
  });

  function renderDetail(v) {
    if (!v) {
      detail.replaceChildren();
      return;
    }
    const a = v.aggregate ?? {};
    const p = v.progress ?? {};
    const frac = p.total ? p.done / p.total : 0;
    const eta = p.eta_s === null || p.eta_s === undefined ? '?' : `${p.eta_s.toFixed(0)} s`;
    const worst = Object.entries(v.worst_runs ?? {});
    const why = (seedNo) => Object.entries(a.worst ?? {}).filter(([, seeds]) => seeds.includes(Number(seedNo))).map(([k]) => k).join(', ');
    detail.replaceChildren(
      h('div', { class: 'row', dataset: { sweep: v.id, status: v.status } },
        h('span', { class: 'mono' }, v.id), h('span', { class: `st-${v.status}` }, v.status),
        h('div', { class: 'progress', style: { flex: 1 } }, h('div', { style: { width: `${(frac * 100).toFixed(0)}%` } })),
        h('span', { class: 'mono', id: 'sweep-progress' }, `${p.done}/${p.total} · ${(p.runs_per_s ?? 0).toFixed(2)} runs/s · ETA ${eta}`)),
      h('div', { class: 'mono', id: 'sweep-verdicts' },
        `satisfied ${a.verdicts?.satisfied ?? 0} · violated ${a.verdicts?.violated ?? 0} · deadlock ${a.verdicts?.deadlock ?? 0} · deadline misses ${a.deadline_misses?.total ?? 0} (${a.deadline_misses?.runs_with ?? 0} runs) · QP failures ${a.qp_failures?.total ?? 0}`),
      histogram('min safety margin', a.min_safety_margin_m, 'm'),
      histogram('reach time', a.reach_time_s, 's'),
      h('table', { class: 'grid' },
        h('thead', {}, h('tr', {}, ...['seed', 'worst by', ''].map((t) => h('th', {}, t)))),
        h('tbody', { id: 'sweep-worst' }, ...worst.map(([s, runId]) => h('tr', { dataset: { seed: s, run: runId } },
          h('td', { class: 'mono' }, s), h('td', {}, why(s)),
          h('td', {}, h('button', { class: 'open-replay', title: 'open this run in the plots, 3D and automaton views', onclick: () => actions.openReplay(runId) }, '▶ replay'))))),
        ),
      v.error ? h('div', { class: 'notice error' }, `${v.error.code}: ${v.error.message}`) : '',
    );
  }

  async function refresh() {
    const l = await actions.listSweeps().catch(() => null);
    if (!l) return;
    list.replaceChildren(...l.slice(0, 10).map((s) => h('div', { class: 'row', dataset: { sweep: s.id, status: s.status } },
      h('button', { class: 'mono', title: 'show its statistics', onclick: () => { selected = s.id; refresh(); } }, s.id),
      h('span', {}, `${s.scenario} · ${s.runs} runs × ${s.duration_s} s`), h('span', { class: `st-${s.status}` }, s.status),
      h('button', { title: 'cancel and delete', onclick: () => guarded('delete sweep', async () => { await actions.deleteSweep(s.id); if (selected === s.id) selected = null; refresh(); }) }, '×'))));
    if (!l.length) list.append(h('div', { class: 'muted' }, 'no sweeps yet'));
    for (const s of l) sweeps.set(s.id, s);
    if (!selected && l.length) selected = l[0].id;
    renderDetail(selected ? await actions.getSweep(selected).catch(() => null) : null);
  }
  let timer = null;
  async function poll() {
    await refresh();
    const active = [...sweeps.values()].some((s) => !['done', 'failed'].includes(s.status));
    timer = setTimeout(poll, active ? POLL_MS : 4000);
  }
  poll();
  return { refresh, sweeps, stop: () => clearTimeout(timer) };
}
