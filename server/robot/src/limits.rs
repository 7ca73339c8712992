//! Joint stops and joint speed limits as one velocity projection in the kinetic-energy metric.
//!
//! After each integration step the simulator must bring q̇ back inside the box the stops and
//! speed limits allow (a joint on its lower stop may not move further down, no joint faster
//! than its URDF limit). Clamping each joint's speed on its own, as the simulator did until
//! session 8, is not a physical impulse: through the inertial coupling of M(q) it can *raise*
//! the kinetic energy (mannequin soak seed 238: about 35 J/s fed into the arm at the elbow
//! stop, a runaway with no push). A stop or a brake acts on the arm as a generalised impulse
//! Jᵀλ, which changes the velocity by M⁻¹Jᵀλ; the inelastic one removes as little motion as
//! possible in the metric the arm's kinetic energy defines:
//!
//! ```text
//! q̇⁺ = argmin ½ (u − q̇)ᵀ M (u − q̇)   subject to  lo ≤ u ≤ hi
//! ```
//!
//! The box always contains u = 0 (a stop bounds one side at 0, a speed limit is symmetric), and
//! the M-metric projection onto a convex set that contains 0 is non-expansive about 0, so
//! ½ q̇⁺ᵀ M q̇⁺ ≤ ½ q̇ᵀ M q̇: the limits never add energy. With one active bound the solution
//! is the brief's q̇⁺ = q̇ − M⁻¹Jᵀ (J M⁻¹ Jᵀ)⁻¹ (J q̇ − target); with several, which bounds
//! are active is found by a primal active-set method (Nocedal & Wright, *Numerical
//! Optimization*, 2nd ed., Algorithm 16.3) started from a feasible point, so every iterate
//! stays inside the box. Fixed-size, on the stack; nothing allocates.
//! Owns only this projection; must not integrate or know about the simulator's state.

use crate::dynamics::solve_spd;
use crate::{Matrix7, NJ, Vector7};

/// Iteration cap of the active-set loop. Each iteration adds or drops one bound, and a box of
/// 7 joints has at most 7 active; 4 × 7 leaves room for drops. Never reached in the tests'
/// random states (`tests` below); if it were, the feasible iterate is kept and scaled so it
/// still adds no energy.
const MAX_ITERATIONS: u32 = 4 * NJ as u32;

/// Which side of its box a joint is held on in the working set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Held {
    Free,
    Lower,
    Upper,
}

/// The projected velocity and how it was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// q̇⁺ (rad/s), inside [lo, hi].
    pub v: Vector7,
    /// Active-set iterations (0: q̇ was already inside the box).
    pub iterations: u32,
    /// The optimality conditions held at the end (false only if the cap was reached or M was
    /// not positive definite; q̇⁺ is then feasible and no more energetic than q̇, not optimal).
    pub converged: bool,
}

/// The velocity bounds of the stops and speed limits at the clamped q: `lo[i]` / `hi[i]`
/// (rad/s), with `lo ≤ 0 ≤ hi`. A joint on its lower stop gets `lo = 0`, on its upper stop
/// `hi = 0`; without speed limits the other side is unbounded.
pub fn joint_velocity_bounds(
    at_lower_stop: &[bool; NJ],
    at_upper_stop: &[bool; NJ],
    v_max_rad_per_s: Option<&Vector7>,
) -> (Vector7, Vector7) {
    let mut lo = Vector7::repeat(f64::NEG_INFINITY);
    let mut hi = Vector7::repeat(f64::INFINITY);
    if let Some(vm) = v_max_rad_per_s {
        lo = -vm;
        hi = *vm;
    }
    for i in 0..NJ {
        if at_lower_stop[i] {
            lo[i] = 0.0;
        }
        if at_upper_stop[i] {
            hi[i] = 0.0;
        }
    }
    (lo, hi)
}

