//! A new specification for the same world (`Session::switch_model`, the live spec edit):
//! the robot, its object, the stains and the clock carry on; the new automaton starts from
//! its initial state on the current σ_u; the motion mixes in from the last command; the
//! switch itself allocates nothing; another world is refused.

use std::sync::Arc;

use rtlplan_runtime::session::Switch;
use rtlplan_runtime::{CompiledScenario, EventKind, Frame, Scenario, Session};

/// The whiteboard with the sides swapped: `left` asks for `w_right` and vice versa.
const SWAPPED: &str = "G(!(w_left & w_right) & !(w_left & s_p) & !(w_left & w_stain) & !(w_left & e_p) \
  & !(w_right & s_p) & !(w_right & w_stain) & !(w_right & e_p) \
  & !(s_p & w_stain) & !(s_p & e_p) & !(w_stain & e_p)) \
  & G(eraser & left & !stain -> F w_right) & G(eraser & right & !stain -> F w_left) \
  & G(eraser & stain -> F w_stain) & (!w_stain W s_p) \
  & G(w_stain -> (w_stain W (!w_stain & (!w_stain W s_p)))) & G(!eraser -> F e_p)";

fn edited(s: &Scenario, formula: &str) -> Arc<CompiledScenario> {
    let mut s = s.clone();
    s.formula = rtlplan_logic::parse(formula).unwrap();
    s.formula_text = formula.to_string();
    CompiledScenario::new(&s).unwrap()
}

fn run(session: &mut Session, ticks: u32) {
    for _ in 0..ticks {
        session.step();
        while session.poll_notification().is_some() {}
    }
}

/// A 6 cm stain in the robot's reach on the board.
fn place_stain(session: &mut Session) {
    session
        .apply(EventKind::PlaceStain {
            center_m: [0.45, -0.25],
            size_m: [0.06, 0.06],
        })
        .unwrap();
}

