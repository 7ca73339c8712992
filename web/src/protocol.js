// The one place that knows the server's wire protocol (docs/protocol.md, v1): WebSocket
// messages (`op`), REST endpoints, and their normalisation into the streams the panels read
// ('scenario', 'automaton', 'session', 'sample', 'frame', 'notification', 'reset').
// Also reads trace rows of batch runs (the runtime's Frame fields: bitmask σ, behaviour index)
// into the same normalised sample, with the decoding context of their scenario's description
// (no module-level state: `normDescription(d).decoding` is passed along). Unknown or malformed
// messages are counted and ignored. The vocabulary (event wire tags, timeline words, labels,
// composer examples; the run controls and their arguments) is the server's (`vocabulary` in
// the description); timelines are parsed by the server (`POST /api/runs` takes the
// composer's text). Must not touch the DOM.

import { get, post, del, authorizedUrl } from './api.js';

export const WS_PATH = '/ws';
export const ROBOT_URDF = '/api/robot/urdf';
export const RATE_HZ = 30;

const num = (v) => (typeof v === 'number' && Number.isFinite(v) ? v : undefined);
const vec3 = (v) => (Array.isArray(v) && v.length >= 3 && v.slice(0, 3).every((x) => typeof x === 'number' && Number.isFinite(x)) ? v.slice(0, 3) : undefined);
/** A unit quaternion [w, x, y, z] (normalised), or undefined when not four finite numbers of non-zero norm. */
const quat = (v) => {
  if (!Array.isArray(v) || v.length !== 4 || !v.every((x) => typeof x === 'number' && Number.isFinite(x))) return undefined;
  const n = Math.hypot(v[0], v[1], v[2], v[3]);
  return n > 1e-9 ? v.map((x) => x / n) : undefined;
};

/** Decoding context without a description: names stay as sent, indices become `#i`. */
const NO_DECODING = Object.freeze({ uncontrollable: [], controllable: [], cbfNames: [], boardZ: 0 });
/** Wire tags that have their own controls (toggles, board click, drag), not an event button. */
const OWN_CONTROLS = new Set(['set', 'place_stain', 'push']);

// --- description → scenario ----------------------------------------------------------------

/**
 * Normalised scenario: {name, title, spec, propositions, events, vocabulary, controls, scene, stains,
 * decoding}. `decoding` is what samples of this scenario need (σ bit orders, safety-set names,
 * board height): pass it to `normSample`.
 */
export function normDescription(d) {
  if (!d || typeof d !== 'object') return null;
  const props = (d.propositions ?? []).map((p) => ({
    name: String(p.name),
    kind: /^u/i.test(p.kind ?? '') ? 'uncontrollable' : 'controllable',
    source: p.source ?? p.behaviour ?? '',
    behaviour: p.behaviour,
    user_settable: (p.source ?? '') === 'user',
    group: p.group,
  }));
  // Bit order of σ_u / σ_c bitmasks (trace rows): the runtime's `bit`, else list order.
  const byBit = (kind) => {
    const list = (d.propositions ?? []).filter((p) => (p.kind ?? '').startsWith(kind));
    const names = [];
    list.forEach((p, i) => (names[typeof p.bit === 'number' ? p.bit : i] = p.name));
    return names;
  };
  const decoding = {
    uncontrollable: byBit('u'),
    controllable: byBit('c'),
    cbfNames: Array.isArray(d.cbf_names) ? d.cbf_names.map(String) : [],
    boardZ: d.scene?.board?.surface_z_m ?? 0,
  };
  // The server's vocabulary: every event word with what acts here, its label and an example,
  // and the run controls (pause, resume, reset, step, speed) with their arguments and ranges.
  const vocabulary = (Array.isArray(d.vocabulary) ? d.vocabulary : []).filter((w) => w && typeof w.wire === 'string');
  const acting = vocabulary.filter((w) => w.class === 'event' && w.applicable);
  const seen = new Set();
  const events = acting.filter((w) => !OWN_CONTROLS.has(w.wire) && !seen.has(w.wire) && seen.add(w.wire)).map((w) => ({ kind: w.wire, label: w.label ?? w.wire }));
  return {
    name: d.scenario ?? d.name ?? '',
    title: d.title ?? (typeof d.description === 'string' ? d.description : ''),
    spec: d.formula ?? '',
    // Environment assumptions (`assume`): the game is played on (∧ assume) -> spec.
    assume: Array.isArray(d.assume) ? d.assume.map(String) : [],
    propositions: props,
    events,
    vocabulary,
    controls: vocabulary.filter((w) => w.class === 'control'),
    stains: acting.some((w) => w.wire === 'place_stain'),
    scene: normScene(d.scene),
    automaton: d.automaton,
    board: d.scene?.board,
    analysis: normAnalysis(d.analysis),
    realizability: normRealizability(d.realizability),
    safety: Array.isArray(d.safety) ? d.safety : [],
    decoding,
    raw: d,
  };
}

