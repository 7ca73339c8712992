//! The soak: many long random timelines per shipped scenario (events throughout: switches,
//! stains, drops, gestures, the towel, a person, pushes up to `--max-push` N), each run verified
//! by `verify` (LTL on the run's own loop, reaction latency, deadlines, safety outside push
//! windows and recovery within 1 s, penetration into solids). Not in CI (CI runs a small
//! randomized version in tests/scenario_*.rs). Prints one JSON line per failing run (with its
//! timeline's seed), then per scenario a table: verdict counts, failing runs by cause (the
//! summary's `failed` checks) with their seeds, deadline misses, worst margins, recovery,
//! penetration and latency.
//!
//! ```text
//! taskset -c 0,1 cargo run --release -p rtlplan-runtime --example soak -- \
//!     --runs 1000 --duration 120 --max-push 60 --workers 2 [--scenario whiteboard] [--first-seed 0]
//! ```
//! `--workers N` runs N timelines at once on N threads (default 1). Each run is deterministic
//! for (scenario, timeline seed), whatever thread runs it, and the results are tallied in seed
//! order, so the table is the same for any N (only the wall time differs).
//! `--budget-s S` stops starting new runs after S wall seconds per scenario's share and
//! reports how many ran. `--settle S` runs each timeline S s longer than its events (as the
//! CI tests do: events up to `--duration`, the run `--duration + S`); `--seeds 3,58,62` runs
//! only those seeds.
//! The recovery figures: a push is *breaching* when its window saw a safety margin below the
//! tolerance; its recovery time runs from the push's end until safety was back (0 when it was
//! back by then), binned by `safety::RECOVERY_BIN_EDGES_S` (the last bin: not back within 1 s).
//! `--trace-dir D` re-runs each failing seed with its trace and writes `D/<scenario>-<seed>.csv`
//! and the timeline `D/<scenario>-<seed>.timeline.json` (what a reproduction needs).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::safety::{RECOVERY_BIN_EDGES_S, RECOVERY_BINS};
use rtlplan_runtime::summary::{Summary, Verdict};
use rtlplan_runtime::timeline::{Timeline, random_dense};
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
    workers: usize,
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
        workers: 1,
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
            "--workers" => a.workers = (num(&v) as usize).max(1),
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
    m: &Arc<CompiledScenario>,
    t: &Timeline,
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

/// The scenario's figures over its runs, tallied in seed order.
struct Tally {
    done: u64,
    ok: u32,
    violated: u32,
    deadlock: u32,
    misses: u32,
    unrecovered: u32,
    pushes: u32,
    unjudged: u32,
    breaching: u32,
    hist: [u32; RECOVERY_BINS],
    worst_margin: f64,
    worst_unperturbed: f64,
    worst_in_window: f64,
    worst_recovery: f64,
    worst_latency: f64,
    worst_exec: f64,
    /// (depth m, seed, where): the tool outside and inside push windows, then the links.
    deepest: [(f64, u64, String); 4],
    /// Slowest run's simulated seconds per wall second (the tick's cost: 1 kHz needs ≥ 1).
    slowest_rtf: f64,
    failing: Vec<u64>,
    /// Failing seeds by failed check.
    causes: BTreeMap<String, Vec<u64>>,
}

impl Tally {
    fn new() -> Tally {
        Tally {
            done: 0,
            ok: 0,
            violated: 0,
            deadlock: 0,
            misses: 0,
            unrecovered: 0,
            pushes: 0,
            unjudged: 0,
            breaching: 0,
            hist: [0; RECOVERY_BINS],
            worst_margin: f64::INFINITY,
            worst_unperturbed: f64::INFINITY,
            worst_in_window: f64::INFINITY,
            worst_recovery: 0.0,
            worst_latency: 0.0,
            worst_exec: 0.0,
            deepest: std::array::from_fn(|_| (0.0, 0, String::new())),
            slowest_rtf: f64::INFINITY,
            failing: Vec::new(),
            causes: BTreeMap::new(),
        }
    }

    fn add(&mut self, seed: u64, sm: &Summary) {
        self.done += 1;
        match sm.verdict {
            Verdict::Satisfied => self.ok += 1,
            Verdict::Violated => self.violated += 1,
            Verdict::Deadlock => self.deadlock += 1,
        }
        self.misses += sm.deadline_misses;
        self.unrecovered += sm.unrecovered_pushes;
        self.pushes += sm.pushes;
        self.unjudged += sm.pushes_unjudged;
        self.breaching += sm.pushes_breaching;
        for (h, n) in self.hist.iter_mut().zip(sm.recovery_hist) {
            *h += n;
        }
        self.worst_margin = self.worst_margin.min(sm.min_safety_margin);
        self.worst_unperturbed = self.worst_unperturbed.min(sm.min_safety_margin_unperturbed);
        self.worst_in_window = self
            .worst_in_window
            .min(sm.min_safety_margin_in_push_windows);
        self.worst_recovery = self.worst_recovery.max(sm.recovery_max_s);
        self.worst_latency = self.worst_latency.max(sm.reaction_latency_max_s);
        self.worst_exec = self.worst_exec.max(sm.execution_latency_max_s);
        let p = &sm.penetration;
        let now = [
            (p.tool_outside_windows_m, &p.tool_outside_windows_at),
            (p.tool_in_push_windows_m, &p.tool_in_push_windows_at),
            (p.links_outside_windows_m, &p.links_outside_windows_at),
            (p.links_in_push_windows_m, &p.links_in_push_windows_at),
        ];
        for (worst, (d, at)) in self.deepest.iter_mut().zip(now) {
            if d > worst.0 {
                *worst = (d, seed, at.clone());
            }
        }
        self.slowest_rtf = self.slowest_rtf.min(sm.real_time_factor);
        if sm.verdict != Verdict::Satisfied {
            self.failing.push(seed);
            for c in &sm.failed {
                self.causes.entry(c.clone()).or_default().push(seed);
            }
        }
    }

