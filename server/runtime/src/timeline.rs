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

use crate::error::{Error, Located};
use crate::event::EventKind;
use crate::scenario::{FieldPath, Locator, Scenario, Source};
use crate::vocabulary::Word;

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TimedEvent {
    pub at_s: f64,
    pub event: EventKind,
}

/// Events sorted by time (stable: equal times keep file order).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Timeline {
    pub events: Vec<TimedEvent>,
    /// The environment also plays the specification's counter-strategy live (issue 12): the
    /// session's adversary block reads each planner tick's letter and sets the user and
    /// presence propositions the strategy picks next (file key `adversary = true`). Nothing
    /// happens when the specification has no counter-strategy.
    pub adversary: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTimeline {
    #[serde(default)]
    event: Vec<RawEvent>,
    #[serde(default)]
    adversary: bool,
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
        Timeline {
            events,
            adversary: false,
        }
    }

    /// The same events with the live adversary on ([`Timeline::adversary`]).
    pub fn with_adversary(mut self) -> Timeline {
        self.adversary = true;
        self
    }

    pub fn load(path: &std::path::Path, scenario: &Scenario) -> Result<Timeline, Error> {
        let src = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Timeline::parse(&src, &path.display().to_string(), scenario)
    }

    /// A timeline file (TOML, `[[event]]` tables).
    pub fn parse(src: &str, file: &str, scenario: &Scenario) -> Result<Timeline, Error> {
        let loc = Locator::new(file, src);
        let raw: RawTimeline = toml::from_str(src).map_err(|e| loc.toml(&e))?;
        let mut events = Vec::with_capacity(raw.event.len());
        for (i, e) in raw.event.iter().enumerate() {
            let p = FieldPath::root("event").index(i);
            let err = |field: &str, m: String| {
                if field.is_empty() {
                    loc.err(&p, m)
                } else {
                    loc.err(&p.key(field), m)
                }
            };
            events.push(timed(e, scenario, &err)?);
        }
        let mut t = Timeline::new(events);
        t.adversary = raw.adversary;
        Ok(t)
    }

    /// Timeline text as a client brings it: a timeline file (TOML, recognised by an
    /// `[[event]]` table or a `key = value` line) or composer lines, one event per line:
    /// `<t_s> <kind> [args]` (`#` starts a comment), the kinds and their arguments being
    /// [`crate::event::VOCABULARY`]'s (`1 set left`, `3 stain 0.5 0.1 [0.06 0.06]`,
    /// `4 push 0 30 0 [0.3]`, `6 drop`). Errors name the line and column.
    pub fn parse_text(src: &str, file: &str, scenario: &Scenario) -> Result<Timeline, Error> {
        let toml_like = src.lines().any(|l| {
            let l = l.trim_start();
            let key = l.split_once('=').map(|(k, _)| k.trim());
            l.starts_with("[[")
                || key.is_some_and(|k| {
                    !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                })
        });
        if toml_like {
            return Timeline::parse(src, file, scenario);
        }
        let mut events = Vec::new();
        for (i, line) in src.lines().enumerate() {
            let text = line.split('#').next().unwrap_or("");
            // Tokens with their 1-based columns.
            let mut toks: Vec<(usize, &str)> = Vec::new();
            let mut rest = text;
            while let Some(start) = rest.find(|c: char| !c.is_whitespace()) {
                let tail = &rest[start..];
                let len = tail.find(char::is_whitespace).unwrap_or(tail.len());
                let col = text.len() - rest.len() + start;
                toks.push((text[..col].chars().count() + 1, &tail[..len]));
                rest = &tail[len..];
            }
            let Some(&(_, t)) = toks.first() else {
                continue;
            };
            let located = |col: usize, field: &str, m: String| {
                Error::File(Located {
                    file: file.to_string(),
                    line: i + 1,
                    col,
                    field: field.to_string(),
                    message: m,
                })
            };
            let at_s: f64 = t
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| located(1, "at_s", format!("\"{t}\" is not a time in seconds")))?;
            let Some(&(kcol, kind)) = toks.get(1) else {
                return Err(located(
                    toks[0].0,
                    "kind",
                    "missing an event after the time".into(),
                ));
            };
            let word = Word::by_timeline(kind).ok_or_else(|| {
                located(
                    kcol,
                    "kind",
                    format!(
                        "unknown event \"{kind}\" (one of {})",
                        Word::timeline_words()
                    ),
                )
            })?;
            let args = &toks[2..];
            let mut e = RawEvent {
                at_s,
                kind: kind.to_string(),
                prop: None,
                center_m: None,
                size_m: None,
                force_n: None,
                duration_s: None,
            };
            let col_of = |k: usize| args.get(k).map_or(kcol, |a| a.0);
            let nums = || -> Result<Vec<f64>, Error> {
                args.iter()
                    .map(|&(c, a)| {
                        a.parse::<f64>()
                            .ok()
                            .filter(|v| v.is_finite())
                            .ok_or_else(|| located(c, "", format!("\"{a}\" is not a number")))
                    })
                    .collect()
            };
            let usage = |what: &str| located(col_of(0), "", format!("{kind} needs {what}"));
            // The left-out trailing arguments take the vocabulary's defaults.
            let default = |name: &str| word.arg(name).and_then(|a| a.default).unwrap_or(0.0);
            match word.wire {
                "set" => {
                    if args.len() != 1 {
                        return Err(usage("a proposition name"));
                    }
                    e.prop = Some(args[0].1.to_string());
                }
                "place_stain" => {
                    let n = nums()?;
                    let d = default("size_m");
                    match n.len() {
                        2 => e.size_m = Some([d, d]),
                        3 => e.size_m = Some([n[2], n[2]]),
                        4 => e.size_m = Some([n[2], n[3]]),
                        _ => return Err(usage("x y [size_x size_y] (m)")),
                    }
                    e.center_m = Some([n[0], n[1]]);
                }
                "push" => {
                    let n = nums()?;
                    match n.len() {
                        3 => e.duration_s = Some(default("duration_s")),
                        4 => e.duration_s = Some(n[3]),
                        _ => return Err(usage("fx fy fz [duration_s] (N, s)")),
                    }
                    e.force_n = Some([n[0], n[1], n[2]]);
                }
                _ => {
                    if let Some(&(c, a)) = args.first() {
                        return Err(located(
                            c,
                            "",
                            format!("{kind} takes no arguments, got \"{a}\""),
                        ));
                    }
                }
            }
            let err = |field: &str, m: String| {
                let col = match field {
                    "prop" | "center_m" => col_of(0),
                    _ => kcol,
                };
                located(col, field, m)
            };
            events.push(timed(&e, scenario, &err)?);
        }
        Ok(Timeline::new(events))
    }

    /// The timeline as TOML text (round-trips through [`Timeline::parse`]).
    pub fn to_toml(&self, scenario: &Scenario) -> String {
        let mut s = String::new();
        if self.adversary {
            s.push_str("adversary = true\n\n");
        }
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

/// One raw event (from a file or a composer line) checked against `scenario`; `err` locates a
/// message at a field of it (`""`: the event as a whole).
fn timed(
    e: &RawEvent,
    scenario: &Scenario,
    err: &dyn Fn(&str, String) -> Error,
) -> Result<TimedEvent, Error> {
    if !(e.at_s.is_finite() && e.at_s >= 0.0) {
        return Err(err(
            "at_s",
            format!("at_s must be a finite time ≥ 0 s, got {}", e.at_s),
        ));
    }
    let need = |present: bool, field: &str| {
        if present {
            Ok(())
        } else {
            Err(err(field, format!("a `{}` event needs `{field}`", e.kind)))
        }
    };
    let user_prop = |value: bool| -> Result<EventKind, Error> {
        let name = e
            .prop
            .as_deref()
            .ok_or_else(|| err("prop", format!("a `{}` event needs `prop`", e.kind)))?;
        let id = scenario.uncontrollable_id(name).ok_or_else(|| {
            err(
                "prop",
                format!(
                    "`{name}` is not an uncontrollable proposition of `{}`",
                    scenario.name
                ),
            )
        })?;
        if scenario.uncontrollable[id as usize].source != Source::User {
            return Err(err(
                "prop",
                format!(
                    "`{name}` comes from an environment model, not the user; use its event instead"
                ),
            ));
        }
        Ok(EventKind::Set { prop: id, value })
    };
    let Some(word) = Word::by_timeline(&e.kind) else {
        return Err(err(
            "kind",
            format!(
                "unknown event `{}`; expected one of {}",
                e.kind,
                Word::timeline_words()
            ),
        ));
    };
    let kind = match word.timeline.unwrap_or_default() {
        "set" => user_prop(true)?,
        "clear" => user_prop(false)?,
        "stain" => {
            need(e.center_m.is_some(), "center_m")?;
            need(e.size_m.is_some(), "size_m")?;
            let (center_m, size_m) = (e.center_m.unwrap_or_default(), e.size_m.unwrap_or_default());
            // Refused here as it would be live: off the board or out of reach.
            if let Some(st) = stain_model(scenario)
                && center_m.iter().chain(&size_m).all(|v| v.is_finite())
                && size_m.iter().all(|v| *v > 0.0)
            {
                st.check(center_m, size_m).map_err(|m| err("center_m", m))?;
            }
            EventKind::PlaceStain { center_m, size_m }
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
        other => return Err(err("kind", format!("`{other}` has no event"))),
    };
    kind.validate().map_err(|m| err("", m))?;
    Ok(TimedEvent {
        at_s: e.at_s,
        event: kind,
    })
}

/// The scenario's stain model (board, camera, reachability), if it has a board.
fn stain_model(s: &Scenario) -> Option<crate::env::stain::Stain> {
    s.scene.board.clone().map(|b| {
        crate::env::stain::Stain::new(b, s.environment.camera.clone(), s.environment.stain.clone())
    })
}

/// Parameters of the random-timeline generator ([`random_with`]); the default is [`random`]'s
/// mix. Event kinds are named as in timeline files (`set`, `clear`, `stain`, `drop`, `push`,
/// `gesture`, `person_enters`, `person_leaves`, `towel_dries`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomEvents {
    /// Mean events per simulated second (a Poisson process, kinds drawn uniformly among the
    /// allowed ones that apply to the scenario); absent: [`random`]'s per-model mix.
    #[serde(default)]
    pub rate_per_s: Option<f64>,
    /// Kinds allowed; empty: every kind that applies to the scenario.
    #[serde(default)]
    pub kinds: Vec<String>,
    /// Range of push force magnitudes (N), parallel to the support.
    #[serde(default = "default_push_force_n")]
    pub push_force_n: [f64; 2],
}

fn default_push_force_n() -> [f64; 2] {
    [10.0, 50.0]
}

impl Default for RandomEvents {
    fn default() -> Self {
        RandomEvents {
            rate_per_s: None,
            kinds: Vec::new(),
            push_force_n: default_push_force_n(),
        }
    }
}

/// Event kinds the random generator can produce, as in timeline files.
pub const RANDOM_KINDS: &[&str] = &[
    "set",
    "clear",
    "stain",
    "drop",
    "push",
    "gesture",
    "person_enters",
    "person_leaves",
    "towel_dries",
];

/// Most events per second a [`RandomEvents`] may ask for (one per 10 planner ticks at 100 Hz).
pub const MAX_RANDOM_RATE_PER_S: f64 = 10.0;

impl RandomEvents {
    /// Check the parameters; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if let Some(r) = self.rate_per_s
            && !(r.is_finite() && r > 0.0 && r <= MAX_RANDOM_RATE_PER_S)
        {
            return Err(format!(
                "rate_per_s {r} must be within (0, {MAX_RANDOM_RATE_PER_S}] events per second"
            ));
        }
        for (i, k) in self.kinds.iter().enumerate() {
            if !RANDOM_KINDS.contains(&k.as_str()) {
                return Err(format!(
                    "kinds[{i}]: unknown event kind `{k}`; expected one of {}",
                    RANDOM_KINDS.join(", ")
                ));
            }
        }
        let [lo, hi] = self.push_force_n;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= 200.0) {
            return Err(format!(
                "push_force_n [{lo}, {hi}] must satisfy 0 ≤ low ≤ high ≤ 200 N"
            ));
        }
        Ok(())
    }

    fn allows(&self, kind: &str) -> bool {
        self.kinds.is_empty() || self.kinds.iter().any(|k| k == kind)
    }
}

