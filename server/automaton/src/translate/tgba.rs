//! Transition-based generalized Büchi automata (TGBA), the intermediate form of
//! the translation.
//!
//! Owns: the TGBA type, its SCC decomposition and the removal of useless
//! states. A run is accepting when, for every acceptance set `i < num_sets`,
//! it takes transitions carrying mark `i` infinitely often (with no set, every
//! infinite run is accepting). Must not: know about formulas.

use crate::label::{Label, Valuation};

/// An edge with its acceptance marks (bit `i` = member of set `i`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TEdge {
    pub dst: u32,
    pub label: Label,
    pub marks: u64,
}

/// A transition-based generalized Büchi automaton.
#[derive(Clone, Debug)]
pub struct Tgba {
    pub aps: Vec<String>,
    pub num_sets: usize,
    pub states: Vec<Vec<TEdge>>,
    pub initial: u32,
}

impl Tgba {
    /// Mask of all acceptance sets.
    pub fn all_sets(&self) -> u64 {
        if self.num_sets >= 64 {
            u64::MAX
        } else {
            (1u64 << self.num_sets) - 1
        }
    }

    pub fn num_edges(&self) -> usize {
        self.states.iter().map(Vec::len).sum()
    }

    /// Add an edge, merging labels with an existing edge of the same `(dst, marks)`.
    pub fn add_edge(&mut self, src: u32, dst: u32, label: Label, marks: u64) {
        if label.is_false() {
            return;
        }
        let edges = &mut self.states[src as usize];
        match edges.iter_mut().find(|e| e.dst == dst && e.marks == marks) {
            Some(e) => {
                e.label = e.label.or(&label);
                e.label.compact();
            }
            None => edges.push(TEdge { dst, label, marks }),
        }
    }

    /// No state has two edges sharing a letter.
    pub fn is_deterministic(&self) -> bool {
        self.states.iter().all(|es| {
            es.iter()
                .enumerate()
                .all(|(i, a)| es[i + 1..].iter().all(|b| !a.label.intersects(&b.label)))
        })
    }

    /// Lasso acceptance by brute force over the product (for tests).
    pub fn accepts_lasso(&self, prefix: &[Valuation], cycle: &[Valuation]) -> bool {
        let p = prefix.len();
        let len = p + cycle.len();
        let letter = |pos: usize| if pos < p { prefix[pos] } else { cycle[pos - p] };
        let n = self.states.len();
        // Product graph nodes pos * n + q for every position.
        let mut succ: Vec<Vec<(usize, u64)>> = vec![Vec::new(); n * len];
        for pos in 0..len {
            let np = if pos + 1 == len { p } else { pos + 1 };
            for q in 0..n {
                for e in &self.states[q] {
                    if e.label.eval(letter(pos)) {
                        succ[pos * n + q].push((np * n + e.dst as usize, e.marks));
                    }
                }
            }
        }
        let reach = reachable_from(&succ, self.initial as usize);
        let sccs = scc_ids(&succ);
        accepting_scc_exists(&succ, &sccs, &reach, self.all_sets(), |_| true)
    }
}

/// Flags of nodes reachable from `root`.
pub fn reachable_from(succ: &[Vec<(usize, u64)>], root: usize) -> Vec<bool> {
    let mut seen = vec![false; succ.len()];
    let mut stack = vec![root];
    seen[root] = true;
    while let Some(v) = stack.pop() {
        for &(w, _) in &succ[v] {
            if !seen[w] {
                seen[w] = true;
                stack.push(w);
            }
        }
    }
    seen
}

