//! A deterministic construction by formula progression with a breakpoint on
//! obligations, tried when the tableau's automaton stays nondeterministic.
//!
//! States are residual formulas: after reading `σ`, a formula `φ` becomes
//! `af(φ, σ)` ("after" function / formula progression; Bacchus & Kabanza 1998,
//! Esparza, Křetínský & Sickert, "One theorem to rule them all", LICS 2018),
//! kept canonical as minimal DNFs over temporal atoms (the residual of an NNF
//! formula is a monotone function of its temporal atoms, so its set of minimal
//! cubes is canonical: propositionally equivalent residuals are one state).
//! A residual is split into `K`, the top-level `G ψ` conjuncts, which persist
//! and spawn `af(ψ, σ)` each step, and two obligation residuals `old`/`new`
//! (born before / after the last breakpoint). A transition is accepting when
//! `old` becomes `true`; then `new` becomes `old` (the breakpoint idea of
//! Miyano & Hayashi 1984, here over residuals as in the LTL→DBA constructions
//! for "response" formulas `G(guard -> co-safety)`).
//!
//! Sound for every formula (an accepted run discharges every obligation and
//! every spawn of every `G ψ`, and `af` is exact); complete when obligations
//! are co-safety once their `G` conjuncts move to `K`, which is the case for
//! the planner's specifications. The caller checks completeness exactly
//! (`determinize::includes`) and falls back otherwise.

use super::fxhash::FxHashMap as HashMap;
use std::time::Instant;

use rtlplan_logic::{Formula, Kind};

use super::tgba::Tgba;
use crate::label::{Cube, Label};

/// A conjunction of atoms (indices into `Prog::atoms`; sorted, no duplicates).
type Conj = Vec<u32>;
/// A disjunction of conjunctions: minimal, sorted. `[]` = false, `[[]]` = true.
type Dnf = Vec<Conj>;

fn dnf_true() -> Dnf {
    vec![Vec::new()]
}

fn minimize(mut d: Dnf) -> Dnf {
    for c in &mut d {
        c.sort();
        c.dedup();
    }
    d.sort_by_key(|c| c.len());
    let mut out: Dnf = Vec::with_capacity(d.len());
    for c in d {
        if !out.iter().any(|o| is_subset(o, &c)) {
            out.push(c);
        }
    }
    out.sort();
    out
}

fn is_subset(a: &[u32], b: &[u32]) -> bool {
    a.iter().all(|x| b.binary_search(x).is_ok())
}

fn or(a: &Dnf, b: &Dnf) -> Dnf {
    minimize(a.iter().chain(b).cloned().collect())
}

fn and(a: &Dnf, b: &Dnf, cap: usize) -> Option<Dnf> {
    if a.len() * b.len() > cap {
        return None;
    }
    let mut out = Vec::with_capacity(a.len() * b.len());
    for x in a {
        for y in b {
            let mut c = x.clone();
            c.extend(y.iter().cloned());
            out.push(c);
        }
    }
    Some(minimize(out))
}

/// Most cubes of an intermediate DNF before the attempt gives up.
const MAX_CUBES: usize = 4096;
/// Most APs a state may read before the attempt gives up (minterms enumerated).
const MAX_SUPPORT: usize = 12;

type Key = (Conj, Dnf, Dnf);

struct Prog<'a> {
    ap_index: HashMap<&'a str, usize>,
    /// Temporal atoms by index, and the index of each (keyed by formula id:
    /// every formula involved stays alive during the construction).
    atoms: Vec<Formula>,
    atom_ids: HashMap<u64, u32>,
    af_memo: HashMap<(u64, u64), Dnf>,
    support_memo: HashMap<u64, u64>,
    /// `af` of a conjunction of atoms, keyed by the letter restricted to its support.
    conj_memo: HashMap<(Conj, u64), Dnf>,
}

