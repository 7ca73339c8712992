//! Forward kinematics to every body and the tip (TCP), and the tip's geometric Jacobian.
//! Free functions on (`&Model`, `&mut Data`); no allocation. Must not do dynamics.

use nalgebra::{Matrix3, Vector3};

use crate::data::Data;
use crate::model::Model;
use crate::{NJ, Vector7};

/// Rotation about unit axis `a` by `angle`: c·I + s·[a]× + (1 − c)·a aᵀ.
#[inline(always)]
fn joint_rotation(a: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    Matrix3::new(
        c + t * a.x * a.x,
        t * a.x * a.y - s * a.z,
        t * a.x * a.z + s * a.y,
        t * a.x * a.y + s * a.z,
        c + t * a.y * a.y,
        t * a.y * a.z - s * a.x,
        t * a.x * a.z - s * a.y,
        t * a.y * a.z + s * a.x,
        c + t * a.z * a.z,
    )
}

/// Poses of all bodies and of the tip for configuration `q` (rad).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &Vector7) {
    let mut rot = Matrix3::identity();
    let mut pos = Vector3::zeros();
    for i in 0..NJ {
        let pl = &model.joint_placement[i];
        pos += rot * pl.trans;
        let a = &model.joint_axis[i];
        let parent = rot * pl.rot;
        rot = if a.x == 0.0 && a.y == 0.0 && a.z == 1.0 {
            // Every Panda joint turns about its local z: R·Rz(θ) only mixes two columns.
            let (s, c) = q[i].sin_cos();
            let (c0, c1) = (parent.column(0).into_owned(), parent.column(1).into_owned());
            let mut r = parent;
            r.set_column(0, &(c0 * c + c1 * s));
            r.set_column(1, &(c1 * c - c0 * s));
            r
        } else {
            parent * joint_rotation(a, q[i])
        };
        data.body_rot[i] = rot;
        data.body_pos_m[i] = pos;
        data.axis_world[i] = rot * model.joint_axis[i];
    }
    data.tip_pos_m = pos + rot * model.tip_placement.trans;
    data.tip_rot = rot * model.tip_placement.rot;
}

/// Tip Jacobian (base-aligned, rows v then ω) from the poses of the last
/// [`forward_kinematics`] call.
pub fn tip_jacobian(data: &mut Data) {
    for i in 0..NJ {
        let z = data.axis_world[i];
        let v = z.cross(&(data.tip_pos_m - data.body_pos_m[i]));
        data.jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        data.jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
}

/// Forward kinematics then the tip Jacobian: the usual per-tick pair.
pub fn kinematics_and_jacobian(model: &Model, data: &mut Data, q: &Vector7) {
    forward_kinematics(model, data, q);
    tip_jacobian(data);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::axis_angle;

    #[test]
    fn joint_rotation_is_rodrigues() {
        let a = Vector3::new(1.0, 2.0, -0.5).normalize();
        assert!((joint_rotation(&a, 1.3) - axis_angle(&a, 1.3)).norm() < 1e-12);
    }
}
