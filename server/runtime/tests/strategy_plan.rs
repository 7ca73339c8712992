//! Issue 12, what the session shows of the planner's strategy: under a counting strategy
//! (bounded synthesis on the negation, e.g. a liveness assumption) the plan a session
//! publishes stays Algorithm 1's (`PlanChanged::strategy_walk` false) and the frames flag
//! `status::OFF_PLAN` on the ticks where the strategy runs another behaviour than the plan's
//! next edge (counted and printed: in sessions the strategy's guarantee usually ends at the
//! first letter it did not pick, see below); under a Büchi strategy table (the shipped
//! whiteboard) plans are the strategy's walks and no frame is off plan.

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::timeline::TimedEvent;
use rtlplan_runtime::{CompiledScenario, EventKind, Notification, Scenario, Timeline, status};

mod support;
use support::{random_spec, scenario_toml};

const HOT: &str = include_str!("../../../specs/examples/assume_hot.toml");

fn opts(duration_s: f64) -> RunOptions {
    RunOptions {
        duration_s,
        seed: 1,
        record_trace: true,
        keep_notifications: true,
    }
}

/// (off-plan trace rows, trace rows, plans published, plans that are strategy walks).
fn census(out: &rtlplan_runtime::batch::RunOutput) -> (usize, usize, usize, usize) {
    let rows = &out.trace.as_ref().unwrap().rows;
    let off = rows
        .iter()
        .filter(|r| r.status & status::OFF_PLAN != 0)
        .count();
    let plans: Vec<bool> = out
        .notifications
        .iter()
        .filter_map(|n| match n {
            Notification::PlanChanged { strategy_walk, .. } => Some(*strategy_walk),
            _ => None,
        })
        .collect();
    let walks = plans.iter().filter(|w| **w).count();
    (off, rows.len(), plans.len(), walks)
}

