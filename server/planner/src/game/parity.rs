//! The parity game on the product of a specification's determinized
//! automaton with the robot's moves: the complete method for automata whose
//! runs the robot cannot resolve (HOA inputs nondeterministic on legal letters).
//!
//! Owns: [`ParityGame`] — determinizing the model's Büchi automaton to a
//! parity automaton (`rtlplan_automaton::determinize_parity`, Safra–Piterman),
//! building the arena over (DPA state, σ_u) → robot slot (idle or one
//! controllable, the one-hot rule as the move set; the environment plays only
//! legal σ_u, as in [`super::arena`]), and solving it with Zielonka's
//! recursive algorithm (Zielonka, "Infinite games on finitely coloured graphs
//! with applications to automata on infinite trees", TCS 200, 1998; the form
//! of McNaughton 1993), with positional strategies for both players. Must not
//! touch the model's plan tables or the Büchi-level [`super::buchi`] result.
//!
//! Positions: an environment position is a DPA state `d`; a robot position
//! `(d, e)` (σ_u `e` just chosen); a robot move picks a slot `s`, and the DPA
//! reads `σ_u(e) | onehot(s)` to `(d', p)`. Priorities sit on transitions, so
//! each distinct `(d', p)` is an intermediate position of priority `p` with
//! the one successor `d'`; environment and robot positions carry the DPA's
//! neutral largest odd priority. The robot wins a play iff the least priority
//! seen infinitely often is even, i.e. iff the DPA accepts the letters, i.e.
//! iff the Büchi automaton has an accepting run on them: the verdict is exact
//! for every automaton, deterministic or not.
//!
//! Zielonka, min-parity: with `p` the least priority of the subgame and `i`
//! its parity, `A` = `i`'s attractor of the `p` positions; solve the rest; if
//! the opponent wins nothing there, `i` wins the whole subgame (strategy:
//! attractor moves in `A`, any move inside from the `p` positions, the
//! sub-solution elsewhere); else remove the opponent's attractor `B` of its
//! sub-region (won by it: attractor moves, then its sub-strategy) and repeat
//! on the rest. The repeat is a loop, so the recursion depth is at most the
//! number of priorities (`2n+2`). Time O(m·n^d) in the worst case; at these
//! sizes (DPA ≤ [`super::SolveOptions::max_dpa_states`] states) a few ms.
//!
//! Budget: the DPA's state limit and deadline, and the caller's `cancelled`
//! (time budget, [`rtlplan_budget::Budget`]) polled in every attractor and
//! every loop round; exhaustion gives [`ParityUnknown`] with the reason.

use rtlplan_automaton::{Dpa, DpaError, DpaLimits, Valuation, determinize_parity};
use rtlplan_budget::Budget;

use super::arena::{model_letters, predecessors};
use crate::model::{NONE, PlannerModel};

/// Why the parity method gave no verdict.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ParityUnknown {
    /// The determinization hit a limit (states, letter regions, budget).
    Determinization(DpaError),
    /// The time budget or the caller's budget ran out while solving.
    Solve,
}

impl std::fmt::Display for ParityUnknown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParityUnknown::Determinization(e) => write!(f, "{e}"),
            ParityUnknown::Solve => write!(f, "the parity game's time budget ran out"),
        }
    }
}

/// The solved parity game: winning regions over DPA positions and positional
/// strategies for both players.
#[derive(Clone, Debug)]
pub struct ParityGame {
    pub dpa: Dpa,
    pub envs: usize,
    pub slots: usize,
    /// `next[(d*envs + e)*slots + s]`: the DPA state after the letter
    /// `σ_u(e) | onehot(s)` from `d` (for the memory update; the DPA is
    /// complete, so every entry is a state).
    next: Vec<u32>,
    /// `prio[(d*envs + e)*slots + s]`: the priority of that transition.
    prio: Vec<u32>,
    /// σ_u the environment may play.
    legal: Vec<bool>,
    /// Robot wins from environment position `d`.
    pub win_state: Vec<bool>,
    /// Robot wins from robot position `(d, e)`, index `d*envs + e`.
    pub win_pair: Vec<bool>,
    /// DPA states the game can reach from the initial one under legal σ_u.
    pub reachable: Vec<bool>,
    /// The robot's slot at each robot position it wins (`u16::MAX` elsewhere).
    robot_slot: Vec<u16>,
    /// The environment's σ_u at each environment position it wins (`NONE` elsewhere).
    env_choice: Vec<u32>,
}

