//! The adversary block: the environment playing the specification's counter-strategy live.
//!
//! Owns the adversary's position in the environment's winning strategy
//! ([`rtlplan_planner::game::adversary::EnvAdversary`], from the compiled scenario's
//! guarantees), tracked from the letters the task planner read, and the σ_u it wants next.
//! Each planner tick it reads that tick's letter [σ_u, σ_c] (the measured σ_c, whatever the
//! robot did), moves to the next position and says which propositions to set or clear so that
//! the next planner tick reads the strategy's σ_u: a counter-strategy that needs feedback
//! (`CounterPlay::open_loop` false) is then played against the robot the session really
//! runs, not against the planner's Mealy model, so the violation happens whenever the
//! environment wins. Must not apply events itself (the session routes them through the
//! environment, which records them like any other event) or read the planner's state.
//!
//! It drives what an event changes at once: `user` propositions (set / clear), `presence`
//! (person enters / leaves), and the directions of the world models that have an immediate
//! event: a stain the camera reports goes away (`clear_stain`), a gesture raises the back
//! (`gesture`), the towel dries (`towel_dries`). The other directions cannot be produced on
//! the tick the strategy needs them: a new stain is reported only after the camera's latency
//! (`latency_s`, 0.3 s on the whiteboard, 150 planner ticks at 500 Hz), the held object
//! becomes true only by the robot's own grasp and false only after the gripper has opened
//! (`drop_object`), the back is cleared and the towel made wet only by the robot's motion
//! (wiping, dipping, with the person squeezing), and the pan is heated only by the robot
//! pressing the stove. Those are moves the game gives the environment but the world shares
//! with the robot or delays; [`Adversary::blocked`] counts the planner ticks on which the
//! strategy wanted one, and from then on the play is not the strategy's.

use rtlplan_planner::game::adversary::EnvAdversary;

use crate::compiled::CompiledScenario;
use crate::event::EventKind;
use crate::scenario::Source;

/// Data of the adversary block (no heap data: dropping it on the real-time thread frees nothing).
#[derive(Clone, Copy, Debug)]
pub struct Adversary {
    /// Position in the strategy; `None` once a letter left it (the run died, or a letter the
    /// game does not know).
    pos: Option<u32>,
    /// Scenario uncontrollables the adversary sets: user and presence sources.
    driven: u64,
    /// Bit of the presence proposition, if any.
    presence: Option<u32>,
    /// Bits of the stain, gesture and towel propositions, if any (driven in one direction).
    stain: Option<u32>,
    gesture: Option<u32>,
    towel: Option<u32>,
    /// Planner ticks whose wanted σ_u differed on a proposition it cannot drive.
    blocked: u64,
}

impl Adversary {
    /// The adversary of `model`'s counter-strategy; `None` when the specification has none.
    pub fn new(model: &CompiledScenario) -> Option<Adversary> {
        let table = model.guarantees.adversary.as_ref()?;
        let s = &model.scenario;
        let driven = s
            .uncontrollable
            .iter()
            .enumerate()
            .filter(|(_, u)| matches!(u.source, Source::User | Source::Presence))
            .fold(0u64, |m, (i, _)| m | 1 << i);
        Some(Adversary {
            pos: Some(table.start()),
            driven,
            presence: s.source_id(Source::Presence).map(u32::from),
            stain: s.source_id(Source::StainCamera).map(u32::from),
            gesture: s.source_id(Source::Gesture).map(u32::from),
            towel: s.source_id(Source::Towel).map(u32::from),
            blocked: 0,
        })
    }

    fn table(model: &CompiledScenario) -> Option<&EnvAdversary> {
        model.guarantees.adversary.as_ref()
    }

    /// Read the letter of a planner tick (runtime bits: σ_u per scenario uncontrollable, σ_c
    /// per controllable) and move on. No allocation.
    pub fn observe(&mut self, model: &CompiledScenario, sigma_u: u64, sigma_c: u64) {
        let (Some(p), Some(table)) = (self.pos, Self::table(model)) else {
            return;
        };
        let (u, c) = model.letter(sigma_u, sigma_c);
        let e = model.planner.env_index(u);
        self.pos = model
            .planner
            .exact_slot_of(c)
            .and_then(|s| table.next(p, e, s));
    }

    /// The σ_u (runtime bits) the strategy plays at its position; `None` when it has nothing
    /// to play (left the strategy, or a position the environment does not win from).
    pub fn wanted(&self, model: &CompiledScenario) -> Option<u64> {
        let e = Self::table(model)?.choice(self.pos?)?;
        let v = model.planner.env_valuation(e);
        Some(
            model
                .u_bits()
                .iter()
                .enumerate()
                .filter(|(_, b)| v & **b != 0)
                .fold(0u64, |m, (i, _)| m | 1 << i),
        )
    }

    /// The events that turn `current` (runtime σ_u bits) into the wanted σ_u on the driven
    /// propositions, clears first (so that a member of an exclusive group is set last), then
    /// sets; passed one at a time to `apply`. Counts a blocked tick when the wanted σ_u
    /// differs on a proposition the adversary cannot drive. No allocation.
    pub fn play(
        &mut self,
        model: &CompiledScenario,
        current: u64,
        mut apply: impl FnMut(EventKind),
    ) {
        let Some(want) = self.wanted(model) else {
            return;
        };
        let n = model.scenario.uncontrollable.len();
        // The world models' immediate directions.
        let mut blocked = (want ^ current) & !self.driven & mask(n);
        let one_way = [
            (self.stain, false, EventKind::ClearStain),
            (self.gesture, true, EventKind::Gesture),
            (self.towel, false, EventKind::TowelDries),
        ];
        for (bit, value, event) in one_way {
            if let Some(b) = bit
                && blocked >> b & 1 == 1
                && (want >> b & 1 == 1) == value
            {
                apply(event);
                blocked &= !(1 << b);
            }
        }
        if blocked != 0 {
            self.blocked += 1;
        }
        let diff = (want ^ current) & self.driven;
        for value in [false, true] {
            for i in 0..n {
                if diff >> i & 1 == 0 || (want >> i & 1 == 1) != value {
                    continue;
                }
                apply(if self.presence == Some(i as u32) {
                    if value {
                        EventKind::PersonEnters
                    } else {
                        EventKind::PersonLeaves
                    }
                } else {
                    EventKind::Set {
                        prop: i as u16,
                        value,
                    }
                });
            }
        }
    }

    /// Planner ticks on which the strategy wanted a proposition it cannot drive.
    pub fn blocked(&self) -> u64 {
        self.blocked
    }

    /// Whether the adversary still follows the strategy.
    pub fn playing(&self) -> bool {
        self.pos.is_some()
    }
}

fn mask(n: usize) -> u64 {
    if n >= 64 { u64::MAX } else { (1u64 << n) - 1 }
}
