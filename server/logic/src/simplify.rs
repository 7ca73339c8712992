//! Language-preserving simplification applied before translation.
//!
//! Owns: the rewrite rules and the syntactic implication check they use.
//! Must not: change the language (every rule below is an LTL equivalence;
//! property-tested against [`crate::lasso::holds`]).
//!
//! The input is first put in negation normal form ([`crate::nnf`]), so the
//! output is NNF too. Rules, applied bottom-up until nothing changes:
//!
//! - Boolean: constants, idempotence, flattening; `x & y = 0` / `x | y = 1`
//!   when `x ⊑ !y` / `!x ⊑ y`; drop a conjunct implied by another (absorption
//!   `a & (a | b) = a`, `G a & a = G a`), drop a disjunct implying another
//!   (`F a | a = F a`); in context, drop disjuncts contradicted by a sibling
//!   conjunct (`a & (!a | b) = a & b`) and dually (`a | (!a & b) = a | b`).
//! - `X`: `X 1 = 1`, `X 0 = 0`, `X a & X b = X(a & b)`, `X a | X b = X(a | b)`,
//!   `X p = p` for prefix-invariant `p` (see below).
//! - `F`: `F F a = F a`, `F X a = X F a`, `F(a | b) = F a | F b`,
//!   `F(a U b) = F b`, `F(a M b) = F(a & b)`, `F(a & p) = F a & p`.
//! - `G`: `G G a = G a`, `G X a = X G a`, `G(a & b) = G a & G b`,
//!   `G(a R b) = G b`, `G(a W b) = G(a | b)`, `G(a | p) = G a | p`.
//! - Prefix-invariant `p` (built from `GF _`, `FG _` by `& | X F G`; true at
//!   one position iff at all): `F p = G p = X p = p`, so `F G F a = G F a`,
//!   `G F G a = F G a`, and `a U p = p`, `a R p = p`.
//! - `U R W M`: constants (`1 U b = F b`, `0 R b = G b`, `a W 0 = G a`,
//!   `a M 1 = F a`, ...), `a U a = a`, `a U (a U b) = a U b`,
//!   `(a U b) U b = a U b`, `a U F b = F b`, `a R G b = G b`, commutation
//!   with `X` (`X a U X b = X(a U b)`), and implication-based (Somenzi–Bloem,
//!   Spot's `tl_simplifier` "synt_impl"): `a U b = b` if `a ⊑ b`,
//!   `a U b = F b` if `!a ⊑ b`, `a W b = b` if `a ⊑ b`, `a W b = 1` if
//!   `!a ⊑ b`, `a R b = b` if `b ⊑ a`, `a R b = G b` if `a ⊑ !b`,
//!   `a M b = b` if `b ⊑ a`, `a M b = 0` if `a ⊑ !b`.
//!
//! `⊑` is [`implies`], a sound, incomplete syntactic check after Somenzi and
//! Bloem, "Efficient Büchi automata from LTL formulae" (CAV 2000), extended to
//! `W` and `M`.

use crate::formula::{Formula, FxHashMap as HashMap, Kind};
use crate::nnf::{negate, nnf};

/// Rewrites allowed in one [`simplify`] call: a guard against rule cycles,
/// far above what real formulas need.
const FUEL: usize = 100_000;
/// Recursion bound of the implication check (it is incomplete anyway).
const IMPLIES_DEPTH: usize = 24;

/// Simplify `f`: an equivalent formula never larger than `f`
/// (`simplify(f).size() <= f.size()`), usually smaller, and idempotent.
///
/// The rules work on negation normal form, and putting a formula in NNF can
/// blow it up: `!` pushed through `xor`/`<->` doubles the tree at each level
/// (a 10-term xor chain became a tree of 7 670 nodes). So every subformula
/// whose full simplification is larger than itself keeps its own operator
/// with simplified operands, top-down; the output is then NNF except around
/// those operators. It is NNF whenever the full rewrite does not grow `f`.
pub fn simplify(f: &Formula) -> Formula {
    let mut s = Simplifier::new();
    // To a fixpoint: a kept operator over rewritten operands may itself rewrite
    // within its size the second time (sizes never grow, so this ends).
    let mut cur = f.clone();
    for _ in 0..8 {
        let mut memo = HashMap::default();
        let next = s.bounded(&cur, &mut memo);
        if next == cur {
            break;
        }
        cur = next;
    }
    cur
}

