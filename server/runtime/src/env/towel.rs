//! The towel of the mannequin task: dries, is dipped in the bowl, is squeezed by the person.
//!
//! Owns the towel's state machine in simulated seconds: `wet` → dry `dry_period_s` after it was
//! last made wet (or on a "dries now" event) → soaked when the TCP dips within `dip_radius_m` of
//! the water point → wet again after the person (present) has squeezed it for `squeeze_s` with
//! the TCP within `squeeze_radius_m` of the squeeze point. Must not know about behaviours.

use crate::scenario::TowelParams;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TowelState {
    Wet,
    Dry,
    Soaked,
}

#[derive(Clone, Debug)]
pub struct Towel {
    params: TowelParams,
    water_m: [f64; 3],
    squeeze_m: [f64; 3],
    state: TowelState,
    wet_since_s: f64,
    squeezed_s: f64,
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Towel {
    pub fn new(params: TowelParams, water_m: [f64; 3], squeeze_m: [f64; 3]) -> Towel {
        let state = if params.initially_wet {
            TowelState::Wet
        } else {
            TowelState::Dry
        };
        Towel {
            params,
            water_m,
            squeeze_m,
            state,
            wet_since_s: 0.0,
            squeezed_s: 0.0,
        }
    }

    pub fn dry_now(&mut self) {
        self.state = TowelState::Dry;
    }

    pub fn step(&mut self, now_s: f64, dt_s: f64, tcp: [f64; 3], person_present: bool) {
        match self.state {
            TowelState::Wet => {
                if now_s - self.wet_since_s >= self.params.dry_period_s {
                    self.state = TowelState::Dry;
                }
            }
            TowelState::Dry => {
                if dist(tcp, self.water_m) <= self.params.dip_radius_m {
                    self.state = TowelState::Soaked;
                    self.squeezed_s = 0.0;
                }
            }
            TowelState::Soaked => {
                if person_present && dist(tcp, self.squeeze_m) <= self.params.squeeze_radius_m {
                    self.squeezed_s += dt_s;
                    if self.squeezed_s >= self.params.squeeze_s {
                        self.state = TowelState::Wet;
                        self.wet_since_s = now_s;
                    }
                } else {
                    self.squeezed_s = 0.0;
                }
            }
        }
    }

    /// The proposition `wet`.
    pub fn wet(&self) -> bool {
        self.state == TowelState::Wet
    }

    pub fn state(&self) -> TowelState {
        self.state
    }

    /// Seconds until the towel dries (0 when not wet).
    pub fn remaining_s(&self, now_s: f64) -> f64 {
        if self.wet() {
            (self.params.dry_period_s - (now_s - self.wet_since_s)).max(0.0)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dries_then_dip_then_squeeze_makes_it_wet() {
        let p = TowelParams {
            dry_period_s: 30.0,
            squeeze_s: 1.0,
            ..TowelParams::default()
        };
        let water = [0.6, -0.3, 0.1];
        let squeeze = [0.6, -0.3, 0.3];
        let mut t = Towel::new(p, water, squeeze);
        let far = [0.3, 0.3, 0.4];
        let dt = 1e-3;
        let mut now = 0.0;
        while now < 29.99 {
            t.step(now, dt, far, false);
            now += dt;
        }
        assert!(t.wet());
        t.step(30.0, dt, far, false);
        assert_eq!(t.state(), TowelState::Dry);
        // Squeezing a dry towel does nothing.
        t.step(30.1, dt, squeeze, true);
        assert_eq!(t.state(), TowelState::Dry);
        t.step(31.0, dt, water, false);
        assert_eq!(t.state(), TowelState::Soaked);
        // Squeeze without a person: nothing; with: wet after 1 s.
        for k in 0..2000 {
            t.step(32.0 + k as f64 * dt, dt, squeeze, false);
        }
        assert_eq!(t.state(), TowelState::Soaked);
        let mut k = 0;
        while !t.wet() {
            t.step(35.0 + k as f64 * dt, dt, squeeze, true);
            k += 1;
        }
        assert!((k as f64 * dt - 1.0).abs() < 2e-3, "{k}");
    }
}
