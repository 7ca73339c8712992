//! Learning a nominal motion from 1-4 demonstrations.
//!
//! Method (deterministic, closed form): each demonstration is put on a normalised phase
//! τ = (t − t₀)/T_d (its own duration, so speed profiles are kept); demonstrations after the
//! first are phase-aligned to the first by the circular shift (loops) that minimises the
//! squared distance (a discrete, rigid version of the phase alignment used for rhythmic
//! movement primitives, Gams et al., "On-line learning and modulation of periodic movements
//! with nonlinear dynamical systems", Auton. Robots 2009). The reference x*(τ) is then the
//! penalised least-squares fit of all aligned samples in a Fourier basis (loops, forcing
//! closure) or a Chebyshev basis (strokes), with a roughness penalty μ Σ w_j c_j² where w_j
//! approximates ∫‖x*''‖² (the periodic / penalised regression spline of Eilers & Marx,
//! "Flexible smoothing with B-splines and penalties", Stat. Sci. 1996, in a spectral basis).
//! The normal equations are solved by Cholesky (nalgebra). The field around the reference is
//! the phase-based orbitally contracting DS of `motion`.
//!
//! Owns fitting and the learning report; never touches runtime state.

use std::time::Instant;

use nalgebra::{DMatrix, Vector3};

use crate::curve::{Basis, Curve};
use crate::motion::{LearnedMotion, MotionKind};
use crate::{Demo, MotionError};

/// Learning hyper-parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnOptions {
    pub kind: MotionKind,
    /// Fourier harmonics for loops.
    pub harmonics: usize,
    /// Chebyshev degree for strokes.
    pub degree: usize,
    /// Roughness penalty μ (relative, per sample).
    pub smoothing: f64,
    /// Contraction gain K of the field (1/s).
    pub gain_per_s: f64,
}

impl LearnOptions {
    pub fn new(kind: MotionKind) -> Self {
        LearnOptions {
            kind,
            harmonics: 30,
            degree: 45,
            smoothing: 1e-12,
            gain_per_s: 10.0,
        }
    }
}

/// What learning measured.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnReport {
    /// Roll-out position RMS against each demonstration (m).
    pub rms_m: Vec<f64>,
    /// Fit residual RMS over all aligned samples (m).
    pub fit_rms_m: f64,
    /// Timing-free shape error: RMS distance of each demonstration's samples to the closest
    /// point of the reference (m).
    pub path_rms_m: Vec<f64>,
    pub train_seconds: f64,
}

const MIN_SAMPLES: usize = 10;

