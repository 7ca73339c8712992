//! STL reach `F_[0,t*] ‖x − x*‖ ≤ ε` as a time-varying CBF (paper §IV-B, §V):
//! `B(x, t) = ε² − ‖x − x*‖² + γ(t)`, with the exponential
//! `γ(t) = max{0, ‖x(0) − x*‖² (e^{−st} − e^{−st*}) / (1 − e^{−st*})}` of §V (s = 1/s in the
//! paper) or the linear `γ(t) = max{0, ‖x(0) − x*‖² (t* − t)/t*}` of §IV-B, and
//! `t* = ‖x(0) − x*‖ / v_u`. B(x(0), 0) = ε², and B ≥ 0 at t* means within ε.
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
    /// The "uniform velocity" v_u that sets the deadline.
    pub v_u_mps: f64,
    pub gamma: Gamma,
    /// Rate s of the exponential γ (1/s).
    pub rate_per_s: f64,
    /// Linear class-K rate α of the time-varying CBF (1/s).
    pub alpha_per_s: f64,
    /// Weight of the STL row's relaxation (large: relaxed only when safety demands it).
    pub slack_weight: f64,
}

impl Default for ReachParams {
    fn default() -> Self {
        ReachParams {
            epsilon_m: 0.05,
            v_u_mps: 0.2,
            gamma: Gamma::Exponential,
            rate_per_s: 1.0,
            alpha_per_s: 5.0,
            slack_weight: 1e6,
        }
    }
}

/// One reach task, started at `start_s` from `x0_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachTask {
    pub target_m: Vector3<f64>,
    pub start_s: f64,
    pub deadline_s: f64,
    /// ‖x(0) − x*‖².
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
        let dist = (x0_m - target_m).norm();
        ReachTask {
            target_m,
            start_s: now_s,
            deadline_s: (dist / params.v_u_mps).max(1e-3),
            k_m2: dist * dist,
            params,
        }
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

    pub fn barrier(&self, x: &Vector3<f64>, now_s: f64) -> ReachBarrier {
        let (g, dg) = self.gamma(self.clock_s(now_s));
        let e = x - self.target_m;
        let eps = self.params.epsilon_m;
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
            assert!((b.value - p.epsilon_m * p.epsilon_m).abs() < 1e-12);
        }
    }
}
