//! The batch runner is deterministic for (scenario, timeline, seed), `run` equals `run_with`
//! with a no-op hook, the hook is called on a fixed period, and a cancel stops the run at the
//! hook call that asked for it (so an external cancel waits at most one period).

use std::sync::Arc;

use rtlplan_runtime::batch::{
    Control, PROGRESS_PERIOD_TICKS, Progress, RunOptions, RunOutcome, RunOutput, run, run_with,
};
use rtlplan_runtime::record::Trace;
use rtlplan_runtime::{CompiledScenario, Scenario, Summary, TICK_S, Timeline};

fn whiteboard() -> (Arc<CompiledScenario>, Timeline) {
    let s = Scenario::shipped("whiteboard").expect("whiteboard");
    let m = CompiledScenario::new(&s).expect("compile");
    // A stain early, so the run exercises a reach, a cover and the camera noise (the seed).
    let t = Timeline::parse(
        "[[event]]\nat_s = 1.0\nkind = \"stain\"\ncenter_m = [0.45, -0.25]\nsize_m = [0.08, 0.08]\n",
        "test",
        &s,
    )
    .expect("timeline");
    (m, t)
}

const OPTS: RunOptions = RunOptions {
    duration_s: 12.0,
    seed: 7,
    record_trace: true,
    keep_notifications: true,
};

/// The summary without its wall-clock fields.
fn sim_only(s: &Summary) -> Summary {
    let mut s = s.clone();
    s.wall_seconds = 0.0;
    s.real_time_factor = 0.0;
    s
}

fn assert_same(a: &RunOutput, b: &RunOutput) {
    assert_eq!(sim_only(&a.summary), sim_only(&b.summary));
    let (ta, tb) = (a.trace.as_ref().unwrap(), b.trace.as_ref().unwrap());
    assert!(ta.rows.len() > 1000, "{} rows", ta.rows.len());
    assert_eq!(ta.rows.len(), tb.rows.len());
    // Everything but the QP solve time, which is measured on the wall clock.
    let sim = |t: &Trace| {
        let mut t = t.clone();
        for r in &mut t.rows {
            r.qp_time_us = 0.0;
        }
        t
    };
    let (sa, sb) = (sim(ta), sim(tb));
    assert!(sa.to_csv() == sb.to_csv(), "the CSV traces differ");
    assert!(
        serde_json::to_string(&sa.rows).unwrap() == serde_json::to_string(&sb.rows).unwrap(),
        "the JSON traces differ"
    );
    assert!(
        format!("{:?}", a.notifications) == format!("{:?}", b.notifications),
        "the notifications differ"
    );
}

#[test]
fn runs_are_deterministic_and_the_hook_changes_nothing() {
    let (m, t) = whiteboard();
    let a = run(&m, &t, &OPTS).unwrap();
    let b = run(&m, &t, &OPTS).unwrap();
    assert_same(&a, &b);
    assert!(a.summary.reaches >= 1, "{}", a.summary.to_json_line());
    let mut calls: Vec<Progress> = Vec::new();
    let c = match run_with(&m, &t, &OPTS, &mut |p| {
        calls.push(*p);
        Control::Continue
    })
    .unwrap()
    {
        RunOutcome::Finished(o) => *o,
        RunOutcome::Cancelled { .. } => panic!("cancelled"),
    };
    assert_same(&a, &c);
    // Called before the first tick and then every period, fraction rising to 1.
    assert_eq!(calls[0].sim_time_s, 0.0);
    let period_s = PROGRESS_PERIOD_TICKS as f64 * TICK_S;
    for w in calls.windows(2) {
        assert!(
            (w[1].sim_time_s - w[0].sim_time_s - period_s).abs() < 1e-9,
            "{w:?}"
        );
        assert!(w[1].fraction >= w[0].fraction);
    }
    let nominal = calls.iter().filter(|p| !p.settling).count();
    assert_eq!(nominal as f64, OPTS.duration_s / period_s);
    assert!(calls.iter().all(|p| (0.0..=1.0).contains(&p.fraction)));
    // Another seed gives another run (the camera noise differs).
    let d = run(&m, &t, &RunOptions { seed: 8, ..OPTS }).unwrap();
    let (ta, td) = (a.trace.unwrap(), d.trace.unwrap());
    assert!(
        ta.rows
            .iter()
            .zip(&td.rows)
            .any(|(x, y)| x.tcp_pos_m != y.tcp_pos_m),
        "the seed has no effect"
    );
}

#[test]
fn cancel_stops_at_the_hook_call_that_asked() {
    let (m, t) = whiteboard();
    for cancel_at in [0usize, 3, 7] {
        let mut calls = 0usize;
        let out = run_with(&m, &t, &OPTS, &mut |_| {
            calls += 1;
            if calls > cancel_at {
                Control::Cancel
            } else {
                Control::Continue
            }
        })
        .unwrap();
        match out {
            RunOutcome::Cancelled { sim_time_s } => {
                let expect = cancel_at as f64 * PROGRESS_PERIOD_TICKS as f64 * TICK_S;
                assert!(
                    (sim_time_s - expect).abs() < 1e-9,
                    "{sim_time_s} vs {expect}"
                );
            }
            RunOutcome::Finished(_) => panic!("not cancelled"),
        }
        assert_eq!(calls, cancel_at + 1, "the hook was called after a cancel");
    }
}

#[test]
fn bad_durations_are_refused() {
    let (m, t) = whiteboard();
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e9] {
        let e = run(
            &m,
            &t,
            &RunOptions {
                duration_s: d,
                ..OPTS
            },
        )
        .err()
        .expect("accepted");
        assert!(e.to_string().contains("duration"), "{e}");
    }
}

/// A run whose duration ends while the robot is still wiping a stain settles only once the
/// wipe's proposition is true in the *recorded* letters: the wiping letter holds still for
/// more than 3 s (the raster takes ~5 s), and ending there held `eraser & stain & !w_stain`
/// forever in the verifier's settled lasso (whiteboard soak seeds 62 and 236 ended violated
/// this way; so did mannequin dense seed 1 000 002 mid-reach, also when the settle read the
/// monitor's σ_c, which knows one planner tick before the letter log does).
#[test]
fn a_run_that_ends_mid_wipe_settles_after_the_wipe() {
    let s = Scenario::shipped("whiteboard").expect("whiteboard");
    let m = CompiledScenario::new(&s).expect("compile");
    let t = Timeline::parse(
        "[[event]]\nat_s = 0.5\nkind = \"stain\"\ncenter_m = [0.45, -0.25]\nsize_m = [0.10, 0.12]\n",
        "test",
        &s,
    )
    .expect("timeline");
    let opts = RunOptions {
        duration_s: 3.0,
        seed: 1,
        record_trace: false,
        keep_notifications: false,
    };
    let out = run(&m, &t, &opts).unwrap();
    let sm = &out.summary;
    assert_eq!(
        sm.verdict,
        rtlplan_runtime::Verdict::Satisfied,
        "{}",
        sm.to_json_line()
    );
    assert!(
        sm.behaviours.iter().any(|b| b == "w_stain"),
        "{:?}",
        sm.behaviours
    );
    assert!(
        sm.sim_seconds > 6.0,
        "settled mid-wipe at {} s",
        sm.sim_seconds
    );
}
