//! The live vocabulary: every word a user, a timeline or a client says to a session, in one
//! table ([`VOCABULARY`]). The events that change the world (`set`, `place_stain`, `push`,
//! ...) and the run controls (`pause`, `resume`, `reset`, `step`, `speed`), each with its
//! spellings (wire tag, timeline word), its arguments (type, unit, range, default) and its
//! button text.
//!
//! Owns the table and the argument checks ([`Arg::check`]). Read by the timeline parser
//! (`crate::timeline`: timeline words, composer lines), by [`crate::EventKind::validate`]
//! (the ranges), by the served description (`crate::event::vocabulary`: the GUI builds its
//! event buttons, run controls and composer templates from it) and by the server, which
//! decodes REST and WebSocket commands through it and derives their OpenAPI schema from it.
//! Must not apply anything: events are `crate::event`'s and the session's, run controls the
//! server's runner.

use serde::Serialize;

/// Whether a word changes the simulated world or the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WordClass {
    /// An event (`crate::EventKind`): timelines, live commands, GUI buttons.
    Event,
    /// A run control of the live session (the server's runner): live commands only.
    Control,
}

/// The JSON type of an argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ArgType {
    /// The name of an uncontrollable proposition the user drives (`source = "user"`).
    Proposition,
    Bool,
    Number,
    /// A whole number.
    Integer,
    /// `[x, y]`.
    Vec2,
    /// `[x, y, z]`.
    Vec3,
    /// A number, or the string `"max"`.
    NumberOrMax,
}

/// One argument of a word.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Arg {
    pub name: &'static str,
    #[serde(rename = "type")]
    pub ty: ArgType,
    /// Unit of the value (`m`, `N`, `s`, `ticks`, `x` for a factor), empty when it has none.
    pub unit: &'static str,
    /// Inclusive range of the value; of each component of a `vec2`, of the Euclidean norm
    /// of a `vec3`. `None`: unbounded (but finite).
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The value when the argument is left out; `None`: required.
    pub default: Option<f64>,
}

const fn arg(name: &'static str, ty: ArgType, unit: &'static str) -> Arg {
    Arg {
        name,
        ty,
        unit,
        min: None,
        max: None,
        default: None,
    }
}

const fn ranged(arg: Arg, min: f64, max: f64) -> Arg {
    Arg {
        min: Some(min),
        max: Some(max),
        ..arg
    }
}

const fn defaults(arg: Arg, default: f64) -> Arg {
    Arg {
        default: Some(default),
        ..arg
    }
}

/// One word of the vocabulary in all its spellings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Word {
    pub class: WordClass,
    /// Tag in live commands (`{"type": <wire>, ...}` in `POST /api/session/commands` and the
    /// WebSocket `command`), in [`crate::EventKind`]'s serde form and in the description's
    /// `events`.
    pub wire: &'static str,
    /// Kind in timeline files, `POST /api/runs` events and composer lines (`set` and `clear`
    /// are one wire word with `value` true / false); `None` for run controls.
    pub timeline: Option<&'static str>,
    /// Arguments, in composer order (`center_m` takes two numbers, `force_n` three; trailing
    /// ones with a default may be left out).
    pub args: &'static [Arg],
    /// Button text.
    pub label: &'static str,
    /// What it does (the button's tooltip).
    pub help: &'static str,
}

const PROP: Arg = arg("prop", ArgType::Proposition, "");
/// A stain's extent per axis (m), the composer's default 6 cm.
const STAIN_SIZE: Arg = defaults(ranged(arg("size_m", ArgType::Vec2, "m"), 0.005, 1.0), 0.06);
/// A push's force, its norm at most 200 N.
const PUSH_FORCE: Arg = ranged(arg("force_n", ArgType::Vec3, "N"), 0.0, 200.0);
const PUSH_DURATION: Arg = defaults(
    ranged(arg("duration_s", ArgType::Number, "s"), 0.0, 10.0),
    0.3,
);
/// Ticks of one `step` (1 ms each).
pub const STEP_TICKS: Arg = defaults(
    ranged(arg("ticks", ArgType::Integer, "ticks"), 1.0, 10_000.0),
    1.0,
);
/// Wall-clock pacing of the live session.
pub const SPEED_FACTOR: Arg = ranged(arg("factor", ArgType::NumberOrMax, "x"), 0.1, 100.0);