/// Seeded random timelines for property tests and demos: events that apply to the scenario's
/// environment models (user propositions of a group switched, stains on the reachable part of
/// the board, pushes of 10-50 N parallel to the support, drops, gestures, the towel drying, a
/// person entering and leaving), at times in `[0.5, horizon_s]`.
pub fn random(scenario: &Scenario, seed: u64, horizon_s: f64) -> Timeline {
    random_with(scenario, seed, horizon_s, &RandomEvents::default())
}

type Rng = rand_chacha::ChaCha8Rng;

/// A push within the force range, parallel to the support, at the time `at` draws (after the
/// force and direction, so [`random`] keeps its draw order).
fn random_push(
    p: &RandomEvents,
    rng: &mut Rng,
    at: impl FnOnce(&mut Rng) -> f64,
) -> (f64, EventKind) {
    use rand::RngExt;
    let [lo, hi] = p.push_force_n;
    let f = lo + (hi - lo) * rng.random::<f64>();
    let a = std::f64::consts::TAU * rng.random::<f64>();
    let at_s = at(rng);
    let event = EventKind::Push {
        force_n: [f * a.cos(), f * a.sin(), 0.0],
        duration_s: 0.1 + 0.2 * rng.random::<f64>(),
    };
    (at_s, event)
}

