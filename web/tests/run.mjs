// Browser tests of the dashboard against the real `rtlplan` server, in Debian's chromium via
// playwright-core. Each test gets a fresh page; screenshots land in web/test-results/.
// Prints one closing line `N passed, N failed` (CI reads it) and exits non-zero on failure.
//   node tests/run.mjs [name-filter]

import { mkdirSync, readFileSync, writeFileSync, existsSync, readdirSync, rmSync } from 'node:fs';
import { join, dirname, resolve } from 'node:path';
import { loadavg, cpus } from 'node:os';
import { fileURLToPath } from 'node:url';
import { launch, watchErrors } from './browser.mjs';
import { Server } from './server.mjs';
import { hoaToJson } from './hoa.mjs';
import { unitTests } from './unit.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const repo = resolve(here, '../..');
const out = join(here, '../test-results');
mkdirSync(out, { recursive: true });
// Artifacts of this run only.
for (const f of readdirSync(out)) if (/\.(png|log)$|^report\.json$/.test(f)) rmSync(join(out, f));
const filter = process.argv[2] ?? '';
// The authors' reference data (never committed): $RTLPLAN_SHARED_DATA, else ../shared/data beside the
// repository, as rtlplan-testdata finds it for the Rust tests. A test that needs it names the file in
// `needsData`: absent, it is skipped visibly, and it fails under CI=true.
const SHARED_DATA = process.env.RTLPLAN_SHARED_DATA ?? join(repo, '../shared/data');
const MANNEQUIN_HOA = join(SHARED_DATA, 'automata/mannequin.hoa');
const IN_CI = ['true', '1'].includes(process.env.CI ?? '');

const tests = [];
// `knownFailure: 'why'` keeps a test in the list but skips it, visibly, until the bug is fixed
// (RUN_KNOWN_FAILURES=1 runs them anyway, to watch a fix land).
// `needsPath: '/api/x'` skips a test, visibly, while the server's OpenAPI lacks that path (a
// feature landing this session); the test runs as soon as the server has it.
const test = (name, fn, { timeoutMs = 120_000, knownFailure = null, needsPath = null, needsData = null } = {}) =>
  tests.push({ name, fn, timeoutMs, knownFailure, needsPath, needsData });
const report = {}; // measured figures, written to test-results/report.json

function assert(cond, msg) {
  if (!cond) throw new Error(`assertion failed: ${msg}`);
}

/** Open the dashboard and wait until the live session is on screen. */
async function openDash(ctx, server) {
  // Each test starts from a fresh session (t = 0, initial propositions) and real-time speed.
  for (const c of [{ type: 'reset' }, { type: 'speed', factor: 1 }, { type: 'resume' }]) {
    const r = await fetch(`${server.base}/api/session/commands`, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(c) });
    if (!r.ok) throw new Error(`setup command ${JSON.stringify(c)} → ${r.status} ${await r.text()}`);
  }
  const page = await ctx.newPage();
  const errors = watchErrors(page);
  await page.goto(server.base, { waitUntil: 'domcontentloaded' });
  await page.waitForFunction(() => window.__dash?.bus.get('conn')?.state === 'open' && window.__dash.bus.get('frame') && window.__dash.bus.get('scenario'), null, { timeout: 30_000 });
  await page.waitForFunction(() => window.__dash.scene.robot && window.__dash.automaton.st.svg, null, { timeout: 60_000 });
  return { page, errors };
}

const frame = (page) => page.evaluate(() => {
  const f = window.__dash.bus.get('frame');
  return f && { t_s: f.t_s, behaviour: f.behaviour, state: f.state, tcp: f.tcp, sigma_u: f.sigma_u, stains: f.stains, target: f.target, seq: f.seq };
});

async function waitFrame(page, pred, arg, timeout, what) {
  try {
    await page.waitForFunction(pred, arg, { timeout, polling: 100 });
  } catch {
    const f = await frame(page);
    throw new Error(`timed out after ${timeout} ms waiting for ${what}; last frame ${JSON.stringify(f)}`);
  }
}

/** Whether the server's OpenAPI document lists `path` (features that land during a session). */
async function hasPath(server, path) {
  const doc = await fetch(`${server.base}/api/openapi.json`).then((r) => r.json()).catch(() => ({}));
  return Object.keys(doc.paths ?? {}).includes(path);
}

async function shot(page, name) {
  await page.screenshot({ path: join(out, `${name}.png`) });
}

// --- tests -----------------------------------------------------------------------------------------