impl Prog<'_> {
    fn ap(&self, f: &Formula) -> u64 {
        let name = match f.kind() {
            Kind::Ap(n) => n,
            Kind::Not(a) => match a.kind() {
                Kind::Ap(n) => n,
                _ => unreachable!("NNF"),
            },
            _ => unreachable!("literal"),
        };
        1u64 << self.ap_index[&**name]
    }

    fn atom(&mut self, f: &Formula) -> u32 {
        if let Some(&i) = self.atom_ids.get(&f.id()) {
            return i;
        }
        let i = self.atoms.len() as u32;
        self.atoms.push(f.clone());
        self.atom_ids.insert(f.id(), i);
        i
    }

    fn is_globally(&self, a: u32) -> bool {
        matches!(self.atoms[a as usize].kind(), Kind::Globally(_))
    }

    /// APs read by `f` at the current position.
    fn support(&mut self, f: &Formula) -> u64 {
        if let Some(&s) = self.support_memo.get(&f.id()) {
            return s;
        }
        let s = match f.kind() {
            Kind::True | Kind::False | Kind::Next(_) => 0,
            Kind::Ap(_) | Kind::Not(_) => self.ap(f),
            _ => {
                let cs: Vec<Formula> = f.children().into_iter().cloned().collect();
                cs.iter().fold(0, |m, c| m | self.support(c))
            }
        };
        self.support_memo.insert(f.id(), s);
        s
    }

    fn atom_support(&mut self, a: u32) -> u64 {
        let f = self.atoms[a as usize].clone();
        self.support(&f)
    }

    /// DNF of `f` over atoms (no progression).
    fn dnf(&mut self, f: &Formula) -> Option<Dnf> {
        Some(match f.kind() {
            Kind::True => dnf_true(),
            Kind::False => Vec::new(),
            Kind::And(ops) => {
                let mut acc = dnf_true();
                for o in ops {
                    acc = and(&acc, &self.dnf(o)?, MAX_CUBES)?;
                }
                acc
            }
            Kind::Or(ops) => {
                let mut acc = Vec::new();
                for o in ops {
                    acc = or(&acc, &self.dnf(o)?);
                }
                acc
            }
            _ => vec![vec![self.atom(f)]],
        })
    }

    /// `af(f, σ)` as a DNF; `v` is the letter.
    fn af(&mut self, f: &Formula, v: u64) -> Option<Dnf> {
        let key = (f.id(), v & self.support(f));
        if let Some(d) = self.af_memo.get(&key) {
            return Some(d.clone());
        }
        let me = vec![vec![self.atom(f)]];
        let d = match f.kind() {
            Kind::True => dnf_true(),
            Kind::False => Vec::new(),
            Kind::Ap(_) => {
                if v & self.ap(f) != 0 {
                    dnf_true()
                } else {
                    Vec::new()
                }
            }
            Kind::Not(_) => {
                if v & self.ap(f) == 0 {
                    dnf_true()
                } else {
                    Vec::new()
                }
            }
            Kind::And(ops) => {
                let mut acc = dnf_true();
                for o in ops {
                    let x = self.af(o, v)?;
                    acc = and(&acc, &x, MAX_CUBES)?;
                    if acc.is_empty() {
                        break;
                    }
                }
                acc
            }
            Kind::Or(ops) => {
                let mut acc = Vec::new();
                for o in ops {
                    let x = self.af(o, v)?;
                    acc = or(&acc, &x);
                }
                acc
            }
            Kind::Next(a) => self.dnf(a)?,
            Kind::Finally(a) => or(&self.af(a, v)?, &me),
            Kind::Globally(a) => and(&self.af(a, v)?, &me, MAX_CUBES)?,
            Kind::Until(a, b) | Kind::WeakUntil(a, b) => {
                let keep = and(&self.af(a, v)?, &me, MAX_CUBES)?;
                or(&self.af(b, v)?, &keep)
            }
            Kind::Release(a, b) | Kind::StrongRelease(a, b) => {
                let alt = or(&self.af(a, v)?, &me);
                and(&self.af(b, v)?, &alt, MAX_CUBES)?
            }
            Kind::Implies(..) | Kind::Equiv(..) | Kind::Xor(..) => return None,
        };
        self.af_memo.insert(key, d.clone());
        Some(d)
    }

    /// `af` of the conjunction `c`, memoised.
    fn af_conj(&mut self, c: &Conj, v: u64) -> Option<Dnf> {
        let support = c.iter().fold(0, |m, &a| m | self.atom_support(a));
        let key = (c.clone(), v & support);
        if let Some(d) = self.conj_memo.get(&key) {
            return Some(d.clone());
        }
        let mut x = dnf_true();
        for &a in c {
            let f = self.atoms[a as usize].clone();
            let y = self.af(&f, v)?;
            x = and(&x, &y, MAX_CUBES)?;
            if x.is_empty() {
                break;
            }
        }
        self.conj_memo.insert(key, x.clone());
        Some(x)
    }

    fn af_dnf(&mut self, d: &Dnf, v: u64) -> Option<Dnf> {
        let mut acc = Vec::new();
        for c in d {
            let x = self.af_conj(c, v)?;
            acc = or(&acc, &x);
        }
        Some(acc)
    }
}

