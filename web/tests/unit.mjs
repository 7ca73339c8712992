// Unit tests of the dashboard's pure modules (no browser): bounded history and its min/max
// decimation against a brute-force oracle, byte→char span conversion against TextEncoder,
// timeline parsing errors, protocol normalisation of frames and trace rows, DOT generation.

import { History } from '../src/history.js';
import { byteToChar } from '../src/spans.js';
import { parseTimeline, normSample, normDescription, decode, channels } from '../src/protocol.js';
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
  ['timeline: lines parse into the runtime event shape; bad lines name their line', () => {
    const ev = parseTimeline('1 set right\n# comment\n2.5 clear right\n3 stain 0.5 0.1 0.1 0.15\n4 push 0 30 0\n5 gesture\n6 drop');
    assert(ev.length === 6, `6 events, got ${ev.length}`);
    assert(JSON.stringify(ev[0]) === '{"at_s":1,"kind":"set","prop":"right"}', JSON.stringify(ev[0]));
    assert(ev[1].kind === 'clear' && ev[2].kind === 'stain' && ev[2].size_m[1] === 0.15 && ev[2].center_m[0] === 0.5, JSON.stringify(ev[2]));
    assert(ev[3].duration_s === 0.3 && ev[4].kind === 'gesture' && ev[5].kind === 'drop', 'defaults');
    for (const [bad, re] of [['x set right', /line 1: "x" is not a time/], ['1 set', /line 1: set needs a proposition/], ['1 set a\n2 stain 1', /line 2: stain needs x y/], ['1 fly', /line 1: unknown event "fly"/], ['[1,', /not valid JSON/], ['{"a":1}', /array of events/]]) {
      let msg = '';
      try {
        parseTimeline(bad);
      } catch (e) {
        msg = e.message;
      }
      assert(re.test(msg), `${JSON.stringify(bad)} → ${msg}`);
    }
  }],
  ['timeline: the runtime TOML format reads into the same events', () => {
    const ev = parseTimeline('[[event]]\nat_s = 2.0\nkind = "set"   # comment\nprop = "left"\n\n[[event]]\nat_s = 5.0\nkind = "stain"\ncenter_m = [0.45, -0.25]\nsize_m = [0.10, 0.15]\n[[event]]\nat_s = 12.0\nkind = "push"\nforce_n = [0.0, 30.0, 0.0]\nduration_s = 0.3');
    assert(ev.length === 3, `3 events, got ${ev.length}`);
    assert(JSON.stringify(ev[0]) === '{"at_s":2,"kind":"set","prop":"left"}', JSON.stringify(ev[0]));
    assert(ev[1].center_m[1] === -0.25 && ev[1].size_m[1] === 0.15, JSON.stringify(ev[1]));
    assert(ev[2].force_n[1] === 30 && ev[2].duration_s === 0.3, JSON.stringify(ev[2]));
    for (const [bad, re] of [['[[event]]\nkind = "set"\nprop = "x"', /line 1: event needs at_s/], ['[[event]]\nat_s = 1\nkind = "fly"', /line 1: kind must be one of/], ['at_s = 1', /line 1: expected `key = value` inside/]]) {
      let msg = '';
      try {
        parseTimeline(bad);
      } catch (e) {
        msg = e.message;
      }
      assert(re.test(msg), `${JSON.stringify(bad)} → ${msg}`);
    }
  }],
  ['protocol: WS frames and runtime trace rows normalise to the same sample', () => {
    normDescription({ scenario: 'w', propositions: [{ name: 'left', kind: 'uncontrollable', source: 'user' }, { name: 'right', kind: 'uncontrollable', source: 'user' }, { name: 'wipe_left', kind: 'controllable' }, { name: 'wipe_right', kind: 'controllable' }] });
    // A WS frame: the runtime Frame plus resolved names (server/api/src/wire.rs frame_json).
    const ws = normSample({ op: 'frame', seq: 3, sim_time_s: 1.5, q_rad: [0, 1, 2, 3, 4, 5, 6], tcp_pos_m: [1, 2, 3], tcp_vel_mps: [3, 4, 0], behaviour: 1, behaviour_name: 'wipe_right', automaton_state: 2, sigma_u: 2, sigma_u_names: ['right'], sigma_c: 2, sigma_c_names: ['wipe_right'], qp_time_us: 5 });
    // A trace row (runtime TraceRow): bitmasks and the behaviour index only.
    const row = normSample({ t_s: 1.5, q_rad: [0, 1, 2, 3, 4, 5, 6], tcp_pos_m: [1, 2, 3], tcp_vel_mps: [3, 4, 0], behaviour: 1, automaton_state: 2, sigma_u: 2, sigma_c: 2, qp_time_us: 5 });
    for (const k of ['t_s', 'behaviour', 'state', 'speed_mps', 'qp_us']) assert(ws[k] === row[k], `${k}: ${ws[k]} vs ${row[k]}`);
    assert(ws.speed_mps === 5, 'speed from velocity');
    assert(JSON.stringify(ws.sigma_u) === JSON.stringify(row.sigma_u) && ws.sigma_u.right === true && ws.sigma_u.left === false, JSON.stringify(row.sigma_u));
    assert(normSample({ behaviour: -1, sim_time_s: 0 }).behaviour === 'idle', 'index -1 is idle');
    assert(normSample({ behaviour: -1, behaviour_name: null, sim_time_s: 0 }).behaviour === 'idle', 'null name is idle');
    for (const bad of [null, 1, 'x', {}, { sim_time_s: 'a' }, { sim_time_s: NaN }]) assert(normSample(bad) === null, `rejects ${JSON.stringify(bad)}`);
    const odd = normSample({ sim_time_s: 1, tcp_pos_m: [NaN, 1, 2], target_m: 'x', cbf: 3, plan: 5 });
    assert(odd.tcp === undefined && odd.target === undefined && odd.cbf === undefined && odd.plan === undefined, 'malformed fields dropped');
  }],
  ['protocol: the runtime stain fields become a box on the board, pending until detected', () => {
    normDescription({ scenario: 'w', propositions: [], scene: { board: { center_m: [0.5, 0], size_m: [0.5, 0.8], surface_z_m: 0.2 } } });
    const none = normSample({ sim_time_s: 1, stain_present: false, stain_detected: false, stain_box_m: [0, 0, 0, 0] });
    assert(none.stains.length === 0, 'no stain');
    const pending = normSample({ sim_time_s: 1, stain_present: true, stain_detected: false, stain_box_m: [0, 0, 0, 0] });
    assert(pending.stains.length === 1 && pending.stains[0].center === undefined && pending.stains[0].detected === false, JSON.stringify(pending.stains));
    const seen = normSample({ sim_time_s: 1, stain_present: true, stain_detected: true, stain_box_m: [0.4, -0.3, 0.5, -0.15], stain_covered: 0.25 });
    const st = seen.stains[0];
    assert(Math.abs(st.center[0] - 0.45) < 1e-12 && Math.abs(st.center[1] + 0.225) < 1e-12 && st.center[2] === 0.2, JSON.stringify(st));
    assert(Math.abs(st.size[0] - 0.1) < 1e-12 && Math.abs(st.size[1] - 0.15) < 1e-12 && st.covered === 0.25, JSON.stringify(st));
  }],
  ['protocol: the STL ball radius inverts the squared barrier', () => {
    normDescription({ scenario: 'w', propositions: [{ name: 'reach', kind: 'controllable', behaviour: 'reach' }] });
    // B = ε² − d² + γ: with ε = 0.05, d = 0.3, γ = 0.16 the ball radius is √(ε² + γ) = √0.1625.
    const s = normSample({ sim_time_s: 2, behaviour_name: 'reach', tcp_pos_m: [0.3, 0, 0], target_m: [0, 0, 0], stl_barrier: 0.05 ** 2 - 0.09 + 0.16 });
    assert(Math.abs(s.reach.radius_m - Math.sqrt(0.1625)) < 1e-12, `radius ${s.reach.radius_m}`);
    assert(normSample({ sim_time_s: 2, behaviour_name: 'other', tcp_pos_m: [0.3, 0, 0], target_m: [0, 0, 0], stl_barrier: 0.1 }).reach === undefined, 'no ball outside a reach');
  }],
  ['protocol: per-set CBF values are named by the description, QP time is the per-frame max', () => {
    normDescription({ scenario: 'w', propositions: [], cbf_names: ['board', 'workspace', 'hand'] });
    const s = normSample({ sim_time_s: 1, cbf: [0.1, 0.2, -0.3, 0, 0, 0], cbf_count: 3, cbf_min: -0.3, qp_time_us: 12, qp_time_max_us: 480 });
    assert(JSON.stringify(s.cbf) === '{"board":0.1,"workspace":0.2,"hand":-0.3}', JSON.stringify(s.cbf));
    assert(s.qp_us === 480, `QP max per frame, got ${s.qp_us}`);
    const ch = channels(s);
    assert(ch['cbf:board'] === 0.1 && ch['cbf:hand'] === -0.3 && !('cbf:min' in ch), JSON.stringify(ch));
    // Count 0 (no sets) falls back to the minimum; NaN entries are dropped; older frames keep working.
    assert(JSON.stringify(normSample({ sim_time_s: 1, cbf: [0, 0, 0, 0, 0, 0], cbf_count: 0, cbf_min: 0.5 }).cbf) === '{"min":0.5}', 'count 0');
    assert(JSON.stringify(normSample({ sim_time_s: 1, cbf: [NaN, 0.2], cbf_count: 2 }).cbf) === '{"workspace":0.2}', 'NaN dropped');
    assert(normSample({ sim_time_s: 1, qp_time_us: 12 }).qp_us === 12, 'no max field: the tick value');
    // WS frames: the server's truncated array and its by-name copy agree.
    const ws = normSample({ sim_time_s: 1, cbf: [0.1, 0.2, -0.3], cbf_sets: { board: 0.1, workspace: 0.2, hand: -0.3 } });
    assert(JSON.stringify(ws.cbf) === JSON.stringify(s.cbf), `by-name copy: ${JSON.stringify(ws.cbf)}`);
    assert(JSON.stringify(normSample({ sim_time_s: 1, cbf: [0.1, 0.2, -0.3] }).cbf) === JSON.stringify(s.cbf), 'truncated array without a count');
    assert(JSON.stringify(normSample({ sim_time_s: 1, cbf: [], cbf_sets: {}, cbf_min: 0 }).cbf) === '{}', 'no set evaluated (teach mode): no line, not a min line');
    // Names from the safety list when cbf_names is absent.
    normDescription({ scenario: 'w', propositions: [], safety: [{ kind: 'plane', name: 'board' }, { kind: 'sphere' }] });
    assert(JSON.stringify(Object.keys(normSample({ sim_time_s: 1, cbf: [1, 2, 0, 0, 0, 0], cbf_count: 2 }).cbf)) === '["board","sphere_2"]', 'safety names');
  }],
  ['protocol: the reach ball and its deadline come from the reach_* fields while a reach runs', () => {
    normDescription({ scenario: 'w', propositions: [{ name: 'reach', kind: 'controllable', behaviour: 'reach' }] });
    const on = normSample({ sim_time_s: 10, behaviour_name: 'reach', tcp_pos_m: [0.3, 0, 0], target_m: [0, 0, 0], stl_barrier: 0.01, reach_active: true, reach_center_m: [0, 0, 0.1], reach_radius_m: 0.25, reach_deadline_s: 3, reach_clock_s: 1.25 });
    assert(on.reach.radius_m === 0.25 && on.reach.center[2] === 0.1, JSON.stringify(on.reach));
    assert(Math.abs(on.reach.t_deadline_s - 11.75) < 1e-12 && on.reach.deadline_s === 3 && on.reach.clock_s === 1.25, JSON.stringify(on.reach));
    assert(channels(on).reach_radius_m === 0.25, 'radius channel');
    // Inactive: no ball, even though a barrier inversion would give one.
    assert(normSample({ sim_time_s: 10, behaviour_name: 'reach', tcp_pos_m: [0.3, 0, 0], target_m: [0, 0, 0], stl_barrier: 0.01, reach_active: false, reach_center_m: [0, 0, 0], reach_radius_m: 0 }).reach === undefined, 'inactive');
    assert(normSample({ sim_time_s: 1, reach_active: true, reach_center_m: [NaN, 0, 0], reach_radius_m: 0.2 }).reach === undefined, 'malformed centre');
  }],
  ['protocol: event buttons come from the description\'s event list (fallback: proposition sources)', () => {
    const sc = normDescription({ scenario: 'w', propositions: [{ name: 'stain', kind: 'uncontrollable', source: 'stain_camera' }], events: ['set', 'place_stain', 'clear_stain', 'drop_object', 'push', 'gesture'], scene: { world: { objects: [{ name: 'towel', kind: 'towel', position_m: [0, 0, 0] }] } } });
    assert(JSON.stringify(sc.events.map((e) => e.kind)) === '["clear_stain","drop_object","gesture"]', JSON.stringify(sc.events));
    assert(sc.events[1].label === 'drop towel' && sc.stains === true && sc.eventsListed === true, JSON.stringify(sc.events));
    const none = normDescription({ scenario: 'w', propositions: [{ name: 'stain', kind: 'uncontrollable', source: 'stain_camera' }], events: ['set', 'push'] });
    assert(none.events.length === 0 && none.stains === false, 'an explicit list overrides the sources');
    const old = normDescription({ scenario: 'w', propositions: [{ name: 'stain', kind: 'uncontrollable', source: 'stain_camera' }, { name: 'p', kind: 'uncontrollable', source: 'presence' }] });
    assert(JSON.stringify(old.events.map((e) => e.kind)) === '["clear_stain","person_enters","person_leaves"]' && old.stains, JSON.stringify(old.events));
  }],
  ['protocol: status bits the server does not name become flags (teach, recording)', () => {
    const f = normSample({ sim_time_s: 1, status: (1 << 10) | (1 << 11) | (1 << 7), status_flags: ['pushing'] });
    assert(JSON.stringify(f.flags) === '["pushing","teach","recording"]', JSON.stringify(f.flags));
    assert(JSON.stringify(normSample({ sim_time_s: 1, status: 1 << 3 }).flags) === '["deadline_missed"]', 'trace rows: bits only');
    assert(normSample({ sim_time_s: 1 }).flags === undefined, 'no status at all');
    assert(JSON.stringify(normSample({ sim_time_s: 1, status: 0, status_flags: [], faulted: true }).flags) === '["faulted"]', 'faulted');
  }],
  ['protocol: trace rows carry the stain, the object and the gripper for replays', () => {
    normDescription({ scenario: 'w', propositions: [], scene: { board: { center_m: [0.5, 0], size_m: [0.5, 0.8], surface_z_m: 0.2 } } });
    const row = normSample({ t_s: 3, behaviour: -1, stain_present: true, stain_detected: true, stain_box_m: [0.4, 0, 0.5, 0.1], stain_covered: 0.5, object_state: 2, object_pos_m: [0.5, 0.1, 0.3], gripper_width_m: 0.04 });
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
