//! NBA → DPA: Safra trees with Piterman's compact, age-ordered names.
//!
//! Owns: [`determinize_parity`], the complete determinization of a
//! state-based Büchi automaton ([`Automaton`]) into a deterministic, complete
//! parity automaton with transition priorities ([`Dpa`]), and the DPA's own
//! lasso acceptance. Must not reduce, translate or play games (the planner's
//! `game::parity` solves the game on the result).
//!
//! # Construction (Piterman, "From nondeterministic Büchi and Streett automata
//! # to deterministic parity automata", LMCS 3(3:5), 2007)
//! A DPA state is a *Safra tree*: nodes carry non-empty sets of NBA states
//! (labels), a child's label is a subset of its parent's, siblings' labels are
//! disjoint. Nodes are named `0..k` in order of age (a parent is older than
//! its children, an older sibling older than a younger one); the names are
//! compact, so the tree is stored as its parent vector and labels in name
//! order. The initial tree is the root `{q0}`. On a letter σ:
//! 1. every node whose label meets the accepting states `F` gets a new
//!    youngest child labelled `label ∩ F` (names `k, k+1, …`);
//! 2. every label `S` becomes the subset successor `δ(S, σ)`;
//! 3. horizontal merge: a state stays only in the oldest of the nodes to the
//!    left of each other that hold it (removed from a node when an older
//!    sibling of it or of one of its ancestors holds it);
//! 4. nodes with empty labels are removed (*red*);
//! 5. vertical merge: a node whose label is the union of its children's
//!    labels loses all its descendants (*red*) and is *green*;
//! 6. names are compacted, keeping their order.
//!
//! Priorities (min-parity, even accepts): with `f` the least red name among
//! the tree's old nodes (`< k`) and `e` the least green name, the transition
//! gets `min(2f+1, 2e+2)`, and `2n+1` when nothing is red or green (`n` NBA
//! states). Correctness, in Piterman's terms: compacting moves only names
//! above a red one, so if the least priority seen infinitely often is
//! `2e+2`, eventually no name `≤ e` is red, the node named `e` keeps its
//! identity and is green infinitely often, and Safra's lemma (König) gives an
//! accepting run; conversely an accepting run makes some node eventually
//! permanent and green infinitely often, its name eventually constant `i`,
//! reds below `i` finite, so the least infinitely seen priority is even and
//! at most `2i+2`. The one departure from the paper: a node created in
//! step 1 and removed in the same step is not red (it moves no old name), so
//! the priorities stay in `1..=2n+1`.
//!
//! Size bound: a compact tree has at most `n` nodes (after step 5 each node
//! holds a state none of its children holds), so at most `2·nⁿ·n!` states
//! (Piterman's bound) and `2n+1` priorities. The removed
//! root is the empty tree, a rejecting sink (priority 1 on every letter).
//! Transitions are labelled by the letter regions of the tree's states (the
//! atoms of their edge labels), so the DPA is complete over all `2^|AP|`
//! letters.
//!
//! Budget ([`DpaLimits`]): at most `max_states` trees, `max_regions` letter
//! regions per tree and an optional deadline, and the caller's [`Budget`]
//! (deadline, cancellation), both polled once per tree; exhausting any gives
//! [`DpaError`] with the limit that was hit.

use std::collections::HashMap;
use std::time::Instant;

use rtlplan_budget::{Budget, Exhausted};

use super::determinize::letter_regions;
use crate::buchi::Automaton;
use crate::label::{Label, Valuation};

/// A transition of a [`Dpa`]: on every letter of `label`, to `dst`, seeing `priority`.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct ParityEdge {
    pub dst: u32,
    pub label: Label,
    pub priority: u32,
}

/// A deterministic, complete parity automaton with transition priorities:
/// a run accepts iff the least priority it sees infinitely often is even.
/// The labels of each state's edges partition all letters over `aps`.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Dpa {
    pub aps: Vec<String>,
    pub states: Vec<Vec<ParityEdge>>,
    pub initial: u32,
    /// Largest priority any edge can carry (`2n+1`, odd: "nothing happened").
    pub max_priority: u32,
    /// The NBA states each DPA state's Safra tree holds (its root's label),
    /// ascending; empty for the rejecting sink.
    pub holds: Vec<Vec<u32>>,
}

