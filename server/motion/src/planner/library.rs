//! The motion planner's Model: what a behaviour asks for ([`MotionBehaviour`]), the parameters of
//! all behaviours ([`PlannerParams`]) and the immutable library of learned motions
//! ([`MotionLibrary`]), shared by every planner that runs them.
//!
//! Must not: hold per-tick state (that is [`super::MotionPlanner`]'s).

use nalgebra::Vector3;

use crate::MotionError;
use crate::barrier::SafetyParams;
use crate::coverage::{CoverRegion, CoverageParams};
use crate::motion::LearnedMotion;
use crate::stl::ReachParams;
use crate::transit::TransitParams;

/// Index of a motion in the library.
pub type MotionId = usize;

/// A behaviour: one controllable proposition of a specification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotionBehaviour {
    /// Zero reference velocity (idle, deadlock); safety still enforced.
    Hold,
    /// The behaviour's goal is already met (its target is gone: no stain left to reach or
    /// wipe): hold like [`MotionBehaviour::Hold`], and report the behaviour true.
    Done,
    /// Track a learned motion.
    Track(MotionId),
    /// Reach a target within the deadline t* = ‖x(0) − x*‖ / v_u, with an optional DS drift.
    Reach {
        target_m: Vector3<f64>,
        drift: Option<MotionId>,
    },
    /// Cover a region with an online raster.
    Cover(CoverRegion),
}

/// Planner parameters (all behaviours).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerParams {
    /// Cartesian speed limit applied last.
    pub max_speed_mps: f64,
    /// Mixing duration Δt.
    pub mix_duration_s: f64,
    /// Linear class-K rate α of the CLF V = ‖x − x*‖² (1/s).
    pub clf_alpha_per_s: f64,
    /// λ of the CLF relaxation η.
    pub clf_slack_weight: f64,
    /// A DS motion (or coverage) is "true" while within this distance of its reference.
    pub tracking_tolerance_m: f64,
    /// Look-ahead of the target along the reference, in time.
    pub lookahead_s: f64,
    /// How far ahead (in time at the nominal rate) the closest-point search looks.
    pub search_ahead_s: f64,
    /// Contraction gain of the coverage field (1/s).
    pub coverage_gain_per_s: f64,
    pub safety: SafetyParams,
    pub reach: ReachParams,
    pub coverage: CoverageParams,
    /// Transit search of reaches around obstacles.
    pub transit: TransitParams,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            max_speed_mps: 1.7,
            mix_duration_s: 0.67,
            clf_alpha_per_s: 6.0,
            clf_slack_weight: 1000.0,
            tracking_tolerance_m: 0.03,
            lookahead_s: 0.0,
            search_ahead_s: crate::motion::DEFAULT_SEARCH_AHEAD_S,
            coverage_gain_per_s: 10.0,
            safety: SafetyParams::default(),
            reach: ReachParams::default(),
            coverage: CoverageParams::default(),
            transit: TransitParams::default(),
        }
    }
}

impl PlannerParams {
    /// Checks ranges; says which parameter is wrong.
    pub fn validate(&self) -> Result<(), MotionError> {
        let pos = [
            ("max_speed_mps", self.max_speed_mps),
            ("clf_alpha_per_s", self.clf_alpha_per_s),
            ("clf_slack_weight", self.clf_slack_weight),
            ("tracking_tolerance_m", self.tracking_tolerance_m),
            ("search_ahead_s", self.search_ahead_s),
            ("coverage_gain_per_s", self.coverage_gain_per_s),
            ("safety.gamma_per_s", self.safety.gamma_per_s),
            ("reach.epsilon_m", self.reach.epsilon_m),
            ("reach.barrier_fraction", self.reach.barrier_fraction),
            ("reach.v_u_mps", self.reach.v_u_mps),
            ("reach.rate_per_s", self.reach.rate_per_s),
            ("reach.alpha_per_s", self.reach.alpha_per_s),
            ("reach.slack_weight", self.reach.slack_weight),
            (
                "reach.approach_speed_factor",
                self.reach.approach_speed_factor,
            ),
            ("reach.approach_gain_per_s", self.reach.approach_gain_per_s),
            ("reach.mix_fraction", self.reach.mix_fraction),
            ("coverage.stripe_m", self.coverage.stripe_m),
            ("coverage.speed_mps", self.coverage.speed_mps),
            ("coverage.wipe_radius_m", self.coverage.wipe_radius_m),
            ("coverage.contact_m", self.coverage.contact_m),
            ("coverage.cell_m", self.coverage.cell_m),
            ("coverage.fraction", self.coverage.fraction),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(MotionError::Invalid(format!(
                    "parameter {name} must be finite and > 0, got {v}"
                )));
            }
        }
        let nonneg = [
            ("mix_duration_s", self.mix_duration_s),
            ("lookahead_s", self.lookahead_s),
            (
                "safety.disturbance_bound_mps",
                self.safety.disturbance_bound_mps,
            ),
        ];
        for (name, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(MotionError::Invalid(format!(
                    "parameter {name} must be finite and ≥ 0, got {v}"
                )));
            }
        }
        if self.coverage.fraction > 1.0 {
            return Err(MotionError::Invalid(format!(
                "parameter coverage.fraction must be ≤ 1, got {}",
                self.coverage.fraction
            )));
        }
        if self.max_speed_mps > 1.7 {
            return Err(MotionError::Invalid(format!(
                "max_speed_mps {} exceeds the Panda's 1.7 m/s",
                self.max_speed_mps
            )));
        }
        Ok(())
    }
}

/// The immutable model: learned motions and parameters.
#[derive(Debug, Clone)]
pub struct MotionLibrary {
    pub(super) motions: Vec<LearnedMotion>,
    pub params: PlannerParams,
}

impl MotionLibrary {
    pub fn new(motions: Vec<LearnedMotion>, params: PlannerParams) -> Result<Self, MotionError> {
        params.validate()?;
        Ok(MotionLibrary { motions, params })
    }

    pub fn motions(&self) -> &[LearnedMotion] {
        &self.motions
    }

    pub fn id(&self, name: &str) -> Option<MotionId> {
        self.motions.iter().position(|m| m.name == name)
    }

    pub fn motion(&self, id: MotionId) -> Option<&LearnedMotion> {
        self.motions.get(id)
    }
}

pub(super) fn validate_behaviour(
    lib: &MotionLibrary,
    b: &MotionBehaviour,
) -> Result<(), MotionError> {
    let check_id = |id: MotionId| {
        if id < lib.motions.len() {
            Ok(())
        } else {
            Err(MotionError::Invalid(format!(
                "motion id {id} not in the library ({} motions)",
                lib.motions.len()
            )))
        }
    };
    match b {
        MotionBehaviour::Hold | MotionBehaviour::Done => Ok(()),
        MotionBehaviour::Track(id) => check_id(*id),
        MotionBehaviour::Reach { target_m, drift } => {
            if !target_m.iter().all(|v| v.is_finite()) {
                return Err(MotionError::NonFinite("reach target"));
            }
            drift.map_or(Ok(()), check_id)
        }
        MotionBehaviour::Cover(r) => {
            if !r.is_finite() {
                return Err(MotionError::NonFinite("cover region"));
            }
            Ok(())
        }
    }
}
