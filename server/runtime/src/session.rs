//! The session: the paper's Fig. 2 wired once, stepped one 1 ms tick at a time.
//!
//! Owns the wiring and the clock of the diagram
//!
//! ```text
//!  timeline / live commands
//!            │ EventKind
//!            ▼
//!   Environment ──σ_u──▶ TaskPlanner ──behaviour──▶ MotionPlanner ──ẋ_ref──▶ Robot
//!        ▲              (every N ticks)   ▲               │ truth values      │ q, x, gripper
//!        │                                └──── σ_c ──────┘ (monitors)         │
//!        └──────────────────── TCP, gripper/object state ─────────────────────┘
//! ```
//!
//! Every block is a type with a `step` taking its inputs and returning its outputs; this file
//! is the only place that connects them, so the batch runner ([`crate::batch`]) and the
//! real-time server run the very same diagram — the former calls [`Session::step`] in a loop,
//! the latter once per wall-clock millisecond. Rates: task planner at the scenario's
//! `planner_hz` (default 500 Hz, ≥ 200 Hz), motion planner, controller and simulator at 1 kHz.
//!
//! Teach mode ([`Session::set_teach_mode`]) is the same diagram with the task planner paused
//! (nothing executes, the motion planner holds), the controller switched to the robot's
//! compliant mode, pushes routed to the robot as a guiding hand instead of the environment,
//! and the recorder ([`crate::teach::Recorder`]) sampling the TCP.
//!
//! Must not contain block logic (planning, QPs, dynamics): only routing, the clock, telemetry,
//! notifications and the records the verifier needs. `step` allocates nothing in steady state
//! (the letter log and trace grow only when letters change / at the trace rate, into reserved
//! buffers; a replan notification carries its plan as a `Vec`).

use std::sync::Arc;

use nalgebra::Vector3;
use rtlplan_motion::{
    Behaviour as MotionBehaviour, Events, MotionPlanner, Sphere, StepOutput as MotionOutput,
};
use rtlplan_planner::{Behaviour as PlannedBehaviour, PlannerState, Status};
use rtlplan_robot::gripper::ObjectPhase;
use rtlplan_robot::{Command, GripperCommand, Robot, RobotConfig, Vector7};

use crate::TICK_S;
use crate::behaviours::{World, resolve};
use crate::compiled::CompiledScenario;
use crate::describe::{Description, PropositionInfo, RatesInfo};
use crate::env::{EnvInput, EnvOutput, Environment};
use crate::error::Error;
use crate::event::EventKind;
use crate::frame::{Frame, status};
use crate::notify::{Notification, NotificationQueue};
use crate::record::{LetterLog, ReachEpisode, RunStats, Trace, TraceRow};
use crate::scenario::{BehaviourKind, GripperAction, Scenario};
use crate::teach::{RecordedDemo, Recorder, TeachState};
use crate::timeline::Timeline;
use crate::verify::safety_margins;

/// Notifications kept when the host does not drain them.
pub const NOTIFICATION_CAPACITY: usize = 1024;

/// One closed-loop run of a scenario. `Send`: host it on a dedicated thread.
pub struct Session {
    model: Arc<CompiledScenario>,
    seed: u64,
    tick: u64,
    planner_every: u64,
    trace_every: u64,
    // Blocks.
    env: Environment,
    planner: PlannerState,
    motion: MotionPlanner,
    robot: Robot,
    // Signals between blocks (the diagram's wires), as of the last tick.
    env_out: EnvOutput,
    sigma_u: u64,
    sigma_c: u64,
    planned: PlannedBehaviour,
    executed: Option<u16>,
    tcp_m: [f64; 3],
    holding_object: bool,
    /// Index of the scenario's held object among the robot scene's objects.
    object_index: Option<usize>,
    motion_out: MotionOutput,
    motion_behaviour: MotionBehaviour,
    spheres: [Sphere; rtlplan_motion::barrier::MAX_SPHERES],
    n_spheres: usize,
    /// Last stain box the camera reported (kept while a stain behaviour finishes).
    stain_box_m: Option<[f64; 4]>,
    behaviour_started: bool,
    /// Largest QP time since the last `take_frame` (µs).
    qp_max_us: f64,
    // Teach mode: compliant robot, planner and motion planner paused, pushes guide the TCP.
    teaching: bool,
    recorder: Recorder,
    teach_push_n: [f64; 3],
    teach_push_until_s: f64,
    // Host-facing state.
    schedule: Timeline,
    next_event: usize,
    frame: Frame,
    notes: NotificationQueue,
    letters: LetterLog,
    stats: RunStats,
    trace: Option<Trace>,
}

