//! The environment's counter-strategy as a table a live adversary reads each
//! tick: a position tracked from the observed letters and the σ_u to play
//! from it, whatever the robot did.
//!
//! Owns: [`EnvAdversary`], built from a solve's [`super::EnvStrategy`]:
//! - exact Büchi game (deterministic on legal letters): positions are the
//!   automaton's states, the next position is the arena's unique successor on
//!   (σ_u, slot), and the σ_u is the game's `env_choice` (memoryless);
//! - environment counting game (bounded synthesis): positions are counting
//!   functions, the next one is the game's successor and the σ_u keeps the
//!   play in the environment's safe region.
//!
//! Must not step a planner or read its state: the adversary sees only the
//! letters (σ_u, σ_c) the run produced, so it answers any robot, not only
//! ours. Every method is a table lookup (no allocation).
//!
//! Why it wins against every robot: from a position the environment wins, its
//! σ_u leaves the robot no move (idle or one behaviour) that reaches a
//! position the robot wins; the next position is computed from the observed
//! move. A letter that is not a move of the game (several behaviours at once)
//! or that has no successor ends the tracking ([`EnvAdversary::next`] is
//! `None`): on a letter with no transition the run has already died, which is
//! the violation the adversary plays for.

use super::counting::OVER;
use super::{EnvStrategy, Synthesis};
use crate::model::NONE;

/// The environment's strategy as (position × σ_u × slot → position, position → σ_u).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EnvAdversary {
    envs: usize,
    slots: usize,
    start: u32,
    /// `next[(p*envs + e)*slots + s]`, or `NONE`.
    next: Vec<u32>,
    /// The σ_u index to play at each position (`NONE`: the environment does
    /// not win from it).
    choice: Vec<u32>,
}

impl EnvAdversary {
    /// The adversary of `syn`'s counter-strategy; `None` without one (the
    /// robot wins, or the budget ran out).
    pub fn new(syn: &Synthesis) -> Option<EnvAdversary> {
        let a = &syn.arena;
        let (envs, slots) = (a.envs, a.slots);
        match syn.env_strategy.as_ref()? {
            EnvStrategy::PerState(choice) => {
                let mut next = vec![NONE; a.n * envs * slots];
                for q in 0..a.n {
                    for e in 0..envs {
                        for m in a.moves(q as u32, e) {
                            next[(q * envs + e) * slots + m.slot as usize] = m.dst;
                        }
                    }
                }
                Some(EnvAdversary {
                    envs,
                    slots,
                    start: a.initial,
                    next,
                    choice: choice.clone(),
                })
            }
            EnvStrategy::Parity => {
                let g = syn.parity.as_ref()?;
                let (next, choice) = g.env_tables();
                Some(EnvAdversary {
                    envs: g.envs,
                    slots: g.slots,
                    start: g.dpa.initial,
                    next,
                    choice,
                })
            }
            EnvStrategy::Counting { game } => Some(EnvAdversary {
                envs,
                slots,
                start: 0,
                next: game
                    .succ
                    .iter()
                    .map(|&j| if j == OVER { NONE } else { j })
                    .collect(),
                choice: (0..game.nodes.len())
                    .map(|i| game.safe_env_choice(i).map_or(NONE, |e| e as u32))
                    .collect(),
            }),
        }
    }

    /// The position before the first tick.
    pub fn start(&self) -> u32 {
        self.start
    }

    /// The σ_u index to play at position `p` (`None`: the environment does not
    /// win from it, e.g. after a letter the game does not know).
    #[inline]
    pub fn choice(&self, p: u32) -> Option<usize> {
        let c = *self.choice.get(p as usize)?;
        (c != NONE).then_some(c as usize)
    }

    /// The position after the letter (σ_u index `e`, robot slot `s`) from `p`;
    /// `None` when the letter has no successor or is out of range: on the exact
    /// game's table the run died; on a counting game's, the environment left
    /// its own strategy (a σ_u other than [`Self::choice`], which never leads
    /// there).
    #[inline]
    pub fn next(&self, p: u32, e: usize, s: u16) -> Option<u32> {
        if p == NONE || e >= self.envs || s as usize >= self.slots {
            return None;
        }
        let j = *self
            .next
            .get((p as usize * self.envs + e) * self.slots + s as usize)?;
        (j != NONE).then_some(j)
    }
}
