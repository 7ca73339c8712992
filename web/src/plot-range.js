// The y range of a plot whose interesting values lie near zero (safety CBFs): one far-away set
// (a keep-out sphere at h ~ 1e4 m²) must not flatten the others. Pure; no DOM, no uPlot.

/**
 * The data's range [lo, hi], padded by 8 %, including 0, and cut at `yMax` when the smallest
 * value is below it (values above leave the top of the plot; a readout shows them). When every
 * value is above `yMax` the data's own range is shown.
 */
export function clampRange(lo, hi, yMax) {
  if (!Number.isFinite(lo) || !Number.isFinite(hi)) return [-0.05 * yMax, yMax];
  const top = lo >= yMax ? hi : Math.min(hi, yMax);
  const bottom = lo >= yMax ? lo : Math.min(lo, 0);
  const pad = Math.max(1e-6, 0.08 * (top - bottom));
  return [bottom - pad, top + pad];
}