impl ParityGame {
    /// Determinize `model`'s automaton and solve the game on the product.
    pub fn solve(
        model: &PlannerModel,
        limits: DpaLimits,
        budget: &Budget,
        cancelled: &dyn Fn() -> bool,
    ) -> Result<ParityGame, ParityUnknown> {
        let dpa = determinize_parity(model.automaton(), limits, budget)
            .map_err(ParityUnknown::Determinization)?;
        let (envs, slots) = model_letters(model);
        ParityGame::on_dpa(dpa, &envs, &slots, model.env_legality(), cancelled)
    }

    /// Solve the game of `dpa` with environment letters `env_letters`, robot
    /// letters `slot_letters` (over the DPA's AP bits) and legal σ_u `legal`.
    pub fn on_dpa(
        dpa: Dpa,
        env_letters: &[Valuation],
        slot_letters: &[Valuation],
        legal: Vec<bool>,
        cancelled: &dyn Fn() -> bool,
    ) -> Result<ParityGame, ParityUnknown> {
        let (n, envs, slots) = (dpa.num_states(), env_letters.len(), slot_letters.len());
        assert_eq!(legal.len(), envs, "one legality flag per σ_u");
        let mut next = vec![0u32; n * envs * slots];
        let mut prio = vec![0u32; n * envs * slots];
        for d in 0..n {
            for (e, &u) in env_letters.iter().enumerate() {
                for (s, &c) in slot_letters.iter().enumerate() {
                    let (t, p) = dpa.step(d as u32, u | c);
                    next[(d * envs + e) * slots + s] = t;
                    prio[(d * envs + e) * slots + s] = p;
                }
            }
        }
        let g = Graph::new(&dpa, envs, slots, &next, &prio, &legal);
        let mut strat = vec![NONE; g.owner.len()];
        let all = vec![true; g.owner.len()];
        let won = zielonka(&g, &all, &mut strat, cancelled).ok_or(ParityUnknown::Solve)?;
        let win_state = won[..n].to_vec();
        let win_pair = won[n..n + n * envs].to_vec();
        let mut robot_slot = vec![u16::MAX; n * envs];
        let mut env_choice = vec![NONE; n];
        for p in 0..n * envs {
            if !win_pair[p] {
                continue;
            }
            let m = strat[n + p] as usize - g.first_move;
            let (t, pr) = g.move_key[m];
            robot_slot[p] = (0..slots)
                .find(|&s| next[p * slots + s] == t && prio[p * slots + s] == pr)
                .expect("the strategy's move is a slot's") as u16;
        }
        for d in 0..n {
            if !win_state[d] {
                env_choice[d] = (strat[d] as usize - n - d * envs) as u32;
            }
        }
        // Reachable under legal σ_u and every slot.
        let mut reachable = vec![false; n];
        let mut stack = vec![dpa.initial];
        reachable[dpa.initial as usize] = true;
        while let Some(d) = stack.pop() {
            for e in (0..envs).filter(|&e| legal[e]) {
                for s in 0..slots {
                    let t = next[(d as usize * envs + e) * slots + s];
                    if !reachable[t as usize] {
                        reachable[t as usize] = true;
                        stack.push(t);
                    }
                }
            }
        }
        Ok(ParityGame {
            dpa,
            envs,
            slots,
            next,
            prio,
            legal,
            win_state,
            win_pair,
            reachable,
            robot_slot,
            env_choice,
        })
    }

