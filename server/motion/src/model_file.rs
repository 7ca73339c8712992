//! The learned-motion file format (JSON, versioned), written by `rtlplan learn` and loaded
//! by scenarios.
//!
//! ```json
//! { "format": "rtlplan-motion", "version": 1, "name": "wipe_left", "kind": "periodic",
//!   "period_s": 11.3, "gain_per_s": 10.0, "basis": "fourier",
//!   "coefficients": [[x, y, z], ...],
//!   "orientation": { "mean_wxyz": [w, x, y, z], "coefficients": [[rx, ry, rz], ...] },
//!   "training": { "method": "...", "demos": 3, "rms_m": [...], "fit_rms_m": 0.001, ... } }
//! ```
//! `orientation` is optional (absent: the motion commands no orientation of its own): the
//! tool orientation along the phase, `q*(τ) = q̄ ⊗ exp(r(τ))` with q̄ = `mean_wxyz` and the
//! rotation vector r(τ) (rad) in the motion's `basis` (see `orientation`).
//! `coefficients[j]` multiplies basis function j of `basis` (see `curve`): for `fourier`
//! c0, cos 2πτ, sin 2πτ, cos 4πτ, ...; for `chebyshev` T_0(2τ−1), T_1(2τ−1), ...; τ ∈ [0, 1]
//! is the phase, advancing at 1/period_s. `kind` periodic requires basis fourier, open
//! requires chebyshev. `training` is informative and ignored on load.
//!
//! Owns (de)serialisation and validation; nothing else.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::MotionError;
use crate::curve::{Basis, Curve};
use crate::motion::{LearnedMotion, MotionKind};

pub const FORMAT: &str = "rtlplan-motion";
pub const VERSION: u32 = 1;

/// How a model was trained (informative).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrainingInfo {
    pub method: String,
    pub demos: usize,
    pub source: String,
    pub rms_m: Vec<f64>,
    pub fit_rms_m: f64,
    #[serde(default)]
    pub path_rms_m: Vec<f64>,
    /// DTW per aligned pair of each roll-out against its demonstration (m).
    #[serde(default)]
    pub dtw_m: Vec<f64>,
    /// Leave-one-out DTW per demonstration (m); empty with one demonstration.
    #[serde(default)]
    pub loo_dtw_m: Vec<f64>,
    pub train_seconds: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct OrientationV1 {
    mean_wxyz: [f64; 4],
    coefficients: Vec<[f64; 3]>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct FileV1 {
    format: String,
    version: u32,
    name: String,
    kind: MotionKind,
    period_s: f64,
    gain_per_s: f64,
    basis: Basis,
    coefficients: Vec<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    orientation: Option<OrientationV1>,
    #[serde(default)]
    training: Option<TrainingInfo>,
}

/// Serialises a motion (pretty JSON).
pub fn to_json(motion: &LearnedMotion, training: Option<TrainingInfo>) -> String {
    let file = FileV1 {
        format: FORMAT.into(),
        version: VERSION,
        name: motion.name.clone(),
        kind: motion.kind,
        period_s: motion.period_s,
        gain_per_s: motion.gain_per_s,
        basis: motion.curve.basis,
        coefficients: motion.curve.coefficients.clone(),
        orientation: motion.orientation.as_ref().map(|o| OrientationV1 {
            mean_wxyz: o.mean_wxyz,
            coefficients: o.curve.coefficients.clone(),
        }),
        training,
    };
    serde_json::to_string_pretty(&file).expect("plain data serialises")
}

/// Parses and validates a model; `path` names the source in errors.
pub fn from_json(text: &str, path: &str) -> Result<LearnedMotion, MotionError> {
    let err = |message: String| MotionError::ModelFile {
        path: path.to_string(),
        message,
    };
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| err(format!("not JSON: {e}")))?;
    if v.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
        return Err(err(format!("field \"format\" must be {FORMAT:?}")));
    }
    match v.get("version").and_then(|f| f.as_u64()) {
        Some(1) => {}
        Some(n) => {
            return Err(err(format!(
                "unsupported version {n} (this build reads version {VERSION})"
            )));
        }
        None => return Err(err("missing integer field \"version\"".into())),
    }
    let f: FileV1 = serde_json::from_value(v).map_err(|e| err(format!("{e}")))?;
    match (f.kind, f.basis) {
        (MotionKind::Periodic, Basis::Fourier) | (MotionKind::Open, Basis::Chebyshev) => {}
        (k, b) => return Err(err(format!("kind {k:?} does not go with basis {b:?}"))),
    }
    if f.coefficients.is_empty() || f.coefficients.len() > 1024 {
        return Err(err(format!(
            "\"coefficients\" must hold 1-1024 rows, has {}",
            f.coefficients.len()
        )));
    }
    if let Some(i) = f
        .coefficients
        .iter()
        .position(|c| !c.iter().all(|x| x.is_finite()))
    {
        return Err(err(format!("coefficients[{i}] is not finite")));
    }
    if !(f.period_s.is_finite() && f.period_s > 0.0) {
        return Err(err(format!("\"period_s\" must be > 0, is {}", f.period_s)));
    }
    if !(f.gain_per_s.is_finite() && f.gain_per_s > 0.0) {
        return Err(err(format!(
            "\"gain_per_s\" must be > 0, is {}",
            f.gain_per_s
        )));
    }
    if f.name.trim().is_empty() {
        return Err(err("\"name\" is empty".into()));
    }
    let orientation = match f.orientation {
        None => None,
        Some(o) => {
            if crate::orientation::quat_from_wxyz(&o.mean_wxyz).is_none() {
                return Err(err(
                    "\"orientation.mean_wxyz\" is not a finite non-zero quaternion".into(),
                ));
            }
            if o.coefficients.is_empty() || o.coefficients.len() > 1024 {
                return Err(err(format!(
                    "\"orientation.coefficients\" must hold 1-1024 rows, has {}",
                    o.coefficients.len()
                )));
            }
            if let Some(i) = o
                .coefficients
                .iter()
                .position(|c| !c.iter().all(|x| x.is_finite()))
            {
                return Err(err(format!("orientation.coefficients[{i}] is not finite")));
            }
            let n = o.mean_wxyz.iter().map(|v| v * v).sum::<f64>().sqrt();
            Some(crate::orientation::OrientationPath {
                mean_wxyz: o.mean_wxyz.map(|v| v / n),
                curve: Curve {
                    basis: f.basis,
                    coefficients: o.coefficients,
                },
            })
        }
    };
    Ok(LearnedMotion::new(
        f.name,
        f.kind,
        Curve {
            basis: f.basis,
            coefficients: f.coefficients,
        },
        f.period_s,
        f.gain_per_s,
    )
    .with_orientation(orientation))
}

