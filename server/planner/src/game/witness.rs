//! The environment's counter-strategy played against the planner: a concrete
//! violating play, told as a short story and given as a σ_u timeline.
//!
//! Owns: simulating [`super::EnvStrategy`] against a [`PlannerState`] in the
//! Mealy loop (the environment picks σ_u, the planner chooses within the tick,
//! both are stepped) until the run dies or a configuration repeats, which
//! closes a lasso word; checking that word against the automaton
//! ([`rtlplan_automaton::Automaton::accepts_lasso`]: it must be rejected); and
//! explaining why. Must not solve games (see [`super::buchi`], [`super::counting`]).
//!
//! Replaying the timeline against the same (deterministic) planner reproduces
//! the play. A planner that sees other σ_c (the runtime's, whose σ_c is the
//! behaviours' measured truth, one planner tick or more behind) may not follow
//! the play; [`CounterPlay::open_loop`] says whether the σ_u word alone
//! defeats every robot ([`defeats_every_robot`]), in which case the timeline
//! `rtlplan run --events` and the live session play (runtime `counter`)
//! violates the specification whatever the robot does.

use std::collections::HashMap;

use rtlplan_automaton::{StateId, Valuation};
use serde::Serialize;

use super::arena::Arena;
use super::{EnvStrategy, Synthesis};
use crate::model::{PlannedBehaviour, PlannerModel};
use crate::state::PlannerState;

/// Most ticks a witness play explores before giving up (never reached on a
/// correct strategy: configurations are finite, but bounded for safety).
pub const MAX_WITNESS_TICKS: usize = 100_000;

/// One tick of the witness play.
#[derive(Clone, PartialEq, Eq, Debug, Serialize)]
pub struct WitnessTick {
    /// Uncontrollables the environment sets true.
    pub env: Vec<String>,
    /// What the planner chose (`idle`, `hold` or a controllable).
    pub behaviour: String,
    /// Committed automaton state after the tick.
    pub state: StateId,
    /// The letter had no transition from any consistent state: the run died.
    pub violation: bool,
}

/// The counter-strategy's play against the planner.
#[derive(Clone, PartialEq, Eq, Debug, Serialize)]
pub struct CounterPlay {
    pub ticks: Vec<WitnessTick>,
    /// The play repeats `ticks[cycle_start..]` forever (absent when the run died).
    pub cycle_start: Option<usize>,
    /// The automaton rejects the word (checked, not assumed).
    pub violating: bool,
    /// The σ_u word alone defeats every robot: with σ_u per tick as in
    /// `ticks[..]`, `ticks[word_cycle_start()..]` repeated forever, the
    /// automaton rejects every letter sequence whatever σ_c the robot sets
    /// (one behaviour or idle per tick) and whatever run it follows. Replayed
    /// open loop (a timeline), it defeats any planner. False also when the
    /// check's product exceeded [`MAX_OPEN_LOOP_NODES`].
    pub open_loop: bool,
    /// Human-readable explanation.
    pub story: String,
}

/// Largest product (automaton states × word positions) the open-loop check explores.
pub const MAX_OPEN_LOOP_NODES: usize = 2_000_000;

impl CounterPlay {
    /// Where the σ_u word's cycle starts: `cycle_start`, or for a play whose
    /// run died the last tick (its σ_u held forever).
    pub fn word_cycle_start(&self) -> usize {
        self.cycle_start
            .unwrap_or(self.ticks.len().saturating_sub(1))
    }

    /// The σ_u per tick as automaton-AP valuations, for replay.
    pub fn env_valuations(&self, model: &PlannerModel) -> Vec<Valuation> {
        self.ticks
            .iter()
            .map(|t| {
                let bools: Vec<bool> = model
                    .uncontrollables()
                    .iter()
                    .map(|u| t.env.contains(u))
                    .collect();
                model.env_from_bools(&bools)
            })
            .collect()
    }
}

