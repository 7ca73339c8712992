//! Each behaviour's part of the motion planner's tick: whether a request is a switch, how a
//! behaviour starts (phase, a track's approach around obstacles, reach task, raster), its QP
//! objective, and its truth value.
//!
//! Must not: solve QPs (`objective`) or mix commands (the tick in `mod.rs`).

use nalgebra::Vector3;

use super::library::{MotionBehaviour, MotionId, MotionLibrary};
use super::objective::{Objective, clf_objective};
use super::{Events, MotionPlanner, REACH_SETTLE_MIX_S};
use crate::barrier::Scene;
use crate::motion::{LearnedMotion, MotionKind};
use crate::stl::ReachTask;
use crate::transit::{Clearance, Transit, plan};

/// A track's approach to its motion along a transit (the straight way, which the DS's pull
/// takes, would sweep the tool column through an obstacle: soak seed 79 at 90a63c3, w_leg
/// from where the hands' wipe ended drove the arm under `back_upper` and held it there
/// for 12 s, q2 at its stop). The DS takes over within the tracking tolerance of `entry`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Approach {
    path: Transit,
    leg: u8,
    /// The reference point at the phase the tracker started with.
    entry: Vector3<f64>,
}

/// State of the active behaviour. The reach variant is the large one (its transit's via
/// points); boxing it would allocate at every reach start, inside the 1 kHz loop.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
pub(super) enum Active {
    None,
    Hold,
    Track {
        id: MotionId,
        completed: bool,
        /// The way to the motion around the host's obstacles, while on it.
        approach: Option<Approach>,
    },
    Reach {
        task: ReachTask,
        drift: Option<MotionId>,
        reached: bool,
    },
    Cover {
        s_m: f64,
        covered: bool,
        /// Nothing to cover: done at once, hold where the behaviour started.
        empty: bool,
        /// Times the raster was restarted over what was left.
        restarts: u32,
    },
}

impl MotionPlanner {
    pub(super) fn is_switch(&self, b: &MotionBehaviour) -> bool {
        match (self.behaviour, b) {
            (None, _) => true,
            (Some(MotionBehaviour::Hold), MotionBehaviour::Hold) => false,
            (Some(MotionBehaviour::Done), MotionBehaviour::Done) => false,
            (Some(MotionBehaviour::Track(a)), MotionBehaviour::Track(c)) => a != *c,
            (
                Some(MotionBehaviour::Reach {
                    target_m: a,
                    drift: da,
                }),
                MotionBehaviour::Reach {
                    target_m: c,
                    drift: dc,
                },
            ) => da != *dc || (a - c).norm() > 0.01,
            (Some(MotionBehaviour::Cover(a)), MotionBehaviour::Cover(c)) => {
                (a.x_min_m - c.x_min_m).abs() > 0.01
                    || (a.x_max_m - c.x_max_m).abs() > 0.01
                    || (a.y_min_m - c.y_min_m).abs() > 0.01
                    || (a.y_max_m - c.y_max_m).abs() > 0.01
                    || (a.z_m - c.z_m).abs() > 0.01
            }
            _ => true,
        }
    }

