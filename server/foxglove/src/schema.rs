//! The JSON Schemas (`jsonschema` schema encoding) of every channel, written for this
//! project from the public Foxglove message definitions (field names and types as Foxglove
//! reads them), plus rtlplan's own plot-able messages.
//!
//! Owns the schema names and texts; channels refer to them by [`SchemaId`]. Foxglove
//! recognises a JSON message by its schema *name* (`foxglove.FrameTransforms`, ...), so those
//! names must stay exactly as written. Must not build messages (that is `channels.rs`).

use serde_json::{Value, json};

/// The schemas a recording or the live endpoint uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SchemaId {
    FrameTransforms,
    SceneUpdate,
    Log,
    /// `std_msgs/String`: Foxglove's URDF layer reads a robot description from such a topic.
    RobotDescription,
    JointStates,
    Cartesian,
    Planner,
    Barriers,
    /// The commands a client may publish (the live endpoint's client channel).
    Command,
}

impl SchemaId {
    pub fn name(self) -> &'static str {
        match self {
            SchemaId::FrameTransforms => "foxglove.FrameTransforms",
            SchemaId::SceneUpdate => "foxglove.SceneUpdate",
            SchemaId::Log => "foxglove.Log",
            SchemaId::RobotDescription => "std_msgs/String",
            SchemaId::JointStates => "rtlplan.JointStates",
            SchemaId::Cartesian => "rtlplan.Cartesian",
            SchemaId::Planner => "rtlplan.Planner",
            SchemaId::Barriers => "rtlplan.Barriers",
            SchemaId::Command => "rtlplan.Command",
        }
    }

    /// The schema as JSON Schema.
    pub fn schema(self) -> Value {
        let mut s = match self {
            SchemaId::FrameTransforms => object(&[(
                "transforms",
                array(object(&[
                    ("timestamp", time()),
                    ("parent_frame_id", string()),
                    ("child_frame_id", string()),
                    ("translation", vector3()),
                    ("rotation", quaternion()),
                ])),
            )]),
            SchemaId::SceneUpdate => object(&[
                (
                    "deletions",
                    array(object(&[
                        ("timestamp", time()),
                        ("type", integer("0 = matching id, 1 = all")),
                        ("id", string()),
                    ])),
                ),
                ("entities", array(scene_entity())),
            ]),
            SchemaId::Log => object(&[
                ("timestamp", time()),
                (
                    "level",
                    integer("0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal"),
                ),
                ("message", string()),
                ("name", string()),
                ("file", string()),
                ("line", integer("line in file")),
            ]),
            SchemaId::RobotDescription => object(&[("data", string())]),
            SchemaId::JointStates => object(&[
                ("timestamp", time()),
                ("name", array(string())),
                ("position_rad", array(number())),
                ("velocity_rad_s", array(number())),
                ("effort_nm", array(number())),
            ]),
            SchemaId::Cartesian => object(&[
                ("timestamp", time()),
                ("tcp_pos_m", vector3()),
                ("tcp_vel_mps", vector3()),
                ("xdot_ref_mps", vector3()),
                ("target_m", vector3()),
                ("tcp_speed_mps", number()),
                ("ref_speed_mps", number()),
                ("external_force_n", vector3()),
            ]),
            SchemaId::Planner => object(&[
                ("timestamp", time()),
                ("automaton_state", integer("state of the Büchi automaton")),
                (
                    "behaviour",
                    integer("index in the scenario's controllable list, -1 = hold"),
                ),
                ("behaviour_name", string()),
                ("sigma_u", integer("bit i = uncontrollable proposition i")),
                ("sigma_c", integer("bit i = controllable proposition i")),
                (
                    "uncontrollable",
                    map_of(integer("proposition value, 0 or 1")),
                ),
                ("controllable", map_of(integer("proposition value, 0 or 1"))),
                ("status", integer("Frame status bits (docs/protocol.md)")),
            ]),
            // Non-finite values (no safety set: +∞) are null.
            SchemaId::Barriers => object(&[
                ("timestamp", time()),
                ("clf", nullable_number()),
                ("cbf_min", nullable_number()),
                ("cbf", map_of(nullable_number())),
                ("stl_barrier", nullable_number()),
                ("qp_time_us", nullable_number()),
                ("reach_active", integer("1 while a reach runs")),
                ("reach_radius_m", number()),
                ("reach_clock_s", number()),
                ("reach_deadline_s", number()),
            ]),
            SchemaId::Command => json!({
                "type": "object",
                "description": "A live-session command, exactly the body of POST /api/session/commands (docs/protocol.md), e.g. {\"type\": \"set\", \"prop\": \"stain\", \"value\": true}",
                "properties": {"type": {"type": "string"}},
                "required": ["type"],
            }),
        };
        if let Value::Object(m) = &mut s {
            m.insert("title".into(), Value::String(self.name().into()));
            m.insert(
                "$schema".into(),
                Value::String("https://json-schema.org/draft/2020-12/schema".into()),
            );
        }
        s
    }

    /// The schema as the bytes a Schema record or an advertisement carries.
    pub fn schema_text(self) -> String {
        self.schema().to_string()
    }
}

