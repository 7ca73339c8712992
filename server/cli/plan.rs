//! `rtlplan plan <automaton.hoa | formula> --uncontrollable w,x --controllable a,b [--all]`.
//!
//! Owns: the planner's black-box command line. With `--all`, one JSON line per
//! (reachable state, σ_u valuation of the declared uncontrollables):
//! `{"state": 3, "env": {"w": true, ...}, "status": "plan" | "deadlock",
//! "prefix": [3, 7], "cycle": [7, 9, 7], "behaviour": "b" | "idle" | "hold"}`
//! (states numbered as in the HOA input; "reachable" means with letters of at
//! most one controllable true). Without it, the specification analysis as one
//! JSON object. Must not implement planning: that is `rtlplan_planner`'s.
//!
//! Exit codes: 0 success; 1 the input could not be read, parsed, translated or
//! compiled; 2 usage errors.

use std::fmt::Write;
use std::process::ExitCode;

use rtlplan_automaton::{Automaton, TranslateOptions, parse_hoa, translate};
use rtlplan_planner::{PlannerModel, analyze};

/// Most declared uncontrollables `--all` enumerates (2^k lines per state).
const MAX_ALL_UNCONTROLLABLE: usize = 20;

#[derive(clap::Args)]
pub struct Args {
    /// A HOA file (state-based Büchi, explicit labels) or an LTL formula.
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
    let unc = names(&args.uncontrollable);
    let ctrl = names(&args.controllable);
    if ctrl.is_empty() {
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
    let aut = match load(&args.spec) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("rtlplan plan: {e}");
            return ExitCode::from(1);
        }
    };
    let u: Vec<&str> = unc.iter().map(String::as_str).collect();
    let c: Vec<&str> = ctrl.iter().map(String::as_str).collect();
    let model = match PlannerModel::new(aut, &u, &c) {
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
            out.push_str("}, ");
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
