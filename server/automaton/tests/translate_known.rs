//! Known answers of the translation: the paper's Fig. 3, the ANCHORS.md
//! formulas (at most Spot's state counts, deterministic), the §4.1
//! reconstructions (deterministic; sizes reported against the authors' Spot
//! automata), and the limits (clear errors instead of hangs).

use std::time::Duration;

use rtlplan_automaton::translate::anchors;
use rtlplan_automaton::{TranslateError, TranslateOptions, translate, translate_with_stats};
use rtlplan_logic::{Formula, lasso, parse};

fn tr(src: &str) -> rtlplan_automaton::Automaton {
    translate(&parse(src).expect("parses"), &TranslateOptions::default()).expect("translates")
}

/// Every lasso word over `n` APs with prefix ≤ 2 and cycle ≤ 2 letters.
fn small_words(n: usize) -> Vec<(Vec<u64>, Vec<u64>)> {
    let letters: Vec<u64> = (0..1u64 << n).collect();
    let mut out = Vec::new();
    for &c0 in &letters {
        out.push((vec![], vec![c0]));
        for &c1 in &letters {
            out.push((vec![], vec![c0, c1]));
            out.push((vec![c1], vec![c0]));
            for &p in &letters {
                out.push((vec![p, c1], vec![c0]));
                out.push((vec![p], vec![c0, c1]));
            }
        }
    }
    out
}

#[test]
fn paper_fig3_has_two_states_and_the_expected_edges() {
    let f = parse("G(h -> s) & G(!h -> F p)").unwrap();
    let a = translate(&f, &TranslateOptions::default()).unwrap();
    assert_eq!(a.aps, ["h", "p", "s"]);
    assert_eq!(a.num_states(), 2);
    assert!(a.is_deterministic());
    assert_eq!(a.num_accepting(), 1);
    let (h, p, s) = (1u64, 2u64, 4u64);
    let acc = a.states.iter().position(|st| st.accepting).unwrap() as u32;
    let owe = 1 - acc;
    assert_eq!(a.initial, acc, "nothing is owed at the start");
    // From the state that owes `p`: with h = 0 and p = 0 it stays, with p it returns.
    assert_eq!(a.successors(owe, 0).collect::<Vec<_>>(), vec![owe]);
    assert_eq!(a.successors(owe, p).collect::<Vec<_>>(), vec![acc]);
    // h without s violates G(h -> s): no successor at all.
    assert_eq!(a.successors(acc, h).count(), 0);
    assert_eq!(a.successors(acc, h | s).collect::<Vec<_>>(), vec![acc]);
    for (u, v) in small_words(3) {
        assert_eq!(
            a.accepts_lasso(&u, &v),
            lasso::holds(&f, &a.aps, &u, &v),
            "{u:?} {v:?}"
        );
    }
}

#[test]
fn anchors_are_deterministic_and_no_bigger_than_spot() {
    for an in anchors::anchors() {
        let f = parse(&an.formula).unwrap();
        let (a, s) = translate_with_stats(&f, &TranslateOptions::default()).unwrap();
        println!(
            "{}: {} states, {} edges, deterministic {}, Spot {}",
            an.name, s.states, s.edges, s.deterministic, an.reference_states
        );
        assert!(a.is_deterministic(), "{} is nondeterministic", an.name);
        assert!(
            a.num_states() <= an.reference_states,
            "{}: {} states, Spot has {}",
            an.name,
            a.num_states(),
            an.reference_states
        );
        assert_eq!(s.states, a.num_states());
    }
}

#[test]
fn authors_formulas_are_deterministic() {
    for an in anchors::authors() {
        let f = parse(&an.formula).unwrap();
        let (a, s) = translate_with_stats(&f, &TranslateOptions::default()).unwrap();
        println!(
            "{}: {} states ({} accepting), {} edges, deterministic {}, determinized {}; authors' Spot automaton {}",
            an.name,
            s.states,
            s.accepting,
            s.edges,
            s.deterministic,
            s.determinized,
            an.reference_states
        );
        assert!(a.is_deterministic(), "{} is nondeterministic", an.name);
    }
}

#[test]
fn simple_formulas_have_the_textbook_sizes() {
    for (src, states) in [
        ("G F a", 2),
        ("F G a", 2),
        ("a U b", 2),
        ("G a", 1),
        ("F a", 2),
        ("X a", 3),
        ("G(a -> X b)", 2),
        ("false", 1),
        ("true", 1),
    ] {
        let a = tr(src);
        assert_eq!(a.num_states(), states, "{src}: {a:?}");
        if src != "F G a" {
            assert!(a.is_deterministic(), "{src}");
        }
    }
    // The empty language: one state, no edges.
    let a = tr("a & !a");
    assert_eq!((a.num_states(), a.num_edges()), (1, 0));
    let a = tr("G a & F !a");
    assert_eq!((a.num_states(), a.num_edges()), (1, 0));
}

