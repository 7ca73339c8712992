//! Issue 12, the live adversary: for unrealizable specifications whose counter-strategy needs
//! feedback (`open_loop` false: the σ_u word alone does not defeat every robot, the
//! environment must answer the robot's moves), the session with the adversary block on
//! (`Timeline::adversary`, what `counter_timeline` exports for them) ends `violated` by the
//! independent verifier (the LTL oracle on the run's letters), although the session's planner
//! is Moore-ordered and reads measured σ_c rather than the game's Mealy move. For comparison
//! the runs print how the same sessions end without the adversary and under the replayed
//! (open-loop) play against the planner's model.

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::{TranslateOptions, translate};
use rtlplan_planner::{PlannerModel, SolveOptions, Verdict as Realizability, counter_play, solve};
use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::counter::counter_timeline;
use rtlplan_runtime::event::EventKind;
use rtlplan_runtime::notify::Notification;
use rtlplan_runtime::{CompiledScenario, Scenario, Timeline, Verdict};

mod support;
use support::{random_spec, scenario_toml};

fn opts(duration_s: f64) -> RunOptions {
    RunOptions {
        duration_s,
        seed: 1,
        record_trace: false,
        keep_notifications: false,
    }
}

#[test]
fn the_live_adversary_defeats_the_session_on_feedback_counter_strategies() {
    let unc = ["u0", "u1", "u2"];
    let ctrl = ["c0", "c1", "c2"];
    let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
    let (mut tested, mut control_violated) = (0, 0);
    for seed in 0..1500u64 {
        if tested == 8 {
            break;
        }
        // The planner census's draw (planner/tests/synthesis.rs, open-loop test).
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (f, nu, nc) = random_spec(&mut rng, &unc, &ctrl, 4);
        let topts = TranslateOptions {
            aps: Some(aps.clone()),
            ..TranslateOptions::default()
        };
        let m = PlannerModel::new(translate(&f, &topts).unwrap(), &unc, &ctrl).unwrap();
        let syn = solve(&m, None, &SolveOptions::default());
        if syn.verdict != Realizability::Unrealizable
            || counter_play(&m, &syn).is_none_or(|p| p.open_loop)
        {
            continue;
        }
        let src = scenario_toml(&f.to_string(), &[], &unc[..nu], &ctrl[..nc]);
        let sc = Scenario::parse(&src, "adversary.toml", Path::new("."))
            .unwrap_or_else(|e| panic!("seed {seed}: {f}: {e}"));
        let model = CompiledScenario::new(&sc).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert_eq!(model.guarantees.verdict, Realizability::Unrealizable, "{f}");
        let ct = counter_timeline(&sc, &model.guarantees, 4.0).expect("a counter-strategy");
        if ct.open_loop {
            continue; // the scenario's compilation found an open-loop play after all
        }
        assert!(
            ct.live && ct.timeline.adversary,
            "seed {seed}: {f}: {:?}",
            ct.notes
        );
        assert!(ct.timeline.events.is_empty());
        let back = Timeline::parse(&ct.to_toml(&sc), "counter.toml", &sc).unwrap();
        assert_eq!(back, ct.timeline, "the file round-trips");
        let out = run(&model, &ct.timeline, &opts(4.0)).unwrap();
        let s = &out.summary;
        assert_eq!(
            s.verdict,
            Verdict::Violated,
            "seed {seed}: {f}: {:?}; {}",
            s.reasons,
            ct.story
        );
        assert!(!s.ltl_holds, "seed {seed}: {f}: {:?}", s.reasons);
        assert!(
            out.stats.events > 0,
            "seed {seed}: the adversary set nothing"
        );
        // For comparison: no events at all, and the play replayed open loop.
        let quiet = run(&model, &Timeline::default(), &opts(4.0)).unwrap();
        control_violated += (quiet.summary.verdict == Verdict::Violated) as usize;
        tested += 1;
        eprintln!(
            "seed {seed}: {f}: live adversary {:?} ({} events); without events {:?}",
            s.verdict, out.stats.events, quiet.summary.verdict
        );
    }
    eprintln!(
        "feedback counter-strategies played live: {tested} violated of {tested}; without the adversary {control_violated} violated"
    );
    assert!(tested >= 5, "too few feedback counter-strategies: {tested}");
    // The sessions a slow (eventless) environment does not already defeat: the adversary's
    // doing.
    assert!(
        tested - control_violated >= 2,
        "{control_violated} of {tested} violated without the adversary"
    );
}

