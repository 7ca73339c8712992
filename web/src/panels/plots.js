// Plots panel: safety CBF values, CLF V, STL barrier, QP time, TCP speed and contact (force,
// the tool's normal force, penetration) against sim time.
// Owns the uPlot charts, their synced x-zoom, the cursor readout and CSV export of the visible
// range. Reads only the shared History and TimeBase; never decides what the channels contain.

import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { h, panel, download, fmt } from '../ui.js';
import { clampRange } from '../plot-range.js';

const COLORS = ['#3ecf8e', '#4fb3ff', '#f5b14c', '#ff5d5d', '#c08cff', '#35d0e6', '#e0af68', '#9ece6a'];
const REDRAW_MS = 66; // 15 Hz: smooth enough for scrolling plots, cheap in software raster

/** What to plot: each chart names its channels (a prefix ending in ':' takes every match). */
const CHARTS = [
  // A far-away keep-out sphere has h ~ 1e4 m²; what matters is near 0, so the axis stops at
  // yMax (the readout still shows every value).
  { id: 'cbf', title: 'safety CBF h(x)', channels: 'cbf:', zero: true, yMax: 0.3 },
  { id: 'clf', title: 'CLF V(x)', channels: ['clf_v'] },
  { id: 'stl', title: 'STL barrier b(x,t)  ┆ deadline', channels: ['stl_b'], zero: true, deadlines: true },
  { id: 'qp', title: 'QP time [µs] (max/frame)', channels: ['qp_us'], budget: 1000 },
  { id: 'speed', title: 'TCP speed [m/s]', channels: ['speed_mps', 'ref_speed_mps'] },
  // What the solids push back with: the total, the tool's normal force (a wipe's press) and
  // the deepest penetration (mm; a push must not drive the tool more than a few mm in).
  { id: 'contact', title: 'contact [N] ┆ depth [mm]', channels: ['contact_n', 'contact_tool_n', 'contact_pen_mm'], zero: true },
];

