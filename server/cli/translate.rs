//! `rtlplan translate <'<formula>' | scenario.toml | shipped name> [--format hoa|dot|json|stats]`.
//!
//! Owns: the command line of the translation: parse, translate, print in the
//! chosen format. Must not re-implement parsing, translation or the output
//! formats (`rtlplan_logic`, `rtlplan_automaton::{translate, hoa, dot, json}`).
//!
//! Exit codes: 0 printed; 1 syntax error (with a caret line) or the
//! translation gave up (a bound of `TranslateOptions` was exceeded).

use std::process::ExitCode;

use rtlplan_automaton::{
    Automaton, TranslateOptions, TranslateStats, to_dot, to_hoa, to_json, translate_with_stats,
};

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// HOA v1, state-based Büchi (readable by Spot's autfilt).
    Hoa,
    /// Graphviz DOT in Spot's style.
    Dot,
    /// JSON for the web GUI.
    Json,
    /// Sizes, determinism and translation time.
    Stats,
}

/// A scenario's automaton as its runs compile it (`rtlplan_runtime::compile`: RTL check,
/// its formula under its assumptions, AP order uncontrollables then controllables).
fn scenario_automaton(
    s: &rtlplan_runtime::Scenario,
) -> Result<(Automaton, TranslateStats), String> {
    use rtlplan_runtime::compile::{CompileOptions, check_spec, formula_where, signature};
    let opts = CompileOptions::default();
    let check =
        check_spec(formula_where(s), &signature(s), &s.assume, &opts).map_err(|e| e.to_string())?;
    match check.translation {
        Some(Ok(r)) => Ok(r),
        _ => Err(check.diagnostics.to_string()),
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// An LTL formula in Spot's syntax, a scenario file (.toml) or a shipped scenario's name.
    pub formula: String,
    /// Output format.
    #[arg(long, value_enum, default_value = "hoa")]
    pub format: Format,
}

pub fn run(args: Args) -> ExitCode {
    // HOA's name: the formula (a scenario's own).
    let mut name = args.formula.clone();
    let translated = match crate::spec_arg::scenario(&args.formula) {
        Ok(Some(s)) => {
            name.clone_from(&s.formula_text);
            scenario_automaton(&s)
        }
        Ok(None) => rtlplan_logic::parse(&args.formula)
            .map_err(|e| e.to_string())
            .and_then(|f| {
                translate_with_stats(&f, &TranslateOptions::default()).map_err(|e| e.to_string())
            }),
        Err(e) => Err(e),
    };
    let (aut, stats) = match translated {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    match args.format {
        Format::Hoa => print!("{}", to_hoa(&aut, Some(&name))),
        Format::Dot => print!("{}", to_dot(&aut)),
        Format::Json => match serde_json::to_string_pretty(&to_json(&aut)) {
            Ok(s) => println!("{s}"),
            Err(e) => {
                eprintln!("error: cannot encode the automaton as JSON: {e}");
                return ExitCode::from(1);
            }
        },
        Format::Stats => {
            println!("states:         {}", stats.states);
            println!("edges:          {}", stats.edges);
            println!("accepting:      {}", stats.accepting);
            println!(
                "deterministic:  {}",
                if stats.deterministic {
                    "yes"
                } else {
                    "no (the planner tracks a set of states)"
                }
            );
            println!("aps:            {}", aut.aps.join(" "));
            println!("time:           {:.3} ms", stats.time.as_secs_f64() * 1e3);
        }
    }
    ExitCode::SUCCESS
}
