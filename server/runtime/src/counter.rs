//! The environment's counter-strategy as a timeline (issue 12): what `rtlplan run --events`
//! and the live session play so that a user watches an unrealizable specification fail.
//!
//! Owns turning the planner's [`rtlplan_planner::CounterPlay`] (σ_u per planner tick, a prefix
//! and a cycle) into a [`Timeline`] in the scenario's own event vocabulary: tick `k` of the
//! play is at `k / planner_hz` s, where the session's planner reads it (events are applied at
//! the start of the 1 ms tick their time falls on, before the environment and the planner
//! step); the cycle is repeated up to a horizon. User propositions become `set` / `clear`
//! (clears first at equal times, so that a member of an exclusive group is set last),
//! presence becomes `person_enters` / `person_leaves`. Propositions another environment model
//! decides (a stain the camera reports, the held object, a gesture, the towel, the pan) are
//! not driven: the export says so ([`CounterTimeline::playable`], `notes`).
//! Must not solve games or step sessions (see `rtlplan_planner::game`, [`crate::session`]).
//!
//! Whether replaying the word defeats the runtime's planner, whose σ_c is the behaviours'
//! measured truth and not the move the game's robot makes within the tick, is what
//! [`CounterTimeline::open_loop`] answers: the σ_u word alone defeats every robot (checked on
//! the automaton, `rtlplan_planner::game::witness::defeats_every_robot`). When it does not
//! (the environment must answer the robot's moves), the timeline holds no events but asks
//! for the live adversary ([`Timeline::adversary`], [`CounterTimeline::live`]): the session's
//! adversary block plays the strategy against whatever the robot does.

use serde::Serialize;

use rtlplan_planner::Guarantees;

use crate::event::EventKind;
use crate::scenario::{Scenario, Source};
use crate::timeline::{TimedEvent, Timeline};

/// Most events an exported timeline holds (a cycle that switches every planner tick over a
/// long horizon is cut there, with a note).
pub const MAX_EVENTS: usize = 200_000;

/// The counter-strategy of an unrealizable scenario, ready to play.
#[derive(Clone, Debug, Serialize)]
pub struct CounterTimeline {
    pub timeline: Timeline,
    /// Planner period (s): tick `k` of the play is at `k × period_s`.
    pub period_s: f64,
    /// Planner ticks of the σ_u word before its cycle, and the cycle's length (repeated up to
    /// the horizon).
    pub prefix_ticks: usize,
    pub cycle_ticks: usize,
    /// Time the timeline covers (s).
    pub horizon_s: f64,
    /// The σ_u word defeats every robot (whatever behaviour runs each tick), so the session
    /// violates the specification whatever its planner does, provided it sees this word
    /// (`playable`).
    pub open_loop: bool,
    /// The session's σ_u at its planner ticks is exactly the word: every proposition whose
    /// value varies is driven by the timeline (user, presence) and no exclusive group needs
    /// two members at once.
    pub playable: bool,
    /// The counter-strategy needs feedback: the timeline has no events and turns the live
    /// adversary on, which reads each planner tick's letter and answers it.
    pub live: bool,
    /// What a reader must know: propositions left to their models, group clashes, a cut.
    pub notes: Vec<String>,
    /// The counter-strategy's story (from the planner).
    pub story: String,
}

impl CounterTimeline {
    /// The timeline file (TOML, the format `rtlplan run --events` reads), with a header.
    pub fn to_toml(&self, scenario: &Scenario) -> String {
        let mut s = format!(
            "# Counter-strategy of `{}` (issue 12): σ_u per planner tick ({:.1} ms), {} tick(s) then a cycle of {} repeated to {:.3} s.\n# open_loop = {} (the σ_u word alone defeats every robot), playable = {}, live = {} (the session's adversary answers the robot's moves).\n",
            scenario.name,
            self.period_s * 1e3,
            self.prefix_ticks,
            self.cycle_ticks,
            self.horizon_s,
            self.open_loop,
            self.playable,
            self.live
        );
        for line in self.story.lines() {
            s.push_str(&format!("# {line}\n"));
        }
        for n in &self.notes {
            s.push_str(&format!("# note: {n}\n"));
        }
        s.push('\n');
        s.push_str(&self.timeline.to_toml(scenario));
        s
    }
}

