//! A learned orientation path q*(τ) along a motion's phase: the tool orientation the motion
//! commands at each point of its reference, learned from full-pose demonstrations.
//!
//! Representation: a mean orientation q̄ and a smooth rotation-vector curve r(τ) (radians, in
//! the same Fourier / Chebyshev basis as the position reference), `q*(τ) = q̄ ⊗ exp(r(τ))`:
//! the log map at q̄ is a chart of SO(3) on every orientation within π of q̄, so a smooth
//! fit of r gives a smooth unit-quaternion path with no renormalisation. Demonstrations'
//! quaternions are sign-aligned (q ~ −q) before the log.
//!
//! Owns the path's representation, its evaluation and the angle metric; fitting the curve is
//! `learn`'s, commanding it is the controller's orientation DS (robot crate).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::curve::Curve;

/// q*(τ) = q̄ ⊗ exp(r(τ)).
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationPath {
    /// q̄ as (w, x, y, z).
    pub mean_wxyz: [f64; 4],
    /// r(τ) (rad), in the basis of the motion's position reference.
    pub curve: Curve,
}

/// A unit quaternion from (w, x, y, z) components (normalised; `None` if not finite or zero).
pub fn quat_from_wxyz(q: &[f64; 4]) -> Option<UnitQuaternion<f64>> {
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    let n = raw.norm();
    (n.is_finite() && n > 1e-9).then(|| UnitQuaternion::from_quaternion(raw))
}

/// (w, x, y, z) components of a unit quaternion.
pub fn wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Angle of the rotation between two orientations (rad, in [0, π]; q and −q are the same
/// orientation): 2·acos(|a·b|).
pub fn angle_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    // With s the sign of a·b and θ the rotation angle, ‖a − s b‖ = 2 sin(θ/4) and
    // ‖a + s b‖ = 2 cos(θ/4), so θ = 4·atan2(‖a − s b‖, ‖a + s b‖): exact near 0 (acos is not).
    let s = if a.coords.dot(&b.coords) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let (d, p) = (a.coords - b.coords * s, a.coords + b.coords * s);
    4.0 * d.norm().atan2(p.norm())
}

/// The chordal mean of orientations (sign-aligned to the first, averaged, normalised): the
/// chart centre of the log map. `None` for an empty slice.
pub fn mean_orientation(qs: &[UnitQuaternion<f64>]) -> Option<UnitQuaternion<f64>> {
    let first = qs.first()?;
    let mut acc = Quaternion::new(0.0, 0.0, 0.0, 0.0);
    for q in qs {
        let s = if q.coords.dot(&first.coords) < 0.0 {
            -1.0
        } else {
            1.0
        };
        acc += q.into_inner() * s;
    }
    if acc.norm() < 1e-9 {
        return Some(*first);
    }
    Some(UnitQuaternion::from_quaternion(acc))
}

/// Rotation vector of q relative to `mean` (log map at `mean`, shortest rotation).
pub fn log_at(mean: &UnitQuaternion<f64>, q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let mut rel = mean.inverse() * q;
    if rel.w < 0.0 {
        rel = UnitQuaternion::new_unchecked(-rel.into_inner());
    }
    rel.scaled_axis()
}

impl OrientationPath {
    /// q*(τ). No allocation.
    pub fn at(&self, tau: f64) -> UnitQuaternion<f64> {
        let mean = quat_from_wxyz(&self.mean_wxyz).unwrap_or_else(UnitQuaternion::identity);
        mean * UnitQuaternion::from_scaled_axis(self.curve.eval(tau).pos_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::Basis;

    #[test]
    fn log_and_exp_invert_and_angles_ignore_sign() {
        let mean = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        let q = UnitQuaternion::from_euler_angles(0.5, 0.1, 0.7);
        let r = log_at(&mean, &q);
        let back = mean * UnitQuaternion::from_scaled_axis(r);
        assert!(angle_between(&back, &q) < 1e-9);
        let neg = UnitQuaternion::new_unchecked(-q.into_inner());
        assert!(angle_between(&neg, &q) < 1e-9);
        assert!((angle_between(&mean, &mean) - 0.0).abs() < 1e-9);
        let path = OrientationPath {
            mean_wxyz: wxyz(&mean),
            curve: Curve {
                basis: Basis::Fourier,
                coefficients: vec![[r.x, r.y, r.z]],
            },
        };
        assert!(angle_between(&path.at(0.37), &q) < 1e-9);
    }

    /// The rotation angle, against nalgebra's `angle_to` and rotations of known angle.
    #[test]
    fn angle_is_the_rotation_angle() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2000 {
            let mut e = || rng.random::<f64>() * 6.0 - 3.0;
            let a = UnitQuaternion::from_euler_angles(e(), e(), e());
            let b = UnitQuaternion::from_euler_angles(e(), e(), e());
            let want = a.angle_to(&b);
            assert!((angle_between(&a, &b) - want).abs() < 1e-9, "{want}");
            let neg = UnitQuaternion::new_unchecked(-b.into_inner());
            assert!((angle_between(&a, &neg) - want).abs() < 1e-9);
        }
        for deg in [0.001, 1.0, 10.0, 90.0, 179.0, 180.0] {
            let a = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
            let b = a * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), f64::to_radians(deg));
            assert!(
                (angle_between(&a, &b).to_degrees() - deg).abs() < 1e-9,
                "{deg}°"
            );
        }
    }

    #[test]
    fn mean_of_sign_flipped_copies_is_the_orientation() {
        let q = UnitQuaternion::from_euler_angles(0.2, 0.4, -0.6);
        let neg = UnitQuaternion::new_unchecked(-q.into_inner());
        let m = mean_orientation(&[q, neg, q]).unwrap();
        assert!(angle_between(&m, &q) < 1e-9);
        assert!(quat_from_wxyz(&[0.0, 0.0, 0.0, 0.0]).is_none());
        assert!(quat_from_wxyz(&[f64::NAN, 0.0, 0.0, 1.0]).is_none());
    }
}
