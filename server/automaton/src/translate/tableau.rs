//! The tableau: LTL in negation normal form to a transition-based generalized
//! Büchi automaton whose states are sets of obligations.
//!
//! Follows Couvreur (1999), "On-the-fly verification of linear temporal logic"
//! (FM'99), as refined in Spot's `ltl_to_tgba_fm` and LTL3BA (Babiak et al.,
//! TACAS 2012): a state is a set of formulas (their conjunction), each formula
//! has a one-step expansion into terms `cube ∧ X(next) ∧ promises`, and a
//! state's successors are the products of its members' terms. Every
//! eventuality `a U b`, `F b`, `a M b` owns an acceptance set; a transition is
//! in that set unless it *promises* the eventuality (takes its postponing
//! branch). Two refinements keep the automaton small and often deterministic:
//! - dominance (Gastin & Oddoux 2001, §4 "simplification of transitions"):
//!   a term with a weaker label, more obligations or more promises than
//!   another is dropped, and on the letters where a dominating term is enabled
//!   the dominated one is cut out of the label — so `F p` on a letter with `p`
//!   does not branch into "postpone";
//! - on-the-fly merging: states are canonical sorted sets of hash-consed
//!   formulas, so equal obligations are one state.
//!
//! Must not: simplify the automaton afterwards (the reduction passes do that).

use super::fxhash::FxHashMap as HashMap;
use std::rc::Rc;
use std::time::Instant;

use rtlplan_logic::{Formula, Kind};

use super::TranslateError;
use super::tgba::Tgba;
use crate::label::{Cube, Label};

/// One expansion term: letters `cube`, obligations `next` for the next step
/// (sorted, no duplicates), eventualities `prom` postponed by this step.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Term {
    cube: Cube,
    next: Vec<Formula>,
    prom: u64,
}

impl Term {
    fn unit() -> Term {
        Term {
            cube: Cube::TRUE,
            next: Vec::new(),
            prom: 0,
        }
    }

    /// Does `self` dominate `other` on `other`'s letters (weaker or equal
    /// obligations and promises)?
    fn dominates_obligations(&self, other: &Term) -> bool {
        self.prom & !other.prom == 0 && is_subset(&self.next, &other.next)
    }
}

fn is_subset(a: &[Formula], b: &[Formula]) -> bool {
    // Both sorted.
    let mut j = 0;
    for x in a {
        while j < b.len() && b[j] < *x {
            j += 1;
        }
        if j == b.len() || b[j] != *x {
            return false;
        }
        j += 1;
    }
    true
}

fn union(a: &[Formula], b: &[Formula]) -> Vec<Formula> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => {
                out.push(a[i].clone());
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j].clone());
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push(a[i].clone());
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

/// Insert `t` into a term list, keeping it free of dominated terms.
fn insert_pruned(list: &mut Vec<Term>, t: Term) {
    if list
        .iter()
        .any(|u| t.cube.implies(u.cube) && u.dominates_obligations(&t))
    {
        return;
    }
    list.retain(|u| !(u.cube.implies(t.cube) && t.dominates_obligations(u)));
    list.push(t);
}

/// The members of `f` as an obligation set: a conjunction is split, `true` is
/// dropped (`false` is kept: it has no terms, so the branch dies).
fn obligations(f: &Formula) -> Vec<Formula> {
    let mut v = match f.kind() {
        Kind::And(ops) => ops.clone(),
        Kind::True => Vec::new(),
        _ => vec![f.clone()],
    };
    v.sort();
    v.dedup();
    v
}

/// Most terms (outgoing transitions before merging) one tableau state may have.
const MAX_TERMS_PER_STATE: usize = 4096;

/// Translation context: AP and eventuality indices, memoised expansions.
pub struct Tableau<'a> {
    ap_index: HashMap<&'a str, usize>,
    eventualities: HashMap<Formula, usize>,
    memo: HashMap<Formula, Rc<Vec<Term>>>,
    max_states: usize,
    deadline: Option<Instant>,
    budget: std::time::Duration,
}

/// The result of the tableau: the TGBA and each state's obligation set.
pub struct TableauResult {
    pub tgba: Tgba,
    pub sets: Vec<Vec<Formula>>,
}