fn object(fields: &[(&str, Value)]) -> Value {
    let props: serde_json::Map<String, Value> = fields
        .iter()
        .map(|(k, v)| ((*k).to_string(), v.clone()))
        .collect();
    json!({"type": "object", "properties": props})
}

fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

fn map_of(values: Value) -> Value {
    json!({"type": "object", "additionalProperties": values})
}

fn string() -> Value {
    json!({"type": "string"})
}

fn number() -> Value {
    json!({"type": "number"})
}

fn nullable_number() -> Value {
    json!({"type": ["number", "null"]})
}

fn integer(description: &str) -> Value {
    json!({"type": "integer", "description": description})
}

fn time() -> Value {
    object(&[
        ("sec", json!({"type": "integer", "minimum": 0})),
        (
            "nsec",
            json!({"type": "integer", "minimum": 0, "maximum": 999_999_999}),
        ),
    ])
}

fn vector3() -> Value {
    object(&[("x", number()), ("y", number()), ("z", number())])
}

fn quaternion() -> Value {
    object(&[
        ("x", number()),
        ("y", number()),
        ("z", number()),
        ("w", number()),
    ])
}

fn color() -> Value {
    object(&[
        ("r", number()),
        ("g", number()),
        ("b", number()),
        ("a", number()),
    ])
}

fn pose() -> Value {
    object(&[("position", vector3()), ("orientation", quaternion())])
}

fn scene_entity() -> Value {
    let shape = || object(&[("pose", pose()), ("size", vector3()), ("color", color())]);
    object(&[
        ("timestamp", time()),
        ("frame_id", string()),
        ("id", string()),
        ("lifetime", time()),
        ("frame_locked", json!({"type": "boolean"})),
        (
            "metadata",
            array(object(&[("key", string()), ("value", string())])),
        ),
        ("arrows", array(json!({"type": "object"}))),
        ("cubes", array(shape())),
        ("spheres", array(shape())),
        ("cylinders", array(json!({"type": "object"}))),
        ("lines", array(json!({"type": "object"}))),
        ("triangles", array(json!({"type": "object"}))),
        (
            "texts",
            array(object(&[
                ("pose", pose()),
                ("billboard", json!({"type": "boolean"})),
                ("font_size", number()),
                ("scale_invariant", json!({"type": "boolean"})),
                ("color", color()),
                ("text", string()),
            ])),
        ),
        ("models", array(json!({"type": "object"}))),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_is_an_object_schema_with_its_name_as_title() {
        for id in [
            SchemaId::FrameTransforms,
            SchemaId::SceneUpdate,
            SchemaId::Log,
            SchemaId::RobotDescription,
            SchemaId::JointStates,
            SchemaId::Cartesian,
            SchemaId::Planner,
            SchemaId::Barriers,
            SchemaId::Command,
        ] {
            let s = id.schema();
            assert_eq!(s["type"], "object", "{}", id.name());
            assert_eq!(s["title"], id.name());
            let back: Value = serde_json::from_str(&id.schema_text()).unwrap();
            assert_eq!(back, s);
        }
    }
}
