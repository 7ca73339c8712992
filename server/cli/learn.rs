//! `rtlplan learn <demos.csv> [--periodic|--open] --out <model.json> [--rollouts DIR]`, and
//! with `--generate <pattern> [--seed N] [--demos K]` first writes the project's own seeded
//! demonstrations of a shipped pattern to `<demos.csv>`.
//!
//! Owns the command line of learning: arguments, progress and per-demonstration figures on
//! stderr, the one-line JSON summary on stdout (per demonstration `rms_m`, `dtw_m`,
//! `shape_rms_m`, `goal_error_m` / `period_error_s`, `orientation_error_deg`; `loo` with the
//! same figures from the leave-one-out models; `mean_pairwise_dtw_m` between the
//! demonstrations; `train_seconds`, `evaluate_seconds`), the roll-out CSVs
//! (`DIR/rollout_<i>.csv`, `DIR/loo_<i>.csv`, the demonstration CSV format), exit codes
//! (0 ok, 1 failure, 2 usage). The method itself is `rtlplan_motion::learn`'s.

use std::path::PathBuf;
use std::process::ExitCode;

use rtlplan_motion::generate::{self, Pattern};
use rtlplan_motion::learn::DemoFigures;
use rtlplan_motion::metrics::mean_pairwise_dtw_m;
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
    /// Write the roll-outs of the learned field (rollout_<i>.csv, and loo_<i>.csv with 2 or
    /// more demonstrations) into this directory (created if missing).
    #[arg(long)]
    pub rollouts: Option<PathBuf>,
}

/// The figures of several demonstrations as JSON arrays (null where a figure does not apply).
fn figures_json(figs: &[DemoFigures]) -> serde_json::Value {
    serde_json::json!({
        "rms_m": figs.iter().map(|f| f.rms_m).collect::<Vec<_>>(),
        "dtw_m": figs.iter().map(|f| f.dtw_m).collect::<Vec<_>>(),
        "shape_rms_m": figs.iter().map(|f| f.shape_rms_m).collect::<Vec<_>>(),
        "goal_error_m": figs.iter().map(|f| f.goal_error_m).collect::<Vec<_>>(),
        "period_error_s": figs.iter().map(|f| f.period_error_s).collect::<Vec<_>>(),
        "orientation_error_deg": figs.iter().map(|f| f.orientation_error_deg).collect::<Vec<_>>(),
    })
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
                "autonomous DS around a phase-aligned penalised Fourier fit, {} harmonics",
                options.harmonics
            ),
            MotionKind::Open => format!(
                "autonomous DS around a phase-aligned penalised Chebyshev fit, degree {}",
                options.degree
            ),
        },
        demos: demos.len(),
        source: args.demos.display().to_string(),
        rms_m: report.rms_m.clone(),
        fit_rms_m: report.fit_rms_m,
        path_rms_m: report.path_rms_m.clone(),
        dtw_m: report.per_demo.iter().map(|f| f.dtw_m).collect(),
        loo_dtw_m: report.leave_one_out.iter().map(|f| f.dtw_m).collect(),
        train_seconds: report.train_seconds,
    };
    if let Err(e) = model_file::save(&args.out, &motion, Some(training)) {
        eprintln!("rtlplan learn: {e}");
        return ExitCode::from(1);
    }
    eprintln!("wrote {}", args.out.display());
    if let Some(dir) = &args.rollouts {
        let write = |file: String, demo: &rtlplan_motion::Demo| -> Result<(), String> {
            let path = dir.join(file);
            std::fs::write(&path, write_demos_csv(std::slice::from_ref(demo)))
                .map_err(|e| format!("cannot write {}: {e}", path.display()))
        };
        let result = std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))
            .and_then(|()| {
                for (i, r) in report.rollouts.iter().enumerate() {
                    write(format!("rollout_{i}.csv"), r)?;
                }
                for (i, r) in report.loo_rollouts.iter().enumerate() {
                    write(format!("loo_{i}.csv"), r)?;
                }
                Ok(())
            });
        if let Err(e) = result {
            eprintln!("rtlplan learn: {e}");
            return ExitCode::from(1);
        }
        eprintln!(
            "wrote {} roll-out(s) and {} leave-one-out roll-out(s) into {}",
            report.rollouts.len(),
            report.loo_rollouts.len(),
            dir.display()
        );
    }
    let positions: Vec<&[_]> = demos.iter().map(|d| &d.pos_m[..]).collect();
    let mut summary = figures_json(&report.per_demo);
    summary["kind"] = serde_json::json!(kind);
    summary["loo"] = if report.leave_one_out.is_empty() {
        serde_json::Value::Null
    } else {
        figures_json(&report.leave_one_out)
    };
    summary["mean_pairwise_dtw_m"] = serde_json::json!(mean_pairwise_dtw_m(&positions));
    summary["fit_rms_m"] = serde_json::json!(report.fit_rms_m);
    summary["train_seconds"] = serde_json::json!(report.train_seconds);
    summary["evaluate_seconds"] = serde_json::json!(report.evaluate_seconds);
    println!("{summary}");
    ExitCode::SUCCESS
}
