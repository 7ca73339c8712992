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

/// A whiteboard run with one push at `at_s` (force N, duration s), `duration_s` long.
fn pushed(at_s: f64, force_n: [f64; 3], push_s: f64, duration_s: f64) -> Summary {
    let s = Scenario::shipped("whiteboard").expect("whiteboard");
    let m = CompiledScenario::new(&s).expect("compile");
    let t = Timeline::parse(
        &format!(
            "[[event]]\nat_s = {at_s}\nkind = \"push\"\nforce_n = {force_n:?}\nduration_s = {push_s}\n"
        ),
        "test",
        &s,
    )
    .expect("timeline");
    let opts = RunOptions {
        duration_s,
        seed: 2,
        record_trace: false,
        keep_notifications: false,
    };
    run(&m, &t, &opts).unwrap().summary
}

/// Issue 15's "a push never moves the tool more than a few millimetres into a surface", in the
/// verdict: pressing the wiping eraser into the board with 200 N for 1 s (the push the server
/// accepts at most) goes past the 5 mm bound (150 N of contact at 3·10⁴ N/m), and the run is
/// violated with a reason naming the solid, the depth and the time (10.8 mm at 4.054 s); the
/// soak's largest push, 60 N, stays within it (3.2 mm at the impact, 2 mm at rest). Both depths
/// are reported in the summary, inside the push window.
#[test]
fn a_push_that_drives_the_tool_into_the_board_violates_the_run() {
    let hard = pushed(4.0, [0.0, 0.0, -200.0], 1.0, 8.0);
    let p = &hard.penetration;
    assert_eq!(
        hard.verdict,
        rtlplan_runtime::Verdict::Violated,
        "{}",
        hard.to_json_line()
    );
    assert!(p.tool_in_push_windows_m > 0.005, "{p:?}");
    assert!(p.tool_in_push_windows_at.contains("`board`"), "{p:?}");
    assert!(
        hard.failed.iter().any(|f| f == "penetration"),
        "{:?}",
        hard.failed
    );
    let reason = hard
        .reasons
        .iter()
        .find(|r| r.starts_with("penetration"))
        .expect("a penetration reason");
    let t: f64 = reason
        .split(" at ")
        .nth(1)
        .and_then(|x| x.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("no time in {reason}"));
    assert!((4.0..5.2).contains(&t), "{reason}");
    assert!(
        reason.contains("`board`")
            && reason.contains("inside a push window")
            && reason.contains("mm"),
        "{reason}"
    );
    eprintln!("200 N into the board: {reason}");

    let soft = pushed(4.0, [0.0, 0.0, -60.0], 1.0, 8.0);
    let p = &soft.penetration;
    assert!(
        p.tool_in_push_windows_m > 0.0005 && p.tool_in_push_windows_m < 0.005,
        "{p:?}"
    );
    assert!(
        !soft.failed.iter().any(|f| f == "penetration"),
        "{}",
        soft.to_json_line()
    );
    eprintln!(
        "60 N into the board: {:.2} mm ({})",
        p.tool_in_push_windows_m * 1e3,
        p.tool_in_push_windows_at
    );
}

/// A push in the run's last second is judged: the settle runs until its window closes (1 s
/// after the push ends), so its recovery is known and counted. The push is light (3 N for
/// 0.1 s, 0.1 s before the end) so that the letter stays settled: the settle used to stop at
/// 6.0 s with the window open, and the push was neither checked for recovery nor counted as
/// breaching (now that run is violated, `pushes_unjudged` 1).
#[test]
fn a_push_at_the_end_of_a_run_is_judged_after_its_window() {
    let sm = pushed(5.8, [0.0, 3.0, 0.0], 0.1, 6.0);
    assert_eq!(sm.pushes, 1, "{}", sm.to_json_line());
    assert_eq!(sm.pushes_unjudged, 0, "{}", sm.to_json_line());
    assert!(
        sm.sim_seconds > 5.9 + 1.0,
        "ended at {} s, inside the window",
        sm.sim_seconds
    );
    assert_eq!(
        sm.verdict,
        rtlplan_runtime::Verdict::Satisfied,
        "{}",
        sm.to_json_line()
    );
}
