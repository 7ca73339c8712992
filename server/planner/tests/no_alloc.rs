//! The per-tick calls (`step`, `choose`, `plan`) allocate nothing: counted on this thread
//! (allocation-counter) over closed-loop runs on the authors' automata, with σ_u
//! changing often (replans), deadlocks and violations included.

mod common;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_planner::PlannerState;

#[test]
fn ticks_allocate_nothing() {
    for file in ["mannequin.hoa", "two_DS.hoa", "cooking.hoa"] {
        let Some(m) = common::authors_model(file) else {
            return;
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let letters: Vec<(u64, u64)> = (0..20_000)
            .map(|_| {
                let u = m.env_valuation(rng.random_range(0..m.num_envs()));
                // Mostly the planner's choice is used below; sometimes a random σ_c.
                (u, rng.random::<u64>() & m.controllable_mask())
            })
            .collect();
        let mut st = PlannerState::new(&m);
        let mut statuses = std::collections::HashSet::new();
        let mut k = 0;
        let info = allocation_counter::measure(|| {
            for (i, &(u, random_c)) in letters.iter().enumerate() {
                // σ_u held for a while, then changed; σ_c from the planner 9 times in 10.
                if i % 7 == 0 {
                    k = i;
                }
                let u = if i % 50 < 40 { letters[k].0 } else { u };
                let b = st.choose(&m, u);
                let c = if i % 10 == 0 {
                    random_c
                } else {
                    m.behaviour_letter(b)
                };
                let out = st.step(&m, u, c);
                if statuses.len() < 4 && !statuses.contains(&out.status) {
                    // HashSet insertions allocate: the test's bookkeeping, not counted.
                    allocation_counter::opt_out(|| {
                        statuses.insert(out.status);
                    });
                }
                std::hint::black_box(st.plan().map(|p| p.prefix.len()));
            }
        });
        assert_eq!(
            info.count_total, 0,
            "{file}: {} allocations in 20000 ticks",
            info.count_total
        );
        assert!(
            statuses.len() >= 3,
            "{file}: statuses exercised {statuses:?}"
        );
    }
}

/// The same with a winning strategy attached (issue 12): random realizable
/// RTL specs, the guided planner's ticks allocate nothing either.
#[test]
fn guided_ticks_allocate_nothing() {
    use rtlplan_automaton::{TranslateOptions, translate};
    use rtlplan_planner::{PlannerModel, SolveOptions, StrategyTable, Verdict, solve};
    let unc = ["u0", "u1", "u2"];
    let ctrl = ["c0", "c1", "c2"];
    let mut tested = 0;
    for seed in 0..40u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let f = rtlplan_logic::random::rtl_spec(&mut rng, &unc, &ctrl, 3);
        let aut = translate(&f, &TranslateOptions::default()).unwrap();
        let Ok(mut m) = PlannerModel::new(aut, &unc, &ctrl) else {
            continue;
        };
        let syn = solve(&m, None, &SolveOptions::default());
        if syn.verdict != Verdict::Realizable {
            continue;
        }
        m.set_strategy(Some(StrategyTable::new(&m, &syn)));
        let mut st = PlannerState::new(&m);
        let letters: Vec<u64> = (0..5_000)
            .map(|_| m.env_valuation(rng.random_range(0..m.num_envs())))
            .collect();
        let mut guaranteed = 0usize;
        let info = allocation_counter::measure(|| {
            for (i, &u) in letters.iter().enumerate() {
                let u = if i % 9 < 5 { letters[i - i % 9] } else { u };
                let b = st.choose(&m, u);
                let out = st.step(&m, u, m.behaviour_letter(b));
                guaranteed += out.guaranteed as usize;
            }
        });
        assert_eq!(info.count_total, 0, "seed {seed}: {f}");
        assert_eq!(guaranteed, letters.len(), "seed {seed}: {f}");
        tested += 1;
    }
    assert!(tested >= 10, "only {tested} realizable specs");
}

