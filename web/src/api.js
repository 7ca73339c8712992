// REST client: one function per call shape, errors normalised to ApiError.
// Owns HTTP details (JSON bodies, the server's {code, message, details} error shape, the token).
// Must not touch the DOM or the bus.

export class ApiError extends Error {
  constructor(status, code, message, details) {
    super(message);
    this.status = status;
    this.code = code;
    this.details = details;
  }
}

let cachedToken;

/**
 * The server's token (RTLPLAN_TOKEN, or the one an exposed server generated and printed in the
 * dashboard URL). Taken from `?token=` once: kept in localStorage and stripped from the address
 * bar (so it is not bookmarked, shared or left in history); later calls use the kept one.
 */
export function token() {
  if (cachedToken !== undefined) return cachedToken;
  const params = new URLSearchParams(location.search);
  const q = params.get('token');
  if (q) {
    try {
      localStorage.setItem('rtlplan.token', q);
    } catch {
      // Storage refused (private mode): the token lives for this page only.
    }
    params.delete('token');
    const rest = params.toString();
    history.replaceState(history.state, '', `${location.pathname}${rest ? `?${rest}` : ''}${location.hash}`);
    cachedToken = q;
    return q;
  }
  try {
    cachedToken = localStorage.getItem('rtlplan.token');
  } catch {
    cachedToken = null;
  }
  return cachedToken;
}

/**
 * `path` with the token as a query parameter, for what cannot send a header: download links and
 * plain `fetch`es of server files. Unchanged when no token is kept.
 */
export function authorizedUrl(path) {
  const t = token();
  if (!t) return path;
  return `${path}${path.includes('?') ? '&' : '?'}token=${encodeURIComponent(t)}`;
}

export async function request(method, path, body, { raw = false, timeoutMs = 15000 } = {}) {
  const headers = {};
  const t = token();
  if (t) headers.authorization = `Bearer ${t}`;
  let payload;
  if (body !== undefined) {
    if (typeof body === 'string') {
      headers['content-type'] = 'text/plain';
      payload = body;
    } else {
      headers['content-type'] = 'application/json';
      payload = JSON.stringify(body);
    }
  }
  const ctl = new AbortController();
  const timer = setTimeout(() => ctl.abort(), timeoutMs);
  let res;
  try {
    res = await fetch(path, { method, headers, body: payload, signal: ctl.signal });
  } catch (err) {
    throw new ApiError(0, 'network', `${method} ${path}: ${err.name === 'AbortError' ? 'timed out' : 'server unreachable'}`);
  } finally {
    clearTimeout(timer);
  }
  if (raw && res.ok) return res;
  // The server answers unknown GET paths with the app's index.html (SPA fallback): for an API
  // path that means the endpoint does not exist on this server.
  if (res.ok && path.startsWith('/api/') && (res.headers.get('content-type') ?? '').includes('text/html')) {
    throw new ApiError(404, 'no_endpoint', `${method} ${path}: this server has no such endpoint`);
  }
  const text = await res.text();
  let json = null;
  try {
    json = text ? JSON.parse(text) : null;
  } catch {
    /* not JSON */
  }
  if (!res.ok) {
    const e = json?.error ?? json ?? {};
    throw new ApiError(res.status, e.code ?? `http_${res.status}`, e.message ?? (text || res.statusText), e.details);
  }
  return json ?? text;
}

export const get = (p, o) => request('GET', p, undefined, o);
export const post = (p, b, o) => request('POST', p, b ?? {}, o);
export const del = (p) => request('DELETE', p);
export const put = (p, b) => request('PUT', p, b ?? {});
