//! Removal of useless states: unreachable ones and those from which no
//! accepting cycle is reachable (they cannot contribute to an accepting run;
//! Gerth, Peled, Vardi, Wolper 1995; Somenzi & Bloem 2000 §4).

use crate::buchi::Automaton;

/// Keep the states that are reachable from the initial state and can reach a
/// cycle through an accepting state. An empty language gives the one-state
/// automaton without edges.
pub fn remove_useless(a: &Automaton) -> Automaton {
    let n = a.num_states();
    let succ: Vec<Vec<usize>> = a
        .states
        .iter()
        .map(|s| s.edges.iter().map(|e| e.dst as usize).collect())
        .collect();
    let scc = sccs(&succ);
    let ncomp = scc.iter().copied().max().map_or(0, |m| m + 1);
    let mut good = vec![false; ncomp];
    let mut acc = vec![false; ncomp];
    let mut cyclic = vec![false; ncomp];
    for (v, s) in succ.iter().enumerate() {
        acc[scc[v]] |= a.states[v].accepting;
        cyclic[scc[v]] |= s.iter().any(|&w| scc[w] == scc[v]);
    }
    for (c, g) in good.iter_mut().enumerate() {
        *g = acc[c] && cyclic[c];
    }
    // Backward reachability to a good SCC.
    let mut pred: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (v, s) in succ.iter().enumerate() {
        for &w in s {
            pred[w].push(v);
        }
    }
    let mut useful: Vec<bool> = (0..n).map(|v| good[scc[v]]).collect();
    let mut stack: Vec<usize> = (0..n).filter(|&v| useful[v]).collect();
    while let Some(v) = stack.pop() {
        for &u in &pred[v] {
            if !useful[u] {
                useful[u] = true;
                stack.push(u);
            }
        }
    }
    let reach = a.reachable();
    if !useful[a.initial as usize] {
        return Automaton::new(a.aps.clone(), 1);
    }
    let mut new_id = vec![u32::MAX; n];
    let mut kept = Vec::new();
    for v in 0..n {
        if reach[v] && useful[v] {
            new_id[v] = kept.len() as u32;
            kept.push(v);
        }
    }
    let mut out = Automaton::new(a.aps.clone(), kept.len());
    out.initial = new_id[a.initial as usize];
    for (i, &v) in kept.iter().enumerate() {
        out.states[i].accepting = a.states[v].accepting;
        for e in &a.states[v].edges {
            let d = new_id[e.dst as usize];
            if d != u32::MAX {
                out.add_edge(i as u32, d, e.label.clone());
            }
        }
    }
    out
}

/// SCC index per node (iterative Tarjan).
pub(crate) fn sccs(succ: &[Vec<usize>]) -> Vec<usize> {
    let g: Vec<Vec<(usize, u64)>> = succ
        .iter()
        .map(|s| s.iter().map(|&w| (w, 0)).collect())
        .collect();
    crate::translate::tgba::scc_ids(&g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::Label;

    #[test]
    fn drops_dead_ends_and_unreachable_states() {
        let mut a = Automaton::new(vec!["a".into()], 4);
        a.states[1].accepting = true;
        a.add_edge(0, 1, Label::tt());
        a.add_edge(1, 1, Label::tt());
        a.add_edge(0, 2, Label::tt()); // 2 is a dead end
        a.add_edge(3, 1, Label::tt()); // 3 is unreachable
        let r = remove_useless(&a);
        assert_eq!(r.num_states(), 2);
        assert_eq!(r.num_edges(), 2);
        for w in [0u64, 1] {
            assert_eq!(r.accepts_lasso(&[], &[w]), a.accepts_lasso(&[], &[w]));
        }
        // An accepting state without a cycle is not enough.
        let mut b = Automaton::new(vec!["a".into()], 2);
        b.states[1].accepting = true;
        b.add_edge(0, 1, Label::tt());
        b.add_edge(0, 0, Label::tt());
        let r = remove_useless(&b);
        assert_eq!(r.num_states(), 1);
        assert_eq!(r.num_edges(), 0);
    }
}
