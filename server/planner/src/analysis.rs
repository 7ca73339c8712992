//! Specification analysis at load time (beyond the paper, whose §VI leaves
//! deadlocks to future work).
//!
//! Owns: the exhaustive Assumption-1 check with a witness per violation,
//! emptiness (unsatisfiable specifications), propositions that never matter and
//! behaviours that can never be chosen, as one serialisable [`Analysis`] that
//! `rtlplan check`, `rtlplan plan` and the REST API report. Must not change the
//! model; reads its tables only.
//!
//! Assumption 1 is checked in the form the planner needs: for every state
//! reachable from the initial state by letters with at most one controllable
//! true, and every σ_u valuation held constant from there, the σ_u-filtered
//! one-hot graph has an accepting cycle reachable from the state. When it holds,
//! the planner never deadlocks whatever the environment does (each step keeps
//! the run in such a state), and the word is accepted once σ_u stops changing.
//!
//! With exclusive groups on the model ([`PlannerModel::set_exclusive_groups`]) every part
//! of the analysis ranges over the σ_u the environment can produce only (at most one member
//! of each group true): reachability, the (state, σ_u) pairs, the one-hot emptiness check
//! and the closed loop; [`Analysis::legal_env_only`] says so.

use std::collections::{HashMap, VecDeque};

use rtlplan_automaton::{Cube, Label, StateId};
use rtlplan_budget::{Budget, Exhausted};
use serde::Serialize;

use crate::model::{PlanBuf, PlannedBehaviour, PlannerModel, slot_behaviour};
use crate::state::PlannerState;

/// Most planner configurations the closed-loop search explores.
pub const MAX_CLOSED_LOOP_CONFIGS: usize = 200_000;

/// Everything the analysis found.
#[derive(Clone, PartialEq, Eq, Debug, Serialize)]
pub struct Analysis {
    pub states: usize,
    /// States reachable with letters of at most one controllable true.
    pub reachable_states: usize,
    /// σ_u valuations distinguished (over the uncontrollables the automaton mentions; with
    /// exclusive groups, only those with at most one member of each group true).
    pub env_valuations: usize,
    /// The model's exclusive groups restrict σ_u: every count here ranges over the σ_u the
    /// environment can produce only (reachable states included).
    pub legal_env_only: bool,
    /// (reachable state, σ_u) pairs with a plan.
    pub pairs_plan: usize,
    /// (reachable state, σ_u) pairs without (deadlocks).
    pub pairs_deadlock: usize,
    /// No violation at all.
    pub assumption1: bool,
    pub violations: Vec<Violation>,
    /// The automaton accepts no word at all: the specification is unsatisfiable.
    pub unsatisfiable: bool,
    /// No accepted word has at most one controllable true at each step.
    pub unsatisfiable_one_hot: bool,
    /// Declared propositions no reachable edge label depends on.
    pub unused_propositions: Vec<String>,
    /// Controllables that no plan from any reachable (state, σ_u) ever uses.
    pub never_chosen: Vec<String>,
    /// Closed loop: configurations of this planner reachable from the initial
    /// state when the environment may pick any σ_u at every tick and the
    /// planner reacts within the tick (choose, then step with its behaviour).
    pub closed_loop_configs: usize,
    /// Whether that search covered every configuration (else it hit its bound).
    pub closed_loop_exhaustive: bool,
    /// Violations the environment can actually drive this planner into.
    pub closed_loop_deadlocks: usize,
}

/// A (state, σ_u) pair with no plan, and how the environment gets there.
#[derive(Clone, PartialEq, Eq, Debug, Serialize)]
pub struct Violation {
    pub state: StateId,
    /// Uncontrollables true in the deadlocking σ_u.
    pub env: Vec<String>,
    /// A shortest sequence of letters from the initial state to `state`.
    pub witness: Vec<WitnessStep>,
    /// When the planner itself can be driven there: the σ_u of each tick
    /// (true uncontrollables) from the initial state, the planner choosing
    /// the behaviours (reacting within the tick); at the last tick, whose σ_u
    /// is `env`, it is in `state` with no plan and holds.
    pub planner_witness: Option<Vec<Vec<String>>>,
}

