//! A learned nominal motion: the reference x*(τ), its timing, and the autonomous DS f̂ built
//! around it.
//!
//! The field follows the phase-based construction of orbitally stable DS for periodic and
//! discrete motions (limit-cycle / "moving target" DS: Khadivar et al., "Learning dynamical
//! systems with bifurcations", RAS 2021; Kronander & Billard's locally modulated DS, and the
//! phase-projection of Ijspeert et al.'s rhythmic DMPs, Neural Comp. 2013):
//!
//! `f̂(x) = ṡ(φ) · x*'(φ) + K (x*(φ) − x)`, with `φ = φ(x)` the phase of the closest point of
//! the reference (found by a local search around the previous phase, so the field is
//! well-defined on the tube around self-crossing loops) and `ṡ = 1/T` the phase rate.
//! On the reference the field reproduces the demonstrated velocity; off it, the normal error
//! decays at rate K (the reference is an orbitally contracting cycle / a converging stroke).
//!
//! The phase is the runtime's tracker state ([`LearnedMotion::start_phase`], then
//! [`LearnedMotion::track`] every tick), so f is one autonomous field of the position (with
//! the tracker's memory of where along a self-crossing loop it is); the motion planner and the
//! learner's roll-outs ([`LearnedMotion::rollout`]) run the very same code.
//!
//! Owns evaluation, phase projection and roll-outs; never fits (see `learn`) nor solves QPs.

use nalgebra::{UnitQuaternion, Vector3};
use rtlplan_budget::{Budget, Exhausted};
use serde::{Deserialize, Serialize};

use crate::curve::{Curve, CurvePoint};
use crate::orientation::OrientationPath;

/// Periodic loop or open stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionKind {
    Periodic,
    Open,
}

/// Samples of the reference used for the phase search.
pub const TABLE_LEN: usize = 2048;

/// Table segments per bounding sphere of the phase search (divides [`TABLE_LEN`]).
const BLOCK_LEN: usize = 16;

/// Fraction of the phase over which an open stroke's phase rate tapers to zero (so the field
/// stays continuous at the end point, which becomes an attractor).
pub const OPEN_END_TAPER: f64 = 0.01;

/// The runtime's default closest-point search window ahead of the tracked phase, in time at
/// the nominal rate (`PlannerParams::search_ahead_s`); the learner's roll-outs use it too.
pub const DEFAULT_SEARCH_AHEAD_S: f64 = 0.5;

/// Saturation of the field's contraction term.
pub const MAX_CONTRACTION_MPS: f64 = 0.25;

/// One learned motion (immutable, shared by every planner that uses it).
#[derive(Debug, Clone)]
pub struct LearnedMotion {
    pub name: String,
    pub kind: MotionKind,
    pub curve: Curve,
    /// Duration of one loop (periodic) or of the stroke (open).
    pub period_s: f64,
    /// Orbital contraction gain K of the field.
    pub gain_per_s: f64,
    /// The tool orientation along the phase, when learned from full-pose demonstrations.
    pub orientation: Option<OrientationPath>,
    table: Vec<Vector3<f64>>,
    /// A sphere (centre, radius) around the segments of each [`BLOCK_LEN`] table samples, so
    /// [`Self::project`] skips blocks that cannot hold a closer point.
    blocks: Vec<(Vector3<f64>, f64)>,
}

/// The field and its reference at one phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSample {
    /// f̂(x) in m/s.
    pub velocity_mps: Vector3<f64>,
    /// x*(φ).
    pub reference_m: Vector3<f64>,
    /// ẋ*(φ) = ṡ x*'(φ) in m/s (the reference velocity).
    pub reference_velocity_mps: Vector3<f64>,
}

impl LearnedMotion {
    pub fn new(
        name: String,
        kind: MotionKind,
        curve: Curve,
        period_s: f64,
        gain_per_s: f64,
    ) -> Self {
        let mut motion = LearnedMotion {
            name,
            kind,
            curve,
            period_s,
            gain_per_s,
            orientation: None,
            table: Vec::new(),
            blocks: Vec::new(),
        };
        motion.table = (0..TABLE_LEN)
            .map(|i| motion.curve.eval(motion.table_tau(i)).pos_m)
            .collect();
        motion.blocks = (0..TABLE_LEN / BLOCK_LEN)
            .map(|k| motion.block_sphere(k))
            .collect();
        motion
    }