/**
 * The runtime's SceneSpec → objects for the 3D panel: the board (clickable, the stain's
 * plane), the robot crate's solids ({name, role, shape: {type: box|sphere|capsule|cylinder|
 * plane, ...}}), graspable objects and named points.
 */
export function normScene(s) {
  if (!s || typeof s !== 'object') return [];
  if (Array.isArray(s)) return s;
  const out = [];
  const board = s.board;
  if (board && Array.isArray(board.center_m)) {
    out.push({ kind: 'board', name: 'board', position: [board.center_m[0], board.center_m[1], board.surface_z_m ?? 0], size: [...(board.size_m ?? [0.5, 0.5]), 0.02] });
  }
  const world = s.world ?? s;
  if (typeof world.floor_z_m === 'number') out.push({ kind: 'floor', z: world.floor_z_m });
  for (const so of world.solids ?? world.solid ?? []) {
    if (board && so.name === 'board') continue; // drawn as the clickable board above
    const shape = typeof so.shape === 'object' && so.shape ? so.shape : null;
    if (!shape) continue;
    out.push({ kind: 'solid', name: so.name ?? '', role: so.role ?? 'support', shape });
  }
  for (const ob of world.objects ?? []) {
    if (vec3(ob.position_m)) out.push({ kind: 'object', name: ob.name, object: ob.kind, shape: { type: 'box', center_m: ob.position_m, half_extents_m: ob.half_extents_m ?? [0.05, 0.02, 0.015] } });
  }
  for (const [name, p] of Object.entries(s.points ?? {})) if (vec3(p)) out.push({ kind: 'point', name, position: p });
  return out;
}

// --- frames ------------------------------------------------------------------------------------

const setOf = (v, names) => {
  // σ as a list of true names (WS frames) or a bitmask over `names` (runtime trace rows).
  if (Array.isArray(v)) {
    const o = {};
    for (const n of names) o[n] = false;
    for (const n of v) o[n] = true;
    return o;
  }
  if (typeof v === 'number') {
    const o = {};
    names.forEach((n, i) => (o[n] = Math.floor(v / 2 ** i) % 2 === 1));
    return o;
  }
  if (v && typeof v === 'object') return v;
  return undefined;
};

/**
 * Normalised sample (one time point) from a WS frame or a trace row; `dec` is the decoding
 * context of its scenario (`normDescription(d).decoding`).
 */
