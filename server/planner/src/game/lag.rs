//! The guarantee in live sessions: the game with the behaviours' measurement lag.
//!
//! Owns: the *lag game* of a specification, its solution ([`solve_lag`]), the
//! robot's strategy in it ([`LagStrategy`]: a rank table on a deterministic
//! automaton, or a counting strategy from bounded synthesis on the negation) and
//! the one step a session's planner takes with it ([`LagStrategy::step`]). Must
//! not change the Mealy game ([`super::solve`]) or its strategies, nor step a
//! planner run (see [`crate::PlannerState::set_measured`], which keeps one
//! [`LagMemory`] per run).
//!
//! # Why a second game
//! A session is not the Mealy game of [`super`]. Each planner tick `k` reads the
//! letter `(σ_u(k), σ_c(k))` and only then commands a behaviour `b_k`; `σ_c` is
//! *measured*: the monitor sets `b`'s proposition only once the behaviour is done
//! (reached its target, ...), so `σ_c(k+1)` is `b_k` or nothing (idle), never the
//! command itself at the tick it is given. A Mealy strategy's guarantee ends at
//! the first such letter it did not pick (session 6 measured ~all planner ticks
//! "outside guarantees" for 12 of 12 counting strategies). So the runtime needs a
//! strategy that wins *through* the lag.
//!
//! # The game (candidate (b) of the brief: model the lag, solve it exactly)
//! Positions `(q, c)`: the automaton state and the command running since the
//! last tick (`c` = 0 idle at the start). Each tick the environment picks σ_u
//! `e` and whether `c` is measured (`m`); the automaton reads
//! `(e, m ? c : idle)`; the robot, having seen that letter, commands `b`; the
//! next position is `(δ(q, letter), b)`. A letter without transition loses for
//! the robot. The environment must be *fair*: a command held forever is
//! eventually measured (the paper's DS reach their targets; a behaviour that is
//! switched away may never complete). With `fe` = "`m`, or `c` idle, or `b ≠ c`"
//! (a *fair event*), fairness is `G F fe`, and the robot wins a play iff it is
//! accepting or unfair: `G F acc ∨ F G ¬fe`.
//!
//! Why not candidate (a), a Mealy strategy updated on the letter actually read:
//! the lag letter is the idle letter, which a Mealy strategy never needed to be
//! safe, and a lag lasts as long as a reach (hundreds of planner ticks), so no
//! bound on the lag makes (a) sound; only fairness does, and fairness is a
//! property of infinite plays, which needs the game above.
//!
//! The lag game is harder for the robot than the Mealy game (a Mealy play is a
//! lag play with every command measured at once, which is fair), so it is only
//! solved when the Mealy game is realizable.
//!
//! # Methods
//! - Deterministic on legal letters ([`LagMethod::Parity`], exact): priorities
//!   on the robot's moves, 2 when the next state is accepting, else 1 on a fair
//!   event, else 0; the robot wins the max-parity game
//!   `W = νZ. μY. νX. CPre(P2∩Z ∪ P1∩Y ∪ P0∩X)` (Emerson–Jutla). The rank of a
//!   position is the index of the first `Y_i` holding it. A move is *good* when it
//!   has a transition and reaches `W` on priority 2, a lower rank on priority 1,
//!   or at most the same rank on priority 0. Why good moves win: the rank never
//!   grows except on priority 2; every priority 1 lowers it. So a play with
//!   finitely many accepting visits has finitely many fair events: it is unfair.
//!   Any good move will do, so the planner keeps Algorithm 1's (or the Mealy
//!   table's) behaviour whenever it is good.
//! - Otherwise, with an automaton `N` of the negated specification
//!   ([`LagMethod::Counting`], sound; complete as `k` grows): bounded synthesis
//!   ([`super::counting`]) on the product of `N` with the lag and the fairness
//!   monitor, degeneralised. Its states are `(p, c, phase)`: phase 0 waits for an
//!   accepting `p`, phase 1 for a fair event, phase 2 (accepting) saw both. Its
//!   accepting runs are the fair plays violating the specification, so the robot
//!   keeping every counter at most `k` wins every fair play.
//!   The robot's memory is the counting function.

use super::arena::{Arena, GameMove};
use super::counting::{self, Outcome, SafetyPlayer};
use super::counting_strategy::CountingStrategy;
use crate::model::{self, NONE};
use serde::Serialize;

/// The environment letter of the lag game: σ_u index `e`, and whether the running
/// command is measured this tick.
#[inline]
pub fn lag_env(e: usize, measured: bool) -> usize {
    e * 2 + measured as usize
}

