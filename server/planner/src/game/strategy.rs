//! The robot's winning strategy as precomputed tables the planner reads each tick.
//!
//! Owns: for every robot position `(q, e)` the robot wins from, and every
//! running slot `r`, one move `(slot, next state)` that keeps the play winning
//! and guarantees progress. A *progress move* goes to a state of lower
//! attractor level of the solved Büchi game ([`super::buchi`]), or, from an
//! accepting state, anywhere in the winning region; following only those
//! visits an accepting state at least every `2n` ticks. Must not step a run
//! (that is [`crate::PlannerState`]).
//!
//! The table keeps the paper's choice wherever it is safe: it starts from
//! Algorithm 1's own first move (the shortest accepting lasso under constant
//! σ_u, with its tie-break: idle, then the running behaviour, then declaration
//! order) at every winning position where that move stays in the winning
//! region, and replaces a move by a progress move only where, with the moves
//! of the table, the environment could keep the play away from accepting
//! states forever (a greatest fixpoint over (state, running slot), iterated;
//! see [`StrategyTable::new`]). Progress moves prefer the destination with the
//! shortest Algorithm-1 plan, then the same tie-break. Moves out of the
//! winning region are never kept. Hence the robot behaves as Algorithm 1
//! wherever Algorithm 1 is safe, and the table still wins: when the loop
//! ends, no play consistent with it avoids acceptance forever.

use rtlplan_automaton::StateId;

use super::Synthesis;
use crate::model::{Move, NONE, PlannerModel, rank};

/// Strategy tables: `win[q*envs + e]`, `mv[(q*envs + e)*slots + r]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StrategyTable {
    envs: usize,
    slots: usize,
    win: Vec<bool>,
    level: Vec<u32>,
    mv: Vec<Move>,
    /// Robot positions where the strategy's move differs from Algorithm 1's
    /// although Algorithm 1 had a plan (for the report).
    pub deviations: usize,
}

impl StrategyTable {
    /// Tables for `model` from its solved game.
    pub fn new(model: &PlannerModel, syn: &Synthesis) -> StrategyTable {
        let a = &syn.arena;
        let g = &syn.game;
        let (n, envs, slots) = (a.n, a.envs, a.slots);
        let mut mv = vec![Move::NONE; n * envs * slots];
        // `true`: the entry is a progress move (else Algorithm 1's, kept while safe).
        let mut forced = vec![false; n * envs * slots];
        let mut progress_mv = vec![Move::NONE; n * envs * slots];
        for q in 0..n as StateId {
            for e in 0..envs {
                let p = q as usize * envs + e;
                if !g.win_pair[p] {
                    continue;
                }
                let lp = g.level[n + p];
                let progress = |m: &super::arena::GameMove| {
                    g.win_state[m.dst as usize]
                        && (a.accepting[q as usize] || g.level[m.dst as usize] < lp)
                };
                for r in 0..slots as u16 {
                    let i = p * slots + r as usize;
                    let best = a
                        .moves(q, e)
                        .iter()
                        .filter(|m| progress(m))
                        .min_by_key(|m| {
                            let d = model.plan_distance(e, m.dst).unwrap_or(NONE);
                            (d, rank(m.slot, r), m.dst)
                        })
                        .expect("a winning robot position has a progress move");
                    progress_mv[i] = Move {
                        next: best.dst,
                        slot: best.slot,
                    };
                    // Algorithm 1's move, when it stays in the winning region.
                    match model.first_move(e, q, r) {
                        Some(m1) if g.win_state[m1.next as usize] => mv[i] = m1,
                        _ => {
                            mv[i] = progress_mv[i];
                            forced[i] = true;
                        }
                    }
                }
            }
        }
        // Keep Algorithm 1's moves unless the environment could then avoid
        // acceptance forever: Z = winning (state, running slot) nodes, not
        // accepting, from which some σ_u keeps the play in Z under the current
        // moves (greatest fixpoint); switch the moves that stay in Z to
        // progress moves; repeat. Each round switches at least one move (a
        // cycle in Z has an Algorithm-1 move: progress moves descend), so at
        // worst every move is a progress move, which wins. One node per round
        // (at most n·slots rounds of an O(n·slots·envs) fixpoint).
        let node = |q: StateId, r: u16| q as usize * slots + r as usize;
        loop {
            let mut z: Vec<bool> = (0..n * slots)
                .map(|v| g.win_state[v / slots] && !a.accepting[v / slots])
                .collect();
            loop {
                let mut changed = false;
                for v in 0..n * slots {
                    if !z[v] {
                        continue;
                    }
                    let (q, r) = (v / slots, v % slots);
                    let stays = (0..envs).any(|e| {
                        let m = mv[(q * envs + e) * slots + r];
                        m != Move::NONE && z[node(m.next, m.slot)]
                    });
                    if !stays {
                        z[v] = false;
                        changed = true;
                    }
                }
                if !changed {
                    break;
                }
            }
            // Switch the Z-staying moves of one Z node per round, the one
            // closest to acceptance (lowest attractor level), so that as few
            // of Algorithm 1's moves as possible are replaced.
            let stays_in_z = |i: usize, q: usize, r: usize, mv: &[Move], forced: &[bool]| {
                let m = mv[i];
                let from_z = z[q * slots + r] || !g.win_state[q];
                m != Move::NONE && !forced[i] && from_z && z[node(m.next, m.slot)]
            };
            let mut pick: Option<(u32, usize, usize)> = None;
            for q in 0..n {
                for r in 0..slots {
                    let key = g.level[q];
                    if pick.is_some_and(|(k, _, _)| k <= key) {
                        continue;
                    }
                    if (0..envs).any(|e| stays_in_z((q * envs + e) * slots + r, q, r, &mv, &forced))
                    {
                        pick = Some((key, q, r));
                    }
                }
            }
            let Some((_, q, r)) = pick else {
                break;
            };
            for e in 0..envs {
                let i = (q * envs + e) * slots + r;
                if stays_in_z(i, q, r, &mv, &forced) {
                    mv[i] = progress_mv[i];
                    forced[i] = true;
                }
            }
        }
        let mut deviations = 0;
        for q in 0..n as StateId {
            for e in 0..envs {
                let p = q as usize * envs + e;
                if g.win_pair[p] {
                    deviations += (0..slots as u16).any(|r| {
                        model
                            .first_move(e, q, r)
                            .is_some_and(|m1| m1 != mv[p * slots + r as usize])
                    }) as usize;
                }
            }
        }
        StrategyTable {
            envs,
            slots,
            win: g.win_pair.clone(),
            level: g.level[n..].to_vec(),
            mv,
            deviations,
        }
    }

    /// The robot wins from `(q, e)` by following the table.
    #[inline]
    pub fn wins(&self, q: StateId, e: usize) -> bool {
        self.win[q as usize * self.envs + e]
    }

    /// Attractor level of `(q, e)` (lower: closer to acceptance).
    #[inline]
    pub(crate) fn level(&self, q: StateId, e: usize) -> u32 {
        self.level[q as usize * self.envs + e]
    }

    /// The move at `(q, e)` with running slot `r`; requires [`Self::wins`].
    #[inline]
    pub(crate) fn mv(&self, q: StateId, e: usize, r: u16) -> Move {
        self.mv[(q as usize * self.envs + e) * self.slots + r as usize]
    }

    pub(crate) fn slots(&self) -> usize {
        self.slots
    }
}
