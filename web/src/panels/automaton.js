// Automaton panel: the Büchi automaton laid out once per spec (Graphviz WASM in a worker, no
// edge labels), then highlighted by toggling classes only: current state, planned prefix and
// accepting cycle, out-edges of the current state with their guards. Accepting states are
// double circles; states the robot cannot win from under every σ_u (the realizability game,
// issue 12) are drawn as losing, once per layout. For an unrealizable live spec, "play
// counter-strategy" restarts the session with the environment's winning strategy scheduled
// (POST /api/session/counter-strategy), so the violation plays out on screen. Below it, a
// strip of automaton state and active behaviour over sim time, sharing the plots' time window.
// Never lays out per frame.

import { automatonDot, layoutEngine } from '../automaton-dot.js';
import { h, panel, notify } from '../ui.js';

const STRIP_SEGMENTS = 4000;
const BEHAVIOUR_COLORS = ['#3ecf8e', '#4fb3ff', '#f5b14c', '#c08cff', '#ff5d5d', '#35d0e6', '#e0af68', '#9ece6a', '#f7768e'];

export function mountAutomaton(root, { bus, timebase, actions }) {
  const fitBtn = h('button', { title: 'fit the graph to the panel' }, 'fit');
  // View a HOA v1 file (e.g. Spot's output) through the server's reader; the live session's
  // highlight pauses until "live" brings its automaton back.
  const fileInput = h('input', { type: 'file', id: 'aut-hoa-file', accept: '.hoa,.txt,text/plain', style: { display: 'none' } });
  const openBtn = h('button', { id: 'aut-open', title: 'view a HOA v1 automaton file (read by the server)' }, 'open HOA…');
  const liveBtn = h('button', { id: 'aut-live', title: 'back to the live session\'s automaton', style: { display: 'none' } }, 'live');
  const focusBtn = h('button', { title: 'dim everything but the current state, its successors and the plan (for dense automata)' }, 'focus');
  const counterBtn = h('button', { id: 'aut-counter', title: 'restart the session with the environment\'s winning strategy (the spec is unrealizable): watch the violation', style: { display: 'none' } }, 'play counter-strategy');
  const info = h('span', { class: 'muted mono', id: 'aut-info' }, '');
  const body = panel(root, 'Automaton', [info, counterBtn, liveBtn, openBtn, fileInput, focusBtn, fitBtn]);
  const graph = h('div', { class: 'graph', id: 'aut-graph' }, h('div', { class: 'busy' }, 'no automaton yet'));
  const tooltip = h('div', { class: 'tooltip', style: { display: 'none' } });
  graph.append(tooltip);
  const legend = h('div', { class: 'legend' },
    h('span', {}, h('i', { style: { background: 'var(--cur)', height: '9px', width: '9px', borderRadius: '50%' } }), 'current'),
    h('span', {}, h('i', { style: { background: 'var(--warn)' } }), 'planned prefix'),
    h('span', {}, h('i', { style: { background: 'var(--cycle)' } }), 'accepting cycle'),
    h('span', {}, '◎ accepting'),
    h('span', { id: 'aut-losing-legend', title: 'the robot cannot win from these states under every σ_u (realizability game)' }, h('i', { style: { background: 'var(--bad)' } }), 'losing'),
    h('span', { id: 'aut-offplan', class: 'mono', style: { display: 'none', color: 'var(--warn)' }, title: 'the planner follows a bounded-synthesis (counting) strategy: the plan drawn is Algorithm 1\'s, and on this tick the strategy runs another behaviour than its next edge' }, ''),
    h('span', { id: 'aut-now', class: 'mono', style: { marginLeft: 'auto', color: 'var(--text)' } }, ''));
  const strip = h('canvas', { class: 'strip', id: 'aut-strip' });
  body.append(graph, legend, strip);
  const nowEl = legend.querySelector('#aut-now');
  const offPlanEl = legend.querySelector('#aut-offplan');

  const worker = new Worker(new URL('../layout-worker.js', import.meta.url), { type: 'module' });
  let jobId = 0;
  const st = {
    aut: null, svg: null, nodes: new Map(), edges: [], outEdges: new Map(), pairEdges: new Map(),
    cur: null, planKey: '', marked: new Set(), layoutMs: null, layouts: 0, highlightUpdates: 0,
  };

  worker.onmessage = (ev) => {
    const { id, svg, ms, error } = ev.data;
    if (id !== jobId) return; // a newer automaton replaced this one
    if (error) {
      graph.querySelector('.busy')?.replaceChildren(`layout failed: ${error}`);
      notify(`automaton layout failed: ${error}`, { key: 'layout' });
      return;
    }
    st.layoutMs = ms;
    st.layouts++;
    // Keep a few finished layouts: going back to an automaton (live ↔ a HOA file, a replay)
    // costs no second layout.
    layoutCache.set(st.key, { svg, ms });
    while (layoutCache.size > 4) layoutCache.delete(layoutCache.keys().next().value);
    install(svg);
  };
  const layoutCache = new Map();

  function show(aut) {
    if (!aut || !Array.isArray(aut.states) || !Array.isArray(aut.edges)) return;
    const key = autKey(aut);
    if (st.aut && st.key === key) return; // same automaton: keep the layout
    st.key = key;
    st.aut = aut;
    st.cur = null;
    st.planKey = '';
    info.textContent = `${aut.states.length} states · ${aut.edges.length} edges · laying out…`;
    graph.querySelector('.stage')?.remove();
    st.svg = null;
    let busy = graph.querySelector('.busy');
    if (!busy) graph.append((busy = h('div', { class: 'busy' })));
    const cached = layoutCache.get(key);
    if (cached) {
      ++jobId; // a layout still running for another automaton is stale now
      st.layoutMs = cached.ms;
      install(cached.svg);
      return;
    }
    busy.textContent = `laying out ${aut.states.length} states / ${aut.edges.length} edges…`;
    worker.postMessage({ id: ++jobId, dot: automatonDot(aut), engine: layoutEngine(aut) });
  }

  function install(svgText) {
    const doc = new DOMParser().parseFromString(svgText, 'image/svg+xml');
    const svg = document.importNode(doc.documentElement, true);
    svg.querySelectorAll('title').forEach((t) => t.remove()); // our own tooltip instead
    svg.querySelectorAll('a').forEach((a) => a.replaceWith(...a.childNodes));
    svg.querySelector('polygon[fill="white"], g.graph > polygon')?.remove();
    graph.querySelector('.busy')?.remove();
    graph.querySelector('.stage')?.remove();
    // Two layers: the laid-out SVG, painted once, and an overlay holding copies of the few
    // highlighted elements. A state change repaints only the overlay; re-styling elements of
    // the 574-element base SVG cost 25-55 ms per change in software raster (measured).
    svg.classList.add('base');
    const overlay = svg.cloneNode(false);
    overlay.setAttribute('class', 'ov');
    const ovRoot = document.createElementNS('http://www.w3.org/2000/svg', 'g');
    ovRoot.setAttribute('transform', svg.querySelector('g.graph')?.getAttribute('transform') ?? '');
    overlay.append(ovRoot);
    const stage = h('div', { class: 'stage' }, svg, overlay);
    graph.prepend(stage);
    st.svg = svg;
    st.stage = stage;
    st.ov = ovRoot;
    svg.classList.toggle('focus', focus ?? st.aut.edges.length > 300);
    focusBtn.classList.toggle('on', svg.classList.contains('focus'));
    st.nodes.clear();
    st.outEdges.clear();
    st.pairEdges.clear();
    st.edges = st.aut.edges.map((e, i) => {
      const el = svg.getElementById ? svg.getElementById(`e${i}`) : svg.querySelector(`#e${i}`);
      if (!st.outEdges.has(e.src)) st.outEdges.set(e.src, []);
      st.outEdges.get(e.src).push(i);
      const k = `${e.src}>${e.dst}`;
      if (!st.pairEdges.has(k)) st.pairEdges.set(k, []);
      st.pairEdges.get(k).push(i);
      if (el) el.dataset.edge = i;
      return el;
    });
    for (const s of st.aut.states) {
      const el = svg.querySelector(`#q${s.id}`);
      if (el) {
        el.dataset.state = s.id;
        st.nodes.set(s.id, el);
      }
    }
    st.labels = document.createElementNS('http://www.w3.org/2000/svg', 'g');
    st.labels.setAttribute('class', 'elabels');
    info.textContent = `${st.file ? `${st.file.length > 16 ? `${st.file.slice(0, 15)}…` : st.file}: ` : ''}${st.aut.states.length} q · ${st.aut.edges.length} e`;
    info.title = `${st.aut.states.length} states, ${st.aut.edges.length} edges, laid out once by Graphviz ${layoutEngine(st.aut)} in ${st.layoutMs.toFixed(0)} ms`;
    st.marked.clear();
    markLosing();
    fit();
    const f = bus.get('frame');
    if (f) highlight(f.state, f.plan, true);
  }

  // --- losing states: marked on the base SVG once per layout (they change with the spec only) --
  let losing = []; // the live spec's losing states, of the automaton with key `losingKey`
  let losingKey = null;
  function markLosing() {
    if (!st.svg) return;
    const mark = st.file || st.key !== losingKey ? new Set() : new Set(losing);
    for (const [id, el] of st.nodes) el.classList.toggle('losing', mark.has(id));
    st.losing = [...mark].filter((id) => st.nodes.has(id)).sort((a, b) => a - b);
  }
  bus.on('scenario', (sc) => {
    const g = sc?.realizability;
    losing = g?.losingStates ?? [];
    losingKey = sc?.automaton ? autKey(sc.automaton) : null;
    counterBtn.style.display = g?.counter ? '' : 'none';
    markLosing();
  });
  counterBtn.onclick = async () => {
    if (!actions?.playCounterStrategy) return;
    counterBtn.disabled = true;
    try {
      const r = await actions.playCounterStrategy(60);
      st.counterPlays = (st.counterPlays ?? 0) + 1;
      const notes = r?.notes?.length ? ` (${r.notes.join('; ')})` : '';
      // A feedback counter-strategy (live) has no events: the session's adversary answers
      // the robot's moves every planner tick.
      const what = r?.live
        ? `session restarted; it needs feedback: the live adversary answers the robot's moves every planner tick (${r?.horizon_s ?? '?'} s)`
        : `session restarted with ${r?.events ?? '?'} events over ${r?.horizon_s ?? '?'} s; ${r?.open_loop ? 'it defeats any robot' : 'it may need feedback the timeline cannot give'}`;
      notify(`counter-strategy: ${what}${notes}`, { level: 'info', key: 'counter' });
    } catch (err) {
      notify(`counter-strategy not played: ${err.message}`, { key: 'counter' });
    } finally {
      counterBtn.disabled = false;
    }
  };

  // --- highlighting: the overlay gets class-marked copies of the few elements that change ------
  function highlight(cur, plan, force = false) {
    if (!st.svg) return;
    const planKey = plan ? `${(plan.prefix ?? []).join(',')}|${(plan.cycle ?? []).join(',')}` : '';
    if (!force && cur === st.cur && planKey === st.planKey) return;
    st.highlightUpdates++;
    const want = new Map(); // element → class set
    const add = (el, c) => {
      if (!el) return;
      if (!want.has(el)) want.set(el, new Set());
      want.get(el).add(c);
    };
    if (plan) {
      const prefix = plan.prefix ?? [];
      const cycle = plan.cycle ?? [];
      const pathEdges = (seq, cls, close) => {
        for (let i = 0; i + 1 < seq.length + (close ? 1 : 0); i++) {
          const a = seq[i];
          const b = seq[(i + 1) % seq.length];
          for (const ei of st.pairEdges.get(`${a}>${b}`) ?? []) add(st.edges[ei], cls);
        }
        for (const s of seq) add(st.nodes.get(s), cls);
      };
      pathEdges(prefix.length && cycle.length ? [...prefix, cycle[0]] : prefix, 'prefix', false);
      pathEdges(cycle, 'cycle', true);
    }
    if (cur !== null && cur !== undefined) {
      add(st.nodes.get(cur), 'cur');
      for (const ei of st.outEdges.get(cur) ?? []) {
        add(st.edges[ei], 'out');
        add(st.nodes.get(st.aut.edges[ei].dst), 'near');
      }
    }
    // Edges first, nodes on top, then the guard labels.
    const copies = [];
    for (const kind of ['edge', 'node']) {
      for (const [el, cls] of want) {
        if (!el.classList.contains(kind)) continue;
        const c = el.cloneNode(true);
        c.removeAttribute('id');
        c.setAttribute('class', `${kind} ${[...cls].join(' ')}`);
        copies.push(c);
      }
    }
    if (cur !== st.cur || force) labelOutEdges(cur);
    st.ov.replaceChildren(...copies, st.labels);
    st.marked = new Set(want.keys());
    st.cur = cur;
    st.planKey = planKey;
  }

  function labelOutEdges(cur) {
    st.labels.replaceChildren();
    const outs = st.outEdges.get(cur) ?? [];
    if (outs.length > 5) return; // too many to read; hover shows them
    for (const ei of outs) {
      const path = st.edges[ei]?.querySelector('path');
      if (!path) continue;
      const len = path.getTotalLength();
      const p = path.getPointAtLength(len * 0.55);
      const t = document.createElementNS('http://www.w3.org/2000/svg', 'text');
      t.setAttribute('x', p.x);
      t.setAttribute('y', p.y - 3);
      t.setAttribute('class', 'elabel');
      t.setAttribute('text-anchor', 'middle');
      t.textContent = shorten(st.aut.edges[ei].label);
      st.labels.append(t);
    }
  }

  // --- pan / zoom / hover ------------------------------------------------------------------------
  const view = { s: 1, x: 0, y: 0 };
  const applyView = () => {
    if (st.stage) st.stage.style.transform = `translate(${view.x}px, ${view.y}px) scale(${view.s})`;
  };
  function fit() {
    if (!st.svg) return;
    const w = st.svg.width.baseVal.value || 100;
    const hh = st.svg.height.baseVal.value || 100;
    const gw = graph.clientWidth;
    const gh = graph.clientHeight;
    view.s = Math.min(gw / w, gh / hh, 1.6);
    view.x = (gw - w * view.s) / 2;
    view.y = (gh - hh * view.s) / 2;
    applyView();
  }
  fitBtn.onclick = fit;
  let focus = null; // null = automatic (on for dense automata)
  focusBtn.onclick = () => {
    if (!st.svg) return;
    focus = !st.svg.classList.contains('focus');
    st.svg.classList.toggle('focus', focus);
    focusBtn.classList.toggle('on', focus);
  };
  new ResizeObserver(() => fit()).observe(graph);
  graph.addEventListener('wheel', (e) => {
    e.preventDefault();
    const r = graph.getBoundingClientRect();
    const mx = e.clientX - r.left;
    const my = e.clientY - r.top;
    const k = Math.exp(-e.deltaY * 0.0015);
    view.x = mx - (mx - view.x) * k;
    view.y = my - (my - view.y) * k;
    view.s *= k;
    applyView();
  }, { passive: false });
  let drag = null;
  graph.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX - view.x, y: e.clientY - view.y };
    graph.setPointerCapture(e.pointerId);
  });
  graph.addEventListener('pointermove', (e) => {
    if (drag) {
      view.x = e.clientX - drag.x;
      view.y = e.clientY - drag.y;
      applyView();
      return;
    }
    const r = graph.getBoundingClientRect();
    const edgeEl = e.target.closest?.('g.edge');
    const nodeEl = e.target.closest?.('g.node');
    let text = '';
    if (edgeEl?.dataset.edge !== undefined) {
      const ed = st.aut.edges[Number(edgeEl.dataset.edge)];
      text = `${ed.src} → ${ed.dst}\n${ed.label}`;
    } else if (nodeEl?.dataset.state !== undefined) {
      const id = Number(nodeEl.dataset.state);
      const s = st.aut.states[id];
      text = `state ${id}${s?.accepting ? ' (accepting)' : ''}${id === st.aut.initial ? ' (initial)' : ''}\n${(st.outEdges.get(id) ?? []).length} out-edges`;
    }
    tooltip.style.display = text ? 'block' : 'none';
    if (text) {
      tooltip.textContent = text;
      tooltip.style.left = `${Math.min(e.clientX - r.left + 12, r.width - 200)}px`;
      tooltip.style.top = `${e.clientY - r.top + 12}px`;
    }
  });
  graph.addEventListener('pointerup', () => (drag = null));
  graph.addEventListener('pointerleave', () => (tooltip.style.display = 'none'));

  // --- state / behaviour strip -----------------------------------------------------------------
  const segs = []; // {t, state, behaviour}
  let stripVersion = 0;
  let drawnKey = '';
  const colorOf = new Map();
  const behaviourColor = (b) => {
    if (!colorOf.has(b)) colorOf.set(b, BEHAVIOUR_COLORS[colorOf.size % BEHAVIOUR_COLORS.length]);
    return colorOf.get(b);
  };
  function record(f) {
    const last = segs[segs.length - 1];
    if (!Number.isFinite(f.t_s)) return;
    if (last && f.t_s < last.t - 1e-9) segs.length = 0;
    if (!last || last.state !== f.state || last.behaviour !== f.behaviour) {
      segs.push({ t: f.t_s, state: f.state, behaviour: f.behaviour ?? '' });
      if (segs.length > STRIP_SEGMENTS) segs.splice(0, segs.length - STRIP_SEGMENTS);
      stripVersion++;
    }
    st.lastT = f.t_s;
  }
  function drawStrip() {
    const [t0, t1] = timebase.range;
    const key = `${stripVersion}:${t0.toFixed(3)}:${t1.toFixed(3)}:${strip.clientWidth}:${(st.lastT ?? 0).toFixed(2)}`;
    if (key === drawnKey) return;
    drawnKey = key;
    const dpr = window.devicePixelRatio || 1;
    const W = strip.clientWidth;
    const H = strip.clientHeight;
    if (strip.width !== Math.round(W * dpr)) strip.width = Math.round(W * dpr);
    if (strip.height !== Math.round(H * dpr)) strip.height = Math.round(H * dpr);
    const ctx = strip.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    const left = 44;
    const x = (t) => left + ((t - t0) / Math.max(1e-6, t1 - t0)) * (W - left - 6);
    ctx.font = '10px monospace';
    ctx.fillStyle = '#8591a0';
    ctx.fillText('state', 4, 16);
    ctx.fillText('behav.', 4, 40);
    const rowH = 20;
    const accepting = (s) => st.aut?.states?.[s]?.accepting;
    for (let i = 0; i < segs.length; i++) {
      const s = segs[i];
      const end = i + 1 < segs.length ? segs[i + 1].t : Math.max(st.lastT ?? s.t, s.t);
      if (end < t0 || s.t > t1) continue;
      const xa = Math.max(left, x(s.t));
      const xb = Math.min(W - 6, x(end));
      if (xb - xa < 0.5) continue;
      ctx.fillStyle = accepting(s.state) ? '#2b2146' : i % 2 ? '#1c2530' : '#222d3a';
      ctx.fillRect(xa, 4, xb - xa, rowH);
      ctx.fillStyle = behaviourColor(s.behaviour);
      ctx.globalAlpha = 0.75;
      ctx.fillRect(xa, 28, xb - xa, rowH);
      ctx.globalAlpha = 1;
      ctx.fillStyle = '#e6edf5';
      if (xb - xa > 14) ctx.fillText(String(s.state ?? '?'), xa + 2, 18);
      ctx.fillStyle = '#0d1014';
      if (xb - xa > 40) ctx.fillText(String(s.behaviour).slice(0, Math.floor((xb - xa) / 6)), xa + 2, 42);
    }
    if (cursorT != null && cursorT >= t0 && cursorT <= t1) {
      const cx = x(cursorT);
      ctx.strokeStyle = '#e6edf5';
      ctx.beginPath();
      ctx.moveTo(cx, 2);
      ctx.lineTo(cx, H - 2);
      ctx.stroke();
      let k = segs.length - 1;
      while (k > 0 && segs[k].t > cursorT) k--;
      const sg = segs[k];
      if (sg) {
        const label = `q${sg.state} ${sg.behaviour}`;
        ctx.font = '10px monospace';
        const w = ctx.measureText(label).width + 6;
        const lx = Math.min(cx + 4, W - w - 2);
        ctx.fillStyle = '#000c';
        ctx.fillRect(lx, H - 14, w, 12);
        ctx.fillStyle = '#e6edf5';
        ctx.fillText(label, lx + 3, H - 4);
      }
    }
  }
  // The plots' cursor, shared: a line on the strip and the state / behaviour at that time.
  let cursorT = null;
  bus.on('cursor', (t) => {
    cursorT = t;
    drawnKey = '';
    drawStrip();
  });
  setInterval(drawStrip, 100);

  // File view: a HOA file's automaton on screen instead of the live one.
  let liveAut = null;
  st.file = null;
  bus.on('automaton', (a) => {
    liveAut = a;
    if (!st.file) show(a);
  });
  openBtn.onclick = () => fileInput.click();
  fileInput.onchange = async () => {
    const file = fileInput.files?.[0];
    fileInput.value = '';
    if (!file || !actions?.automatonFromHoa) return;
    try {
      const aut = await actions.automatonFromHoa(await file.text());
      st.file = file.name;
      st.fileError = null;
      liveBtn.style.display = '';
      show(aut);
      // Over the live scenario's propositions the server also analysed it (the one pipeline).
      const verdict = aut.realizability ? `; ${aut.realizability.verdict}${aut.assumption1?.assumption1 === false ? ', Assumption 1 fails' : ''}` : '';
      notify(`${file.name}: ${aut.states.length} states, ${aut.edges.length} edges${verdict} (view only; the live highlight pauses)`, { level: 'info', key: 'hoa' });
    } catch (err) {
      const d = Array.isArray(err.details) ? err.details[0] : null;
      st.fileError = { message: err.message, line: d?.line, column: d?.column, status: err.status };
      notify(`${file.name}: not a readable HOA automaton${d?.line ? ` (line ${d.line}, column ${d.column})` : ''}: ${err.message}`, { key: 'hoa' });
    }
  };
  liveBtn.onclick = () => {
    st.file = null;
    liveBtn.style.display = 'none';
    if (liveAut) show(liveAut);
  };
  bus.on('frame', (f) => {
    record(f);
    if (!st.file) highlight(f.state, f.plan);
    const txt = `q${f.state ?? '—'} · ${f.behaviour ?? '—'}`;
    if (nowEl.textContent !== txt) nowEl.textContent = txt;
    const off = !st.file && (f.flags ?? []).includes('off_plan');
    const offTxt = off ? `off plan: the strategy runs ${f.behaviour ?? 'idle'}` : '';
    if (offPlanEl.textContent !== offTxt) {
      offPlanEl.textContent = offTxt;
      offPlanEl.style.display = off ? '' : 'none';
      st.offPlanTicks = (st.offPlanTicks ?? 0) + (off ? 1 : 0);
    }
  });
  bus.on('reset', () => {
    segs.length = 0;
    stripVersion++;
  });

  return { st, show, segs, fit, highlight };
}

function autKey(aut) {
  return `${aut.states.length}/${aut.edges.length}/${aut.edges.map((e) => `${e.src}>${e.dst}:${e.label}`).join(';')}`;
}

function shorten(label) {
  const s = String(label ?? '');
  return s.length > 30 ? `${s.slice(0, 28)}…` : s;
}
