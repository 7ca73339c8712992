//! Reproducible, human-like demonstrations of the shipped wiping and stirring patterns
//! (seeded ChaCha8, so a seed always gives the same CSV).
//!
//! Each pattern is a drawn path in the robot base frame (metres, z up, tool down); each
//! demonstration varies it as a person guiding the arm would: a slightly different duration,
//! offset, scale and a smooth low-frequency wobble of a few millimetres; a speed profile
//! after the two-thirds power law (v ∝ κ^{−1/3}, Lacquaniti, Terzuolo & Viviani 1983) with
//! minimum-jerk start and stop for open strokes (Flash & Hogan 1985); one hesitation (a dip
//! in speed) at a random place; 0.3 mm sensor noise; 200 samples uniform in time like the
//! authors' resampled kinesthetic recordings. (Guiding the simulated arm in teach mode along
//! these paths is a later step; the kinematics here are those of the drawn pattern.)
//!
//! Owns the patterns and the variation model; writes nothing to disk.

use nalgebra::Vector3;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{Demo, MotionError, MotionKind};

/// The shipped patterns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pattern {
    /// Whiteboard, left half (y < 0): a 1:3 Lissajous loop of strokes across the half board.
    WipeLeft,
    /// Whiteboard, right half (y > 0): a 1:2 Lissajous (figure-of-eight) loop.
    WipeRight,
    /// Mannequin legs: a long loop along the legs, following the surface height.
    WipeLegs,
    /// Mannequin hands/arms: a large tilted loop.
    WipeHands,
    /// Mannequin back: one open S-stroke up the back.
    WipeBack,
    /// Cooking: a small circle (r ≈ 5 cm) in the pan.
    Stir,
}

pub const ALL_PATTERNS: [Pattern; 6] = [
    Pattern::WipeLeft,
    Pattern::WipeRight,
    Pattern::WipeLegs,
    Pattern::WipeHands,
    Pattern::WipeBack,
    Pattern::Stir,
];

impl Pattern {
    pub fn name(self) -> &'static str {
        match self {
            Pattern::WipeLeft => "wipe_left",
            Pattern::WipeRight => "wipe_right",
            Pattern::WipeLegs => "wipe_legs",
            Pattern::WipeHands => "wipe_hands",
            Pattern::WipeBack => "wipe_back",
            Pattern::Stir => "stir",
        }
    }

    pub fn from_name(name: &str) -> Result<Pattern, MotionError> {
        ALL_PATTERNS
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = ALL_PATTERNS.iter().map(|p| p.name()).collect();
                MotionError::Invalid(format!(
                    "unknown pattern {name:?}; expected one of {}",
                    names.join(", ")
                ))
            })
    }

    pub fn kind(self) -> MotionKind {
        if self == Pattern::WipeBack {
            MotionKind::Open
        } else {
            MotionKind::Periodic
        }
    }

    /// Nominal duration of one loop / the stroke.
    pub fn duration_s(self) -> f64 {
        match self {
            Pattern::WipeLeft => 12.0,
            Pattern::WipeRight => 11.0,
            Pattern::WipeLegs => 7.5,
            Pattern::WipeHands => 13.0,
            Pattern::WipeBack => 5.5,
            Pattern::Stir => 2.5,
        }
    }

    /// The drawn path at u ∈ [0, 1] (closed for loops).
    pub fn path(self, u: f64) -> Vector3<f64> {
        let th = 2.0 * std::f64::consts::PI * u;
        match self {
            Pattern::WipeLeft => Vector3::new(
                0.44 + 0.16 * (3.0 * th).sin(),
                -0.28 + 0.19 * th.cos(),
                0.02,
            ),
            Pattern::WipeRight => {
                Vector3::new(0.45 + 0.15 * (2.0 * th).sin(), 0.26 + 0.21 * th.cos(), 0.02)
            }
            Pattern::WipeLegs => Vector3::new(
                0.40 + 0.09 * th.sin() + 0.015 * (3.0 * th).sin(),
                -0.31 + 0.31 * th.cos(),
                0.225 + 0.035 * th.sin() + 0.01 * (2.0 * th).cos(),
            ),
            Pattern::WipeHands => Vector3::new(
                0.41 + 0.23 * th.cos(),
                0.385 + 0.19 * th.sin(),
                0.385 + 0.15 * (th + 0.8).cos(),
            ),
            Pattern::WipeBack => {
                let s = std::f64::consts::PI * u;
                Vector3::new(
                    0.525 - 0.29 * u,
                    0.325 + 0.26 * u + 0.02 * (3.0 * s).sin(),
                    0.29 + 0.18 * u + 0.015 * (2.0 * s).sin(),
                )
            }
            Pattern::Stir => Vector3::new(0.5 + 0.05 * th.cos(), -0.3 + 0.05 * th.sin(), 0.2),
        }
    }
}

