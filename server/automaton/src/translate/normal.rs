//! Negation normal form with light, purely local simplifications, the input
//! form of the tableau.
//!
//! Owns: pushing negations to the atoms and rewriting `->`, `<->`, `xor`, so
//! that the tableau sees only `true false a !a & | X F G U R W M`, with n-ary
//! `&`/`|` flattened, deduplicated and sorted (hash-consing then makes equal
//! obligations the same node, which is what merges tableau states on the fly).
//! Rules are the standard ones of Somenzi & Bloem (2000) §3 and Spot's basic
//! rewritings (`F F a = F a`, `G G a = G a`, `G F G a = F G a`, `F G F a = G F a`,
//! constants in `U R W M`). Must not: do anything needing implication checks
//! (that is `rtlplan_logic`'s simplifier).

use std::collections::HashMap;

use rtlplan_logic::{Formula, Kind};

/// Rewrites formulas to simplified NNF, memoised per (formula, polarity).
#[derive(Default)]
pub struct Normalizer {
    memo: HashMap<(Formula, bool), Formula>,
}

impl Normalizer {
    /// NNF of `f` (or of `!f` when `negate`).
    pub fn nnf(&mut self, f: &Formula, negate: bool) -> Formula {
        if let Some(r) = self.memo.get(&(f.clone(), negate)) {
            return r.clone();
        }
        let r = self.compute(f, negate);
        self.memo.insert((f.clone(), negate), r.clone());
        r
    }

    fn compute(&mut self, f: &Formula, neg: bool) -> Formula {
        match f.kind() {
            Kind::True => Formula::constant(!neg),
            Kind::False => Formula::constant(neg),
            Kind::Ap(_) => {
                if neg {
                    Formula::not(f.clone())
                } else {
                    f.clone()
                }
            }
            Kind::Not(a) => self.nnf(a, !neg),
            Kind::And(v) | Kind::Or(v) => {
                let conj = matches!(f.kind(), Kind::And(_)) != neg;
                let ops: Vec<Formula> = v.iter().map(|x| self.nnf(x, neg)).collect();
                nary(ops, conj)
            }
            Kind::Implies(a, b) => {
                // a -> b = !a | b ; !(a -> b) = a & !b
                if neg {
                    let ops = vec![self.nnf(a, false), self.nnf(b, true)];
                    nary(ops, true)
                } else {
                    let ops = vec![self.nnf(a, true), self.nnf(b, false)];
                    nary(ops, false)
                }
            }
            Kind::Equiv(a, b) | Kind::Xor(a, b) => {
                // a <-> b = (a & b) | (!a & !b); xor is its negation.
                let equiv = matches!(f.kind(), Kind::Equiv(..)) != neg;
                let (pa, na) = (self.nnf(a, false), self.nnf(a, true));
                let (pb, nb) = (self.nnf(b, false), self.nnf(b, true));
                if equiv {
                    nary(
                        vec![nary(vec![pa, pb], true), nary(vec![na, nb], true)],
                        false,
                    )
                } else {
                    nary(
                        vec![nary(vec![pa, nb], true), nary(vec![na, pb], true)],
                        false,
                    )
                }
            }
            Kind::Next(a) => next(self.nnf(a, neg)),
            Kind::Finally(a) => {
                let x = self.nnf(a, neg);
                if neg { globally(x) } else { finally(x) }
            }
            Kind::Globally(a) => {
                let x = self.nnf(a, neg);
                if neg { finally(x) } else { globally(x) }
            }
            Kind::Until(a, b) => {
                let (x, y) = (self.nnf(a, neg), self.nnf(b, neg));
                if neg { release(x, y) } else { until(x, y) }
            }
            Kind::Release(a, b) => {
                let (x, y) = (self.nnf(a, neg), self.nnf(b, neg));
                if neg { until(x, y) } else { release(x, y) }
            }
            Kind::WeakUntil(a, b) => {
                let (x, y) = (self.nnf(a, neg), self.nnf(b, neg));
                // !(a W b) = !a M !b
                if neg {
                    strong_release(x, y)
                } else {
                    weak_until(x, y)
                }
            }
            Kind::StrongRelease(a, b) => {
                let (x, y) = (self.nnf(a, neg), self.nnf(b, neg));
                // !(a M b) = !a W !b
                if neg {
                    weak_until(x, y)
                } else {
                    strong_release(x, y)
                }
            }
        }
    }
}

fn is_true(f: &Formula) -> bool {
    matches!(f.kind(), Kind::True)
}
fn is_false(f: &Formula) -> bool {
    matches!(f.kind(), Kind::False)
}

/// The complementary literal of `f` when `f` is `a` or `!a`.
fn complement_literal(f: &Formula) -> Option<Formula> {
    match f.kind() {
        Kind::Ap(_) => Some(Formula::not(f.clone())),
        Kind::Not(a) if a.as_ap().is_some() => Some(a.clone()),
        _ => None,
    }
}

