//! Smooth parametric curves x*(τ), τ ∈ [0, 1]: a Fourier series (periodic motions) or a
//! Chebyshev series (open strokes), with exact first and second τ-derivatives.
//!
//! Owns basis evaluation only; fitting lives in `learn`, phase search in `reference`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which basis the coefficients refer to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    /// `c0 + Σ_k a_k cos(2πkτ) + b_k sin(2πkτ)`; coefficient order c0, a1, b1, a2, b2, ...
    Fourier,
    /// `Σ_n c_n T_n(2τ − 1)`; coefficient order c0, c1, ...
    Chebyshev,
}

/// A curve in R³: one coefficient vector per basis function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    pub basis: Basis,
    /// `coefficients[j]` multiplies basis function j (x, y, z in metres).
    pub coefficients: Vec<[f64; 3]>,
}

/// Value and τ-derivatives at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    pub pos_m: Vector3<f64>,
    /// dx*/dτ (m per unit phase).
    pub d1: Vector3<f64>,
    /// d²x*/dτ².
    pub d2: Vector3<f64>,
}

impl Curve {
    /// Number of basis functions for a Fourier series with `harmonics` harmonics.
    pub fn fourier_len(harmonics: usize) -> usize {
        2 * harmonics + 1
    }

    /// Evaluates basis function values and derivatives at τ into the three slices
    /// (each of the curve's length). No allocation.
    pub fn basis_at(basis: Basis, tau: f64, v: &mut [f64], d1: &mut [f64], d2: &mut [f64]) {
        let n = v.len();
        match basis {
            Basis::Fourier => {
                let w = 2.0 * std::f64::consts::PI;
                let (s1, c1) = (w * tau).sin_cos();
                v[0] = 1.0;
                d1[0] = 0.0;
                d2[0] = 0.0;
                let (mut ck, mut sk) = (1.0f64, 0.0f64);
                let mut j = 1;
                let mut k = 1.0;
                while j < n {
                    // angle addition: cos/sin of kθ from (k−1)θ
                    let c = ck * c1 - sk * s1;
                    let s = sk * c1 + ck * s1;
                    ck = c;
                    sk = s;
                    let wk = w * k;
                    v[j] = c;
                    d1[j] = -wk * s;
                    d2[j] = -wk * wk * c;
                    if j + 1 < n {
                        v[j + 1] = s;
                        d1[j + 1] = wk * c;
                        d2[j + 1] = -wk * wk * s;
                    }
                    j += 2;
                    k += 1.0;
                }
            }
            Basis::Chebyshev => {
                // u = 2τ − 1, du/dτ = 2. T_n, T_n', T_n'' by the three-term recurrences.
                let u = 2.0 * tau - 1.0;
                let (mut t0, mut t1) = (1.0, u);
                let (mut p0, mut p1) = (0.0, 1.0);
                let (mut q0, mut q1) = (0.0, 0.0);
                for j in 0..n {
                    let (t, p, q) = match j {
                        0 => (t0, p0, q0),
                        1 => (t1, p1, q1),
                        _ => {
                            let t2 = 2.0 * u * t1 - t0;
                            let p2 = 2.0 * t1 + 2.0 * u * p1 - p0;
                            let q2 = 4.0 * p1 + 2.0 * u * q1 - q0;
                            t0 = t1;
                            t1 = t2;
                            p0 = p1;
                            p1 = p2;
                            q0 = q1;
                            q1 = q2;
                            (t2, p2, q2)
                        }
                    };
                    v[j] = t;
                    d1[j] = 2.0 * p;
                    d2[j] = 4.0 * q;
                }
            }
        }
    }

    /// Evaluates the curve at τ (wrapped into [0,1) for Fourier, clamped for Chebyshev).
    /// No allocation: the basis is summed on the fly.
    pub fn eval(&self, tau: f64) -> CurvePoint {
        self.eval_with::<true>(tau)
    }

    /// [`Self::eval`] without the second derivative (left zero), for callers that only need
    /// the point and its tangent: the same sums in the same order, so `pos_m` and `d1` are bit
    /// for bit those of `eval`, at about two thirds of the cost.
    pub fn eval_point_tangent(&self, tau: f64) -> CurvePoint {
        self.eval_with::<false>(tau)
    }

