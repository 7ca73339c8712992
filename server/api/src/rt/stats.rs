//! Loop statistics of the real-time runner: tick lateness quantiles, overruns, real-time factor.
//!
//! Owns [`LatencyHistogram`] (fixed bins, no allocation after construction) and
//! [`LoopStats`], the `Copy` snapshot that telemetry and `/api/metrics` report. Knows nothing
//! of the session or of tokio; the runner feeds it one sample per tick.

use serde::Serialize;
use utoipa::ToSchema;

/// 1 µs bins below 1 ms, 100 µs bins from 1 ms to 100 ms, one overflow bin.
const FINE_BINS: usize = 1000;
const COARSE_BINS: usize = 990;
const BINS: usize = FINE_BINS + COARSE_BINS + 1;

/// A fixed-size histogram of durations in microseconds (resolution 1 µs below 1 ms, 100 µs
/// up to 100 ms; beyond that only the maximum is exact).
#[derive(Clone)]
pub struct LatencyHistogram {
    counts: Box<[u32; BINS]>,
    total: u64,
    max_us: f64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram {
            counts: Box::new([0; BINS]),
            total: 0,
            max_us: 0.0,
        }
    }
}

fn bin_of(us: f64) -> usize {
    if us.is_nan() || us <= 0.0 {
        0
    } else if us < FINE_BINS as f64 {
        us as usize
    } else if us < 100_000.0 {
        FINE_BINS + ((us - 1000.0) / 100.0) as usize
    } else {
        BINS - 1
    }
}

/// Upper edge of a bin, in µs (the value a quantile in that bin reports).
fn bin_upper_us(bin: usize) -> f64 {
    if bin < FINE_BINS {
        (bin + 1) as f64
    } else if bin < BINS - 1 {
        1000.0 + ((bin - FINE_BINS + 1) * 100) as f64
    } else {
        f64::INFINITY
    }
}

impl LatencyHistogram {
    pub fn record_us(&mut self, us: f64) {
        let us = if us.is_finite() { us.max(0.0) } else { 0.0 };
        self.counts[bin_of(us)] = self.counts[bin_of(us)].saturating_add(1);
        self.total += 1;
        if us > self.max_us {
            self.max_us = us;
        }
    }

    pub fn count(&self) -> u64 {
        self.total
    }

    pub fn max_us(&self) -> f64 {
        self.max_us
    }

    /// The `q`-quantile (0..=1) as the upper edge of its bin, capped by the exact maximum;
    /// 0 when empty.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.total == 0 {
            return 0.0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (bin, &c) in self.counts.iter().enumerate() {
            seen += c as u64;
            if seen >= rank {
                return bin_upper_us(bin).min(self.max_us);
            }
        }
        self.max_us
    }

    pub fn clear(&mut self) {
        self.counts.fill(0);
        self.total = 0;
        self.max_us = 0.0;
    }
}

/// What telemetry reports about the loop. Lateness quantiles and the real-time factor cover
/// the last completed one-second window; counters are totals since the runner started.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, ToSchema)]
pub struct LoopStats {
    pub lateness_p50_us: f64,
    pub lateness_p99_us: f64,
    pub lateness_max_us: f64,
    /// Same quantiles over the whole life of the runner.
    pub total_lateness_p50_us: f64,
    pub total_lateness_p99_us: f64,
    pub total_lateness_max_us: f64,
    /// Ticks that ended more than one tick period behind schedule.
    pub overruns: u64,
    /// Ticks dropped by the skip policy after an overrun (never burst-caught-up).
    pub skipped_ticks: u64,
    /// Ticks stepped since the runner started (all sessions).
    pub ticks: u64,
    /// Simulated seconds per wall-clock second over the last window.
    pub real_time_factor: f64,
    /// Mean compute time of one `step` over the last window.
    pub step_mean_us: f64,
    /// Longest `step` in the last window.
    pub step_max_us: f64,
}

/// Accumulates per-tick samples and rolls a one-second window into [`LoopStats`].
#[derive(Clone, Default)]
pub struct StatsAccumulator {
    window: LatencyHistogram,
    total: LatencyHistogram,
    window_sim_s: f64,
    window_wall_s: f64,
    window_steps: u64,
    window_step_sum_us: f64,
    window_step_max_us: f64,
    pub stats: LoopStats,
}

impl StatsAccumulator {
    /// One paced tick: how late it woke, how long its step took.
    pub fn record_tick(&mut self, lateness_us: f64, step_us: f64, sim_dt_s: f64) {
        self.window.record_us(lateness_us);
        self.total.record_us(lateness_us);
        self.record_step(step_us, sim_dt_s);
    }