export function normSample(raw, dec = NO_DECODING) {
  if (!raw || typeof raw !== 'object') return null;
  const t = num(raw.sim_time_s ?? raw.t_s ?? raw.t);
  if (t === undefined) return null;
  const rt = raw;
  const tcp = vec3(rt.tcp_pos_m);
  const v = vec3(rt.tcp_vel_mps);
  const xr = vec3(rt.xdot_ref_mps);
  // Names from the server when it resolved them, else from the description's bit order.
  let behaviour = 'behaviour_name' in rt ? rt.behaviour_name ?? 'idle' : rt.behaviour;
  if (typeof behaviour === 'number') behaviour = behaviour < 0 ? 'idle' : dec.controllable[behaviour] ?? `#${behaviour}`;
  const target = vec3(rt.target_m);
  const stl = num(rt.stl_barrier ?? rt.stl_b);
  const s = {
    seq: num(raw.seq ?? raw.tick),
    t_s: t,
    q: Array.isArray(rt.q_rad) ? rt.q_rad : undefined,
    gripper_m: num(rt.gripper_width_m ?? rt.gripper?.width_m ?? rt.gripper_m),
    tcp,
    // Tool orientation measured and the one the orientation DS tracks (a learned motion's q*(φ)).
    tcp_quat: quat(rt.tcp_quat),
    tcp_quat_desired: quat(rt.tcp_quat_desired),
    tcp_vel: v,
    speed_mps: v ? Math.hypot(v[0], v[1], v[2]) : undefined,
    ref_speed_mps: xr ? Math.hypot(xr[0], xr[1], xr[2]) : undefined,
    target,
    behaviour: behaviour ?? undefined,
    state: num(rt.automaton_state),
    plan: rt.plan && typeof rt.plan === 'object' ? { prefix: rt.plan.prefix ?? [], cycle: rt.plan.cycle ?? [], strategyWalk: rt.plan.strategy_walk === true } : undefined,
    sigma_u: setOf(rt.sigma_u_names ?? rt.sigma_u, dec.uncontrollable),
    sigma_c: setOf(rt.sigma_c_names ?? rt.sigma_c, dec.controllable),
    flags: normFlags(rt),
    cbf: normCbf(rt, dec),
    clf_v: num(rt.clf_v ?? rt.clf),
    stl_b: stl,
    // The largest QP time since the previous frame, so a one-tick spike is not decimated away.
    qp_us: num(rt.qp_time_max_us ?? rt.qp_time_us),
    loop: normLoop(raw.loop),
    session: raw.paused !== undefined ? { paused: !!raw.paused, speed: raw.speed } : undefined,
    stains: normStains(rt, dec),
    eraser: normObject(rt),
    force_n: vec3(rt.external_force_n ?? rt.force_n),
    contact: normContact(rt),
    status: num(rt.status),
  };
  s.reach = normReach(rt);
  return s;
}

/** Bits of the runtime's `status` (server/runtime/src/frame.rs `status`), for names the server does not send. */
const STATUS_BITS = ['deadlock', 'replanned', 'mixing', 'deadline_missed', 'qp_fallback', 'non_finite', 'unsafe', 'pushing', 'gripper_closed', 'person_present', 'teach', 'recording', 'off_plan'];

/** Status flag names: the server's `status_flags` plus any bit of `status` it did not name. */
function normFlags(rt) {
  const named = Array.isArray(rt.status_flags) ? rt.status_flags.filter((x) => typeof x === 'string') : [];
  const bits = num(rt.status);
  if (!named.length && bits === undefined && !rt.faulted) return Array.isArray(rt.status_flags) ? [] : undefined;
  const out = [...named];
  if (bits !== undefined) STATUS_BITS.forEach((n, i) => { if (Math.floor(bits / 2 ** i) % 2 === 1 && !out.includes(n)) out.push(n); });
  if (rt.faulted) out.push('faulted');
  return out;
}

function normLoop(l) {
  if (!l || typeof l !== 'object') return undefined;
  return { rtf: num(l.real_time_factor), late_p50_us: num(l.lateness_p50_us), late_p99_us: num(l.lateness_p99_us), late_max_us: num(l.lateness_max_us), overruns: num(l.overruns), ticks: num(l.ticks) };
}

/**
 * Safety CBF values by set name: the server's `cbf_sets` (WS frames), the runtime's `cbf` array
 * (trace rows: first `cbf_count` entries, named by the description's `cbf_names`), or just the
 * minimum (`cbf_min`) when no set is counted.
 */
