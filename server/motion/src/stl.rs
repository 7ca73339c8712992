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
//! Along a transit ([`crate::transit`]: via points around obstacles) the distance is the
//! remaining path length L(x) = ‖x − w_k‖ + Σ (legs after w_k) instead of ‖x − x*‖:
//! `B = ε² − L(x)² + γ(t)` with γ's K from the path's length. L ≥ ‖x − x*‖, so B ≥ 0 at t*
//! still means within ε; the deadline t* stays ‖x(0) − x*‖ / v_u (the specification's).
//! The leg advances once within [`VIA_REACHED_M`] of its via point; L only drops at the
//! switch (triangle inequality), so B never jumps down. L² is convex, so the concave-barrier
//! margin above holds with its curvature L / ‖x − w_k‖ (≥ 1, 1 on the last leg).
//!
//! Owns the barrier of one reach task and its clock; the QP row is built by the planner.

use nalgebra::Vector3;

use crate::transit::Transit;

/// A transit's leg is done once the TCP is this close to its via point (m).
pub const VIA_REACHED_M: f64 = 0.03;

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

    /// The nominal approach at `x` towards the next point `aim` of a path with `remaining_m`
    /// left (slowing only near the path's end, not at its via points), `stretch` times
    /// faster than a straight approach: the path `stretch` times longer than the straight
    /// line is covered in the same time, so it arrives as early before t* as a straight
    /// reach (soak seed 85: at 2·v_u a transit arrived late, the barrier's small ball then
    /// drove the descent at 0.68 m/s and the towel 7 mm into the bowl).
    pub fn approach_along(
        &self,
        x: &Vector3<f64>,
        aim: &Vector3<f64>,
        remaining_m: f64,
        stretch: f64,
        max_speed_mps: f64,
    ) -> Vector3<f64> {
        let e = aim - x;
        let d = e.norm();
        let v = (self.approach_speed_factor * self.v_u_mps * stretch).min(max_speed_mps);
        if d < 1e-12 {
            Vector3::zeros()
        } else {
            e * (self.approach_gain_per_s * remaining_m).min(v) / d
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
    /// Via points to pass on the way (none: straight), and the next one's index.
    pub path: Transit,
    pub leg: u8,
    /// The path's length over the straight distance at the start (1 when straight).
    pub stretch: f64,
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
        Self::start_mixing(target_m, Transit::default(), x0_m, now_s, params, 0.0, 0.0)
    }

    /// The task started again from `x_m` now (a missed deadline): the via points not passed
    /// yet are kept, t* is from here.
    pub fn restart(&self, x_m: Vector3<f64>, now_s: f64) -> Self {
        let path = self.path.from_leg(usize::from(self.leg));
        Self::start_mixing(self.target_m, path, x_m, now_s, self.params, 0.0, 0.0)
    }

    /// Starts a task whose first `mix_s` seconds are a mixing ramp from a command of speed
    /// `speed_mps`: γ(0) is enlarged so that the ball at t = mix_s still contains every state
    /// reachable at that speed (`(d₀ + m + mix_s·speed)² − ε² ≤ γ(mix_s)`), so the barrier
    /// does not fight the ramp while the clock already runs from the switch. Only done when
    /// the ramp leaves at least a quarter of γ's decay (else the margin alone applies).
    /// Along `path`, γ's K is from the path's length; t* from the straight distance.
    pub fn start_mixing(
        target_m: Vector3<f64>,
        path: Transit,
        x0_m: Vector3<f64>,
        now_s: f64,
        params: ReachParams,
        mix_s: f64,
        speed_mps: f64,
    ) -> Self {
        let straight = (x0_m - target_m).norm();
        let dist = path.length_m(&x0_m, &target_m);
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
        let deadline_s = (straight / params.v_u_mps).max(1e-3);
        let mut task = ReachTask {
            target_m,
            start_s: now_s,
            deadline_s,
            k_m2,
            params,
            path,
            leg: 0,
            stretch: if straight > 1e-9 {
                (dist / straight).max(1.0)
            } else {
                1.0
            },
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

    /// The next point of the path: the via point of the current leg, else the target.
    pub fn aim(&self) -> Vector3<f64> {
        self.path.aim(self.leg, &self.target_m)
    }

    /// Path length left from `x` (m): ‖x − x*‖ on the last leg.
    pub fn remaining_m(&self, x: &Vector3<f64>) -> f64 {
        self.path.remaining_m(self.leg, x, &self.target_m)
    }

    /// Moves to the next leg once `x` is within [`VIA_REACHED_M`] of the current via point.
    pub fn advance(&mut self, x: &Vector3<f64>) {
        self.leg = self.path.advance(self.leg, x, VIA_REACHED_M);
    }

    /// Curvature factor of −L² at `x` relative to −‖x − x*‖² (≥ 1): L / ‖x − w_k‖.
    pub fn curvature(&self, x: &Vector3<f64>) -> f64 {
        let d = (x - self.aim()).norm();
        if usize::from(self.leg) >= self.path.via().len() || d < 1e-9 {
            1.0
        } else {
            (self.remaining_m(x) / d).max(1.0)
        }
    }

    pub fn barrier(&self, x: &Vector3<f64>, now_s: f64) -> ReachBarrier {
        let (g, dg) = self.gamma(self.clock_s(now_s));
        let eps = self.params.barrier_radius_m();
        let e = x - self.aim();
        if usize::from(self.leg) >= self.path.via().len() {
            return ReachBarrier {
                value: eps * eps - e.norm_squared() + g,
                dbdx: -2.0 * e,
                dbdt: dg,
            };
        }
        let len = self.remaining_m(x);
        let d = e.norm();
        ReachBarrier {
            value: eps * eps - len * len + g,
            dbdx: if d > 1e-12 {
                e * (-2.0 * len / d)
            } else {
                Vector3::zeros()
            },
            dbdt: dg,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transit::Transit;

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

    /// Along a transit: B starts as the straight reach's would from the path's length, its
    /// gradient is the finite difference of its value, the path length bounds the distance
    /// (so B ≥ 0 at t* still means within ε), the leg advances near its via point without
    /// B dropping, and a restart keeps the via points not passed yet.
    #[test]
    fn the_barrier_along_a_transit() {
        let p = ReachParams::default();
        let (x0, target) = (Vector3::new(0.3, 0.5, 0.25), Vector3::new(0.6, -0.3, 0.24));
        let path = Transit {
            via: [
                Vector3::new(0.3, 0.5, 0.45),
                Vector3::new(0.6, -0.3, 0.45),
                Vector3::zeros(),
            ],
            n: 2,
        };
        let mut task = ReachTask::start_mixing(target, path, x0, 0.0, p, 0.0, 0.0);
        let len = path.length_m(&x0, &target);
        assert!((task.remaining_m(&x0) - len).abs() < 1e-12);
        assert!((task.deadline_s - (target - x0).norm() / p.v_u_mps).abs() < 1e-12);
        let eps = p.barrier_radius_m();
        let k = (len + p.initial_margin_m).powi(2) - eps * eps;
        assert!((task.k_m2 - k).abs() < 1e-12);
        assert!((task.barrier(&x0, 0.0).value - eps * eps - (k - len * len)).abs() < 1e-9);
        let x = Vector3::new(0.32, 0.45, 0.3);
        let b = task.barrier(&x, 1.0);
        for i in 0..3 {
            let mut dx = Vector3::zeros();
            dx[i] = 1e-6;
            let fd =
                (task.barrier(&(x + dx), 1.0).value - task.barrier(&(x - dx), 1.0).value) / 2e-6;
            assert!((fd - b.dbdx[i]).abs() < 1e-5, "{i}: {fd} vs {}", b.dbdx[i]);
        }
        assert!(task.remaining_m(&x) >= (x - target).norm());
        assert!(task.curvature(&x) > 1.0);
        // Near the first via point: the leg advances and B does not drop.
        let near = Vector3::new(0.31, 0.49, 0.44);
        let before = task.barrier(&near, 2.0).value;
        task.advance(&near);
        assert_eq!(task.leg, 1);
        assert!(task.barrier(&near, 2.0).value >= before - 1e-12);
        let again = task.restart(near, 3.0);
        assert_eq!((again.leg, again.path.n), (0, 1));
        assert_eq!(again.aim(), path.via[1]);
        // On the last leg the barrier is the paper's.
        task.leg = 2;
        let straight = ReachTask {
            path: Transit::default(),
            leg: 0,
            ..task
        };
        assert_eq!(task.barrier(&near, 2.0), straight.barrier(&near, 2.0));
        assert_eq!(task.curvature(&near), 1.0);
    }
}