/// One letter of a witness: the σ_u (true uncontrollables), the behaviour
/// (`idle` or a controllable) and the state reached.
#[derive(Clone, PartialEq, Eq, Debug, Serialize)]
pub struct WitnessStep {
    pub env: Vec<String>,
    pub behaviour: String,
    pub state: StateId,
}

/// Run every analysis on a compiled model.
pub fn analyze(model: &PlannerModel) -> Analysis {
    match analyze_within(model, &Budget::unlimited()) {
        Ok(a) => a,
        Err(e) => unreachable!("an unlimited, uncancelled budget ran out: {e}"),
    }
}

/// [`analyze`] under `budget`: checked once per automaton state and per
/// closed-loop configuration, whose table is charged to it (so a request stops
/// within one state's work of its deadline or cancellation).
pub fn analyze_within(model: &PlannerModel, budget: &Budget) -> Result<Analysis, Exhausted> {
    let aut = model.automaton();
    let n = model.num_states();
    let envs = model.num_envs();
    let slots = model.slots();
    let env_names = |e: usize| model.env_names(e);
    let legal = model.env_legality();

    // Shortest one-hot letter paths from the initial state (witness tree).
    let mut parent: Vec<Option<(StateId, usize, u16)>> = vec![None; n];
    let mut seen = vec![false; n];
    seen[aut.initial as usize] = true;
    let mut queue = VecDeque::from([aut.initial]);
    while let Some(q) = queue.pop_front() {
        for (k, edge) in aut.states[q as usize].edges.iter().enumerate() {
            if seen[edge.dst as usize] {
                continue;
            }
            if let Some((e, s)) = (0..envs).filter(|&e| legal[e]).find_map(|e| {
                let m = model.slot_mask(q as usize, k, model.env_valuation(e));
                (m != 0).then(|| (e, m.trailing_zeros() as u16))
            }) {
                seen[edge.dst as usize] = true;
                parent[edge.dst as usize] = Some((q, e, s));
                queue.push_back(edge.dst);
            }
        }
    }
    let witness = |q: StateId| -> Vec<WitnessStep> {
        let mut steps = Vec::new();
        let mut cur = q;
        while let Some((p, e, s)) = parent[cur as usize] {
            steps.push(WitnessStep {
                env: env_names(e),
                behaviour: model.behaviour_name(slot_behaviour(s)).to_string(),
                state: cur,
            });
            cur = p;
        }
        steps.reverse();
        steps
    };

    let mut violations = Vec::new();
    let (mut pairs_plan, mut pairs_deadlock) = (0, 0);
    let mut chosen = vec![false; slots];
    let mut buf = PlanBuf::new(n);
    // `seen`: reachable with legal letters (without groups exactly `model.is_reachable`).
    let reachable = |q: StateId| seen[q as usize];
    for q in 0..n as StateId {
        budget.check()?;
        if !reachable(q) {
            continue;
        }
        for e in (0..envs).filter(|&e| legal[e]) {
            if model.plan_distance(e, q).is_none() {
                pairs_deadlock += 1;
                violations.push(Violation {
                    state: q,
                    env: env_names(e),
                    witness: witness(q),
                    planner_witness: None,
                });
                continue;
            }
            pairs_plan += 1;
            for r in 0..slots as u16 {
                model.write_plan(e, q, r, &mut buf);
                for &s in buf.prefix_slots.iter().chain(&buf.cycle_slots) {
                    chosen[s as usize] = true;
                }
            }
        }
    }
    let never_chosen = (0..model.controllables().len())
        .filter(|&i| !chosen[i + 1])
        .map(|i| model.controllables()[i].clone())
        .collect();

    // Emptiness: an accepting state reachable from the initial state and on a cycle.
    let any_letter = |_q: usize, _k: usize| true;
    let one_hot = |q: usize, k: usize| {
        (0..envs).any(|e| legal[e] && model.slot_mask(q, k, model.env_valuation(e)) != 0)
    };
    let unsatisfiable = !has_accepting_lasso(model, &any_letter);
    let unsatisfiable_one_hot = !has_accepting_lasso(model, &one_hot);

    // Propositions that never matter: no reachable label depends on them.
    let full_reach = aut.reachable();
    let mut unused = Vec::new();
    for name in model.uncontrollables().iter().chain(model.controllables()) {
        let matters = aut.ap_index(name).is_some_and(|i| {
            aut.states
                .iter()
                .enumerate()
                .filter(|(q, _)| full_reach[*q])
                .any(|(_, s)| s.edges.iter().any(|e| depends_on(&e.label, i)))
        });
        if !matters {
            unused.push(name.clone());
        }
    }

    budget.check()?;
    let closed = closed_loop(model, budget)?;
    let mut closed_loop_deadlocks = 0;
    for v in &mut violations {
        let e = model.env_index(
            model.env_from_bools(
                &model
                    .uncontrollables()
                    .iter()
                    .map(|u| v.env.contains(u))
                    .collect::<Vec<_>>(),
            ),
        );
        if let Some(path) = closed.deadlocks.get(&(v.state, e)) {
            v.planner_witness = Some(path.iter().map(|&e| env_names(e)).collect());
            closed_loop_deadlocks += 1;
        }
    }

    Ok(Analysis {
        states: n,
        reachable_states: (0..n as StateId).filter(|&q| reachable(q)).count(),
        env_valuations: legal.iter().filter(|&&l| l).count(),
        legal_env_only: model.has_exclusive_groups(),
        pairs_plan,
        pairs_deadlock,
        assumption1: violations.is_empty(),
        violations,
        unsatisfiable,
        unsatisfiable_one_hot,
        unused_propositions: unused,
        never_chosen,
        closed_loop_configs: closed.configs,
        closed_loop_exhaustive: closed.exhaustive,
        closed_loop_deadlocks,
    })
}