function normCbf(rt, dec) {
  // The server's by-name copy (WS frames) first, else the runtime's array (trace rows).
  if (rt.cbf_sets && typeof rt.cbf_sets === 'object' && !Array.isArray(rt.cbf_sets)) {
    const o = {};
    for (const k in rt.cbf_sets) if (num(rt.cbf_sets[k]) !== undefined) o[k] = rt.cbf_sets[k];
    if (Object.keys(o).length || Array.isArray(rt.cbf)) return o; // {} while no set is evaluated (teach mode)
  }
  if (Array.isArray(rt.cbf)) {
    const n = Math.min(rt.cbf.length, num(rt.cbf_count) ?? (dec.cbfNames.length || rt.cbf.length));
    if (n > 0) {
      const o = {};
      for (let i = 0; i < n; i++) if (num(rt.cbf[i]) !== undefined) o[dec.cbfNames[i] ?? `set_${i + 1}`] = rt.cbf[i];
      return o;
    }
  }
  return num(rt.cbf_min) !== undefined ? { min: rt.cbf_min } : undefined;
}

/**
 * The reach ball: the runtime's `reach_*` fields while `reach_active` (centre x*, radius
 * √(ε² + γ(t)), deadline and STL clock counted from the switch).
 */
function normReach(rt) {
  if (!rt.reach_active || !vec3(rt.reach_center_m) || num(rt.reach_radius_m) === undefined) return undefined;
  const deadline = num(rt.reach_deadline_s);
  const clock = num(rt.reach_clock_s);
  const t = num(rt.sim_time_s ?? rt.t_s ?? rt.t);
  return {
    center: vec3(rt.reach_center_m),
    radius_m: rt.reach_radius_m,
    deadline_s: deadline,
    clock_s: clock,
    // Sim time of the deadline: the clock started at the switch.
    t_deadline_s: deadline !== undefined && clock !== undefined ? t - clock + deadline : undefined,
  };
}

function normStains(rt, dec) {
  if (Array.isArray(rt.stains)) return rt.stains.map((st) => ({ center: vec3(st.center_m ?? st.position_m), radius_m: st.radius_m, detected: st.detected }));
  const st = rt.stain;
  if (st && typeof st === 'object') {
    if (st.present === false) return [];
    if (Array.isArray(st.box_m)) return [boxStain(st.box_m, st.detected, st.covered, dec.boardZ)];
    if (vec3(st.center_m ?? st.position_m)) return [{ center: vec3(st.center_m ?? st.position_m), radius_m: st.radius_m, detected: st.detected, covered: st.covered }];
  }
  // The box is the camera's detection: before the camera latency has passed there is a stain
  // but no box yet (the 3D view draws it where it was placed).
  if (rt.stain_present && Array.isArray(rt.stain_box_m)) return [rt.stain_detected ? boxStain(rt.stain_box_m, true, rt.stain_covered, dec.boardZ) : { detected: false }];
  return [];
}

function boxStain(b, detected, covered, z) {
  return { center: [(b[0] + b[2]) / 2, (b[1] + b[3]) / 2, z], size: [Math.abs(b[2] - b[0]), Math.abs(b[3] - b[1])], detected, covered };
}

function normObject(rt) {
  const o = rt.eraser ?? rt.object;
  if (o && typeof o === 'object' && vec3(o.position_m)) return { position: vec3(o.position_m), held: !!o.held };
  // The runtime's object_state: 0 none, 1 held, 2 falling, 3 resting.
  if (num(rt.object_state) !== undefined && vec3(rt.object_pos_m)) return { position: vec3(rt.object_pos_m), held: rt.object_state === 1, none: rt.object_state === 0 };
  return undefined;
}

/**
 * Contact with the scene's solids (server/runtime/src/frame.rs `contact_*`): the total force's
 * magnitude (N), the tool's normal force (N, what a wipe presses with) and the deepest
 * penetration (m). WS frames and trace rows carry the same fields.
 */
function normContact(rt) {
  const f = vec3(rt.contact_force_n);
  const tool = num(rt.contact_tool_normal_n);
  const pen = num(rt.contact_penetration_m);
  if (!f && tool === undefined && pen === undefined) return undefined;
  return { force_n: f ? Math.hypot(f[0], f[1], f[2]) : undefined, tool_normal_n: tool, penetration_m: pen };
}

