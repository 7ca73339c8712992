//! Sweeps: one scenario run over a range of seeds, in parallel, and the statistics of the runs.
//!
//! Owns [`SweepSpec`] (seed range, duration, events: none, a fixed timeline or the random
//! generator with its parameters), [`SweepRun`] (what one run contributes: its verdict and the
//! numbers the statistics are built from), [`Aggregate`] (verdict counts, deadline misses,
//! quantiles and histograms of minimum safety margins and reach times, switches, QP failures,
//! the worst runs by each) and [`run_parallel`], which runs the seeds on `workers` threads.
//!
//! Invariants: a run is [`crate::batch::run_with`] for (scenario, `spec.timeline(seed)`, seed),
//! so it is deterministic and equals `rtlplan run` with the same inputs; [`aggregate`] is a pure
//! function of the *set* of runs (it sorts by seed first), so the statistics do not depend on
//! which worker, thread or machine ran which seed, nor in which order they finished. Must not
//! touch the session or the verifier: it only calls the batch clock and reads its summaries.

use std::ops::Range;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

use crate::batch::{Control, RunOptions, RunOutcome, RunOutput, run_with};
use crate::compiled::CompiledScenario;
use crate::error::Error;
use crate::scenario::Scenario;
use crate::summary::Verdict;
use crate::timeline::{RandomEvents, Timeline, random_with};

/// Most runs in one sweep (a sweep of more is refused before anything runs or is stored).
pub const MAX_SWEEP_RUNS: u64 = 100_000;

/// Worst runs listed per statistic by default.
pub const DEFAULT_WORST_K: usize = 5;

/// Bins of the histograms in [`Distribution`].
pub const HISTOGRAM_BINS: usize = 20;

/// The events each run of a sweep sees.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepEvents {
    /// No events: the scenario's initial state only.
    None,
    /// The same timeline for every seed.
    Fixed(Timeline),
    /// A random timeline per seed ([`random_with`] with the run's seed, horizon = duration).
    Random(RandomEvents),
}

/// What to run: seeds `seed0 .. seed0 + runs`, each for `duration_s` simulated seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    pub seed0: u64,
    pub runs: u64,
    pub duration_s: f64,
    pub events: SweepEvents,
}

impl SweepSpec {
    /// Check the spec before anything runs; the message names the field. `max_duration_s`
    /// is the caller's cap (the server's limit, or a day for the CLI).
    pub fn validate(&self, max_duration_s: f64) -> Result<(), (&'static str, String)> {
        if self.runs == 0 || self.runs > MAX_SWEEP_RUNS {
            return Err((
                "runs",
                format!("{} runs: a sweep has 1 to {MAX_SWEEP_RUNS} runs", self.runs),
            ));
        }
        if self.seed0.checked_add(self.runs).is_none() {
            return Err((
                "seed",
                format!("seeds {} + {} runs overflow 64 bits", self.seed0, self.runs),
            ));
        }
        if !(self.duration_s.is_finite()
            && self.duration_s > 0.0
            && self.duration_s <= max_duration_s)
        {
            return Err((
                "duration_s",
                format!(
                    "duration {} s must be within (0, {max_duration_s}] s",
                    self.duration_s
                ),
            ));
        }
        if let SweepEvents::Random(p) = &self.events {
            p.validate().map_err(|m| ("random_events", m))?;
        }
        Ok(())
    }

    pub fn seeds(&self) -> Range<u64> {
        self.seed0..self.seed0.saturating_add(self.runs)
    }

    /// The timeline of the run with `seed`.
    pub fn timeline(&self, scenario: &Scenario, seed: u64) -> Timeline {
        match &self.events {
            SweepEvents::None => Timeline::default(),
            SweepEvents::Fixed(t) => t.clone(),
            SweepEvents::Random(p) => random_with(scenario, seed, self.duration_s, p),
        }
    }
}