    pub(super) fn start(
        &mut self,
        lib: &MotionLibrary,
        b: MotionBehaviour,
        x: Vector3<f64>,
        t_s: f64,
        scene: &Scene,
        events: &mut Events,
    ) {
        let p = &lib.params;
        events.insert(Events::SWITCHED);
        // Always mix (also the first behaviour, from rest): the command is continuous.
        self.mixing = true;
        self.settling = false;
        self.mix_from = self.last_cmd;
        self.mix_start_s = t_s;
        self.mix_duration_s = p.mix_duration_s;
        // a behaviour without a DS forgets the phase: the next DS re-projects globally
        if matches!(
            b,
            MotionBehaviour::Hold
                | MotionBehaviour::Done
                | MotionBehaviour::Cover(_)
                | MotionBehaviour::Reach { drift: None, .. }
        ) {
            self.phase_motion = None;
        }
        self.active = match b {
            MotionBehaviour::Hold | MotionBehaviour::Done => Active::Hold,
            MotionBehaviour::Track(id) => {
                self.init_phase(lib, id, &x);
                // Around the host's obstacles when far from the motion and the straight way
                // is blocked (no clearance: the DS from here, as before).
                let entry = lib.motions[id].target(self.phase).0;
                let approach = match scene.clearance {
                    Some(c) if (x - entry).norm() > p.tracking_tolerance_m => {
                        let path = transit_for(&x, &entry, c, scene, p);
                        (path.n > 0).then_some(Approach {
                            path,
                            leg: 0,
                            entry,
                        })
                    }
                    _ => None,
                };
                Active::Track {
                    id,
                    completed: false,
                    approach,
                }
            }
            MotionBehaviour::Reach { target_m, drift } => {
                if let Some(id) = drift {
                    self.init_phase(lib, id, &x);
                }
                let deadline_s = (x - target_m).norm() / p.reach.v_u_mps;
                self.mix_duration_s = p.mix_duration_s.min(p.reach.mix_fraction * deadline_s);
                // Around the host's obstacles (a DS drift brings its own path).
                let path = match (drift, scene.clearance) {
                    (None, Some(c)) => transit_for(&x, &target_m, c, scene, p),
                    _ => Transit::default(),
                };
                let task = ReachTask::start_mixing(
                    target_m,
                    path,
                    x,
                    t_s,
                    p.reach,
                    self.mix_duration_s,
                    self.last_cmd.norm(),
                );
                // infeasible: the shrinking ball (plus a drift allowance) outruns the speed
                // limit, or the target lies outside the safe set
                let drift_allowance = if drift.is_some() { 0.5 } else { 0.0 };
                let infeasible = task.peak_speed_mps() + drift_allowance > p.max_speed_mps
                    || p.reach.v_u_mps > p.max_speed_mps
                    || !scene.contains(&target_m);
                if infeasible {
                    events.insert(Events::REACH_INFEASIBLE);
                }
                // Already within ε at the switch: true at once (t* ≈ 0 would otherwise make
                // the first tick's barrier row demand the speed limit).
                let reached = (x - target_m).norm() <= p.reach.epsilon_m;
                if reached {
                    events.insert(Events::COMPLETED);
                }
                Active::Reach {
                    task,
                    drift,
                    reached,
                }
            }
            MotionBehaviour::Cover(region) => {
                self.raster.generate(&region, &p.coverage);
                self.monitor.reset(&region, p.coverage.cell_m);
                let empty = region.is_empty();
                Active::Cover {
                    s_m: 0.0,
                    covered: empty,
                    empty,
                    restarts: 0,
                }
            }
        };
    }

    pub(super) fn init_phase(&mut self, lib: &MotionLibrary, id: MotionId, x: &Vector3<f64>) {
        if self.phase_motion != Some(id) {
            let m = &lib.motions[id];
            self.phase = m.start_phase(x);
            self.phase_motion = Some(id);
        }
    }

    /// Nearest point ahead (prior work's Algorithm 1): forward-only search from the last
    /// phase, so the phase never jumps backwards except the periodic wrap.
    pub(super) fn advance_phase(
        &mut self,
        m: &LearnedMotion,
        x: &Vector3<f64>,
        search_ahead_s: f64,
    ) -> f64 {
        self.phase = m.advance_phase(x, self.phase, search_ahead_s);
        self.phase
    }

