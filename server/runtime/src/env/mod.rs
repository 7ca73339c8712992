//! The simulated world around the robot and its sensors: the source of σ_u.
//!
//! Owns the environment models (user buttons, stain + camera, towel, gesture, presence, pan),
//! the active push, and the mapping of each model to its uncontrollable proposition bit. It is a
//! block: `step` takes the robot's observable state and returns σ_u and the world's inputs to the
//! robot (external force, "the grip slipped"). Everything is in simulated seconds.
//! Must not touch the robot's state or any planner: the gripper's hold on the object is read
//! from the robot, never decided here (except that a hard push makes the grip slip).

pub mod gesture;
pub mod pan;
pub mod reach;
pub mod stain;
pub mod towel;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::event::EventKind;
use crate::scenario::{Scenario, Source};

use gesture::Gesture;
use pan::Pan;
use stain::Stain;
use towel::Towel;

/// What the environment reads from the robot each tick.
#[derive(Clone, Copy, Debug, Default)]
pub struct EnvInput {
    pub tcp_m: [f64; 3],
    /// The gripper holds the scenario's object.
    pub holding_object: bool,
}

/// What the environment gives back each tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvOutput {
    pub sigma_u: u64,
    /// External force on the end effector (base frame).
    pub force_n: [f64; 3],
    /// The gripper must open now (commanded drop, or a push above the grip's threshold).
    pub release_object: bool,
    pub person_present: bool,
}

#[derive(Clone, Debug)]
pub struct Environment {
    user_bits: u64,
    groups: Vec<u64>,
    bit_stain: Option<u32>,
    bit_object: Option<u32>,
    bit_gesture: Option<u32>,
    bit_towel: Option<u32>,
    bit_presence: Option<u32>,
    bit_pan: Option<u32>,
    pub stain: Option<Stain>,
    pub towel: Option<Towel>,
    pub gesture: Option<Gesture>,
    pub pan: Option<Pan>,
    person: bool,
    hand_m: Option<[f64; 3]>,
    push_force_n: [f64; 3],
    push_until_s: f64,
    release_pending: bool,
    drop_force_n: f64,
    rng: ChaCha8Rng,
}

fn bit(s: &Scenario, src: Source) -> Option<u32> {
    s.source_id(src).map(u32::from)
}

/// The environment's random stream of a run's seed: separate from any other consumer of it.
fn rng_of(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_0fe4_u64)
}

impl Environment {
    pub fn new(s: &Scenario, seed: u64) -> Environment {
        let mut user_bits = 0u64;
        let mut groups: Vec<(String, u64)> = Vec::new();
        for (i, u) in s.uncontrollable.iter().enumerate() {
            if u.source == Source::User && u.initial {
                user_bits |= 1 << i;
            }
            if let Some(g) = &u.group {
                match groups.iter_mut().find(|(n, _)| n == g) {
                    Some((_, m)) => *m |= 1 << i,
                    None => groups.push((g.clone(), 1 << i)),
                }
            }
        }
        let e = &s.environment;
        let point = |name: &str| s.point(name).unwrap_or([0.0; 3]);
        Environment {
            user_bits,
            groups: groups.into_iter().map(|(_, m)| m).collect(),
            bit_stain: bit(s, Source::StainCamera),
            bit_object: bit(s, Source::GripperObject),
            bit_gesture: bit(s, Source::Gesture),
            bit_towel: bit(s, Source::Towel),
            bit_presence: bit(s, Source::Presence),
            bit_pan: bit(s, Source::Pan),
            stain: s
                .scene
                .board
                .clone()
                .map(|b| Stain::new(b, e.camera.clone(), e.stain.clone())),
            towel: bit(s, Source::Towel).map(|_| {
                Towel::new(
                    e.towel.clone(),
                    point(&e.towel.water_point),
                    point(&e.towel.squeeze_point),
                )
            }),
            gesture: bit(s, Source::Gesture).map(|_| Gesture::new(e.gesture.clone())),
            pan: bit(s, Source::Pan).map(|_| Pan::new(e.pan.clone(), point(&e.pan.button_point))),
            person: false,
            hand_m: s.point(&e.presence.hand_point),
            push_force_n: [0.0; 3],
            push_until_s: f64::NEG_INFINITY,
            release_pending: false,
            drop_force_n: e.gripper.drop_force_n,
            rng: rng_of(seed),
        }
    }