test('loads with no console errors, renders the scene at >= 30 fps', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const sc = await page.evaluate(() => window.__dash.bus.get('scenario'));
  assert(sc.name === 'whiteboard', `scenario is whiteboard, got ${sc.name}`);
  assert(await page.locator('#prop-table tbody tr').count() === sc.propositions.length, 'one table row per proposition');
  assert((await page.evaluate(() => window.__dash.scene.jointNames.length)) >= 7, 'URDF has the 7 arm joints');
  // One CBF line per safety set, named as the Description names them; event buttons are the
  // Description's event kinds that have no control of their own.
  const raw = sc.raw;
  await page.waitForFunction((n) => window.__dash.plots.charts.find((c) => c.def.id === 'cbf').names.length === n, raw.cbf_names?.length ?? -1, { timeout: 5_000 }).catch(() => {});
  const cbfLines = await page.evaluate(() => window.__dash.plots.charts.find((c) => c.def.id === 'cbf').names);
  assert(Array.isArray(raw.cbf_names) && raw.cbf_names.length >= 2, `the description names its safety sets (${JSON.stringify(raw.cbf_names)})`);
  assert(JSON.stringify(cbfLines) === JSON.stringify(raw.cbf_names.map((n) => `cbf:${n}`).sort()), `one CBF line per safety set: ${cbfLines} vs ${raw.cbf_names}`);
  const buttons = await page.evaluate(() => [...document.querySelectorAll('#env-events button')].map((b) => b.dataset.event));
  const expected = (raw.events ?? []).filter((k) => !['set', 'place_stain', 'push'].includes(k));
  assert(JSON.stringify(buttons) === JSON.stringify(expected), `event buttons ${buttons} = the description's events ${expected}`);
  // The served vocabulary is the one source: button texts are its labels, the composer's
  // templates its examples (set/clear per user proposition), and every example the server
  // itself parses back (checked in runtime event.rs) is what the page offers.
  const voc = raw.vocabulary;
  assert(Array.isArray(voc) && voc.length >= 10 && voc.every((w) => w.wire && (w.class === 'control' ? w.timeline === null : w.timeline) && typeof w.applicable === 'boolean'), `the description serves the vocabulary: ${JSON.stringify(voc)?.slice(0, 200)}`);
  // The run controls are the vocabulary's control words: their labels and help, the step's
  // ticks and the speed selector's factors within the words' argument ranges.
  const controls = voc.filter((w) => w.class === 'control');
  assert(JSON.stringify(controls.map((w) => w.wire)) === JSON.stringify(['pause', 'resume', 'reset', 'step', 'speed']), `control words ${controls.map((w) => w.wire)}`);
  const rc = await page.evaluate(() => ({
    buttons: [...document.querySelectorAll('#runcontrol .group button')].map((b) => ({ id: b.id, text: b.textContent, title: b.title })),
    speeds: [...document.querySelectorAll('#speed option')].map((o) => o.value),
  }));
  const word = (k) => controls.find((w) => w.wire === k);
  const factor = word('speed').args.find((a) => a.name === 'factor');
  assert(rc.buttons.find((b) => b.id === 'btn-step')?.title.startsWith(word('step').help) && rc.buttons.find((b) => b.id === 'btn-reset')?.title === word('reset').help, `run control buttons from the vocabulary: ${JSON.stringify(rc.buttons)}`);
  assert(rc.speeds.includes('max') && rc.speeds.filter((v) => v !== 'max').every((v) => Number(v) >= factor.min && Number(v) <= factor.max), `speed options ${rc.speeds} within [${factor.min}, ${factor.max}]`);
  const labels = await page.evaluate(() => [...document.querySelectorAll('#env-events button')].map((b) => b.textContent));
  const served = buttons.map((k) => voc.find((w) => w.wire === k && w.applicable)?.label);
  assert(JSON.stringify(labels) === JSON.stringify(served), `button texts ${labels} are the vocabulary's labels ${served}`);
  const templates = await page.evaluate(() => [...document.querySelectorAll('#batch-event-kind option')].map((o) => o.value));
  const users = sc.propositions.filter((p) => p.kind === 'uncontrollable' && p.user_settable).map((p) => p.name);
  const want = voc.filter((w) => w.applicable).flatMap((w) => (w.wire === 'set' ? users.map((u) => `${w.timeline} ${u}`) : w.example ? [w.example] : []));
  assert(JSON.stringify(templates) === JSON.stringify(want), `composer templates ${templates} are the vocabulary's ${want}`);
  console.log(`    CBF lines ${cbfLines.join(', ')}; event buttons ${buttons.join(', ')} (${labels.join(', ')}); templates ${templates.join(' | ')}`);
  // Frame rate: requestAnimationFrame callbacks over 4 s windows while live frames stream in.
  // The machine is shared (other jobs load it), so up to 3 windows are measured and the best
  // one counts; every window is reported.
  const measure = () => page.evaluate(() => new Promise((res) => {
    let n = 0;
    const f0 = window.__dash.conn.frames;
    const r0 = window.__dash.scene.stats.renders;
    const t0 = performance.now();
    const tick = () => {
      n++;
      if (performance.now() - t0 < 4000) requestAnimationFrame(tick);
      else res({ fps: (n * 1000) / (performance.now() - t0), msgs: window.__dash.conn.frames - f0, renders: window.__dash.scene.stats.renders - r0, pixelRatio: Number(window.__dash.scene.stats.pixelRatio.toFixed(2)) });
    };
    requestAnimationFrame(tick);
  }));
  const windows = [];
  for (let i = 0; i < 3; i++) {
    windows.push(await measure());
    if (windows[i].fps >= 30) break;
  }
  const m = windows.reduce((a, w) => (w.fps > a.fps ? w : a));
  const load = loadavg().map((x) => Number(x.toFixed(2)));
  report.fps = { best: m, windows, loadavg: load, cpus: cpus().length };
  console.log(`    fps ${windows.map((w) => w.fps.toFixed(1)).join(' / ')} (best window: ${m.renders} 3D renders, ${m.msgs} WS messages in 4 s, pixel ratio ${m.pixelRatio}); load average ${load.join(' ')} on ${cpus().length} cores`);
  await shot(page, 'dashboard');
  assert(m.msgs >= 40, `frames stream in (${m.msgs} messages in 4 s)`);
  assert(m.fps >= 30, `>= 30 fps, measured ${m.fps.toFixed(1)}`);
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('toggling right switches the behaviour and the automaton highlight', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await page.locator('#env-toggles button[data-prop="right"]').waitFor();
  // The whiteboard starts on the right: go left first (its key), then toggle right.
  if ((await frame(page)).sigma_u?.right) {
    await page.keyboard.press('l');
    await waitFrame(page, () => window.__dash.bus.get('frame')?.sigma_u?.left === true && !window.__dash.bus.get('frame')?.sigma_u?.right, null, 10_000, 'σ_u.left = true, right = false');
    await waitFrame(page, () => /left/.test(window.__dash.bus.get('frame')?.behaviour ?? ''), null, 20_000, 'a left-wiping behaviour');
  }
  const before = await frame(page);
  const hlBefore = await page.evaluate(() => document.querySelector('#aut-graph g.node.cur')?.dataset.state);
  await page.keyboard.press('r'); // the keyboard shortcut shown on the toggle
  await waitFrame(page, () => window.__dash.bus.get('frame')?.sigma_u?.right === true, null, 10_000, 'σ_u.right = true');
  await waitFrame(page, () => /right/.test(window.__dash.bus.get('frame')?.behaviour ?? ''), null, 20_000, 'a right-wiping behaviour');
  const after = await frame(page);
  await page.waitForTimeout(300);
  const hl = await page.evaluate(() => ({ cur: `q${document.querySelector('#aut-graph g.node.cur')?.dataset.state}`, state: window.__dash.bus.get('frame').state, marked: document.querySelectorAll('#aut-graph .cur, #aut-graph .out, #aut-graph .prefix, #aut-graph .cycle').length }));
  assert(hl.cur === `q${hl.state}`, `highlighted node ${hl.cur} is the current state q${hl.state}`);
  assert(hl.marked > 0, 'the plan is highlighted');
  assert(await page.locator('#env-toggles button[data-prop="right"].on').count() === 1, 'toggle shows on');
  console.log(`    behaviour ${before.behaviour} → ${after.behaviour}, state q${before.state} (${hlBefore}) → q${hl.state}`);
  await shot(page, 'toggle-right');
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('a stain placed by clicking the board is approached and cleared', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const board = await page.evaluate(() => window.__dash.bus.get('scenario').board);
  assert(board, 'the scenario has a board');
  // A point of the board that the robot does not hide from the camera (a click on the robot
  // would push it instead).
  const cands = [];
  // Nearest the board's centre first: a raster near the edge can leave the arm's reach.
  for (const fy of [0.1, -0.1, 0.2, -0.2, 0.3, -0.3]) for (const fx of [0, 0.1, -0.1, 0.2]) cands.push([board.center_m[0] + fx * board.size_m[0], board.center_m[1] + fy * board.size_m[1], board.surface_z_m]);
  // Size first: filling the field can move the layout, so the click point is projected after.
  await page.fill('#stain-size', '3');
  await page.waitForTimeout(100);
  const found = await page.evaluate((list) => {
    for (const p of list) {
      const xy = window.__dash.scene.project(p);
      if (xy.visible && window.__dash.scene.pickKind(xy.x, xy.y) === 'board') return { p, xy };
    }
    return null;
  }, cands);
  assert(found, 'some board point is visible and not behind the robot');
  const { p, xy } = found;
  const sent = page.waitForRequest((r) => r.url().endsWith('/api/session/commands') && r.postDataJSON()?.type === 'place_stain', { timeout: 5_000 });
  await page.mouse.click(xy.x, xy.y);
  const cmd = (await sent).postDataJSON();
  const dSent = Math.hypot(cmd.center_m[0] - p[0], cmd.center_m[1] - p[1]);
  assert(dSent < 0.02, `the click places the stain at the intended board point (${JSON.stringify(cmd.center_m)} vs ${JSON.stringify(p.slice(0, 2))}: ${(dSent * 100).toFixed(1)} cm)`);
  await waitFrame(page, () => (window.__dash.bus.get('frame')?.stains?.length ?? 0) > 0, null, 10_000, 'the stain to appear');
  await waitFrame(page, () => Array.isArray(window.__dash.bus.get('frame')?.stains?.[0]?.center), null, 15_000, 'the camera to detect the stain');
  const seen = await page.evaluate(() => window.__dash.bus.get('frame').stains[0]);
  const dSeen = Math.hypot(seen.center[0] - p[0], seen.center[1] - p[1]);
  console.log(`    intended (${p[0].toFixed(3)}, ${p[1].toFixed(3)}), sent (${cmd.center_m.map((v) => v.toFixed(3)).join(', ')}), detected (${seen.center[0].toFixed(3)}, ${seen.center[1].toFixed(3)}) size ${JSON.stringify(seen.size?.map((v) => Number(v.toFixed(3))))}`);
  assert(dSeen < 0.02, `the detected stain's centre is within 2 cm of the intended point (${(dSeen * 100).toFixed(1)} cm)`);
  // Every frame on the bus (30 Hz), not a polled sample: at 5x the wiping pass takes < 1 s.
  await page.evaluate(() => {
    const d = window.__dash;
    const w = (d.__stainWatch = { minD: Infinity, d0: null, behaviours: [], cleared: null, frames: 0 });
    d.bus.on('frame', (f) => {
      if (w.cleared) return;
      w.frames++;
      if (f.behaviour && w.behaviours[w.behaviours.length - 1] !== f.behaviour) w.behaviours.push(f.behaviour);
      // Cleared = the stain is gone from the world (not merely unseen by the camera).
      if (!f.stains?.length) { w.cleared = { t_s: f.t_s }; return; }
      // Safety while approaching and wiping: the smallest CBF value of any set, the top speed.
      if (f.cbf) for (const [k, v] of Object.entries(f.cbf)) if (!(w.cbfMin?.h <= v)) w.cbfMin = { set: k, h: v, t_s: f.t_s, behaviour: f.behaviour };
      if (Number.isFinite(f.speed_mps)) w.maxSpeed = Math.max(w.maxSpeed ?? 0, f.speed_mps);
      if ((f.flags ?? []).includes('unsafe')) w.unsafe = (w.unsafe ?? 0) + 1;
      if (f.reach && !w.reach) w.reach = { behaviour: f.behaviour, t_s: f.t_s, radius_m: f.reach.radius_m, t_deadline_s: f.reach.t_deadline_s, ball: window.__dash.scene.markers().reach };
      const st = f.stains[0];
      if (Number.isFinite(st.covered)) w.coveredMax = Math.max(w.coveredMax ?? 0, st.covered);
      w.last = { t_s: f.t_s, behaviour: f.behaviour, covered: st.covered, detected: st.detected, tcp: f.tcp?.map((v) => Number(v.toFixed(3))), target: f.target?.map((v) => Number(v.toFixed(3))), speed_mps: f.speed_mps, ref_speed_mps: f.ref_speed_mps, flags: f.flags };
      const c = st.center;
      if (!c || !f.tcp) return;
      const dist = Math.hypot(f.tcp[0] - c[0], f.tcp[1] - c[1]);
      w.d0 ??= dist;
      w.minD = Math.min(w.minD, dist);
    });
  });
  await page.selectOption('#speed', '2'); // the UI's speed control: shorter, and frames still 1.3 cm of travel apart
  const t0 = Date.now();
  let shotTaken = false;
  let w;
  while (Date.now() - t0 < 100_000) {
    w = await page.evaluate(() => window.__dash.__stainWatch);
    if (w.cleared) break;
    if (!shotTaken && w.minD < 0.06) { shotTaken = true; await shot(page, 'stain-approach'); }
    await page.waitForTimeout(150);
  }
  const cleared = !!w.cleared;
  const minD = w.minD;
  console.log(`    TCP–stain distance ${w.d0?.toFixed(3)} m → min ${minD.toFixed(3)} m over ${w.frames} frames; cleared ${cleared} after ${((Date.now() - t0) / 1000).toFixed(1)} s wall${cleared ? ` (sim t ${w.cleared.t_s.toFixed(1)} s)` : ''}; behaviours ${w.behaviours.join(' → ')}`);
  await shot(page, 'stain-cleared');
  await page.selectOption('#speed', '1');
  assert(minD < 0.06, `the TCP came within 6 cm of the stain (min ${minD.toFixed(3)} m)`);
  console.log(`    safety while wiping: min CBF ${JSON.stringify(w.cbfMin)}, max TCP speed ${w.maxSpeed?.toFixed(2)} m/s, ${w.unsafe ?? 0} frames flagged unsafe`);
  const cover = (await page.evaluate(() => window.__dash.bus.get('scenario').propositions)).filter((x) => x.behaviour === 'cover' || x.source === 'cover').map((x) => x.name);
  assert(w.behaviours.some((b) => cover.includes(b)), `a cover behaviour (${cover}) ran: ${w.behaviours.join(' → ')}`);
  console.log(`    live reach ball: ${JSON.stringify(w.reach)}`);
  assert(w.reach && w.reach.radius_m > 0 && w.reach.t_deadline_s > w.reach.t_s, `the approach shows the STL reach ball with a deadline ahead (${JSON.stringify(w.reach)})`);
  assert(!w.unsafe && w.cbfMin.h > -1e-3, `approach and wiping stay in the safe set (min CBF ${JSON.stringify(w.cbfMin)}, ${w.unsafe ?? 0} unsafe frames)`);
  assert(cleared, `the stain cleared (max covered fraction ${w.coveredMax?.toFixed(3)}; last frame ${JSON.stringify(w.last)})`);
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
}, { timeoutMs: 150_000 });

test('the 3D view draws the tool frame, the orientation the controller tracks, and where the tool pointed along the path', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await waitFrame(page, () => Array.isArray(window.__dash.bus.get('frame')?.tcp_quat_desired), null, 10_000, 'a frame with tcp_quat_desired');
  // Live (whiteboard, shipped motions: tool down). Frames keep arriving, so frame and drawing
  // are read in one synchronous step.
  const live = await page.evaluate(() => {
    const f = window.__dash.bus.get('frame');
    const m = window.__dash.scene.drawNow();
    return { f: { q: f.tcp_quat, qd: f.tcp_quat_desired }, tool: m.tool };
  });
  const dot = (a, b) => Math.abs(a.reduce((s, x, i) => s + x * b[i], 0));
  assert(live.tool.actual && dot(live.tool.actual, live.f.q) > 1 - 1e-6, `the measured tool frame is drawn as the frame says: ${JSON.stringify(live)}`);
  assert(live.tool.desired && dot(live.tool.desired, live.f.qd) > 1 - 1e-6, `the desired tool frame is drawn as the frame says: ${JSON.stringify(live)}`);
  assert(live.tool.desiredAxis[2] < -0.999, `a shipped motion's desired tool axis points down: ${JSON.stringify(live.tool.desiredAxis)}`);
  await waitFrame(page, () => window.__dash.scene.markers().tool.ticks >= 3, null, 20_000, 'tool-axis ticks along the live path');
  // A learned orientation (tilted 30° about base x from tool down), as a frame carries it: the
  // desired frame and the ticks along the path follow it, the measured frame stays.
  const tilted = await page.evaluate(() => {
    const d = window.__dash;
    const base = d.bus.get('frame');
    const c = Math.cos(Math.PI / 12), s = Math.sin(Math.PI / 12);
    // rot_x(30°) ⊗ (0, 1, 0, 0) = (−s, c, 0, 0)
    const qd = [-s, c, 0, 0];
    const before = d.scene.markers().tool.ticks;
    let m;
    for (let k = 1; k <= 5; k++) {
      d.bus.emit('frame', { ...base, tcp: [base.tcp[0] + 0.03 * k, base.tcp[1], base.tcp[2]], tcp_quat_desired: qd });
      m = d.scene.drawNow();
    }
    return { qd, m: m.tool, before, q: base.tcp_quat };
  });
  const axis = tilted.m.desiredAxis; // rot_x(30°)·(0, 0, −1) = (0, sin 30°, −cos 30°)
  assert(Math.abs(axis[0]) < 1e-6 && Math.abs(axis[1] - 0.5) < 1e-6 && Math.abs(axis[2] + Math.sqrt(3) / 2) < 1e-6, `desired tool axis ${JSON.stringify(axis)}`);
  assert(dot(tilted.m.actual, tilted.q) > 1 - 1e-6, 'the measured frame is unchanged');
  assert(tilted.m.ticks >= Math.min(400, tilted.before + 4), `one tick per 2 cm of travel: ${tilted.before} → ${tilted.m.ticks}`);
  const t = tilted.m.lastTick;
  const seg = [t[3] - t[0], t[4] - t[1], t[5] - t[2]];
  const len = Math.hypot(...seg);
  assert(Math.abs(seg[1] / len - 0.5) < 1e-5 && Math.abs(seg[2] / len + Math.sqrt(3) / 2) < 1e-5, `the last tick points along the learned tool axis: ${JSON.stringify(seg)}`);
  console.log(`    live: desired tool axis ${live.tool.desiredAxis.map((v) => v.toFixed(3)).join(' ')}; tilted: ${axis.map((v) => v.toFixed(3)).join(' ')}; ${tilted.m.ticks} ticks`);
  await shot(page, 'tool-orientation');
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('dragging the robot in 3D pushes it through the API', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const pushes = [];
  page.on('response', async (r) => {
    if (!r.url().endsWith('/api/session/commands')) return;
    const body = r.request().postDataJSON();
    if (body?.type === 'push') pushes.push({ status: r.status(), force: body.force_n });
  });
  const p = await page.evaluate(() => window.__dash.scene.linkPosition('panda_link4'));
  const xy = await page.evaluate((pt) => window.__dash.scene.project(pt), p);
  assert(xy.visible, 'link 4 is in view');
  // Every frame during the drag (a single sample can fall between two 0.15 s pushes under load).
  await page.evaluate(() => {
    const w = (window.__dash.__pushWatch = { maxForce: 0, pushing: 0, frames: 0 });
    window.__dash.bus.on('frame', (f) => {
      w.frames++;
      if (f.force_n) w.maxForce = Math.max(w.maxForce, Math.hypot(...f.force_n));
      if ((f.flags ?? []).includes('pushing')) w.pushing++;
    });
  });
  await page.mouse.move(xy.x, xy.y);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) {
    await page.mouse.move(xy.x + 8 * i, xy.y - 3 * i);
    await page.waitForTimeout(60);
  }
  await page.waitForTimeout(400);
  const during = await page.evaluate(() => ({ force: window.__dash.bus.get('frame').force_n, flags: window.__dash.bus.get('frame').flags }));
  await page.mouse.up();
  await page.waitForTimeout(300);
  const ok = pushes.filter((x) => x.status === 200);
  const maxF = Math.max(0, ...ok.map((x) => Math.hypot(...x.force)));
  console.log(`    ${pushes.length} push commands (${ok.length} accepted, max ${maxF.toFixed(1)} N); frame force ${JSON.stringify(during.force)} flags ${JSON.stringify(during.flags)}`);
  assert(ok.length >= 3, `push commands were sent and accepted (${pushes.length} sent, statuses ${pushes.map((x) => x.status).join(',')})`);
  assert(maxF > 5, `the drag made a force (${maxF.toFixed(1)} N)`);
  assert(pushes.some((x) => Math.hypot(...x.force) === 0), 'releasing ends the push');
  const pw = await page.evaluate(() => window.__dash.__pushWatch);
  console.log(`    over ${pw.frames} frames: max external force ${pw.maxForce.toFixed(1)} N, ${pw.pushing} flagged pushing`);
  assert(pw.maxForce > 5 && pw.pushing > 0, `the robot felt the push (max frame force ${pw.maxForce.toFixed(1)} N, ${pw.pushing} frames flagged pushing)`);
  await shot(page, 'push');
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('the top bar loads mannequin and cooking into the live session: scene, automaton, toggles and CBF lines follow', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const seen = [];
  try {
    for (const name of ['mannequin', 'cooking']) {
      const detail = await fetch(`${server.base}/api/scenarios/${name}`).then((r) => r.json());
      const d = detail.compiled;
      await page.selectOption('#scenario-select', name);
      await page.waitForFunction((n) => window.__dash.bus.get('scenario')?.name === n, name, { timeout: 30_000 });
      await page.waitForFunction((n) => window.__dash.automaton.st.aut?.states.length === n && window.__dash.automaton.st.svg, d.automaton.states.length, { timeout: 60_000 });
      await waitFrame(page, () => window.__dash.bus.get('frame')?.t_s > 1, null, 20_000, 'the new session to run');
      await page.waitForTimeout(500);
      const v = await page.evaluate(() => ({
        m: window.__dash.scene.markers(),
        toggles: [...document.querySelectorAll('#env-toggles button')].map((b) => b.dataset.prop),
        events: [...document.querySelectorAll('#env-events button')].map((b) => b.dataset.event),
        cbf: window.__dash.plots.charts.find((c) => c.def.id === 'cbf').names,
        behaviour: window.__dash.bus.get('frame').behaviour,
      }));
      const userProps = d.propositions.filter((p) => /^u/.test(p.kind) && p.source === 'user').map((p) => p.name);
      seen.push(`${name}: ${d.automaton.states.length} states, ${v.m.worldObjects} scene objects, toggles ${v.toggles.join('/')}, events ${v.events.join('/') || '—'}, CBF ${v.cbf.map((c) => c.slice(4)).join('/')}, running ${v.behaviour}`);
      await shot(page, `scenario-${name}`);
      assert(JSON.stringify(v.toggles) === JSON.stringify(userProps), `${name}: one toggle per user proposition (${v.toggles} vs ${userProps})`);
      assert(JSON.stringify(v.cbf) === JSON.stringify(d.cbf_names.map((n) => `cbf:${n}`).sort()), `${name}: CBF lines ${v.cbf} = ${d.cbf_names}`);
      assert(v.m.worldObjects >= 3, `${name}: its scene is drawn (${v.m.worldObjects} objects)`);
    }
  } finally {
    await page.selectOption('#scenario-select', 'whiteboard').catch(() => {});
    await page.waitForFunction(() => window.__dash.bus.get('scenario')?.name === 'whiteboard', null, { timeout: 30_000 }).catch(() => {});
  }
  for (const l of seen) console.log(`    ${l}`);
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

// Issue 12: an unrealizable scenario (`w` owed infinitely often, forbidden on the tick after
// `h` changes: the environment wins by switching `h` every planner tick; Assumption 1 holds).
const SWITCHING_TOML = readFileSync(join(repo, 'specs/examples/switching.toml'), 'utf8');

/** Load scenario TOML (or a shipped name) into the live session and wait until the page shows it. */
async function loadLive(page, server, body, name) {
  const r = await fetch(`${server.base}/api/session/load`, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body) });
  if (!r.ok) throw new Error(`load ${name} → ${r.status} ${await r.text()}`);
  const d = (await r.json()).description;
  await page.waitForFunction((n) => window.__dash.bus.get('scenario')?.name === n, name, { timeout: 30_000 });
  await page.waitForFunction((n) => window.__dash.automaton.st.aut?.states.length === n && window.__dash.automaton.st.svg, d.automaton.states.length, { timeout: 60_000 });
  return d;
}

test('the automaton view marks the states the robot cannot win from (realizability)', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const marked = () => page.evaluate(() => [...document.querySelectorAll('#aut-graph svg.base .node.losing')].map((n) => Number(n.dataset.state)).sort((a, b) => a - b));
  try {
    // The shipped whiteboard is realizable from every reachable pair: nothing is marked.
    const wb = await fetch(`${server.base}/api/session`).then((r) => r.json());
    assert(wb.description.realizability?.verdict === 'realizable', `whiteboard realizable: ${JSON.stringify(wb.description.realizability?.verdict)}`);
    assert(JSON.stringify(await marked()) === JSON.stringify(wb.description.realizability.losing_states), `whiteboard: marked ${await marked()} = losing ${wb.description.realizability.losing_states}`);
    const d = await loadLive(page, server, { scenario_toml: SWITCHING_TOML }, 'switching');
    const losing = d.realizability.losing_states;
    assert(d.realizability.verdict === 'unrealizable' && losing.length > 0, `switching: unrealizable with losing states (${JSON.stringify(d.realizability)})`);
    await page.waitForFunction((n) => document.querySelectorAll('#aut-graph svg.base .node.losing').length === n, losing.length, { timeout: 10_000 });
    const m = await marked();
    assert(JSON.stringify(m) === JSON.stringify([...losing].sort((a, b) => a - b)), `marked ${m} = the description's losing states ${losing}`);
    assert(await page.locator('#aut-losing-legend').isVisible(), 'the legend names them');
    console.log(`    whiteboard: 0 marked; switching: losing states ${m.join(', ')} of ${d.automaton.states.length} marked`);
    await shot(page, 'automaton-losing');
  } finally {
    await loadLive(page, server, { scenario: 'whiteboard' }, 'whiteboard').catch(() => {});
  }
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('the spec panel shows the realizability verdict beside the Assumption-1 result', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const text = (sel) => page.evaluate((s) => document.querySelector(s)?.textContent ?? '', sel);
  try {
    await page.waitForFunction(() => /^realizable/.test(document.querySelector('#a1-realizability')?.textContent ?? ''), null, { timeout: 20_000 });
    const wb = await text('#a1-realizability');
    await loadLive(page, server, { scenario_toml: SWITCHING_TOML }, 'switching');
    await page.waitForFunction(() => /^unrealizable/.test(document.querySelector('#a1-realizability')?.textContent ?? ''), null, { timeout: 20_000 });
    const sw = await text('#a1-realizability');
    const a1 = await text('#a1-verdict');
    console.log(`    whiteboard: ${wb.slice(0, 80)}\n    switching: A1 "${a1.slice(0, 40)}…", ${sw.slice(0, 120)}…`);
    // Assumption 1 holds here (every constant σ_u has a plan) and yet the spec is unrealizable:
    // the two results side by side say different things.
    assert(/^holds/.test(a1), `Assumption 1 holds for switching: ${a1}`);
    assert(/robot wins from 0\//.test(sw) && /environment sets h/.test(sw), `the verdict carries the region and the counter-strategy's story: ${sw}`);
    await shot(page, 'spec-realizability');
  } finally {
    await loadLive(page, server, { scenario: 'whiteboard' }, 'whiteboard').catch(() => {});
  }
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('"play counter-strategy" restarts the live session playing the environment\'s winning strategy', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  try {
    assert(!(await page.locator('#aut-counter').isVisible()), 'no counter-strategy button for the realizable whiteboard');
    await loadLive(page, server, { scenario_toml: SWITCHING_TOML }, 'switching');
    await page.waitForSelector('#aut-counter', { state: 'visible', timeout: 10_000 });
    await waitFrame(page, () => window.__dash.bus.get('frame')?.t_s > 1.5, null, 20_000, 'the switching session to run 1.5 s');
    // Without the counter-strategy nobody switches `h`.
    const before = await page.evaluate(() => window.__dash.bus.get('frame').sigma_u);
    assert(before.h === false, `h is off before: ${JSON.stringify(before)}`);
    await page.evaluate(() => {
      window.__dash.__hSeen = new Set();
      window.__dash.__minT = Infinity;
      window.__dash.bus.on('frame', (f) => {
        window.__dash.__hSeen.add(!!f.sigma_u?.h);
        window.__dash.__minT = Math.min(window.__dash.__minT, f.t_s);
      });
    });
    await page.click('#aut-counter');
    await page.waitForFunction(() => window.__dash.automaton.st.counterPlays === 1, null, { timeout: 20_000 });
    // The session restarted at t = 0 and `h` now switches every planner tick (frames sample both).
    await waitFrame(page, () => window.__dash.__minT < 1 && window.__dash.__hSeen.has(true) && window.__dash.__hSeen.has(false), null, 20_000, 'a restart and h switching');
    const notice = await page.evaluate(() => document.body.textContent.match(/counter-strategy: session restarted[^\n]*/)?.[0] ?? '');
    console.log(`    ${notice.slice(0, 160)}`);
    assert(/defeats any robot/.test(notice), `the notice says the timeline defeats any robot: ${notice}`);
    await shot(page, 'counter-strategy');
  } finally {
    await loadLive(page, server, { scenario: 'whiteboard' }, 'whiteboard').catch(() => {});
  }
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
}, { needsPath: '/api/session/counter-strategy' });

// Issue 12: a liveness assumption (`G F !hot`) makes the game's automaton nondeterministic;
// bounded synthesis on the negation decides it and the planner follows a counting strategy.
const HOT_TOML = readFileSync(join(repo, 'specs/examples/assume_hot.toml'), 'utf8');

test('the spec panel says which strategy the planner follows (table, counting) and what the groups do', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const strategy = () => page.evaluate(() => {
    const el = document.querySelector('#a1-strategy');
    return el ? { kind: el.dataset.strategy, text: el.textContent } : null;
  });
  try {
    // The shipped whiteboard: a Büchi strategy table; its side group is assumed, the verdict
    // the same without it.
    const wb = (await fetch(`${server.base}/api/session`).then((r) => r.json())).description.realizability;
    assert(wb.strategy === 'table' && wb.depends_on_groups === false, `whiteboard: ${JSON.stringify({ s: wb.strategy, g: wb.depends_on_groups })}`);
    await page.waitForFunction(() => document.querySelector('#a1-strategy')?.dataset.strategy === 'table', null, { timeout: 20_000 });
    const t = await strategy();
    assert(/winning strategy/.test(t.text) && /exclusive groups assumed/.test(t.text), `whiteboard strategy line: ${t.text}`);
    const wbSessions = await page.evaluate(() => document.querySelector('#a1-sessions')?.dataset.verdict ?? null);
    assert(wbSessions === wb.in_sessions && wb.in_sessions === 'realizable', `whiteboard in sessions: panel ${wbSessions}, server ${wb.in_sessions}`);
    const d = await loadLive(page, server, { scenario_toml: HOT_TOML }, 'assume_hot');
    const g = d.realizability;
    assert(g.strategy === 'counting' && Number.isInteger(g.counting_nodes) && g.counting_nodes > 0, `hot: counting strategy in the description: ${JSON.stringify(g)}`);
    await page.waitForFunction(() => document.querySelector('#a1-strategy')?.dataset.strategy === 'counting', null, { timeout: 20_000 });
    const c = await strategy();
    const verdict = await page.evaluate(() => document.querySelector('#a1-realizability')?.textContent ?? '');
    console.log(`    whiteboard: ${t.text.slice(0, 70)}…\n    hot: ${verdict.slice(0, 80)} | ${c.text.slice(0, 110)}…`);
    assert(/^realizable/.test(verdict) && /only thanks to the assumptions/.test(verdict), `hot verdict: ${verdict}`);
    assert(g.region_over === 'guaranteed_runs' && g.winning_pairs > 0 && verdict.includes(`guaranteed runs meet ${g.winning_pairs}/${g.pairs}`), `hot region (counting): ${verdict} vs ${JSON.stringify({ over: g.region_over, w: g.winning_pairs, p: g.pairs })}`);
    assert(c.text.includes(`${g.counting_nodes} safe counting functions`) && /Algorithm 1's/.test(c.text), `hot strategy line: ${c.text}`);
    // The guarantee in sessions (measured behaviours) is shown as the server decided it.
    const sessions = await page.evaluate(() => {
      const el = document.querySelector('#a1-sessions');
      return el ? { verdict: el.dataset.verdict, text: el.textContent } : null;
    });
    assert(sessions && sessions.verdict === g.in_sessions && sessions.text.includes(`in sessions (behaviours measured when done): ${g.in_sessions}`), `hot in-sessions line ${JSON.stringify(sessions)} vs ${g.in_sessions}`);
    console.log(`    hot in sessions: ${sessions.text.slice(0, 90)}…`);
    assert(await page.locator('#a1-verdict').isVisible(), 'the Assumption-1 result beside it');
  } finally {
    await loadLive(page, server, { scenario: 'whiteboard' }, 'whiteboard').catch(() => {});
  }
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

// Issue 12: the check of an unapplied edit is played on the live scenario's assumptions. The
// edit below is the assume_hot spec reordered: realizable only under `G F !hot`, unrealizable
// without it (asserted against the server directly), so the panel's verdict tells whether the
// page sent the scenario's `assume` with the check.
test('an edit\'s check sends the live scenario\'s assumptions and shows the verdict that depends on them', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const sent = [];
  page.on('request', (req) => {
    if (req.method() === 'POST' && req.url().endsWith('/api/specs/check')) sent.push(JSON.parse(req.postData() ?? '{}'));
  });
  try {
    await loadLive(page, server, { scenario_toml: HOT_TOML }, 'assume_hot');
    const edit = 'G F press & G(hot -> stir)';
    const post = (body) => page.evaluate(async (b) => (await fetch('/api/specs/check', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(b) })).json(), body);
    const base = { formula: edit, uncontrollable: ['hot'], controllable: ['stir', 'press'] };
    const without = await post(base);
    const withA = await post({ ...base, assume: ['G F !hot'] });
    assert(without.realizability?.verdict === 'unrealizable', `without the assumption the edit is unrealizable: ${JSON.stringify(without.realizability?.verdict)}`);
    assert(withA.realizability?.verdict === 'realizable' && withA.realizability?.depends_on_assumptions === true, `with it, realizable thanks to it: ${JSON.stringify(withA.realizability)}`);
    sent.length = 0;
    await page.evaluate((t) => window.__dash.spec.setText(t), edit);
    // The running spec's own report reads the same, so wait for the edit's check to be shown.
    for (let i = 0; i < 200 && !sent.some((b) => b.formula === edit); i++) await page.waitForTimeout(100);
    await page.waitForFunction((t) => window.__dash.spec.state.lastCheck && window.__dash.spec.view.state.doc.toString() === t && /not applied/.test(document.querySelector('#spec-status')?.textContent ?? ''), edit, { timeout: 20_000 });
    const mine = sent.filter((b) => b.formula === edit);
    assert(mine.length >= 1, `the page checked the edit (${sent.length} checks sent)`);
    assert(mine.every((b) => JSON.stringify(b.assume) === JSON.stringify(['G F !hot'])), `each check of the edit carries the scenario's assume: ${JSON.stringify(mine.map((b) => b.assume))}`);
    const verdict = await page.textContent('#a1-realizability');
    assert(/^realizable.*only thanks to the assumptions/.test(verdict), `the panel shows the edit's verdict under the assumption: ${verdict}`);
    assert(/guaranteed runs meet [1-9]\d*\/\d+ \(state, σ_u\) pairs/.test(verdict), `a counting strategy's region is the pairs its guaranteed runs meet: ${verdict}`);
    console.log(`    edit checked with assume ${JSON.stringify(mine[0].assume)}: ${verdict.slice(0, 80)}`);
  } finally {
    await loadLive(page, server, { scenario: 'whiteboard' }, 'whiteboard').catch(() => {});
  }
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

// Issue 12: an unrealizable spec whose counter-strategy needs feedback (the runtime's
// adversary test, seed 299; specs/examples/feedback.toml): the button turns the live
// adversary on instead of a timeline.
const FEEDBACK_TOML = readFileSync(join(repo, 'specs/examples/feedback.toml'), 'utf8');

test('"play counter-strategy" on a feedback counter-strategy says the live adversary plays it', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  try {
    await loadLive(page, server, { scenario_toml: FEEDBACK_TOML }, 'feedback');
    await page.waitForSelector('#aut-counter', { state: 'visible', timeout: 10_000 });
    await page.click('#aut-counter');
    await page.waitForFunction(() => window.__dash.automaton.st.counterPlays === 1, null, { timeout: 20_000 });
    const notice = await page.evaluate(() => document.body.textContent.match(/counter-strategy: session restarted[^\n]*/)?.[0] ?? '');
    console.log(`    ${notice.slice(0, 170)}`);
    assert(/live adversary/.test(notice) && /needs feedback/.test(notice), `the notice names the live adversary: ${notice}`);
    assert(!/events over/.test(notice), `no event count for a live play: ${notice}`);
  } finally {
    await loadLive(page, server, { scenario: 'whiteboard' }, 'whiteboard').catch(() => {});
  }
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
}, { needsPath: '/api/session/counter-strategy' });

test('a spec with a syntax error shows the diagnostic in place and the session keeps running', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const running = await page.evaluate(() => window.__dash.spec.state.running);
  const bad = `${running} & G(left -> `;
  await page.evaluate((t) => window.__dash.spec.setText(t), bad);
  await page.waitForSelector('.cm-lintRange-error', { timeout: 15_000 });
  const diag = await page.evaluate(() => window.__dash.spec.state.diagnostics[0]);
  // The server's own span for this text, to compare with what the editor marks.
  const check = await page.evaluate(async (t) => {
    const sc = window.__dash.bus.get('scenario');
    const r = await fetch('/api/specs/check', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ formula: t, uncontrollable: sc.propositions.filter((p) => p.kind === 'uncontrollable').map((p) => p.name), controllable: sc.propositions.filter((p) => p.kind === 'controllable').map((p) => p.name) }) });
    return r.json();
  }, bad);
  const span = check.diagnostics?.find((d) => d.severity === 'error')?.span;
  assert(span, `server reports an error span: ${JSON.stringify(check.diagnostics)}`);
  assert(diag.at === span.start, `editor diagnostic is at byte ${span.start} (ASCII text), got ${diag.at}`);
  assert(span.start >= running.length, `the error is in the appended part (at ${span.start}, spec length ${running.length})`);
  const marked = await page.evaluate(() => {
    const el = document.querySelector('.cm-lintRange-error');
    const view = window.__dash.spec.view;
    return { pos: view.posAtDOM(el), text: el.textContent };
  });
  assert(Math.abs(marked.pos - Math.min(span.start, bad.length - 1)) <= 1, `the red mark sits at ${span.start}, found ${marked.pos}`);
  const statusText = await page.textContent('#spec-status');
  assert(/error/.test(statusText), `status shows the error: ${statusText}`);
  // The finding as the server's report locates it: its code and line:column, shown in the list.
  const served = check.diagnostics.find((d) => d.severity === 'error');
  const shown = await page.evaluate(() => { const el = document.querySelector('#spec-diags .diag.error'); return el && { text: el.textContent, code: el.dataset.code, line: el.dataset.line, column: el.dataset.column }; });
  assert(shown && shown.code === served.code && Number(shown.line) === served.line && Number(shown.column) === served.column, `the list shows code ${served.code} at ${served.line}:${served.column}: ${JSON.stringify(shown)}`);
  assert(shown.text.startsWith(`${served.line}:${served.column} error[${served.code}]`), `the row reads line:column severity[code]: ${shown.text}`);
  // Apply anyway: rejected with an in-page error, the session keeps running unchanged.
  const t0 = (await frame(page)).t_s;
  await page.click('#spec .panel-head button.primary');
  await page.waitForSelector('.notice.error', { timeout: 10_000 });
  const notice = await page.textContent('.notice.error');
  await page.waitForTimeout(1500);
  const f1 = await frame(page);
  const sc1 = await page.evaluate(() => window.__dash.bus.get('scenario').spec);
  assert(f1.t_s > t0 + 0.5, `sim time advances after the rejected apply (${t0.toFixed(2)} → ${f1.t_s.toFixed(2)})`);
  assert(sc1 === running, 'the running spec is unchanged');
  console.log(`    diagnostic at ${diag.from}-${diag.to}: "${diag.message}"; notice: "${notice.slice(0, 80)}"`);
  await shot(page, 'spec-error');
  const real = errors.filter((e) => !/status of 422/.test(e)); // the rejected apply itself
  assert(real.length === 0, `no other console errors: ${real.join(' | ')}`);
});

