//! The task planner block: Algorithm 1 at the scenario's planner rate, in measured mode (the
//! measurement-lag strategy decides where Algorithm 1 would leave the guarantee, issue 12).
//!
//! Owns the planner's run state ([`rtlplan_planner::PlannerState`], the Data of the compiled
//! [`rtlplan_planner::PlannerModel`]), the planner clock (every `planner_every` ticks) and the
//! executed behaviour it yields. Reads [σ_u, σ_c] in the runtime's bit layout and translates
//! them to automaton letters through the compiled scenario. Must not record, notify or touch
//! the motion side: its output says what happened, [`super::telemetry`] records it.

use rtlplan_planner::{PlannedBehaviour, PlannerState, StepOutput};

use crate::compiled::CompiledScenario;

/// What one planner tick produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskOutput {
    /// The planner's own output (state, status, whether the plan is the strategy's).
    pub planner: StepOutput,
    /// The oracle letter of this tick (bit i = `ap_names[i]`).
    pub oracle_letter: u64,
    /// The executed behaviour changed from this one (`Some(previous)`), else `None`.
    pub switched_from: Option<Option<u16>>,
    /// The behaviour executed from now on (None = hold / idle).
    pub executed: Option<u16>,
}

/// Data of the task planner block.
#[derive(Debug)]
pub struct TaskPlanner {
    state: PlannerState,
    every_ticks: u64,
    /// The planner runs on ticks `origin + k · every_ticks`.
    origin_tick: u64,
    executed: Option<u16>,
    paused: bool,
}

impl TaskPlanner {
    pub fn new(model: &CompiledScenario) -> TaskPlanner {
        // Sessions read measured σ_c one planner tick after the command (at the earliest):
        // the planner follows the measurement-lag strategy and reports its guarantee.
        let mut state = PlannerState::new(&model.planner);
        state.set_measured(true);
        TaskPlanner {
            state,
            every_ticks: model.scenario.rates.planner_every_ticks(),
            origin_tick: 0,
            executed: None,
            paused: false,
        }
    }

    /// One simulation tick: on the planner's grid (and not paused), run Algorithm 1 on the
    /// letter [σ_u, σ_c]; otherwise nothing happens (`None`). No allocation.
    pub fn step(
        &mut self,
        model: &CompiledScenario,
        tick: u64,
        sigma_u: u64,
        sigma_c: u64,
    ) -> Option<TaskOutput> {
        if self.paused
            || !tick
                .wrapping_sub(self.origin_tick)
                .is_multiple_of(self.every_ticks)
        {
            return None;
        }
        let (u, c) = model.letter(sigma_u, sigma_c);
        let out = self.state.step(&model.planner, u, c);
        let next = behaviour_index(out.behaviour);
        let switched_from = (next != self.executed).then_some(self.executed);
        self.executed = next;
        Some(TaskOutput {
            planner: out,
            oracle_letter: model.oracle_letter(sigma_u, sigma_c),
            switched_from,
            executed: next,
        })
    }

    /// Pause (teach mode: nothing executes) or resume. Pausing stops the executed behaviour
    /// and returns it if there was one; resuming lets the next planner tick pick again.
    pub fn set_paused(&mut self, paused: bool) -> Option<u16> {
        self.paused = paused;
        if paused { self.executed.take() } else { None }
    }

    /// A planner that takes over a running session at `tick`: its first planner tick is
    /// `tick`, and it starts paused when the session teaches.
    pub fn restart_at(&mut self, tick: u64, paused: bool) {
        self.origin_tick = tick;
        self.paused = paused;
    }

    /// The executed behaviour (index into the scenario's controllables; None = hold / idle).
    pub fn executed(&self) -> Option<u16> {
        self.executed
    }

    /// The planner's run state (its automaton state and current plan).
    pub fn state(&self) -> &PlannerState {
        &self.state
    }
}

/// Index of the executed behaviour; idle and hold execute no behaviour.
pub fn behaviour_index(b: PlannedBehaviour) -> Option<u16> {
    match b {
        PlannedBehaviour::Run(i) => Some(i as u16),
        PlannedBehaviour::Idle | PlannedBehaviour::Hold => None,
    }
}
