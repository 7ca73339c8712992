//! Frame and trace fields for the dashboard (web/NEEDS.md §1-2, §4): per-set CBF values
//! against the sets' formulas, the reach ball against the STL barrier's definition, the
//! `qp_time_max_us` window of `take_frame`, trace rows carrying the stain / object / gripper,
//! CSV and JSON in sync, and the events a scenario accepts.

use rtlplan_motion::stl::ReachParams;
use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::record::Trace;
use rtlplan_runtime::scenario::{BehaviourKind, SafetySet};
use rtlplan_runtime::{CompiledScenario, EventKind, Frame, Scenario, Session, Timeline};

const STAIN: EventKind = EventKind::PlaceStain {
    center_m: [0.45, -0.25],
    size_m: [0.08, 0.08],
};

/// h of a set at x, by its definition (the motion planner's units).
fn cbf_by_hand(set: &SafetySet, x: [f64; 3]) -> Option<f64> {
    match set {
        SafetySet::Plane {
            point_m,
            normal,
            depth_m,
            ..
        } => Some((0..3).map(|k| normal[k] * (x[k] - point_m[k])).sum::<f64>() + depth_m),
        SafetySet::Box { min_m, max_m, .. } => Some(
            (0..3)
                .flat_map(|k| [x[k] - min_m[k], max_m[k] - x[k]])
                .fold(f64::INFINITY, f64::min),
        ),
        SafetySet::Sphere {
            center_m,
            radius_m,
            follows_person: false,
            ..
        } => Some((0..3).map(|k| (x[k] - center_m[k]).powi(2)).sum::<f64>() - radius_m * radius_m),
        SafetySet::Sphere { .. } => None,
    }
}

#[test]
fn per_set_cbfs_and_the_reach_ball_follow_their_definitions() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let eps_b = match s
        .controllable
        .iter()
        .find(|b| b.name == "s_p")
        .unwrap()
        .kind
    {
        BehaviourKind::Reach { epsilon_m, .. } => {
            epsilon_m * ReachParams::default().barrier_fraction
        }
        _ => panic!("s_p is a reach"),
    };
    let mut session = Session::new(&s, 2).unwrap();
    let d = session.describe();
    assert_eq!(d.cbf_names, vec!["board", "workspace"]);
    let mut prev = Frame::default();
    session.frame(&mut prev);
    let mut f = Frame::default();
    let (mut checked, mut reach_ticks, mut ended_at_eps) = (0, 0, 0);
    let mut last_radius: Option<f64> = None;
    for tick in 0..20_000 {
        if tick == 1000 {
            session.apply(STAIN).unwrap();
        }
        session.step();
        session.frame(&mut f);
        assert_eq!(usize::from(f.cbf_count), s.safety.len());
        // The motion planner saw the previous tick's TCP position.
        for (i, set) in s.safety.iter().enumerate() {
            if let Some(h) = cbf_by_hand(set, prev.tcp_pos_m) {
                assert!(
                    (f.cbf[i] - h).abs() < 1e-9,
                    "tick {tick} set {i}: {} vs {h}",
                    f.cbf[i]
                );
                checked += 1;
            }
        }
        let min = f.cbf[..s.safety.len()]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        assert!((min - f.cbf_min).abs() < 1e-12);
        assert_eq!(
            f.reach_active,
            f.stl_barrier != 0.0 || f.reach_radius_m > 0.0
        );
        if f.reach_active {
            reach_ticks += 1;
            // x (previous tick) inside the ball whenever the barrier holds: r² − ‖x − x*‖² = B.
            let d2: f64 = (0..3)
                .map(|k| (prev.tcp_pos_m[k] - f.reach_center_m[k]).powi(2))
                .sum();
            assert!(
                (f.reach_radius_m.powi(2) - d2 - f.stl_barrier).abs() < 1e-9,
                "tick {tick}"
            );
            assert!(f.reach_deadline_s > 0.0 && f.reach_clock_s >= 0.0);
            // The ball only shrinks while one task runs, down to ε_B at the deadline.
            if let Some(r) = last_radius
                && f.reach_clock_s > 1e-9
            {
                assert!(
                    f.reach_radius_m <= r + 1e-12,
                    "tick {tick}: grew {r} → {}",
                    f.reach_radius_m
                );
            }
            if f.reach_clock_s >= f.reach_deadline_s {
                assert!(
                    (f.reach_radius_m - eps_b).abs() < 1e-9,
                    "{} vs ε_B {eps_b}",
                    f.reach_radius_m
                );
                ended_at_eps += 1;
            } else {
                assert!(f.reach_radius_m > eps_b - 1e-12);
            }
            last_radius = Some(f.reach_radius_m);
        } else {
            assert_eq!(f.reach_radius_m, 0.0);
            assert_eq!(f.reach_center_m, [0.0; 3]);
            last_radius = None;
        }
        prev = f;
    }
    assert!(checked > 30_000, "{checked}");
    assert!(reach_ticks > 100, "no reach ran ({reach_ticks} ticks)");
    eprintln!("reach ticks {reach_ticks}, at ε_B after the deadline {ended_at_eps}");
}

