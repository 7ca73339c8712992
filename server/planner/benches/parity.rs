//! The parity method (issue 12): `parity_solve/*` times determinization
//! (Safra–Piterman) plus Zielonka's solve of the parity game
//! (`ParityGame::solve`), `parity_guarantee/*` the whole report when the
//! parity game is the deciding method, `parity_step/*` one Mealy planner tick
//! (choose + step) following the parity strategy with its progress measure
//! and credit (goal < 1 µs; attached directly on every realizable workload)
//! and `algorithm1_step/*` the same tick without it, for the same-run ratio. Workloads: the shipped
//! `specs/examples/guess.hoa` (nondeterministic; only the parity game decides
//! it), the authors' three automata with and without their
//! one-selection-at-a-time group (left out, with a SKIPPED line, without the
//! reference data) and the paper's Fig. 3 NBA.
//!
//! `taskset -c 1 cargo bench -p rtlplan-planner --bench parity`

use std::hint::black_box;

use criterion::{Criterion, criterion_group};
use rtlplan_automaton::{DpaLimits, parse_hoa};
use rtlplan_budget::Budget;
use rtlplan_planner::game::parity::ParityGame;
use rtlplan_planner::game::parity_strategy::ParityStrategy;
use rtlplan_planner::{PlannerModel, PlannerState, SolveOptions, guarantee};

fn workloads() -> Vec<(String, PlannerModel)> {
    let mut out = Vec::new();
    let guess = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../specs/examples/guess.hoa"
    ))
    .expect("guess.hoa");
    out.push((
        "guess".to_string(),
        PlannerModel::new(parse_hoa(&guess).unwrap(), &["u"], &["c"]).unwrap(),
    ));
    let fig3 = "HOA: v1\nStates: 2\nStart: 0\nAP: 3 \"h\" \"s\" \"p\"\nacc-name: Buchi\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[0&1 | !0&2] 0\n[!0&!2] 1\nState: 1\n[0&1&2 | !0&2] 0\n[0&1&!2 | !0&!2] 1\n--END--\n";
    out.push((
        "fig3".to_string(),
        PlannerModel::new(parse_hoa(fig3).unwrap(), &["h"], &["s", "p"]).unwrap(),
    ));
    for name in ["two_DS", "mannequin", "cooking"] {
        let Some(text) = rtlplan_testdata::read_to_string(&format!("automata/{name}.hoa")) else {
            break;
        };
        let aut = parse_hoa(&text).expect("HOA");
        let ctrl = ["a", "b", "c", "d", "e"];
        let unc: Vec<String> = aut
            .aps
            .iter()
            .filter(|a| !ctrl.contains(&a.as_str()))
            .cloned()
            .collect();
        let unc: Vec<&str> = unc.iter().map(String::as_str).collect();
        let m = PlannerModel::new(aut.clone(), &unc, &ctrl).unwrap();
        out.push((name.to_string(), m.clone()));
        let mut g = m;
        let group: Vec<String> = ["w", "x", "y", "z"]
            .iter()
            .filter(|u| unc.contains(u))
            .map(|s| s.to_string())
            .collect();
        g.set_exclusive_groups(&[group]);
        out.push((format!("{name}_group"), g));
    }
    out
}

fn bench(c: &mut Criterion) {
    for (name, m) in workloads() {
        let pg = ParityGame::solve(&m, DpaLimits::default(), &Budget::unlimited(), &|| false)
            .expect("solves");
        eprintln!(
            "{name}: {} automaton states, DPA {} states, realizable {}",
            m.num_states(),
            pg.dpa.num_states(),
            pg.realizable()
        );
        c.bench_function(&format!("parity_solve/{name}"), |b| {
            b.iter(|| {
                ParityGame::solve(
                    black_box(&m),
                    DpaLimits::default(),
                    &Budget::unlimited(),
                    &|| false,
                )
                .map(|g| g.realizable())
            })
        });
        if name == "guess" {
            c.bench_function(&format!("parity_guarantee/{name}"), |b| {
                b.iter(|| {
                    let mut mm = m.clone();
                    guarantee(&mut mm, &|| None, &SolveOptions::default())
                        .0
                        .verdict
                })
            });
        }
        if !pg.realizable() {
            continue;
        }
        // One Mealy tick (choose, then step) following the parity strategy
        // (attached directly: the parity method forced on the authors'
        // automata, which the Büchi game decides first), and Algorithm 1's
        // tick on the same model and σ_u sequence, for the same-run ratio.
        let mut forced = m.clone();
        forced.set_parity_strategy(Some(ParityStrategy::new(pg, &|| false)));
        let envs: Vec<u64> = (0..m.num_envs())
            .filter(|&e| m.env_legal(e))
            .map(|e| m.env_valuation(e))
            .collect();
        for (kind, mm) in [("parity_step", &forced), ("algorithm1_step", &m)] {
            let mut st = PlannerState::new(mm);
            let mut i = 0usize;
            c.bench_function(&format!("{kind}/{name}"), |b| {
                b.iter(|| {
                    i += 1;
                    let u = envs[(i / 3) % envs.len()];
                    let beh = st.choose(mm, u);
                    st.step(mm, black_box(u), mm.behaviour_letter(beh))
                })
            });
        }
    }
}

criterion_group!(benches, bench);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