impl<'a> Tableau<'a> {
    pub fn new(
        aps: &'a [String],
        max_states: usize,
        deadline: Option<Instant>,
        budget: std::time::Duration,
    ) -> Tableau<'a> {
        Tableau {
            ap_index: aps
                .iter()
                .enumerate()
                .map(|(i, a)| (a.as_str(), i))
                .collect(),
            eventualities: HashMap::default(),
            memo: HashMap::default(),
            max_states,
            deadline,
            budget,
        }
    }

    fn promise(&mut self, f: &Formula) -> Result<u64, TranslateError> {
        let n = self.eventualities.len();
        let i = *self.eventualities.entry(f.clone()).or_insert(n);
        if i >= 64 {
            return Err(TranslateError::TooManyEventualities {
                found: i + 1,
                max: 64,
            });
        }
        Ok(1u64 << i)
    }

    fn postpone(&mut self, f: &Formula, eventuality: bool) -> Result<Vec<Term>, TranslateError> {
        let prom = if eventuality { self.promise(f)? } else { 0 };
        Ok(vec![Term {
            cube: Cube::TRUE,
            next: vec![f.clone()],
            prom,
        }])
    }

    fn expand(&mut self, f: &Formula) -> Result<Rc<Vec<Term>>, TranslateError> {
        if let Some(t) = self.memo.get(f) {
            return Ok(t.clone());
        }
        let terms: Vec<Term> = match f.kind() {
            Kind::True => vec![Term::unit()],
            Kind::False => Vec::new(),
            Kind::Ap(name) => vec![Term {
                cube: Cube::literal(self.ap(name)?, true),
                ..Term::unit()
            }],
            Kind::Not(a) => {
                let name = a
                    .as_ap()
                    .ok_or_else(|| internal("negation above a non-atom"))?;
                vec![Term {
                    cube: Cube::literal(self.ap(name)?, false),
                    ..Term::unit()
                }]
            }
            Kind::And(ops) => {
                let mut acc = vec![Term::unit()];
                for o in ops {
                    let e = self.expand(o)?;
                    self.check_expansion(acc.len().saturating_mul(e.len()))?;
                    acc = self.product(&acc, &e)?;
                    if acc.is_empty() {
                        break;
                    }
                }
                acc
            }
            Kind::Or(ops) => {
                let mut acc = Vec::new();
                for o in ops {
                    let e = self.expand(o)?;
                    self.check_expansion(acc.len() + e.len())?;
                    for t in e.iter() {
                        insert_pruned(&mut acc, t.clone());
                    }
                }
                acc
            }
            Kind::Next(a) => vec![Term {
                next: obligations(a),
                ..Term::unit()
            }],
            Kind::Finally(b) => {
                let mut acc = (*self.expand(b)?).clone();
                for t in self.postpone(f, true)? {
                    insert_pruned(&mut acc, t);
                }
                acc
            }
            Kind::Globally(b) => match recurrence(b) {
                // G F c: c now, or postpone c with G F c alone as the next obligation (the
                // generic rule would also carry F c, a second state per recurrence: 2^k
                // states for k of them, which the shipped responses G(φ -> F(p | !φ)) are).
                Some(c) => {
                    let e = self.expand(&c)?;
                    let again = vec![f.clone()];
                    let mut acc: Vec<Term> = e
                        .iter()
                        .map(|t| Term {
                            next: union(&t.next, &again),
                            ..t.clone()
                        })
                        .collect();
                    let prom = self.promise(f)?;
                    insert_pruned(
                        &mut acc,
                        Term {
                            cube: Cube::TRUE,
                            next: again,
                            prom,
                        },
                    );
                    acc
                }
                None => {
                    let e = self.expand(b)?;
                    let later = self.postpone(f, false)?;
                    self.product(&e, &later)?
                }
            },
            Kind::Until(a, b) | Kind::WeakUntil(a, b) => {
                let strong = matches!(f.kind(), Kind::Until(..));
                let mut acc = (*self.expand(b)?).clone();
                let ea = self.expand(a)?;
                let later = self.postpone(f, strong)?;
                for t in self.product(&ea, &later)? {
                    insert_pruned(&mut acc, t);
                }
                acc
            }
            Kind::Release(a, b) | Kind::StrongRelease(a, b) => {
                // a R b = b & (a | X(a R b)); a M b adds a promise.
                let strong = matches!(f.kind(), Kind::StrongRelease(..));
                let eb = self.expand(b)?;
                let mut alt = (*self.expand(a)?).clone();
                for t in self.postpone(f, strong)? {
                    insert_pruned(&mut alt, t);
                }
                self.product(&eb, &alt)?
            }
            Kind::Implies(..) | Kind::Equiv(..) | Kind::Xor(..) => {
                return Err(internal("tableau input is not in negation normal form"));
            }
        };
        let rc = Rc::new(terms);
        self.memo.insert(f.clone(), rc.clone());
        Ok(rc)
    }

    fn ap(&self, name: &str) -> Result<usize, TranslateError> {
        self.ap_index
            .get(name)
            .copied()
            .ok_or_else(|| TranslateError::UnknownAp(name.to_string()))
    }

    /// Bound one state's expansion (a disjunctive normal form can blow up
    /// exponentially, e.g. a long `xor` chain) by the state budget and the clock,
    /// so that such formulas end with an error instead of hanging.
    fn check_expansion(&self, terms: usize) -> Result<(), TranslateError> {
        let max = self.max_states.min(MAX_TERMS_PER_STATE);
        if terms > max {
            return Err(TranslateError::StateBudget {
                max,
                stage: "tableau expansion",
            });
        }
        self.check_time()
    }

    /// The conjunction of two term lists, pruned. Quadratic in the lists and
    /// linear in the result per term (a long conjunction of responses makes
    /// seconds of it), so the clock is read every 64 terms.
    fn product(&self, a: &[Term], b: &[Term]) -> Result<Vec<Term>, TranslateError> {
        let mut out = Vec::new();
        let mut k = 0usize;
        for x in a {
            for y in b {
                if let Some(cube) = x.cube.and(y.cube) {
                    k += 1;
                    if k.is_multiple_of(64) {
                        self.check_time()?;
                    }
                    insert_pruned(
                        &mut out,
                        Term {
                            cube,
                            next: union(&x.next, &y.next),
                            prom: x.prom | y.prom,
                        },
                    );
                }
            }
        }
        Ok(out)
    }

    fn check_time(&self) -> Result<(), TranslateError> {
        match self.deadline {
            Some(d) if Instant::now() > d => Err(TranslateError::TimeBudget(self.budget)),
            _ => Ok(()),
        }
    }

    /// Build the TGBA of `f` (in NNF, see `normal.rs`) over `aps`.
    pub fn build(mut self, f: &Formula, aps: &[String]) -> Result<TableauResult, TranslateError> {
        let init = obligations(f);
        let mut index: HashMap<Vec<Formula>, u32> = HashMap::default();
        let mut sets: Vec<Vec<Formula>> = vec![init.clone()];
        index.insert(init, 0);
        let mut edges: Vec<Vec<(Vec<Formula>, Label, u64)>> = Vec::new();
        let mut i = 0;
        while i < sets.len() {
            self.check_time()?;
            let members = sets[i].clone();
            let mut terms = vec![Term::unit()];
            for m in &members {
                let e = self.expand(m)?;
                terms = self.product(&terms, &e)?;
                if terms.is_empty() {
                    break;
                }
                if terms.len() > 4096 {
                    self.check_time()?;
                }
            }
            edges.push(state_edges(terms));
            for (next, _, _) in edges.last().expect("just pushed") {
                if !index.contains_key(next) {
                    if sets.len() >= self.max_states {
                        return Err(TranslateError::StateBudget {
                            max: self.max_states,
                            stage: "tableau",
                        });
                    }
                    index.insert(next.clone(), sets.len() as u32);
                    sets.push(next.clone());
                }
            }
            i += 1;
        }
        let num_sets = self.eventualities.len();
        let mut tgba = Tgba {
            aps: aps.to_vec(),
            num_sets,
            states: vec![Vec::new(); sets.len()],
            initial: 0,
        };
        let all = tgba.all_sets();
        for (src, es) in edges.into_iter().enumerate() {
            for (next, label, prom) in es {
                tgba.add_edge(src as u32, index[&next], label, all & !prom);
            }
        }
        Ok(TableauResult { tgba, sets })
    }
}

