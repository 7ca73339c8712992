//! A learned nominal motion: the reference x*(τ), its timing, and the autonomous DS f̂ built
//! around it.
//!
//! The field follows the phase-based construction of orbitally stable DS for periodic and
//! discrete motions (limit-cycle / "moving target" DS: Khadivar et al., "Learning dynamical
//! systems with bifurcations", RAS 2021; Kronander & Billard's locally modulated DS, and the
//! phase-projection of Ijspeert et al.'s rhythmic DMPs, Neural Comp. 2013):
//!
//! `f̂(x) = ṡ(φ) · x*'(φ) + K (x*(φ) − x)`, with `φ = φ(x)` the phase of the closest point of
//! the reference (found by a local search around the previous phase, so the field is
//! well-defined on the tube around self-crossing loops) and `ṡ = 1/T` the phase rate.
//! On the reference the field reproduces the demonstrated velocity; off it, the normal error
//! decays at rate K (the reference is an orbitally contracting cycle / a converging stroke).
//!
//! Owns evaluation, phase projection and roll-outs; never fits (see `learn`) nor solves QPs.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::curve::{Curve, CurvePoint};

/// Periodic loop or open stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionKind {
    Periodic,
    Open,
}

/// Samples of the reference used for the phase search.
pub const TABLE_LEN: usize = 2048;

/// Fraction of the phase over which an open stroke's phase rate tapers to zero (so the field
/// stays continuous at the end point, which becomes an attractor).
pub const OPEN_END_TAPER: f64 = 0.01;

/// Saturation of the field's contraction term.
pub const MAX_CONTRACTION_MPS: f64 = 0.25;

/// Coupling c of the roll-out's phase dynamics (1/s).
pub const PHASE_COUPLING_PER_S: f64 = 2.0;

/// One learned motion (immutable, shared by every planner that uses it).
#[derive(Debug, Clone)]
pub struct LearnedMotion {
    pub name: String,
    pub kind: MotionKind,
    pub curve: Curve,
    /// Duration of one loop (periodic) or of the stroke (open).
    pub period_s: f64,
    /// Orbital contraction gain K of the field.
    pub gain_per_s: f64,
    table: Vec<Vector3<f64>>,
}

/// The field and its reference at one phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSample {
    /// f̂(x) in m/s.
    pub velocity_mps: Vector3<f64>,
    /// x*(φ).
    pub reference_m: Vector3<f64>,
    /// ẋ*(φ) = ṡ x*'(φ) in m/s (the reference velocity).
    pub reference_velocity_mps: Vector3<f64>,
}

impl LearnedMotion {
    pub fn new(
        name: String,
        kind: MotionKind,
        curve: Curve,
        period_s: f64,
        gain_per_s: f64,
    ) -> Self {
        let mut motion = LearnedMotion {
            name,
            kind,
            curve,
            period_s,
            gain_per_s,
            table: Vec::new(),
        };
        motion.table = (0..TABLE_LEN)
            .map(|i| motion.curve.eval(motion.table_tau(i)).pos_m)
            .collect();
        motion
    }

    fn table_tau(&self, i: usize) -> f64 {
        match self.kind {
            MotionKind::Periodic => i as f64 / TABLE_LEN as f64,
            MotionKind::Open => i as f64 / (TABLE_LEN - 1) as f64,
        }
    }

    /// Phase step between table samples.
    pub fn table_step(&self) -> f64 {
        match self.kind {
            MotionKind::Periodic => 1.0 / TABLE_LEN as f64,
            MotionKind::Open => 1.0 / (TABLE_LEN - 1) as f64,
        }
    }

    /// Reference point and derivatives at phase τ.
    pub fn reference(&self, tau: f64) -> CurvePoint {
        self.curve.eval(tau)
    }

    /// Phase rate ṡ(φ) (1/s) at the nominal timing scaled by `rate_scale`.
    pub fn phase_rate(&self, tau: f64, rate_scale: f64) -> f64 {
        let base = rate_scale / self.period_s;
        match self.kind {
            MotionKind::Periodic => base,
            MotionKind::Open => {
                let r = ((1.0 - tau) / OPEN_END_TAPER).clamp(0.0, 1.0);
                base * r * r * (3.0 - 2.0 * r)
            }
        }
    }

    /// The contraction term K (x*(φ) − x), saturated at [`MAX_CONTRACTION_MPS`] so the field
    /// stays bounded far from the demonstrations (unchanged within 2.5 cm at K = 10/s).
    pub fn contraction(&self, towards: &Vector3<f64>) -> Vector3<f64> {
        let v = towards * self.gain_per_s;
        let n = v.norm();
        if n > MAX_CONTRACTION_MPS {
            v * (MAX_CONTRACTION_MPS / n)
        } else {
            v
        }
    }

    /// Normalises a phase: wrapped into [0, 1) for loops, clamped to [0, 1] for strokes.
    pub fn wrap(&self, tau: f64) -> f64 {
        match self.kind {
            MotionKind::Periodic => tau.rem_euclid(1.0),
            MotionKind::Open => tau.clamp(0.0, 1.0),
        }
    }

    /// The field f̂ at x given its phase φ (see [`Self::project`]), nominal timing.
    pub fn field(&self, x: &Vector3<f64>, phase: f64) -> FieldSample {
        self.field_scaled(x, phase, 1.0)
    }

