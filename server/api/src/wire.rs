//! The JSON shapes clients see (docs/protocol.md): commands in, frames and notifications out.
//!
//! Owns [`Command`] (REST body and WS `command`), its validation against the live scenario
//! into a runner [`Control`], and the rendering of runtime frames and notifications into JSON
//! with names resolved. Pure functions; no I/O, no state.

use rtlplan_runtime::scenario::Source;
use rtlplan_runtime::{EventKind, Frame, Notification, Scenario, Session, frame::status};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use utoipa::ToSchema;

use crate::error::{ApiError, Detail};
use crate::rt::{Control, LoopStats, Pace, Published};

/// Version of the WebSocket protocol, sent in `hello`.
pub const PROTOCOL_VERSION: u32 = 1;

/// `"max"`: no pacing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum MaxWord {
    Max,
}

/// Speed factor: a number in [0.1, 100] or `"max"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum SpeedFactor {
    Times(f64),
    Max(MaxWord),
}

fn one_tick() -> u32 {
    1
}

/// A live-session command (REST `POST /api/session/commands`, WS `{"op":"command"}`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Command {
    /// Set or clear a user-driven uncontrollable proposition.
    Set {
        prop: String,
        value: bool,
    },
    /// A stain on the board centred at `center_m` (board-plane x, y) with extent `size_m`.
    PlaceStain {
        center_m: [f64; 2],
        size_m: [f64; 2],
    },
    ClearStain,
    /// Open the gripper: the held object (eraser, towel) drops.
    #[serde(alias = "drop_eraser")]
    DropObject,
    Push {
        force_n: [f64; 3],
        duration_s: f64,
    },
    Gesture,
    PersonEnters,
    PersonLeaves,
    TowelDries,
    Pause,
    Resume,
    /// Restart the live scenario from t = 0.
    Reset,
    /// Advance `ticks` 1 ms ticks (1..=10000) while paused.
    Step {
        #[serde(default = "one_tick")]
        ticks: u32,
    },
    Speed {
        factor: SpeedFactor,
    },
}

/// What a validated command turns into.
pub enum Planned {
    Control(Control<Session>),
    Reset,
}