impl Simplifier {
    fn new() -> Simplifier {
        Simplifier {
            memo: HashMap::with_capacity_and_hasher(64, Default::default()),
            imp: HashMap::with_capacity_and_hasher(256, Default::default()),
            neg: HashMap::with_capacity_and_hasher(64, Default::default()),
            fuel: FUEL,
        }
    }
}

/// The rewrite rules alone: NNF, then the rules to a fixpoint, with no size
/// bound. What translation wants (it puts the formula in NNF anyway, and the
/// rules make its automaton smaller); may be larger than `f` as a tree
/// (`a -> F b` becomes `!a | F b`, xor chains expand). For what is shown to a
/// user use [`simplify`].
pub fn rewrite(f: &Formula) -> Formula {
    Simplifier::new().full(f)
}

/// Syntactic implication `f ⊑ g` between NNF formulas: when true, every word
/// satisfying `f` satisfies `g`; false means "not shown".
pub fn implies(f: &Formula, g: &Formula) -> bool {
    let mut memo = HashMap::default();
    imp(f, g, IMPLIES_DEPTH, &mut memo)
}

fn imp(
    f: &Formula,
    g: &Formula,
    depth: usize,
    memo: &mut HashMap<(Formula, Formula), bool>,
) -> bool {
    if f == g || matches!(g.kind(), Kind::True) || matches!(f.kind(), Kind::False) {
        return true;
    }
    if depth == 0 || (is_literal(f) && is_literal(g)) {
        return false;
    }
    // Small questions are cheaper to answer again than to memoize.
    if f.size() + g.size() <= 6 {
        return imp_step(f, g, depth - 1, memo);
    }
    let key = (f.clone(), g.clone());
    if let Some(&r) = memo.get(&key) {
        return r;
    }
    // Provisional "no" breaks cycles; overwritten below.
    memo.insert(key.clone(), false);
    let r = imp_step(f, g, depth - 1, memo);
    memo.insert(key, r);
    r
}

fn is_literal(f: &Formula) -> bool {
    match f.kind() {
        Kind::Ap(_) => true,
        Kind::Not(a) => a.as_ap().is_some(),
        _ => false,
    }
}

/// The rules of `f ⊑ g`, recursing with budget `d`.
fn imp_step(
    f: &Formula,
    g: &Formula,
    d: usize,
    memo: &mut HashMap<(Formula, Formula), bool>,
) -> bool {
    let mut i = |x: &Formula, y: &Formula| imp(x, y, d, memo);
    (|| {
        // Decompose g first where that is exact (∧ on the right), then f.
        match g.kind() {
            Kind::And(v) => return v.iter().all(|gi| i(f, gi)),
            Kind::Or(v) if v.iter().any(|gi| i(f, gi)) => return true,
            _ => {}
        }
        match f.kind() {
            Kind::Or(v) => return v.iter().all(|fi| i(fi, g)),
            Kind::And(v) if v.iter().any(|fi| i(fi, g)) => return true,
            _ => {}
        }
        // Left-hand facts: G f1 ⇒ f1; f1 R f2 ⇒ f2; f1 M f2 ⇒ f2;
        // f1 U f2 and f1 W f2 ⇒ g when both operands do.
        let left = match f.kind() {
            Kind::Globally(f1) => i(f1, g),
            Kind::Release(_, f2) | Kind::StrongRelease(_, f2) => i(f2, g),
            Kind::Until(f1, f2) | Kind::WeakUntil(f1, f2) => i(f1, g) && i(f2, g),
            _ => false,
        };
        if left {
            return true;
        }
        match (f.kind(), g.kind()) {
            (_, Kind::Finally(g1)) if i(f, g1) => true,
            (Kind::Finally(f1) | Kind::Next(f1) | Kind::Until(_, f1), Kind::Finally(g1)) => {
                i(f1, g1)
            }
            (Kind::Next(f1), Kind::Next(g1)) | (Kind::Globally(f1), Kind::Next(g1)) => i(f1, g1),
            (Kind::Globally(f1), Kind::Globally(g1)) => i(f1, g1),
            (_, Kind::Until(_, g2)) if i(f, g2) => true,
            (Kind::Until(f1, f2), Kind::Until(g1, g2)) => i(f1, g1) && i(f2, g2),
            (_, Kind::WeakUntil(g1, g2)) if i(f, g2) => {
                let _ = g1;
                true
            }
            (Kind::Until(f1, f2) | Kind::WeakUntil(f1, f2), Kind::WeakUntil(g1, g2)) => {
                i(f1, g1) && i(f2, g2)
            }
            (Kind::Globally(f1), Kind::WeakUntil(g1, _)) => i(f1, g1),
            (_, Kind::Release(g1, g2) | Kind::StrongRelease(g1, g2)) if i(f, g1) && i(f, g2) => {
                true
            }
            (Kind::Release(f1, f2) | Kind::StrongRelease(f1, f2), Kind::Release(g1, g2)) => {
                i(f1, g1) && i(f2, g2)
            }
            (Kind::StrongRelease(f1, f2), Kind::StrongRelease(g1, g2)) => i(f1, g1) && i(f2, g2),
            (Kind::Globally(f1), Kind::Release(_, g2)) => i(f1, g2),
            _ => false,
        }
    })()
}

