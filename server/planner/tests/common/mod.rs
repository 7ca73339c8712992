//! Shared test helpers: reference data, hand-built automata, and an
//! independent checker of plans that uses only the automaton (not the tables).
#![allow(dead_code)]

use std::collections::VecDeque;

use rtlplan_automaton::{Automaton, Cube, Label, StateId, Valuation, parse_hoa};
use rtlplan_planner::{Lasso, PlannedBehaviour, PlannerModel};

/// The authors' automaton `name`, or None when the reference data is absent (skip).
pub fn authors(name: &str) -> Option<Automaton> {
    let text = rtlplan_testdata::read_to_string(&format!("automata/{name}"))?;
    Some(parse_hoa(&text).unwrap_or_else(|e| panic!("{name}: {e}")))
}

/// The partition the authors used: a..e controllable, the rest uncontrollable; None when the
/// reference data is absent (skip).
pub fn authors_model(name: &str) -> Option<PlannerModel> {
    let aut = authors(name)?;
    let ctrl = ["a", "b", "c", "d", "e"];
    let unc: Vec<&str> = aut
        .aps
        .iter()
        .map(|s| s.as_str())
        .filter(|a| !ctrl.contains(a))
        .collect();
    let unc: Vec<String> = unc.iter().map(|s| s.to_string()).collect();
    let unc: Vec<&str> = unc.iter().map(|s| s.as_str()).collect();
    Some(PlannerModel::new(aut.clone(), &unc, &ctrl).unwrap())
}

pub fn cube(lits: &[(usize, bool)]) -> Label {
    Label::from_cubes([lits.iter().fold(Cube::TRUE, |c, &(ap, pos)| {
        c.and(Cube::literal(ap, pos)).unwrap()
    })])
}

/// Paper Fig. 3: G(h -> s) & G(!h -> F p) over APs h, s, p (2 states, 0 accepting).
pub fn fig3() -> Automaton {
    let mut a = Automaton::new(vec!["h".into(), "s".into(), "p".into()], 2);
    let (h, s, p) = (0, 1, 2);
    a.states[0].accepting = true;
    let ok = cube(&[(h, true), (s, true)]).or(&cube(&[(h, false)]));
    a.add_edge(
        0,
        0,
        cube(&[(h, true), (s, true)]).or(&cube(&[(h, false), (p, true)])),
    );
    a.add_edge(0, 1, cube(&[(h, false), (p, false)]));
    a.add_edge(1, 0, ok.and(&cube(&[(p, true)])));
    a.add_edge(1, 1, ok.and(&cube(&[(p, false)])));
    a
}

/// Letter of a behaviour under σ_u.
pub fn letter(model: &PlannerModel, sigma_u: Valuation, b: PlannedBehaviour) -> Valuation {
    sigma_u | model.behaviour_letter(b)
}

/// Successors of `q` in the one-hot σ_u-filtered graph, by brute force over behaviours.
pub fn filtered_succ(model: &PlannerModel, sigma_u: Valuation, q: StateId) -> Vec<StateId> {
    let aut = model.automaton();
    let mut behaviours = vec![PlannedBehaviour::Idle];
    behaviours.extend((0..model.controllables().len()).map(PlannedBehaviour::Run));
    let mut out = Vec::new();
    for e in &aut.states[q as usize].edges {
        if behaviours
            .iter()
            .any(|&b| e.label.eval(letter(model, sigma_u, b)))
        {
            out.push(e.dst);
        }
    }
    out
}

/// BFS distances from `from` in the filtered graph.
pub fn distances(model: &PlannerModel, sigma_u: Valuation, from: StateId) -> Vec<Option<usize>> {
    let n = model.num_states();
    let mut d = vec![None; n];
    d[from as usize] = Some(0);
    let mut queue = VecDeque::from([from]);
    while let Some(q) = queue.pop_front() {
        for s in filtered_succ(model, sigma_u, q) {
            if d[s as usize].is_none() {
                d[s as usize] = Some(d[q as usize].unwrap() + 1);
                queue.push_back(s);
            }
        }
    }
    d
}

