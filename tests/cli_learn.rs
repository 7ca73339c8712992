//! `rtlplan learn` as a user runs it (issue 13): the one-line metrics JSON on stdout (per
//! demonstration `rms_m`, `dtw_m`, `shape_rms_m`, `period_error_s` / `goal_error_m`,
//! `orientation_error_deg`, the same under `loo`, `mean_pairwise_dtw_m`, `train_seconds`) and
//! the roll-outs of `--rollouts DIR` (`rollout_<i>.csv`, `loo_<i>.csv`): in the demonstration
//! CSV format, sampled at demo i's times, orientation filled, and re-measurable: the RMS and
//! DTW computed from a file against its demonstration are the figures the JSON reports. One
//! demonstration writes no leave-one-out files and reports `loo: null`; bad input exits 1 with
//! the file and line named.

use std::path::Path;
use std::process::Command;

use nalgebra::{UnitQuaternion, Vector3};
use rtlplan_motion::metrics::{dtw_per_pair_m, rms_m};
use rtlplan_motion::orientation::{angle_between, quat_from_wxyz};
use rtlplan_motion::{Demo, read_demos_csv, write_demos_csv};
use serde_json::Value;

/// Two demonstrations of a 6 s loop on the board, the tool tilting ±10° about base x along
/// it; the second 5 % slower, started an eighth of a loop later, 2 mm wider.
fn tilted_loops() -> Vec<Demo> {
    (0..2)
        .map(|d| {
            let period = 6.0 * (1.0 + 0.05 * d as f64);
            let (shift, r) = (0.125 * d as f64, 0.08 + 0.002 * d as f64);
            let n = 300;
            let t_s: Vec<f64> = (0..n).map(|k| period * k as f64 / (n - 1) as f64).collect();
            let th = |t: f64| std::f64::consts::TAU * (t / period + shift);
            let mut demo = Demo::new(
                t_s.clone(),
                t_s.iter()
                    .map(|&t| {
                        Vector3::new(0.45 + r * th(t).cos(), 0.1 + 0.7 * r * th(t).sin(), 0.05)
                    })
                    .collect(),
            );
            demo.quat_wxyz = t_s
                .iter()
                .map(|&t| {
                    let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.17 * th(t).sin())
                        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
                    [q.w, q.i, q.j, q.k]
                })
                .collect();
            demo
        })
        .collect()
}

