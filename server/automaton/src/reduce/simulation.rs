//! Direct simulation and the two reductions it justifies.
//!
//! Direct simulation (Dill, Hu, Wong-Toi 1991; used for Büchi reduction by
//! Etessami & Holzmann 2000 and Somenzi & Bloem 2000): `p` simulates `q` when
//! `q` accepting implies `p` accepting and every edge `q -σ-> q'` is matched by
//! an edge `p -σ-> p'` with `p'` simulating `q'`. Then `L(q) ⊆ L(p)`, and
//! - quotienting by mutual simulation, keeping the representative's edges,
//!   preserves the language (and determinism);
//! - an edge `p -L1-> q1` may lose the letters of a sibling `p -L2-> q2` with
//!   `q2` strictly simulating `q1` ("little brothers", Somenzi & Bloem §4).
//!
//! Only *direct* simulation is used: ANCHORS.md records that Spot's reductions
//! with weaker (state-based delayed / fair) relations produced wrong automata,
//! and the little-brother argument only holds for direct simulation.

use std::time::Instant;

use super::letters::{Letters, subset};
use crate::buchi::Automaton;
use crate::label::Label;

/// `rel[q][p]`: p simulates q.
pub struct Simulation {
    pub rel: Vec<Vec<bool>>,
}

impl Simulation {
    pub fn simulates(&self, p: usize, q: usize) -> bool {
        self.rel[q][p]
    }
    /// Mutual simulation.
    pub fn equivalent(&self, p: usize, q: usize) -> bool {
        self.rel[q][p] && self.rel[p][q]
    }
}

/// Largest direct simulation, by fixpoint refinement from the acceptance
/// preorder. Labels are compared as explicit letter sets when the support is
/// small (see [`super::letters`]), as cube covers otherwise.
pub fn direct_simulation(a: &Automaton) -> Simulation {
    simulation_with(a, Letters::of(a), None).expect("no deadline")
}

/// [`direct_simulation`], or `None` when `deadline` passes first (the
/// refinement is quadratic in states per round; the clock is read per row).
pub fn direct_simulation_until(a: &Automaton, deadline: Option<Instant>) -> Option<Simulation> {
    simulation_with(a, Letters::of(a), deadline)
}

fn simulation_with(
    a: &Automaton,
    letters: Option<Letters>,
    deadline: Option<Instant>,
) -> Option<Simulation> {
    let n = a.num_states();
    let mut rel: Vec<Vec<bool>> = (0..n)
        .map(|q| {
            (0..n)
                .map(|p| !a.states[q].accepting || a.states[p].accepting)
                .collect()
        })
        .collect();
    let sets: Option<Vec<Vec<Vec<u64>>>> = letters.as_ref().map(|l| {
        a.states
            .iter()
            .map(|s| s.edges.iter().map(|e| l.set(&e.label)).collect())
            .collect()
    });
    // A simulating state enables at least the letters of the simulated one.
    if let Some(sets) = &sets {
        let enabled: Vec<Vec<u64>> = sets
            .iter()
            .map(|es| {
                let mut u = vec![0u64; letters.as_ref().map_or(0, |l| l.words)];
                for e in es {
                    u.iter_mut().zip(e).for_each(|(w, x)| *w |= x);
                }
                u
            })
            .collect();
        for q in 0..n {
            for p in 0..n {
                if rel[q][p] && !subset(&enabled[q], &enabled[p]) {
                    rel[q][p] = false;
                }
            }
        }
    }
    let mut cover_bits = vec![0u64; letters.as_ref().map_or(0, |l| l.words)];
    let mut changed = true;
    while changed {
        changed = false;
        for q in 0..n {
            if deadline.is_some_and(|d| Instant::now() > d) {
                return None;
            }
            for p in 0..n {
                if p == q || !rel[q][p] {
                    continue;
                }
                let ok = match &sets {
                    Some(sets) => a.states[q].edges.iter().enumerate().all(|(i, e)| {
                        cover_bits.iter_mut().for_each(|w| *w = 0);
                        for (j, f) in a.states[p].edges.iter().enumerate() {
                            if rel[e.dst as usize][f.dst as usize] {
                                for (w, x) in cover_bits.iter_mut().zip(&sets[p][j]) {
                                    *w |= x;
                                }
                            }
                        }
                        subset(&sets[q][i], &cover_bits)
                    }),
                    None => a.states[q].edges.iter().all(|e| {
                        let cover = Label::from_cubes(
                            a.states[p]
                                .edges
                                .iter()
                                .filter(|f| rel[e.dst as usize][f.dst as usize])
                                .flat_map(|f| f.label.cubes().iter().copied()),
                        );
                        e.label.implies(&cover)
                    }),
                };
                if !ok {
                    rel[q][p] = false;
                    changed = true;
                }
            }
        }
    }
    Some(Simulation { rel })
}

