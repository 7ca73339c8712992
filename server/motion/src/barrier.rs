//! Safety control barrier functions available to every behaviour: the scene's support plane
//! (never press through the board beyond a set depth), a workspace box, and spheres (a
//! person's hand, ...) whose centre may move.
//!
//! Each barrier B(x, t) ≥ 0 on the safe set contributes the hard row
//! `∂B/∂x · ẋ + ∂B/∂t ≥ −γ B + ‖∂B/∂x‖ δ` on the commanded velocity ẋ, with γ the class-K
//! rate and δ a bound on unmodelled velocity disturbances (a robust / input-to-state-safe
//! CBF margin, Kolathaya & Ames, IEEE L-CSS 2019).
//!
//! Discrete time (why the 1 ms simulation keeps B ≥ 0 exactly): every barrier here is convex
//! in x (planes and box faces are affine; ‖x − c‖² − r² is convex), so over one tick of length
//! h with constant ẋ, `B(x + hẋ, t + h) ≥ B + h (∂B/∂x·ẋ + ∂B/∂t)` (for the moving sphere, in
//! the relative coordinate x − c with ċ constant over the tick). With the row satisfied and
//! a true disturbance ‖d‖ ≤ δ this gives `B_{k+1} ≥ (1 − γh) B_k ≥ 0` whenever γh ≤ 1. The
//! only slack left is the QP tolerance (≈1e-10 relative), hence the test bound −1e-6.
//!
//! Owns barrier values and rows; knows nothing of behaviours. The scene also carries the
//! obstacles' clearance for reach transits (not a row here).

use nalgebra::Vector3;

use crate::MotionError;
use crate::transit::Clearance;

/// Largest number of spheres a scene may carry.
pub const MAX_SPHERES: usize = 4;
/// Plane + 6 box faces + spheres.
pub const MAX_SAFETY: usize = 1 + 6 + MAX_SPHERES;

/// The support surface: `B = n · (x − p) + depth` (the tool may go `depth_m` below it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub point_m: Vector3<f64>,
    /// Unit normal pointing to the free side.
    pub normal: Vector3<f64>,
    pub depth_m: f64,
}

/// Axis-aligned workspace box: `B_i = x_i − min_i` and `max_i − x_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    pub min_m: Vector3<f64>,
    pub max_m: Vector3<f64>,
}

/// A sphere to stay out of: `B = ‖x − c‖² − r²`, centre moving at `velocity_mps`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub centre_m: Vector3<f64>,
    pub radius_m: f64,
    pub velocity_mps: Vector3<f64>,
}

/// The scene's safety inputs for one tick.
#[derive(Debug, Clone, Copy, Default)]
pub struct Scene<'a> {
    pub plane: Option<Plane>,
    pub workspace: Option<Workspace>,
    pub spheres: &'a [Sphere],
    /// The tool column's clearance from the scene's obstacles, if the host knows them: a
    /// reach plans its transit around them ([`crate::transit`]). Not a safety row.
    pub clearance: Option<&'a dyn Clearance>,
}

/// Parameters of the safety rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyParams {
    /// Linear class-K rate γ (1/s); keep γ·dt ≤ 1.
    pub gamma_per_s: f64,
    /// Bound δ on velocity disturbances the rows are robust to (m/s).
    pub disturbance_bound_mps: f64,
}

impl Default for SafetyParams {
    fn default() -> Self {
        SafetyParams {
            gamma_per_s: 20.0,
            disturbance_bound_mps: 0.0,
        }
    }
}

/// One safety constraint in velocity form: `g · ẋ ≥ h`, with the barrier value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SafetyRow {
    pub g: Vector3<f64>,
    pub h: f64,
    pub value: f64,
}

/// The scene's rows for one tick (fixed capacity).
#[derive(Debug, Clone, Copy, Default)]
pub struct SafetyRows {
    rows: [SafetyRow; MAX_SAFETY],
    len: usize,
}

