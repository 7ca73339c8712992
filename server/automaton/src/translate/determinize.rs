//! A determinization *attempt*: breakpoint subset construction with a
//! simulation antichain, kept only when an exact language check confirms it.
//!
//! The construction is the breakpoint idea of Miyano & Hayashi (1984), used for
//! NBA → DBA attempts on simulation-reduced automata as in Spot's
//! `tba_determinize` / WDBA minimisation (Dax, Eisinger, Klaedtke, ATVA 2007,
//! which likewise keep a powerset result only after an equivalence check):
//! a macro-state is a pair `(S, B)`, `S` the current states (an antichain under
//! direct simulation: a state simulated by another member adds no word), `B ⊆ S`
//! the states reached through an accepting state since the last breakpoint;
//! a transition is accepting, and resets `B`, when `B` catches up with `S`.
//!
//! Soundness holds for every NBA (König's lemma: between breakpoints each member
//! has an ancestor path through an accepting state, so infinitely many
//! breakpoints give an accepting run). Completeness does not (a member that
//! lives forever without accepting blocks the breakpoint), hence
//! [`includes`]: `L(nba) ⊆ L(dba)` is decided on the product of the NBA with the
//! DBA's co-Büchi complement, and the caller keeps the DBA only if it holds.

use std::collections::HashMap;
use std::time::Instant;

use super::tgba::{Tgba, accepting_scc_exists, scc_ids};
use crate::buchi::Automaton;
use crate::label::Label;
use crate::reduce::Simulation;

/// Breakpoint subset construction of `nba` (state-based); `None` when more than
/// `max_states` macro-states would be needed or the deadline passes. The result
/// has one acceptance set (mark bit 0) on its accepting transitions.
pub fn determinize(
    nba: &Automaton,
    sim: &Simulation,
    max_states: usize,
    deadline: Option<Instant>,
) -> Option<Tgba> {
    type Key = (Vec<u32>, Vec<u32>);
    let mut index: HashMap<Key, u32> = HashMap::new();
    let mut keys: Vec<Key> = Vec::new();
    let init: Key = (vec![nba.initial], Vec::new());
    index.insert(init.clone(), 0);
    keys.push(init);
    let mut out = Tgba {
        aps: nba.aps.clone(),
        num_sets: 1,
        states: vec![Vec::new()],
        initial: 0,
    };
    let mut i = 0;
    while i < keys.len() {
        if deadline.is_some_and(|d| Instant::now() > d) {
            return None;
        }
        let (s, b) = keys[i].clone();
        let regions = letter_regions(nba, &s, 4096)?;
        for r in regions {
            let v = r.witness().expect("regions are non-empty");
            let mut succ: Vec<(u32, bool)> = Vec::new();
            for &q in &s {
                let from_b = b.binary_search(&q).is_ok();
                for d in nba.successors(q, v) {
                    let in_b = from_b || nba.states[d as usize].accepting;
                    match succ.iter_mut().find(|(x, _)| *x == d) {
                        Some((_, f)) => *f |= in_b,
                        None => succ.push((d, in_b)),
                    }
                }
            }
            if succ.is_empty() {
                continue;
            }
            // Antichain: drop members strictly simulated by another (ties: keep the lowest).
            let members: Vec<u32> = succ.iter().map(|&(d, _)| d).collect();
            succ.retain(|&(d, _)| {
                !members.iter().any(|&p| {
                    p != d
                        && sim.simulates(p as usize, d as usize)
                        && (!sim.simulates(d as usize, p as usize) || p < d)
                })
            });
            succ.sort_unstable();
            let s2: Vec<u32> = succ.iter().map(|&(d, _)| d).collect();
            let b2: Vec<u32> = succ.iter().filter(|&&(_, f)| f).map(|&(d, _)| d).collect();
            let accepting = b2.len() == s2.len();
            let key = (s2, if accepting { Vec::new() } else { b2 });
            let dst = match index.get(&key) {
                Some(&d) => d,
                None => {
                    if keys.len() >= max_states {
                        return None;
                    }
                    let d = keys.len() as u32;
                    index.insert(key.clone(), d);
                    keys.push(key);
                    out.states.push(Vec::new());
                    d
                }
            };
            out.add_edge(i as u32, dst, r, u64::from(accepting));
        }
        i += 1;
    }
    Some(out)
}

