//! Rigid-body dynamics of the chain: RNEA (inverse dynamics), gravity and Coriolis terms,
//! CRBA (mass matrix), forward dynamics (CRBA + RNEA + Cholesky), energies.
//!
//! All quantities are expressed in the base frame at the body origins (Newton–Euler with
//! world-aligned vectors), which keeps every step a handful of 3-vector operations on
//! fixed-size nalgebra types; nothing allocates. Must not integrate or control: that is
//! [`crate::sim`] and [`crate::controller`].

use nalgebra::{SMatrix, SVector, Vector3};

use crate::data::Data;
use crate::kinematics::forward_kinematics;
use crate::model::Model;
use crate::{NJ, Vector7};

/// Forward kinematics plus the world CoM and world inertia of every body (q-only terms
/// shared by RNEA and CRBA).
pub fn update_body_inertias(model: &Model, data: &mut Data, q: &Vector7) {
    forward_kinematics(model, data, q);
    body_inertias_from_kinematics(model, data);
}

/// World CoM and inertia from the poses already in `data`.
pub fn body_inertias_from_kinematics(model: &Model, data: &mut Data) {
    for i in 0..NJ {
        let b = &model.body_inertia[i];
        let r = &data.body_rot[i];
        data.com_world_m[i] = data.body_pos_m[i] + r * b.com_m;
        data.inertia_world[i] = r * b.inertia_com_kg_m2 * r.transpose();
    }
}

/// RNEA on the poses and inertias already in `data` with gravity vector `gravity`
/// (pass zero to drop gravity). Result in `data.tau_nm`.
pub fn rnea_from_kinematics(
    model: &Model,
    data: &mut Data,
    v: &Vector7,
    a: &Vector7,
    gravity: &Vector3<f64>,
) {
    // The base accelerates upward by −g: gravity acts on every body with no extra term.
    let mut acc = -gravity;
    let mut omega = Vector3::zeros();
    let mut domega = Vector3::zeros();
    let mut prev_pos = Vector3::zeros();
    for i in 0..NJ {
        let z = data.axis_world[i];
        let p = data.body_pos_m[i];
        let r = p - prev_pos;
        acc += domega.cross(&r) + omega.cross(&omega.cross(&r));
        let zv = z * v[i];
        domega += z * a[i] + omega.cross(&zv);
        omega += zv;
        let rc = data.com_world_m[i] - p;
        let acc_c = acc + domega.cross(&rc) + omega.cross(&omega.cross(&rc));
        let inertia = &data.inertia_world[i];
        let m = model.body_inertia[i].mass_kg;
        let f = acc_c * m;
        data.link_force[i] = f;
        data.link_moment[i] = inertia * domega + omega.cross(&(inertia * omega)) + rc.cross(&f);
        prev_pos = p;
    }
    let mut force = Vector3::zeros();
    let mut moment = Vector3::zeros();
    let mut next_pos = data.body_pos_m[NJ - 1];
    for i in (0..NJ).rev() {
        let p = data.body_pos_m[i];
        // Moment of the child's resultant about this origin, then this body's own.
        moment += (next_pos - p).cross(&force) + data.link_moment[i];
        force += data.link_force[i];
        data.tau_nm[i] = data.axis_world[i].dot(&moment);
        next_pos = p;
    }
}

/// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q).
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &Vector7,
    v: &Vector7,
    a: &Vector7,
) -> &'d Vector7 {
    update_body_inertias(model, data, q);
    rnea_from_kinematics(model, data, v, a, &model.gravity_m_per_s2);
    &data.tau_nm
}

/// Gravity torque g(q).
pub fn gravity_torque(model: &Model, data: &mut Data, q: &Vector7) -> Vector7 {
    update_body_inertias(model, data, q);
    rnea_from_kinematics(
        model,
        data,
        &Vector7::zeros(),
        &Vector7::zeros(),
        &model.gravity_m_per_s2,
    );
    data.tau_nm
}

/// Coriolis and centrifugal torque C(q, q̇) q̇ (no gravity).
pub fn coriolis_torque(model: &Model, data: &mut Data, q: &Vector7, v: &Vector7) -> Vector7 {
    update_body_inertias(model, data, q);
    rnea_from_kinematics(model, data, v, &Vector7::zeros(), &Vector3::zeros());
    data.tau_nm
}