#[test]
fn an_edited_spec_keeps_the_world_and_restarts_the_automaton() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let mut session = Session::new(&s, 5).unwrap();
    run(&mut session, 3000);
    place_stain(&mut session);
    run(&mut session, 300);
    let mut before = Frame::default();
    session.frame(&mut before);
    assert!(before.stain_present, "the stain is there before the edit");
    let w_right = s.controllable_id("w_right").unwrap();
    let w_left = s.controllable_id("w_left").unwrap();
    assert_eq!(
        before.behaviour,
        i32::from(w_right),
        "right is set at start"
    );
    let start = Session::new(&s, 5).unwrap();
    let mut at_start = Frame::default();
    start.frame(&mut at_start);
    assert!(
        (0..3).any(|i| (before.tcp_pos_m[i] - at_start.tcp_pos_m[i]).abs() > 0.01),
        "the robot moved away from its start pose"
    );

    // The stain is detected now, so the edit keeps a stain in the world, σ_u and all.
    run(&mut session, 1200);
    session.frame(&mut before);
    assert!(before.stain_detected, "the camera sees the stain");
    let model = edited(&s, SWAPPED);
    let initial = model.automaton.initial;
    let mut switch = session.prepare_switch(model.clone()).unwrap();
    let info = allocation_counter::measure(|| session.switch_model(&mut switch));
    assert_eq!(info.count_total, 0, "the switch allocated");
    assert!(Arc::ptr_eq(session.model(), &model));
    assert!(
        !Arc::ptr_eq(switch.model(), &model),
        "the switch holds what it replaced"
    );
    let mut after = Frame::default();
    session.frame(&mut after);
    assert_eq!(after.tick, before.tick, "the clock carries on");
    assert_eq!(after.q_rad, before.q_rad, "the robot is where it was");
    assert_eq!(after.tcp_pos_m, before.tcp_pos_m);
    assert_eq!(after.object_pos_m, before.object_pos_m);
    assert_eq!(after.object_state, before.object_state);
    assert_eq!(
        (
            after.stain_present,
            after.stain_detected,
            after.stain_box_m,
            after.stain_covered
        ),
        (
            before.stain_present,
            before.stain_detected,
            before.stain_box_m,
            before.stain_covered
        ),
        "the stain is kept"
    );
    assert_eq!(after.sigma_u, before.sigma_u, "σ_u is the world's");
    assert_eq!(
        after.automaton_state, initial,
        "the new automaton starts at s_0"
    );
    assert_eq!(after.behaviour, -1, "the executed behaviour stopped");
    assert!(session.letters().is_empty(), "a new record");

    // The first tick runs the new planner on the current σ_u and mixes in from the last
    // command: the reference velocity is continuous.
    session.step();
    let mut next = Frame::default();
    session.frame(&mut next);
    assert_eq!(
        session.letters().len(),
        1,
        "the planner ran on the first tick"
    );
    assert!(next.behaviour >= 0, "a behaviour runs at once");
    let jump: f64 = (0..3)
        .map(|i| (next.xdot_ref_mps[i] - before.xdot_ref_mps[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(jump < 0.02, "ẋ_ref jumped by {jump} m/s across the switch");
    assert!(next.mixing_beta < 0.05, "mixing from the last command");

    // Clear the stain: with `right` set the swapped spec now wipes the left half.
    session.apply(EventKind::ClearStain).unwrap();
    run(&mut session, 15_000);
    session.frame(&mut next);
    assert_eq!(
        next.behaviour,
        i32::from(w_left),
        "the new spec runs: {next:?}"
    );
    assert!(next.sim_time_s > before.sim_time_s + 15.0);
}

#[test]
fn another_world_is_refused_and_teach_mode_carries_over() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let mut session = Session::new(&s, 1).unwrap();
    run(&mut session, 500);
    let mannequin = CompiledScenario::new(&Scenario::shipped("mannequin").unwrap()).unwrap();
    let err = session.prepare_switch(mannequin).err().unwrap();
    assert!(err.to_string().contains("another scene"), "{err}");
    assert!(Switch::new(session.model(), session.model().clone()).is_ok());

    session.set_teach_mode(true);
    run(&mut session, 10);
    let mut switch = session.prepare_switch(edited(&s, SWAPPED)).unwrap();
    session.switch_model(&mut switch);
    run(&mut session, 100);
    assert!(session.teach_state().teach_mode);
    let mut f = Frame::default();
    session.frame(&mut f);
    assert_eq!(f.behaviour, -1, "the planner stays paused while teaching");
    assert!(session.letters().is_empty());
    session.set_teach_mode(false);
    run(&mut session, 10);
    session.frame(&mut f);
    assert!(f.behaviour >= 0, "resumed: {f:?}");
}

/// Other uncontrollable propositions over the same world (a scenario with the same scene
/// declaring one more): the stain, the robot and the user's choices (by name) carry over,
/// and σ_u is read in the new bit layout.
#[test]
fn other_propositions_over_the_same_world_keep_its_state() {
    use rtlplan_runtime::scenario::{Source, Uncontrollable};
    let s = Scenario::shipped("whiteboard").unwrap();
    let id = |s: &Scenario, n: &str| s.uncontrollable.iter().position(|u| u.name == n).unwrap();
    let mut session = Session::new(&s, 2).unwrap();
    run(&mut session, 2000);
    session
        .apply(EventKind::Set {
            prop: id(&s, "left") as u16,
            value: true,
        })
        .unwrap();
    session
        .apply(EventKind::PlaceStain {
            center_m: [0.45, -0.25],
            size_m: [0.06, 0.06],
        })
        .unwrap();
    run(&mut session, 1500);
    let mut before = Frame::default();
    session.frame(&mut before);
    assert!(before.stain_detected);

    let mut t = s.clone();
    t.uncontrollable.insert(
        0,
        Uncontrollable {
            name: "pause".into(),
            source: Source::User,
            initial: true,
            group: None,
        },
    );
    let model = CompiledScenario::new(&t).unwrap();
    let mut switch = session.prepare_switch(model).unwrap();
    let info = allocation_counter::measure(|| session.switch_model(&mut switch));
    assert_eq!(info.count_total, 0, "the switch allocated");
    let mut after = Frame::default();
    session.frame(&mut after);
    assert_eq!(
        (
            after.tick,
            after.q_rad,
            after.stain_box_m,
            after.stain_present
        ),
        (
            before.tick,
            before.q_rad,
            before.stain_box_m,
            before.stain_present
        )
    );
    run(&mut session, 2);
    session.frame(&mut after);
    let bit = |n: &str| after.sigma_u >> id(&t, n) & 1 == 1;
    assert!(bit("left") && !bit("right"), "the user's side, by name");
    assert!(bit("stain"), "the camera still sees the stain");
    assert!(bit("eraser"), "the eraser is still held");
    assert!(
        bit("pause"),
        "a new proposition starts at its initial value"
    );
}

/// A load with another seed keeps the world too: the clock, the robot and the stain carry on
/// and the environment draws from the new seed's stream from the switch on (two sessions
/// switched with the same seed see the same noisy stain, with another seed another one); a
/// teach bind's switch leaves teach mode and the planner resumes.
#[test]
fn another_seed_keeps_the_world_and_a_bind_leaves_teach_mode() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let detected = |seed: u64| {
        let mut session = Session::new(&s, 1).unwrap();
        run(&mut session, 1500);
        let mut before = Frame::default();
        session.frame(&mut before);
        let switch = session
            .prepare_switch(edited(&s, SWAPPED))
            .unwrap()
            .with_seed(seed);
        let mut switch = switch;
        let info = allocation_counter::measure(|| session.switch_model(&mut switch));
        assert_eq!(info.count_total, 0, "the switch allocated");
        assert_eq!(session.seed(), seed);
        let mut after = Frame::default();
        session.frame(&mut after);
        assert_eq!(
            (after.tick, after.q_rad),
            (before.tick, before.q_rad),
            "the world carries on"
        );
        place_stain(&mut session);
        run(&mut session, 1500);
        session.frame(&mut after);
        assert!(after.stain_detected, "the camera sees the stain");
        after.stain_box_m
    };
    let (a, a2, b) = (detected(7), detected(7), detected(8));
    assert_eq!(a, a2, "the same seed, the same camera noise");
    assert_ne!(a, b, "another seed, another draw of the camera noise");

    let mut session = Session::new(&s, 1).unwrap();
    run(&mut session, 500);
    session.set_teach_mode(true);
    run(&mut session, 10);
    let mut f = Frame::default();
    session.frame(&mut f);
    let tick = f.tick;
    let mut switch = session
        .prepare_switch(edited(&s, SWAPPED))
        .unwrap()
        .leaving_teach_mode();
    session.switch_model(&mut switch);
    assert!(!session.teach_state().teach_mode, "a bind ends teach mode");
    run(&mut session, 10);
    session.frame(&mut f);
    assert!(f.behaviour >= 0, "the planner resumed: {f:?}");
    assert_eq!(f.tick, tick + 10, "the clock carried on");
}
