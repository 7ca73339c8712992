//! Realizability and winning strategies: the two-player game on a compiled
//! specification (beyond the paper, whose Assumption 1 this replaces by a
//! guarantee wherever one exists).
//!
//! Owns: the verdict `realizable` / `unrealizable` / `unknown` ([`Verdict`]),
//! the winning region over (state, σ_u) pairs, the robot's strategy tables the
//! planner follows ([`strategy`] from the Büchi game, [`counting_strategy`]
//! from bounded synthesis, [`parity_strategy`] from the parity game), the
//! environment's counter-strategy played against the planner ([`witness`])
//! and as a table a live adversary reads
//! ([`adversary`]). The environment plays only the σ_u the model allows
//! (exclusive groups, [`PlannerModel::set_exclusive_groups`]). Must not change the model's plan tables or step a run.
//!
//! # Semantics
//! Mealy, environment first (Spot's `ltlsynt --ins=A_u --outs=A_c`, Strix):
//! each tick the environment picks σ_u, then the robot picks σ_c with at most
//! one controllable true (idle allowed: the one-hot rule is the robot's move
//! set), and the automaton reads (σ_u, σ_c). The robot wins a play iff the run
//! is accepting (a letter without transition ends the run: the robot loses).
//!
//! # Method (never a wrong verdict)
//! 1. [`arena`]: the game arena under legal letters. When every (state, σ_u,
//!    slot) has at most one successor — the automaton is deterministic on the
//!    letters the game can produce, which is what the translator's
//!    deterministic constructions give and weaker than `is_deterministic` —
//!    the Büchi game [`buchi`] is exact: [`Method::BuchiGame`].
//! 2. Otherwise the same Büchi game with the robot also choosing the run is
//!    solved; a robot win is a real win (sound), [`Method::BuchiGameRobotRuns`].
//! 3. Otherwise bounded synthesis ([`counting`], Finkbeiner–Schewe): the
//!    environment's counting game on the specification's automaton read as a
//!    universal co-Büchi automaton of the negation, for k = 0, 1, …; an
//!    environment win proves unrealizability ([`Method::BoundedEnv`]). When
//!    the caller supplies an automaton of the negated specification (formula
//!    inputs: translate ¬φ), the robot's counting game on it is played for the
//!    same k, and a robot win proves realizability ([`Method::BoundedRobot`]).
//!    Both are complete as k grows (a winner has a finite-memory strategy, and
//!    the runs of the losing side's automaton are then bounded), so with a
//!    formula only the budget can end in `unknown`.
//! 4. What is still `unknown` after 1-3 — in particular every HOA input whose
//!    runs the robot cannot resolve, which has no negation for step 3 — goes
//!    to the parity game ([`parity`], [`decide_by_parity`], called last by
//!    [`report::guarantee`]): the automaton is determinized to a parity
//!    automaton (Safra–Piterman) and the game on (DPA state, σ_u) → slot is
//!    solved exactly by Zielonka's algorithm, [`Method::ParityGame`]. This is
//!    complete for every automaton, so `unknown` now means only that a budget
//!    below ran out, and [`Synthesis::unknown_reason`] says which. Its winning
//!    region is over (reachable DPA state, legal σ_u) pairs, not automaton
//!    states (the report says so). When the robot wins, the planner follows
//!    the parity strategy with the DPA state as memory
//!    ([`PlannerModel::set_parity_strategy`]: a table lookup per tick, the
//!    memory following whatever letter the run reads, since a DPA is
//!    complete), taking Algorithm 1's slot wherever it is progressive under
//!    a small progress measure ([`parity_strategy`], Jurdziński 2000); when
//!    the environment wins, the counter-strategy plays it.
//!
//! Budget ([`SolveOptions`]): bound `k ≤ max_k`, at most `max_nodes`
//! counting functions per game, at most `max_dpa_states` parity-automaton
//! states, a time budget (per method) and the caller's
//! `rtlplan_budget::Budget` (deadline, cancellation) polled in every loop. Exhausting any of them gives [`Verdict::Unknown`].

pub mod adversary;
pub mod arena;
pub mod buchi;
pub mod counting;
pub mod counting_strategy;
pub mod lag;
pub mod parity;
pub mod parity_strategy;
pub mod report;
pub mod strategy;
pub mod witness;

use std::time::{Duration, Instant};

use rtlplan_budget::Budget;

use rtlplan_automaton::{Automaton, StateId, Valuation};
use serde::Serialize;

use crate::model::PlannerModel;
use arena::Arena;
use buchi::BuchiSolution;
use counting::{CountingGame, Outcome, SafetyPlayer};

/// Budget of a solve.
#[derive(Clone, Debug)]
pub struct SolveOptions {
    /// Largest counter bound of bounded synthesis (default 8).
    pub max_k: u8,
    /// Most counting functions per bounded game (default 50 000).
    pub max_nodes: usize,
    /// Wall-clock budget (default 2 s).
    pub time_budget: Duration,
    /// Most states of the parity automaton of [`Method::ParityGame`] (default 20 000).
    pub max_dpa_states: usize,
    /// The caller's budget (deadline, cancellation), polled in every loop
    /// besides `time_budget` (default unlimited).
    pub budget: Budget,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            max_k: 8,
            max_nodes: 50_000,
            time_budget: Duration::from_secs(2),
            max_dpa_states: 20_000,
            budget: Budget::unlimited(),
        }
    }
}