struct ClosedLoop {
    configs: usize,
    exhaustive: bool,
    /// (committed state, env index) → σ_u index sequence reaching it.
    deadlocks: HashMap<(StateId, usize), Vec<usize>>,
}

/// Breadth-first search over the planner's own configurations: at each tick
/// the environment picks any σ_u it can produce, the planner chooses and steps.
/// A configuration where `choose` holds is a deadlock the environment can force.
fn closed_loop(model: &PlannerModel, budget: &Budget) -> Result<ClosedLoop, Exhausted> {
    // One configuration in `nodes` and `index` (two copies of the state, its
    // heap part, the hash slot).
    let node_bytes = 2 * std::mem::size_of::<PlannerState>() + 64;
    let envs = model.num_envs();
    let legal = model.env_legality();
    let mut index: HashMap<PlannerState, usize> = HashMap::new();
    let mut nodes: Vec<(PlannerState, Option<(usize, usize)>)> = Vec::new();
    let start = PlannerState::new(model);
    index.insert(start.clone(), 0);
    nodes.push((start, None));
    let mut deadlocks = HashMap::new();
    let mut exhaustive = true;
    let mut i = 0;
    while i < nodes.len() {
        budget.check()?;
        for e in (0..envs).filter(|&e| legal[e]) {
            let v = model.env_valuation(e);
            let st = &nodes[i].0;
            let b = st.choose(model, v);
            if b == PlannedBehaviour::Hold {
                let key = (st.state(), e);
                if let std::collections::hash_map::Entry::Vacant(slot) = deadlocks.entry(key) {
                    let mut path = vec![e];
                    let mut cur = i;
                    while let Some((p, pe)) = nodes[cur].1 {
                        path.push(pe);
                        cur = p;
                    }
                    path.reverse();
                    slot.insert(path);
                }
                continue;
            }
            let mut next = st.clone();
            next.step(model, v, model.behaviour_letter(b));
            if index.contains_key(&next) {
                continue;
            }
            if nodes.len() >= MAX_CLOSED_LOOP_CONFIGS {
                exhaustive = false;
                continue;
            }
            budget.charge(node_bytes)?;
            index.insert(next.clone(), nodes.len());
            nodes.push((next, Some((i, e))));
        }
        i += 1;
    }
    Ok(ClosedLoop {
        configs: nodes.len(),
        exhaustive,
        deadlocks,
    })
}

