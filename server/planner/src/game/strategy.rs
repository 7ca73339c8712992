//! The robot's winning strategy as precomputed tables the planner reads each tick.
//!
//! Owns: for every robot position `(q, e)` the robot wins from, and every
//! running slot `r`, one move `(slot, next state)` that keeps the play winning
//! *and makes progress*: it goes to a state of lower attractor level of the
//! solved Büchi game ([`super::buchi`]), or, from an accepting state, anywhere
//! in the winning region. Following such moves visits an accepting state at
//! least every `2n` ticks whatever the environment does. Must not step a run
//! (that is [`crate::PlannerState`]).
//!
//! Among the progress moves the table prefers the paper's choice: Algorithm 1's
//! own first move (the shortest accepting lasso under constant σ_u, with its
//! tie-break: idle, then the running behaviour, then declaration order) when it
//! is one of them; otherwise the move whose destination has the shortest
//! Algorithm-1 plan under the same σ_u, then the same tie-break. So the robot
//! behaves exactly as Algorithm 1 wherever Algorithm 1's move is safe and
//! progressing, and deviates only where following it could let the
//! environment starve the specification.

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
        let mut deviations = 0;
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
                let mut deviated = false;
                for r in 0..slots as u16 {
                    let alg1 = model.first_move(e, q, r);
                    let best = a
                        .moves(q, e)
                        .iter()
                        .filter(|m| progress(m))
                        .min_by_key(|m| {
                            let is_alg1 = alg1
                                == Some(Move {
                                    next: m.dst,
                                    slot: m.slot,
                                });
                            let d = model.plan_distance(e, m.dst).unwrap_or(NONE);
                            (!is_alg1, d, rank(m.slot, r), m.dst)
                        })
                        .expect("a winning robot position has a progress move");
                    let chosen = Move {
                        next: best.dst,
                        slot: best.slot,
                    };
                    deviated |= alg1.is_some_and(|m| m != chosen);
                    mv[p * slots + r as usize] = chosen;
                }
                deviations += deviated as usize;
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