/// Realizability of the specification under the game semantics.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Realizable,
    Unrealizable,
    /// A budget of [`SolveOptions`] ran out first.
    Unknown,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Realizable => "realizable",
            Verdict::Unrealizable => "unrealizable",
            Verdict::Unknown => "unknown",
        }
    }
}

/// Which method decided.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Method {
    /// Exact Büchi game (deterministic on legal letters).
    BuchiGame,
    /// Büchi game with the robot choosing the run (nondeterministic automaton; robot wins).
    BuchiGameRobotRuns,
    /// Environment wins the counting game with bound `k` on the specification's automaton.
    BoundedEnv { k: u8 },
    /// Robot wins the counting game with bound `k` on the negation's automaton.
    BoundedRobot { k: u8 },
    /// Exact parity game on the product with a deterministic parity automaton
    /// of `dpa_states` states (Safra–Piterman; any automaton).
    ParityGame { dpa_states: usize },
    /// Nothing decided within the budget.
    None,
}

/// The environment's winning strategy, as the witness plays it.
#[derive(Clone, Debug)]
pub enum EnvStrategy {
    /// Memoryless on the automaton state (exact Büchi game): σ_u per state.
    PerState(Vec<u32>),
    /// Counting game: σ_u per counting function, tracked along the play.
    Counting { game: Box<CountingGame> },
    /// Parity game: σ_u per DPA state, the DPA state tracked along the play
    /// ([`Synthesis::parity`]).
    Parity,
}

/// Everything a solve found.
#[derive(Clone, Debug)]
pub struct Synthesis {
    pub verdict: Verdict,
    pub method: Method,
    /// The automaton is deterministic on the letters the game can produce.
    pub deterministic_on_legal_letters: bool,
    /// The Büchi game on the arena (robot choosing runs when nondeterministic).
    pub game: BuchiSolution,
    pub env_strategy: Option<EnvStrategy>,
    /// With [`Method::BoundedRobot`]: the robot's counting game on the
    /// negation (its safety strategy is the planner's, see
    /// [`counting_strategy`]).
    pub robot_game: Option<Box<CountingGame>>,
    /// With [`Method::ParityGame`]: the solved parity game (winning region
    /// over DPA states, both players' positional strategies).
    pub parity: Option<Box<parity::ParityGame>>,
    /// Why the verdict is [`Verdict::Unknown`] (the budget that ran out), when known.
    pub unknown_reason: Option<String>,
    pub elapsed: Duration,
    pub(crate) arena: Arena,
}

impl Synthesis {
    /// Robot wins from robot position `(q, e)` (σ_u index `e` just chosen), by
    /// the Büchi game's strategy (the one the planner can follow).
    pub fn wins(&self, q: StateId, e: usize) -> bool {
        self.game.win_pair[q as usize * self.arena.envs + e]
    }

    /// Robot wins from state `q` whatever σ_u comes next.
    pub fn wins_state(&self, q: StateId) -> bool {
        self.game.win_state[q as usize]
    }

    /// (state, σ_u) pairs the robot wins from, over the states `keep` accepts
    /// and the σ_u the environment can produce.
    pub fn winning_pairs(&self, keep: impl Fn(StateId) -> bool) -> (usize, usize) {
        let (mut win, mut all) = (0, 0);
        for q in 0..self.arena.n as StateId {
            if !keep(q) {
                continue;
            }
            for e in 0..self.arena.envs {
                if !self.arena.legal[e] {
                    continue;
                }
                all += 1;
                win += self.wins(q, e) as usize;
            }
        }
        (win, all)
    }
}

