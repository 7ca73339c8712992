//! `rtlplan check '<formula>' --uncontrollable a,b --controllable c,d [--exclusive a,b]...
//! [--allow-ltl] [--json]`,
//! or `rtlplan check <automaton.hoa> --uncontrollable a,b --controllable c,d [--exclusive a,b]...
//! [--json]` (a HOA file, as `rtlplan plan` reads it: no formula, so the verdict of a
//! nondeterministic automaton comes from the parity game, `rtlplan_planner::game::parity`),
//! or `rtlplan check <scenario.toml | shipped name> [--counter-timeline FILE [--horizon S]]`
//! (the scenario's formula and partition; for an unrealizable one, the environment's
//! counter-strategy written as a timeline that `rtlplan run --events FILE` plays,
//! `rtlplan_runtime::counter`).
//!
//! Owns: the command line of the RTL check: argument handling, the text and
//! JSON reports, the exit code. Must not re-implement any logic: the stages are
//! `rtlplan_runtime::compile::check_spec`, the pipeline the server and the runs use.
//!
//! The report includes realizability (`rtlplan_planner::game`): the verdict,
//! the winning region's size, the environment's counter-strategy when there is
//! one, and the deadlocks left with the strategy attached (`realizability` in
//! the JSON). An unrealizable specification is still a valid one (exit 0).
//!
//! Exit codes: 0 the specification is valid (RTL, or general LTL with
//! `--allow-ltl`), translates and the planner accepts it; 1 it is not (syntax error, RTL
//! errors, the translation gave up, an unreadable or invalid scenario); 2 usage errors
//! (clap's own, missing lists, or lists given with a scenario).

use std::process::ExitCode;

use rtlplan_automaton::TranslateStats;
use rtlplan_logic::rtl::{RtlReport, Signature};
use rtlplan_logic::{Formula, ParseError, simplify};
use rtlplan_runtime::compile::{
    CompileOptions, Diagnostics, SpecCheck, SpecDiagnostic, Where, check_exclusive_groups,
    check_spec, formula_where, parse_exclusive_groups, signature,
};
use serde_json::{Value, json};

#[derive(clap::Args)]
pub struct Args {
    /// A scenario file (.toml), a shipped scenario's name, a HOA file (.hoa, state-based
    /// Büchi, explicit labels) or a formula in Spot's LTL syntax.
    pub spec: String,
    /// Uncontrollable (environment) propositions A_u, comma-separated.
    #[arg(long, short = 'u', value_delimiter = ',')]
    pub uncontrollable: Vec<String>,
    /// Controllable (robot behaviour) propositions A_c, comma-separated.
    #[arg(long, short = 'c', value_delimiter = ',')]
    pub controllable: Vec<String>,
    /// Accept formulas outside the RTL grammar, reporting warnings.
    #[arg(long)]
    pub allow_ltl: bool,
    /// Uncontrollables of which the environment sets at most one at a time, comma-separated
    /// (repeatable, or groups separated by `;`): an assumption of the game and of the
    /// Assumption-1 analysis, as a scenario's exclusive groups are (formulas only: a scenario
    /// declares its own).
    #[arg(long, value_name = "U1,U2,...")]
    pub exclusive: Vec<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Print long formulas in full (text mode cuts them to 200 characters).
    #[arg(long)]
    pub full: bool,
    /// Scenarios only: write the counter-strategy of an unrealizable specification to FILE
    /// as an event timeline (`rtlplan run <scenario> --events FILE` plays it).
    #[arg(long, value_name = "FILE")]
    pub counter_timeline: Option<std::path::PathBuf>,
    /// Simulated seconds the counter timeline covers (its cycle repeated).
    #[arg(long, default_value_t = 20.0, value_name = "S")]
    pub horizon: f64,
}

/// Longest formula text the text report prints without `--full`.
const SHORT_CHARS: usize = 200;

/// Everything the check found, before rendering.
struct Outcome {
    parsed: Result<(Formula, RtlReport), ParseError>,
    simplified: Option<Formula>,
    translation: Option<Result<TranslateStats, String>>,
    /// The planner's specification analysis (Assumption 1, realizability, ...), when translated.
    analysis: Option<Result<crate::plan::SpecReport, String>>,
    /// The same findings located in the input (file:line:column for a scenario).
    located: Diagnostics,
}

impl Outcome {
    fn valid(&self) -> bool {
        matches!(&self.parsed, Ok((_, r)) if r.valid) && matches!(self.translation, Some(Ok(_)))
    }
}