/// Play the environment's winning strategy against the planner on `model`.
/// `None` when the solve found no counter-strategy.
pub fn counter_play(model: &PlannerModel, syn: &Synthesis) -> Option<CounterPlay> {
    let strat = syn.env_strategy.as_ref()?;
    let names = |e: usize| model.env_names(e);
    let mut run = PlannerState::new(model);
    // Counting node (Counting), DPA state (Parity); unused for PerState.
    let mut memory: usize = match strat {
        EnvStrategy::Parity => syn.parity.as_ref()?.dpa.initial as usize,
        _ => 0,
    };
    let mut seen: HashMap<(PlannerState, usize), usize> = HashMap::new();
    let mut ticks = Vec::new();
    let mut letters: Vec<Valuation> = Vec::new();
    let mut env_word: Vec<usize> = Vec::new();
    let mut cycle_start = None;
    let mut died = false;
    for t in 0..MAX_WITNESS_TICKS {
        let key = (run.clone(), memory);
        if let Some(&t0) = seen.get(&key) {
            cycle_start = Some(t0);
            break;
        }
        seen.insert(key, t);
        let e = match strat {
            EnvStrategy::PerState(choice) => {
                let c = choice[run.state() as usize];
                if c == crate::model::NONE {
                    0
                } else {
                    c as usize
                }
            }
            EnvStrategy::Counting { game } => game.safe_env_choice(memory).unwrap_or(0),
            EnvStrategy::Parity => syn
                .parity
                .as_ref()
                .and_then(|g| g.env_choice(memory as u32))
                .unwrap_or(0),
        };
        let v = model.env_valuation(e);
        let b = run.choose(model, v);
        let c = model.behaviour_letter(b);
        let out = run.step(model, v, c);
        letters.push(v | c);
        env_word.push(e);
        let violation = out.status == crate::state::Status::Violation;
        ticks.push(WitnessTick {
            env: names(e),
            behaviour: model.behaviour_name(b).to_string(),
            state: out.state,
            violation,
        });
        if let (EnvStrategy::Parity, Some(g)) = (strat, syn.parity.as_ref()) {
            let s = match b {
                PlannedBehaviour::Run(i) => i as u16 + 1,
                _ => 0,
            };
            memory = g.next(memory as u32, e, s) as usize;
        }
        if let EnvStrategy::Counting { game } = strat {
            let s = match b {
                PlannedBehaviour::Run(i) => i + 1,
                _ => 0,
            };
            match game.next(memory, e, s) {
                Some(j) => memory = j,
                None => break, // cannot happen on a safe strategy; stop the play
            }
        }
        if violation {
            died = true;
            break;
        }
    }
    let aut = model.automaton();
    let violating = if died {
        // A prefix with no run: no extension is accepted.
        !aut.accepts_lasso(&letters, &[0])
    } else if let Some(c0) = cycle_start {
        !aut.accepts_lasso(&letters[..c0], &letters[c0..])
    } else {
        false
    };
    let story = tell(model, &ticks, cycle_start, died);
    let word_cycle = cycle_start.unwrap_or(env_word.len().saturating_sub(1));
    let open_loop = !env_word.is_empty()
        && defeats_every_robot(&syn.arena, &env_word, word_cycle) == Some(true);
    Some(CounterPlay {
        ticks,
        cycle_start,
        violating,
        open_loop,
        story,
    })
}

/// Does the σ_u word `envs[..c] · envs[c..]^ω` (dense σ_u indices of `arena`)
/// defeat every robot, i.e. is there no accepting run of the automaton on
/// any letter sequence with that σ_u and any legal σ_c (idle or one
/// controllable) per tick? Büchi emptiness of the product of the arena with
/// the word's positions: accepting product nodes are pruned until each keeps
/// a path of ≥ 1 step back into the set (Emerson–Lei fixpoint); the robot
/// wins iff one survives. `None` when `envs` is empty, `c` out of range or
/// the product exceeds [`MAX_OPEN_LOOP_NODES`].
pub fn defeats_every_robot(arena: &Arena, envs: &[usize], c: usize) -> Option<bool> {
    let len = envs.len();
    if len == 0 || c >= len || arena.n.saturating_mul(len) > MAX_OPEN_LOOP_NODES {
        return None;
    }
    let node = |q: StateId, p: usize| q as usize * len + p;
    let next = |p: usize| if p + 1 < len { p + 1 } else { c };
    // Reachable product nodes, their successors and predecessors.
    let total = arena.n * len;
    let mut reach = vec![false; total];
    let mut succ: Vec<Vec<u32>> = vec![Vec::new(); total];
    let mut stack = vec![node(arena.initial, 0)];
    reach[node(arena.initial, 0)] = true;
    while let Some(v) = stack.pop() {
        let (q, p) = ((v / len) as StateId, v % len);
        let np = next(p);
        let mut out: Vec<u32> = arena
            .moves(q, envs[p])
            .iter()
            .map(|m| node(m.dst, np) as u32)
            .collect();
        out.sort_unstable();
        out.dedup();
        for &w in &out {
            if !reach[w as usize] {
                reach[w as usize] = true;
                stack.push(w as usize);
            }
        }
        succ[v] = out;
    }
    let mut pred: Vec<Vec<u32>> = vec![Vec::new(); total];
    for (v, out) in succ.iter().enumerate() {
        for &w in out {
            pred[w as usize].push(v as u32);
        }
    }
    let mut keep: Vec<bool> = (0..total)
        .map(|v| reach[v] && arena.accepting[v / len])
        .collect();
    loop {
        // Nodes with a path of ≥ 1 step into `keep`.
        let mut back = vec![false; total];
        let mut stack: Vec<usize> = (0..total).filter(|&v| keep[v]).collect();
        let mut seen = vec![false; total];
        while let Some(w) = stack.pop() {
            for &u in &pred[w] {
                back[u as usize] = true;
                if !seen[u as usize] {
                    seen[u as usize] = true;
                    stack.push(u as usize);
                }
            }
        }
        let mut changed = false;
        for v in 0..total {
            if keep[v] && !back[v] {
                keep[v] = false;
                changed = true;
            }
        }
        if !changed {
            return Some(!keep.iter().any(|&k| k));
        }
    }
}