export function mountPlots(root, { bus, history, timebase }) {
  const winSel = h('select', { title: 'sliding window' }, ...[5, 10, 20, 30, 60].map((s) => h('option', { value: s, selected: s === timebase.window_s }, `${s} s`)));
  const pauseBtn = h('button', { title: 'freeze the view (the data keeps buffering) — P' }, 'pause view');
  const csvBtn = h('button', { title: 'CSV of the visible range' }, 'CSV');
  const body = panel(root, 'Plots', [h('span', { class: 'badge live', id: 'view-mode' }, 'live'), winSel, pauseBtn, csvBtn]);
  const badge = root.querySelector('#view-mode');

  winSel.onchange = () => timebase.setWindow(Number(winSel.value));
  pauseBtn.onclick = () => timebase.toggle();
  csvBtn.onclick = () => {
    const [t0, t1] = timebase.range;
    download(`rtlplan_${t0.toFixed(1)}-${t1.toFixed(1)}s.csv`, history.csv(t0, t1), 'text/csv');
  };
  window.addEventListener('keydown', (e) => {
    if (e.key === 'p' && !['INPUT', 'TEXTAREA', 'SELECT'].includes(e.target.tagName) && !e.target.closest?.('.cm-editor')) timebase.toggle();
  });

  const charts = CHARTS.map((c) => makeChart(c));
  let cursorT = null;
  // Deadlines of the reaches seen (sim time), drawn as vertical markers on the STL chart.
  const deadlines = [];
  bus.on('frame', (f) => {
    const t = f.reach?.t_deadline_s;
    if (!Number.isFinite(t) || deadlines.some((d) => Math.abs(d.t_s - t) < 1e-3)) return;
    deadlines.push({ t_s: t, t_start_s: f.t_s - (f.reach.clock_s ?? 0) });
    if (deadlines.length > 50) deadlines.shift();
  });
  bus.on('reset', () => (deadlines.length = 0));

  function seriesNames(c) {
    if (Array.isArray(c.channels)) return c.channels;
    return [...history.channels.keys()].filter((k) => k.startsWith(c.channels)).sort();
  }

  function makeChart(def) {
    const readout = h('div', { class: 'readout' });
    const head = h('div', { class: 'phead' }, h('span', { class: 'ptitle' }, def.title), readout);
    const el = h('div', { class: 'pcanvas' });
    body.append(h('div', { class: 'plot', dataset: { chart: def.id } }, head, el));
    return { def, el, readout, u: null, names: [], bufs: [], dataVersion: -1 };
  }

  function build(ch) {
    ch.u?.destroy();
    const names = seriesNames(ch.def);
    ch.names = names;
    ch.bufs = [[], ...names.map(() => [])];
    const w = Math.max(50, ch.el.clientWidth);
    const hgt = Math.max(40, ch.el.clientHeight);
    const opts = {
      width: w,
      height: hgt,
      padding: [6, 8, 0, 0],
      legend: { show: false },
      scales: { x: { time: false }, ...(ch.def.yMax !== undefined ? { y: { range: (u, lo, hi) => clampRange(lo, hi, ch.def.yMax) } } : {}) },
      axes: [
        { stroke: '#8591a0', grid: { stroke: '#232a33', width: 1 }, ticks: { stroke: '#2b323c' }, size: 22, font: '10px monospace' },
        { stroke: '#8591a0', grid: { stroke: '#232a33', width: 1 }, ticks: { stroke: '#2b323c' }, size: 44, font: '10px monospace', values: (u, vals) => vals.map(tick) },
      ],
      cursor: {
        sync: { key: 'rtlplan-x', setSeries: false },
        drag: { x: true, y: false, setScale: false },
        points: { size: 5 },
      },
      series: [{ label: 't' }, ...names.map((n, i) => ({ label: n.replace(/^cbf:/, ''), stroke: COLORS[i % COLORS.length], width: 1.3, spanGaps: false, points: { show: false } }))],
      hooks: {
        setSelect: [(u) => {
          if (u.select.width < 3) return;
          const t0 = u.posToVal(u.select.left, 'x');
          const t1 = u.posToVal(u.select.left + u.select.width, 'x');
          u.setSelect({ left: 0, width: 0, top: 0, height: 0 }, false);
          timebase.pauseAt(t0, t1);
        }],
        setCursor: [(u) => {
          const idx = u.cursor.idx;
          cursorT = idx == null ? null : u.data[0][idx];
          bus.emit('cursor', cursorT);
          updateReadouts();
        }],
        draw: [(u) => drawGuides(u, ch.def)],
      },
    };
    ch.u = new uPlot(opts, [[], ...names.map(() => [])], ch.el);
    ch.u.over.addEventListener('dblclick', () => timebase.follow());
    ch.dataVersion = -1;
  }

  function drawGuides(u, def) {
    const ctx = u.ctx;
    const lines = [];
    if (def.zero) lines.push([0, '#ff5d5d88']);
    if (def.budget) lines.push([def.budget, '#f5b14c88']);
    for (const [y, color] of lines) {
      const sy = u.valToPos(y, 'y', true);
      if (!Number.isFinite(sy) || sy < u.bbox.top || sy > u.bbox.top + u.bbox.height) continue;
      ctx.save();
      ctx.strokeStyle = color;
      ctx.setLineDash([4, 4]);
      ctx.beginPath();
      ctx.moveTo(u.bbox.left, sy);
      ctx.lineTo(u.bbox.left + u.bbox.width, sy);
      ctx.stroke();
      ctx.restore();
    }
    if (def.deadlines) {
      for (const d of deadlines) {
        const sx = u.valToPos(d.t_s, 'x', true);
        if (!Number.isFinite(sx) || sx < u.bbox.left || sx > u.bbox.left + u.bbox.width) continue;
        ctx.save();
        ctx.strokeStyle = '#c08cffcc';
        ctx.setLineDash([3, 3]);
        ctx.beginPath();
        ctx.moveTo(sx, u.bbox.top);
        ctx.lineTo(sx, u.bbox.top + u.bbox.height);
        ctx.stroke();
        ctx.fillStyle = '#c08cff';
        ctx.font = `${Math.round(10 * (window.devicePixelRatio || 1))}px monospace`;
        ctx.fillText('t*', sx + 3, u.bbox.top + 12);
        ctx.restore();
      }
    }
  }

  function updateReadouts() {
    const t = timebase.mode === 'paused' && cursorT != null ? cursorT : cursorT ?? history.lastTime();
    for (const ch of charts) {
      if (!ch.names.length) {
        ch.readout.textContent = '';
        continue;
      }
      // Short names keep several series on the one-line header; the full text is the tooltip.
      const label = (n) => {
        const b = n.replace(/^cbf:|^contact_/, '').replace(/_mps$|_us$/, '');
        return ch.names.length > 1 && b.length > 6 ? `${b.slice(0, 5)}…` : b;
      };
      ch.readout.replaceChildren(
        h('span', { class: 'muted' }, Number.isFinite(t) ? `t=${t.toFixed(2)} ` : ''),
        ...ch.names.map((n, i) => h('span', { style: { color: COLORS[i % COLORS.length] } }, ` ${label(n)} ${fmt(history.valueAt(n, t), 3)}`)),
      );
      ch.readout.title = ch.names.map((n) => `${n.replace(/^cbf:/, '')} = ${fmt(history.valueAt(n, t), 4)}`).join('\n');
    }
  }

  const tmp = [];
  function refresh() {
    const [t0, t1] = timebase.range;
    for (const ch of charts) {
      const names = seriesNames(ch.def);
      if (!ch.u || names.join('|') !== ch.names.join('|')) build(ch);
      const key = `${history.version}:${t0}:${t1}`;
      if (key === ch.dataVersion) continue;
      ch.dataVersion = key;
      const buckets = Math.max(50, Math.floor(ch.u.bbox.width / (window.devicePixelRatio || 1)));
      const m = history.decimate(ch.names, t0, t1, buckets, tmp);
      for (let j = 0; j < ch.bufs.length; j++) {
        const b = ch.bufs[j];
        b.length = m;
        const src = tmp[j];
        for (let i = 0; i < m; i++) {
          const v = src[i];
          b[i] = Number.isNaN(v) ? null : v;
        }
      }
      ch.u.batch(() => {
        ch.u.setData(ch.bufs, false);
        ch.u.setScale('x', { min: t0, max: t1 });
      });
    }
    if (cursorT == null) updateReadouts();
  }

  let sourceKind = 'live';
  bus.on('source', (src) => {
    sourceKind = src?.kind === 'replay' ? 'replay' : 'live';
    if (timebase.mode === 'follow') badge.textContent = sourceKind;
  });
  bus.on('view', (v) => {
    badge.textContent = v.mode === 'follow' ? sourceKind : 'paused view';
    badge.className = `badge ${v.mode === 'follow' ? 'live' : 'paused'}`;
    pauseBtn.textContent = v.mode === 'follow' ? 'pause view' : 'follow';
    winSel.value = String(v.window_s);
    refresh();
  });

  const ro = new ResizeObserver(() => {
    for (const ch of charts) ch.u?.setSize({ width: Math.max(50, ch.el.clientWidth), height: Math.max(40, ch.el.clientHeight) });
  });
  ro.observe(body);

  setInterval(refresh, REDRAW_MS);
  return { charts, refresh, deadlines };
}

/** Compact tick labels that fit the 44 px axis: 1.5k, 0.25, 3e-4. */
function tick(v) {
  if (v === null || v === undefined) return '';
  const a = Math.abs(v);
  if (a === 0) return '0';
  if (a >= 1e4) return `${(v / 1000).toFixed(0)}k`;
  if (a >= 1000) return `${(v / 1000).toFixed(1)}k`;
  if (a >= 10) return v.toFixed(0);
  if (a >= 0.01) return String(Number(v.toPrecision(3)));
  return v.toExponential(0);
}
