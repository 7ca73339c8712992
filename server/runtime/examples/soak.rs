//! The soak: many long random timelines per shipped scenario (events throughout: switches,
//! stains, drops, gestures, the towel, a person, pushes up to `--max-push` N), each run verified
//! by `verify` (LTL on the run's own loop, reaction latency, deadlines, safety outside push
//! windows and recovery within 1 s). Not in CI (CI runs a small randomized version in
//! tests/scenario_*.rs). Prints one JSON line per failing run (with its timeline's seed) and a
//! table per scenario: verdict counts, deadline misses, worst margins, recovery and latency.
//!
//! ```text
//! taskset -c 1 cargo run --release -p rtlplan-runtime --example soak -- \
//!     --runs 1000 --duration 120 --max-push 60 [--scenario whiteboard] [--first-seed 0]
//! ```
//! `--budget-s S` stops starting new runs after S wall seconds and reports how many ran.
//! `--settle S` runs each timeline S s longer than its events (as the CI tests do: events up to
//! `--duration`, the run `--duration + S`); `--seeds 3,58,62` runs only those seeds.
//! The recovery figures: a push is *breaching* when its window saw a safety margin below the
//! tolerance; its recovery time runs from the push's end until safety was back (0 when it was
//! back by then), binned by `safety::RECOVERY_BIN_EDGES_S` (the last bin: not back within 1 s).
//! `--trace-dir D` re-runs each failing seed with its trace and writes `D/<scenario>-<seed>.csv`
//! and the timeline `D/<scenario>-<seed>.timeline.json` (what a reproduction needs).

use std::time::Instant;

use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::safety::{RECOVERY_BIN_EDGES_S, RECOVERY_BINS};
use rtlplan_runtime::summary::Verdict;
use rtlplan_runtime::timeline::random_dense;
use rtlplan_runtime::{CompiledScenario, Scenario};

struct Args {
    runs: u64,
    duration_s: f64,
    max_push_n: f64,
    scenarios: Vec<String>,
    first_seed: u64,
    budget_s: f64,
    trace_dir: Option<std::path::PathBuf>,
    settle_s: f64,
    seeds: Option<Vec<u64>>,
}

fn args() -> Args {
    let mut a = Args {
        runs: 1000,
        duration_s: 120.0,
        max_push_n: 60.0,
        scenarios: vec!["whiteboard".into(), "mannequin".into(), "cooking".into()],
        first_seed: 0,
        budget_s: f64::INFINITY,
        trace_dir: None,
        settle_s: 0.0,
        seeds: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let v = it.next().unwrap_or_else(|| panic!("{k} needs a value"));
        let num = |v: &str| -> f64 { v.parse().unwrap_or_else(|_| panic!("{k}: bad number {v}")) };
        match k.as_str() {
            "--runs" => a.runs = num(&v) as u64,
            "--duration" => a.duration_s = num(&v),
            "--max-push" => a.max_push_n = num(&v),
            "--scenario" => a.scenarios = vec![v],
            "--first-seed" => a.first_seed = num(&v) as u64,
            "--budget-s" => a.budget_s = num(&v),
            "--trace-dir" => a.trace_dir = Some(v.into()),
            "--settle" => a.settle_s = num(&v),
            "--seeds" => {
                a.seeds = Some(v.split(',').map(|x| num(x.trim()) as u64).collect());
            }
            _ => panic!("unknown option {k}"),
        }
    }
    a
}

/// The failing run again, with its trace, as CSV beside its timeline.
fn write_failure(
    dir: &std::path::Path,
    m: &std::sync::Arc<CompiledScenario>,
    t: &rtlplan_runtime::timeline::Timeline,
    name: &str,
    seed: u64,
    duration_s: f64,
) {
    let opts = RunOptions {
        duration_s,
        seed,
        record_trace: true,
        keep_notifications: false,
    };
    let out = run(m, t, &opts).unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
    std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let base = dir.join(format!("{name}-{seed}"));
    if let Some(trace) = &out.trace {
        std::fs::write(base.with_extension("csv"), trace.to_csv())
            .unwrap_or_else(|e| panic!("{}: {e}", base.display()));
    }
    let json = serde_json::to_string_pretty(t).unwrap_or_else(|e| panic!("timeline: {e}"));
    std::fs::write(base.with_extension("timeline.json"), json)
        .unwrap_or_else(|e| panic!("{}: {e}", base.display()));
}