    fn eval_with<const D2: bool>(&self, tau: f64) -> CurvePoint {
        let mut pos = Vector3::zeros();
        let mut d1 = Vector3::zeros();
        let mut d2 = Vector3::zeros();
        let n = self.coefficients.len();
        let add = |acc: &mut Vector3<f64>, c: &[f64; 3], s: f64| {
            acc.x += c[0] * s;
            acc.y += c[1] * s;
            acc.z += c[2] * s;
        };
        match self.basis {
            Basis::Fourier => {
                let tau = tau.rem_euclid(1.0);
                let w = 2.0 * std::f64::consts::PI;
                let (s1, c1) = (w * tau).sin_cos();
                add(&mut pos, &self.coefficients[0], 1.0);
                let (mut ck, mut sk) = (1.0f64, 0.0f64);
                let mut j = 1;
                let mut k = 1.0;
                while j < n {
                    let c = ck * c1 - sk * s1;
                    let s = sk * c1 + ck * s1;
                    ck = c;
                    sk = s;
                    let wk = w * k;
                    add(&mut pos, &self.coefficients[j], c);
                    add(&mut d1, &self.coefficients[j], -wk * s);
                    if D2 {
                        add(&mut d2, &self.coefficients[j], -wk * wk * c);
                    }
                    if j + 1 < n {
                        add(&mut pos, &self.coefficients[j + 1], s);
                        add(&mut d1, &self.coefficients[j + 1], wk * c);
                        if D2 {
                            add(&mut d2, &self.coefficients[j + 1], -wk * wk * s);
                        }
                    }
                    j += 2;
                    k += 1.0;
                }
            }
            Basis::Chebyshev => {
                let u = 2.0 * tau.clamp(0.0, 1.0) - 1.0;
                let (mut t0, mut t1) = (1.0, u);
                let (mut p0, mut p1) = (0.0, 1.0);
                let (mut q0, mut q1) = (0.0, 0.0);
                for (j, c) in self.coefficients.iter().enumerate() {
                    let (t, p, q) = match j {
                        0 => (t0, p0, q0),
                        1 => (t1, p1, q1),
                        _ => {
                            let t2 = 2.0 * u * t1 - t0;
                            let p2 = 2.0 * t1 + 2.0 * u * p1 - p0;
                            let q2 = 4.0 * p1 + 2.0 * u * q1 - q0;
                            t0 = t1;
                            t1 = t2;
                            p0 = p1;
                            p1 = p2;
                            q0 = q1;
                            q1 = q2;
                            (t2, p2, q2)
                        }
                    };
                    add(&mut pos, c, t);
                    add(&mut d1, c, 2.0 * p);
                    if D2 {
                        add(&mut d2, c, 4.0 * q);
                    }
                }
            }
        }
        CurvePoint { pos_m: pos, d1, d2 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(curve: &Curve) {
        let h = 1e-5;
        for i in 1..50 {
            let tau = i as f64 / 51.0;
            let p = curve.eval(tau);
            let pt = curve.eval_point_tangent(tau);
            assert_eq!((pt.pos_m, pt.d1, pt.d2), (p.pos_m, p.d1, Vector3::zeros()));
            let (a, b) = (curve.eval(tau - h), curve.eval(tau + h));
            let fd1 = (b.pos_m - a.pos_m) / (2.0 * h);
            let fd2 = (b.d1 - a.d1) / (2.0 * h);
            assert!(
                (fd1 - p.d1).norm() < 1e-5 * (1.0 + p.d1.norm()),
                "d1 at {tau}"
            );
            assert!(
                (fd2 - p.d2).norm() < 1e-4 * (1.0 + p.d2.norm()),
                "d2 at {tau}"
            );
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let coeffs: Vec<[f64; 3]> = (0..11)
            .map(|j| [0.1 / (1.0 + j as f64), 0.05 * (j as f64).sin(), 0.02])
            .collect();
        check_derivatives(&Curve {
            basis: Basis::Fourier,
            coefficients: coeffs.clone(),
        });
        check_derivatives(&Curve {
            basis: Basis::Chebyshev,
            coefficients: coeffs,
        });
    }

    #[test]
    fn basis_at_agrees_with_eval() {
        for basis in [Basis::Fourier, Basis::Chebyshev] {
            let n = 9;
            let coeffs: Vec<[f64; 3]> = (0..n)
                .map(|j| [j as f64 * 0.1, 1.0 - j as f64 * 0.05, (j as f64).cos()])
                .collect();
            let curve = Curve {
                basis,
                coefficients: coeffs.clone(),
            };
            let (mut v, mut d1, mut d2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            Curve::basis_at(basis, 0.3, &mut v, &mut d1, &mut d2);
            let p = curve.eval(0.3);
            let x: f64 = (0..n).map(|j| coeffs[j][0] * v[j]).sum();
            let dx: f64 = (0..n).map(|j| coeffs[j][0] * d1[j]).sum();
            assert!((x - p.pos_m.x).abs() < 1e-12 && (dx - p.d1.x).abs() < 1e-9);
        }
    }
}
