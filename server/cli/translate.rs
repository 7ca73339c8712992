//! `rtlplan translate '<formula>' [--format hoa|dot|json|stats]`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// The LTL formula, in Spot's syntax.
    pub formula: String,
}

pub fn run(args: Args) -> ExitCode {
    eprintln!("translate: not implemented yet ({})", args.formula);
    ExitCode::from(2)
}