    /// The robot wins from the DPA's initial state.
    pub fn realizable(&self) -> bool {
        self.win_state[self.dpa.initial as usize]
    }

    /// The DPA state after the letter (σ_u `e`, slot `s`) from `d`.
    #[inline]
    pub fn next(&self, d: u32, e: usize, s: u16) -> u32 {
        self.next[(d as usize * self.envs + e) * self.slots + s as usize]
    }

    /// The priority of the letter (σ_u `e`, slot `s`) from `d`.
    #[inline]
    pub fn priority(&self, d: u32, e: usize, s: u16) -> u32 {
        self.prio[(d as usize * self.envs + e) * self.slots + s as usize]
    }

    /// The environment may play σ_u `e`.
    #[inline]
    pub fn legal(&self, e: usize) -> bool {
        self.legal[e]
    }

    /// The robot's winning slot at `(d, e)`; `None` outside its region.
    #[inline]
    pub fn robot_slot(&self, d: u32, e: usize) -> Option<u16> {
        let s = self.robot_slot[d as usize * self.envs + e];
        (s != u16::MAX).then_some(s)
    }

    /// The environment's winning σ_u at `d`; `None` where the robot wins.
    #[inline]
    pub fn env_choice(&self, d: u32) -> Option<usize> {
        let e = self.env_choice[d as usize];
        (e != NONE).then_some(e as usize)
    }

    /// (reachable DPA state, legal σ_u) pairs the robot wins from, and all of them.
    pub fn winning_pairs(&self) -> (usize, usize) {
        let (mut win, mut all) = (0, 0);
        for d in (0..self.dpa.num_states()).filter(|&d| self.reachable[d]) {
            for e in (0..self.envs).filter(|&e| self.legal[e]) {
                all += 1;
                win += self.win_pair[d * self.envs + e] as usize;
            }
        }
        (win, all)
    }

    /// Flags over the automaton's `n` states: held by some reachable DPA
    /// state the robot wins from (its Safra tree's root label).
    pub fn automaton_states_held_winning(&self, n: usize) -> Vec<bool> {
        let mut held = vec![false; n];
        for d in 0..self.dpa.num_states() {
            if self.reachable[d] && self.win_state[d] {
                for &q in &self.dpa.holds[d] {
                    held[q as usize] = true;
                }
            }
        }
        held
    }