/// Check `cmd` against the live scenario and build the runner control (`id` = ack id).
///
/// Every event is checked against the scenario's vocabulary ([`EventKind::applicable`], the
/// description's `events`): one that acts on nothing here (a gesture on the whiteboard) is a 422
/// `not_in_scenario`, and `set` takes only the propositions the user drives (a 422
/// `sensed_proposition` naming the environment model that senses the others).
pub fn plan_command(cmd: &Command, scenario: &Scenario, id: u64) -> Result<Planned, ApiError> {
    let event = |e: EventKind| -> Result<Planned, ApiError> {
        let applicable = EventKind::applicable(scenario);
        if !applicable.contains(&e.wire_name()) {
            let m = format!(
                "`{}` does not act on scenario `{}` (its events: {})",
                e.wire_name(),
                scenario.name,
                applicable.join(", ")
            );
            return Err(ApiError::invalid("not_in_scenario", m.clone())
                .with_details(vec![Detail::field("command.type", m)]));
        }
        e.validate().map_err(|m| {
            ApiError::invalid("invalid_command", m.clone())
                .with_details(vec![Detail::field("command", m)])
        })?;
        Ok(Planned::Control(Control::Event { id, event: e }))
    };
    match cmd {
        Command::Set { prop, value } => {
            let Some(i) = scenario.uncontrollable_id(prop) else {
                let known: Vec<&str> = scenario
                    .uncontrollable
                    .iter()
                    .map(|u| u.name.as_str())
                    .collect();
                let m = format!(
                    "`{prop}` is not an uncontrollable proposition of `{}` (known: {})",
                    scenario.name,
                    known.join(", ")
                );
                return Err(ApiError::invalid("unknown_proposition", m.clone())
                    .with_details(vec![Detail::field("command.prop", m)]));
            };
            let source = scenario.uncontrollable[usize::from(i)].source;
            if source != Source::User {
                let user: Vec<&str> = scenario
                    .uncontrollable
                    .iter()
                    .filter(|u| u.source == Source::User)
                    .map(|u| u.name.as_str())
                    .collect();
                let model = serde_json::to_value(source)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default();
                let m = format!(
                    "`{prop}` is sensed by the `{model}` environment model of `{}`, not set by the user: change the world with its event instead ({}); the user sets {}",
                    scenario.name,
                    EventKind::applicable(scenario).join(", "),
                    if user.is_empty() {
                        "nothing here".to_string()
                    } else {
                        user.join(", ")
                    }
                );
                return Err(ApiError::invalid("sensed_proposition", m.clone())
                    .with_details(vec![Detail::field("command.prop", m)]));
            }
            event(EventKind::Set {
                prop: i,
                value: *value,
            })
        }
        Command::PlaceStain { center_m, size_m } => event(EventKind::PlaceStain {
            center_m: *center_m,
            size_m: *size_m,
        }),
        Command::ClearStain => event(EventKind::ClearStain),
        Command::DropObject => event(EventKind::DropObject),
        Command::Push {
            force_n,
            duration_s,
        } => event(EventKind::Push {
            force_n: *force_n,
            duration_s: *duration_s,
        }),
        Command::Gesture => event(EventKind::Gesture),
        Command::PersonEnters => event(EventKind::PersonEnters),
        Command::PersonLeaves => event(EventKind::PersonLeaves),
        Command::TowelDries => event(EventKind::TowelDries),
        Command::Pause => Ok(Planned::Control(Control::Pause { id })),
        Command::Resume => Ok(Planned::Control(Control::Resume { id })),
        Command::Reset => Ok(Planned::Reset),
        Command::Step { ticks } => {
            if !(1..=10_000).contains(ticks) {
                let m = format!("step ticks {ticks} must be within 1..=10000");
                return Err(ApiError::invalid("invalid_command", m.clone())
                    .with_details(vec![Detail::field("command.ticks", m)]));
            }
            Ok(Planned::Control(Control::Step { id, ticks: *ticks }))
        }
        Command::Speed { factor } => {
            let pace = match factor {
                SpeedFactor::Max(_) => Pace::Max,
                SpeedFactor::Times(f)
                    if f.is_finite() && (Pace::MIN_FACTOR..=Pace::MAX_FACTOR).contains(f) =>
                {
                    Pace::Times(*f)
                }
                SpeedFactor::Times(f) => {
                    let m = format!("speed factor {f} must be within [0.1, 100] or \"max\"");
                    return Err(ApiError::invalid("invalid_command", m.clone())
                        .with_details(vec![Detail::field("command.factor", m)]));
                }
            };
            Ok(Planned::Control(Control::Speed { id, pace }))
        }
    }
}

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
];

/// The latest plan from `PlanChanged` notifications (prefix, cycle of automaton states).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Plan {
    pub prefix: Vec<u32>,
    pub cycle: Vec<u32>,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_parse_from_protocol_examples() {
        let c: Command =
            serde_json::from_str(r#"{"type":"set","prop":"right","value":true}"#).unwrap();
        assert_eq!(
            c,
            Command::Set {
                prop: "right".into(),
                value: true
            }
        );
        let c: Command = serde_json::from_str(r#"{"type":"speed","factor":"max"}"#).unwrap();
        assert_eq!(
            c,
            Command::Speed {
                factor: SpeedFactor::Max(MaxWord::Max)
            }
        );
        let c: Command = serde_json::from_str(r#"{"type":"speed","factor":2.5}"#).unwrap();
        assert_eq!(
            c,
            Command::Speed {
                factor: SpeedFactor::Times(2.5)
            }
        );
        let c: Command = serde_json::from_str(r#"{"type":"step"}"#).unwrap();
        assert_eq!(c, Command::Step { ticks: 1 });
        let c: Command = serde_json::from_str(r#"{"type":"drop_eraser"}"#).unwrap();
        assert_eq!(c, Command::DropObject);
        assert!(
            serde_json::from_str::<Command>(r#"{"type":"set","prop":"x","value":true,"extra":1}"#)
                .is_err()
        );
        assert!(serde_json::from_str::<Command>(r#"{"type":"fly"}"#).is_err());
        assert!(serde_json::from_str::<Command>(r#"{"type":"speed","factor":"fast"}"#).is_err());
    }
}
