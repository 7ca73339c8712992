//! Figures that compare two position sequences: dynamic-time-warping distance per aligned
//! pair (as the authors' notebooks measure with dtaidistance / fastdtw), time-aligned RMS, and
//! the bounded resampling both use; and, for full-pose sequences, the orientation RMS along
//! the position DTW alignment (how far apart two demonstrations hold the tool where their
//! paths correspond).
//!
//! DTW here is the sum of Euclidean distances along the optimal warping alignment of the two
//! sequences (the path minimising that sum, steps (1,0), (0,1), (1,1), both ends anchored),
//! divided by the alignment's length: metres per aligned pair. Cost is bounded: sequences
//! longer than [`DTW_MAX_SAMPLES`] are first resampled uniformly in index to that many
//! samples, so one distance takes at most `DTW_MAX_SAMPLES²` cell updates (4·10⁶) and
//! `O(DTW_MAX_SAMPLES)` memory (two rolling rows), whatever the input length.
//!
//! Owns these figures only; roll-outs are `motion`'s, learning is `learn`'s.

use nalgebra::Vector3;

use crate::Demo;
use crate::orientation::{angle_between, quat_from_wxyz};

/// Longest sequence a DTW distance is computed on (longer ones are resampled to this).
pub const DTW_MAX_SAMPLES: usize = 2000;

/// Indices of at most `max` samples spread uniformly over `0..n` (first and last kept).
pub fn subsample_indices(n: usize, max: usize) -> Vec<usize> {
    if n <= max || max < 2 {
        return (0..n).collect();
    }
    (0..max)
        .map(|k| ((k as f64) * (n - 1) as f64 / (max - 1) as f64).round() as usize)
        .collect()
}

