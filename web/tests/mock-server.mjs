#!/usr/bin/env node
// Dev aid, NOT used by the test suite: a stand-in that speaks docs/protocol.md v1 with a toy
// kinematic "robot" (the TCP walks to targets), so the dashboard and the browser tests can be
// exercised before the real server runs. Same CLI as `rtlplan serve`:
//   RTLPLAN_BIN=web/tests/mock-server.mjs node web/tests/run.mjs
// Nothing here models the paper; every number is made up.

import http from 'node:http';
import crypto from 'node:crypto';
import { readFileSync, existsSync } from 'node:fs';
import { join, extname, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const dist = join(here, '../dist');
const urdf = join(here, '../../server/robot/urdf/panda.urdf');
const bind = process.argv[process.argv.indexOf('--bind') + 1] ?? '127.0.0.1:8080';
const [host, port] = bind.split(':');

const U = ['left', 'right', 'stain', 'eraser'];
const C = ['wipe_left', 'wipe_right', 'reach_stain', 'wipe_stain'];
const FORMULA = 'G(left -> F wipe_left) & G(right -> F wipe_right) & G(stain -> F reach_stain)';
const aut = { aps: [...U, ...C], initial: 0, deterministic: false, states: [0, 1, 2, 3].map((id) => ({ id, accepting: id > 0 })),
  edges: [[0, 1, 'left & wipe_left'], [0, 2, 'right & wipe_right'], [1, 2, 'right & wipe_right'], [2, 1, 'left & wipe_left'], [1, 3, 'stain & reach_stain'], [2, 3, 'stain & reach_stain'], [3, 1, '!stain & left'], [3, 2, '!stain & right'], [1, 1, 'left'], [2, 2, 'right'], [3, 3, 'stain']].map(([src, dst, label]) => ({ src, dst, label, cubes: [] })) };
const board = { center_m: [0.5, 0.0], size_m: [0.5, 0.8], surface_z_m: 0.2 };
// The runtime's Description (server/runtime/src/describe.rs), as the real server sends it.
const description = () => ({ scenario: 'whiteboard', description: 'mock whiteboard', formula, automaton: aut,
  propositions: [...U.map((name, bit) => ({ name, kind: 'uncontrollable', bit, source: bit < 2 ? 'user' : bit === 2 ? 'stain_camera' : 'gripper_object', group: bit < 2 ? 'side' : null })), ...C.map((name, bit) => ({ name, kind: 'controllable', bit, behaviour: name === 'reach_stain' ? 'reach' : name === 'wipe_stain' ? 'cover' : 'track' }))],
  behaviours: C.map((name) => ({ name, kind: { type: name === 'reach_stain' ? 'reach' : 'track' } })),
  scene: { board, points: { home: [0.4, 0, 0.45] }, world: { name: 'whiteboard', floor_z_m: -0.9, objects: [{ name: 'eraser', kind: 'eraser', mass_kg: 0.1, half_extents_m: [0.06, 0.025, 0.015], position_m: [0.78, 0, 0.2] }],
    solids: [{ name: 'board', role: 'support', shape: { type: 'box', center_m: [0.5, 0, 0.19], half_extents_m: [0.25, 0.4, 0.01] } }, { name: 'table', role: 'support', shape: { type: 'box', center_m: [0.5, 0, -0.36], half_extents_m: [0.4, 0.6, 0.54] } }, { name: 'bowl', role: 'obstacle', shape: { type: 'cylinder', center_m: [0.3, 0.45, 0.25], radius_m: 0.08, half_height_m: 0.05 } }] } },
  safety: [{ kind: 'box', name: 'workspace', min_m: [0.2, -0.5, 0.15], max_m: [0.8, 0.5, 0.8] }],
  analysis: { states: 4, reachable_states: 4, env_valuations: 4, pairs_plan: 16, pairs_deadlock: 0, assumption1: true, violations: [], unsatisfiable: false, unsatisfiable_one_hot: false, unused_propositions: [], never_chosen: [] } });

let formula = FORMULA;
let st = null;
function reset() {
  st = { t: 0, seq: 0, paused: false, speed: 1, sigma: { left: false, right: true }, tcp: [0.5, 0, 0.3], stain: null, state: 1 };
}
reset();
const clients = new Set();
const runs = new Map();
let nextRun = 1;

function behaviour() {
  if (st.stain) return Math.hypot(st.tcp[0] - st.stain.c[0], st.tcp[1] - st.stain.c[1]) > 0.02 && !st.stain.reached ? 'reach_stain' : 'wipe_stain';
  return st.sigma.right ? 'wipe_right' : 'wipe_left';
}
function step(dt) {
  st.t += dt;
  const b = behaviour();
  let target;
  if (b === 'reach_stain') target = [st.stain.c[0], st.stain.c[1], board.surface_z_m];
  else if (b === 'wipe_stain') {
    st.stain.reached = true;
    st.stain.covered += dt / 3;
    target = [st.stain.c[0] + 0.03 * Math.sin(st.t * 6), st.stain.c[1] + 0.03 * Math.cos(st.t * 6), board.surface_z_m];
    if (st.stain.covered >= 1) st.stain = null;
  } else target = [0.5 + 0.08 * Math.cos(st.t), (st.sigma.right ? -0.2 : 0.2) + 0.1 * Math.sin(st.t), board.surface_z_m];
  const d = target.map((v, i) => v - st.tcp[i]);
  const n = Math.hypot(...d);
  const v = Math.min(0.3, n / dt) ;
  st.vel = n > 1e-9 ? d.map((x) => (x / n) * v) : [0, 0, 0];
  st.tcp = st.tcp.map((x, i) => x + st.vel[i] * dt);
  st.target = target;
  st.state = b === 'reach_stain' || b === 'wipe_stain' ? 3 : st.sigma.right ? 2 : 1;
}
// The runtime Frame plus resolved names, as server/api/src/wire.rs frame_json renders it.
function frame() {
  const b = behaviour();
  const su = [...(st.sigma.left ? ['left'] : []), ...(st.sigma.right ? ['right'] : []), ...(st.stain ? ['stain'] : [])];
  return { op: 'frame', seq: st.seq++, tick: Math.round(st.t * 1000), sim_time_s: st.t, paused: st.paused, faulted: false, speed: st.speed, q_rad: [0, -0.3 + 0.2 * st.tcp[1], 0, -2.2, 0, 2.0, 0.8], dq_rad_s: [0, 0, 0, 0, 0, 0, 0],
    tcp_pos_m: st.tcp, tcp_quat: [0, 1, 0, 0], tcp_vel_mps: st.vel ?? [0, 0, 0], xdot_ref_mps: st.vel ?? [0, 0, 0], target_m: st.target ?? [0, 0, 0], behaviour: C.indexOf(b), behaviour_name: b, automaton_state: st.state,
    sigma_u: su.reduce((m, n) => m | (1 << U.indexOf(n)), 0), sigma_u_names: su, sigma_c: 1 << C.indexOf(b), sigma_c_names: [b], status_flags: st.stain ? ['replanned'] : [],
    plan: { prefix: [st.state], cycle: [st.state] }, clf: 0.01, cbf_min: st.tcp[2] - board.surface_z_m + 0.01, stl_barrier: b === 'reach_stain' ? 0.01 : 0, mixing_beta: 1, qp_time_us: 40 + 10 * Math.random(), status: 0,
    gripper_width_m: 0.02, object_state: 1, object_pos_m: st.tcp, stain_present: !!st.stain, stain_detected: !!st.stain, stain_box_m: st.stain ? [st.stain.c[0] - st.stain.r, st.stain.c[1] - st.stain.r, st.stain.c[0] + st.stain.r, st.stain.c[1] + st.stain.r] : [0, 0, 0, 0], stain_covered: st.stain?.covered ?? 0,
    external_force_n: st.push && st.push.until > st.t ? st.push.f : [0, 0, 0], env_value: 0,
    loop: { lateness_p50_us: 3, lateness_p99_us: 50, lateness_max_us: 200, overruns: 0, skipped_ticks: 0, ticks: Math.round(st.t * 1000), real_time_factor: st.speed, step_mean_us: 20, step_max_us: 80 } };
}
setInterval(() => {
  if (!st.paused) for (let i = 0; i < 33 * st.speed; i++) step(0.001);
  const f = JSON.stringify(frame());
  for (const c of clients) wsSend(c, f);
}, 33);

function apply(c) {
  switch (c?.type) {
    case 'set': if (!['left', 'right'].includes(c.prop)) return 'unknown_proposition'; st.sigma[c.prop] = !!c.value; if (c.value) st.sigma[c.prop === 'left' ? 'right' : 'left'] = false; return null;
    case 'place_stain': st.stain = { c: c.center_m, r: Math.max(...c.size_m) / 2, covered: 0 }; return null;
    case 'pause': st.paused = true; return null;
    case 'resume': st.paused = false; return null;
    case 'reset': reset(); return null;
    case 'step': for (let i = 0; i < (c.ticks ?? 1); i++) step(0.001); return null;
    case 'speed': st.speed = c.factor === 'max' ? 10 : c.factor; return null;
    case 'push': st.push = { f: c.force_n, until: st.t + c.duration_s }; return null;
    case 'drop_object': case 'drop_eraser': case 'clear_stain': return null;
    default: return 'invalid_command';
  }
}
function check(text) {
  let depth = 0;
  for (let i = 0; i < text.length; i++) { if (text[i] === '(') depth++; if (text[i] === ')') depth--; }
  if (depth !== 0 || /(->|&|\|)\s*$/.test(text)) {
    return { ok: false, rtl: false, diagnostics: [{ severity: 'error', code: 'spec_parse_error', message: 'expected a formula', path: 'formula', span: { start: text.trimEnd().length, end: text.trimEnd().length + 1 } }], automaton: null };
  }
  return { ok: true, rtl: true, diagnostics: [], assumption1: { holds: true, violations: [] }, automaton: aut, stats: { states: 4, edges: aut.edges.length } };
}

const json = (res, code, body) => { res.writeHead(code, { 'content-type': 'application/json' }); res.end(JSON.stringify(body)); };
const server = http.createServer(async (req, res) => {
  const u = new URL(req.url, 'http://x');
  let body = '';
  for await (const chunk of req) body += chunk;
  const b = body ? JSON.parse(body) : {};
  const p = u.pathname;
  if (p === '/api/health') return json(res, 200, { status: 'ok' });
  if (p === '/api/openapi.json') return json(res, 200, { openapi: '3.1.0', paths: { '/api/health': {} } });
  if (p === '/api/robot/urdf') { res.writeHead(200, { 'content-type': 'application/xml' }); return res.end(readFileSync(urdf)); }
  if (p === '/api/scenarios') return json(res, 200, [{ name: 'whiteboard', description: 'mock', formula }]);
  if (p === '/api/scenarios/whiteboard') return json(res, 200, { name: 'whiteboard', description: 'mock', formula, source: '', propositions: description().propositions });
  if (p === '/api/specs/check') return json(res, 200, check(b.formula ?? ''));
  if (p === '/api/session/commands') { const e = apply(b); return e ? json(res, 422, { code: e, message: e, details: [] }) : json(res, 200, { applied: true, sim_time_s: st.t }); }
  if (p === '/api/session/load') {
    if (b.formula !== undefined) { const c = check(b.formula); if (!c.ok) return json(res, 422, { code: 'spec_parse_error', message: c.diagnostics[0].message, details: c.diagnostics }); formula = b.formula; }
    const d = description(); for (const c of clients) wsSend(c, JSON.stringify({ op: 'description', description: d })); return json(res, 200, { description: d });
  }
  if (p === '/api/runs' && req.method === 'POST') {
    const id = `r${String(nextRun++).padStart(6, '0')}`;
    const run = { id, status: 'queued', progress: 0, request: b, summary: null, error: null };
    runs.set(id, run);
    let k = 0;
    const timer = setInterval(() => { run.status = 'running'; run.progress = Math.min(1, (k += 0.25)); if (run.progress >= 1) { run.status = 'done'; run.summary = { verdict: 'satisfied' }; clearInterval(timer); } }, 300);
    return json(res, 202, { id });
  }
  if (p === '/api/runs') return json(res, 200, [...runs.values()].reverse());
  const m = p.match(/^\/api\/runs\/([^/]+)(\/trace)?$/);
  if (m) {
    const run = runs.get(m[1]);
    if (!run) return json(res, 404, { code: 'unknown_run', message: 'no such run', details: [] });
    if (req.method === 'DELETE') { runs.delete(m[1]); res.writeHead(204); return res.end(); }
    if (!m[2]) return json(res, 200, run);
    const frames = [];
    for (let t = 0; t < (run.request.duration_s ?? 5); t += 0.01) frames.push({ t_s: t, tcp_pos_m: [0.5, 0.2 * Math.sin(t), 0.2], tcp_vel_mps: [0, 0.2 * Math.cos(t), 0], behaviour: t > 1 ? 1 : 0, automaton_state: t > 1 ? 2 : 1, sigma_u: t > 1 ? 2 : 1, sigma_c: t > 1 ? 2 : 1, q_rad: [0, -0.3, 0, -2.2, 0, 2, 0.8], clf: 0.01, cbf_min: 0.02, qp_time_us: 30 });
    return json(res, 200, frames); // the runtime's TraceRow array
  }
  if (p.startsWith('/api/')) return json(res, 404, { code: 'not_found', message: `no route ${p}`, details: [] });
  const f = join(dist, p === '/' ? 'index.html' : p);
  if (!existsSync(f)) { res.writeHead(200, { 'content-type': 'text/html' }); return res.end(readFileSync(join(dist, 'index.html'))); }
  res.writeHead(200, { 'content-type': { '.js': 'text/javascript', '.css': 'text/css', '.html': 'text/html' }[extname(f)] ?? 'application/octet-stream' });
  res.end(readFileSync(f));
});

// Minimal RFC 6455 server side: handshake, unmasking client text frames, unfragmented sends.
server.on('upgrade', (req, sock) => {
  const key = crypto.createHash('sha1').update(`${req.headers['sec-websocket-key']}258EAFA5-E914-47DA-95CA-C5AB0DC85B11`).digest('base64');
  sock.write(`HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: ${key}\r\n\r\n`);
  clients.add(sock);
  wsSend(sock, JSON.stringify({ op: 'hello', protocol: 1, server: 'mock', rate_hz: 30, session: { paused: st.paused, speed: st.speed }, description: description() }));
  let buf = Buffer.alloc(0);
  sock.on('data', (d) => {
    buf = Buffer.concat([buf, d]);
    while (buf.length >= 6) {
      let len = buf[1] & 127;
      let off = 2;
      if (len === 126) { len = buf.readUInt16BE(2); off = 4; } else if (len === 127) { len = Number(buf.readBigUInt64BE(2)); off = 10; }
      if (buf.length < off + 4 + len) break;
      const mask = buf.subarray(off, off + 4);
      const payload = Buffer.from(buf.subarray(off + 4, off + 4 + len).map((x, i) => x ^ mask[i % 4]));
      const opcode = buf[0] & 15;
      buf = buf.subarray(off + 4 + len);
      if (opcode === 8) { clients.delete(sock); sock.end(); return; }
      if (opcode === 1) {
        try { const m = JSON.parse(payload.toString()); if (m.op === 'command') { const e = apply(m.command); wsSend(sock, JSON.stringify(e ? { op: 'error', id: m.id, code: e, message: e } : { op: 'ack', id: m.id, sim_time_s: st.t })); } } catch { /* ignore */ }
      }
    }
  });
  sock.on('close', () => clients.delete(sock));
  sock.on('error', () => clients.delete(sock));
});
function wsSend(sock, text) {
  const p = Buffer.from(text);
  const head = p.length < 126 ? Buffer.from([0x81, p.length]) : p.length < 65536 ? Buffer.from([0x81, 126, p.length >> 8, p.length & 255]) : Buffer.concat([Buffer.from([0x81, 127]), (() => { const b = Buffer.alloc(8); b.writeBigUInt64BE(BigInt(p.length)); return b; })()]);
  if (!sock.destroyed) sock.write(Buffer.concat([head, p]));
}
server.listen(Number(port), host);
process.on('SIGTERM', () => process.exit(0));