impl Session {
    /// Compile the scenario and start a run at t = 0. Deterministic for (scenario, seed).
    pub fn new(scenario: &Scenario, seed: u64) -> Result<Session, Error> {
        Session::with_model(CompiledScenario::new(scenario)?, seed)
    }

    /// Start a run of an already compiled scenario (batch runs share one model).
    pub fn with_model(model: Arc<CompiledScenario>, seed: u64) -> Result<Session, Error> {
        let s = &model.scenario;
        let planner = PlannerState::new(&model.planner);
        let env = Environment::new(s, seed);
        let (robot, object_index) = start_robot(s)?;
        let mut spheres = [Sphere {
            centre_m: Vector3::zeros(),
            radius_m: 0.0,
            velocity_mps: Vector3::zeros(),
        }; rtlplan_motion::barrier::MAX_SPHERES];
        for (i, sp) in model.motion.spheres.iter().enumerate() {
            spheres[i] = *sp;
        }
        let tcp_m: [f64; 3] = robot.tcp_position().into();
        let holding_object = object_index.is_some() && robot.gripper().held_object == object_index;
        let mut session = Session {
            planner_every: s.rates.planner_every_ticks(),
            trace_every: s.rates.trace_every_ticks(),
            seed,
            tick: 0,
            env,
            planner,
            motion: MotionPlanner::new(),
            robot,
            env_out: EnvOutput::default(),
            sigma_u: 0,
            sigma_c: 0,
            planned: PlannedBehaviour::Hold,
            executed: None,
            tcp_m,
            holding_object,
            object_index,
            motion_out: MotionOutput::default(),
            motion_behaviour: MotionBehaviour::Hold,
            spheres,
            n_spheres: model.motion.spheres.len(),
            stain_box_m: None,
            behaviour_started: false,
            qp_max_us: 0.0,
            teaching: false,
            recorder: Recorder::default(),
            teach_push_n: [0.0; 3],
            teach_push_until_s: 0.0,
            schedule: Timeline::default(),
            next_event: 0,
            frame: Frame::default(),
            notes: NotificationQueue::new(NOTIFICATION_CAPACITY),
            letters: LetterLog::new(),
            stats: RunStats::new(s.safety.len()),
            trace: None,
            model,
        };
        session.fill_frame();
        Ok(session)
    }

    /// Apply these events at their simulated times, in addition to live commands.
    pub fn schedule(&mut self, timeline: Timeline) {
        self.schedule = timeline;
        self.next_event = self
            .schedule
            .events
            .iter()
            .position(|e| e.at_s >= self.sim_time_s())
            .unwrap_or(self.schedule.events.len());
    }

    /// Record a trace row every `1000 / trace_hz` ticks, reserving room for `expected_s`.
    pub fn enable_trace(&mut self, expected_s: f64) {
        let rows = (expected_s.max(0.0) * 1000.0 / self.trace_every as f64) as usize + 16;
        self.trace = Some(Trace::with_capacity(rows));
    }

    /// A live command, applied before the next tick. Invalid parameters, and a stain off the
    /// board or out of the robot's reach, are refused with the reason; events that do not
    /// apply to this scenario (a stain without a board) are accepted and ignored, with a
    /// notification.
    pub fn apply(&mut self, event: EventKind) -> Result<(), Error> {
        event.validate().map_err(|m| Error::Block {
            block: "event",
            message: m,
        })?;
        self.env.check(&event).map_err(|m| Error::Block {
            block: "event",
            message: m,
        })?;
        if let EventKind::Set { prop, .. } = event {
            let n = self.model.scenario.uncontrollable.len();
            if usize::from(prop) >= n {
                return Err(Error::Block {
                    block: "event",
                    message: format!("proposition id {prop} out of range (the scenario has {n})"),
                });
            }
        }
        self.apply_now(event);
        Ok(())
    }

    fn apply_now(&mut self, event: EventKind) {
        let t = self.sim_time_s();
        let n = self.model.scenario.uncontrollable.len();
        if let EventKind::Push {
            force_n,
            duration_s,
        } = event
        {
            let f = Vector3::new(force_n[0], force_n[1], force_n[2]);
            let applied = self
                .robot
                .apply_wrench(f, Vector3::zeros(), duration_s)
                .is_ok();
            if self.teaching {
                // A guiding hand, not an event of the task: straight to the robot, not
                // recorded, never strong enough to knock the object out (the environment is
                // not told).
                if applied {
                    self.teach_push_n = force_n;
                    self.teach_push_until_s = t + duration_s;
                }
                return;
            }
            if !applied {
                return;
            }
        }
        if self.env.apply(t, &event, n) {
            self.stats.events += 1;
            self.stats.record_event(t, event);
            self.notes.push(Notification::Event { t_s: t, event });
        }
    }

