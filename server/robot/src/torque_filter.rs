//! The torque-command conditioning between the controller and the motors, as on the real
//! robot: libfranka's first-order low-pass and `limitRate` (CONTROLLER.md §2.10), the
//! controller's own per-tick rate saturation (§2.9, applied to the command sent: see
//! [`crate::Controller`]), then the ±τ_max clamp the robot enforces.
//! Owns only these pure functions; must not know about the control law.

use crate::Vector7;

/// `prev + clamp(desired − prev, ±max_delta)` per joint.
#[inline]
pub fn limit_step(prev: &Vector7, desired: &Vector7, max_delta: f64) -> Vector7 {
    prev.zip_map(desired, |p, d| p + (d - p).clamp(-max_delta, max_delta))
}

/// libfranka's low-pass gain g = Δt / (Δt + 1/(2π f_c)); 1 (no filtering) if `cutoff_hz` ≤ 0.
pub fn lowpass_gain(dt_s: f64, cutoff_hz: f64) -> f64 {
    if cutoff_hz <= 0.0 {
        1.0
    } else {
        dt_s / (dt_s + 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz))
    }
}

/// `y = g·x + (1 − g)·prev`.
#[inline]
pub fn lowpass(prev: &Vector7, x: &Vector7, gain: f64) -> Vector7 {
    x * gain + prev * (1.0 - gain)
}

/// Symmetric clamp to ±limit per joint.
#[inline]
pub fn clamp_abs(x: &Vector7, limit: &Vector7) -> Vector7 {
    x.zip_map(limit, |v, l| v.clamp(-l, l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_matches_libfranka_value_at_100_hz() {
        assert!((lowpass_gain(1e-3, 100.0) - 0.3859).abs() < 1e-4);
    }

    #[test]
    fn limit_step_bounds_change() {
        let prev = Vector7::repeat(1.0);
        let want = Vector7::from_column_slice(&[5.0, -5.0, 1.5, 1.0, 0.0, 2.0, -0.2]);
        let out = limit_step(&prev, &want, 1.0);
        assert_eq!(out.as_slice(), &[2.0, 0.0, 1.5, 1.0, 0.0, 2.0, 0.0]);
    }
}
