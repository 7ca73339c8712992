//! The explicit game arena of a compiled automaton under the robot's legal letters.
//!
//! Owns: enumerating, for every automaton state `q`, environment valuation `e`
//! (σ_u, dense index of [`PlannerModel`]) and robot slot `s` (0 idle, `i+1` =
//! controllable `i` alone: the one-hot rule is the robot's move set, not an
//! assumption), the automaton successors on the letter `σ_u(e) | onehot(s)`.
//! Must not solve anything (see [`super::buchi`], [`super::counting`]).
//!
//! Positions of the game (Mealy, environment first): an *environment position*
//! is a state `q`; a *robot position* is a pair `(q, e)` (the environment has
//! just chosen σ_u); the robot then picks a slot and, on a nondeterministic
//! automaton, which run to follow (a successor `d`).

use rtlplan_automaton::{Automaton, StateId, Valuation};

use crate::model::PlannerModel;

/// A robot move out of a robot position: slot and destination state.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct GameMove {
    pub slot: u16,
    pub dst: StateId,
}

/// The arena: moves of every robot position `(q, e)`, sorted by (slot, dst).
#[derive(Clone, Debug)]
pub struct Arena {
    pub n: usize,
    pub envs: usize,
    pub slots: usize,
    pub initial: StateId,
    pub accepting: Vec<bool>,
    /// `moves[start[p]..start[p+1]]` are the moves of robot position `p = q*envs + e`.
    pub start: Vec<u32>,
    pub moves: Vec<GameMove>,
    /// Some `(q, e, s)` with a legal `e` has two different successors: the
    /// game on this arena, where the robot also picks the run, is then only
    /// sound for the robot.
    pub deterministic: bool,
    /// `legal[e]`: the environment can produce σ_u `e` (false for valuations
    /// an assumption such as an exclusive group rules out; the solvers then
    /// never let the environment play it).
    pub legal: Vec<bool>,
}

impl Arena {
    /// The arena of `aut` with environment letters `env_letters[e]` and robot
    /// letters `slot_letters[s]` (both over `aut`'s AP bits), every σ_u legal.
    pub fn new(aut: &Automaton, env_letters: &[Valuation], slot_letters: &[Valuation]) -> Arena {
        Arena::with_legal(
            aut,
            env_letters,
            slot_letters,
            vec![true; env_letters.len()],
        )
    }

    /// [`Arena::new`] where the environment plays only σ_u `e` with `legal[e]`.
    pub fn with_legal(
        aut: &Automaton,
        env_letters: &[Valuation],
        slot_letters: &[Valuation],
        legal: Vec<bool>,
    ) -> Arena {
        assert_eq!(legal.len(), env_letters.len(), "one legality flag per σ_u");
        let n = aut.num_states();
        let (envs, slots) = (env_letters.len(), slot_letters.len());
        let mut start = Vec::with_capacity(n * envs + 1);
        let mut moves = Vec::new();
        let mut deterministic = true;
        let mut buf: Vec<GameMove> = Vec::new();
        start.push(0);
        for st in &aut.states {
            for (e, &base) in env_letters.iter().enumerate() {
                buf.clear();
                for (s, &c) in slot_letters.iter().enumerate() {
                    let letter = base | c;
                    let before = buf.len();
                    for edge in &st.edges {
                        if edge.label.eval(letter) {
                            buf.push(GameMove {
                                slot: s as u16,
                                dst: edge.dst,
                            });
                        }
                    }
                    // Edges have distinct destinations: two matches are two runs.
                    if buf.len() > before + 1 && legal[e] {
                        deterministic = false;
                    }
                }
                moves.extend_from_slice(&buf);
                start.push(moves.len() as u32);
            }
        }
        Arena {
            n,
            envs,
            slots,
            initial: aut.initial,
            accepting: aut.states.iter().map(|s| s.accepting).collect(),
            start,
            moves,
            deterministic,
            legal,
        }
    }

    /// The arena of a compiled planner model.
    pub fn of_model(model: &PlannerModel) -> Arena {
        let (envs, slots) = model_letters(model);
        Arena::with_legal(model.automaton(), &envs, &slots, model.env_legality())
    }

    /// Moves of robot position `(q, e)`.
    #[inline]
    pub fn moves(&self, q: StateId, e: usize) -> &[GameMove] {
        let p = q as usize * self.envs + e;
        &self.moves[self.start[p] as usize..self.start[p + 1] as usize]
    }
}

/// The model's σ_u valuations (by index) and its robot slots' letters (idle and one per
/// behaviour): the two sides of every game arena built on it.
pub(crate) fn model_letters(model: &PlannerModel) -> (Vec<Valuation>, Vec<Valuation>) {
    let envs = (0..model.num_envs())
        .map(|e| model.env_valuation(e))
        .collect();
    let slots = (0..model.slots() as u16)
        .map(|s| model.slot_letter(s))
        .collect();
    (envs, slots)
}

/// Predecessor lists (CSR) of a successor graph in CSR form: `succ_start[v]..succ_start[v+1]`
/// indexes `succ` for source `v`; targets are `< targets`. Returns `(pred_start, pred)`
/// with `pred[pred_start[w]..pred_start[w+1]]` the sources of `w`, in source order.
pub(crate) fn predecessors(
    succ_start: &[u32],
    succ: &[u32],
    targets: usize,
) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; targets + 1];
    for &w in succ {
        start[w as usize + 1] += 1;
    }
    for i in 0..targets {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut pred = vec![0u32; succ.len()];
    for v in 0..succ_start.len().saturating_sub(1) {
        for &w in &succ[succ_start[v] as usize..succ_start[v + 1] as usize] {
            pred[fill[w as usize] as usize] = v as u32;
            fill[w as usize] += 1;
        }
    }
    (start, pred)
}