/// Decide realizability of `model`'s specification. `negation`: an automaton
/// of the negated specification over APs with the same names (for formula
/// inputs; enables [`Method::BoundedRobot`]).
pub fn solve(model: &PlannerModel, negation: Option<&Automaton>, opts: &SolveOptions) -> Synthesis {
    let start = Instant::now();
    let deadline = start + opts.time_budget;
    let cancelled = || opts.budget.check().is_err() || Instant::now() > deadline;
    let arena = Arena::of_model(model);
    let det = arena.deterministic;
    let Some(game) = buchi::solve(&arena, &cancelled) else {
        return unknown(arena, det, start);
    };
    let robot_wins = game.win_state[arena.initial as usize];
    let mut out = Synthesis {
        verdict: Verdict::Unknown,
        method: Method::None,
        deterministic_on_legal_letters: det,
        env_strategy: None,
        robot_game: None,
        parity: None,
        unknown_reason: None,
        elapsed: Duration::ZERO,
        game,
        arena,
    };
    if robot_wins {
        out.verdict = Verdict::Realizable;
        out.method = if det {
            Method::BuchiGame
        } else {
            Method::BuchiGameRobotRuns
        };
    } else if det {
        out.verdict = Verdict::Unrealizable;
        out.method = Method::BuchiGame;
        out.env_strategy = Some(EnvStrategy::PerState(out.game.env_choice.clone()));
    } else {
        let neg_arena = negation.map(|neg| negation_arena(model, neg));
        for k in 0..=opts.max_k {
            match counting::solve(&out.arena, SafetyPlayer::Env, k, opts.max_nodes, &cancelled) {
                Outcome::SafetyWins(game) => {
                    out.verdict = Verdict::Unrealizable;
                    out.method = Method::BoundedEnv { k };
                    out.env_strategy = Some(EnvStrategy::Counting { game });
                    break;
                }
                Outcome::SafetyLoses => {}
                Outcome::Exhausted => break,
            }
            if let Some(na) = &neg_arena {
                match counting::solve(na, SafetyPlayer::Robot, k, opts.max_nodes, &cancelled) {
                    Outcome::SafetyWins(game) => {
                        out.verdict = Verdict::Realizable;
                        out.method = Method::BoundedRobot { k };
                        out.robot_game = Some(game);
                        break;
                    }
                    Outcome::SafetyLoses => {}
                    Outcome::Exhausted => break,
                }
            }
        }
        if out.verdict == Verdict::Unknown {
            out.unknown_reason = Some(format!(
                "bounded synthesis found no winner within k ≤ {}, {} counting functions and {} ms",
                opts.max_k,
                opts.max_nodes,
                opts.time_budget.as_millis()
            ));
        }
    }
    out.elapsed = start.elapsed();
    out
}

/// Decide `syn` (a solve of `model` that ended [`Verdict::Unknown`]) by the
/// parity game ([`parity`]): complete for every automaton, under
/// `opts.max_dpa_states`, a fresh `opts.time_budget` and `opts.budget`. On
/// success sets the verdict, [`Method::ParityGame`], [`Synthesis::parity`]
/// and, when the environment wins, [`EnvStrategy::Parity`]; otherwise sets
/// [`Synthesis::unknown_reason`]. Usable on any model (formula inputs too);
/// a decided `syn` is left alone.
pub fn decide_by_parity(model: &PlannerModel, syn: &mut Synthesis, opts: &SolveOptions) {
    if syn.verdict != Verdict::Unknown {
        return;
    }
    let start = Instant::now();
    let deadline = start + opts.time_budget;
    let cancelled = || opts.budget.check().is_err() || Instant::now() > deadline;
    let limits = rtlplan_automaton::DpaLimits {
        max_states: opts.max_dpa_states,
        deadline: Some(deadline),
        ..Default::default()
    };
    match parity::ParityGame::solve(model, limits, &opts.budget, &cancelled) {
        Ok(game) => {
            let realizable = game.realizable();
            syn.verdict = if realizable {
                Verdict::Realizable
            } else {
                Verdict::Unrealizable
            };
            syn.method = Method::ParityGame {
                dpa_states: game.dpa.num_states(),
            };
            syn.env_strategy = (!realizable).then_some(EnvStrategy::Parity);
            syn.robot_game = None;
            syn.parity = Some(Box::new(game));
            syn.unknown_reason = None;
        }
        Err(e) => {
            let before = syn.unknown_reason.take();
            syn.unknown_reason = Some(match before {
                Some(b) => format!("{b}; parity game: {e}"),
                None => format!("parity game: {e}"),
            });
        }
    }
    syn.elapsed += start.elapsed();
}

fn unknown(arena: Arena, det: bool, start: Instant) -> Synthesis {
    let n = arena.n;
    Synthesis {
        verdict: Verdict::Unknown,
        method: Method::None,
        deterministic_on_legal_letters: det,
        game: BuchiSolution {
            win_state: vec![false; n],
            win_pair: vec![false; n * arena.envs],
            level: vec![crate::model::NONE; n + n * arena.envs],
            env_choice: vec![crate::model::NONE; n],
            rounds: 0,
        },
        env_strategy: None,
        robot_game: None,
        parity: None,
        unknown_reason: Some("the Büchi game's time budget ran out".to_string()),
        elapsed: start.elapsed(),
        arena,
    }
}

/// The arena of `neg` under `model`'s σ_u valuations and robot slots, APs
/// matched by name (an AP `neg` lacks is simply not set).
pub fn negation_arena(model: &PlannerModel, neg: &Automaton) -> Arena {
    let aut = model.automaton();
    let translate = |v: Valuation| -> Valuation {
        let mut out = 0;
        for (i, name) in aut.aps.iter().enumerate() {
            if v >> i & 1 == 1
                && let Some(j) = neg.ap_index(name)
            {
                out |= 1 << j;
            }
        }
        out
    };
    let envs: Vec<Valuation> = (0..model.num_envs())
        .map(|e| translate(model.env_valuation(e)))
        .collect();
    // Controllables the model's automaton lacks are still robot moves for `neg`.
    let mut slots: Vec<Valuation> = vec![0];
    for name in model.controllables() {
        slots.push(neg.ap_index(name).map_or(0, |j| 1 << j));
    }
    Arena::with_legal(neg, &envs, &slots, model.env_legality())
}
