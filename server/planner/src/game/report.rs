//! One serialisable realizability report, and attaching the strategy to a model:
//! what `rtlplan check`, `rtlplan plan`, the REST spec check and the runtime
//! call, so the pipeline is written once.
//!
//! Owns: [`guarantee`] (solve, build the strategy tables, play the
//! counter-strategy against the planner) and [`Guarantees`]. Must not solve
//! games itself (see [`super::solve`]).

use rtlplan_automaton::Automaton;
use serde::Serialize;

use super::adversary::EnvAdversary;
use super::counting_strategy::CountingStrategy;
use super::lag::{LagMethod, LagReport, solve_lag};
use super::parity_strategy::{ParityProgress, ParityStrategy};
use super::strategy::StrategyTable;
use super::witness::{CounterPlay, counter_play};
use super::{Method, SolveOptions, Synthesis, Verdict, decide_by_parity, solve};
use crate::model::PlannerModel;

/// The realizability part of a specification report.
#[derive(Clone, Debug, Serialize)]
pub struct Guarantees {
    pub verdict: Verdict,
    pub method: Method,
    /// The automaton is deterministic on the letters the game can produce
    /// (else the robot's strategy also resolves the run).
    pub deterministic_on_legal_letters: bool,
    /// (reachable state, σ_u) pairs the robot wins from with the planner's
    /// strategy; with [`Method::ParityGame`], (reachable parity-automaton
    /// state, legal σ_u) pairs the robot wins from (see `region_over`).
    pub winning_pairs: usize,
    /// All (reachable state, σ_u) pairs (of the same kind as `winning_pairs`).
    pub pairs: usize,
    /// The counting strategy's search for `guaranteed_runs` was cut (by its
    /// configuration bound or the solve's time budget), so `winning_pairs`
    /// counts the pairs met so far and `losing_states` may hold states a run
    /// meets later; false otherwise.
    pub region_cut: bool,
    /// What the pairs range over: `automaton` (the specification's
    /// automaton states), `parity_automaton` (the states of its
    /// determinization, [`Method::ParityGame`]) or `guaranteed_runs` (with the
    /// `counting` strategy: the automaton's (state, σ_u) pairs that its
    /// guaranteed runs from the initial state meet, [`crate::strategy_pairs`];
    /// bounded synthesis wins from histories, not from states, and
    /// `losing_states` are then the reachable states no such run meets).
    pub region_over: &'static str,
    /// Why the verdict is `unknown`: the budget that ran out.
    pub unknown_reason: Option<String>,
    /// The robot wins from the initial state whatever σ_u comes first.
    pub initial_winning: bool,
    /// Reachable states the robot does not win from under every σ_u (the
    /// dashboard colours them). With [`Method::ParityGame`]: reachable
    /// automaton states that no winning parity-automaton state (Safra tree)
    /// reached in the game holds.
    pub losing_states: Vec<rtlplan_automaton::StateId>,
    /// Robot positions where the strategy's move differs from Algorithm 1's.
    pub strategy_deviations: usize,
    /// The strategy the planner follows: `table` (Büchi game: per (state,
    /// σ_u) pair, see `winning_pairs`), `counting` (bounded synthesis on the
    /// negation: a counting node per run, winning from the initial state
    /// whatever the winning pairs say), `parity` (parity game: the parity
    /// automaton's state per run, see `parity_progress`) or `none`.
    pub strategy: &'static str,
    /// With the `counting` strategy: the counting functions it keeps safe.
    pub counting_nodes: Option<usize>,
    /// With the `parity` strategy: how its progressive slots were found
    /// (`measure`: small progress measures, Algorithm 1's slot taken wherever
    /// it is progressive; `zielonka`: the lifting's budget ran out, one
    /// positional slot per winning position).
    pub parity_progress: Option<ParityProgress>,
    pub solve_ms: f64,
    /// The guarantee in live sessions: the game with the behaviours' measurement
    /// lag and fairness (see [`super::lag`]); sessions are within guarantees only
    /// while they follow its strategy.
    pub lag: LagReport,
    /// With environment assumptions: whether the verdict differs without them
    /// (set by the caller that knows the assumptions; `None`: there are none).
    pub depends_on_assumptions: Option<bool>,
    /// With exclusive groups on the model: whether the verdict differs when
    /// the environment may set several members of a group at once (set by
    /// the caller; `None`: no groups).
    pub depends_on_groups: Option<bool>,
    /// For unrealizable specifications: the environment's strategy played
    /// against the planner (story and σ_u timeline).
    pub counter_strategy: Option<CounterPlay>,
    /// The same counter-strategy as a table a live adversary plays against
    /// any robot (not serialised).
    #[serde(skip)]
    pub adversary: Option<EnvAdversary>,
}