/// A world model's immediate direction: on the mannequin, `back` (the gesture model) can be
/// raised at once by a gesture event, and only the robot's wiping clears it. With the formula
/// `G(back -> !w_back) & G F w_back` the environment wins by raising `back` and keeping it:
/// the adversary does it with a `gesture` event, and the session ends violated (or in the
/// deadlock the environment forced). The shipped
/// mannequin spec itself is realizable (no adversary plays).
#[test]
fn the_adversary_raises_a_gesture_the_world_model_keeps() {
    let mut s = Scenario::shipped("mannequin").unwrap();
    let text = "G(back -> !w_back) & G F w_back";
    s.formula_text = text.to_string();
    s.formula = rtlplan_logic::parse(text).unwrap();
    s.formula_at = (0, 1, 1);
    let model = CompiledScenario::new(&s).unwrap();
    assert_eq!(model.guarantees.verdict, Realizability::Unrealizable);
    let adversary = Timeline::new(Vec::new()).with_adversary();
    let out = run(&model, &adversary, &opts(6.0)).unwrap();
    // With `back` kept true there is no accepting plan left: the planner reports the
    // deadlock the environment forced, and the LTL oracle finds the word violating.
    assert!(
        matches!(out.summary.verdict, Verdict::Violated | Verdict::Deadlock),
        "{:?}",
        out.summary.reasons
    );
    assert!(!out.summary.ltl_holds, "{:?}", out.summary.reasons);
    assert!(out.stats.events > 0, "the adversary raised no gesture");
    // Without it, nobody gestures: w_back recurs and the run is satisfied.
    let quiet = run(&model, &Timeline::default(), &opts(6.0)).unwrap();
    assert_eq!(
        quiet.summary.verdict,
        Verdict::Satisfied,
        "{:?}",
        quiet.summary.reasons
    );
}

/// A random environment assumption over `unc`: `G F l` or `F G l`, `l` a literal.
fn random_assumption(rng: &mut ChaCha8Rng, unc: &[&str]) -> String {
    let u = unc[rng.random_range(0..unc.len())];
    let lit = if rng.random_bool(0.5) {
        u.to_string()
    } else {
        format!("!{u}")
    };
    if rng.random_bool(0.5) {
        format!("G F {lit}")
    } else {
        format!("F G {lit}")
    }
}

/// Issue 12: counter-strategies from the environment's counting game (bounded synthesis,
/// `Method::BoundedEnv`: specifications under liveness assumptions, whose automata are not
/// deterministic on the game's letters) through the runtime: the adversary block tracks the
/// counting functions from the letters the session produces and plays their σ_u, and the
/// session ends with the specification violated (the environment's counting game forces
/// `A ∧ ¬G` on every play it wins, so the assumptions are its own to keep). For comparison
/// the runs print how the same sessions end without the adversary.
#[test]
fn counting_game_adversaries_defeat_the_session() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1", "c2"];
    let (mut tested, mut control_violated) = (0, 0);
    for seed in 0..3000u64 {
        if tested == 6 {
            break;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (g, nu, nc) = random_spec(&mut rng, &unc, &ctrl, 3);
        let a = random_assumption(&mut rng, &unc[..nu]);
        let src = scenario_toml(&g.to_string(), &[&a], &unc[..nu], &ctrl[..nc]);
        let sc = Scenario::parse(&src, "adversary.toml", Path::new("."))
            .unwrap_or_else(|e| panic!("seed {seed}: {g}: {e}"));
        let Ok(model) = CompiledScenario::new(&sc) else {
            continue;
        };
        if !matches!(
            model.guarantees.method,
            rtlplan_planner::Method::BoundedEnv { .. }
        ) {
            continue;
        }
        assert_eq!(model.guarantees.verdict, Realizability::Unrealizable);
        assert!(
            model.guarantees.adversary.is_some(),
            "seed {seed}: a counting game's adversary"
        );
        let out = run(
            &model,
            &Timeline::new(Vec::new()).with_adversary(),
            &opts(4.0),
        )
        .unwrap();
        let s = &out.summary;
        assert!(
            matches!(s.verdict, Verdict::Violated | Verdict::Deadlock),
            "seed {seed}: ({a}) -> {g}: {:?} {:?}",
            s.verdict,
            s.reasons
        );
        assert!(!s.ltl_holds, "seed {seed}: ({a}) -> {g}: {:?}", s.reasons);
        let quiet = run(&model, &Timeline::default(), &opts(4.0)).unwrap();
        control_violated += (quiet.summary.verdict != Verdict::Satisfied) as usize;
        tested += 1;
        eprintln!(
            "seed {seed}: assume {a}: {g}: {:?}; live adversary {:?} ({} events); without it {:?}",
            model.guarantees.method, s.verdict, out.stats.events, quiet.summary.verdict
        );
    }
    eprintln!(
        "counting-game counter-strategies played live: {tested} defeated of {tested}; without the adversary {control_violated} not satisfied"
    );
    assert!(
        tested >= 4,
        "too few counting-game counter-strategies: {tested}"
    );
    assert!(
        tested - control_violated >= 1,
        "{control_violated} of {tested} fail without the adversary too: none shows the adversary's doing"
    );
}

/// Index of uncontrollable `name` in the scenario (its σ_u bit in frames and traces).
fn bit_of(s: &Scenario, name: &str) -> u64 {
    1 << s
        .uncontrollable
        .iter()
        .position(|u| u.name == name)
        .unwrap_or_else(|| panic!("no uncontrollable {name}"))
}

