//! Exact Büchi game on an [`Arena`]: winning regions, attractor ranks, and
//! memoryless strategies for both players.
//!
//! Owns: the classic iterated-attractor algorithm (McNaughton 1993; Thomas,
//! "On the synthesis of strategies in infinite games", STACS 1995; the form in
//! Chatterjee, Henzinger, Piterman, "Algorithms for Büchi games", GDV 2006,
//! §2): repeat { `R` = robot attractor of the accepting positions; the rest is a
//! trap where the environment avoids acceptance; remove the environment's
//! attractor of it } until the trap is empty. O(n·m) per round, at most n
//! rounds. Must not know about plans or tie-breaks (see [`super::strategy`]).
//!
//! Invariants of the result (tested in `tests/synthesis.rs`):
//! - `W` (robot-winning) is closed under environment moves, and every robot
//!   position in `W` has a move into `W`;
//! - levels come from the last robot attractor, computed inside `W`: accepting
//!   positions have level 0, every environment position of level `L > 0` has
//!   all its robot positions below `L`, every robot position of level `L` has a
//!   move to a state below `L`. A strategy that always takes such a move visits
//!   an accepting state at least every `2n` steps: *progress*, which "stay in
//!   `W`" alone does not give;
//! - outside `W`, `env_choice[q]` is a σ_u keeping the play outside `W` or
//!   moving it down an environment attractor, so the robot never wins there.
//!
//! The environment plays only the σ_u its arena marks legal (exclusive
//! groups); robot positions under other σ_u are still solved (the planner may
//! meet them if the assumption is broken) but never chosen by the environment.
//!
//! On a nondeterministic arena the robot also picks the run; a robot win is
//! then still a real win (its run is a run of the automaton), an environment
//! win is not (see [`super`] for what the solver does then).

use super::arena::{Arena, predecessors};
use crate::model::NONE;
use rtlplan_automaton::StateId;

/// The solved game. Positions: environment `q` in `0..n`, robot `(q, e)` at
/// `n + q*envs + e`.
#[derive(Clone, Debug)]
pub struct BuchiSolution {
    /// Robot wins from environment position `q`.
    pub win_state: Vec<bool>,
    /// Robot wins from robot position `(q, e)`, index `q*envs + e`.
    pub win_pair: Vec<bool>,
    /// Attractor level of each position inside `W` (`NONE` outside).
    pub level: Vec<u32>,
    /// For `q` outside `W`: the σ_u (env index) the environment plays.
    pub env_choice: Vec<u32>,
    /// Attractor rounds used (for the report).
    pub rounds: usize,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Player {
    Env,
    Robot,
}

struct Graph {
    n: usize,
    envs: usize,
    /// Distinct destination states of each robot position (CSR).
    rs_start: Vec<u32>,
    rs: Vec<StateId>,
    /// Robot positions with a move to each state (CSR).
    pred_start: Vec<u32>,
    pred: Vec<u32>,
    /// σ_u the environment may play.
    legal: Vec<bool>,
}

impl Graph {
    fn new(a: &Arena) -> Graph {
        let pairs = a.n * a.envs;
        let mut rs_start = Vec::with_capacity(pairs + 1);
        let mut rs: Vec<StateId> = Vec::new();
        rs_start.push(0);
        for p in 0..pairs {
            let from = rs.len();
            for m in &a.moves[a.start[p] as usize..a.start[p + 1] as usize] {
                if !rs[from..].contains(&m.dst) {
                    rs.push(m.dst);
                }
            }
            rs_start.push(rs.len() as u32);
        }
        let (count, pred) = predecessors(&rs_start, &rs, a.n);
        Graph {
            n: a.n,
            envs: a.envs,
            rs_start,
            rs,
            pred_start: count,
            pred,
            legal: a.legal.clone(),
        }
    }

    fn succ_of_pair(&self, p: usize) -> &[StateId] {
        &self.rs[self.rs_start[p] as usize..self.rs_start[p + 1] as usize]
    }

    fn preds_of_state(&self, d: usize) -> &[u32] {
        &self.pred[self.pred_start[d] as usize..self.pred_start[d + 1] as usize]
    }