/// [`random`] with parameters. Deterministic for (scenario, seed, horizon, parameters); with
/// the default parameters it is exactly [`random`].
pub fn random_with(scenario: &Scenario, seed: u64, horizon_s: f64, p: &RandomEvents) -> Timeline {
    use rand::{RngExt, SeedableRng};
    let mut rng = Rng::seed_from_u64(seed);
    let at = |rng: &mut Rng| 0.5 + rng.random::<f64>() * (horizon_s - 0.5).max(0.0);
    let users: Vec<u16> = scenario
        .uncontrollable
        .iter()
        .enumerate()
        .filter(|(_, u)| u.source == Source::User)
        .map(|(i, _)| i as u16)
        .collect();
    if let Some(rate) = p.rate_per_s {
        return random_poisson(scenario, &users, &mut rng, horizon_s, rate, p);
    }
    let mut events = Vec::new();
    let mut push = |at_s: f64, event: EventKind| {
        if p.allows(event.name()) {
            events.push(TimedEvent { at_s, event });
        }
    };
    if !users.is_empty() {
        for _ in 0..rng.random_range(0..=3u32) {
            let prop = users[rng.random_range(0..users.len())];
            let value = rng.random::<f64>() < 0.8;
            push(at(&mut rng), EventKind::Set { prop, value });
        }
    }
    for u in &scenario.uncontrollable {
        match u.source {
            Source::StainCamera => {
                if rng.random::<f64>() < 0.7 {
                    let at_s = at(&mut rng);
                    if let Some(event) = random_stain(scenario, &mut rng) {
                        push(at_s, event);
                    }
                }
            }
            Source::GripperObject => {
                if rng.random::<f64>() < 0.3 {
                    push(at(&mut rng), EventKind::DropObject);
                }
            }
            Source::Gesture => {
                if rng.random::<f64>() < 0.5 {
                    push(at(&mut rng), EventKind::Gesture);
                }
            }
            Source::Towel => {
                if rng.random::<f64>() < 0.5 {
                    push(at(&mut rng), EventKind::TowelDries);
                }
            }
            Source::Presence => {
                if rng.random::<f64>() < 0.6 {
                    let t0 = at(&mut rng);
                    push(t0, EventKind::PersonEnters);
                    if rng.random::<f64>() < 0.5 {
                        let t1 = (t0 + 0.5 + 3.0 * rng.random::<f64>()).min(horizon_s);
                        push(t1, EventKind::PersonLeaves);
                    }
                }
            }
            Source::Pan | Source::User => {}
        }
    }
    for _ in 0..rng.random_range(0..=2u32) {
        let (at_s, e) = random_push(p, &mut rng, at);
        push(at_s, e);
    }
    Timeline::new(events)
}

