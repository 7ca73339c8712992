//! Acceptance: the whiteboard task of the paper (§V-A, Fig. 1 and 6), headless and verified.

mod scenario_support;

use rtlplan_runtime::event::EventKind;
use scenario_support::*;

/// Fig. 1 / 6: wipe right → the user selects left → a stain appears, is reached within t_s and
/// wiped off → wiping left resumes → a push knocks the eraser out of the gripper → the robot
/// picks it up (the gripper closes at the end of the reach) → wiping resumes → back to right.
#[test]
fn fig6_switch_stain_eraser_drop_and_resume() {
    let (s, m) = load("whiteboard");
    let (left, right, stain, eraser) = (
        prop(&s, "left"),
        prop(&s, "right"),
        prop(&s, "stain"),
        prop(&s, "eraser"),
    );
    let events = vec![
        (
            8.0,
            EventKind::Set {
                prop: left,
                value: true,
            },
        ),
        (
            20.0,
            EventKind::PlaceStain {
                center_m: [0.45, -0.25],
                size_m: [0.10, 0.12],
            },
        ),
        (
            45.0,
            EventKind::Push {
                force_n: [0.0, 40.0, 0.0],
                duration_s: 0.2,
            },
        ),
        (
            62.0,
            EventKind::Set {
                prop: right,
                value: true,
            },
        ),
    ];
    let out = run_events(&m, events, 75.0, 7);
    assert_satisfied(&out);
    assert_eq!(
        sequence(&out),
        [
            "w_right", "w_left", "s_p", "w_stain", "w_left", "e_p", "w_left", "w_right"
        ],
        "{}",
        out.summary.to_json_line()
    );

    // Reaction times: the planner runs at 500 Hz, so a user switch is acted on within 2 ms.
    let t_left = first_start(&s, &out, "w_left", 8.0);
    assert!((8.0..=8.003).contains(&t_left), "left selected at {t_left}");
    // The camera reports the stain after its 0.3 s latency; the reach starts at once.
    let seen = prop_changes(&out, stain, true);
    assert_eq!(seen.len(), 1);
    assert!(
        (20.3..=20.302).contains(&seen[0]),
        "stain seen at {}",
        seen[0]
    );
    let t_sp = first_start(&s, &out, "s_p", 20.0);
    assert!((t_sp - seen[0]).abs() <= 0.003, "s_p at {t_sp}");
    // The stain reach met its deadline t_s = ‖x(0) − x_s‖ / v_u (measured from x(t)).
    let reaches: Vec<_> = out
        .stats
        .reach_log
        .iter()
        .filter(|e| e.behaviour == s.controllable_id("s_p").unwrap())
        .collect();
    assert_eq!(reaches.len(), 1);
    let r = reaches[0];
    let took = r.reached_s.expect("stain reached") - r.start_s;
    assert!(
        took <= r.deadline_s + 0.05 && r.deadline_s > 0.2 && r.deadline_s < 3.0,
        "reach took {took} s of t_s = {} s",
        r.deadline_s
    );
    // Wiping removed the stain (the camera no longer sees it) and took a few seconds.
    let gone = prop_changes(&out, stain, false);
    assert_eq!(gone.len(), 1);
    let t_wipe = first_start(&s, &out, "w_stain", 20.0);
    assert!(
        gone[0] > t_wipe + 1.0 && gone[0] < t_wipe + 15.0,
        "stain gone at {} (wipe from {t_wipe})",
        gone[0]
    );
    // The 40 N push exceeds the grip (25 N): the eraser drops at once, e_p follows in a tick,
    // the eraser is back in the gripper within 10 s, and wiping left resumes.
    let dropped = prop_changes(&out, eraser, false);
    assert_eq!(dropped.len(), 1);
    assert!(
        (45.0..=45.005).contains(&dropped[0]),
        "dropped at {}",
        dropped[0]
    );
    let t_ep = first_start(&s, &out, "e_p", 45.0);
    assert!(t_ep - dropped[0] <= 0.003);
    let back = prop_changes(&out, eraser, true);
    assert!(
        back.len() == 2 && back[1] > t_ep && back[1] < t_ep + 10.0,
        "eraser back at {back:?}"
    );
    let t_resume = first_start(&s, &out, "w_left", t_ep);
    assert!((t_resume - back[1]).abs() <= 0.003);
    // Safety: the board plane (1 cm depth allowed) and the workspace held throughout.
    assert!(
        out.summary.min_safety_margin > -0.005,
        "{}",
        out.summary.min_safety_margin
    );
    // Every trace row is finite.
    let trace = out.trace.as_ref().expect("trace");
    assert!(trace.rows.iter().all(|r| {
        r.tcp_pos_m
            .iter()
            .chain(&r.xdot_ref_mps)
            .all(|v| v.is_finite())
    }));
}

