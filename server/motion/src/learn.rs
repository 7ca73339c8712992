//! Learning one motion, an autonomous DS, from 1-[`MAX_DEMOS`] demonstrations, and measuring
//! it the way the runtime runs it.
//!
//! Method (deterministic, closed form): each demonstration is put on a normalised phase
//! τ = (t − t₀)/T_d (its own period, so speed profiles are kept: a stroke's duration, a loop's
//! time to come back to its start, [`loop_period_s`]); demonstrations after the
//! first are phase-aligned to the first by the circular shift (loops) that minimises the
//! squared distance (a discrete, rigid version of the phase alignment used for rhythmic
//! movement primitives, Gams et al., "On-line learning and modulation of periodic movements
//! with nonlinear dynamical systems", Auton. Robots 2009) and a monotone time warping. The
//! reference x*(τ) is then the penalised least-squares fit of all aligned samples in a
//! Fourier basis (loops, forcing closure) or a Chebyshev basis (strokes, whose end becomes the
//! goal attractor), with a roughness penalty μ Σ w_j c_j² where w_j approximates ∫‖x*''‖²
//! (the periodic / penalised regression spline of Eilers & Marx, "Flexible smoothing with
//! B-splines and penalties", Stat. Sci. 1996, in a spectral basis). Full-pose demonstrations
//! add an orientation path q*(τ) = q̄ ⊗ exp(r(τ)) fitted the same way on the same phases
//! (`orientation`). The field around the reference is the autonomous DS of `motion`.
//!
//! Every figure comes from rolling out that field with the runtime's tracker
//! ([`LearnedMotion::rollout`]) from the demonstration's first sample: nothing of the demo's
//! timing or phase is handed to the roll-out.
//!
//! Bounds (so a long recording never costs gigabytes): at most [`MAX_DEMOS`] demonstrations
//! of at most [`MAX_DEMO_SAMPLES`] samples and [`MAX_DEMO_DURATION_S`]; fitting and alignment
//! see each demonstration resampled to at most [`FIT_MAX_SAMPLES`] samples (alignment memory
//! ≤ 4·[`FIT_MAX_SAMPLES`]² u32 per demo, 1.4 MB); DTW figures are bounded by
//! `metrics::DTW_MAX_SAMPLES`; roll-outs are O(duration) in time and O(samples) in memory.
//! [`learn_within`] also stops on a [`Budget`] (time, cancellation), read between steps and
//! inside every roll-out, so a server's learn job ends soon after its deadline.
//!
//! Owns fitting, alignment and the learning report; never touches runtime state.

use std::time::Instant;

use nalgebra::{DMatrix, UnitQuaternion, Vector3};
use rtlplan_budget::Budget;

use crate::curve::{Basis, Curve};
use crate::metrics::{dtw_per_pair_m, rms_m};
use crate::motion::{DEFAULT_SEARCH_AHEAD_S, LearnedMotion, MotionKind, TABLE_LEN};
use crate::orientation::{
    OrientationPath, angle_between, log_at, mean_orientation, quat_from_wxyz, wxyz,
};
use crate::{Demo, MotionError};

/// Most demonstrations one model learns from.
pub const MAX_DEMOS: usize = 64;
/// Most samples of one demonstration.
pub const MAX_DEMO_SAMPLES: usize = 200_000;
/// Longest demonstration (s).
pub const MAX_DEMO_DURATION_S: f64 = 600.0;
/// Samples of one demonstration that fitting and alignment see (uniformly resampled).
pub const FIT_MAX_SAMPLES: usize = 300;
/// Fewest samples of one demonstration.
pub const MIN_SAMPLES: usize = 10;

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
    /// With 2 or more demonstrations, also learn without each one and measure on it.
    pub leave_one_out: bool,
}

impl LearnOptions {
    pub fn new(kind: MotionKind) -> Self {
        LearnOptions {
            kind,
            harmonics: 30,
            degree: 45,
            smoothing: 1e-12,
            gain_per_s: 10.0,
            leave_one_out: true,
        }
    }
}

