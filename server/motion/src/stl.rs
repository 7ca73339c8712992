//! STL reach `F_[0,t*] ‖x − x*‖ ≤ ε` as a time-varying CBF (paper §IV-B, §V):
//! `B(x, t) = ε² − ‖x − x*‖² + γ(t)`, with the exponential
//! `γ(t) = max{0, ‖x(0) − x*‖² (e^{−st} − e^{−st*}) / (1 − e^{−st*})}` of §V (s = 1/s in the
//! paper) or the linear `γ(t) = max{0, ‖x(0) − x*‖² (t* − t)/t*}` of §IV-B, and
//! `t* = ‖x(0) − x*‖ / v_u`. B(x(0), 0) = ε² (or more with the initial margin), and B ≥ 0
//! at t* means within ε.
//!
//! Discrete time: B is concave in x, so a tick of length h loses up to h²‖ẋ‖² below the
//! continuous-time bound, which the α-recovery would let accumulate to −h‖ẋ‖²/α; the planner
//! therefore adds the margin h‖ẋ_prev‖² to the row (exact up to the change of speed).
//! Note the paper's γ has a kink at t* (γ̇ jumps to 0), which makes the command jump by
//! |γ̇(t*)| / (2‖x − x*‖) if the robot still rides the barrier then.
//!
//! Owns the barrier of one reach task and its clock; the QP row is built by the planner.

use nalgebra::Vector3;

/// Which γ shrinks the ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gamma {
    Exponential,
    Linear,
}

/// Parameters of reach behaviours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachParams {
    pub epsilon_m: f64,
    /// The barrier's ball shrinks to `barrier_fraction · ε` (< 1), so that a robot riding
    /// the barrier is strictly within ε at a tick before t* despite sampling (the authors
    /// used ε_B = 2 cm against a 7 cm reach test, AUTHORS-IMPLEMENTATION §2.2).
    pub barrier_fraction: f64,
    /// The "uniform velocity" v_u that sets the deadline.
    pub v_u_mps: f64,
    pub gamma: Gamma,
    /// Rate s of the exponential γ (1/s).
    pub rate_per_s: f64,
    /// Linear class-K rate α of the time-varying CBF (1/s).
    pub alpha_per_s: f64,
    /// Weight of the STL row's relaxation (large: relaxed only when safety demands it).
    pub slack_weight: f64,
    /// Initial margin m: γ(0) = (‖x(0) − x*‖ + m)² − ε² instead of ‖x(0) − x*‖², so the
    /// barrier starts with slack (the authors' ε_margin, AUTHORS-IMPLEMENTATION §1.5) and the
    /// command does not jump at the switch. m = 0 is the paper's printed γ.
    pub initial_margin_m: f64,
    /// Nominal approach f̂ of a reach without a DS drift: straight at the target at
    /// `approach_speed_factor · v_u`, slowing as `approach_gain_per_s · ‖x* − x‖` near it.
    /// With f̂ = 0 the minimum-norm QP rides the shrinking ball's boundary and arrives exactly
    /// at t*, where the paper's γ makes the ball's radius shrink ever faster (|γ̇(t*)| / 2ε):
    /// the impedance-controlled arm lags, overshoots and misses. Approaching at twice v_u
    /// arrives at about half the deadline, with the barrier as the guarantee behind it.
    pub approach_speed_factor: f64,
    pub approach_gain_per_s: f64,
    /// A reach blends out of the previous behaviour over at most this fraction of its
    /// deadline (a 0.27 s reach would otherwise spend it all inside a 0.67 s ramp).
    pub mix_fraction: f64,
}

impl Default for ReachParams {
    fn default() -> Self {
        ReachParams {
            epsilon_m: 0.05,
            barrier_fraction: 0.8,
            v_u_mps: 0.2,
            gamma: Gamma::Exponential,
            rate_per_s: 1.0,
            alpha_per_s: 5.0,
            slack_weight: 1e6,
            initial_margin_m: 0.05,
            approach_speed_factor: 2.0,
            approach_gain_per_s: 8.0,
            mix_fraction: 0.25,
        }
    }
}

impl ReachParams {
    /// The nominal approach velocity at `x` towards `target` (m/s), capped at `max_speed_mps`.
    pub fn approach(
        &self,
        x: &Vector3<f64>,
        target: &Vector3<f64>,
        max_speed_mps: f64,
    ) -> Vector3<f64> {
        let e = target - x;
        let d = e.norm();
        let v = (self.approach_speed_factor * self.v_u_mps).min(max_speed_mps);
        if d < 1e-12 {
            Vector3::zeros()
        } else {
            e * (self.approach_gain_per_s.min(v / d))
        }
    }

    /// Final radius of the barrier's ball.
    pub fn barrier_radius_m(&self) -> f64 {
        self.epsilon_m * self.barrier_fraction
    }
}

/// One reach task, started at `start_s` from `x0_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachTask {
    pub target_m: Vector3<f64>,
    pub start_s: f64,
    pub deadline_s: f64,
    /// γ(0): ‖x(0) − x*‖² (paper) or (‖x(0) − x*‖ + m)² − ε² with the margin.
    pub k_m2: f64,
    pub params: ReachParams,
}

/// B and its partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachBarrier {
    pub value: f64,
    pub dbdx: Vector3<f64>,
    pub dbdt: f64,
}

