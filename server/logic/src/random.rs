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
/// `size` reactions `G(env -> c)`, `G(env -> X c)`, `G(env -> F c)`,
/// `G(env -> (c U d))`, `G(env -> X F c)`, sometimes a sequencing constraint
/// `G(c -> X !d)`, and (usually) the at-most-one-behaviour constraint
/// `G(!(c_i & c_j) & ...)`.
///
/// The guards `env` are distinct full cubes over 1–3 uncontrollable
/// "selector" propositions, so at most one reaction fires at a time and
/// immediate obligations never clash: many draws satisfy the paper's
/// Assumption 1 (not all: pending `F`/`X` obligations can still be starved by
/// an adversarial environment, as in the paper's own cooking example). With no
/// `uncontrollable`, reactions are unconditional obligations `F c` /
/// `G(c -> X !d)`; with no `controllable`, the result is `true`.
pub fn rtl_spec(
    rng: &mut impl Rng,
    uncontrollable: &[&str],
    controllable: &[&str],
    size: usize,
) -> Formula {
    if controllable.is_empty() {
        return Formula::tt();
    }
    let size = size.max(1);
    let mut conj = Vec::new();
    // Selectors: a random subset of 1..=3 uncontrollable propositions.
    let mut pool: Vec<&str> = uncontrollable.to_vec();
    let m = pool.len().min(3).min(1 + size / 2);
    let mut selectors = Vec::with_capacity(m);
    for _ in 0..m {
        selectors.push(pool.swap_remove(rng.random_range(0..pool.len())));
    }
    // Their full cubes, shuffled (Fisher–Yates).
    let mut cubes: Vec<u32> = (0..1u32 << m).collect();
    for i in (1..cubes.len()).rev() {
        cubes.swap(i, rng.random_range(0..=i));
    }
    let n_reactions = if m == 0 { 0 } else { size.min(cubes.len()) };
    for &cube in &cubes[..n_reactions] {
        let guard = Formula::and(
            selectors
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    let lit = Formula::ap(a);
                    if cube >> i & 1 == 1 {
                        lit
                    } else {
                        Formula::not(lit)
                    }
                })
                .collect(),
        );
        let c = pick(&mut *rng, controllable);
        let obligation = match rng.random_range(0..10) {
            0..=3 => c,
            4 => Formula::next(c),
            5..=7 => Formula::finally(c),
            8 => Formula::until(c, pick(&mut *rng, controllable)),
            _ => Formula::next(Formula::finally(c)),
        };
        conj.push(Formula::globally(Formula::implies(guard, obligation)));
    }
    // Fill up to `size` with guard-free parts.
    for _ in n_reactions..size {
        let c = pick(&mut *rng, controllable);
        if rng.random_bool(0.5) {
            conj.push(Formula::globally(Formula::finally(c)));
        } else {
            let d = pick(&mut *rng, controllable);
            conj.push(Formula::globally(Formula::implies(
                c,
                Formula::next(Formula::not(d)),
            )));
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Kind, lasso::holds};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn rtl_spec_guards_are_mutually_exclusive_and_reproducible() {
        let u = ["u1", "u2", "u3", "u4"];
        let c = ["c1", "c2", "c3"];
        let names: Vec<String> = u.iter().map(|s| s.to_string()).collect();
        for seed in 0..300u64 {
            let f = rtl_spec(
                &mut ChaCha8Rng::seed_from_u64(seed),
                &u,
                &c,
                1 + seed as usize % 7,
            );
            assert_eq!(
                f,
                rtl_spec(
                    &mut ChaCha8Rng::seed_from_u64(seed),
                    &u,
                    &c,
                    1 + seed as usize % 7
                )
            );
            let parts: Vec<Formula> = match f.kind() {
                Kind::And(v) => v.clone(),
                _ => vec![f.clone()],
            };
            let guards: Vec<Formula> = parts
                .iter()
                .filter_map(|p| match p.kind() {
                    Kind::Globally(b) => match b.kind() {
                        Kind::Implies(g, _) if g.aps().iter().all(|a| a.starts_with('u')) => {
                            Some(g.clone())
                        }
                        _ => None,
                    },
                    _ => None,
                })
                .collect();
            assert!(!guards.is_empty() || seed % 7 == 0, "seed {seed}: {f}");
            for letter in 0..16u64 {
                let firing = guards
                    .iter()
                    .filter(|g| holds(g, &names, &[], &[letter]))
                    .count();
                assert!(
                    firing <= 1,
                    "seed {seed}: {firing} guards fire on {letter:04b} in {f}"
                );
            }
        }
    }
}
