//! The robot's strategy from bounded synthesis: the safety strategy of the
//! counting game on the negation's automaton ([`super::Method::BoundedRobot`]),
//! as a table the planner reads each tick.
//!
//! Owns: for every counting function `i` the robot keeps safe, every σ_u index
//! `e` and every slot `s`, the next counting function when the robot plays
//! `s` ([`NONE`] when that leaves the robot's safe region or a counter passes
//! `k`), and the choice of a safe slot ([`CountingStrategy::pick`]). Must not
//! build or solve the game (see [`super::counting`]) or step a run (see
//! [`crate::PlannerState`], which keeps one node per run).
//!
//! Why it wins: the game's node is the counting function of the negation's
//! automaton `N` on the word so far (the most accepting visits of any run of
//! `N` ending in each state). From a safe node, whatever σ_u comes, some slot
//! keeps the node safe; a play that only takes such slots keeps every
//! counter at most `k` forever, so no run of `N` is accepting: the play
//! satisfies the specification. Any safe slot will do (a safety game needs
//! no progress rank), so the planner takes Algorithm 1's slot whenever it is
//! safe and otherwise the safe slot of the paper's tie-break (idle, then the
//! running behaviour, then declaration order).

use super::counting::{CountingGame, OVER};
use crate::model::{NONE, rank};

/// The safety strategy of a counting game the robot wins.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CountingStrategy {
    envs: usize,
    slots: usize,
    k: u8,
    /// `next[(i*envs + e)*slots + s]`: the safe successor node, or [`NONE`].
    next: Vec<u32>,
    safe_nodes: usize,
}

impl CountingStrategy {
    /// The strategy of `game`, solved with the robot as the safety player.
    /// `None` when the robot does not win from the initial node.
    pub fn new(game: &CountingGame) -> Option<CountingStrategy> {
        if !game.safe.first().copied().unwrap_or(false) {
            return None;
        }
        let next = game
            .succ
            .iter()
            .enumerate()
            .map(|(idx, &j)| {
                let i = idx / (game.envs * game.slots);
                if game.safe[i] && j != OVER && game.safe[j as usize] {
                    j
                } else {
                    NONE
                }
            })
            .collect();
        Some(CountingStrategy {
            envs: game.envs,
            slots: game.slots,
            k: game.k,
            next,
            safe_nodes: game.safe.iter().filter(|&&s| s).count(),
        })
    }

    /// The node a run starts in.
    pub const START: u32 = 0;

    /// The node after slot `s` under σ_u index `e` from `node`; [`NONE`] when
    /// `node` is [`NONE`] or the move leaves the safe region.
    #[inline]
    pub fn next(&self, node: u32, e: usize, s: u16) -> u32 {
        if node == NONE || s as usize >= self.slots || e >= self.envs {
            return NONE;
        }
        self.next[(node as usize * self.envs + e) * self.slots + s as usize]
    }

    /// The slot to play at safe `node` under `e`: `preferred` when it stays
    /// safe, else the safe slot first in the tie-break order with running
    /// slot `running`. `None` only when `node` is not safe.
    #[inline]
    pub fn pick(&self, node: u32, e: usize, preferred: u16, running: u16) -> Option<u16> {
        if self.next(node, e, preferred) != NONE {
            return Some(preferred);
        }
        (0..self.slots as u16)
            .filter(|&s| self.next(node, e, s) != NONE)
            .min_by_key(|&s| rank(s, running))
    }

    /// The counter bound the robot wins with.
    pub fn k(&self) -> u8 {
        self.k
    }

    /// Counting functions the robot keeps safe (the strategy's memory size).
    pub fn safe_nodes(&self) -> usize {
        self.safe_nodes
    }
}