    pub(super) fn objective(
        &mut self,
        lib: &MotionLibrary,
        x: Vector3<f64>,
        t_s: f64,
        events: &mut Events,
    ) -> Objective {
        let p = &lib.params;
        match self.active {
            Active::None | Active::Hold | Active::Cover { empty: true, .. } => Objective {
                drift: Vector3::zeros(),
                row: None,
                hard_row: false,
                slack_weight: p.clf_slack_weight,
                target: x,
                reference_m: x,
                phase: 0.0,
                clf_v: 0.0,
            },
            Active::Track {
                id,
                approach: Some(a),
                ..
            } if (x - a.entry).norm() > p.tracking_tolerance_m => {
                let m = &lib.motions[id];
                let leg = a.path.advance(a.leg, &x, p.transit.track_via_reached_m);
                if let Active::Track {
                    approach: Some(stored),
                    ..
                } = &mut self.active
                {
                    stored.leg = leg;
                }
                let aim = a.path.aim(leg, &a.entry);
                let left = a.path.remaining_m(leg, &x, &a.entry);
                // Along the legs at the approach speed, slowing as the DS's contraction near
                // the entry (K · path left), not at the via points.
                let e = aim - x;
                let d = e.norm();
                let speed = p.transit.track_speed_mps.min(m.gain_per_s * left);
                let drift = if d > 1e-12 {
                    e * (speed / d)
                } else {
                    Vector3::zeros()
                };
                // No CLF row: far from the reference it would demand α‖x − x*‖ (the DS's own
                // approach rides the speed limit), here the legs set the pace; the safety
                // rows still hold. Not true while on the way (x is off the reference).
                Objective {
                    drift,
                    row: None,
                    hard_row: false,
                    slack_weight: p.clf_slack_weight,
                    target: aim,
                    reference_m: a.entry,
                    phase: self.phase,
                    clf_v: (x - a.entry).norm_squared(),
                }
            }
            Active::Track { id, approach, .. } => {
                let m = &lib.motions[id];
                if approach.is_some() {
                    // At the motion: the DS takes over from the phase of the closest point,
                    // blended like a reach's settle (the approach's command is not the DS's).
                    self.phase = m.start_phase(&x);
                    if let Active::Track { approach, .. } = &mut self.active {
                        *approach = None;
                    }
                    self.mixing = true;
                    self.mix_from = self.last_cmd;
                    self.mix_start_s = t_s;
                    self.mix_duration_s = p.mix_duration_s.min(REACH_SETTLE_MIX_S);
                }
                let phase = self.advance_phase(m, &x, p.search_ahead_s);
                let f = m.field(&x, phase);
                let target_phase = m.wrap(phase + p.lookahead_s * m.phase_rate(phase, 1.0));
                let (target, xdot_star) = m.target(target_phase);
                Objective {
                    reference_m: f.reference_m,
                    ..clf_objective(f.velocity_mps, target, xdot_star, x, phase, p)
                }
            }
            Active::Cover { s_m, .. } => {
                let len = self.raster.length_m();
                let v = p.coverage.speed_mps;
                // Progress along the raster by traversal only: the projection may advance at
                // most twice the nominal speed per tick. (With the search window of the DS
                // tracker, a TCP at the far end of a short raster — a restart over a few
                // cells left — "completed" it by projection without wiping anything.)
                let s = self
                    .raster
                    .project_ahead(&x, s_m, 2.0 * v * self.tick_s.max(1e-3));
                if let Active::Cover { s_m, .. } = &mut self.active {
                    *s_m = s;
                }
                let (ps, tangent) = self.raster.at(s);
                // nominal speed tapers to zero over the last 2 cm: the end becomes an attractor
                // (a covered region is still followed to the end: the extra pass is cheap and
                // makes up for the monitor's coarseness)
                let speed = v * ((len - s) / 0.02).clamp(0.0, 1.0);
                let mut pull = (ps - x) * p.coverage_gain_per_s;
                if pull.norm() > crate::motion::MAX_CONTRACTION_MPS {
                    pull *= crate::motion::MAX_CONTRACTION_MPS / pull.norm();
                }
                let drift = tangent * speed + pull;
                let (pt, tt) = self.raster.at(s + p.lookahead_s * speed);
                let phase = if len > 0.0 { s / len } else { 1.0 };
                clf_objective(drift, pt, tt * speed, x, phase, p)
            }
            Active::Reach {
                task,
                drift,
                reached,
                ..
            } => {
                let d = match drift {
                    Some(id) if !reached => {
                        let m = &lib.motions[id];
                        let phase = self.advance_phase(m, &x, p.search_ahead_s);
                        m.field(&x, phase).velocity_mps
                    }
                    // straight at the target (and holding there once reached) ...
                    _ if task.path.n == 0 => p.reach.approach(&x, &task.target_m, p.max_speed_mps),
                    // ... or along the transit's legs
                    _ => p.reach.approach_along(
                        &x,
                        &task.aim(),
                        task.remaining_m(&x),
                        task.stretch,
                        p.max_speed_mps,
                    ),
                };
                let mut task = task;
                task.advance(&x);
                if task.clock_s(t_s) > task.deadline_s && !reached {
                    // missed: report and restart the task from here (new t* from this state)
                    events.insert(Events::DEADLINE_MISSED);
                    task = task.restart(x, t_s);
                }
                if let Active::Reach { task: stored, .. } = &mut self.active {
                    *stored = task;
                }
                let b = task.barrier(&x, t_s);
                // the concave barrier loses up to h‖ẋ‖² per unit time over a tick of length h
                // (times the path's curvature on a transit leg)
                let margin = self.tick_s * self.last_cmd.norm_squared() * task.curvature(&x);
                Objective {
                    drift: d,
                    // ∂B·(d + v) + ∂B/∂t ≥ −αB  ⇔  −∂B·v − η ≤ ∂B·d + ∂B/∂t + αB.
                    // Once reached, F_[0,t*] is satisfied and the row is dropped: near the
                    // centre ∂B → 0 while ∂B/∂t + αB can be < 0 (the ball still shrinking
                    // faster than α recovers), and the row would demand metres per second
                    // from a robot already at the target.
                    row: (!reached).then(|| {
                        (
                            -b.dbdx,
                            b.dbdx.dot(&d) + b.dbdt + p.reach.alpha_per_s * b.value - margin,
                        )
                    }),
                    hard_row: true,
                    slack_weight: p.reach.slack_weight,
                    target: task.target_m,
                    reference_m: task.target_m,
                    phase: (task.clock_s(t_s) / task.deadline_s).clamp(0.0, 1.0),
                    clf_v: (x - task.target_m).norm_squared(),
                }
            }
        }
    }