/// Past this tree size the simplified formula is summarised, not printed
/// (`<->`/`xor` expansion shares subtrees: the tree can be exponential).
const MAX_PRINTED_SIZE: usize = 5_000;

fn shown(f: &Formula) -> String {
    if f.size() <= MAX_PRINTED_SIZE {
        f.to_string()
    } else {
        format!("<{} nodes: too large to print>", f.size())
    }
}

fn names(list: &[String]) -> Vec<String> {
    list.iter()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

pub fn run(args: Args) -> ExitCode {
    if args.spec.ends_with(".hoa") {
        return run_hoa(&args);
    }
    let scenario = match crate::spec_arg::scenario(&args.spec) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("rtlplan check: {e}");
            return ExitCode::from(1);
        }
    };
    let flags = Signature {
        uncontrollable: names(&args.uncontrollable),
        controllable: names(&args.controllable),
    };
    let given = !(flags.uncontrollable.is_empty() && flags.controllable.is_empty());
    let groups = parse_exclusive_groups(args.exclusive.iter().map(String::as_str));
    if scenario.is_some() && !groups.is_empty() {
        eprintln!(
            "rtlplan check: a scenario declares its exclusive groups (its uncontrollables' `group`); drop --exclusive"
        );
        return ExitCode::from(2);
    }
    if scenario.is_none()
        && let Err((i, e)) = check_exclusive_groups(&groups, &flags)
    {
        eprintln!("rtlplan check: --exclusive (group {}): {e}", i + 1);
        return ExitCode::from(2);
    }
    let (src, sig, at) = match &scenario {
        Some(_) if given => {
            eprintln!(
                "rtlplan check: a scenario declares its propositions; drop --uncontrollable / --controllable"
            );
            return ExitCode::from(2);
        }
        Some(s) => (s.formula_text.as_str(), signature(s), formula_where(s)),
        None if args.counter_timeline.is_some() => {
            eprintln!(
                "rtlplan check: --counter-timeline needs a scenario (its events are the scenario's)"
            );
            return ExitCode::from(2);
        }
        None if !given => {
            eprintln!(
                "rtlplan check: give a scenario file (.toml) or a shipped scenario's name, or a \
                 formula with --uncontrollable a,b --controllable c,d"
            );
            return ExitCode::from(2);
        }
        None => (
            args.spec.as_str(),
            flags,
            Where::text("formula", &args.spec),
        ),
    };
    let opts = CompileOptions {
        allow_ltl: args.allow_ltl,
        // A scenario's exclusive groups are assumptions of its game, as in its runs.
        exclusive_groups: scenario.as_ref().map_or(groups, |s| s.exclusive_groups()),
        ..CompileOptions::default()
    };
    // A scenario's assumptions are part of its game, as in its runs.
    let assume = scenario.as_ref().map_or(&[][..], |s| &s.assume[..]);
    let outcome = match check_spec(at, &sig, assume, &opts) {
        Ok(c) => evaluate(c),
        Err(e) => {
            eprintln!("rtlplan check: {e}");
            return ExitCode::from(1);
        }
    };
    let file = scenario.as_ref().map(|s| s.file.as_str());
    if let (Some(path), Some(sc)) = (&args.counter_timeline, &scenario) {
        if !(args.horizon.is_finite() && (0.0..=3600.0).contains(&args.horizon)) {
            eprintln!("rtlplan check: --horizon must be within [0, 3600] s");
            return ExitCode::from(2);
        }
        let found = match &outcome.analysis {
            Some(Ok(r)) => {
                rtlplan_runtime::counter::counter_timeline(sc, &r.guarantees, args.horizon)
            }
            _ => None,
        };
        let Some(ct) = found else {
            eprintln!(
                "rtlplan check: {} has no counter-strategy (realizable, unknown or not compiled): nothing written to {}",
                sc.file,
                path.display()
            );
            return ExitCode::from(1);
        };
        if let Err(e) = std::fs::write(path, ct.to_toml(sc)) {
            eprintln!("rtlplan check: cannot write {}: {e}", path.display());
            return ExitCode::from(1);
        }
        eprintln!(
            "rtlplan check: counter-strategy written to {} ({} events over {:.3} s; open loop {}, playable {})",
            path.display(),
            ct.timeline.events.len(),
            ct.horizon_s,
            ct.open_loop,
            ct.playable
        );
        for n in &ct.notes {
            eprintln!("rtlplan check: note: {n}");
        }
    }
    if args.json {
        println!("{}", to_json(src, file, &sig, &outcome));
    } else {
        let width = if args.full { usize::MAX } else { SHORT_CHARS };
        print!("{}", to_text(src, file, &sig, &outcome, width));
    }
    // A scenario's motions and safety sets too, as its compile builds them (on stderr, so a
    // JSON report stays JSON).
    let motion_side = scenario
        .as_ref()
        .map_or(Ok(()), rtlplan_runtime::compiled::check_motion_side);
    if let Err(d) = &motion_side {
        eprintln!("{d}");
    }
    if outcome.valid() && motion_side.is_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// `rtlplan check <automaton.hoa> -u .. -c ..`: the planner stage of the HOA file through
