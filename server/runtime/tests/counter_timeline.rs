//! Issue 12, closed loop through the runtime: an unrealizable scenario's counter-strategy,
//! exported as a timeline (`rtlplan_runtime::counter`), played by the very session a user
//! runs, ends `violated` by the independent verifier (the LTL oracle on the run's letters);
//! the same scenario under a timeline that does not play the counter-strategy is satisfied,
//! so the violation is the counter-strategy's doing; and the exported file round-trips
//! through the timeline parser `rtlplan run --events` uses.

use std::path::Path;

use rtlplan_planner::Verdict as Realizability;
use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::counter::counter_timeline;
use rtlplan_runtime::{CompiledScenario, EventKind, Scenario, Timeline, Verdict};

/// `w` is owed infinitely often, but forbidden on the tick after `h` changes: switching `h`
/// every planner tick defeats any robot. Under any constant σ_u there is an accepting plan
/// (Assumption 1 holds, the planner never reports a deadlock): only switching wins, which
/// a fixed timeline can do.
const SWITCHING: &str = include_str!("../../../specs/examples/switching.toml");

fn opts(duration_s: f64) -> RunOptions {
    RunOptions {
        duration_s,
        seed: 3,
        record_trace: false,
        keep_notifications: false,
    }
}

#[test]
fn the_counter_timeline_makes_the_session_violate_the_spec() {
    let sc = Scenario::parse(SWITCHING, "switching.toml", Path::new(".")).unwrap();
    let model = CompiledScenario::new(&sc).unwrap();
    assert_eq!(model.guarantees.verdict, Realizability::Unrealizable);
    // Assumption 1 holds: every (state, σ_u) pair has a plan, yet the spec is unrealizable.
    assert!(
        model.analysis.assumption1,
        "{:?}",
        model.analysis.violations
    );
    let ct = counter_timeline(&sc, &model.guarantees, 6.0).expect("a counter-strategy");
    assert!(ct.open_loop, "{}", ct.story);
    assert!(ct.playable, "{:?}", ct.notes);
    assert!(ct.cycle_ticks >= 2, "only switching wins: {}", ct.story);
    assert!(
        ct.timeline
            .events
            .iter()
            .all(|e| matches!(e.event, EventKind::Set { prop: 0, .. })),
        "{:?}",
        &ct.timeline.events[..4]
    );
    // The file `rtlplan check --counter-timeline` writes is what `rtlplan run --events` reads.
    let back = Timeline::parse(&ct.to_toml(&sc), "counter.toml", &sc).unwrap();
    assert_eq!(back, ct.timeline);

    let out = run(&model, &ct.timeline, &opts(6.0)).unwrap();
    let s = &out.summary;
    eprintln!(
        "counter-timeline run: {:?} {:?}, {} events, switches {}, letters {}",
        s.verdict,
        s.reasons,
        ct.timeline.events.len(),
        s.switches,
        s.letters
    );
    assert_eq!(s.verdict, Verdict::Violated, "{:?}", s.reasons);
    assert!(!s.ltl_holds, "{:?}", s.reasons);
    assert_eq!(s.deadlocks, 0, "{:?}", s.reasons);

    // Control: without the counter-strategy (h never switches) the same session is
    // satisfied, so the violation above is the counter-strategy's doing.
    let out = run(&model, &Timeline::default(), &opts(10.0)).unwrap();
    let s = &out.summary;
    assert_eq!(s.verdict, Verdict::Satisfied, "{:?}", s.reasons);
}