/// Learns one motion. `progress` receives human-readable progress lines.
pub fn learn(
    name: &str,
    demos: &[Demo],
    options: &LearnOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<(LearnedMotion, LearnReport), MotionError> {
    let start = Instant::now();
    if demos.is_empty() || demos.len() > 8 {
        return Err(MotionError::Learn(format!(
            "expected 1-8 demonstrations, found {}",
            demos.len()
        )));
    }
    for (d, demo) in demos.iter().enumerate() {
        if demo.t_s.len() < MIN_SAMPLES || demo.t_s.len() != demo.pos_m.len() {
            return Err(MotionError::Learn(format!(
                "demonstration {d} has {} samples (at least {MIN_SAMPLES} needed)",
                demo.t_s.len()
            )));
        }
        if demo.t_s.iter().any(|t| !t.is_finite())
            || demo.pos_m.iter().any(|p| !p.iter().all(|v| v.is_finite()))
        {
            return Err(MotionError::Learn(format!(
                "demonstration {d} contains non-finite values"
            )));
        }
        if demo.duration_s() <= 0.0 {
            return Err(MotionError::Learn(format!(
                "demonstration {d} has zero duration"
            )));
        }
    }
    let ok = options.gain_per_s.is_finite()
        && options.gain_per_s > 0.0
        && options.smoothing.is_finite()
        && options.smoothing >= 0.0;
    if !ok {
        return Err(MotionError::Learn(
            "gain must be > 0 and smoothing ≥ 0".into(),
        ));
    }
    let (basis, n_basis) = match options.kind {
        MotionKind::Periodic => (Basis::Fourier, Curve::fourier_len(options.harmonics)),
        MotionKind::Open => (Basis::Chebyshev, options.degree + 1),
    };
    let total: usize = demos.iter().map(|d| d.t_s.len()).sum();
    if n_basis * 2 > total {
        return Err(MotionError::Learn(format!(
            "{total} samples are too few for {n_basis} basis functions (need at least {})",
            n_basis * 2
        )));
    }
    progress(&format!(
        "{name}: {} demonstration(s), {total} samples, {n_basis} {basis:?} terms",
        demos.len()
    ));

    // Phases of every demo, shifts of demos after the first found against the first's fit.
    let phases: Vec<Vec<f64>> = demos
        .iter()
        .map(|d| {
            d.t_s
                .iter()
                .map(|t| (t - d.t_s[0]) / d.duration_s())
                .collect()
        })
        .collect();
    let first = fit(basis, n_basis, options.smoothing, &demos[..1], &phases[..1])?;
    let mut shifted = phases.clone();
    for d in 1..demos.len() {
        let shift = if options.kind == MotionKind::Periodic {
            best_shift(&first, &demos[d], &phases[d])
        } else {
            0.0
        };
        shifted[d] = align_phases(&first, &demos[d], shift, options.kind);
        progress(&format!(
            "{name}: demonstration {d} aligned (phase shift {shift:+.4})"
        ));
    }
    let curve = fit(basis, n_basis, options.smoothing, demos, &shifted)?;
    let mut sum2 = 0.0;
    for (demo, ph) in demos.iter().zip(&shifted) {
        for (p, &tau) in demo.pos_m.iter().zip(ph) {
            sum2 += (curve.eval(tau).pos_m - p).norm_squared();
        }
    }
    let fit_rms_m = (sum2 / total as f64).sqrt();
    progress(&format!(
        "{name}: fit residual RMS {:.2} mm",
        fit_rms_m * 1e3
    ));
    let period_s = demos.iter().map(Demo::duration_s).sum::<f64>() / demos.len() as f64;
    let motion = LearnedMotion::new(
        name.to_string(),
        options.kind,
        curve,
        period_s,
        options.gain_per_s,
    );
    let rms_m: Vec<f64> = demos
        .iter()
        .zip(&shifted)
        .map(|(d, ph)| motion.rollout_rms_from(d, ph[0]))
        .collect();
    for (d, r) in rms_m.iter().enumerate() {
        progress(&format!(
            "{name}: roll-out RMS against demonstration {d}: {:.2} mm",
            r * 1e3
        ));
    }
    let path_rms_m: Vec<f64> = demos
        .iter()
        .map(|d| {
            let s: f64 = d
                .pos_m
                .iter()
                .map(|p| (motion.reference(motion.project_global(p)).pos_m - p).norm_squared())
                .sum();
            (s / d.pos_m.len() as f64).sqrt()
        })
        .collect();
    progress(&format!(
        "{name}: shape (closest-point) RMS per demonstration: {} mm",
        path_rms_m
            .iter()
            .map(|r| format!("{:.2}", r * 1e3))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let train_seconds = start.elapsed().as_secs_f64();
    Ok((
        motion,
        LearnReport {
            rms_m,
            fit_rms_m,
            path_rms_m,
            train_seconds,
        },
    ))
}

/// Roughness weight of basis function j (∝ ∫ (φ_j'')² over the phase).
fn roughness(basis: Basis, j: usize) -> f64 {
    match basis {
        Basis::Fourier => {
            let k = j.div_ceil(2) as f64;
            (2.0 * std::f64::consts::PI * k).powi(4)
        }
        Basis::Chebyshev => {
            let n = j as f64;
            (2.0 * n).powi(4) * n.max(1.0)
        }
    }
}

fn fit(
    basis: Basis,
    n_basis: usize,
    smoothing: f64,
    demos: &[Demo],
    phases: &[Vec<f64>],
) -> Result<Curve, MotionError> {
    let mut gram = DMatrix::<f64>::zeros(n_basis, n_basis);
    let mut rhs = DMatrix::<f64>::zeros(n_basis, 3);
    let (mut v, mut d1, mut d2) = (vec![0.0; n_basis], vec![0.0; n_basis], vec![0.0; n_basis]);
    let mut rows = 0usize;
    for (demo, ph) in demos.iter().zip(phases) {
        for (p, &tau) in demo.pos_m.iter().zip(ph) {
            let tau = if basis == Basis::Fourier {
                tau.rem_euclid(1.0)
            } else {
                tau.clamp(0.0, 1.0)
            };
            Curve::basis_at(basis, tau, &mut v, &mut d1, &mut d2);
            for i in 0..n_basis {
                for k in i..n_basis {
                    gram[(i, k)] += v[i] * v[k];
                }
                for a in 0..3 {
                    rhs[(i, a)] += v[i] * p[a];
                }
            }
            rows += 1;
        }
    }
    for i in 0..n_basis {
        for k in 0..i {
            gram[(i, k)] = gram[(k, i)];
        }
        gram[(i, i)] += smoothing * rows as f64 * roughness(basis, i) + 1e-12 * rows as f64;
    }
    let chol = gram.cholesky().ok_or_else(|| {
        MotionError::Learn("normal equations are singular (demonstration too short?)".into())
    })?;
    let sol = chol.solve(&rhs);
    let coefficients = (0..n_basis)
        .map(|i| [sol[(i, 0)], sol[(i, 1)], sol[(i, 2)]])
        .collect();
    Ok(Curve {
        basis,
        coefficients,
    })
}

/// Circular phase shift in [−0.25, 0.25] that best aligns a demo to a reference curve
/// (grid search, then a golden-section refinement).
fn best_shift(reference: &Curve, demo: &Demo, phases: &[f64]) -> f64 {
    let cost = |s: f64| -> f64 {
        demo.pos_m
            .iter()
            .zip(phases)
            .map(|(p, &tau)| (reference.eval(tau + s).pos_m - p).norm_squared())
            .sum()
    };
    let mut best = (f64::INFINITY, 0.0);
    let n = 200;
    for i in 0..=n {
        let s = -0.25 + 0.5 * i as f64 / n as f64;
        let c = cost(s);
        if c < best.0 {
            best = (c, s);
        }
    }
    let (mut a, mut b) = (best.1 - 0.0025, best.1 + 0.0025);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..40 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if cost(c) < cost(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// Monotone time warping (dynamic time warping, Sakoe & Chiba 1978) of a demo onto a
/// reference curve: each sample gets a phase on a grid over `[shift − 0.05, shift + 1.05]`,
/// phases never decrease, advance at most 3× the nominal rate per sample, and the first and
/// last samples stay within 0.05 of `shift` and `shift + 1`.
fn align_phases(reference: &Curve, demo: &Demo, shift: f64, kind: MotionKind) -> Vec<f64> {
    let n = demo.pos_m.len();
    let m = 4 * n;
    let (lo, hi) = match kind {
        MotionKind::Periodic => (shift - 0.05, shift + 1.05),
        MotionKind::Open => (0.0, 1.0),
    };
    let grid: Vec<f64> = (0..m)
        .map(|j| lo + (hi - lo) * j as f64 / (m - 1) as f64)
        .collect();
    let pts: Vec<Vector3<f64>> = grid.iter().map(|&g| reference.eval(g).pos_m).collect();
    let max_step = ((3.0 / (n - 1) as f64) / ((hi - lo) / (m - 1) as f64)).ceil() as usize;
    let near = |g: f64, c: f64| (g - c).abs() <= 0.05;
    let mut cost = vec![f64::INFINITY; m];
    for j in 0..m {
        if near(grid[j], shift) {
            cost[j] = (pts[j] - demo.pos_m[0]).norm_squared();
        }
    }
    let mut back = vec![0u32; n * m];
    let mut next = vec![f64::INFINITY; m];
    for i in 1..n {
        for j in 0..m {
            let mut best = (f64::INFINITY, 0usize);
            let from = j.saturating_sub(max_step);
            for (jp, &c) in cost.iter().enumerate().take(j + 1).skip(from) {
                if c < best.0 {
                    best = (c, jp);
                }
            }
            next[j] = best.0 + (pts[j] - demo.pos_m[i]).norm_squared();
            back[i * m + j] = best.1 as u32;
        }
        std::mem::swap(&mut cost, &mut next);
    }
    let end = shift
        + if kind == MotionKind::Periodic {
            1.0
        } else {
            0.0
        }
        + if kind == MotionKind::Open { 1.0 } else { 0.0 };
    let mut j = (0..m)
        .filter(|&j| near(grid[j], end))
        .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
        .unwrap_or(m - 1);
    let mut out = vec![0.0; n];
    for i in (0..n).rev() {
        out[i] = grid[j];
        if i > 0 {
            j = back[i * m + j] as usize;
        }
    }
    out
}

/// Convenience: the mean of positions (used by generators and tests).
pub fn centroid(points: &[Vector3<f64>]) -> Vector3<f64> {
    points.iter().sum::<Vector3<f64>>() / points.len().max(1) as f64
}