fn main() {
    let a = args();
    let wall = Instant::now();
    for name in &a.scenarios {
        let s = Scenario::shipped(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let m = CompiledScenario::new(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (mut ok, mut violated, mut deadlock, mut done) = (0u32, 0u32, 0u32, 0u64);
        let (mut misses, mut unrecovered, mut pushes) = (0u32, 0u32, 0u32);
        let (mut worst_margin, mut worst_unperturbed) = (f64::INFINITY, f64::INFINITY);
        let (mut worst_recovery, mut worst_latency, mut worst_exec) = (0.0f64, 0.0f64, 0.0f64);
        let (mut breaching, mut hist, mut worst_in_window) =
            (0u32, [0u32; RECOVERY_BINS], f64::INFINITY);
        let mut failing = Vec::new();
        let t0 = Instant::now();
        let budget = a.budget_s / a.scenarios.len() as f64;
        let seeds: Vec<u64> = match &a.seeds {
            Some(v) => v.clone(),
            None => (a.first_seed..a.first_seed + a.runs).collect(),
        };
        let run_s = a.duration_s + a.settle_s;
        for seed in seeds {
            if t0.elapsed().as_secs_f64() > budget {
                break;
            }
            let t = random_dense(&s, seed, a.duration_s, a.max_push_n);
            let out = run(
                &m,
                &t,
                &RunOptions {
                    duration_s: run_s,
                    seed,
                    record_trace: false,
                    keep_notifications: false,
                },
            )
            .unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
            let sm = &out.summary;
            done += 1;
            match sm.verdict {
                Verdict::Satisfied => ok += 1,
                Verdict::Violated => violated += 1,
                Verdict::Deadlock => deadlock += 1,
            }
            misses += sm.deadline_misses;
            unrecovered += sm.unrecovered_pushes;
            pushes += sm.pushes;
            worst_margin = worst_margin.min(sm.min_safety_margin);
            worst_unperturbed = worst_unperturbed.min(sm.min_safety_margin_unperturbed);
            worst_recovery = worst_recovery.max(sm.recovery_max_s);
            breaching += sm.pushes_breaching;
            for (h, n) in hist.iter_mut().zip(sm.recovery_hist) {
                *h += n;
            }
            worst_in_window = worst_in_window.min(sm.min_safety_margin_in_push_windows);
            worst_latency = worst_latency.max(sm.reaction_latency_max_s);
            worst_exec = worst_exec.max(sm.execution_latency_max_s);
            if sm.verdict != Verdict::Satisfied {
                println!("{name} seed {seed}: {}", sm.to_json_line());
                failing.push(seed);
                if let Some(dir) = &a.trace_dir {
                    write_failure(dir, &m, &t, name, seed, run_s);
                }
            }
        }
        let bins: Vec<String> = RECOVERY_BIN_EDGES_S
            .iter()
            .zip(hist)
            .map(|(e, n)| format!("<= {e} s: {n}"))
            .chain(std::iter::once(format!(
                "not back within 1 s: {}",
                hist[RECOVERY_BINS - 1]
            )))
            .collect();
        println!(
            "SOAK {name}: {done} runs of {} s (+{} s settle; max push {} N): satisfied {ok}, violated {violated}, deadlock {deadlock}; deadline misses {misses}; pushes {pushes}, breaching safety {breaching} (deepest margin in push windows {worst_in_window:.4} m), recovery after the push's end [{}], worst recovery {worst_recovery:.3} s, not recovered within 1 s {unrecovered}; worst margin {worst_margin:.4} m (outside push windows {worst_unperturbed:.4} m); worst reaction latency: behaviour executed after {worst_exec:.3} s, proposition true after {worst_latency:.3} s; failing seeds {failing:?}; {:.0} s wall",
            a.duration_s,
            a.settle_s,
            a.max_push_n,
            bins.join(", "),
            t0.elapsed().as_secs_f64()
        );
    }
    eprintln!("soak: {:.0} s wall in total", wall.elapsed().as_secs_f64());
}