/// Solve `model`'s game, attach the strategy when the robot wins anywhere,
/// and report. `negation`: an automaton of the negated specification (formula
/// inputs), only built when the automaton is nondeterministic on legal letters.
pub fn guarantee(
    model: &mut PlannerModel,
    negation: &dyn Fn() -> Option<Automaton>,
    opts: &SolveOptions,
) -> (Guarantees, Synthesis) {
    let mut syn = solve(model, None, opts);
    // Built at most once: the Mealy game and the lag game may both need it.
    let mut neg: Option<Option<Automaton>> = None;
    if syn.verdict == Verdict::Unknown
        && !syn.deterministic_on_legal_letters
        && let Some(n) = neg.get_or_insert_with(negation)
    {
        syn = solve(model, Some(n), opts);
    }
    // Complete: what bounded synthesis left open (always so for a HOA input
    // whose runs the robot cannot resolve and the environment does not win).
    if syn.verdict == Verdict::Unknown && !syn.deterministic_on_legal_letters {
        decide_by_parity(model, &mut syn, opts);
    }
    // The planner's table comes from the Büchi game (robot resolving runs).
    let (winning_pairs, pairs) = syn.winning_pairs(|q| model.is_reachable(q));
    let counting = syn.robot_game.as_deref().and_then(CountingStrategy::new);
    let counting_nodes = counting.as_ref().map(CountingStrategy::safe_nodes);
    // The parity game's strategy, when it decided and the robot wins, with
    // its progressive slots (small progress measures under a fresh time budget).
    // The searches after the solve (progressive slots, the guaranteed runs' pairs) get a
    // fresh time budget of the solve's size, and stop with the request's budget.
    let deadline = std::time::Instant::now() + opts.time_budget;
    let cancelled = || opts.budget.check().is_err() || std::time::Instant::now() > deadline;
    let parity_strategy = syn
        .parity
        .as_deref()
        .filter(|pg| pg.realizable())
        .cloned()
        .map(|pg| ParityStrategy::new(pg, &cancelled));
    let parity_progress = parity_strategy.as_ref().map(|ps| ps.progress().clone());
    model.set_parity_strategy(None);
    let (deviations, strategy) = match (counting, parity_strategy) {
        // Realizable only by bounded synthesis: the Büchi table, if any,
        // does not win from the start; the counting strategy does.
        (Some(cs), _) => {
            model.set_counting_strategy(Some(cs));
            (0, "counting")
        }
        // Realizable only by the parity game: likewise, its strategy (with
        // the parity automaton's state as memory) wins from the start.
        (None, Some(ps)) => {
            model.set_counting_strategy(None);
            model.set_strategy(None);
            model.set_parity_strategy(Some(ps));
            (0, "parity")
        }
        (None, None) => {
            let table = StrategyTable::new(model, &syn);
            let deviations = table.deviations;
            model.set_counting_strategy(None);
            model.set_strategy((winning_pairs > 0).then_some(table));
            (deviations, if winning_pairs > 0 { "table" } else { "none" })
        }
    };
    let lag_needs_negation =
        syn.verdict == Verdict::Realizable && !syn.deterministic_on_legal_letters;
    let neg = if lag_needs_negation {
        neg.get_or_insert_with(negation).as_ref()
    } else {
        None
    };
    let (lag_strategy, lag) = solve_lag(model, &syn, neg, opts);
    model.set_lag_strategy(lag_strategy);
    let counter_strategy = counter_play(model, &syn);
    let reachable =
        (0..model.num_states() as rtlplan_automaton::StateId).filter(|&q| model.is_reachable(q));
    let mut region_cut = false;
    let (winning_pairs, pairs, region_over, initial_winning, losing_states) = match &syn.parity {
        // Bounded synthesis wins from histories (counting functions of the negation's
        // automaton), not from automaton states, so the Büchi game's region (the robot
        // resolving the runs: empty when only bounded synthesis decides) says nothing here:
        // report the pairs the counting strategy's guaranteed runs meet, as `plan --all` does.
        _ if strategy == "counting" => {
            let met = crate::analysis::strategy_pairs(model, &cancelled);
            region_cut = !met.exhaustive;
            let envs = model.num_envs();
            let legal = |e: usize| model.env_legal(e);
            let held = |q: rtlplan_automaton::StateId| (0..envs).any(|e| met.wins(envs, q, e));
            let w = reachable
                .clone()
                .map(|q| {
                    (0..envs)
                        .filter(|&e| legal(e) && met.wins(envs, q, e))
                        .count()
                })
                .sum();
            (
                w,
                pairs,
                "guaranteed_runs",
                true,
                reachable.filter(|&q| !held(q)).collect(),
            )
        }
        Some(pg) => {
            let (w, all) = pg.winning_pairs();
            let held = pg.automaton_states_held_winning(model.num_states());
            (
                w,
                all,
                "parity_automaton",
                pg.realizable(),
                reachable.filter(|&q| !held[q as usize]).collect(),
            )
        }
        None => (
            winning_pairs,
            pairs,
            "automaton",
            syn.wins_state(model.automaton().initial),
            reachable.filter(|&q| !syn.wins_state(q)).collect(),
        ),
    };
    let g = Guarantees {
        verdict: syn.verdict,
        method: syn.method,
        deterministic_on_legal_letters: syn.deterministic_on_legal_letters,
        winning_pairs,
        pairs,
        region_over,
        region_cut,
        unknown_reason: syn.unknown_reason.clone(),
        initial_winning,
        losing_states,
        strategy_deviations: deviations,
        strategy,
        counting_nodes,
        parity_progress,
        solve_ms: syn.elapsed.as_secs_f64() * 1e3,
        lag,
        depends_on_assumptions: None,
        depends_on_groups: None,
        counter_strategy,
        adversary: EnvAdversary::new(&syn),
    };
    (g, syn)
}

