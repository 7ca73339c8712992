//! Direct evaluation of LTL on ultimately periodic ("lasso") words `prefix · cycle^ω`.
//!
//! Owns: the textbook semantics, used as THE independent oracle that automata,
//! simplification and NNF are tested against. It must stay obviously correct, so
//! it does no rewriting and shares no code with those passes: each subformula's
//! truth is computed at every one of the `p + c` lasso positions, bottom-up, with
//! `U`, `F`, `M` as least and `R`, `G`, `W` as greatest fixpoints of their
//! one-step expansions, iterated until nothing changes.

use crate::formula::{Formula, FxHashMap as HashMap, Kind};

/// Does `prefix · cycle^ω` satisfy `f` at position 0?
///
/// Bit `i` of a letter is the value of `aps[i]` (so at most 64 APs); an AP of
/// `f` that is not in `aps` is false everywhere. An empty `cycle` is not an
/// infinite word: it is treated as the cycle `[0]` (all APs false), documented
/// rather than panicking.
pub fn holds(f: &Formula, aps: &[String], prefix: &[u64], cycle: &[u64]) -> bool {
    let word = Word::new(prefix, cycle);
    let mut memo = HashMap::default();
    eval(f, aps, &word, &mut memo)[0]
}

/// Truth of `f` at every position of the lasso `prefix · cycle^ω`
/// (`prefix.len() + cycle.len()` entries; position `i ≥ p` stands for all
/// positions `i + k·c`).
pub fn truth_table(f: &Formula, aps: &[String], prefix: &[u64], cycle: &[u64]) -> Vec<bool> {
    let word = Word::new(prefix, cycle);
    let mut memo = HashMap::default();
    eval(f, aps, &word, &mut memo)
}

struct Word {
    letters: Vec<u64>,
    /// Index of the first cycle letter: the successor of the last position.
    loop_start: usize,
}

impl Word {
    fn new(prefix: &[u64], cycle: &[u64]) -> Word {
        let mut letters = prefix.to_vec();
        if cycle.is_empty() {
            letters.push(0);
        } else {
            letters.extend_from_slice(cycle);
        }
        Word {
            letters,
            loop_start: prefix.len(),
        }
    }
    fn len(&self) -> usize {
        self.letters.len()
    }
    fn succ(&self, i: usize) -> usize {
        if i + 1 < self.len() {
            i + 1
        } else {
            self.loop_start
        }
    }
}

fn eval(
    f: &Formula,
    aps: &[String],
    w: &Word,
    memo: &mut HashMap<Formula, Vec<bool>>,
) -> Vec<bool> {
    if let Some(v) = memo.get(f) {
        return v.clone();
    }
    let n = w.len();
    let mut sub = |g: &Formula| eval(g, aps, w, memo);
    let v: Vec<bool> = match f.kind() {
        Kind::True => vec![true; n],
        Kind::False => vec![false; n],
        Kind::Ap(name) => match aps.iter().position(|a| a.as_str() == &**name) {
            Some(bit) if bit < 64 => w.letters.iter().map(|l| (l >> bit) & 1 == 1).collect(),
            _ => vec![false; n],
        },
        Kind::Not(a) => sub(a).iter().map(|x| !x).collect(),
        Kind::And(ops) => {
            let mut acc = vec![true; n];
            for o in ops {
                for (x, y) in acc.iter_mut().zip(sub(o)) {
                    *x &= y;
                }
            }
            acc
        }
        Kind::Or(ops) => {
            let mut acc = vec![false; n];
            for o in ops {
                for (x, y) in acc.iter_mut().zip(sub(o)) {
                    *x |= y;
                }
            }
            acc
        }
        Kind::Xor(a, b) => zip(&sub(a), &sub(b), |x, y| x != y),
        Kind::Implies(a, b) => zip(&sub(a), &sub(b), |x, y| !x || y),
        Kind::Equiv(a, b) => zip(&sub(a), &sub(b), |x, y| x == y),
        Kind::Next(a) => {
            let va = sub(a);
            (0..n).map(|i| va[w.succ(i)]).collect()
        }
        // F a = true U a
        Kind::Finally(a) => fixpoint(w, &vec![true; n], &sub(a), false, |a, b, next| {
            b || (a && next)
        }),
        // G a = false R a
        Kind::Globally(a) => fixpoint(w, &vec![false; n], &sub(a), true, |a, b, next| {
            b && (a || next)
        }),
        // a U b = b | (a & X(a U b)), least
        Kind::Until(a, b) => fixpoint(w, &sub(a), &sub(b), false, |a, b, next| b || (a && next)),
        // a R b = b & (a | X(a R b)), greatest
        Kind::Release(a, b) => fixpoint(w, &sub(a), &sub(b), true, |a, b, next| b && (a || next)),
        // a W b = b | (a & X(a W b)), greatest
        Kind::WeakUntil(a, b) => fixpoint(w, &sub(a), &sub(b), true, |a, b, next| b || (a && next)),
        // a M b = b & (a | X(a M b)), least
        Kind::StrongRelease(a, b) => {
            fixpoint(w, &sub(a), &sub(b), false, |a, b, next| b && (a || next))
        }
    };
    memo.insert(f.clone(), v.clone());
    v
}