/// Seconds of a trace during which the σ_u bit `bit` is set.
fn seconds_set(out: &rtlplan_runtime::batch::RunOutput, bit: u64) -> f64 {
    let rows = &out.trace.as_ref().expect("a trace").rows;
    rows.windows(2)
        .filter(|w| w[0].sigma_u & bit != 0)
        .map(|w| w[1].t_s - w[0].t_s)
        .sum()
}

fn events_of(out: &rtlplan_runtime::batch::RunOutput, kind: EventKind) -> Vec<f64> {
    out.notifications
        .iter()
        .filter_map(|n| match n {
            Notification::Event { t_s, event } if *event == kind => Some(*t_s),
            _ => None,
        })
        .collect()
}

/// The stain camera's immediate direction: on the whiteboard with
/// `G(!stain -> !w_stain) & G F w_stain` the environment wins by keeping the board clean. A
/// stain placed by the timeline is reported after the camera's latency; the adversary then
/// clears it at once (`clear_stain`), so the stain is seen for about a planner tick, where
/// without the adversary it stays until the robot has wiped it.
#[test]
fn the_adversary_clears_a_reported_stain() {
    let mut s = Scenario::shipped("whiteboard").unwrap();
    let text = "G(!stain -> !w_stain) & G F w_stain";
    s.formula_text = text.to_string();
    s.formula = rtlplan_logic::parse(text).unwrap();
    s.formula_at = (0, 1, 1);
    let model = CompiledScenario::new(&s).unwrap();
    assert_eq!(model.guarantees.verdict, Realizability::Unrealizable);
    let stain = vec![rtlplan_runtime::timeline::TimedEvent {
        at_s: 0.5,
        event: EventKind::PlaceStain {
            center_m: [0.45, -0.25],
            size_m: [0.10, 0.12],
        },
    }];
    let o = RunOptions {
        record_trace: true,
        keep_notifications: true,
        ..opts(6.0)
    };
    let out = run(&model, &Timeline::new(stain.clone()).with_adversary(), &o).unwrap();
    let quiet = run(&model, &Timeline::new(stain), &o).unwrap();
    let bit = bit_of(&s, "stain");
    let (with, without) = (seconds_set(&out, bit), seconds_set(&quiet, bit));
    let cleared = events_of(&out, EventKind::ClearStain);
    eprintln!(
        "stain seen {with:.3} s with the adversary (clear_stain at {cleared:?}), {without:.3} s without; verdicts {:?} / {:?}",
        out.summary.verdict, quiet.summary.verdict
    );
    assert!(!cleared.is_empty(), "the adversary never cleared the stain");
    assert!(
        cleared.iter().all(|&t| t > 0.5),
        "cleared before it was placed: {cleared:?}"
    );
    assert!(events_of(&quiet, EventKind::ClearStain).is_empty());
    assert!(with < 0.1, "the stain stayed {with} s with the adversary");
    assert!(
        without > with + 0.2,
        "without the adversary: {without} s, with: {with} s"
    );
    assert!(!out.summary.ltl_holds, "{:?}", out.summary.reasons);
}

/// The towel's immediate direction: on the mannequin with `G(!wet -> !w_leg) & G F w_leg`
/// the environment wins by keeping the towel dry. The adversary dries it at once
/// (`towel_dries`) whenever it is wet, so the leg is never wiped for long; without the
/// adversary the towel stays wet (it dries every 30 s) and the run is satisfied.
#[test]
fn the_adversary_dries_the_towel() {
    let mut s = Scenario::shipped("mannequin").unwrap();
    let text = "G(!wet -> !w_leg) & G F w_leg";
    s.formula_text = text.to_string();
    s.formula = rtlplan_logic::parse(text).unwrap();
    s.formula_at = (0, 1, 1);
    let model = CompiledScenario::new(&s).unwrap();
    assert_eq!(model.guarantees.verdict, Realizability::Unrealizable);
    let o = RunOptions {
        record_trace: true,
        keep_notifications: true,
        ..opts(6.0)
    };
    let out = run(&model, &Timeline::new(Vec::new()).with_adversary(), &o).unwrap();
    let quiet = run(&model, &Timeline::default(), &o).unwrap();
    let bit = bit_of(&s, "wet");
    let dried = events_of(&out, EventKind::TowelDries);
    eprintln!(
        "towel wet {:.3} s with the adversary ({} towel_dries, first at {:?}), {:.3} s without; verdicts {:?} / {:?}",
        seconds_set(&out, bit),
        dried.len(),
        dried.first(),
        seconds_set(&quiet, bit),
        out.summary.verdict,
        quiet.summary.verdict
    );
    assert!(!dried.is_empty(), "the adversary never dried the towel");
    assert!(events_of(&quiet, EventKind::TowelDries).is_empty());
    assert!(seconds_set(&out, bit) < 0.5 * seconds_set(&quiet, bit));
    assert!(!out.summary.ltl_holds, "{:?}", out.summary.reasons);
    assert_eq!(
        quiet.summary.verdict,
        Verdict::Satisfied,
        "{:?}",
        quiet.summary.reasons
    );
}