/// Loads a model file.
pub fn load(path: &Path) -> Result<LearnedMotion, MotionError> {
    let text = std::fs::read_to_string(path).map_err(|source| MotionError::Io {
        path: path.display().to_string(),
        source,
    })?;
    from_json(&text, &path.display().to_string())
}

/// Saves a model file.
pub fn save(
    path: &Path,
    motion: &LearnedMotion,
    training: Option<TrainingInfo>,
) -> Result<(), MotionError> {
    std::fs::write(path, to_json(motion, training) + "\n").map_err(|source| MotionError::Io {
        path: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion() -> LearnedMotion {
        let coefficients = vec![[0.4, 0.0, 0.02], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]];
        LearnedMotion::new(
            "circle".into(),
            MotionKind::Periodic,
            Curve {
                basis: Basis::Fourier,
                coefficients,
            },
            4.0,
            10.0,
        )
    }

    #[test]
    fn round_trip() {
        let m = motion();
        let back = from_json(&to_json(&m, None), "mem").unwrap();
        assert_eq!(back.curve, m.curve);
        assert_eq!(back.period_s, 4.0);
        assert_eq!(back.orientation, None);
        let path = crate::orientation::OrientationPath {
            mean_wxyz: [0.0, 1.0, 0.0, 0.0],
            curve: Curve {
                basis: Basis::Fourier,
                coefficients: vec![[0.0, 0.0, 0.1], [0.05, 0.0, 0.0]],
            },
        };
        let m = motion().with_orientation(Some(path.clone()));
        let back = from_json(&to_json(&m, None), "mem").unwrap();
        assert_eq!(back.orientation, Some(path));
        let bad = to_json(&m, None).replace(
            "\"mean_wxyz\": [\n      0.0,\n      1.0",
            "\"mean_wxyz\": [\n      0.0,\n      0.0",
        );
        let e = from_json(&bad, "m.json").unwrap_err().to_string();
        assert!(e.contains("mean_wxyz") && e.contains("m.json"), "{e}");
    }

    #[test]
    fn errors_name_the_field() {
        let good = to_json(&motion(), None);
        let cases = [
            (good.replace("rtlplan-motion", "other"), "format"),
            (
                good.replace("\"version\": 1", "\"version\": 9"),
                "version 9",
            ),
            (
                good.replace("\"period_s\": 4.0", "\"period_s\": -1.0"),
                "period_s",
            ),
            (
                good.replace("\"fourier\"", "\"chebyshev\""),
                "does not go with",
            ),
            ("{".to_string(), "not JSON"),
        ];
        for (text, needle) in cases {
            let e = from_json(&text, "m.json").unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("m.json"), "{e}");
        }
    }
}