    /// One 1 ms tick of the whole diagram.
    pub fn step(&mut self) {
        let t = self.sim_time_s();
        // Timed events due now.
        while let Some(te) = self.schedule.events.get(self.next_event) {
            if te.at_s > t + 0.5 * TICK_S {
                break;
            }
            let ev = te.event;
            self.next_event += 1;
            self.apply_now(ev);
        }

        // Environment → σ_u.
        let prev_u = self.sigma_u;
        self.env_out = self.env.step(
            t,
            TICK_S,
            &EnvInput {
                tcp_m: self.tcp_m,
                holding_object: self.holding_object,
            },
        );
        self.sigma_u = self.env_out.sigma_u;
        if self.sigma_u != prev_u {
            let changed = self.sigma_u ^ prev_u;
            for i in 0..self.model.scenario.uncontrollable.len() {
                if changed >> i & 1 == 1 {
                    self.notes.push(Notification::PropositionChanged {
                        t_s: t,
                        prop: i as u16,
                        value: self.sigma_u >> i & 1 == 1,
                    });
                }
            }
        }

        // Task planner, at its own rate, reads [σ_c, σ_u]; paused in teach mode (no
        // switching: nothing executes, so the motion planner holds below).
        let mut replanned = false;
        if !self.teaching && self.tick.is_multiple_of(self.planner_every) {
            let (u, c) = self.model.letter(self.sigma_u, self.sigma_c);
            let out = self.planner.step(&self.model.planner, u, c);
            self.letters.push(
                self.model.oracle_letter(self.sigma_u, self.sigma_c),
                out.state,
            );
            self.planned = out.behaviour;
            match out.status {
                Status::Replanned => {
                    replanned = true;
                    self.stats.replans += 1;
                    if let Some(plan) = self.planner.plan() {
                        self.notes.push(Notification::PlanChanged {
                            t_s: t,
                            state: out.state,
                            prefix: plan.prefix.to_vec(),
                            cycle: plan.cycle.to_vec(),
                            behaviour: behaviour_index(out.behaviour),
                        });
                    }
                }
                Status::Deadlock => {
                    if !self.stats.in_deadlock {
                        self.stats.deadlocks += 1;
                        self.notes.push(Notification::Deadlock {
                            t_s: t,
                            state: out.state,
                            sigma_u: self.sigma_u,
                        });
                    }
                }
                Status::Violation => self.stats.planner_violations += 1,
                Status::Following => {}
            }
            self.stats.in_deadlock = out.status == Status::Deadlock;
            if !out.guaranteed {
                self.stats.planner_ticks_outside_guarantees += 1;
            }
            let next = behaviour_index(out.behaviour);
            if next != self.executed {
                self.stats.switches += 1;
                self.stats.record_behaviour(next, t);
                self.notes.push(Notification::BehaviourSwitched {
                    t_s: t,
                    from: self.executed,
                    to: next,
                });
                self.executed = next;
                self.behaviour_started = false;
            }
        }

        // Motion planner: behaviour + measured x → ẋ_ref and the behaviour's truth value.
        if let Some(bx) = self.env.stain.as_ref().and_then(|st| st.detected()) {
            self.stain_box_m = Some(bx);
        } else if self.stain_box_m.is_some()
            && self.executed.is_some()
            && !self.runs_stain_behaviour()
        {
            // The stain is gone and another behaviour took over (not just an idle / hold tick
            // between the reach and the wipe, which still need the box): forget its box.
            self.stain_box_m = None;
        }
        let object_m = self
            .object_index
            .and_then(|i| self.robot.objects().get(i))
            .map(|o| o.position_m.into());
        let mb = resolve(
            &self.model.motion,
            self.executed,
            &World {
                stain_box_m: self.stain_box_m,
                object_m,
                scenario: &self.model.scenario,
            },
        );
        self.motion_behaviour = mb;
        let x = Vector3::from(self.tcp_m);
        if let (Some((k, r)), Some(h)) = (self.model.motion.person_sphere, self.env.hand_m()) {
            self.spheres[k] = Sphere {
                centre_m: Vector3::from(h),
                radius_m: r,
                velocity_mps: Vector3::zeros(),
            };
        } else if let Some((k, _)) = self.model.motion.person_sphere {
            // Nobody there: park the sphere far away.
            self.spheres[k].centre_m = Vector3::new(0.0, 0.0, -100.0);
        }
        let scene = rtlplan_motion::Scene {
            plane: self.model.motion.plane,
            workspace: self.model.motion.workspace,
            spheres: &self.spheres[..self.n_spheres],
        };
        let lib = self.model.motion.library(self.executed);
        match self.motion.step(lib, mb, x, t, &scene) {
            Ok(out) => self.motion_out = *out,
            Err(_) => {
                self.motion_out = MotionOutput::default();
                self.stats.qp_failures += 1;
            }
        }
        let out = self.motion_out;
        self.qp_max_us = self.qp_max_us.max(out.qp.solve_time_s * 1e6);
        if out.events.contains(Events::QP_FALLBACK) {
            self.stats.qp_failures += 1;
            self.notes.push(Notification::QpFailure { t_s: t });
        }
        if out.events.contains(Events::DEADLINE_MISSED) {
            self.stats.motion_deadline_misses += 1;
            if let Some(b) = self.executed {
                self.notes.push(Notification::DeadlineMissed {
                    t_s: t,
                    behaviour: b,
                    deadline_s: out.stl_deadline_s.unwrap_or(0.0),
                });
            }
        }
        // Monitors → σ_c (paper Definition 1): the executed behaviour's own truth value, and
        // only when the motion planner really runs it (not a hold for a missing target).
        let model = Arc::clone(&self.model);
        let kind = self
            .executed
            .map(|b| &model.scenario.controllable[usize::from(b)].kind);
        let runs_it =
            !matches!(mb, MotionBehaviour::Hold) || matches!(kind, Some(BehaviourKind::Hold));
        self.sigma_c = match self.executed {
            Some(b) if runs_it && out.truth => 1 << b,
            _ => 0,
        };
        let reach_params = match kind {
            Some(BehaviourKind::Reach {
                epsilon_m, v_u_mps, ..
            }) => Some((*epsilon_m, *v_u_mps)),
            _ => None,
        };
        self.track_reach(t, x, reach_params, &out);

        // Gripper: part of the reach behaviours (open on approach, close at the target).
        if let Some(BehaviourKind::Reach { gripper, .. }) = kind {
            match gripper {
                GripperAction::Close => {
                    let g = *self.robot.gripper();
                    if !self.behaviour_started && !self.holding_object {
                        self.robot.set_gripper(GripperCommand::Open);
                    } else if out.truth && g.held_object.is_none() {
                        if g.command == GripperCommand::Close && g.width_m < 1e-3 {
                            self.robot.set_gripper(GripperCommand::Open); // missed: open and retry
                        } else if g.command == GripperCommand::Open && g.width_m >= 0.079
                            || g.command == GripperCommand::Close
                        {
                            self.robot.set_gripper(GripperCommand::Close);
                        }
                    }
                }
                GripperAction::Open => {
                    if out.truth {
                        self.robot.set_gripper(GripperCommand::Open);
                    }
                }
                GripperAction::None => {}
            }
        }
        self.behaviour_started = true;
        if self.env_out.release_object {
            self.robot.set_gripper(GripperCommand::Open);
        }

        // Controller and simulated robot. In teach mode the controller is compliant (the
        // robot crate's teach mode: gravity compensation, light damping) and ignores the
        // motion planner's hold, which keeps running so that its last command is 0 and the
        // behaviour after teaching mixes in from rest; the recorder samples the TCP.
        let xdot = out.xdot_ref_mps;
        let cmd = if self.teaching {
            Command::teach()
        } else if xdot.iter().all(|v| v.is_finite()) {
            Command::velocity(xdot)
        } else {
            Command::hold()
        };
        self.advance_robot(&cmd);
        if self.recorder.due(self.tick) {
            let v: [f64; 3] = self.robot.tcp_velocity().into();
            let o = self.robot.tcp_orientation();
            self.recorder
                .tick(self.tick, t + TICK_S, self.tcp_m, v, [o.w, o.i, o.j, o.k]);
        }
        self.end_tick(replanned);
    }