/// the one pipeline (`rtlplan plan`'s `planned`: `check_automaton`), then the verdict, the
/// winning region and the counter-strategy, as text or `--json`. Exit 1 when the file is
/// unreadable or refused, 2 on usage errors.
fn run_hoa(args: &Args) -> ExitCode {
    if args.allow_ltl || args.counter_timeline.is_some() {
        eprintln!(
            "rtlplan check: --allow-ltl and --counter-timeline are for formulas and scenarios, not HOA files"
        );
        return ExitCode::from(2);
    }
    let sig = Signature {
        uncontrollable: names(&args.uncontrollable),
        controllable: names(&args.controllable),
    };
    if sig.controllable.is_empty() {
        eprintln!(
            "rtlplan check: {}: give the propositions with --uncontrollable w,x --controllable a,b",
            args.spec
        );
        return ExitCode::from(2);
    }
    let groups = parse_exclusive_groups(args.exclusive.iter().map(String::as_str));
    let (p, sig) = match crate::plan::planned(&args.spec, None, sig, groups) {
        Ok(x) => x,
        Err((code, e)) => {
            eprintln!("rtlplan check: {e}");
            return ExitCode::from(code);
        }
    };
    let aut = p.model.automaton();
    let automaton = json!({
        "states": aut.num_states(),
        "edges": aut.num_edges(),
        "accepting": aut.num_accepting(),
        "deterministic": aut.is_deterministic(),
    });
    let report = crate::plan::spec_report(p);
    if args.json {
        let v = json!({
            "spec": args.spec,
            "uncontrollable": sig.uncontrollable,
            "controllable": sig.controllable,
            "valid": true,
            "automaton": automaton,
            "planner": serde_json::to_value(&report.analysis).unwrap_or(Value::Null),
            "realizability": crate::plan::realizability_json(&report),
        });
        println!("{v}");
        return ExitCode::SUCCESS;
    }
    println!("automaton file: {}", args.spec);
    println!("uncontrollable: {}", sig.uncontrollable.join(", "));
    println!("controllable:   {}", sig.controllable.join(", "));
    println!(
        "automaton:      {} states, {} edges, {} accepting, {}",
        automaton["states"],
        automaton["edges"],
        automaton["accepting"],
        if automaton["deterministic"] == json!(true) {
            "deterministic"
        } else {
            "NONDETERMINISTIC"
        }
    );
    for l in crate::plan::analysis_lines(&report.analysis)
        .into_iter()
        .chain(crate::plan::guarantee_lines(&report))
    {
        println!("{l}");
    }
    ExitCode::SUCCESS
}

/// The report's view of the one pipeline's stages (`rtlplan_runtime::compile::check_spec`).
fn evaluate(check: SpecCheck) -> Outcome {
    let SpecCheck {
        parsed,
        rtl,
        translation,
        planner,
        diagnostics,
    } = check;
    let parsed = parsed.map(|f| (f, rtl.expect("an RTL report for every parsed formula")));
    // The simplified formula is for the reader; the automaton is the planner's.
    let simplified = parsed.as_ref().ok().map(|(f, _)| simplify(f));
    // Realizability on the pipeline's planner model (no second translation or analysis).
    let analysis = planner.map(|p| p.map(crate::plan::spec_report));
    Outcome {
        parsed,
        simplified,
        translation: translation.map(|t| t.map(|(_, stats)| stats).map_err(|e| e.to_string())),
        analysis,
        located: diagnostics,
    }
}

