//! Planner hot paths: one tick following the plan (goal < 1 µs) and one tick
//! that replans (goal < 10 µs), on the authors' 64-state nondeterministic
//! mannequin automaton, their two other automata, the shipped scenarios
//! (specs/*.toml) and the ANCHORS.md / §4.1 formulas translated natively.
//!
//! Each workload replays a recorded closed-loop trace (σ_u from a seeded
//! random walk over valuations that keep a plan; σ_c = the planner's choice).
//! Criterion reports the mean per tick of a trace with rare σ_u changes
//! (`step_*`) and of one where σ_u changes every tick (`replan_*`); before that,
//! a timing loop prints per-tick p50 / p99 / max by status (criterion gives no
//! percentiles). Realizability (issue 12): `solve_under_50ms/*` times the game
//! solve per workload and `guided_step_under_1us/*` a tick of the planner
//! following the winning strategy (workloads the robot wins somewhere);
//! `guarantee/*` the whole report (solve, strategy tables, counter-strategy)
//! and `strategy_table/*` the tables alone; `counting_step_under_1us/*` a tick
//! of the planner following a bounded-synthesis strategy (specifications with
//! environment assumptions, which only the counting game on the negation
//! decides), with `plain_step/*` the same trace without the strategy. Sessions
//! (the measurement-lag game, `rtlplan_planner::game::lag`): `lag_solve_under_50ms/*`
//! its solve and `measured_step_under_1us/*` a tick in measured mode on a lagged trace.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use criterion::{Criterion, criterion_group};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::translate::anchors;
use rtlplan_automaton::{Automaton, TranslateOptions, Valuation, parse_hoa, translate};
use rtlplan_planner::{
    PlannedBehaviour, PlannerModel, PlannerState, SolveOptions, Status, StrategyTable, guarantee,
    solve,
};

const CONTROLLABLE: [&str; 17] = [
    "s", "p", "wl", "wr", "ws", "sp", "ep", "wleg", "whand", "wback", "dp", "bp", "a", "b", "c",
    "d", "e",
];

fn model_of(aut: Automaton) -> PlannerModel {
    let ctrl: Vec<&str> = aut
        .aps
        .iter()
        .map(String::as_str)
        .filter(|a| CONTROLLABLE.contains(a))
        .collect();
    let unc: Vec<&str> = aut
        .aps
        .iter()
        .map(String::as_str)
        .filter(|a| !CONTROLLABLE.contains(a))
        .collect();
    PlannerModel::new(aut.clone(), &unc, &ctrl).expect("partition")
}

fn workloads() -> Vec<(String, PlannerModel)> {
    let mut out = Vec::new();
    // The authors' automata (left out, with a SKIPPED line, without the reference data).
    for name in ["mannequin", "two_DS", "cooking"] {
        let Some(text) = rtlplan_testdata::read_to_string(&format!("automata/{name}.hoa")) else {
            break;
        };
        out.push((
            format!("hoa_{name}"),
            model_of(parse_hoa(&text).expect("HOA")),
        ));
    }
    // The shipped scenarios (specs/*.toml): formula and proposition lists.
    let specs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../specs");
    for name in ["whiteboard", "mannequin", "cooking"] {
        let Ok(text) = std::fs::read_to_string(specs.join(format!("{name}.toml"))) else {
            continue;
        };
        let v: toml::Table = text.parse().expect("scenario TOML");
        let list = |key: &str| -> Vec<String> {
            v.get(key)
                .and_then(|x| x.as_array())
                .map(|a| {
                    a.iter()
                        .filter_map(|p| p.get("name")?.as_str().map(String::from))
                        .collect()
                })
                .unwrap_or_default()
        };
        let (unc, ctrl) = (list("uncontrollable"), list("controllable"));
        let f = rtlplan_logic::parse(v["formula"].as_str().expect("formula"))
            .expect("scenario formula");
        let opts = TranslateOptions {
            aps: Some(unc.iter().chain(&ctrl).cloned().collect()),
            ..TranslateOptions::default()
        };
        let aut = translate(&f, &opts).expect("scenario translates");
        let u: Vec<&str> = unc.iter().map(String::as_str).collect();
        let c: Vec<&str> = ctrl.iter().map(String::as_str).collect();
        out.push((
            format!("spec_{name}"),
            PlannerModel::new(aut, &u, &c).expect("partition"),
        ));
    }
    for a in anchors::anchors().into_iter().chain(anchors::authors()) {
        let f = rtlplan_logic::parse(&a.formula).expect("anchor parses");
        let aut = translate(&f, &TranslateOptions::default()).expect("anchor translates");
        out.push((format!("ltl_{}", a.name), model_of(aut)));
    }
    out
}

