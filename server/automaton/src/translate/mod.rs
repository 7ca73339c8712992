//! LTL to state-based Büchi automata, natively.
//!
//! Owns: the translation pipeline and its limits. The passes, each in its own
//! file with the paper it follows:
//! 1. [`normal`]: negation normal form and local rewrites;
//! 2. [`tableau`]: Couvreur-style tableau to a TGBA, with Gastin–Oddoux
//!    dominance and on-the-fly state merging;
//! 3. [`tgba::remove_useless`]: drop states that cannot reach an accepting cycle;
//! 4. [`degeneralize`]: SCC-aware degeneralization (Babiak et al. 2013);
//! 5. [`tgba_sim`] before and [`crate::reduce`] after degeneralization: useless
//!    states, direct-simulation quotient and little-brother pruning (Etessami &
//!    Holzmann 2000, Somenzi & Bloem 2000); skipped above 400 states;
//! 6. when the result is still nondeterministic (and at most 120 states), two
//!    deterministic constructions, each kept only if an exact inclusion check
//!    ([`determinize::includes`]) proves it complete (both are sound by
//!    construction), then reduced like the NBA:
//!    [`progression`] (formula progression with a breakpoint on obligations,
//!    after Esparza–Křetínský–Sickert 2018) and [`determinize`] (breakpoint
//!    subset construction with a simulation antichain, Miyano–Hayashi 1984).
//!    Where both fail the NBA stays, and [`TranslateStats::deterministic`] says so.
//!
//! Must not: parse text or print automata (see `rtlplan_logic` and the
//! `hoa` / `dot` / `json` modules).

/// The reference formulas now live with the formulas (`rtlplan_logic::anchors`).
pub use rtlplan_logic::anchors;
pub mod degeneralize;
pub mod determinize;
mod fxhash;
pub mod normal;
pub mod parity;
pub mod progression;
pub mod tableau;
pub mod tgba;
pub mod tgba_sim;

use std::collections::HashSet;
use std::time::{Duration, Instant};

use rtlplan_logic::Formula;

use crate::buchi::Automaton;
use crate::label::MAX_APS;
use crate::reduce;

/// Bounds of a translation. Exceeding one ends with a [`TranslateError`].
#[derive(Clone, Debug)]
pub struct TranslateOptions {
    /// AP order of the result (bit `i` of a letter is `aps[i]`); must contain
    /// every AP of the formula. Default: the formula's APs, sorted.
    pub aps: Option<Vec<String>>,
    /// Most APs (default 32; never more than [`MAX_APS`] = 64).
    pub max_aps: usize,
    /// Most distinct subformulas (default 512).
    pub max_subformulas: usize,
    /// Most states of any intermediate automaton (default 20 000).
    pub max_states: usize,
    /// Wall-clock budget for the whole translation (default 10 s).
    pub time_budget: Duration,
    /// Try the deterministic constructions when the reduced automaton is
    /// nondeterministic (default true).
    pub determinize: bool,
    /// Run `rtlplan_logic::rewrite` (the simplifier's implication-based rules,
    /// without its display size bound) first (default true).
    pub simplify: bool,
}

impl Default for TranslateOptions {
    fn default() -> Self {
        TranslateOptions {
            aps: None,
            max_aps: 32,
            max_subformulas: 512,
            max_states: 20_000,
            time_budget: Duration::from_secs(10),
            determinize: true,
            simplify: true,
        }
    }
}

/// Why a translation gave up.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TranslateError {
    #[error("the formula has {found} atomic propositions; at most {max} are allowed")]
    TooManyAps { found: usize, max: usize },
    #[error("the formula has {found} distinct subformulas; at most {max} are allowed")]
    TooManySubformulas { found: usize, max: usize },
    #[error("the formula has {found} eventualities (U, F, M); at most {max} are supported")]
    TooManyEventualities { found: usize, max: usize },
    #[error("the proposition `{0}` of the formula is not in the given AP list")]
    UnknownAp(String),
    #[error("the translation exceeded the state budget of {max} states (in the {stage})")]
    StateBudget { max: usize, stage: &'static str },
    #[error("the translation exceeded its time budget of {0:?}")]
    TimeBudget(Duration),
    #[error("internal translation error: {0}")]
    Internal(String),
}

