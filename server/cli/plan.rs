//! `rtlplan plan <scenario.toml | automaton.hoa | formula> [--uncontrollable w,x --controllable a,b] [--all]`.
//!
//! Owns: the planner's black-box command line. With `--all`, one JSON line per
//! (reachable state, σ_u valuation of the declared uncontrollables):
//! `{"state": 3, "env": {"w": true, ...}, "winning": true | false, "status": "plan" | "deadlock",
//! "prefix": [3, 7], "cycle": [7, 9, 7], "behaviour": "b" | "idle" | "hold"}`
//! (`winning`: the robot wins the realizability game from this (state, σ_u),
//! see `rtlplan_planner::game`; the plan shown is Algorithm 1's)
//! (states numbered as in the HOA input; "reachable" means with letters of at
//! most one controllable true). Without it, the specification analysis as one
//! JSON object. A scenario file (or a shipped scenario's name) brings its own formula and
//! proposition lists (the flags, when given, must then be absent). Must not implement planning:
//! that is `rtlplan_planner`'s; scenarios are read by `rtlplan_runtime`.
//!
//! Exit codes: 0 success; 1 the input could not be read, parsed, translated or
//! compiled; 2 usage errors.

use std::fmt::Write;
use std::process::ExitCode;

use rtlplan_automaton::{Automaton, TranslateOptions, parse_hoa, translate};
use rtlplan_planner::{PlannerModel, SolveOptions, analyze, guarantee};

/// Most declared uncontrollables `--all` enumerates (2^k lines per state).
const MAX_ALL_UNCONTROLLABLE: usize = 20;

#[derive(clap::Args)]
pub struct Args {
    /// A scenario file (.toml), a HOA file (state-based Büchi, explicit labels) or an LTL formula.
    pub spec: String,
    /// Uncontrollable (environment) propositions A_u, comma-separated.
    #[arg(long, short = 'u', value_delimiter = ',')]
    pub uncontrollable: Vec<String>,
    /// Controllable (robot behaviour) propositions A_c, comma-separated.
    #[arg(long, short = 'c', value_delimiter = ',')]
    pub controllable: Vec<String>,
    /// Print the plan of every (reachable state, σ_u valuation), one JSON line each.
    #[arg(long)]
    pub all: bool,
}

fn names(list: &[String]) -> Vec<String> {
    list.iter()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// A scenario's automaton, compiled as its runs compile it (`rtlplan_runtime::compile`: its
/// formula under its assumptions, AP order its uncontrollables, then its controllables), and
/// its proposition lists.
fn load_scenario(
    sc: &rtlplan_runtime::Scenario,
) -> Result<(Automaton, Vec<String>, Vec<String>), String> {
    use rtlplan_runtime::compile::{CompileOptions, check_spec, formula_where, signature};
    let sig = signature(sc);
    let check = check_spec(
        formula_where(sc),
        &sig,
        &sc.assume,
        &CompileOptions {
            exclusive_groups: sc.exclusive_groups(),
            ..CompileOptions::default()
        },
    )
    .map_err(|e| e.to_string())?;
    match check.translation {
        Some(Ok((aut, _))) => Ok((aut, sig.uncontrollable, sig.controllable)),
        _ => Err(check.diagnostics.to_string()),
    }
}

fn load(spec: &str) -> Result<Automaton, String> {
    let path = std::path::Path::new(spec);
    if path.is_file() || spec.ends_with(".hoa") {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{spec}: {e}"))?;
        return parse_hoa(&text).map_err(|e| format!("{spec}: {e}"));
    }
    let f = rtlplan_logic::parse(spec).map_err(|e| format!("formula: {e}"))?;
    translate(&rtlplan_logic::simplify(&f), &TranslateOptions::default())
        .map_err(|e| format!("translation: {e}"))
}

pub fn run(args: Args) -> ExitCode {
    let mut unc = names(&args.uncontrollable);
    let mut ctrl = names(&args.controllable);
    let scenario = match crate::spec_arg::scenario(&args.spec) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("rtlplan plan: {e}");
            return ExitCode::from(1);
        }
    };
    if scenario.is_some() && !(unc.is_empty() && ctrl.is_empty()) {
        eprintln!(
            "rtlplan plan: a scenario file declares its propositions; drop --uncontrollable / --controllable"
        );
        return ExitCode::from(2);
    }
    let loaded = if let Some(sc) = &scenario {
        load_scenario(sc).map(|(aut, u, c)| {
            unc = u;
            ctrl = c;
            aut
        })
    } else {
        load(&args.spec)
    };
    if ctrl.is_empty() && loaded.is_ok() {
        eprintln!(
            "rtlplan plan: give the propositions with --uncontrollable w,x --controllable a,b"
        );
        return ExitCode::from(2);
    }
    if args.all && unc.len() > MAX_ALL_UNCONTROLLABLE {
        eprintln!(
            "rtlplan plan: --all enumerates 2^{} valuations; at most {MAX_ALL_UNCONTROLLABLE} uncontrollables",
            unc.len()
        );
        return ExitCode::from(2);
    }
    let aut = match loaded {
        Ok(a) => a,
        Err(e) => {
            eprintln!("rtlplan plan: {e}");
            return ExitCode::from(1);
        }
    };
    let u: Vec<&str> = unc.iter().map(String::as_str).collect();
    let c: Vec<&str> = ctrl.iter().map(String::as_str).collect();
    let mut model = match PlannerModel::new(aut, &u, &c) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("rtlplan plan: {e}");
            return ExitCode::from(1);
        }
    };
    if !args.all {
        let analysis = analyze(&model);
        println!(
            "{}",
            serde_json::to_string_pretty(&analysis).expect("analysis serialises")
        );
        return ExitCode::SUCCESS;
    }
    // The game decides "winning"; formula inputs are deterministic on legal
    // letters after translation, or else reported unknown pairs as not winning.
    let (_, syn) = guarantee(&mut model, &|| None, &SolveOptions::default());
    let quote = |s: &str| serde_json::to_string(s).expect("string serialises");
    let mut out = String::new();
    for q in 0..model.num_states() as u32 {
        if !model.is_reachable(q) {
            continue;
        }
        for bits in 0..1u64 << unc.len() {
            let sigma_u = model.env_from_declared_bits(bits);
            let _ = write!(out, "{{\"state\": {q}, \"env\": {{");
            for (i, name) in unc.iter().enumerate() {
                let sep = if i > 0 { ", " } else { "" };
                let _ = write!(out, "{sep}{}: {}", quote(name), bits >> i & 1 == 1);
            }
            let winning = syn.wins(q, model.env_index(sigma_u));
            let _ = write!(out, "}}, \"winning\": {winning}, ");
            match model.plan(sigma_u, q, None) {
                Some(p) => {
                    let _ = writeln!(
                        out,
                        "\"status\": \"plan\", \"prefix\": {:?}, \"cycle\": {:?}, \"behaviour\": {}}}",
                        p.prefix,
                        p.cycle,
                        quote(model.behaviour_name(p.first_behaviour()))
                    );
                }
                None => out.push_str("\"status\": \"deadlock\", \"prefix\": [], \"cycle\": [], \"behaviour\": \"hold\"}\n"),
            }
        }
        // Flush per state so large outputs stream.
        print!("{out}");
        out.clear();
    }
    ExitCode::SUCCESS
}

