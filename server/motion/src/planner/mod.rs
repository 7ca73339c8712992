//! The motion planner: from the task planner's behaviour and the measured position to the
//! Cartesian reference velocity, at 1 kHz.
//!
//! Model/Data: [`MotionLibrary`] (learned motions + parameters, immutable, shareable) and
//! [`MotionPlanner`] (phase trackers, the active task, the mixing ramp, the QP workspace and
//! the output buffer). [`MotionPlanner::step`] allocates nothing.
//!
//! Per tick: (1) on a switch a → b latch the last command and start b (a reach's STL clock
//! and deadline start here); (2) the behaviour's QP (paper eq. (safety_opt) for DS tracking
//! and coverage, eq. (CBF_opt) for reach, both with the hard safety rows); (3) while mixing,
//! `ẋ = (1 − β) ẋ(t1) + β (f̂_b + u_b)` (the first term capped to a stop at the target while
//! a reach that became true settles, [`REACH_SETTLE_BRAKE_MPS2`]) followed by a safety
//! filter (min ‖w‖² keeping the safety rows, and the reach barrier, on the mixed command);
//! (4) the Cartesian speed limit, last.
//!
//! The STL clock starts at the switch, not after the mixing ramp: the deadline then means
//! what the specification says (t* after the planner selected the behaviour, paper §V's x(0)
//! being the state at the switch) and is independent of Δt; the reach barrier is enforced
//! from the first tick through the safety filter, so the blend can never leave the shrinking
//! ball. (The authors froze the clock during mixing, AUTHORS-IMPLEMENTATION §1.7, which
//! silently stretches every deadline by Δt.)
//!
//! Owns none of the robot, the automaton or the runtime's clock.
//!
//! Files: [`library`] (the Model: behaviours, parameters, learned motions), `behaviours`
//! (per-behaviour start, objective and truth), `objective` (the QP rows and their solve);
//! this file the Data ([`MotionPlanner`]) and its tick.

mod behaviours;
pub mod library;
mod objective;

use nalgebra::{UnitQuaternion, Vector3};

use crate::MotionError;
use crate::barrier::{MAX_SAFETY, SafetyRows, Scene};
use crate::coverage::{CoverMonitor, Raster};
use crate::qp::{QpProblem, QpSolver, QpStatus};

use behaviours::Active;
use library::validate_behaviour;
pub use library::{MotionBehaviour, MotionId, MotionLibrary, PlannerParams};

/// Blend from the reach's last command to the hold at its target over this long (s).
pub const REACH_SETTLE_MIX_S: f64 = 0.3;

/// While a reach settles, the last command's share of the blend is never faster than a
/// stop at this deceleration within the distance left to the target along it (m/s²):
/// √(2·a·d). The blend alone carries (1 − β)·v over 0.3 s, v·0.15 s of travel: from a
/// reach that became true at 0.88 m/s 6 mm short of the eraser (whiteboard soak seed 865,
/// a short reach restarted after a push) that drove the tool 3.5 cm past the eraser and
/// 16 mm down into the board's edge. With 2 m/s² a reach that arrives as designed (at
/// 2·v_u, slowing as 8/s·d) is not capped when it becomes true (its speed at ε is below
/// √(2·a·ε) for any ε ≥ 1 cm); the cap then only trims what would carry it past.
pub const REACH_SETTLE_BRAKE_MPS2: f64 = 2.0;

/// `v` capped at the speed from which a stop at `brake_mps2` ends at the target: the
/// distance left is `to_target`'s component along `v` (none once past it).
fn capped_to_stop(v: Vector3<f64>, to_target: &Vector3<f64>, brake_mps2: f64) -> Vector3<f64> {
    let speed = v.norm();
    if speed < 1e-12 {
        return v;
    }
    let ahead_m = (to_target.dot(&v) / speed).max(0.0);
    let stop_mps = (2.0 * brake_mps2 * ahead_m).sqrt();
    if speed > stop_mps {
        v * (stop_mps / speed)
    } else {
        v
    }
}

/// Events of one tick (a small bit set).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Events(u16);