/// Figures of one translation.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct TranslateStats {
    pub states: usize,
    pub edges: usize,
    pub accepting: usize,
    pub deterministic: bool,
    /// States of the tableau's TGBA (after removing useless states).
    pub tgba_states: usize,
    /// True when the result came from the verified determinization.
    pub determinized: bool,
    #[serde(serialize_with = "ser_us")]
    pub time: Duration,
}

fn ser_us<S: serde::Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_u64(d.as_micros() as u64)
}

/// Translate `f` into a state-based Büchi automaton.
pub fn translate(f: &Formula, opts: &TranslateOptions) -> Result<Automaton, TranslateError> {
    translate_with_stats(f, opts).map(|(a, _)| a)
}

/// [`translate`] and its figures.
pub fn translate_with_stats(
    f: &Formula,
    opts: &TranslateOptions,
) -> Result<(Automaton, TranslateStats), TranslateError> {
    let start = Instant::now();
    let deadline = start.checked_add(opts.time_budget);
    let budget = opts.time_budget;
    let check = || -> Result<(), TranslateError> {
        match deadline {
            Some(d) if Instant::now() > d => Err(TranslateError::TimeBudget(budget)),
            _ => Ok(()),
        }
    };
    let formula_aps = f.aps();
    let aps = opts.aps.clone().unwrap_or_else(|| formula_aps.clone());
    let max_aps = opts.max_aps.min(MAX_APS);
    if aps.len() > max_aps {
        return Err(TranslateError::TooManyAps {
            found: aps.len(),
            max: max_aps,
        });
    }
    if let Some(missing) = formula_aps.iter().find(|a| !aps.contains(a)) {
        return Err(TranslateError::UnknownAp(missing.clone()));
    }
    let n_sub = count_subformulas(f, opts.max_subformulas);
    if n_sub > opts.max_subformulas {
        return Err(TranslateError::TooManySubformulas {
            found: n_sub,
            max: opts.max_subformulas,
        });
    }

    let simplified;
    let f = if opts.simplify {
        // The rules without simplify's size bound: the NNF below is no smaller.
        simplified = rtlplan_logic::rewrite(f);
        &simplified
    } else {
        f
    };
    let nnf = normal::Normalizer::default().nnf(f, false);
    let n_ev = count_eventualities(&nnf);
    if n_ev > 64 {
        return Err(TranslateError::TooManyEventualities {
            found: n_ev,
            max: 64,
        });
    }
    let tab = tableau::Tableau::new(&aps, opts.max_states, deadline, budget).build(&nnf, &aps)?;
    let Some((tgba, _)) = tgba::remove_useless(&tab.tgba) else {
        let a = Automaton::new(aps, 1);
        let stats = stats_of(&a, 0, false, start);
        return Ok((a, stats));
    };
    check()?;
    let dl = deadline.map(|d| (d, budget));
    let expired = |_| TranslateError::TimeBudget(budget);
    let tgba = tgba_sim::reduce_tgba(&tgba, deadline).map_err(expired)?;
    let ba = degeneralize::degeneralize(&tgba, opts.max_states, dl)?;
    check()?;
    let (mut ba, sim) = reduce_all(&ba, dl)?;
    check()?;
    let mut determinized = false;
    let nondet = !ba.is_deterministic();
    // A nondeterministic result gets both deterministic attempts. (Trying the
    // progression DBA on large deterministic results too was measured: it never
    // came out smaller on the anchors or the random set, so it is not done.)
    if opts.determinize && nondet && ba.num_states() <= MAX_DETERMINIZE_STATES {
        let cap = opts.max_states.min(4 * ba.num_states() + 256);
        if let Some(d) = progression::progression_dba(&nnf, &aps, cap, deadline)
            && let Some(dba) = verified_dba(&d, &ba, opts, dl)?
        {
            ba = dba;
            determinized = true;
        }
        check()?;
        if !ba.is_deterministic()
            && let Some(sim) = &sim
            && let Some(d) = determinize::determinize(&ba, sim, cap, deadline)
            && let Some(dba) = verified_dba(&d, &ba, opts, dl)?
        {
            ba = dba;
            determinized = true;
        }
        check()?;
    }
    let stats = stats_of(&ba, tgba.states.len(), determinized, start);
    Ok((ba, stats))
}