/// What a roll-out of the learned field from one demonstration's start measured.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoFigures {
    /// Position RMS of the roll-out against the demonstration at its sample times (m).
    pub rms_m: f64,
    /// DTW distance per aligned pair between roll-out and demonstration (m).
    pub dtw_m: f64,
    /// Timing-free shape error: RMS distance of the demonstration's samples to the closest
    /// point of the reference (m).
    pub shape_rms_m: f64,
    /// Open strokes: distance from the roll-out's last sample to the demonstration's (m).
    pub goal_error_m: Option<f64>,
    /// Loops: the roll-out's period (the demo's duration over the tracked phase advance)
    /// minus the demonstration's period ([`loop_period_s`]: its duration, corrected by the
    /// time it stops short of or runs past its start) (s).
    pub period_error_s: Option<f64>,
    /// Full pose: RMS angle between the demonstrated orientation and the orientation the
    /// runtime commands at the demonstrated positions (tracker run along them) (degrees).
    pub orientation_error_deg: Option<f64>,
}

/// What learning measured.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnReport {
    /// Roll-out position RMS against each demonstration (m) (= `per_demo[i].rms_m`).
    pub rms_m: Vec<f64>,
    /// Fit residual RMS over all aligned (resampled) samples (m).
    pub fit_rms_m: f64,
    /// Shape (closest-point) RMS per demonstration (m) (= `per_demo[i].shape_rms_m`).
    pub path_rms_m: Vec<f64>,
    /// Figures per demonstration of the model learned from all of them.
    pub per_demo: Vec<DemoFigures>,
    /// With 2 or more demonstrations: figure i from the model learned without demo i.
    pub leave_one_out: Vec<DemoFigures>,
    /// Roll-out i: the field from demo i's start at demo i's times (orientation filled when
    /// learned).
    pub rollouts: Vec<Demo>,
    /// The same from the leave-one-out models.
    pub loo_rollouts: Vec<Demo>,
    /// Fitting the model (alignment and least squares) (s).
    pub train_seconds: f64,
    /// Measuring it (roll-outs, DTW, leave-one-out models) (s).
    pub evaluate_seconds: f64,
}

/// The kind the demonstrations look like: periodic when every one ends within 5 % of its
/// path length from where it started (a loop), else an open (discrete) stroke.
pub fn detect_kind(demos: &[Demo]) -> MotionKind {
    let closed = !demos.is_empty()
        && demos
            .iter()
            .all(|d| match (d.pos_m.first(), d.pos_m.last()) {
                (Some(a), Some(b)) => (b - a).norm() < 0.05 * d.path_length_m(),
                _ => false,
            });
    if closed {
        MotionKind::Periodic
    } else {
        MotionKind::Open
    }
}

/// Checks one demonstration; says what is wrong and where.
fn validate(d: usize, demo: &Demo) -> Result<(), MotionError> {
    let bad = |m: String| Err(MotionError::Learn(format!("demonstration {d}: {m}")));
    let n = demo.t_s.len();
    if n != demo.pos_m.len() {
        return bad(format!("{n} times but {} positions", demo.pos_m.len()));
    }
    if n < MIN_SAMPLES {
        return bad(format!(
            "{n} samples (at least {MIN_SAMPLES} needed): record a longer one"
        ));
    }
    if n > MAX_DEMO_SAMPLES {
        return bad(format!(
            "{n} samples (at most {MAX_DEMO_SAMPLES}): downsample it first"
        ));
    }
    if let Some(k) = demo.t_s.iter().position(|t| !t.is_finite()) {
        return bad(format!("time of sample {k} is not finite"));
    }
    if let Some(k) = demo
        .pos_m
        .iter()
        .position(|p| !p.iter().all(|v| v.is_finite()))
    {
        return bad(format!("position of sample {k} is not finite"));
    }
    if let Some(k) = demo.t_s.windows(2).position(|w| w[1] <= w[0]) {
        return bad(format!(
            "times must increase strictly: sample {} at t = {} s follows t = {} s",
            k + 1,
            demo.t_s[k + 1],
            demo.t_s[k]
        ));
    }
    if demo.duration_s() > MAX_DEMO_DURATION_S {
        return bad(format!(
            "lasts {:.1} s (at most {MAX_DEMO_DURATION_S} s)",
            demo.duration_s()
        ));
    }
    if !demo.quat_wxyz.is_empty() {
        if demo.quat_wxyz.len() != n {
            return bad(format!(
                "{} orientations for {n} samples",
                demo.quat_wxyz.len()
            ));
        }
        if let Some(k) = demo
            .quat_wxyz
            .iter()
            .position(|q| quat_from_wxyz(q).is_none())
        {
            return bad(format!(
                "orientation of sample {k} is not a finite non-zero quaternion"
            ));
        }
    }
    let span = demo
        .pos_m
        .iter()
        .map(|p| (p - demo.pos_m[0]).norm())
        .fold(0.0, f64::max);
    if span < 1e-4 {
        return bad("does not move (all samples within 0.1 mm of the first)".into());
    }
    Ok(())
}