impl Events {
    /// The behaviour changed this tick (mixing starts).
    pub const SWITCHED: Events = Events(1);
    /// A reach was not within ε by its deadline (the task restarts from here).
    pub const DEADLINE_MISSED: Events = Events(1 << 1);
    /// A reach task cannot be met (v_u above the speed limit, or target outside the safe set).
    pub const REACH_INFEASIBLE: Events = Events(1 << 2);
    /// The STL (or CLF) row had to be relaxed to keep the safety rows.
    pub const RELAXED: Events = Events(1 << 3);
    /// The QP failed or was infeasible; a safe fallback command was sent.
    pub const QP_FALLBACK: Events = Events(1 << 4);
    /// The speed limit scaled the command.
    pub const SPEED_LIMITED: Events = Events(1 << 5);
    /// Scaling to the speed limit would break a safety row; the unscaled command was kept.
    pub const LIMIT_YIELDED_TO_SAFETY: Events = Events(1 << 6);
    /// A reach became true, a stroke reached its end, or coverage completed.
    pub const COMPLETED: Events = Events(1 << 7);
    /// The mixing ramp finished.
    pub const MIXING_DONE: Events = Events(1 << 8);

    pub fn contains(self, other: Events) -> bool {
        self.0 & other.0 == other.0
    }
    pub fn insert(&mut self, other: Events) {
        self.0 |= other.0;
    }
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    pub fn bits(self) -> u16 {
        self.0
    }
}

/// Which solver produced the command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpReport {
    pub status: QpStatus,
    pub solve_time_s: f64,
    /// The relaxation η of the CLF/STL row.
    pub eta: f64,
}

/// Everything a tick produces (kept inside the planner; `step` returns a reference).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    pub xdot_ref_mps: Vector3<f64>,
    /// The target point x* of this tick.
    pub target_m: Vector3<f64>,
    /// Phase of the tracked motion (or coverage fraction), in [0, 1].
    pub phase: f64,
    /// V = ‖x − x*‖².
    pub clf_v: f64,
    /// Reach barrier B(x, t) (None outside reach behaviours).
    pub stl_barrier: Option<f64>,
    /// Deadline t* and STL clock of the active reach.
    pub stl_deadline_s: Option<f64>,
    pub stl_clock_s: Option<f64>,
    /// Safety barrier values: plane, then workspace faces (−x,+x,−y,+y,−z,+z), then spheres.
    pub safety_barriers: [f64; MAX_SAFETY],
    pub n_safety: usize,
    pub qp: QpReport,
    /// Mixing factor β (1 when not mixing).
    pub beta: f64,
    /// Truth value of the active behaviour (paper Definition 1).
    pub truth: bool,
    pub events: Events,
    /// The tool orientation the tracked motion commands at this tick's phase (its learned
    /// q*(φ), [`crate::LearnedMotion::orientation_at`]); `None` when the behaviour is not a
    /// track of a motion with a learned orientation (the host keeps its default then).
    pub orientation: Option<UnitQuaternion<f64>>,
}

impl StepOutput {
    pub fn safety(&self) -> &[f64] {
        &self.safety_barriers[..self.n_safety]
    }
    pub fn min_safety_barrier(&self) -> f64 {
        self.safety().iter().copied().fold(f64::INFINITY, f64::min)
    }
}

impl Default for StepOutput {
    fn default() -> Self {
        StepOutput {
            xdot_ref_mps: Vector3::zeros(),
            target_m: Vector3::zeros(),
            phase: 0.0,
            clf_v: 0.0,
            stl_barrier: None,
            stl_deadline_s: None,
            stl_clock_s: None,
            safety_barriers: [0.0; MAX_SAFETY],
            n_safety: 0,
            qp: QpReport {
                status: QpStatus::ClosedForm,
                solve_time_s: 0.0,
                eta: 0.0,
            },
            beta: 1.0,
            truth: false,
            events: Events::default(),
            orientation: None,
        }
    }
}

