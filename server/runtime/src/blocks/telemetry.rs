//! The telemetry block: every block's outputs → the frame, the notifications and the record.
//!
//! Owns the host-facing outputs of a run: the fixed-size [`Frame`] (rebuilt at the end of each
//! tick), the [`NotificationQueue`], and what the verifier reads later: the planner-rate letter
//! log ([`LetterLog`]), the run statistics ([`RunStats`], with the safety margins' record) and
//! the optional trace. Its inputs are the other blocks' outputs, one method per block. Must
//! not feed anything back into the loop. Allocation-free per tick except where a record grows
//! into its reserved buffers (a letter change, a trace row, a replan notification's plan).

use rtlplan_motion::{Events, StepOutput as MotionOutput};
use rtlplan_planner::Status;
use rtlplan_robot::GripperCommand;
use rtlplan_robot::gripper::ObjectPhase;

use crate::TICK_S;
use crate::env::{EnvOutput, Environment};
use crate::event::EventKind;
use crate::frame::{Frame, status};
use crate::notify::{Notification, NotificationQueue};
use crate::record::{LetterLog, ReachEpisode, RunStats, Trace, TraceRow};
use crate::safety::{SafetyModel, per_set_cbf};
use crate::teach::TeachMode;

use super::motion::MotionTick;
use super::plant::Plant;
use super::task::TaskOutput;

/// Notifications kept when the host does not drain them.
pub const NOTIFICATION_CAPACITY: usize = 1024;

/// Data of the telemetry block.
#[derive(Debug)]
pub struct Telemetry {
    pub frame: Frame,
    pub notes: NotificationQueue,
    pub letters: LetterLog,
    pub stats: RunStats,
    pub trace: Option<Trace>,
    trace_every_ticks: u64,
    /// Largest QP time since the last `take_frame` (µs).
    qp_max_us: f64,
    replanned: bool,
    /// The last planner tick's behaviour is off the shown plan (`StepOutput::off_plan`).
    off_plan: bool,
}

/// What the frame shows of the blocks at the end of a tick.
pub struct FrameInputs<'a> {
    pub tick: u64,
    pub safety: &'a SafetyModel,
    pub plant: &'a Plant,
    pub motion: &'a MotionOutput,
    pub executed: Option<u16>,
    pub automaton_state: u32,
    pub sigma_u: u64,
    pub sigma_c: u64,
    pub env_out: &'a EnvOutput,
    pub env: &'a Environment,
    pub teach: &'a TeachMode,
}

impl Telemetry {
    pub fn new(safety: &SafetyModel, trace_every_ticks: u64) -> Telemetry {
        Telemetry {
            frame: Frame::default(),
            notes: NotificationQueue::new(NOTIFICATION_CAPACITY),
            letters: LetterLog::new(),
            stats: RunStats::new(safety),
            trace: None,
            trace_every_ticks,
            qp_max_us: 0.0,
            replanned: false,
            off_plan: false,
        }
    }

    /// Reserve a trace for `expected_s` of simulated time.
    pub fn enable_trace(&mut self, expected_s: f64) {
        let rows = (expected_s.max(0.0) * 1000.0 / self.trace_every_ticks as f64) as usize + 16;
        self.trace = Some(Trace::with_capacity(rows));
    }

    /// An event the environment accepted at `t_s`.
    pub fn event(&mut self, t_s: f64, event: EventKind) {
        self.stats.events += 1;
        self.stats.record_event(t_s, event);
        self.notes.push(Notification::Event { t_s, event });
    }

    /// The environment's σ_u, `before` the tick and `now` (`n` uncontrollables).
    pub fn sigma_u(&mut self, t_s: f64, before: u64, now: u64, n: usize) {
        let changed = before ^ now;
        if changed == 0 {
            return;
        }
        for i in 0..n {
            if changed >> i & 1 == 1 {
                self.notes.push(Notification::PropositionChanged {
                    t_s,
                    prop: i as u16,
                    value: now >> i & 1 == 1,
                });
            }
        }
    }

