// DOT text for an automaton in the shape of the server's AutomatonJson (aps, initial, states
// with accepting flags, edges with labels): no edge labels (they would make dot take minutes on
// dense automata; guards are shown on hover and for the current state instead), ids `q{n}` on
// states and `e{i}` on edges so the SVG can be highlighted by class toggling.
// Owns the text only; must not lay out or render.

/** Engine for an automaton: dot's ranks read well up to ~150 edges; beyond, dot's picture of a
 * 64-state / 510-edge automaton is 2500 × 5900 pt (unreadable in a panel) while neato's is
 * 440 × 470 pt in a fifth of the time, so dense automata get neato plus the focus view. */
export function layoutEngine(aut) {
  return aut.edges.length > 150 ? 'neato' : 'dot';
}

export function automatonDot(aut) {
  const dense = layoutEngine(aut) === 'neato';
  const lines = [
    'digraph A {',
    dense
      ? 'graph [bgcolor="transparent", overlap=false, sep="+6", pad=0.1, splines=false];'
      : 'graph [rankdir=LR, bgcolor="transparent", nodesep=0.2, ranksep=0.35, pad=0.1];',
    'node [shape=circle, fontname="monospace", fontsize=10, width=0.34, height=0.34, fixedsize=true];',
    'edge [arrowsize=0.55, penwidth=1];',
    'init [id="init", shape=point, width=0.06, label=""];',
    `init -> q${aut.initial} [id="einit"];`,
  ];
  for (const s of aut.states) {
    lines.push(`q${s.id} [id="q${s.id}", label="${s.id}"${s.accepting ? ', shape=doublecircle, width=0.3, height=0.3' : ''}];`);
  }
  aut.edges.forEach((e, i) => {
    lines.push(`q${e.src} -> q${e.dst} [id="e${i}", tooltip="${escape(e.label)}"];`);
  });
  lines.push('}');
  return lines.join('\n');
}

function escape(s) {
  return String(s ?? '').replace(/\\/g, '\\\\').replace(/"/g, '\\"').replace(/\n/g, ' ');
}