/// The rate mode of [`random_with`]: exponential gaps of mean `1 / rate` from 0.5 s to the
/// horizon, each event of a kind drawn uniformly among the allowed kinds the scenario has.
fn random_poisson(
    scenario: &Scenario,
    users: &[u16],
    rng: &mut Rng,
    horizon_s: f64,
    rate: f64,
    p: &RandomEvents,
) -> Timeline {
    use rand::RngExt;
    let has = |s: Source| scenario.uncontrollable.iter().any(|u| u.source == s);
    let kinds: Vec<&str> = RANDOM_KINDS
        .iter()
        .copied()
        .filter(|k| p.allows(k))
        .filter(|k| match *k {
            "set" | "clear" => !users.is_empty(),
            "stain" => has(Source::StainCamera) && scenario.scene.board.is_some(),
            "drop" => has(Source::GripperObject),
            "gesture" => has(Source::Gesture),
            "towel_dries" => has(Source::Towel),
            "person_enters" | "person_leaves" => has(Source::Presence),
            _ => true,
        })
        .collect();
    let mut events = Vec::new();
    if kinds.is_empty() {
        return Timeline::new(events);
    }
    let mut t = 0.5;
    loop {
        // 1 - U is in (0, 1]: the logarithm is finite.
        t += -(1.0 - rng.random::<f64>()).ln() / rate;
        if t > horizon_s {
            break;
        }
        let event = match kinds[rng.random_range(0..kinds.len())] {
            k @ ("set" | "clear") => EventKind::Set {
                prop: users[rng.random_range(0..users.len())],
                value: k == "set",
            },
            "stain" => match random_stain(scenario, rng) {
                Some(e) => e,
                None => continue,
            },
            "drop" => EventKind::DropObject,
            "gesture" => EventKind::Gesture,
            "towel_dries" => EventKind::TowelDries,
            "person_enters" => EventKind::PersonEnters,
            "person_leaves" => EventKind::PersonLeaves,
            _ => random_push(p, rng, |_| t).1,
        };
        events.push(TimedEvent { at_s: t, event });
    }
    Timeline::new(events)
}

