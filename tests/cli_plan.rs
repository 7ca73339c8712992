//! `rtlplan plan`: the planner's black-box interface, run through the real
//! binary on the authors' mannequin automaton and on a formula.

use std::path::PathBuf;
use std::process::{Command, Output};

use rtlplan_automaton::parse_hoa;
use serde_json::Value;

fn plan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rtlplan"))
        .arg("plan")
        .args(args)
        .output()
        .expect("run rtlplan")
}

/// `rtlplan plan --all`'s output, one JSON value per line.
fn json_lines(o: &Output) -> Vec<Value> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The authors' mannequin automaton, or None when the reference data is absent (skip).
fn mannequin_path() -> Option<PathBuf> {
    rtlplan_testdata::path("automata/mannequin.hoa")
}

#[test]
fn all_pairs_of_the_mannequin_automaton() {
    let Some(path) = mannequin_path() else {
        return;
    };
    let o = plan(&[
        path.to_str().unwrap(),
        "--uncontrollable",
        "w,x,y,z",
        "--controllable",
        "a,b,c,d,e",
        "--all",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let aut = parse_hoa(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let names = ["a", "b", "c", "d", "e", "w", "x", "y", "z"];
    let bit = |n: &str| 1u64 << aut.ap_index(n).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 64 * 16);
    let (mut plans, mut deadlocks) = (0, 0);
    let mut seen = std::collections::HashSet::new();
    for line in &lines {
        let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));
        let state = v["state"].as_u64().unwrap() as u32;
        let env = v["env"].as_object().unwrap();
        assert_eq!(env.keys().collect::<Vec<_>>(), ["w", "x", "y", "z"]);
        let sigma_u = env
            .iter()
            .filter(|(_, b)| b.as_bool().unwrap())
            .fold(0, |m, (k, _)| m | bit(k));
        assert!(seen.insert((state, sigma_u)), "duplicate line {line}");
        let prefix: Vec<u32> = v["prefix"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap() as u32)
            .collect();
        let cycle: Vec<u32> = v["cycle"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap() as u32)
            .collect();
        let behaviour = v["behaviour"].as_str().unwrap();
        match v["status"].as_str().unwrap() {
            "plan" => {
                plans += 1;
                assert_eq!(prefix[0], state, "{line}");
                let acc = *prefix.last().unwrap();
                assert!(aut.states[acc as usize].accepting, "{line}");
                assert!(
                    cycle.len() >= 2 && cycle[0] == acc && *cycle.last().unwrap() == acc,
                    "{line}"
                );
                // Every planned edge is enabled under σ_u with at most one controllable.
                for w in prefix.windows(2).chain(cycle.windows(2)) {
                    let ok = aut.states[w[0] as usize].edges.iter().any(|e| {
                        e.dst == w[1]
                            && std::iter::once(0)
                                .chain(names[..5].iter().map(|c| bit(c)))
                                .any(|c| e.label.eval(sigma_u | c))
                    });
                    assert!(ok, "{line}: edge {} -> {} not enabled", w[0], w[1]);
                }
                // The behaviour is true on the first planned edge.
                let next = *prefix.get(1).unwrap_or(&cycle[1]);
                let c = if behaviour == "idle" {
                    0
                } else {
                    bit(behaviour)
                };
                assert!(
                    names[..5].contains(&behaviour) || behaviour == "idle",
                    "{line}"
                );
                let first = aut.states[state as usize]
                    .edges
                    .iter()
                    .find(|e| e.dst == next)
                    .unwrap();
                assert!(first.label.eval(sigma_u | c), "{line}");
            }
            "deadlock" => {
                deadlocks += 1;
                assert!(
                    prefix.is_empty() && cycle.is_empty() && behaviour == "hold",
                    "{line}"
                );
            }
            s => panic!("status {s}"),
        }
    }
    assert_eq!((plans, deadlocks), (846, 178));
}