    /// Draw the camera noise from `seed`'s stream from now on (a live seed change that keeps
    /// the world); the world's state is untouched. No allocation.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = rng_of(seed);
    }

    /// Why `ev` would be refused here (a stain out of the board or of the robot's reach),
    /// before applying it; events that merely do not apply are not errors.
    pub fn check(&self, ev: &EventKind) -> Result<(), String> {
        match (ev, &self.stain) {
            (EventKind::PlaceStain { center_m, size_m }, Some(s)) => {
                s.check(*center_m, *size_m).map(|_| ())
            }
            _ => Ok(()),
        }
    }

    /// Apply an event; returns false when it does not apply to this scenario (ignored).
    pub fn apply(&mut self, now_s: f64, ev: &EventKind, n_props: usize) -> bool {
        match *ev {
            EventKind::Set { prop, value } => {
                if usize::from(prop) >= n_props {
                    return false;
                }
                let b = 1u64 << prop;
                if value {
                    for g in &self.groups {
                        if g & b != 0 {
                            self.user_bits &= !g;
                        }
                    }
                    self.user_bits |= b;
                } else {
                    self.user_bits &= !b;
                }
                true
            }
            EventKind::PlaceStain { center_m, size_m } => match &mut self.stain {
                Some(s) => s.place(center_m, size_m, now_s),
                None => false,
            },
            EventKind::ClearStain => match &mut self.stain {
                Some(s) => {
                    s.clear();
                    true
                }
                None => false,
            },
            EventKind::DropObject => {
                self.release_pending = true;
                self.bit_object.is_some()
            }
            EventKind::Push {
                force_n,
                duration_s,
            } => {
                self.push_force_n = force_n;
                self.push_until_s = now_s + duration_s;
                let f = (force_n[0].powi(2) + force_n[1].powi(2) + force_n[2].powi(2)).sqrt();
                if f > self.drop_force_n {
                    self.release_pending = true;
                }
                true
            }
            EventKind::Gesture => match &mut self.gesture {
                Some(g) => {
                    g.gesture();
                    true
                }
                None => false,
            },
            EventKind::PersonEnters => {
                self.person = true;
                true
            }
            EventKind::PersonLeaves => {
                self.person = false;
                true
            }
            EventKind::TowelDries => match &mut self.towel {
                Some(t) => {
                    t.dry_now();
                    true
                }
                None => false,
            },
        }
    }

    /// Advance every model by one tick and read the propositions.
    pub fn step(&mut self, now_s: f64, dt_s: f64, input: &EnvInput) -> EnvOutput {
        let tcp = input.tcp_m;
        if let Some(s) = &mut self.stain {
            s.step(now_s, tcp, &mut self.rng);
        }
        if let Some(t) = &mut self.towel {
            t.step(now_s, dt_s, tcp, self.person);
        }
        if let Some(g) = &mut self.gesture {
            g.step(dt_s, tcp);
        }
        if let Some(p) = &mut self.pan {
            p.step(now_s, dt_s, tcp);
        }
        let mut sigma = self.user_bits;
        let mut set = |b: Option<u32>, v: bool| {
            if let (Some(b), true) = (b, v) {
                sigma |= 1 << b;
            }
        };
        set(
            self.bit_stain,
            self.stain.as_ref().is_some_and(|s| s.detected().is_some()),
        );
        set(self.bit_object, input.holding_object);
        set(
            self.bit_gesture,
            self.gesture.as_ref().is_some_and(Gesture::back),
        );
        set(self.bit_towel, self.towel.as_ref().is_some_and(Towel::wet));
        set(self.bit_presence, self.person);
        set(self.bit_pan, self.pan.as_ref().is_some_and(Pan::hot));
        let pushing = now_s < self.push_until_s;
        let release = std::mem::take(&mut self.release_pending);
        EnvOutput {
            sigma_u: sigma,
            force_n: if pushing { self.push_force_n } else { [0.0; 3] },
            release_object: release,
            person_present: self.person,
        }
    }

    /// Take the world's state from `old` (the environment of `old_s`, a scenario with the
    /// same scene and environment models as this one's `new_s`, but other uncontrollable
    /// propositions): the stain, towel, gesture and pan models where both have them, the
    /// person, the push, a pending release, the random stream, and every `user`
    /// proposition's value by name (one `new_s` adds starts at its initial value). Moves
    /// only: no allocation. `old` keeps what this environment had.
    pub fn take_world_from(&mut self, old: &mut Environment, old_s: &Scenario, new_s: &Scenario) {
        std::mem::swap(&mut self.stain, &mut old.stain);
        if self.towel.is_some() && old.towel.is_some() {
            std::mem::swap(&mut self.towel, &mut old.towel);
        }
        if self.gesture.is_some() && old.gesture.is_some() {
            std::mem::swap(&mut self.gesture, &mut old.gesture);
        }
        if self.pan.is_some() && old.pan.is_some() {
            std::mem::swap(&mut self.pan, &mut old.pan);
        }
        self.person = old.person;
        self.push_force_n = old.push_force_n;
        self.push_until_s = old.push_until_s;
        self.release_pending = old.release_pending;
        std::mem::swap(&mut self.rng, &mut old.rng);
        for (i, u) in new_s.uncontrollable.iter().enumerate() {
            if u.source != Source::User {
                continue;
            }
            let was = old_s
                .uncontrollable
                .iter()
                .position(|o| o.source == Source::User && o.name == u.name);
            if let Some(j) = was {
                let b = 1u64 << i;
                if old.user_bits >> j & 1 == 1 {
                    self.user_bits |= b;
                } else {
                    self.user_bits &= !b;
                }
            }
        }
    }

    pub fn person_present(&self) -> bool {
        self.person
    }

    /// The person's hand (centre of a `follows_person` safety sphere) while present.
    pub fn hand_m(&self) -> Option<[f64; 3]> {
        if self.person { self.hand_m } else { None }
    }

    pub fn pushing(&self, now_s: f64) -> bool {
        now_s < self.push_until_s
    }
}
