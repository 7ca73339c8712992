//! `rtlplan check '<formula>' --uncontrollable a,b --controllable c,d [--allow-ltl] [--json]`.
//!
//! Owns: the command line of the RTL check: argument handling, the text and
//! JSON reports, the exit code. Must not re-implement any logic: parsing,
//! checking and simplification are `rtlplan_logic`'s, translation is
//! `rtlplan_automaton`'s.
//!
//! The report includes realizability (`rtlplan_planner::game`): the verdict,
//! the winning region's size, the environment's counter-strategy when there is
//! one, and the deadlocks left with the strategy attached (`realizability` in
//! the JSON). An unrealizable specification is still a valid one (exit 0).
//!
//! Exit codes: 0 the specification is valid (RTL, or general LTL with
//! `--allow-ltl`) and translates; 1 it is not (syntax error, RTL errors, or
//! the translation gave up); 2 usage errors (clap's own, or missing lists).

use std::process::ExitCode;

use rtlplan_automaton::{TranslateOptions, TranslateStats, translate_with_stats};
use rtlplan_logic::rtl::{self, CheckOptions, RtlReport, Signature};
use rtlplan_logic::{Formula, ParseError, parse_spanned, simplify};
use serde_json::{Value, json};

#[derive(clap::Args)]
pub struct Args {
    /// The specification formula in Spot's LTL syntax (scenario files arrive later).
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
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Print long formulas in full (text mode cuts them to 200 characters).
    #[arg(long)]
    pub full: bool,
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
    let sig = Signature {
        uncontrollable: names(&args.uncontrollable),
        controllable: names(&args.controllable),
    };
    if sig.uncontrollable.is_empty() && sig.controllable.is_empty() {
        eprintln!(
            "rtlplan check: give the proposition sets with --uncontrollable a,b --controllable c,d \
             (scenario files are not supported yet)"
        );
        return ExitCode::from(2);
    }
    let opts = CheckOptions {
        allow_general_ltl: args.allow_ltl,
    };
    let outcome = evaluate(&args.spec, &sig, &opts);
    if args.json {
        println!("{}", to_json(&args.spec, &sig, &outcome));
    } else {
        let width = if args.full { usize::MAX } else { SHORT_CHARS };
        print!("{}", to_text(&args.spec, &sig, &outcome, width));
    }
    if outcome.valid() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn evaluate(src: &str, sig: &Signature, opts: &CheckOptions) -> Outcome {
    let parsed = parse_spanned(src).map(|(f, spans)| {
        let report = rtl::check_spanned(&f, &spans, sig, opts);
        (f, report)
    });
    let Ok((f, _)) = &parsed else {
        return Outcome {
            parsed,
            simplified: None,
            translation: None,
            analysis: None,
        };
    };
    // The simplified formula is for the reader; the automaton is the planner's.
    let simplified = simplify(f);
    let topts = TranslateOptions::default();
    let mut analysis = None;
    let translation = Some(
        // The parsed formula, as the runtime translates it (the translator rewrites it first).
        translate_with_stats(f, &topts)
            .map(|(aut, stats)| {
                analysis = Some(crate::plan::analyze_automaton(
                    aut,
                    &sig.uncontrollable,
                    &sig.controllable,
                    Some(&simplified),
                ));
                stats
            })
            .map_err(|e| e.to_string()),
    );
    Outcome {
        parsed,
        simplified: Some(simplified),
        translation,
        analysis,
    }
}

/// The text report; formulas longer than `width` characters are shortened (see `--full`).
fn to_text(src: &str, sig: &Signature, o: &Outcome, width: usize) -> String {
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
    line(format!("spec:           {}", cut(src)));
    line(format!("uncontrollable: {}", sig.uncontrollable.join(", ")));
    line(format!("controllable:   {}", sig.controllable.join(", ")));
    let (f, report) = match &o.parsed {
        Err(e) => {
            line("verdict:        INVALID (syntax error)".into());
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
    for d in &report.diagnostics {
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

fn to_json(src: &str, sig: &Signature, o: &Outcome) -> Value {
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
                .map(|d| {
                    json!({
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
        let mut g = serde_json::to_value(&r.guarantees).unwrap_or(Value::Null);
        g["deadlocks_algorithm1"] = json!(r.analysis.closed_loop_deadlocks);
        g["deadlocks_guided"] = json!(r.deadlocks_guided);
        v["realizability"] = g;
    }
    v
}
