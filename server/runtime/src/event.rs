//! Live commands and timed events applied to a running session.
//!
//! Owns the event vocabulary shared by timelines, the server's WebSocket commands and the GUI.
//! Events are `Copy` and carry no strings so that applying one on the real-time thread never
//! allocates; propositions are named by [`PropId`] (an index into the scenario's uncontrollable
//! propositions, see [`crate::Scenario::uncontrollable_id`]).

use serde::{Deserialize, Serialize};

use crate::scenario::{Scenario, Source};

/// Index of an uncontrollable proposition in [`crate::Scenario::uncontrollable`].
pub type PropId = u16;

/// What a user, a timeline or the server can do to the simulated world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// Set (`value = true`) or clear a user-driven uncontrollable proposition (GUI buttons).
    /// Setting a member of an exclusive group clears the other members.
    Set {
        prop: PropId,
        value: bool,
    },
    /// A stain appears on the board, centred at `center_m` (board-plane x, y in the base frame)
    /// with extent `size_m`; the camera reports it after its latency.
    PlaceStain {
        center_m: [f64; 2],
        size_m: [f64; 2],
    },
    /// The stain is removed by hand (not by the robot).
    ClearStain,
    /// The gripper opens on command: the held object drops.
    DropObject,
    /// A person pushes the end effector with `force_n` (base frame) for `duration_s`.
    Push {
        force_n: [f64; 3],
        duration_s: f64,
    },
    /// The person gestures on the mannequin's back.
    Gesture,
    /// The person enters / leaves the robot's workspace.
    PersonEnters,
    PersonLeaves,
    /// The towel is dry now (instead of waiting for its drying period).
    TowelDries,
}

impl EventKind {
    /// Short machine name, as in timeline files.
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Set { value: true, .. } => "set",
            EventKind::Set { value: false, .. } => "clear",
            EventKind::PlaceStain { .. } => "stain",
            EventKind::ClearStain => "clear_stain",
            EventKind::DropObject => "drop",
            EventKind::Push { .. } => "push",
            EventKind::Gesture => "gesture",
            EventKind::PersonEnters => "person_enters",
            EventKind::PersonLeaves => "person_leaves",
            EventKind::TowelDries => "towel_dries",
        }
    }

    /// The serde tag of this kind (what the WebSocket and `Description::events` use).
    pub fn wire_name(&self) -> &'static str {
        match self {
            EventKind::Set { .. } => "set",
            EventKind::PlaceStain { .. } => "place_stain",
            EventKind::ClearStain => "clear_stain",
            EventKind::DropObject => "drop_object",
            EventKind::Push { .. } => "push",
            EventKind::Gesture => "gesture",
            EventKind::PersonEnters => "person_enters",
            EventKind::PersonLeaves => "person_leaves",
            EventKind::TowelDries => "towel_dries",
        }
    }

    /// Wire names of the kinds that act on `s` (from its propositions' sources; a push always
    /// does). Others are accepted by [`crate::Session::apply`] but change nothing.
    pub fn applicable(s: &Scenario) -> Vec<&'static str> {
        let has = |src: Source| s.uncontrollable.iter().any(|u| u.source == src);
        let mut v = Vec::new();
        if has(Source::User) {
            v.push("set");
        }
        if has(Source::StainCamera) {
            v.extend(["place_stain", "clear_stain"]);
        }
        if has(Source::GripperObject) {
            v.push("drop_object");
        }
        v.push("push");
        if has(Source::Gesture) {
            v.push("gesture");
        }
        if has(Source::Presence) {
            v.extend(["person_enters", "person_leaves"]);
        }
        if has(Source::Towel) {
            v.push("towel_dries");
        }
        v
    }

    /// Reject non-finite or out-of-range parameters (NaN forces, negative sizes...).
    pub fn validate(&self) -> Result<(), String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            EventKind::PlaceStain { center_m, size_m } => {
                if !finite(center_m) || !finite(size_m) {
                    return Err("stain position and size must be finite".into());
                }
                if size_m.iter().any(|&s| !(0.005..=1.0).contains(&s)) {
                    return Err(format!(
                        "stain size {size_m:?} m must be within [0.005, 1] m per axis"
                    ));
                }
            }
            EventKind::Push {
                force_n,
                duration_s,
            } => {
                if !finite(force_n) || !duration_s.is_finite() {
                    return Err("push force and duration must be finite".into());
                }
                if force_n.iter().map(|f| f * f).sum::<f64>().sqrt() > 200.0 {
                    return Err("push force above 200 N".into());
                }
                if !(0.0..=10.0).contains(duration_s) {
                    return Err(format!(
                        "push duration {duration_s} s must be within [0, 10] s"
                    ));
                }
            }
            _ => {}
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_names_are_the_serde_tags() {
        let all = [
            EventKind::Set {
                prop: 0,
                value: true,
            },
            EventKind::PlaceStain {
                center_m: [0.0; 2],
                size_m: [0.1; 2],
            },
            EventKind::ClearStain,
            EventKind::DropObject,
            EventKind::Push {
                force_n: [0.0; 3],
                duration_s: 0.1,
            },
            EventKind::Gesture,
            EventKind::PersonEnters,
            EventKind::PersonLeaves,
            EventKind::TowelDries,
        ];
        for e in all {
            let v = serde_json::to_value(e).unwrap();
            assert_eq!(v["kind"], e.wire_name(), "{e:?}");
        }
    }
}