/// A stain on the reachable part of the board (size 3-8 cm), or `None` without a board or
/// when 64 draws found no reachable place.
fn random_stain(scenario: &Scenario, rng: &mut Rng) -> Option<EventKind> {
    use rand::RngExt;
    let b = scenario.scene.board.as_ref()?;
    let size = [
        0.03 + 0.05 * rng.random::<f64>(),
        0.03 + 0.05 * rng.random::<f64>(),
    ];
    let margin = [0.05 + size[0] / 2.0, 0.05 + size[1] / 2.0];
    let model = stain_model(scenario);
    // Drawn on the board until it lands where the robot can wipe it.
    for _ in 0..64 {
        let c = [
            b.center_m[0] + (rng.random::<f64>() - 0.5) * (b.size_m[0] - 2.0 * margin[0]).max(0.0),
            b.center_m[1] + (rng.random::<f64>() - 0.5) * (b.size_m[1] - 2.0 * margin[1]).max(0.0),
        ];
        if model.as_ref().is_none_or(|m| m.check(c, size).is_ok()) {
            return Some(EventKind::PlaceStain {
                center_m: c,
                size_m: size,
            });
        }
    }
    None
}

/// Seeded random timelines with events throughout `[0.5, horizon_s]` (the soak's and the
/// acceptance tests' long runs): one event every 3-12 s, each drawn among those that apply
/// to the scenario's environment models: a user proposition of a group switched, a stain on
/// the reachable part of the board, a drop, a gesture, the towel drying, the person entering
/// or leaving (alternating), or a push of 10 N to `max_push_n` for 0.1-0.3 s in a random
/// direction from 15° above to 45° below horizontal (into the supports).
pub fn random_dense(scenario: &Scenario, seed: u64, horizon_s: f64, max_push_n: f64) -> Timeline {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let users: Vec<u16> = scenario
        .uncontrollable
        .iter()
        .enumerate()
        .filter(|(_, u)| u.source == Source::User)
        .map(|(i, _)| i as u16)
        .collect();
    let has = |src: Source| scenario.uncontrollable.iter().any(|u| u.source == src);
    // Kinds that apply: 0 user, 1 stain, 2 drop, 3 gesture, 4 towel, 5 presence, 6 push.
    let mut kinds = vec![6u8];
    if !users.is_empty() {
        kinds.extend([0, 0]);
    }
    if has(Source::StainCamera) && scenario.scene.board.is_some() {
        kinds.extend([1, 1]);
    }
    for (k, src) in [
        (2, Source::GripperObject),
        (3, Source::Gesture),
        (4, Source::Towel),
        (5, Source::Presence),
    ] {
        if has(src) {
            kinds.push(k);
        }
    }
    let mut person_in = false;
    let mut events = Vec::new();
    let mut t = 0.5 + 3.0 * rng.random::<f64>();
    while t <= horizon_s {
        let event = match kinds[rng.random_range(0..kinds.len())] {
            0 => Some(EventKind::Set {
                prop: users[rng.random_range(0..users.len())],
                value: rng.random::<f64>() < 0.8,
            }),
            1 => random_stain(scenario, &mut rng),
            2 => Some(EventKind::DropObject),
            3 => Some(EventKind::Gesture),
            4 => Some(EventKind::TowelDries),
            5 => {
                person_in = !person_in;
                Some(if person_in {
                    EventKind::PersonEnters
                } else {
                    EventKind::PersonLeaves
                })
            }
            _ => {
                let f = 10.0 + (max_push_n - 10.0).max(0.0) * rng.random::<f64>();
                let az = std::f64::consts::TAU * rng.random::<f64>();
                let el = (-45.0 + 60.0 * rng.random::<f64>()).to_radians();
                Some(EventKind::Push {
                    force_n: [
                        f * el.cos() * az.cos(),
                        f * el.cos() * az.sin(),
                        f * el.sin(),
                    ],
                    duration_s: 0.1 + 0.2 * rng.random::<f64>(),
                })
            }
        };
        if let Some(event) = event {
            events.push(TimedEvent { at_s: t, event });
        }
        t += 3.0 + 9.0 * rng.random::<f64>();
    }
    Timeline::new(events)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A timeline stain out of the robot's reach is refused with file, line and field; random
    /// timelines only place stains the robot can wipe.
    #[test]
    fn unreachable_stains_are_refused_and_random_ones_are_reachable() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let src = "[[event]]\nat_s = 1.0\nkind = \"stain\"\ncenter_m = [0.68, -0.46]\nsize_m = [0.04, 0.04]\n";
        let e = Timeline::parse(src, "t.toml", &s).unwrap_err().to_string();
        assert!(e.contains("t.toml") && e.contains("center_m"), "{e}");
        assert!(e.contains("out of the robot's reach"), "{e}");
        let ok = src.replace("[0.68, -0.46]", "[0.45, -0.25]");
        assert_eq!(Timeline::parse(&ok, "t.toml", &s).unwrap().events.len(), 1);
        let model = stain_model(&s).unwrap();
        let mut stains = 0;
        for seed in 0..300 {
            for te in random(&s, seed, 5.0).events {
                if let EventKind::PlaceStain { center_m, size_m } = te.event {
                    stains += 1;
                    assert!(model.check(center_m, size_m).is_ok(), "seed {seed}: {te:?}");
                }
            }
        }
        assert!(stains > 150, "{stains} stains in 300 timelines");
    }

    /// Composer lines (moved here from the web's own parser: the same inputs and findings)
    /// read into the same events a timeline file gives, and bad lines name their line and
    /// column.
    #[test]
    fn composer_lines_and_files_read_into_the_same_events() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let lines = "1 set right\n# comment\n2.5 clear right\n3 stain 0.5 0.1 0.1 0.15\n4 push 0 30 0\n5 gesture\n6 drop";
        let t = Timeline::parse_text(lines, "composer", &s).unwrap();
        assert_eq!(t.events.len(), 6);
        let right = s.uncontrollable_id("right").unwrap();
        assert_eq!(
            t.events[0],
            TimedEvent {
                at_s: 1.0,
                event: EventKind::Set {
                    prop: right,
                    value: true
                }
            }
        );
        assert_eq!(t.events[1].event.name(), "clear");
        assert_eq!(
            t.events[2].event,
            EventKind::PlaceStain {
                center_m: [0.5, 0.1],
                size_m: [0.1, 0.15]
            }
        );
        assert!(
            matches!(t.events[3].event, EventKind::Push { duration_s, .. } if duration_s == 0.3)
        );
        assert_eq!(t.events[4].event, EventKind::Gesture);
        assert_eq!(t.events[5].event, EventKind::DropObject);
        // The same events as a timeline file: the file format round-trips them.
        let file = t.to_toml(&s);
        assert_eq!(Timeline::parse_text(&file, "t.toml", &s).unwrap(), t);
        for (bad, line, col, needle) in [
            ("x set right", 1, 1, "\"x\" is not a time"),
            ("1 set", 1, 3, "set needs a proposition"),
            ("1 set right\n2 stain 1", 2, 9, "stain needs x y"),
            ("1 fly", 1, 3, "unknown event \"fly\""),
            (
                "1 set nope",
                1,
                7,
                "`nope` is not an uncontrollable proposition",
            ),
            ("1 gesture now", 1, 11, "gesture takes no arguments"),
            ("1 push 0 x 0", 1, 10, "\"x\" is not a number"),
            ("1 push 0 0 0 99", 1, 3, "push duration 99 s"),
        ] {
            let Err(Error::File(l)) = Timeline::parse_text(bad, "composer", &s) else {
                panic!("{bad:?} parsed");
            };
            assert_eq!((l.line, l.col), (line, col), "{bad:?}: {l}");
            assert!(l.message.contains(needle), "{bad:?}: {l}");
        }
        // The TOML form, with its own located findings.
        let toml = "[[event]]\nat_s = 2.0\nkind = \"set\"   # comment\nprop = \"left\"\n\n[[event]]\nat_s = 5.0\nkind = \"stain\"\ncenter_m = [0.45, -0.25]\nsize_m = [0.10, 0.15]\n[[event]]\nat_s = 12.0\nkind = \"push\"\nforce_n = [0.0, 30.0, 0.0]\nduration_s = 0.3";
        let t = Timeline::parse_text(toml, "t.toml", &s).unwrap();
        assert_eq!(t.events.len(), 3);
        assert_eq!(
            t.events[1].event,
            EventKind::PlaceStain {
                center_m: [0.45, -0.25],
                size_m: [0.10, 0.15]
            }
        );
        for (bad, needle) in [
            ("[[event]]\nkind = \"set\"\nprop = \"x\"", "at_s"),
            ("[[event]]\nat_s = 1\nkind = \"fly\"", "unknown event `fly`"),
            ("at_s = 1", "unknown field"),
        ] {
            let e = Timeline::parse_text(bad, "t.toml", &s)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(needle) && e.starts_with("t.toml:"),
                "{bad:?}: {e}"
            );
        }
    }

    /// Dense timelines have events throughout, 3-12 s apart, pushes within the bound, and
    /// round-trip through the file format.
    #[test]
    fn dense_timelines_spread_events_over_the_horizon() {
        let s = Scenario::shipped("whiteboard").unwrap();
        for seed in 0..50 {
            let t = random_dense(&s, seed, 120.0, 60.0);
            assert!(
                t.events.len() >= 9,
                "seed {seed}: {} events",
                t.events.len()
            );
            assert!(t.last_s() > 100.0 && t.last_s() <= 120.0, "seed {seed}");
            for w in t.events.windows(2) {
                let gap = w[1].at_s - w[0].at_s;
                assert!((3.0..=12.0).contains(&gap), "seed {seed}: gap {gap}");
            }
            for te in &t.events {
                if let EventKind::Push { force_n, .. } = te.event {
                    let f = force_n.iter().map(|v| v * v).sum::<f64>().sqrt();
                    assert!((10.0 - 1e-9..=60.0 + 1e-9).contains(&f), "{f}");
                }
            }
            let back = Timeline::parse(&t.to_toml(&s), "t.toml", &s).unwrap();
            assert_eq!(back.events.len(), t.events.len());
        }
    }

    /// The generator's parameters act: only allowed kinds, pushes within the force range, about
    /// `rate · horizon` events in rate mode; the default parameters are `random`.
    #[test]
    fn random_parameters_bound_kinds_forces_and_rate() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let p = RandomEvents {
            rate_per_s: Some(2.0),
            kinds: vec!["push".into(), "stain".into()],
            push_force_n: [20.0, 25.0],
        };
        p.validate().unwrap();
        let mut n = 0;
        for seed in 0..50 {
            let t = random_with(&s, seed, 20.5, &p);
            assert_eq!(t, random_with(&s, seed, 20.5, &p), "deterministic");
            n += t.events.len();
            for te in &t.events {
                assert!(te.at_s >= 0.5 && te.at_s <= 20.5, "{te:?}");
                match te.event {
                    EventKind::Push { force_n, .. } => {
                        let f = force_n.iter().map(|x| x * x).sum::<f64>().sqrt();
                        assert!((20.0 - 1e-9..=25.0 + 1e-9).contains(&f), "{f}");
                    }
                    EventKind::PlaceStain { .. } => {}
                    other => panic!("kind not allowed: {other:?}"),
                }
            }
        }
        // 50 timelines × 2 events/s × 20 s = 2000 expected (minus the rare unplaceable stain).
        assert!((1700..=2300).contains(&n), "{n} events");
        assert_eq!(
            random_with(&s, 3, 10.0, &RandomEvents::default()),
            random(&s, 3, 10.0)
        );
        let only_push = RandomEvents {
            kinds: vec!["push".into()],
            ..RandomEvents::default()
        };
        for seed in 0..20 {
            let all = random(&s, seed, 10.0);
            let pushes: Vec<_> = all
                .events
                .iter()
                .filter(|e| matches!(e.event, EventKind::Push { .. }))
                .copied()
                .collect();
            assert_eq!(random_with(&s, seed, 10.0, &only_push).events, pushes);
        }
        assert!(
            RandomEvents {
                rate_per_s: Some(0.0),
                ..RandomEvents::default()
            }
            .validate()
            .is_err()
        );
        assert!(
            RandomEvents {
                push_force_n: [5.0, 1.0],
                ..RandomEvents::default()
            }
            .validate()
            .is_err()
        );
    }
}