/// The text report; formulas longer than `width` characters are shortened (see `--full`).
fn to_text(src: &str, file: Option<&str>, sig: &Signature, o: &Outcome, width: usize) -> String {
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    let cut = |t: &str| -> String {
        let s = rtlplan_logic::shorten(t, width);
        if s.len() < t.len() {
            format!("{s} [--full for all]")
        } else {
            s.into_owned()
        }
    };
    if let Some(file) = file {
        line(format!("scenario:       {file}"));
    }
    line(format!("spec:           {}", cut(src)));
    line(format!("uncontrollable: {}", sig.uncontrollable.join(", ")));
    line(format!("controllable:   {}", sig.controllable.join(", ")));
    let (f, report) = match &o.parsed {
        Err(e) => {
            line("verdict:        INVALID (syntax error)".into());
            if let Some(d) = o.located.items.first().filter(|_| file.is_some()) {
                line(location(d));
            }
            line(e.to_string());
            return out;
        }
        Ok(x) => x,
    };
    let verdict = if !report.valid {
        "INVALID: not an RTL specification over these propositions"
    } else if report.strict {
        "valid RTL specification (paper grammar, eq. 6)"
    } else if report.warnings().next().is_some() {
        "valid as general LTL (outside the RTL grammar; see warnings)"
    } else {
        "valid RTL specification (with documented extensions; see notes)"
    };
    line(format!("verdict:        {verdict}"));
    for (d, at) in report.diagnostics.iter().zip(&o.located.items) {
        if file.is_some() {
            line(location(at));
        }
        line(d.render(Some(src)));
    }
    if let Some(s) = &o.simplified {
        line(format!(
            "simplified:     {}   (size {} -> {})",
            cut(&shown(s)),
            f.size(),
            s.size()
        ));
    }
    match &o.translation {
        Some(Ok(st)) => line(format!(
            "automaton:      {} states, {} edges, {} accepting, {}, translated in {:.3} ms",
            st.states,
            st.edges,
            st.accepting,
            if st.deterministic {
                "deterministic"
            } else {
                "NONDETERMINISTIC"
            },
            st.time.as_secs_f64() * 1e3
        )),
        Some(Err(e)) => line(format!("automaton:      translation failed: {e}")),
        None => {}
    }
    match &o.analysis {
        Some(Ok(r)) => crate::plan::analysis_lines(&r.analysis)
            .into_iter()
            .chain(crate::plan::guarantee_lines(r))
            .for_each(line),
        Some(Err(e)) => line(format!("planner:        {e}")),
        None => {}
    }
    out
}

/// `file:line:column:` of a finding in a scenario file.
fn location(d: &SpecDiagnostic) -> String {
    match (d.line, d.column) {
        (Some(l), Some(c)) => format!("{}:{l}:{c}:", d.file),
        _ => format!("{}:", d.file),
    }
}

fn to_json(src: &str, file: Option<&str>, sig: &Signature, o: &Outcome) -> Value {
    let mut v = json!({
        "spec": src,
        "uncontrollable": sig.uncontrollable,
        "controllable": sig.controllable,
        "valid": o.valid(),
    });
    match &o.parsed {
        Err(e) => {
            v["syntax_error"] = json!({
                "span": [e.span.start, e.span.end],
                "expected": e.expected,
                "found": e.found,
                "message": e.to_string(),
            });
        }
        Ok((_, report)) => {
            v["rtl_valid"] = json!(report.valid);
            v["strict"] = json!(report.strict);
            v["diagnostics"] = report
                .diagnostics
                .iter()
                .zip(&o.located.items)
                .map(|(d, at)| {
                    json!({
                        "file": at.file,
                        "line": at.line,
                        "column": at.column,
                        "severity": d.severity.to_string(),
                        "code": d.code.as_str(),
                        "message": d.message,
                        "subformula": d.subformula.as_ref().map(|f| f.to_string()),
                        "span": d.span.as_ref().map(|s| [s.start, s.end]),
                    })
                })
                .collect();
        }
    }
    if let Some(file) = file {
        v["scenario"] = json!(file);
    }
    if let Some(s) = &o.simplified {
        v["simplified"] = json!(shown(s));
    }
    match &o.translation {
        Some(Ok(st)) => v["automaton"] = serde_json::to_value(st).unwrap_or(Value::Null),
        Some(Err(e)) => v["translate_error"] = json!(e),
        None => {}
    }
    if let Some(Ok(r)) = &o.analysis {
        v["planner"] = serde_json::to_value(&r.analysis).unwrap_or(Value::Null);
        v["realizability"] = crate::plan::realizability_json(r);
    }
    v
}
