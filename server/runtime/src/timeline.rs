//! Event timelines: a TOML file of timed events for headless runs and acceptance tests.
//!
//! Owns the timeline file format (documented in `specs/README.md`) and its validation against a
//! scenario (proposition names resolve to ids, parameters are finite and in range). Times are
//! simulated seconds; events at equal times apply in file order.
//!
//! ```toml
//! [[event]]
//! at_s = 2.0
//! kind = "set"            # set | clear | stain | clear_stain | drop | push | gesture
//! prop = "left"           #   | person_enters | person_leaves | towel_dries
//!
//! [[event]]
//! at_s = 5.0
//! kind = "stain"
//! center_m = [0.45, -0.25]
//! size_m = [0.10, 0.15]
//!
//! [[event]]
//! at_s = 12.0
//! kind = "push"
//! force_n = [0.0, 30.0, 0.0]
//! duration_s = 0.3
//! ```

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::event::EventKind;
use crate::scenario::{FieldPath, Locator, Scenario, Source};

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TimedEvent {
    pub at_s: f64,
    pub event: EventKind,
}

/// Events sorted by time (stable: equal times keep file order).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Timeline {
    pub events: Vec<TimedEvent>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTimeline {
    #[serde(default)]
    event: Vec<RawEvent>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEvent {
    at_s: f64,
    kind: String,
    prop: Option<String>,
    center_m: Option<[f64; 2]>,
    size_m: Option<[f64; 2]>,
    force_n: Option<[f64; 3]>,
    duration_s: Option<f64>,
}

impl Timeline {
    pub fn new(mut events: Vec<TimedEvent>) -> Timeline {
        events.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        Timeline { events }
    }

    pub fn load(path: &std::path::Path, scenario: &Scenario) -> Result<Timeline, Error> {
        let src = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Timeline::parse(&src, &path.display().to_string(), scenario)
    }

    pub fn parse(src: &str, file: &str, scenario: &Scenario) -> Result<Timeline, Error> {
        let loc = Locator::new(file, src);
        let raw: RawTimeline = toml::from_str(src).map_err(|e| loc.toml(&e))?;
        let mut events = Vec::with_capacity(raw.event.len());
        for (i, e) in raw.event.iter().enumerate() {
            let p = FieldPath::root("event").index(i);
            if !(e.at_s.is_finite() && e.at_s >= 0.0) {
                return Err(loc.err(
                    &p.key("at_s"),
                    format!("at_s must be a finite time ≥ 0 s, got {}", e.at_s),
                ));
            }
            let need = |present: bool, field: &str| {
                if present {
                    Ok(())
                } else {
                    Err(loc.err(
                        &p.key(field),
                        format!("a `{}` event needs `{field}`", e.kind),
                    ))
                }
            };
            let user_prop = |value: bool| -> Result<EventKind, Error> {
                let name = e.prop.as_deref().ok_or_else(|| {
                    loc.err(&p.key("prop"), format!("a `{}` event needs `prop`", e.kind))
                })?;
                let id = scenario.uncontrollable_id(name).ok_or_else(|| {
                    loc.err(
                        &p.key("prop"),
                        format!(
                            "`{name}` is not an uncontrollable proposition of `{}`",
                            scenario.name
                        ),
                    )
                })?;
                if scenario.uncontrollable[id as usize].source != Source::User {
                    return Err(loc.err(
                        &p.key("prop"),
                        format!("`{name}` comes from an environment model, not the user; use its event instead"),
                    ));
                }
                Ok(EventKind::Set { prop: id, value })
            };
            let kind = match e.kind.as_str() {
                "set" => user_prop(true)?,
                "clear" => user_prop(false)?,
                "stain" => {
                    need(e.center_m.is_some(), "center_m")?;
                    need(e.size_m.is_some(), "size_m")?;
                    EventKind::PlaceStain {
                        center_m: e.center_m.unwrap_or_default(),
                        size_m: e.size_m.unwrap_or_default(),
                    }
                }
                "clear_stain" => EventKind::ClearStain,
                "drop" => EventKind::DropObject,
                "push" => {
                    need(e.force_n.is_some(), "force_n")?;
                    need(e.duration_s.is_some(), "duration_s")?;
                    EventKind::Push {
                        force_n: e.force_n.unwrap_or_default(),
                        duration_s: e.duration_s.unwrap_or_default(),
                    }
                }
                "gesture" => EventKind::Gesture,
                "person_enters" => EventKind::PersonEnters,
                "person_leaves" => EventKind::PersonLeaves,
                "towel_dries" => EventKind::TowelDries,
                other => {
                    return Err(loc.err(
                        &p.key("kind"),
                        format!(
                            "unknown event `{other}`; expected set, clear, stain, clear_stain, drop, push, gesture, person_enters, person_leaves or towel_dries"
                        ),
                    ));
                }
            };
            kind.validate().map_err(|m| loc.err(&p, m))?;
            events.push(TimedEvent {
                at_s: e.at_s,
                event: kind,
            });
        }
        Ok(Timeline::new(events))
    }

    /// The timeline as TOML text (round-trips through [`Timeline::parse`]).
    pub fn to_toml(&self, scenario: &Scenario) -> String {
        let mut s = String::new();
        for te in &self.events {
            s.push_str(&format!(
                "[[event]]\nat_s = {:?}\nkind = \"{}\"\n",
                te.at_s,
                te.event.name()
            ));
            match te.event {
                EventKind::Set { prop, .. } => {
                    s.push_str(&format!(
                        "prop = \"{}\"\n",
                        scenario.uncontrollable[prop as usize].name
                    ));
                }
                EventKind::PlaceStain { center_m, size_m } => {
                    s.push_str(&format!("center_m = {center_m:?}\nsize_m = {size_m:?}\n"));
                }
                EventKind::Push {
                    force_n,
                    duration_s,
                } => {
                    s.push_str(&format!(
                        "force_n = {force_n:?}\nduration_s = {duration_s:?}\n"
                    ));
                }
                _ => {}
            }
            s.push('\n');
        }
        s
    }

    /// Time of the last event (0 when empty).
    pub fn last_s(&self) -> f64 {
        self.events.last().map_or(0.0, |e| e.at_s)
    }
}