/// A closed-loop trace of letters (σ_u, σ_c): σ_u changes with probability
/// `p_change` per tick, to a valuation under which the planner has a plan.
fn trace(m: &PlannerModel, p_change: f64, len: usize) -> Vec<(Valuation, Valuation)> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut st = PlannerState::new(m);
    let envs: Vec<Valuation> = (0..m.num_envs()).map(|e| m.env_valuation(e)).collect();
    let mut sigma_u = envs[0];
    let mut out = Vec::with_capacity(len);
    for tick in 0..len {
        if tick == 0 || rng.random_bool(p_change) || st.choose(m, sigma_u) == PlannedBehaviour::Hold
        {
            let ok: Vec<Valuation> = envs
                .iter()
                .copied()
                .filter(|&v| st.choose(m, v) != PlannedBehaviour::Hold)
                .collect();
            if let Some(&v) = ok.get(rng.random_range(0..ok.len().max(1))) {
                sigma_u = v;
            }
        }
        let c = m.behaviour_letter(st.choose(m, sigma_u));
        st.step(m, sigma_u, c);
        out.push((sigma_u, c));
    }
    out
}

/// A session's trace (measured mode): σ_u changes with probability 0.005 per tick, the
/// running command is measured with probability 0.3 per tick (else σ_c is empty), and σ_c
/// is the planner's last command when measured.
fn measured_trace(m: &PlannerModel, len: usize) -> Vec<(Valuation, Valuation)> {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut st = PlannerState::new(m);
    st.set_measured(true);
    let legal: Vec<Valuation> = (0..m.num_envs())
        .filter(|&e| m.env_legal(e))
        .map(|e| m.env_valuation(e))
        .collect();
    let (mut sigma_u, mut last) = (legal[0], PlannedBehaviour::Idle);
    let mut out = Vec::with_capacity(len);
    for _ in 0..len {
        if rng.random_bool(0.005) {
            sigma_u = legal[rng.random_range(0..legal.len())];
        }
        let c = if rng.random_bool(0.3) {
            m.behaviour_letter(last)
        } else {
            0
        };
        last = st.step(m, sigma_u, c).behaviour;
        out.push((sigma_u, c));
    }
    out
}

fn percentiles(name: &str, m: &PlannerModel, tr: &[(Valuation, Valuation)]) {
    let mut st = PlannerState::new(m);
    let (mut follow, mut replan) = (Vec::new(), Vec::new());
    // Overhead of the timer itself, subtracted (median of empty measurements).
    let mut empty: Vec<u64> = (0..10_000)
        .map(|_| {
            let t = Instant::now();
            black_box(());
            t.elapsed().as_nanos() as u64
        })
        .collect();
    empty.sort_unstable();
    let overhead = empty[empty.len() / 2];
    for _ in 0..20 {
        st.reset(m);
        for &(u, c) in tr {
            let t = Instant::now();
            let out = black_box(st.step(m, black_box(u), black_box(c)));
            let ns = (t.elapsed().as_nanos() as u64).saturating_sub(overhead);
            match out.status {
                Status::Following => follow.push(ns),
                _ => replan.push(ns),
            }
        }
    }
    let stat = |v: &mut Vec<u64>| -> String {
        if v.is_empty() {
            return "-".into();
        }
        v.sort_unstable();
        let q = |p: f64| v[((v.len() - 1) as f64 * p) as usize];
        format!(
            "p50 {} ns, p99 {} ns, max {} ns (n={})",
            q(0.5),
            q(0.99),
            v[v.len() - 1],
            v.len()
        )
    };
    println!(
        "{name:<16} {:>3} states {:>5} σ_u | follow {} | replan {}",
        m.num_states(),
        m.num_envs(),
        stat(&mut follow),
        stat(&mut replan)
    );
}

