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
//! Must not contain block logic (planning, QPs, dynamics): only routing, the clock, telemetry,
//! notifications and the records the verifier needs. `step` allocates nothing in steady state
//! (the letter log and trace grow only when letters change / at the trace rate, into reserved
//! buffers; a replan notification carries its plan as a `Vec`).

use std::sync::Arc;

use rtlplan_planner::{Behaviour as PlannedBehaviour, PlannerState, Status};

use crate::TICK_S;
use crate::compiled::CompiledScenario;
use crate::describe::{Description, PropositionInfo, RatesInfo};
use crate::env::{EnvInput, EnvOutput, Environment};
use crate::error::Error;
use crate::event::EventKind;
use crate::frame::{Frame, status};
use crate::notify::{Notification, NotificationQueue};
use crate::record::{LetterLog, RunStats, Trace, TraceRow};
use crate::scenario::{BehaviourKind, Scenario};
use crate::timeline::Timeline;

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
    // Signals between blocks (the diagram's wires), as of the last tick.
    env_out: EnvOutput,
    sigma_u: u64,
    sigma_c: u64,
    planned: PlannedBehaviour,
    executed: Option<u16>,
    tcp_m: [f64; 3],
    holding_object: bool,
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
        let holding_object = s.scene.object.as_ref().is_some_and(|o| o.held);
        let mut session = Session {
            planner_every: s.rates.planner_every_ticks(),
            trace_every: s.rates.trace_every_ticks(),
            seed,
            tick: 0,
            env,
            planner,
            env_out: EnvOutput::default(),
            sigma_u: 0,
            sigma_c: 0,
            planned: PlannedBehaviour::Hold,
            executed: None,
            tcp_m: [0.0; 3],
            holding_object,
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

    /// A live command, applied before the next tick. Invalid parameters are refused with the
    /// reason; events that do not apply to this scenario (a stain without a board) are
    /// accepted and ignored, with a notification.
    pub fn apply(&mut self, event: EventKind) -> Result<(), Error> {
        event.validate().map_err(|m| Error::Block {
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

        // Task planner, at its own rate, reads [σ_c, σ_u].
        let mut replanned = false;
        if self.tick.is_multiple_of(self.planner_every) {
            let (u, c) = self.model.letter(self.sigma_u, self.sigma_c);
            let out = self.planner.step(&self.model.planner, u, c);
            self.letters
                .push(self.model.oracle_letter(self.sigma_u, self.sigma_c));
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
            }
        }

        // Motion planner, controller and robot: wired as their crates land.
        self.sigma_c = 0;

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
        f.behaviour = self.executed.map_or(-1, i32::from);
        f.automaton_state = self.planner.state();
        f.sigma_u = self.sigma_u;
        f.sigma_c = self.sigma_c;
        f.external_force_n = self.env_out.force_n;
        let mut st = 0;
        if self.stats.in_deadlock {
            st |= status::DEADLOCK;
        }
        if self.env_out.force_n != [0.0; 3] {
            st |= status::PUSHING;
        }
        if self.env_out.person_present {
            st |= status::PERSON_PRESENT;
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

    /// Copy the latest telemetry snapshot into `out` (no allocation).
    pub fn frame(&self, out: &mut Frame) {
        *out = self.frame;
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
        motion: s.motion.clone(),
        rates: RatesInfo {
            planner_hz: s.rates.planner_hz,
            motion_hz: 1000,
            controller_hz: 1000,
            sim_hz: 1000,
            trace_hz: s.rates.trace_hz,
        },
        q0_rad: s.robot.q0_rad,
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
}