impl SafetyRows {
    pub fn rows(&self) -> &[SafetyRow] {
        &self.rows[..self.len]
    }

    fn push(&mut self, g: Vector3<f64>, dbdt: f64, value: f64, p: &SafetyParams) {
        let h = -p.gamma_per_s * value - dbdt + g.norm() * p.disturbance_bound_mps;
        self.rows[self.len] = SafetyRow { g, h, value };
        self.len += 1;
    }

    /// Smallest barrier value (∞ without barriers).
    pub fn min_value(&self) -> f64 {
        self.rows()
            .iter()
            .map(|r| r.value)
            .fold(f64::INFINITY, f64::min)
    }

    /// Largest violation `h − g·ẋ` of a velocity (≤ 0 when safe), scaled by ‖g‖.
    pub fn max_violation(&self, xdot: &Vector3<f64>) -> f64 {
        self.rows()
            .iter()
            .map(|r| {
                let n = r.g.norm().max(1e-12);
                (r.h - r.g.dot(xdot)) / n
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Builds the rows of a scene at x.
    pub fn build(&mut self, scene: &Scene, x: &Vector3<f64>, p: &SafetyParams) {
        self.len = 0;
        if let Some(pl) = scene.plane {
            self.push(
                pl.normal,
                0.0,
                pl.normal.dot(&(x - pl.point_m)) + pl.depth_m,
                p,
            );
        }
        if let Some(ws) = scene.workspace {
            for i in 0..3 {
                let mut e = Vector3::zeros();
                e[i] = 1.0;
                self.push(e, 0.0, x[i] - ws.min_m[i], p);
                self.push(-e, 0.0, ws.max_m[i] - x[i], p);
            }
        }
        for s in scene.spheres.iter().take(MAX_SPHERES) {
            let r = x - s.centre_m;
            let g = 2.0 * r;
            self.push(
                g,
                -g.dot(&s.velocity_mps),
                r.norm_squared() - s.radius_m * s.radius_m,
                p,
            );
        }
    }
}

impl Scene<'_> {
    /// Rejects NaN/infinite or malformed inputs with a message saying which.
    pub fn validate(&self) -> Result<(), MotionError> {
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if let Some(p) = self.plane {
            if !finite(&p.point_m) || !finite(&p.normal) || !p.depth_m.is_finite() {
                return Err(MotionError::NonFinite("scene plane"));
            }
            if (p.normal.norm() - 1.0).abs() > 1e-6 {
                return Err(MotionError::Invalid(format!(
                    "scene plane normal must be a unit vector, has norm {}",
                    p.normal.norm()
                )));
            }
        }
        if let Some(w) = self.workspace {
            if !finite(&w.min_m) || !finite(&w.max_m) {
                return Err(MotionError::NonFinite("scene workspace box"));
            }
            if (0..3).any(|i| w.min_m[i] >= w.max_m[i]) {
                return Err(MotionError::Invalid(
                    "scene workspace box has min ≥ max".into(),
                ));
            }
        }
        if self.spheres.len() > MAX_SPHERES {
            return Err(MotionError::Invalid(format!(
                "at most {MAX_SPHERES} spheres, got {}",
                self.spheres.len()
            )));
        }
        for s in self.spheres {
            if !finite(&s.centre_m) || !finite(&s.velocity_mps) || !s.radius_m.is_finite() {
                return Err(MotionError::NonFinite("scene sphere"));
            }
            if s.radius_m <= 0.0 {
                return Err(MotionError::Invalid(format!(
                    "sphere radius must be > 0, got {}",
                    s.radius_m
                )));
            }
        }
        Ok(())
    }

    /// Whether a point is inside every safe set (used to judge reach targets feasible).
    pub fn contains(&self, x: &Vector3<f64>) -> bool {
        let mut rows = SafetyRows::default();
        rows.build(self, x, &SafetyParams::default());
        rows.min_value() >= 0.0
    }
}
