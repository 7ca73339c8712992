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
const aut = big ? hoaToJson(readFileSync('/work/shared/data/automata/mannequin.hoa', 'utf8')) : {
  aps: ['left', 'right', 'stain', 'wipe_left', 'wipe_right', 'reach_stain', 'wipe_stain'], initial: 0, deterministic: false,
  states: [0, 1, 2, 3, 4].map((id) => ({ id, accepting: id === 1 || id === 2 })),
  edges: [[0, 1, 'left & wipe_left'], [0, 2, 'right & wipe_right'], [1, 1, 'left & wipe_left'], [1, 2, 'right & wipe_right'], [2, 2, 'right & wipe_right'], [2, 1, 'left & wipe_left'], [1, 3, 'stain & reach_stain'], [2, 3, 'stain & reach_stain'], [3, 4, 'stain & wipe_stain'], [4, 1, '!stain & left'], [4, 2, '!stain & right'], [3, 3, 'stain & reach_stain']].map(([src, dst, label]) => ({ src, dst, label, cubes: [] })),
};
if (!process.argv.includes("--nofeed")) await page.evaluate(({ aut }) => {
  const d = window.__dash;
  d.bus.emit('scenario', {
    name: 'whiteboard', spec: 'G(left -> wipe_left) & G(right -> wipe_right)\n& G(stain -> F reach_stain) & G(reach_stain -> X wipe_stain)',
    propositions: [
      { name: 'left', kind: 'uncontrollable', source: 'user', user_settable: true }, { name: 'right', kind: 'uncontrollable', source: 'user', user_settable: true },
      { name: 'stain', kind: 'uncontrollable', source: 'camera' }, { name: 'eraser', kind: 'uncontrollable', source: 'gripper' },
      { name: 'wipe_left', kind: 'controllable', source: 'DS' }, { name: 'wipe_right', kind: 'controllable', source: 'DS' }, { name: 'reach_stain', kind: 'controllable', source: 'STL reach' }, { name: 'wipe_stain', kind: 'controllable', source: 'coverage' }],
    events: [{ kind: 'drop_eraser' }], stains: true,
    scene: [{ kind: 'table', position: [0.5, 0, -0.02], size: [1.2, 1.0, 0.04] }, { kind: 'board', position: [0.6, 0, 0.45], rpy: [0, -1.5708, 0], size: [0.6, 0.9, 0.02] }],
  });
  d.bus.emit('automaton', aut);
  let t = 0;
  const q0 = [0, -0.4, 0, -2.0, 0, 1.6, 0.8];
  setInterval(() => {
    for (let k = 0; k < 33; k++) {
      t += 0.001;
      const s = {
        t_s: t, seq: Math.round(t * 30), q: q0.map((v, i) => v + 0.3 * Math.sin(t * 0.7 + i)),
        tcp: [0.55, 0.3 * Math.sin(t), 0.45 + 0.1 * Math.cos(2 * t)], speed_mps: 0.2 + 0.1 * Math.sin(t * 3), ref_speed_mps: 0.22,
        target: [0.58, 0.1, 0.5], reach: { center: [0.58, 0.1, 0.5], radius_m: 0.05 + 0.1 * Math.abs(Math.cos(t / 3)) },
        behaviour: Math.sin(t / 2) > 0 ? 'wipe_left' : 'wipe_right', state: Math.sin(t / 2) > 0 ? 1 : 2, plan: { prefix: [0], cycle: Math.sin(t / 2) > 0 ? [1] : [2] },
        sigma_u: { left: Math.sin(t / 2) > 0, right: Math.sin(t / 2) <= 0, stain: false }, sigma_c: { wipe_left: Math.sin(t / 2) > 0 },
        cbf: { joint_limits: 0.3 + 0.1 * Math.sin(t), board: 0.05 + 0.04 * Math.sin(3 * t) }, clf_v: Math.exp(-(t % 5)), stl_b: 0.1 - (t % 4) * 0.02, qp_us: 80 + 30 * Math.random(),
        loop: { rtf: 1.0, late_p50_us: 12, late_p99_us: 180, late_max_us: 900, overruns: 0 },
        stains: [{ center: [0.6, -0.1, 0.55], radius_m: 0.03 }],
      };
      d.bus.emit('sample', s);
      if (k === 32) d.bus.emit('frame', s);
    }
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
await page.screenshot({ path: process.argv[2] && !process.argv[2].startsWith('--') ? process.argv[2] : '/tmp/preview.png' });
await ctx.close();
srv.close();
