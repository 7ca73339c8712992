// Boot: creates the shared bus, history and time base, mounts every panel, and connects the
// live socket. Panels only meet through the bus (named streams), never each other.

import './style.css';
import { bus } from './bus.js';
import { History } from './history.js';
import { TimeBase } from './timebase.js';
import { Connection } from './connection.js';
import { Replay } from './replay.js';
import * as proto from './protocol.js';
import { authorizedUrl } from './api.js';
import { notify, guarded } from './ui.js';
import { mountScene } from './panels/scene3d.js';
import { mountPlots } from './panels/plots.js';
import { mountAutomaton } from './panels/automaton.js';
import { mountSpec } from './panels/spec.js';
import { mountEnvironment } from './panels/environment.js';
import { mountRunControl } from './panels/runcontrol.js';
import { mountBatch } from './panels/batch.js';
import { mountSweeps } from './panels/sweeps.js';
import { mountTeach } from './panels/teach.js';

/** 60 s at up to 1 kHz of samples; older samples are dropped. */
const HISTORY_SAMPLES = 60_000;

const history = new History(HISTORY_SAMPLES);
const timebase = new TimeBase(bus);
const replay = new Replay(bus, history, timebase);
const stats = { unknown: 0 };
let source = 'live';

const conn = new Connection(`${proto.WS_PATH}?rate_hz=${proto.RATE_HZ}`, (msg) => {
  if (source !== 'live') return; // keep the socket, ignore it while a replay plays
  proto.decode(msg, bus, stats);
}, (c) => c.send({ op: 'subscribe', rate_hz: proto.RATE_HZ }));

let liveScenario = null; // the live description, to decode and draw replays of the same scenario
const actions = wrapErrors(proto.makeActions({ scenario: () => liveScenario }));
bus.on('scenario', (sc) => {
  if (source === 'live') liveScenario = sc;
});
actions.openReplay = (id) => guarded('open replay', async () => {
  const run = await actions.getRun(id);
  const name = run?.request?.scenario;
  // Trace rows carry σ as bitmasks and the behaviour as an index: decode them with the run's
  // scenario (the live description when it is the same scenario, else the scenario detail's
  // compiled description).
  let scenario = name && liveScenario?.name === name ? liveScenario : null;
  if (!scenario && name) scenario = proto.normDescription((await actions.getScenario(name))?.compiled);
  else if (!scenario && run?.request?.scenario_toml) notify(`replay of run ${id}: its scenario was sent inline and the server keeps no description of it; names follow the live scenario`, { level: 'info', key: 'replay' });
  const trace = await actions.fetchTrace(id);
  const rows = Array.isArray(trace) ? trace : trace.frames ?? trace.rows ?? [];
  const decoding = (scenario ?? liveScenario)?.decoding;
  const frames = rows.map((r) => proto.normSample(r, decoding)).filter(Boolean);
  if (!frames.length) throw new Error(`run ${id} has an empty trace`);
  source = 'replay';
  replay.open(id, frames, { automaton: scenario?.automaton, scenario: scenario ?? undefined });
});
actions.goLive = () => {
  replay.stop();
  source = 'live';
  history.clear();
  bus.emit('reset', {});
  bus.emit('source', { kind: 'live' });
  conn.ws?.close(); // reconnect: the hello brings back the live scenario and automaton
};

bus.on('sample', (s) => {
  history.push(s.t_s, proto.channels(s));
  timebase.advance(s.t_s);
});
bus.on('reset', () => history.clear(), { replay: false });
bus.on('server-error', (e) => notify(`server: ${e.message ?? JSON.stringify(e)}${e.code ? ` [${e.code}]` : ''}`, { key: 'server-error' }));
bus.on('notification', (n) => {
  if (/miss|fail|violat|deadlock|nan/i.test(`${n.kind}`)) notify(`t=${(n.sim_time_s ?? 0).toFixed(2)} s ${n.kind}: ${n.message ?? ''}`, { level: 'error', key: `n-${n.kind}` });
});