/// True at one position iff true at every position: built from `GF _`,
/// `FG _` and constants by `& | X F G`.
fn invariant(f: &Formula) -> bool {
    match f.kind() {
        Kind::True | Kind::False => true,
        Kind::Globally(a) if matches!(a.kind(), Kind::Finally(_)) => true,
        Kind::Finally(a) if matches!(a.kind(), Kind::Globally(_)) => true,
        Kind::And(v) | Kind::Or(v) => v.iter().all(invariant),
        Kind::Next(a) | Kind::Finally(a) | Kind::Globally(a) => invariant(a),
        _ => false,
    }
}

struct Simplifier {
    memo: HashMap<Formula, Formula>,
    imp: HashMap<(Formula, Formula), bool>,
    neg: HashMap<Formula, Formula>,
    fuel: usize,
}

impl Simplifier {
    /// The full rewrite of `f` (NNF, then the rules to a fixpoint).
    fn full(&mut self, f: &Formula) -> Formula {
        self.fuel = FUEL;
        let mut cur = nnf(f);
        for _ in 0..8 {
            let next = self.simp(&cur);
            if next == cur {
                break;
            }
            cur = next;
        }
        cur
    }

    /// The full rewrite when it is no larger than `f`; else `f`'s own operator
    /// over bounded operands (duplicate operands of `&`/`|` dropped), which is
    /// no larger than `f` by induction. Top-down, so a rule that costs a node
    /// (`F(a | b) = F a | F b`) still applies wherever the whole stays within
    /// its input's size. Memoised by node: shared subformulas are done once.
    fn bounded(&mut self, f: &Formula, memo: &mut HashMap<Formula, Formula>) -> Formula {
        if let Some(r) = memo.get(f) {
            return r.clone();
        }
        let full = self.full(f);
        let r = if full.size() <= f.size() {
            full
        } else {
            let dedup = |v: &[Formula], me: &mut Self, memo: &mut HashMap<Formula, Formula>| {
                let mut out: Vec<Formula> = Vec::with_capacity(v.len());
                for c in v {
                    let b = me.bounded(c, memo);
                    if !out.contains(&b) {
                        out.push(b);
                    }
                }
                out
            };
            match f.kind() {
                Kind::And(v) | Kind::Or(v) => {
                    let mut ops = dedup(v, self, memo);
                    match (ops.len(), f.kind()) {
                        (1, _) => ops.remove(0),
                        (_, Kind::And(_)) => Formula::and(ops),
                        _ => Formula::or(ops),
                    }
                }
                _ => rebuild(f, |c| self.bounded(c, memo)),
            }
        };
        memo.insert(f.clone(), r.clone());
        r
    }

    /// NNF of `!f`, cached (the implication checks ask for it repeatedly).
    fn neg(&mut self, f: &Formula) -> Formula {
        if let Some(n) = self.neg.get(f) {
            return n.clone();
        }
        let n = negate(f);
        self.neg.insert(f.clone(), n.clone());
        n
    }

    fn implies(&mut self, f: &Formula, g: &Formula) -> bool {
        imp(f, g, IMPLIES_DEPTH, &mut self.imp)
    }
    /// `!f ⊑ g`: `f | g` is valid.
    fn neg_implies(&mut self, f: &Formula, g: &Formula) -> bool {
        let nf = self.neg(f);
        self.implies(&nf, g)
    }
    /// `f ⊑ !g`: `f & g` is unsatisfiable.
    fn implies_neg(&mut self, f: &Formula, g: &Formula) -> bool {
        let ng = self.neg(g);
        self.implies(f, &ng)
    }