/// What one run of a sweep contributes to its statistics (one JSON line per run).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRun {
    pub seed: u64,
    pub verdict: Verdict,
    pub deadline_misses: u32,
    /// Smallest safety CBF value over the run (m); None when the scenario has no safety set.
    pub min_safety_margin_m: Option<f64>,
    /// Time from the start of each reach episode to the first time within ε of its target
    /// (s), in episode order; episodes that never reached are not listed.
    pub reach_times_s: Vec<f64>,
    pub switches: u32,
    pub qp_failures: u64,
    pub events: u32,
    pub sim_seconds: f64,
    /// Why the verdict is not `satisfied` (the summary's reasons).
    pub reasons: Vec<String>,
}

impl SweepRun {
    /// The run's contribution, from the batch clock's output.
    pub fn of(seed: u64, out: &RunOutput) -> SweepRun {
        let st = &out.stats;
        let reach_times_s = st
            .reach_log
            .iter()
            .chain(out.open_reach.iter())
            .filter_map(|e| e.reached_s.map(|r| r - e.start_s))
            .collect();
        let m = out.summary.min_safety_margin;
        SweepRun {
            seed,
            verdict: out.summary.verdict,
            deadline_misses: out.summary.deadline_misses,
            min_safety_margin_m: m.is_finite().then_some(m),
            reach_times_s,
            switches: out.summary.switches,
            qp_failures: out.summary.qp_failures,
            events: st.events,
            sim_seconds: out.summary.sim_seconds,
            reasons: out.summary.reasons.clone(),
        }
    }
}

/// Run seed `seed` of `spec` (a trace only when asked); `cancel` stops it within 500 ticks
/// (then `Ok(None)`).
pub fn run_one(
    model: &Arc<CompiledScenario>,
    spec: &SweepSpec,
    seed: u64,
    record_trace: bool,
    cancel: &AtomicBool,
) -> Result<Option<(SweepRun, RunOutput)>, Error> {
    let timeline = spec.timeline(&model.scenario, seed);
    let opts = RunOptions {
        duration_s: spec.duration_s,
        seed,
        record_trace,
        keep_notifications: false,
    };
    let hook = &mut |_: &crate::batch::Progress| {
        if cancel.load(Ordering::Relaxed) {
            Control::Cancel
        } else {
            Control::Continue
        }
    };
    match run_with(model, &timeline, &opts, hook)? {
        RunOutcome::Finished(out) => Ok(Some((SweepRun::of(seed, &out), *out))),
        RunOutcome::Cancelled { .. } => Ok(None),
    }
}

/// Run every seed of `spec` on `workers` threads (seeds taken in order from a shared counter),
/// calling `on_done` as each run finishes (from the worker thread). Returns the runs sorted by
/// seed; when `cancel` is set, the runs finished so far. The first error stops the sweep.
pub fn run_parallel(
    model: &Arc<CompiledScenario>,
    spec: &SweepSpec,
    workers: usize,
    cancel: &AtomicBool,
    on_done: &(dyn Fn(&SweepRun) + Sync),
) -> Result<Vec<SweepRun>, Error> {
    let next = AtomicU64::new(spec.seed0);
    let end = spec.seeds().end;
    let failed = AtomicBool::new(false);
    let results = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers.max(1))
            .map(|_| {
                scope.spawn(|| -> Result<Vec<SweepRun>, Error> {
                    let mut mine = Vec::new();
                    loop {
                        if cancel.load(Ordering::Relaxed) || failed.load(Ordering::Relaxed) {
                            return Ok(mine);
                        }
                        let seed = next.fetch_add(1, Ordering::Relaxed);
                        if seed >= end {
                            return Ok(mine);
                        }
                        match run_one(model, spec, seed, false, cancel) {
                            Ok(Some((run, _))) => {
                                on_done(&run);
                                mine.push(run);
                            }
                            Ok(None) => return Ok(mine),
                            Err(e) => {
                                failed.store(true, Ordering::Relaxed);
                                return Err(e);
                            }
                        }
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(Error::Block {
                        block: "sweep",
                        message: "a sweep worker panicked".into(),
                    })
                })
            })
            .collect::<Vec<_>>()
    });
    let mut all = Vec::new();
    for r in results {
        all.extend(r?);
    }
    all.sort_by_key(|r| r.seed);
    Ok(all)
}