/// How the lag game was decided.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LagMethod {
    /// The max-parity game on a deterministic automaton (exact).
    Parity,
    /// The robot won bounded synthesis on the lagged negation with bound `k`.
    Counting { k: u8 },
    /// Not solved: the Mealy game is not realizable (then neither is this one),
    /// the automaton is nondeterministic without a negation, or a budget ran out.
    None,
}

/// The lag game's verdict for the report.
#[derive(Clone, Copy, PartialEq, Debug, Serialize)]
pub struct LagReport {
    /// `realizable`: the robot wins every fair play from the start, so a session
    /// stays within guarantees while it follows the strategy; `unrealizable`
    /// (exact method only); `unknown`.
    pub verdict: super::Verdict,
    pub method: LagMethod,
    /// The strategy's memory: positions `(state, command)` it wins from, or safe
    /// counting functions.
    pub memory: usize,
    pub solve_ms: f64,
}

/// The rank table of the exact method.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LagTable {
    envs: usize,
    slots: usize,
    /// `delta[(q*envs + e)*slots + s]`: the successor of the letter, or [`NONE`].
    delta: Vec<u32>,
    accepting: Vec<bool>,
    /// Rank of the position `q*slots + c` ([`NONE`]: not winning).
    rank: Vec<u32>,
    /// A good command per robot position `(q*slots + c)*2*envs + lag_env(e, m)`.
    good: Vec<u16>,
    initial: u32,
}

/// The robot's strategy in the lag game.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LagStrategy {
    Table(LagTable),
    Counting(CountingStrategy),
}

/// One run's memory in the lag game: the position or counting node ([`NONE`]:
/// the run left the strategy) and the command given last.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct LagMemory {
    pub node: u32,
    pub command: u16,
}

impl LagStrategy {
    /// The memory a run starts with (idle command).
    pub fn start(&self) -> LagMemory {
        LagMemory {
            node: match self {
                LagStrategy::Table(t) => t.initial,
                LagStrategy::Counting(_) => CountingStrategy::START,
            },
            command: 0,
        }
    }

    /// One planner tick: the letter read had σ_u index `e` and measured slot
    /// `measured` (`None`: not a letter of the lag game, e.g. a behaviour other
    /// than the running command, or an illegal σ_u: the run leaves the strategy).
    /// Returns the command to give (`preferred` when it keeps the guarantee, else
    /// a good one in the tie-break order: idle, the running command, declaration
    /// order), or `None`
    /// when the run is outside the strategy (then `mem.node` is [`NONE`] and
    /// `mem.command` is set to `preferred`). No allocation.
    #[inline]
    pub fn step(
        &self,
        mem: &mut LagMemory,
        e: usize,
        measured: Option<u16>,
        preferred: u16,
    ) -> Option<u16> {
        let m = match measured {
            Some(0) => Some(false),
            Some(s) if s == mem.command => Some(true),
            _ => None,
        };
        let picked = match (m, mem.node) {
            (Some(m), node) if node != NONE => match self {
                LagStrategy::Table(t) => t.step(node, mem.command, e, m, preferred),
                LagStrategy::Counting(cs) => {
                    let el = lag_env(e, m);
                    cs.pick(node, el, preferred, mem.command)
                        .map(|b| (cs.next(node, el, b), b))
                }
            },
            _ => None,
        };
        match picked {
            Some((next, b)) if next != NONE => {
                *mem = LagMemory {
                    node: next,
                    command: b,
                };
                Some(b)
            }
            _ => {
                *mem = LagMemory {
                    node: NONE,
                    command: preferred,
                };
                None
            }
        }
    }

    /// The memory of a run at automaton state `q` with command `command` given
    /// last, when that position alone carries the guarantee (the exact method:
    /// its positions are memoryless, so a run that left the strategy is back
    /// within it wherever it stands on a winning position); `None` otherwise.
    #[inline]
    pub fn reenter(&self, q: rtlplan_automaton::StateId, command: u16) -> Option<LagMemory> {
        match self {
            LagStrategy::Table(t) => {
                let v = q as usize * t.slots + command as usize;
                (t.rank.get(v).is_some_and(|&r| r != NONE)).then_some(LagMemory {
                    node: v as u32,
                    command,
                })
            }
            LagStrategy::Counting(_) => None,
        }
    }

    /// Memory size (see [`LagReport::memory`]).
    pub fn memory(&self) -> usize {
        match self {
            LagStrategy::Table(t) => t.rank.iter().filter(|&&r| r != NONE).count(),
            LagStrategy::Counting(cs) => cs.safe_nodes(),
        }
    }
}

impl LagTable {
    #[inline]
    fn fair(m: bool, c: u16, b: u16) -> bool {
        m || c == 0 || b != c
    }