/// Recurrences `G F c` (the shipped responses `G(φ -> F(p | !φ))` normalise to them) are one
/// tableau state each, not two: k of them give a deterministic automaton of about k + 1
/// states (the whiteboard's four gave 918 nondeterministic states before), with the
/// oracle's language.
#[test]
fn released_responses_stay_small_and_deterministic() {
    for (src, max_states) in [
        ("G(a -> F(p | !a))", 2),
        ("G(a -> F(p | !a)) & G(b -> F(q | !b))", 3),
        ("G F(p | !a) & G F(q | !b) & G F(r | !c)", 4),
        (
            "G(a & !b -> F(p | !(a & !b))) & G(b -> F(q | !b)) & G(c -> F(r | !c)) & G(!d -> F(s | d))",
            5,
        ),
    ] {
        let a = tr(src);
        assert!(a.is_deterministic(), "{src}");
        assert!(
            a.num_states() <= max_states,
            "{src}: {} states",
            a.num_states()
        );
    }
    let f = parse("G(a -> F(p | !a)) & G(b -> F(q | !b))").unwrap();
    let a = translate(&f, &TranslateOptions::default()).unwrap();
    for (u, v) in small_words(4) {
        assert_eq!(
            a.accepts_lasso(&u, &v),
            lasso::holds(&f, &a.aps, &u, &v),
            "{u:?} {v:?}"
        );
    }
}

#[test]
fn given_ap_order_is_kept_and_checked() {
    let f = parse("a U b").unwrap();
    let opts = TranslateOptions {
        aps: Some(vec!["b".into(), "z".into(), "a".into()]),
        ..Default::default()
    };
    let a = translate(&f, &opts).unwrap();
    assert_eq!(a.aps, ["b", "z", "a"]);
    assert!(a.accepts_lasso(&[0b100], &[0b001]));
    assert!(!a.accepts_lasso(&[0b010], &[0b001]));
    let opts = TranslateOptions {
        aps: Some(vec!["b".into()]),
        ..Default::default()
    };
    assert_eq!(
        translate(&f, &opts),
        Err(TranslateError::UnknownAp("a".into()))
    );
}

#[test]
fn too_many_aps_is_an_error() {
    let names: Vec<String> = (0..40).map(|i| format!("p{i}")).collect();
    let f = Formula::and(
        names
            .iter()
            .map(|n| Formula::finally(Formula::ap(n)))
            .collect(),
    );
    let e = translate(&f, &TranslateOptions::default()).unwrap_err();
    assert_eq!(e, TranslateError::TooManyAps { found: 40, max: 32 });
    assert!(e.to_string().contains("40 atomic propositions"));
}

#[test]
fn too_many_subformulas_is_an_error() {
    let mut f = Formula::ap("a");
    for i in 0..600 {
        f = Formula::until(f, Formula::next(Formula::ap(&format!("b{}", i % 8))));
    }
    let e = translate(&f, &TranslateOptions::default()).unwrap_err();
    assert!(
        matches!(e, TranslateError::TooManySubformulas { max: 512, .. }),
        "{e}"
    );
}

#[test]
fn state_budget_is_an_error() {
    // X^n-chains need about 2^n states: G(a -> X X X X X X b) with budget 16.
    let f = parse("G(a <-> X X X X X X b)").unwrap();
    let opts = TranslateOptions {
        max_states: 16,
        ..Default::default()
    };
    let e = translate(&f, &opts).unwrap_err();
    assert!(
        matches!(e, TranslateError::StateBudget { max: 16, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("state budget of 16"));
}

#[test]
fn time_budget_is_an_error() {
    let f = parse("G(a <-> X X X X X X X X X X b) & G F c & G F d").unwrap();
    let opts = TranslateOptions {
        time_budget: Duration::from_micros(1),
        ..Default::default()
    };
    let e = translate(&f, &opts).unwrap_err();
    assert_eq!(e, TranslateError::TimeBudget(Duration::from_micros(1)));
}

#[test]
fn exponential_expansion_ends_with_an_error_not_a_hang() {
    // A 30-term xor chain has a 2^29-term disjunctive normal form.
    let src = (0..30)
        .map(|i| format!("p{i}"))
        .collect::<Vec<_>>()
        .join(" xor ");
    let f = parse(&src).unwrap();
    let started = std::time::Instant::now();
    let e = translate(&f, &TranslateOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            TranslateError::StateBudget { .. } | TranslateError::TimeBudget(_)
        ),
        "{e}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "took {:?}",
        started.elapsed()
    );
}

#[test]
fn too_many_eventualities_is_an_error() {
    let f = Formula::and(
        (0..70)
            .map(|i| {
                Formula::finally(Formula::and2(
                    Formula::ap(&format!("p{}", i % 10)),
                    Formula::next(Formula::ap(&format!("p{}", i / 10))),
                ))
            })
            .collect(),
    );
    let opts = TranslateOptions {
        max_subformulas: 10_000,
        ..Default::default()
    };
    let e = translate(&f, &opts).unwrap_err();
    assert!(
        matches!(e, TranslateError::TooManyEventualities { max: 64, .. }),
        "{e}"
    );
}

/// The `formula = """..."""` value of a shipped scenario file.
fn spec_formula(toml_text: &str) -> Option<String> {
    let start = toml_text.find("formula = \"\"\"")? + "formula = \"\"\"".len();
    let end = start + toml_text[start..].find("\"\"\"")?;
    let body: Vec<&str> = toml_text[start..end]
        .lines()
        .map(|l| l.trim())
        .filter(|l| !l.starts_with('#'))
        .collect();
    Some(body.join(" "))
}

#[test]
fn shipped_specs_translate_to_deterministic_automata() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../specs");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("specs/ exists") {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let Some(src) = spec_formula(&text) else {
            continue;
        };
        let f = parse(&src).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (a, s) = translate_with_stats(&f, &TranslateOptions::default()).unwrap();
        println!(
            "{}: {} states, deterministic {}",
            path.display(),
            s.states,
            s.deterministic
        );
        assert!(
            a.is_deterministic(),
            "{} is nondeterministic",
            path.display()
        );
        n += 1;
    }
    assert!(n >= 3, "only {n} shipped specs found");
}