/// Simulation is quadratic in states (and iterated): larger automata are only
/// cleaned of useless states.
const MAX_SIMULATION_STATES: usize = 400;
/// Nondeterministic automata above this size are not determinized.
const MAX_DETERMINIZE_STATES: usize = 120;

/// The reduced state-based form of the transition-based DBA `d` when it
/// accepts everything `nba` accepts (it never accepts more: both
/// constructions are sound), else `None`.
fn verified_dba(
    d: &tgba::Tgba,
    nba: &Automaton,
    opts: &TranslateOptions,
    dl: Option<(Instant, Duration)>,
) -> Result<Option<Automaton>, TranslateError> {
    if determinize::includes(d, nba, opts.max_states * 16, dl.map(|(d, _)| d)) != Some(true) {
        return Ok(None);
    }
    let d = tgba_sim::reduce_tgba(d, dl.map(|(d, _)| d))
        .map_err(|_| TranslateError::TimeBudget(opts.time_budget))?;
    let dba = degeneralize::degeneralize(&d, opts.max_states, dl)?;
    let (dba, _) = reduce_all(&dba, dl)?;
    Ok(dba.is_deterministic().then_some(dba))
}

/// Useless states, direct-simulation quotient, little brothers, useless states
/// again. Returns the simulation of the result's states too. Stops with
/// `TimeBudget` when the deadline passes (each simulation reads the clock).
fn reduce_all(
    a: &Automaton,
    dl: Option<(Instant, Duration)>,
) -> Result<(Automaton, Option<reduce::Simulation>), TranslateError> {
    let a = reduce::remove_useless(a);
    if a.num_states() > MAX_SIMULATION_STATES {
        return Ok((a, None));
    }
    let simulation = |a: &Automaton| {
        reduce::direct_simulation_until(a, dl.map(|(d, _)| d))
            .ok_or_else(|| TranslateError::TimeBudget(dl.map_or(Duration::ZERO, |(_, b)| b)))
    };
    let sim = simulation(&a)?;
    let a = reduce::quotient(&a, &sim);
    let sim = simulation(&a)?;
    let a = reduce::prune_little_brothers(&a, &sim);
    let a = reduce::remove_useless(&a);
    let sim = simulation(&a)?;
    Ok((a, Some(sim)))
}

fn stats_of(
    a: &Automaton,
    tgba_states: usize,
    determinized: bool,
    start: Instant,
) -> TranslateStats {
    TranslateStats {
        states: a.num_states(),
        edges: a.num_edges(),
        accepting: a.num_accepting(),
        deterministic: a.is_deterministic(),
        tgba_states,
        determinized,
        time: start.elapsed(),
    }
}

/// Distinct `U`, `F`, `M` subformulas (each needs an acceptance set).
fn count_eventualities(f: &Formula) -> usize {
    let mut seen: HashSet<Formula> = HashSet::new();
    let mut stack = vec![f.clone()];
    let mut n = 0;
    while let Some(g) = stack.pop() {
        if seen.insert(g.clone()) {
            use rtlplan_logic::Kind;
            n += usize::from(matches!(
                g.kind(),
                Kind::Until(..) | Kind::Finally(_) | Kind::StrongRelease(..)
            ));
            stack.extend(g.children().into_iter().cloned());
        }
    }
    n
}

/// Distinct subformulas of `f`, counting stops once past `limit`.
fn count_subformulas(f: &Formula, limit: usize) -> usize {
    let mut seen: HashSet<Formula> = HashSet::new();
    let mut stack = vec![f.clone()];
    while let Some(g) = stack.pop() {
        if seen.len() > limit {
            break;
        }
        if seen.insert(g.clone()) {
            stack.extend(g.children().into_iter().cloned());
        }
    }
    seen.len()
}

