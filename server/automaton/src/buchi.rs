//! The state-based Büchi automaton every algorithm of this crate shares.
//!
//! States are dense indices `0..n`; each state carries its accepting flag and
//! its out-edges, at most one edge per destination (labels of parallel edges
//! are merged by disjunction). Acceptance is state-based Büchi: a run is
//! accepting when it visits accepting states infinitely often (HOA `Inf(0)`).

use crate::label::{Label, MAX_APS, Valuation};

/// Index of a state in [`Automaton::states`].
pub type StateId = u32;

/// An edge to `dst`, taken on every letter satisfying `label`.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Edge {
    pub dst: StateId,
    pub label: Label,
}

/// A state: accepting flag and out-edges (one per destination).
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct State {
    pub accepting: bool,
    pub edges: Vec<Edge>,
}

/// A state-based Büchi automaton over `aps` (bit `i` of a letter is `aps[i]`).
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Automaton {
    pub aps: Vec<String>,
    pub states: Vec<State>,
    pub initial: StateId,
}

impl Automaton {
    /// An automaton with `n` non-accepting states, no edges, initial state 0.
    pub fn new(aps: Vec<String>, n: usize) -> Automaton {
        assert!(aps.len() <= MAX_APS, "at most {MAX_APS} APs");
        assert!(n >= 1, "an automaton has at least one state");
        Automaton {
            aps,
            states: vec![State::default(); n],
            initial: 0,
        }
    }

    pub fn num_states(&self) -> usize {
        self.states.len()
    }

    pub fn num_edges(&self) -> usize {
        self.states.iter().map(|s| s.edges.len()).sum()
    }

    pub fn num_accepting(&self) -> usize {
        self.states.iter().filter(|s| s.accepting).count()
    }

    /// Mask with one bit per AP.
    pub fn ap_mask(&self) -> u64 {
        if self.aps.len() >= 64 {
            u64::MAX
        } else {
            (1u64 << self.aps.len()) - 1
        }
    }

    /// Index of the AP called `name`.
    pub fn ap_index(&self, name: &str) -> Option<usize> {
        self.aps.iter().position(|a| a == name)
    }

    /// Add `label` to the edge `src → dst`, creating it if needed.
    pub fn add_edge(&mut self, src: StateId, dst: StateId, label: Label) {
        if label.is_false() {
            return;
        }
        let edges = &mut self.states[src as usize].edges;
        match edges.iter_mut().find(|e| e.dst == dst) {
            Some(e) => e.label = e.label.or(&label),
            None => edges.push(Edge { dst, label }),
        }
    }

