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
        // worst every move is a progress move, which wins. One node per round,
        // the one closest to acceptance (lowest attractor level, then lowest
        // (state, slot)), so that as few of Algorithm 1's moves as possible
        // are replaced. See [`KeepAlgorithm1`] for how the rounds are cheap.
        KeepAlgorithm1::new(syn, &mut mv, &mut forced, &progress_mv).run();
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

/// The rounds of [`StrategyTable::new`] that replace Algorithm 1's moves
/// where they let the environment avoid acceptance, done incrementally: Z
/// only shrinks from round to round (a switched node keeps its other moves,
/// so the old Z stays a post-fixed set of the old moves containing the new
/// one), hence Z is kept with per-node counters of moves into Z and shrunk
/// by propagating removals along predecessor lists; the nodes that have a
/// switchable move (Algorithm 1's, into Z, from Z or from a state the robot
/// does not win under every σ_u) are kept in an ordered set by (attractor
/// level, state, slot), whose first element is the next round's node. Each
/// round then costs its node's moves plus the removals it causes, instead of
/// a fixpoint over all moves and a scan of all nodes; the tables are the
/// same as recomputing both every round.
struct KeepAlgorithm1<'a> {
    syn: &'a Synthesis,
    mv: &'a mut [Move],
    forced: &'a mut [bool],
    progress_mv: &'a [Move],
    envs: usize,
    slots: usize,
    z: Vec<bool>,
    /// Moves of a Z node into Z (all moves count).
    into_z: Vec<u32>,
    /// Switchable moves of a node: not forced, into Z, from a node that may switch.
    switchable: Vec<u32>,
    /// (robot node, σ_u) whose move may lead into each node (stale entries are
    /// checked against the current move).
    pred: Vec<Vec<(u32, u32)>>,
    ready: std::collections::BTreeSet<(u32, u32)>,
    removed: Vec<u32>,
}

impl<'a> KeepAlgorithm1<'a> {
    fn new(
        syn: &'a Synthesis,
        mv: &'a mut [Move],
        forced: &'a mut [bool],
        progress_mv: &'a [Move],
    ) -> Self {
        let (n, envs, slots) = (syn.arena.n, syn.arena.envs, syn.arena.slots);
        let g = &syn.game;
        let z: Vec<bool> = (0..n * slots)
            .map(|v| g.win_state[v / slots] && !syn.arena.accepting[v / slots])
            .collect();
        let mut k = KeepAlgorithm1 {
            syn,
            mv,
            forced,
            progress_mv,
            envs,
            slots,
            z,
            into_z: vec![0; n * slots],
            switchable: vec![0; n * slots],
            pred: vec![Vec::new(); n * slots],
            ready: std::collections::BTreeSet::new(),
            removed: Vec::new(),
        };
        for v in 0..n * slots {
            for e in 0..envs {
                if let Some(t) = k.target(v, e) {
                    k.pred[t].push((v as u32, e as u32));
                    if k.z[v] && k.z[t] {
                        k.into_z[v] += 1;
                    }
                }
            }
        }
        // The greatest fixpoint of the initial moves.
        for v in 0..n * slots {
            if k.z[v] && k.into_z[v] == 0 {
                k.remove(v);
            }
        }
        k.propagate();
        for v in 0..n * slots {
            if k.may_switch(v) {
                k.switchable[v] = (0..envs).filter(|&e| k.switchable_move(v, e)).count() as u32;
                if k.switchable[v] > 0 {
                    k.ready.insert(k.key(v));
                }
            }
        }
        k
    }

    fn index(&self, v: usize, e: usize) -> usize {
        ((v / self.slots) * self.envs + e) * self.slots + v % self.slots
    }

    /// The node the move of `(v, e)` leads to.
    fn target(&self, v: usize, e: usize) -> Option<usize> {
        let m = self.mv[self.index(v, e)];
        (m != Move::NONE).then(|| m.next as usize * self.slots + m.slot as usize)
    }

    /// Switchable moves are counted at Z nodes and at states the robot
    /// does not win under every σ_u (never in Z).
    fn may_switch(&self, v: usize) -> bool {
        self.z[v] || !self.syn.game.win_state[v / self.slots]
    }

    fn switchable_move(&self, v: usize, e: usize) -> bool {
        !self.forced[self.index(v, e)] && self.target(v, e).is_some_and(|t| self.z[t])
    }

    fn key(&self, v: usize) -> (u32, u32) {
        (self.syn.game.level[v / self.slots], v as u32)
    }

    fn remove(&mut self, v: usize) {
        self.z[v] = false;
        self.removed.push(v as u32);
        if !self.may_switch(v) && self.switchable[v] > 0 {
            self.ready.remove(&self.key(v));
            self.switchable[v] = 0;
        }
    }

    /// Shrink Z until every node has a move into it, updating the counters.
    fn propagate(&mut self) {
        while let Some(t) = self.removed.pop() {
            let t = t as usize;
            let preds = std::mem::take(&mut self.pred[t]);
            for &(u, e) in &preds {
                let (u, e) = (u as usize, e as usize);
                if self.target(u, e) != Some(t) {
                    continue; // a move switched away since
                }
                if self.z[u] {
                    self.into_z[u] -= 1;
                    if self.into_z[u] == 0 {
                        self.remove(u);
                    }
                }
                if self.may_switch(u) && !self.forced[self.index(u, e)] && self.switchable[u] > 0 {
                    self.switchable[u] -= 1;
                    if self.switchable[u] == 0 {
                        self.ready.remove(&self.key(u));
                    }
                }
            }
            self.pred[t] = preds;
        }
    }

    fn run(mut self) {
        while let Some((_, v)) = self.ready.pop_first() {
            let v = v as usize;
            for e in 0..self.envs {
                if !self.switchable_move(v, e) {
                    continue;
                }
                let i = self.index(v, e);
                let old = self.target(v, e);
                self.mv[i] = self.progress_mv[i];
                self.forced[i] = true;
                let new = self.target(v, e);
                if new != old {
                    if let Some(t) = new {
                        self.pred[t].push((v as u32, e as u32));
                    }
                    if self.z[v] {
                        let into = |t: Option<usize>| t.is_some_and(|t| self.z[t]) as u32;
                        self.into_z[v] = self.into_z[v] + into(new) - into(old);
                    }
                }
            }
            self.switchable[v] = 0;
            if self.z[v] && self.into_z[v] == 0 {
                self.remove(v);
            }
            self.propagate();
        }
    }
}
