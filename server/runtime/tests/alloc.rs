//! `Session::step`, `Session::frame` and `Session::take_frame` allocate nothing in steady
//! state (no switch, no replan) and in teach mode (pushes every tick, recording): this
//! thread's allocations (allocation-counter) counted over 5 000 ticks each.

use rtlplan_runtime::{EventKind, Frame, Scenario, Session};

fn wiping_session() -> Session {
    let s = Scenario::shipped("whiteboard").unwrap();
    let mut session = Session::new(&s, 3).unwrap();
    // Start-up: first plan, first switch, mixing.
    for _ in 0..3000 {
        session.step();
        while session.poll_notification().is_some() {}
    }
    session
}

#[test]
fn steady_state_ticks_do_not_allocate() {
    let mut session = wiping_session();
    let mut frame = Frame::default();
    let info = allocation_counter::measure(|| {
        for i in 0..5000 {
            session.step();
            if i % 33 == 0 {
                session.take_frame(&mut frame);
            } else {
                session.frame(&mut frame);
            }
        }
    });
    assert_eq!(
        info.count_total, 0,
        "{} allocations in 5000 steady-state ticks",
        info.count_total
    );
    assert!(frame.sim_time_s > 7.9 && frame.behaviour >= 0);
}

#[test]
fn teach_mode_ticks_do_not_allocate() {
    let mut session = wiping_session();
    let mut frame = Frame::default();
    // Entering teach mode switches the behaviour off (a notification) and starting a
    // recording reserves its buffer: both before the measured ticks.
    session.set_teach_mode(true);
    session.start_recording().unwrap();
    while session.poll_notification().is_some() {}
    let info = allocation_counter::measure(|| {
        for i in 0..5000 {
            session
                .apply(EventKind::Push {
                    force_n: [5.0 * (i as f64 * 1e-3).sin(), 5.0, 0.0],
                    duration_s: 0.002,
                })
                .unwrap();
            session.step();
            session.take_frame(&mut frame);
        }
        // Leaving teach mode and the first ticks after it (planner resumes, mixing).
        session.set_teach_mode(false);
    });
    assert_eq!(
        info.count_total, 0,
        "{} allocations in 5000 teach-mode ticks",
        info.count_total
    );
    assert_eq!(session.teach_state().samples, 500);
    assert!(frame.external_force_n[1] == 5.0);
}
