//! The static description of a session, sent once to each client.
//!
//! Owns the [`Description`] shape: propositions (name, kind, source or behaviour, bit), the
//! behaviours' parameters, the automaton as GUI JSON, the scene geometry and safety sets, and
//! the loop rates. Built from the compiled scenario; never changes during a run.

use serde::Serialize;

use rtlplan_automaton::AutomatonJson;
use rtlplan_planner::Analysis;

use crate::scenario::{Behaviour, MotionParams, RobotSpec, SafetySet, SceneSpec, Source};

#[derive(Clone, Debug, Serialize)]
pub struct Description {
    pub scenario: String,
    pub description: String,
    pub formula: String,
    /// Uncontrollable first (bit i of σ_u), then controllable (bit i of σ_c).
    pub propositions: Vec<PropositionInfo>,
    pub behaviours: Vec<Behaviour>,
    pub automaton: AutomatonJson,
    pub analysis: Analysis,
    pub scene: SceneSpec,
    pub safety: Vec<SafetySet>,
    /// Names of the safety sets, in the order of `Frame::cbf`.
    pub cbf_names: Vec<String>,
    /// The event kinds that act on this scenario (`EventKind`'s wire tags, e.g.
    /// `drop_object`); others are accepted and ignored.
    pub events: Vec<&'static str>,
    pub motion: MotionParams,
    pub rates: RatesInfo,
    pub robot: RobotSpec,
}

#[derive(Clone, Debug, Serialize)]
pub struct PropositionInfo {
    pub name: String,
    /// `uncontrollable` or `controllable`.
    pub kind: &'static str,
    /// Bit in σ_u (uncontrollable) or σ_c (controllable).
    pub bit: u32,
    pub source: Option<Source>,
    /// Behaviour type of a controllable: track, reach, cover, hold.
    pub behaviour: Option<&'static str>,
    pub group: Option<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct RatesInfo {
    pub planner_hz: u32,
    pub motion_hz: u32,
    pub controller_hz: u32,
    pub sim_hz: u32,
    pub trace_hz: u32,
}
