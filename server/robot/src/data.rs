//! The reusable per-tick workspace of the rigid-body algorithms (Pinocchio's `Data`):
//! link poses, Jacobian, mass matrix and the scratch of RNEA/CRBA. Fixed-size, allocated once;
//! owns no robot description (that is [`crate::Model`]).

use nalgebra::{Matrix3, Vector3};

use crate::{Matrix6x7, Matrix7, NJ, Vector7};

#[derive(Clone, Debug)]
pub struct Data {
    /// World (base-frame) rotation of body i, filled by forward kinematics.
    pub body_rot: [Matrix3<f64>; NJ],
    /// World position of body i's origin (m).
    pub body_pos_m: [Vector3<f64>; NJ],
    /// World direction of joint i's axis.
    pub axis_world: [Vector3<f64>; NJ],
    /// Tip (TCP) rotation and position in the base frame.
    pub tip_rot: Matrix3<f64>,
    pub tip_pos_m: Vector3<f64>,
    /// Tip Jacobian, base-aligned, rows v then ω, at the tip origin.
    pub jacobian: Matrix6x7,
    /// Joint-space mass matrix M(q) (kg·m²).
    pub mass_matrix: Matrix7,
    /// Last RNEA output (N·m).
    pub tau_nm: Vector7,
    /// Gravity torque g(q) computed alongside the mass matrix by CRBA (N·m).
    pub gravity_nm: Vector7,
    // Scratch: world CoM / inertia per body (depend on q only), composite bodies for CRBA.
    pub(crate) com_world_m: [Vector3<f64>; NJ],
    pub(crate) inertia_world: [Matrix3<f64>; NJ],
    pub(crate) link_force: [Vector3<f64>; NJ],
    pub(crate) link_moment: [Vector3<f64>; NJ],
}

impl Default for Data {
    fn default() -> Self {
        Data::new()
    }
}

impl Data {
    pub fn new() -> Self {
        let z3 = Vector3::zeros();
        let m3 = Matrix3::identity();
        Data {
            body_rot: [m3; NJ],
            body_pos_m: [z3; NJ],
            axis_world: [z3; NJ],
            tip_rot: m3,
            tip_pos_m: z3,
            jacobian: Matrix6x7::zeros(),
            mass_matrix: Matrix7::identity(),
            tau_nm: Vector7::zeros(),
            gravity_nm: Vector7::zeros(),
            com_world_m: [z3; NJ],
            inertia_world: [Matrix3::zeros(); NJ],
            link_force: [z3; NJ],
            link_moment: [z3; NJ],
        }
    }
}
