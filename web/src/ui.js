// Small DOM helpers and the in-page notice area (errors of rejected commands and specs).
// Owns element creation shorthands and notices; must not know any panel's state.

export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs ?? {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') el.className = v;
    else if (k === 'style' && typeof v === 'object') Object.assign(el.style, v);
    else if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (v === true) el.setAttribute(k, '');
    else el.setAttribute(k, String(v));
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export const $ = (sel, root = document) => root.querySelector(sel);

/** Longest text (formulas, messages quoting them) shown in one piece before it is shortened. */
export const SHORT_CHARS = 160;

/** `text` cut to `max` characters with how much was left out, as the CLI does (`--full`). */
export function shorten(text, max = SHORT_CHARS) {
  const s = String(text ?? '');
  if (s.length <= max) return s;
  const keep = Math.max(8, max - 24);
  let head = s.slice(0, keep);
  const sp = head.lastIndexOf(' ');
  if (sp > keep / 2) head = head.slice(0, sp);
  return `${head} … (+${s.length - head.length} chars)`;
}

/**
 * A span showing `text` shortened when long, with a "show all" / "show less" toggle; the full
 * text is also its tooltip. Short text is a plain span.
 */
export function longText(text, { max = SHORT_CHARS, tag = 'span', attrs = {} } = {}) {
  const full = String(text ?? '');
  const el = h(tag, attrs);
  if (full.length <= max) {
    el.textContent = full;
    return el;
  }
  const body = h('span', { class: 'long-text', title: full.length > 20_000 ? undefined : full }, shorten(full, max));
  const more = h('button', { class: 'link long-toggle', type: 'button' }, 'show all');
  more.onclick = (ev) => {
    ev.stopPropagation();
    const open = more.textContent === 'show all';
    body.textContent = open ? full : shorten(full, max);
    more.textContent = open ? 'show less' : 'show all';
  };
  el.append(body, ' ', more);
  return el;
}

/** Show a notice in the page; errors stay until dismissed or replaced by the same key. */
export function notify(message, { level = 'error', key, ttlMs } = {}) {
  const box = document.getElementById('notices');
  if (!box) return;
  if (key) box.querySelector(`[data-key="${CSS.escape(key)}"]`)?.remove();
  const el = h('div', { class: `notice ${level}`, role: level === 'error' ? 'alert' : 'status', dataset: key ? { key } : {} },
    longText(message),
    h('button', { class: 'x', title: 'dismiss', onclick: () => el.remove() }, '×'));
  box.prepend(el);
  while (box.children.length > 6) box.lastChild.remove();
  const ttl = ttlMs ?? (level === 'error' ? 15000 : 4000);
  setTimeout(() => el.remove(), ttl);
}

export function clearNotice(key) {
  document.querySelector(`#notices [data-key="${CSS.escape(key)}"]`)?.remove();
}

/** Run an async action, reporting its failure as an in-page error. */
export async function guarded(what, fn) {
  try {
    return await fn();
  } catch (err) {
    notify(`${what}: ${err.message}${err.code && err.code !== 'network' ? ` [${err.code}]` : ''}`, { key: what });
    return undefined;
  }
}

export function fmt(v, digits = 3) {
  if (v === undefined || v === null || Number.isNaN(v)) return '—';
  if (typeof v !== 'number') return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(2);
  return v.toFixed(digits);
}

export function download(filename, text, type = 'text/plain') {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = h('a', { href: url, download: filename });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

/** A panel frame with a title bar (and optional tools) returning its body element. */
export function panel(root, title, tools = []) {
  root.classList.add('panel');
  const body = h('div', { class: 'panel-body' });
  root.replaceChildren(h('header', { class: 'panel-head' }, h('span', { class: 'panel-title' }, title), h('span', { class: 'tools' }, ...tools)), body);
  return body;
}
