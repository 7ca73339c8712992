// Dev aid (not a test): serve web/dist with the robot URDF, feed the page synthetic streams
// through window.__dash, and save a screenshot. Lets the panels be looked at without a server.
//   node tests/preview.mjs [out.png]

import http from 'node:http';
import { readFileSync, existsSync } from 'node:fs';
import { join, extname, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch, watchErrors } from './browser.mjs';
import { hoaToJson } from './hoa.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const dist = join(here, '../dist');
const urdf = join(here, '../../server/robot/urdf/panda.urdf');
const types = { '.js': 'text/javascript', '.css': 'text/css', '.html': 'text/html', '.wasm': 'application/wasm' };
const srv = http.createServer((req, res) => {
  const u = new URL(req.url, 'http://x');
  if (u.pathname === '/api/robot/urdf') return res.end(readFileSync(urdf));
  if (u.pathname.startsWith('/api')) { res.statusCode = 404; return res.end('{"code":"not_found","message":"preview"}'); }
  const p = join(dist, u.pathname === '/' ? 'index.html' : u.pathname);
  if (!existsSync(p)) { res.statusCode = 404; return res.end(); }
  res.setHeader('content-type', types[extname(p)] ?? 'application/octet-stream');
  res.end(readFileSync(p));
});
await new Promise((r) => srv.listen(0, '127.0.0.1', r));
const base = `http://127.0.0.1:${srv.address().port}`;
const ctx = await launch();
const page = await ctx.newPage();
const errors = watchErrors(page, [/404/, /WebSocket/]);
await page.goto(base);
const big = process.argv.includes('--mannequin');
// The authors' data (not redistributable): RTLPLAN_SHARED_DATA, else ../shared/data beside the clone.
const shared = process.env.RTLPLAN_SHARED_DATA ?? join(here, '../../../shared/data');
const aut = big ? hoaToJson(readFileSync(join(shared, 'automata/mannequin.hoa'), 'utf8')) : {
  aps: ['left', 'right', 'stain', 'wipe_left', 'wipe_right', 'reach_stain', 'wipe_stain'], initial: 0, deterministic: false,
  states: [0, 1, 2, 3, 4].map((id) => ({ id, accepting: id === 1 || id === 2 })),
  edges: [[0, 1, 'left & wipe_left'], [0, 2, 'right & wipe_right'], [1, 1, 'left & wipe_left'], [1, 2, 'right & wipe_right'], [2, 2, 'right & wipe_right'], [2, 1, 'left & wipe_left'], [1, 3, 'stain & reach_stain'], [2, 3, 'stain & reach_stain'], [3, 4, 'stain & wipe_stain'], [4, 1, '!stain & left'], [4, 2, '!stain & right'], [3, 3, 'stain & reach_stain']].map(([src, dst, label]) => ({ src, dst, label, cubes: [] })),
};
if (!process.argv.includes('--nofeed')) await page.evaluate(({ aut }) => {
  const d = window.__dash;
  const U = ['left', 'right', 'stain', 'eraser'];
  const C = ['wipe_left', 'wipe_right', 'reach_stain', 'wipe_stain', 'pick_eraser'];
  d.inject({ op: 'hello', protocol: 1, rate_hz: 30, session: { paused: false, speed: 1 }, description: {
    scenario: 'whiteboard', title: 'Whiteboard wiping (paper §V-A)',
    formula: 'G(left -> wipe_left) & G(right -> wipe_right)\n& G(stain -> F reach_stain) & G(reach_stain -> X wipe_stain)',
    propositions: [
      { name: 'left', kind: 'uncontrollable', source: 'user' }, { name: 'right', kind: 'uncontrollable', source: 'user' },
      { name: 'stain', kind: 'uncontrollable', source: 'stain_camera' }, { name: 'eraser', kind: 'uncontrollable', source: 'gripper_object' },
      { name: 'wipe_left', kind: 'controllable', behaviour: 'track' }, { name: 'wipe_right', kind: 'controllable', behaviour: 'track' },
      { name: 'reach_stain', kind: 'controllable', behaviour: 'reach' }, { name: 'wipe_stain', kind: 'controllable', behaviour: 'cover' }, { name: 'pick_eraser', kind: 'controllable', behaviour: 'reach' }],
    automaton: aut,
    runtime: { scene: { board: { center_m: [0.5, 0.0], size_m: [0.5, 0.8], surface_z_m: 0.2 }, floor_z_m: 0, points: { home: [0.4, 0, 0.45] },
      solid: [{ name: 'table', shape: 'box', center_m: [0.5, 0, 0.09], size_m: [0.8, 1.2, 0.18] }], object: { kind: 'eraser', held: true, position_m: [0, 0, 0] } } },
  } });
  let t = 0;
  let seq = 0;
  const q0 = [0, -0.2, 0, -2.2, 0, 2.0, 0.8];
  setInterval(() => {
    t += 0.033;
    const l = Math.sin(t / 2) > 0;
    const tcp = [0.5 + 0.1 * Math.cos(2 * t), 0.25 * Math.sin(t), 0.22];
    d.inject({
      op: 'frame', seq: seq++, sim_time_s: t, paused: false, speed: 1, q_rad: q0.map((v, i) => v + 0.25 * Math.sin(t * 0.7 + i)),
      tcp_pos_m: tcp, tcp_vel_mps: [0.1 * Math.sin(3 * t), 0.2, 0], xdot_ref_mps: [0.1, 0.2, 0], target_m: [0.58, 0.1, 0.21],
      behaviour: t % 10 > 7 ? 'reach_stain' : l ? 'wipe_left' : 'wipe_right', automaton_state: l ? 1 : 2, plan: { prefix: [0], cycle: l ? [1] : [2] },
      sigma_u: l ? ['left', 'stain'] : ['right'], sigma_c: [l ? 'wipe_left' : 'wipe_right'],
      cbf: { joint_limits: 0.3 + 0.1 * Math.sin(t), board: 0.05 + 0.04 * Math.sin(3 * t) }, clf_v: Math.exp(-(t % 5)), qp_time_us: 80 + 30 * Math.random(),
      runtime: { stl_barrier: t % 10 > 7 ? 0.05 : 0, stain_present: true, stain_detected: true, stain_box_m: [0.55, -0.2, 0.62, -0.1], stain_covered: 0.3, gripper_width_m: 0.02, object_state: 1, object_pos_m: tcp },
      loop: { lateness_p50_us: 3.1, lateness_p99_us: 90, lateness_max_us: 410, overruns: 0, ticks: Math.round(t * 1000), real_time_factor: 1.0 },
    });
  }, 33);
}, { aut });
const hide = process.argv.find((a) => a.startsWith('--hide='));
if (hide) await page.evaluate((sel) => { for (const s of sel.split(',')) document.querySelector(s).style.visibility = 'hidden'; }, hide.slice(7));
await page.waitForTimeout(big ? 9000 : 6000);
if (process.argv.includes('--profile')) {
  const cdp = await ctx.newCDPSession(page);
  await cdp.send('Profiler.enable');
  await cdp.send('Profiler.start');
  await page.waitForTimeout(3000);
  const { profile } = await cdp.send('Profiler.stop');
  const self = new Map();
  const dt = profile.timeDeltas.reduce((a, b) => a + b, 0) / profile.samples.length / 1000;
  const byId = new Map(profile.nodes.map((n) => [n.id, n]));
  const counts = new Map();
  for (const id of profile.samples) counts.set(id, (counts.get(id) ?? 0) + 1);
  for (const [id, c] of counts) {
    const n = byId.get(id);
    const k = `${n.callFrame.functionName || '(anon)'} ${n.callFrame.url.split('/').pop()}:${n.callFrame.lineNumber}`;
    self.set(k, (self.get(k) ?? 0) + c * dt);
  }
  console.log([...self].sort((a, b) => b[1] - a[1]).slice(0, 25).map(([k, v]) => `${v.toFixed(0).padStart(6)} ms ${k}`).join('\n'));
}
const fps = await page.evaluate(() => window.__dash.scene.stats.fps);
console.log('fps', fps.toFixed(1), 'errors', errors, 'layout', await page.evaluate(() => window.__dash.automaton.st.layoutMs));
const clip = process.argv.find((a) => a.startsWith('--clip='));
if (clip) await page.locator(clip.slice(7)).screenshot({ path: '/tmp/clip.png' });
await page.screenshot({ path: process.argv[2] && !process.argv[2].startsWith('--') ? process.argv[2] : '/tmp/preview.png' });
await ctx.close();
srv.close();
