//! The JSON shapes clients see (docs/protocol.md): commands in, frames and notifications out.
//!
//! Owns the rendering of runtime frames and notifications into JSON with names resolved and
//! the session state; commands in are `crate::command`'s ([`Command`], [`plan_command`]),
//! re-exported here. Pure functions; no I/O, no state.

use rtlplan_runtime::{EventKind, Frame, Notification, Scenario, frame::status};
use serde::Serialize;
use serde_json::{Map, Value, json};
use utoipa::ToSchema;

use crate::rt::{LoopStats, Pace, Published};

pub use crate::command::{Command, Planned, plan_command};

/// Version of the WebSocket protocol, sent in `hello`.
pub const PROTOCOL_VERSION: u32 = 1;

pub fn pace_json(p: Pace) -> Value {
    match p {
        Pace::Times(f) => json!(f),
        Pace::Max => json!("max"),
    }
}

/// Names of the propositions and behaviours, in bit / index order.
#[derive(Clone, Debug, Default)]
pub struct Names {
    pub uncontrollable: Vec<String>,
    pub controllable: Vec<String>,
    /// Safety sets, in the order of `Frame::cbf` (the description's `cbf_names`).
    pub cbf: Vec<String>,
}

impl Names {
    pub fn of(s: &Scenario) -> Names {
        Names {
            uncontrollable: s.uncontrollable.iter().map(|u| u.name.clone()).collect(),
            controllable: s.controllable.iter().map(|b| b.name.clone()).collect(),
            cbf: Vec::new(),
        }
    }

    /// With the safety-set names of the description.
    pub fn with_cbf(mut self, cbf: Vec<String>) -> Names {
        self.cbf = cbf;
        self
    }

    fn bits(names: &[String], bits: u64) -> Vec<&str> {
        names
            .iter()
            .enumerate()
            .filter(|(i, _)| *i < 64 && bits & (1u64 << i) != 0)
            .map(|(_, n)| n.as_str())
            .collect()
    }

    fn behaviour(&self, b: Option<u16>) -> Value {
        match b.and_then(|i| self.controllable.get(usize::from(i))) {
            Some(n) => json!(n),
            None => Value::Null,
        }
    }
}

const STATUS_NAMES: &[(u32, &str)] = &[
    (status::DEADLOCK, "deadlock"),
    (status::REPLANNED, "replanned"),
    (status::MIXING, "mixing"),
    (status::DEADLINE_MISSED, "deadline_missed"),
    (status::QP_FALLBACK, "qp_fallback"),
    (status::NON_FINITE, "non_finite"),
    (status::UNSAFE, "unsafe"),
    (status::PUSHING, "pushing"),
    (status::GRIPPER_CLOSED, "gripper_closed"),
    (status::PERSON_PRESENT, "person_present"),
    (status::TEACH, "teach"),
    (status::RECORDING, "recording"),
    (status::OFF_PLAN, "off_plan"),
];

/// The latest plan from `PlanChanged` notifications (prefix, cycle of automaton states;
/// `strategy_walk`: the Büchi strategy's walk, else Algorithm 1's plan).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Plan {
    pub prefix: Vec<u32>,
    pub cycle: Vec<u32>,
    pub strategy_walk: bool,
}

