//! Negation normal form.
//!
//! Owns: pushing negations down to the propositions and eliminating `->`,
//! `<->` and `xor`, using the dual operators (`F`/`G`, `U`/`R`, `W`/`M`).
//! Must not simplify beyond that: the result has the same structure otherwise.
//! `<->` and `xor` expand into both polarities of their operands, so nested
//! equivalences can grow the tree (the DAG stays shared by hash-consing).

use crate::formula::{Formula, FxHashMap as HashMap, Kind};

/// `f` in negation normal form: only `true false`, propositions, `!` applied
/// to propositions, `& | X F G U R W M`.
pub fn nnf(f: &Formula) -> Formula {
    Nnf::default().go(f, true)
}

/// The negation normal form of `!f`.
pub fn negate(f: &Formula) -> Formula {
    Nnf::default().go(f, false)
}

/// Is `f` already in negation normal form? (Visits shared subformulas once.)
pub fn is_nnf(f: &Formula) -> bool {
    let mut seen: HashMap<Formula, ()> = HashMap::default();
    let mut stack = vec![f.clone()];
    while let Some(g) = stack.pop() {
        if seen.insert(g.clone(), ()).is_some() {
            continue;
        }
        match g.kind() {
            Kind::True | Kind::False | Kind::Ap(_) => {}
            Kind::Not(a) if a.as_ap().is_some() => {}
            Kind::Not(_) | Kind::Xor(..) | Kind::Implies(..) | Kind::Equiv(..) => return false,
            _ => stack.extend(g.children().into_iter().cloned()),
        }
    }
    true
}

#[derive(Default)]
struct Nnf {
    memo: HashMap<(Formula, bool), Formula>,
}

impl Nnf {
    fn go(&mut self, f: &Formula, pos: bool) -> Formula {
        if let Some(r) = self.memo.get(&(f.clone(), pos)) {
            return r.clone();
        }
        let r = self.rewrite(f, pos);
        self.memo.insert((f.clone(), pos), r.clone());
        r
    }

    fn rewrite(&mut self, f: &Formula, pos: bool) -> Formula {
        use Formula as F;
        match f.kind() {
            Kind::True => F::constant(pos),
            Kind::False => F::constant(!pos),
            Kind::Ap(_) => {
                if pos {
                    f.clone()
                } else {
                    F::not(f.clone())
                }
            }
            Kind::Not(a) => self.go(a, !pos),
            Kind::And(v) | Kind::Or(v) => {
                let ops = v.iter().map(|g| self.go(g, pos)).collect();
                if matches!(f.kind(), Kind::And(_)) == pos {
                    F::and(ops)
                } else {
                    F::or(ops)
                }
            }
            // a xor b = (a & !b) | (!a & b); !(a xor b) = (a & b) | (!a & !b)
            Kind::Xor(a, b) => {
                let (pa, na) = (self.go(a, true), self.go(a, false));
                let (pb, nb) = (self.go(b, true), self.go(b, false));
                if pos {
                    F::or2(F::and2(pa, nb), F::and2(na, pb))
                } else {
                    F::or2(F::and2(pa, pb), F::and2(na, nb))
                }
            }
            Kind::Equiv(a, b) => {
                let (pa, na) = (self.go(a, true), self.go(a, false));
                let (pb, nb) = (self.go(b, true), self.go(b, false));
                if pos {
                    F::or2(F::and2(pa, pb), F::and2(na, nb))
                } else {
                    F::or2(F::and2(pa, nb), F::and2(na, pb))
                }
            }
            Kind::Implies(a, b) => {
                if pos {
                    F::or2(self.go(a, false), self.go(b, true))
                } else {
                    F::and2(self.go(a, true), self.go(b, false))
                }
            }
            Kind::Next(a) => F::next(self.go(a, pos)),
            Kind::Finally(a) => {
                let a = self.go(a, pos);
                if pos { F::finally(a) } else { F::globally(a) }
            }
            Kind::Globally(a) => {
                let a = self.go(a, pos);
                if pos { F::globally(a) } else { F::finally(a) }
            }
            Kind::Until(a, b)
            | Kind::Release(a, b)
            | Kind::WeakUntil(a, b)
            | Kind::StrongRelease(a, b) => {
                let (a, b) = (self.go(a, pos), self.go(b, pos));
                match (f.kind(), pos) {
                    (Kind::Until(..), true) | (Kind::Release(..), false) => F::until(a, b),
                    (Kind::Release(..), true) | (Kind::Until(..), false) => F::release(a, b),
                    (Kind::WeakUntil(..), true) | (Kind::StrongRelease(..), false) => {
                        F::weak_until(a, b)
                    }
                    _ => F::strong_release(a, b),
                }
            }
        }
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
        parse(s).unwrap()
    }

    #[test]
    fn known_forms() {
        for (src, want) in [
            ("!(a & b)", "!a | !b"),
            ("!(a -> b)", "a & !b"),
            ("a -> b", "!a | b"),
            ("!F a", "G!a"),
            ("!G a", "F!a"),
            ("!(a U b)", "!a R !b"),
            ("!(a R b)", "!a U !b"),
            ("!(a W b)", "!a M !b"),
            ("!(a M b)", "!a W !b"),
            ("!X!a", "Xa"),
            ("a xor b", "a & !b | !a & b"),
            ("a <-> b", "a & b | !a & !b"),
            ("!(a <-> b)", "a & !b | !a & b"),
            ("!true", "0"),
            ("G(h -> s) & G(!h -> F p)", "G(!h | s) & G(h | Fp)"),
        ] {
            assert_eq!(nnf(&p(src)), p(want), "{src}");
            assert!(is_nnf(&nnf(&p(src))));
        }
        assert!(!is_nnf(&p("!(a & b)")));
        assert_eq!(negate(&p("a U b")), p("!a R !b"));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        #[test]
        fn nnf_preserves_the_language(seed in any::<u64>(), size in 1usize..20) {
            let aps = ["a", "b", "c"];
            let names: Vec<String> = aps.iter().map(|s| s.to_string()).collect();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let f = random::formula(&mut rng, &aps, size);
            let g = nnf(&f);
            let ng = negate(&f);
            prop_assert!(is_nnf(&g) && is_nnf(&ng));
            for _ in 0..4 {
                let (pre, cyc) = random::lasso_word(&mut rng, 3, 3, 4);
                let v = holds(&f, &names, &pre, &cyc);
                prop_assert_eq!(v, holds(&g, &names, &pre, &cyc), "seed {} f {} nnf {}", seed, f, g);
                prop_assert_eq!(!v, holds(&ng, &names, &pre, &cyc), "seed {} f {}", seed, f);
            }
        }
    }
}
