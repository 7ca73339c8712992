// The stream bus: panels subscribe to named streams and never call each other.
// Owns delivery and isolation: a subscriber that throws is reported once per stream and
// never stops delivery to the others. Must not know any stream's payload shape.

export class Bus {
  constructor() {
    /** @type {Map<string, Set<Function>>} */
    this.subs = new Map();
    /** @type {Map<string, any>} latest value per stream, for late subscribers */
    this.latest = new Map();
    this.failures = new Map();
  }

  /** Subscribe; `replay` delivers the latest value at once. Returns an unsubscribe function. */
  on(name, fn, { replay = true } = {}) {
    if (!this.subs.has(name)) this.subs.set(name, new Set());
    this.subs.get(name).add(fn);
    if (replay && this.latest.has(name)) this.call(name, fn, this.latest.get(name));
    return () => this.subs.get(name)?.delete(fn);
  }

  emit(name, value) {
    this.latest.set(name, value);
    const set = this.subs.get(name);
    if (!set) return;
    for (const fn of set) this.call(name, fn, value);
  }

  get(name) {
    return this.latest.get(name);
  }

  call(name, fn, value) {
    try {
      fn(value);
    } catch (err) {
      const n = (this.failures.get(name) ?? 0) + 1;
      this.failures.set(name, n);
      if (n <= 3) console.warn(`[bus] subscriber of "${name}" threw:`, err);
    }
  }
}

export const bus = new Bus();
