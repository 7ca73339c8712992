//! `rtlplan check`: verdicts, diagnostics with carets, automaton stats and exit codes,
//! run through the real binary.

use std::process::{Command, Output};

fn check(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rtlplan"))
        .arg("check")
        .args(args)
        .output()
        .expect("run rtlplan")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn paper_cooking_spec_is_valid_with_a_two_state_automaton() {
    let o = check(&[
        "G(hot -> stir) & G(!hot -> F press)",
        "--uncontrollable",
        "hot",
        "--controllable",
        "stir,press",
    ]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("verdict:        valid RTL specification (paper grammar"),
        "{out}"
    );
    // Paper Fig. 3: two states.
    assert!(out.contains("automaton:      2 states"), "{out}");
    assert!(out.contains("deterministic"), "{out}");
}

#[test]
fn uncontrollable_consequent_is_rejected_with_a_caret() {
    let src = "G(hot -> stir) & G(stir -> hot)";
    let o = check(&[src, "-u", "hot", "-c", "stir"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("INVALID"), "{out}");
    assert!(
        out.contains("error[uncontrollable-in-consequent]: `hot` is uncontrollable and appears on the right of `->` in `G(stir -> hot)`"),
        "{out}"
    );
    assert!(
        out.contains(&format!("  {src}\n  {}^^^\n", " ".repeat(27))),
        "{out}"
    );
}

#[test]
fn allow_ltl_turns_grammar_errors_into_warnings() {
    let o = check(&["G(stir -> hot)", "-u", "hot", "-c", "stir", "--allow-ltl"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("warning[uncontrollable-in-consequent]"),
        "{out}"
    );
    assert!(out.contains("valid as general LTL"), "{out}");
}

#[test]
fn syntax_errors_and_unknown_propositions_exit_1() {
    let o = check(&["G(hot -> ", "-u", "hot", "-c", "stir"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("syntax error at bytes 9..9"), "{out}");
    assert!(out.contains("  G(hot -> \n           ^"), "{out}");
    let o = check(&["G(hot -> wipe)", "-u", "hot", "-c", "stir"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("error[unknown-proposition]: `wipe`"), "{out}");
    let o = check(&["G(hot -> stir)", "-u", "hot,stir", "-c", "stir"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("error[declared-in-both]"));
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(
        check(&["G(hot -> stir)"]).status.code(),
        Some(2),
        "no proposition lists"
    );
    assert_eq!(check(&[]).status.code(), Some(2), "no formula");
    assert_eq!(check(&["a", "--bogus"]).status.code(), Some(2));
}

#[test]
fn json_report_of_the_whiteboard_formula() {
    let f2 = "G((eraser & left & !stain) -> wl) & G((eraser & right & !stain) -> wr) & ((eraser & stain) -> sp) & (!eraser -> ep) & G((eraser & stain) -> (sp U ws))";
    let o = check(&[
        f2,
        "-u",
        "eraser,left,right,stain",
        "-c",
        "wl,wr,ws,sp,ep",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert_eq!(v["valid"], true);
    assert_eq!(v["strict"], false, "F2 uses the initial-reaction extension");
    let notes: Vec<&str> = v["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["code"].as_str().unwrap())
        .collect();
    assert_eq!(notes, vec!["ext-initial-reaction"; 2]);
    let states = v["automaton"]["states"].as_u64().unwrap();
    assert!(
        (1..=3).contains(&states),
        "Spot has 3 states for F2; got {states}"
    );
    assert_eq!(v["automaton"]["deterministic"], true);
    let span = &v["diagnostics"][0]["span"];
    assert_eq!(
        &f2[span[0].as_u64().unwrap() as usize..span[1].as_u64().unwrap() as usize],
        "(eraser & stain) -> sp"
    );
}

#[test]
fn realizability_verdict_region_and_counter_strategy() {
    // Paper Fig. 3: realizable, although Assumption 1 fails at one pair.
    let o = check(&["G(h -> s) & G(!h -> F p)", "-u", "h", "-c", "s,p"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("realizability:  REALIZABLE (exact Büchi game"),
        "{out}"
    );
    assert!(
        out.contains("winning region: 3 of 4 (reachable state, σ_u) pairs"),
        "{out}"
    );
    // Two reactions that clash under the one-hot rule: unrealizable, with a story.
    let o = check(&["G(a -> x) & G(b -> y)", "-u", "a,b", "-c", "x,y", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["realizability"];
    assert_eq!(r["verdict"], "unrealizable", "{v}");
    assert_eq!(r["winning_pairs"], 0, "{v}");
    let story = r["counter_strategy"]["story"].as_str().unwrap();
    assert!(
        story.contains("a & b") && story.contains("x and y"),
        "{story}"
    );
    assert_eq!(r["counter_strategy"]["violating"], true, "{v}");
}

#[test]
fn long_formulas_are_shortened_unless_full_is_asked() {
    // A 30-term xor: 30 propositions over the two sets.
    let u: Vec<String> = (0..15).map(|i| format!("u{i}")).collect();
    let c: Vec<String> = (0..15).map(|i| format!("c{i}")).collect();
    let spec = u
        .iter()
        .chain(&c)
        .cloned()
        .collect::<Vec<_>>()
        .join(" xor ");
    let (ul, cl) = (u.join(","), c.join(","));
    let args = [spec.as_str(), "-u", &ul, "-c", &cl, "--allow-ltl"];
    let out = stdout(&check(&args));
    let spec_line = out.lines().find(|l| l.starts_with("spec:")).unwrap();
    assert!(spec_line.chars().count() < 260, "{spec_line}");
    assert!(spec_line.contains("chars) [--full for all]"), "{spec_line}");
    let simplified = out.lines().find(|l| l.starts_with("simplified:")).unwrap();
    assert!(simplified.chars().count() < 300, "{simplified}");
    // Simplification never grows the formula (it was exponential in the chain's length).
    let sizes: Vec<usize> = simplified
        .rsplit("(size ")
        .next()
        .unwrap()
        .trim_end_matches(')')
        .split(" -> ")
        .map(|n| n.parse().unwrap())
        .collect();
    assert!(sizes[1] <= sizes[0], "{simplified}");
    let full = stdout(&check(&[args.as_slice(), &["--full"]].concat()));
    assert!(
        full.contains(&format!("spec:           {spec}\n")),
        "{full}"
    );
}

/// The command line takes what the server takes: a scenario file or a shipped scenario's
/// name, checked with its own formula and partition through the one compile pipeline.
#[test]
fn scenario_files_and_shipped_names() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/whiteboard.toml");
    for arg in [file, "whiteboard"] {
        let o = check(&[arg]);
        let out = stdout(&o);
        assert_eq!(o.status.code(), Some(0), "{arg}: {out}");
        assert!(out.starts_with("scenario:       "), "{out}");
        assert!(
            out.contains("verdict:        valid RTL specification"),
            "{out}"
        );
        assert!(out.contains("assumption 1:   holds"), "{out}");
    }
    // The same report as the formula with the partition spelled out.
    let s = rtlplan_runtime::Scenario::shipped("cooking").unwrap();
    let u: Vec<String> = s.uncontrollable.iter().map(|u| u.name.clone()).collect();
    let c: Vec<String> = s.controllable.iter().map(|b| b.name.clone()).collect();
    let by_formula = check(&[
        &s.formula_text,
        "-u",
        &u.join(","),
        "-c",
        &c.join(","),
        "--json",
    ]);
    let by_name = check(&["cooking", "--json"]);
    let (mut a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_slice(&by_formula.stdout).unwrap(),
        serde_json::from_slice(&by_name.stdout).unwrap(),
    );
    assert_eq!(b["scenario"], "specs/cooking.toml");
    a["scenario"] = b["scenario"].clone();
    for (da, db) in a["diagnostics"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .zip(b["diagnostics"].as_array().unwrap())
    {
        for k in ["file", "line", "column", "span"] {
            da[k] = db[k].clone();
        }
    }
    // Timings differ run to run.
    a["automaton"]["time"] = b["automaton"]["time"].clone();
    a["realizability"]["solve_ms"] = b["realizability"]["solve_ms"].clone();
    a["realizability"]["lag"]["solve_ms"] = b["realizability"]["lag"]["solve_ms"].clone();
    assert_eq!(a, b);
    // Lists with a scenario are a usage error.
    assert_eq!(check(&["cooking", "-u", "x"]).status.code(), Some(2));
}

/// An RTL error in a scenario file is reported at its file:line:column.
#[test]
fn scenario_errors_are_located_in_the_file() {
    let dir = std::env::temp_dir().join(format!("rtlplan-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/cooking.toml"))
        .unwrap();
    let s = rtlplan_runtime::Scenario::shipped("cooking").unwrap();
    let (u, c) = (&s.uncontrollable[0].name, &s.controllable[0].name);
    // Append `& G(c -> u)` (an uncontrollable in a consequent) to the formula.
    let bad_formula = format!("{} & G({c} -> {u})", s.formula_text);
    let (off, _, _) = s.formula_at;
    let bad = format!(
        "{}{}{}",
        &src[..off],
        bad_formula,
        &src[off + s.formula_text.len()..]
    );
    let path = dir.join("bad.toml");
    std::fs::write(&path, &bad).unwrap();
    let o = check(&[path.to_str().unwrap()]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    // The location line comes right before the finding it locates.
    let lines: Vec<&str> = out.lines().collect();
    let i = lines
        .iter()
        .position(|l| l.starts_with("error[uncontrollable-in-consequent]"))
        .unwrap_or_else(|| panic!("no error: {out}"));
    let at = lines[i - 1];
    assert!(at.starts_with(path.to_str().unwrap()), "{out}");
    let pos: Vec<usize> = at
        .trim_end_matches(':')
        .rsplit(':')
        .take(2)
        .map(|n| n.parse().unwrap())
        .collect();
    let (line, col) = (pos[1], pos[0]);
    let text = bad.lines().nth(line - 1).unwrap();
    let rest: String = text.chars().skip(col - 1).collect();
    assert!(rest.starts_with(u.as_str()), "{at}: {rest}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 12: `rtlplan check <scenario> --counter-timeline FILE` writes the environment's
/// counter-strategy of an unrealizable scenario as a timeline, and `rtlplan run <scenario>
/// --events FILE` playing it ends `violated` by the run's independent verifier (the LTL
/// oracle on the run's letters), while the same run without it is `satisfied`. Without a
/// counter-strategy (a realizable scenario) nothing is written and the exit code says so.
#[test]
fn the_counter_timeline_of_an_unrealizable_scenario_makes_rtlplan_run_violate_it() {
    // `w` owed infinitely often, forbidden on the tick after `h` changes: switching `h`
    // every planner tick defeats any robot (Assumption 1 holds: no deadlock is reported).
    let scenario = include_str!("../specs/examples/switching.toml");
    let dir = std::env::temp_dir().join(format!("rtlplan-counter-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sc = dir.join("switching.toml");
    std::fs::write(&sc, scenario).unwrap();
    let events = dir.join("counter.toml");
    let o = check(&[
        sc.to_str().unwrap(),
        "--counter-timeline",
        events.to_str().unwrap(),
        "--horizon",
        "6",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{}{err}", stdout(&o));
    assert!(stdout(&o).contains("UNREALIZABLE"), "{}", stdout(&o));
    assert!(err.contains("open loop true, playable true"), "{err}");
    let text = std::fs::read_to_string(&events).unwrap();
    assert!(
        text.contains("kind = \"set\"") && text.contains("kind = \"clear\""),
        "{text}"
    );
    let run = |extra: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_rtlplan"))
            .args(["run", sc.to_str().unwrap(), "--duration", "6"])
            .args(extra)
            .output()
            .expect("run rtlplan");
        let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap_or_else(|e| {
            panic!("{e}: {}{}", stdout(&o), String::from_utf8_lossy(&o.stderr))
        });
        (o.status.code(), v)
    };
    let (code, v) = run(&["--events", events.to_str().unwrap()]);
    assert_eq!(v["verdict"], "violated", "{v}");
    assert_eq!(v["ltl_holds"], false, "{v}");
    assert_eq!(v["deadlocks"], 0, "{v}");
    assert_eq!(code, Some(1));
    let (code, v) = run(&[]);
    assert_eq!(v["verdict"], "satisfied", "{v}");
    assert_eq!(code, Some(0));
    // Realizable: no counter-strategy, nothing written.
    let none = dir.join("none.toml");
    let o = check(&["cooking", "--counter-timeline", none.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!none.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 14: a scenario whose safety sets the motion planner cannot take fails the check with
/// the finding located at the set in the file (as its compile would refuse it).
#[test]
fn motion_side_refusals_fail_the_check_located() {
    let dir = std::env::temp_dir().join(format!("rtlplan-check-safety-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/specs/whiteboard.toml"
    ))
    .unwrap();
    let path = dir.join("planes.toml");
    std::fs::write(
        &path,
        format!("{src}\n[[safety]]\nname = \"shelf\"\nkind = \"plane\"\npoint_m = [0.0, 0.0, 0.5]\nnormal = [0.0, 0.0, -1.0]\ndepth_m = 0.01\n"),
    )
    .unwrap();
    let o = check(&[path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    let line = src.lines().count();
    assert!(
        err.contains(": field `safety[2]`: error[safety]: at most one plane"),
        "{err}"
    );
    let at: usize = err
        .split(':')
        .nth(1)
        .and_then(|l| l.parse().ok())
        .unwrap_or(0);
    assert!(
        at > line,
        "located at the added set (after line {line}): {err}"
    );
    assert_eq!(check(&["specs/whiteboard.toml"]).status.code(), Some(0));
    let _ = std::fs::remove_dir_all(dir);
}

/// Issue 12: `--exclusive` on a bare formula. `G(a -> s) & G(b -> t)` needs two behaviours at
/// once when the environment sets `a` and `b` together (unrealizable under the one-hot
/// rule); when it sets at most one of them the robot wins. The text report says the verdict
/// rests on the group and that the analysis ranges over legal σ_u only.
#[test]
fn exclusive_groups_on_a_formula() {
    let f = "G(a -> s) & G(b -> t)";
    let o = check(&[f, "-u", "a,b", "-c", "s,t", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["realizability"]["verdict"], "unrealizable");
    assert_eq!(v["planner"]["legal_env_only"], false);
    let o = check(&[f, "-u", "a,b", "-c", "s,t", "--exclusive", "a,b", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["realizability"]["verdict"], "realizable");
    assert_eq!(v["realizability"]["depends_on_groups"], true);
    assert_eq!(v["planner"]["legal_env_only"], true);
    assert_eq!(v["planner"]["env_valuations"], 3);
    assert_eq!(v["planner"]["assumption1"], true);
    let o = check(&[f, "-u", "a,b", "-c", "s,t", "--exclusive", "a,b"]);
    let text = stdout(&o);
    assert!(text.contains("realizability:  REALIZABLE"), "{text}");
    assert!(
        text.contains("only because the environment sets at most one member"),
        "{text}"
    );
    assert!(
        text.contains("at most one member of each exclusive group"),
        "{text}"
    );
    // Bad groups are usage errors.
    for bad in ["a,s", "a", "a,zz"] {
        let o = check(&[f, "-u", "a,b", "-c", "s,t", "--exclusive", bad]);
        assert_eq!(o.status.code(), Some(2), "--exclusive {bad}");
    }
    let o = check(&["whiteboard", "--exclusive", "left,right"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Issue 12, the parity method through the CLI: `specs/examples/guess.hoa` (`F G u | G F !u`,
/// an automaton that guesses when `u` stays true forever) is nondeterministic on legal
/// letters and has no formula, so neither the Büchi game (the robot cannot make the guess)
/// nor bounded synthesis for the environment (it cannot win) decides it: `rtlplan plan`
/// reported `unknown` before the parity game. `rtlplan check` now takes the HOA file and
/// says realizable, by the parity game, with its region over the parity automaton.
#[test]
fn a_nondeterministic_hoa_file_is_decided_by_the_parity_game() {
    let hoa = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/examples/guess.hoa");
    let o = check(&[hoa, "-u", "u", "-c", "c", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["automaton"]["deterministic"], false);
    let r = &v["realizability"];
    assert_eq!(r["verdict"], "realizable", "{r}");
    assert_eq!(r["method"]["kind"], "parity_game", "{r}");
    assert!(r["method"]["dpa_states"].as_u64().unwrap() >= 2, "{r}");
    assert_eq!(r["region_over"], "parity_automaton");
    assert_eq!(r["initial_winning"], true);
    assert!(r["winning_pairs"].as_u64().unwrap() > 0);
    assert_eq!(r["counter_strategy"], serde_json::Value::Null);
    let text = stdout(&check(&[hoa, "-u", "u", "-c", "c"]));
    assert!(
        text.contains("realizability:  REALIZABLE (parity game on a"),
        "{text}"
    );
    assert!(
        text.contains("parity-automaton state, σ_u) pairs"),
        "{text}"
    );
    // The authors' two_DS (shared data): unrealizable, with a counter-strategy; with the
    // authors' one-selection-at-a-time group, realizable.
    let Some(two) = rtlplan_testdata::path("automata/two_DS.hoa") else {
        return;
    };
    let two = two.to_str().unwrap();
    let o = check(&[two, "-u", "w,x,y,z", "-c", "a,b,c,d,e", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["realizability"]["verdict"], "unrealizable");
    assert!(v["realizability"]["counter_strategy"]["story"].is_string());
    let o = check(&[
        two,
        "-u",
        "w,x,y,z",
        "-c",
        "a,b,c,d,e",
        "--exclusive",
        "w,x,y,z",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["realizability"]["verdict"], "realizable");
    // Usage errors.
    assert_eq!(check(&[hoa, "-u", "u"]).status.code(), Some(2));
    assert_eq!(
        check(&[hoa, "-u", "u", "-c", "c", "--allow-ltl"])
            .status
            .code(),
        Some(2)
    );
}