/// The M-metric projection of `v` onto the box [`lo`, `hi`] (module doc). `mass` is M(q) at
/// the configuration the bounds hold at; only its lower triangle is read by the solves, but
/// the multiplier check uses all of it, so pass the symmetric matrix. Requires
/// `lo ≤ 0 ≤ hi` componentwise (0 is then feasible; [`joint_velocity_bounds`] gives such).
pub fn project_velocity(mass: &Matrix7, v: &Vector7, lo: &Vector7, hi: &Vector7) -> Projection {
    debug_assert!((0..NJ).all(|i| lo[i] <= 0.0 && hi[i] >= 0.0));
    // Start on the ray from 0 to v, at its last point inside the box: feasible, and the
    // working set's first bound is the one the ray leaves by.
    let mut scale: f64 = 1.0;
    for i in 0..NJ {
        if v[i] > hi[i] {
            scale = scale.min(hi[i] / v[i]);
        } else if v[i] < lo[i] {
            scale = scale.min(lo[i] / v[i]);
        }
    }
    if scale >= 1.0 {
        return Projection {
            v: *v,
            iterations: 0,
            converged: true,
        };
    }
    let mut x = v * scale;
    let mut held = [Held::Free; NJ];
    let mv = mass * v;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        // Equality subproblem: the held joints at their bounds, the free ones minimise the
        // M-distance to v: M_FF u_F = (M v)_F − M_FH b_H, u_H = b_H. Solved as one 7×7 SPD
        // system with the held rows and columns replaced by the identity.
        let mut a = *mass;
        let mut r = mv;
        let bound = |i: usize| match held[i] {
            Held::Free => None,
            Held::Lower => Some(lo[i]),
            Held::Upper => Some(hi[i]),
        };
        // Every held column moves to the right-hand side before any row is replaced.
        for i in 0..NJ {
            let Some(b) = bound(i) else { continue };
            for j in 0..NJ {
                r[j] -= mass[(j, i)] * b;
            }
        }
        for i in 0..NJ {
            let Some(b) = bound(i) else { continue };
            for j in 0..NJ {
                a[(i, j)] = 0.0;
                a[(j, i)] = 0.0;
            }
            a[(i, i)] = 1.0;
            r[i] = b;
        }
        let Some(target) = solve_spd(&a, &r) else {
            break;
        };
        // Step towards it as far as the free joints' bounds allow.
        let d = target - x;
        let mut alpha = 1.0;
        let mut blocking = None;
        for i in 0..NJ {
            if held[i] != Held::Free {
                continue;
            }
            if d[i] > 0.0 && x[i] + d[i] > hi[i] {
                let t = (hi[i] - x[i]) / d[i];
                if t < alpha {
                    alpha = t;
                    blocking = Some((i, Held::Upper));
                }
            } else if d[i] < 0.0 && x[i] + d[i] < lo[i] {
                let t = (lo[i] - x[i]) / d[i];
                if t < alpha {
                    alpha = t;
                    blocking = Some((i, Held::Lower));
                }
            }
        }
        if let Some((i, side)) = blocking {
            x += d * alpha.max(0.0);
            held[i] = side;
            x[i] = if side == Held::Upper { hi[i] } else { lo[i] };
            continue;
        }
        x = target;
        // At the subproblem's minimum: every held bound must push the right way, g = M(u − v)
        // ≤ 0 on an upper bound, ≥ 0 on a lower one; else release the worst.
        let g = mass * (x - v);
        let tol = 1e-12 * (mv.amax() + 1.0);
        let mut worst = None;
        let mut worst_g = tol;
        for i in 0..NJ {
            let wrong = match held[i] {
                Held::Free => 0.0,
                Held::Upper => g[i],
                Held::Lower => -g[i],
            };
            if wrong > worst_g {
                worst_g = wrong;
                worst = Some(i);
            }
        }
        match worst {
            Some(i) => held[i] = Held::Free,
            None => {
                converged = true;
                break;
            }
        }
    }
    // Rounding in the steps: back onto the box (a change of a few ulps).
    x = x.zip_zip_map(lo, hi, |u, l, h| u.clamp(l, h));
    // The exact projection adds no energy; the capped or rounded iterate is made to add none
    // either (scaling towards 0 stays inside the box).
    let before = v.dot(&mv);
    let after = x.dot(&(mass * x));
    if after > before {
        x *= (before / after).sqrt();
    }
    Projection {
        v: x,
        iterations,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::Data;
    use crate::dynamics::crba;
    use crate::model::Model;

    /// A deterministic stream of uniform numbers (SplitMix64) so the 2 000 states are the same
    /// every run.
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    /// What the simulator did before: each joint's speed clamped on its own.
    fn clamp_each(v: &Vector7, lo: &Vector7, hi: &Vector7) -> Vector7 {
        v.zip_zip_map(lo, hi, |u, l, h| u.clamp(l, h))
    }

    /// A random state of the Panda against its limits: q anywhere in range, some joints on a
    /// stop, q̇ up to 1.6 × the speed limits (what a hard push or a runaway reaches).
    fn random_case(
        model: &Model,
        data: &mut Data,
        rng: &mut Rng,
    ) -> (Matrix7, Vector7, Vector7, Vector7) {
        let mut q = Vector7::zeros();
        let mut lower = [false; NJ];
        let mut upper = [false; NJ];
        for i in 0..NJ {
            let (a, b) = (model.q_min_rad[i], model.q_max_rad[i]);
            let p = rng.uniform(0.0, 1.0);
            q[i] = if p < 0.1 {
                lower[i] = true;
                a
            } else if p < 0.2 {
                upper[i] = true;
                b
            } else {
                rng.uniform(a, b)
            };
        }
        let m = *crba(model, data, &q);
        let vm = model.v_max_rad_per_s;
        let v = Vector7::from_fn(|i, _| vm[i] * rng.uniform(-1.6, 1.6));
        let (lo, hi) = joint_velocity_bounds(&lower, &upper, Some(&vm));
        (m, v, lo, hi)
    }

    fn kinetic(m: &Matrix7, v: &Vector7) -> f64 {
        0.5 * v.dot(&(m * v))
    }

    /// The finding and the fix: over 2 000 random states at the limits, clamping each joint
    /// adds kinetic energy in more than 5 % of them; the projection never does, lands inside
    /// the box, and is optimal (KKT: every held bound pushes outward, the free joints keep the
    /// M-distance stationary).
    #[test]
    fn the_projection_never_adds_energy_where_the_clamp_does() {
        let model = Model::panda().unwrap();
        let mut data = Data::new();
        let mut rng = Rng(15);
        let (mut clamp_gains, mut projected_gains, mut limited, mut multi) = (0, 0, 0, 0);
        let mut worst_gain_j = 0.0f64;
        for _ in 0..2000 {
            let (m, v, lo, hi) = random_case(&model, &mut data, &mut rng);
            let before = kinetic(&m, &v);
            let clamped = clamp_each(&v, &lo, &hi);
            if clamped == v {
                continue;
            }
            limited += 1;
            let gain = kinetic(&m, &clamped) - before;
            if gain > 1e-12 * before {
                clamp_gains += 1;
                worst_gain_j = worst_gain_j.max(gain);
            }
            let p = project_velocity(&m, &v, &lo, &hi);
            assert!(p.converged, "{p:?} for v {v}");
            assert!((0..NJ).all(|i| p.v[i] >= lo[i] && p.v[i] <= hi[i]), "{p:?}");
            if kinetic(&m, &p.v) > before * (1.0 + 1e-12) {
                projected_gains += 1;
            }
            let g = m * (p.v - v);
            let scale = (m * v).amax() + 1.0;
            let mut held = 0;
            for i in 0..NJ {
                if p.v[i] == hi[i] {
                    assert!(g[i] <= 1e-9 * scale, "joint {i} at hi pulls inward: {g}");
                    held += 1;
                } else if p.v[i] == lo[i] {
                    assert!(g[i] >= -1e-9 * scale, "joint {i} at lo pulls inward: {g}");
                    held += 1;
                } else {
                    assert!(
                        g[i].abs() <= 1e-9 * scale,
                        "free joint {i} not stationary: {g}"
                    );
                }
            }
            if held > 1 {
                multi += 1;
            }
        }
        eprintln!(
            "{limited} of 2000 states outside the box ({multi} with several bounds held): \
             the clamp adds energy in {clamp_gains} (up to {worst_gain_j:.3} J), the projection in {projected_gains}"
        );
        assert!(limited > 1500, "too few states at the limits: {limited}");
        assert!(multi > 500, "too few states with several bounds: {multi}");
        assert!(
            clamp_gains * 20 > limited,
            "the clamp's energy gain this guards against did not appear: {clamp_gains} of {limited}"
        );
        assert_eq!(projected_gains, 0);
    }

    /// One bound: the brief's closed form v − M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹(J v − target), with J = e_iᵀ.
    #[test]
    fn one_bound_is_the_impulse_through_the_inverse_mass() {
        let model = Model::panda().unwrap();
        let mut data = Data::new();
        let m = *crba(&model, &mut data, &Model::home_configuration());
        let v = Vector7::from_column_slice(&[0.3, -0.2, 0.1, 3.0, 0.2, -0.1, 0.4]);
        let (lo, hi) =
            joint_velocity_bounds(&[false; NJ], &[false; NJ], Some(&model.v_max_rad_per_s));
        assert!(v[3] > hi[3] && (0..NJ).filter(|&i| i != 3).all(|i| v[i].abs() < hi[i]));
        let p = project_velocity(&m, &v, &lo, &hi);
        let minv = m.try_inverse().unwrap();
        let col = minv.column(3).into_owned();
        let want = v - col * ((v[3] - hi[3]) / minv[(3, 3)]);
        assert!((p.v - want).amax() < 1e-12, "{} vs {want}", p.v);
        assert!(p.converged && p.iterations <= 2, "{p:?}");
        // Inside the box nothing changes, bit for bit.
        let inside = Vector7::repeat(0.1);
        assert_eq!(project_velocity(&m, &inside, &lo, &hi).v, inside);
    }

    /// A joint on its stop keeps no speed into it, whatever the others do, and keeps its
    /// speed away from it.
    #[test]
    fn a_stop_removes_only_the_motion_into_it() {
        let model = Model::panda().unwrap();
        let mut data = Data::new();
        let m = *crba(&model, &mut data, &Model::home_configuration());
        let mut lower = [false; NJ];
        lower[3] = true;
        let (lo, hi) = joint_velocity_bounds(&lower, &[false; NJ], None);
        let into = Vector7::from_column_slice(&[0.5, 0.4, -0.3, -1.0, 0.2, 0.6, -0.2]);
        let p = project_velocity(&m, &into, &lo, &hi);
        assert_eq!(p.v[3], 0.0);
        assert!(kinetic(&m, &p.v) < kinetic(&m, &into));
        let away = Vector7::from_column_slice(&[0.5, 0.4, -0.3, 1.0, 0.2, 0.6, -0.2]);
        assert_eq!(project_velocity(&m, &away, &lo, &hi).v, away);
    }
}