const fn event(
    wire: &'static str,
    timeline: &'static str,
    args: &'static [Arg],
    label: &'static str,
    help: &'static str,
) -> Word {
    Word {
        class: WordClass::Event,
        wire,
        timeline: Some(timeline),
        args,
        label,
        help,
    }
}

const fn control(
    wire: &'static str,
    args: &'static [Arg],
    label: &'static str,
    help: &'static str,
) -> Word {
    Word {
        class: WordClass::Control,
        wire,
        timeline: None,
        args,
        label,
        help,
    }
}

/// Number of words: events (one row per timeline word) then run controls.
pub const WORDS: usize = 15;

/// The vocabulary: the events, one row per timeline word (`crate::EventKind::word` indexes
/// them in this order), then the run controls.
pub const VOCABULARY: [Word; WORDS] = [
    event(
        "set",
        "set",
        &[PROP, defaults(arg("value", ArgType::Bool, ""), 1.0)],
        "set",
        "set a proposition the user drives",
    ),
    event(
        "set",
        "clear",
        &[PROP],
        "clear",
        "clear a proposition the user drives",
    ),
    event(
        "place_stain",
        "stain",
        &[arg("center_m", ArgType::Vec2, "m"), STAIN_SIZE],
        "place stain",
        "a stain on the board (board-plane x, y); the camera reports it after its latency",
    ),
    event(
        "clear_stain",
        "clear_stain",
        &[],
        "clear stain by hand",
        "remove the stain by hand",
    ),
    event(
        "drop_object",
        "drop",
        &[],
        "drop object",
        "open the gripper: the held object falls",
    ),
    event(
        "push",
        "push",
        &[PUSH_FORCE, PUSH_DURATION],
        "push",
        "push the end effector with a force (base frame)",
    ),
    event(
        "gesture",
        "gesture",
        &[],
        "back gesture",
        "a gesture on the mannequin's back",
    ),
    event(
        "person_enters",
        "person_enters",
        &[],
        "person enters",
        "a person enters the workspace",
    ),
    event(
        "person_leaves",
        "person_leaves",
        &[],
        "person leaves",
        "the person leaves the workspace",
    ),
    event(
        "towel_dries",
        "towel_dries",
        &[],
        "towel dries now",
        "the towel is dry now",
    ),
    control("pause", &[], "pause", "stop stepping the simulation"),
    control("resume", &[], "resume", "continue stepping the simulation"),
    control(
        "reset",
        &[],
        "reset",
        "restart the scenario from t = 0 (same seed)",
    ),
    control(
        "step",
        &[STEP_TICKS],
        "step",
        "advance by that many 1 ms ticks while paused",
    ),
    control(
        "speed",
        &[SPEED_FACTOR],
        "speed",
        "wall-clock pacing; \"max\" runs as fast as possible",
    ),
];

/// An older spelling a live command may still use (`drop_eraser` for `drop_object`).
const ALIASES: [(&str, &str); 1] = [("drop_eraser", "drop_object")];

impl Word {
    /// The row of a timeline word.
    pub fn by_timeline(word: &str) -> Option<&'static Word> {
        VOCABULARY.iter().find(|w| w.timeline == Some(word))
    }

    /// The row of a wire tag (or of an alias of one); for `set`, the `set` row.
    pub fn by_wire(tag: &str) -> Option<&'static Word> {
        let tag = ALIASES
            .iter()
            .find(|(alias, _)| *alias == tag)
            .map_or(tag, |(_, wire)| wire);
        VOCABULARY.iter().find(|w| w.wire == tag)
    }

    /// The distinct wire tags, in table order.
    pub fn wire_words() -> Vec<&'static str> {
        let mut v: Vec<&'static str> = Vec::new();
        for w in &VOCABULARY {
            if !v.contains(&w.wire) {
                v.push(w.wire);
            }
        }
        v
    }

    /// The timeline words, for error messages (`set, clear, stain, ...`).
    pub fn timeline_words() -> String {
        let words: Vec<&str> = VOCABULARY.iter().filter_map(|w| w.timeline).collect();
        words.join(", ")
    }

    /// The argument called `name`.
    pub fn arg(&self, name: &str) -> Option<&'static Arg> {
        self.args.iter().find(|a| a.name == name)
    }
}

