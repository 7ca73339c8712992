//! Direct simulation on transition-based automata, applied before
//! degeneralization (Spot reduces the TGBA, not the state-based result:
//! Babiak et al. 2013 §6; the relation is the transition-based direct
//! simulation of Etessami & Holzmann 2000 / Somenzi & Bloem 2000 with marks
//! compared by inclusion).
//!
//! `p` simulates `q` when every edge `q -σ,M-> q'` is matched by some
//! `p -σ,M'-> p'` with `M ⊆ M'` and `p'` simulating `q'`. The quotient by
//! mutual simulation keeps each representative's edges; an edge loses the
//! letters of a sibling that leads to a simulating state with more marks.

use std::time::Instant;

use super::tgba::Tgba;
use crate::label::Label;
use crate::reduce::letters::{Letters, subset};

/// The deadline passed before the pass finished.
#[derive(Debug)]
pub struct Expired;

/// `rel[q][p]`: p simulates q. `Ok(None)` when the label support is too large
/// to enumerate (the pass is then skipped). The refinement is quadratic in
/// states per round, so the clock is read once per row.
fn simulation(t: &Tgba, deadline: Option<Instant>) -> Result<Option<Vec<Vec<bool>>>, Expired> {
    let n = t.states.len();
    if n > 3000 {
        return Ok(None);
    }
    let Some(letters) = Letters::over(t.states.iter().flatten().map(|e| &e.label)) else {
        return Ok(None);
    };
    let sets: Vec<Vec<Vec<u64>>> = t
        .states
        .iter()
        .map(|es| es.iter().map(|e| letters.set(&e.label)).collect())
        .collect();
    let mut rel = vec![vec![true; n]; n];
    // A simulating state enables at least the letters of the simulated one.
    let enabled: Vec<Vec<u64>> = sets
        .iter()
        .map(|es| {
            let mut u = vec![0u64; letters.words];
            for e in es {
                u.iter_mut().zip(e).for_each(|(w, x)| *w |= x);
            }
            u
        })
        .collect();
    for q in 0..n {
        for p in 0..n {
            rel[q][p] = subset(&enabled[q], &enabled[p]);
        }
    }
    let mut cover = vec![0u64; letters.words];
    let mut changed = true;
    while changed {
        changed = false;
        for q in 0..n {
            if deadline.is_some_and(|d| Instant::now() > d) {
                return Err(Expired);
            }
            for p in 0..n {
                if p == q || !rel[q][p] {
                    continue;
                }
                let ok = t.states[q].iter().enumerate().all(|(i, e)| {
                    cover.iter_mut().for_each(|w| *w = 0);
                    for (j, f) in t.states[p].iter().enumerate() {
                        if e.marks & !f.marks == 0 && rel[e.dst as usize][f.dst as usize] {
                            for (w, x) in cover.iter_mut().zip(&sets[p][j]) {
                                *w |= x;
                            }
                        }
                    }
                    subset(&sets[q][i], &cover)
                });
                if !ok {
                    rel[q][p] = false;
                    changed = true;
                }
            }
        }
    }
    Ok(Some(rel))
}

/// Quotient by mutual direct simulation, then prune little brothers.
/// Preserves the language and determinism. `Err` when `deadline` passes first.
pub fn reduce_tgba(t: &Tgba, deadline: Option<Instant>) -> Result<Tgba, Expired> {
    let Some(rel) = simulation(t, deadline)? else {
        return Ok(t.clone());
    };
    let n = t.states.len();
    let mut class = vec![usize::MAX; n];
    let mut reps = Vec::new();
    for q in 0..n {
        if class[q] != usize::MAX {
            continue;
        }
        class[q] = reps.len();
        for (p, c) in class.iter_mut().enumerate().skip(q + 1) {
            if *c == usize::MAX && rel[p][q] && rel[q][p] {
                *c = reps.len();
            }
        }
        reps.push(q);
    }
    let mut out = Tgba {
        aps: t.aps.clone(),
        num_sets: t.num_sets,
        states: vec![Vec::new(); reps.len()],
        initial: class[t.initial as usize] as u32,
    };
    for (c, &r) in reps.iter().enumerate() {
        for e in &t.states[r] {
            out.add_edge(
                c as u32,
                class[e.dst as usize] as u32,
                e.label.clone(),
                e.marks,
            );
        }
    }
    // Little brothers, with the relation mapped to classes.
    let sim = |p: usize, q: usize| rel[q][p];
    let mut pruned = out.clone();
    for (s, es) in out.states.iter().enumerate() {
        for (i, e1) in es.iter().enumerate() {
            let mut label: Label = e1.label.clone();
            for (j, e2) in es.iter().enumerate() {
                let (q1, q2) = (reps[e1.dst as usize], reps[e2.dst as usize]);
                let dominates = sim(q2, q1) && e1.marks & !e2.marks == 0;
                let dominated_back = sim(q1, q2) && e2.marks & !e1.marks == 0;
                if i != j && dominates && !dominated_back {
                    label = label.minus(&e2.label);
                }
            }
            pruned.states[s][i].label = label;
        }
        pruned.states[s].retain(|e| !e.label.is_false());
    }
    Ok(pruned)
}