/// Nonlinear effects C(q, q̇) q̇ + g(q).
pub fn nonlinear_effects(model: &Model, data: &mut Data, q: &Vector7, v: &Vector7) -> Vector7 {
    update_body_inertias(model, data, q);
    rnea_from_kinematics(model, data, v, &Vector7::zeros(), &model.gravity_m_per_s2);
    data.tau_nm
}

/// Composite-rigid-body algorithm on the poses and inertias already in `data`: M(q) into
/// `data.mass_matrix` and, from the same composite masses and CoMs, g(q) into
/// `data.gravity_nm`.
///
/// Column i is the spatial force F_i = [N_i; f_i] (moment about the base origin, force)
/// that gives composite body i..6 a unit acceleration of joint i; M_ji = S_j · F_i with the
/// Plücker joint axis S_j = [z_j; p_j × z_j].
pub fn crba_from_kinematics(model: &Model, data: &mut Data) {
    let moment_arm: [Vector3<f64>; NJ] =
        std::array::from_fn(|j| data.body_pos_m[j].cross(&data.axis_world[j]));
    let up = -model.gravity_m_per_s2;
    // Composite of bodies i..6 about the base origin: mass, first moment h = Σ m c and
    // rotational inertia I_O = Σ I_c + m (|c|² 1 − c cᵀ). About a fixed point the composite
    // is a plain sum (no CoM re-shifting per body, no division).
    let mut mass = 0.0;
    let mut first_moment = Vector3::zeros();
    let mut inertia = nalgebra::Matrix3::zeros();
    for i in (0..NJ).rev() {
        let mi = model.body_inertia[i].mass_kg;
        let ci = data.com_world_m[i];
        let hi = ci * mi;
        let mut shift = hi * (-ci.transpose());
        let d = hi.dot(&ci);
        shift[(0, 0)] += d;
        shift[(1, 1)] += d;
        shift[(2, 2)] += d;
        inertia += data.inertia_world[i] + shift;
        mass += mi;
        first_moment += hi;

        let z = data.axis_world[i];
        let p = data.body_pos_m[i];
        // m (com − p) of the composite.
        let lever = first_moment - p * mass;
        data.gravity_nm[i] = z.dot(&lever.cross(&up));
        // Unit acceleration of joint i: f = z × m(c − p), N = I_O z + h × (p × z).
        let f = z.cross(&lever);
        let n = inertia * z + first_moment.cross(&moment_arm[i]);
        for (j, arm) in moment_arm.iter().enumerate().take(i + 1) {
            let mji = data.axis_world[j].dot(&n) + arm.dot(&f);
            data.mass_matrix[(j, i)] = mji;
            data.mass_matrix[(i, j)] = mji;
        }
    }
}

/// Mass matrix M(q) into `data.mass_matrix`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &Vector7) -> &'d crate::Matrix7 {
    update_body_inertias(model, data, q);
    crba_from_kinematics(model, data);
    &data.mass_matrix
}

/// Error of forward dynamics: the mass matrix was not positive definite (bad model or NaN).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("mass matrix is not positive definite (non-finite state or inconsistent model)")]
pub struct SingularMassMatrix;

/// Joint acceleration q̈ = M⁻¹ (τ − C q̇ − g) with the poses already in `data` (call
/// [`update_body_inertias`] first). Leaves M, g and C q̇ in `data.mass_matrix`,
/// `data.gravity_nm` and `data.tau_nm`.
pub fn forward_dynamics_from_kinematics(
    model: &Model,
    data: &mut Data,
    v: &Vector7,
    tau: &Vector7,
) -> Result<Vector7, SingularMassMatrix> {
    crba_from_kinematics(model, data);
    forward_dynamics_after_crba(model, data, v, tau)
}

/// The rest of [`forward_dynamics_from_kinematics`] when M and g are already in `data`
/// (from [`crba_from_kinematics`] at the same q).
pub fn forward_dynamics_after_crba(
    model: &Model,
    data: &mut Data,
    v: &Vector7,
    tau: &Vector7,
) -> Result<Vector7, SingularMassMatrix> {
    // Coriolis only; gravity came with the CRBA pass.
    rnea_from_kinematics(model, data, v, &Vector7::zeros(), &Vector3::zeros());
    forward_dynamics_after_bias(data, tau)
}