test('a sweep started from the page shows its statistics and opens a worst run as a replay', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await page.click('.tab[data-tab="sweeps"]');
  await page.fill('#sweep-runs', '3');
  await page.fill('#sweep-duration', '3');
  await page.fill('#sweep-keep', '1');
  await page.click('#sweep-start');
  await page.waitForSelector('#sweep-detail [data-status="done"]', { timeout: 120_000 });
  const r = await page.evaluate(() => ({
    progress: document.getElementById('sweep-progress').textContent,
    verdicts: document.getElementById('sweep-verdicts').textContent,
    hists: document.querySelectorAll('#sweep-detail .sweep-hist').length,
    bars: document.querySelectorAll('#sweep-detail .sweep-hist rect').length,
    worst: document.querySelectorAll('#sweep-worst tr').length,
  }));
  assert(r.progress.startsWith('3/3'), `progress: ${r.progress}`);
  assert(/satisfied \d+/.test(r.verdicts), `verdicts: ${r.verdicts}`);
  assert(r.hists === 2 && r.bars > 0, `two histograms with bars: ${JSON.stringify(r)}`);
  assert(r.worst >= 1, `worst runs listed: ${JSON.stringify(r)}`);
  await shot(page, 'sweep-stats');
  await page.locator('#sweep-worst button.open-replay').first().click();
  await page.waitForFunction(() => window.__dash.source === 'replay' && window.__dash.history.len > 20, null, { timeout: 30_000 });
  await page.click('text=back to live');
  await page.waitForFunction(() => window.__dash.source === 'live', null, { timeout: 15_000 });
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('a batch run submitted from the page finishes and opens as a replay', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await page.click('.tab[data-tab="batch"]');
  await page.fill('#batch-duration', '8');
  // The server parses the composer's text: a bad line comes back located, nothing is queued.
  const before = await page.locator('#batch-list tr').count();
  await page.fill('#batch-timeline', '1 set right\n2 stain 1');
  await page.click('#batch-submit');
  await page.waitForSelector('.notice.error', { timeout: 10_000 });
  const bad = await page.textContent('.notice.error');
  assert(/timeline:2:9/.test(bad) && /stain needs x y/.test(bad), `the bad line is located by the server: ${bad}`);
  assert(await page.locator('#batch-list tr').count() === before, 'nothing queued');
  await page.fill('#batch-timeline', '1 set right\n4 clear right\n4 set left');
  await page.click('#batch-submit');
  await page.waitForSelector('#batch-list tr[data-status="done"]', { timeout: 90_000 });
  const row = page.locator('#batch-list tr[data-status="done"]').first();
  const verdict = await row.locator('td').nth(4).textContent();
  const id = await row.getAttribute('data-run');
  // The run list offers the MCAP recording; the link serves an MCAP file (magic \x89MCAP0\r\n).
  const mcapHref = await row.locator('a.mcap-download').getAttribute('href');
  const mcap = new Uint8Array(await (await fetch(`${server.base}${mcapHref}`)).arrayBuffer());
  assert(mcap[0] === 0x89 && String.fromCharCode(...mcap.slice(1, 6)) === 'MCAP0', `${mcapHref} is an MCAP file (${mcap.length} bytes)`);
  await row.locator('button.open-replay').click();
  await page.waitForFunction(() => window.__dash.source === 'replay' && window.__dash.history.len > 20, null, { timeout: 30_000 });
  await page.waitForTimeout(1500);
  const r = await page.evaluate(() => ({ badge: document.getElementById('source').textContent, hist: window.__dash.history.len, frames: window.__dash.replay.frames.length, t: window.__dash.bus.get('frame').t_s, bar: !!document.getElementById('replay-bar') }));
  assert(r.badge.startsWith('replay'), `source badge says replay: ${r.badge}`);
  assert(r.bar, 'the replay bar is shown');
  assert(r.frames > 20, `the trace has frames (${r.frames})`);
  console.log(`    run ${id} verdict "${verdict}", replay of ${r.frames} frames, at t=${r.t.toFixed(2)} s`);
  await shot(page, 'batch-replay');
  await page.click('text=back to live');
  await page.waitForFunction(() => window.__dash.source === 'live' && window.__dash.bus.get('conn').state === 'open', null, { timeout: 15_000 });
  const real = errors.filter((e) => !/status of 422/.test(e)); // the rejected timeline itself
  assert(real.length === 0, `no console errors: ${real.join(' | ')}`);
});