impl Dpa {
    pub fn num_states(&self) -> usize {
        self.states.len()
    }

    /// The one transition of `d` on letter `v`: `(dst, priority)`.
    /// No allocation; a linear scan of `d`'s edges.
    #[inline]
    pub fn step(&self, d: u32, v: Valuation) -> (u32, u32) {
        self.states[d as usize]
            .iter()
            .find(|e| e.label.eval(v))
            .map(|e| (e.dst, e.priority))
            .expect("a DPA is complete")
    }

    /// Does the DPA accept `prefix · cycle^ω`?
    pub fn accepts_lasso(&self, prefix: &[Valuation], cycle: &[Valuation]) -> bool {
        assert!(!cycle.is_empty(), "the cycle of a lasso word is non-empty");
        let mut d = self.initial;
        for &v in prefix {
            d = self.step(d, v).0;
        }
        // State at the start of each pass over the cycle, and the least
        // priority seen during that pass; the run is periodic once a start repeats.
        let mut first_pass: HashMap<u32, usize> = HashMap::new();
        let mut least: Vec<u32> = Vec::new();
        loop {
            if let Some(&j) = first_pass.get(&d) {
                let m = least[j..].iter().copied().min().expect("a pass");
                return m % 2 == 0;
            }
            first_pass.insert(d, least.len());
            let mut m = u32::MAX;
            for &v in cycle {
                let (next, p) = self.step(d, v);
                m = m.min(p);
                d = next;
            }
            least.push(m);
        }
    }
}

/// Why a determinization stopped.
#[derive(Clone, PartialEq, Eq, Debug, thiserror::Error)]
pub enum DpaError {
    #[error("the parity automaton needs more than {limit} states")]
    States { limit: usize },
    #[error("a Safra tree has more than {limit} letter regions")]
    Regions { limit: usize },
    #[error("the parity automaton's time budget ran out")]
    Deadline,
    #[error("determinization: {0}")]
    Budget(#[from] Exhausted),
}

/// Limits of [`determinize_parity`].
#[derive(Clone, Copy, Debug)]
pub struct DpaLimits {
    /// Most DPA states (default 20 000).
    pub max_states: usize,
    /// Most letter regions per tree (default 4096).
    pub max_regions: usize,
    /// Stop when this instant passes (default none).
    pub deadline: Option<Instant>,
}

impl Default for DpaLimits {
    fn default() -> Self {
        DpaLimits {
            max_states: 20_000,
            max_regions: 4096,
            deadline: None,
        }
    }
}

/// Determinize `nba` (state-based Büchi) into a parity automaton recognising
/// the same language; see the module doc for the construction and its bound.
pub fn determinize_parity(
    nba: &Automaton,
    limits: DpaLimits,
    budget: &Budget,
) -> Result<Dpa, DpaError> {
    let n = nba.num_states();
    let safra = Safra::new(nba);
    let root = safra.root();
    let mut index: HashMap<Vec<u64>, u32> = HashMap::new();
    let mut trees: Vec<Vec<u64>> = vec![root.clone()];
    index.insert(root, 0);
    let mut states: Vec<Vec<ParityEdge>> = Vec::new();
    let mut holds: Vec<Vec<u32>> = Vec::new();
    let mut i = 0;
    while i < trees.len() {
        budget.check()?;
        if limits.deadline.is_some_and(|d| Instant::now() > d) {
            return Err(DpaError::Deadline);
        }
        let tree = trees[i].clone();
        let members = safra.members(&tree);
        holds.push(members.clone());
        let regions =
            letter_regions(nba, &members, limits.max_regions).ok_or(DpaError::Regions {
                limit: limits.max_regions,
            })?;
        let mut edges: Vec<ParityEdge> = Vec::new();
        for r in regions {
            let v = r.witness().expect("regions are non-empty");
            let (next, priority) = safra.successor(&tree, v);
            let dst = match index.get(&next) {
                Some(&d) => d,
                None => {
                    if trees.len() >= limits.max_states {
                        return Err(DpaError::States {
                            limit: limits.max_states,
                        });
                    }
                    let d = trees.len() as u32;
                    index.insert(next.clone(), d);
                    trees.push(next);
                    d
                }
            };
            match edges
                .iter_mut()
                .find(|e| e.dst == dst && e.priority == priority)
            {
                Some(e) => {
                    e.label = e.label.or(&r);
                    e.label.compact();
                }
                None => edges.push(ParityEdge {
                    dst,
                    label: r,
                    priority,
                }),
            }
        }
        states.push(edges);
        i += 1;
    }
    Ok(Dpa {
        aps: nba.aps.clone(),
        states,
        initial: 0,
        max_priority: 2 * n as u32 + 1,
        holds,
    })
}

/// The tree operations over one NBA. A tree is stored as its key: per node,
/// in name order, the parent's name (`u64::MAX` for the root) and the
/// label's bitset words.
struct Safra<'a> {
    nba: &'a Automaton,
    /// Bitset words per label.
    words: usize,
    accepting: Vec<u64>,
}