    /// The environment's σ_u table and the DPA's transition table, as
    /// (position × σ_u × slot → position, position → σ_u) for
    /// [`super::adversary::EnvAdversary`].
    pub(crate) fn env_tables(&self) -> (Vec<u32>, Vec<u32>) {
        (self.next.clone(), self.env_choice.clone())
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Owner {
    Env,
    Robot,
}

/// The explicit game graph: environment positions `0..n`, robot positions
/// `n + d*envs + e`, then one position per distinct `(dst, priority)`.
struct Graph {
    owner: Vec<Owner>,
    priority: Vec<u32>,
    succ_start: Vec<u32>,
    succ: Vec<u32>,
    pred_start: Vec<u32>,
    pred: Vec<u32>,
    first_move: usize,
    move_key: Vec<(u32, u32)>,
}

impl Graph {
    fn new(
        dpa: &Dpa,
        envs: usize,
        slots: usize,
        next: &[u32],
        prio: &[u32],
        legal: &[bool],
    ) -> Graph {
        let n = dpa.num_states();
        let first_move = n + n * envs;
        let mut move_id: std::collections::HashMap<(u32, u32), u32> = Default::default();
        let mut move_key: Vec<(u32, u32)> = Vec::new();
        let mut succ_start = vec![0u32];
        let mut succ: Vec<u32> = Vec::new();
        for d in 0..n {
            for e in (0..envs).filter(|&e| legal[e]) {
                succ.push((n + d * envs + e) as u32);
            }
            succ_start.push(succ.len() as u32);
        }
        for p in 0..n * envs {
            let from = succ.len();
            for s in 0..slots {
                let key = (next[p * slots + s], prio[p * slots + s]);
                let id = *move_id.entry(key).or_insert_with(|| {
                    move_key.push(key);
                    (first_move + move_key.len() - 1) as u32
                });
                if !succ[from..].contains(&id) {
                    succ.push(id);
                }
            }
            succ_start.push(succ.len() as u32);
        }
        for &(t, _) in &move_key {
            succ.push(t);
            succ_start.push(succ.len() as u32);
        }
        let total = first_move + move_key.len();
        let mut owner = vec![Owner::Env; n];
        owner.resize(total, Owner::Robot);
        let mut priority = vec![dpa.max_priority; first_move];
        priority.extend(move_key.iter().map(|&(_, p)| p));
        let (count, pred) = predecessors(&succ_start, &succ, total);
        Graph {
            owner,
            priority,
            succ_start,
            succ,
            pred_start: count,
            pred,
            first_move,
            move_key,
        }
    }

    fn succs(&self, v: usize) -> &[u32] {
        &self.succ[self.succ_start[v] as usize..self.succ_start[v + 1] as usize]
    }

    fn preds(&self, v: usize) -> &[u32] {
        &self.pred[self.pred_start[v] as usize..self.pred_start[v + 1] as usize]
    }

    /// `who`'s attractor of `target` inside `alive`; writes `who`'s attractor
    /// moves into `strat`. `None` when `cancelled` fires.
    fn attractor(
        &self,
        who: Owner,
        alive: &[bool],
        target: &[bool],
        strat: &mut [u32],
        cancelled: &dyn Fn() -> bool,
    ) -> Option<Vec<bool>> {
        let total = self.owner.len();
        let mut inside = vec![false; total];
        let mut left = vec![0u32; total];
        let mut queue = std::collections::VecDeque::new();
        for v in 0..total {
            if !alive[v] {
                continue;
            }
            left[v] = self.succs(v).iter().filter(|&&w| alive[w as usize]).count() as u32;
            if target[v] {
                inside[v] = true;
                queue.push_back(v);
            }
        }
        let mut polled = 0usize;
        while let Some(u) = queue.pop_front() {
            polled += 1;
            if polled.is_multiple_of(4096) && cancelled() {
                return None;
            }
            for &v in self.preds(u) {
                let v = v as usize;
                if !alive[v] || inside[v] {
                    continue;
                }
                if self.owner[v] == who {
                    strat[v] = u as u32;
                } else {
                    left[v] -= 1;
                    if left[v] > 0 {
                        continue;
                    }
                }
                inside[v] = true;
                queue.push_back(v);
            }
        }
        Some(inside)
    }
}

/// Zielonka on the subgame `alive` (a trap-closed subgame: every position
/// keeps a successor inside). Returns the robot's winning region (as flags
/// over all positions) and writes both players' strategies into `strat`.
fn zielonka(
    g: &Graph,
    alive: &[bool],
    strat: &mut [u32],
    cancelled: &dyn Fn() -> bool,
) -> Option<Vec<bool>> {
    let total = g.owner.len();
    let mut game = alive.to_vec();
    let mut robot_won = vec![false; total];
    loop {
        if cancelled() {
            return None;
        }
        let Some(p) = (0..total).filter(|&v| game[v]).map(|v| g.priority[v]).min() else {
            return Some(robot_won);
        };
        let (i, opp) = if p % 2 == 0 {
            (Owner::Robot, Owner::Env)
        } else {
            (Owner::Env, Owner::Robot)
        };
        let top: Vec<bool> = (0..total).map(|v| game[v] && g.priority[v] == p).collect();
        let a = g.attractor(i, &game, &top, strat, cancelled)?;
        let rest: Vec<bool> = (0..total).map(|v| game[v] && !a[v]).collect();
        let sub_robot = zielonka(g, &rest, strat, cancelled)?;
        // The opponent's part of the rest.
        let opp_won: Vec<bool> = (0..total)
            .map(|v| rest[v] && (sub_robot[v] == (opp == Owner::Robot)))
            .collect();
        if !opp_won.iter().any(|&x| x) {
            // `i` wins the whole subgame; from its top positions any move inside.
            for v in 0..total {
                if top[v] && g.owner[v] == i {
                    strat[v] = *g
                        .succs(v)
                        .iter()
                        .find(|&&w| game[w as usize])
                        .expect("a subgame position keeps a successor");
                }
                if game[v] && i == Owner::Robot {
                    robot_won[v] = true;
                }
            }
            return Some(robot_won);
        }
        let b = g.attractor(opp, &game, &opp_won, strat, cancelled)?;
        for v in 0..total {
            if b[v] {
                game[v] = false;
                if opp == Owner::Robot {
                    robot_won[v] = true;
                }
            }
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use rtlplan_automaton::{Label, ParityEdge};

    /// One AP `a` the environment sets, one `c` the robot sets; a DPA with
    /// given edges (label over bits a = 1, c = 2). Shared with
    /// [`super::super::parity_strategy`]'s tests.
    pub(in crate::game) fn game(
        edges: Vec<Vec<(u32, Label, u32)>>,
        legal: Vec<bool>,
    ) -> ParityGame {
        let n = edges.len();
        let dpa = Dpa {
            aps: vec!["a".into(), "c".into()],
            states: edges
                .into_iter()
                .map(|es| {
                    es.into_iter()
                        .map(|(dst, label, priority)| ParityEdge {
                            dst,
                            label,
                            priority,
                        })
                        .collect()
                })
                .collect(),
            initial: 0,
            max_priority: 5,
            holds: vec![Vec::new(); n],
        };
        ParityGame::on_dpa(dpa, &[0, 1], &[0, 2], legal, &|| false).unwrap()
    }

    fn lit(ap: usize, pos: bool) -> Label {
        Label::from_cubes([rtlplan_automaton::Cube::literal(ap, pos)])
    }

    /// "c infinitely often, and eventually always c when a holds infinitely
    /// often"-style: priority 2 on `c`, 3 otherwise; the robot sets `c`.
    #[test]
    fn robot_wins_by_its_own_letter() {
        let g = game(
            vec![vec![(0, lit(1, true), 2), (0, lit(1, false), 3)]],
            vec![true, true],
        );
        assert!(g.realizable());
        assert_eq!(g.robot_slot(0, 0), Some(1));
        assert_eq!(g.robot_slot(0, 1), Some(1));
        assert_eq!(g.winning_pairs(), (2, 2));
    }

    /// The environment's `a` forces an odd priority below the robot's even one.
    #[test]
    fn environment_wins_with_a_lower_odd_priority() {
        let g = game(
            vec![vec![(0, lit(0, true), 1), (0, lit(0, false), 2)]],
            vec![true, true],
        );
        assert!(!g.realizable());
        assert_eq!(g.env_choice(0), Some(1));
        // Without `a` legal, the robot wins.
        let g = game(
            vec![vec![(0, lit(0, true), 1), (0, lit(0, false), 2)]],
            vec![true, false],
        );
        assert!(g.realizable());
    }

    #[test]
    fn cancellation_gives_unknown() {
        let dpa = Dpa {
            aps: vec!["a".into()],
            states: vec![vec![ParityEdge {
                dst: 0,
                label: Label::tt(),
                priority: 2,
            }]],
            initial: 0,
            max_priority: 3,
            holds: vec![vec![0]],
        };
        let r = ParityGame::on_dpa(dpa, &[0], &[0], vec![true], &|| true);
        assert_eq!(r.err(), Some(ParityUnknown::Solve));
    }
}