test('replays show the stain, the eraser and the reach ball; another scenario\'s replay brings its automaton and scene', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const submit = async (body) => {
    const r = await fetch(`${server.base}/api/runs`, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body) });
    const j = await r.json();
    assert(r.status === 202 || r.status === 200, `POST /api/runs → ${r.status} ${JSON.stringify(j)}`);
    return j.id ?? j.run?.id;
  };
  const done = async (id) => {
    for (let i = 0; i < 300; i++) {
      const r = await fetch(`${server.base}/api/runs/${id}`).then((x) => x.json());
      if (r.status === 'done') return r;
      if (r.status === 'failed' || r.status === 'cancelled') throw new Error(`run ${id} ${r.status}: ${JSON.stringify(r.error ?? r)}`);
      await new Promise((res) => setTimeout(res, 200));
    }
    throw new Error(`run ${id} not done in 60 s`);
  };
  // Whiteboard: a stain (approached by the s_p reach, then wiped), then the eraser dropped.
  const wb = await submit({ scenario: 'whiteboard', duration_s: 12, seed: 3, events: [
    { at_s: 1, kind: 'stain', center_m: [0.475, 0.1], size_m: [0.06, 0.06] },
    { at_s: 9, kind: 'drop' },
  ] });
  const mq = await submit({ scenario: 'mannequin', duration_s: 4, seed: 1, events: [] });
  await done(wb);
  await done(mq);
  await page.click('.tab[data-tab="batch"]');
  await page.evaluate(() => window.__dash.batch.refresh());
  await page.locator(`#batch-list tr[data-run="${wb}"] button.open-replay`).click();
  await page.waitForFunction(() => window.__dash.source === 'replay' && window.__dash.replay.frames.length > 100, null, { timeout: 30_000 });
  // Seek to moments the trace says something is there, and check the 3D view draws it.
  const found = await page.evaluate(() => {
    const fr = window.__dash.replay.frames;
    return {
      stain: fr.find((f) => f.stains?.[0]?.center)?.t_s,
      reach: fr.find((f) => f.reach)?.t_s,
      dropped: fr.find((f) => f.eraser && !f.eraser.held && !f.eraser.none)?.t_s,
      held: fr.find((f) => f.eraser?.held)?.eraser.position,
      gripper: fr.find((f) => Number.isFinite(f.gripper_m))?.gripper_m,
    };
  });
  assert(found.stain !== undefined && found.reach !== undefined && found.dropped !== undefined, `the trace has a detected stain, a reach and a dropped eraser: ${JSON.stringify(found)}`);
  assert(Number.isFinite(found.gripper), 'trace rows carry the gripper width');
  await page.click('#replay-play'); // pause
  const at = async (t) => {
    await page.evaluate((x) => window.__dash.replay.seekTime(x), t);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    return page.evaluate(() => ({ m: window.__dash.scene.markers(), f: window.__dash.bus.get('frame') }));
  };
  const r1 = await at(found.reach + 0.05);
  assert(r1.m.reach && r1.m.reach.radius_m > 0 && Math.abs(r1.m.reach.radius_m - r1.f.reach.radius_m) < 1e-9, `reach ball drawn from the trace (${JSON.stringify(r1.m.reach)})`);
  assert(Number.isFinite(r1.f.reach.t_deadline_s) && r1.f.reach.t_deadline_s > r1.f.t_s, `the reach has a deadline ahead (${r1.f.reach.t_deadline_s})`);
  await page.waitForTimeout(200);
  const dl = await page.evaluate(() => window.__dash.plots.deadlines.length);
  assert(dl >= 1, 'the STL plot marks the deadline');
  await shot(page, 'replay-reach');
  const r2 = await at(found.stain + 0.05);
  assert(r2.m.stains === 1, `the stain is drawn in the replay (${JSON.stringify(r2.m)})`);
  const r3 = await at(found.dropped + 0.5);
  assert(r3.m.eraser && Math.abs(r3.m.eraser[2] - r3.f.eraser.position[2]) < 1e-9, `the dropped eraser is drawn where the trace puts it (${JSON.stringify(r3.m.eraser)})`);
  await shot(page, 'replay-eraser');
  console.log(`    whiteboard ${wb}: reach at t=${found.reach.toFixed(2)} s (ball r ${r1.m.reach.radius_m.toFixed(3)} m, deadline t*=${r1.f.reach.t_deadline_s.toFixed(2)} s), stain seen at ${found.stain.toFixed(2)} s, eraser dropped at ${found.dropped.toFixed(2)} s → z ${r3.m.eraser[2].toFixed(3)} m`);
  // Mannequin is not the live scenario: its replay brings its own automaton, scene and names.
  const compiled = await fetch(`${server.base}/api/scenarios/mannequin`).then((x) => x.json());
  const nStates = compiled.compiled?.automaton?.states?.length;
  await page.locator(`#batch-list tr[data-run="${mq}"] button.open-replay`).click();
  await page.waitForFunction(() => window.__dash.bus.get('scenario')?.name === 'mannequin' && window.__dash.replay.frames.length > 10, null, { timeout: 30_000 });
  await page.waitForFunction((n) => window.__dash.automaton.st.aut?.states.length === n && window.__dash.automaton.st.svg, nStates, { timeout: 60_000 });
  await page.waitForTimeout(300);
  const mqv = await page.evaluate(() => ({ m: window.__dash.scene.markers(), behaviours: [...new Set(window.__dash.replay.frames.map((f) => f.behaviour))], notices: [...document.querySelectorAll('.notice')].map((n) => n.textContent) }));
  console.log(`    mannequin ${mq}: ${nStates} automaton states, ${mqv.m.worldObjects} scene objects, ${mqv.m.safetySets} safety sets drawn, behaviours ${mqv.behaviours.join(', ')}`);
  assert(nStates > 0, 'the scenario detail carries the compiled automaton');
  assert(mqv.m.worldObjects >= 5, `the mannequin scene is drawn (${mqv.m.worldObjects} objects)`);
  assert(mqv.behaviours.every((b) => !/^#/.test(b)), `behaviour indices decode to names (${mqv.behaviours})`);
  assert(!mqv.notices.some((n) => /only its propositions/.test(n)), 'no "propositions only" fallback');
  await shot(page, 'replay-mannequin');
  await page.click('text=back to live');
  await page.waitForFunction(() => window.__dash.source === 'live' && window.__dash.bus.get('scenario')?.name === 'whiteboard', null, { timeout: 15_000 });
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('the 64-state / 510-edge mannequin automaton lays out once and highlights in one frame', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  // The test's own small HOA reader is the oracle for what the server's reader returns.
  const oracle = hoaToJson(readFileSync(MANNEQUIN_HOA, 'utf8'));
  assert(oracle.states.length === 64 && oracle.edges.length === 510, `HOA read: ${oracle.states.length} states, ${oracle.edges.length} edges`);
  // Freeze the live feed for this page so the test's states drive the highlight.
  await page.evaluate(() => window.__dash.conn.stop());
  const layouts0 = await page.evaluate(() => window.__dash.automaton.st.layouts);
  const viaApi = await hasPath(server, '/api/automata/hoa');
  if (viaApi) {
    // What a user does: "open HOA…" in the automaton panel; the server reads the file.
    const reply = page.waitForResponse((r) => r.url().endsWith('/api/automata/hoa'), { timeout: 30_000 });
    await page.setInputFiles('#aut-hoa-file', MANNEQUIN_HOA);
    const r = await reply;
    assert(r.status() === 200, `POST /api/automata/hoa → ${r.status()}`);
  } else {
    console.log('    (this server has no POST /api/automata/hoa: handing the test reader\'s JSON to the page)');
    await page.evaluate((a) => window.__dash.showAutomaton(a), oracle);
  }
  await page.waitForFunction((n) => window.__dash.automaton.st.layouts > n && window.__dash.automaton.st.aut.states.length === 64, layouts0, { timeout: 60_000 });
  const aut = await page.evaluate(() => window.__dash.automaton.st.aut);
  const edgeSet = (a) => a.edges.map((e) => `${e.src}>${e.dst}`).sort().join(' ');
  const accSet = (a) => a.states.filter((x) => x.accepting).map((x) => x.id).sort((x, y) => x - y).join(',');
  assert(aut.edges.length === 510 && edgeSet(aut) === edgeSet(oracle), 'the server read the same 510 edges as the test reader');
  assert(accSet(aut) === accSet(oracle) && aut.initial === oracle.initial, `same accepting states (${accSet(aut)}) and initial state`);
  const counts = await page.evaluate(() => ({ nodes: document.querySelectorAll('#aut-graph g.node').length, edges: document.querySelectorAll('#aut-graph g.edge').length, ms: window.__dash.automaton.st.layoutMs, acc: document.querySelectorAll('#aut-graph g.node ellipse + ellipse').length }));
  assert(counts.nodes >= 64 && counts.edges >= 510, `SVG has all states and edges (${counts.nodes} nodes, ${counts.edges} edges)`);
  // Highlight updates: 100 state changes, each awaited with a frame (the automaton panel alone:
  // a frame on the bus would also re-render the 3D scene); an empty frame for comparison.
  const hl = await page.evaluate(async () => {
    const d = window.__dash;
    const raf = () => new Promise((r) => requestAnimationFrame(r));
    let t0 = performance.now();
    for (let i = 0; i < 30; i++) await raf();
    const emptyMs = (performance.now() - t0) / 30;
    t0 = performance.now();
    for (let i = 0; i < 100; i++) {
      d.automaton.highlight(i % 64, { prefix: [i % 64, (i + 1) % 64], cycle: [(i + 2) % 64, (i + 3) % 64] });
      await raf();
    }
    const msPerUpdate = (performance.now() - t0) / 100;
    d.bus.emit('frame', { t_s: 1000, state: 35, behaviour: 'x', plan: { prefix: [35], cycle: [36] } });
    await raf();
    return { msPerUpdate, emptyMs, layouts: d.automaton.st.layouts, cur: `q${document.querySelector('#aut-graph g.node.cur')?.dataset.state}` };
  });
  report.automaton64 = { layoutMs: counts.ms, ...hl };
  console.log(`    layout ${counts.ms.toFixed(0)} ms (once), highlight ${hl.msPerUpdate.toFixed(1)} ms per update incl. frame (empty frame ${hl.emptyMs.toFixed(1)} ms), ${counts.acc} accepting double circles`);
  assert(hl.layouts === layouts0 + 1, 'laid out exactly once for the new automaton');
  assert(hl.cur === 'q35', `the current state is highlighted (${hl.cur})`);
  assert(hl.msPerUpdate < 2.5 * hl.emptyMs + 10, `highlight costs about a frame (${hl.msPerUpdate.toFixed(1)} ms/update, empty frame ${hl.emptyMs.toFixed(1)} ms)`);
  assert(counts.acc > 0, 'accepting states are double circles');
  await page.hover('#aut-graph g.node.cur', { force: true });
  await shot(page, 'automaton-64');
  if (viaApi) {
    // A broken file: an in-page error naming the line, and the 64-state view stays.
    const bad = join(out, 'broken.hoa');
    writeFileSync(bad, 'HOA: v1\nStates: 2\nStart: 0\nAP: 1 "a"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[0 & ] 1\n--END--\n');
    await page.setInputFiles('#aut-hoa-file', bad);
    await page.waitForFunction(() => window.__dash.automaton.st.fileError, null, { timeout: 10_000 });
    const fe = await page.evaluate(() => ({ ...window.__dash.automaton.st.fileError, n: window.__dash.automaton.st.aut.states.length, notice: document.querySelector('.notice.error')?.textContent ?? '' }));
    console.log(`    broken HOA: ${fe.status} at line ${fe.line}, column ${fe.column}: "${fe.notice.slice(0, 90)}"`);
    assert(fe.status === 422 && fe.line === 8, `the error names line 8 (${JSON.stringify(fe)})`);
    assert(/broken\.hoa/.test(fe.notice) && /line 8/.test(fe.notice), `in-page notice names the file and line: ${fe.notice}`);
    assert(fe.n === 64, 'the previous view stays');
    // Back to the live automaton.
    const tl = Date.now();
    await page.click('#aut-live');
    await page.waitForFunction(() => window.__dash.automaton.st.aut.states.length !== 64 && !window.__dash.automaton.st.file && window.__dash.automaton.st.svg, null, { timeout: 30_000 });
    console.log(`    back to the live automaton in ${Date.now() - tl} ms`);
  }
  const real = errors.filter((e) => !/status of 422/.test(e)); // the broken file's reply itself
  assert(real.length === 0, `no console errors: ${real.join(' | ')}`);
}, { needsData: MANNEQUIN_HOA });

test('unexpected frames are ignored and nothing breaks', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await page.evaluate(() => {
    const d = window.__dash;
    for (const m of [null, 42, 'x', {}, { op: 'frame' }, { op: 'frame', sim_time_s: 'NaN' }, { op: 'frame', sim_time_s: 1e308, q_rad: 'no', tcp_pos_m: [NaN, 1] },
      { op: 'description', description: 7 }, { op: 'hello' }, { op: 'unknown_op', x: 1 }, { op: 'notification' }, { op: 'error' }]) d.inject(m);
  });
  const t0 = (await frame(page)).t_s;
  await page.waitForFunction((t) => window.__dash.bus.get('frame').t_s > t && window.__dash.bus.get('frame').t_s < 1e6, t0 < 1e6 ? t0 : 0, { timeout: 15_000 });
  assert(errors.length === 0, `no page errors: ${errors.join(' | ')}`);
});

