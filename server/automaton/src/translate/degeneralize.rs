//! SCC-aware degeneralization: TGBA with `k` acceptance sets to a state-based
//! Büchi automaton.
//!
//! Follows Babiak, Badie, Duret-Lutz, Křetínský, Strejček (2013), "Compositional
//! approach to suspension and other improvements to LTL translation" (SPIN'13),
//! §5: the classic counter construction (states `(q, level)`, level `k` is
//! accepting; a transition advances the level past every consecutive set it
//! carries, "level skipping"), applied only inside accepting SCCs. States of
//! SCCs that cannot host an accepting cycle get a single non-accepting copy,
//! and on entering an accepting SCC the level of an already created copy is
//! reused ("level cache"), since any entry level is correct there.
//! Must not: reduce the result (the reduction passes do).

use std::collections::HashMap;
use std::time::Instant;

use super::TranslateError;
use super::tgba::{Tgba, graph, scc_ids};
use crate::buchi::Automaton;

/// Degeneralize `t` into a state-based Büchi automaton of at most `max_states` states.
pub fn degeneralize(
    t: &Tgba,
    max_states: usize,
    deadline: Option<(Instant, std::time::Duration)>,
) -> Result<Automaton, TranslateError> {
    let g = graph(t);
    let sccs = scc_ids(&g);
    let ncomp = sccs.iter().copied().max().map_or(0, |m| m + 1);
    let mut marks = vec![0u64; ncomp];
    let mut cyclic = vec![false; ncomp];
    for (v, es) in g.iter().enumerate() {
        for &(w, m) in es {
            if sccs[v] == sccs[w] {
                cyclic[sccs[v]] = true;
                marks[sccs[v]] |= m;
            }
        }
    }
    let all = t.all_sets();
    let accepting_scc: Vec<bool> = (0..ncomp)
        .map(|c| cyclic[c] && marks[c] & all == all)
        .collect();
    // Per accepting SCC, the acceptance sets that matter there (Babiak et al.
    // 2013 §5.2): a set on every internal edge is always seen, and a set whose
    // internal edges include those of another set is seen whenever that one is.
    let mut internal: Vec<Vec<u64>> = vec![Vec::new(); ncomp];
    for (v, es) in g.iter().enumerate() {
        for &(w, m) in es {
            if sccs[v] == sccs[w] {
                internal[sccs[v]].push(m);
            }
        }
    }
    let sets_of: Vec<Vec<u32>> = (0..ncomp)
        .map(|c| {
            if !accepting_scc[c] {
                return Vec::new();
            }
            let edges = &internal[c];
            let on = |i: u32| -> Vec<bool> { edges.iter().map(|m| m & (1u64 << i) != 0).collect() };
            let cols: Vec<Vec<bool>> = (0..t.num_sets as u32).map(on).collect();
            let included = |i: usize, j: usize| cols[i].iter().zip(&cols[j]).all(|(a, b)| !a || *b);
            (0..t.num_sets)
                .filter(|&j| !cols[j].iter().all(|&b| b))
                .filter(|&j| {
                    !(0..t.num_sets).any(|i| i != j && included(i, j) && (!included(j, i) || i < j))
                })
                .map(|j| j as u32)
                .collect()
        })
        .collect();
    let k_of = |q: u32| sets_of[sccs[q as usize]].len() as u32;
    // States all of whose incoming edges inside their SCC carry every relevant
    // set: their only useful copy is the accepting one, the entry level.
    let relevant = |c: usize| sets_of[c].iter().fold(0u64, |m, &i| m | (1u64 << i));
    let mut full_in = vec![true; t.states.len()];
    for (v, es) in g.iter().enumerate() {
        for &(w, m) in es {
            let c = sccs[v];
            if c == sccs[w] && m & relevant(c) != relevant(c) {
                full_in[w] = false;
            }
        }
    }
    let entry_level = |q: u32| if full_in[q as usize] { k_of(q) } else { 0 };

    let mut index: HashMap<(u32, u32), u32> = HashMap::new();
    let mut cache: HashMap<u32, u32> = HashMap::new();
    let mut todo: Vec<(u32, u32)> = Vec::new();
    let mut order: Vec<(u32, u32)> = Vec::new();
    let get = |q: u32,
               l: u32,
               index: &mut HashMap<(u32, u32), u32>,
               todo: &mut Vec<(u32, u32)>,
               order: &mut Vec<(u32, u32)>|
     -> Result<u32, TranslateError> {
        if let Some(&id) = index.get(&(q, l)) {
            return Ok(id);
        }
        if order.len() >= max_states {
            return Err(TranslateError::StateBudget {
                max: max_states,
                stage: "degeneralization",
            });
        }
        let id = order.len() as u32;
        index.insert((q, l), id);
        order.push((q, l));
        todo.push((q, l));
        Ok(id)
    };
    let q0 = t.initial;
    let l0 = if accepting_scc[sccs[q0 as usize]] {
        entry_level(q0)
    } else {
        0
    };
    get(q0, l0, &mut index, &mut todo, &mut order)?;
    cache.insert(q0, l0);
    let mut edges: Vec<(u32, u32, crate::label::Label)> = Vec::new();
    while let Some((q, l)) = todo.pop() {
        if let Some((d, budget)) = deadline
            && Instant::now() > d
        {
            return Err(TranslateError::TimeBudget(budget));
        }
        let src = index[&(q, l)];
        let cq = sccs[q as usize];
        for e in &t.states[q as usize] {
            let cd = sccs[e.dst as usize];
            let level = if !accepting_scc[cd] {
                0
            } else if cd != cq {
                *cache.entry(e.dst).or_insert_with(|| entry_level(e.dst))
            } else {
                let (sets, k) = (&sets_of[cd], k_of(e.dst));
                let mut lv = if l == k { 0 } else { l };
                while lv < k && e.marks & (1u64 << sets[lv as usize]) != 0 {
                    lv += 1;
                }
                lv
            };
            let dst = get(e.dst, level, &mut index, &mut todo, &mut order)?;
            cache.entry(e.dst).or_insert(level);
            edges.push((src, dst, e.label.clone()));
        }
    }
    let mut a = Automaton::new(t.aps.clone(), order.len());
    for (i, &(q, l)) in order.iter().enumerate() {
        let c = sccs[q as usize];
        a.states[i].accepting = accepting_scc[c] && l == k_of(q);
    }
    for (s, d, label) in edges {
        a.add_edge(s, d, label);
    }
    for s in &mut a.states {
        for e in &mut s.edges {
            e.label.compact();
        }
    }
    a.initial = 0;
    Ok(a)
}
