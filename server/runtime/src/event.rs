//! Live commands and timed events applied to a running session.
//!
//! Owns the event vocabulary shared by timelines, the server's WebSocket commands and the GUI.
//! Events are `Copy` and carry no strings so that applying one on the real-time thread never
//! allocates; propositions are named by [`PropId`] (an index into the scenario's uncontrollable
//! propositions, see [`crate::Scenario::uncontrollable_id`]).

use serde::{Deserialize, Serialize};

use crate::scenario::{Scenario, Source};
pub use crate::vocabulary::{Arg, VOCABULARY, Word, WordClass};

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
    /// This event's row of [`VOCABULARY`] (its events come first, in this order).
    pub fn word(&self) -> &'static Word {
        let i = match self {
            EventKind::Set { value: true, .. } => 0,
            EventKind::Set { value: false, .. } => 1,
            EventKind::PlaceStain { .. } => 2,
            EventKind::ClearStain => 3,
            EventKind::DropObject => 4,
            EventKind::Push { .. } => 5,
            EventKind::Gesture => 6,
            EventKind::PersonEnters => 7,
            EventKind::PersonLeaves => 8,
            EventKind::TowelDries => 9,
        };
        &VOCABULARY[i]
    }

    /// Short machine name, as in timeline files.
    pub fn name(&self) -> &'static str {
        self.word()
            .timeline
            .expect("an event word has a timeline word")
    }

    /// The serde tag, as on the wire (`place_stain`, `drop_object`).
    pub fn wire_name(&self) -> &'static str {
        self.word().wire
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

    /// Reject non-finite or out-of-range parameters (NaN forces, negative sizes...), within
    /// the ranges of [`VOCABULARY`]'s arguments. No allocation unless refused (events are
    /// applied on the real-time thread).
    pub fn validate(&self) -> Result<(), String> {
        let range = |name: &str| {
            self.word()
                .arg(name)
                .and_then(|a| a.min.zip(a.max))
                .unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
        };
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            EventKind::PlaceStain { center_m, size_m } => {
                if !finite(center_m) || !finite(size_m) {
                    return Err("stain position and size must be finite".into());
                }
                let (lo, hi) = range("size_m");
                if size_m.iter().any(|s| !(lo..=hi).contains(s)) {
                    return Err(format!(
                        "stain size {size_m:?} m must be within [{lo}, {hi}] m per axis"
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
                let (_, max_n) = range("force_n");
                if force_n.iter().map(|f| f * f).sum::<f64>().sqrt() > max_n {
                    return Err(format!("push force above {max_n} N"));
                }
                let (lo, hi) = range("duration_s");
                if !(lo..=hi).contains(duration_s) {
                    return Err(format!(
                        "push duration {duration_s} s must be within [{lo}, {hi}] s"
                    ));
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// One word of [`VOCABULARY`] as a scenario's description serves it: whether it acts on
/// this scenario, its button text here and an example composer line, so the GUI builds its
/// buttons, run controls and templates from the server's vocabulary instead of its own.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ServedWord {
    pub class: WordClass,
    pub wire: &'static str,
    pub timeline: Option<&'static str>,
    pub args: &'static [Arg],
    pub help: &'static str,
    /// Acts on this scenario (other events are accepted and ignored by a run; live commands
    /// are refused with `not_in_scenario`); run controls always do.
    pub applicable: bool,
    /// Button text for this scenario (`drop eraser` where the gripper holds the eraser).
    pub label: String,
    /// A composer line without its time, e.g. `push 0 30 0 0.3` (empty for run controls and
    /// when the scenario has nothing for the word to act on, like `set` without user
    /// propositions).
    pub example: String,
}

/// The vocabulary as `s`'s description serves it (`Description::vocabulary`).
pub fn vocabulary(s: &Scenario) -> Vec<ServedWord> {
    let applicable = EventKind::applicable(s);
    let user = s
        .uncontrollable
        .iter()
        .find(|u| u.source == Source::User)
        .map(|u| u.name.as_str());
    VOCABULARY
        .iter()
        .map(|w| {
            let example = match w.timeline {
                None => String::new(),
                Some(t @ ("set" | "clear")) => user.map_or(String::new(), |p| format!("{t} {p}")),
                Some("stain") => {
                    let c = s.scene.board.as_ref().map_or([0.5, 0.0], |b| b.center_m);
                    format!("stain {:.2} {:.2} 0.06 0.06", c[0], c[1])
                }
                Some("push") => "push 0 30 0 0.3".to_string(),
                Some(t) => t.to_string(),
            };
            let label = match (w.timeline, &s.robot.holding) {
                (Some("drop"), Some(held)) => format!("drop {held}"),
                _ => w.label.to_string(),
            };
            ServedWord {
                class: w.class,
                wire: w.wire,
                timeline: w.timeline,
                args: w.args,
                help: w.help,
                applicable: w.class == WordClass::Control || applicable.contains(&w.wire),
                label,
                example,
            }
        })
        .collect()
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
            assert_eq!(Word::by_timeline(e.name()), Some(e.word()), "{e:?}");
        }
        // `clear` is the other timeline word of `set`; every row is some event's.
        let clear = EventKind::Set {
            prop: 0,
            value: false,
        };
        assert_eq!((clear.name(), clear.wire_name()), ("clear", "set"));
        for w in VOCABULARY.iter().filter(|w| w.class == WordClass::Event) {
            assert!(
                all.iter().chain([&clear]).any(|e| e.word() == w),
                "{:?} has no event",
                w.timeline
            );
        }
    }

    /// The served vocabulary marks what acts on each shipped scenario (as the command check
    /// does) and gives examples the timeline parser reads back.
    #[test]
    fn served_vocabulary_matches_the_command_check_and_parses() {
        for name in crate::shipped::scenario_names() {
            let s = Scenario::shipped(name).unwrap();
            let v = vocabulary(&s);
            assert_eq!(v.len(), VOCABULARY.len());
            let applicable = EventKind::applicable(&s);
            for w in &v {
                if w.class == WordClass::Control {
                    assert!(w.applicable && w.example.is_empty() && w.timeline.is_none());
                    continue;
                }
                assert_eq!(w.applicable, applicable.contains(&w.wire), "{name}");
                if w.applicable && !w.example.is_empty() {
                    let line = format!("1 {}", w.example);
                    let t = crate::timeline::Timeline::parse_text(&line, "composer", &s)
                        .unwrap_or_else(|e| panic!("{name}: {line}: {e}"));
                    assert_eq!(Some(t.events[0].event.name()), w.timeline, "{name}");
                }
            }
        }
        let wb = Scenario::shipped("whiteboard").unwrap();
        let drop = vocabulary(&wb)
            .into_iter()
            .find(|w| w.wire == "drop_object");
        assert_eq!(drop.unwrap().label, "drop eraser");
    }
}