/// A push below the grip's threshold perturbs the wiping but does not drop the eraser, and
/// dropping it on command triggers the same pick-up.
#[test]
fn small_push_keeps_the_eraser_and_commanded_drop_is_picked_up() {
    let (s, m) = load("whiteboard");
    let eraser = prop(&s, "eraser");
    let events = vec![
        (
            4.0,
            EventKind::Push {
                force_n: [15.0, 0.0, 0.0],
                duration_s: 0.3,
            },
        ),
        (10.0, EventKind::DropObject),
    ];
    let out = run_events(&m, events, 20.0, 3);
    assert_satisfied(&out);
    assert_eq!(sequence(&out), ["w_right", "e_p", "w_right"]);
    let dropped = prop_changes(&out, eraser, false);
    assert!(
        dropped.len() == 1 && (10.0..10.005).contains(&dropped[0]),
        "{dropped:?}"
    );
}

/// 100 seeded random timelines (stains, switches, pushes, drops): every run verified by the
/// independent checks, no violation, no deadlock.
/// (Session 1 measured 70 / 30 / 0. The causes found and fixed: a dropped eraser fell through
/// the board onto the table inside it (landing support looked up below its bottom, pressed
/// into the board) and the reach followed it under the board plane; a stain wiped off before
/// its raster ended left `w_stain` owed with no stain to cover (cover now done when nothing is
/// left); a raster ending at < 95 % reported done; reaches that rode the shrinking ball to t*
/// and a barrier row singular at the ball's centre (see motion's planner); a 5 cm barrier
/// margin that made 2 cm reaches demand ~1 m/s; a short restarted raster "completed" by
/// projection without being traversed.)
#[test]
fn random_timelines_all_verify() {
    let (ok, violated, deadlock) = random_runs("whiteboard", 100, 5.0, 9.0);
    assert_eq!((ok, violated, deadlock), (100, 0, 0));
}

/// Long random timelines with events throughout (stains, switches, drops and pushes up to 60 N, one
/// every 3-12 s over 60 s): the CI's small version of the soak
/// (`cargo run --release -p rtlplan-runtime --example soak`), verified by the strict checks
/// (LTL on the run's own loop, reaction latency, deadlines, safety outside push windows).
#[test]
fn dense_random_timelines_all_verify() {
    let (ok, violated, deadlock) = dense_runs("whiteboard", 1_000_000..1_000_012, 60.0, 9.0, 60.0);
    assert_eq!((ok, violated, deadlock), (12, 0, 0));
}

/// Soak seed 135 (`cargo run --release -p rtlplan-runtime --example soak -- --scenario
/// whiteboard --first-seed 135 --runs 1 --duration 120`): a push knocked the eraser out at
/// 90 s and the re-grasp took it 1.3 cm below the TCP; on the solid board the coverage's
/// contact band (at the TCP height of a centred eraser) then never counted a cell, the stain
/// was wiped off regardless and `w_stain` went on for 13 s with `w_right` owed. Fixed: the
/// cover height follows the held tool's offset, and a stain behaviour with no stain left is
/// done at once.
#[test]
fn soak_seed_135_a_regrasped_eraser_still_wipes_and_the_wipe_ends_with_the_stain() {
    let (ok, violated, deadlock) = dense_runs("whiteboard", 135..136, 120.0, 0.0, 60.0);
    assert_eq!((ok, violated, deadlock), (1, 0, 0));
}

/// Soak seed 283 (`cargo run --release -p rtlplan-runtime --example soak -- --scenario
/// whiteboard --first-seed 283 --runs 1 --duration 120`): a 53 N push at 2.7 s knocked the
/// eraser out, and during the re-grasp the arm swung at its joints' speed limits for 8 s,
/// through the board (−0.059 m) and out of the workspace (−0.14 m): the lag of the torque path
/// fed a limit cycle. Fixed in the controller (the torque path saturates the command sent, and
/// the dynamical systems are suspended while it lags the law; robot tests/push_recovery.rs).
#[test]
fn soak_seed_283_the_arm_does_not_run_away_after_a_push_knocks_the_eraser_out() {
    let (ok, violated, deadlock) = dense_runs("whiteboard", 283..284, 120.0, 0.0, 60.0);
    assert_eq!((ok, violated, deadlock), (1, 0, 0));
}

/// Soak seed 268 (`... --example soak -- --scenario whiteboard --first-seed 268 --runs 1
/// --duration 120`): at 16.05 s a push knocked the eraser out and the re-grasp began while the
/// push still acted, owing arrival within t* = 0.12 s; the deadline was missed. A reach's
/// deadline now runs from the end of a push that hits the arm during it.
#[test]
fn soak_seed_268_a_reach_that_starts_under_a_push_is_timed_from_the_push_end() {
    let (ok, violated, deadlock) = dense_runs("whiteboard", 268..269, 120.0, 0.0, 60.0);
    assert_eq!((ok, violated, deadlock), (1, 0, 0));
}
