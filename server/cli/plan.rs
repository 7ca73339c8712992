//! `rtlplan plan <scenario.toml | automaton.hoa | formula> [--uncontrollable w,x --controllable a,b] [--all]`.
//!
//! `[--exclusive w,x,y,z]...`
//!
//! Owns: the planner's black-box command line. With `--all`, one JSON line per
//! (reachable state, σ_u valuation of the declared uncontrollables):
//! `{"state": 3, "env": {"w": true, ...}, "legal": true, "winning": true | false,
//! "status": "plan" | "deadlock", "prefix": [3, 7], "cycle": [7, 9, 7], "behaviour": "b" | "idle" | "hold"}`
//! (`winning`: the planner's strategy wins from this (state, σ_u): a Büchi strategy's
//! winning pair, or for a counting strategy (bounded synthesis on the negation, e.g. specs
//! with environment assumptions) a pair its guaranteed plays meet, see
//! `rtlplan_planner::strategy_pairs`; `legal` false: a σ_u with two members of an exclusive
//! group, which the environment cannot produce (won vacuously); the plan shown is
//! Algorithm 1's) (states numbered as in the HOA input; "reachable" means with letters of at
//! most one controllable true). Without it, the specification analysis as one JSON object
//! with its `realizability` (as `rtlplan check --json` reports it). A scenario file (or a
//! shipped scenario's name) brings its own formula, proposition lists and exclusive groups
//! (the flags, when given, must then be absent); `--exclusive` states groups for a formula or
//! a HOA file: the game and the analysis (Assumption 1, the closed-loop deadlocks) then range
//! over the σ_u they allow (`legal_env_only` in the analysis). Everything goes through the
//! one pipeline (`rtlplan_runtime::compile`). Must not implement planning: that is
//! `rtlplan_planner`'s; scenarios are read by `rtlplan_runtime`.
//!
//! Exit codes: 0 success; 1 the input could not be read, parsed, translated or
//! compiled; 2 usage errors.

use std::fmt::Write;
use std::process::ExitCode;

use rtlplan_logic::rtl::Signature;
use rtlplan_planner::{analyze, strategy_pairs};
use rtlplan_runtime::compile::{
    CompileOptions, Planned, Where, check_automaton, check_exclusive_groups, check_spec,
    formula_where, parse_exclusive_groups, signature,
};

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
    /// Uncontrollables of which the environment sets at most one at a time, comma-separated
    /// (repeatable, or groups separated by `;`): an assumption of the game and of the
    /// analysis, as a scenario's exclusive groups are (formulas and HOA files only).
    #[arg(long, value_name = "U1,U2,...")]
    pub exclusive: Vec<String>,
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

/// A failed input: the exit code and the message.
type Failure = (u8, String);

/// The one pipeline's planner stage for the argument (`rtlplan_runtime::compile`): a
/// scenario as its runs compile it (its formula under its assumptions and exclusive groups),
/// a HOA file through `check_automaton`, a formula through `check_spec` (general LTL
/// accepted: `plan` is the planner's black box) with bounded synthesis on its negation; both
/// under `groups`. Also the proposition lists.
pub(crate) fn planned(
    spec: &str,
    scenario: Option<&rtlplan_runtime::Scenario>,
    sig: Signature,
    groups: Vec<Vec<String>>,
) -> Result<(Planned, Signature), Failure> {
    let refused = |d: &rtlplan_runtime::compile::Diagnostics| (1, d.to_string());
    if let Some(sc) = scenario {
        let sig = signature(sc);
        let opts = CompileOptions {
            exclusive_groups: sc.exclusive_groups(),
            ..CompileOptions::default()
        };
        let check = check_spec(formula_where(sc), &sig, &sc.assume, &opts)
            .map_err(|e| (1, e.to_string()))?;
        return match check.planner {
            Some(Ok(p)) => Ok((p, sig)),
            _ => Err(refused(&check.diagnostics)),
        };
    }
    let no_partition = || {
        (
            2,
            "give the propositions with --uncontrollable w,x --controllable a,b".to_string(),
        )
    };
    let given = !sig.controllable.is_empty();
    if given && let Err((i, e)) = check_exclusive_groups(&groups, &sig) {
        return Err((2, format!("--exclusive (group {}): {e}", i + 1)));
    }
    let opts = CompileOptions {
        allow_ltl: true,
        exclusive_groups: groups,
        ..CompileOptions::default()
    };
    let path = std::path::Path::new(spec);
    if path.is_file() || spec.ends_with(".hoa") {
        let text = std::fs::read_to_string(path).map_err(|e| (1, format!("{spec}: {e}")))?;
        let check = check_automaton(Where::text(spec, &text), given.then_some(&sig), &opts)
            .map_err(|e| (1, e.to_string()))?;
        if check.diagnostics.errors().next().is_some() {
            return Err(refused(&check.diagnostics));
        }
        return match check.planner {
            Some(Ok(p)) => Ok((p, sig)),
            Some(Err(e)) => Err((1, e)),
            None => Err(no_partition()),
        };
    }
    if !given {
        rtlplan_logic::parse(spec).map_err(|e| (1, format!("formula: {e}")))?;
        return Err(no_partition());
    }
    let check = check_spec(Where::text("formula", spec), &sig, &[], &opts)
        .map_err(|e| (1, e.to_string()))?;
    match check.planner {
        Some(Ok(p)) => Ok((p, sig)),
        _ => Err(refused(&check.diagnostics)),
    }
}