const env = mountEnvironment(document.getElementById('environment'), { bus, actions });
mountRunControl(document.getElementById('runcontrol'), { bus, actions });
const spec = mountSpec(document.getElementById('spec'), { bus, actions });
const scene = mountScene(document.getElementById('scene'), { bus, actions, robotUrdfPath: authorizedUrl(proto.ROBOT_URDF), getStainRadius: env.getStainRadius });
const plots = mountPlots(document.getElementById('plots'), { bus, history, timebase });
const automaton = mountAutomaton(document.getElementById('automaton'), { bus, timebase, actions });
const batch = mountBatch(document.getElementById('batch'), { bus, actions });
const sweeps = mountSweeps(document.getElementById('sweeps'), { bus, actions });
const teach = mountTeach(document.getElementById('teach'), { bus, actions });

// Scenario picker in the top bar: loading another scenario swaps the live session.
const scenarioSel = document.createElement('select');
scenarioSel.id = 'scenario-select';
scenarioSel.title = 'load another scenario into the live session';
document.getElementById('scenario-name').replaceWith(scenarioSel);
bus.on('scenarios', (list) => {
  const cur = bus.get('scenario')?.name;
  scenarioSel.replaceChildren(...list.map((x) => new Option(x.name, x.name, false, x.name === cur)));
  scenarioSel.title = list.map((x) => `${x.name}: ${x.description ?? x.title ?? ''}`).join('\n');
});
bus.on('scenario', (sc) => {
  if (!sc?.name || source !== 'live') return;
  if (![...scenarioSel.options].some((o) => o.value === sc.name)) scenarioSel.append(new Option(sc.name, sc.name));
  scenarioSel.value = sc.name;
});
scenarioSel.onchange = () => guarded('load scenario', async () => {
  await actions.loadScenario(scenarioSel.value);
  notify(`loaded scenario ${scenarioSel.value}`, { level: 'info', key: 'scenario' });
});
let scenariosListed = false;
bus.on('conn', (c) => {
  if (c.state !== 'open' || scenariosListed) return;
  scenariosListed = true;
  guarded('list scenarios', async () => bus.emit('scenarios', await actions.listScenarios().then((r) => (Array.isArray(r) ? r : r.scenarios ?? [])).then((l) => l.map((x) => (typeof x === 'string' ? { name: x } : x)))));
});

for (const tab of document.querySelectorAll('.tab')) {
  tab.addEventListener('click', () => {
    for (const t of document.querySelectorAll('.tab')) t.classList.toggle('active', t === tab);
    for (const p of document.querySelectorAll('.tabpane')) p.classList.toggle('active', p.id === tab.dataset.tab);
  });
}

// Keyboard help (the shortcuts each panel registers).
const help = document.createElement('button');
help.textContent = '?';
help.title = 'keyboard shortcuts';
help.id = 'help';
document.getElementById('topbar').append(help);
help.onclick = () => notify([
  'Keyboard shortcuts (outside text fields):',
  '  letter shown on a toggle   set / clear that proposition',
  '  Space                      pause / resume the simulation',
  '  S                          single step while paused',
  '  P                          pause / follow the plot view',
  '  F                          follow the TCP in 3D',
  '  Ctrl-Enter (in the editor) apply the specification',
  'Mouse: click the board = place a stain; drag the robot = push it;',
  'drag across a plot = zoom all plots (double-click: back to live).',
].join('\n'), { level: 'info', key: 'help', ttlMs: 20000 });

conn.start();
timebase.emit();

/** Every command reports its failure in the page; callers get undefined instead of a throw. */
function wrapErrors(a) {
  const quiet = new Set(['automatonFromHoa', 'getScenario', 'loadScenario', 'checkSpec', 'applySpec', 'listRuns', 'fetchTrace', 'timelineKinds', 'traceUrl', 'submitRun', 'listScenarios', 'getRun', 'deleteRun', 'getSweep', 'listSweeps', 'startSweep']);
  const out = {};
  for (const [k, fn] of Object.entries(a)) {
    if (typeof fn !== 'function' || quiet.has(k)) out[k] = fn;
    else out[k] = (...args) => guarded(k, () => fn(...args));
  }
  return out;
}

// Test and debugging hooks (read-only views of panel state, plus the test-only automaton path).
window.__dash = {
  bus, history, timebase, conn, stats, scene, plots, automaton, spec, batch, sweeps, teach, replay,
  get source() { return source; },
  showAutomaton: (json) => bus.emit('automaton', json),
  inject: (msg) => proto.decode(msg, bus, stats),
};
