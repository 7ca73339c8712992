// Web Worker: lays out an automaton with Graphviz (WASM) off the main thread, once per spec.
// Owns only the DOT → SVG call; the caller builds the DOT and does all highlighting.

import { Graphviz } from '@hpcc-js/wasm-graphviz';

let gv = null;
self.onmessage = async (ev) => {
  const { id, dot, engine } = ev.data;
  try {
    gv ??= await Graphviz.load();
    const t0 = performance.now();
    const svg = gv.layout(dot, 'svg', engine ?? 'dot');
    self.postMessage({ id, svg, ms: performance.now() - t0 });
  } catch (err) {
    self.postMessage({ id, error: String(err?.message ?? err) });
  }
};