/// Counts of each verdict.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VerdictCounts {
    pub satisfied: u64,
    pub violated: u64,
    pub deadlock: u64,
}

/// A counter summed over runs, and how many runs had it non-zero.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    pub total: u64,
    pub runs_with: u64,
}

/// Quantiles (nearest rank) and a histogram of a sample; all None / empty when it is empty.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    pub count: u64,
    pub min: Option<f64>,
    pub p05: Option<f64>,
    pub p25: Option<f64>,
    pub p50: Option<f64>,
    pub p75: Option<f64>,
    pub p95: Option<f64>,
    pub max: Option<f64>,
    pub mean: Option<f64>,
    /// `HISTOGRAM_BINS + 1` edges from min to max (one edge pair when min = max) and the
    /// count per bin (the last bin includes max).
    pub histogram_edges: Vec<f64>,
    pub histogram_counts: Vec<u64>,
}

impl Distribution {
    pub fn of(mut v: Vec<f64>) -> Distribution {
        v.retain(|x| x.is_finite());
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n == 0 {
            return Distribution::default();
        }
        // Nearest rank: the smallest value with at least q·n values at or below it.
        let q = |p: f64| Some(v[((p * n as f64).ceil() as usize).clamp(1, n) - 1]);
        let (lo, hi) = (v[0], v[n - 1]);
        let bins = if hi > lo { HISTOGRAM_BINS } else { 1 };
        let width = (hi - lo) / bins as f64;
        let edges: Vec<f64> = (0..=bins).map(|i| lo + width * i as f64).collect();
        let mut counts = vec![0u64; bins];
        for x in &v {
            let i = if width > 0.0 {
                (((x - lo) / width) as usize).min(bins - 1)
            } else {
                0
            };
            counts[i] += 1;
        }
        Distribution {
            count: n as u64,
            min: Some(lo),
            p05: q(0.05),
            p25: q(0.25),
            p50: q(0.5),
            p75: q(0.75),
            p95: q(0.95),
            max: Some(hi),
            mean: Some(v.iter().sum::<f64>() / n as f64),
            histogram_edges: edges,
            histogram_counts: counts,
        }
    }
}

/// The seeds of the worst runs by each statistic, worst first (ties: lower seed first).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// Smallest minimum safety margin.
    pub min_safety_margin: Vec<u64>,
    /// Longest reach time.
    pub reach_time: Vec<u64>,
    /// Most deadline misses (runs with none are not listed).
    pub deadline_misses: Vec<u64>,
    /// Most QP failures (runs with none are not listed).
    pub qp_failures: Vec<u64>,
    /// Most behaviour switches.
    pub switches: Vec<u64>,
    /// Runs whose verdict is not `satisfied`.
    pub not_satisfied: Vec<u64>,
}

impl Worst {
    /// Every seed listed, once, ascending.
    pub fn seeds(&self) -> Vec<u64> {
        let mut s: Vec<u64> = [
            &self.min_safety_margin,
            &self.reach_time,
            &self.deadline_misses,
            &self.qp_failures,
            &self.switches,
            &self.not_satisfied,
        ]
        .into_iter()
        .flatten()
        .copied()
        .collect();
        s.sort_unstable();
        s.dedup();
        s
    }
}

/// The statistics of a sweep's runs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Aggregate {
    pub runs: u64,
    pub verdicts: VerdictCounts,
    pub deadline_misses: Tally,
    pub qp_failures: Tally,
    /// Per-run minimum safety margins (m).
    pub min_safety_margin_m: Distribution,
    /// Every reach episode's reach time (s), over all runs.
    pub reach_time_s: Distribution,
    /// Per-run behaviour switches.
    pub switches: Distribution,
    pub sim_seconds: f64,
    pub worst: Worst,
}

