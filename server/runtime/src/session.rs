//! The session: the paper's Fig. 2 wired once, stepped one 1 ms tick at a time.
//!
//! Owns the wiring and the clock of the diagram
//!
//! ```text
//!  timeline / live commands
//!            │ EventKind
//!            ▼
//!   Environment ──σ_u──▶ TaskPlanner ──behaviour──▶ MotionPlanner ──ẋ_ref──▶ Controller + Plant
//!        ▲              (every N ticks)   ▲               │ x, world            │ q, x, gripper
//!        │                                └── σ_c ── Monitor ◀── truth ─────┘ GripperPolicy │
//!        └──────────────────── TCP, gripper/object state ─────────────────────────────────┘
//!                          every block's outputs ──▶ Telemetry (frame, notes, record)
//! ```
//!
//! Every block is a Model/Data pair in [`crate::blocks`] (the environment in [`crate::env`]):
//! the model is the shared [`CompiledScenario`], the data the block's own state, and its
//! `step` takes the block's inputs and returns its outputs. [`Session::step`] is the only
//! place that connects them, so the batch clock and the real-time server run the very same
//! diagram, one calling `step` in a loop, the other once per wall-clock millisecond. Rates:
//! task planner at the scenario's `planner_hz` (default 500 Hz, ≥ 200 Hz), motion planner,
//! controller and simulator at 1 kHz.
//!
//! Teach mode ([`Session::set_teach_mode`]) is the same diagram with the task planner paused
//! (nothing executes, the motion planner holds), the controller switched to the robot's
//! compliant mode, pushes routed to the robot as a guiding hand instead of the environment,
//! and the recorder ([`crate::teach::Recorder`]) sampling the TCP.
//!
//! A new specification for the same world ([`Session::switch_model`]) keeps every block that
//! is the world's (environment, plant, the motion planner's last command) and restarts the
//! ones that are the specification's (task planner from its initial state, monitor, record).
//!
//! Must not contain block logic (planning, QPs, dynamics, monitors, frame building): only
//! routing and the clock. `step` allocates nothing in steady state (the letter log and trace
//! grow only when letters change / at the trace rate, into reserved buffers; a replan
//! notification carries its plan as a `Vec`).

use std::sync::Arc;

use crate::TICK_S;
use crate::blocks::adversary::Adversary;
use crate::blocks::gripper::{GripperInput, GripperPolicy};
use crate::blocks::monitor::Monitor;
use crate::blocks::motion::{MotionBlock, MotionInput};
use crate::blocks::plant::{Plant, controller};
use crate::blocks::task::TaskPlanner;
use crate::blocks::telemetry::{FrameInputs, Telemetry};
use crate::compiled::CompiledScenario;
use crate::describe::Description;
pub use crate::describe::describe;
use crate::env::{EnvInput, EnvOutput, Environment};
use crate::error::Error;
use crate::event::EventKind;
use crate::frame::Frame;
use crate::notify::Notification;
use crate::record::{LetterLog, RunRecord, RunStats, Trace};
use crate::safety::BarrierScene;
use crate::scenario::{BehaviourKind, Scenario};
use crate::teach::{RecordedDemo, TeachMode, TeachState};
use crate::timeline::Timeline;

pub use crate::blocks::monitor::DEADLINE_TOLERANCE_S;
pub use crate::blocks::telemetry::NOTIFICATION_CAPACITY;

/// One closed-loop run of a scenario. `Send`: host it on a dedicated thread.
pub struct Session {
    model: Arc<CompiledScenario>,
    seed: u64,
    tick: u64,
    // The blocks.
    env: Environment,
    task: TaskPlanner,
    motion: MotionBlock,
    monitor: Monitor,
    gripper: GripperPolicy,
    plant: Plant,
    teach: TeachMode,
    telemetry: Telemetry,
    // The wires the loop closes over (as of the last tick).
    env_out: EnvOutput,
    sigma_u: u64,
    sigma_c: u64,
    // Timed inputs.
    schedule: Timeline,
    next_event: usize,
    /// The live adversary ([`Timeline::adversary`]) and whether it moves before this tick
    /// (at the start, then after each planner tick).
    adversary: Option<Adversary>,
    adversary_due: bool,
}