/// n-ary `&` (`conj`) or `|`: flattened, units removed, absorbing constant,
/// deduplicated, sorted by id, `a & !a` detected.
pub fn nary(ops: Vec<Formula>, conj: bool) -> Formula {
    let mut flat: Vec<Formula> = Vec::with_capacity(ops.len());
    for f in ops {
        match (f.kind(), conj) {
            (Kind::And(v), true) | (Kind::Or(v), false) => flat.extend(v.iter().cloned()),
            _ => flat.push(f),
        }
    }
    type Test = fn(&Formula) -> bool;
    let (unit, zero): (Test, Test) = if conj {
        (is_true, is_false)
    } else {
        (is_false, is_true)
    };
    if flat.iter().any(zero) {
        return Formula::constant(!conj);
    }
    flat.retain(|f| !unit(f));
    flat.sort();
    flat.dedup();
    for f in &flat {
        if let Some(c) = complement_literal(f)
            && flat.binary_search(&c).is_ok()
        {
            return Formula::constant(!conj);
        }
    }
    if conj {
        Formula::and(flat)
    } else {
        Formula::or(flat)
    }
}

fn next(a: Formula) -> Formula {
    if is_true(&a) || is_false(&a) {
        a
    } else {
        Formula::next(a)
    }
}

fn finally(a: Formula) -> Formula {
    match a.kind() {
        Kind::True | Kind::False | Kind::Finally(_) => a,
        // F G F x = G F x
        Kind::Globally(b) if matches!(b.kind(), Kind::Finally(_)) => a,
        // F (true U b) handled by `until`; F(a M b) stays.
        _ => Formula::finally(a),
    }
}

fn globally(a: Formula) -> Formula {
    match a.kind() {
        Kind::True | Kind::False | Kind::Globally(_) => a,
        // G F G x = F G x
        Kind::Finally(b) if matches!(b.kind(), Kind::Globally(_)) => a,
        // G(a & b) = G a & G b: smaller obligations merge better.
        Kind::And(v) => nary(v.iter().map(|x| globally(x.clone())).collect(), true),
        _ => Formula::globally(a),
    }
}

fn until(a: Formula, b: Formula) -> Formula {
    if is_true(&b) || is_false(&b) || is_false(&a) {
        return b;
    }
    if is_true(&a) {
        return finally(b);
    }
    if a == b {
        return a;
    }
    Formula::until(a, b)
}

fn release(a: Formula, b: Formula) -> Formula {
    if is_true(&b) || is_false(&b) || is_true(&a) {
        return b;
    }
    if is_false(&a) {
        return globally(b);
    }
    if a == b {
        return a;
    }
    Formula::release(a, b)
}

fn weak_until(a: Formula, b: Formula) -> Formula {
    if is_true(&a) || is_true(&b) {
        return Formula::tt();
    }
    if is_false(&a) {
        return b;
    }
    if is_false(&b) {
        return globally(a);
    }
    if a == b {
        return a;
    }
    Formula::weak_until(a, b)
}

fn strong_release(a: Formula, b: Formula) -> Formula {
    if is_false(&a) || is_false(&b) {
        return Formula::ff();
    }
    if is_true(&a) {
        return b;
    }
    if is_true(&b) {
        return finally(a);
    }
    if a == b {
        return a;
    }
    Formula::strong_release(a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ap(n: &str) -> Formula {
        Formula::ap(n)
    }

    #[test]
    fn negations_reach_the_atoms() {
        let mut n = Normalizer::default();
        let f = Formula::not(Formula::until(ap("a"), Formula::globally(ap("b"))));
        let r = n.nnf(&f, false);
        let expect = Formula::release(
            Formula::not(ap("a")),
            Formula::finally(Formula::not(ap("b"))),
        );
        assert_eq!(r, expect);
        let g = Formula::not(Formula::implies(ap("a"), Formula::next(ap("b"))));
        let r = n.nnf(&g, false);
        assert_eq!(
            r,
            nary(vec![ap("a"), Formula::next(Formula::not(ap("b")))], true)
        );
    }

    #[test]
    fn basic_rewrites() {
        let mut n = Normalizer::default();
        let ffa = Formula::finally(Formula::finally(ap("a")));
        assert_eq!(n.nnf(&ffa, false), Formula::finally(ap("a")));
        let gfg = Formula::globally(Formula::finally(Formula::globally(ap("a"))));
        assert_eq!(
            n.nnf(&gfg, false),
            Formula::finally(Formula::globally(ap("a")))
        );
        let contradiction = Formula::and2(ap("a"), Formula::not(ap("a")));
        assert_eq!(n.nnf(&contradiction, false), Formula::ff());
        let wf = Formula::weak_until(ap("a"), Formula::ff());
        assert_eq!(n.nnf(&wf, false), Formula::globally(ap("a")));
        // Operand order does not matter after normalisation.
        let x = n.nnf(&Formula::and2(ap("b"), ap("a")), false);
        let y = n.nnf(&Formula::and2(ap("a"), ap("b")), false);
        assert_eq!(x, y);
    }
}