impl Guarantees {
    /// Report lines for text output (`rtlplan check`).
    pub fn lines(&self) -> Vec<String> {
        let how = match self.method {
            Method::BuchiGame => "exact Büchi game".to_string(),
            Method::BuchiGameRobotRuns => {
                "Büchi game, robot resolving the automaton's runs".to_string()
            }
            Method::BoundedEnv { k } => format!("bounded synthesis, environment wins with k = {k}"),
            Method::BoundedRobot { k } => {
                format!("bounded synthesis on the negation, robot wins with k = {k}")
            }
            Method::ParityGame { dpa_states } => format!(
                "parity game on a {dpa_states}-state deterministic parity automaton (Safra–Piterman), exact"
            ),
            Method::None => match &self.unknown_reason {
                Some(r) => format!("budget exhausted: {r}"),
                None => "budget exhausted".to_string(),
            },
        };
        let mut out = vec![format!(
            "realizability:  {} ({how}; Mealy, environment first, one behaviour at a time), solved in {:.3} ms",
            self.verdict.as_str().to_uppercase(),
            self.solve_ms
        )];
        out.push(format!(
            "winning region: {} of {} (reachable {}, σ_u) pairs{}",
            self.winning_pairs,
            self.pairs,
            if self.region_over == "parity_automaton" {
                "parity-automaton state"
            } else {
                "state"
            },
            if self.region_over == "guaranteed_runs" && self.region_cut {
                " met by the counting strategy's guaranteed runs from the initial state (it wins from histories, not from automaton states; the search was cut by its bound or the time budget: at least this many)"
            } else if self.region_over == "guaranteed_runs" {
                " met by the counting strategy's guaranteed runs from the initial state (it wins from histories, not from automaton states)"
            } else if self.region_over == "parity_automaton" {
                "; the planner follows the parity strategy (the parity automaton's state as memory) there, Algorithm 1 (\"outside guarantees\") elsewhere"
            } else if self.strategy == "table" {
                "; the planner follows the winning strategy there, Algorithm 1 (\"outside guarantees\") elsewhere"
            } else {
                ""
            }
        ));
        if let Some(n) = self.counting_nodes {
            out.push(format!(
                "strategy:       bounded synthesis, {n} safe counting functions; the planner keeps one per run and takes Algorithm 1's behaviour wherever it stays safe (\"outside guarantees\" once a letter leaves them)"
            ));
        }
        match &self.parity_progress {
            Some(ParityProgress::Measure { lifts, components }) => out.push(format!(
                "strategy:       parity, progress measure ({components} odd priorities, {lifts} lifts); the planner takes Algorithm 1's behaviour wherever it keeps the play winning and makes progress"
            )),
            Some(ParityProgress::Zielonka { reason }) => out.push(format!(
                "strategy:       parity, Zielonka's positional slots ({reason}); Algorithm 1's behaviour is not preferred"
            )),
            None => {}
        }
        out.push(format!(
            "in sessions:    {} ({}; measured behaviours, a held one eventually done), solved in {:.3} ms",
            self.lag.verdict.as_str(),
            match self.lag.method {
                LagMethod::Parity => format!("exact parity game, {} winning (state, command) positions", self.lag.memory),
                LagMethod::Counting { k } => format!("bounded synthesis on the lagged negation, k = {k}, {} safe counting functions", self.lag.memory),
                LagMethod::None => "not solved".to_string(),
            },
            self.lag.solve_ms
        ));
        match self.depends_on_assumptions {
            Some(true) => out.push(
                "assumptions:    the verdict holds only thanks to the environment assumptions"
                    .to_string(),
            ),
            Some(false) => {
                out.push("assumptions:    the verdict is the same without them".to_string())
            }
            None => {}
        }
        match self.depends_on_groups {
            Some(true) => out.push(
                "exclusive groups: the verdict holds only because the environment sets at most one member of each group"
                    .to_string(),
            ),
            Some(false) => out.push(
                "exclusive groups: the verdict is the same when the environment may set several members at once"
                    .to_string(),
            ),
            None => {}
        }
        if let Some(play) = &self.counter_strategy {
            out.push(format!("counter-strategy: {}", play.story));
            let ticks: Vec<String> = play
                .ticks
                .iter()
                .map(|t| {
                    if t.env.is_empty() {
                        "{}".to_string()
                    } else {
                        format!("{{{}}}", t.env.join(", "))
                    }
                })
                .collect();
            out.push(format!(
                "  σ_u per tick:  {}{}",
                ticks.join(" "),
                match play.cycle_start {
                    Some(c) => format!("  (repeat from tick {c})"),
                    None => String::new(),
                }
            ));
        }
        out
    }
}
