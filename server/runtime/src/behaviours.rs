//! The scenario's behaviours as the motion planner sees them.
//!
//! Owns the static part of the mapping from a scenario's controllable propositions to
//! `rtlplan-motion` behaviours: loading the learned motion files, one motion library per
//! behaviour (the motion crate keeps reach / coverage / tracking parameters library-wide, so a
//! behaviour with its own ε, v_u or stripe gets its own library over the same motions). The
//! per-tick part (resolving a reach target from the detected stain or the dropped object) is
//! [`resolve`]. The safety sets are [`crate::safety`]'s. Must not plan or solve anything.

use nalgebra::Vector3;
use rtlplan_motion::{CoverRegion, MotionBehaviour, MotionId, MotionLibrary, PlannerParams};

use crate::clearance::ColumnModel;
use crate::error::Error;
use crate::safety::SafetyModel;
use crate::scenario::{BehaviourKind, FieldPath, ReachTarget, Scenario};

/// The motion-side model of a scenario (shared by its runs).
#[derive(Debug)]
pub struct MotionModel {
    /// Library used by behaviour i (and by hold / idle: `libraries[n]`).
    pub libraries: Vec<MotionLibrary>,
    /// Learned motion of a `track` behaviour.
    pub motion_ids: Vec<Option<MotionId>>,
    /// Height of the tool while covering the stain.
    pub cover_z_m: f64,
    /// The detected box is enlarged by this on each side before covering (two camera noise
    /// deviations: the real stain may reach that far beyond what the camera reported).
    pub cover_margin_m: f64,
    /// The scene's obstacles for reach transits (None: the scene has none).
    pub column: Option<ColumnModel>,
}

impl MotionModel {
    pub fn new(s: &Scenario) -> Result<MotionModel, Error> {
        let block = |e: rtlplan_motion::MotionError| Error::Block {
            block: "motion planner",
            message: format!("{}: {e}", s.file),
        };
        let mut motions = Vec::new();
        let mut motion_ids = Vec::new();
        for (i, b) in s.controllable.iter().enumerate() {
            match &b.kind {
                BehaviourKind::Track { motion, .. } => {
                    motion_ids.push(Some(motions.len()));
                    // Located at the field that names it, like the validator's errors.
                    let at = FieldPath::root("controllable").index(i).key("motion");
                    motions.push(
                        motion
                            .load()
                            .map_err(|e| s.field_error(&at, e.to_string()))?,
                    );
                }
                _ => motion_ids.push(None),
            }
        }
        let mut base = PlannerParams::default();
        let m = &s.motion;
        base.mix_duration_s = m.mixing_s;
        base.clf_alpha_per_s = m.alpha_v_per_s;
        base.clf_slack_weight = m.lambda;
        base.max_speed_mps = m.v_max_mps.min(1.7);
        base.reach.alpha_per_s = m.alpha_b_per_s;
        let mut libraries = Vec::with_capacity(s.controllable.len() + 1);
        for b in &s.controllable {
            let mut p = base;
            match &b.kind {
                BehaviourKind::Track { tolerance_m, .. } => p.tracking_tolerance_m = *tolerance_m,
                BehaviourKind::Reach {
                    epsilon_m, v_u_mps, ..
                } => {
                    p.reach.epsilon_m = *epsilon_m;
                    p.reach.v_u_mps = *v_u_mps;
                }
                BehaviourKind::Cover {
                    stripe_m,
                    speed_mps,
                    coverage,
                } => {
                    p.coverage.stripe_m = *stripe_m;
                    p.coverage.speed_mps = *speed_mps;
                    // The behaviour's own monitor (its truth) is stricter than the stain
                    // model that clears the stain: a smaller wipe radius (less two camera
                    // noise deviations, the detected box being off by about that), a
                    // tighter contact band and at least the stain's clear fraction. When
                    // the monitor says covered, the stain is gone too.
                    let st = &s.environment.stain;
                    let noise = s.environment.camera.noise_m;
                    p.coverage.wipe_radius_m =
                        (st.wipe_radius_m - 2.0 * noise).max(0.5 * st.wipe_radius_m);
                    p.coverage.contact_m =
                        (st.contact_height_m - st.tool_height_m).clamp(1e-3, 0.01);
                    p.coverage.cell_m = st.cell_m;
                    p.coverage.fraction = coverage.max(st.clear_fraction).min(1.0);
                }
                BehaviourKind::Hold => {}
            }
            libraries.push(MotionLibrary::new(motions.clone(), p).map_err(block)?);
        }
        libraries.push(MotionLibrary::new(motions, base).map_err(block)?);

        let cover_z_m = s.scene.board.as_ref().map_or(0.0, |b| b.surface_z_m)
            + s.environment.stain.tool_height_m;
        Ok(MotionModel {
            libraries,
            motion_ids,
            cover_z_m,
            cover_margin_m: 2.0 * s.environment.camera.noise_m,
            column: ColumnModel::new(s)?,
        })
    }

    /// The library for an executed behaviour (None = hold / idle).
    pub fn library(&self, b: Option<u16>) -> &MotionLibrary {
        match b {
            Some(i) => &self.libraries[usize::from(i)],
            None => &self.libraries[self.libraries.len() - 1],
        }
    }
}