/// The last part of [`forward_dynamics_after_crba`] when C q̇ at the same (q, q̇) is already
/// in `data.tau_nm` as well (the simulator shares it with the controller).
pub fn forward_dynamics_after_bias(
    data: &Data,
    tau: &Vector7,
) -> Result<Vector7, SingularMassMatrix> {
    let rhs = tau - data.tau_nm - data.gravity_nm;
    solve_spd(&data.mass_matrix, &rhs).ok_or(SingularMassMatrix)
}

/// x = A⁻¹ b for a symmetric positive-definite `a` (only its lower triangle is read), by a
/// Cholesky factorisation on the stack; `None` if a pivot is not > 0 (not PD, or NaN).
///
/// Why not nalgebra's `cholesky().solve()`: for 6×6 and 7×7 its generic factorisation and
/// triangular solves are out-of-line loops over views and took ~16 % of a whole session tick;
/// this fully unrolls for the fixed size and keeps L in registers/stack.
// Index loops mirror the triangular formulas; iterators would obscure them.
#[allow(clippy::needless_range_loop)]
#[inline]
pub fn solve_spd<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    // l[i][j] (j ≤ i) is L_ij; the diagonal holds 1 / L_jj.
    let mut l = [[0.0f64; N]; N];
    for j in 0..N {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let inv = 1.0 / d.sqrt();
        l[j][j] = inv;
        for i in j + 1..N {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv;
        }
    }
    let mut y = [0.0f64; N];
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s * l[i][i];
    }
    let mut x = SVector::<f64, N>::zeros();
    for i in (0..N).rev() {
        let mut s = y[i];
        for k in i + 1..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s * l[i][i];
    }
    Some(x)
}

/// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)).
pub fn forward_dynamics(
    model: &Model,
    data: &mut Data,
    q: &Vector7,
    v: &Vector7,
    tau: &Vector7,
) -> Result<Vector7, SingularMassMatrix> {
    update_body_inertias(model, data, q);
    forward_dynamics_from_kinematics(model, data, v, tau)
}

/// Kinetic energy ½ q̇ᵀ M(q) q̇ (J).
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &Vector7, v: &Vector7) -> f64 {
    crba(model, data, q);
    0.5 * v.dot(&(data.mass_matrix * v))
}

/// Potential energy −Σ mᵢ g·cᵢ relative to the base origin (J).
pub fn potential_energy(model: &Model, data: &mut Data, q: &Vector7) -> f64 {
    update_body_inertias(model, data, q);
    (0..NJ)
        .map(|i| -model.body_inertia[i].mass_kg * model.gravity_m_per_s2.dot(&data.com_world_m[i]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Differential: agrees with nalgebra's Cholesky solve on random SPD systems.
        #[test]
        fn solve_spd_matches_nalgebra_cholesky(
            entries in proptest::collection::vec(-2.0f64..2.0, 49),
            rhs in proptest::collection::vec(-10.0f64..10.0, 7),
            shift in 0.01f64..3.0,
        ) {
            let g = SMatrix::<f64, 7, 7>::from_column_slice(&entries);
            let a = g * g.transpose() + SMatrix::<f64, 7, 7>::identity() * shift;
            let b = SVector::<f64, 7>::from_column_slice(&rhs);
            let want = a.cholesky().unwrap().solve(&b);
            let got = solve_spd(&a, &b).unwrap();
            let scale = want.amax().max(1.0);
            prop_assert!((got - want).amax() <= 1e-9 * scale, "{got} vs {want}");
            prop_assert!((a * got - b).amax() <= 1e-8 * b.amax().max(1.0));
        }
    }

    #[test]
    fn solve_spd_refuses_indefinite_and_nan() {
        let mut a = SMatrix::<f64, 6, 6>::identity();
        let b = SVector::<f64, 6>::repeat(1.0);
        assert_eq!(solve_spd(&a, &b), Some(b));
        a[(3, 3)] = -1.0;
        assert_eq!(solve_spd(&a, &b), None);
        a[(3, 3)] = 0.0;
        assert_eq!(solve_spd(&a, &b), None);
        a[(3, 3)] = f64::NAN;
        assert_eq!(solve_spd(&a, &b), None);
    }
}
