//! `rtlplan check <formula> --uncontrollable a,b --controllable c,d`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// The specification formula (or, later, a scenario file).
    pub spec: String,
}

pub fn run(args: Args) -> ExitCode {
    eprintln!("check: not implemented yet ({})", args.spec);
    ExitCode::from(2)
}
