//! The discrete task planner: the paper's Algorithm 1 over a compiled automaton,
//! made total, fast and self-checking, plus the specification analysis.
//!
//! Owns: the Model/Data split of the task planner — [`PlannerModel`] (automaton,
//! AP partition into uncontrollable σ_u and controllable σ_c propositions,
//! per-σ_u plan tables; immutable, shared by many runs) and [`PlannerState`]
//! (one run's consistent state set, plan and progress; stepped each tick with no
//! allocation) — and [`analyze`] (Assumption 1, emptiness, unused propositions,
//! behaviours never chosen). Must not touch the automaton (built and reduced in
//! `rtlplan-automaton`) or the motion level (it only names the behaviour).
//!
//! Departures from the paper's Algorithm 1, and why:
//! 1. Plans are read from tables precomputed per σ_u valuation at load time
//!    instead of building `Graph(B, σ_u)` and running BFS online: same shortest
//!    paths, replan in table lookups (no allocation at 200 Hz+).
//! 2. The graph keeps only edges enabled with at most one controllable true
//!    (Assumption 1), so every planned edge has a one-hot (or idle) letter; the
//!    paper filters by σ_u only and "observed" one controllable per edge.
//! 3. The suffix is a shortest cycle back to the accepting state of any length
//!    (the authors' code only handles self-loops and crashes otherwise).
//! 4. Total: no accepting cycle under σ_u is a reported deadlock (hold), a
//!    letter with no transition is a reported violation; never a crash.
//! 5. Leaving the plan other than by staying put triggers a replan (the paper
//!    increments `j` on any state change).
//! 6. Nondeterministic automata are tracked as a set of states with a committed
//!    member (see [`state`]), never by "first matching edge".
//! 7. Ties are broken deterministically: idle when allowed, then the running
//!    behaviour, then declaration order, then lowest state (see [`model`]).
//! 8. Two tick orders: [`PlannerState::step`] is the paper's (read the letter
//!    `[σ_c(k), σ_u(k)]`, then plan for the next tick); [`PlannerState::choose`]
//!    answers within the tick for the σ_u just observed, so that a reaction
//!    like `G(hot -> stir)` holds at the very step `hot` appears (the closed-loop
//!    test uses it: choose, then step with the chosen behaviour's letter).
//! 9. The analysis adds what the paper leaves to future work: Assumption 1
//!    checked state by state, plus a search of the planner's own closed loop
//!    for the deadlocks the environment can actually force (σ_u witnesses).
//!
//! ```
//! use rtlplan_automaton::{Automaton, Cube, Label};
//! use rtlplan_planner::{PlannedBehaviour, PlannerModel, PlannerState, Status};
//!
//! // G(hot -> stir): one accepting state, label `!hot | stir`.
//! let mut aut = Automaton::new(vec!["hot".into(), "stir".into()], 1);
//! aut.states[0].accepting = true;
//! aut.add_edge(0, 0, Label::from_cubes([Cube::literal(0, false), Cube::literal(1, true)]));
//! let model = PlannerModel::new(aut, &["hot"], &["stir"]).unwrap(); // share it (Arc) between runs
//! let mut run = PlannerState::new(&model);
//! let hot = model.env_from_bools(&[true]);
//! assert_eq!(run.choose(&model, hot), PlannedBehaviour::Run(0)); // stir now
//! let out = run.step(&model, hot, model.behaviour_letter(PlannedBehaviour::Run(0)));
//! assert_eq!((out.behaviour, out.status), (PlannedBehaviour::Run(0), Status::Replanned));
//! let out = run.step(&model, hot, model.behaviour_letter(out.behaviour));
//! assert_eq!(out.status, Status::Following);
//! assert_eq!(run.choose(&model, 0), PlannedBehaviour::Idle); // not hot: nothing to do
//! ```

mod analysis;
mod error;
pub mod game;
pub mod model;
pub mod state;

pub use analysis::{
    Analysis, StrategyPairs, Violation, WitnessStep, analyze, analyze_within, behaviour_names,
    strategy_pairs,
};
pub use error::PlannerError;
pub use game::report::{Guarantees, guarantee};
pub use game::strategy::StrategyTable;
pub use game::witness::{CounterPlay, WitnessTick, counter_play};
pub use game::{Method, SolveOptions, Synthesis, Verdict, solve};
pub use model::{
    Lasso, MAX_CONTROLLABLE, MAX_TABLE_ENTRIES, MAX_UNCONTROLLABLE, PlannedBehaviour, PlannerModel,
};
pub use state::{PlanView, PlannerState, Status, StepOutput};