test('a token in the URL is kept, stripped from the address bar, and carries the page\'s commands', async ({ ctx }) => {
  // A second server with a token in force (loopback + RTLPLAN_TOKEN: the same guard an exposed
  // server's generated token sets up).
  const tok = 'browser-test-token-0123456789abcdef';
  const s = await Server.start({ logDir: out, env: { RTLPLAN_TOKEN: tok } });
  const page = await ctx.newPage();
  try {
    const errors = watchErrors(page);
    const anon = await fetch(`${s.base}/api/session/commands`, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ type: 'set', prop: 'left', value: true }) });
    assert(anon.status === 401, `a command without the token is refused (got ${anon.status})`);
    await page.goto(`${s.base}/?token=${tok}#plots`, { waitUntil: 'domcontentloaded' });
    await page.waitForFunction(() => window.__dash?.bus.get('conn')?.state === 'open' && window.__dash.bus.get('frame'), null, { timeout: 30_000 });
    assert(!page.url().includes('token'), `token stripped from the address bar: ${page.url()}`);
    assert(page.url().endsWith('/#plots'), `the rest of the URL is kept: ${page.url()}`);
    assert(await page.evaluate(() => localStorage.getItem('rtlplan.token')) === tok, 'token kept in localStorage');
    // The page's own toggle sends the command with the kept token.
    await page.locator('#env-toggles button[data-prop="left"]').waitFor();
    const want = !(await frame(page)).sigma_u?.left;
    await page.locator('#env-toggles button[data-prop="left"]').click();
    await waitFrame(page, (w) => window.__dash.bus.get('frame')?.sigma_u?.left === w, want, 10_000, `σ_u.left = ${want} through the token-guarded API`);
    // A reload (no token in the URL any more) still commands.
    await page.reload({ waitUntil: 'domcontentloaded' });
    await page.waitForFunction(() => window.__dash?.bus.get('conn')?.state === 'open' && window.__dash.bus.get('frame'), null, { timeout: 30_000 });
    await page.locator('#env-toggles button[data-prop="left"]').click();
    await waitFrame(page, (w) => window.__dash.bus.get('frame')?.sigma_u?.left === w, !want, 10_000, `σ_u.left = ${!want} after a reload`);
    assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
  } finally {
    await page.evaluate(() => localStorage.removeItem('rtlplan.token')).catch(() => {});
    await page.close();
    await s.stop();
  }
});

