//! Acceptance: the paper's running cooking example (§III-B, §IV-A), headless and verified.

mod scenario_support;

use scenario_support::*;

/// Hot → stir; the pan cools below 65 °C → press the stove button within t* → it heats past
/// 75 °C → stir again; repeated. Checks the alternation, the deadlines and the hysteresis.
#[test]
fn hot_not_hot_alternation() {
    let (s, m) = load("cooking");
    let hot = prop(&s, "hot");
    let out = run_events(&m, vec![], 45.0, 5);
    assert_satisfied(&out);
    let seq = sequence(&out);
    assert!(seq.len() >= 5, "{seq:?}");
    for (i, b) in seq.iter().enumerate() {
        assert_eq!(b, if i % 2 == 0 { "stir" } else { "press" }, "{seq:?}");
    }
    // Newton cooling from 80 °C to 65 °C at 0.03/s towards 20 °C: ln(60/45)/0.03 = 9.59 s.
    let cold = prop_changes(&out, hot, false);
    assert!(
        (cold[0] - 9.59).abs() < 0.05,
        "first not-hot at {}",
        cold[0]
    );
    // Each press starts within a planner tick of ¬hot, reaches the button by its deadline, and
    // the pan is hot again within t* + 3 s.
    let warm = prop_changes(&out, hot, true);
    let id = s.controllable_id("press").unwrap();
    let presses: Vec<_> = out
        .stats
        .reach_log
        .iter()
        .filter(|e| e.behaviour == id)
        .collect();
    assert!(presses.len() >= 2);
    for (k, p) in presses.iter().enumerate() {
        assert!(
            (p.start_s - cold[k]).abs() <= 0.003,
            "press {k} at {} after ¬hot at {}",
            p.start_s,
            cold[k]
        );
        let reached = p.reached_s.expect("button reached");
        assert!(reached - p.start_s <= p.deadline_s + 0.05, "{p:?}");
        let back = warm.iter().find(|&&t| t > p.start_s).expect("hot again");
        assert!(
            *back - p.start_s < p.deadline_s + 3.0,
            "hot again after {} s",
            back - p.start_s
        );
    }
}

/// 100 seeded random runs (pushes while stirring and pressing): all verified.
#[test]
fn random_timelines_all_verify() {
    let (ok, violated, deadlock) = random_runs("cooking", 100, 5.0, 9.0);
    assert_eq!((ok, violated, deadlock), (100, 0, 0));
}

/// Long random timelines with events throughout (switches and pushes up to 60 N, one
/// every 3-12 s over 60 s): the CI's small version of the soak
/// (`cargo run --release -p rtlplan-runtime --example soak`), verified by the strict checks
/// (LTL on the run's own loop, reaction latency, deadlines, safety outside push windows).
#[test]
fn dense_random_timelines_all_verify() {
    let (ok, violated, deadlock) = dense_runs("cooking", 1_000_000..1_000_012, 60.0, 9.0, 60.0);
    assert_eq!((ok, violated, deadlock), (12, 0, 0));
}
