//! The pan of the cooking task: a first-order temperature model heated by the stove button.
//!
//! Owns dT/dt = −k (T − T_amb) + H·[stove on]; the stove turns on for `stove_on_s` whenever the
//! TCP is within `button_radius_m` of the button (so holding the button keeps it on). `hot` has
//! hysteresis (on at `hot_on_c`, off below `hot_off_c`). Simulated seconds only.

use crate::scenario::PanParams;

#[derive(Clone, Debug)]
pub struct Pan {
    params: PanParams,
    button_m: [f64; 3],
    temp_c: f64,
    stove_until_s: f64,
    hot: bool,
}

impl Pan {
    pub fn new(params: PanParams, button_m: [f64; 3]) -> Pan {
        let hot = params.initial_c >= params.hot_on_c;
        Pan {
            temp_c: params.initial_c,
            params,
            button_m,
            stove_until_s: f64::NEG_INFINITY,
            hot,
        }
    }

    pub fn step(&mut self, now_s: f64, dt_s: f64, tcp: [f64; 3]) {
        let d2: f64 = (0..3).map(|k| (tcp[k] - self.button_m[k]).powi(2)).sum();
        if d2.sqrt() <= self.params.button_radius_m {
            self.stove_until_s = now_s + self.params.stove_on_s;
        }
        let heating = if now_s < self.stove_until_s {
            self.params.heating_c_per_s
        } else {
            0.0
        };
        self.temp_c +=
            dt_s * (heating - self.params.cooling_per_s * (self.temp_c - self.params.ambient_c));
        if self.temp_c >= self.params.hot_on_c {
            self.hot = true;
        } else if self.temp_c < self.params.hot_off_c {
            self.hot = false;
        }
    }

    pub fn hot(&self) -> bool {
        self.hot
    }

    pub fn temp_c(&self) -> f64 {
        self.temp_c
    }

    pub fn stove_on(&self, now_s: f64) -> bool {
        now_s < self.stove_until_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cools_below_threshold_then_pressing_heats_it_back() {
        let p = PanParams::default();
        let button = [0.5, 0.3, 0.1];
        let mut pan = Pan::new(p.clone(), button);
        assert!(pan.hot());
        let dt = 1e-3;
        let mut t = 0.0;
        while pan.hot() && t < 100.0 {
            pan.step(t, dt, [0.0, 0.0, 0.5]);
            t += dt;
        }
        // Newton cooling from 80 to 65 with k = 0.02: ln(60/45)/0.02 ≈ 14.4 s.
        let expected =
            ((p.initial_c - p.ambient_c) / (p.hot_off_c - p.ambient_c)).ln() / p.cooling_per_s;
        assert!(
            (t - expected).abs() < 0.05,
            "cooled after {t} s, expected {expected}"
        );
        let t_press = t;
        while !pan.hot() && t < t_press + 30.0 {
            pan.step(t, dt, button);
            t += dt;
        }
        assert!(pan.hot());
        assert!(t - t_press < 3.0, "heating took {} s", t - t_press);
    }
}