    /// The field with the phase rate scaled (a demo recorded faster or slower).
    pub fn field_scaled(&self, x: &Vector3<f64>, phase: f64, rate_scale: f64) -> FieldSample {
        let p = self.curve.eval(phase);
        let xdot_ref = p.d1 * self.phase_rate(phase, rate_scale);
        FieldSample {
            velocity_mps: xdot_ref + self.contraction(&(p.pos_m - x)),
            reference_m: p.pos_m,
            reference_velocity_mps: xdot_ref,
        }
    }

    /// Phase of the point of the reference closest to x among phases in
    /// `[from − back, from + ahead]` (wrapped for loops, clamped for strokes). Scans the
    /// table's segments and projects onto the best one. No allocation.
    pub fn project(&self, x: &Vector3<f64>, from: f64, back: f64, ahead: f64) -> f64 {
        let step = self.table_step();
        let i0 = (from / step).round() as i64;
        let lo = i0 - (back / step).ceil() as i64;
        let hi = i0 + (ahead / step).ceil() as i64;
        let n = TABLE_LEN as i64;
        let mut best = (f64::INFINITY, from);
        for i in lo..=hi {
            let (a, b) = match self.kind {
                MotionKind::Periodic => (i.rem_euclid(n), (i + 1).rem_euclid(n)),
                MotionKind::Open => {
                    if i < 0 || i + 1 >= n {
                        continue;
                    }
                    (i, i + 1)
                }
            };
            let (pa, pb) = (self.table[a as usize], self.table[b as usize]);
            let seg = pb - pa;
            let len2 = seg.norm_squared();
            let mut s = if len2 > 0.0 {
                (x - pa).dot(&seg) / len2
            } else {
                0.0
            };
            s = s.clamp(0.0, 1.0);
            let d2 = (pa + seg * s - x).norm_squared();
            if d2 < best.0 {
                best = (d2, (i as f64 + s) * step);
            }
        }
        let mut tau = self.wrap(best.1);
        // Keep the result inside the window (the table's rounding may step a little behind).
        match self.kind {
            MotionKind::Periodic => {
                let delta = (tau - from + 0.5).rem_euclid(1.0) - 0.5;
                if delta < -back {
                    tau = self.wrap(from - back);
                }
            }
            MotionKind::Open => {
                tau = tau.clamp((from - back).max(0.0), (from + ahead).min(1.0));
            }
        }
        tau
    }

    /// Global closest-point phase (whole reference).
    pub fn project_global(&self, x: &Vector3<f64>) -> f64 {
        match self.kind {
            MotionKind::Periodic => self.project(x, 0.5, 0.5, 0.5),
            MotionKind::Open => self.project(x, 0.0, 0.0, 1.0),
        }
    }

    /// Integrates the augmented autonomous system from `(x0, φ0)` (explicit Euler, 1 ms
    /// steps) and returns x at each of `times_s` (relative to the first):
    /// `ẋ = ṡ(φ) x*'(φ) + K (x*(φ) − x)`, `φ̇ = ṡ(φ) + c x*'(φ)·(x − x*(φ)) / ‖x*'(φ)‖²`.
    /// The φ-equation is a gradient flow on ½‖x − x*(φ)‖² (rate c = [`PHASE_COUPLING_PER_S`])
    /// riding on the nominal phase rate, as the phase oscillators of rhythmic movement
    /// primitives; its fixed point is the closest-point phase, so this is f̂(x) with φ = φ(x)
    /// relaxed in time. `rate_scale` scales ṡ (the demo's own timing: `period_s / T_demo`).
    pub fn rollout(
        &self,
        x0: Vector3<f64>,
        phase0: f64,
        times_s: &[f64],
        rate_scale: f64,
    ) -> Vec<Vector3<f64>> {
        let mut out = Vec::with_capacity(times_s.len());
        let mut x = x0;
        let mut phase = self.wrap(phase0);
        let t_first = times_s.first().copied().unwrap_or(0.0);
        let mut t = 0.0;
        for &ts in times_s {
            let target = ts - t_first;
            while t < target - 1e-12 {
                let dt = (target - t).min(1e-3);
                let p = self.curve.eval(phase);
                let rate = self.phase_rate(phase, rate_scale);
                let tangent2 = p.d1.norm_squared().max(1e-12);
                let dphase = rate + PHASE_COUPLING_PER_S * p.d1.dot(&(x - p.pos_m)) / tangent2;
                x += (p.d1 * rate + self.contraction(&(p.pos_m - x))) * dt;
                phase = self.wrap(phase + dphase * dt);
                t += dt;
            }
            out.push(x);
        }
        out
    }

    /// Position RMS between a roll-out from the demo's first sample (with the demo's timing)
    /// and the demo.
    pub fn rollout_rms_m(&self, demo: &crate::Demo) -> f64 {
        self.rollout_rms_from(demo, 0.0)
    }

    /// As [`Self::rollout_rms_m`] with the demo's start at phase `phase0`.
    pub fn rollout_rms_from(&self, demo: &crate::Demo, phase0: f64) -> f64 {
        let rate_scale = self.period_s / demo.duration_s();
        let xs = self.rollout(demo.pos_m[0], phase0, &demo.t_s, rate_scale);
        let sum: f64 = xs
            .iter()
            .zip(&demo.pos_m)
            .map(|(a, b)| (a - b).norm_squared())
            .sum();
        (sum / xs.len() as f64).sqrt()
    }
}