    fn print(&self, name: &str, a: &Args, wall_s: f64) {
        let bins: Vec<String> = RECOVERY_BIN_EDGES_S
            .iter()
            .zip(self.hist)
            .map(|(e, n)| format!("<= {e} s: {n}"))
            .chain(std::iter::once(format!(
                "not back within 1 s: {}",
                self.hist[RECOVERY_BINS - 1]
            )))
            .collect();
        let deep = |d: &(f64, u64, String)| {
            if d.0 > 0.0 {
                format!("{:.2} mm (seed {}: {})", d.0 * 1e3, d.1, d.2)
            } else {
                "none".to_string()
            }
        };
        let causes: Vec<String> = self
            .causes
            .iter()
            .map(|(c, seeds)| format!("{c} {}: {seeds:?}", seeds.len()))
            .collect();
        println!(
            "SOAK {name}: {} runs of {} s (+{} s settle; max push {} N; {} worker(s)): satisfied {}, violated {}, deadlock {}; \
             failing runs by check [{}]; deadline misses {}; pushes {}, breaching safety {} (deepest margin in push windows {:.4} m), \
             recovery after the push's end [{}], worst recovery {:.3} s, not recovered within 1 s {}, not judged (window open at the end) {}; \
             worst margin {:.4} m (outside push windows {:.4} m); deepest penetration into a solid: tool outside push windows {}, inside them {}; \
             links outside push windows {}, inside them {}; worst reaction latency: behaviour executed after {:.3} s, proposition true after {:.3} s; \
             slowest run {:.1}x real time; failing seeds {:?}; {wall_s:.0} s wall",
            self.done,
            a.duration_s,
            a.settle_s,
            a.max_push_n,
            a.workers,
            self.ok,
            self.violated,
            self.deadlock,
            causes.join("; "),
            self.misses,
            self.pushes,
            self.breaching,
            self.worst_in_window,
            bins.join(", "),
            self.worst_recovery,
            self.unrecovered,
            self.unjudged,
            self.worst_margin,
            self.worst_unperturbed,
            deep(&self.deepest[0]),
            deep(&self.deepest[1]),
            deep(&self.deepest[2]),
            deep(&self.deepest[3]),
            self.worst_exec,
            self.worst_latency,
            self.slowest_rtf,
            self.failing,
        );
    }
}

fn main() {
    let a = args();
    let wall = Instant::now();
    for name in &a.scenarios {
        let s = Scenario::shipped(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let m = CompiledScenario::new(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        let t0 = Instant::now();
        let budget = a.budget_s / a.scenarios.len() as f64;
        let seeds: Vec<u64> = match &a.seeds {
            Some(v) => v.clone(),
            None => (a.first_seed..a.first_seed + a.runs).collect(),
        };
        let run_s = a.duration_s + a.settle_s;
        // Workers take the next seed until none is left or the budget is spent; each result
        // is filed under its seed's index, so the tally below is in seed order.
        let next = AtomicUsize::new(0);
        let results: Mutex<Vec<Option<Summary>>> = Mutex::new(vec![None; seeds.len()]);
        std::thread::scope(|sc| {
            for _ in 0..a.workers {
                sc.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= seeds.len() || t0.elapsed().as_secs_f64() > budget {
                            break;
                        }
                        let seed = seeds[i];
                        let t = random_dense(&s, seed, a.duration_s, a.max_push_n);
                        let opts = RunOptions {
                            duration_s: run_s,
                            seed,
                            record_trace: false,
                            keep_notifications: false,
                        };
                        let out = run(&m, &t, &opts)
                            .unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
                        if out.summary.verdict != Verdict::Satisfied
                            && let Some(dir) = &a.trace_dir
                        {
                            write_failure(dir, &m, &t, name, seed, run_s);
                        }
                        results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(out.summary);
                    }
                });
            }
        });
        let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
        let mut tally = Tally::new();
        for (seed, sm) in seeds.iter().zip(&results) {
            let Some(sm) = sm else { continue };
            if sm.verdict != Verdict::Satisfied {
                println!("{name} seed {seed}: {}", sm.to_json_line());
            }
            tally.add(*seed, sm);
        }
        tally.print(name, &a, t0.elapsed().as_secs_f64());
    }
    eprintln!("soak: {:.0} s wall in total", wall.elapsed().as_secs_f64());
}