    /// Whether command `b` is good at position `v = q*slots + c` after the letter
    /// leads to `d`; the next position when it is.
    #[inline]
    fn good_move(&self, v: usize, c: u16, d: usize, m: bool, b: u16) -> Option<u32> {
        let u = d * self.slots + b as usize;
        let (rv, ru) = (self.rank[v], self.rank[u]);
        let ok = ru != NONE
            && if self.accepting[d] {
                true
            } else if Self::fair(m, c, b) {
                ru < rv
            } else {
                ru <= rv
            };
        ok.then_some(u as u32)
    }

    fn step(&self, v: u32, c: u16, e: usize, m: bool, preferred: u16) -> Option<(u32, u16)> {
        let v = v as usize;
        let q = v / self.slots;
        let read = if m { c } else { 0 };
        let d = *self
            .delta
            .get((q * self.envs + e) * self.slots + read as usize)?;
        if d == NONE || self.rank[v] == NONE {
            return None;
        }
        let d = d as usize;
        if (preferred as usize) < self.slots
            && let Some(u) = self.good_move(v, c, d, m, preferred)
        {
            return Some((u, preferred));
        }
        let b = self.good[v * 2 * self.envs + lag_env(e, m)];
        if b == u16::MAX {
            return None;
        }
        self.good_move(v, c, d, m, b).map(|u| (u, b))
    }
}

/// Solve the lag game of a deterministic arena exactly (`None`: cancelled).
pub fn solve_parity(arena: &Arena, cancelled: &dyn Fn() -> bool) -> Option<LagTable> {
    let (n, envs, slots) = (arena.n, arena.envs, arena.slots);
    let mut delta = vec![NONE; n * envs * slots];
    for q in 0..n {
        for e in 0..envs {
            if !arena.legal[e] {
                continue;
            }
            for mv in arena.moves(q as u32, e) {
                delta[(q * envs + e) * slots + mv.slot as usize] = mv.dst;
            }
        }
    }
    let v_count = n * slots;
    let succ = |v: usize, e: usize, m: bool| -> u32 {
        let (q, c) = (v / slots, v % slots);
        delta[(q * envs + e) * slots + if m { c } else { 0 }]
    };
    // Environment choices of position v: (e, m), m only when a command runs.
    let choices = |v: usize| {
        let c = v % slots;
        (0..envs).filter(|&e| arena.legal[e]).flat_map(move |e| {
            [(e, false), (e, true)]
                .into_iter()
                .filter(move |x| c != 0 || !x.1)
        })
    };
    let cpre = |v: usize, z: &[bool], y: &[bool], x: &[bool]| -> bool {
        let c = (v % slots) as u16;
        choices(v).all(|(e, m)| {
            let d = succ(v, e, m);
            if d == NONE {
                return false;
            }
            let d = d as usize;
            (0..slots as u16).any(|b| {
                let u = d * slots + b as usize;
                if arena.accepting[d] {
                    z[u]
                } else if LagTable::fair(m, c, b) {
                    y[u]
                } else {
                    x[u]
                }
            })
        })
    };
    let mut z = vec![true; v_count];
    let mut rank = vec![NONE; v_count];
    loop {
        // μY: Y_0 ⊆ Y_1 ⊆ ..., each the νX of the previous one.
        let mut y = vec![false; v_count];
        rank.fill(NONE);
        let mut i = 0u32;
        loop {
            let mut x = z.clone();
            loop {
                if cancelled() {
                    return None;
                }
                let keep: Vec<bool> = (0..v_count).map(|v| x[v] && cpre(v, &z, &y, &x)).collect();
                if keep == x {
                    break;
                }
                x = keep;
            }
            let mut grew = false;
            for v in 0..v_count {
                if x[v] && !y[v] {
                    y[v] = true;
                    rank[v] = i;
                    grew = true;
                }
            }
            if !grew {
                break;
            }
            i += 1;
        }
        if y == z {
            break;
        }
        z = y;
    }
    let mut t = LagTable {
        envs,
        slots,
        delta: delta.clone(),
        accepting: arena.accepting.clone(),
        rank,
        good: vec![u16::MAX; v_count * 2 * envs],
        initial: arena.initial * slots as u32,
    };
    for v in 0..v_count {
        if t.rank[v] == NONE {
            continue;
        }
        let c = (v % slots) as u16;
        for (e, m) in choices(v) {
            let d = succ(v, e, m);
            if d == NONE {
                continue;
            }
            t.good[v * 2 * envs + lag_env(e, m)] = (0..slots as u16)
                .filter(|&b| t.good_move(v, c, d as usize, m, b).is_some())
                .min_by_key(|&b| model::rank(b, c))
                .unwrap_or(u16::MAX);
        }
    }
    Some(t)
}