    /// A step that had no deadline (single-step, as-fast-as-possible).
    pub fn record_step(&mut self, step_us: f64, sim_dt_s: f64) {
        self.stats.ticks += 1;
        self.window_steps += 1;
        self.window_step_sum_us += step_us;
        self.window_step_max_us = self.window_step_max_us.max(step_us);
        self.window_sim_s += sim_dt_s;
    }

    pub fn record_overrun(&mut self, skipped: u64) {
        self.stats.overruns += 1;
        self.stats.skipped_ticks += skipped;
    }

    /// Advance wall time; once a second has passed, publish the window and start a new one.
    /// Returns true when the window rolled.
    pub fn advance_wall(&mut self, wall_dt_s: f64) -> bool {
        self.window_wall_s += wall_dt_s;
        if self.window_wall_s < 1.0 {
            return false;
        }
        let s = &mut self.stats;
        s.lateness_p50_us = self.window.quantile_us(0.5);
        s.lateness_p99_us = self.window.quantile_us(0.99);
        s.lateness_max_us = self.window.max_us();
        s.total_lateness_p50_us = self.total.quantile_us(0.5);
        s.total_lateness_p99_us = self.total.quantile_us(0.99);
        s.total_lateness_max_us = self.total.max_us();
        s.real_time_factor = self.window_sim_s / self.window_wall_s;
        s.step_mean_us = if self.window_steps > 0 {
            self.window_step_sum_us / self.window_steps as f64
        } else {
            0.0
        };
        s.step_max_us = self.window_step_max_us;
        self.window.clear();
        self.window_sim_s = 0.0;
        self.window_wall_s = 0.0;
        self.window_steps = 0;
        self.window_step_sum_us = 0.0;
        self.window_step_max_us = 0.0;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn empty_histogram_reports_zero() {
        let h = LatencyHistogram::default();
        assert_eq!(h.quantile_us(0.5), 0.0);
        assert_eq!(h.max_us(), 0.0);
    }

    #[test]
    fn quantiles_of_known_samples() {
        let mut h = LatencyHistogram::default();
        for us in 0..100 {
            h.record_us(us as f64 + 0.5);
        }
        // 100 samples 0.5..99.5: the median sample is 49.5 (bin [49, 50)), p99 is 98.5.
        assert_eq!(h.quantile_us(0.5), 50.0);
        assert_eq!(h.quantile_us(0.99), 99.0);
        assert_eq!(h.max_us(), 99.5);
        h.record_us(25_000.0);
        assert_eq!(h.max_us(), 25_000.0);
        assert_eq!(h.quantile_us(1.0), 25_000.0);
        h.record_us(f64::NAN);
        h.record_us(-3.0);
        assert_eq!(h.count(), 103);
    }

    proptest! {
        /// The histogram quantile is within one bin of the exact order statistic.
        #[test]
        fn quantile_brackets_exact(mut xs in proptest::collection::vec(0.0f64..50_000.0, 1..400), q in 0.0f64..1.0) {
            let mut h = LatencyHistogram::default();
            for &x in &xs { h.record_us(x); }
            xs.sort_by(f64::total_cmp);
            let rank = ((q * xs.len() as f64).ceil() as usize).max(1);
            let exact = xs[rank - 1];
            let got = h.quantile_us(q);
            let width = if exact < 1000.0 { 1.0 } else { 100.0 };
            prop_assert!(got >= exact - 1e-9, "got {got} < exact {exact}");
            prop_assert!(got <= exact + width + 1e-9, "got {got} > exact {exact} + {width}");
        }
    }

    #[test]
    fn window_rolls_after_one_second() {
        let mut acc = StatsAccumulator::default();
        for _ in 0..999 {
            acc.record_tick(2.0, 10.0, 1e-3);
            assert!(!acc.advance_wall(1e-3));
        }
        acc.record_tick(700.0, 30.0, 1e-3);
        acc.record_overrun(2);
        assert!(acc.advance_wall(1.0e-3 + 1e-9));
        let s = acc.stats;
        assert_eq!(s.ticks, 1000);
        assert_eq!(s.lateness_p50_us, 3.0);
        assert_eq!(s.lateness_max_us, 700.0);
        assert!(
            (s.real_time_factor - 1.0).abs() < 1e-6,
            "rtf {}",
            s.real_time_factor
        );
        assert_eq!((s.overruns, s.skipped_ticks), (1, 2));
        assert!((s.step_mean_us - 10.02).abs() < 1e-9);
        assert_eq!(s.step_max_us, 30.0);
    }
}
