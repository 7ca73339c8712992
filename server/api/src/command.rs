//! Live commands in: [`Command`], the wire form of the runtime's one vocabulary
//! (`rtlplan_runtime::vocabulary`): REST `POST /api/session/commands`, the WebSocket `command`
//! and the Foxglove `/commands` channel decode through its rows, and the OpenAPI schema of
//! `Command` is generated from them; [`plan_command`] checks a command against its ranges and
//! the live scenario and builds the runner [`Control`].
//!
//! Owns the decoding, the schema and the check. Must not render frames (`crate::wire`) or
//! apply anything (the runner and the session do).

use rtlplan_runtime::scenario::Source;
use rtlplan_runtime::vocabulary::{Arg, ArgType, Word, WordClass};
use rtlplan_runtime::{EventKind, Scenario, Session};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use utoipa::ToSchema;
use utoipa::openapi::RefOr;
use utoipa::openapi::schema::{
    AdditionalProperties, ArrayBuilder, ObjectBuilder, OneOfBuilder, Schema, Type,
};

use crate::error::{ApiError, Detail};
use crate::rt::{Control, Pace};

/// A live command (REST `POST /api/session/commands`, the WebSocket `{"op":"command"}`, the
/// Foxglove `/commands` channel): `{"type": <wire word>, <its arguments>}`, read through the
/// runtime's one vocabulary (`rtlplan_runtime::vocabulary::VOCABULARY`): the word's row names its arguments, their JSON
/// types and defaults (and [`plan_command`] checks their ranges from it); the OpenAPI schema
/// is derived from the same rows. Decoding refuses an unknown word or field, a wrong type
/// and a missing argument (a 422 `invalid_body` over REST, like any malformed body).
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    pub word: &'static Word,
    /// The arguments given, in the row's order (left-out ones take the row's default).
    given: Vec<(&'static str, ArgValue)>,
}

/// One argument's value as sent.
#[derive(Clone, Debug, PartialEq)]
enum ArgValue {
    Text(String),
    Flag(bool),
    Numbers(Vec<f64>),
    /// `"max"` (a `number_or_max` argument).
    Max,
}

fn type_text(t: ArgType) -> &'static str {
    match t {
        ArgType::Proposition => "a proposition name (string)",
        ArgType::Bool => "true or false",
        ArgType::Number => "a number",
        ArgType::Integer => "a whole number",
        ArgType::Vec2 => "[x, y] (two numbers)",
        ArgType::Vec3 => "[x, y, z] (three numbers)",
        ArgType::NumberOrMax => "a number or \"max\"",
    }
}

impl ArgValue {
    fn of(a: &Arg, v: &Value) -> Option<ArgValue> {
        let numbers = |n: usize| {
            let xs: Option<Vec<f64>> = v.as_array()?.iter().map(Value::as_f64).collect();
            xs.filter(|xs| xs.len() == n).map(ArgValue::Numbers)
        };
        match a.ty {
            ArgType::Proposition => v.as_str().map(|s| ArgValue::Text(s.to_string())),
            ArgType::Bool => v.as_bool().map(ArgValue::Flag),
            ArgType::Number => v.as_f64().map(|x| ArgValue::Numbers(vec![x])),
            ArgType::Integer => v
                .as_u64()
                .filter(|&n| n <= u64::from(u32::MAX))
                .map(|n| ArgValue::Numbers(vec![n as f64])),
            ArgType::Vec2 => numbers(2),
            ArgType::Vec3 => numbers(3),
            ArgType::NumberOrMax => match v {
                Value::String(s) if s == "max" => Some(ArgValue::Max),
                _ => v.as_f64().map(|x| ArgValue::Numbers(vec![x])),
            },
        }
    }

    fn to_json(&self) -> Value {
        match self {
            ArgValue::Text(s) => json!(s),
            ArgValue::Flag(b) => json!(b),
            ArgValue::Numbers(v) if v.len() == 1 => json!(v[0]),
            ArgValue::Numbers(v) => json!(v),
            ArgValue::Max => json!("max"),
        }
    }
}