/// What [`Session::switch_model`] takes: the new model and the blocks it restarts, built off
/// the real-time thread ([`Session::prepare_switch`]) so that the switch itself allocates
/// nothing; after the switch, the parts it replaced.
pub struct Switch {
    model: Arc<CompiledScenario>,
    /// A new environment for other uncontrollable propositions (the world's state moves
    /// into it at the switch); `None` keeps the running one.
    env: Option<Environment>,
    task: TaskPlanner,
    barriers: BarrierScene,
    telemetry: Telemetry,
    /// A new seed for the environment's random stream (a load with another seed), or keep.
    seed: Option<u64>,
    /// Leave teach mode at the switch (a teach bind: the taught motion runs from here).
    leave_teach: bool,
}

/// Whether `b` runs in `a`'s world: the same scene, robot and environment models, so the
/// robot, the objects and the environment's state (stains, towel, pan, the person, pushes)
/// carry over. The formula, the propositions, behaviours, safety sets, motion parameters
/// and rates may differ.
pub fn same_world(a: &CompiledScenario, b: &CompiledScenario) -> bool {
    let (a, b) = (&a.scenario, &b.scenario);
    a.scene == b.scene && a.robot == b.robot && a.environment == b.environment
}

/// Whether `b` reads the world through the same uncontrollable propositions as `a` (names,
/// sources, groups, in order): then σ_u keeps its bits across a switch.
fn same_sensors(a: &Scenario, b: &Scenario) -> bool {
    a.uncontrollable.len() == b.uncontrollable.len()
        && a.uncontrollable
            .iter()
            .zip(&b.uncontrollable)
            .all(|(x, y)| x.name == y.name && x.source == y.source && x.group == y.group)
}

impl Switch {
    /// A switch from a session running `current` to `model`; refused when `model` does not
    /// run in that world ([`same_world`]).
    pub fn new(current: &CompiledScenario, model: Arc<CompiledScenario>) -> Result<Switch, Error> {
        if !same_world(current, &model) {
            return Err(Error::Block {
                block: "session",
                message: format!(
                    "{}: another scene, robot or environment than the running session's; start a new session",
                    model.scenario.file
                ),
            });
        }
        let env = (!same_sensors(&current.scenario, &model.scenario))
            .then(|| Environment::new(&model.scenario, 0));
        Ok(Switch {
            env,
            task: TaskPlanner::new(&model),
            barriers: BarrierScene::new(&model.safety),
            telemetry: Telemetry::new(&model.safety, model.scenario.rates.trace_every_ticks()),
            model,
            seed: None,
            leave_teach: false,
        })
    }

    /// Run on with `seed`: the environment draws from its stream from the switch on (the
    /// world's state carries over as on any switch).
    pub fn with_seed(mut self, seed: u64) -> Switch {
        self.seed = Some(seed);
        self
    }

    /// Leave teach mode at the switch (a teach bind): a recording stops, the planner resumes
    /// from the new automaton's initial state.
    pub fn leaving_teach_mode(mut self) -> Switch {
        self.leave_teach = true;
        self
    }

    /// The model this switch runs (before the switch) or replaced (after it).
    pub fn model(&self) -> &Arc<CompiledScenario> {
        &self.model
    }
}

impl Session {
    /// Compile the scenario and start a run at t = 0. Deterministic for (scenario, seed).
    pub fn new(scenario: &Scenario, seed: u64) -> Result<Session, Error> {
        Session::with_model(CompiledScenario::new(scenario)?, seed)
    }

