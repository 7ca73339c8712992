//! Acceptance: the mannequin task of the paper (§V-B, Fig. 7), headless and verified.

mod scenario_support;

use rtlplan_runtime::event::EventKind;
use scenario_support::*;

/// Fig. 7: legs → hands → a gesture on the back → wipe the back → hands again → the towel dries
/// (its 30 s period) → dip it in the bowl → the person comes and squeezes it at the bowl → wet
/// again → wiping the hands resumes → the person leaves → the user selects the legs.
#[test]
fn fig7_legs_hands_back_dry_dip_squeeze_resume() {
    let (s, m) = load("mannequin");
    let (leg, hand, back, wet, human) = (
        prop(&s, "leg"),
        prop(&s, "hand"),
        prop(&s, "back"),
        prop(&s, "wet"),
        prop(&s, "human"),
    );
    let events = vec![
        (
            8.0,
            EventKind::Set {
                prop: hand,
                value: true,
            },
        ),
        (15.0, EventKind::Gesture),
        (36.0, EventKind::PersonEnters),
        (44.0, EventKind::PersonLeaves),
        (
            48.0,
            EventKind::Set {
                prop: leg,
                value: true,
            },
        ),
    ];
    let out = run_events(&m, events, 60.0, 11);
    assert_satisfied(&out);
    assert_eq!(
        sequence(&out),
        [
            "w_leg", "w_hand", "w_back", "w_hand", "d_p", "b_p", "w_hand", "w_leg"
        ],
        "{}",
        out.summary.to_json_line()
    );
    // The gesture is acted on within a planner tick, and cleared after the back was wiped
    // (4 s inside the back region).
    let t_back = first_start(&s, &out, "w_back", 15.0);
    assert!((15.0..=15.003).contains(&t_back));
    let cleared = prop_changes(&out, back, false);
    assert_eq!(cleared.len(), 1);
    assert!(
        cleared[0] >= t_back + 3.99 && cleared[0] < t_back + 15.0,
        "back cleared at {}",
        cleared[0]
    );
    // The towel dries exactly 30 s after it was last made wet (t = 0).
    let dry = prop_changes(&out, wet, false);
    assert_eq!(dry.len(), 1);
    assert!((dry[0] - 30.0).abs() <= 0.002, "dried at {}", dry[0]);
    let t_dip = first_start(&s, &out, "d_p", 30.0);
    assert!(t_dip - dry[0] <= 0.003);
    // The dip reach and the squeeze reach met their deadlines.
    for name in ["d_p", "b_p"] {
        let id = s.controllable_id(name).unwrap();
        let eps: Vec<_> = out
            .stats
            .reach_log
            .iter()
            .filter(|e| e.behaviour == id)
            .collect();
        assert_eq!(eps.len(), 1, "{name}: {eps:?}");
        let e = eps[0];
        assert!(
            e.reached_s.expect("reached") - e.start_s <= e.deadline_s + 0.05,
            "{name}: {e:?}"
        );
    }
    // The person arrives at 36 s: the robot brings the towel, it is squeezed (1.5 s at the pose)
    // and wet again before the person leaves; wiping the hands resumes at once.
    let t_bp = first_start(&s, &out, "b_p", 36.0);
    // b_p follows once the pending dip is done (its obligation came first).
    assert!((36.0..=40.0).contains(&t_bp), "b_p at {t_bp}");
    let wet_again = prop_changes(&out, wet, true);
    assert!(
        wet_again.len() == 2 && wet_again[1] > t_bp + 1.5 && wet_again[1] < 44.0,
        "{wet_again:?}"
    );
    let t_resume = first_start(&s, &out, "w_hand", t_bp);
    assert!((t_resume - wet_again[1]).abs() <= 0.003);
    assert_eq!(prop_changes(&out, human, true), [36.0]);
    // The person's hand sphere and the table were never entered.
    assert!(
        out.summary.min_safety_margin > -0.005,
        "{}",
        out.summary.min_safety_margin
    );
}

