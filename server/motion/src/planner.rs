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
//! `ẋ = (1 − β) ẋ(t1) + β (f̂_b + u_b)` followed by a safety filter (min ‖w‖² keeping the
//! safety rows, and the reach barrier, on the mixed command); (4) the Cartesian speed limit,
//! last.
//!
//! The STL clock starts at the switch, not after the mixing ramp: the deadline then means
//! what the specification says (t* after the planner selected the behaviour, paper §V's x(0)
//! being the state at the switch) and is independent of Δt; the reach barrier is enforced
//! from the first tick through the safety filter, so the blend can never leave the shrinking
//! ball. (The authors froze the clock during mixing, AUTHORS-IMPLEMENTATION §1.7, which
//! silently stretches every deadline by Δt.)
//!
//! Owns none of the robot, the automaton or the runtime's clock.

use nalgebra::{Vector3, Vector4};

use crate::MotionError;
use crate::barrier::{MAX_SAFETY, SafetyParams, SafetyRows, Scene};
use crate::coverage::{CoverMonitor, CoverRegion, CoverageParams, Raster};
use crate::motion::{LearnedMotion, MotionKind};
use crate::qp::{QpProblem, QpSolver, QpStatus};
use crate::stl::{ReachParams, ReachTask};

/// Blend from the reach's last command to the hold at its target over this long (s).
pub const REACH_SETTLE_MIX_S: f64 = 0.3;

/// Index of a motion in the library.
pub type MotionId = usize;

/// A behaviour: one controllable proposition of a specification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Behaviour {
    /// Zero reference velocity (idle, deadlock); safety still enforced.
    Hold,
    /// The behaviour's goal is already met (its target is gone: no stain left to reach or
    /// wipe): hold like [`Behaviour::Hold`], and report the behaviour true.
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
            search_ahead_s: 0.5,
            coverage_gain_per_s: 10.0,
            safety: SafetyParams::default(),
            reach: ReachParams::default(),
            coverage: CoverageParams::default(),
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
    motions: Vec<LearnedMotion>,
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
        }
    }
}