const ROOT_PARENT: u64 = u64::MAX;

impl<'a> Safra<'a> {
    fn new(nba: &'a Automaton) -> Safra<'a> {
        let words = nba.num_states().div_ceil(64);
        let mut accepting = vec![0u64; words];
        for (q, s) in nba.states.iter().enumerate() {
            if s.accepting {
                accepting[q / 64] |= 1 << (q % 64);
            }
        }
        Safra {
            nba,
            words,
            accepting,
        }
    }

    fn root(&self) -> Vec<u64> {
        let mut key = vec![ROOT_PARENT];
        let mut label = vec![0u64; self.words];
        let q = self.nba.initial as usize;
        label[q / 64] |= 1 << (q % 64);
        key.extend(label);
        key
    }

    /// NBA states of the root's label (every state of the tree), ascending.
    fn members(&self, tree: &[u64]) -> Vec<u32> {
        if tree.is_empty() {
            return Vec::new();
        }
        bits(&tree[1..1 + self.words]).collect()
    }

    /// Subset successor of `label` on letter `v`.
    fn post(&self, label: &[u64], v: Valuation) -> Vec<u64> {
        let mut out = vec![0u64; self.words];
        for q in bits(label) {
            for d in self.nba.successors(q, v) {
                out[d as usize / 64] |= 1 << (d % 64);
            }
        }
        out
    }

    /// Steps 1-6 of the module doc: the successor tree and the priority.
    fn successor(&self, tree: &[u64], v: Valuation) -> (Vec<u64>, u32) {
        let w = self.words;
        let stride = 1 + w;
        let k = tree.len() / stride;
        if k == 0 {
            return (Vec::new(), 1);
        }
        let mut parent: Vec<usize> = Vec::with_capacity(2 * k);
        let mut label: Vec<Vec<u64>> = Vec::with_capacity(2 * k);
        for i in 0..k {
            let p = tree[i * stride];
            parent.push(if p == ROOT_PARENT {
                usize::MAX
            } else {
                p as usize
            });
            label.push(tree[i * stride + 1..(i + 1) * stride].to_vec());
        }
        // 1. New youngest children on the accepting states.
        for i in 0..k {
            let f: Vec<u64> = label[i]
                .iter()
                .zip(&self.accepting)
                .map(|(a, b)| a & b)
                .collect();
            if f.iter().any(|&x| x != 0) {
                parent.push(i);
                label.push(f);
            }
        }
        let m = parent.len();
        // 2. Subset successors.
        for l in label.iter_mut() {
            *l = self.post(l, v);
        }
        // 3. Horizontal merge, in name order: parents and older siblings
        // (smaller names) are final when a node is reached.
        for i in 1..m {
            let p = parent[i];
            let mut keep = label[p].clone();
            for s in 1..i {
                if parent[s] == p {
                    for (k, b) in keep.iter_mut().zip(&label[s]) {
                        *k &= !b;
                    }
                }
            }
            for (x, k) in label[i].iter_mut().zip(&keep) {
                *x &= k;
            }
        }
        // 4. Empty nodes are removed (their descendants are empty too).
        let mut removed: Vec<bool> = label.iter().map(|l| l.iter().all(|&x| x == 0)).collect();
        // 5. Vertical merge, ancestors first.
        let mut green = usize::MAX;
        for i in 0..m {
            if removed[i] {
                continue;
            }
            let mut union = vec![0u64; w];
            let mut has_child = false;
            for j in i + 1..m {
                if parent[j] == i && !removed[j] {
                    has_child = true;
                    for (u, b) in union.iter_mut().zip(&label[j]) {
                        *u |= b;
                    }
                }
            }
            if has_child && union == label[i] {
                green = green.min(i);
                // Names are age-ordered (`parent[j] < j`): one sweep finds
                // every descendant of `i`.
                let mut below = vec![false; m];
                below[i] = true;
                for j in i + 1..m {
                    if below[parent[j]] {
                        below[j] = true;
                        removed[j] = true;
                    }
                }
            }
        }
        let red = (0..k).find(|&i| removed[i]).unwrap_or(usize::MAX);
        let none = 2 * self.nba.num_states() as u32 + 1;
        let priority = none
            .min(if red == usize::MAX {
                u32::MAX
            } else {
                2 * red as u32 + 1
            })
            .min(if green == usize::MAX {
                u32::MAX
            } else {
                2 * green as u32 + 2
            });
        // 6. Compact names, keeping their order.
        let mut new_name = vec![u64::MAX; m];
        let mut key = Vec::new();
        let mut next = 0u64;
        for i in 0..m {
            if removed[i] {
                continue;
            }
            new_name[i] = next;
            next += 1;
            key.push(if parent[i] == usize::MAX {
                ROOT_PARENT
            } else {
                new_name[parent[i]]
            });
            key.extend_from_slice(&label[i]);
        }
        (key, priority)
    }
}

/// Set bits of a bitset, ascending.
fn bits(words: &[u64]) -> impl Iterator<Item = u32> + '_ {
    words.iter().enumerate().flat_map(|(i, &w)| {
        (0..64u32)
            .filter(move |b| w >> b & 1 == 1)
            .map(move |b| i as u32 * 64 + b)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::Cube;
    use crate::{TranslateOptions, translate};
    use rand::{Rng, RngExt, SeedableRng};
    use rtlplan_logic::{Formula, parse, random};

    /// A random NBA over `aps` propositions: 1-5 states, random accepting
    /// flags, edges with random cube labels (often overlapping: nondeterministic).
    fn random_nba(rng: &mut impl Rng, aps: usize) -> Automaton {
        let n = rng.random_range(1..=5);
        let names = (0..aps).map(|i| format!("p{i}")).collect();
        let mut a = Automaton::new(names, n);
        for q in 0..n {
            a.states[q].accepting = rng.random_bool(0.4);
            for d in 0..n {
                for _ in 0..2 {
                    if !rng.random_bool(0.35) {
                        continue;
                    }
                    let mut c = Cube::TRUE;
                    for ap in 0..aps {
                        match rng.random_range(0..3) {
                            0 => c = c.and(Cube::literal(ap, true)).expect("fresh AP"),
                            1 => c = c.and(Cube::literal(ap, false)).expect("fresh AP"),
                            _ => {}
                        }
                    }
                    a.add_edge(q as u32, d as u32, Label::from_cubes([c]));
                }
            }
        }
        a
    }

    fn dpa(nba: &Automaton) -> Dpa {
        determinize_parity(nba, DpaLimits::default(), &Budget::unlimited()).expect("small NBA")
    }

    fn assert_same_language(
        nba: &Automaton,
        d: &Dpa,
        rng: &mut impl Rng,
        words: usize,
        what: &str,
    ) {
        for s in &d.states {
            let mut covered = Label::ff();
            for e in s {
                assert!(
                    !covered.intersects(&e.label),
                    "{what}: DPA not deterministic"
                );
                covered = covered.or(&e.label);
                assert!(e.priority >= 1 && e.priority <= d.max_priority);
            }
            let mut all = Label::tt();
            all = all.minus(&covered);
            assert!(all.is_false(), "{what}: DPA not complete");
        }
        for _ in 0..words {
            let (u, v) = random::lasso_word(rng, nba.aps.len(), 4, 4);
            assert_eq!(
                d.accepts_lasso(&u, &v),
                nba.accepts_lasso(&u, &v),
                "{what}: {u:?} ({v:?})^ω"
            );
        }
    }

    /// Deliverable 5(a): on random NBAs over 1-3 APs, the DPA accepts
    /// exactly the NBA's lasso words (the NBA's product search is the oracle).
    #[test]
    fn dpa_accepts_exactly_the_nba_language_on_random_nbas() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let (mut nondet, mut words) = (0, 0);
        for round in 0..400 {
            let aps = 1 + round % 3;
            let nba = random_nba(&mut rng, aps);
            nondet += !nba.is_deterministic() as usize;
            let d = dpa(&nba);
            assert_same_language(&nba, &d, &mut rng, 20, &format!("random NBA {round}"));
            words += 20;
        }
        assert!(nondet > 200, "{nondet} nondeterministic NBAs of 400");
        assert_eq!(words, 8000);
    }

    /// The same on NBAs the translator leaves nondeterministic (no
    /// determinization), including languages no DBA recognises.
    #[test]
    fn dpa_accepts_exactly_the_nba_language_on_translated_formulas() {
        let names = ["a", "b", "c"];
        let opts = TranslateOptions {
            determinize: false,
            aps: Some(names.iter().map(|s| s.to_string()).collect()),
            ..Default::default()
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut fixed: Vec<Formula> = ["F G a", "F G a | G F b", "G F a -> G F b", "F G (a | X b)"]
            .iter()
            .map(|s| parse(s).expect("formula"))
            .collect();
        let mut nondet = 0;
        for _ in 0..600 {
            let size = rng.random_range(2..=10);
            fixed.push(random::formula(&mut rng, &names, size));
        }
        for f in &fixed {
            let nba = translate(f, &opts).expect("translates");
            nondet += !nba.is_deterministic() as usize;
            let d = dpa(&nba);
            assert_same_language(&nba, &d, &mut rng, 15, &f.to_string());
        }
        assert!(nondet > 80, "{nondet} nondeterministic NBAs");
    }

    /// `F G a`: no deterministic Büchi automaton exists; the DPA needs an
    /// odd priority below the accepting one.
    #[test]
    fn fg_a_is_determinized_to_parity() {
        let opts = TranslateOptions {
            determinize: false,
            aps: Some(vec!["a".into()]),
            ..Default::default()
        };
        let nba = translate(&parse("F G a").unwrap(), &opts).unwrap();
        assert!(!nba.is_deterministic());
        let d = dpa(&nba);
        assert!(d.accepts_lasso(&[0, 0], &[1]));
        assert!(!d.accepts_lasso(&[1], &[1, 0]));
        assert!(!d.accepts_lasso(&[], &[0]));
        let mut seen: Vec<u32> = d.states.iter().flatten().map(|e| e.priority).collect();
        seen.sort_unstable();
        seen.dedup();
        assert!(
            seen.iter().any(|p| p % 2 == 1) && seen.iter().any(|p| p % 2 == 0),
            "{seen:?}"
        );
    }

    #[test]
    fn budgets_end_the_construction_with_their_reason() {
        let opts = TranslateOptions {
            determinize: false,
            aps: Some(vec!["a".into(), "b".into()]),
            ..Default::default()
        };
        let nba = translate(&parse("F G a | G F b").unwrap(), &opts).unwrap();
        let small = DpaLimits {
            max_states: 1,
            ..Default::default()
        };
        assert_eq!(
            determinize_parity(&nba, small, &Budget::unlimited()),
            Err(DpaError::States { limit: 1 })
        );
        let budget = Budget::unlimited();
        budget.cancel();
        assert_eq!(
            determinize_parity(&nba, DpaLimits::default(), &budget),
            Err(DpaError::Budget(Exhausted::Cancelled))
        );
    }
}