/// DTW distance per aligned pair between `a` and `b` (m); 0 when either is empty.
pub fn dtw_per_pair_m(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    let ia = subsample_indices(a.len(), DTW_MAX_SAMPLES);
    let ib = subsample_indices(b.len(), DTW_MAX_SAMPLES);
    let (n, m) = (ia.len(), ib.len());
    if n == 0 || m == 0 {
        return 0.0;
    }
    // rows of (sum of distances, alignment length) of the best path into each cell
    let mut prev = vec![(f64::INFINITY, 0u32); m];
    let mut cur = vec![(f64::INFINITY, 0u32); m];
    for (i, &ai) in ia.iter().enumerate() {
        for (j, &bj) in ib.iter().enumerate() {
            let d = (a[ai] - b[bj]).norm();
            let best = if i == 0 && j == 0 {
                (0.0, 0)
            } else {
                let mut best = (f64::INFINITY, 0u32);
                let mut consider = |c: (f64, u32)| {
                    if c.0 < best.0 {
                        best = c;
                    }
                };
                if i > 0 {
                    consider(prev[j]);
                    if j > 0 {
                        consider(prev[j - 1]);
                    }
                }
                if j > 0 {
                    consider(cur[j - 1]);
                }
                best
            };
            cur[j] = (best.0 + d, best.1 + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    let (sum, len) = prev[m - 1];
    sum / len.max(1) as f64
}

/// RMS angle (degrees) between the orientations of `a` and `b` over the pairs of the
/// optimal position DTW alignment (the path [`dtw_per_pair_m`] measures: least sum of
/// position distances); `None` unless both carry a valid orientation for every sample.
/// Bounded like the DTW: at most [`DTW_MAX_SAMPLES`]² one-byte back-pointers (4 MB).
pub fn dtw_orientation_rms_deg(a: &Demo, b: &Demo) -> Option<f64> {
    let quats = |d: &Demo| -> Option<Vec<_>> {
        if d.quat_wxyz.len() != d.pos_m.len() || d.pos_m.is_empty() {
            return None;
        }
        d.quat_wxyz.iter().map(quat_from_wxyz).collect()
    };
    let (qa, qb) = (quats(a)?, quats(b)?);
    let ia = subsample_indices(a.pos_m.len(), DTW_MAX_SAMPLES);
    let ib = subsample_indices(b.pos_m.len(), DTW_MAX_SAMPLES);
    let (n, m) = (ia.len(), ib.len());
    // back-pointers: 1 from (i−1, j), 2 from (i−1, j−1), 3 from (i, j−1)
    let mut back = vec![0u8; n * m];
    let mut prev = vec![f64::INFINITY; m];
    let mut cur = vec![f64::INFINITY; m];
    for (i, &ai) in ia.iter().enumerate() {
        for (j, &bj) in ib.iter().enumerate() {
            let d = (a.pos_m[ai] - b.pos_m[bj]).norm();
            let (c, k) = if i == 0 && j == 0 {
                (0.0, 0)
            } else {
                let mut best = (f64::INFINITY, 0u8);
                for (c, k) in [
                    (if i > 0 { prev[j] } else { f64::INFINITY }, 1),
                    (
                        if i > 0 && j > 0 {
                            prev[j - 1]
                        } else {
                            f64::INFINITY
                        },
                        2,
                    ),
                    (if j > 0 { cur[j - 1] } else { f64::INFINITY }, 3),
                ] {
                    if c < best.0 {
                        best = (c, k);
                    }
                }
                best
            };
            cur[j] = c + d;
            back[i * m + j] = k;
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    let (mut i, mut j) = (n - 1, m - 1);
    let (mut sum2, mut pairs) = (0.0, 0usize);
    loop {
        sum2 += angle_between(&qa[ia[i]], &qb[ib[j]]).powi(2);
        pairs += 1;
        match back[i * m + j] {
            1 => i -= 1,
            2 => (i, j) = (i - 1, j - 1),
            3 => j -= 1,
            _ => break,
        }
    }
    Some((sum2 / pairs as f64).sqrt().to_degrees())
}

/// Position RMS between two equally long sequences (m); 0 when empty.
pub fn rms_m(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    let s: f64 = a.iter().zip(b).map(|(p, q)| (p - q).norm_squared()).sum();
    (s / n as f64).sqrt()
}

/// Mean DTW per aligned pair over all unordered pairs of `sets` (m); `None` with fewer
/// than two sequences.
pub fn mean_pairwise_dtw_m(sets: &[&[Vector3<f64>]]) -> Option<f64> {
    let mut sum = 0.0;
    let mut pairs = 0usize;
    for i in 0..sets.len() {
        for j in i + 1..sets.len() {
            sum += dtw_per_pair_m(sets[i], sets[j]);
            pairs += 1;
        }
    }
    (pairs > 0).then(|| sum / pairs as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, y: f64) -> Vec<Vector3<f64>> {
        (0..n)
            .map(|k| Vector3::new(k as f64 / (n - 1) as f64, y, 0.0))
            .collect()
    }

    /// Brute-force DTW over all monotone paths (small inputs), the oracle of the rolling rows.
    fn brute(a: &[Vector3<f64>], b: &[Vector3<f64>], i: usize, j: usize) -> Vec<(f64, u32)> {
        let d = (a[i] - b[j]).norm();
        if i == 0 && j == 0 {
            return vec![(d, 1)];
        }
        let mut out = Vec::new();
        let mut from = |ii: usize, jj: usize| {
            for (s, l) in brute(a, b, ii, jj) {
                out.push((s + d, l + 1));
            }
        };
        if i > 0 {
            from(i - 1, j);
        }
        if j > 0 {
            from(i, j - 1);
        }
        if i > 0 && j > 0 {
            from(i - 1, j - 1);
        }
        out
    }

    #[test]
    fn identical_sequences_are_zero_and_offsets_are_their_distance() {
        let a = line(50, 0.0);
        assert!(dtw_per_pair_m(&a, &a) < 1e-15);
        // same path, other sampling: DTW per pair stays the lateral offset or less
        let b = line(80, 0.003);
        let d = dtw_per_pair_m(&a, &b);
        assert!((0.003 - 1e-12..0.003 + 0.01).contains(&d), "{d}");
        assert!((rms_m(&a, &a)).abs() < 1e-15);
    }

    #[test]
    fn matches_brute_force_on_small_inputs() {
        let a: Vec<Vector3<f64>> = (0..6)
            .map(|k| Vector3::new((k as f64 * 0.7).sin(), k as f64 * 0.1, 0.0))
            .collect();
        let b: Vec<Vector3<f64>> = (0..5)
            .map(|k| Vector3::new((k as f64 * 0.9).cos(), 0.0, k as f64 * 0.2))
            .collect();
        let all = brute(&a, &b, a.len() - 1, b.len() - 1);
        let best = all
            .iter()
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .copied()
            .unwrap();
        let d = dtw_per_pair_m(&a, &b);
        assert!(
            (d - best.0 / best.1 as f64).abs() < 1e-12,
            "{d} vs {best:?}"
        );
    }

    #[test]
    fn orientation_along_the_alignment() {
        use nalgebra::UnitQuaternion;
        let demo = |n: usize, tilt_rad: f64| {
            let q = UnitQuaternion::from_euler_angles(tilt_rad, 0.0, 0.0);
            let t_s: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
            let mut d = Demo::new(t_s, line(n, 0.0));
            d.quat_wxyz = vec![[q.w, q.i, q.j, q.k]; n];
            d
        };
        let a = demo(40, 0.0);
        assert!(dtw_orientation_rms_deg(&a, &a).unwrap() < 1e-6);
        // another sampling of the same path, held 10° tilted: 10° at every aligned pair
        let b = demo(70, 10f64.to_radians());
        let d = dtw_orientation_rms_deg(&a, &b).unwrap();
        assert!((d - 10.0).abs() < 1e-6, "{d}");
        let no_orientation = Demo::new(a.t_s.clone(), a.pos_m.clone());
        assert_eq!(dtw_orientation_rms_deg(&a, &no_orientation), None);
    }

    #[test]
    fn long_inputs_are_resampled_not_squared() {
        let idx = subsample_indices(12_000, DTW_MAX_SAMPLES);
        assert_eq!(idx.len(), DTW_MAX_SAMPLES);
        assert_eq!((idx[0], *idx.last().unwrap()), (0, 11_999));
        let a = line(12_000, 0.0);
        let b = line(9_000, 0.001);
        let d = dtw_per_pair_m(&a, &b);
        assert!((0.001 - 1e-12..0.002).contains(&d), "{d}");
        assert_eq!(mean_pairwise_dtw_m(&[&a]), None);
    }
}