impl Command {
    /// Read `{"type": ..., args}` through the vocabulary (see [`Command`]).
    pub fn decode(mut map: Map<String, Value>) -> Result<Command, String> {
        let words = || Word::wire_words().join(", ");
        let tag = match map.remove("type") {
            Some(Value::String(t)) => t,
            Some(_) => return Err("`type` must be a string".into()),
            None => return Err(format!("missing field `type` (one of {})", words())),
        };
        let word = Word::by_wire(&tag)
            .ok_or_else(|| format!("unknown command type `{tag}`, expected one of {}", words()))?;
        if let Some(k) = map.keys().find(|k| word.arg(k).is_none()) {
            let names: Vec<&str> = word.args.iter().map(|a| a.name).collect();
            return Err(format!(
                "unknown field `{k}` of `{}`, expected {}",
                word.wire,
                if names.is_empty() {
                    "no fields".to_string()
                } else {
                    names.join(", ")
                }
            ));
        }
        let mut given = Vec::new();
        for a in word.args {
            match map.remove(a.name) {
                None if a.default.is_some() => {}
                None => return Err(format!("missing field `{}` of `{}`", a.name, word.wire)),
                Some(v) => {
                    let value = ArgValue::of(a, &v).ok_or_else(|| {
                        format!(
                            "`{}` of `{}` must be {}",
                            a.name,
                            word.wire,
                            type_text(a.ty)
                        )
                    })?;
                    given.push((a.name, value));
                }
            }
        }
        Ok(Command { word, given })
    }

    fn value(&self, name: &str) -> Option<&ArgValue> {
        self.given.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }

    /// The numbers of argument `name`, or its default (both components of a `vec2`).
    fn numbers(&self, a: &Arg) -> Option<Vec<f64>> {
        match self.value(a.name) {
            Some(ArgValue::Numbers(v)) => Some(v.clone()),
            Some(_) => None,
            None => a.default.map(|d| match a.ty {
                ArgType::Vec2 => vec![d, d],
                _ => vec![d],
            }),
        }
    }

    /// The command as JSON with every argument (defaults filled in) and `kind` instead of
    /// `type`: [`EventKind`]'s serde form once `prop` is the proposition's index.
    fn event_json(&self, prop: Option<u16>) -> Value {
        let mut m = Map::new();
        m.insert("kind".into(), json!(self.word.wire));
        for a in self.word.args {
            let v = match (a.ty, self.value(a.name)) {
                (ArgType::Proposition, _) => json!(prop),
                (_, Some(v)) => v.to_json(),
                (ArgType::Bool, None) => json!(a.default.is_some_and(|d| d != 0.0)),
                (_, None) => ArgValue::Numbers(self.numbers(a).unwrap_or_default()).to_json(),
            };
            m.insert(a.name.into(), v);
        }
        Value::Object(m)
    }
}

impl<'de> Deserialize<'de> for Command {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Command, D::Error> {
        let map = Map::<String, Value>::deserialize(d)?;
        Command::decode(map).map_err(serde::de::Error::custom)
    }
}

impl Serialize for Command {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = Map::new();
        m.insert("type".into(), json!(self.word.wire));
        for (n, v) in &self.given {
            m.insert((*n).into(), v.to_json());
        }
        Value::Object(m).serialize(s)
    }
}

impl utoipa::PartialSchema for Command {
    /// One object per wire word of the vocabulary: its `type`, its arguments with their
    /// JSON types, ranges and defaults, nothing else.
    fn schema() -> RefOr<Schema> {
        let number = |a: &Arg, ty: Type| {
            ObjectBuilder::new()
                .schema_type(ty)
                .minimum(a.min)
                .maximum(a.max)
        };
        let mut one = OneOfBuilder::new();
        for tag in Word::wire_words() {
            let w = Word::by_wire(tag).expect("a wire word has a row");
            let mut o = ObjectBuilder::new()
                .schema_type(Type::Object)
                .title(Some(tag))
                .description(Some(w.help))
                .property(
                    "type",
                    ObjectBuilder::new()
                        .schema_type(Type::String)
                        .enum_values(Some([tag])),
                )
                .required("type")
                .additional_properties(Some(AdditionalProperties::FreeForm(false)));
            for a in w.args {
                let unit = if a.unit.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", a.unit)
                };
                let s: RefOr<Schema> = match a.ty {
                    ArgType::Proposition => ObjectBuilder::new().schema_type(Type::String).into(),
                    ArgType::Bool => ObjectBuilder::new().schema_type(Type::Boolean).into(),
                    ArgType::Number => number(a, Type::Number).into(),
                    ArgType::Integer => number(a, Type::Integer).into(),
                    ArgType::Vec2 | ArgType::Vec3 => {
                        let n = if a.ty == ArgType::Vec2 { 2 } else { 3 };
                        let item = if a.ty == ArgType::Vec2 {
                            number(a, Type::Number)
                        } else {
                            ObjectBuilder::new().schema_type(Type::Number)
                        };
                        ArrayBuilder::new()
                            .items(item)
                            .min_items(Some(n))
                            .max_items(Some(n))
                            .into()
                    }
                    ArgType::NumberOrMax => OneOfBuilder::new()
                        .item(number(a, Type::Number))
                        .item(
                            ObjectBuilder::new()
                                .schema_type(Type::String)
                                .enum_values(Some(["max"])),
                        )
                        .into(),
                };
                let s = match s {
                    RefOr::T(mut schema) => {
                        if let Schema::Object(o) = &mut schema {
                            o.description = Some(format!("{}{unit}", a.name));
                        }
                        RefOr::T(schema)
                    }
                    r => r,
                };
                o = o.property(a.name, s);
                if a.default.is_none() {
                    o = o.required(a.name);
                }
            }
            one = one.item(o);
        }
        one.into()
    }
}