/// Letter regions of the macro-state `members`: the atoms of the labels of
/// their out-edges (a partition of all letters; every letter of one region
/// enables the same edges). `None` beyond `max` regions.
pub(super) fn letter_regions(nba: &Automaton, members: &[u32], max: usize) -> Option<Vec<Label>> {
    let mut regions = vec![Label::tt()];
    for &q in members {
        for e in &nba.states[q as usize].edges {
            let mut next = Vec::with_capacity(regions.len() * 2);
            for r in &regions {
                let inside = r.and(&e.label);
                if inside.is_false() {
                    next.push(r.clone());
                    continue;
                }
                let outside = r.minus(&e.label);
                let mut inside = inside;
                inside.compact();
                next.push(inside);
                if !outside.is_false() {
                    next.push(outside);
                }
            }
            regions = next;
            if regions.len() > max {
                return None;
            }
        }
    }
    Some(regions)
}

/// Is `L(nba) ⊆ L(dba)`? `dba` must be deterministic with one acceptance set.
/// Searches the product for a reachable cycle through an accepting NBA state
/// that avoids the DBA's accepting transitions. `None` when the product
/// outgrows `max_nodes` or `deadline` passes first.
pub fn includes(
    dba: &Tgba,
    nba: &Automaton,
    max_nodes: usize,
    deadline: Option<Instant>,
) -> Option<bool> {
    // Explore the reachable product only (every node found is reachable); keep
    // the edges that avoid the DBA's accepting transitions.
    let mut id: HashMap<(u32, u32), usize> = HashMap::new();
    let mut nodes: Vec<(u32, u32)> = Vec::new();
    let mut kept: Vec<Vec<(usize, u64)>> = Vec::new();
    let root = (nba.initial, dba.initial);
    id.insert(root, 0);
    nodes.push(root);
    let mut i = 0;
    while i < nodes.len() {
        if i.is_multiple_of(1024) && deadline.is_some_and(|d| Instant::now() > d) {
            return None;
        }
        let (q, d) = nodes[i];
        let mark = u64::from(nba.states[q as usize].accepting);
        let mut k_out = Vec::new();
        for e in &nba.states[q as usize].edges {
            for f in &dba.states[d as usize] {
                if !e.label.intersects(&f.label) {
                    continue;
                }
                let key = (e.dst, f.dst);
                let w = match id.get(&key) {
                    Some(&w) => w,
                    None => {
                        if nodes.len() >= max_nodes {
                            return None;
                        }
                        id.insert(key, nodes.len());
                        nodes.push(key);
                        nodes.len() - 1
                    }
                };
                if f.marks & 1 == 0 {
                    k_out.push((w, mark));
                }
            }
        }
        kept.push(k_out);
        i += 1;
    }
    let reach = vec![true; nodes.len()];
    let sccs = scc_ids(&kept);
    Some(!accepting_scc_exists(&kept, &sccs, &reach, 1, |_| true))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reduce::direct_simulation;
    use crate::{TranslateOptions, translate};
    use rand::{RngExt, SeedableRng};
    use rtlplan_logic::random;

    /// The breakpoint construction alone is sound (accepts a subset of the
    /// NBA's language), and `includes` detects when it is not complete.
    #[test]
    fn breakpoint_dba_is_sound_and_inclusion_is_decided() {
        let names = ["a", "b", "c"];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let opts = TranslateOptions {
            determinize: false,
            aps: Some(names.iter().map(|s| s.to_string()).collect()),
            ..Default::default()
        };
        let (mut tried, mut complete, mut incomplete) = (0, 0, 0);
        for _ in 0..300 {
            let size = rng.random_range(2..=12);
            let f = random::formula(&mut rng, &names, size);
            let nba = translate(&f, &opts).unwrap();
            if nba.is_deterministic() {
                continue;
            }
            let sim = direct_simulation(&nba);
            let Some(d) = determinize(&nba, &sim, 400, None) else {
                continue;
            };
            tried += 1;
            let mut missed = false;
            for _ in 0..30 {
                let (u, v) = random::lasso_word(&mut rng, 3, 3, 3);
                let (x, y) = (d.accepts_lasso(&u, &v), nba.accepts_lasso(&u, &v));
                assert!(!x || y, "{f}: DBA accepts {u:?} {v:?}, NBA does not");
                missed |= y && !x;
            }
            match includes(&d, &nba, 1 << 20, None) {
                Some(true) => {
                    complete += 1;
                    assert!(!missed, "{f}: inclusion claimed but a word is missed");
                }
                _ => incomplete += 1,
            }
        }
        assert!(
            tried > 50 && complete > 10 && incomplete > 10,
            "{tried} {complete} {incomplete}"
        );
    }
}