    /// Attractor of `target` for `who` inside `alive`. Returns membership,
    /// levels (BFS rounds) and, for `who`'s own positions, the successor used
    /// (env position: env index; robot position: destination state).
    fn attractor(
        &self,
        who: Player,
        alive: &[bool],
        target: &[bool],
    ) -> (Vec<bool>, Vec<u32>, Vec<u32>) {
        let (n, envs) = (self.n, self.envs);
        let total = n + n * envs;
        let mut inside = vec![false; total];
        let mut level = vec![NONE; total];
        let mut choice = vec![NONE; total];
        // Opponent positions: alive successors not yet attracted.
        let mut left = vec![0u32; total];
        let mut queue = std::collections::VecDeque::new();
        for v in 0..total {
            if !alive[v] {
                continue;
            }
            let owner = if v < n { Player::Env } else { Player::Robot };
            left[v] = if v < n {
                (0..envs)
                    .filter(|&e| self.legal[e] && alive[n + v * envs + e])
                    .count() as u32
            } else {
                self.succ_of_pair(v - n)
                    .iter()
                    .filter(|&&d| alive[d as usize])
                    .count() as u32
            };
            // A stuck opponent loses at once.
            if target[v] || (owner != who && left[v] == 0) {
                inside[v] = true;
                level[v] = 0;
                queue.push_back(v);
            }
        }
        while let Some(u) = queue.pop_front() {
            let lv = level[u] + 1;
            let mut visit =
                |v: usize,
                 via: u32,
                 inside: &mut Vec<bool>,
                 queue: &mut std::collections::VecDeque<usize>| {
                    if !alive[v] || inside[v] {
                        return;
                    }
                    let owner = if v < n { Player::Env } else { Player::Robot };
                    if owner == who {
                        choice[v] = via;
                    } else {
                        left[v] -= 1;
                        if left[v] > 0 {
                            return;
                        }
                    }
                    inside[v] = true;
                    level[v] = lv;
                    queue.push_back(v);
                };
            if u < n {
                for &p in self.preds_of_state(u) {
                    visit(n + p as usize, u as u32, &mut inside, &mut queue);
                }
            } else {
                // An environment position only counts the σ_u it can play.
                let (q, e) = ((u - n) / envs, (u - n) % envs);
                if self.legal[e] {
                    visit(q, e as u32, &mut inside, &mut queue);
                }
            }
        }
        (inside, level, choice)
    }
}

/// Solve the Büchi game (robot: visit accepting states infinitely often).
/// `cancelled` is polled once per round; `None` when it fires.
pub fn solve(arena: &Arena, cancelled: &dyn Fn() -> bool) -> Option<BuchiSolution> {
    let g = Graph::new(arena);
    let (n, envs) = (arena.n, arena.envs);
    let total = n + n * envs;
    let mut alive = vec![true; total];
    let mut env_choice = vec![NONE; n];
    let mut rounds = 0;
    loop {
        if cancelled() {
            return None;
        }
        rounds += 1;
        let target: Vec<bool> = (0..total)
            .map(|v| v < n && alive[v] && arena.accepting[v])
            .collect();
        let (reach, level, _) = g.attractor(Player::Robot, &alive, &target);
        let trap: Vec<bool> = (0..total).map(|v| alive[v] && !reach[v]).collect();
        if !trap.iter().any(|&t| t) {
            let win_state = alive[..n].to_vec();
            let win_pair = alive[n..].to_vec();
            return Some(BuchiSolution {
                win_state,
                win_pair,
                level,
                env_choice,
                rounds,
            });
        }
        // In the trap the environment avoids the robot attractor forever.
        for q in 0..n {
            if trap[q] {
                let e = (0..envs)
                    .find(|&e| arena.legal[e] && !reach[n + q * envs + e])
                    .expect("a trap position has an escaping σ_u");
                env_choice[q] = e as u32;
            }
        }
        let (lose, _, choice) = g.attractor(Player::Env, &alive, &trap);
        for v in 0..total {
            if lose[v] {
                alive[v] = false;
                if v < n && !trap[v] {
                    env_choice[v] = choice[v];
                }
            }
        }
    }
}