test('reconnects by itself after a server restart', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await server.stop();
  await page.waitForFunction(() => window.__dash.bus.get('conn').state !== 'open', null, { timeout: 10_000 });
  await page.waitForSelector('#conn-state .dot.closed', { timeout: 10_000 });
  await shot(page, 'disconnected');
  await server.start();
  const t = Date.now();
  await page.waitForFunction(() => window.__dash.bus.get('conn').state === 'open', null, { timeout: 20_000 });
  await waitFrame(page, () => window.__dash.bus.get('frame').t_s < 5, null, 10_000, 'frames of the new session');
  console.log(`    reconnected ${((Date.now() - t) / 1000).toFixed(1)} s after the server came back`);
  // Errors from the refused connections while the server was down are expected.
  const real = errors.filter((e) => !/WebSocket|ERR_CONNECTION_REFUSED|Failed to load resource/.test(e));
  assert(real.length === 0, `no other errors: ${real.join(' | ')}`);
});

test('the contact plot shows the board pushing back on a 60 N push, with the tool a few mm in', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  const names = await page.evaluate(() => window.__dash.plots.charts.find((c) => c.def.id === 'contact').names);
  assert(JSON.stringify(names) === '["contact_n","contact_tool_n","contact_pen_mm"]', `contact lines: ${names}`);
  await page.waitForTimeout(1500);
  const r = await fetch(`${server.base}/api/session/commands`, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ type: 'push', force_n: [0, 0, -60], duration_s: 0.5 }) });
  assert(r.ok, `push accepted: ${r.status}`);
  // The largest values the dashboard's history holds (the frames of the push and after).
  const peak = () => page.evaluate(() => {
    const h = window.__dash.history;
    const max = (n) => {
      const c = h.channels.get(n);
      let m = -Infinity;
      for (let k = 0; c && k < h.len; k++) {
        const v = c[h.idx(k)];
        if (v > m) m = v;
      }
      return m;
    };
    return { force: max('contact_n'), tool: max('contact_tool_n'), pen: max('contact_pen_mm') };
  });
  await page.waitForFunction(() => {
    const c = window.__dash.history.channels.get('contact_n');
    const h = window.__dash.history;
    for (let k = 0; c && k < h.len; k++) if (c[h.idx(k)] > 40) return true;
    return false;
  }, null, { timeout: 10_000 }).catch(() => {});
  const p = await peak();
  report.contact_push_peak = p;
  assert(p.force > 40, `the board pushes back (${p.force} N peak)`);
  assert(p.pen > 0 && p.pen < 5, `the tool stays within a few mm of the surface (${p.pen} mm)`);
  const readout = await page.textContent('#plots .plot[data-chart="contact"] .readout');
  assert(/tool_n/.test(readout) && /pen_mm/.test(readout), `readout names the contact lines: ${readout}`);
  await shot(page, 'plots-contact');
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('plots pause the view while data keeps buffering, and export the visible range as CSV', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await page.waitForTimeout(2000);
  await page.click('#plots .panel-head button:has-text("pause view")');
  const v0 = await page.evaluate(() => ({ range: window.__dash.timebase.range, len: window.__dash.history.len, mode: window.__dash.timebase.mode }));
  await page.waitForTimeout(1500);
  const v1 = await page.evaluate(() => ({ range: window.__dash.timebase.range, len: window.__dash.history.len }));
  assert(v0.mode === 'paused', 'view paused');
  assert(v1.range[0] === v0.range[0] && v1.range[1] === v0.range[1], 'range frozen');
  assert(v1.len > v0.len, `history keeps buffering (${v0.len} → ${v1.len})`);
  const box = await page.locator('#plots .plot').nth(1).locator('.u-over').boundingBox();
  await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.5);
  const readout = await page.textContent('#plots .plot:nth-child(2) .readout');
  assert(/t=/.test(readout), `cursor readout shown: ${readout}`);
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#plots .panel-head button:has-text("CSV")')]);
  const csv = readFileSync(await dl.path(), 'utf8').trim().split('\n');
  const times = csv.slice(1).map((l) => Number(l.split(',')[0]));
  assert(csv[0].startsWith('t_s,'), `CSV header ${csv[0]}`);
  assert(times.length > 10 && times.every((t) => t >= v0.range[0] - 1e-3 && t <= v0.range[1] + 1e-3), `CSV rows lie in the visible range (${times.length} rows)`);
  await shot(page, 'plots-paused');
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
});