    fn simp(&mut self, f: &Formula) -> Formula {
        if let Some(r) = self.memo.get(f) {
            return r.clone();
        }
        // Iterate at the top (not recurse) so that the stack depth stays the
        // formula's depth however many rewrites fire.
        let mut node = rebuild(f, |c| self.simp(c));
        while self.fuel > 0 {
            match self.rule(&node) {
                Some(next) if next != node => {
                    self.fuel -= 1;
                    node = rebuild(&next, |c| self.simp(c));
                }
                _ => break,
            }
        }
        // `node` is a fixpoint (operands simplified, no rule applies), so a
        // later round or a shared subformula finds it at once.
        if self.fuel > 0 {
            self.memo.insert(node.clone(), node.clone());
        }
        self.memo.insert(f.clone(), node.clone());
        node
    }

    /// One rewrite at the top of `f` (whose operands are simplified), if any applies.
    fn rule(&mut self, f: &Formula) -> Option<Formula> {
        use Formula as F;
        let t = |x: &Formula| matches!(x.kind(), Kind::True);
        let ff = |x: &Formula| matches!(x.kind(), Kind::False);
        match f.kind() {
            Kind::True | Kind::False | Kind::Ap(_) => None,
            Kind::Not(a) => match a.kind() {
                Kind::True => Some(F::ff()),
                Kind::False => Some(F::tt()),
                Kind::Ap(_) => None,
                _ => Some(self.neg(a)),
            },
            Kind::And(v) => self.nary(v, true),
            Kind::Or(v) => self.nary(v, false),
            Kind::Next(a) => (t(a) || ff(a) || invariant(a)).then(|| a.clone()),
            Kind::Finally(a) => match a.kind() {
                _ if invariant(a) => Some(a.clone()),
                Kind::Finally(_) => Some(a.clone()),
                Kind::Next(b) => Some(F::next(F::finally(b.clone()))),
                Kind::Or(v) => Some(F::or(v.iter().map(|x| F::finally(x.clone())).collect())),
                Kind::Until(_, c) => Some(F::finally(c.clone())),
                Kind::StrongRelease(b, c) => Some(F::finally(F::and2(b.clone(), c.clone()))),
                Kind::And(v) if v.iter().any(invariant) && !v.iter().all(invariant) => {
                    let (inv, rest): (Vec<_>, Vec<_>) = v.iter().cloned().partition(invariant);
                    Some(F::and2(F::finally(F::and(rest)), F::and(inv)))
                }
                _ => None,
            },
            Kind::Globally(a) => match a.kind() {
                _ if invariant(a) => Some(a.clone()),
                Kind::Globally(_) => Some(a.clone()),
                Kind::Next(b) => Some(F::next(F::globally(b.clone()))),
                Kind::And(v) => Some(F::and(v.iter().map(|x| F::globally(x.clone())).collect())),
                Kind::Release(_, c) => Some(F::globally(c.clone())),
                Kind::WeakUntil(b, c) => Some(F::globally(F::or2(b.clone(), c.clone()))),
                Kind::Or(v) if v.iter().any(invariant) && !v.iter().all(invariant) => {
                    let (inv, rest): (Vec<_>, Vec<_>) = v.iter().cloned().partition(invariant);
                    Some(F::or2(F::globally(F::or(rest)), F::or(inv)))
                }
                _ => None,
            },
            Kind::Until(a, b) => {
                if t(b) || ff(b) || invariant(b) || a == b || ff(a) {
                    return Some(b.clone());
                }
                if t(a) {
                    return Some(F::finally(b.clone()));
                }
                match (a.kind(), b.kind()) {
                    (_, Kind::Finally(_)) => return Some(b.clone()),
                    (_, Kind::Until(b1, _)) if b1 == a => return Some(b.clone()),
                    (Kind::Until(_, a2), _) if a2 == b => return Some(a.clone()),
                    (Kind::Next(x), Kind::Next(y)) => {
                        return Some(F::next(F::until(x.clone(), y.clone())));
                    }
                    _ => {}
                }
                if self.implies(a, b) {
                    return Some(b.clone());
                }
                if self.neg_implies(a, b) {
                    return Some(F::finally(b.clone()));
                }
                None
            }
            Kind::Release(a, b) => {
                if t(b) || ff(b) || invariant(b) || a == b || t(a) {
                    return Some(b.clone());
                }
                if ff(a) {
                    return Some(F::globally(b.clone()));
                }
                match (a.kind(), b.kind()) {
                    (_, Kind::Globally(_)) => return Some(b.clone()),
                    (_, Kind::Release(b1, _)) if b1 == a => return Some(b.clone()),
                    (Kind::Release(_, a2), _) if a2 == b => return Some(a.clone()),
                    (Kind::Next(x), Kind::Next(y)) => {
                        return Some(F::next(F::release(x.clone(), y.clone())));
                    }
                    _ => {}
                }
                if self.implies(b, a) {
                    return Some(b.clone());
                }
                if self.implies_neg(a, b) {
                    return Some(F::globally(b.clone()));
                }
                None
            }
            Kind::WeakUntil(a, b) => {
                if t(b) || t(a) {
                    return Some(F::tt());
                }
                if ff(a) || a == b {
                    return Some(b.clone());
                }
                if ff(b) {
                    return Some(F::globally(a.clone()));
                }
                match (a.kind(), b.kind()) {
                    (_, Kind::WeakUntil(b1, _)) if b1 == a => return Some(b.clone()),
                    (Kind::Next(x), Kind::Next(y)) => {
                        return Some(F::next(F::weak_until(x.clone(), y.clone())));
                    }
                    _ => {}
                }
                if self.implies(a, b) {
                    return Some(b.clone());
                }
                if self.neg_implies(a, b) {
                    return Some(F::tt());
                }
                None
            }
            Kind::StrongRelease(a, b) => {
                if ff(b) || ff(a) {
                    return Some(F::ff());
                }
                if t(a) || a == b {
                    return Some(b.clone());
                }
                if t(b) {
                    return Some(F::finally(a.clone()));
                }
                match (a.kind(), b.kind()) {
                    (_, Kind::StrongRelease(b1, _)) if b1 == a => return Some(b.clone()),
                    (Kind::Next(x), Kind::Next(y)) => {
                        return Some(F::next(F::strong_release(x.clone(), y.clone())));
                    }
                    _ => {}
                }
                if self.implies(b, a) {
                    return Some(b.clone());
                }
                if self.implies_neg(a, b) {
                    return Some(F::ff());
                }
                None
            }
            // Not in NNF; `simplify` never feeds these (nnf first), but stay total.
            Kind::Xor(..) | Kind::Implies(..) | Kind::Equiv(..) => Some(nnf(f)),
        }
    }