/// The product of `neg` (an arena of the negated specification) with the lag and
/// the fairness monitor, degeneralised (see the module doc): state
/// `(p*slots + c)*3 + phase`, environment letters [`lag_env`], the robot's slot
/// the next command.
pub fn lagged_negation(neg: &Arena) -> Arena {
    let (n, envs, slots) = (neg.n, neg.envs, neg.slots);
    let states = n * slots * 3;
    let id = |p: usize, c: usize, ph: usize| ((p * slots + c) * 3 + ph) as u32;
    let mut start = Vec::with_capacity(states * 2 * envs + 1);
    let mut moves: Vec<GameMove> = Vec::new();
    start.push(0);
    for v in 0..states {
        let (p, c, ph) = (v / 3 / slots, v / 3 % slots, v % 3);
        for el in 0..2 * envs {
            let (e, m) = (el / 2, el % 2 == 1);
            let read = if m { c as u16 } else { 0 };
            for b in 0..slots as u16 {
                let fe = LagTable::fair(m, c as u16, b);
                for mv in neg.moves(p as u32, e).iter().filter(|mv| mv.slot == read) {
                    let d = mv.dst as usize;
                    let next = match (ph, neg.accepting[d], fe) {
                        (1, _, true) | (0 | 2, true, true) => 2,
                        (1, _, false) | (0 | 2, true, false) => 1,
                        _ => 0,
                    };
                    moves.push(GameMove {
                        slot: b,
                        dst: id(d, b as usize, next),
                    });
                }
            }
            start.push(moves.len() as u32);
        }
    }
    Arena {
        n: states,
        envs: 2 * envs,
        slots,
        initial: id(neg.initial as usize, 0, 0),
        accepting: (0..states).map(|v| v % 3 == 2).collect(),
        start,
        moves,
        deterministic: false,
        legal: (0..2 * envs).map(|el| neg.legal[el / 2]).collect(),
    }
}

/// Bounded synthesis on [`lagged_negation`] for `k = 0..=max_k`: the robot's
/// counting strategy and its bound, `None` when no `k` wins within the budget.
pub fn solve_counting(
    neg: &Arena,
    max_k: u8,
    max_nodes: usize,
    cancelled: &dyn Fn() -> bool,
) -> Option<(CountingStrategy, u8)> {
    let lagged = lagged_negation(neg);
    for k in 0..=max_k {
        match counting::solve(&lagged, SafetyPlayer::Robot, k, max_nodes, cancelled) {
            Outcome::SafetyWins(game) => return CountingStrategy::new(&game).map(|cs| (cs, k)),
            Outcome::SafetyLoses => {}
            Outcome::Exhausted => return None,
        }
    }
    None
}

/// Solve the lag game of `model`'s specification after its Mealy game `syn`:
/// exactly when `syn` was played on a deterministic arena, else by bounded
/// synthesis on `negation` (an automaton of the negated specification). Only
/// when the Mealy game is realizable (see the module doc).
pub fn solve_lag(
    model: &crate::PlannerModel,
    syn: &super::Synthesis,
    negation: Option<&rtlplan_automaton::Automaton>,
    opts: &super::SolveOptions,
) -> (Option<LagStrategy>, LagReport) {
    use super::Verdict;
    let start = std::time::Instant::now();
    let deadline = start + opts.time_budget;
    let cancelled = || opts.budget.check().is_err() || std::time::Instant::now() > deadline;
    let (strategy, method, verdict) = if syn.verdict != Verdict::Realizable {
        let v = match syn.verdict {
            Verdict::Unrealizable => Verdict::Unrealizable,
            _ => Verdict::Unknown,
        };
        (None, LagMethod::None, v)
    } else if syn.deterministic_on_legal_letters {
        match solve_parity(&syn.arena, &cancelled) {
            Some(t) if t.rank[t.initial as usize] != NONE => (
                Some(LagStrategy::Table(t)),
                LagMethod::Parity,
                Verdict::Realizable,
            ),
            Some(_) => (None, LagMethod::Parity, Verdict::Unrealizable),
            None => (None, LagMethod::None, Verdict::Unknown),
        }
    } else if let Some(neg) = negation {
        let arena = super::negation_arena(model, neg);
        match solve_counting(&arena, opts.max_k, opts.max_nodes, &cancelled) {
            Some((cs, k)) => (
                Some(LagStrategy::Counting(cs)),
                LagMethod::Counting { k },
                Verdict::Realizable,
            ),
            None => (None, LagMethod::None, Verdict::Unknown),
        }
    } else {
        (None, LagMethod::None, Verdict::Unknown)
    };
    let report = LagReport {
        verdict,
        method,
        memory: strategy.as_ref().map_or(0, LagStrategy::memory),
        solve_ms: start.elapsed().as_secs_f64() * 1e3,
    };
    (strategy, report)
}