    /// Step the controller and the simulated robot, then read the TCP and the margins.
    fn advance_robot(&mut self, cmd: &Command) {
        if self.robot.step(cmd).is_err() {
            self.stats.non_finite = true;
            let _ = self.robot.step(&Command::hold());
        }
        let p = self.robot.tcp_position();
        if p.iter().all(|v| v.is_finite()) {
            self.tcp_m = p.into();
        } else {
            self.stats.non_finite = true;
        }
        self.holding_object =
            self.object_index.is_some() && self.robot.gripper().held_object == self.object_index;
        let hand = self.env.hand_m();
        self.stats.current_margin = safety_margins(
            &self.model.scenario.safety,
            self.tcp_m,
            hand,
            &mut self.stats.min_cbf,
        );
        let pushing = self.robot.sim().active_wrench().is_some();
        let t = (self.tick + 1) as f64 * TICK_S;
        if !self
            .stats
            .perturbation
            .step(t, pushing, self.stats.current_margin)
        {
            safety_margins(
                &self.model.scenario.safety,
                self.tcp_m,
                hand,
                &mut self.stats.min_cbf_unperturbed,
            );
        }
    }

    /// Advance the clock, publish the frame, record the trace row.
    fn end_tick(&mut self, replanned: bool) {
        self.tick += 1;
        self.fill_frame();
        if replanned {
            self.frame.status |= status::REPLANNED;
        }
        if let Some(tr) = &mut self.trace
            && (self.tick - 1).is_multiple_of(self.trace_every)
        {
            tr.push(TraceRow::from_frame(&self.frame));
        }
    }