    /// The bounding sphere of block `k`: every point of its segments (table samples
    /// `k·B ..= (k+1)·B`, wrapped for loops, clamped for strokes) lies inside it. The radius
    /// carries 1 nm of slack, far above the rounding of the distances it is compared with.
    fn block_sphere(&self, k: usize) -> (Vector3<f64>, f64) {
        let point = |i: usize| match self.kind {
            MotionKind::Periodic => self.table[i % TABLE_LEN],
            MotionKind::Open => self.table[i.min(TABLE_LEN - 1)],
        };
        let points = (k * BLOCK_LEN..=(k + 1) * BLOCK_LEN).map(point);
        let (lo, hi) = points.clone().fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), p| (lo.inf(&p), hi.sup(&p)),
        );
        let centre = (lo + hi) * 0.5;
        let radius = points.map(|p| (p - centre).norm()).fold(0.0, f64::max);
        (centre, radius + 1e-9)
    }

    /// The same motion commanding the orientation path `orientation`.
    pub fn with_orientation(mut self, orientation: Option<OrientationPath>) -> Self {
        self.orientation = orientation;
        self
    }

    /// The learned tool orientation at phase τ (`None` if none was learned). No allocation.
    pub fn orientation_at(&self, tau: f64) -> Option<UnitQuaternion<f64>> {
        self.orientation.as_ref().map(|o| o.at(tau))
    }

    fn table_tau(&self, i: usize) -> f64 {
        match self.kind {
            MotionKind::Periodic => i as f64 / TABLE_LEN as f64,
            MotionKind::Open => i as f64 / (TABLE_LEN - 1) as f64,
        }
    }

    /// Phase step between table samples.
    pub fn table_step(&self) -> f64 {
        match self.kind {
            MotionKind::Periodic => 1.0 / TABLE_LEN as f64,
            MotionKind::Open => 1.0 / (TABLE_LEN - 1) as f64,
        }
    }

    /// Reference point and derivatives at phase τ.
    pub fn reference(&self, tau: f64) -> CurvePoint {
        self.curve.eval(tau)
    }

    /// Phase rate ṡ(φ) (1/s) at the nominal timing scaled by `rate_scale`.
    pub fn phase_rate(&self, tau: f64, rate_scale: f64) -> f64 {
        let base = rate_scale / self.period_s;
        match self.kind {
            MotionKind::Periodic => base,
            MotionKind::Open => {
                let r = ((1.0 - tau) / OPEN_END_TAPER).clamp(0.0, 1.0);
                base * r * r * (3.0 - 2.0 * r)
            }
        }
    }

    /// The contraction term K (x*(φ) − x), saturated at [`MAX_CONTRACTION_MPS`] so the field
    /// stays bounded far from the demonstrations (unchanged within 2.5 cm at K = 10/s).
    pub fn contraction(&self, towards: &Vector3<f64>) -> Vector3<f64> {
        let v = towards * self.gain_per_s;
        let n = v.norm();
        if n > MAX_CONTRACTION_MPS {
            v * (MAX_CONTRACTION_MPS / n)
        } else {
            v
        }
    }

    /// Normalises a phase: wrapped into [0, 1) for loops, clamped to [0, 1] for strokes.
    pub fn wrap(&self, tau: f64) -> f64 {
        match self.kind {
            MotionKind::Periodic => tau.rem_euclid(1.0),
            MotionKind::Open => tau.clamp(0.0, 1.0),
        }
    }

    /// The point the field contracts to at phase φ and its velocity ẋ*(φ) = ṡ x*'(φ): the
    /// reference, except over an open stroke's end taper (φ ≥ 1 − [`OPEN_END_TAPER`]),
    /// where it is the goal x*(1) itself, so the goal is an attractor whatever the fitted
    /// curve does over its last samples (the phase search only moves forward: once in the
    /// taper, the field is K(x*(1) − x) plus a feed-forward that vanishes at φ = 1).
    pub fn target(&self, phase: f64) -> (Vector3<f64>, Vector3<f64>) {
        let p = self.curve.eval_point_tangent(phase);
        let xdot_ref = p.d1 * self.phase_rate(phase, 1.0);
        let pos = if self.kind == MotionKind::Open && phase >= 1.0 - OPEN_END_TAPER {
            self.curve.eval_point_tangent(1.0).pos_m
        } else {
            p.pos_m
        };
        (pos, xdot_ref)
    }

    /// The field f at x given its phase φ (see [`Self::track`]).
    pub fn field(&self, x: &Vector3<f64>, phase: f64) -> FieldSample {
        let (target, xdot_ref) = self.target(phase);
        FieldSample {
            velocity_mps: xdot_ref + self.contraction(&(target - x)),
            reference_m: target,
            reference_velocity_mps: xdot_ref,
        }
    }

    /// Phase of the point of the reference closest to x among phases in
    /// `[from − back, from + ahead]` (wrapped for loops, clamped for strokes). Scans the
    /// table's segments and projects onto the best one. No allocation.
    pub fn project(&self, x: &Vector3<f64>, from: f64, back: f64, ahead: f64) -> f64 {
        let step = self.table_step();
        let i0 = (from / step).round() as i64;
        let lo = i0 - (back / step).ceil() as i64;
        let hi = i0 + (ahead / step).ceil() as i64;
        let n = TABLE_LEN as i64;
        let block = BLOCK_LEN as i64;
        let mut best = (f64::INFINITY, from);
        let mut i = lo;
        while i <= hi {
            // At a block's first segment, skip the block when its bounding sphere is farther
            // than the best so far. Blocks are visited in window order and a skipped block
            // holds no point as close, so this picks what scanning every segment would (the
            // first segment of least distance), at a fraction of the cost.
            if i.rem_euclid(block) == 0 {
                let (c, r) = self.blocks[(i.rem_euclid(n) / block) as usize];
                let gap = (x - c).norm() - r;
                if gap > 0.0 && gap * gap > best.0 {
                    i += block;
                    continue;
                }
            }
            let j = i;
            i += 1;
            let (a, b) = match self.kind {
                MotionKind::Periodic => (j.rem_euclid(n), (j + 1).rem_euclid(n)),
                MotionKind::Open => {
                    if j < 0 || j + 1 >= n {
                        continue;
                    }
                    (j, j + 1)
                }
            };
            let (pa, pb) = (self.table[a as usize], self.table[b as usize]);
            let seg = pb - pa;
            let len2 = seg.norm_squared();
            let mut s = if len2 > 0.0 {
                (x - pa).dot(&seg) / len2
            } else {
                0.0
            };
            s = s.clamp(0.0, 1.0);
            let d2 = (pa + seg * s - x).norm_squared();
            if d2 < best.0 {
                best = (d2, (j as f64 + s) * step);
            }
        }
        self.refine(best.1, x, from, back, ahead)
    }

    /// The chord phase `chord_u` refined on the smooth curve (Newton on
    /// (x*(u) − x)·x*'(u) = 0, steps of at most one table segment) and kept inside the window:
    /// the chord projection alone is off by the chord-arc gap, and the forward-only window
    /// would turn that jitter into a systematic phase lead.
    fn refine(&self, chord_u: f64, x: &Vector3<f64>, from: f64, back: f64, ahead: f64) -> f64 {
        let step = self.table_step();
        let mut u = chord_u;
        for _ in 0..2 {
            let p = self.curve.eval(u);
            let e = p.pos_m - x;
            let g = e.dot(&p.d1);
            let dg = p.d1.norm_squared() + e.dot(&p.d2);
            if dg > 0.0 {
                u -= (g / dg).clamp(-step, step);
            }
        }
        let (lo_u, hi_u) = (from - back, from + ahead);
        let u = match self.kind {
            MotionKind::Periodic => u.clamp(lo_u, hi_u),
            MotionKind::Open => u.clamp(lo_u.max(0.0), hi_u.min(1.0)),
        };
        self.wrap(u)
    }

    /// Global closest-point phase (whole reference).
    pub fn project_global(&self, x: &Vector3<f64>) -> f64 {
        match self.kind {
            MotionKind::Periodic => self.project(x, 0.5, 0.5, 0.5),
            MotionKind::Open => self.project(x, 0.0, 0.0, 1.0),
        }
    }

    /// The runtime's phase tracker, first tick: the phase of the closest point of the whole
    /// reference. Every user of the field (the motion planner at 1 kHz, the learner's
    /// roll-outs) starts a tracker with this and advances it with [`Self::advance_phase`].
    pub fn start_phase(&self, x: &Vector3<f64>) -> f64 {
        self.project_global(x)
    }

    /// The runtime's phase tracker, later ticks: the nearest point ahead of the previous
    /// phase (prior work's Algorithm 1), searched over `search_ahead_s` at the nominal rate,
    /// so the phase never jumps backwards except the periodic wrap. No allocation.
    pub fn advance_phase(&self, x: &Vector3<f64>, phase: f64, search_ahead_s: f64) -> f64 {
        let ahead = (search_ahead_s / self.period_s).max(4.0 * self.table_step());
        self.project(x, phase, 0.0, ahead)
    }

    /// One tick of the autonomous field f(x) as the runtime evaluates it: advances the phase
    /// tracker `phase` to x and returns the field there. No allocation.
    pub fn track(&self, x: &Vector3<f64>, phase: &mut f64, search_ahead_s: f64) -> FieldSample {
        *phase = self.advance_phase(x, *phase, search_ahead_s);
        self.field(x, *phase)
    }

    /// Rolls the autonomous field out from `x0` (explicit Euler at the runtime's
    /// [`ROLLOUT_TICK_S`], the phase from the same tracker the motion planner runs: started
    /// with [`Self::start_phase`], advanced by [`Self::track`]) and returns x and the tracked
    /// phase at each of `times_s` (relative to the first). No clock, no rate and no phase is
    /// handed in: the state alone drives the field.
    pub fn rollout(
        &self,
        x0: Vector3<f64>,
        times_s: &[f64],
        search_ahead_s: f64,
    ) -> Vec<(Vector3<f64>, f64)> {
        self.rollout_within(x0, times_s, search_ahead_s, &Budget::unlimited())
            .expect("an unlimited budget never runs out")
    }

    /// [`Self::rollout`] that stops when `budget` runs out (read every 1 024 ticks, about
    /// a second of simulated motion): a long demonstration's roll-out is O(duration).
    pub fn rollout_within(
        &self,
        x0: Vector3<f64>,
        times_s: &[f64],
        search_ahead_s: f64,
        budget: &Budget,
    ) -> Result<Vec<(Vector3<f64>, f64)>, Exhausted> {
        let mut out = Vec::with_capacity(times_s.len());
        let mut x = x0;
        let mut phase = self.start_phase(&x);
        let t_first = times_s.first().copied().unwrap_or(0.0);
        let mut t = 0.0;
        let mut k: u64 = 0;
        for &ts in times_s {
            let target = ts - t_first;
            while t < target - 1e-9 {
                let f = self.track(&x, &mut phase, search_ahead_s);
                x += f.velocity_mps * ROLLOUT_TICK_S;
                k += 1;
                if k.is_multiple_of(1024) {
                    budget.check()?;
                }
                t = k as f64 * ROLLOUT_TICK_S;
            }
            out.push((x, phase));
        }
        Ok(out)
    }
}

