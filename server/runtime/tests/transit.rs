//! Reaches around the mannequin (issue 15): at 79fed7d every missed mannequin reach of the
//! soak stalled the same way, a d_p / b_p from where the hands' or the back's wipe ends,
//! straight under `back_upper`, with the hand link hooked beneath it and shoulder joint 2 at
//! its stop. Soak seed 253's dense timeline (`soak --scenario mannequin --seeds 253`) reaches
//! for the water at 30 s from (0.32, 0.56, 0.24); it must arrive within its deadline now
//! (the transit goes over the body), where it stalled 0.81 m short for 80 s before.
//!
//! The same pocket, entered by a track (session 9): at 90a63c3 seed 79's w_leg, started at
//! 25.9 s where the hands' wipe ended, (0.35, 0.57, 0.25), drove the arm straight under
//! `back_upper` towards the legs and pinned it there (hand link 8.6 mm into the capsule, q2
//! at its stop) until the b_p at 37.6 s, which started inside the pocket and never arrived
//! (13 deadline misses in the 150 s run). The track's approach now goes over the back.

use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::summary::Summary;
use rtlplan_runtime::timeline::random_dense;
use rtlplan_runtime::{CompiledScenario, Scenario};

/// The mannequin soak's timeline for `seed` (120 s, pushes up to 60 N), run for its first
/// `duration_s`.
fn soak_run(seed: u64, duration_s: f64) -> Summary {
    let s = Scenario::shipped("mannequin").expect("mannequin");
    let m = CompiledScenario::new(&s).expect("compile");
    let t = random_dense(&s, seed, 120.0, 60.0);
    let opts = RunOptions {
        duration_s,
        seed,
        record_trace: false,
        keep_notifications: false,
    };
    run(&m, &t, &opts).expect("run").summary
}

#[test]
fn the_reach_from_under_the_back_arrives_in_time() {
    let sum = &soak_run(253, 45.0);
    assert!(
        sum.behaviours.iter().any(|b| b == "d_p"),
        "the timeline reaches for the water: {:?}",
        sum.behaviours
    );
    assert_eq!(sum.deadline_misses, 0, "{:?}", sum.reasons);
    assert!(
        sum.penetration.tool_outside_windows_m <= 0.005,
        "{:?}",
        sum.penetration
    );
}

#[test]
fn the_leg_wipe_from_the_hands_goes_over_the_back() {
    let sum = &soak_run(79, 50.0);
    let order: Vec<&str> = sum.behaviours.iter().map(String::as_str).collect();
    let hand = order.iter().position(|b| *b == "w_hand");
    let leg_after = hand.and_then(|h| order[h..].iter().position(|b| *b == "w_leg"));
    let reach_after = leg_after.and_then(|l| {
        order[hand.unwrap() + l..]
            .iter()
            .position(|b| *b == "b_p" || *b == "d_p")
    });
    assert!(
        reach_after.is_some(),
        "w_hand, then w_leg, then a reach: {order:?}"
    );
    assert_eq!(sum.deadline_misses, 0, "{:?}", sum.reasons);
    assert!(
        sum.penetration.links_outside_windows_m <= 0.005,
        "{:?}",
        sum.penetration
    );
    assert!(
        sum.penetration.tool_outside_windows_m <= 0.005,
        "{:?}",
        sum.penetration
    );
}