/// SCC index of every node (Tarjan, iterative). Indices are in reverse
/// topological order: an edge never leads to a higher index... of a *later*
/// discovered component; only equality matters to callers.
pub fn scc_ids(succ: &[Vec<(usize, u64)>]) -> Vec<usize> {
    let n = succ.len();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0; n];
    let mut comp = vec![usize::MAX; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut counter = 0;
    let mut ncomp = 0;
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        let mut call: Vec<(usize, usize)> = vec![(root, 0)];
        index[root] = counter;
        low[root] = counter;
        counter += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut i)) = call.last_mut() {
            if *i < succ[v].len() {
                let w = succ[v][*i].0;
                *i += 1;
                if index[w] == usize::MAX {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            call.pop();
            if let Some(&(u, _)) = call.last() {
                low[u] = low[u].min(low[v]);
            }
            if low[v] == index[v] {
                loop {
                    let w = stack.pop().expect("tarjan stack");
                    on_stack[w] = false;
                    comp[w] = ncomp;
                    if w == v {
                        break;
                    }
                }
                ncomp += 1;
            }
        }
    }
    comp
}

/// Is there a reachable SCC whose internal edges (those passing `keep`) carry
/// every set of `all`? SCCs must be computed over the kept edges only.
pub fn accepting_scc_exists(
    succ: &[Vec<(usize, u64)>],
    sccs: &[usize],
    reach: &[bool],
    all: u64,
    keep: impl Fn(u64) -> bool,
) -> bool {
    let ncomp = sccs.iter().copied().max().map_or(0, |m| m + 1);
    let mut marks = vec![0u64; ncomp];
    let mut cyclic = vec![false; ncomp];
    for v in 0..succ.len() {
        if !reach[v] {
            continue;
        }
        for &(w, m) in &succ[v] {
            if sccs[v] == sccs[w] && keep(m) {
                cyclic[sccs[v]] = true;
                marks[sccs[v]] |= m;
            }
        }
    }
    (0..ncomp).any(|c| cyclic[c] && marks[c] & all == all)
}

/// Edges of a TGBA as a plain successor graph (dst, marks).
pub fn graph(t: &Tgba) -> Vec<Vec<(usize, u64)>> {
    t.states
        .iter()
        .map(|es| es.iter().map(|e| (e.dst as usize, e.marks)).collect())
        .collect()
}

/// Remove states that are unreachable or cannot reach an accepting cycle
/// (a non-trivial SCC whose internal edges carry every acceptance set), as in
/// every tableau translator since Gerth et al. (1995); `None` when the
/// language is empty. Also returns, per kept state, its old index.
pub fn remove_useless(t: &Tgba) -> Option<(Tgba, Vec<u32>)> {
    let g = graph(t);
    let reach = reachable_from(&g, t.initial as usize);
    let sccs = scc_ids(&g);
    let n = g.len();
    let ncomp = sccs.iter().copied().max().map_or(0, |m| m + 1);
    let mut marks = vec![0u64; ncomp];
    let mut cyclic = vec![false; ncomp];
    for v in 0..n {
        for &(w, m) in &g[v] {
            if sccs[v] == sccs[w] {
                cyclic[sccs[v]] = true;
                marks[sccs[v]] |= m;
            }
        }
    }
    let all = t.all_sets();
    // Useful = can reach an accepting SCC: backward propagation to a fixpoint.
    let mut useful: Vec<bool> = (0..n)
        .map(|v| cyclic[sccs[v]] && marks[sccs[v]] & all == all)
        .collect();
    let mut changed = true;
    while changed {
        changed = false;
        for v in 0..n {
            if !useful[v] && g[v].iter().any(|&(w, _)| useful[w]) {
                useful[v] = true;
                changed = true;
            }
        }
    }
    if !useful[t.initial as usize] {
        return None;
    }
    let mut new_id = vec![u32::MAX; n];
    let mut old = Vec::new();
    for v in 0..n {
        if reach[v] && useful[v] {
            new_id[v] = old.len() as u32;
            old.push(v as u32);
        }
    }
    let mut out = Tgba {
        aps: t.aps.clone(),
        num_sets: t.num_sets,
        states: vec![Vec::new(); old.len()],
        initial: new_id[t.initial as usize],
    };
    for (i, &o) in old.iter().enumerate() {
        for e in &t.states[o as usize] {
            if new_id[e.dst as usize] != u32::MAX {
                out.add_edge(i as u32, new_id[e.dst as usize], e.label.clone(), e.marks);
            }
        }
    }
    Some((out, old))
}