/// The (state, σ_u) pairs the attached strategy wins from, for reports (`rtlplan plan
/// --all`'s `winning`).
#[derive(Clone, Debug)]
pub struct StrategyPairs {
    /// `[q * num_envs + e]`.
    pub wins: Vec<bool>,
    /// The search of a counting strategy's plays covered every configuration (always true
    /// for the other strategies); false when cut by the bound or by `cancelled`.
    pub exhaustive: bool,
}

impl StrategyPairs {
    pub fn wins(&self, envs: usize, q: StateId, e: usize) -> bool {
        self.wins[q as usize * envs + e]
    }
}

/// Which (state, σ_u index) pairs the model's attached strategy wins from. With a Büchi
/// [`crate::StrategyTable`]: its winning pairs. With a counting strategy (bounded synthesis
/// on the negation, which wins from histories, not from automaton states): the pairs its
/// guaranteed plays meet, i.e. some configuration of a Mealy run from the initial state
/// (the environment playing any σ_u it can produce, the planner choosing, then stepping)
/// whose counting node is safe is committed to `q` (the state its plan runs from), with
/// `e` the σ_u played next; from there the strategy wins. A pair it never meets reads
/// false even where another history would win. The search is bounded like
/// the closed loop's ([`MAX_CLOSED_LOOP_CONFIGS`]) and stops when `cancelled` says so (a
/// request's budget: the search costs up to the bound times the σ_u count in planner steps).
/// With a parity strategy (the parity game on the determinized automaton, whose memory is the
/// DPA state): the same search, a play guaranteed while its DPA state is in the robot's
/// region. Without a strategy: none.
pub fn strategy_pairs(model: &PlannerModel, cancelled: &dyn Fn() -> bool) -> StrategyPairs {
    let (n, envs) = (model.num_states(), model.num_envs());
    let mut wins = vec![false; n * envs];
    if let Some(st) = model.strategy() {
        for q in 0..n as StateId {
            for e in 0..envs {
                wins[q as usize * envs + e] = model.env_legal(e) && st.wins(q, e);
            }
        }
        return StrategyPairs {
            wins,
            exhaustive: true,
        };
    }
    if model.counting_strategy().is_none() && model.parity_strategy().is_none() {
        return StrategyPairs {
            wins,
            exhaustive: true,
        };
    }
    // A parity strategy (attached alone, when only the parity game decided) guarantees a play
    // while its DPA memory is in the robot's region; a counting strategy while its counting
    // function stays safe.
    let guaranteed = |st: &PlannerState| {
        if model.parity_strategy().is_some() {
            st.parity_guaranteed(model)
        } else {
            st.counting_guaranteed()
        }
    };
    let legal = model.env_legality();
    let start = PlannerState::new(model);
    let mut index: std::collections::HashSet<PlannerState> = [start.clone()].into();
    let mut queue = VecDeque::from([start]);
    let mut exhaustive = true;
    while let Some(st) = queue.pop_front() {
        if !guaranteed(&st) {
            continue;
        }
        if cancelled() {
            exhaustive = false;
            break;
        }
        for e in (0..envs).filter(|&e| legal[e]) {
            wins[st.state() as usize * envs + e] = true;
            let v = model.env_valuation(e);
            let b = st.choose(model, v);
            let mut next = st.clone();
            next.step(model, v, model.behaviour_letter(b));
            if index.contains(&next) {
                continue;
            }
            if index.len() >= MAX_CLOSED_LOOP_CONFIGS {
                exhaustive = false;
                continue;
            }
            index.insert(next.clone());
            queue.push_back(next);
        }
    }
    StrategyPairs { wins, exhaustive }
}

/// Is there an accepting state reachable from the initial state that reaches
/// itself, using only the edges `usable(state, edge index)` allows?
fn has_accepting_lasso(model: &PlannerModel, usable: &dyn Fn(usize, usize) -> bool) -> bool {
    let aut = model.automaton();
    let n = aut.num_states();
    let reach_from = |start: &[StateId]| -> Vec<bool> {
        let mut seen = vec![false; n];
        let mut stack: Vec<StateId> = start.to_vec();
        while let Some(q) = stack.pop() {
            for (k, e) in aut.states[q as usize].edges.iter().enumerate() {
                if usable(q as usize, k) && !seen[e.dst as usize] {
                    seen[e.dst as usize] = true;
                    stack.push(e.dst);
                }
            }
        }
        seen
    };
    let mut from_init = reach_from(&[aut.initial]);
    from_init[aut.initial as usize] = true;
    (0..n).any(|a| aut.states[a].accepting && from_init[a] && reach_from(&[a as StateId])[a])
}