#[test]
fn sessions_flag_where_a_counting_strategy_leaves_the_shown_plan() {
    let sc = Scenario::parse(HOT, "hot.toml", Path::new(".")).unwrap();
    let model = CompiledScenario::new(&sc).unwrap();
    assert_eq!(model.guarantees.strategy, "counting");
    let d = rtlplan_runtime::describe::describe(&model);
    assert_eq!(d.realizability.strategy, "counting");
    assert_eq!(
        d.realizability.counting_nodes,
        model.guarantees.counting_nodes
    );
    // Random specifications under a liveness assumption decided by bounded synthesis on the
    // negation (the planner census's draw), each run with its first uncontrollable switched
    // every 0.3 s.
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1", "c2"];
    let (mut specs, mut flagged, mut off_rows) = (0, 0, 0);
    for seed in 0..1500u64 {
        if specs == 12 {
            break;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (g, nu, nc) = random_spec(&mut rng, &unc, &ctrl, 3);
        let u = unc[rng.random_range(0..nu)];
        let a = if rng.random_bool(0.5) {
            format!("G F {u}")
        } else {
            format!("G F !{u}")
        };
        let src = scenario_toml(&g.to_string(), &[&a], &unc[..nu], &ctrl[..nc]);
        let Ok(sc) = Scenario::parse(&src, "counting.toml", Path::new(".")) else {
            continue;
        };
        let Ok(model) = CompiledScenario::new(&sc) else {
            continue;
        };
        if model.guarantees.strategy != "counting" {
            continue;
        }
        specs += 1;
        let events: Vec<TimedEvent> = (1..14)
            .map(|k| TimedEvent {
                at_s: 0.3 * k as f64,
                event: EventKind::Set {
                    prop: 0,
                    value: k % 2 == 1,
                },
            })
            .collect();
        let out = run(&model, &Timeline::new(events), &opts(4.0)).unwrap();
        let (off, rows, plans, walks) = census(&out);
        eprintln!(
            "seed {seed}: assume {a}: {g}: {off} of {rows} trace rows off plan; {plans} plans, {walks} strategy walks; {} planner ticks outside guarantees",
            out.stats.planner_ticks_outside_guarantees
        );
        assert_eq!(
            walks, 0,
            "seed {seed}: a counting run publishes Algorithm 1's plans"
        );
        flagged += (off > 0) as usize;
        off_rows += off;
    }
    eprintln!(
        "counting strategies in sessions: {specs}; {flagged} flag off-plan frames ({off_rows} trace rows)"
    );
    assert!(specs >= 6, "too few counting strategies: {specs}");
    // Sessions are Moore-ordered and read measured σ_c (a behaviour's proposition turns true
    // a few ticks after the planner picks it): the planner follows the measurement-lag
    // strategy (`rtlplan_planner::game::lag`), and these draws' immediate reactions
    // `G(u -> c)` have none (unrealizable or unknown with measured behaviours), so their
    // ticks are outside guarantees; the planner's own Mealy loop is where counting
    // strategies' off-plan ticks show (planner/tests/synthesis.rs,
    // `counting_strategies_mark_where_they_leave_the_shown_plan`), and
    // `sessions_stay_within_guarantees_through_the_measurement_lag` below is where sessions
    // stay within guarantees.

    let wb = CompiledScenario::new(&Scenario::shipped("whiteboard").unwrap()).unwrap();
    assert_eq!(wb.guarantees.strategy, "table");
    let out = run(&wb, &Timeline::default(), &opts(3.0)).unwrap();
    let (off, rows, plans, walks) = census(&out);
    eprintln!(
        "whiteboard (strategy table): {off} of {rows} rows off plan; {plans} plans, {walks} strategy walks"
    );
    assert_eq!(off, 0);
    assert!(walks > 0, "the whiteboard's plans are the strategy's walks");
}

/// One session of `model` for `duration_s` with its first uncontrollable toggled every
/// `period_s` (none when the scenario has none): (planner ticks, ticks outside guarantees,
/// deadlocks, the run's `ltl_holds`).
fn session_census(
    model: &std::sync::Arc<CompiledScenario>,
    duration_s: f64,
    period_s: f64,
) -> (u32, u32, u32, bool) {
    let events: Vec<TimedEvent> = if model.scenario.uncontrollable.is_empty() {
        Vec::new()
    } else {
        (1..(duration_s / period_s) as usize)
            .map(|k| TimedEvent {
                at_s: period_s * k as f64,
                event: EventKind::Set {
                    prop: 0,
                    value: k % 2 == 1,
                },
            })
            .collect()
    };
    let out = run(model, &Timeline::new(events), &opts(duration_s)).unwrap();
    let s = &out.stats;
    (
        s.planner_ticks,
        s.planner_ticks_outside_guarantees,
        s.deadlocks,
        out.summary.ltl_holds,
    )
}

/// Issue 12, the guarantee in live sessions: a session reads measured σ_c (a `hold`
/// behaviour's proposition turns true a tick after it is commanded, a reach's once it is
/// there), so the planner follows the measurement-lag game's strategy
/// (`rtlplan_planner::game::lag`). Scenarios whose lag game the robot wins spend every
/// planner tick within guarantees, never deadlock and satisfy the formula; responses owed
/// while their trigger holds are realizable in sessions, immediate reactions `G(u -> c)`
/// are not (the report says so, and the session says "outside guarantees").
#[test]
fn sessions_stay_within_guarantees_through_the_measurement_lag() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1", "c2"];
    let cases: [(&str, &[&str], bool); 6] = [
        ("G(u0 -> F(c0 | !u0)) & G(!u0 -> F(c1 | u0))", &[], true),
        ("G(u0 -> F(c2 | !u0)) & G(!u0 -> F c1)", &[], true),
        ("G(u0 -> F(c0 | !u0)) & G F c1", &["G F !u0"], true),
        (
            "G(u0 -> F(c2 | !u0)) & G(u1 -> F(c1 | !u1)) & G F c0",
            &["G F !u0"],
            true,
        ),
        ("G(u0 -> c0) & G F c1", &[], false),
        ("G(hot -> stir) & G F press", &[], false),
    ];
    let (mut inside, mut all) = (0u32, 0u32);
    for (formula, assume, realizable) in cases {
        let src = if formula.contains("hot") {
            HOT.to_string()
        } else {
            scenario_toml(formula, assume, &unc, &ctrl)
        };
        let sc = Scenario::parse(&src, "lag.toml", Path::new(".")).unwrap();
        let model = CompiledScenario::new(&sc).unwrap();
        let lag = &model.guarantees.lag;
        assert_eq!(
            lag.verdict == rtlplan_planner::Verdict::Realizable,
            realizable,
            "{formula} under {assume:?}: {lag:?}"
        );
        assert!(
            model.planner.lag_strategy().is_some() == realizable,
            "{formula}"
        );
        let (ticks, outside, deadlocks, holds) = session_census(&model, 4.0, 0.3);
        eprintln!(
            "{formula} under {assume:?}: lag {:?} ({:?}); {outside} of {ticks} planner ticks outside guarantees, {deadlocks} deadlocks, ltl_holds {holds}",
            lag.verdict, lag.method
        );
        if realizable {
            assert_eq!(outside, 0, "{formula}: a session left the lag guarantee");
            assert_eq!(deadlocks, 0, "{formula}");
            assert!(holds, "{formula}: the session violates it");
            inside += ticks - outside;
            all += ticks;
        } else {
            assert_eq!(
                outside, ticks,
                "{formula}: no guarantee without a lag strategy"
            );
        }
    }
    for name in ["whiteboard", "mannequin", "cooking"] {
        let model = CompiledScenario::new(&Scenario::shipped(name).unwrap()).unwrap();
        let lag = &model.guarantees.lag;
        let (ticks, outside, deadlocks, holds) = session_census(&model, 3.0, 0.7);
        eprintln!(
            "{name}: lag {:?} ({:?}, {} positions, {:.3} ms); {outside} of {ticks} planner ticks outside guarantees, {deadlocks} deadlocks, ltl_holds {holds}",
            lag.verdict, lag.method, lag.memory, lag.solve_ms
        );
        assert_eq!(
            lag.verdict,
            rtlplan_planner::Verdict::Realizable,
            "{name}: {lag:?}"
        );
        assert_eq!(outside, 0, "{name}: a session left the lag guarantee");
        inside += ticks - outside;
        all += ticks;
    }
    eprintln!("lag-realizable sessions: {inside} of {all} planner ticks within guarantees");
}