    /// Destinations of the edges of `s` enabled by letter `v`.
    pub fn successors(&self, s: StateId, v: Valuation) -> impl Iterator<Item = StateId> + '_ {
        self.states[s as usize]
            .edges
            .iter()
            .filter(move |e| e.label.eval(v))
            .map(|e| e.dst)
    }

    /// True when no state has two edges whose labels share a letter.
    pub fn is_deterministic(&self) -> bool {
        self.nondeterministic_pairs() == 0
    }

    /// Number of (state, edge pair) with overlapping labels.
    pub fn nondeterministic_pairs(&self) -> usize {
        let mut n = 0;
        for s in &self.states {
            for (i, a) in s.edges.iter().enumerate() {
                for b in &s.edges[i + 1..] {
                    if a.label.intersects(&b.label) {
                        n += 1;
                    }
                }
            }
        }
        n
    }

    /// States reachable from the initial state, as a flag per state.
    pub fn reachable(&self) -> Vec<bool> {
        let mut seen = vec![false; self.states.len()];
        let mut stack = vec![self.initial];
        seen[self.initial as usize] = true;
        while let Some(s) = stack.pop() {
            for e in &self.states[s as usize].edges {
                if !seen[e.dst as usize] {
                    seen[e.dst as usize] = true;
                    stack.push(e.dst);
                }
            }
        }
        seen
    }

    /// Does the automaton accept the ultimately periodic word `prefix · cycle^ω`?
    ///
    /// Works for nondeterministic automata: searches the product of the automaton
    /// with the lasso's positions for a reachable cycle through an accepting state
    /// (Tarjan's SCC algorithm on the loop part of the product).
    pub fn accepts_lasso(&self, prefix: &[Valuation], cycle: &[Valuation]) -> bool {
        assert!(!cycle.is_empty(), "the cycle of a lasso word is non-empty");
        let p = prefix.len();
        let len = p + cycle.len();
        let letter = |pos: usize| if pos < p { prefix[pos] } else { cycle[pos - p] };
        let next_pos = |pos: usize| if pos + 1 == len { p } else { pos + 1 };
        let n = self.states.len();
        let node = |q: StateId, pos: usize| pos * n + q as usize;

        // Product nodes reachable at the loop entry position p.
        let mut frontier: Vec<StateId> = vec![self.initial];
        for pos in 0..p {
            let mut next = vec![false; n];
            for &q in &frontier {
                for d in self.successors(q, letter(pos)) {
                    next[d as usize] = true;
                }
            }
            frontier = (0..n as StateId).filter(|&q| next[q as usize]).collect();
            if frontier.is_empty() {
                return false;
            }
        }

        // Tarjan over the loop part (positions p..len), iteratively.
        let total = n * len;
        let mut index = vec![u32::MAX; total];
        let mut low = vec![0u32; total];
        let mut on_stack = vec![false; total];
        let mut stack: Vec<usize> = Vec::new();
        let mut counter = 0u32;
        let succ = |v: usize| -> Vec<usize> {
            let (pos, q) = (v / n, (v % n) as StateId);
            let np = next_pos(pos);
            self.successors(q, letter(pos))
                .map(|d| node(d, np))
                .collect()
        };
        for &root_q in &frontier {
            let root = node(root_q, p);
            if index[root] != u32::MAX {
                continue;
            }
            let mut call: Vec<(usize, Vec<usize>, usize)> = vec![(root, succ(root), 0)];
            index[root] = counter;
            low[root] = counter;
            counter += 1;
            stack.push(root);
            on_stack[root] = true;
            while let Some(frame) = call.last_mut() {
                if frame.2 < frame.1.len() {
                    let (v, w) = (frame.0, frame.1[frame.2]);
                    frame.2 += 1;
                    if index[w] == u32::MAX {
                        index[w] = counter;
                        low[w] = counter;
                        counter += 1;
                        stack.push(w);
                        on_stack[w] = true;
                        call.push((w, succ(w), 0));
                    } else if on_stack[w] {
                        low[v] = low[v].min(index[w]);
                    }
                    continue;
                }
                let (v, succs, _) = call.pop().expect("frame");
                if let Some((u, _, _)) = call.last() {
                    low[*u] = low[*u].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut nontrivial = succs.contains(&v);
                    let mut accepting = false;
                    loop {
                        let w = stack.pop().expect("Tarjan stack");
                        on_stack[w] = false;
                        accepting |= self.states[w % n].accepting;
                        if w == v {
                            break;
                        }
                        nontrivial = true;
                    }
                    if nontrivial && accepting {
                        return true;
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::Cube;

    /// Paper Fig. 3: G(h -> s) & G(!h -> F p), APs h, s, p.
    fn fig3() -> Automaton {
        let aps = vec!["h".into(), "s".into(), "p".into()];
        let mut a = Automaton::new(aps, 2);
        let (h, s, p) = (0, 1, 2);
        let l = |cs: &[(usize, bool)]| {
            Label::from_cubes([cs.iter().fold(Cube::TRUE, |c, &(ap, pos)| {
                c.and(Cube::literal(ap, pos)).unwrap()
            })])
        };
        a.states[0].accepting = true;
        // State 1 owes a `p`; `h -> s` holds on every edge.
        let ok = l(&[(h, true), (s, true)]).or(&l(&[(h, false)]));
        let with_p = ok.and(&l(&[(p, true)]));
        let without_p = ok.and(&l(&[(p, false)]));
        a.add_edge(
            0,
            0,
            l(&[(h, true), (s, true)]).or(&l(&[(h, false), (p, true)])),
        );
        a.add_edge(0, 1, l(&[(h, false), (p, false)]));
        a.add_edge(1, 0, with_p);
        a.add_edge(1, 1, without_p);
        a
    }

    #[test]
    fn lasso_acceptance_on_fig3() {
        let a = fig3();
        assert!(a.is_deterministic());
        let hs = 0b011;
        let not_h_p = 0b100;
        let not_h = 0b000;
        let h_not_s = 0b001;
        assert!(a.accepts_lasso(&[], &[hs]));
        assert!(a.accepts_lasso(&[not_h, not_h], &[not_h_p, not_h]));
        assert!(!a.accepts_lasso(&[hs], &[not_h]));
        assert!(!a.accepts_lasso(&[], &[h_not_s]));
    }
}
