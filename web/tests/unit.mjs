// Unit tests of the dashboard's pure modules (no browser): bounded history and its min/max
// decimation against a brute-force oracle, byte→char span conversion against TextEncoder,
// protocol normalisation of frames and trace rows (timeline parsing is the server's: see
// runtime timeline.rs composer_lines_and_files_read_into_the_same_events), DOT generation.

import { History } from '../src/history.js';
import { byteToChar } from '../src/spans.js';
import { normSample, normDescription, decode, channels, makeActions } from '../src/protocol.js';
import { automatonDot } from '../src/automaton-dot.js';
import { clampRange } from '../src/plot-range.js';
import { shorten } from '../src/ui.js';

function assert(c, m) {
  if (!c) throw new Error(`assertion failed: ${m}`);
}
/** Deterministic PRNG (mulberry32) so failures reproduce. */
function rng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

export const unitTests = [
  ['protocol: the planner strategy, counting nodes, groups and the off-plan flag are read (issue 12)', () => {
    const d = normDescription({ scenario: 's', propositions: [], automaton: { states: [], edges: [] }, realizability: { verdict: 'realizable', method: { kind: 'bounded_robot', k: 0 }, winning_pairs: 0, pairs: 10, losing_states: [], depends_on_assumptions: true, depends_on_groups: false, strategy: 'counting', counting_nodes: 3 } });
    const g = d.realizability;
    assert(g.strategy === 'counting' && g.countingNodes === 3 && g.dependsOnGroups === false && g.dependsOnAssumptions === true, JSON.stringify(g));
    const bad = normDescription({ scenario: 's', propositions: [], automaton: { states: [], edges: [] }, realizability: { verdict: 'realizable', strategy: 'magic', counting_nodes: 'x' } }).realizability;
    assert(bad.strategy === null && bad.countingNodes === null && bad.dependsOnGroups === null && bad.regionOver === null, JSON.stringify(bad));
    // A spec only the parity game decides (a nondeterministic HOA input): its strategy and the
    // region's basis are read, not dropped.
    const par = normDescription({ scenario: 's', propositions: [], automaton: { states: [], edges: [] }, realizability: { verdict: 'realizable', method: { kind: 'parity_game', dpa_states: 4 }, winning_pairs: 8, pairs: 8, losing_states: [], strategy: 'parity', region_over: 'parity_automaton' } }).realizability;
    assert(par.strategy === 'parity' && par.regionOver === 'parity_automaton' && par.method === 'parity_game', JSON.stringify(par));
    const cnt = normDescription({ scenario: 's', propositions: [], automaton: { states: [], edges: [] }, realizability: { verdict: 'realizable', method: { kind: 'bounded_robot', k: 0 }, winning_pairs: 8, pairs: 10, losing_states: [2], strategy: 'counting', counting_nodes: 3, region_over: 'guaranteed_runs' } }).realizability;
    assert(cnt.strategy === 'counting' && cnt.regionOver === 'guaranteed_runs' && cnt.regionCut === false, JSON.stringify(cnt));
    // A cut search (bound or budget) makes the count a lower bound.
    const cut = normDescription({ scenario: 's', propositions: [], automaton: { states: [], edges: [] }, realizability: { verdict: 'realizable', winning_pairs: 3, pairs: 10, losing_states: [], strategy: 'counting', region_over: 'guaranteed_runs', region_cut: true } }).realizability;
    assert(cut.regionCut === true, JSON.stringify(cut));
    // The guarantee in sessions: from the Description's in_sessions or the spec check's lag report.
    const desc = normDescription({ scenario: 's', propositions: [], automaton: { states: [], edges: [] }, realizability: { verdict: 'realizable', strategy: 'table', in_sessions: 'unrealizable', in_sessions_method: { kind: 'none' } } }).realizability;
    assert(desc.inSessions === 'unrealizable' && desc.inSessionsMethod === 'none', JSON.stringify(desc));
    const chk = normDescription({ scenario: 's', propositions: [], automaton: { states: [], edges: [] }, realizability: { verdict: 'realizable', lag: { verdict: 'realizable', method: { kind: 'parity' } } } }).realizability;
    assert(chk.inSessions === 'realizable' && chk.inSessionsMethod === 'parity', JSON.stringify(chk));
    assert(par.inSessions === null, JSON.stringify(par));
    // Bit 12 of `status` is off_plan when the server did not name it; the plan's source is kept.
    const f = normSample({ sim_time_s: 1, status: 1 << 12, plan: { prefix: [0], cycle: [1, 1], strategy_walk: false } });
    assert(f.flags.includes('off_plan'), JSON.stringify(f.flags));
    assert(f.plan.strategyWalk === false, JSON.stringify(f.plan));
    assert(normSample({ sim_time_s: 1, status_flags: ['off_plan'], plan: { prefix: [0], cycle: [0], strategy_walk: true } }).plan.strategyWalk === true, 'a strategy walk');
  }],
  ['protocol: the scenario\'s assumptions are read (issue 12)', () => {
    const d = normDescription({ scenario: 's', formula: 'G(hot -> stir) & G F press', assume: ['G F !hot'], propositions: [{ name: 'hot', kind: 'uncontrollable' }, { name: 'stir', kind: 'controllable' }], automaton: { states: [], edges: [] } });
    assert(JSON.stringify(d.assume) === '["G F !hot"]', JSON.stringify(d.assume));
    assert(JSON.stringify(normDescription({ scenario: 's', propositions: [] }).assume) === '[]', 'none stated');
  }],
  ['ui: long formulas are shortened within the limit, saying how much was left out', () => {
    assert(shorten('G(a -> F b)') === 'G(a -> F b)', 'short text kept');
    const long = Array.from({ length: 200 }, (_, i) => `p${i}`).join(' xor ');
    const s = shorten(long, 120);
    assert(s.length <= 120, `within the limit: ${s.length}`);
    const [head, rest] = s.split(' … (+');
    assert(long.startsWith(head), 'a prefix of the text');
    assert(head.length + Number.parseInt(rest, 10) === long.length, `counts what was left out: ${s}`);
  }],
  ['history: bounded ring keeps the newest samples in order (200 random cases)', () => {
    for (let seed = 1; seed <= 200; seed++) {
      const r = rng(seed);
      const cap = 1 + Math.floor(r() * 50);
      const n = Math.floor(r() * 200);
      const h = new History(cap);
      const ts = [];
      let t = 0;
      for (let i = 0; i < n; i++) {
        t += 0.001 + r() * 0.05;
        ts.push(t);
        h.push(t, { a: i });
      }
      assert(h.len === Math.min(n, cap), `len ${h.len} vs ${Math.min(n, cap)}`);
      const kept = ts.slice(-cap);
      for (let k = 0; k < h.len; k++) assert(h.t[h.idx(k)] === kept[k], `seed ${seed}: sample ${k}`);
      if (n) assert(h.channel('a')[h.idx(h.len - 1)] === n - 1, 'newest value');
    }
  }],
  ['history: decimation keeps every bucket extreme of the first series (300 random cases)', () => {
    for (let seed = 1; seed <= 300; seed++) {
      const r = rng(seed);
      const h = new History(5000);
      const n = 10 + Math.floor(r() * 3000);
      const vals = [];
      for (let i = 0; i < n; i++) {
        const v = r() < 0.01 ? (r() - 0.5) * 100 : Math.sin(i / 30) + r() * 0.1;
        vals.push(v);
        h.push(i * 0.001, { y: v, z: -v });
      }
      const buckets = 20 + Math.floor(r() * 200);
      const out = [];
      const m = h.decimate(['y', 'z'], 0, n * 0.001, buckets, out);
      assert(m <= 2 * buckets + 2 || m === n, `seed ${seed}: ${m} points for ${buckets} buckets`);
      // Oracle: the global extremes survive, x ascends, and z stays aligned with y.
      const ys = Array.from(out[1].subarray(0, m));
      assert(Math.max(...ys) === Math.max(...vals), `seed ${seed}: max kept`);
      assert(Math.min(...ys) === Math.min(...vals), `seed ${seed}: min kept`);
      for (let i = 1; i < m; i++) assert(out[0][i] >= out[0][i - 1], `seed ${seed}: x ascends`);
      for (let i = 0; i < m; i++) assert(out[2][i] === -out[1][i], `seed ${seed}: series aligned`);
    }
  }],
  ['history: time going backwards starts a new history; CSV covers exactly the range', () => {
    const h = new History(100);
    for (let i = 0; i < 50; i++) h.push(i * 0.1, { v: i });
    const csv = h.csv(1.0, 2.0).trim().split('\n');
    assert(csv[0] === 't_s,v', csv[0]);
    assert(csv.length - 1 === 11, `11 rows in [1, 2], got ${csv.length - 1}`);
    h.push(0.05, { v: 1 });
    assert(h.len === 1, 'restart cleared the ring');
    h.push(NaN, { v: 2 });
    assert(h.len === 1, 'NaN time ignored');
  }],
  ['spans: UTF-8 byte offsets map to UTF-16 offsets (500 random strings)', () => {
    const alphabet = ['a', 'G', '(', ' ', 'é', 'λ', '→', '𝔽', '€', '"'];
    const enc = new TextEncoder();
    for (let seed = 1; seed <= 500; seed++) {
      const r = rng(seed);
      const chars = Array.from({ length: Math.floor(r() * 20) }, () => alphabet[Math.floor(r() * alphabet.length)]);
      const text = chars.join('');
      let bytes = 0;
      let units = 0;
      for (const c of chars) {
        assert(byteToChar(text, bytes) === units, `seed ${seed}: byte ${bytes} of ${JSON.stringify(text)}`);
        bytes += enc.encode(c).length;
        units += c.length;
      }
      assert(byteToChar(text, bytes) === text.length, 'end maps to end');
    }
  }],
  ['protocol: WS frames and runtime trace rows normalise to the same sample', () => {
    const dec = normDescription({ scenario: 'w', propositions: [{ name: 'left', kind: 'uncontrollable', source: 'user' }, { name: 'right', kind: 'uncontrollable', source: 'user' }, { name: 'wipe_left', kind: 'controllable' }, { name: 'wipe_right', kind: 'controllable' }] }).decoding;
    // A WS frame: the runtime Frame plus resolved names (server/api/src/wire.rs frame_json).
    const ws = normSample({ op: 'frame', seq: 3, sim_time_s: 1.5, q_rad: [0, 1, 2, 3, 4, 5, 6], tcp_pos_m: [1, 2, 3], tcp_vel_mps: [3, 4, 0], behaviour: 1, behaviour_name: 'wipe_right', automaton_state: 2, sigma_u: 2, sigma_u_names: ['right'], sigma_c: 2, sigma_c_names: ['wipe_right'], qp_time_us: 5 }, dec);
    // A trace row (runtime TraceRow): bitmasks and the behaviour index only.
    const row = normSample({ t_s: 1.5, q_rad: [0, 1, 2, 3, 4, 5, 6], tcp_pos_m: [1, 2, 3], tcp_vel_mps: [3, 4, 0], behaviour: 1, automaton_state: 2, sigma_u: 2, sigma_c: 2, qp_time_us: 5 }, dec);
    for (const k of ['t_s', 'behaviour', 'state', 'speed_mps', 'qp_us']) assert(ws[k] === row[k], `${k}: ${ws[k]} vs ${row[k]}`);
    assert(ws.speed_mps === 5, 'speed from velocity');
    assert(JSON.stringify(ws.sigma_u) === JSON.stringify(row.sigma_u) && ws.sigma_u.right === true && ws.sigma_u.left === false, JSON.stringify(row.sigma_u));
    // No module-level state: without its description's context, a row's indices stay indices.
    assert(normSample({ t_s: 1, behaviour: 1 }).behaviour === '#1', 'no context');
    assert(normSample({ behaviour: -1, sim_time_s: 0 }).behaviour === 'idle', 'index -1 is idle');
    assert(normSample({ behaviour: -1, behaviour_name: null, sim_time_s: 0 }).behaviour === 'idle', 'null name is idle');
    for (const bad of [null, 1, 'x', {}, { sim_time_s: 'a' }, { sim_time_s: NaN }]) assert(normSample(bad) === null, `rejects ${JSON.stringify(bad)}`);
    const odd = normSample({ sim_time_s: 1, tcp_pos_m: [NaN, 1, 2], target_m: 'x', cbf: 3, plan: 5 });
    assert(odd.tcp === undefined && odd.target === undefined && odd.cbf === undefined && odd.plan === undefined, 'malformed fields dropped');
  }],
  ['protocol: tool orientations (measured and desired) normalise to unit quaternions, malformed ones are dropped', () => {
    const s = normSample({ sim_time_s: 1, tcp_quat: [0, 2, 0, 0], tcp_quat_desired: [0.5, 0.5, 0.5, 0.5] });
    assert(JSON.stringify(s.tcp_quat) === JSON.stringify([0, 1, 0, 0]), JSON.stringify(s.tcp_quat));
    assert(JSON.stringify(s.tcp_quat_desired) === JSON.stringify([0.5, 0.5, 0.5, 0.5]), JSON.stringify(s.tcp_quat_desired));
    for (const bad of [[0, 0, 0, 0], [1, 0, 0], [NaN, 1, 0, 0], 'q', null]) {
      const b = normSample({ sim_time_s: 1, tcp_quat: bad, tcp_quat_desired: bad });
      assert(b.tcp_quat === undefined && b.tcp_quat_desired === undefined, `rejects ${JSON.stringify(bad)}`);
    }
  }],
  ['protocol: the runtime stain fields become a box on the board, pending until detected', () => {
    const dec = normDescription({ scenario: 'w', propositions: [], scene: { board: { center_m: [0.5, 0], size_m: [0.5, 0.8], surface_z_m: 0.2 } } }).decoding;
    const none = normSample({ sim_time_s: 1, stain_present: false, stain_detected: false, stain_box_m: [0, 0, 0, 0] }, dec);
    assert(none.stains.length === 0, 'no stain');
    const pending = normSample({ sim_time_s: 1, stain_present: true, stain_detected: false, stain_box_m: [0, 0, 0, 0] }, dec);
    assert(pending.stains.length === 1 && pending.stains[0].center === undefined && pending.stains[0].detected === false, JSON.stringify(pending.stains));
    const seen = normSample({ sim_time_s: 1, stain_present: true, stain_detected: true, stain_box_m: [0.4, -0.3, 0.5, -0.15], stain_covered: 0.25 }, dec);
    const st = seen.stains[0];
    assert(Math.abs(st.center[0] - 0.45) < 1e-12 && Math.abs(st.center[1] + 0.225) < 1e-12 && st.center[2] === 0.2, JSON.stringify(st));
    assert(Math.abs(st.size[0] - 0.1) < 1e-12 && Math.abs(st.size[1] - 0.15) < 1e-12 && st.covered === 0.25, JSON.stringify(st));
  }],
  ['protocol: per-set CBF values are named by the description, QP time is the per-frame max', () => {
    const dec = normDescription({ scenario: 'w', propositions: [], cbf_names: ['board', 'workspace', 'hand'] }).decoding;
    const s = normSample({ sim_time_s: 1, cbf: [0.1, 0.2, -0.3, 0, 0, 0], cbf_count: 3, cbf_min: -0.3, qp_time_us: 12, qp_time_max_us: 480 }, dec);
    assert(JSON.stringify(s.cbf) === '{"board":0.1,"workspace":0.2,"hand":-0.3}', JSON.stringify(s.cbf));
    assert(s.qp_us === 480, `QP max per frame, got ${s.qp_us}`);
    const ch = channels(s);
    assert(ch['cbf:board'] === 0.1 && ch['cbf:hand'] === -0.3 && !('cbf:min' in ch), JSON.stringify(ch));
    // Count 0 (no sets) falls back to the minimum; NaN entries are dropped.
    assert(JSON.stringify(normSample({ sim_time_s: 1, cbf: [0, 0, 0, 0, 0, 0], cbf_count: 0, cbf_min: 0.5 }, dec).cbf) === '{"min":0.5}', 'count 0');
    assert(JSON.stringify(normSample({ sim_time_s: 1, cbf: [NaN, 0.2], cbf_count: 2 }, dec).cbf) === '{"workspace":0.2}', 'NaN dropped');
    assert(normSample({ sim_time_s: 1, qp_time_us: 12 }).qp_us === 12, 'no max field: the tick value');
    // WS frames: the server's truncated array and its by-name copy agree.
    const ws = normSample({ sim_time_s: 1, cbf: [0.1, 0.2, -0.3], cbf_sets: { board: 0.1, workspace: 0.2, hand: -0.3 } }, dec);
    assert(JSON.stringify(ws.cbf) === JSON.stringify(s.cbf), `by-name copy: ${JSON.stringify(ws.cbf)}`);
    assert(JSON.stringify(normSample({ sim_time_s: 1, cbf: [0.1, 0.2, -0.3] }, dec).cbf) === JSON.stringify(s.cbf), 'truncated array without a count');
    assert(JSON.stringify(normSample({ sim_time_s: 1, cbf: [], cbf_sets: {}, cbf_min: 0 }).cbf) === '{}', 'no set evaluated (teach mode): no line, not a min line');
    // Without names (no description), sets are numbered.
    assert(JSON.stringify(Object.keys(normSample({ sim_time_s: 1, cbf: [1, 2, 0, 0, 0, 0], cbf_count: 2 }).cbf)) === '["set_1","set_2"]', 'numbered sets');
  }],
  ['protocol: contact force, tool normal force and penetration become the contact plot\'s channels', () => {
    const s = normSample({ sim_time_s: 1, contact_force_n: [3, 0, 4], contact_tool_normal_n: 2.5, contact_penetration_m: 0.0012 });
    assert(s.contact.force_n === 5 && s.contact.tool_normal_n === 2.5, JSON.stringify(s.contact));
    const ch = channels(s);
    assert(ch.contact_n === 5 && ch.contact_tool_n === 2.5 && Math.abs(ch.contact_pen_mm - 1.2) < 1e-12, JSON.stringify(ch));
    // A trace row without contact fields (older runs) has no contact lines, not zeros.
    const old = channels(normSample({ sim_time_s: 1, qp_time_us: 3 }));
    assert(!('contact_n' in old) && !('contact_pen_mm' in old), JSON.stringify(old));
    assert(normSample({ sim_time_s: 1, contact_force_n: [NaN, 0, 0], contact_tool_normal_n: 'x' }).contact === undefined, 'bad fields dropped');
  }],
  ['protocol: the reach ball and its deadline come from the reach_* fields while a reach runs', () => {
    normDescription({ scenario: 'w', propositions: [{ name: 'reach', kind: 'controllable', behaviour: 'reach' }] });
    const on = normSample({ sim_time_s: 10, behaviour_name: 'reach', tcp_pos_m: [0.3, 0, 0], target_m: [0, 0, 0], stl_barrier: 0.01, reach_active: true, reach_center_m: [0, 0, 0.1], reach_radius_m: 0.25, reach_deadline_s: 3, reach_clock_s: 1.25 });
    assert(on.reach.radius_m === 0.25 && on.reach.center[2] === 0.1, JSON.stringify(on.reach));
    assert(Math.abs(on.reach.t_deadline_s - 11.75) < 1e-12 && on.reach.deadline_s === 3 && on.reach.clock_s === 1.25, JSON.stringify(on.reach));
    assert(channels(on).reach_radius_m === 0.25, 'radius channel');
    // Inactive: no ball.
    assert(normSample({ sim_time_s: 10, behaviour_name: 'reach', tcp_pos_m: [0.3, 0, 0], target_m: [0, 0, 0], stl_barrier: 0.01, reach_active: false, reach_center_m: [0, 0, 0], reach_radius_m: 0 }).reach === undefined, 'inactive');
    assert(normSample({ sim_time_s: 1, reach_active: true, reach_center_m: [NaN, 0, 0], reach_radius_m: 0.2 }).reach === undefined, 'malformed centre');
  }],
  ['protocol: event buttons and composer templates come from the served vocabulary', () => {
    // The served shape (server/runtime/src/vocabulary.rs): events, then run controls.
    const arg = (name, type, extra = {}) => ({ name, type, unit: '', min: null, max: null, default: null, ...extra });
    const vocabulary = [
      { class: 'event', wire: 'set', timeline: 'set', args: [arg('prop', 'proposition'), arg('value', 'bool', { default: 1 })], label: 'set', applicable: true, example: 'set left' },
      { class: 'event', wire: 'set', timeline: 'clear', args: [arg('prop', 'proposition')], label: 'clear', applicable: true, example: 'clear left' },
      { class: 'event', wire: 'place_stain', timeline: 'stain', args: [arg('center_m', 'vec2'), arg('size_m', 'vec2')], label: 'place stain', applicable: true, example: 'stain 0.48 0.00 0.06 0.06' },
      { class: 'event', wire: 'clear_stain', timeline: 'clear_stain', args: [], label: 'clear stain by hand', applicable: true, example: 'clear_stain' },
      { class: 'event', wire: 'drop_object', timeline: 'drop', args: [], label: 'drop towel', applicable: true, example: 'drop' },
      { class: 'event', wire: 'push', timeline: 'push', args: [arg('force_n', 'vec3'), arg('duration_s', 'number')], label: 'push', applicable: true, example: 'push 0 30 0 0.3' },
      { class: 'event', wire: 'gesture', timeline: 'gesture', args: [], label: 'back gesture', applicable: false, example: 'gesture' },
      { class: 'control', wire: 'step', timeline: null, args: [arg('ticks', 'integer', { min: 1, max: 10000, default: 1 })], label: 'step', applicable: true, example: '' },
    ];
    const sc = normDescription({ scenario: 'w', propositions: [{ name: 'left', kind: 'uncontrollable', source: 'user' }, { name: 'stain', kind: 'uncontrollable', source: 'stain_camera' }], vocabulary });
    assert(JSON.stringify(sc.events.map((e) => e.kind)) === '["clear_stain","drop_object"]', JSON.stringify(sc.events));
    assert(sc.events[1].label === 'drop towel' && sc.stains === true, JSON.stringify(sc.events));
    const kinds = makeActions().timelineKinds(sc).map((k) => k.template);
    assert(JSON.stringify(kinds) === '["set left","clear left","stain 0.48 0.00 0.06 0.06","clear_stain","drop","push 0 30 0 0.3"]', JSON.stringify(kinds));
    // Run controls are no event buttons or templates: the run-control bar reads them.
    assert(JSON.stringify(sc.controls.map((w) => w.wire)) === '["step"]' && sc.controls[0].args[0].max === 10000, JSON.stringify(sc.controls));
    const none = normDescription({ scenario: 'w', propositions: [{ name: 'stain', kind: 'uncontrollable', source: 'stain_camera' }], vocabulary: vocabulary.map((w) => ({ ...w, applicable: w.wire === 'push' })) });
    assert(none.events.length === 0 && none.stains === false, 'only what the server marks applicable');
    const bare = normDescription({ scenario: 'w', propositions: [{ name: 'stain', kind: 'uncontrollable', source: 'stain_camera' }] });
    assert(bare.events.length === 0 && !bare.stains, 'no vocabulary, no guessing from sources');
  }],
  ['protocol: status bits the server does not name become flags (teach, recording)', () => {
    const f = normSample({ sim_time_s: 1, status: (1 << 10) | (1 << 11) | (1 << 7), status_flags: ['pushing'] });
    assert(JSON.stringify(f.flags) === '["pushing","teach","recording"]', JSON.stringify(f.flags));
    assert(JSON.stringify(normSample({ sim_time_s: 1, status: 1 << 3 }).flags) === '["deadline_missed"]', 'trace rows: bits only');
    assert(normSample({ sim_time_s: 1 }).flags === undefined, 'no status at all');
    assert(JSON.stringify(normSample({ sim_time_s: 1, status: 0, status_flags: [], faulted: true }).flags) === '["faulted"]', 'faulted');
  }],
  ['protocol: trace rows carry the stain, the object and the gripper for replays', () => {
    const dec = normDescription({ scenario: 'w', propositions: [], scene: { board: { center_m: [0.5, 0], size_m: [0.5, 0.8], surface_z_m: 0.2 } } }).decoding;
    const row = normSample({ t_s: 3, behaviour: -1, stain_present: true, stain_detected: true, stain_box_m: [0.4, 0, 0.5, 0.1], stain_covered: 0.5, object_state: 2, object_pos_m: [0.5, 0.1, 0.3], gripper_width_m: 0.04 }, dec);
    assert(row.stains.length === 1 && row.stains[0].covered === 0.5 && Math.abs(row.stains[0].center[0] - 0.45) < 1e-12, JSON.stringify(row.stains));
    assert(row.eraser.position[2] === 0.3 && row.eraser.held === false && !row.eraser.none, JSON.stringify(row.eraser));
    assert(row.gripper_m === 0.04, 'gripper width');
    assert(normSample({ t_s: 3, object_state: 0, object_pos_m: [0, 0, 0] }).eraser.none === true, 'no object');
  }],
  ['protocol: decode never throws on unexpected messages', () => {
    const seen = [];
    const bus = { emit: (n, v) => seen.push(n), get: () => undefined };
    const stats = {};
    for (const m of [null, undefined, 0, 'str', [], {}, { op: 5 }, { op: 'frame' }, { op: 'frame', sim_time_s: {} }, { op: 'hello' }, { op: 'description' }, { op: 'description', description: [] }, { op: 'nope' }]) decode(m, bus, stats);
    assert(!seen.includes('frame'), 'no frame from garbage');
    assert(stats.unknown >= 5, `unknown counted (${stats.unknown})`);
  }],
  ['plot range: a far-away safety set does not flatten the others (300 random cases)', () => {
    for (let seed = 1; seed <= 300; seed++) {
      const r = rng(seed);
      const yMax = 0.3;
      const vals = Array.from({ length: 1 + Math.floor(r() * 5) }, () => (r() < 0.3 ? r() * 2e4 : (r() - 0.3) * 0.4));
      const lo = Math.min(...vals);
      const hi = Math.max(...vals);
      const [a, b] = clampRange(lo, hi, yMax);
      assert(a < b, `seed ${seed}: ordered`);
      assert(a <= Math.min(lo, lo >= yMax ? lo : 0), `seed ${seed}: the smallest value (and 0) in view`);
      // Every value at or below the cap is in view; the view never reaches far above the cap.
      for (const v of vals) if (v <= yMax || lo >= yMax) assert(v >= a && v <= b, `seed ${seed}: ${v} in [${a}, ${b}]`);
      if (lo < yMax) assert(b <= yMax + 0.08 * (yMax - Math.min(lo, 0)) + 1e-9, `seed ${seed}: top ${b} near the cap`);
    }
    assert(JSON.stringify(clampRange(NaN, 1, 0.3)) === JSON.stringify([-0.015, 0.3]), 'no data');
  }],
  ['dot: ids on every state and edge, accepting states double-circled, labels escaped', () => {
    const dot = automatonDot({ initial: 1, states: [{ id: 0, accepting: false }, { id: 1, accepting: true }], edges: [{ src: 0, dst: 1, label: 'a & "b"' }, { src: 1, dst: 1, label: 'c\\d' }] });
    assert(/q1 \[id="q1", label="1", shape=doublecircle/.test(dot), 'accepting double circle');
    assert(/init -> q1/.test(dot), 'initial arrow');
    assert(dot.includes('id="e0", tooltip="a & \\"b\\""') && dot.includes('id="e1", tooltip="c\\\\d"'), dot);
    assert(!/label="a/.test(dot), 'no edge labels in the layout');
  }],
];
