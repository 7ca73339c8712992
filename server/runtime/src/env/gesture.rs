//! The person's gesture on the mannequin's back.
//!
//! Owns `back`: raised by a gesture event, cleared once the TCP has spent `wipe_s` (cumulative)
//! inside the back region since the gesture. Simulated seconds.

use crate::scenario::GestureParams;

#[derive(Clone, Debug)]
pub struct Gesture {
    params: GestureParams,
    active: bool,
    wiped_s: f64,
}

impl Gesture {
    pub fn new(params: GestureParams) -> Gesture {
        Gesture {
            params,
            active: false,
            wiped_s: 0.0,
        }
    }

    pub fn gesture(&mut self) {
        if !self.active {
            self.active = true;
            self.wiped_s = 0.0;
        }
    }

    pub fn step(&mut self, dt_s: f64, tcp: [f64; 3]) {
        if !self.active {
            return;
        }
        let inside = (0..3).all(|k| {
            tcp[k] >= self.params.region_min_m[k] && tcp[k] <= self.params.region_max_m[k]
        });
        if inside {
            self.wiped_s += dt_s;
            if self.wiped_s >= self.params.wipe_s {
                self.active = false;
            }
        }
    }

    pub fn back(&self) -> bool {
        self.active
    }

    pub fn progress(&self) -> f64 {
        if self.active {
            (self.wiped_s / self.params.wipe_s).min(1.0)
        } else {
            0.0
        }
    }
}