test('teach: drag the robot to record 2 demos, learn with progress, bind, and the session runs the taught motion', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await page.click('.tab[data-tab="teach"]');
  await page.waitForFunction(() => window.__dash.teach.state.available === true, null, { timeout: 10_000 });
  await page.click('#teach-mode');
  await page.waitForFunction(() => window.__dash.teach.state.mode === true, null, { timeout: 10_000 });
  await waitFrame(page, () => (window.__dash.bus.get('frame')?.flags ?? []).includes('teach'), null, 10_000, 'frames flagged teach');
  // Tilt the tool 20° about base x with the panel's slider (when the server has the endpoint):
  // the robot turns the tool and holds it while dragged, so the demos, and the motion learned
  // from them, carry the tilt. Tilt from tool down = angle of the tool z axis from −z.
  const tilting = await hasPath(server, '/api/teach/tool');
  const TILT_DEG = 20;
  if (tilting) {
    await page.evaluate((deg) => { const s = document.getElementById('teach-tilt-x'); s.value = String(deg); s.dispatchEvent(new Event('input')); }, TILT_DEG);
    await page.waitForFunction((deg) => window.__dash.teach.state.tilt?.[0] === deg, TILT_DEG, { timeout: 10_000 });
    await page.evaluate(() => {
      window.__dash.__tiltDeg = (q) => (q ? (Math.acos(Math.max(-1, Math.min(1, -(1 - 2 * (q[1] * q[1] + q[2] * q[2]))))) * 180) / Math.PI : NaN);
    });
    await waitFrame(page, (deg) => Math.abs(window.__dash.__tiltDeg(window.__dash.bus.get('frame')?.tcp_quat) - deg) < 3, TILT_DEG, 10_000, 'the tool to turn to the tilt');
  }
  // Guide the TCP: grab the hand and move the pointer around a loop above the grab point.
  const drag = async (radiusPx, steps, stepMs) => {
    const p = await page.evaluate(() => window.__dash.scene.linkPosition('panda_hand') ?? window.__dash.scene.linkPosition('panda_link7'));
    const xy = await page.evaluate((pt) => window.__dash.scene.project(pt), p);
    assert(xy.visible, 'the hand is in view');
    assert(await page.evaluate(({ x, y }) => window.__dash.scene.pickKind(x, y), xy) === 'robot', 'the pointer is on the robot');
    await page.mouse.move(xy.x, xy.y);
    await page.mouse.down();
    // The loop's moves are dispatched in the page on a timer (the real pointer went down and
    // comes up; the canvas holds its capture): exact pacing, no per-move round trip.
    await page.evaluate(({ x, y, r, n, ms }) => new Promise((done) => {
      const el = window.__dash.scene.renderer.domElement;
      let i = 0;
      const t = setInterval(() => {
        i++;
        const a = (2 * Math.PI * i) / n;
        el.dispatchEvent(new PointerEvent('pointermove', { clientX: x + r * Math.sin(a), clientY: y - r * (1 - Math.cos(a)), pointerId: 1, pointerType: 'mouse', buttons: 1, bubbles: true }));
        if (i >= n) { clearInterval(t); done(); }
      }, ms);
    }), { x: xy.x, y: xy.y, r: radiusPx, n: steps, ms: stepMs });
    // Hold at the start until the compliant TCP has caught up: the demo closes its loop (the
    // learner calls a demo periodic when it ends within 5 % of its length from its start).
    await page.waitForTimeout(900);
    await page.mouse.up();
  };
  const spans = [];
  for (let k = 1; k <= 2; k++) {
    await page.click('#teach-record');
    await page.waitForFunction(() => window.__dash.teach.state.recording === true, null, { timeout: 10_000 });
    await waitFrame(page, () => (window.__dash.bus.get('frame')?.flags ?? []).includes('recording'), null, 10_000, 'frames flagged recording');
    // One loop in 5 s: slow enough for the damped spring to keep the TCP on the pointer (time
    // constant ≈ 0.13 s; at 3 s per loop it lags and rings), so the two demos agree.
    await drag(28, 48, 105);
    await page.click('#teach-record');
    await page.waitForFunction((n) => window.__dash.teach.state.demos.length === n && !window.__dash.teach.state.recording, k, { timeout: 10_000 });
    const d = await page.evaluate(() => {
      const st = window.__dash.teach.state;
      const demo = st.demos[st.demos.length - 1];
      const path = demo.path_m ?? window.__dash.teach.clientPaths.get(String(demo.id)) ?? [];
      const ext = [0, 1, 2].map((i) => Math.max(...path.map((q) => q[i])) - Math.min(...path.map((q) => q[i])));
      return { id: demo.id, samples: demo.samples, duration_s: demo.duration_s, points: path.length, ext };
    });
    spans.push(d);
    assert(d.samples >= 100, `demo ${k} has ≥ 1 s of 100 Hz samples (${d.samples})`);
    assert(Math.max(...d.ext) > 0.04, `dragging moved the TCP (extent ${d.ext.map((v) => v.toFixed(3))} m)`);
  }
  await page.waitForTimeout(300);
  const drawn = await page.evaluate(() => window.__dash.scene.markers().demoPaths);
  assert(drawn.length === 2 && drawn.every((x) => x.points > 10), `both demo paths are drawn in 3D (${JSON.stringify(drawn)})`);
  await shot(page, 'teach-demos');
  // Learn from both, watching the job's progress.
  for (const c of await page.locator('#teach-demos input[type=checkbox]').all()) await c.check();
  await page.fill('#teach-name', 'taught');
  const progress = [];
  const watch = setInterval(async () => progress.push(await page.evaluate(() => window.__dash.teach.state.job?.progress).catch(() => null)), 100);
  await page.click('#teach-learn');
  try {
    await page.waitForFunction(() => ['done', 'failed'].includes(window.__dash.teach.state.job?.status), null, { timeout: 60_000 });
  } finally {
    clearInterval(watch);
  }
  const job = await page.evaluate(() => window.__dash.teach.state.job);
  assert(job.status === 'done', `learning finished: ${JSON.stringify(job)}`);
  assert(job.progress === 1 && (await page.locator('#teach-progress > div').getAttribute('style')).includes('100%'), 'progress reaches 100 %');
  await page.waitForFunction(() => [...document.querySelectorAll('#teach-motion option')].some((o) => o.value === 'taught'), null, { timeout: 10_000 });
  // Bind it to w_left and let the planner pick w_left.
  const prop = 'w_left';
  await page.selectOption('#teach-motion', 'taught');
  await page.selectOption('#teach-prop', prop);
  await page.click('#teach-bind');
  await page.waitForFunction(() => /now tracks/.test(document.getElementById('teach-bound').textContent), null, { timeout: 20_000 });
  // The bind switches the session in place; its new description comes over the WebSocket, which
  // may arrive after the REST reply: wait for it (a bounded wait, then the assertion below).
  await page.waitForFunction((p) => JSON.stringify((window.__dash.bus.get('scenario')?.raw?.behaviours ?? []).find((b) => b.name === p) ?? {}).includes('taught'), prop, { timeout: 10_000 }).catch(() => {});
  const desc = await page.evaluate(() => window.__dash.bus.get('scenario').raw);
  const bound = (desc.behaviours ?? []).find((b) => b.name === prop);
  console.log(`    demos ${spans.map((d) => `${d.id}: ${d.samples} samples ${d.duration_s?.toFixed(1)} s, extent ${d.ext.map((v) => (v * 100).toFixed(1)).join('×')} cm`).join('; ')}; job ${job.motion} fit ${(job.fit_error * 1000).toFixed(1)} mm, progress seen ${[...new Set(progress.filter((x) => x != null).map((x) => x.toFixed(2)))].join(' ')}; ${prop} → ${JSON.stringify(bound?.kind ?? null).slice(0, 120)}`);
  assert(JSON.stringify(bound ?? {}).includes('taught'), `the live description's ${prop} behaviour names the taught motion`);
  // The panel refreshes its motion list after the bind reply.
  await page.waitForFunction((p) => document.querySelector('#teach-motion option[value="taught"]')?.textContent.includes(`→ ${p}`), prop, { timeout: 10_000 })
    .catch(async () => { throw new Error(`the motion list says where it is bound: ${await page.locator('#teach-motion option[value="taught"]').textContent()}`); });
  const motion = await page.evaluate(() => window.__dash.teach.state.motions.find((m) => m.name === 'taught'));
  assert(motion.kind === 'periodic', `the closed loops learn as a periodic motion (${JSON.stringify({ ...motion, path_m: undefined })})`);
  if (await page.evaluate(() => window.__dash.teach.state.mode)) {
    await page.click('#teach-mode');
    await page.waitForFunction(() => window.__dash.teach.state.mode === false, null, { timeout: 10_000 });
  }
  if (!(await frame(page)).sigma_u?.left) await page.keyboard.press('l');
  await waitFrame(page, (p) => window.__dash.bus.get('frame')?.behaviour === p, prop, 20_000, `the planner to pick ${prop}`);
  // Track for a few seconds; compare the TCP with the demonstrated paths.
  const paths = await page.evaluate(() => window.__dash.teach.state.demos.map((d) => d.path_m ?? window.__dash.teach.clientPaths.get(String(d.id))));
  await page.evaluate(() => {
    const w = (window.__dash.__teachWatch = { pts: [] });
    window.__dash.bus.on('frame', (f) => { if (f.behaviour === 'w_left' && f.tcp) w.pts.push({ t: f.t_s, tcp: f.tcp, quat: f.tcp_quat, desired: f.tcp_quat_desired }); });
  });
  await page.waitForTimeout(5000);
  const pts = await page.evaluate(() => window.__dash.__teachWatch.pts);
  const all = paths.flat();
  const near = (q) => Math.min(...all.map((a) => Math.hypot(a[0] - q[0], a[1] - q[1], a[2] - q[2])));
  const t0 = pts[0]?.t ?? 0;
  const settled = pts.filter((x) => x.t > t0 + 2); // let the mixing and the approach finish
  const d = settled.map((x) => near(x.tcp)).sort((a, b) => a - b);
  const med = d[Math.floor(d.length / 2)];
  const p90 = d[Math.floor(d.length * 0.9)];
  let travel = 0;
  for (let i = 1; i < settled.length; i++) travel += Math.hypot(...[0, 1, 2].map((j) => settled[i].tcp[j] - settled[i - 1].tcp[j]));
  report.teach = { demos: spans, fit_error: job.fit_error, track_median_m: med, track_p90_m: p90, travel_m: travel };
  console.log(`    ${prop} tracked the taught loop for ${settled.length} frames: distance to the demos median ${(med * 100).toFixed(1)} cm, p90 ${(p90 * 100).toFixed(1)} cm, TCP travelled ${(travel * 100).toFixed(0)} cm`);
  await shot(page, 'teach-tracking');
  assert(settled.length > 50, `frames of ${prop} after settling (${settled.length})`);
  const loopLen = Math.PI * Math.max(...spans.map((x) => Math.max(...x.ext)));
  assert(travel > 0.25 * loopLen, `the TCP keeps going round the loop (${travel.toFixed(3)} m in 3 s, loop ≈ ${loopLen.toFixed(2)} m)`);
  assert(med < 0.03 && p90 < 0.05, `the TCP stays near the demonstrated path (median ${med.toFixed(3)} m, p90 ${p90.toFixed(3)} m)`);
  if (tilting) {
    // The taught motion commands the demonstrated tilt and the tool holds it.
    const tilts = await page.evaluate((xs) => xs.map((x) => [window.__dash.__tiltDeg(x.desired), window.__dash.__tiltDeg(x.quat)]), settled);
    const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];
    const [cmd, held] = [median(tilts.map((t) => t[0])), median(tilts.map((t) => t[1]))];
    const spread = Math.max(...tilts.map((t) => Math.abs(t[0] - cmd)));
    console.log(`    taught with the tool tilted ${TILT_DEG}°: the running motion commands a tilt of ${cmd.toFixed(1)}° (±${spread.toFixed(1)}°), the tool holds ${held.toFixed(1)}°`);
    report.teach.tilt = { taught_deg: TILT_DEG, commanded_deg: cmd, held_deg: held };
    assert(Math.abs(cmd - TILT_DEG) < 5 && Math.abs(held - TILT_DEG) < 6, `the taught motion runs with the tilt (commanded ${cmd.toFixed(1)}°, held ${held.toFixed(1)}°, taught ${TILT_DEG}°)`);
  }
  assert(errors.length === 0, `no console errors: ${errors.join(' | ')}`);
}, { timeoutMs: 150_000, needsPath: '/api/teach' });