/// `F c` or `F c1 | … | F cn` (= `F(c1 | … | cn)`): the `c` under `G` that makes `G b` a
/// recurrence `G F c`.
fn recurrence(b: &Formula) -> Option<Formula> {
    match b.kind() {
        Kind::Finally(c) => Some(c.clone()),
        Kind::Or(ops) => {
            let cs: Option<Vec<Formula>> = ops
                .iter()
                .map(|o| match o.kind() {
                    Kind::Finally(c) => Some(c.clone()),
                    _ => None,
                })
                .collect();
            cs.map(Formula::or)
        }
        _ => None,
    }
}

fn internal(what: &str) -> TranslateError {
    TranslateError::Internal(what.to_string())
}

/// Group a state's terms by (obligations, promises) and cut dominated terms
/// out of the letters of their dominators (Gastin & Oddoux 2001, §4).
fn state_edges(terms: Vec<Term>) -> Vec<(Vec<Formula>, Label, u64)> {
    let mut groups: Vec<(Term, Label)> = Vec::new();
    for t in terms {
        match groups
            .iter_mut()
            .find(|(g, _)| g.next == t.next && g.prom == t.prom)
        {
            Some((_, l)) => l.add_cube(t.cube),
            None => {
                let l = Label::from_cubes([t.cube]);
                groups.push((t, l));
            }
        }
    }
    for (_, l) in groups.iter_mut() {
        l.compact();
    }
    let originals: Vec<Label> = groups.iter().map(|(_, l)| l.clone()).collect();
    for j in 0..groups.len() {
        for i in 0..groups.len() {
            if i != j && groups[i].0.dominates_obligations(&groups[j].0) {
                let cut = groups[j].1.minus(&originals[i]);
                groups[j].1 = cut;
            }
        }
    }
    groups
        .into_iter()
        .filter(|(_, l)| !l.is_false())
        .map(|(t, l)| (t.next, l, t.prom))
        .collect()
}