/// What a behaviour's targets are resolved from on this tick.
pub struct World<'a> {
    /// Detected stain box (min x, min y, max x, max y).
    pub stain_box_m: Option<[f64; 4]>,
    /// The object the gripper should hold, where it is now.
    pub object_m: Option<[f64; 3]>,
    /// How far the TCP sits above the held object's centre (m): the cover height
    /// (`MotionModel::cover_z_m`, for a tool centred on the TCP) is raised by it, so that the
    /// pad, not the TCP, is at the surface. Without it, a tool grasped 1.3 cm low rests on the
    /// solid board with the TCP 1.3 cm above the cover's contact band, and the coverage never
    /// counts a cell (whiteboard soak seed 135: w_stain owed for 13 s).
    pub tool_lift_m: f64,
    pub scenario: &'a Scenario,
}

/// The motion behaviour for the executed controllable `b` (None → hold). A behaviour whose
/// target does not exist now (no stain detected) holds; a dropped object is reached at the
/// nearest point of the safe sets.
pub fn resolve(
    model: &MotionModel,
    safety: &SafetyModel,
    b: Option<u16>,
    w: &World<'_>,
) -> MotionBehaviour {
    let Some(i) = b else {
        return MotionBehaviour::Hold;
    };
    let i = usize::from(i);
    match &w.scenario.controllable[i].kind {
        BehaviourKind::Track { .. } => match model.motion_ids[i] {
            Some(id) => MotionBehaviour::Track(id),
            None => MotionBehaviour::Hold,
        },
        BehaviourKind::Reach {
            target, offset_m, ..
        } => {
            let base = match target {
                ReachTarget::Stain => w.stain_box_m.map(|bx| {
                    let stripe = w
                        .scenario
                        .controllable
                        .iter()
                        .find_map(|c| match c.kind {
                            BehaviourKind::Cover { stripe_m, .. } => Some(stripe_m),
                            _ => None,
                        })
                        .unwrap_or(0.04);
                    // Where the coverage raster starts: its first pass at x_min.
                    let m = model.cover_margin_m;
                    [
                        bx[0] - m,
                        (bx[1] - m + 0.5 * stripe).min(bx[3] + m),
                        model.cover_z_m + w.tool_lift_m,
                    ]
                }),
                // The object lies where it fell; the reach goes to the nearest point of the
                // safe set (it is grasped within the gripper's tolerance from there).
                ReachTarget::Object => w.object_m.map(|p| safety.into_safe_set(p)),
                ReachTarget::Point(name) => w.scenario.point(name),
            };
            match base {
                // No stain left to reach (wiped off on the way, or cleared): nothing to do.
                None if *target == ReachTarget::Stain => MotionBehaviour::Done,
                Some(p) => MotionBehaviour::Reach {
                    target_m: Vector3::new(
                        p[0] + offset_m[0],
                        p[1] + offset_m[1],
                        p[2] + offset_m[2],
                    ),
                    drift: None,
                },
                None => MotionBehaviour::Hold,
            }
        }
        // No stain known: nothing to wipe, the coverage is done at once (true, holding) —
        // an owed `w_stain` whose stain is already gone must not stall the robot.
        BehaviourKind::Cover { .. } => match w.stain_box_m {
            Some(bx) => {
                let m = model.cover_margin_m;
                MotionBehaviour::Cover(CoverRegion {
                    x_min_m: bx[0] - m,
                    x_max_m: bx[2] + m,
                    y_min_m: bx[1] - m,
                    y_max_m: bx[3] + m,
                    z_m: model.cover_z_m + w.tool_lift_m,
                })
            }
            None => MotionBehaviour::Done,
        },
        BehaviourKind::Hold => MotionBehaviour::Hold,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::safety::TARGET_MARGIN_M;

    /// With no stain known, the stain behaviours have nothing to do: `Done` (true, holding),
    /// not a hold that leaves an owed `s_p` / `w_stain` false forever. With a stain, the
    /// cover spans the detected box enlarged by two camera deviations, and a dropped object
    /// below the board plane is reached at the nearest safe point.
    #[test]
    fn stain_behaviours_without_a_stain_are_done_and_targets_are_safe() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let m = MotionModel::new(&s).unwrap();
        let safety = SafetyModel::new(&s).unwrap();
        let id = |n: &str| s.controllable_id(n).unwrap();
        let w = World {
            stain_box_m: None,
            object_m: Some([0.4, 0.1, -0.5]),
            tool_lift_m: 0.0,
            scenario: &s,
        };
        assert_eq!(
            resolve(&m, &safety, Some(id("w_stain")), &w),
            MotionBehaviour::Done
        );
        assert_eq!(
            resolve(&m, &safety, Some(id("s_p")), &w),
            MotionBehaviour::Done
        );
        match resolve(&m, &safety, Some(id("e_p")), &w) {
            MotionBehaviour::Reach { target_m, .. } => {
                // board plane z ≥ −0.01 (+ 5 mm), workspace z ≥ −0.05
                assert!(
                    (target_m.z - (-0.01 + TARGET_MARGIN_M)).abs() < 1e-12,
                    "{target_m:?}"
                );
            }
            other => panic!("{other:?}"),
        }
        let w = World {
            stain_box_m: Some([0.4, 0.1, 0.5, 0.2]),
            ..w
        };
        match resolve(&m, &safety, Some(id("w_stain")), &w) {
            MotionBehaviour::Cover(r) => {
                let e = 2.0 * s.environment.camera.noise_m;
                assert!(
                    (r.x_min_m - (0.4 - e)).abs() < 1e-12 && (r.y_max_m - (0.2 + e)).abs() < 1e-12
                );
                assert!((r.z_m - m.cover_z_m).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
    }
}