/// Contact with the mannequin (its parts fitted to the demonstrated wipes, specs/mannequin.toml):
/// the towel rides on the legs, pressing with a small normal force, the hands and the back
/// are wiped with contact on, and a 60 N push straight down while wiping the legs moves the
/// towel no more than a few millimetres into them. The run is verified as usual.
#[test]
fn the_towel_rides_on_the_fitted_mannequin_and_a_push_does_not_go_through() {
    let (s, m) = load("mannequin");
    let hand = prop(&s, "hand");
    let push_s = 6.0;
    let events = vec![
        (
            push_s,
            EventKind::Push {
                force_n: [0.0, 0.0, -60.0],
                duration_s: 0.5,
            },
        ),
        (
            12.0,
            EventKind::Set {
                prop: hand,
                value: true,
            },
        ),
        (18.0, EventKind::Gesture),
    ];
    let out = run_events(&m, events, 24.0, 3);
    assert_satisfied(&out);
    let seq = sequence(&out);
    assert_eq!(
        seq[..4],
        ["w_leg", "w_hand", "w_back", "w_hand"],
        "{}",
        out.summary.to_json_line()
    );
    let rows = &out.trace.as_ref().expect("trace").rows;
    let id = |n: &str| i32::from(s.controllable_id(n).unwrap());
    // Per wiping behaviour: the largest tool normal force (N), the share of its rows with the
    // towel pressing (> 0.1 N), the deepest penetration (m).
    let stats = |b: i32, t0: f64, t1: f64| {
        let rs: Vec<_> = rows
            .iter()
            .filter(|r| r.behaviour == b && r.t_s >= t0 && r.t_s < t1)
            .collect();
        let max_n = rs
            .iter()
            .map(|r| r.contact_tool_normal_n)
            .fold(0.0, f64::max);
        let pressing = rs.iter().filter(|r| r.contact_tool_normal_n > 0.1).count();
        let pen = rs
            .iter()
            .map(|r| r.contact_penetration_m)
            .fold(0.0, f64::max);
        (
            max_n,
            pressing as f64 / rs.len().max(1) as f64,
            pen,
            rs.len(),
        )
    };
    let legs = stats(id("w_leg"), 0.0, push_s);
    let hands = stats(id("w_hand"), 0.0, 1e9);
    let back = stats(id("w_back"), 0.0, 1e9);
    eprintln!(
        "mannequin contact (max tool normal N, share pressing, max depth m, rows): legs {legs:?}, hands {hands:?}, back {back:?}"
    );
    // The towel presses on the legs (a small force, not a shove) and touches hands and back.
    assert!(
        legs.0 > 0.5 && legs.0 < 30.0 && legs.1 > 0.1,
        "legs: {legs:?}"
    );
    for (name, st) in [("hands", hands), ("back", back)] {
        assert!(st.3 > 100 && st.0 > 0.1, "{name}: {st:?}");
    }
    // The push: the legs hold the towel up; it goes a few millimetres in, not through.
    let during: Vec<_> = rows
        .iter()
        .filter(|r| r.t_s >= push_s && r.t_s <= push_s + 1.0)
        .collect();
    let peak_n = during
        .iter()
        .map(|r| r.contact_force_n[2])
        .fold(0.0, f64::max);
    let peak_depth = during
        .iter()
        .map(|r| r.contact_penetration_m)
        .fold(0.0, f64::max);
    eprintln!("mannequin push: peak upward contact force {peak_n:.1} N, depth {peak_depth:.4} m");
    assert!(peak_n > 30.0, "the legs push back: {peak_n} N");
    assert!(peak_depth < 0.005, "depth {peak_depth} m");
    let all_depth = rows
        .iter()
        .map(|r| r.contact_penetration_m)
        .fold(0.0, f64::max);
    assert!(
        all_depth < 0.005,
        "deepest penetration of the run {all_depth} m"
    );
}

/// 100 seeded random timelines (switches, gestures, drying, a person coming and going,
/// pushes): every run verified, no violation, no deadlock.
/// (Session 1 measured 90 / 10 / 0: d_p / b_p deadline misses — a reach that rode the
/// shrinking ball to its deadline, inside a 0.67 s mixing ramp longer than short deadlines,
/// and after reaching a barrier row singular at the ball's centre. Fixed in the motion
/// planner: reaches approach at 2 v_u, blend over at most t*/4, drop the row once true.)
#[test]
fn random_timelines_all_verify() {
    let (ok, violated, deadlock) = random_runs("mannequin", 100, 5.0, 9.0);
    assert_eq!((ok, violated, deadlock), (100, 0, 0));
}

/// Long random timelines with events throughout (switches, gestures, drying, the person and pushes up to 60 N, one
/// every 3-12 s over 60 s): the CI's small version of the soak
/// (`cargo run --release -p rtlplan-runtime --example soak`), verified by the strict checks
/// (LTL on the run's own loop, reaction latency, deadlines, safety outside push windows).
/// Seed 1 000 002 used to end violated: the run settled while `b_p` was still on its 6 s way
/// to the squeeze pose (the letter held still for 3 s), and the settled lasso held the
/// unanswered `!wet & human` forever. Fixed in the batch clock: a run settles once the executed
/// behaviour's proposition is true in the recorded letters (not in the monitor's σ_c, which
/// knows one planner tick earlier: settling on that tick kept the old letter as the cycle).
#[test]
fn dense_random_timelines_all_verify() {
    let (ok, violated, deadlock) = dense_runs("mannequin", 1_000_000..1_000_012, 60.0, 9.0, 60.0);
    assert_eq!((ok, violated, deadlock), (12, 0, 0));
}
