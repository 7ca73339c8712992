//! The shipped scenarios load, pass the RTL check and Assumption 1, and run.

use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::{CompiledScenario, Scenario, Timeline};

#[test]
fn shipped_scenarios_compile_without_assumption1_violations() {
    for name in ["whiteboard", "mannequin", "cooking"] {
        let s = Scenario::shipped(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let t0 = std::time::Instant::now();
        let m = CompiledScenario::new(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        eprintln!(
            "{name}: {} states, {} edges, compiled in {:.2} s; analysis {:?}",
            m.automaton.num_states(),
            m.automaton.num_edges(),
            t0.elapsed().as_secs_f64(),
            (
                m.analysis.assumption1,
                m.analysis.pairs_plan,
                m.analysis.pairs_deadlock,
                &m.analysis.never_chosen,
                &m.analysis.unused_propositions
            )
        );
        assert!(
            m.analysis.assumption1,
            "{name}: {:?}",
            m.analysis.violations.first()
        );
        assert!(!m.analysis.unsatisfiable);
        assert!(
            m.analysis.never_chosen.is_empty(),
            "{name}: never chosen {:?}",
            m.analysis.never_chosen
        );
        let out = run(
            &m,
            &Timeline::default(),
            &RunOptions {
                duration_s: 5.0,
                seed: 1,
                record_trace: false,
                keep_notifications: false,
            },
        )
        .unwrap();
        eprintln!("{}", out.summary.to_json_line());
    }
}

#[test]
fn whiteboard_fig6_timeline_runs() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let m = CompiledScenario::new(&s).unwrap();
    let t = Timeline::load(
        &rtlplan_runtime::scenario::specs_dir().join("timelines/whiteboard_fig6.toml"),
        &s,
    )
    .unwrap();
    let out = run(
        &m,
        &t,
        &RunOptions {
            duration_s: 75.0,
            seed: 1,
            record_trace: false,
            keep_notifications: true,
        },
    )
    .unwrap();
    for n in &out.notifications {
        match n {
            rtlplan_runtime::Notification::BehaviourSwitched { .. }
            | rtlplan_runtime::Notification::Event { .. }
            | rtlplan_runtime::Notification::PropositionChanged { .. }
            | rtlplan_runtime::Notification::DeadlineMissed { .. } => eprintln!("{n:?}"),
            _ => {}
        }
    }
    eprintln!("{}", out.summary.to_json_line());
}