    fn fill_frame(&mut self) {
        let f = &mut self.frame;
        f.tick = self.tick;
        f.sim_time_s = self.tick as f64 * TICK_S;
        f.tcp_pos_m = self.tcp_m;
        let q = self.robot.q();
        let v = self.robot.v();
        let tau = self.robot.sim().applied_torque_nm();
        for j in 0..7 {
            f.q_rad[j] = q[j];
            f.dq_rad_s[j] = v[j];
            f.tau_nm[j] = tau[j];
        }
        let o = self.robot.tcp_orientation();
        f.tcp_quat = [o.w, o.i, o.j, o.k];
        f.tcp_vel_mps = self.robot.tcp_velocity().into();
        let out = &self.motion_out;
        f.xdot_ref_mps = out.xdot_ref_mps.into();
        f.target_m = out.target_m.into();
        f.clf = out.clf_v;
        f.cbf_min = if out.n_safety > 0 {
            out.min_safety_barrier()
        } else {
            0.0
        };
        f.stl_barrier = out.stl_barrier.unwrap_or(0.0);
        f.cbf_count =
            crate::compiled::per_set_cbf(&self.model.cbf_layout, out.safety(), &mut f.cbf);
        match (out.stl_barrier, out.stl_deadline_s, out.stl_clock_s) {
            (Some(b), Some(deadline), Some(clock)) => {
                f.reach_active = true;
                f.reach_center_m = out.target_m.into();
                // r² = ε_B² + γ = B + ‖x − x*‖², and clf_v is ‖x − x*‖² for a reach.
                f.reach_radius_m = (b + out.clf_v).max(0.0).sqrt();
                f.reach_deadline_s = deadline;
                f.reach_clock_s = clock;
            }
            _ => {
                f.reach_active = false;
                f.reach_center_m = [0.0; 3];
                f.reach_radius_m = 0.0;
                f.reach_deadline_s = 0.0;
                f.reach_clock_s = 0.0;
            }
        }
        f.mixing_beta = out.beta;
        f.qp_time_us = out.qp.solve_time_s * 1e6;
        f.qp_time_max_us = self.qp_max_us.max(f.qp_time_us);
        let g = self.robot.gripper();
        f.gripper_width_m = g.width_m;
        if let Some(obj) = self.object_index.and_then(|i| self.robot.objects().get(i)) {
            f.object_state = match obj.phase {
                ObjectPhase::Held => crate::frame::object::HELD,
                ObjectPhase::Falling => crate::frame::object::FALLING,
                ObjectPhase::Resting => crate::frame::object::RESTING,
            };
            f.object_pos_m = obj.position_m.into();
        }
        f.behaviour = self.executed.map_or(-1, i32::from);
        f.automaton_state = self.planner.state();
        f.sigma_u = self.sigma_u;
        f.sigma_c = self.sigma_c;
        f.external_force_n = self.env_out.force_n;
        let c = self.robot.sim().contact();
        f.contact_force_n = c.force_n;
        f.contact_tool_normal_n = c.tool_normal_force_n;
        f.contact_penetration_m = c.penetration_m;
        let mut st = 0;
        if self.teaching {
            st |= status::TEACH;
            if f.sim_time_s < self.teach_push_until_s {
                f.external_force_n = self.teach_push_n;
                st |= status::PUSHING;
            }
        }
        if self.recorder.recording() {
            st |= status::RECORDING;
        }
        f.teach_samples = self.recorder.samples() as u32;
        if self.stats.in_deadlock {
            st |= status::DEADLOCK;
        }
        if self.env_out.force_n != [0.0; 3] {
            st |= status::PUSHING;
        }
        if self.env_out.person_present {
            st |= status::PERSON_PRESENT;
        }
        if out.beta < 1.0 {
            st |= status::MIXING;
        }
        if out.events.contains(Events::QP_FALLBACK) {
            st |= status::QP_FALLBACK;
        }
        if self.stats.deadline_misses > 0 {
            st |= status::DEADLINE_MISSED;
        }
        if self.stats.non_finite {
            st |= status::NON_FINITE;
        }
        if self.stats.current_margin < -crate::verify::SAFETY_TOLERANCE_M {
            st |= status::UNSAFE;
        }
        if g.command == GripperCommand::Close {
            st |= status::GRIPPER_CLOSED;
        }
        if let Some(s) = &self.env.stain {
            f.stain_present = s.present().is_some();
            f.stain_detected = s.detected().is_some();
            let b = s.detected().or(s.present()).unwrap_or([0.0; 4]);
            f.stain_box_m = b;
            f.stain_covered = s.covered_fraction();
        }
        if let Some(p) = &self.env.pan {
            f.env_value = p.temp_c();
        } else if let Some(t) = &self.env.towel {
            f.env_value = t.remaining_s(f.sim_time_s);
        }
        f.status = st;
    }

