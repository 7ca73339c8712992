// The live WebSocket: connects, reconnects by itself with backoff after a server restart,
// counts frames and gaps, and hands every message to the protocol decoder.
// Owns the socket's lifecycle and the 'conn' stream; must not interpret message contents.

import { bus } from './bus.js';
import { token } from './api.js';

export class Connection {
  /**
   * @param {string} path WebSocket path, e.g. '/ws'
   * @param {(msg: any, conn: Connection) => void} onMessage decoder for parsed messages
   * @param {(conn: Connection) => void} onOpen called after each (re)connect
   */
  constructor(path, onMessage, onOpen) {
    this.path = path;
    this.onMessage = onMessage;
    this.onOpen = onOpen;
    this.ws = null;
    this.attempt = 0;
    this.frames = 0;
    this.bad = 0;
    this.stopped = false;
    this.state = 'connecting';
  }

  url() {
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const t = token();
    // The path may carry its own query (`/ws?rate_hz=30`): append the token with the right separator.
    const sep = this.path.includes('?') ? '&' : '?';
    return `${proto}//${location.host}${this.path}${t ? `${sep}token=${encodeURIComponent(t)}` : ''}`;
  }

  start() {
    this.stopped = false;
    this.open();
  }

  open() {
    this.setState('connecting');
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch (err) {
      this.scheduleReconnect(String(err));
      return;
    }
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => {
      this.attempt = 0;
      this.setState('open');
      try {
        this.onOpen?.(this);
      } catch (err) {
        console.warn('[conn] onOpen failed', err);
      }
    };
    ws.onmessage = (ev) => {
      let msg;
      try {
        msg = typeof ev.data === 'string' ? JSON.parse(ev.data) : JSON.parse(new TextDecoder().decode(ev.data));
      } catch {
        this.bad++;
        return; // an unparseable frame is counted and skipped, never fatal
      }
      this.frames++;
      try {
        this.onMessage(msg, this);
      } catch (err) {
        this.bad++;
        if (this.bad <= 5) console.warn('[conn] could not decode a message', err, msg);
      }
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      if (!this.stopped) this.scheduleReconnect(ev.reason || `closed (${ev.code})`);
    };
    ws.onerror = () => {
      /* onclose follows and reconnects */
    };
  }

  scheduleReconnect(reason) {
    this.attempt++;
    const delay = Math.min(5000, 250 * 2 ** Math.min(this.attempt, 5));
    this.setState('closed', reason, delay);
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.open(), delay);
  }

  setState(state, reason, retryMs) {
    this.state = state;
    bus.emit('conn', { state, reason, retryMs, attempt: this.attempt, frames: this.frames, bad: this.bad });
  }

  /** Send a JSON message; returns false (and the caller may fall back to REST) when not open. */
  send(obj) {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(JSON.stringify(obj));
    return true;
  }

  stop() {
    this.stopped = true;
    clearTimeout(this.timer);
    this.ws?.close();
  }
}
