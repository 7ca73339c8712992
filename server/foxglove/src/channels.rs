//! The channels a recording and the live endpoint share, and the messages of one sample.
//!
//! Owns [`Topic`] (topic name, schema, rate) and [`Encoder`]: built once from a session's
//! [`Description`], it turns one trace row (or a live frame, via `TraceRow::from_frame`) into
//! the messages of every per-sample channel, and a notification into a foxglove.Log. The
//! MCAP writer and the live endpoint both call it, so a file and a live session carry the
//! same topics, schemas and payloads. Must not do I/O.

use serde_json::{Map, Value, json};

use rtlplan_robot::{Model, PANDA_URDF};
use rtlplan_runtime::record::TraceRow;
use rtlplan_runtime::{Description, Notification};

use crate::Error;
use crate::scene::SceneDrawing;
use crate::schema::SchemaId;
use crate::time::stamp;
use crate::transforms::Kinematics;

/// Scene updates per simulated second (the scene changes slowly; every message is complete).
pub const SCENE_HZ: u32 = 10;

/// Every channel, in advertisement order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Topic {
    /// Parent → child transform of every URDF joint (frame ids = link names), every sample.
    Tf,
    /// Joint positions (rad), velocities (rad/s), motor torques (N·m), every sample.
    Joints,
    /// TCP position/velocity, reference velocity, target, external force, every sample.
    Tcp,
    /// Board, solids, safety sets, stain, object, target and reach ball, [`SCENE_HZ`].
    Scene,
    /// Automaton state, behaviour, σ_u/σ_c by name, status bits, every sample.
    Planner,
    /// CLF, per-set CBFs, STL barrier, reach ball, QP time, every sample.
    Barriers,
    /// Notifications (plans, switches, events, deadline misses, deadlocks, QP failures).
    Log,
    /// The URDF text, once at t = 0 (Foxglove's URDF layer: source "topic").
    RobotDescription,
}

impl Topic {
    pub const ALL: [Topic; 8] = [
        Topic::Tf,
        Topic::Joints,
        Topic::Tcp,
        Topic::Scene,
        Topic::Planner,
        Topic::Barriers,
        Topic::Log,
        Topic::RobotDescription,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Topic::Tf => "/tf",
            Topic::Joints => "/joint_states",
            Topic::Tcp => "/tcp",
            Topic::Scene => "/scene",
            Topic::Planner => "/planner",
            Topic::Barriers => "/barriers",
            Topic::Log => "/log",
            Topic::RobotDescription => "/robot_description",
        }
    }

    pub fn schema(self) -> SchemaId {
        match self {
            Topic::Tf => SchemaId::FrameTransforms,
            Topic::Joints => SchemaId::JointStates,
            Topic::Tcp => SchemaId::Cartesian,
            Topic::Scene => SchemaId::SceneUpdate,
            Topic::Planner => SchemaId::Planner,
            Topic::Barriers => SchemaId::Barriers,
            Topic::Log => SchemaId::Log,
            Topic::RobotDescription => SchemaId::RobotDescription,
        }
    }

    pub fn index(self) -> usize {
        Topic::ALL.iter().position(|t| *t == self).unwrap_or(0)
    }
}

/// Names and static geometry of one session, to render its samples.
pub struct Encoder {
    kinematics: Kinematics,
    joint_names: Vec<String>,
    /// (name, bit) of the uncontrollable and controllable propositions.
    uncontrollable: Vec<(String, u32)>,
    controllable: Vec<(String, u32)>,
    behaviours: Vec<String>,
    cbf_names: Vec<String>,
    scene: SceneDrawing,
}

impl Encoder {
    pub fn new(description: &Description) -> Result<Encoder, Error> {
        let model = Model::panda().map_err(|e| Error::Urdf(e.to_string()))?;
        let joint_names: Vec<String> = model.joint_names.to_vec();
        let kinematics = Kinematics::from_urdf(PANDA_URDF, &joint_names)?;
        let props = |kind: &str| -> Vec<(String, u32)> {
            description
                .propositions
                .iter()
                .filter(|p| p.kind == kind)
                .map(|p| (p.name.clone(), p.bit))
                .collect()
        };
        Ok(Encoder {
            scene: SceneDrawing::new(description, kinematics.root_frame()),
            kinematics,
            joint_names,
            uncontrollable: props("uncontrollable"),
            controllable: props("controllable"),
            behaviours: description
                .behaviours
                .iter()
                .map(|b| b.name.clone())
                .collect(),
            cbf_names: description.cbf_names.clone(),
        })
    }

    /// The frame the scene and the robot base share.
    pub fn root_frame(&self) -> &str {
        self.kinematics.root_frame()
    }