/// The mutable motion-planner state (one per robot).
#[derive(Debug)]
pub struct MotionPlanner {
    active: Active,
    behaviour: Option<MotionBehaviour>,
    /// Phase tracker of the last DS used (tracking or drift).
    phase: f64,
    phase_motion: Option<MotionId>,
    mix_from: Vector3<f64>,
    mix_start_s: f64,
    /// Length of the running ramp (the library's Δt; shorter for a short reach).
    mix_duration_s: f64,
    mixing: bool,
    /// The running ramp settles a reach that became true ([`REACH_SETTLE_BRAKE_MPS2`]).
    settling: bool,
    last_cmd: Vector3<f64>,
    last_t_s: Option<f64>,
    /// Length of the last tick (discrete-time margin of the concave reach barrier).
    tick_s: f64,
    raster: Raster,
    monitor: CoverMonitor,
    safety: SafetyRows,
    problem: QpProblem,
    solver: QpSolver,
    out: StepOutput,
}

impl Default for MotionPlanner {
    fn default() -> Self {
        Self::new()
    }
}

impl MotionPlanner {
    pub fn new() -> Self {
        MotionPlanner {
            active: Active::None,
            behaviour: None,
            phase: 0.0,
            phase_motion: None,
            mix_from: Vector3::zeros(),
            mix_start_s: 0.0,
            mix_duration_s: 0.0,
            mixing: false,
            settling: false,
            last_cmd: Vector3::zeros(),
            last_t_s: None,
            tick_s: 1e-3,
            raster: Raster::default(),
            monitor: CoverMonitor::default(),
            safety: SafetyRows::default(),
            problem: QpProblem::new(1.0),
            solver: QpSolver::new(),
            out: StepOutput::default(),
        }
    }

    /// Forget the active behaviour (the host's specification changed, so behaviour and
    /// motion ids may mean something else now): the next step starts its behaviour as a
    /// switch, mixing in from the last command, and re-projects a tracked motion's phase.
    pub fn restart(&mut self) {
        self.behaviour = None;
        self.active = Active::None;
        self.phase_motion = None;
    }

    /// The last output.
    pub fn output(&self) -> &StepOutput {
        &self.out
    }

    /// Use (true, default) or bypass the closed-form fast path (benches compare both).
    pub fn set_closed_form(&mut self, enabled: bool) {
        self.solver.closed_form_first = enabled;
    }

    /// The raster of the active coverage behaviour.
    pub fn raster(&self) -> &Raster {
        &self.raster
    }

    /// The wiping monitor of the active coverage behaviour.
    pub fn cover_monitor(&self) -> &CoverMonitor {
        &self.monitor
    }

    /// How often the active coverage restarted its raster over what was left.
    pub fn cover_restarts(&self) -> u32 {
        match self.active {
            Active::Cover { restarts, .. } => restarts,
            _ => 0,
        }
    }