impl ReachTask {
    /// Starts a task now; the deadline is `‖x0 − x*‖ / v_u` (at least one millisecond).
    pub fn start(
        target_m: Vector3<f64>,
        x0_m: Vector3<f64>,
        now_s: f64,
        params: ReachParams,
    ) -> Self {
        Self::start_mixing(target_m, x0_m, now_s, params, 0.0, 0.0)
    }

    /// Starts a task whose first `mix_s` seconds are a mixing ramp from a command of speed
    /// `speed_mps`: γ(0) is enlarged so that the ball at t = mix_s still contains every state
    /// reachable at that speed (`(d₀ + m + mix_s·speed)² − ε² ≤ γ(mix_s)`), so the barrier
    /// does not fight the ramp while the clock already runs from the switch. Only done when
    /// the ramp leaves at least a quarter of γ's decay (else the margin alone applies).
    pub fn start_mixing(
        target_m: Vector3<f64>,
        x0_m: Vector3<f64>,
        now_s: f64,
        params: ReachParams,
        mix_s: f64,
        speed_mps: f64,
    ) -> Self {
        let dist = (x0_m - target_m).norm();
        let eps2 = params.barrier_radius_m().powi(2);
        // The margin is at most half the distance: a short reach has a short deadline, and a
        // ball that must shrink by a fixed 5 cm in, say, 0.1 s makes ∂B/∂t so large that the
        // QP demands ~0.5 m/s for a 2 cm reach (and the arm, jolted, oscillates).
        let margin_m = params.initial_margin_m.min(0.5 * dist);
        let mut k_m2 = if margin_m > 0.0 {
            ((dist + margin_m).powi(2) - eps2).max(0.0)
        } else {
            dist * dist
        };
        let deadline_s = (dist / params.v_u_mps).max(1e-3);
        let mut task = ReachTask {
            target_m,
            start_s: now_s,
            deadline_s,
            k_m2,
            params,
        };
        if mix_s > 0.0 && speed_mps > 0.0 && deadline_s > mix_s {
            task.k_m2 = 1.0;
            let frac = task.gamma(mix_s).0;
            if frac >= 0.25 {
                let need = (dist + margin_m + mix_s * speed_mps).powi(2) - eps2;
                k_m2 = k_m2.max(need / frac);
            }
            task.k_m2 = k_m2;
        }
        task
    }

    /// Time on the STL clock.
    pub fn clock_s(&self, now_s: f64) -> f64 {
        now_s - self.start_s
    }

    /// γ(t) and dγ/dt.
    pub fn gamma(&self, t: f64) -> (f64, f64) {
        let ts = self.deadline_s;
        if t >= ts {
            return (0.0, 0.0);
        }
        let t = t.max(0.0);
        match self.params.gamma {
            Gamma::Exponential => {
                let s = self.params.rate_per_s;
                let end = (-s * ts).exp();
                let den = 1.0 - end;
                let e = (-s * t).exp();
                (self.k_m2 * (e - end) / den, -self.k_m2 * s * e / den)
            }
            Gamma::Linear => (self.k_m2 * (ts - t) / ts, -self.k_m2 / ts),
        }
    }

    /// Peak speed of the shrinking ball's radius r(t) = √(ε² + γ(t)): the speed a robot that
    /// rides the barrier needs (the paper's exponential γ has γ̇(t*) ≠ 0, so this peaks at the
    /// deadline: |γ̇(t*)| / 2ε). Grid of 256 points over [0, t*].
    pub fn peak_speed_mps(&self) -> f64 {
        let eps2 = self.params.barrier_radius_m().powi(2);
        (0..256)
            .map(|i| {
                let t = self.deadline_s * i as f64 / 255.0 * (1.0 - 1e-9);
                let (g, dg) = self.gamma(t);
                dg.abs() / (2.0 * (eps2 + g).sqrt())
            })
            .fold(0.0, f64::max)
    }

    pub fn barrier(&self, x: &Vector3<f64>, now_s: f64) -> ReachBarrier {
        let (g, dg) = self.gamma(self.clock_s(now_s));
        let e = x - self.target_m;
        let eps = self.params.barrier_radius_m();
        ReachBarrier {
            value: eps * eps - e.norm_squared() + g,
            dbdx: -2.0 * e,
            dbdt: dg,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_boundary_values_and_derivative() {
        for gamma in [Gamma::Exponential, Gamma::Linear] {
            let p = ReachParams {
                gamma,
                initial_margin_m: 0.0,
                ..ReachParams::default()
            };
            let task = ReachTask::start(
                Vector3::new(0.5, 0.0, 0.1),
                Vector3::new(0.1, 0.2, 0.3),
                2.0,
                p,
            );
            let (g0, _) = task.gamma(0.0);
            assert!((g0 - task.k_m2).abs() < 1e-12);
            assert_eq!(task.gamma(task.deadline_s).0, 0.0);
            let h = 1e-6;
            let t = 0.3 * task.deadline_s;
            let fd = (task.gamma(t + h).0 - task.gamma(t - h).0) / (2.0 * h);
            assert!((fd - task.gamma(t).1).abs() < 1e-6);
            let b = task.barrier(&Vector3::new(0.1, 0.2, 0.3), 2.0);
            assert!((b.value - p.barrier_radius_m().powi(2)).abs() < 1e-12);
        }
    }
}
