//! Simulated time as Foxglove timestamps: `{sec, nsec}` in messages, nanoseconds in MCAP
//! records and on the live wire. Time 0 is the start of the run (Foxglove shows it as
//! 1970-01-01 00:00:00 UTC plus the simulated seconds). Owns only the conversions.

use serde_json::{Value, json};

/// Simulated seconds (≥ 0) → nanoseconds, rounded to the nearest ns (ticks are exact ms).
pub fn nanos(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}

/// `{"sec": s, "nsec": ns}` (the JSON form of foxglove's `time`).
pub fn stamp(t_s: f64) -> Value {
    let n = nanos(t_s);
    json!({"sec": n / 1_000_000_000, "nsec": n % 1_000_000_000})
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_milliseconds() {
        assert_eq!(nanos(0.001 * 12345.0), 12_345_000_000);
        assert_eq!(stamp(2.25), json!({"sec": 2, "nsec": 250_000_000}));
        assert_eq!(nanos(-1.0), 0);
    }
}
