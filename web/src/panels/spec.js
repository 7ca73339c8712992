// Specification panel: the RTL formula editor (LTL highlighting, inline diagnostics from the
// server's check), the proposition table (kind, source, current value), apply (recompile and
// swap the session) and the Assumption-1 report. Owns the editor state only; the server is
// reached through `actions.checkSpec` / `actions.applySpec`.

import { EditorView, keymap, lineNumbers, highlightActiveLine } from '@codemirror/view';
import { EditorState, Compartment } from '@codemirror/state';
import { defaultKeymap, history, historyKeymap } from '@codemirror/commands';
import { linter, lintGutter, forceLinting, setDiagnostics } from '@codemirror/lint';
import { autocompletion } from '@codemirror/autocomplete';
import { ltlLanguage, ltlHighlight, propKinds, byteToChar } from '../ltl-language.js';
import { h, panel, notify, clearNotice, longText } from '../ui.js';

export function mountSpec(root, { bus, actions }) {
  const applyBtn = h('button', { class: 'primary', title: 'recompile and swap the live session (Ctrl-Enter)' }, 'apply');
  const revertBtn = h('button', { title: 'back to the running spec' }, 'revert');
  const body = panel(root, 'Specification', [revertBtn, applyBtn]);
  const editorHost = h('div', { class: 'cm-wrap', id: 'spec-editor' });
  const status = h('div', { class: 'diag ok', id: 'spec-status' }, 'waiting for the session…');
  const diagList = h('div', { id: 'spec-diags' });
  const a1 = h('div', { id: 'assumption1' });
  const tbody = h('tbody');
  const table = h('table', { class: 'grid', id: 'prop-table' },
    h('thead', {}, h('tr', {}, h('th', {}, 'proposition'), h('th', {}, 'kind'), h('th', {}, 'source'), h('th', {}, 'value'))), tbody);
  body.append(editorHost, status, diagList, h('div', { class: 'subhead' }, 'Assumption 1'), a1, h('div', { class: 'subhead' }, 'Propositions'), h('div', { class: 'tablewrap' }, table));

  const state = { running: '', lastCheck: null, diagnostics: [], checks: 0 };
  const lang = new Compartment();

  const serverLint = linter(async (view) => {
    const text = view.state.doc.toString();
    if (!text.trim()) return [];
    const res = await actions.checkSpec(text).catch((err) => ({ ok: false, diagnostics: [{ message: err.message, severity: 'error' }], network: err.code === 'network' }));
    state.checks++;
    if (view.state.doc.toString() !== text) return [];
    showCheck(res, text);
    return state.diagnostics.map((d) => ({ from: d.from, to: d.to, severity: d.severity, message: d.message, source: 'rtlplan' }));
  }, { delay: 450 });

  const complete = (ctx) => {
    const w = ctx.matchBefore(/[A-Za-z_][A-Za-z0-9_]*/);
    if (!w || (w.from === w.to && !ctx.explicit)) return null;
    return { from: w.from, options: [...propKinds].map(([label, kind]) => ({ label, type: kind === 'controllable' ? 'function' : 'variable', detail: kind })) };
  };

  const view = new EditorView({
    parent: editorHost,
    state: EditorState.create({
      doc: '',
      extensions: [
        lineNumbers(), highlightActiveLine(), history(), EditorView.lineWrapping,
        lang.of(ltlLanguage), ltlHighlight, lintGutter(), serverLint,
        autocompletion({ override: [complete] }),
        keymap.of([{ key: 'Mod-Enter', run: () => { apply(); return true; } }, ...defaultKeymap, ...historyKeymap]),
        EditorView.theme({ '&': { minHeight: '90px' }, '.cm-content': { caretColor: '#4fb3ff' } }, { dark: true }),
      ],
    }),
  });

  function setText(text) {
    view.dispatch({ changes: { from: 0, to: view.state.doc.length, insert: text } });
  }

  function showCheck(res, text) {
    state.lastCheck = res;
    state.diagnostics = (res.diagnostics ?? []).map((d) => {
      const from = d.from_byte != null ? byteToChar(text, d.from_byte) : 0;
      let to = d.to_byte != null ? byteToChar(text, d.to_byte) : text.length;
      // A span at the very end ("expected a formula" after `->`) would be zero-width: mark the
      // last character instead so the error shows as a range, not just a point.
      let f = Math.min(from, text.length);
      if (to <= f) to = f + 1;
      if (to > text.length) {
        to = text.length;
        f = Math.max(0, Math.min(f, to - 1));
      }
      return { ...d, from: f, to, at: from, severity: d.severity ?? 'error' };
    });
    const errs = state.diagnostics.filter((d) => d.severity === 'error');
    if (res.network) {
      status.className = 'diag warn';
      status.textContent = 'cannot reach the server to check the spec';
    } else if (errs.length) {
      status.className = 'diag error';
      status.replaceChildren(longText(`${errs.length} error${errs.length > 1 ? 's' : ''}: ${errs[0].message}`));
    } else {
      status.className = 'diag ok';
      const st = res.stats ?? {};
      const rtl = res.rtl === false ? 'not RTL' : res.strict === false ? 'RTL ✓ (with extensions)' : 'RTL ✓';
      const ms = st.translate_ms !== undefined ? ` in ${st.translate_ms.toFixed(1)} ms` : '';
      status.textContent = `${rtl} · ${st.states ?? '?'} states, ${st.edges ?? '?'} edges${ms}${text === state.running ? ' · running' : ' · not applied'}`;
      if (res.rtl === false) status.className = 'diag warn';
    }
    // Each finding as the server's report locates it: line:column, severity[code], message.
    diagList.replaceChildren(...state.diagnostics.map((d) => {
      const at = d.line != null ? `${d.line}:${d.column ?? 1}` : (({ line, col }) => `${line}:${col}`)(lineCol(text, d.from));
      const sev = d.severity === 'info' ? 'note' : d.severity;
      const row = h('div', { class: `diag ${d.severity === 'error' ? 'error' : 'warn'}`, dataset: { from: d.from, to: d.to, code: d.code ?? '', line: d.line ?? '', column: d.column ?? '' } },
        h('span', { class: 'mono diag-at' }, at), ' ', h('span', { class: 'mono diag-code' }, d.code ? `${sev}[${d.code}]` : sev), ' ');
      row.append(longText(d.text ?? d.message));
      return row;
    }));
    // An edit that does not compile has no report of its own: keep the running spec's. The
    // running spec itself shows the session's report: its assumptions are part of its game,
    // which a formula check does not know.
    if (text === state.running && state.runningAnalysis && !errs.length) renderA1(state.runningAnalysis, false, state.runningRealizability);
    else renderA1(res.assumption1 ?? (errs.length ? state.runningAnalysis : undefined), !res.assumption1 && errs.length,
      res.assumption1 ? res.realizability : state.runningRealizability);
  }

  // Realizability (issue 12) beside Assumption 1: the game's verdict, the winning region and,
  // for an unrealizable spec, how the environment wins.
  function realizabilityLine(g) {
    if (!g) return '';
    const over = g.regionOver === 'parity_automaton' ? '(parity-automaton state, σ_u)' : '(state, σ_u)';
    const region = g.pairs === undefined ? ''
      : g.regionOver === 'guaranteed_runs' ? ` · guaranteed runs meet ${g.regionCut ? '≥ ' : ''}${g.winning}/${g.pairs} ${over} pairs`
        : ` · robot wins from ${g.winning}/${g.pairs} ${over} pairs`;
    const dep = g.dependsOnAssumptions === true ? ' · only thanks to the assumptions' : '';
    const cls = g.verdict === 'realizable' ? 'ok' : g.verdict === 'unrealizable' ? 'error' : 'warn';
    const groups = g.dependsOnGroups === true ? ' · only because each exclusive group has at most one member set' : '';
    return h('div', { class: `diag ${cls}`, id: 'a1-realizability', title: g.story || g.method },
      `${g.verdict}${region}${dep}${groups}${g.verdict === 'realizable' ? '' : g.story ? ` — ${g.story}` : ''}`);
  }

  // What the planner does with the verdict: the strategy it follows.
  function strategyLine(g) {
    if (!g?.strategy) return '';
    const text = {
      table: 'planner: follows the winning strategy (Büchi game) from every winning (state, σ_u) pair; Algorithm 1 elsewhere ("outside guarantees")',
      counting: `planner: bounded-synthesis strategy${g.countingNodes != null ? ` (${g.countingNodes} safe counting functions)` : ''}: it takes Algorithm 1's behaviour wherever that stays safe, another one where not; the plan the automaton view shows is Algorithm 1's ("off plan" marks where the strategy deviates)`,
      parity: 'planner: parity-game strategy on the determinized (parity) automaton, whose state it tracks from every letter read; the plan the automaton view shows is Algorithm 1\'s ("off plan" marks where the strategy deviates)',
      none: 'planner: no winning strategy; Algorithm 1 alone (outside guarantees)',
    }[g.strategy];
    const groups = g.dependsOnGroups === false ? ' · exclusive groups assumed (the verdict is the same without them)' : '';
    return h('div', { class: 'muted', id: 'a1-strategy', dataset: { strategy: g.strategy } }, `${text}${groups}`);
  }

  // The guarantee in live sessions, where a behaviour's proposition turns true only once the
  // behaviour is done (planner game/lag.rs): it can differ from the verdict above.
  function sessionsLine(g) {
    if (!g?.inSessions) return '';
    const text = {
      realizable: `in sessions (behaviours measured when done): realizable${g.inSessionsMethod ? ` (${g.inSessionsMethod.replace(/_/g, ' ')})` : ''}: the planner follows a strategy that wins through the measurement lag`,
      unrealizable: 'in sessions (behaviours measured when done): unrealizable: no strategy wins through the measurement lag (an immediate reaction G(u -> c) cannot be guaranteed); sessions run outside guarantees',
      unknown: 'in sessions (behaviours measured when done): unknown: not decided within the budget; sessions run outside guarantees',
    }[g.inSessions];
    return h('div', { class: `diag ${g.inSessions === 'realizable' ? 'ok' : 'warn'}`, id: 'a1-sessions', dataset: { verdict: g.inSessions } }, text);
  }

  function renderA1(rep, ofRunning = false, real = undefined) {
    if (!rep) {
      a1.replaceChildren(h('div', { class: 'muted' }, '—'));
      return;
    }
    if (ofRunning) {
      renderA1(rep, false, real);
      a1.prepend(h('div', { class: 'muted' }, 'of the running spec (the edit does not compile):'));
      return;
    }
    const items = rep.violations ?? [];
    a1.replaceChildren(
      h('div', { class: `diag ${rep.ok ? 'ok' : 'warn'}`, id: 'a1-verdict' }, rep.ok ? 'holds: from every reachable state, every constant σ_u has an accepting plan' : `violated: ${items.length} deadlocking (state, σ_u) pair${items.length === 1 ? '' : 's'}`),
      realizabilityLine(real),
      sessionsLine(real),
      strategyLine(real),
      rep.summary ? h('div', { class: 'muted mono', style: { fontSize: '10.5px' } }, rep.summary) : '',
      ...items.slice(0, 6).map((v) => h('div', { class: 'diag warn mono' }, v)),
      items.length > 6 ? h('div', { class: 'muted' }, `… ${items.length - 6} more`) : '',
    );
  }

  async function apply() {
    const text = view.state.doc.toString();
    applyBtn.disabled = true;
    try {
      await actions.applySpec(text);
      state.running = text;
      clearNotice('spec');
      notify('specification applied: session swapped', { level: 'info', key: 'spec' });
      forceLinting(view);
    } catch (err) {
      const diags = err.diagnostics?.length ? err.diagnostics : [{ message: err.message, severity: 'error' }];
      showCheck({ ok: false, diagnostics: diags }, text);
      view.dispatch(setDiagnostics(view.state, state.diagnostics.map((d) => ({ from: d.from, to: d.to, severity: d.severity, message: d.message, source: 'rtlplan' }))));
      notify(`spec rejected, the session keeps running: ${err.message}`, { key: 'spec' });
    } finally {
      applyBtn.disabled = false;
    }
  }
  applyBtn.onclick = apply;
  revertBtn.onclick = () => setText(state.running);

  // Scenario: the running spec and the proposition table.
  const valueCells = new Map();
  bus.on('scenario', (sc) => {
    if (!sc) return;
    propKinds.clear();
    for (const p of sc.propositions ?? []) propKinds.set(p.name, p.kind);
    view.dispatch({ effects: lang.reconfigure(ltlLanguage) });
    const editedAway = view.state.doc.toString() !== state.running && view.state.doc.length > 0;
    state.running = sc.spec ?? '';
    if (!editedAway) setText(state.running);
    state.runningAnalysis = sc.analysis;
    state.runningRealizability = sc.realizability;
    if (sc.analysis && !state.lastCheck) renderA1(sc.analysis, false, sc.realizability);
    valueCells.clear();
    tbody.replaceChildren(...(sc.propositions ?? []).map((p) => {
      const v = h('td', { class: 'v-false' }, '—');
      valueCells.set(p.name, v);
      return h('tr', { dataset: { prop: p.name } },
        h('td', {}, p.name),
        h('td', { class: p.kind === 'uncontrollable' ? 'kind-u' : 'kind-c' }, p.kind === 'uncontrollable' ? 'uncontr.' : 'contr.'),
        h('td', { class: 'muted' }, p.source ?? ''),
        v);
    }));
  });

  let lastValues = '';
  bus.on('frame', (f) => {
    const vals = { ...(f.sigma_u ?? {}), ...(f.sigma_c ?? {}) };
    const key = Object.entries(vals).map(([k, v]) => `${k}${v ? 1 : 0}`).join();
    if (key === lastValues) return; // touch the DOM only when a value changes
    lastValues = key;
    for (const [name, cell] of valueCells) {
      const v = vals[name];
      cell.textContent = v === undefined ? '—' : v ? 'true' : 'false';
      cell.className = v ? 'v-true' : 'v-false';
    }
  });

  return { view, state, setText, apply };
}

function lineCol(text, offset) {
  const before = text.slice(0, offset);
  const line = before.split('\n').length;
  const col = offset - before.lastIndexOf('\n');
  return { line, col };
}