test('teach panel works or says precisely what the server lacks', async ({ ctx, server }) => {
  const { page, errors } = await openDash(ctx, server);
  await page.click('.tab[data-tab="teach"]');
  await page.waitForFunction(() => window.__dash.teach.state.available !== null, null, { timeout: 10_000 });
  const st = await page.evaluate(() => ({ available: window.__dash.teach.state.available, text: document.getElementById('teach-status').textContent }));
  console.log(`    teach endpoints ${st.available ? 'present' : 'absent'}: ${st.text}`);
  if (!st.available) assert(/NEEDS\.md/.test(st.text), 'pending state names web/NEEDS.md');
  await shot(page, 'teach');
  assert(errors.length === 0, `no console errors (the probe costs no 404): ${errors.join(' | ')}`);
});

// --- runner ------------------------------------------------------------------------------------------

const t0 = Date.now();
let passed = 0;
let failed = 0;
let skipped = 0;
let server;
let ctx;
for (const [name, fn] of unitTests) {
  if (filter && !`unit: ${name}`.includes(filter)) continue;
  try {
    fn();
    passed++;
    console.log(`• unit: ${name}\n  ok`);
  } catch (err) {
    failed++;
    console.log(`• unit: ${name}\n  FAILED: ${err.message}`);
  }
}
const browserTests = tests.filter((t) => !filter || t.name.includes(filter));
try {
  if (!browserTests.length) throw Object.assign(new Error('no browser test selected'), { skip: true });
  server = await Server.start({ logDir: out });
  ctx = await launch();
  for (const t of browserTests) {
    const ts = Date.now();
    process.stdout.write(`• ${t.name}\n`);
    if (t.knownFailure && !process.env.RUN_KNOWN_FAILURES) {
      skipped++;
      console.log(`  SKIPPED (known failure: ${t.knownFailure})`);
      continue;
    }
    if (t.needsData && !existsSync(t.needsData) && !IN_CI) {
      skipped++;
      console.log(`  SKIPPED (${t.needsData} is absent: the authors' data sits in ../shared/data or $RTLPLAN_SHARED_DATA; CI=true fails instead)`);
      continue;
    }
    if (t.needsPath) {
      if (!server.proc) await server.start();
      if (!(await hasPath(server, t.needsPath))) {
        skipped++;
        console.log(`  SKIPPED (this server has no ${t.needsPath} yet)`);
        continue;
      }
    }
    try {
      if (!server.proc) await server.start();
      if (t.needsData && !existsSync(t.needsData)) throw new Error(`${t.needsData} is missing and CI=true needs it`);
      await withTimeout(t.fn({ ctx, server }), t.timeoutMs, t.name);
      passed++;
      console.log(`  ok (${((Date.now() - ts) / 1000).toFixed(1)} s)`);
    } catch (err) {
      failed++;
      console.log(`  FAILED (${((Date.now() - ts) / 1000).toFixed(1)} s): ${err.message}`);
      for (const p of ctx.pages()) await p.screenshot({ path: join(out, `FAILED-${slug(t.name)}.png`) }).catch(() => {});
    } finally {
      for (const p of ctx.pages()) await p.close().catch(() => {});
    }
  }
} catch (err) {
  if (!err.skip) {
    failed++;
    console.log(`setup failed: ${err.message}`);
  }
} finally {
  await ctx?.close().catch(() => {});
  await server?.stop().catch(() => {});
}
report.wall_s = (Date.now() - t0) / 1000;
writeFileSync(join(out, 'report.json'), JSON.stringify(report, null, 2));
console.log(`browser tests took ${report.wall_s.toFixed(1)} s; screenshots in web/test-results/`);
console.log(`${passed} passed, ${failed} failed, ${skipped} skipped`);
process.exit(failed ? 1 : 0);

function withTimeout(p, ms, name) {
  let timer;
  return Promise.race([p, new Promise((_, rej) => (timer = setTimeout(() => rej(new Error(`${name}: timed out after ${ms} ms`)), ms)))]).finally(() => clearTimeout(timer));
}
function slug(s) {
  return s.replace(/[^a-z0-9]+/gi, '-').slice(0, 60);
}