/// The same with a bounded-synthesis strategy attached (issue 12: specs with
/// liveness assumptions, decided by the counting game on the negation): the
/// ticks allocate nothing, and in the Mealy loop every tick is guaranteed;
/// after a σ_c the strategy did not pick (several behaviours at once), the run
/// is outside guarantees, still without allocating.
#[test]
fn counting_ticks_allocate_nothing() {
    use rtlplan_automaton::{TranslateOptions, translate};
    use rtlplan_planner::{Method, PlannerModel, SolveOptions, guarantee};
    for (text, unc, ctrl) in [
        (
            "(G F !hot) -> (G(hot -> stir) & G F press)",
            &["hot"][..],
            &["stir", "press"][..],
        ),
        (
            "(G F (b & !a)) -> (G(a -> c) & G F d & G F e)",
            &["a", "b"][..],
            &["c", "d", "e"][..],
        ),
    ] {
        let f = rtlplan_logic::parse(text).unwrap();
        let aps: Vec<String> = unc.iter().chain(ctrl).map(|s| s.to_string()).collect();
        let opts = |det| TranslateOptions {
            aps: Some(aps.clone()),
            determinize: det,
            ..TranslateOptions::default()
        };
        let mut m = PlannerModel::new(translate(&f, &opts(true)).unwrap(), unc, ctrl).unwrap();
        let neg = || translate(&rtlplan_logic::Formula::not(f.clone()), &opts(false)).ok();
        let (g, _) = guarantee(&mut m, &neg, &SolveOptions::default());
        assert!(
            matches!(g.method, Method::BoundedRobot { .. }),
            "{text}: {g:?}"
        );
        assert!(m.counting_strategy().is_some(), "{text}");
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let letters: Vec<u64> = (0..5_000)
            .map(|_| m.env_valuation(rng.random_range(0..m.num_envs())))
            .collect();
        let mut st = PlannerState::new(&m);
        let (mut guaranteed, mut after) = (0usize, 0usize);
        let info = allocation_counter::measure(|| {
            for (i, &u) in letters.iter().enumerate() {
                let u = if i % 7 < 4 { letters[i - i % 7] } else { u };
                let b = st.choose(&m, u);
                let out = st.step(&m, u, m.behaviour_letter(b));
                guaranteed += out.guaranteed as usize;
            }
            // Two behaviours at once: not a move of the game.
            st.step(&m, letters[0], m.controllable_mask());
            for &u in &letters[..100] {
                let b = st.choose(&m, u);
                after += st.step(&m, u, m.behaviour_letter(b)).guaranteed as usize;
            }
        });
        assert_eq!(info.count_total, 0, "{text}");
        assert_eq!(guaranteed, letters.len(), "{text}");
        assert_eq!(after, 0, "{text}: guaranteed after leaving the strategy");
        assert!(!st.counting_guaranteed());
        st.reset(&m);
        assert!(st.counting_guaranteed());
    }
}

/// Measured mode (sessions: σ_c is the last command's measured proposition, issue 12's
/// measurement-lag game): ticks allocate nothing with an exact (parity) lag strategy and
/// with a counting one, every tick of a fair lagged loop is within guarantees, and a letter
/// outside the lag game (two behaviours at once) leaves it, still without allocating.
#[test]
fn measured_ticks_allocate_nothing() {
    use rtlplan_automaton::{TranslateOptions, translate};
    use rtlplan_planner::game::lag::LagMethod;
    use rtlplan_planner::{PlannedBehaviour, PlannerModel, SolveOptions, guarantee};
    for (text, unc, ctrl, counting) in [
        (
            "G(hot -> F(stir | !hot)) & G(!hot -> F(press | hot))",
            &["hot"][..],
            &["stir", "press"][..],
            false,
        ),
        (
            "(G F !hot) -> (G(hot -> F(stir | !hot)) & G F press)",
            &["hot"][..],
            &["stir", "press"][..],
            true,
        ),
    ] {
        let f = rtlplan_logic::parse(text).unwrap();
        let aps: Vec<String> = unc.iter().chain(ctrl).map(|s| s.to_string()).collect();
        let opts = |det| TranslateOptions {
            aps: Some(aps.clone()),
            determinize: det,
            ..TranslateOptions::default()
        };
        let mut m = PlannerModel::new(translate(&f, &opts(true)).unwrap(), unc, ctrl).unwrap();
        let neg = || translate(&rtlplan_logic::Formula::not(f.clone()), &opts(false)).ok();
        let (g, _) = guarantee(&mut m, &neg, &SolveOptions::default());
        assert_eq!(
            matches!(g.lag.method, LagMethod::Counting { .. }),
            counting,
            "{text}: {:?}",
            g.lag
        );
        assert!(m.lag_strategy().is_some(), "{text}");
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let letters: Vec<(u64, bool)> = (0..5_000)
            .map(|_| {
                let u = m.env_valuation(rng.random_range(0..m.num_envs()));
                (u, rng.random_bool(0.3))
            })
            .collect();
        let mut st = PlannerState::new(&m);
        st.set_measured(true);
        let (mut guaranteed, mut after) = (0usize, 0usize);
        let mut last = PlannedBehaviour::Idle;
        let info = allocation_counter::measure(|| {
            for (i, &(u, measured)) in letters.iter().enumerate() {
                let u = if i % 9 < 6 { letters[i - i % 9].0 } else { u };
                let c = if measured {
                    m.behaviour_letter(last)
                } else {
                    0
                };
                let out = st.step(&m, u, c);
                guaranteed += out.guaranteed as usize;
                last = out.behaviour;
            }
            st.step(&m, letters[0].0, m.controllable_mask());
            for &(u, _) in &letters[..50] {
                after += st.step(&m, u, 0).guaranteed as usize;
            }
        });
        assert_eq!(info.count_total, 0, "{text}");
        assert_eq!(guaranteed, letters.len(), "{text}");
        if counting {
            assert_eq!(after, 0, "{text}: guaranteed after leaving the strategy");
        }
    }
}
