//! Live commands a session refuses with the reason instead of ignoring them: a stain the robot
//! cannot wipe (off the board, or partly beyond its reach with the tool down) and a stain on a
//! scenario without a board is accepted and ignored.

use rtlplan_runtime::{EventKind, Scenario, Session};

fn stain(center_m: [f64; 2], size_m: [f64; 2]) -> EventKind {
    EventKind::PlaceStain { center_m, size_m }
}

#[test]
fn an_unwipeable_stain_is_refused_with_the_reason_and_a_reachable_one_is_detected() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let mut session = Session::new(&s, 1).unwrap();
    // The board's far corner: on the board, beyond the arm with the tool pointing down.
    let err = session
        .apply(stain([0.68, -0.46], [0.06, 0.06]))
        .expect_err("a corner stain must be refused")
        .to_string();
    assert!(err.contains("reach"), "reason names the reach: {err}");
    let err = session
        .apply(stain([3.0, 0.0], [0.06, 0.06]))
        .expect_err("a stain off the board must be refused")
        .to_string();
    assert!(!err.is_empty());
    // Nothing was placed by the refused commands.
    let mut f = rtlplan_runtime::Frame::default();
    for _ in 0..500 {
        session.step();
    }
    session.frame(&mut f);
    assert!(!f.stain_present, "refused stains left a stain");
    // A stain in front of the robot is accepted and, after the camera latency, detected.
    session.apply(stain([0.475, 0.1], [0.06, 0.06])).unwrap();
    for _ in 0..1500 {
        session.step();
    }
    session.frame(&mut f);
    assert!(f.stain_present && f.stain_detected, "{f:?}");
}

#[test]
fn a_stain_without_a_board_is_accepted_and_ignored() {
    let s = Scenario::shipped("cooking").unwrap();
    let mut session = Session::new(&s, 1).unwrap();
    session.apply(stain([0.5, 0.0], [0.06, 0.06])).unwrap();
    session.step();
    let mut f = rtlplan_runtime::Frame::default();
    session.frame(&mut f);
    assert!(!f.stain_present);
}