    /// Rules for `&` (`conj`) and `|` over simplified operands.
    fn nary(&mut self, v: &[Formula], conj: bool) -> Option<Formula> {
        use Formula as F;
        let absorbing = |x: &Formula| {
            matches!(x.kind(), Kind::False if conj) || matches!(x.kind(), Kind::True if !conj)
        };
        let neutral = |x: &Formula| {
            matches!(x.kind(), Kind::True if conj) || matches!(x.kind(), Kind::False if !conj)
        };
        let build = |ops: Vec<Formula>| if conj { F::and(ops) } else { F::or(ops) };
        if v.iter().any(absorbing) {
            return Some(F::constant(!conj));
        }
        // Idempotence, neutral elements.
        let mut ops: Vec<Formula> = Vec::with_capacity(v.len());
        for x in v {
            if !neutral(x) && !ops.contains(x) {
                ops.push(x.clone());
            }
        }
        // X a ∘ X b = X(a ∘ b)
        let nexts: Vec<Formula> = ops
            .iter()
            .filter_map(|x| match x.kind() {
                Kind::Next(a) => Some(a.clone()),
                _ => None,
            })
            .collect();
        if nexts.len() >= 2 {
            let first = ops
                .iter()
                .position(|x| matches!(x.kind(), Kind::Next(_)))
                .expect("has X");
            let mut out: Vec<Formula> = Vec::new();
            for (k, x) in ops.iter().enumerate() {
                if k == first {
                    out.push(F::next(build(nexts.clone())));
                } else if !matches!(x.kind(), Kind::Next(_)) {
                    out.push(x.clone());
                }
            }
            return Some(build(out));
        }
        // Complementary operands: x & y = 0 if x ⊑ !y; x | y = 1 if !x ⊑ y.
        for i in 0..ops.len() {
            for j in i + 1..ops.len() {
                let clash = if conj {
                    let nj = self.neg(&ops[j]);
                    self.implies(&ops[i], &nj)
                } else {
                    let ni = self.neg(&ops[i]);
                    self.implies(&ni, &ops[j])
                };
                if clash {
                    return Some(F::constant(!conj));
                }
            }
        }
        // Drop an operand made redundant by another: in a conjunction one
        // implied by a sibling, in a disjunction one implying a sibling.
        let mut k = 0;
        while k < ops.len() {
            let y = ops[k].clone();
            let redundant = ops.iter().enumerate().any(|(j, x)| {
                j != k
                    && if conj {
                        self.implies(x, &y)
                    } else {
                        self.implies(&y, x)
                    }
            });
            if redundant {
                ops.remove(k);
            } else {
                k += 1;
            }
        }
        // In context: inside a conjunction, a disjunct contradicted by a
        // sibling conjunct is false there; dually for disjunctions.
        let mut changed = false;
        for k in 0..ops.len() {
            let inner = match (ops[k].kind(), conj) {
                (Kind::Or(w), true) | (Kind::And(w), false) => w.clone(),
                _ => continue,
            };
            let siblings: Vec<Formula> = ops
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != k)
                .map(|(_, x)| x.clone())
                .collect();
            let kept: Vec<Formula> = inner
                .iter()
                .filter(|d| {
                    let nd = self.neg(d);
                    !siblings.iter().any(|c| {
                        if conj {
                            self.implies(c, &nd)
                        } else {
                            self.implies(&nd, c)
                        }
                    })
                })
                .cloned()
                .collect();
            if kept.len() != inner.len() {
                ops[k] = if conj { F::or(kept) } else { F::and(kept) };
                changed = true;
            }
        }
        let out = build(ops);
        let orig = build(v.to_vec());
        (changed || out != orig).then_some(out)
    }
}

