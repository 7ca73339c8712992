//! Differential test of the translation against the independent lasso-word
//! evaluator `rtlplan_logic::lasso::holds`: random formulas (4-6 APs, sizes
//! 1-25) and random lasso words `u·v^ω`; the automaton must accept exactly the
//! words the evaluator says satisfy the formula. A disagreement is minimised
//! (smaller subformula / simpler tree, shorter word) and reported with its seed.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::{Automaton, TranslateOptions, translate};
use rtlplan_logic::{Formula, lasso, random};

const NAMES: [&str; 6] = ["p0", "p1", "p2", "p3", "p4", "p5"];
const FORMULAS: u64 = 1100;
const WORDS_PER_FORMULA: usize = 20;
const BASE_SEED: u64 = 0x5eed_2026;

fn aps(n: usize) -> Vec<String> {
    NAMES[..n].iter().map(|s| s.to_string()).collect()
}

fn automaton(f: &Formula, aps: &[String]) -> Automaton {
    let opts = TranslateOptions {
        aps: Some(aps.to_vec()),
        ..TranslateOptions::default()
    };
    translate(f, &opts).unwrap_or_else(|e| panic!("translation of {f} failed: {e}"))
}

fn disagrees(f: &Formula, aps: &[String], u: &[u64], v: &[u64]) -> bool {
    automaton(f, aps).accepts_lasso(u, v) != lasso::holds(f, aps, u, v)
}

/// Candidate simplifications of `f`: each child, and each child replaced by a
/// simpler formula (constants, its own children).
fn shrinks(f: &Formula) -> Vec<Formula> {
    let mut out: Vec<Formula> = f.children().into_iter().cloned().collect();
    out.push(Formula::tt());
    out.push(Formula::ff());
    out
}

fn rebuild(f: &Formula, i: usize, child: Formula) -> Formula {
    use rtlplan_logic::Kind::*;
    let c: Vec<Formula> = f
        .children()
        .into_iter()
        .enumerate()
        .map(|(j, x)| if j == i { child.clone() } else { x.clone() })
        .collect();
    match f.kind() {
        Not(_) => Formula::not(c[0].clone()),
        Next(_) => Formula::next(c[0].clone()),
        Finally(_) => Formula::finally(c[0].clone()),
        Globally(_) => Formula::globally(c[0].clone()),
        And(_) => Formula::and(c),
        Or(_) => Formula::or(c),
        Xor(..) => Formula::xor(c[0].clone(), c[1].clone()),
        Implies(..) => Formula::implies(c[0].clone(), c[1].clone()),
        Equiv(..) => Formula::equiv(c[0].clone(), c[1].clone()),
        Until(..) => Formula::until(c[0].clone(), c[1].clone()),
        Release(..) => Formula::release(c[0].clone(), c[1].clone()),
        WeakUntil(..) => Formula::weak_until(c[0].clone(), c[1].clone()),
        StrongRelease(..) => Formula::strong_release(c[0].clone(), c[1].clone()),
        True | False | Ap(_) => f.clone(),
    }
}

/// All formulas one shrinking step away from `f` (replace the whole formula or
/// a subtree anywhere by a shrink of it).
fn neighbours(f: &Formula) -> Vec<Formula> {
    let mut out = shrinks(f);
    for (i, c) in f.children().into_iter().enumerate() {
        for n in neighbours(c) {
            out.push(rebuild(f, i, n));
        }
    }
    out
}

fn minimise(f: &Formula, aps: &[String], u: &[u64], v: &[u64]) -> (Formula, Vec<u64>, Vec<u64>) {
    let (mut f, mut u, mut v) = (f.clone(), u.to_vec(), v.to_vec());
    'outer: loop {
        for g in neighbours(&f) {
            if g.size() < f.size() && disagrees(&g, aps, &u, &v) {
                f = g;
                continue 'outer;
            }
        }
        for i in 0..u.len() {
            let mut u2 = u.clone();
            u2.remove(i);
            if disagrees(&f, aps, &u2, &v) {
                u = u2;
                continue 'outer;
            }
        }
        for i in 0..v.len() {
            if v.len() > 1 {
                let mut v2 = v.clone();
                v2.remove(i);
                if disagrees(&f, aps, &u, &v2) {
                    v = v2;
                    continue 'outer;
                }
            }
        }
        return (f, u, v);
    }
}

#[test]
fn automata_agree_with_the_lasso_evaluator() {
    let mut pairs = 0usize;
    for k in 0..FORMULAS {
        let seed = BASE_SEED + k;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = rng.random_range(4..=6usize);
        let size = rng.random_range(1..=25usize);
        let f = random::formula(&mut rng, &NAMES[..n], size);
        let aps = aps(n);
        let a = automaton(&f, &aps);
        for _ in 0..WORDS_PER_FORMULA {
            let (u, v) = random::lasso_word(&mut rng, n, 4, 4);
            let got = a.accepts_lasso(&u, &v);
            let want = lasso::holds(&f, &aps, &u, &v);
            if got != want {
                let (g, mu, mv) = minimise(&f, &aps, &u, &v);
                panic!(
                    "seed {seed}: automaton says {got}, evaluator {want} for `{f}` on u={u:?} v={v:?}\n\
                     minimised: `{g}` on u={mu:?} v={mv:?} (automaton accepts: {}, holds: {})",
                    automaton(&g, &aps).accepts_lasso(&mu, &mv),
                    lasso::holds(&g, &aps, &mu, &mv)
                );
            }
            pairs += 1;
        }
    }
    assert!(pairs >= 20_000, "only {pairs} pairs checked");
    println!("{pairs} (formula, word) pairs agree");
}

/// Words biased towards acceptance: random formulas of the RTL shape the
/// planner uses, where uniformly random words are almost always rejected.
#[test]
fn rtl_specs_agree_with_the_lasso_evaluator() {
    let env = ["p0", "p1", "p2"];
    let ctrl = ["p3", "p4", "p5"];
    let aps = aps(6);
    let mut pairs = 0;
    for k in 0..150u64 {
        let seed = BASE_SEED ^ (k << 20);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let size = rng.random_range(1..=4usize);
        let f = random::rtl_spec(&mut rng, &env, &ctrl, size);
        let a = automaton(&f, &aps);
        for _ in 0..20 {
            let (u, v) = random::lasso_word(&mut rng, 6, 3, 3);
            let (got, want) = (a.accepts_lasso(&u, &v), lasso::holds(&f, &aps, &u, &v));
            if got != want {
                let (g, mu, mv) = minimise(&f, &aps, &u, &v);
                panic!(
                    "seed {seed}: `{f}` u={u:?} v={v:?}: automaton {got}, evaluator {want}; minimised `{g}` u={mu:?} v={mv:?}"
                );
            }
            pairs += 1;
        }
    }
    println!("{pairs} RTL (formula, word) pairs agree");
}
