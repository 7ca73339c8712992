//! Shared helpers of the scenario acceptance tests (`tests/scenario_*.rs`).

#![allow(dead_code)]

use std::sync::Arc;

use rtlplan_runtime::batch::{RunOptions, RunOutput, run};
use rtlplan_runtime::event::EventKind;
use rtlplan_runtime::summary::Verdict;
use rtlplan_runtime::timeline::{TimedEvent, random, random_dense};
use rtlplan_runtime::{CompiledScenario, Scenario, Timeline};

pub fn load(name: &str) -> (Scenario, Arc<CompiledScenario>) {
    let s = Scenario::shipped(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    let m = CompiledScenario::new(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(
        m.analysis.assumption1,
        "{name}: Assumption 1 violated: {:?}",
        m.analysis.violations.first()
    );
    (s, m)
}

pub fn prop(s: &Scenario, name: &str) -> u16 {
    s.uncontrollable_id(name)
        .unwrap_or_else(|| panic!("no proposition {name}"))
}

pub fn run_events(
    m: &Arc<CompiledScenario>,
    events: Vec<(f64, EventKind)>,
    duration_s: f64,
    seed: u64,
) -> RunOutput {
    let t = Timeline::new(
        events
            .into_iter()
            .map(|(at_s, event)| TimedEvent { at_s, event })
            .collect(),
    );
    run(
        m,
        &t,
        &RunOptions {
            duration_s,
            seed,
            record_trace: true,
            keep_notifications: true,
        },
    )
    .expect("run")
}

/// Executed behaviours (names; `hold` for none), consecutive repeats merged.
pub fn sequence(out: &RunOutput) -> Vec<String> {
    out.summary.behaviours.clone()
}

/// (name, start time) of each executed behaviour.
pub fn timed_sequence(s: &Scenario, out: &RunOutput) -> Vec<(String, f64)> {
    out.stats
        .behaviours
        .iter()
        .zip(&out.stats.behaviour_start_s)
        .map(|(b, t)| {
            (
                b.map_or("hold".to_string(), |i| {
                    s.controllable[usize::from(i)].name.clone()
                }),
                *t,
            )
        })
        .collect()
}

/// Start of the first execution of `name` at or after `after_s`.
pub fn first_start(s: &Scenario, out: &RunOutput, name: &str, after_s: f64) -> f64 {
    timed_sequence(s, out)
        .into_iter()
        .find(|(n, t)| n == name && *t >= after_s - 1e-9)
        .unwrap_or_else(|| {
            panic!(
                "{name} never starts after {after_s} s: {:?}",
                timed_sequence(s, out)
            )
        })
        .1
}

/// Times at which uncontrollable `prop` changed to `value`.
pub fn prop_changes(out: &RunOutput, prop: u16, value: bool) -> Vec<f64> {
    out.notifications
        .iter()
        .filter_map(|n| match n {
            rtlplan_runtime::Notification::PropositionChanged {
                t_s,
                prop: p,
                value: v,
            } if *p == prop && *v == value => Some(*t_s),
            _ => None,
        })
        .collect()
}

pub fn assert_satisfied(out: &RunOutput) {
    assert_eq!(
        out.summary.verdict,
        Verdict::Satisfied,
        "{}",
        out.summary.to_json_line()
    );
    assert!(out.summary.ltl_holds);
    assert_eq!(out.summary.deadline_misses, 0);
    assert_eq!(out.summary.qp_failures, 0);
    assert!(!out.summary.non_finite);
}

/// `n` seeded random timelines of scenario `name` on two threads: (satisfied, violated,
/// deadlock) counts; panics with the reproducing timeline of the first failure.
pub fn random_runs(name: &str, n: u64, horizon_s: f64, settle_s: f64) -> (u32, u32, u32) {
    random_runs_with(name, 0..n, horizon_s + settle_s, &|s, seed| {
        random(s, seed, horizon_s)
    })
}

/// `seeds` dense random timelines (events every 3-12 s up to `horizon_s`, pushes up to
/// `max_push_n`; the soak's kind, `cargo run --release -p rtlplan-runtime --example soak`),
/// each run `horizon_s + settle_s`: counts as [`random_runs`].
pub fn dense_runs(
    name: &str,
    seeds: std::ops::Range<u64>,
    horizon_s: f64,
    settle_s: f64,
    max_push_n: f64,
) -> (u32, u32, u32) {
    random_runs_with(name, seeds, horizon_s + settle_s, &|s, seed| {
        random_dense(s, seed, horizon_s, max_push_n)
    })
}

fn random_runs_with(
    name: &str,
    seeds: std::ops::Range<u64>,
    duration_s: f64,
    timeline: &(dyn Fn(&Scenario, u64) -> Timeline + Sync),
) -> (u32, u32, u32) {
    let (s, m) = load(name);
    let seeds: Vec<u64> = seeds.collect();
    let n = seeds.len() as u64;
    let results: Vec<(u64, Verdict, String)> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .chunks(n.div_ceil(2) as usize)
            .map(|chunk| {
                let (s, m) = (&s, &m);
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|&seed| {
                            let t = timeline(s, seed);
                            let out = run(
                                m,
                                &t,
                                &RunOptions {
                                    duration_s,
                                    seed,
                                    record_trace: false,
                                    keep_notifications: false,
                                },
                            )
                            .expect("run");
                            let info = format!(
                                "{}\n# timeline (seed {seed}):\n{}",
                                out.summary.to_json_line(),
                                t.to_toml(s)
                            );
                            (seed, out.summary.verdict, info)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("thread"))
            .collect()
    });
    let count = |v: Verdict| results.iter().filter(|r| r.1 == v).count() as u32;
    let counts = (
        count(Verdict::Satisfied),
        count(Verdict::Violated),
        count(Verdict::Deadlock),
    );
    eprintln!(
        "{name}: {n} random runs: satisfied {}, violated {}, deadlock {}",
        counts.0, counts.1, counts.2
    );
    // Every failing run, one line each (the summary carries the reasons).
    for (seed, _, info) in results.iter().filter(|r| r.1 != Verdict::Satisfied) {
        eprintln!("{name}: seed {seed}: {}", info.lines().next().unwrap_or(""));
    }
    if let Some((seed, _, info)) = results.iter().find(|r| r.1 != Verdict::Satisfied) {
        panic!("{name}: random run {seed} not satisfied:\n{info}");
    }
    counts
}