/// The `frame` message: the runtime frame verbatim plus names, plan, pacing and loop stats.
pub fn frame_json(p: &Published<Frame>, seq: u64, names: &Names, plan: &Plan) -> Value {
    let f = &p.frame;
    let mut m = match serde_json::to_value(f) {
        Ok(Value::Object(m)) => m,
        _ => Map::new(),
    };
    m.insert("op".into(), json!("frame"));
    // Only the scenario's safety sets, as a list (in `cbf_names` order) and by name.
    let n = usize::from(f.cbf_count).min(f.cbf.len());
    m.insert("cbf".into(), json!(&f.cbf[..n]));
    let sets: Map<String, Value> = names
        .cbf
        .iter()
        .zip(&f.cbf[..n])
        .map(|(k, v)| (k.clone(), json!(v)))
        .collect();
    m.insert("cbf_sets".into(), Value::Object(sets));
    m.insert("seq".into(), json!(seq));
    m.insert("paused".into(), json!(p.paused));
    m.insert("faulted".into(), json!(p.faulted));
    m.insert("speed".into(), pace_json(p.pace));
    let b = if f.behaviour >= 0 {
        Some(f.behaviour as u16)
    } else {
        None
    };
    m.insert("behaviour_name".into(), names.behaviour(b));
    m.insert(
        "sigma_u_names".into(),
        json!(Names::bits(&names.uncontrollable, f.sigma_u)),
    );
    m.insert(
        "sigma_c_names".into(),
        json!(Names::bits(&names.controllable, f.sigma_c)),
    );
    let flags: Vec<&str> = STATUS_NAMES
        .iter()
        .filter(|(b, _)| f.status & b != 0)
        .map(|(_, n)| *n)
        .collect();
    m.insert("status_flags".into(), json!(flags));
    m.insert("plan".into(), json!(plan));
    m.insert("loop".into(), json!(p.stats));
    Value::Object(m)
}

/// The `notification` message: the runtime notification verbatim plus resolved names.
pub fn notification_json(n: &Notification, names: &Names) -> Value {
    let mut m = match serde_json::to_value(n) {
        Ok(Value::Object(m)) => m,
        _ => Map::new(),
    };
    // The runtime tags with `type`; clients switch on `op` first, then `kind`.
    if let Some(t) = m.remove("type") {
        m.insert("kind".into(), t);
    }
    m.insert("op".into(), json!("notification"));
    match n {
        Notification::PlanChanged { behaviour, .. } => {
            m.insert("behaviour_name".into(), names.behaviour(*behaviour));
        }
        Notification::BehaviourSwitched { from, to, .. } => {
            m.insert("from_name".into(), names.behaviour(*from));
            m.insert("to_name".into(), names.behaviour(*to));
        }
        Notification::PropositionChanged { prop, .. } => {
            m.insert(
                "prop_name".into(),
                json!(names.uncontrollable.get(usize::from(*prop))),
            );
        }
        Notification::Event {
            event: EventKind::Set { prop, .. },
            ..
        } => {
            m.insert(
                "prop_name".into(),
                json!(names.uncontrollable.get(usize::from(*prop))),
            );
        }
        Notification::DeadlineMissed { behaviour, .. } => {
            m.insert("behaviour_name".into(), names.behaviour(Some(*behaviour)));
        }
        _ => {}
    }
    Value::Object(m)
}

/// `GET /api/session` and the `session` field of `hello`.
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct SessionState {
    pub scenario: String,
    pub generation: u64,
    pub paused: bool,
    pub faulted: bool,
    /// Number, or `"max"`.
    #[schema(value_type = Object)]
    pub speed: Value,
    pub sim_time_s: f64,
    pub behaviour: Option<String>,
    pub automaton_state: u32,
    pub sigma_u: Vec<String>,
    pub sigma_c: Vec<String>,
    #[serde(rename = "loop")]
    pub loop_stats: LoopStats,
}

pub fn session_state(p: &Published<Frame>, scenario: &str, names: &Names) -> SessionState {
    let f = &p.frame;
    let b = if f.behaviour >= 0 {
        names.controllable.get(f.behaviour as usize).cloned()
    } else {
        None
    };
    SessionState {
        scenario: scenario.to_string(),
        generation: p.generation,
        paused: p.paused,
        faulted: p.faulted,
        speed: pace_json(p.pace),
        sim_time_s: f.sim_time_s,
        behaviour: b,
        automaton_state: f.automaton_state,
        sigma_u: Names::bits(&names.uncontrollable, f.sigma_u)
            .into_iter()
            .map(String::from)
            .collect(),
        sigma_c: Names::bits(&names.controllable, f.sigma_c)
            .into_iter()
            .map(String::from)
            .collect(),
        loop_stats: p.stats,
    }
}