/// `f` with its operands replaced by `map(operand)`.
fn rebuild(f: &Formula, mut map: impl FnMut(&Formula) -> Formula) -> Formula {
    use Formula as F;
    match f.kind() {
        Kind::True | Kind::False | Kind::Ap(_) => f.clone(),
        Kind::Not(a) => F::not(map(a)),
        Kind::And(v) => F::and(v.iter().map(&mut map).collect()),
        Kind::Or(v) => F::or(v.iter().map(&mut map).collect()),
        Kind::Xor(a, b) => F::xor(map(a), map(b)),
        Kind::Implies(a, b) => F::implies(map(a), map(b)),
        Kind::Equiv(a, b) => F::equiv(map(a), map(b)),
        Kind::Next(a) => F::next(map(a)),
        Kind::Finally(a) => F::finally(map(a)),
        Kind::Globally(a) => F::globally(map(a)),
        Kind::Until(a, b) => F::until(map(a), map(b)),
        Kind::Release(a, b) => F::release(map(a), map(b)),
        Kind::WeakUntil(a, b) => F::weak_until(map(a), map(b)),
        Kind::StrongRelease(a, b) => F::strong_release(map(a), map(b)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{lasso::holds, parse, random};
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn p(s: &str) -> Formula {
        parse(s).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn rewrites_fire() {
        for (src, want) in [
            // Boolean
            ("a & true", "a"),
            ("a | true", "1"),
            ("a & false", "0"),
            ("a & a & b", "a & b"),
            ("a & !a", "0"),
            ("a | !a", "1"),
            ("a & (a | b)", "a"),
            ("a | (a & b)", "a"),
            ("a & (!a | b)", "a & b"),
            ("a | (!a & b)", "a | b"),
            ("!(a -> b) | !a", "!b | !a"),
            ("F a & G !a", "0"),
            // X
            ("X true", "1"),
            ("X false", "0"),
            ("X a & X b", "X(a & b)"),
            ("X a | X b", "X(a | b)"),
            ("X G F a", "GFa"),
            // F / G
            ("F F a", "Fa"),
            ("G G a", "Ga"),
            ("F G F a", "GFa"),
            ("G F G a", "FGa"),
            ("F X a", "XFa"),
            ("G X a", "XGa"),
            ("F(a | b)", "Fa | Fb"),
            ("G(a & b)", "Ga & Gb"),
            ("F(a U b)", "Fb"),
            ("F(a M b)", "F(a & b)"),
            ("G(a R b)", "Gb"),
            ("G(a W b)", "G(a | b)"),
            ("F(a & G F b)", "Fa & GFb"),
            ("G(a | F G b)", "Ga | FGb"),
            ("F a | a", "Fa"),
            ("G a & a", "Ga"),
            ("G a | a", "a"),
            ("F a & a", "a"),
            // U R W M
            ("true U a", "Fa"),
            ("false U a", "a"),
            ("a U false", "0"),
            ("a U a", "a"),
            ("a U (a U b)", "a U b"),
            ("(a U b) U b", "a U b"),
            ("a U F b", "Fb"),
            ("(a & b) U b", "b"),
            ("!a U a", "Fa"),
            ("(a | b) U (b | c)", "(a | b) U (b | c)"),
            ("false R a", "Ga"),
            ("true R a", "a"),
            ("a R G b", "Gb"),
            ("a R (a & b)", "a & b"),
            ("!a R a", "Ga"),
            ("a W false", "Ga"),
            ("true W a", "1"),
            ("a W (a | b)", "a | b"),
            ("a W !a", "1"),
            ("a M true", "Fa"),
            ("a M (a & b)", "a & b"),
            ("!a M a", "0"),
            ("X a U X b", "X(a U b)"),
            ("X a R X b", "X(a R b)"),
            ("a U G F b", "GFb"),
            // Non-NNF input comes out in NNF.
            ("!(a -> F b)", "a & G!b"),
            ("G(h -> s) & G(!h -> F p)", "G(!h | s) & G(h | Fp)"),
        ] {
            // The rules themselves; `simplify` applies them only where the
            // whole stays within its input's size (a few cost a node).
            let got = Simplifier::new().full(&p(src));
            assert_eq!(got, p(want), "{src}: got {got}");
            let bounded = simplify(&p(src));
            assert!(bounded.size() <= p(src).size(), "{src}: {bounded}");
            if p(want).size() <= p(src).size() {
                assert_eq!(bounded, p(want), "{src}: simplify gave {bounded}");
            }
        }
    }

    #[test]
    fn sizes_shrink_on_redundant_specs() {
        let f = p("G(a -> F b) & G(a -> F b) & G G (c | true) & F F F d & (d | (d & e))");
        let s = simplify(&f);
        assert_eq!(s, p("G(!a | Fb) & d"));
        assert!(s.size() < f.size() / 2, "{} -> {}", f.size(), s.size());
    }

    #[test]
    fn exponential_expansions_stay_shared() {
        // nnf of a 28-term xor chain has a tree of ~2^28 nodes but a small DAG.
        // (Until issue 15 simplify returned that NNF, asserting its tree size
        // saturated above 2^20; now it must not grow, so the chain stays a chain.)
        let names: Vec<String> = (0..28).map(|i| format!("p{i}")).collect();
        let src = names.join(" xor ");
        let f = p(&src);
        let t = std::time::Instant::now();
        let s = simplify(&f);
        assert!(t.elapsed().as_secs_f64() < 5.0, "took {:?}", t.elapsed());
        assert_eq!(s.aps().len(), 28);
        assert!(crate::is_nnf(&nnf(&s)));
        assert!(
            nnf(&s).size() > 1 << 20,
            "the NNF tree saturates instead of overflowing"
        );
        assert!(s.size() <= f.size(), "{} -> {}", f.size(), s.size());
        for letter in [0u64, 1, 3, 0xff_ffff, 0xabc_def1] {
            let odd = letter.count_ones() % 2 == 1;
            assert_eq!(holds(&s, &names, &[letter], &[0]), odd);
        }
    }

    #[test]
    fn simplification_never_grows_a_formula() {
        // The case: a 10-term xor chain (7 670 nodes after NNF before the bound).
        let names: Vec<String> = (0..10).map(|i| format!("p{i}")).collect();
        let f = p(&names.join(" xor "));
        let s = simplify(&f);
        assert!(
            nnf(&f).size() > 1000,
            "NNF alone blows up: {}",
            nnf(&f).size()
        );
        assert!(s.size() <= f.size(), "{} -> {}: {s}", f.size(), s.size());
        // Operands are still simplified under a kept operator, and the rest is NNF.
        let g = p("G(a -> F b) & G(a -> F b) & (x xor y xor z xor w) & !(c & X d)");
        let sg = simplify(&g);
        assert!(sg.size() < g.size(), "{g} -> {sg}");
        assert_eq!(sg.to_string().matches("Fb").count(), 1, "{sg}");
        // A formula whose full rewrite is no larger still comes out in NNF.
        let h = p("!(a -> F b) | G(!h | s) | (c & c)");
        assert!(crate::is_nnf(&simplify(&h)), "{}", simplify(&h));
    }

    #[test]
    fn implication_check() {
        let yes = [
            ("a", "a | b"),
            ("a & b", "a"),
            ("G a", "a"),
            ("a", "F a"),
            ("X a", "F a"),
            ("G a", "X a"),
            ("a U b", "F b"),
            ("b", "a U b"),
            ("a U b", "(a | c) U b"),
            ("G a", "a W b"),
            ("a & b", "a R b"),
            ("G b", "a R b"),
            ("a M b", "a R b"),
            ("a M b", "b"),
            ("false", "a"),
            ("a", "true"),
        ];
        for (f, g) in yes {
            assert!(implies(&p(f), &p(g)), "{f} ⊑ {g}");
        }
        for (f, g) in [
            ("a | b", "a"),
            ("F a", "a"),
            ("a R b", "a M b"),
            ("a", "G a"),
            ("a W b", "a U b"),
        ] {
            assert!(!implies(&p(f), &p(g)), "{f} ⋢ {g}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]
        #[test]
        fn simplify_preserves_the_language(seed in any::<u64>(), size in 1usize..22) {
            let aps = ["a", "b", "c"];
            let names: Vec<String> = aps.iter().map(|s| s.to_string()).collect();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let f = random::formula(&mut rng, &aps, size);
            let s = simplify(&f);
            // NNF unless NNF would be larger than the input (then operators are kept).
            prop_assert!(crate::is_nnf(&s) || Simplifier::new().full(&f).size() > f.size(), "seed {} f {} s {}", seed, f, s);
            prop_assert!(s.size() <= f.size(), "grew: seed {} f {} ({}) -> {} ({})", seed, f, f.size(), s, s.size());
            prop_assert_eq!(simplify(&s), s.clone(), "not idempotent: seed {} f {}", seed, f);
            for _ in 0..5 {
                let (pre, cyc) = random::lasso_word(&mut rng, 3, 3, 4);
                prop_assert_eq!(holds(&f, &names, &pre, &cyc), holds(&s, &names, &pre, &cyc),
                    "seed {} f {} simplified {} word {:?} {:?}", seed, f, s, pre, cyc);
            }
        }

        #[test]
        fn implication_is_sound(seed in any::<u64>(), size in 1usize..10) {
            let aps = ["a", "b"];
            let names: Vec<String> = aps.iter().map(|s| s.to_string()).collect();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let f = nnf(&random::formula(&mut rng, &aps, size));
            let g = nnf(&random::formula(&mut rng, &aps, size));
            for (x, y) in [(&f, &g), (&f, &Formula::or2(f.clone(), g.clone())), (&Formula::and2(f.clone(), g.clone()), &g)] {
                if implies(x, y) {
                    for _ in 0..6 {
                        let (pre, cyc) = random::lasso_word(&mut rng, 2, 3, 3);
                        prop_assert!(!holds(x, &names, &pre, &cyc) || holds(y, &names, &pre, &cyc),
                            "seed {}: {} ⊑ {} refuted by {:?} {:?}", seed, x, y, pre, cyc);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod soak {
    use super::*;
    use crate::{lasso::holds, random};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Long differential run: `SOAK_CASES=200000 cargo test -p rtlplan-logic --release -- --ignored soak`.
    #[test]
    #[ignore]
    fn soak_simplify_and_nnf() {
        let n: u64 = std::env::var("SOAK_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(100_000);
        let aps = ["a", "b", "c", "d"];
        let names: Vec<String> = aps.iter().map(|s| s.to_string()).collect();
        let mut shrunk = 0usize;
        for seed in 0..n {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let f = random::formula(&mut rng, &aps, 5 + (seed as usize % 26));
            let s = simplify(&f);
            shrunk += f.size().saturating_sub(s.size());
            for _ in 0..8 {
                let (pre, cyc) = random::lasso_word(&mut rng, 4, 4, 5);
                assert_eq!(
                    holds(&f, &names, &pre, &cyc),
                    holds(&s, &names, &pre, &cyc),
                    "seed {seed}: {f} vs {s} on {pre:?} {cyc:?}"
                );
            }
        }
        eprintln!("{n} formulas, {shrunk} nodes removed");
    }
}
