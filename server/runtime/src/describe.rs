//! The static description of a session, sent once to each client.
//!
//! Owns the [`Description`] shape: propositions (name, kind, source or behaviour, bit), the
//! behaviours' parameters, the automaton as GUI JSON with its analysis and realizability, the
//! scene geometry and safety sets, the loop rates and the event vocabulary. Built from the
//! compiled scenario ([`describe`]); never changes during a run.

use serde::Serialize;

use rtlplan_automaton::AutomatonJson;
use rtlplan_planner::game::lag::LagMethod;
use rtlplan_planner::game::parity_strategy::ParityProgress;
use rtlplan_planner::{Analysis, CounterPlay, Guarantees, Method, Verdict};

use crate::compiled::CompiledScenario;
use crate::event::{EventKind, ServedWord};
use crate::scenario::{
    BehaviourKind, BehaviourSpec, MotionParams, RobotSpec, SafetySet, SceneSpec, Source,
};

#[derive(Clone, Debug, Serialize)]
pub struct Description {
    pub scenario: String,
    pub description: String,
    pub formula: String,
    /// Environment assumptions (`assume`), as written: the game is played on
    /// `(∧ assume) -> formula`.
    pub assume: Vec<String>,
    /// Uncontrollable first (bit i of σ_u), then controllable (bit i of σ_c).
    pub propositions: Vec<PropositionInfo>,
    pub behaviours: Vec<BehaviourSpec>,
    pub automaton: AutomatonJson,
    pub analysis: Analysis,
    /// Realizability (issue 12): verdict, winning region, losing states (the dashboard colours
    /// them), the counter-strategy of an unrealizable specification.
    pub realizability: RealizabilityInfo,
    pub scene: SceneSpec,
    pub safety: Vec<SafetySet>,
    /// Names of the safety sets, in the order of `Frame::cbf`.
    pub cbf_names: Vec<String>,
    /// The event kinds that act on this scenario (`EventKind`'s wire tags, e.g.
    /// `drop_object`); others are accepted and ignored.
    pub events: Vec<&'static str>,
    /// The whole vocabulary (`crate::vocabulary::VOCABULARY`: events and run controls, wire
    /// tag, timeline word, arguments with types, units, ranges and defaults), with what acts
    /// here, button texts and example composer lines: the GUI builds its event buttons, run
    /// controls and timeline templates from it.
    pub vocabulary: Vec<ServedWord>,
    pub motion: MotionParams,
    pub rates: RatesInfo,
    pub robot: RobotSpec,
}

/// The compiled scenario's [`Guarantees`] without what differs between two compilations of
/// the same scenario (the solve time), so that a description is a function of the scenario.
#[derive(Clone, Debug, Serialize)]
pub struct RealizabilityInfo {
    pub verdict: Verdict,
    pub method: Method,
    pub winning_pairs: usize,
    pub pairs: usize,
    /// What `winning_pairs` range over (`automaton`, `parity_automaton`, or
    /// `guaranteed_runs` with the `counting` strategy; see `Guarantees::region_over`).
    pub region_over: &'static str,
    /// The `guaranteed_runs` search was cut by its bound or its time budget: `winning_pairs`
    /// is a lower bound (see `Guarantees::region_cut`).
    pub region_cut: bool,
    pub initial_winning: bool,
    pub losing_states: Vec<rtlplan_automaton::StateId>,
    pub depends_on_assumptions: Option<bool>,
    /// The strategy the planner follows: `table` (Büchi game, per (state, σ_u) pair),
    /// `counting` (bounded synthesis on the negation: a counting node per run; the plan
    /// shown stays Algorithm 1's, frames flag `off_plan` where the strategy deviates),
    /// `parity` (parity game: the parity automaton's state per run) or `none`.
    pub strategy: &'static str,
    /// With the `counting` strategy: the counting functions it keeps safe.
    pub counting_nodes: Option<usize>,
    /// With the `parity` strategy: how its progressive slots were found (`measure`, or
    /// `zielonka` when the progress measure's budget ran out and Algorithm 1 is not preferred).
    pub parity_progress: Option<ParityProgress>,
    /// With exclusive groups: whether the verdict holds only because the environment sets at
    /// most one member of each group (`None`: no groups).
    pub depends_on_groups: Option<bool>,
    pub counter_strategy: Option<CounterPlay>,
    /// The guarantee in sessions (the measurement-lag game, `rtlplan_planner::game::lag`):
    /// `realizable` when the session's planner follows a strategy that wins through the
    /// behaviours' measurement lag (frames and stats count the ticks outside it).
    pub in_sessions: Verdict,
    pub in_sessions_method: LagMethod,
}

impl RealizabilityInfo {
    pub fn of(g: &Guarantees) -> RealizabilityInfo {
        RealizabilityInfo {
            verdict: g.verdict,
            method: g.method,
            winning_pairs: g.winning_pairs,
            pairs: g.pairs,
            region_over: g.region_over,
            region_cut: g.region_cut,
            initial_winning: g.initial_winning,
            losing_states: g.losing_states.clone(),
            depends_on_assumptions: g.depends_on_assumptions,
            strategy: g.strategy,
            counting_nodes: g.counting_nodes,
            parity_progress: g.parity_progress.clone(),
            depends_on_groups: g.depends_on_groups,
            counter_strategy: g.counter_strategy.clone(),
            in_sessions: g.lag.verdict,
            in_sessions_method: g.lag.method,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct PropositionInfo {
    pub name: String,
    /// `uncontrollable` or `controllable`.
    pub kind: &'static str,
    /// Bit in σ_u (uncontrollable) or σ_c (controllable).
    pub bit: u32,
    pub source: Option<Source>,
    /// Behaviour type of a controllable: track, reach, cover, hold.
    pub behaviour: Option<&'static str>,
    pub group: Option<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct RatesInfo {
    pub planner_hz: u32,
    pub motion_hz: u32,
    pub controller_hz: u32,
    pub sim_hz: u32,
    pub trace_hz: u32,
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
        assume: s.assume_text.clone(),
        propositions,
        behaviours: s.controllable.clone(),
        automaton: model.automaton_json(),
        analysis: model.analysis.clone(),
        realizability: RealizabilityInfo::of(&model.guarantees),
        scene: s.scene.clone(),
        safety: s.safety.clone(),
        cbf_names: s.safety.iter().map(|x| x.name().to_string()).collect(),
        events: EventKind::applicable(s),
        vocabulary: crate::event::vocabulary(s),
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