    /// Start a run of an already compiled scenario (batch runs share one model).
    pub fn with_model(model: Arc<CompiledScenario>, seed: u64) -> Result<Session, Error> {
        let s = &model.scenario;
        let mut session = Session {
            seed,
            tick: 0,
            env: Environment::new(s, seed),
            task: TaskPlanner::new(&model),
            motion: MotionBlock::new(&model),
            monitor: Monitor::default(),
            gripper: GripperPolicy::default(),
            plant: Plant::start(s)?,
            teach: TeachMode::default(),
            telemetry: Telemetry::new(&model.safety, s.rates.trace_every_ticks()),
            env_out: EnvOutput::default(),
            sigma_u: 0,
            sigma_c: 0,
            schedule: Timeline::default(),
            next_event: 0,
            adversary: None,
            adversary_due: false,
            model,
        };
        session.fill_frame();
        Ok(session)
    }

    /// Apply these events at their simulated times, in addition to live commands; with
    /// [`Timeline::adversary`], the environment also plays the counter-strategy live from
    /// now on (when the specification has one).
    pub fn schedule(&mut self, timeline: Timeline) {
        self.adversary = if timeline.adversary {
            Adversary::new(&self.model)
        } else {
            None
        };
        self.adversary_due = self.adversary.is_some();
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
        self.telemetry.enable_trace(expected_s);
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
            let applied = self.plant.push(force_n, duration_s);
            if self.teach.on {
                // A guiding hand, not an event of the task: straight to the robot, not
                // recorded, never strong enough to knock the object out (the environment is
                // not told).
                if applied {
                    self.teach.push_n = force_n;
                    self.teach.push_until_s = t + duration_s;
                }
                return;
            }
            if !applied {
                return;
            }
        }
        if self.env.apply(t, &event, n) {
            self.telemetry.event(t, event);
        }
    }

    /// The timeline's events due at `t` (within half a tick).
    fn apply_due_events(&mut self, t: f64) {
        while let Some(te) = self.schedule.events.get(self.next_event) {
            if te.at_s > t + 0.5 * TICK_S {
                break;
            }
            let ev = te.event;
            self.next_event += 1;
            self.apply_now(ev);
        }
    }

    /// The live adversary, if one plays ([`Session::schedule`]).
    pub fn adversary(&self) -> Option<&Adversary> {
        self.adversary.as_ref()
    }

    /// The adversary's move for the next planner tick: set / clear the propositions its
    /// strategy picks (recorded like any event).
    fn adversary_moves(&mut self) {
        let Some(mut a) = self.adversary.take() else {
            return;
        };
        let model = Arc::clone(&self.model);
        a.play(&model, self.sigma_u, |ev| self.apply_now(ev));
        self.adversary = Some(a);
        self.adversary_due = false;
    }

    /// One 1 ms tick of the whole diagram.
    pub fn step(&mut self) {
        let t = self.sim_time_s();
        self.apply_due_events(t);
        if self.adversary_due {
            self.adversary_moves();
        }
        let model = &*self.model;
        let s = &model.scenario;
        let plant = *self.plant.output();

        // Environment → σ_u.
        self.env_out = self.env.step(
            t,
            TICK_S,
            &EnvInput {
                tcp_m: plant.tcp_m,
                holding_object: plant.holding_object,
            },
        );
        let before = std::mem::replace(&mut self.sigma_u, self.env_out.sigma_u);
        let tm = &mut self.telemetry;
        tm.sigma_u(t, before, self.sigma_u, s.uncontrollable.len());

        // Task planner, at its own rate: [σ_u, σ_c] → the executed behaviour.
        if let Some(out) = self.task.step(model, self.tick, self.sigma_u, self.sigma_c) {
            tm.task(t, self.sigma_u, &out, self.task.state().plan());
            if out.switched_from.is_some() {
                self.gripper.switched();
            }
            if let Some(a) = &mut self.adversary {
                a.observe(model, self.sigma_u, self.sigma_c);
                self.adversary_due = true;
            }
        }
        let executed = self.task.executed();

        // Motion planner: behaviour + measured x + world → ẋ_ref and the behaviour's truth.
        let m = self.motion.step(
            model,
            &MotionInput {
                t_s: t,
                executed,
                x_m: plant.tcp_m,
                stain_detected_m: self.env.stain.as_ref().and_then(|st| st.detected()),
                object_m: self.plant.object_m(),
                tool_lift_m: self.plant.tool_lift_m(),
                hand_m: self.env.hand_m(),
            },
        );
        tm.motion(t, executed, &m);

        // Monitor → σ_c (and the reach deadlines, measured from x).
        let mon = self.monitor.step(
            s,
            t,
            executed,
            m.behaviour,
            &m.out,
            plant.tcp_m,
            plant.pushing,
        );
        self.sigma_c = mon.sigma_c;
        tm.reach(mon.closed);

        // Gripper policy, controller and plant.
        let kind = executed.map(|b| &s.controllable[usize::from(b)].kind);
        let grip = self.gripper.step(&GripperInput {
            action: match kind {
                Some(BehaviourKind::Reach { gripper, .. }) => Some(*gripper),
                _ => None,
            },
            truth: m.out.truth,
            gripper: *self.plant.robot().gripper(),
            holding_object: plant.holding_object,
            release: self.env_out.release_object,
        });
        let teach_tool = self.teach.tool.filter(|_| self.teach.on);
        if let Some(q) = teach_tool {
            self.motion.commanded_orientation(q);
        }
        let cmd = controller(m.out.xdot_ref_mps, self.teach.on, teach_tool.is_some());
        let plant = self
            .plant
            .step(&cmd, grip, teach_tool.as_ref().unwrap_or(&m.orientation));
        tm.non_finite(plant.non_finite);
        let t_next = (self.tick + 1) as f64 * TICK_S;
        tm.stats.safety.step(
            &model.safety,
            t_next,
            plant.tcp_m,
            self.env.hand_m(),
            plant.pushing,
        );
        let in_window = tm.stats.safety.in_window;
        tm.stats
            .penetration
            .step(t_next, in_window, self.plant.robot().sim().contact());
        self.teach
            .sample(self.tick, t + TICK_S, plant.tcp_m, self.plant.robot());

        // Telemetry.
        self.tick += 1;
        self.publish(true);
    }

    fn fill_frame(&mut self) {
        self.publish(false);
    }

    /// The frame from every block's state: at the end of a tick (with its trace row), or
    /// after a change between ticks.
    fn publish(&mut self, end_of_tick: bool) {
        let v = FrameInputs {
            tick: self.tick,
            safety: &self.model.safety,
            plant: &self.plant,
            motion: &self.motion.last().out,
            executed: self.task.executed(),
            automaton_state: self.task.state().state(),
            sigma_u: self.sigma_u,
            sigma_c: self.sigma_c,
            env_out: &self.env_out,
            env: &self.env,
            teach: &self.teach,
        };
        if end_of_tick {
            self.telemetry.end_tick(&v);
        } else {
            self.telemetry.fill_frame(&v);
        }
    }

    /// Build what a switch to `model` needs, off the real-time thread ([`Switch::new`]).
    pub fn prepare_switch(&self, model: Arc<CompiledScenario>) -> Result<Switch, Error> {
        Switch::new(&self.model, model)
    }

    /// Run `switch`'s specification from the next tick on, in the same world: the robot,
    /// its object, the environment's state (stains, the person, pushes, `user` propositions
    /// by name; σ_u itself when the propositions are the same), teach mode (unless the switch
    /// leaves it: [`Switch::leaving_teach_mode`]) and the clock carry on; with
    /// [`Switch::with_seed`] the environment draws from the new seed's stream; the task
    /// planner starts from the automaton's initial state on the current σ_u (on the next
    /// tick), the executed behaviour stops and the next one mixes in from the motion planner's
    /// last command, as on any switch; the record (letters, statistics, trace) starts afresh,
    /// notifications carry on. Swaps in place, so nothing is allocated or freed here:
    /// afterwards `switch` holds what it replaced (drop it off the real-time thread).
    pub fn switch_model(&mut self, switch: &mut Switch) {
        if let Some(b) = self.task.executed() {
            let t = self.sim_time_s();
            self.telemetry.switched(t, Some(b), None);
        }
        std::mem::swap(&mut self.telemetry.notes, &mut switch.telemetry.notes);
        std::mem::swap(&mut self.telemetry, &mut switch.telemetry);
        std::mem::swap(&mut self.task, &mut switch.task);
        std::mem::swap(&mut self.model, &mut switch.model);
        if let Some(env) = &mut switch.env {
            // Other propositions over the same world: its state moves into the new
            // environment; σ_u is read in the new layout from the next tick on.
            env.take_world_from(&mut self.env, &switch.model.scenario, &self.model.scenario);
            std::mem::swap(&mut self.env, env);
            self.sigma_u = 0;
            self.env_out.sigma_u = 0;
        }
        if let Some(seed) = switch.seed.as_mut() {
            self.env.reseed(*seed);
            std::mem::swap(&mut self.seed, seed);
        }
        if switch.leave_teach {
            self.teach.leave();
        }
        self.task.restart_at(self.tick, self.teach.on);
        // The adversary played the old specification's strategy.
        self.adversary = None;
        self.adversary_due = false;
        self.motion.rebind(&mut switch.barriers);
        self.monitor = Monitor::default();
        self.gripper = GripperPolicy::default();
        self.sigma_c = 0;
        self.fill_frame();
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
        *out = self.telemetry.frame;
    }

    /// Copy the latest snapshot into `out` and start a new `qp_time_max_us` window: the
    /// publishing reader calls this, so each published frame carries the largest QP time of
    /// the ticks since the previous one. No allocation.
    pub fn take_frame(&mut self, out: &mut Frame) {
        self.telemetry.take_frame(out);
    }

    /// Enter or leave teach mode (a live command, between ticks). Entering stops the executed
    /// behaviour (the planner is paused: no switching while teaching) and makes the robot
    /// compliant; leaving stops a recording (its samples stay for
    /// [`Session::stop_recording`]) and resumes the task planner, which picks the behaviour
    /// again on its next tick (mixed in from rest). No allocation.
    pub fn set_teach_mode(&mut self, on: bool) {
        if on == self.teach.on {
            return;
        }
        self.teach.on = on;
        if let Some(b) = self.task.set_paused(on) {
            let t = self.sim_time_s();
            self.telemetry.switched(t, Some(b), None);
            self.gripper.switched();
        }
        if !on {
            self.teach.leave();
        }
        self.fill_frame();
    }

    /// Set the tool orientation teach mode holds: tilted from tool down by `tilt_deg` (about
    /// base x, then base y, degrees; [`crate::teach::tool_tilt`]). The orientation DS turns
    /// the tool there and holds it while the position stays compliant, so recordings carry
    /// the orientation. Teach mode only (leaving it frees the orientation again). No
    /// allocation on success.
    pub fn set_teach_tool_tilt(&mut self, tilt_deg: [f64; 2]) -> Result<(), Error> {
        if !self.teach.on {
            return Err(Error::Block {
                block: "teach",
                message: "a tool tilt needs teach mode".into(),
            });
        }
        let q = crate::teach::tool_tilt(tilt_deg).map_err(|message| Error::Block {
            block: "teach",
            message,
        })?;
        self.teach.tool = Some(q);
        Ok(())
    }

    /// Start recording a demonstration (teach mode only), discarding an untaken one.
    pub fn start_recording(&mut self) -> Result<(), Error> {
        if !self.teach.on {
            return Err(Error::Block {
                block: "teach",
                message: "recording needs teach mode".into(),
            });
        }
        if self.teach.recorder.recording() {
            return Err(Error::Block {
                block: "teach",
                message: "already recording".into(),
            });
        }
        self.teach.recorder.start(self.tick);
        Ok(())
    }

    /// Stop the recording and take its samples (also after leaving teach mode mid-recording).
    pub fn stop_recording(&mut self) -> Result<RecordedDemo, Error> {
        let r = &mut self.teach.recorder;
        if !r.recording() && r.samples() == 0 {
            return Err(Error::Block {
                block: "teach",
                message: "no recording to stop".into(),
            });
        }
        Ok(r.take())
    }

    pub fn teach_state(&self) -> TeachState {
        self.teach.state()
    }

    /// The next pending notification, oldest first.
    pub fn poll_notification(&mut self) -> Option<Notification> {
        self.telemetry.notes.pop()
    }

    /// Notifications lost because nobody drained the queue.
    pub fn dropped_notifications(&self) -> u64 {
        self.telemetry.notes.dropped()
    }

    pub fn scenario(&self) -> &Scenario {
        &self.model.scenario
    }

    pub fn model(&self) -> &Arc<CompiledScenario> {
        &self.model
    }

    pub fn letters(&self) -> &LetterLog {
        &self.telemetry.letters
    }

    /// The executed behaviour's proposition is not yet true in the last *recorded* letter (a
    /// reach on its way, a motion in transit to its tube, a coverage still wiping): the robot
    /// is mid-action. The letter log, which the verifier's lasso is built from, lags the
    /// monitor by one planner tick, so this reads the log, not the monitor's σ_c.
    pub fn behaviour_pending(&self) -> bool {
        let Some(b) = self.task.executed() else {
            return false;
        };
        let bit = self.model().scenario.uncontrollable.len() + usize::from(b);
        self.telemetry
            .letters
            .runs()
            .last()
            .is_none_or(|&(letter, _)| letter >> bit & 1 == 0)
    }

    pub fn stats(&self) -> &RunStats {
        &self.telemetry.stats
    }

    pub fn trace(&self) -> Option<&Trace> {
        self.telemetry.trace.as_ref()
    }

    /// What the run leaves for its verifier ([`crate::verify::summarize`]).
    pub fn record(&self) -> RunRecord<'_> {
        RunRecord {
            model: &self.model,
            seed: self.seed,
            sim_time_s: self.sim_time_s(),
            letters: &self.telemetry.letters,
            stats: &self.telemetry.stats,
            open_reach: self.monitor.open_reach(),
        }
    }

    /// The static description clients receive once.
    pub fn describe(&self) -> Description {
        describe(&self.model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::motion::runs_stain_behaviour;

    impl Session {
        fn runs_stain_behaviour(&self) -> bool {
            runs_stain_behaviour(&self.model, self.task.executed())
        }
    }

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
            session.motion.stain_box_m().is_some(),
            "the camera never saw the stain"
        );
        session.apply(EventKind::ClearStain).unwrap();
        // A stain behaviour still running works on the kept box; once another behaviour runs
        // the box goes. (With the responses owed only while their trigger holds, the wipe of
        // a cleared stain is no longer owed, so it need not run at all after the clear.)
        let mut off_stain = false;
        for _ in 0..30_000 {
            session.step();
            if session.runs_stain_behaviour() {
                assert!(
                    session.motion.stain_box_m().is_some(),
                    "the box went while wiping"
                );
            } else if session.task.executed().is_some() {
                off_stain = true;
                break;
            }
        }
        assert!(
            off_stain,
            "still on the stain at {} s",
            session.sim_time_s()
        );
        session.step();
        assert_eq!(session.motion.stain_box_m(), None);
    }
}