#[test]
fn formula_input_and_analysis() {
    let o = plan(&["G(h -> s) & G(!h -> F p)", "-u", "h", "-c", "s,p", "--all"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    // h = 1 always means stir; exactly one deadlock (owing p while h holds).
    for v in &lines {
        if v["env"]["h"] == true && v["status"] == "plan" {
            assert_eq!(v["behaviour"], "s");
        }
    }
    assert_eq!(
        lines.iter().filter(|v| v["status"] == "deadlock").count(),
        1
    );
    assert!(
        lines
            .iter()
            .any(|v| v["env"]["h"] == false && v["behaviour"] == "p")
    );

    let o = plan(&["G(h -> s) & G(!h -> F p)", "-u", "h", "-c", "s,p"]);
    assert_eq!(o.status.code(), Some(0));
    let a: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(a["assumption1"], false);
    assert_eq!(a["pairs_plan"], 3);
    assert_eq!(a["pairs_deadlock"], 1);
    assert_eq!(a["violations"][0]["env"], serde_json::json!(["h"]));
}

#[test]
fn errors_have_exit_codes() {
    let o = plan(&["/nonexistent/x.hoa", "-u", "w", "-c", "a"]);
    assert_eq!(o.status.code(), Some(1));
    let dir = std::env::temp_dir().join(format!("rtlplan-cli-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.hoa");
    std::fs::write(&bad, "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0 & ] 0\n--END--\n").unwrap();
    let o = plan(&[bad.to_str().unwrap(), "-u", "w", "-c", "a"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("8:6"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The authors' automaton with an AP left out of the partition, then no partition at all.
    if let Some(path) = mannequin_path() {
        let o = plan(&[path.to_str().unwrap(), "-u", "w,x,y", "-c", "a,b,c,d,e"]);
        assert_eq!(o.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&o.stderr).contains("`z`"));
        let o = plan(&[path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The shipped scenarios satisfy Assumption 1: every (reachable state, σ_u)
/// pair has a plan, and the analysis agrees.
#[test]
fn shipped_scenarios_plan_everywhere() {
    for name in ["whiteboard", "mannequin", "cooking"] {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("specs/{name}.toml"));
        let p = path.to_str().unwrap();
        let o = plan(&[p, "--all"]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let out = String::from_utf8_lossy(&o.stdout);
        let lines: Vec<Value> = out
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert!(!lines.is_empty());
        let width = lines[0]["env"].as_object().unwrap().len();
        assert_eq!(lines.len() % (1 << width), 0, "{name}");
        assert!(
            lines.iter().all(|v| v["status"] == "plan"),
            "{name}: a deadlock"
        );
        // Shipped specifications are realizable from every reachable pair (issue 12).
        assert!(
            lines.iter().all(|v| v["winning"] == true),
            "{name}: a losing pair"
        );
        let o = plan(&[p]);
        let a: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(a["assumption1"], true, "{name}");
        assert_eq!(a["closed_loop_deadlocks"], 0, "{name}");
        let o = plan(&[p, "-u", "x", "-c", "y"]);
        assert_eq!(o.status.code(), Some(2));
    }
}

/// `rtlplan plan --all | head -1`: the reader leaves after one line while the planner still has
/// 3 072 lines (about 600 KB, far past a 64 KiB pipe buffer) to print. The binary ends quietly
/// (SIGPIPE, as `cat` does), never with a "failed printing to stdout" panic.
#[test]
fn a_reader_that_leaves_early_ends_the_listing_quietly() {
    use std::io::{BufRead, BufReader};
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;

    // The mannequin's responses as plain `G(φ -> F p)` (the shipped file's released
    // responses translate to 6 states, 192 lines): 96 states x 32 valuations.
    let spec = "G(!(w_leg & w_hand) & !(w_leg & w_back) & !(w_leg & d_p) & !(w_leg & b_p) \
        & !(w_hand & w_back) & !(w_hand & d_p) & !(w_hand & b_p) & !(w_back & d_p) \
        & !(w_back & b_p) & !(d_p & b_p)) & G(wet & leg & !back -> F w_leg) \
        & G(wet & hand & !back -> F w_hand) & G(wet & back -> F w_back) \
        & G(!wet & !human -> F d_p) & G(!wet & human -> F b_p)";
    let props = [
        "-u",
        "leg,hand,back,wet,human",
        "-c",
        "w_leg,w_hand,w_back,d_p,b_p",
    ];
    let full = plan(&[&[spec, "--all"][..], &props[..]].concat());
    assert!(
        full.status.success(),
        "{}",
        String::from_utf8_lossy(&full.stderr)
    );
    assert!(
        full.stdout.len() > 4 * 65_536,
        "{} bytes",
        full.stdout.len()
    );

    let mut child = Command::new(env!("CARGO_BIN_EXE_rtlplan"))
        .args(["plan", spec, "--all"])
        .args(props)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("{\"state\""), "{first}");
    // The reader is dropped here: the pipe closes with most of the listing unwritten.
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        out.status.signal() == Some(libc::SIGPIPE) || out.status.success(),
        "{:?}: {stderr}",
        out.status
    );
}

/// Issue 12: `--exclusive` states the authors' implicit assumption (one GUI selection at a
/// time) for a HOA input. With it all three automata are realizable and the environment can
/// drive neither Algorithm 1 nor the strategy-guided planner into a deadlock; the analysis
/// says it ranges over legal σ_u only. Without it they stay unrealizable with the deadlocks
/// measured before (two_DS 16, mannequin 7, cooking 8).
#[test]
fn exclusive_groups_on_the_authors_automata() {
    for (name, before) in [("two_DS", 16), ("mannequin", 7), ("cooking", 8)] {
        let Some(path) = rtlplan_testdata::path(&format!("automata/{name}.hoa")) else {
            continue;
        };
        let p = path.to_str().unwrap();
        let base = [p, "-u", "w,x,y,z", "-c", "a,b,c,d,e"];
        let o = plan(&[&base[..], &["--exclusive", "w,x,y,z"]].concat());
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let a: Value = serde_json::from_slice(&o.stdout).unwrap();
        let r = &a["realizability"];
        eprintln!(
            "{name} with the group: {} ({}), {}/{} winning pairs, deadlocks {} / {}; analysis {} pairs with a plan of {} states x {} σ_u",
            r["verdict"],
            r["method"]["kind"],
            r["winning_pairs"],
            r["pairs"],
            r["deadlocks_algorithm1"],
            r["deadlocks_guided"],
            a["pairs_plan"],
            a["reachable_states"],
            a["env_valuations"]
        );
        assert_eq!(r["verdict"], "realizable", "{name}");
        assert_eq!(
            r["winning_pairs"], r["pairs"],
            "{name}: every legal pair wins"
        );
        assert_eq!(r["depends_on_groups"], true, "{name}");
        assert_eq!(a["legal_env_only"], true, "{name}");
        // None or one of the uncontrollables the automaton has (cooking lacks `w`).
        let aut = parse_hoa(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let k = ["w", "x", "y", "z"]
            .iter()
            .filter(|u| aut.ap_index(u).is_some())
            .count();
        assert_eq!(
            a["env_valuations"],
            k + 1,
            "{name}: none or one of w, x, y, z"
        );
        assert_eq!(a["closed_loop_deadlocks"], 0, "{name}");
        assert_eq!(r["deadlocks_guided"], 0, "{name}");
        assert_eq!(a["closed_loop_exhaustive"], true, "{name}");
        // --all: every legal line is winning; the others are marked illegal.
        let o = plan(&[&base[..], &["--exclusive", "w,x,y,z", "--all"]].concat());
        assert!(o.status.success(), "{name}");
        let lines = json_lines(&o);
        for v in &lines {
            // Members the automaton lacks (cooking: `w`) never matter.
            let set = v["env"]
                .as_object()
                .unwrap()
                .iter()
                .filter(|(u, x)| **x == true && aut.ap_index(u).is_some())
                .count();
            assert_eq!(v["legal"], set <= 1, "{name}: {v}");
            if set <= 1 {
                assert_eq!(v["winning"], true, "{name}: {v}");
            }
        }
        // Without the group: as before.
        let o = plan(&base);
        let a: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(a["realizability"]["verdict"], "unrealizable", "{name}");
        assert_eq!(a["legal_env_only"], false, "{name}");
        assert_eq!(a["closed_loop_deadlocks"], before, "{name}");
    }
    // Usage errors: a controllable or unknown member, a one-member group, a scenario.
    if let Some(path) = mannequin_path() {
        let p = path.to_str().unwrap();
        for bad in ["w,a", "w,q", "w"] {
            let o = plan(&[p, "-u", "w,x,y,z", "-c", "a,b,c,d,e", "--exclusive", bad]);
            assert_eq!(o.status.code(), Some(2), "--exclusive {bad}");
            assert!(String::from_utf8_lossy(&o.stderr).contains("exclusive"));
        }
    }
    let o = plan(&["whiteboard", "--exclusive", "a,b"]);
    assert_eq!(o.status.code(), Some(2));
}

/// A scenario whose verdict comes from bounded synthesis on the negation (a liveness
/// assumption: no deterministic Büchi automaton): `rtlplan plan --all` must read the
/// counting strategy's pairs as winning. From the initial state the strategy wins whatever
/// σ_u comes first (realizable), so both initial lines are winning (they read false when
/// `--all` solved without the negation).
#[test]
fn plan_all_on_an_assumption_spec_reads_the_counting_strategy() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/specs/examples/assume_hot.toml"
    );
    let o = plan(&[p]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a: Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &a["realizability"];
    assert_eq!(r["verdict"], "realizable");
    assert_eq!(r["method"]["kind"], "bounded_robot");
    assert_eq!(r["strategy"], "counting");
    assert_eq!(r["deadlocks_guided"], 0);
    let o = plan(&[p, "--all"]);
    assert!(o.status.success());
    let lines = json_lines(&o);
    let initial: Vec<&Value> = lines.iter().filter(|v| v["state"] == 0).collect();
    assert_eq!(initial.len(), 2);
    assert!(initial.iter().all(|v| v["winning"] == true), "{initial:?}");
    let winning = lines.iter().filter(|v| v["winning"] == true).count();
    eprintln!("assume_hot: {winning} of {} lines winning", lines.len());
    // The report's winning region is the same pairs (it read 0 of 10, the Büchi game's region
    // with the robot resolving runs, beside "realizable"), and the losing states are the ones
    // no winning line is in.
    assert_eq!(r["region_over"], "guaranteed_runs", "{r}");
    assert_eq!(r["winning_pairs"].as_u64(), Some(winning as u64), "{r}");
    assert_eq!(r["pairs"].as_u64(), Some(lines.len() as u64), "{r}");
    assert!(
        winning > 0 && winning < lines.len(),
        "{winning} of {}",
        lines.len()
    );
    let losing: Vec<u64> = r["losing_states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| q.as_u64().unwrap())
        .collect();
    let mut expect: Vec<u64> = lines
        .iter()
        .map(|v| v["state"].as_u64().unwrap())
        .filter(|&q| {
            !lines
                .iter()
                .any(|v| v["state"] == q && v["winning"] == true)
        })
        .collect();
    expect.dedup();
    assert_eq!(losing, expect);
}

/// A HOA input only the parity game decides (`specs/examples/guess.hoa`, nondeterministic on
/// legal letters): `rtlplan plan --all` reads the parity strategy's pairs as winning, as it
/// does a counting strategy's. Realizable, so both initial lines are winning (they read false
/// while `--all` knew only the Büchi table and the counting strategy), and the strategy-guided
/// planner has no deadlock.
#[test]
fn plan_all_on_a_parity_decided_hoa_reads_the_parity_strategy() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/examples/guess.hoa");
    let o = plan(&[p, "-u", "u", "-c", "c"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a: Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &a["realizability"];
    assert_eq!(r["verdict"], "realizable", "{r}");
    assert_eq!(r["method"]["kind"], "parity_game", "{r}");
    assert_eq!(r["strategy"], "parity", "{r}");
    assert_eq!(r["deadlocks_guided"], 0, "{r}");
    let o = plan(&[p, "-u", "u", "-c", "c", "--all"]);
    assert!(o.status.success());
    let lines = json_lines(&o);
    let initial: Vec<&Value> = lines.iter().filter(|v| v["state"] == 0).collect();
    assert_eq!(initial.len(), 2, "{lines:?}");
    assert!(initial.iter().all(|v| v["winning"] == true), "{initial:?}");
    let winning = lines.iter().filter(|v| v["winning"] == true).count();
    eprintln!("guess.hoa: {winning} of {} lines winning", lines.len());
}