    pub(super) fn truth(
        &mut self,
        lib: &MotionLibrary,
        x: &Vector3<f64>,
        obj: &Objective,
        t_s: f64,
        events: &mut Events,
    ) -> bool {
        let p = &lib.params;
        match &mut self.active {
            Active::None => false,
            Active::Hold => true,
            Active::Track { id, completed, .. } => {
                let m = &lib.motions[*id];
                // `obj.reference_m` is `m.target(self.phase).0`, from this tick's objective.
                let on = (obj.reference_m - x).norm() <= p.tracking_tolerance_m;
                // a stroke is complete once in its end taper and within tolerance of its end point
                let at_end = self.phase >= 1.0 - 0.5 * crate::motion::OPEN_END_TAPER
                    && (m.reference(1.0).pos_m - x).norm() <= p.tracking_tolerance_m;
                if m.kind == MotionKind::Open && at_end && !*completed {
                    *completed = true;
                    events.insert(Events::COMPLETED);
                }
                on
            }
            Active::Reach { task, reached, .. } => {
                if !*reached
                    && (x - task.target_m).norm() <= task.params.epsilon_m
                    && task.clock_s(t_s) <= task.deadline_s
                {
                    *reached = true;
                    events.insert(Events::COMPLETED);
                    // The command changes from the barrier's push to the hold at the target:
                    // blend it like a switch (a step of ~0.4 m/s jolts the arm).
                    // Never past the target, though (`REACH_SETTLE_BRAKE_MPS2`).
                    self.mixing = true;
                    self.settling = true;
                    self.mix_from = self.last_cmd;
                    self.mix_start_s = t_s;
                    self.mix_duration_s = p.mix_duration_s.min(REACH_SETTLE_MIX_S);
                    return true;
                }
                *reached
            }
            Active::Cover {
                s_m,
                covered,
                empty,
                restarts,
            } => {
                if *empty {
                    return true;
                }
                let c = &p.coverage;
                self.monitor.wipe(x, c.wipe_radius_m, c.contact_m);
                if !*covered && self.monitor.fraction() >= c.fraction {
                    *covered = true;
                    events.insert(Events::COMPLETED);
                }
                let len = self.raster.length_m();
                let near = (obj.target - x).norm() <= p.tracking_tolerance_m;
                if !*covered
                    && *s_m >= len - 1e-3
                    && near
                    && let Some(rest) = self.monitor.remaining()
                {
                    // The raster ended short of the fraction: go over what is left.
                    self.raster.generate(&rest, c);
                    *s_m = 0.0;
                    *restarts += 1;
                }
                *covered
            }
        }
    }
}

/// The transit of a reach from `x` to `target` inside the scene's workspace box (or within
/// half a metre above the higher end without one).
fn transit_for(
    x: &Vector3<f64>,
    target: &Vector3<f64>,
    c: &dyn Clearance,
    scene: &Scene,
    p: &super::PlannerParams,
) -> Transit {
    let m = p.transit.margin_m;
    let (z_max, bounds) = match scene.workspace {
        Some(ws) => (
            ws.max_m.z - m,
            [
                ws.min_m.x + m,
                ws.min_m.y + m,
                ws.max_m.x - m,
                ws.max_m.y - m,
            ],
        ),
        None => (
            x.z.max(target.z) + 0.5,
            [
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::INFINITY,
            ],
        ),
    };
    plan(x, target, c, z_max, bounds, &p.transit)
}