pub fn run(args: Args) -> ExitCode {
    let flags = Signature {
        uncontrollable: names(&args.uncontrollable),
        controllable: names(&args.controllable),
    };
    let groups = parse_exclusive_groups(args.exclusive.iter().map(String::as_str));
    let scenario = match crate::spec_arg::scenario(&args.spec) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("rtlplan plan: {e}");
            return ExitCode::from(1);
        }
    };
    if scenario.is_some() && !(flags.uncontrollable.is_empty() && flags.controllable.is_empty()) {
        eprintln!(
            "rtlplan plan: a scenario file declares its propositions; drop --uncontrollable / --controllable"
        );
        return ExitCode::from(2);
    }
    if scenario.is_some() && !groups.is_empty() {
        eprintln!(
            "rtlplan plan: a scenario declares its exclusive groups (its uncontrollables' `group`); drop --exclusive"
        );
        return ExitCode::from(2);
    }
    let unc_count = match &scenario {
        Some(sc) => sc.uncontrollable.len(),
        None => flags.uncontrollable.len(),
    };
    if args.all && unc_count > MAX_ALL_UNCONTROLLABLE {
        eprintln!(
            "rtlplan plan: --all enumerates 2^{unc_count} valuations; at most {MAX_ALL_UNCONTROLLABLE} uncontrollables"
        );
        return ExitCode::from(2);
    }
    let (p, sig) = match planned(&args.spec, scenario.as_ref(), flags, groups) {
        Ok(x) => x,
        Err((code, e)) => {
            eprintln!("rtlplan plan: {e}");
            return ExitCode::from(code);
        }
    };
    if !args.all {
        let report = spec_report(p);
        let mut v = serde_json::to_value(&report.analysis).expect("analysis serialises");
        v["realizability"] = realizability_json(&report);
        println!(
            "{}",
            serde_json::to_string_pretty(&v).expect("report serialises")
        );
        return ExitCode::SUCCESS;
    }
    let model = &p.model;
    let unc = &sig.uncontrollable;
    // The attached strategy (Büchi table, or bounded synthesis on the negation) decides
    // "winning".
    let pairs = strategy_pairs(model, &|| false);
    if !pairs.exhaustive {
        eprintln!(
            "rtlplan plan: the counting strategy's plays were searched up to the closed-loop bound; pairs beyond read \"winning\": false"
        );
    }
    let envs = model.num_envs();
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
            let e = model.env_index(sigma_u);
            let legal = model.env_legal(e);
            // A σ_u the environment cannot produce (exclusive groups) is won vacuously.
            let winning = !legal || pairs.wins(envs, q, e);
            let _ = write!(out, "}}, \"legal\": {legal}, \"winning\": {winning}, ");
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

/// The realizability part of a report as `rtlplan check --json` and `rtlplan plan` print
/// it: the guarantees with the deadlocks of Algorithm 1 alone and of the guided planner.
pub fn realizability_json(r: &SpecReport) -> serde_json::Value {
    let mut g = serde_json::to_value(&r.guarantees).unwrap_or(serde_json::Value::Null);
    g["deadlocks_algorithm1"] = serde_json::json!(r.analysis.closed_loop_deadlocks);
    g["deadlocks_guided"] = serde_json::json!(r.deadlocks_guided);
    g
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
pub fn spec_report(p: Planned) -> SpecReport {
    let deadlocks_guided = if p.model.strategy().is_some()
        || p.model.counting_strategy().is_some()
        || p.model.parity_strategy().is_some()
    {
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
    if a.legal_env_only {
        out.push(
            "σ_u:            only valuations with at most one member of each exclusive group (the environment cannot produce the others): Assumption 1 and the deadlocks below range over those"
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