    /// A planner tick at `t_s` under `sigma_u`; `plan` is the planner's plan after it.
    pub fn task(
        &mut self,
        t_s: f64,
        sigma_u: u64,
        out: &TaskOutput,
        plan: Option<rtlplan_planner::PlanView<'_>>,
    ) {
        let p = &out.planner;
        self.letters.push(out.oracle_letter, p.state);
        match p.status {
            Status::Replanned => {
                self.replanned = true;
                self.stats.replans += 1;
                if let Some(plan) = plan {
                    self.notes.push(Notification::PlanChanged {
                        t_s,
                        state: p.state,
                        prefix: plan.prefix.to_vec(),
                        cycle: plan.cycle.to_vec(),
                        behaviour: out.executed,
                        strategy_walk: plan.strategy_walk,
                    });
                }
            }
            Status::Deadlock => {
                if !self.stats.in_deadlock {
                    self.stats.deadlocks += 1;
                    self.notes.push(Notification::Deadlock {
                        t_s,
                        state: p.state,
                        sigma_u,
                    });
                }
            }
            Status::Violation => self.stats.planner_violations += 1,
            Status::Following => {}
        }
        self.stats.in_deadlock = p.status == Status::Deadlock;
        self.off_plan = p.off_plan;
        self.stats.planner_ticks += 1;
        if !p.guaranteed {
            self.stats.planner_ticks_outside_guarantees += 1;
        }
        if let Some(from) = out.switched_from {
            self.switched(t_s, from, out.executed);
        }
    }

    /// The executed behaviour changed at `t_s`.
    pub fn switched(&mut self, t_s: f64, from: Option<u16>, to: Option<u16>) {
        self.stats.switches += 1;
        self.stats.record_behaviour(to, t_s);
        self.notes
            .push(Notification::BehaviourSwitched { t_s, from, to });
    }

    /// A motion tick at `t_s` for the executed behaviour.
    pub fn motion(&mut self, t_s: f64, executed: Option<u16>, m: &MotionTick) {
        let out = &m.out;
        if m.failed {
            self.stats.qp_failures += 1;
        }
        self.qp_max_us = self.qp_max_us.max(out.qp.solve_time_s * 1e6);
        if out.events.contains(Events::QP_FALLBACK) {
            self.stats.qp_failures += 1;
            self.notes.push(Notification::QpFailure { t_s });
        }
        if out.events.contains(Events::DEADLINE_MISSED) {
            self.stats.motion_deadline_misses += 1;
            if let Some(b) = executed {
                self.notes.push(Notification::DeadlineMissed {
                    t_s,
                    behaviour: b,
                    deadline_s: out.stl_deadline_s.unwrap_or(0.0),
                });
            }
        }
    }

    /// A reach episode the monitor closed.
    pub fn reach(&mut self, closed: Option<ReachEpisode>) {
        let Some(ep) = closed else { return };
        if ep.missed {
            self.stats.deadline_misses += 1;
        } else if ep.reached_s.is_some() {
            self.stats.reaches += 1;
        }
        self.stats.reach_log.push(ep);
    }

    /// The plant's step went non-finite.
    pub fn non_finite(&mut self, yes: bool) {
        self.stats.non_finite |= yes;
    }

    /// End of a tick: publish the frame, record the trace row.
    pub fn end_tick(&mut self, v: &FrameInputs<'_>) {
        self.fill_frame(v);
        if std::mem::take(&mut self.replanned) {
            self.frame.status |= status::REPLANNED;
        }
        if let Some(tr) = &mut self.trace
            && (v.tick - 1).is_multiple_of(self.trace_every_ticks)
        {
            tr.push(TraceRow::from_frame(&self.frame));
        }
    }

    /// Hand the frame to a publishing reader and start a new `qp_time_max_us` window.
    pub fn take_frame(&mut self, out: &mut Frame) {
        *out = self.frame;
        self.qp_max_us = 0.0;
        self.frame.qp_time_max_us = self.frame.qp_time_us;
    }