/// Merge mutually simulating states; each class keeps its representative's
/// (lowest index) edges, redirected to class representatives.
pub fn quotient(a: &Automaton, sim: &Simulation) -> Automaton {
    let n = a.num_states();
    let mut class = vec![usize::MAX; n];
    let mut reps = Vec::new();
    for q in 0..n {
        if class[q] != usize::MAX {
            continue;
        }
        class[q] = reps.len();
        for (p, c) in class.iter_mut().enumerate().skip(q + 1) {
            if *c == usize::MAX && sim.equivalent(p, q) {
                *c = reps.len();
            }
        }
        reps.push(q);
    }
    let mut out = Automaton::new(a.aps.clone(), reps.len());
    out.initial = class[a.initial as usize] as u32;
    for (c, &r) in reps.iter().enumerate() {
        out.states[c].accepting = a.states[r].accepting;
        for e in &a.states[r].edges {
            out.add_edge(c as u32, class[e.dst as usize] as u32, e.label.clone());
        }
    }
    for s in &mut out.states {
        for e in &mut s.edges {
            e.label.compact();
        }
    }
    out
}

/// Cut from each edge the letters of a sibling edge leading to a strictly
/// simulating state.
pub fn prune_little_brothers(a: &Automaton, sim: &Simulation) -> Automaton {
    let mut out = a.clone();
    for (s, state) in a.states.iter().enumerate() {
        for (i, e1) in state.edges.iter().enumerate() {
            let mut label = e1.label.clone();
            for (j, e2) in state.edges.iter().enumerate() {
                let (q1, q2) = (e1.dst as usize, e2.dst as usize);
                if i != j && sim.simulates(q2, q1) && !sim.simulates(q1, q2) {
                    label = label.minus(&e2.label);
                }
            }
            out.states[s].edges[i].label = label;
        }
        out.states[s].edges.retain(|e| !e.label.is_false());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::Cube;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn letter_sets_and_covers_give_the_same_relation() {
        let names = ["a", "b", "c", "d"];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let opts = crate::TranslateOptions {
            determinize: false,
            ..Default::default()
        };
        for _ in 0..300 {
            let size = rng.random_range(3..=15);
            let f = rtlplan_logic::random::formula(&mut rng, &names, size);
            let a = crate::translate::degeneralized_for_tests(&f, &opts);
            let x = simulation_with(&a, Letters::of(&a), None).unwrap();
            let y = simulation_with(&a, None, None).unwrap();
            assert_eq!(x.rel, y.rel, "{f}");
        }
    }

    #[test]
    fn merges_equivalent_states_and_prunes_little_brothers() {
        // 0 -a-> 1, 0 -a-> 2, 1 and 2 both accept everything (accepting self-loops),
        // 0 -true-> 3 where 3 loops non-accepting: 3 is simulated by 1.
        let a_lit = Label::from_cubes([Cube::literal(0, true)]);
        let mut a = Automaton::new(vec!["a".into()], 4);
        a.states[1].accepting = true;
        a.states[2].accepting = true;
        a.add_edge(0, 1, a_lit.clone());
        a.add_edge(0, 2, a_lit.clone());
        a.add_edge(0, 3, Label::tt());
        a.add_edge(1, 1, Label::tt());
        a.add_edge(2, 2, Label::tt());
        a.add_edge(3, 3, Label::tt());
        let sim = direct_simulation(&a);
        assert!(sim.equivalent(1, 2));
        assert!(sim.simulates(1, 3) && !sim.simulates(3, 1));
        let q = quotient(&a, &sim);
        assert_eq!(q.num_states(), 3);
        let sim = direct_simulation(&q);
        let p = prune_little_brothers(&q, &sim);
        assert!(p.is_deterministic(), "{p:?}");
        for w in [0u64, 1] {
            for pre in [vec![], vec![0], vec![1]] {
                assert_eq!(p.accepts_lasso(&pre, &[w]), a.accepts_lasso(&pre, &[w]));
            }
        }
    }
}
