// Bounded client-side history of telemetry: one time ring plus one ring per numeric channel.
// Owns memory bounds and range queries (visible window, decimation for drawing, CSV rows).
// Must not know what the channels mean or how they are drawn.

export class History {
  /** @param {number} capacity samples kept (oldest dropped first) */
  constructor(capacity) {
    this.capacity = capacity;
    this.t = new Float64Array(capacity);
    /** @type {Map<string, Float64Array>} */
    this.channels = new Map();
    this.head = 0; // next write index
    this.len = 0;
    this.version = 0; // bumps on every push/clear, lets drawers skip unchanged data
  }

  /** Forget every sample and channel (a new session or replay may have other channels). */
  clear() {
    this.head = 0;
    this.len = 0;
    this.channels.clear();
    this.version++;
  }

  channel(name) {
    let c = this.channels.get(name);
    if (!c) {
      c = new Float64Array(this.capacity).fill(NaN);
      this.channels.set(name, c);
    }
    return c;
  }

  /** Append one sample; `values` maps channel name to number (missing = NaN). */
  push(t_s, values) {
    if (!Number.isFinite(t_s)) return;
    // Time must not go backwards: a jump back means a new session, so start over.
    if (this.len > 0 && t_s < this.lastTime() - 1e-9) this.clear();
    const i = this.head;
    this.t[i] = t_s;
    for (const c of this.channels.values()) c[i] = NaN;
    for (const name in values) {
      const v = values[name];
      this.channel(name)[i] = typeof v === 'number' ? v : NaN;
    }
    this.head = (i + 1) % this.capacity;
    if (this.len < this.capacity) this.len++;
    this.version++;
  }

  /** Ring index of the k-th oldest sample. */
  idx(k) {
    return (this.head - this.len + k + this.capacity) % this.capacity;
  }

  lastTime() {
    return this.len ? this.t[this.idx(this.len - 1)] : NaN;
  }

  firstTime() {
    return this.len ? this.t[this.idx(0)] : NaN;
  }

  /** First logical index k with t >= t_s (binary search; times ascend). */
  lowerBound(t_s) {
    let lo = 0;
    let hi = this.len;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (this.t[this.idx(mid)] < t_s) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  }

  /** Value of a channel at the last sample with t <= t_s (NaN if none). */
  valueAt(name, t_s) {
    const c = this.channels.get(name);
    if (!c || !this.len) return NaN;
    let k = this.lowerBound(t_s);
    if (k >= this.len || this.t[this.idx(k)] > t_s) k--;
    return k < 0 ? NaN : c[this.idx(k)];
  }

  /**
   * Columns for drawing [t0, t1] with at most ~2*buckets points per series: when more samples
   * fall in a bucket, its min and max are kept (order preserved), so spikes survive decimation.
   * Writes into `out` arrays (reused between calls) and returns the point count.
   */
  decimate(names, t0, t1, buckets, out) {
    const k0 = Math.max(0, this.lowerBound(t0) - 1);
    const k1 = Math.min(this.len, this.lowerBound(t1) + 1);
    const n = k1 - k0;
    const cols = names.map((nm) => this.channels.get(nm));
    let m = 0;
    const ensure = (size) => {
      for (let j = 0; j <= names.length; j++) {
        if (!out[j] || out[j].length < size) out[j] = new Float64Array(size);
      }
    };
    if (n <= 2 * buckets) {
      ensure(Math.max(n, 1));
      for (let k = k0; k < k1; k++) {
        const i = this.idx(k);
        out[0][m] = this.t[i];
        for (let j = 0; j < cols.length; j++) out[j + 1][m] = cols[j] ? cols[j][i] : NaN;
        m++;
      }
      return m;
    }
    // Min/max per bucket on the first series decides which two samples represent the bucket.
    ensure(2 * buckets + 2);
    const per = n / buckets;
    for (let b = 0; b < buckets; b++) {
      const s = k0 + Math.floor(b * per);
      const e = Math.min(k1, k0 + Math.floor((b + 1) * per));
      if (e <= s) continue;
      // The first present series picks the bucket's min and max samples; the other series
      // are taken at those same times so x stays shared.
      const ref = cols.find(Boolean);
      let kmin = s;
      let kmax = s;
      if (ref) {
        let vmin = Infinity;
        let vmax = -Infinity;
        for (let k = s; k < e; k++) {
          const v = ref[this.idx(k)];
          if (v < vmin) { vmin = v; kmin = k; }
          if (v > vmax) { vmax = v; kmax = k; }
        }
      }
      const pair = kmin <= kmax ? [kmin, kmax] : [kmax, kmin];
      for (const k of pair[0] === pair[1] ? [pair[0]] : pair) {
        const i = this.idx(k);
        out[0][m] = this.t[i];
        for (let j = 0; j < cols.length; j++) out[j + 1][m] = cols[j] ? cols[j][i] : NaN;
        m++;
      }
    }
    return m;
  }

  /** CSV of every channel for samples in [t0, t1]. */
  csv(t0, t1, names = [...this.channels.keys()]) {
    const lines = [['t_s', ...names].join(',')];
    for (let k = this.lowerBound(t0); k < this.len; k++) {
      const i = this.idx(k);
      if (this.t[i] > t1) break;
      const row = [this.t[i].toFixed(4)];
      for (const nm of names) {
        const v = this.channels.get(nm)?.[i];
        row.push(v === undefined || Number.isNaN(v) ? '' : String(v));
      }
      lines.push(row.join(','));
    }
    return lines.join('\n') + '\n';
  }
}