/// Move `G` atoms common to every cube of `d` into `k`, and drop atoms already in `k`.
fn extract_globals(p: &Prog, k: &mut Conj, d: Dnf) -> Dnf {
    if d.is_empty() {
        return d;
    }
    let common: Vec<u32> = d[0]
        .iter()
        .copied()
        .filter(|&a| p.is_globally(a))
        .filter(|a| d.iter().all(|c| c.binary_search(a).is_ok()))
        .collect();
    if common.is_empty() && !d.iter().flatten().any(|a| k.binary_search(a).is_ok()) {
        return d;
    }
    k.extend(common);
    k.sort_unstable();
    k.dedup();
    minimize(
        d.into_iter()
            .map(|c| {
                c.into_iter()
                    .filter(|a| k.binary_search(a).is_err())
                    .collect()
            })
            .collect(),
    )
}

/// Build the progression DBA of `f` (NNF) over `aps`; `None` when a bound is
/// hit. The result has one acceptance set (bit 0) on accepting transitions.
pub fn progression_dba(
    f: &Formula,
    aps: &[String],
    max_states: usize,
    deadline: Option<Instant>,
) -> Option<Tgba> {
    let mut p = Prog {
        ap_index: aps
            .iter()
            .enumerate()
            .map(|(i, a)| (a.as_str(), i))
            .collect(),
        atoms: Vec::new(),
        atom_ids: HashMap::default(),
        af_memo: HashMap::default(),
        support_memo: HashMap::default(),
        conj_memo: HashMap::default(),
    };
    let mut k0 = Vec::new();
    let d0 = p.dnf(f)?;
    let old0 = extract_globals(&p, &mut k0, d0);
    if old0.is_empty() {
        return None;
    }
    let init: Key = (k0, old0, dnf_true());
    let mut index: HashMap<Key, u32> = HashMap::default();
    let mut keys = vec![init.clone()];
    index.insert(init, 0);
    let mut out = Tgba {
        aps: aps.to_vec(),
        num_sets: 1,
        states: vec![Vec::new()],
        initial: 0,
    };
    let mut i = 0;
    while i < keys.len() {
        if deadline.is_some_and(|d| Instant::now() > d) {
            return None;
        }
        let (k, old, new) = keys[i].clone();
        let mut support = 0u64;
        for &a in k
            .iter()
            .chain(old.iter().flatten())
            .chain(new.iter().flatten())
        {
            support |= p.atom_support(a);
        }
        let bits: Vec<usize> = (0..64).filter(|b| support & (1u64 << b) != 0).collect();
        if bits.len() > MAX_SUPPORT {
            return None;
        }
        let bodies: Vec<Formula> = k
            .iter()
            .map(|&g| match p.atoms[g as usize].kind() {
                Kind::Globally(body) => body.clone(),
                _ => unreachable!("K holds G formulas"),
            })
            .collect();
        let mut bodies: Conj = bodies.iter().map(|b| p.atom(b)).collect();
        bodies.sort_unstable();
        bodies.dedup();
        // Letters: first the APs K reads (most letters die there, e.g. one-hot
        // constraints), then the rest of the support.
        let k_support = bodies.iter().fold(0, |m, &a| m | p.atom_support(a)) & support;
        let k_bits: Vec<usize> = bits
            .iter()
            .copied()
            .filter(|b| k_support & (1u64 << b) != 0)
            .collect();
        let r_bits: Vec<usize> = bits
            .iter()
            .copied()
            .filter(|b| k_support & (1u64 << b) == 0)
            .collect();
        let compose = |bits: &[usize], m: u64| {
            bits.iter()
                .enumerate()
                .filter(|(j, _)| m & (1 << j) != 0)
                .fold(0u64, |acc, (_, &b)| acc | (1u64 << b))
        };
        let mut letters = Vec::new();
        for mk in 0..1u64 << k_bits.len() {
            let vk = compose(&k_bits, mk);
            let spawned = p.af_conj(&bodies, vk)?;
            if spawned.is_empty() {
                continue;
            }
            for mr in 0..1u64 << r_bits.len() {
                letters.push((vk | compose(&r_bits, mr), spawned.clone()));
            }
        }
        let mut targets: Vec<(u32, bool, Vec<Cube>)> = Vec::new();
        for (v, spawned) in letters {
            let mut k2 = k.clone();
            let old2 = p.af_dnf(&old, v)?;
            if old2.is_empty() {
                continue;
            }
            let new2 = and(&p.af_dnf(&new, v)?, &spawned, MAX_CUBES)?;
            if new2.is_empty() {
                continue;
            }
            let old2 = extract_globals(&p, &mut k2, old2);
            let mut new2 = extract_globals(&p, &mut k2, new2);
            // Atoms moved to K by the second extraction may sit in old2 too.
            let mut old2 = extract_globals(&p, &mut k2, old2);
            if new2 == old2 {
                new2 = dnf_true();
            }
            let accepting = old2 == dnf_true();
            if accepting {
                old2 = new2;
                new2 = dnf_true();
            }
            let key = (k2, old2, new2);
            let dst = match index.get(&key) {
                Some(&d) => d,
                None => {
                    if keys.len() >= max_states {
                        return None;
                    }
                    let d = keys.len() as u32;
                    index.insert(key.clone(), d);
                    keys.push(key);
                    out.states.push(Vec::new());
                    d
                }
            };
            let cube = Cube {
                pos: v,
                neg: support & !v,
            };
            match targets
                .iter_mut()
                .find(|(d, a, _)| *d == dst && *a == accepting)
            {
                Some((_, _, l)) => l.push(cube),
                None => targets.push((dst, accepting, vec![cube])),
            }
        }
        for (dst, accepting, cubes) in targets {
            let mut label = Label::from_cubes(cubes);
            label.compact();
            out.add_edge(i as u32, dst, label, u64::from(accepting));
        }
        i += 1;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::translate::normal::Normalizer;
    use rand::{RngExt, SeedableRng};
    use rtlplan_logic::{lasso, random};

    /// Soundness on its own, without the completeness check the pipeline adds:
    /// every word the progression DBA accepts satisfies the formula.
    #[test]
    fn progression_dba_accepts_only_models() {
        let names = ["a", "b", "c", "d"];
        let aps: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut built, mut accepted) = (0, 0);
        for _ in 0..400 {
            let size = rng.random_range(2..=14);
            let f = random::formula(&mut rng, &names, size);
            let nnf = Normalizer::default().nnf(&f, false);
            let Some(d) = progression_dba(&nnf, &aps, 500, None) else {
                continue;
            };
            built += 1;
            assert!(d.is_deterministic(), "{f}");
            for _ in 0..25 {
                let (u, v) = random::lasso_word(&mut rng, 4, 3, 3);
                if d.accepts_lasso(&u, &v) {
                    accepted += 1;
                    assert!(lasso::holds(&f, &aps, &u, &v), "{f} accepts {u:?} {v:?}");
                }
            }
        }
        assert!(
            built > 300 && accepted > 1000,
            "{built} built, {accepted} accepted"
        );
    }

    #[test]
    fn response_formulas_are_complete() {
        // G(a -> F b): two obligations overlap, yet every word with infinitely
        // many b is accepted.
        let aps: Vec<String> = vec!["a".into(), "b".into()];
        let f = rtlplan_logic::parse("G(a -> X F b)").unwrap();
        let nnf = Normalizer::default().nnf(&f, false);
        let d = progression_dba(&nnf, &aps, 100, None).unwrap();
        for (u, v) in [
            (vec![], vec![0b11]),
            (vec![0b01], vec![0b01, 0b10]),
            (vec![], vec![0b01]),
            (vec![0b01], vec![0b00]),
        ] {
            assert_eq!(
                d.accepts_lasso(&u, &v),
                lasso::holds(&f, &aps, &u, &v),
                "{u:?} {v:?}"
            );
        }
    }
}