    /// Independent deadline bookkeeping of reach behaviours (paper §V: t* = ‖x(0) − x*‖ / v_u
    /// from the switch): measured from x(t) here, not taken from the motion planner's flag.
    fn track_reach(
        &mut self,
        t: f64,
        x: Vector3<f64>,
        params: Option<(f64, f64)>,
        out: &MotionOutput,
    ) {
        let reach = match (params, self.motion_behaviour) {
            (Some((epsilon_m, v_u)), MotionBehaviour::Reach { target_m, .. }) => {
                Some((epsilon_m, v_u, target_m))
            }
            _ => None,
        };
        let b = self.executed;
        match (reach, self.stats.open_reach.as_mut()) {
            (Some((eps, v_u, target)), Some(ep)) if ep.behaviour == b.unwrap_or(u16::MAX) => {
                if ep.reached_s.is_none() && (x - target).norm() <= eps {
                    ep.reached_s = Some(t);
                }
                if ep.reached_s.is_none() && t - ep.start_s > ep.deadline_s + DEADLINE_TOLERANCE_S {
                    // Missed: the motion planner restarts the task from here with a new t*.
                    let mut done = *ep;
                    done.missed = true;
                    self.stats.deadline_misses += 1;
                    self.stats.reach_log.push(done);
                    let d = (x - target).norm();
                    self.stats.open_reach = Some(ReachEpisode {
                        behaviour: done.behaviour,
                        start_s: t,
                        deadline_s: out.stl_deadline_s.unwrap_or(d / v_u),
                        reached_s: None,
                        missed: false,
                    });
                }
            }
            (reach, _) => {
                if let Some(ep) = self.stats.open_reach.take() {
                    if ep.reached_s.is_some() {
                        self.stats.reaches += 1;
                    }
                    self.stats.reach_log.push(ep);
                }
                if let (Some((eps, v_u, target)), Some(bi)) = (reach, b) {
                    let d = (x - target).norm();
                    self.stats.open_reach = Some(ReachEpisode {
                        behaviour: bi,
                        start_s: t,
                        deadline_s: (d / v_u).max(1e-3),
                        reached_s: (d <= eps).then_some(t),
                        missed: false,
                    });
                }
            }
        }
    }

    /// Simulated time of the next tick (s).
    pub fn sim_time_s(&self) -> f64 {
        self.tick as f64 * TICK_S
    }