/// State of the active behaviour.
#[derive(Debug, Clone, Copy)]
enum Active {
    None,
    Hold,
    Track {
        id: MotionId,
        completed: bool,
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

/// The mutable motion-planner state (one per robot).
#[derive(Debug)]
pub struct MotionPlanner {
    active: Active,
    behaviour: Option<Behaviour>,
    /// Phase tracker of the last DS used (tracking or drift).
    phase: f64,
    phase_motion: Option<MotionId>,
    mix_from: Vector3<f64>,
    mix_start_s: f64,
    /// Length of the running ramp (the library's Δt; shorter for a short reach).
    mix_duration_s: f64,
    mixing: bool,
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

/// The per-tick description of the behaviour's QP before solving.
struct Objective {
    /// Drift (nominal field) d: the command is d + v.
    drift: Vector3<f64>,
    /// The CLF/STL row on v: `a·v − η ≤ b`, if any.
    row: Option<(Vector3<f64>, f64)>,
    /// The row is hard (STL): relaxed only if it conflicts with safety.
    hard_row: bool,
    slack_weight: f64,
    target: Vector3<f64>,
    phase: f64,
    clf_v: f64,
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
        behaviour: Behaviour,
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
        } else if let (Behaviour::Reach { target_m, .. }, Active::Reach { task, .. }) =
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
                events.insert(Events::MIXING_DONE);
            } else {
                let mixed = self.mix_from * (1.0 - beta) + cmd * beta;
                let row = match &self.active {
                    Active::Reach {
                        task,
                        reached: false,
                        ..
                    } => {
                        let b = task.barrier(&x, t_s);
                        // ∂B·(mixed + w) + ∂B/∂t ≥ −αB
                        let margin = self.tick_s * self.last_cmd.norm_squared();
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
        };
        Ok(&self.out)
    }

    fn is_switch(&self, b: &Behaviour) -> bool {
        match (self.behaviour, b) {
            (None, _) => true,
            (Some(Behaviour::Hold), Behaviour::Hold) => false,
            (Some(Behaviour::Done), Behaviour::Done) => false,
            (Some(Behaviour::Track(a)), Behaviour::Track(c)) => a != *c,
            (
                Some(Behaviour::Reach {
                    target_m: a,
                    drift: da,
                }),
                Behaviour::Reach {
                    target_m: c,
                    drift: dc,
                },
            ) => da != *dc || (a - c).norm() > 0.01,
            (Some(Behaviour::Cover(a)), Behaviour::Cover(c)) => {
                (a.x_min_m - c.x_min_m).abs() > 0.01
                    || (a.x_max_m - c.x_max_m).abs() > 0.01
                    || (a.y_min_m - c.y_min_m).abs() > 0.01
                    || (a.y_max_m - c.y_max_m).abs() > 0.01
                    || (a.z_m - c.z_m).abs() > 0.01
            }
            _ => true,
        }
    }

    fn start(
        &mut self,
        lib: &MotionLibrary,
        b: Behaviour,
        x: Vector3<f64>,
        t_s: f64,
        scene: &Scene,
        events: &mut Events,
    ) {
        let p = &lib.params;
        events.insert(Events::SWITCHED);
        // Always mix (also the first behaviour, from rest): the command is continuous.
        self.mixing = true;
        self.mix_from = self.last_cmd;
        self.mix_start_s = t_s;
        self.mix_duration_s = p.mix_duration_s;
        // a behaviour without a DS forgets the phase: the next DS re-projects globally
        if matches!(
            b,
            Behaviour::Hold
                | Behaviour::Done
                | Behaviour::Cover(_)
                | Behaviour::Reach { drift: None, .. }
        ) {
            self.phase_motion = None;
        }
        self.active = match b {
            Behaviour::Hold | Behaviour::Done => Active::Hold,
            Behaviour::Track(id) => {
                self.init_phase(lib, id, &x);
                Active::Track {
                    id,
                    completed: false,
                }
            }
            Behaviour::Reach { target_m, drift } => {
                if let Some(id) = drift {
                    self.init_phase(lib, id, &x);
                }
                let deadline_s = (x - target_m).norm() / p.reach.v_u_mps;
                self.mix_duration_s = p.mix_duration_s.min(p.reach.mix_fraction * deadline_s);
                let task = ReachTask::start_mixing(
                    target_m,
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
            Behaviour::Cover(region) => {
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

    fn init_phase(&mut self, lib: &MotionLibrary, id: MotionId, x: &Vector3<f64>) {
        if self.phase_motion != Some(id) {
            let m = &lib.motions[id];
            self.phase = m.project_global(x);
            self.phase_motion = Some(id);
        }
    }

    /// Nearest point ahead (prior work's Algorithm 1): forward-only search from the last
    /// phase, so the phase never jumps backwards except the periodic wrap.
    fn advance_phase(&mut self, m: &LearnedMotion, x: &Vector3<f64>, search_ahead_s: f64) -> f64 {
        let ahead = (search_ahead_s / m.period_s).max(4.0 * m.table_step());
        self.phase = m.project(x, self.phase, 0.0, ahead);
        self.phase
    }

    fn objective(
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
                phase: 0.0,
                clf_v: 0.0,
            },
            Active::Track { id, .. } => {
                let m = &lib.motions[id];
                let phase = self.advance_phase(m, &x, p.search_ahead_s);
                let f = m.field(&x, phase);
                let target_phase = m.wrap(phase + p.lookahead_s * m.phase_rate(phase, 1.0));
                let t = m.reference(target_phase);
                let xdot_star = t.d1 * m.phase_rate(target_phase, 1.0);
                clf_objective(f.velocity_mps, t.pos_m, xdot_star, x, phase, p)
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
                    // straight at the target (and holding there once reached)
                    _ => p.reach.approach(&x, &task.target_m, p.max_speed_mps),
                };
                let mut task = task;
                if task.clock_s(t_s) > task.deadline_s && !reached {
                    // missed: report and restart the task from here (new t* from this state)
                    events.insert(Events::DEADLINE_MISSED);
                    task = ReachTask::start(task.target_m, x, t_s, task.params);
                    if let Active::Reach { task: stored, .. } = &mut self.active {
                        *stored = task;
                    }
                }
                let b = task.barrier(&x, t_s);
                // the concave barrier loses up to h‖ẋ‖² per unit time over a tick of length h
                let margin = self.tick_s * self.last_cmd.norm_squared();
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
                    phase: (task.clock_s(t_s) / task.deadline_s).clamp(0.0, 1.0),
                    clf_v: (x - task.target_m).norm_squared(),
                }
            }
        }
    }

    fn truth(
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
            Active::Track { id, completed } => {
                let m = &lib.motions[*id];
                let on = (m.reference(self.phase).pos_m - x).norm() <= p.tracking_tolerance_m;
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
                    self.mixing = true;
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

    /// Solves min ‖v‖² + λη² with the behaviour row `a·v (− η) ≤ b` and the hard safety rows
    /// on `drift + v`. A hard row is first tried without relaxation; only if that is
    /// infeasible (it conflicts with safety) is it relaxed, and RELAXED reported.
    fn solve_rows(
        &mut self,
        row: Option<(Vector3<f64>, f64)>,
        hard_row: bool,
        slack_weight: f64,
        drift: &Vector3<f64>,
        events: &mut Events,
    ) -> crate::qp::QpSolution {
        let mut total = 0.0;
        for relax in [!hard_row, true] {
            self.problem.clear();
            self.problem.slack_weight = slack_weight;
            if let Some((a, b)) = row {
                self.problem.push(
                    Vector4::new(a.x, a.y, a.z, if relax { -1.0 } else { 0.0 }),
                    b,
                );
            }
            push_safety_rows(&mut self.problem, &self.safety, drift);
            let mut sol = self.solver.solve(&self.problem);
            total += sol.solve_time_s;
            sol.solve_time_s = total;
            if sol.status.is_solved() || relax || row.is_none() {
                if sol.eta > 1e-6 {
                    events.insert(Events::RELAXED);
                }
                return sol;
            }
        }
        unreachable!("the relaxed pass always returns")
    }

    /// The command when a QP fails: the velocity that best satisfies the safety rows alone
    /// (a hold if even that fails). Always finite.
    fn fallback(&mut self, events: &mut Events) -> Vector3<f64> {
        self.problem.clear();
        push_safety_rows(&mut self.problem, &self.safety, &Vector3::zeros());
        let s = self.solver.solve(&self.problem);
        if s.status.is_solved() {
            s.v
        } else {
            events.insert(Events::QP_FALLBACK);
            Vector3::zeros()
        }
    }
}

fn clf_objective(
    drift: Vector3<f64>,
    target: Vector3<f64>,
    xdot_star: Vector3<f64>,
    x: Vector3<f64>,
    phase: f64,
    p: &PlannerParams,
) -> Objective {
    let e = x - target;
    let v = e.norm_squared();
    let g = 2.0 * e;
    // ∂V·(f̂ − ẋ* + v) ≤ −αV + η  ⇔  ∂V·v − η ≤ −αV − ∂V·(f̂ − ẋ*)
    Objective {
        drift,
        row: Some((g, -p.clf_alpha_per_s * v - g.dot(&(drift - xdot_star)))),
        hard_row: false,
        slack_weight: p.clf_slack_weight,
        target,
        phase,
        clf_v: v,
    }
}

/// Safety rows `g·(d + v) ≥ h` as `−g·v ≤ g·d − h` (hard: no η).
fn push_safety_rows(problem: &mut QpProblem, rows: &SafetyRows, drift: &Vector3<f64>) {
    for r in rows.rows() {
        problem.push(
            Vector4::new(-r.g.x, -r.g.y, -r.g.z, 0.0),
            r.g.dot(drift) - r.h,
        );
    }
}

fn validate_behaviour(lib: &MotionLibrary, b: &Behaviour) -> Result<(), MotionError> {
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
        Behaviour::Hold | Behaviour::Done => Ok(()),
        Behaviour::Track(id) => check_id(*id),
        Behaviour::Reach { target_m, drift } => {
            if !target_m.iter().all(|v| v.is_finite()) {
                return Err(MotionError::NonFinite("reach target"));
            }
            drift.map_or(Ok(()), check_id)
        }
        Behaviour::Cover(r) => {
            if !r.is_finite() {
                return Err(MotionError::NonFinite("cover region"));
            }
            Ok(())
        }
    }
}
