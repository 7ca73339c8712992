//! `rtlplan translate`: every output format, syntax errors with a caret and
//! exit codes, run through the real binary.

use std::process::{Command, Output};

fn translate(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rtlplan"))
        .arg("translate")
        .args(args)
        .output()
        .expect("run rtlplan")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const FIG3: &str = "G(h -> s) & G(!h -> F p)";

#[test]
fn default_format_is_hoa_and_reads_back() {
    let o = translate(&[FIG3]);
    assert_eq!(o.status.code(), Some(0));
    let hoa = stdout(&o);
    assert!(hoa.starts_with("HOA: v1"), "{hoa}");
    assert!(hoa.contains("States: 2"), "{hoa}");
    assert!(hoa.contains("Acceptance: 1 Inf(0)"), "{hoa}");
    let a = rtlplan_automaton::parse_hoa(&hoa).expect("our HOA parses");
    assert_eq!(a.num_states(), 2);
    assert!(a.is_deterministic());
    // h & !s violates G(h -> s); the word (h & s)^ω is accepted.
    let (h, s) = (
        1u64 << a.ap_index("h").unwrap(),
        1u64 << a.ap_index("s").unwrap(),
    );
    assert!(a.accepts_lasso(&[], &[h | s]));
    assert!(!a.accepts_lasso(&[h], &[h | s]));
}

#[test]
fn stats_dot_and_json_formats() {
    let o = translate(&[FIG3, "--format", "stats"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(out.contains("states:         2"), "{out}");
    assert!(out.contains("deterministic:  yes"), "{out}");

    let o = translate(&[FIG3, "--format", "dot"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0));
    assert!(out.contains("digraph"), "{out}");
    assert!(
        out.contains("peripheries=2"),
        "accepting state drawn double: {out}"
    );

    let o = translate(&["F a", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("valid JSON");
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(v["states"].as_array().map(Vec::len), Some(2), "{v}");
}

#[test]
fn syntax_error_prints_a_caret_and_exits_1() {
    let o = translate(&["G(a -> ) & F b"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("syntax error"), "{err}");
    assert!(err.contains('^'), "{err}");
    assert!(o.stdout.is_empty());
}

#[test]
fn translation_limits_exit_1_with_a_message() {
    let big: Vec<String> = (0..40).map(|i| format!("F p{i}")).collect();
    let o = translate(&[&big.join(" & ")]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("40 atomic propositions"), "{err}");
}

/// A scenario file or a shipped scenario's name translates to the very automaton its runs
/// use (differential: the runtime's compiled model, AP order uncontrollables then
/// controllables).
#[test]
fn scenarios_translate_to_their_compiled_automaton() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/mannequin.toml");
    for arg in ["mannequin", file] {
        let o = translate(&[arg]);
        assert_eq!(o.status.code(), Some(0), "{arg}");
        let a = rtlplan_automaton::parse_hoa(&stdout(&o)).expect("our HOA parses");
        let s = rtlplan_runtime::Scenario::shipped("mannequin").unwrap();
        let m = rtlplan_runtime::CompiledScenario::new(&s).unwrap();
        assert_eq!(a, m.automaton, "{arg}");
    }
    let o = translate(&["nope.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.toml"));
}