/** Numeric channels of a sample for the History (CSV export takes these columns). */
export function channels(s) {
  const out = { clf_v: s.clf_v, stl_b: s.stl_b, qp_us: s.qp_us, speed_mps: s.speed_mps, ref_speed_mps: s.ref_speed_mps, state: s.state, reach_radius_m: s.reach?.radius_m };
  if (s.cbf) for (const k in s.cbf) out[`cbf:${k}`] = s.cbf[k];
  if (s.tcp) [out.tcp_x_m, out.tcp_y_m, out.tcp_z_m] = s.tcp;
  if (s.contact) {
    out.contact_n = s.contact.force_n;
    out.contact_tool_n = s.contact.tool_normal_n;
    out.contact_pen_mm = s.contact.penetration_m === undefined ? undefined : s.contact.penetration_m * 1000;
  }
  return out;
}

/** Decode one WS message onto the bus. */
export function decode(msg, bus, stats) {
  switch (msg?.op) {
    case 'hello':
      stats.protocol = msg.protocol;
      if (msg.description) emitDescription(msg.description, bus);
      if (msg.session) bus.emit('session', { paused: !!msg.session.paused, speed: msg.session.speed });
      return;
    case 'description':
      emitDescription(msg.description, bus);
      bus.emit('reset', {});
      return;
    case 'frame': {
      const s = normSample(msg, bus.get('scenario')?.decoding);
      if (!s) {
        stats.bad = (stats.bad ?? 0) + 1;
        return;
      }
      const last = bus.get('frame');
      if (last && s.t_s < last.t_s - 1e-6) bus.emit('reset', {}); // the session restarted
      bus.emit('sample', s);
      bus.emit('frame', s);
      if (s.session) {
        const cur = bus.get('session');
        if (!cur || cur.paused !== s.session.paused || cur.speed !== s.session.speed) bus.emit('session', s.session);
      }
      return;
    }
    case 'notification':
      bus.emit('notification', msg);
      return;
    case 'ack':
      bus.emit('ack', msg);
      return;
    case 'error':
      bus.emit('server-error', msg);
      return;
    default:
      stats.unknown = (stats.unknown ?? 0) + 1;
  }
}

function emitDescription(d, bus) {
  const sc = normDescription(d);
  if (!sc) return;
  bus.emit('scenario', sc);
  if (sc.automaton) bus.emit('automaton', sc.automaton);
}

// --- commands and REST ---------------------------------------------------------------------------