fn set(names: &[String]) -> String {
    if names.is_empty() {
        "nothing".to_string()
    } else {
        names.join(" & ")
    }
}

fn tell(model: &PlannerModel, ticks: &[WitnessTick], cycle: Option<usize>, died: bool) -> String {
    let mut s = String::new();
    let mut prev: Option<&Vec<String>> = None;
    for (t, tick) in ticks.iter().enumerate() {
        if prev != Some(&tick.env) {
            s.push_str(&format!(
                "tick {t}: the environment sets {}; ",
                set(&tick.env)
            ));
            prev = Some(&tick.env);
        }
    }
    if died {
        let last = ticks.last().expect("a died play has a tick");
        let before = if ticks.len() >= 2 {
            ticks[ticks.len() - 2].state
        } else {
            model.automaton().initial
        };
        s.push_str(&format!(
            "at tick {} in state {before}, under {}, no single behaviour (nor idle) satisfies the specification{}: the run dies.",
            ticks.len() - 1,
            set(&last.env),
            demands(model, before, &last.env)
        ));
    } else if let Some(c0) = cycle {
        let states: Vec<String> = ticks[c0..].iter().map(|t| t.state.to_string()).collect();
        s.push_str(&format!(
            "from tick {c0} the play repeats states [{}] forever without visiting an accepting state: an eventuality the specification demands is never met.",
            states.join(", ")
        ));
    }
    s
}

/// What the labels out of `q` would need under `env`: controllables that must
/// be true together on every enabled letter (when that is why the robot fails).
fn demands(model: &PlannerModel, q: StateId, env: &[String]) -> String {
    let aut = model.automaton();
    let bools: Vec<bool> = model
        .uncontrollables()
        .iter()
        .map(|u| env.iter().any(|x| x == u))
        .collect();
    let base = model.env_from_bools(&bools);
    let ctrl: Vec<(usize, &String)> = model
        .controllables()
        .iter()
        .filter_map(|c| aut.ap_index(c).map(|i| (i, c)))
        .collect();
    if ctrl.len() > 12 {
        return String::new();
    }
    // The smallest set of controllables that enables some edge.
    let mut best: Option<u32> = None;
    for mask in 0u32..1 << ctrl.len() {
        if best.is_some_and(|b| b.count_ones() <= mask.count_ones()) {
            continue;
        }
        let letter = ctrl
            .iter()
            .enumerate()
            .filter(|(j, _)| mask >> j & 1 == 1)
            .fold(base, |l, (_, (i, _))| l | 1 << i);
        if aut.successors(q, letter).next().is_some() {
            best = Some(mask);
        }
    }
    match best {
        Some(m) if m.count_ones() >= 2 => {
            let need: Vec<&str> = ctrl
                .iter()
                .enumerate()
                .filter(|(j, _)| m >> j & 1 == 1)
                .map(|(_, (_, c))| c.as_str())
                .collect();
            format!(" (it demands {} on the same step)", need.join(" and "))
        }
        Some(_) => String::new(),
        None => " (there is no transition for any σ_c: from here the specification can no longer be met, e.g. obligations it has taken on clash on a later step)".to_string(),
    }
}