fn learn(dir: &Path, csv: &Path, rollouts: &Path) -> (bool, Value, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rtlplan"))
        .args(["learn", &csv.display().to_string(), "--periodic", "--out"])
        .arg(dir.join("m.json"))
        .arg("--rollouts")
        .arg(rollouts)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let json = stdout
        .lines()
        .last()
        .and_then(|l| serde_json::from_str(l).ok())
        .unwrap_or(Value::Null);
    (
        out.status.success(),
        json,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn figure(json: &Value, key: &str, i: usize) -> f64 {
    json[key][i]
        .as_f64()
        .unwrap_or_else(|| panic!("{key}[{i}] in {json}"))
}

#[test]
fn rollout_files_and_the_metrics_line_agree() {
    let dir = std::env::temp_dir().join(format!("rtlplan-cli-learn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let demos = tilted_loops();
    let csv = dir.join("demos.csv");
    std::fs::write(&csv, write_demos_csv(&demos)).unwrap();
    let rollouts = dir.join("rollouts");
    let (ok, json, stderr) = learn(&dir, &csv, &rollouts);
    assert!(ok, "{stderr}");
    assert_eq!(json["kind"], "periodic", "{json}");
    for key in [
        "train_seconds",
        "evaluate_seconds",
        "mean_pairwise_dtw_m",
        "fit_rms_m",
    ] {
        assert!(
            json[key]
                .as_f64()
                .is_some_and(|v| v.is_finite() && v >= 0.0),
            "{key}: {json}"
        );
    }
    assert!(json["loo"].is_object(), "{json}");
    let header = std::fs::read_to_string(&csv).unwrap();
    let header = header.lines().next().unwrap();
    for (prefix, figs) in [("rollout", &json), ("loo", &json["loo"])] {
        for (i, demo) in demos.iter().enumerate() {
            let path = rollouts.join(format!("{prefix}_{i}.csv"));
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(
                text.lines().next(),
                Some(header),
                "{}: the demonstration CSV header",
                path.display()
            );
            let roll = read_demos_csv(&path).unwrap();
            assert_eq!(roll.len(), 1);
            let roll = &roll[0];
            // Sampled at the demonstration's times (from 0), starting at its first sample.
            assert_eq!(roll.t_s.len(), demo.t_s.len());
            for (a, b) in roll.t_s.iter().zip(&demo.t_s) {
                assert!(
                    (a - (b - demo.t_s[0])).abs() < 1e-6,
                    "{prefix}_{i}: t {a} vs {b}"
                );
            }
            assert!((roll.pos_m[0] - demo.pos_m[0]).norm() < 1e-6);
            // Re-measured from the file: the figures the JSON line reports (the CSV keeps 6
            // decimals: 1 µm).
            let rms = rms_m(&roll.pos_m, &demo.pos_m);
            let dtw = dtw_per_pair_m(&roll.pos_m, &demo.pos_m);
            assert!(
                (rms - figure(figs, "rms_m", i)).abs() < 2e-6,
                "{prefix}_{i}: RMS {rms} vs {figs}"
            );
            assert!(
                (dtw - figure(figs, "dtw_m", i)).abs() < 2e-6,
                "{prefix}_{i}: DTW {dtw} vs {figs}"
            );
            assert!(
                figure(figs, "shape_rms_m", i) < 0.003,
                "{prefix}_{i}: {figs}"
            );
            assert!(
                figure(figs, "period_error_s", i).abs() < 0.5,
                "{prefix}_{i}: {figs}"
            );
            assert!(
                figs["goal_error_m"][i].is_null(),
                "a loop has no goal: {figs}"
            );
            // Orientation columns filled: the learned tilt, within a few degrees of the demo's.
            assert_eq!(
                roll.quat_wxyz.len(),
                roll.t_s.len(),
                "{prefix}_{i}: orientation"
            );
            let worst = roll
                .quat_wxyz
                .iter()
                .zip(&demo.quat_wxyz)
                .map(|(a, b)| {
                    angle_between(&quat_from_wxyz(a).unwrap(), &quat_from_wxyz(b).unwrap())
                        .to_degrees()
                })
                .fold(0.0, f64::max);
            assert!(
                worst < 8.0,
                "{prefix}_{i}: roll-out orientation {worst}° off the demo's"
            );
            let ori = figure(figs, "orientation_error_deg", i);
            assert!(ori < 3.0, "{prefix}_{i}: orientation error {ori}°");
        }
        assert!(!rollouts.join(format!("{prefix}_2.csv")).exists());
    }

    // One demonstration: no leave-one-out figures or files.
    let one = dir.join("one.csv");
    std::fs::write(&one, write_demos_csv(&demos[..1])).unwrap();
    let single = dir.join("single");
    let (ok, json, stderr) = learn(&dir, &one, &single);
    assert!(ok, "{stderr}");
    assert!(json["loo"].is_null(), "{json}");
    assert!(single.join("rollout_0.csv").exists() && !single.join("loo_0.csv").exists());

    // A NaN: exit 1, the file and line named, nothing written.
    let bad = dir.join("bad.csv");
    let mut broken = demos[..1].to_vec();
    broken[0].pos_m[17].x = f64::NAN;
    std::fs::write(&bad, write_demos_csv(&broken)).unwrap();
    let none = dir.join("none");
    let (ok, _, stderr) = learn(&dir, &bad, &none);
    assert!(!ok, "a NaN was learned");
    // sample 17 is line 19 (after the header)
    assert!(
        stderr.contains("bad.csv:19") && stderr.contains("not finite"),
        "{stderr}"
    );
    assert!(!none.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