/** REST and command actions; `scenario()` gives the live normalised scenario (its partition). */
export function makeActions({ scenario = () => null } = {}) {
  const command = (c) => post('/api/session/commands', c);
  const names = (kind) => (scenario()?.propositions ?? []).filter((p) => p.kind === kind).map((p) => p.name);
  // The live scenario's exclusive groups (uncontrollables sharing a `group`) and its `assume`
  // formulas, assumptions of its game: a check of an edit plays the game the session would.
  const groups = () => {
    const by = new Map();
    for (const p of scenario()?.propositions ?? []) if (p.kind === 'uncontrollable' && p.group) by.set(p.group, [...(by.get(p.group) ?? []), p.name]);
    return [...by.values()].filter((g) => g.length > 1);
  };
  return {
    setProp: (prop, value) => command({ type: 'set', prop, value }),
    event: (kind) => command({ type: kind }),
    // The runtime's stain: a box on the board plane (centre x, y and extent), here a square.
    placeStain: (position_m, radius_m) => command({ type: 'place_stain', center_m: [position_m[0], position_m[1]], size_m: [2 * radius_m, 2 * radius_m] }),
    push: (force_n, duration_s) => command({ type: 'push', force_n, duration_s }),
    // A run control of the served vocabulary with its arguments (`step` {ticks}, `speed` {factor}).
    control: (word, args = {}) => command({ ...args, type: word }),
    checkSpec: (formula) => post('/api/specs/check', { formula, uncontrollable: names('uncontrollable'), controllable: names('controllable'), exclusive: groups(), assume: scenario()?.assume ?? [] }).then(normCheck),
    applySpec: (formula) => post('/api/session/load', { formula }).then((r) => ({ description: r?.description })).catch((err) => {
      err.diagnostics = normCheck({ diagnostics: Array.isArray(err.details) ? err.details : [] }).diagnostics;
      throw err;
    }),
    listScenarios: () => get('/api/scenarios'),
    loadScenario: (scenario) => post('/api/session/load', { scenario }),
    // Restart the live scenario playing the environment's counter-strategy (unrealizable specs).
    playCounterStrategy: (horizon_s = 60) => post('/api/session/counter-strategy', { horizon_s }),
    // The timeline text (composer lines, TOML or JSON) is the server's to parse.
    submitRun: ({ scenario, timeline, duration, seed }) => post('/api/runs', { scenario, timeline, duration_s: duration, seed }),
    listRuns: () => get('/api/runs').then((r) => (Array.isArray(r) ? r : r?.runs ?? [])),
    deleteRun: (id) => del(`/api/runs/${encodeURIComponent(id)}`),
    traceUrl: (id, format) => authorizedUrl(`/api/runs/${encodeURIComponent(id)}/trace?format=${format}`),
    fetchTrace: (id) => get(`/api/runs/${encodeURIComponent(id)}/trace?format=json`, { timeoutMs: 60000 }),
    getRun: (id) => get(`/api/runs/${encodeURIComponent(id)}`),
    // Sweeps: the body of `rtlplan sweep` (runs, seed, duration_s, events | random_events).
    startSweep: (body) => post('/api/sweeps', body),
    getSweep: (id) => get(`/api/sweeps/${encodeURIComponent(id)}`),
    listSweeps: () => get('/api/sweeps').then((r) => (Array.isArray(r) ? r : [])),
    deleteSweep: (id) => del(`/api/sweeps/${encodeURIComponent(id)}`),
    getScenario: (name) => get(`/api/scenarios/${encodeURIComponent(name)}`),
    // HOA v1 text → the GUI's AutomatonJson (422 with line/column details on a bad file).
    automatonFromHoa: (text) => post('/api/automata/hoa', String(text), { timeoutMs: 30000 }),
    // Composer templates from the served vocabulary: `set`/`clear` per user proposition, the
    // others as the server's example line.
    timelineKinds: (sc) => (sc?.vocabulary ?? []).filter((w) => w.class === 'event' && w.applicable).flatMap((w) => (w.wire === 'set'
      ? (sc.propositions ?? []).filter((p) => p.kind === 'uncontrollable' && p.user_settable).map((p) => ({ label: `${w.timeline} ${p.name}`, template: `${w.timeline} ${p.name}` }))
      : w.example ? [{ label: w.label ?? w.timeline, template: w.example }] : [])),
    teach: {
      state: () => get('/api/teach'),
      mode: (on) => post('/api/teach/mode', { on }),
      // Hold the tool tilted from tool down (about base x, then y, degrees; teach mode only).
      tool: (tiltDeg) => post('/api/teach/tool', { tilt_deg: tiltDeg }),
      startRecording: () => post('/api/teach/demos/start'),
      stopRecording: () => post('/api/teach/demos/stop'),
      deleteDemo: (id) => del(`/api/teach/demos/${encodeURIComponent(id)}`),
      learn: (name, demos) => post('/api/teach/learn', { name, demos }),
      job: (id) => get(`/api/teach/jobs/${encodeURIComponent(id)}`),
      bind: (motion, proposition) => post('/api/teach/bind', { motion, proposition }),
    },
  };
}

/**
 * Assumption-1 report, from the planner's Analysis ({assumption1, violations: [{state, env,
 * witness}], reachable_states, pairs_deadlock, unused_propositions, never_chosen, ...}) or the
 * protocol's {holds, violations}.
 */
