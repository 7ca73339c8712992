// The one time model: sim time in seconds, a view window over it, and the view mode.
// 'follow' tracks the newest sample; 'paused' freezes the visible range (data keeps buffering)
// so a cursor can read values. Owns the 'view' stream; pausing the view never pauses the sim.

export class TimeBase {
  constructor(bus) {
    this.bus = bus;
    this.mode = 'follow';
    this.window_s = 20;
    this.now_s = 0;
    this.range = [0, this.window_s];
  }

  /** Called with each sample's sim time. */
  advance(t_s) {
    if (!Number.isFinite(t_s)) return;
    this.now_s = t_s;
    if (this.mode === 'follow') this.range = [Math.max(0, t_s - this.window_s), Math.max(this.window_s, t_s)];
  }

  setWindow(s) {
    this.window_s = Math.min(60, Math.max(5, s));
    if (this.mode === 'follow') this.advance(this.now_s);
    this.emit();
  }

  pauseAt(t0, t1) {
    this.mode = 'paused';
    if (t1 > t0) this.range = [t0, t1];
    this.emit();
  }

  follow() {
    this.mode = 'follow';
    this.advance(this.now_s);
    this.emit();
  }

  toggle() {
    if (this.mode === 'follow') this.pauseAt(...this.range);
    else this.follow();
  }

  reset() {
    this.now_s = 0;
    this.range = [0, this.window_s];
    this.emit();
  }

  emit() {
    this.bus.emit('view', { mode: this.mode, window_s: this.window_s, range: [...this.range] });
  }
}