    /// One tick: behaviour from the task planner, measured position, time, scene.
    /// Rejects non-finite inputs and unknown motions with an error (state unchanged).
    pub fn step(
        &mut self,
        lib: &MotionLibrary,
        behaviour: MotionBehaviour,
        x: Vector3<f64>,
        t_s: f64,
        scene: &Scene,
    ) -> Result<&StepOutput, MotionError> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(MotionError::NonFinite("position x_m"));
        }
        if !t_s.is_finite() {
            return Err(MotionError::NonFinite("time t_s"));
        }
        if let Some(last) = self.last_t_s
            && t_s < last
        {
            return Err(MotionError::Invalid(format!(
                "time went backwards: {t_s} after {last}"
            )));
        }
        scene.validate()?;
        validate_behaviour(lib, &behaviour)?;
        let p = &lib.params;
        let mut events = Events::default();

        if self.is_switch(&behaviour) {
            self.start(lib, behaviour, x, t_s, scene, &mut events);
        } else if let (MotionBehaviour::Reach { target_m, .. }, Active::Reach { task, .. }) =
            (behaviour, &mut self.active)
        {
            task.target_m = target_m; // small target updates keep the running task
        }
        self.behaviour = Some(behaviour);
        self.tick_s = self
            .last_t_s
            .map_or(1e-3, |last| (t_s - last).clamp(0.0, 0.05));
        self.last_t_s = Some(t_s);
        self.safety.build(scene, &x, &p.safety);

        // (2) the behaviour's QP
        let obj = self.objective(lib, x, t_s, &mut events);
        let sol = self.solve_rows(
            obj.row,
            obj.hard_row,
            obj.slack_weight,
            &obj.drift,
            &mut events,
        );
        let mut qp = QpReport {
            status: sol.status,
            solve_time_s: sol.solve_time_s,
            eta: sol.eta,
        };
        let mut cmd = if sol.status.is_solved() {
            obj.drift + sol.v
        } else {
            events.insert(Events::QP_FALLBACK);
            self.fallback(&mut events)
        };

        // (3) mixing, then the safety filter on the mixed command
        let mut beta = 1.0;
        if self.mixing {
            beta = if self.mix_duration_s > 0.0 {
                ((t_s - self.mix_start_s) / self.mix_duration_s).clamp(0.0, 1.0)
            } else {
                1.0
            };
            if beta >= 1.0 {
                self.mixing = false;
                self.settling = false;
                events.insert(Events::MIXING_DONE);
            } else {
                let mut from = self.mix_from * (1.0 - beta);
                if let (true, Active::Reach { task, .. }) = (self.settling, &self.active) {
                    from = capped_to_stop(from, &(task.target_m - x), REACH_SETTLE_BRAKE_MPS2);
                }
                let mixed = from + cmd * beta;
                let row = match &self.active {
                    Active::Reach {
                        task,
                        reached: false,
                        ..
                    } => {
                        let b = task.barrier(&x, t_s);
                        // ∂B·(mixed + w) + ∂B/∂t ≥ −αB
                        let margin =
                            self.tick_s * self.last_cmd.norm_squared() * task.curvature(&x);
                        Some((
                            -b.dbdx,
                            b.dbdx.dot(&mixed) + b.dbdt + p.reach.alpha_per_s * b.value - margin,
                        ))
                    }
                    _ => None,
                };
                let f = self.solve_rows(row, true, p.reach.slack_weight, &mixed, &mut events);
                qp.solve_time_s += f.solve_time_s;
                if f.status.is_solved() {
                    cmd = mixed + f.v;
                } else {
                    qp.status = f.status;
                    events.insert(Events::QP_FALLBACK);
                    cmd = self.fallback(&mut events);
                }
            }
        }

        // (4) the speed limit, last; for static barriers with B ≥ 0 scaling keeps every row
        let speed = cmd.norm();
        if speed > p.max_speed_mps {
            let scaled = cmd * (p.max_speed_mps / speed);
            if self.safety.max_violation(&scaled) > 1e-9 && self.safety.max_violation(&cmd) <= 1e-9
            {
                events.insert(Events::LIMIT_YIELDED_TO_SAFETY);
            } else {
                cmd = scaled;
                events.insert(Events::SPEED_LIMITED);
            }
        }
        if !cmd.iter().all(|v| v.is_finite()) {
            cmd = Vector3::zeros();
            events.insert(Events::QP_FALLBACK);
        }
        self.last_cmd = cmd;

        // outputs
        let truth = self.truth(lib, &x, &obj, t_s, &mut events);
        let (stl_barrier, stl_deadline_s, stl_clock_s) = match &self.active {
            Active::Reach { task, .. } => (
                Some(task.barrier(&x, t_s).value),
                Some(task.deadline_s),
                Some(task.clock_s(t_s)),
            ),
            _ => (None, None, None),
        };
        let orientation = match self.active {
            Active::Track { id, .. } => lib.motions[id].orientation_at(self.phase),
            _ => None,
        };
        let mut safety_barriers = [0.0; MAX_SAFETY];
        for (slot, r) in safety_barriers.iter_mut().zip(self.safety.rows()) {
            *slot = r.value;
        }
        self.out = StepOutput {
            xdot_ref_mps: cmd,
            target_m: obj.target,
            phase: obj.phase,
            clf_v: obj.clf_v,
            stl_barrier,
            stl_deadline_s,
            stl_clock_s,
            safety_barriers,
            n_safety: self.safety.rows().len(),
            qp,
            beta,
            truth,
            events,
            orientation,
        };
        Ok(&self.out)
    }
}