fn bench(c: &mut Criterion) {
    for (name, m) in workloads() {
        let steady = trace(&m, 0.005, 20_000);
        let busy = trace(&m, 1.0, 20_000);
        percentiles(&format!("{name} steady"), &m, &steady);
        percentiles(&format!("{name} busy"), &m, &busy);
        for (kind, tr) in [("step_under_1us", &steady), ("replan_under_10us", &busy)] {
            let mut st = PlannerState::new(&m);
            let mut i = 0;
            c.bench_function(&format!("{kind}/{name}"), |b| {
                b.iter(|| {
                    if i == tr.len() {
                        i = 0;
                        st.reset(&m);
                    }
                    let (u, ctl) = tr[i];
                    i += 1;
                    black_box(st.step(&m, u, ctl))
                })
            });
        }
    }
    // Realizability (issue 12): solve time per workload (goal < 50 ms), and the
    // strategy-guided planner's tick where the robot wins (goal < 1 µs).
    for (name, mut m) in workloads() {
        let t = Instant::now();
        let (g, _) = guarantee(&mut m, &|| None, &SolveOptions::default());
        println!(
            "{name:<16} {} by {:?}: solve {:.3} ms, with strategy tables and witness {:.3} ms; winning {}/{} pairs, {} deviate from Algorithm 1",
            g.verdict.as_str(),
            g.method,
            g.solve_ms,
            t.elapsed().as_secs_f64() * 1e3,
            g.winning_pairs,
            g.pairs,
            g.strategy_deviations
        );
        let plain = PlannerModel::clone(&m);
        c.bench_function(&format!("solve_under_50ms/{name}"), |b| {
            b.iter(|| solve(black_box(&plain), None, &SolveOptions::default()).verdict)
        });
        let syn = solve(&plain, None, &SolveOptions::default());
        c.bench_function(&format!("strategy_table/{name}"), |b| {
            b.iter(|| StrategyTable::new(black_box(&plain), &syn).deviations)
        });
        c.bench_function(&format!("guarantee/{name}"), |b| {
            b.iter(|| {
                let mut m = PlannerModel::clone(&plain);
                guarantee(&mut m, &|| None, &SolveOptions::default())
                    .0
                    .winning_pairs
            })
        });
        // The measurement-lag game (sessions): its solve, and a tick of the planner in
        // measured mode (σ_c = the last command's proposition once measured).
        println!(
            "{name:<16} in sessions {} by {:?}: {} positions / counting functions, solve {:.3} ms",
            g.lag.verdict.as_str(),
            g.lag.method,
            g.lag.memory,
            g.lag.solve_ms
        );
        c.bench_function(&format!("lag_solve_under_50ms/{name}"), |b| {
            b.iter(|| {
                rtlplan_planner::game::lag::solve_lag(
                    black_box(&plain),
                    &syn,
                    None,
                    &SolveOptions::default(),
                )
                .1
                .memory
            })
        });
        if m.lag_strategy().is_some() {
            let lagged = measured_trace(&m, 20_000);
            let mut st = PlannerState::new(&m);
            st.set_measured(true);
            let mut i = 0;
            c.bench_function(&format!("measured_step_under_1us/{name}"), |b| {
                b.iter(|| {
                    if i == lagged.len() {
                        i = 0;
                        st.reset(&m);
                    }
                    let (u, ctl) = lagged[i];
                    i += 1;
                    black_box(st.step(&m, u, ctl))
                })
            });
        }
        if m.strategy().is_some() {
            let steady = trace(&m, 0.005, 20_000);
            let busy = trace(&m, 1.0, 20_000);
            percentiles(&format!("{name} guided steady"), &m, &steady);
            percentiles(&format!("{name} guided busy"), &m, &busy);
            let mut st = PlannerState::new(&m);
            let mut i = 0;
            c.bench_function(&format!("guided_step_under_1us/{name}"), |b| {
                b.iter(|| {
                    if i == steady.len() {
                        i = 0;
                        st.reset(&m);
                    }
                    let (u, ctl) = steady[i];
                    i += 1;
                    black_box(st.step(&m, u, ctl))
                })
            });
        }
    }
    // Bounded-synthesis strategies (issue 12): assume -> guarantee.
    for (name, text, unc, ctrl) in [
        (
            "assume_hot",
            "(G F !hot) -> (G(hot -> stir) & G F press)",
            &["hot"][..],
            &["stir", "press"][..],
        ),
        (
            "assume_two",
            "(G F (b & !a)) -> (G(a -> c) & G F d & G F e)",
            &["a", "b"][..],
            &["c", "d", "e"][..],
        ),
    ] {
        let f = rtlplan_logic::parse(text).expect("bench formula");
        let aps: Vec<String> = unc.iter().chain(ctrl).map(|s| s.to_string()).collect();
        let opts = |det| TranslateOptions {
            aps: Some(aps.clone()),
            determinize: det,
            ..TranslateOptions::default()
        };
        let aut = translate(&f, &opts(true)).expect("translates");
        let mut m = PlannerModel::new(aut, unc, ctrl).expect("partition");
        let neg = || translate(&rtlplan_logic::Formula::not(f.clone()), &opts(false)).ok();
        let (g, _) = guarantee(&mut m, &neg, &SolveOptions::default());
        println!(
            "{name:<16} {} by {:?}, strategy {}, {:?} safe counting functions, solve {:.3} ms",
            g.verdict.as_str(),
            g.method,
            g.strategy,
            g.counting_nodes,
            g.solve_ms
        );
        if m.counting_strategy().is_none() {
            continue;
        }
        let steady = trace(&m, 0.005, 20_000);
        let busy = trace(&m, 1.0, 20_000);
        percentiles(&format!("{name} counting steady"), &m, &steady);
        percentiles(&format!("{name} counting busy"), &m, &busy);
        let mut plain = PlannerModel::clone(&m);
        plain.set_counting_strategy(None);
        for (kind, model, tr) in [
            ("counting_step_under_1us", &m, &steady),
            ("counting_replan_under_1us", &m, &busy),
            ("plain_step", &plain, &steady),
        ] {
            let mut st = PlannerState::new(model);
            let mut i = 0;
            c.bench_function(&format!("{kind}/{name}"), |b| {
                b.iter(|| {
                    if i == tr.len() {
                        i = 0;
                        st.reset(model);
                    }
                    let (u, ctl) = tr[i];
                    i += 1;
                    black_box(st.step(model, u, ctl))
                })
            });
        }
    }
    let m = workloads().swap_remove(0).1;
    c.bench_function("compile_model/hoa_mannequin", |b| {
        b.iter(|| {
            PlannerModel::new(
                black_box(m.automaton().clone()),
                &["w", "x", "y", "z"],
                &["a", "b", "c", "d", "e"],
            )
        })
    });
}

criterion_group!(benches, bench);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