/// Samples per demonstration (the authors' resampled demos have 200).
pub const SAMPLES: usize = 200;

fn gaussian(rng: &mut impl Rng) -> f64 {
    // Box–Muller
    let u1: f64 = rng.random_range(1e-12..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Generates `n_demos` (1-8) demonstrations of a pattern from a seed.
pub fn generate(pattern: Pattern, n_demos: usize, seed: u64) -> Result<Vec<Demo>, MotionError> {
    if !(1..=8).contains(&n_demos) {
        return Err(MotionError::Invalid(format!(
            "number of demonstrations must be 1-8, got {n_demos}"
        )));
    }
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed ^ (pattern as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let periodic = pattern.kind() == MotionKind::Periodic;
    let centre = (0..64)
        .map(|i| pattern.path(i as f64 / 64.0))
        .sum::<Vector3<f64>>()
        / 64.0;
    let mut demos = Vec::with_capacity(n_demos);
    for _ in 0..n_demos {
        let duration = pattern.duration_s() * (1.0 + rng.random_range(-0.06..0.06));
        let offset = Vector3::new(
            rng.random_range(-0.004..0.004),
            rng.random_range(-0.004..0.004),
            rng.random_range(-0.001..0.001),
        );
        let scale = 1.0 + rng.random_range(-0.02..0.02);
        // smooth wobble: 3 low harmonics per axis, ≤ 2 mm each (periodic in u)
        let mut wobble = [[0.0f64; 4]; 9];
        for w in wobble.iter_mut() {
            *w = [
                rng.random_range(-0.002..0.002),
                rng.random_range(0.0..std::f64::consts::TAU),
                0.0,
                0.0,
            ];
        }
        let hes_u = rng.random_range(0.1..0.9);
        let hes_depth = rng.random_range(0.3..0.6);
        let hes_width = rng.random_range(0.01..0.025);
        let shape = |u: f64| -> Vector3<f64> {
            let mut p = centre + (pattern.path(u) - centre) * scale + offset;
            for axis in 0..3 {
                for h in 0..3 {
                    let [a, ph, _, _] = wobble[axis * 3 + h];
                    let k = (h + 1) as f64;
                    p[axis] += a
                        * (2.0 * std::f64::consts::PI * k * u + ph).sin()
                        * if axis == 2 { 0.3 } else { 1.0 };
                }
            }
            p
        };
        // timing: dt ∝ ds / v(s), v = κ^{-1/3} (clamped), times the hesitation dip
        let m = 4000;
        let pts: Vec<Vector3<f64>> = (0..=m).map(|i| shape(i as f64 / m as f64)).collect();
        let mut cum_t = vec![0.0; m + 1];
        for i in 1..=m {
            let (a, b, c) = (pts[i.saturating_sub(2)], pts[i - 1], pts[i]);
            let ds = (c - b).norm();
            let (d1, d2) = (b - a, c - b);
            let kappa = if d1.norm() > 0.0 && d2.norm() > 0.0 {
                (d1.normalize() - d2.normalize()).norm() / (0.5 * (d1.norm() + d2.norm()))
            } else {
                0.0
            };
            let v = kappa.clamp(2.0, 200.0).powf(-1.0 / 3.0);
            let u = i as f64 / m as f64;
            let dip = 1.0 - hes_depth * (-((u - hes_u) / hes_width).powi(2)).exp();
            cum_t[i] = cum_t[i - 1] + ds / (v * dip);
        }
        let total = cum_t[m];
        // normalised path-time of vertex i; open strokes add a minimum-jerk law below
        let time_of = |i: usize| -> f64 { cum_t[i] / total };
        let mut demo = Demo::new(Vec::with_capacity(SAMPLES), Vec::with_capacity(SAMPLES));
        let mut j = 0;
        for k in 0..SAMPLES {
            let tn = k as f64 / (SAMPLES - 1) as f64;
            // invert the time law: periodic → r = tn; open → r = minimum-jerk position of tn
            let r = if periodic {
                tn
            } else {
                tn.powi(3) * (10.0 - 15.0 * tn + 6.0 * tn * tn)
            };
            while j + 1 < m && time_of(j + 1) < r {
                j += 1;
            }
            let (ta, tb) = (time_of(j), time_of(j + 1));
            let w = if tb > ta {
                ((r - ta) / (tb - ta)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let p = pts[j] * (1.0 - w) + pts[j + 1] * w;
            let noise =
                Vector3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng)) * 0.0003;
            demo.t_s.push(tn * duration);
            demo.pos_m.push(p + noise);
        }
        demos.push(demo);
    }
    Ok(demos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_within_the_canonical_geometry() {
        for p in ALL_PATTERNS {
            let a = generate(p, 3, 7).unwrap();
            assert_eq!(a, generate(p, 3, 7).unwrap(), "{p:?} not reproducible");
            assert_ne!(a, generate(p, 3, 8).unwrap());
            for d in &a {
                assert_eq!(d.t_s.len(), SAMPLES);
                let (lo, hi) = match p {
                    Pattern::WipeLeft => {
                        (Vector3::new(0.25, -0.5, 0.0), Vector3::new(0.70, 0.0, 0.04))
                    }
                    Pattern::WipeRight => {
                        (Vector3::new(0.25, 0.0, 0.0), Vector3::new(0.70, 0.5, 0.04))
                    }
                    Pattern::WipeLegs => (
                        Vector3::new(0.28, -0.65, 0.17),
                        Vector3::new(0.52, 0.03, 0.28),
                    ),
                    Pattern::WipeHands => {
                        (Vector3::new(0.15, 0.17, 0.2), Vector3::new(0.67, 0.6, 0.57))
                    }
                    Pattern::WipeBack => (
                        Vector3::new(0.21, 0.31, 0.27),
                        Vector3::new(0.54, 0.61, 0.49),
                    ),
                    Pattern::Stir => (
                        Vector3::new(0.44, -0.36, 0.19),
                        Vector3::new(0.56, -0.24, 0.21),
                    ),
                };
                for q in &d.pos_m {
                    assert!(
                        (0..3).all(|i| q[i] >= lo[i] && q[i] <= hi[i]),
                        "{p:?}: {q:?} outside {lo:?}..{hi:?}"
                    );
                }
                // human-like: the speed varies along the motion
                let speeds: Vec<f64> = d
                    .pos_m
                    .windows(2)
                    .zip(d.t_s.windows(2))
                    .map(|(p, t)| (p[1] - p[0]).norm() / (t[1] - t[0]))
                    .collect();
                let (mn, mx) = speeds
                    .iter()
                    .fold((f64::INFINITY, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
                assert!(mx > 1.5 * mn, "{p:?}: speed too uniform ({mn}..{mx})");
            }
        }
        assert!(Pattern::from_name("nope").is_err());
    }
}