#[test]
fn take_frame_reports_the_largest_qp_time_since_the_last_take() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let mut session = Session::new(&s, 1).unwrap();
    let mut f = Frame::default();
    for window in 0..40 {
        let mut max_seen: f64 = 0.0;
        for _ in 0..(7 + window % 5) {
            session.step();
            session.frame(&mut f);
            max_seen = max_seen.max(f.qp_time_us);
            assert!(f.qp_time_max_us >= f.qp_time_us);
        }
        session.take_frame(&mut f);
        assert_eq!(f.qp_time_max_us, max_seen, "window {window}");
        // The new window starts empty: a peek shows only the latest tick.
        session.frame(&mut f);
        assert_eq!(f.qp_time_max_us, f.qp_time_us);
    }
}

/// Columns of a JSON trace row, arrays flattened in order.
fn json_columns(row: &serde_json::Value) -> usize {
    row.as_object()
        .unwrap()
        .values()
        .map(|v| v.as_array().map_or(1, Vec::len))
        .sum()
}

#[test]
fn trace_rows_carry_the_stain_object_and_gripper_and_csv_matches_json() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let m = CompiledScenario::new(&s).unwrap();
    let t = Timeline::parse(
        "[[event]]\nat_s = 1.0\nkind = \"stain\"\ncenter_m = [0.45, -0.25]\nsize_m = [0.08, 0.08]\n\n\
         [[event]]\nat_s = 20.0\nkind = \"drop\"\n",
        "test",
        &s,
    )
    .unwrap();
    let out = run(
        &m,
        &t,
        &RunOptions {
            duration_s: 30.0,
            seed: 3,
            record_trace: true,
            keep_notifications: false,
        },
    )
    .unwrap();
    let tr: Trace = out.trace.unwrap();
    let csv = tr.to_csv();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), Trace::CSV_HEADER.split(',').count());
    for l in lines.clone() {
        assert_eq!(l.split(',').count(), header.len(), "{l}");
    }
    let json: serde_json::Value = serde_json::to_value(&tr.rows).unwrap();
    let rows = json.as_array().unwrap();
    assert_eq!(rows.len(), lines.count());
    assert_eq!(
        json_columns(&rows[0]),
        header.len(),
        "CSV and JSON columns differ"
    );
    // Column by column on one row: the JSON keys map onto the CSV names in order.
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let detected = tr
        .rows
        .iter()
        .position(|r| r.stain_detected)
        .expect("stain never detected");
    let r = &tr.rows[detected];
    let cells: Vec<&str> = csv.lines().nth(detected + 1).unwrap().split(',').collect();
    assert_eq!(cells[col("stain_detected")], "1");
    let min_x: f64 = cells[col("stain_min_x")].parse().unwrap();
    assert!(
        (min_x - r.stain_box_m[0]).abs() < 1e-6 && (0.38..0.43).contains(&min_x),
        "{min_x}"
    );
    assert_eq!(cells[col("cbf_3")], "", "whiteboard has two sets");
    assert!(r.stain_present && r.stain_covered < 0.5);
    assert!(tr.rows.iter().any(|r| r.stain_covered > 0.9), "never wiped");
    // Held at first, falling or resting after the drop, held again after the pickup.
    assert_eq!(tr.rows[0].object_state, 1);
    assert!(tr.rows[0].gripper_width_m < 0.079);
    let dropped = tr
        .rows
        .iter()
        .position(|r| r.t_s > 20.0 && r.object_state != 1)
        .expect("no drop");
    let widest = tr.rows[dropped..]
        .iter()
        .map(|r| r.gripper_width_m)
        .fold(0.0, f64::max);
    let states: Vec<u8> = tr.rows[dropped..]
        .iter()
        .map(|r| r.object_state)
        .step_by(100)
        .collect();
    assert!(
        widest > tr.rows[0].gripper_width_m + 0.01,
        "never opened: {widest} {states:?}"
    );
    let z0 = tr.rows[0].object_pos_m[2];
    assert!(
        tr.rows[dropped..]
            .iter()
            .any(|r| r.object_pos_m[2] < z0 - 0.01),
        "the object never fell"
    );
    assert!(
        tr.rows
            .iter()
            .any(|r| r.reach_active && r.reach_radius_m > 0.0)
    );
}

#[test]
fn descriptions_list_the_events_that_act() {
    let names = |n: &str| {
        let s = Scenario::shipped(n).unwrap();
        EventKind::applicable(&s)
    };
    let wb = names("whiteboard");
    for e in ["set", "place_stain", "clear_stain", "drop_object", "push"] {
        assert!(wb.contains(&e), "{e} in {wb:?}");
    }
    assert!(!wb.contains(&"gesture") && !wb.contains(&"towel_dries"));
    let mq = names("mannequin");
    for e in [
        "set",
        "gesture",
        "person_enters",
        "person_leaves",
        "towel_dries",
        "push",
    ] {
        assert!(mq.contains(&e), "{e} in {mq:?}");
    }
    assert!(!mq.contains(&"place_stain"));
    let ck = names("cooking");
    assert_eq!(ck, vec!["push"]);
    let s = Scenario::shipped("mannequin").unwrap();
    let d = Session::new(&s, 0).unwrap().describe();
    assert_eq!(d.events, mq);
    assert_eq!(d.cbf_names, vec!["table", "workspace", "person_hand"]);
}
