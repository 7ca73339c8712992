// Environment panel: the uncontrollable propositions the user sets (toggles with keyboard
// shortcuts), the scenario's event buttons (the description's vocabulary), and the size of a
// stain placed by clicking the board in the 3D view. Owns only these controls; commands go through `actions`.

import { h, panel } from '../ui.js';
import { isTyping } from './scene3d.js';

export function mountEnvironment(root, { bus, actions }) {
  const body = panel(root, 'Environment', [h('span', { class: 'muted' }, 'σ_u')]);
  const toggles = h('div', { class: 'env-grid', id: 'env-toggles' });
  const sensed = h('div', { class: 'env-row', id: 'env-sensed', title: 'uncontrollable propositions the simulated world sets (camera, gripper, presence...)' });
  const events = h('div', { class: 'env-row', id: 'env-events' });
  const size = h('input', { type: 'number', id: 'stain-size', min: 1, max: 20, step: 0.5, value: 3, title: 'stain radius [cm]' });
  const stainRow = h('div', { class: 'env-row' }, h('label', { for: 'stain-size' }, 'stain radius'), size, h('span', { class: 'muted' }, 'cm — click the board in 3D'));
  body.append(toggles, sensed, h('div', { class: 'subhead' }, 'events'), events, stainRow);

  const buttons = new Map(); // prop → button
  const badges = new Map(); // sensed prop → badge
  const keys = new Map(); // key → prop
  let values = {};

  bus.on('scenario', (sc) => {
    buttons.clear();
    keys.clear();
    const userProps = (sc?.propositions ?? []).filter((p) => p.kind === 'uncontrollable' && (p.user_settable ?? p.source === 'user'));
    toggles.replaceChildren(...userProps.map((p) => {
      const key = pickKey(p.name, keys);
      if (key) keys.set(key, p.name);
      const b = h('button', { dataset: { prop: p.name }, title: `${p.description ?? p.name}${key ? ` — key ${key.toUpperCase()}` : ''}`, onclick: () => toggle(p.name) },
        h('span', {}, p.name), key ? h('kbd', {}, key.toUpperCase()) : '');
      buttons.set(p.name, b);
      return b;
    }));
    if (!userProps.length) toggles.append(h('span', { class: 'muted' }, 'no user-set propositions in this scenario'));
    badges.clear();
    const sensedProps = (sc?.propositions ?? []).filter((p) => p.kind === 'uncontrollable' && !p.user_settable);
    sensed.replaceChildren(...sensedProps.map((p) => {
      const b = h('span', { class: 'badge', dataset: { prop: p.name }, title: `set by ${p.source}` }, p.name);
      badges.set(p.name, b);
      return b;
    }));
    const evs = sc?.events ?? [];
    // The scenario's event buttons, as the server's vocabulary names them.
    events.replaceChildren(...evs.map((ev) => h('button', { dataset: { event: ev.kind }, onclick: () => actions.event(ev.kind) }, ev.label)));
    if (!evs.length) events.append(h('span', { class: 'muted' }, 'none'));
    stainRow.style.display = sc?.stains === false ? 'none' : '';
    paint();
  });

  bus.on('frame', (f) => {
    const u = f.sigma_u;
    if (!u) return;
    let changed = false;
    for (const k of [...buttons.keys(), ...badges.keys()]) if (!!u[k] !== !!values[k]) changed = true;
    values = u;
    if (changed) paint();
  });

  function paint() {
    for (const [name, b] of buttons) b.classList.toggle('on', !!values[name]);
    for (const [name, b] of badges) b.classList.toggle('live', !!values[name]);
  }

  function toggle(name) {
    actions.setProp(name, !values[name]);
  }

  window.addEventListener('keydown', (e) => {
    if (isTyping(e) || e.ctrlKey || e.metaKey || e.altKey) return;
    const prop = keys.get(e.key.toLowerCase());
    if (prop) {
      e.preventDefault();
      toggle(prop);
    }
  });

  return { getStainRadius: () => Math.max(0.005, Number(size.value) / 100 || 0.03) };
}

// Keys taken by other panels: f (follow TCP), p (pause view), space (pause sim), s (step).
const RESERVED = new Set(['f', 'p', ' ', 's']);
function pickKey(name, taken) {
  for (const c of name.toLowerCase()) {
    if (/[a-z]/.test(c) && !taken.has(c) && !RESERVED.has(c)) return c;
  }
  for (const c of '123456789') if (!taken.has(c)) return c;
  return null;
}
