// DOT text for an automaton in the shape of the server's AutomatonJson (aps, initial, states
// with accepting flags, edges with labels): no edge labels (they would make dot take minutes on
// dense automata; guards are shown on hover and for the current state instead), ids `q{n}` on
// states and `e{i}` on edges so the SVG can be highlighted by class toggling.
// Owns the text only; must not lay out or render.

export function automatonDot(aut) {
  const dense = aut.edges.length > 150;
  const lines = [
    'digraph A {',
    // The speed knobs (mclimit, nslimit, searchsize) keep dot in seconds on 500+ edges.
    `graph [rankdir=LR, bgcolor="transparent", nodesep=0.2, ranksep=${dense ? 0.5 : 0.35}, pad=0.1${dense ? ', mclimit=0.1, nslimit=1, nslimit1=1, searchsize=10' : ''}];`,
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
