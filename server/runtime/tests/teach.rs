//! Teach mode end to end: a simulated person drags the compliant TCP around a circle with
//! pushes (a spring hand, ≤ 20 N), two loops are recorded at 100 Hz, a motion is learned from
//! them and bound to `w_right`, and a fresh session on the new model tracks the taught path.
//! Tolerances: the taught path is the recorded TCP path; the bound behaviour's TCP stays
//! within 3 mm RMS (8 mm max) of it after 8 s (measured: 0.77 mm RMS, 1.2 mm max) and passes
//! within 2 cm of every part of it; leaving teach mode mixes the next behaviour in from rest
//! (ẋ_ref changes by < 0.01 m/s per tick).

use nalgebra::Vector3;
use rtlplan_budget::{Budget, Exhausted};
use rtlplan_motion::MotionKind;
use rtlplan_runtime::frame::status;
use rtlplan_runtime::learned::{bind_learned, learn_from_recordings};
use rtlplan_runtime::teach::RecordedDemo;
use rtlplan_runtime::{CompiledScenario, EventKind, Frame, Notification, Scenario, Session};

const R_M: f64 = 0.08;
const PERIOD_S: f64 = 4.0;

/// Distance from p to the closed polyline through `path`.
fn dist_to_path(p: [f64; 3], path: &[[f64; 3]]) -> f64 {
    let p = Vector3::from(p);
    let n = path.len();
    (0..n)
        .map(|i| {
            let a = Vector3::from(path[i]);
            let b = Vector3::from(path[(i + 1) % n]);
            let ab = b - a;
            let s = if ab.norm_squared() > 0.0 {
                ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p - (a + ab * s)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The person's hand: a spring to a point moving on the circle, force at most 20 N.
struct Hand {
    centre: Vector3<f64>,
    z: f64,
    t0: f64,
    /// Angle of the start point (the TCP) on the circle.
    th0: f64,
}

impl Hand {
    /// A circle that starts at the TCP of frame `f` and lies towards the workspace's middle
    /// (inside the safe set: the person guides, the robot's CBFs are not active while
    /// teaching), started now.
    fn from_tcp(session: &Session, f: &Frame) -> Hand {
        let x0 = Vector3::from(f.tcp_pos_m);
        let towards = Vector3::new(0.55 - x0.x, -x0.y, 0.0).normalize();
        assert!(towards.x.is_finite());
        Hand {
            centre: x0 + towards * R_M,
            z: f.tcp_pos_m[2],
            t0: session.sim_time_s(),
            th0: (-towards.y).atan2(-towards.x),
        }
    }

    fn force(&self, t: f64, x: [f64; 3], v: [f64; 3]) -> [f64; 3] {
        let th = self.th0 + std::f64::consts::TAU * (t - self.t0) / PERIOD_S;
        let goal = self.centre + Vector3::new(R_M * th.cos(), R_M * th.sin(), 0.0);
        let goal = Vector3::new(goal.x, goal.y, self.z);
        let w = std::f64::consts::TAU / PERIOD_S;
        let v_goal = Vector3::new(-R_M * w * th.sin(), R_M * w * th.cos(), 0.0);
        let f = (goal - Vector3::from(x)) * 400.0 + (v_goal - Vector3::from(v)) * 30.0;
        let f = if f.norm() > 20.0 {
            f * (20.0 / f.norm())
        } else {
            f
        };
        f.into()
    }
}

/// The whiteboard scenario, its model, and a session 2 s into it.
fn whiteboard_session() -> (Scenario, std::sync::Arc<CompiledScenario>, Session) {
    let s = Scenario::shipped("whiteboard").unwrap();
    let model = CompiledScenario::new(&s).unwrap();
    let mut session = Session::with_model(model.clone(), 1).unwrap();
    for _ in 0..2000 {
        session.step();
    }
    (s, model, session)
}

fn drive(session: &mut Session, hand: &Hand, seconds: f64, frame: &mut Frame) {
    for _ in 0..(seconds * 1000.0).round() as u64 {
        let f = hand.force(session.sim_time_s(), frame.tcp_pos_m, frame.tcp_vel_mps);
        session
            .apply(EventKind::Push {
                force_n: f,
                duration_s: 0.0015,
            })
            .unwrap();
        session.step();
        session.frame(frame);
        assert!(frame.status & status::TEACH != 0);
        assert_eq!(frame.behaviour, -1, "a behaviour runs while teaching");
        assert_eq!(frame.sigma_c, 0);
    }
}

#[test]
fn teach_record_learn_bind_and_track_the_taught_circle() {
    let (s, model, mut session) = whiteboard_session();
    let mut f = Frame::default();
    session.frame(&mut f);
    assert!(f.behaviour >= 0);
    assert!(
        session.start_recording().is_err(),
        "recording outside teach mode"
    );
    assert!(session.stop_recording().is_err());

    session.set_teach_mode(true);
    while session.poll_notification().is_some() {}
    session.frame(&mut f);
    assert_eq!(f.behaviour, -1);
    assert!(session.teach_state().teach_mode);
    let hand = Hand::from_tcp(&session, &f);
    // Half a loop to get going, then two recorded loops. A user proposition changes midway:
    // the planner is paused, so nothing switches.
    drive(&mut session, &hand, 0.5 * PERIOD_S, &mut f);
    let left = s.uncontrollable_id("left").unwrap();
    session
        .apply(EventKind::Set {
            prop: left,
            value: true,
        })
        .unwrap();
    let mut demos: Vec<RecordedDemo> = Vec::new();
    for _ in 0..2 {
        session.start_recording().unwrap();
        assert!(session.start_recording().is_err(), "started twice");
        drive(&mut session, &hand, PERIOD_S, &mut f);
        assert!(f.status & status::RECORDING != 0 && f.status & status::PUSHING != 0);
        let d = session.stop_recording().unwrap();
        assert_eq!(d.len(), 400, "100 Hz over one loop");
        assert!(!d.truncated);
        demos.push(d);
    }
    while let Some(n) = session.poll_notification() {
        assert!(
            !matches!(n, Notification::BehaviourSwitched { .. }),
            "{n:?}"
        );
    }
    // The hand really dragged the TCP around the circle (lag of a few mm).
    let circle: Vec<[f64; 3]> = (0..400)
        .map(|i| {
            let th = std::f64::consts::TAU * i as f64 / 400.0;
            (hand.centre + Vector3::new(R_M * th.cos(), R_M * th.sin(), 0.0)).into()
        })
        .map(|p: [f64; 3]| [p[0], p[1], hand.z])
        .collect();
    for d in &demos {
        let worst = d
            .pos_m
            .iter()
            .map(|p| dist_to_path(*p, &circle))
            .fold(0.0, f64::max);
        assert!(worst < 0.01, "the TCP was {worst} m off the hand's circle");
        let speed = d.vel_mps[200].iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(
            (speed - std::f64::consts::TAU * R_M / PERIOD_S).abs() < 0.03,
            "{speed}"
        );
    }
    assert!(
        f.status & status::UNSAFE == 0,
        "taught outside the safe set"
    );
    // Leaving teach mode resumes the planner (now `left` holds: w_left).
    // The motion planner restarts from rest and mixes in: no jump in ẋ_ref.
    session.set_teach_mode(false);
    let mut last = [0.0; 3];
    let mut jump: f64 = 0.0;
    for _ in 0..1500 {
        session.step();
        session.frame(&mut f);
        let d: f64 = (0..3)
            .map(|k| (f.xdot_ref_mps[k] - last[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        jump = jump.max(d);
        last = f.xdot_ref_mps;
    }
    eprintln!("largest ẋ_ref change per tick after teach mode: {jump:.5} m/s");
    assert!(
        jump < 0.01,
        "ẋ_ref jumped by {jump} m/s in one tick after teach mode"
    );
    assert!(f.status & status::TEACH == 0);
    assert_eq!(f.behaviour, i32::from(s.controllable_id("w_left").unwrap()));

    // Learn, with progress.
    let mut fractions = Vec::new();
    let learned = learn_from_recordings(
        "taught_circle",
        &demos,
        None,
        &Budget::unlimited(),
        &mut |p, line| {
            fractions.push(p);
            eprintln!("{p:.2} {line}");
        },
    )
    .unwrap();
    assert_eq!(learned.kind, MotionKind::Periodic);
    assert!(fractions.windows(2).all(|w| w[1] >= w[0]) && fractions.len() >= 5);
    assert_eq!(*fractions.last().unwrap(), 1.0);
    for r in &learned.report.path_rms_m {
        assert!(*r < 0.004, "shape RMS {r}");
    }

    // Bind to w_right and run a fresh session on the new model (right holds at the start).
    let bound = bind_learned(&model, "w_right", learned.motion.clone()).unwrap();
    let d = serde_json::to_value(rtlplan_runtime::session::describe(&bound)).unwrap();
    assert!(
        d["behaviours"]
            .to_string()
            .contains("learned:taught_circle")
    );
    let w_right = i32::from(s.controllable_id("w_right").unwrap());
    let mut run = Session::with_model(bound, 1).unwrap();
    let (mut sq, mut n, mut worst) = (0.0, 0, 0.0f64);
    let mut visited: Vec<[f64; 3]> = Vec::new();
    let mut truth_ticks = 0;
    for k in 0..25_000 {
        run.step();
        run.frame(&mut f);
        if f.sigma_c != 0 {
            truth_ticks += 1;
        }
        if k >= 8000 && k % 10 == 0 {
            assert_eq!(f.behaviour, w_right);
            let e = dist_to_path(f.tcp_pos_m, &demos[0].pos_m);
            sq += e * e;
            n += 1;
            worst = worst.max(e);
            visited.push(f.tcp_pos_m);
        }
    }
    let rms = (sq / n as f64).sqrt();
    eprintln!(
        "tracking the taught path: RMS {:.2} mm, max {:.2} mm",
        rms * 1e3,
        worst * 1e3
    );
    assert!(rms < 0.003, "RMS {rms}");
    assert!(worst < 0.008, "max {worst}");
    let uncovered = demos[0]
        .pos_m
        .iter()
        .map(|p| {
            visited
                .iter()
                .map(|q| dist_to_path(*q, &[*p]))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(
        uncovered < 0.02,
        "a part of the taught path is never visited ({uncovered} m)"
    );
    assert!(
        truth_ticks > 10_000,
        "w_right true for only {truth_ticks} ticks"
    );
}

#[test]
fn bad_teach_requests_are_refused_with_reasons() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let model = CompiledScenario::new(&s).unwrap();
    let line = RecordedDemo {
        t_s: (0..100).map(|i| f64::from(i) * 0.01).collect(),
        pos_m: (0..100)
            .map(|i| [0.4 + f64::from(i) * 1e-3, 0.0, 0.1])
            .collect(),
        vel_mps: vec![[0.1, 0.0, 0.0]; 100],
        quat_wxyz: Vec::new(),
        truncated: false,
    };
    let err = |r: Result<rtlplan_runtime::learned::Learned, rtlplan_runtime::Error>| {
        r.expect_err("accepted").to_string()
    };
    let mut quiet = |_: f64, _: &str| {};
    assert!(
        err(learn_from_recordings(
            "x",
            &[],
            None,
            &Budget::unlimited(),
            &mut quiet
        ))
        .contains("1-32")
    );
    let too_many = vec![line.clone(); 33];
    assert!(
        err(learn_from_recordings(
            "x",
            &too_many,
            None,
            &Budget::unlimited(),
            &mut quiet
        ))
        .contains("1-32")
    );
    assert!(
        err(learn_from_recordings(
            "Bad Name",
            std::slice::from_ref(&line),
            None,
            &Budget::unlimited(),
            &mut quiet
        ))
        .contains("name")
    );
    let short = RecordedDemo {
        t_s: vec![0.0],
        pos_m: vec![[0.0; 3]],
        vel_mps: vec![[0.0; 3]],
        quat_wxyz: Vec::new(),
        truncated: false,
    };
    assert!(
        err(learn_from_recordings(
            "x",
            &[short],
            None,
            &Budget::unlimited(),
            &mut quiet
        ))
        .contains("demonstration 0")
    );
    // An open stroke learns as one.
    let stroke =
        learn_from_recordings("stroke", &[line], None, &Budget::unlimited(), &mut quiet).unwrap();
    assert_eq!(stroke.kind, MotionKind::Open);
    let m = stroke.motion;
    let e = bind_learned(&model, "right", m.clone())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("uncontrollable"), "{e}");
    let e = bind_learned(&model, "nosuch", m.clone())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("not a proposition") && e.contains("w_right"),
        "{e}"
    );
    // A reach can be rebound to a track; the rest of the scenario is unchanged.
    let b = bind_learned(&model, "e_p", m).unwrap();
    assert_eq!(b.automaton.num_states(), model.automaton.num_states());
    assert_eq!(
        b.scenario.controllable.len(),
        model.scenario.controllable.len()
    );
}

/// A 10⁵-sample recording (100 s at 1 kHz, a loop every 8 s): learned without a budget,
/// and stopped by a short one with `Error::Exhausted` instead of running on. The times are
/// printed, not asserted beyond a loose bound (the stop delay is what the budget is for).
#[test]
fn a_long_recording_learns_or_stops_at_its_budget() {
    let n = 100_000;
    let t_s: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let pos_m = t_s
        .iter()
        .map(|&t| {
            let th = 2.0 * std::f64::consts::PI * t / 8.0;
            [0.45 + 0.1 * th.cos(), 0.15 * th.sin(), 0.05]
        })
        .collect();
    let demo = RecordedDemo {
        vel_mps: vec![[0.0; 3]; n],
        t_s,
        pos_m,
        quat_wxyz: Vec::new(),
        truncated: false,
    };
    let demos = std::slice::from_ref(&demo);
    let t = std::time::Instant::now();
    let learned = learn_from_recordings("long", demos, None, &Budget::unlimited(), &mut |_, _| {})
        .expect("a 100 s recording learns");
    let full_s = t.elapsed().as_secs_f64();
    assert_eq!(learned.kind, MotionKind::Periodic);
    assert_eq!(learned.report.rollouts[0].t_s.len(), n);

    let budget_ms = 20;
    let t = std::time::Instant::now();
    let r = learn_from_recordings(
        "long",
        demos,
        None,
        &Budget::with_time(std::time::Duration::from_millis(budget_ms)),
        &mut |_, _| {},
    );
    let stopped_s = t.elapsed().as_secs_f64();
    match r {
        Err(rtlplan_runtime::Error::Exhausted(Exhausted::Time { limit_ms })) => {
            assert_eq!(limit_ms, budget_ms)
        }
        Err(e) => panic!("expected the time budget to stop it, got: {e}"),
        Ok(_) => panic!("learned {n} samples within {budget_ms} ms (the budget was not read)"),
    }
    eprintln!(
        "10^5-sample recording: learned in {full_s:.3} s; a {budget_ms} ms budget stopped it after {stopped_s:.3} s"
    );
    assert!(
        stopped_s < full_s.max(0.5),
        "stopped after {stopped_s:.3} s, the whole learn takes {full_s:.3} s"
    );
}

/// The rotation angle between two orientations given as (w, x, y, z) (degrees).
fn angle_deg(a: [f64; 4], b: &nalgebra::UnitQuaternion<f64>) -> f64 {
    let a = rtlplan_motion::orientation::quat_from_wxyz(&a).unwrap();
    rtlplan_motion::orientation::angle_between(&a, b).to_degrees()
}

/// A tool tilt set in teach mode: the orientation DS turns the tool and holds it while the
/// hand drags the compliant TCP around the circle; the recording carries the tilt, the motion
/// learned from it learns it, and the bound behaviour commands and holds it (each within 4°
/// RMS, 6° max of the tilt, a 23° turn from tool down; measured 2.7° / 4.2° recorded, 2.6° /
/// 3.8° held by the bound motion). Bad tilts and tilts outside teach mode are refused.
#[test]
fn a_tool_tilt_set_in_teach_mode_is_recorded_learned_and_run() {
    let (_, model, mut session) = whiteboard_session();
    let mut f = Frame::default();
    assert!(
        session.set_teach_tool_tilt([20.0, 0.0]).is_err(),
        "a tilt outside teach mode"
    );
    session.set_teach_mode(true);
    for bad in [
        [46.0, 0.0],
        [0.0, -90.0],
        [f64::NAN, 0.0],
        [0.0, f64::INFINITY],
    ] {
        let e = session.set_teach_tool_tilt(bad).unwrap_err().to_string();
        assert!(e.contains("tilt about"), "{e}");
    }
    let tilt = [20.0, -10.0];
    let want = rtlplan_runtime::teach::tool_tilt(tilt).unwrap();
    session.set_teach_tool_tilt(tilt).unwrap();
    session.frame(&mut f);
    let hand = Hand::from_tcp(&session, &f);
    // Half a loop for the tool to turn, then one recorded loop.
    drive(&mut session, &hand, 0.5 * PERIOD_S, &mut f);
    assert!(angle_deg(f.tcp_quat_desired, &want) < 1e-6, "commanded");
    session.start_recording().unwrap();
    drive(&mut session, &hand, PERIOD_S, &mut f);
    let demo = session.stop_recording().unwrap();
    let angles: Vec<f64> = demo
        .quat_wxyz
        .iter()
        .map(|q| angle_deg(*q, &want))
        .collect();
    let rec_rms = (angles.iter().map(|a| a * a).sum::<f64>() / angles.len() as f64).sqrt();
    let rec_max = angles.iter().copied().fold(0.0, f64::max);
    let tilt_of_down = angle_deg(
        demo.quat_wxyz[0],
        &rtlplan_robot::controller::tool_down_orientation(),
    );
    // Dragged: the position still follows the hand.
    let extent = (0..3)
        .map(|k| {
            let v = demo.pos_m.iter().map(|p| p[k]);
            v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(extent > 1.5 * R_M, "the hand dragged the TCP ({extent} m)");

    let learned = learn_from_recordings(
        "tilted",
        &[demo],
        None,
        &Budget::unlimited(),
        &mut |_, _| {},
    )
    .unwrap();
    let motion = learned.motion.clone();
    let path_max = (0..100)
        .map(|k| {
            angle_deg(
                rtlplan_motion::orientation::wxyz(
                    &motion.orientation_at(k as f64 / 100.0).unwrap(),
                ),
                &want,
            )
        })
        .fold(0.0, f64::max);
    let bound = bind_learned(&model, "w_right", learned.motion.clone()).unwrap();
    // Leaving teach mode, the next behaviour's orientation is reached from the held tilt along
    // the mixing ramp: no jump of the commanded orientation.
    session.frame(&mut f);
    let mut last = f.tcp_quat_desired;
    let mut step_max = 0.0f64;
    session.set_teach_mode(false);
    for _ in 0..1500 {
        session.step();
        session.frame(&mut f);
        let q = rtlplan_motion::orientation::quat_from_wxyz(&f.tcp_quat_desired).unwrap();
        step_max = step_max.max(angle_deg(last, &q));
        last = f.tcp_quat_desired;
    }
    let back = angle_deg(
        f.tcp_quat_desired,
        &rtlplan_robot::controller::tool_down_orientation(),
    );
    eprintln!(
        "leaving teach mode: the commanded orientation turns by at most {step_max:.3}° per tick, \
         {back:.2}° from tool down after 1.5 s"
    );
    assert!(
        step_max < 1.0,
        "the commanded orientation jumped {step_max}°"
    );
    assert!(
        back < 0.5,
        "the shipped motion's tool down after the mix ({back}°)"
    );
    let mut run = Session::with_model(bound, 1).unwrap();
    let (mut cmd_max, mut sq, mut run_max, mut n) = (0.0f64, 0.0, 0.0f64, 0);
    for k in 0..12_000 {
        run.step();
        if k >= 8000 && k % 10 == 0 {
            run.frame(&mut f);
            cmd_max = cmd_max.max(angle_deg(f.tcp_quat_desired, &want));
            let e = angle_deg(f.tcp_quat, &want);
            sq += e * e;
            run_max = run_max.max(e);
            n += 1;
        }
    }
    let run_rms = (sq / n as f64).sqrt();
    eprintln!(
        "tool tilt {tilt:?}° (a {tilt_of_down:.1}° turn from tool down): recorded RMS {rec_rms:.2}° \
         max {rec_max:.2}° off it; learned path max {path_max:.2}°; the bound motion commands \
         max {cmd_max:.2}° off it, the tool holds RMS {run_rms:.2}° max {run_max:.2}°"
    );
    assert!(
        tilt_of_down > 15.0,
        "the recording is tilted ({tilt_of_down}°)"
    );
    // (the orientation DS holds the tool within a few degrees under the hand's pushes, as it
    // tracks a learned orientation in closed loop: learned_orientation.rs)
    assert!(rec_rms < 4.0 && rec_max < 6.0, "{rec_rms}° / {rec_max}°");
    assert!(path_max < 6.0, "{path_max}°");
    assert!(cmd_max < 6.0, "{cmd_max}°");
    assert!(run_rms < 4.0 && run_max < 6.0, "{run_rms}° / {run_max}°");
}
