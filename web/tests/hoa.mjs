// Test-only: a small HOA v1 reader (state-based acceptance, explicit labels) producing the
// server's AutomatonJson shape, used to load the authors' 64-state automaton into the page
// when the server offers no HOA endpoint. Not an oracle for the Rust reader.

export function hoaToJson(text) {
  const head = text.slice(0, text.indexOf('--BODY--'));
  const body = text.slice(text.indexOf('--BODY--') + 8, text.indexOf('--END--') >= 0 ? text.indexOf('--END--') : undefined);
  const apLine = head.match(/^AP:\s*(\d+)(.*)$/m);
  const aps = [...(apLine?.[2] ?? '').matchAll(/"([^"]*)"/g)].map((m) => m[1]);
  const initial = Number(head.match(/^Start:\s*(\d+)/m)?.[1] ?? 0);
  const states = [];
  const edges = [];
  let cur = null;
  const bodyNoComments = body.replace(/\/\*[\s\S]*?\*\//g, '');
  for (const raw of bodyNoComments.split('\n')) {
    const line = raw.trim();
    if (!line) continue;
    const st = line.match(/^State:\s*(\d+)(?:\s+"[^"]*")?\s*(\{[^}]*\})?/);
    if (st) {
      cur = Number(st[1]);
      states[cur] = { id: cur, accepting: !!st[2] };
      continue;
    }
    const ed = line.match(/^\[([^\]]*)\]\s*(\d+)/);
    if (ed && cur !== null) {
      const label = ed[1].replace(/\d+/g, (d) => aps[Number(d)] ?? d).replace(/&/g, ' & ').replace(/\|/g, ' | ').replace(/\s+/g, ' ').trim();
      edges.push({ src: cur, dst: Number(ed[2]), label, cubes: [] });
    }
  }
  for (let i = 0; i < states.length; i++) states[i] ??= { id: i, accepting: false };
  return { aps, initial, deterministic: false, states, edges };
}