impl ToSchema for Command {
    fn name() -> std::borrow::Cow<'static, str> {
        "Command".into()
    }
}

/// What a validated command turns into.
pub enum Planned {
    Control(Control<Session>),
    Reset,
}

fn invalid(path: &str, m: String) -> ApiError {
    ApiError::invalid("invalid_command", m.clone()).with_details(vec![Detail::field(path, m)])
}

/// Check `cmd` against the live scenario and build the runner control (`id` = ack id).
///
/// Every event is checked against the scenario's vocabulary ([`EventKind::applicable`], the
/// description's `events`): one that acts on nothing here (a gesture on the whiteboard) is a 422
/// `not_in_scenario`, and `set` takes only the propositions the user drives (a 422
/// `sensed_proposition` naming the environment model that senses the others). Every numeric
/// argument is checked against its range in the vocabulary (422 `invalid_command` at
/// `command.<arg>`). Events become [`EventKind`]s through its serde form.
pub fn plan_command(cmd: &Command, scenario: &Scenario, id: u64) -> Result<Planned, ApiError> {
    let w = cmd.word;
    if w.class == WordClass::Event {
        let applicable = EventKind::applicable(scenario);
        if !applicable.contains(&w.wire) {
            let m = format!(
                "`{}` does not act on scenario `{}` (its events: {})",
                w.wire,
                scenario.name,
                applicable.join(", ")
            );
            return Err(ApiError::invalid("not_in_scenario", m.clone())
                .with_details(vec![Detail::field("command.type", m)]));
        }
    }
    for a in w.args {
        if let Some(v) = cmd.numbers(a) {
            a.check(&v)
                .map_err(|m| invalid(&format!("command.{}", a.name), m))?;
        }
    }
    if w.class == WordClass::Event {
        let prop = match cmd.value("prop") {
            Some(ArgValue::Text(p)) => Some(user_proposition(p, scenario)?),
            _ => None,
        };
        let event: EventKind = serde_json::from_value(cmd.event_json(prop))
            .map_err(|e| ApiError::internal(format!("`{}` is not an event: {e}", w.wire)))?;
        event.validate().map_err(|m| invalid("command", m))?;
        return Ok(Planned::Control(Control::Event { id, event }));
    }
    let number = |name: &str| {
        w.arg(name)
            .and_then(|a| cmd.numbers(a))
            .map_or(0.0, |v| v[0])
    };
    match w.wire {
        "pause" => Ok(Planned::Control(Control::Pause { id })),
        "resume" => Ok(Planned::Control(Control::Resume { id })),
        "reset" => Ok(Planned::Reset),
        "step" => Ok(Planned::Control(Control::Step {
            id,
            ticks: number("ticks") as u32,
        })),
        "speed" => {
            let pace = match cmd.value("factor") {
                Some(ArgValue::Max) => Pace::Max,
                _ => Pace::Times(number("factor")),
            };
            Ok(Planned::Control(Control::Speed { id, pace }))
        }
        other => Err(ApiError::internal(format!(
            "the vocabulary's `{other}` has no run control"
        ))),
    }
}