fn zip(a: &[bool], b: &[bool], op: impl Fn(bool, bool) -> bool) -> Vec<bool> {
    a.iter().zip(b).map(|(&x, &y)| op(x, y)).collect()
}

/// Least (`init = false`) or greatest (`init = true`) fixpoint of
/// `v[i] = step(a[i], b[i], v[succ(i)])`, by repeated backward sweeps until
/// stable. `step` is monotone in `next`, so this ends within `n + 1` sweeps.
fn fixpoint(
    w: &Word,
    a: &[bool],
    b: &[bool],
    init: bool,
    step: impl Fn(bool, bool, bool) -> bool,
) -> Vec<bool> {
    let n = w.len();
    let mut v = vec![init; n];
    loop {
        let mut changed = false;
        for i in (0..n).rev() {
            let new = step(a[i], b[i], v[w.succ(i)]);
            if new != v[i] {
                v[i] = new;
                changed = true;
            }
        }
        if !changed {
            return v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn aps() -> Vec<String> {
        vec!["a".into(), "b".into()]
    }
    fn a() -> Formula {
        Formula::ap("a")
    }
    fn b() -> Formula {
        Formula::ap("b")
    }
    /// Letters: 0 = {}, 1 = {a}, 2 = {b}, 3 = {a, b}.
    fn h(f: &Formula, prefix: &[u64], cycle: &[u64]) -> bool {
        holds(f, &aps(), prefix, cycle)
    }

    #[test]
    fn constants_and_propositions() {
        assert!(h(&Formula::tt(), &[], &[0]));
        assert!(!h(&Formula::ff(), &[], &[3]));
        assert!(h(&a(), &[1], &[0]));
        assert!(!h(&a(), &[], &[2]));
        assert!(h(&b(), &[], &[2]));
        // An AP absent from `aps` is false.
        assert!(!h(&Formula::ap("c"), &[], &[u64::MAX]));
        assert!(h(&Formula::not(Formula::ap("c")), &[], &[3]));
    }

    #[test]
    fn boolean_connectives() {
        let cases = [
            (0u64, false, false),
            (1, true, false),
            (2, false, true),
            (3, true, true),
        ];
        for (l, va, vb) in cases {
            assert_eq!(h(&Formula::not(a()), &[l], &[0]), !va);
            assert_eq!(h(&Formula::and2(a(), b()), &[l], &[0]), va && vb);
            assert_eq!(h(&Formula::or2(a(), b()), &[l], &[0]), va || vb);
            assert_eq!(h(&Formula::xor(a(), b()), &[l], &[0]), va != vb);
            assert_eq!(h(&Formula::implies(a(), b()), &[l], &[0]), !va || vb);
            assert_eq!(h(&Formula::equiv(a(), b()), &[l], &[0]), va == vb);
        }
        let abn = Formula::and(vec![a(), b(), Formula::not(Formula::ap("c"))]);
        assert!(h(&abn, &[], &[3]));
    }

    #[test]
    fn next_wraps_into_the_cycle() {
        let x = |f| Formula::next(f);
        assert!(h(&x(a()), &[0], &[1]));
        assert!(!h(&x(a()), &[1], &[0]));
        // prefix [0,0], cycle [1,0]: positions 0 1 | 2 3 2 3 ...
        let (p, c) = ([0u64, 0], [1u64, 0]);
        assert!(!h(&x(a()), &p, &c));
        assert!(h(&x(x(a())), &p, &c));
        assert!(!h(&x(x(x(a()))), &p, &c));
        assert!(h(&x(x(x(x(a())))), &p, &c));
        assert!(h(&x(x(x(x(x(x(a())))))), &p, &c));
    }

    #[test]
    fn finally_and_globally() {
        let f = Formula::finally(a());
        assert!(h(&f, &[0, 0, 0], &[0, 1]));
        assert!(h(&f, &[1], &[0]));
        assert!(!h(&f, &[], &[0]));
        assert!(!h(&f, &[2, 2], &[2, 0]));
        let g = Formula::globally(a());
        assert!(h(&g, &[1, 3], &[1]));
        assert!(!h(&g, &[1], &[1, 0]));
        assert!(!h(&g, &[0], &[1]));
        let gf = Formula::globally(Formula::finally(a()));
        assert!(h(&gf, &[], &[0, 1]));
        assert!(!h(&gf, &[1], &[0]));
        let fg = Formula::finally(Formula::globally(a()));
        assert!(h(&fg, &[0], &[1]));
        assert!(!h(&fg, &[], &[0, 1]));
    }

    #[test]
    fn until_and_weak_until() {
        let u = Formula::until(a(), b());
        assert!(h(&u, &[1, 1], &[2]));
        assert!(!h(&u, &[1, 0], &[2]));
        assert!(!h(&u, &[], &[1]), "a forever, b never");
        assert!(h(&u, &[], &[2]));
        assert!(h(&u, &[2], &[0]), "b at once");
        assert!(h(&u, &[1], &[1, 1, 3]), "b inside the cycle");
        let w = Formula::weak_until(a(), b());
        assert!(h(&w, &[], &[1]), "a forever suffices");
        assert!(!h(&w, &[1], &[0]));
        assert!(h(&w, &[1, 1], &[2]));
        assert!(!h(&w, &[1], &[1, 0]));
    }

    #[test]
    fn release_and_strong_release() {
        let r = Formula::release(a(), b());
        assert!(h(&r, &[], &[2]), "b forever");
        assert!(h(&r, &[2, 3], &[0]), "b up to and including a");
        assert!(!h(&r, &[2, 1], &[0]), "a without b");
        assert!(!h(&r, &[], &[0]));
        let m = Formula::strong_release(a(), b());
        assert!(!h(&m, &[], &[2]), "M needs a to happen");
        assert!(h(&m, &[2], &[3]));
        assert!(h(&m, &[], &[3]));
        assert!(!h(&m, &[2, 1], &[3]));
    }

    #[test]
    fn empty_cycle_is_all_false_letter() {
        assert!(h(&Formula::globally(Formula::not(a())), &[], &[]));
        assert!(h(&Formula::finally(a()), &[1], &[]));
    }

    #[test]
    fn truth_table_covers_every_position() {
        let t = truth_table(&Formula::finally(b()), &aps(), &[0, 2, 0], &[0, 1]);
        assert_eq!(t, vec![true, true, false, false, false]);
    }

    /// A second, differently built evaluator: recursion on (formula, position)
    /// that walks the lasso for temporal operators instead of fixpoints.
    fn naive(f: &Formula, aps: &[String], w: &Word, i: usize) -> bool {
        let n = w.len();
        let at = |g: &Formula, j: usize| naive(g, aps, w, j);
        // The positions i, succ(i), ... — after n steps every reachable one is seen.
        let walk = || {
            let mut v = Vec::with_capacity(n + 1);
            let mut j = i;
            for _ in 0..=n {
                v.push(j);
                j = w.succ(j);
            }
            v
        };
        match f.kind() {
            Kind::True => true,
            Kind::False => false,
            Kind::Ap(name) => match aps.iter().position(|x| x.as_str() == &**name) {
                Some(bit) => (w.letters[i] >> bit) & 1 == 1,
                None => false,
            },
            Kind::Not(x) => !at(x, i),
            Kind::And(v) => v.iter().all(|g| at(g, i)),
            Kind::Or(v) => v.iter().any(|g| at(g, i)),
            Kind::Xor(x, y) => at(x, i) != at(y, i),
            Kind::Implies(x, y) => !at(x, i) || at(y, i),
            Kind::Equiv(x, y) => at(x, i) == at(y, i),
            Kind::Next(x) => at(x, w.succ(i)),
            Kind::Finally(x) => walk().into_iter().any(|j| at(x, j)),
            Kind::Globally(x) => walk().into_iter().all(|j| at(x, j)),
            Kind::Until(x, y) => {
                for j in walk() {
                    if at(y, j) {
                        return true;
                    }
                    if !at(x, j) {
                        return false;
                    }
                }
                false
            }
            Kind::WeakUntil(x, y) => {
                for j in walk() {
                    if at(y, j) {
                        return true;
                    }
                    if !at(x, j) {
                        return false;
                    }
                }
                true
            }
            Kind::Release(x, y) => {
                for j in walk() {
                    if !at(y, j) {
                        return false;
                    }
                    if at(x, j) {
                        return true;
                    }
                }
                true
            }
            Kind::StrongRelease(x, y) => {
                for j in walk() {
                    if !at(y, j) {
                        return false;
                    }
                    if at(x, j) {
                        return true;
                    }
                }
                false
            }
        }
    }

    const APS: [&str; 3] = ["a", "b", "c"];

    fn draw(seed: u64, size: usize) -> (Formula, Vec<u64>, Vec<u64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let f = random::formula(&mut rng, &APS, size);
        let (p, c) = random::lasso_word(&mut rng, APS.len(), 4, 4);
        (f, p, c)
    }

    fn names() -> Vec<String> {
        APS.iter().map(|s| s.to_string()).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1500))]

        #[test]
        fn fixpoint_evaluator_agrees_with_walking_evaluator(seed in any::<u64>(), size in 1usize..9) {
            let (f, p, c) = draw(seed, size);
            let w = Word::new(&p, &c);
            let table = truth_table(&f, &names(), &p, &c);
            for (i, &t) in table.iter().enumerate() {
                prop_assert_eq!(t, naive(&f, &names(), &w, i), "seed {} f {:?} at {}", seed, f, i);
            }
        }

        #[test]
        fn dualities_hold(seed in any::<u64>(), size in 1usize..6) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let x = random::formula(&mut rng, &APS, size);
            let y = random::formula(&mut rng, &APS, size);
            let (p, c) = random::lasso_word(&mut rng, APS.len(), 4, 4);
            let ev = |f: &Formula| holds(f, &names(), &p, &c);
            let not = Formula::not;
            let (xu, yu) = (x.clone(), y.clone());
            // !(x U y) == !x R !y
            prop_assert_eq!(ev(&not(Formula::until(xu.clone(), yu.clone()))),
                ev(&Formula::release(not(xu.clone()), not(yu.clone()))));
            // !(x W y) == !x M !y
            prop_assert_eq!(ev(&not(Formula::weak_until(xu.clone(), yu.clone()))),
                ev(&Formula::strong_release(not(xu.clone()), not(yu.clone()))));
            // F x == true U x, G x == false R x, !F x == G !x
            prop_assert_eq!(ev(&Formula::finally(xu.clone())), ev(&Formula::until(Formula::tt(), xu.clone())));
            prop_assert_eq!(ev(&Formula::globally(xu.clone())), ev(&Formula::release(Formula::ff(), xu.clone())));
            prop_assert_eq!(ev(&not(Formula::finally(xu.clone()))), ev(&Formula::globally(not(xu.clone()))));
            // x W y == (x U y) | G x
            prop_assert_eq!(ev(&Formula::weak_until(xu.clone(), yu.clone())),
                ev(&Formula::or2(Formula::until(xu.clone(), yu.clone()), Formula::globally(xu.clone()))));
            // x M y == y U (x & y)
            prop_assert_eq!(ev(&Formula::strong_release(xu.clone(), yu.clone())),
                ev(&Formula::until(yu.clone(), Formula::and2(xu.clone(), yu.clone()))));
            // x R y == y W (x & y)
            prop_assert_eq!(ev(&Formula::release(xu.clone(), yu.clone())),
                ev(&Formula::weak_until(yu.clone(), Formula::and2(xu.clone(), yu.clone()))));
            // x U y == y | (x & X(x U y))
            let u = Formula::until(xu.clone(), yu.clone());
            prop_assert_eq!(ev(&u), ev(&Formula::or2(yu.clone(), Formula::and2(xu.clone(), Formula::next(u.clone())))));
            // !X x == X !x
            prop_assert_eq!(ev(&not(Formula::next(xu.clone()))), ev(&Formula::next(not(xu.clone()))));
        }
    }

    #[test]
    fn generators_are_deterministic_and_in_range() {
        let (f1, p1, c1) = draw(42, 12);
        let (f2, p2, c2) = draw(42, 12);
        assert_eq!(f1, f2);
        assert_eq!((p1, c1.clone()), (p2, c2));
        assert!(!c1.is_empty() && c1.len() <= 4);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let (p, c) = random::lasso_word(&mut rng, 3, 5, 3);
            assert!(p.len() <= 5 && (1..=3).contains(&c.len()));
            assert!(p.iter().chain(&c).all(|&l| l < 8));
            let f = random::formula(&mut rng, &APS, 15);
            assert!((5..=40).contains(&f.size()), "size {}", f.size());
        }
    }
}
