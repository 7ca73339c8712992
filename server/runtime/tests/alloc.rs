//! `Session::step`, `Session::frame` and `Session::take_frame` allocate nothing in steady state (no switch, no
//! replan): counted with a global allocator over 5 000 ticks of wiping.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use rtlplan_runtime::{Frame, Scenario, Session};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steady_state_ticks_do_not_allocate() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let mut session = Session::new(&s, 3).unwrap();
    // Start-up: first plan, first switch, mixing.
    for _ in 0..3000 {
        session.step();
        while session.poll_notification().is_some() {}
    }
    let mut frame = Frame::default();
    let before = ALLOCS.load(Ordering::Relaxed);
    for i in 0..5000 {
        session.step();
        if i % 33 == 0 {
            session.take_frame(&mut frame);
        } else {
            session.frame(&mut frame);
        }
    }
    let after = ALLOCS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "allocations in 5000 steady-state ticks");
    assert!(frame.sim_time_s > 7.9 && frame.behaviour >= 0);

    // Teach mode: pushes every tick and a recording (its buffer is reserved at the start).
    // Kept in this one test: the counter is global to the process.
    session.set_teach_mode(true);
    session.start_recording().unwrap();
    let before = ALLOCS.load(Ordering::Relaxed);
    for i in 0..5000 {
        session
            .apply(rtlplan_runtime::EventKind::Push {
                force_n: [5.0 * (i as f64 * 1e-3).sin(), 5.0, 0.0],
                duration_s: 0.002,
            })
            .unwrap();
        session.step();
        session.take_frame(&mut frame);
    }
    let after = ALLOCS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "allocations in 5000 teach-mode ticks");
    assert_eq!(session.teach_state().samples, 500);
}