impl Arg {
    /// Check a value of this argument against its range (components of a `vec2`, the norm
    /// of a `vec3`; every number finite): the message names the argument, its value, its
    /// range and unit.
    pub fn check(&self, v: &[f64]) -> Result<(), String> {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(format!("{} must be finite", self.name));
        }
        let (Some(lo), Some(hi)) = (self.min, self.max) else {
            return Ok(());
        };
        // Formatted only for a refusal: the check runs on the real-time thread.
        let unit = || {
            if self.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", self.unit)
            }
        };
        match self.ty {
            ArgType::Vec3 => {
                let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !(lo..=hi).contains(&norm) {
                    let unit = unit();
                    return Err(format!(
                        "{} {v:?} has norm {norm:.1}{unit}; it must be within [{lo}, {hi}]{unit}",
                        self.name
                    ));
                }
            }
            _ => {
                if v.iter().any(|x| !(lo..=hi).contains(x)) {
                    let shown = if v.len() == 1 {
                        format!("{}", v[0])
                    } else {
                        format!("{v:?}")
                    };
                    let per = if v.len() > 1 { " per axis" } else { "" };
                    let unit = unit();
                    return Err(format!(
                        "{} {shown}{unit} must be within [{lo}, {hi}]{unit}{per}",
                        self.name
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_tags_and_timeline_words_find_their_rows() {
        for w in &VOCABULARY {
            assert_eq!(Word::by_wire(w.wire).unwrap().wire, w.wire);
            if let Some(t) = w.timeline {
                assert_eq!(Word::by_timeline(t), Some(w));
                assert_eq!(w.class, WordClass::Event);
            } else {
                assert_eq!(w.class, WordClass::Control);
            }
            for a in w.args {
                if let (Some(lo), Some(hi)) = (a.min, a.max) {
                    assert!(lo <= hi, "{}.{}", w.wire, a.name);
                }
                if let Some(d) = a.default
                    && a.ty != ArgType::Bool
                {
                    let v = match a.ty {
                        ArgType::Vec2 => vec![d, d],
                        _ => vec![d],
                    };
                    assert!(a.check(&v).is_ok(), "default of {}.{}", w.wire, a.name);
                }
            }
        }
        assert_eq!(Word::by_wire("drop_eraser").unwrap().wire, "drop_object");
        assert_eq!(Word::by_wire("set").unwrap().timeline, Some("set"));
        assert!(Word::by_wire("fly").is_none());
        // One tag per wire word, in table order: the events' first, then the controls'.
        let words = Word::wire_words();
        let classes: Vec<WordClass> = words
            .iter()
            .map(|w| Word::by_wire(w).unwrap().class)
            .collect();
        assert!(
            classes.is_sorted_by_key(|c| *c == WordClass::Control),
            "{words:?}"
        );
        assert_eq!(words.len(), VOCABULARY.len() - 1, "only `set` has two rows");
    }

    #[test]
    fn ranges_are_checked_with_their_units() {
        assert!(STEP_TICKS.check(&[1.0]).is_ok());
        assert!(STEP_TICKS.check(&[10_000.0]).is_ok());
        let e = STEP_TICKS.check(&[0.0]).unwrap_err();
        assert_eq!(e, "ticks 0 ticks must be within [1, 10000] ticks");
        assert!(SPEED_FACTOR.check(&[1000.0]).is_err());
        assert!(PUSH_FORCE.check(&[0.0, 199.0, 0.0]).is_ok());
        let e = PUSH_FORCE.check(&[150.0, 150.0, 0.0]).unwrap_err();
        assert!(e.contains("norm 212.1 N"), "{e}");
        assert!(
            STAIN_SIZE
                .check(&[0.1, 2.0])
                .unwrap_err()
                .contains("per axis")
        );
        assert!(
            PUSH_DURATION
                .check(&[f64::NAN])
                .unwrap_err()
                .contains("finite")
        );
    }
}