/// Does the Boolean function of `label` change with AP `ap` (semantically)?
pub(crate) fn depends_on(label: &Label, ap: usize) -> bool {
    let bit = 1u64 << ap;
    if label.support() & bit == 0 {
        return false;
    }
    let hi = cofactor(label.cubes(), bit, true);
    let lo = cofactor(label.cubes(), bit, false);
    !(covers(&hi, &lo) && covers(&lo, &hi))
}

/// Cubes of `f` restricted to `ap = val`, with the literal removed.
fn cofactor(f: &[Cube], bit: u64, val: bool) -> Vec<Cube> {
    f.iter()
        .filter(|c| {
            if val {
                c.neg & bit == 0
            } else {
                c.pos & bit == 0
            }
        })
        .map(|c| Cube {
            pos: c.pos & !bit,
            neg: c.neg & !bit,
        })
        .collect()
}

/// Does the cover `g` contain every letter of the cover `f`?
fn covers(g: &[Cube], f: &[Cube]) -> bool {
    f.iter().all(|&c| {
        // c ⊆ g  iff  g cofactored by c is a tautology.
        let restricted: Vec<Cube> = g
            .iter()
            .filter(|d| d.intersects(c))
            .map(|d| Cube {
                pos: d.pos & !c.support(),
                neg: d.neg & !c.support(),
            })
            .collect();
        tautology(&restricted)
    })
}

/// Is the cover true on every letter? (Shannon expansion on the support.)
fn tautology(f: &[Cube]) -> bool {
    if f.iter().any(|c| c.support() == 0) {
        return true;
    }
    let support = f.iter().fold(0u64, |m, c| m | c.support());
    if f.is_empty() || support == 0 {
        return false;
    }
    let bit = 1u64 << support.trailing_zeros();
    tautology(&cofactor(f, bit, true)) && tautology(&cofactor(f, bit, false))
}

/// Names of the behaviours of a lasso, for reports.
pub fn behaviour_names(model: &PlannerModel, bs: &[PlannedBehaviour]) -> Vec<String> {
    bs.iter()
        .map(|&b| model.behaviour_name(b).to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lit(ap: usize, pos: bool) -> Cube {
        Cube::literal(ap, pos)
    }

    #[test]
    fn semantic_dependence() {
        // a | (!a & b) == a | b: depends on a and b, not on c.
        let l = Label::from_cubes([lit(0, true), lit(0, false).and(lit(1, true)).unwrap()]);
        assert!(depends_on(&l, 0));
        assert!(depends_on(&l, 1));
        assert!(!depends_on(&l, 2));
        // (a & b) | (!a & b) == b: syntactically mentions a, semantically not.
        let l = Label::from_cubes([
            lit(0, true).and(lit(1, true)).unwrap(),
            lit(0, false).and(lit(1, true)).unwrap(),
        ]);
        assert!(!depends_on(&l, 0));
        assert!(depends_on(&l, 1));
        // Differential against brute force on random covers over 4 APs.
        let mut seed = 0x1234_5678u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..2000 {
            let mut l = Label::ff();
            for _ in 0..(next() % 4 + 1) {
                let mut c = Cube::TRUE;
                for ap in 0..4 {
                    match next() % 3 {
                        0 => c = c.and(lit(ap, true)).unwrap(),
                        1 => c = c.and(lit(ap, false)).unwrap(),
                        _ => {}
                    }
                }
                l.add_cube(c);
            }
            for ap in 0..4 {
                let brute = (0..16u64).any(|v| l.eval(v) != l.eval(v ^ (1 << ap)));
                assert_eq!(depends_on(&l, ap), brute, "{l:?} ap {ap}");
            }
        }
    }
}