    /// The message of `topic` for sample `r`, for the per-sample topics (and the scene);
    /// `None` for the log and the robot description.
    pub fn message(&self, topic: Topic, r: &TraceRow) -> Option<Value> {
        let ts = stamp(r.t_s);
        let v3 = |v: &[f64; 3]| json!({"x": v[0], "y": v[1], "z": v[2]});
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        Some(match topic {
            Topic::Tf => self.kinematics.message(r.t_s, &r.q_rad, r.gripper_width_m),
            Topic::Joints => json!({
                "timestamp": ts,
                "name": self.joint_names,
                "position_rad": r.q_rad,
                "velocity_rad_s": r.dq_rad_s,
                "effort_nm": r.tau_nm,
            }),
            Topic::Tcp => json!({
                "timestamp": ts,
                "tcp_pos_m": v3(&r.tcp_pos_m),
                "tcp_vel_mps": v3(&r.tcp_vel_mps),
                "xdot_ref_mps": v3(&r.xdot_ref_mps),
                "target_m": v3(&r.target_m),
                "tcp_speed_mps": norm(&r.tcp_vel_mps),
                "ref_speed_mps": norm(&r.xdot_ref_mps),
                "external_force_n": v3(&r.force_n),
            }),
            Topic::Scene => self.scene.message(r),
            Topic::Planner => {
                let bits = |names: &[(String, u32)], word: u64| -> Map<String, Value> {
                    names
                        .iter()
                        .map(|(n, b)| (n.clone(), json!((word >> b) & 1)))
                        .collect()
                };
                json!({
                    "timestamp": ts,
                    "automaton_state": r.automaton_state,
                    "behaviour": r.behaviour,
                    "behaviour_name": self.behaviour_name(r.behaviour),
                    "sigma_u": r.sigma_u,
                    "sigma_c": r.sigma_c,
                    "uncontrollable": bits(&self.uncontrollable, r.sigma_u),
                    "controllable": bits(&self.controllable, r.sigma_c),
                    "status": r.status,
                })
            }
            Topic::Barriers => {
                let cbf: Map<String, Value> = self
                    .cbf_names
                    .iter()
                    .zip(r.cbf.iter().take(usize::from(r.cbf_count)))
                    .map(|(n, v)| (n.clone(), json!(finite(*v))))
                    .collect();
                json!({
                    "timestamp": ts,
                    "clf": finite(r.clf),
                    "cbf_min": finite(r.cbf_min),
                    "cbf": cbf,
                    "stl_barrier": finite(r.stl_barrier),
                    "qp_time_us": finite(r.qp_time_us),
                    "reach_active": u8::from(r.reach_active),
                    "reach_radius_m": r.reach_radius_m,
                    "reach_clock_s": r.reach_clock_s,
                    "reach_deadline_s": r.reach_deadline_s,
                })
            }
            Topic::Log | Topic::RobotDescription => return None,
        })
    }

    fn behaviour_name(&self, b: i32) -> String {
        usize::try_from(b)
            .ok()
            .and_then(|i| self.behaviours.get(i))
            .cloned()
            .unwrap_or_else(|| "hold".into())
    }

    /// A runtime notification as JSON with names resolved (`kind` tag, as the live
    /// WebSocket's notifications), for [`log_entry`].
    pub fn notification(&self, n: &Notification) -> Value {
        let mut m = match serde_json::to_value(n) {
            Ok(Value::Object(m)) => m,
            _ => Map::new(),
        };
        if let Some(t) = m.remove("type") {
            m.insert("kind".into(), t);
        }
        let name = |b: Option<u16>| match b {
            Some(i) => json!(self.behaviour_name(i32::from(i))),
            None => json!("hold"),
        };
        match n {
            Notification::PlanChanged { behaviour, .. } => {
                m.insert("behaviour_name".into(), name(*behaviour));
            }
            Notification::BehaviourSwitched { from, to, .. } => {
                m.insert("from_name".into(), name(*from));
                m.insert("to_name".into(), name(*to));
            }
            Notification::DeadlineMissed { behaviour, .. } => {
                m.insert("behaviour_name".into(), name(Some(*behaviour)));
            }
            Notification::PropositionChanged { prop, .. } => {
                let p = self.uncontrollable.get(usize::from(*prop)).map(|p| &p.0);
                m.insert("prop_name".into(), json!(p));
            }
            _ => {}
        }
        Value::Object(m)
    }
}

/// JSON has no infinity: a non-finite value (no safety set: +∞) is written as null.
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// A foxglove.Log of one notification (`{"kind": ..., "t_s": ..., ...}`, as
/// [`Encoder::notification`] or the live bridge renders it): level by kind, the message
/// `kind` then the remaining fields as compact JSON.
pub fn log_entry(notification: &Value) -> Value {
    let kind = notification
        .get("kind")
        .and_then(Value::as_str)
        .unwrap_or("notification");
    let t_s = notification
        .get("t_s")
        .and_then(Value::as_f64)
        .unwrap_or(0.0);
    let level = match kind {
        "proposition_changed" => 1,
        "deadline_missed" | "deadlock" => 3,
        "qp_failure" | "fault" => 4,
        _ => 2,
    };
    let mut rest = notification.as_object().cloned().unwrap_or_default();
    for k in ["op", "kind", "t_s"] {
        rest.remove(k);
    }
    json!({
        "timestamp": stamp(t_s),
        "level": level,
        "message": format!("{kind} {}", Value::Object(rest)),
        "name": "rtlplan",
        "file": "",
        "line": 0,
    })
}

/// The robot description message (std_msgs/String with the URDF).
pub fn robot_description() -> Value {
    json!({ "data": PANDA_URDF })
}
