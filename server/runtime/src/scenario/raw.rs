//! The scenario file's shapes as serde reads them (`deny_unknown_fields`, spans kept where
//! errors need them), before any validation.
//!
//! Owns the raw TOML shapes only. Must not validate: [`super::validate`] turns them into a
//! [`super::Scenario`].

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

use super::schema::{BoardSpec, EnvironmentSpec, MotionParams, Rates, RobotSpec};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) formula: Spanned<String>,
    #[serde(default)]
    pub(super) assume: Vec<Spanned<String>>,
    #[serde(default)]
    pub(super) rates: Rates,
    #[serde(default)]
    pub(super) uncontrollable: Vec<RawUncontrollable>,
    #[serde(default)]
    pub(super) controllable: Vec<RawBehaviour>,
    #[serde(default)]
    pub(super) safety: Vec<RawSafety>,
    pub(super) scene: rtlplan_robot::Scene,
    pub(super) board: Option<BoardSpec>,
    #[serde(default)]
    pub(super) points: BTreeMap<String, [f64; 3]>,
    #[serde(default)]
    pub(super) environment: EnvironmentSpec,
    #[serde(default)]
    pub(super) motion: MotionParams,
    pub(super) robot: RobotSpec,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawUncontrollable {
    pub(super) name: String,
    pub(super) source: String,
    #[serde(default)]
    pub(super) initial: bool,
    pub(super) group: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBehaviour {
    pub(super) name: String,
    pub(super) behaviour: String,
    pub(super) motion: Option<String>,
    pub(super) tolerance_m: Option<f64>,
    pub(super) target: Option<String>,
    pub(super) offset_m: Option<[f64; 3]>,
    pub(super) epsilon_m: Option<f64>,
    pub(super) v_u_mps: Option<f64>,
    pub(super) gripper: Option<String>,
    pub(super) stripe_m: Option<f64>,
    pub(super) speed_mps: Option<f64>,
    pub(super) coverage: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSafety {
    pub(super) name: String,
    pub(super) kind: String,
    pub(super) point_m: Option<[f64; 3]>,
    pub(super) normal: Option<[f64; 3]>,
    pub(super) depth_m: Option<f64>,
    pub(super) min_m: Option<[f64; 3]>,
    pub(super) max_m: Option<[f64; 3]>,
    pub(super) center_m: Option<[f64; 3]>,
    pub(super) radius_m: Option<f64>,
    #[serde(default)]
    pub(super) follows_person: bool,
}