export function normAnalysis(a) {
  if (!a || typeof a !== 'object') return undefined;
  const ok = !!(a.holds ?? a.assumption1 ?? a.ok);
  const violations = (a.violations ?? []).map((v) => {
    if (typeof v !== 'object' || v === null) return String(v);
    const env = Array.isArray(v.env) ? `{${v.env.join(', ')}}` : '';
    const path = Array.isArray(v.witness) ? v.witness.map((w) => `${w.behaviour}→q${w.state}`).join(' ') : '';
    return `q${v.state} deadlocks under σ_u=${env}${path ? `; reached by ${path}` : ''}`;
  });
  const facts = [];
  if (a.reachable_states !== undefined) facts.push(`${a.reachable_states} reachable states`);
  if (a.pairs_plan !== undefined) facts.push(`${a.pairs_plan} (state, σ_u) pairs with a plan, ${a.pairs_deadlock ?? 0} without`);
  if (a.unsatisfiable) facts.push('UNSATISFIABLE');
  if (a.unsatisfiable_one_hot) facts.push('unsatisfiable with one behaviour at a time');
  if (a.unused_propositions?.length) facts.push(`unused: ${a.unused_propositions.join(', ')}`);
  if (a.never_chosen?.length) facts.push(`never chosen: ${a.never_chosen.join(', ')}`);
  return { ok, violations, summary: facts.join(' · ') };
}

/**
 * Realizability (issue 12), from the planner's Guarantees ({verdict, method, winning_pairs,
 * pairs, losing_states, depends_on_assumptions, depends_on_groups, strategy, region_over, region_cut,
 * counting_nodes, parity_progress, counter_strategy: {story, ...}}): the verdict, the losing states (the automaton view colours
 * them), the strategy the planner follows (table | counting | parity | none), what the winning
 * region is counted over (the automaton's states, or the parity automaton's when only the
 * parity game decided) and the
 * counter-strategy's story.
 */
export function normRealizability(g) {
  if (!g || typeof g !== 'object' || typeof g.verdict !== 'string') return undefined;
  const pairs = Number.isFinite(g.pairs) ? g.pairs : undefined;
  return {
    verdict: g.verdict,
    method: g.method?.kind ?? '',
    winning: Number.isFinite(g.winning_pairs) ? g.winning_pairs : undefined,
    pairs,
    losingStates: Array.isArray(g.losing_states) ? g.losing_states.filter(Number.isInteger) : [],
    dependsOnAssumptions: g.depends_on_assumptions ?? null,
    dependsOnGroups: g.depends_on_groups ?? null,
    strategy: ['table', 'counting', 'parity', 'none'].includes(g.strategy) ? g.strategy : null,
    regionOver: ['automaton', 'parity_automaton', 'guaranteed_runs'].includes(g.region_over) ? g.region_over : null,
    // The guaranteed runs' search was cut (bound or budget): `winning` is a lower bound.
    regionCut: g.region_cut === true,
    countingNodes: Number.isFinite(g.counting_nodes) ? g.counting_nodes : null,
    // The guarantee in sessions (the measurement-lag game): the Description's `in_sessions`, or
    // the spec check's `lag` report.
    inSessions: ['realizable', 'unrealizable', 'unknown'].includes(g.in_sessions ?? g.lag?.verdict) ? (g.in_sessions ?? g.lag.verdict) : null,
    inSessionsMethod: (g.in_sessions_method ?? g.lag?.method)?.kind ?? '',
    story: typeof g.counter_strategy?.story === 'string' ? g.counter_strategy.story : '',
    counter: !!g.counter_strategy,
  };
}

/** Normalised check result: {rtl, diagnostics:[{from_byte,to_byte,line,column,code,text,message,severity}], assumption1, stats, automaton}. */
export function normCheck(raw) {
  const r = raw ?? {};
  const diagnostics = (Array.isArray(r.diagnostics) ? r.diagnostics : []).map((d) => ({
    from_byte: d.span?.start,
    to_byte: d.span?.end,
    line: d.line,
    column: d.column,
    code: d.code,
    // The server's message alone, and with its code for the editor's tooltip.
    text: d.message ?? String(d),
    message: d.code && !String(d.message ?? '').includes(`[${d.code}]`) ? `${d.message} [${d.code}]` : d.message ?? String(d),
    // CodeMirror knows error / warning / info; the server also says note.
    severity: d.severity === 'note' ? 'info' : d.severity ?? 'error',
  }));
  return {
    ok: r.ok,
    rtl: r.rtl,
    strict: r.strict,
    diagnostics,
    assumption1: normAnalysis(r.assumption1 ?? r.analysis),
    realizability: normRealizability(r.realizability),
    stats: r.stats,
    automaton: r.automaton,
  };
}