    pub fn tick(&self) -> u64 {
        self.tick
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Copy the latest telemetry snapshot into `out` (no allocation). A peek: the
    /// `qp_time_max_us` window keeps running (see [`Session::take_frame`]).
    pub fn frame(&self, out: &mut Frame) {
        *out = self.frame;
    }

    /// Copy the latest snapshot into `out` and start a new `qp_time_max_us` window: the
    /// publishing reader calls this, so each published frame carries the largest QP time of
    /// the ticks since the previous one. No allocation.
    pub fn take_frame(&mut self, out: &mut Frame) {
        *out = self.frame;
        self.qp_max_us = 0.0;
        self.frame.qp_time_max_us = self.frame.qp_time_us;
    }

    /// Enter or leave teach mode (a live command, between ticks). Entering stops the executed
    /// behaviour (the planner is paused: no switching while teaching) and makes the robot
    /// compliant; leaving stops a recording (its samples stay for
    /// [`Session::stop_recording`]) and resumes the task planner, which picks the behaviour
    /// again on its next tick (mixed in from rest). No allocation.
    pub fn set_teach_mode(&mut self, on: bool) {
        if on == self.teaching {
            return;
        }
        let t = self.sim_time_s();
        self.teaching = on;
        if on {
            if self.executed.is_some() {
                self.stats.switches += 1;
                self.stats.record_behaviour(None, t);
                self.notes.push(Notification::BehaviourSwitched {
                    t_s: t,
                    from: self.executed,
                    to: None,
                });
                self.executed = None;
                self.behaviour_started = false;
            }
        } else {
            self.recorder.stop();
            self.teach_push_until_s = 0.0;
        }
        self.fill_frame();
    }

    /// Start recording a demonstration (teach mode only), discarding an untaken one.
    pub fn start_recording(&mut self) -> Result<(), Error> {
        if !self.teaching {
            return Err(Error::Block {
                block: "teach",
                message: "recording needs teach mode".into(),
            });
        }
        if self.recorder.recording() {
            return Err(Error::Block {
                block: "teach",
                message: "already recording".into(),
            });
        }
        self.recorder.start(self.tick);
        Ok(())
    }

    /// Stop the recording and take its samples (also after leaving teach mode mid-recording).
    pub fn stop_recording(&mut self) -> Result<RecordedDemo, Error> {
        if !self.recorder.recording() && self.recorder.samples() == 0 {
            return Err(Error::Block {
                block: "teach",
                message: "no recording to stop".into(),
            });
        }
        Ok(self.recorder.take())
    }

    pub fn teach_state(&self) -> TeachState {
        TeachState {
            teach_mode: self.teaching,
            recording: self.recorder.recording(),
            samples: self.recorder.samples(),
            truncated: self.recorder.truncated(),
        }
    }

    /// The executed behaviour needs the stain's box (a cover, or a reach to the stain).
    fn runs_stain_behaviour(&self) -> bool {
        self.executed.is_some_and(|b| {
            matches!(
                self.model.scenario.controllable[usize::from(b)].kind,
                BehaviourKind::Cover { .. }
                    | BehaviourKind::Reach {
                        target: crate::scenario::ReachTarget::Stain,
                        ..
                    }
            )
        })
    }

    /// The next pending notification, oldest first.
    pub fn poll_notification(&mut self) -> Option<Notification> {
        self.notes.pop()
    }

    /// Notifications lost because nobody drained the queue.
    pub fn dropped_notifications(&self) -> u64 {
        self.notes.dropped()
    }

    pub fn scenario(&self) -> &Scenario {
        &self.model.scenario
    }

    pub fn model(&self) -> &Arc<CompiledScenario> {
        &self.model
    }

    pub fn letters(&self) -> &LetterLog {
        &self.letters
    }

    pub fn stats(&self) -> &RunStats {
        &self.stats
    }

    pub fn trace(&self) -> Option<&Trace> {
        self.trace.as_ref()
    }

    /// The static description clients receive once.
    pub fn describe(&self) -> Description {
        describe(&self.model)
    }
}

/// Slack on reach deadlines for the discrete clock and the impedance tracking lag (s).
pub const DEADLINE_TOLERANCE_S: f64 = 0.05;

/// The simulated Panda at the scenario's start, holding its object if it should.
fn start_robot(s: &Scenario) -> Result<(Robot, Option<usize>), Error> {
    let err = |e: rtlplan_robot::robot::RobotError| Error::Block {
        block: "robot",
        message: format!("{}: {e}", s.file),
    };
    let build = |world: rtlplan_robot::Scene| -> Result<Robot, Error> {
        match (s.robot.q0_rad, s.robot.tcp_start_m) {
            (Some(q0), _) => {
                Robot::new(RobotConfig::default(), world, &Vector7::from(q0)).map_err(err)
            }
            (None, Some(x)) => {
                Robot::at_tcp_position(RobotConfig::default(), world, &Vector3::from(x))
                    .map_err(err)
            }
            (None, None) => Err(Error::Spec(format!(
                "{}: no initial robot configuration",
                s.file
            ))),
        }
    };
    let mut world = s.scene.world.clone();
    let Some(name) = &s.robot.holding else {
        return Ok((build(world)?, None));
    };
    let idx = world
        .objects
        .iter()
        .position(|o| &o.name == name)
        .ok_or_else(|| {
            Error::Spec(format!(
                "{}: held object `{name}` is not in the scene",
                s.file
            ))
        })?;
    // Put the object between the fingers and close them before t = 0.
    let probe = build(world.clone())?;
    world.objects[idx].position_m = probe.tcp_position().into();
    let mut robot = build(world)?;
    robot.set_gripper(GripperCommand::Close);
    for _ in 0..3000 {
        if robot.gripper().held_object == Some(idx) {
            break;
        }
        robot.step(&Command::hold()).map_err(err)?;
    }
    if robot.gripper().held_object != Some(idx) {
        return Err(Error::Block {
            block: "robot",
            message: format!("{}: could not grasp `{name}` at the start pose", s.file),
        });
    }
    Ok((robot, Some(idx)))
}

/// Index of the executed behaviour; idle and hold execute no behaviour.
fn behaviour_index(b: PlannedBehaviour) -> Option<u16> {
    match b {
        PlannedBehaviour::Run(i) => Some(i as u16),
        PlannedBehaviour::Idle | PlannedBehaviour::Hold => None,
    }
}

/// The static description of a compiled scenario.
pub fn describe(model: &CompiledScenario) -> Description {
    let s = &model.scenario;
    let mut propositions: Vec<PropositionInfo> = s
        .uncontrollable
        .iter()
        .enumerate()
        .map(|(i, u)| PropositionInfo {
            name: u.name.clone(),
            kind: "uncontrollable",
            bit: i as u32,
            source: Some(u.source),
            behaviour: None,
            group: u.group.clone(),
        })
        .collect();
    propositions.extend(
        s.controllable
            .iter()
            .enumerate()
            .map(|(i, b)| PropositionInfo {
                name: b.name.clone(),
                kind: "controllable",
                bit: i as u32,
                source: None,
                behaviour: Some(match b.kind {
                    BehaviourKind::Track { .. } => "track",
                    BehaviourKind::Reach { .. } => "reach",
                    BehaviourKind::Cover { .. } => "cover",
                    BehaviourKind::Hold => "hold",
                }),
                group: None,
            }),
    );
    Description {
        scenario: s.name.clone(),
        description: s.description.clone(),
        formula: s.formula_text.clone(),
        propositions,
        behaviours: s.controllable.clone(),
        automaton: model.automaton_json(),
        analysis: model.analysis.clone(),
        scene: s.scene.clone(),
        safety: s.safety.clone(),
        cbf_names: s.safety.iter().map(|x| x.name().to_string()).collect(),
        events: EventKind::applicable(s),
        motion: s.motion.clone(),
        rates: RatesInfo {
            planner_hz: s.rates.planner_hz,
            motion_hz: 1000,
            controller_hz: 1000,
            sim_hz: 1000,
            trace_hz: s.rates.trace_hz,
        },
        robot: s.robot.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send<T: Send>() {}

    #[test]
    fn session_is_send() {
        assert_send::<Session>();
    }

    /// Session-1 bug: the last detected stain box outlived the stain.
    #[test]
    fn the_stain_box_is_forgotten_after_a_clear() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let mut session = Session::new(&s, 1).unwrap();
        session
            .apply(EventKind::PlaceStain {
                center_m: [0.45, -0.25],
                size_m: [0.08, 0.08],
            })
            .unwrap();
        for _ in 0..1000 {
            session.step();
        }
        assert!(
            session.stain_box_m.is_some(),
            "the camera never saw the stain"
        );
        session.apply(EventKind::ClearStain).unwrap();
        // The owed wipe may still finish on the kept box; once it is done the box goes.
        let mut ran_after_clear = false;
        for _ in 0..30_000 {
            session.step();
            ran_after_clear |= session.runs_stain_behaviour();
            if session.executed.is_some() && !session.runs_stain_behaviour() && ran_after_clear {
                break;
            }
            if session.runs_stain_behaviour() {
                assert!(session.stain_box_m.is_some(), "the box went while wiping");
            }
        }
        assert!(ran_after_clear, "the owed wipe never ran");
        assert!(
            !session.runs_stain_behaviour(),
            "still on the stain at {} s",
            session.sim_time_s()
        );
        session.step();
        assert_eq!(session.stain_box_m, None);
    }
}