    /// Rebuild the frame from the blocks' state. No allocation.
    pub fn fill_frame(&mut self, v: &FrameInputs<'_>) {
        let f = &mut self.frame;
        let robot = v.plant.robot();
        f.tick = v.tick;
        f.sim_time_s = v.tick as f64 * TICK_S;
        f.tcp_pos_m = v.plant.output().tcp_m;
        let q = robot.q();
        let dq = robot.v();
        let tau = robot.sim().applied_torque_nm();
        for j in 0..7 {
            f.q_rad[j] = q[j];
            f.dq_rad_s[j] = dq[j];
            f.tau_nm[j] = tau[j];
        }
        let o = robot.tcp_orientation();
        f.tcp_quat = [o.w, o.i, o.j, o.k];
        let d = robot.controller().desired_orientation();
        f.tcp_quat_desired = [d.w, d.i, d.j, d.k];
        f.tcp_vel_mps = robot.tcp_velocity().into();
        let out = v.motion;
        f.xdot_ref_mps = out.xdot_ref_mps.into();
        f.target_m = out.target_m.into();
        f.clf = out.clf_v;
        f.cbf_min = if out.n_safety > 0 {
            out.min_safety_barrier()
        } else {
            0.0
        };
        f.stl_barrier = out.stl_barrier.unwrap_or(0.0);
        f.cbf_count = per_set_cbf(v.safety.layout(), out.safety(), &mut f.cbf);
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
        let g = robot.gripper();
        f.gripper_width_m = g.width_m;
        if let Some(obj) = v.plant.object_index().and_then(|i| robot.objects().get(i)) {
            f.object_state = match obj.phase {
                ObjectPhase::Held => crate::frame::object::HELD,
                ObjectPhase::Falling => crate::frame::object::FALLING,
                ObjectPhase::Resting => crate::frame::object::RESTING,
            };
            f.object_pos_m = obj.position_m.into();
        }
        f.behaviour = v.executed.map_or(-1, i32::from);
        f.automaton_state = v.automaton_state;
        f.sigma_u = v.sigma_u;
        f.sigma_c = v.sigma_c;
        f.external_force_n = v.env_out.force_n;
        let c = robot.sim().contact();
        f.contact_force_n = c.force_n;
        f.contact_tool_normal_n = c.tool_normal_force_n;
        f.contact_penetration_m = c.penetration_m;
        let mut st = 0;
        if v.teach.on {
            st |= status::TEACH;
            if f.sim_time_s < v.teach.push_until_s {
                f.external_force_n = v.teach.push_n;
                st |= status::PUSHING;
            }
        }
        if v.teach.recorder.recording() {
            st |= status::RECORDING;
        }
        f.teach_samples = v.teach.recorder.samples() as u32;
        let s = &self.stats;
        if s.in_deadlock {
            st |= status::DEADLOCK;
        }
        if self.off_plan {
            st |= status::OFF_PLAN;
        }
        if v.env_out.force_n != [0.0; 3] {
            st |= status::PUSHING;
        }
        if v.env_out.person_present {
            st |= status::PERSON_PRESENT;
        }
        if out.beta < 1.0 {
            st |= status::MIXING;
        }
        if out.events.contains(Events::QP_FALLBACK) {
            st |= status::QP_FALLBACK;
        }
        if s.deadline_misses > 0 {
            st |= status::DEADLINE_MISSED;
        }
        if s.non_finite {
            st |= status::NON_FINITE;
        }
        if s.safety.unsafe_now() {
            st |= status::UNSAFE;
        }
        if g.command == GripperCommand::Close {
            st |= status::GRIPPER_CLOSED;
        }
        if let Some(s) = &v.env.stain {
            f.stain_present = s.present().is_some();
            f.stain_detected = s.detected().is_some();
            let b = s.detected().or(s.present()).unwrap_or([0.0; 4]);
            f.stain_box_m = b;
            f.stain_covered = s.covered_fraction();
        }
        if let Some(p) = &v.env.pan {
            f.env_value = p.temp_c();
        } else if let Some(t) = &v.env.towel {
            f.env_value = t.remaining_s(f.sim_time_s);
        }
        f.status = st;
    }
}
