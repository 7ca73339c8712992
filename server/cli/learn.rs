//! `rtlplan learn <demos.csv> [--periodic|--open] --out <model.json>`, and with
//! `--generate <pattern> [--seed N] [--demos K]` first writes the project's own seeded
//! demonstrations of a shipped pattern to `<demos.csv>`.
//!
//! Owns the command line of learning: arguments, progress on stderr, the one-line JSON
//! summary `{"rms_m": [...], "train_seconds": t}` on stdout, exit codes (0 ok, 1 failure,
//! 2 usage). The method itself is `rtlplan_motion::learn`'s.

use std::path::PathBuf;
use std::process::ExitCode;

use rtlplan_motion::generate::{self, Pattern};
use rtlplan_motion::model_file::{self, TrainingInfo};
use rtlplan_motion::{LearnOptions, MotionKind, learn, read_demos_csv, write_demos_csv};

#[derive(clap::Args)]
pub struct Args {
    /// Demonstrations CSV (columns demo_index,t,x,y,z,...); the output with --generate.
    pub demos: PathBuf,
    /// The motion is a periodic loop (Fourier reference).
    #[arg(long, conflicts_with = "open")]
    pub periodic: bool,
    /// The motion is an open stroke (Chebyshev reference).
    #[arg(long)]
    pub open: bool,
    /// Where to write the learned model (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Name of the motion (default: the model file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// Generate demonstrations of a shipped pattern first: wipe_left, wipe_right,
    /// wipe_legs, wipe_hands, wipe_back, stir.
    #[arg(long)]
    pub generate: Option<String>,
    /// Seed of the generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Number of generated demonstrations.
    #[arg(long, default_value_t = 3)]
    pub demos_count: usize,
    /// Fourier harmonics (periodic) .
    #[arg(long, default_value_t = 30)]
    pub harmonics: usize,
    /// Chebyshev degree (open).
    #[arg(long, default_value_t = 45)]
    pub degree: usize,
}

pub fn run(args: Args) -> ExitCode {
    let mut kind = match (args.periodic, args.open) {
        (true, _) => Some(MotionKind::Periodic),
        (_, true) => Some(MotionKind::Open),
        _ => None,
    };
    if let Some(name) = &args.generate {
        let pattern = match Pattern::from_name(name) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("rtlplan learn: {e}");
                return ExitCode::from(2);
            }
        };
        if kind.is_some_and(|k| k != pattern.kind()) {
            eprintln!(
                "rtlplan learn: pattern {name} is {:?}, not {:?}",
                pattern.kind(),
                kind.unwrap()
            );
            return ExitCode::from(2);
        }
        kind = Some(pattern.kind());
        let demos = match generate::generate(pattern, args.demos_count, args.seed) {
            Ok(d) => d,
            Err(e) => {
                eprintln!("rtlplan learn: {e}");
                return ExitCode::from(2);
            }
        };
        if let Err(e) = std::fs::write(&args.demos, write_demos_csv(&demos)) {
            eprintln!("rtlplan learn: cannot write {}: {e}", args.demos.display());
            return ExitCode::from(1);
        }
        eprintln!(
            "generated {} demonstration(s) of {name} (seed {}) into {}",
            demos.len(),
            args.seed,
            args.demos.display()
        );
    }
    let demos = match read_demos_csv(&args.demos) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("rtlplan learn: {e}");
            return ExitCode::from(1);
        }
    };
    let kind = kind.unwrap_or_else(|| {
        // the rule teach mode uses: closed when every demo ends near its start
        let k = rtlplan_runtime::learned::guess_kind(&demos);
        eprintln!("neither --periodic nor --open: the demonstrations look {k:?}");
        k
    });
    let name = args.name.clone().unwrap_or_else(|| {
        args.out
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "motion".into())
    });
    let options = LearnOptions {
        harmonics: args.harmonics,
        degree: args.degree,
        ..LearnOptions::new(kind)
    };
    let (motion, report) = match learn(&name, &demos, &options, &mut |line| eprintln!("{line}")) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("rtlplan learn: {e}");
            return ExitCode::from(1);
        }
    };
    let training = TrainingInfo {
        method: match kind {
            MotionKind::Periodic => format!(
                "phase-aligned penalised Fourier fit, {} harmonics",
                options.harmonics
            ),
            MotionKind::Open => format!(
                "phase-aligned penalised Chebyshev fit, degree {}",
                options.degree
            ),
        },
        demos: demos.len(),
        source: args.demos.display().to_string(),
        rms_m: report.rms_m.clone(),
        fit_rms_m: report.fit_rms_m,
        path_rms_m: report.path_rms_m.clone(),
        train_seconds: report.train_seconds,
    };
    if let Err(e) = model_file::save(&args.out, &motion, Some(training)) {
        eprintln!("rtlplan learn: {e}");
        return ExitCode::from(1);
    }
    eprintln!("wrote {}", args.out.display());
    println!(
        "{}",
        serde_json::json!({ "rms_m": report.rms_m, "train_seconds": report.train_seconds })
    );
    ExitCode::SUCCESS
}
