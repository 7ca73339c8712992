//! `rtlplan translate '<formula>' [--format hoa|dot|json|stats]`.
//!
//! Owns: the command line of the translation: parse, translate, print in the
//! chosen format. Must not re-implement parsing, translation or the output
//! formats (`rtlplan_logic`, `rtlplan_automaton::{translate, hoa, dot, json}`).
//!
//! Exit codes: 0 printed; 1 syntax error (with a caret line) or the
//! translation gave up (a bound of `TranslateOptions` was exceeded).

use std::process::ExitCode;

use rtlplan_automaton::{TranslateOptions, to_dot, to_hoa, to_json, translate_with_stats};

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

#[derive(clap::Args)]
pub struct Args {
    /// The LTL formula, in Spot's syntax.
    pub formula: String,
    /// Output format.
    #[arg(long, value_enum, default_value = "hoa")]
    pub format: Format,
}

pub fn run(args: Args) -> ExitCode {
    let f = match rtlplan_logic::parse(&args.formula) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let (aut, stats) = match translate_with_stats(&f, &TranslateOptions::default()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    match args.format {
        Format::Hoa => print!("{}", to_hoa(&aut, Some(&args.formula))),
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