/// The index of user-driven proposition `prop` of `scenario`: 422 `unknown_proposition`,
/// or `sensed_proposition` for one an environment model senses.
fn user_proposition(prop: &str, scenario: &Scenario) -> Result<u16, ApiError> {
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
    Ok(i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(text: &str) -> Result<Command, serde_json::Error> {
        serde_json::from_str(text)
    }

    /// The protocol's examples decode through the vocabulary to the same controls and events
    /// as before (the former `Command` enum's variants); malformed ones are decode errors.
    #[test]
    fn commands_parse_from_protocol_examples() {
        let wb = Scenario::shipped("whiteboard").unwrap();
        let plan = |text: &str| plan_command(&decode(text).unwrap(), &wb, 1);
        let right = wb.uncontrollable_id("right").unwrap();
        let c = decode(r#"{"type":"set","prop":"right","value":true}"#).unwrap();
        assert_eq!(c.word.wire, "set");
        assert!(matches!(
            plan(r#"{"type":"set","prop":"right","value":true}"#),
            Ok(Planned::Control(Control::Event {
                event: EventKind::Set { prop, value: true },
                ..
            })) if prop == right
        ));
        assert!(matches!(
            plan(r#"{"type":"set","prop":"right","value":false}"#),
            Ok(Planned::Control(Control::Event {
                event: EventKind::Set { value: false, .. },
                ..
            }))
        ));
        assert!(matches!(
            plan(r#"{"type":"speed","factor":"max"}"#),
            Ok(Planned::Control(Control::Speed {
                pace: Pace::Max,
                ..
            }))
        ));
        assert!(matches!(
            plan(r#"{"type":"speed","factor":2.5}"#),
            Ok(Planned::Control(Control::Speed { pace: Pace::Times(f), .. })) if f == 2.5
        ));
        assert!(matches!(
            plan(r#"{"type":"step"}"#),
            Ok(Planned::Control(Control::Step { ticks: 1, .. }))
        ));
        assert_eq!(
            decode(r#"{"type":"drop_eraser"}"#).unwrap().word.wire,
            "drop_object"
        );
        assert!(matches!(
            plan(r#"{"type":"drop_eraser"}"#),
            Ok(Planned::Control(Control::Event {
                event: EventKind::DropObject,
                ..
            }))
        ));
        assert!(matches!(
            plan(r#"{"type":"push","force_n":[0,30,0],"duration_s":0.3}"#),
            Ok(Planned::Control(Control::Event {
                event: EventKind::Push {
                    force_n: [0.0, 30.0, 0.0],
                    duration_s: 0.3
                },
                ..
            }))
        ));
        assert!(matches!(plan(r#"{"type":"reset"}"#), Ok(Planned::Reset)));
        assert!(decode(r#"{"type":"set","prop":"x","value":true,"extra":1}"#).is_err());
        assert!(decode(r#"{"type":"fly"}"#).is_err());
        assert!(decode(r#"{"type":"speed","factor":"fast"}"#).is_err());
        assert!(decode(r#"{"type":"step","ticks":-1}"#).is_err());
        assert!(decode(r#"{"type":"push","force_n":[1,2]}"#).is_err());
        assert!(decode(r#"{"prop":"x"}"#).is_err());
        // Ranges come from the vocabulary, at the argument's path.
        let e = plan(r#"{"type":"step","ticks":0}"#).err().unwrap();
        assert_eq!(
            (e.body.code.as_str(), e.body.details[0].path.as_str()),
            ("invalid_command", "command.ticks")
        );
        let e = plan(r#"{"type":"speed","factor":1000}"#).err().unwrap();
        assert_eq!(e.body.details[0].path, "command.factor");
    }

    /// Every wire word of the vocabulary decodes with its required arguments and plans into
    /// a control or an event (none is left without a decoder), and the OpenAPI schema has one
    /// object per word with its arguments, ranges and required fields.
    #[test]
    fn every_word_decodes_and_the_schema_lists_it() {
        let wb = Scenario::shipped("whiteboard").unwrap();
        for tag in Word::wire_words() {
            let w = Word::by_wire(tag).unwrap();
            let mut m = Map::new();
            m.insert("type".into(), json!(tag));
            for a in w.args.iter().filter(|a| a.default.is_none()) {
                let v = match a.ty {
                    ArgType::Proposition => json!("left"),
                    ArgType::Bool => json!(true),
                    ArgType::Vec2 => json!([0.45, -0.25]),
                    ArgType::Vec3 => json!([0.0, 10.0, 0.0]),
                    _ => json!(a.min.unwrap_or(1.0)),
                };
                m.insert(a.name.into(), v);
            }
            let c = Command::decode(m.clone()).unwrap_or_else(|e| panic!("{tag}: {e}"));
            match plan_command(&c, &wb, 1) {
                Ok(_) => {}
                Err(e) => assert!(
                    e.body.code == "not_in_scenario",
                    "{tag}: {} {}",
                    e.body.code,
                    e.body.message
                ),
            }
            // Serialised back, it decodes to the same command.
            let again: Command = serde_json::from_value(serde_json::to_value(&c).unwrap()).unwrap();
            assert_eq!(again, c, "{tag}");
        }
        let schema = serde_json::to_value(<Command as utoipa::PartialSchema>::schema()).unwrap();
        let items = schema["oneOf"].as_array().unwrap();
        assert_eq!(items.len(), Word::wire_words().len());
        let step = items.iter().find(|o| o["title"] == "step").unwrap();
        assert_eq!(step["properties"]["ticks"]["minimum"], 1.0, "{step}");
        assert_eq!(step["properties"]["ticks"]["maximum"], 10000.0, "{step}");
        assert_eq!(
            step["required"],
            json!(["type"]),
            "ticks has a default: {step}"
        );
        assert_eq!(step["additionalProperties"], false, "{step}");
        let set = items.iter().find(|o| o["title"] == "set").unwrap();
        assert_eq!(set["required"], json!(["type", "prop"]), "{set}");
    }
}