fn source_name(s: Source) -> String {
    serde_json::to_value(s)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The counter-strategy in `guarantees` (the compiled scenario's, or a spec check's against
/// `scenario`'s propositions) as a timeline of `scenario` over `[0, horizon_s]`; `None` when
/// the specification has none (realizable, or the solve ran out of budget).
pub fn counter_timeline(
    scenario: &Scenario,
    guarantees: &Guarantees,
    horizon_s: f64,
) -> Option<CounterTimeline> {
    let play = guarantees.counter_strategy.as_ref()?;
    if play.ticks.is_empty() {
        return None;
    }
    let sc = scenario;
    let period_s = 1.0 / f64::from(sc.rates.planner_hz);
    // The word: σ_u per tick as scenario bits (bit i = i-th declared uncontrollable).
    let word: Vec<u64> = play
        .ticks
        .iter()
        .map(|t| {
            t.env
                .iter()
                .filter_map(|n| sc.uncontrollable_id(n))
                .fold(0u64, |v, i| v | 1 << i)
        })
        .collect();
    let c = play.word_cycle_start().min(word.len() - 1);
    let at = |k: usize| {
        if k < word.len() {
            word[k]
        } else {
            word[c + (k - c) % (word.len() - c)]
        }
    };
    let horizon_s = horizon_s.max(0.0);
    let n_ticks = ((horizon_s / period_s).floor() as usize + 1).max(word.len());
    let mut notes = Vec::new();
    let mut playable = true;
    // Propositions the automaton reads but no timeline event sets.
    let read = word.iter().fold(0u64, |v, w| v | w);
    let varies = word.iter().fold(0u64, |v, w| v | (w ^ word[0]));
    for (i, u) in sc.uncontrollable.iter().enumerate() {
        if matches!(u.source, Source::User | Source::Presence) {
            continue;
        }
        let b = 1u64 << i;
        if varies & b != 0 {
            playable = false;
            notes.push(format!(
                "`{}` changes in the counter-strategy, but the {} model decides it: the timeline does not set it",
                u.name,
                source_name(u.source)
            ));
        } else if read & b != 0 {
            playable = false;
            notes.push(format!(
                "`{}` is true throughout the counter-strategy; the {} model decides it: the timeline does not set it",
                u.name,
                source_name(u.source)
            ));
        }
    }
    // Exclusive groups: setting one member clears the others.
    let mut groups: Vec<u64> = Vec::new();
    for (i, u) in sc.uncontrollable.iter().enumerate() {
        let Some(g) = &u.group else { continue };
        let mask = sc
            .uncontrollable
            .iter()
            .enumerate()
            .filter(|(_, v)| v.group.as_ref() == Some(g))
            .fold(0u64, |m, (j, _)| m | 1 << j);
        if mask & (1 << i) != 0 && !groups.contains(&mask) {
            groups.push(mask);
        }
    }
    let mut state: u64 = sc
        .uncontrollable
        .iter()
        .enumerate()
        .filter(|(_, u)| u.source == Source::User && u.initial)
        .fold(0, |v, (i, _)| v | 1 << i);
    let driven: u64 = sc
        .uncontrollable
        .iter()
        .enumerate()
        .filter(|(_, u)| matches!(u.source, Source::User | Source::Presence))
        .fold(0, |v, (i, _)| v | 1 << i);
    let mut events = Vec::new();
    let mut clash_noted = false;
    let mut cut = false;
    for k in 0..n_ticks {
        let want = at(k) & driven;
        if let Some(g) = groups.iter().find(|g| (want & **g).count_ones() > 1)
            && !clash_noted
        {
            playable = false;
            clash_noted = true;
            let names: Vec<&str> = (0..sc.uncontrollable.len())
                .filter(|i| g >> i & 1 == 1 && want >> i & 1 == 1)
                .map(|i| sc.uncontrollable[i].name.as_str())
                .collect();
            notes.push(format!(
                "tick {k}: the counter-strategy sets {} together, members of one exclusive group: the session keeps only the last",
                names.join(" & ")
            ));
        }
        let at_s = k as f64 * period_s;
        let diff = (want ^ state) & driven;
        // Clears, then sets.
        for value in [false, true] {
            for i in 0..sc.uncontrollable.len() {
                let b = 1u64 << i;
                if diff & b == 0 || (want & b != 0) != value {
                    continue;
                }
                let event = match sc.uncontrollable[i].source {
                    Source::Presence if value => EventKind::PersonEnters,
                    Source::Presence => EventKind::PersonLeaves,
                    _ => EventKind::Set {
                        prop: i as u16,
                        value,
                    },
                };
                events.push(TimedEvent { at_s, event });
            }
        }
        // What the session holds after these events.
        let mut next = state & !diff;
        for i in 0..sc.uncontrollable.len() {
            let b = 1u64 << i;
            if diff & b != 0 && want & b != 0 {
                if sc.uncontrollable[i].source == Source::User {
                    for g in &groups {
                        if g & b != 0 {
                            next &= !g;
                        }
                    }
                }
                next |= b;
            }
        }
        state = next;
        if events.len() >= MAX_EVENTS {
            cut = true;
            notes.push(format!(
                "cut at {at_s:.3} s: {MAX_EVENTS} events (the cycle switches every few planner ticks)"
            ));
            break;
        }
    }
    let horizon_s = if cut {
        events.last().map_or(0.0, |e| e.at_s)
    } else {
        horizon_s
    };
    // A play that needs feedback is answered live instead of replayed.
    let live = !play.open_loop && guarantees.adversary.is_some();
    let timeline = if live {
        notes.push(
            "the counter-strategy needs feedback (it answers the robot's moves): the timeline turns the session's live adversary on instead of replaying the play against the planner's model".to_string(),
        );
        Timeline::new(Vec::new()).with_adversary()
    } else {
        Timeline::new(events)
    };
    Some(CounterTimeline {
        timeline,
        live,
        period_s,
        prefix_ticks: c,
        cycle_ticks: word.len() - c,
        horizon_s,
        open_loop: play.open_loop,
        playable,
        notes,
        story: play.story.clone(),
    })
}