/// Integration step of [`LearnedMotion::rollout`]: the runtime's 1 kHz tick.
pub const ROLLOUT_TICK_S: f64 = 1e-3;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::Basis;
    use rand::{RngExt, SeedableRng};

    /// The segment scan of [`LearnedMotion::project`] without the bounding spheres: every
    /// segment of the window, in order.
    fn scan_every_segment(
        m: &LearnedMotion,
        x: &Vector3<f64>,
        from: f64,
        back: f64,
        ahead: f64,
    ) -> (f64, f64) {
        let step = m.table_step();
        let i0 = (from / step).round() as i64;
        let (lo, hi) = (
            i0 - (back / step).ceil() as i64,
            i0 + (ahead / step).ceil() as i64,
        );
        let n = TABLE_LEN as i64;
        let mut best = (f64::INFINITY, from);
        for i in lo..=hi {
            let (a, b) = match m.kind {
                MotionKind::Periodic => (i.rem_euclid(n), (i + 1).rem_euclid(n)),
                MotionKind::Open if i < 0 || i + 1 >= n => continue,
                MotionKind::Open => (i, i + 1),
            };
            let (pa, pb) = (m.table[a as usize], m.table[b as usize]);
            let seg = pb - pa;
            let len2 = seg.norm_squared();
            let s = if len2 > 0.0 {
                (x - pa).dot(&seg) / len2
            } else {
                0.0
            }
            .clamp(0.0, 1.0);
            let d2 = (pa + seg * s - x).norm_squared();
            if d2 < best.0 {
                best = (d2, (i as f64 + s) * step);
            }
        }
        best
    }

    /// A self-crossing loop (a figure eight with a third harmonic) and a curved stroke.
    fn motions() -> [LearnedMotion; 2] {
        let eight = Curve {
            basis: Basis::Fourier,
            coefficients: vec![
                [0.5, 0.0, 0.3],
                [0.0, 0.1, 0.0],
                [0.15, 0.0, 0.02],
                [0.0, 0.0, 0.0],
                [0.0, 0.08, 0.0],
                [0.01, 0.0, 0.0],
                [0.0, 0.02, 0.01],
            ],
        };
        let stroke = Curve {
            basis: Basis::Chebyshev,
            coefficients: vec![
                [0.4, 0.1, 0.3],
                [0.2, 0.05, 0.0],
                [0.0, 0.1, 0.02],
                [0.03, 0.0, 0.0],
            ],
        };
        [
            LearnedMotion::new("eight".into(), MotionKind::Periodic, eight, 4.0, 10.0),
            LearnedMotion::new("stroke".into(), MotionKind::Open, stroke, 3.0, 10.0),
        ]
    }

    /// The bounding spheres change nothing: for points near and far from the reference, on
    /// and across the loop's crossing, and every kind of window (the tracker's forward one,
    /// the global one, windows past a stroke's ends), `project` returns bit for bit what
    /// scanning every segment returns.
    #[test]
    fn bounded_scan_equals_scanning_every_segment() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(16);
        for m in motions() {
            for _ in 0..4000 {
                let tau = rng.random::<f64>();
                let off = [0.0, 1e-4, 0.01, 0.1, 1.0][rng.random_range(0..5)];
                let dir = Vector3::new(
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() - 0.5,
                );
                let x = m.reference(tau).pos_m + dir * (2.0 * off);
                let (from, back, ahead) = match rng.random_range(0..4) {
                    0 => (tau, 0.0, 0.125),
                    1 => (0.5, 0.5, 0.5),
                    // Loops: any phase (wrapped); strokes: phases within [0, 1].
                    2 => (
                        match m.kind {
                            MotionKind::Periodic => rng.random::<f64>() * 1.4 - 0.2,
                            MotionKind::Open => rng.random::<f64>(),
                        },
                        0.1 * rng.random::<f64>(),
                        0.6 * rng.random::<f64>(),
                    ),
                    _ => (tau, 0.0, 4.0 * m.table_step()),
                };
                let (_, chord_u) = scan_every_segment(&m, &x, from, back, ahead);
                let want = m.refine(chord_u, &x, from, back, ahead);
                let got = m.project(&x, from, back, ahead);
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "{} x {x:?} window ({from}, {back}, {ahead})",
                    m.name
                );
            }
            // Every sample lies in its blocks' spheres.
            for (k, (c, r)) in m.blocks.iter().enumerate() {
                for i in k * BLOCK_LEN..(k + 1) * BLOCK_LEN {
                    assert!(
                        (m.table[i] - c).norm() <= *r,
                        "{} block {k} sample {i}",
                        m.name
                    );
                }
            }
        }
    }
}