/// `k` seeds ordered by `key` descending (worst = largest key), ties by seed.
fn worst_by(runs: &[SweepRun], k: usize, key: impl Fn(&SweepRun) -> Option<f64>) -> Vec<u64> {
    let mut v: Vec<(f64, u64)> = runs
        .iter()
        .filter_map(|r| key(r).map(|x| (x, r.seed)))
        .collect();
    v.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    v.into_iter().take(k).map(|(_, s)| s).collect()
}

/// The statistics of `runs` (any order; duplicates by seed count once), with the `worst_k`
/// worst runs per statistic.
pub fn aggregate(runs: &[SweepRun], worst_k: usize) -> Aggregate {
    let mut runs = runs.to_vec();
    runs.sort_by_key(|r| r.seed);
    runs.dedup_by_key(|r| r.seed);
    let mut a = Aggregate {
        runs: runs.len() as u64,
        ..Aggregate::default()
    };
    let mut reach = Vec::new();
    for r in &runs {
        match r.verdict {
            Verdict::Satisfied => a.verdicts.satisfied += 1,
            Verdict::Violated => a.verdicts.violated += 1,
            Verdict::Deadlock => a.verdicts.deadlock += 1,
        }
        a.deadline_misses.total += u64::from(r.deadline_misses);
        a.deadline_misses.runs_with += u64::from(r.deadline_misses > 0);
        a.qp_failures.total += r.qp_failures;
        a.qp_failures.runs_with += u64::from(r.qp_failures > 0);
        a.sim_seconds += r.sim_seconds;
        reach.extend_from_slice(&r.reach_times_s);
    }
    a.min_safety_margin_m =
        Distribution::of(runs.iter().filter_map(|r| r.min_safety_margin_m).collect());
    a.reach_time_s = Distribution::of(reach);
    a.switches = Distribution::of(runs.iter().map(|r| f64::from(r.switches)).collect());
    let k = worst_k;
    a.worst = Worst {
        min_safety_margin: worst_by(&runs, k, |r| r.min_safety_margin_m.map(|m| -m)),
        reach_time: worst_by(&runs, k, |r| {
            r.reach_times_s.iter().copied().reduce(f64::max)
        }),
        deadline_misses: worst_by(&runs, k, |r| {
            (r.deadline_misses > 0).then_some(f64::from(r.deadline_misses))
        }),
        qp_failures: worst_by(&runs, k, |r| {
            (r.qp_failures > 0).then_some(r.qp_failures as f64)
        }),
        switches: worst_by(&runs, k, |r| Some(f64::from(r.switches))),
        not_satisfied: runs
            .iter()
            .filter(|r| r.verdict != Verdict::Satisfied)
            .take(k)
            .map(|r| r.seed)
            .collect(),
    };
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(seed: u64, margin: Option<f64>, reach: &[f64], misses: u32) -> SweepRun {
        SweepRun {
            seed,
            verdict: if misses > 0 {
                Verdict::Violated
            } else {
                Verdict::Satisfied
            },
            deadline_misses: misses,
            min_safety_margin_m: margin,
            reach_times_s: reach.to_vec(),
            switches: seed as u32,
            qp_failures: 0,
            events: 0,
            sim_seconds: 1.0,
            reasons: vec![],
        }
    }

    #[test]
    fn quantiles_are_nearest_rank_and_histograms_count_every_value() {
        let d = Distribution::of((1..=100).map(f64::from).collect());
        assert_eq!(
            (d.min, d.p05, d.p25, d.p50, d.p75, d.p95, d.max),
            (
                Some(1.0),
                Some(5.0),
                Some(25.0),
                Some(50.0),
                Some(75.0),
                Some(95.0),
                Some(100.0)
            )
        );
        assert_eq!(d.mean, Some(50.5));
        assert_eq!(d.histogram_counts.iter().sum::<u64>(), 100);
        assert_eq!(d.histogram_counts, vec![5; 20]);
        let one = Distribution::of(vec![2.0, 2.0, f64::NAN]);
        assert_eq!((one.count, one.p50), (2, Some(2.0)));
        assert_eq!(one.histogram_counts, vec![2]);
        assert_eq!(Distribution::of(vec![]).p50, None);
    }

    #[test]
    fn aggregate_ignores_order_and_duplicates_and_ranks_the_worst() {
        let runs = vec![
            run(3, Some(0.05), &[1.0, 4.0], 0),
            run(1, Some(0.01), &[2.0], 1),
            run(2, None, &[], 2),
            run(4, Some(0.2), &[0.5], 0),
        ];
        let a = aggregate(&runs, 2);
        let mut rev = runs.clone();
        rev.reverse();
        rev.push(runs[0].clone());
        assert_eq!(aggregate(&rev, 2), a);
        assert_eq!(a.runs, 4);
        assert_eq!(
            a.verdicts,
            VerdictCounts {
                satisfied: 2,
                violated: 2,
                deadlock: 0
            }
        );
        assert_eq!(
            a.deadline_misses,
            Tally {
                total: 3,
                runs_with: 2
            }
        );
        assert_eq!(a.min_safety_margin_m.count, 3);
        assert_eq!(a.reach_time_s.count, 4);
        assert_eq!(a.worst.min_safety_margin, vec![1, 3]);
        assert_eq!(a.worst.reach_time, vec![3, 1]);
        assert_eq!(a.worst.deadline_misses, vec![2, 1]);
        assert!(a.worst.qp_failures.is_empty());
        assert_eq!(a.worst.switches, vec![4, 3]);
        assert_eq!(a.worst.seeds(), vec![1, 2, 3, 4]);
    }

    #[test]
    fn specs_out_of_range_are_refused_with_the_field() {
        let ok = SweepSpec {
            seed0: 0,
            runs: 10,
            duration_s: 5.0,
            events: SweepEvents::None,
        };
        assert!(ok.validate(600.0).is_ok());
        let bad = |f: &dyn Fn(&mut SweepSpec)| {
            let mut s = ok.clone();
            f(&mut s);
            s.validate(600.0).unwrap_err().0
        };
        assert_eq!(bad(&|s| s.runs = 10_000_000), "runs");
        assert_eq!(bad(&|s| s.runs = 0), "runs");
        assert_eq!(bad(&|s| s.duration_s = 0.0), "duration_s");
        assert_eq!(bad(&|s| s.duration_s = -1.0), "duration_s");
        assert_eq!(bad(&|s| s.duration_s = f64::NAN), "duration_s");
        assert_eq!(bad(&|s| s.seed0 = u64::MAX), "seed");
        assert_eq!(
            bad(&|s| {
                s.events = SweepEvents::Random(RandomEvents {
                    kinds: vec!["earthquake".into()],
                    ..RandomEvents::default()
                })
            }),
            "random_events"
        );
    }

    /// The parallel sweep returns exactly the runs a serial loop of `run_one` produces.
    #[test]
    fn parallel_runs_equal_serial_runs() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let model = CompiledScenario::new(&s).unwrap();
        let spec = SweepSpec {
            seed0: 7,
            runs: 4,
            duration_s: 2.0,
            events: SweepEvents::Random(RandomEvents {
                rate_per_s: Some(2.0),
                ..RandomEvents::default()
            }),
        };
        let no = AtomicBool::new(false);
        let done = AtomicU64::new(0);
        let par = run_parallel(&model, &spec, 2, &no, &|_| {
            done.fetch_add(1, Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(done.load(Ordering::Relaxed), 4);
        let serial: Vec<SweepRun> = spec
            .seeds()
            .map(|seed| run_one(&model, &spec, seed, false, &no).unwrap().unwrap().0)
            .collect();
        assert_eq!(par, serial);
        assert!(par.iter().any(|r| r.events > 0), "{par:?}");
        let cancelled = AtomicBool::new(true);
        assert!(
            run_parallel(&model, &spec, 2, &cancelled, &|_| {})
                .unwrap()
                .is_empty()
        );
    }
}