/// Independent shortest-path facts of one filtered graph (all-pairs BFS).
pub struct Reference {
    pub sigma_u: Valuation,
    /// `dist[q][t]`: BFS distance from q to t.
    pub dist: Vec<Vec<Option<usize>>>,
    /// Shortest cycle length through each accepting state (None: not on a cycle).
    pub cycle: Vec<Option<usize>>,
}

impl Reference {
    pub fn new(model: &PlannerModel, sigma_u: Valuation) -> Reference {
        let n = model.num_states();
        let aut = model.automaton();
        let dist: Vec<_> = (0..n as StateId)
            .map(|q| distances(model, sigma_u, q))
            .collect();
        let cycle = (0..n)
            .map(|a| {
                if !aut.states[a].accepting {
                    return None;
                }
                filtered_succ(model, sigma_u, a as StateId)
                    .into_iter()
                    .filter_map(|s| dist[s as usize][a].map(|d| d + 1))
                    .min()
            })
            .collect();
        Reference {
            sigma_u,
            dist,
            cycle,
        }
    }

    /// Shortest distance from `q` to an accepting state on a cycle.
    pub fn distance(&self, q: StateId) -> Option<usize> {
        (0..self.cycle.len())
            .filter(|&a| self.cycle[a].is_some())
            .filter_map(|a| self.dist[q as usize][a])
            .min()
    }
}

/// Check that `plan` from `q` is a real lasso of the filtered graph: each
/// edge exists and its label holds on σ_u plus the planned behaviour's letter,
/// the prefix ends in an accepting state, the cycle returns to it, and both
/// parts are shortest. Returns a description of the first problem.
pub fn check_lasso(
    model: &PlannerModel,
    r: &Reference,
    q: StateId,
    plan: &Lasso,
) -> Result<(), String> {
    let aut = model.automaton();
    let sigma_u = r.sigma_u;
    let edge_ok = |s: StateId, t: StateId, b: PlannedBehaviour| {
        aut.states[s as usize]
            .edges
            .iter()
            .any(|e| e.dst == t && e.label.eval(letter(model, sigma_u, b)))
    };
    if plan.prefix.first() != Some(&q) {
        return Err(format!("prefix does not start at {q}: {:?}", plan.prefix));
    }
    if plan.prefix_behaviours.len() + 1 != plan.prefix.len()
        || plan.cycle_behaviours.len() + 1 != plan.cycle.len()
    {
        return Err("one behaviour per edge expected".into());
    }
    for (w, b) in plan.prefix.windows(2).zip(&plan.prefix_behaviours) {
        if !edge_ok(w[0], w[1], *b) {
            return Err(format!(
                "prefix edge {} -> {} with {b:?} not enabled",
                w[0], w[1]
            ));
        }
    }
    let a = *plan.prefix.last().unwrap();
    if !aut.states[a as usize].accepting {
        return Err(format!("prefix ends in non-accepting {a}"));
    }
    if plan.cycle.len() < 2 || plan.cycle[0] != a || *plan.cycle.last().unwrap() != a {
        return Err(format!("cycle {:?} does not return to {a}", plan.cycle));
    }
    for (w, b) in plan.cycle.windows(2).zip(&plan.cycle_behaviours) {
        if !edge_ok(w[0], w[1], *b) {
            return Err(format!(
                "cycle edge {} -> {} with {b:?} not enabled",
                w[0], w[1]
            ));
        }
    }
    if plan.behaviours_all().any(|b| b == PlannedBehaviour::Hold) {
        return Err("hold inside a plan".into());
    }
    let want = r.distance(q);
    if want != Some(plan.prefix.len() - 1) {
        return Err(format!(
            "prefix length {} but the shortest is {want:?}",
            plan.prefix.len() - 1
        ));
    }
    if r.cycle[a as usize] != Some(plan.cycle.len() - 1) {
        return Err(format!(
            "cycle length {} not shortest ({:?})",
            plan.cycle.len() - 1,
            r.cycle[a as usize]
        ));
    }
    Ok(())
}

pub trait AllBehaviours {
    fn behaviours_all(&self) -> impl Iterator<Item = PlannedBehaviour> + '_;
}

impl AllBehaviours for Lasso {
    fn behaviours_all(&self) -> impl Iterator<Item = PlannedBehaviour> + '_ {
        self.prefix_behaviours
            .iter()
            .chain(&self.cycle_behaviours)
            .copied()
    }
}
