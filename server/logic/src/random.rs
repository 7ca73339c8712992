//! Seeded random formulas and lasso words for property and differential tests
//! and for benchmarks.
//!
//! Owns: generators only. Every generator is a pure function of the RNG state,
//! so a seeded `rand_chacha::ChaCha8Rng` reproduces the same draws on every
//! machine (seeds printed on test failure are enough to replay a case).
//! Must not: simplify or check what it generates.

use rand::{Rng, RngExt};

use crate::formula::Formula;

/// A random LTL formula of about `size` syntax-tree nodes over `aps`, using
/// every operator of [`crate::Kind`] (constants rarely, so formulas stay
/// interesting). `size` 0 is treated as 1. With no `aps`, leaves are constants.
pub fn formula(rng: &mut impl Rng, aps: &[&str], size: usize) -> Formula {
    grow(rng, aps, size.max(1))
}

fn leaf(rng: &mut impl Rng, aps: &[&str]) -> Formula {
    if aps.is_empty() || rng.random_range(0..12) == 0 {
        Formula::constant(rng.random_bool(0.5))
    } else {
        Formula::ap(aps[rng.random_range(0..aps.len())])
    }
}

fn grow(rng: &mut impl Rng, aps: &[&str], size: usize) -> Formula {
    if size <= 1 {
        return leaf(rng, aps);
    }
    if size == 2 {
        let a = leaf(rng, aps);
        return unary(rng, a);
    }
    // 5 unary, 9 binary operator choices; unary less often so trees branch.
    if rng.random_range(0..10) < 3 {
        let a = grow(rng, aps, size - 1);
        return unary(rng, a);
    }
    let rest = size - 1;
    let left = rng.random_range(1..rest);
    let a = grow(rng, aps, left);
    let b = grow(rng, aps, rest - left);
    match rng.random_range(0..11) {
        0 | 1 => Formula::and2(a, b),
        2 | 3 => Formula::or2(a, b),
        4 => Formula::xor(a, b),
        5 => Formula::implies(a, b),
        6 => Formula::equiv(a, b),
        7 => Formula::until(a, b),
        8 => Formula::release(a, b),
        9 => Formula::weak_until(a, b),
        _ => Formula::strong_release(a, b),
    }
}

fn unary(rng: &mut impl Rng, a: Formula) -> Formula {
    match rng.random_range(0..4) {
        0 => Formula::not(a),
        1 => Formula::next(a),
        2 => Formula::finally(a),
        _ => Formula::globally(a),
    }
}

/// A random lasso word over `n_aps` propositions: a prefix of 0..=`max_prefix`
/// letters and a non-empty cycle of 1..=`max_cycle` letters (`max_cycle` 0 is
/// treated as 1). Bits at or above `n_aps` are zero.
pub fn lasso_word(
    rng: &mut impl Rng,
    n_aps: usize,
    max_prefix: usize,
    max_cycle: usize,
) -> (Vec<u64>, Vec<u64>) {
    let mask = if n_aps >= 64 {
        u64::MAX
    } else {
        (1u64 << n_aps) - 1
    };
    let p = rng.random_range(0..=max_prefix);
    let c = rng.random_range(1..=max_cycle.max(1));
    let prefix = (0..p).map(|_| rng.random::<u64>() & mask).collect();
    let cycle = (0..c).map(|_| rng.random::<u64>() & mask).collect();
    (prefix, cycle)
}

/// A random specification inside the RTL grammar (paper eq. (6)) in the
/// patterns the paper and the authors' notebooks use: a conjunction of about
/// `size` reactions `G(env -> X c)`, `G(env -> F c)`, `G(env -> c)`,
/// `G(env -> (c U d))`, occasionally a top-level `G(c -> X !d)`, plus (usually)
/// an at-most-one-behaviour constraint `G(!(c_i & c_j) & ...)`, so that many
/// draws satisfy the paper's Assumption 1. `env` is a conjunction of 1–2
/// literals over `uncontrollable`. With no `uncontrollable`, reactions are
/// unconditional; with no `controllable`, the result is `true`.
pub fn rtl_spec(
    rng: &mut impl Rng,
    uncontrollable: &[&str],
    controllable: &[&str],
    size: usize,
) -> Formula {
    if controllable.is_empty() {
        return Formula::tt();
    }
    let mut conj = Vec::new();
    for _ in 0..size.max(1) {
        let c = pick(&mut *rng, controllable);
        let reaction = match rng.random_range(0..5) {
            0 => Formula::next(c),
            1 => Formula::finally(c),
            2 => c,
            3 => Formula::until(c, pick(&mut *rng, controllable)),
            _ => Formula::next(Formula::finally(c)),
        };
        let guard = if !uncontrollable.is_empty() && rng.random_range(0..8) != 0 {
            let n_lits = rng.random_range(1..=2usize.min(uncontrollable.len()));
            let lits = (0..n_lits)
                .map(|_| {
                    let a = pick(&mut *rng, uncontrollable);
                    if rng.random_bool(0.5) {
                        a
                    } else {
                        Formula::not(a)
                    }
                })
                .collect();
            Formula::and(lits)
        } else {
            // A controllable guard: `G(c -> X !d)`-style sequencing.
            let d = pick(&mut *rng, controllable);
            conj.push(Formula::globally(Formula::implies(
                d,
                Formula::next(Formula::not(pick(&mut *rng, controllable))),
            )));
            continue;
        };
        conj.push(Formula::globally(Formula::implies(guard, reaction)));
    }
    if controllable.len() >= 2 && rng.random_range(0..4) != 0 {
        let mut pairs = Vec::new();
        for i in 0..controllable.len() {
            for j in i + 1..controllable.len() {
                pairs.push(Formula::not(Formula::and2(
                    Formula::ap(controllable[i]),
                    Formula::ap(controllable[j]),
                )));
            }
        }
        conj.push(Formula::globally(Formula::and(pairs)));
    }
    Formula::and(conj)
}

fn pick(rng: &mut impl Rng, set: &[&str]) -> Formula {
    Formula::ap(set[rng.random_range(0..set.len())])
}
