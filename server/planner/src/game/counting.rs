//! Bounded synthesis: the counting safety game of a universal co-Büchi reading
//! of a Büchi automaton (Finkbeiner & Schewe, "Bounded synthesis", STTT 15,
//! 2013; the counter form of Filiot, Jin, Raskin, "An antichain algorithm for
//! LTL realizability", CAV 2009, §4).
//!
//! Owns: for an [`Arena`] of a nondeterministic Büchi automaton `N` and a bound
//! `k`, the safety game whose positions are *counting functions*
//! `f: states → {absent, 0..=k}` (the most accepting visits of any run of `N`
//! on the word so far that ends in that state) and in which the *safety
//! player* wins iff no counter ever exceeds `k`. Must not know which formula
//! `N` came from; the caller picks the reading:
//! - `N` = the specification's automaton, safety player = environment: a win
//!   means every run of `N` visits accepting states at most `k` times on every
//!   play, so no play is accepted: **unrealizable** (sound for every `k`, and
//!   complete for `k` large enough: an environment that wins has a finite
//!   strategy, and the runs of `N` on its plays are then bounded);
//! - `N` = an automaton of the *negated* specification, safety player =
//!   robot: a win means no play satisfies the negation: **realizable**.
//!
//! Budget: `max_nodes` counting functions per `k` and the caller's
//! cancellation flag; [`Outcome::Exhausted`] when either runs out.

use std::collections::HashMap;

use super::arena::Arena;

const ABSENT: u8 = u8::MAX;

/// Who must keep every counter at most `k`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum SafetyPlayer {
    Env,
    Robot,
}

/// Result of one bounded game.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The safety player wins with bound `k`; the solved game (for strategies).
    SafetyWins(Box<CountingGame>),
    /// The safety player loses with this `k` (a larger `k` may still win).
    SafetyLoses,
    /// More than `max_nodes` counting functions, or cancelled.
    Exhausted,
}

/// The explored and solved counting game.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CountingGame {
    pub k: u8,
    /// Counting functions (environment nodes); node 0 is the initial one.
    pub nodes: Vec<Vec<u8>>,
    /// `succ[(i*envs + e)*slots + s]`: next node, or `OVER` (a counter exceeded `k`).
    pub succ: Vec<u32>,
    /// Nodes from which the safety player wins.
    pub safe: Vec<bool>,
    pub envs: usize,
    pub slots: usize,
    /// σ_u the environment may play (the arena's).
    pub legal: Vec<bool>,
}

/// Successor marker: some counter passed `k`.
pub const OVER: u32 = u32::MAX;

impl CountingGame {
    /// The safety player's move at node `i` (environment: a σ_u; robot at
    /// `(i, e)`: a slot) keeping the play safe.
    pub fn safe_env_choice(&self, i: usize) -> Option<usize> {
        (0..self.envs).find(|&e| self.legal[e] && self.pair_safe_for_env(i, e))
    }

    fn pair_safe_for_env(&self, i: usize, e: usize) -> bool {
        (0..self.slots).all(|s| {
            let j = self.succ[(i * self.envs + e) * self.slots + s];
            j != OVER && self.safe[j as usize]
        })
    }

    /// The node after `(e, s)` from `i` (`None`: over the bound).
    pub fn next(&self, i: usize, e: usize, s: usize) -> Option<usize> {
        let j = self.succ[(i * self.envs + e) * self.slots + s];
        (j != OVER).then_some(j as usize)
    }
}

/// Build and solve the counting game of `arena` with bound `k`.
pub fn solve(
    arena: &Arena,
    who: SafetyPlayer,
    k: u8,
    max_nodes: usize,
    cancelled: &dyn Fn() -> bool,
) -> Outcome {
    let (n, envs, slots) = (arena.n, arena.envs, arena.slots);
    let mut init = vec![ABSENT; n];
    init[arena.initial as usize] = arena.accepting[arena.initial as usize] as u8;
    if init[arena.initial as usize] > k {
        return match who {
            SafetyPlayer::Env => Outcome::SafetyLoses,
            SafetyPlayer::Robot => Outcome::SafetyLoses,
        };
    }
    let mut index: HashMap<Vec<u8>, u32> = HashMap::new();
    let mut nodes = vec![init.clone()];
    index.insert(init, 0);
    let mut succ: Vec<u32> = Vec::new();
    let mut next = vec![ABSENT; n];
    let mut i = 0;
    while i < nodes.len() {
        if i % 256 == 0 && cancelled() {
            return Outcome::Exhausted;
        }
        for e in 0..envs {
            if !arena.legal[e] {
                // The environment never plays it: no successors explored.
                succ.extend(std::iter::repeat_n(OVER, slots));
                continue;
            }
            for s in 0..slots as u16 {
                next.fill(ABSENT);
                let mut over = false;
                for (q, &c) in nodes[i].iter().enumerate() {
                    if c == ABSENT {
                        continue;
                    }
                    for m in arena.moves(q as u32, e) {
                        if m.slot != s {
                            continue;
                        }
                        let d = m.dst as usize;
                        let v = c as u32 + arena.accepting[d] as u32;
                        if v > k as u32 {
                            over = true;
                        } else if next[d] == ABSENT || next[d] < v as u8 {
                            next[d] = v as u8;
                        }
                    }
                }
                if over {
                    succ.push(OVER);
                    continue;
                }
                let j = match index.get(&next) {
                    Some(&j) => j,
                    None => {
                        if nodes.len() >= max_nodes {
                            return Outcome::Exhausted;
                        }
                        let j = nodes.len() as u32;
                        index.insert(next.clone(), j);
                        nodes.push(next.clone());
                        j
                    }
                };
                succ.push(j);
            }
        }
        i += 1;
    }
    // Greatest fixpoint of the safety player's region (iterate until stable).
    let m = nodes.len();
    let mut safe = vec![true; m];
    let ok = |j: u32, safe: &[bool]| j != OVER && safe[j as usize];
    loop {
        if cancelled() {
            return Outcome::Exhausted;
        }
        let mut changed = false;
        for i in 0..m {
            if !safe[i] {
                continue;
            }
            let pair = |e: usize, s: usize| ok(succ[(i * envs + e) * slots + s], &safe);
            let legal = |e: &usize| arena.legal[*e];
            let keep = match who {
                // Env picks a legal σ_u, then every robot slot must stay safe.
                SafetyPlayer::Env => (0..envs)
                    .filter(legal)
                    .any(|e| (0..slots).all(|s| pair(e, s))),
                // Whatever legal σ_u, some robot slot stays safe.
                SafetyPlayer::Robot => (0..envs)
                    .filter(legal)
                    .all(|e| (0..slots).any(|s| pair(e, s))),
            };
            if !keep {
                safe[i] = false;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    if safe[0] {
        Outcome::SafetyWins(Box::new(CountingGame {
            k,
            nodes,
            succ,
            safe,
            envs,
            slots,
            legal: arena.legal.clone(),
        }))
    } else {
        Outcome::SafetyLoses
    }
}