/// The degeneralized, unreduced automaton of `f` (for pass tests).
#[cfg(test)]
pub(crate) fn degeneralized_for_tests(f: &Formula, opts: &TranslateOptions) -> Automaton {
    let aps = f.aps();
    let nnf = normal::Normalizer::default().nnf(f, false);
    let tab = tableau::Tableau::new(&aps, opts.max_states, None, opts.time_budget)
        .build(&nnf, &aps)
        .expect("tableau");
    match tgba::remove_useless(&tab.tgba) {
        Some((t, _)) => degeneralize::degeneralize(&t, opts.max_states, None).expect("degen"),
        None => Automaton::new(aps, 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rtlplan_logic::{lasso, random};

    /// A translation that cannot finish stops at its deadline, not seconds
    /// later: 16 response obligations over 32 propositions make the tableau's
    /// term products run for seconds (before the products read the clock,
    /// budgets of 0.5-2 s ended 1.4-3.6 s late in release). The bound here is
    /// loose on purpose; the overrun itself is measured by
    /// `cargo run --release -p rtlplan-automaton --example budget_overrun`.
    #[test]
    fn a_translation_stops_at_its_deadline() {
        let f = (0..16)
            .map(|i| format!("G(u{i} -> F c{i})"))
            .collect::<Vec<_>>()
            .join(" & ");
        let f = rtlplan_logic::parse(&f).unwrap();
        // Several deadlines, so one of them falls inside a long product.
        for ms in [250u64, 500, 1000] {
            let opts = TranslateOptions {
                time_budget: Duration::from_millis(ms),
                ..Default::default()
            };
            let t = Instant::now();
            let r = translate(&f, &opts);
            assert!(
                matches!(r, Err(TranslateError::TimeBudget(_))),
                "expected the time budget to run out, got {:?}",
                r.map(|a| a.num_states())
            );
            let late = t.elapsed().saturating_sub(opts.time_budget);
            eprintln!("budget {ms} ms: stopped {late:?} late");
            assert!(
                late < Duration::from_millis(700),
                "stopped {late:?} after a {ms} ms deadline"
            );
        }
    }

    /// Each pass on its own against the lasso evaluator: the tableau's TGBA,
    /// useless-state removal, TGBA simulation reduction, degeneralization.
    #[test]
    fn every_pass_preserves_the_language() {
        let names = ["a", "b", "c", "d"];
        let aps: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..250 {
            let size = rng.random_range(2..=14);
            let f = random::formula(&mut rng, &names, size);
            let nnf = normal::Normalizer::default().nnf(&f, false);
            let tab = tableau::Tableau::new(&aps, 5000, None, Duration::from_secs(5))
                .build(&nnf, &aps)
                .unwrap();
            let useful = tgba::remove_useless(&tab.tgba).map(|(t, _)| t);
            let reduced = useful
                .as_ref()
                .map(|t| tgba_sim::reduce_tgba(t, None).expect("no deadline"));
            let ba = reduced
                .as_ref()
                .map(|t| degeneralize::degeneralize(t, 50_000, None).unwrap());
            for _ in 0..20 {
                let (u, v) = random::lasso_word(&mut rng, 4, 3, 3);
                let want = lasso::holds(&f, &aps, &u, &v);
                assert_eq!(
                    tab.tgba.accepts_lasso(&u, &v),
                    want,
                    "tableau: {f} {u:?} {v:?}"
                );
                let got = useful.as_ref().is_some_and(|t| t.accepts_lasso(&u, &v));
                assert_eq!(got, want, "useless: {f} {u:?} {v:?}");
                let got = reduced.as_ref().is_some_and(|t| t.accepts_lasso(&u, &v));
                assert_eq!(got, want, "tgba simulation: {f} {u:?} {v:?}");
                let got = ba.as_ref().is_some_and(|a| a.accepts_lasso(&u, &v));
                assert_eq!(got, want, "degeneralization: {f} {u:?} {v:?}");
            }
        }
    }
}