/// Learns one motion. `progress` receives human-readable progress lines.
pub fn learn(
    name: &str,
    demos: &[Demo],
    options: &LearnOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<(LearnedMotion, LearnReport), MotionError> {
    learn_within(name, demos, options, &Budget::unlimited(), progress)
}

/// [`learn`] under `budget`: `Err(MotionError::Budget)` once it runs out (checked between
/// alignment, fitting and evaluation steps and inside every roll-out).
pub fn learn_within(
    name: &str,
    demos: &[Demo],
    options: &LearnOptions,
    budget: &Budget,
    progress: &mut dyn FnMut(&str),
) -> Result<(LearnedMotion, LearnReport), MotionError> {
    let start = Instant::now();
    if demos.is_empty() || demos.len() > MAX_DEMOS {
        return Err(MotionError::Learn(format!(
            "expected 1-{MAX_DEMOS} demonstrations, found {}",
            demos.len()
        )));
    }
    for (d, demo) in demos.iter().enumerate() {
        validate(d, demo)?;
    }
    let ok = options.gain_per_s.is_finite()
        && options.gain_per_s > 0.0
        && options.smoothing.is_finite()
        && options.smoothing >= 0.0
        && options.harmonics <= 200
        && options.degree <= 400;
    if !ok {
        return Err(MotionError::Learn(
            "gain must be > 0, smoothing ≥ 0, harmonics ≤ 200, degree ≤ 400".into(),
        ));
    }
    let (basis, n_basis) = match options.kind {
        MotionKind::Periodic => (Basis::Fourier, Curve::fourier_len(options.harmonics)),
        MotionKind::Open => (Basis::Chebyshev, options.degree + 1),
    };
    let fit_demos: Vec<Demo> = demos.iter().map(resample).collect();
    let total: usize = fit_demos.iter().map(|d| d.t_s.len()).sum();
    if n_basis * 2 > total {
        return Err(MotionError::Learn(format!(
            "{total} samples are too few for {n_basis} basis functions (need at least {})",
            n_basis * 2
        )));
    }
    progress(&format!(
        "{name}: {} demonstration(s), {total} samples to fit, {n_basis} {basis:?} terms",
        demos.len()
    ));
    let with_orientation = demos.iter().all(|d| !d.quat_wxyz.is_empty());
    let periods_s: Vec<f64> = demos
        .iter()
        .map(|d| match options.kind {
            MotionKind::Periodic => loop_period_s(d),
            MotionKind::Open => d.duration_s(),
        })
        .collect();
    let setup = Setup {
        basis,
        n_basis,
        options: *options,
        with_orientation,
    };
    // phases of every demo aligned to demo 0 (and, for demo 0's leave-one-out, to demo 1)
    budget.check()?;
    let aligned = align_all(&setup, &fit_demos, &periods_s, 0, budget, progress, name)?;
    let all: Vec<usize> = (0..demos.len()).collect();
    let (motion, fit_rms_m) = setup.model(name, &fit_demos, &aligned, &periods_s, &all)?;
    budget.check()?;
    progress(&format!(
        "{name}: fit residual RMS {:.2} mm",
        fit_rms_m * 1e3
    ));
    let train_seconds = start.elapsed().as_secs_f64();

    let mut per_demo = Vec::with_capacity(demos.len());
    let mut rollouts = Vec::with_capacity(demos.len());
    for (d, demo) in demos.iter().enumerate() {
        let (fig, roll) = evaluate_within(&motion, demo, budget)?;
        progress(&format!("{name}: demonstration {d}: {}", describe(&fig)));
        per_demo.push(fig);
        rollouts.push(roll);
    }
    let mut leave_one_out = Vec::new();
    let mut loo_rollouts = Vec::new();
    if options.leave_one_out && demos.len() >= 2 {
        let aligned_to_1 = if demos.len() >= 3 {
            Some(align_all(
                &setup,
                &fit_demos,
                &periods_s,
                1,
                budget,
                &mut |_| {},
                name,
            )?)
        } else {
            None
        };
        for (i, demo) in demos.iter().enumerate() {
            let rest: Vec<usize> = (0..demos.len()).filter(|&k| k != i).collect();
            let model = match (i, &aligned_to_1) {
                (0, Some(a1)) => setup.model(name, &fit_demos, a1, &periods_s, &rest)?.0,
                // one demo left: its own phases
                (0, None) => {
                    let (own_demos, own_periods) = (&fit_demos[1..], &periods_s[1..]);
                    let own =
                        align_all(&setup, own_demos, own_periods, 0, budget, &mut |_| {}, name)?;
                    setup.model(name, own_demos, &own, own_periods, &[0])?.0
                }
                _ => {
                    setup
                        .model(name, &fit_demos, &aligned, &periods_s, &rest)?
                        .0
                }
            };
            budget.check()?;
            let (fig, roll) = evaluate_within(&model, demo, budget)?;
            progress(&format!(
                "{name}: without demonstration {i}, on it: {}",
                describe(&fig)
            ));
            leave_one_out.push(fig);
            loo_rollouts.push(roll);
        }
    }
    let evaluate_seconds = start.elapsed().as_secs_f64() - train_seconds;
    Ok((
        motion,
        LearnReport {
            rms_m: per_demo.iter().map(|f| f.rms_m).collect(),
            fit_rms_m,
            path_rms_m: per_demo.iter().map(|f| f.shape_rms_m).collect(),
            per_demo,
            leave_one_out,
            rollouts,
            loo_rollouts,
            train_seconds,
            evaluate_seconds,
        },
    ))
}

/// One line of figures.
pub fn describe(f: &DemoFigures) -> String {
    let mut s = format!(
        "roll-out RMS {:.2} mm, DTW {:.2} mm, shape RMS {:.2} mm",
        f.rms_m * 1e3,
        f.dtw_m * 1e3,
        f.shape_rms_m * 1e3
    );
    if let Some(g) = f.goal_error_m {
        s += &format!(", goal error {:.2} mm", g * 1e3);
    }
    if let Some(p) = f.period_error_s {
        s += &format!(", period error {p:+.3} s");
    }
    if let Some(o) = f.orientation_error_deg {
        s += &format!(", orientation error {o:.2}°");
    }
    s
}

/// A demonstration resampled uniformly in index to at most [`FIT_MAX_SAMPLES`] samples.
fn resample(demo: &Demo) -> Demo {
    let idx = crate::metrics::subsample_indices(demo.t_s.len(), FIT_MAX_SAMPLES);
    Demo {
        t_s: idx.iter().map(|&k| demo.t_s[k]).collect(),
        pos_m: idx.iter().map(|&k| demo.pos_m[k]).collect(),
        quat_wxyz: if demo.quat_wxyz.is_empty() {
            Vec::new()
        } else {
            idx.iter().map(|&k| demo.quat_wxyz[k]).collect()
        },
    }
}

/// Rolls the learned field out from the demo's start at its times and measures it.
pub fn evaluate(motion: &LearnedMotion, demo: &Demo) -> (DemoFigures, Demo) {
    evaluate_within(motion, demo, &Budget::unlimited()).expect("an unlimited budget never runs out")
}

fn evaluate_within(
    motion: &LearnedMotion,
    demo: &Demo,
    budget: &Budget,
) -> Result<(DemoFigures, Demo), MotionError> {
    let roll = motion.rollout_within(demo.pos_m[0], &demo.t_s, DEFAULT_SEARCH_AHEAD_S, budget)?;
    budget.check()?;
    let xs: Vec<Vector3<f64>> = roll.iter().map(|(x, _)| *x).collect();
    let shape = {
        let s: f64 = demo
            .pos_m
            .iter()
            .map(|p| (motion.reference(motion.project_global(p)).pos_m - p).norm_squared())
            .sum();
        (s / demo.pos_m.len() as f64).sqrt()
    };
    let (goal_error_m, period_error_s) = match motion.kind {
        MotionKind::Open => (
            Some((xs[xs.len() - 1] - demo.pos_m[demo.pos_m.len() - 1]).norm()),
            None,
        ),
        MotionKind::Periodic => {
            let mut advance = 0.0;
            for w in roll.windows(2) {
                advance += (w[1].1 - w[0].1).rem_euclid(1.0);
            }
            let t = demo.duration_s();
            let period = if advance > 1e-9 {
                t / advance
            } else {
                f64::INFINITY
            };
            (None, Some(period - loop_period_s(demo)))
        }
    };
    let orientation_error_deg = match (&motion.orientation, demo.quat_wxyz.is_empty()) {
        (Some(_), false) => {
            let mut phase = motion.start_phase(&demo.pos_m[0]);
            let mut s2 = 0.0;
            for (p, q) in demo.pos_m.iter().zip(&demo.quat_wxyz) {
                phase = motion.advance_phase(p, phase, DEFAULT_SEARCH_AHEAD_S);
                let want = motion.orientation_at(phase).expect("orientation learned");
                let have = quat_from_wxyz(q).expect("validated");
                s2 += angle_between(&want, &have).powi(2);
            }
            Some((s2 / demo.pos_m.len() as f64).sqrt().to_degrees())
        }
        _ => None,
    };
    let figures = DemoFigures {
        rms_m: rms_m(&xs, &demo.pos_m),
        dtw_m: dtw_per_pair_m(&xs, &demo.pos_m),
        shape_rms_m: shape,
        goal_error_m,
        period_error_s,
        orientation_error_deg,
    };
    let quat_wxyz = if motion.orientation.is_some() {
        roll.iter()
            .map(|(_, ph)| wxyz(&motion.orientation_at(*ph).expect("orientation learned")))
            .collect()
    } else {
        Vec::new()
    };
    Ok((
        figures,
        Demo {
            t_s: demo.t_s.iter().map(|t| t - demo.t_s[0]).collect(),
            pos_m: xs,
            quat_wxyz,
        },
    ))
}

/// What every model of one learning job shares.
struct Setup {
    basis: Basis,
    n_basis: usize,
    options: LearnOptions,
    with_orientation: bool,
}

impl Setup {
    /// The model fitted on demos `use_demos` with their `phases`; and its fit residual RMS.
    fn model(
        &self,
        name: &str,
        demos: &[Demo],
        phases: &[Vec<f64>],
        periods_s: &[f64],
        use_demos: &[usize],
    ) -> Result<(LearnedMotion, f64), MotionError> {
        let pos: Vec<&[Vector3<f64>]> = use_demos.iter().map(|&d| &demos[d].pos_m[..]).collect();
        let ph: Vec<&[f64]> = use_demos.iter().map(|&d| &phases[d][..]).collect();
        let curve = fit(self.basis, self.n_basis, self.options.smoothing, &pos, &ph)?;
        let mut sum2 = 0.0;
        let mut count = 0usize;
        for (p, t) in pos.iter().zip(&ph) {
            for (x, &tau) in p.iter().zip(t.iter()) {
                sum2 += (curve.eval(tau).pos_m - x).norm_squared();
                count += 1;
            }
        }
        let orientation = if self.with_orientation {
            let qs: Vec<UnitQuaternion<f64>> = use_demos
                .iter()
                .flat_map(|&d| demos[d].quat_wxyz.iter())
                .map(|q| quat_from_wxyz(q).expect("validated"))
                .collect();
            let mean = mean_orientation(&qs).expect("demos are not empty");
            let logs: Vec<Vec<Vector3<f64>>> = use_demos
                .iter()
                .map(|&d| {
                    demos[d]
                        .quat_wxyz
                        .iter()
                        .map(|q| log_at(&mean, &quat_from_wxyz(q).expect("validated")))
                        .collect()
                })
                .collect();
            let lr: Vec<&[Vector3<f64>]> = logs.iter().map(|l| &l[..]).collect();
            let curve = fit(self.basis, self.n_basis, self.options.smoothing, &lr, &ph)?;
            Some(OrientationPath {
                mean_wxyz: wxyz(&mean),
                curve,
            })
        } else {
            None
        };
        // the mean pace of the demonstrations (one field has one pace)
        let period_s =
            use_demos.iter().map(|&d| periods_s[d]).sum::<f64>() / use_demos.len() as f64;
        let motion = LearnedMotion::new(
            name.to_string(),
            self.options.kind,
            curve,
            period_s,
            self.options.gain_per_s,
        )
        .with_orientation(orientation);
        Ok((motion, (sum2 / count.max(1) as f64).sqrt()))
    }
}

/// Phases of every demo: demo `reference` on its own normalised time (t − t₀)/`periods_s`,
/// the others shifted (loops) and time-warped onto the fit of demo `reference`.
fn align_all(
    setup: &Setup,
    demos: &[Demo],
    periods_s: &[f64],
    reference: usize,
    budget: &Budget,
    progress: &mut dyn FnMut(&str),
    name: &str,
) -> Result<Vec<Vec<f64>>, MotionError> {
    let phases: Vec<Vec<f64>> = demos
        .iter()
        .zip(periods_s)
        .map(|(d, period)| d.t_s.iter().map(|t| (t - d.t_s[0]) / period).collect())
        .collect();
    if demos.len() == 1 {
        return Ok(phases);
    }
    let first = fit(
        setup.basis,
        setup.n_basis.min(demos[reference].t_s.len() / 2),
        setup.options.smoothing,
        &[&demos[reference].pos_m[..]],
        &[&phases[reference][..]],
    )?;
    let mut out = phases.clone();
    for d in 0..demos.len() {
        if d == reference {
            continue;
        }
        budget.check()?;
        let shift = if setup.options.kind == MotionKind::Periodic {
            best_shift(&first, &demos[d], &phases[d])
        } else {
            0.0
        };
        let span = demos[d].duration_s() / periods_s[d];
        out[d] = align_phases(&first, &demos[d], shift, span, setup.options.kind);
        progress(&format!(
            "{name}: demonstration {d} aligned (phase shift {shift:+.4})"
        ));
    }
    Ok(out)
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
    points: &[&[Vector3<f64>]],
    phases: &[&[f64]],
) -> Result<Curve, MotionError> {
    let mut gram = DMatrix::<f64>::zeros(n_basis, n_basis);
    let mut rhs = DMatrix::<f64>::zeros(n_basis, 3);
    let (mut v, mut d1, mut d2) = (vec![0.0; n_basis], vec![0.0; n_basis], vec![0.0; n_basis]);
    let mut rows = 0usize;
    for (pts, ph) in points.iter().zip(phases) {
        for (p, &tau) in pts.iter().zip(ph.iter()) {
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

/// Circular phase shift in [−0.5, 0.5) that best aligns a demo to a reference curve (grid
/// search on a table of the reference, then a golden-section refinement).
fn best_shift(reference: &Curve, demo: &Demo, phases: &[f64]) -> f64 {
    let table: Vec<Vector3<f64>> = (0..TABLE_LEN)
        .map(|i| reference.eval(i as f64 / TABLE_LEN as f64).pos_m)
        .collect();
    let at =
        |tau: f64| table[((tau.rem_euclid(1.0) * TABLE_LEN as f64) as usize).min(TABLE_LEN - 1)];
    let coarse = |s: f64| -> f64 {
        demo.pos_m
            .iter()
            .zip(phases)
            .map(|(p, &tau)| (at(tau + s) - p).norm_squared())
            .sum()
    };
    let cost = |s: f64| -> f64 {
        demo.pos_m
            .iter()
            .zip(phases)
            .map(|(p, &tau)| (reference.eval(tau + s).pos_m - p).norm_squared())
            .sum()
    };
    let mut best = (f64::INFINITY, 0.0);
    let n = 400;
    for i in 0..n {
        let s = -0.5 + i as f64 / n as f64;
        let c = coarse(s);
        if c < best.0 {
            best = (c, s);
        }
    }
    let (mut a, mut b) = (best.1 - 1.5 / n as f64, best.1 + 1.5 / n as f64);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..30 {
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
/// reference curve: each sample gets a phase on a grid over `[shift − 0.05, shift + span +
/// 0.05]` (`span`: the demo's duration over its period, about 1), phases never decrease,
/// advance at most 3× the nominal rate per sample, and the first and last samples stay within
/// 0.05 of `shift` and `shift + span`.
fn align_phases(
    reference: &Curve,
    demo: &Demo,
    shift: f64,
    span: f64,
    kind: MotionKind,
) -> Vec<f64> {
    let n = demo.pos_m.len();
    let m = 4 * n;
    let (lo, hi) = match kind {
        MotionKind::Periodic => (shift - 0.05, shift + span + 0.05),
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
    let end = match kind {
        MotionKind::Periodic => shift + span,
        MotionKind::Open => 1.0,
    };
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

/// A loop demonstration's period: the time it takes to come back to where it started. A
/// recorded loop seldom ends exactly at its start. When it stops short of it (its end lies
/// behind the start along the start direction), the rest of the loop, the gap
/// |x_end − x₀|, would take gap / v̄ more at the mean v̄ of its start and end speeds: the
/// period is the duration plus that (at most a quarter more). Putting the demo on
/// (t − t₀)/period, not on (t − t₀)/duration, keeps the fit from closing the gap in zero time
/// (which put the fitted start ahead of the demo's and the whole roll-out out of step): the
/// gap sits where the demo has no samples, and the start is on the reference at phase 0.
/// A loop that runs past its start keeps its duration (its last samples overlap its first).
/// Positive and finite for any demonstration `validate` accepts.
pub fn loop_period_s(demo: &Demo) -> f64 {
    let (t, x) = (&demo.t_s, &demo.pos_m);
    let n = x.len();
    let duration = demo.duration_s();
    if n < 4 || duration <= 0.0 {
        return duration;
    }
    let edge = (n / 20).max(1);
    let speed = |a: usize, b: usize| (x[b] - x[a]).norm() / (t[b] - t[a]).max(1e-12);
    let gap = x[n - 1] - x[0];
    if gap.dot(&(x[edge] - x[0])) >= 0.0 {
        return duration;
    }
    let v = 0.5 * (speed(0, edge) + speed(n - 1 - edge, n - 1));
    let extra = if v > 1e-9 { gap.norm() / v } else { 0.0 };
    duration + extra.min(0.25 * duration)
}

/// Convenience: the mean of positions (used by generators and tests).
pub fn centroid(points: &[Vector3<f64>]) -> Vector3<f64> {
    points.iter().sum::<Vector3<f64>>() / points.len().max(1) as f64
}