/// What `rtlplan check` reports about the planner: the analysis of
/// Algorithm 1 alone, realizability, and the closed-loop deadlocks left once
/// the winning strategy is attached.
pub struct SpecReport {
    pub analysis: rtlplan_planner::Analysis,
    pub guarantees: rtlplan_planner::Guarantees,
    /// Deadlocks the environment can drive the strategy-guided planner into.
    pub deadlocks_guided: usize,
}

/// The report of the one pipeline's planner stage (`rtlplan_runtime::compile::check_spec`:
/// analysis and realizability, the strategy attached) for `rtlplan check`; only the
/// strategy-guided deadlock count is computed here.
pub fn spec_report(p: rtlplan_runtime::compile::Planned) -> SpecReport {
    let deadlocks_guided = if p.model.strategy().is_some() {
        analyze(&p.model).closed_loop_deadlocks
    } else {
        p.analysis.closed_loop_deadlocks
    };
    SpecReport {
        analysis: p.analysis,
        guarantees: p.guarantees,
        deadlocks_guided,
    }
}

/// Realizability lines of a report (for `rtlplan check`'s text output).
pub fn guarantee_lines(r: &SpecReport) -> Vec<String> {
    let mut out = r.guarantees.lines();
    out.push(format!(
        "deadlocks:      the environment can drive Algorithm 1 into {}, the strategy-guided planner into {}",
        r.analysis.closed_loop_deadlocks, r.deadlocks_guided
    ));
    out
}

/// The analysis as report lines (for `rtlplan check`'s text output).
pub fn analysis_lines(a: &rtlplan_planner::Analysis) -> Vec<String> {
    let set = |names: &[String]| {
        if names.is_empty() {
            "{}".to_string()
        } else {
            format!("{{{}}}", names.join(", "))
        }
    };
    let pairs = a.pairs_plan + a.pairs_deadlock;
    let mut out = Vec::new();
    if a.unsatisfiable {
        out.push("planner:        UNSATISFIABLE: the automaton accepts no word".to_string());
    } else if a.unsatisfiable_one_hot {
        out.push(
            "planner:        UNSATISFIABLE with at most one behaviour at a time (Assumption 1)"
                .to_string(),
        );
    }
    if a.assumption1 {
        out.push(format!(
            "assumption 1:   holds: all {pairs} (reachable state, σ_u) pairs have a plan ({} states x {} σ_u)",
            a.reachable_states, a.env_valuations
        ));
    } else {
        out.push(format!(
            "assumption 1:   VIOLATED at {} of {pairs} (reachable state, σ_u) pairs; the environment can drive this planner into {} of them{}",
            a.pairs_deadlock,
            a.closed_loop_deadlocks,
            if a.closed_loop_exhaustive { "" } else { " (search bounded)" }
        ));
        let shown = a
            .violations
            .iter()
            .filter(|v| v.planner_witness.is_some())
            .chain(a.violations.iter().filter(|v| v.planner_witness.is_none()));
        for v in shown.take(5) {
            let how = match &v.planner_witness {
                Some(seq) => format!(
                    "σ_u per tick {}",
                    seq.iter().map(|s| set(s)).collect::<Vec<_>>().join(" ")
                ),
                None => format!(
                    "letters {}",
                    v.witness
                        .iter()
                        .map(|w| format!("{}/{}", set(&w.env), w.behaviour))
                        .collect::<Vec<_>>()
                        .join(" ")
                ),
            };
            out.push(format!(
                "  deadlock: state {} under σ_u = {}, reached by {how}",
                v.state,
                set(&v.env)
            ));
        }
        if a.violations.len() > 5 {
            out.push(format!(
                "  ... {} more (see --json)",
                a.violations.len() - 5
            ));
        }
    }
    if !a.unused_propositions.is_empty() {
        out.push(format!(
            "never matter:   {}",
            a.unused_propositions.join(", ")
        ));
    }
    if !a.never_chosen.is_empty() {
        out.push(format!("never chosen:   {}", a.never_chosen.join(", ")));
    }
    out
}
