//! Rigid-body primitives shared by the model and the algorithms: poses (rotation +
//! translation), rigid-body inertia about the centre of mass, and their combination.
//! Owns no robot structure; pure value types on nalgebra fixed-size matrices.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// A rigid transform `x_parent = rot * x_child + trans`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub rot: Matrix3<f64>,
    pub trans: Vector3<f64>,
}

impl Pose {
    pub fn identity() -> Self {
        Pose {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }

    /// URDF `<origin xyz rpy>`: R = Rz(yaw) Ry(pitch) Rx(roll).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rot = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        Pose {
            rot,
            trans: Vector3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// `self * other` (apply `other` first).
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            rot: self.rot * other.rot,
            trans: self.rot * other.trans + self.trans,
        }
    }

    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
}

/// Rigid-body inertia: mass, centre of mass and rotational inertia about the CoM, the latter
/// two expressed in the owning frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass_kg: f64,
    pub com_m: Vector3<f64>,
    pub inertia_com_kg_m2: Matrix3<f64>,
}

impl Inertia {
    pub fn zero() -> Self {
        Inertia {
            mass_kg: 0.0,
            com_m: Vector3::zeros(),
            inertia_com_kg_m2: Matrix3::zeros(),
        }
    }

    /// A point mass (zero rotational inertia) at `com_m`.
    pub fn point(mass_kg: f64, com_m: Vector3<f64>) -> Self {
        Inertia {
            mass_kg,
            com_m,
            inertia_com_kg_m2: Matrix3::zeros(),
        }
    }

    /// Solid box of full side lengths `size_m` centred at `com_m`, axes aligned.
    pub fn solid_box(mass_kg: f64, com_m: Vector3<f64>, size_m: Vector3<f64>) -> Self {
        let (x2, y2, z2) = (size_m.x.powi(2), size_m.y.powi(2), size_m.z.powi(2));
        let k = mass_kg / 12.0;
        Inertia {
            mass_kg,
            com_m,
            inertia_com_kg_m2: Matrix3::from_diagonal(&Vector3::new(
                k * (y2 + z2),
                k * (x2 + z2),
                k * (x2 + y2),
            )),
        }
    }

    /// The same body expressed in a parent frame, `pose` mapping the body frame into it.
    pub fn transformed(&self, pose: &Pose) -> Inertia {
        Inertia {
            mass_kg: self.mass_kg,
            com_m: pose.transform_point(&self.com_m),
            inertia_com_kg_m2: pose.rot * self.inertia_com_kg_m2 * pose.rot.transpose(),
        }
    }

    /// Two bodies rigidly joined (both expressed in the same frame): parallel-axis theorem.
    pub fn combined(&self, other: &Inertia) -> Inertia {
        let m = self.mass_kg + other.mass_kg;
        if m <= 0.0 {
            return Inertia::zero();
        }
        let c = (self.com_m * self.mass_kg + other.com_m * other.mass_kg) / m;
        let shift = |b: &Inertia| {
            let d = b.com_m - c;
            b.inertia_com_kg_m2
                + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass_kg
        };
        Inertia {
            mass_kg: m,
            com_m: c,
            inertia_com_kg_m2: shift(self) + shift(other),
        }
    }
}

/// `[v]×`, the cross-product matrix.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation about a unit axis by `angle_rad` (Rodrigues); allocation-free.
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle_rad: f64) -> Matrix3<f64> {
    let (s, c) = angle_rad.sin_cos();
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combined_inertia_matches_direct_sum_about_origin() {
        let a = Inertia::solid_box(
            1.0,
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(0.1, 0.2, 0.3),
        );
        let b = Inertia::point(2.0, Vector3::new(0.0, 0.3, -0.1));
        let ab = a.combined(&b);
        // Inertia about the origin computed two ways.
        let about_origin = |i: &Inertia| {
            let d = i.com_m;
            i.inertia_com_kg_m2
                + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * i.mass_kg
        };
        let lhs = about_origin(&ab);
        let rhs = about_origin(&a) + about_origin(&b);
        assert!((lhs - rhs).norm() < 1e-12);
        assert!((ab.mass_kg - 3.0).abs() < 1e-15);
    }

    #[test]
    fn axis_angle_matches_nalgebra() {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        let r = axis_angle(&axis, 0.7);
        let expected = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.7);
        assert!((r - expected.into_inner()).norm() < 1e-12);
    }
}
