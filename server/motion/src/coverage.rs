//! Coverage of a detected region (a stain's bounding box on the board): a boustrophedon
//! raster generated online over the box — straight passes along y, joined by half-circle
//! turns of diameter one stripe so the reference velocity stays continuous — parametrised by
//! arc length and tracked at a constant speed.
//!
//! The behaviour's truth (paper Definition 1) is measured, not assumed: a [`CoverMonitor`]
//! grid records which cells of the region the tool has passed over in contact, and the
//! coverage is true once the wiped fraction reaches [`CoverageParams::fraction`]. A raster
//! that ends short of it (the tool lagged, was pushed, or entered the raster mid-way) is
//! restarted over the bounding box of what is left.
//!
//! Owns raster generation, closest-point search on it and the wiping monitor; fixed
//! capacity, no allocation.

use nalgebra::Vector3;

/// Largest number of raster vertices.
pub const MAX_RASTER: usize = 512;
/// Vertices per half-circle turn.
const TURN_POINTS: usize = 8;

/// The box to cover, on a plane of constant height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverRegion {
    pub x_min_m: f64,
    pub x_max_m: f64,
    pub y_min_m: f64,
    pub y_max_m: f64,
    /// Height of the tool while wiping.
    pub z_m: f64,
}

impl CoverRegion {
    /// Nothing to cover (the caller has no region: the stain is gone).
    pub fn empty(z_m: f64) -> CoverRegion {
        CoverRegion {
            x_min_m: 0.0,
            x_max_m: 0.0,
            y_min_m: 0.0,
            y_max_m: 0.0,
            z_m,
        }
    }

    /// A region of zero area: covering it is done at once.
    pub fn is_empty(&self) -> bool {
        !(self.x_max_m > self.x_min_m && self.y_max_m > self.y_min_m)
    }

    pub fn is_finite(&self) -> bool {
        [
            self.x_min_m,
            self.x_max_m,
            self.y_min_m,
            self.y_max_m,
            self.z_m,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// Raster parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverageParams {
    /// Distance between passes (the eraser's width with overlap).
    pub stripe_m: f64,
    pub speed_mps: f64,
    /// The monitor counts a cell wiped when the tool passes within this radius of its centre.
    pub wipe_radius_m: f64,
    /// ... while within this height of the region's plane (in contact).
    pub contact_m: f64,
    /// Monitor cell size.
    pub cell_m: f64,
    /// Fraction of the cells that must be wiped for the coverage to be true, in (0, 1].
    pub fraction: f64,
}

impl Default for CoverageParams {
    fn default() -> Self {
        CoverageParams {
            stripe_m: 0.04,
            speed_mps: 0.1,
            wipe_radius_m: 0.02,
            contact_m: 0.01,
            cell_m: 0.01,
            fraction: 0.95,
        }
    }
}

/// Most monitor cells (a region with more gets coarser cells).
pub const MAX_CELLS: usize = 4096;

/// Which cells of a region the tool has wiped.
#[derive(Debug, Clone, Copy)]
pub struct CoverMonitor {
    region: CoverRegion,
    nx: usize,
    ny: usize,
    wiped: [bool; MAX_CELLS],
    n_wiped: usize,
}

impl Default for CoverMonitor {
    fn default() -> Self {
        CoverMonitor {
            region: CoverRegion::empty(0.0),
            nx: 0,
            ny: 0,
            wiped: [false; MAX_CELLS],
            n_wiped: 0,
        }
    }
}

impl CoverMonitor {
    /// Start over on `region` with cells of about `cell_m` (coarser if it has too many).
    pub fn reset(&mut self, region: &CoverRegion, cell_m: f64) {
        self.region = *region;
        self.n_wiped = 0;
        if region.is_empty() {
            (self.nx, self.ny) = (0, 0);
            return;
        }
        let (w, h) = (
            region.x_max_m - region.x_min_m,
            region.y_max_m - region.y_min_m,
        );
        let mut c = cell_m.max(1e-3);
        let count = |c: f64| {
            (
                ((w / c).ceil() as usize).max(1),
                ((h / c).ceil() as usize).max(1),
            )
        };
        let (mut nx, mut ny) = count(c);
        while nx * ny > MAX_CELLS {
            c *= 1.25;
            (nx, ny) = count(c);
        }
        (self.nx, self.ny) = (nx, ny);
        self.wiped[..nx * ny].fill(false);
    }

    fn cell_size(&self) -> (f64, f64) {
        let r = &self.region;
        (
            (r.x_max_m - r.x_min_m) / self.nx.max(1) as f64,
            (r.y_max_m - r.y_min_m) / self.ny.max(1) as f64,
        )
    }

    /// The tool at `x`: cells within `radius_m` are wiped if it is within `contact_m` of the
    /// region's plane.
    pub fn wipe(&mut self, x: &Vector3<f64>, radius_m: f64, contact_m: f64) {
        let r = self.region;
        if self.nx == 0 || (x.z - r.z_m).abs() > contact_m {
            return;
        }
        let (cw, ch) = self.cell_size();
        let range = |lo: f64, c: f64, v: f64, n: usize| {
            let a = ((v - radius_m - lo) / c).floor().max(0.0) as usize;
            let b = (((v + radius_m - lo) / c).ceil().max(0.0) as usize).min(n);
            (a, b)
        };
        let (i0, i1) = range(r.x_min_m, cw, x.x, self.nx);
        let (j0, j1) = range(r.y_min_m, ch, x.y, self.ny);
        for i in i0..i1 {
            let cx = r.x_min_m + (i as f64 + 0.5) * cw;
            for j in j0..j1 {
                let cy = r.y_min_m + (j as f64 + 0.5) * ch;
                let k = i * self.ny + j;
                if !self.wiped[k] && (cx - x.x).powi(2) + (cy - x.y).powi(2) <= radius_m * radius_m
                {
                    self.wiped[k] = true;
                    self.n_wiped += 1;
                }
            }
        }
    }

    /// Wiped fraction (1 for an empty region).
    pub fn fraction(&self) -> f64 {
        let n = self.nx * self.ny;
        if n == 0 {
            1.0
        } else {
            self.n_wiped as f64 / n as f64
        }
    }

    /// Bounding box of the cells not yet wiped (None when all are).
    pub fn remaining(&self) -> Option<CoverRegion> {
        let (cw, ch) = self.cell_size();
        let (mut lo, mut hi) = ([usize::MAX; 2], [0usize; 2]);
        for i in 0..self.nx {
            for j in 0..self.ny {
                if !self.wiped[i * self.ny + j] {
                    lo = [lo[0].min(i), lo[1].min(j)];
                    hi = [hi[0].max(i + 1), hi[1].max(j + 1)];
                }
            }
        }
        (lo[0] != usize::MAX).then(|| CoverRegion {
            x_min_m: self.region.x_min_m + lo[0] as f64 * cw,
            x_max_m: self.region.x_min_m + hi[0] as f64 * cw,
            y_min_m: self.region.y_min_m + lo[1] as f64 * ch,
            y_max_m: self.region.y_min_m + hi[1] as f64 * ch,
            z_m: self.region.z_m,
        })
    }
}

/// A raster polyline with cumulative arc length.
#[derive(Debug, Clone, Copy)]
pub struct Raster {
    points: [Vector3<f64>; MAX_RASTER],
    arc_m: [f64; MAX_RASTER],
    len: usize,
}

impl Default for Raster {
    fn default() -> Self {
        Raster {
            points: [Vector3::zeros(); MAX_RASTER],
            arc_m: [0.0; MAX_RASTER],
            len: 0,
        }
    }
}

impl Raster {
    /// Regenerates the raster over a region (the box is enlarged to at least one stripe).
    /// Passes run along y at x = x_min, x_min + d, ... ≤ x_max (the last pass at x_max).
    pub fn generate(&mut self, region: &CoverRegion, params: &CoverageParams) {
        self.len = 0;
        let d = params.stripe_m.max(1e-3);
        let (x0, x1) = (
            region.x_min_m.min(region.x_max_m),
            region.x_min_m.max(region.x_max_m),
        );
        let (y0, y1) = (
            region.y_min_m.min(region.y_max_m),
            region.y_min_m.max(region.y_max_m),
        );
        let passes =
            (((x1 - x0) / d).ceil() as usize + 1).clamp(1, (MAX_RASTER - 2) / (TURN_POINTS + 2));
        let step = if passes > 1 {
            (x1 - x0) / (passes - 1) as f64
        } else {
            0.0
        };
        let r = 0.5 * step;
        // Passes shortened by the turn radius at each end so turns stay inside the box.
        let (ya, yb) = if y1 - y0 > 2.0 * r {
            (y0 + r, y1 - r)
        } else {
            (y0, y1)
        };
        for k in 0..passes {
            let x = x0 + step * k as f64;
            let up = k % 2 == 0;
            let (from, to) = if up { (ya, yb) } else { (yb, ya) };
            self.push(Vector3::new(x, from, region.z_m));
            self.push(Vector3::new(x, to, region.z_m));
            if k + 1 < passes {
                // half circle from (x, to) to (x + step, to), bulging beyond `to`
                let cx = x + r;
                for i in 1..TURN_POINTS {
                    let a = std::f64::consts::PI * (1.0 - i as f64 / TURN_POINTS as f64);
                    let dy = r * a.sin() * if up { 1.0 } else { -1.0 };
                    self.push(Vector3::new(cx + r * a.cos(), to + dy, region.z_m));
                }
            }
        }
    }

    fn push(&mut self, p: Vector3<f64>) {
        if self.len == MAX_RASTER {
            return;
        }
        if self.len > 0 && (p - self.points[self.len - 1]).norm() < 1e-9 {
            return;
        }
        self.arc_m[self.len] = if self.len == 0 {
            0.0
        } else {
            self.arc_m[self.len - 1] + (p - self.points[self.len - 1]).norm()
        };
        self.points[self.len] = p;
        self.len += 1;
    }

    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points[..self.len]
    }

    pub fn length_m(&self) -> f64 {
        if self.len == 0 {
            0.0
        } else {
            self.arc_m[self.len - 1]
        }
    }

    /// Point and unit tangent at arc length s (clamped).
    pub fn at(&self, s: f64) -> (Vector3<f64>, Vector3<f64>) {
        if self.len < 2 {
            return (
                self.points.first().copied().unwrap_or_default(),
                Vector3::zeros(),
            );
        }
        let s = s.clamp(0.0, self.length_m());
        let i = self.segment_of(s);
        let seg = self.points[i + 1] - self.points[i];
        let l = (self.arc_m[i + 1] - self.arc_m[i]).max(1e-12);
        (self.points[i] + seg * ((s - self.arc_m[i]) / l), seg / l)
    }

    fn segment_of(&self, s: f64) -> usize {
        // binary search on the cumulative arc length
        let arc = &self.arc_m[..self.len];
        match arc.binary_search_by(|a| a.total_cmp(&s)) {
            Ok(i) => i.min(self.len - 2),
            Err(i) => i.saturating_sub(1).min(self.len - 2),
        }
    }

    /// Arc length of the closest point to x among arc lengths in `[from, from + ahead]`
    /// (never backwards).
    pub fn project_ahead(&self, x: &Vector3<f64>, from: f64, ahead: f64) -> f64 {
        if self.len < 2 {
            return 0.0;
        }
        let from = from.clamp(0.0, self.length_m());
        let end = (from + ahead).min(self.length_m());
        let mut i = self.segment_of(from);
        let mut best = (f64::INFINITY, from);
        while i + 1 < self.len && self.arc_m[i] <= end {
            let (a, b) = (self.points[i], self.points[i + 1]);
            let seg = b - a;
            let l2 = seg.norm_squared().max(1e-18);
            let t = ((x - a).dot(&seg) / l2).clamp(0.0, 1.0);
            let s = (self.arc_m[i] + t * (self.arc_m[i + 1] - self.arc_m[i])).clamp(from, end);
            let (p, _) = self.at(s);
            let d2 = (p - x).norm_squared();
            if d2 < best.0 {
                best = (d2, s);
            }
            i += 1;
        }
        best.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raster_covers_the_box_with_continuous_direction() {
        let region = CoverRegion {
            x_min_m: 0.4,
            x_max_m: 0.55,
            y_min_m: -0.3,
            y_max_m: -0.1,
            z_m: 0.02,
        };
        let mut r = Raster::default();
        r.generate(&region, &CoverageParams::default());
        // every point of the box is within half a stripe (plus margin) of the raster
        for i in 0..=10 {
            for j in 0..=10 {
                let p = Vector3::new(0.4 + 0.015 * i as f64, -0.3 + 0.02 * j as f64, 0.02);
                let d = r
                    .points()
                    .windows(2)
                    .map(|w| {
                        let s = w[1] - w[0];
                        let t = ((p - w[0]).dot(&s) / s.norm_squared()).clamp(0.0, 1.0);
                        (w[0] + s * t - p).norm()
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    d <= 0.5 * 0.0375 + 0.021,
                    "({i},{j}) is {d} from the raster"
                );
            }
        }
        // all vertices inside the box, consecutive tangents turn by < 30°
        for p in r.points() {
            assert!(
                p.x >= 0.4 - 1e-9 && p.x <= 0.55 + 1e-9 && p.y >= -0.3 - 1e-9 && p.y <= -0.1 + 1e-9
            );
        }
        let mut s = 0.0;
        let mut prev = r.at(0.0).1;
        while s < r.length_m() {
            let t = r.at(s).1;
            assert!(prev.dot(&t) > 0.86, "tangent jump at s = {s}");
            prev = t;
            s += 0.002;
        }
    }

    /// The monitor counts only cells passed over in contact, and what is left is the box of
    /// the unwiped cells.
    #[test]
    fn monitor_counts_contact_wipes_and_reports_the_rest() {
        let region = CoverRegion {
            x_min_m: 0.0,
            x_max_m: 0.1,
            y_min_m: 0.0,
            y_max_m: 0.1,
            z_m: 0.02,
        };
        let mut m = CoverMonitor::default();
        m.reset(&region, 0.01);
        m.wipe(&Vector3::new(0.05, 0.05, 0.05), 0.02, 0.01);
        assert_eq!(m.fraction(), 0.0, "above the contact height");
        // A pass along y at x = 0.02 wipes the columns x ∈ [0, 0.04].
        for k in 0..=100 {
            m.wipe(&Vector3::new(0.02, 0.001 * k as f64, 0.025), 0.02, 0.01);
        }
        assert!((m.fraction() - 0.4).abs() < 1e-12, "{}", m.fraction());
        let rest = m.remaining().unwrap();
        assert!((rest.x_min_m - 0.04).abs() < 1e-12 && (rest.x_max_m - 0.1).abs() < 1e-12);
        assert!(rest.y_min_m.abs() < 1e-12 && (rest.y_max_m - 0.1).abs() < 1e-12);
        let mut e = CoverMonitor::default();
        e.reset(&CoverRegion::empty(0.0), 0.01);
        assert_eq!(e.fraction(), 1.0);
        assert!(e.remaining().is_none());
    }

    #[test]
    fn projection_never_goes_back() {
        let region = CoverRegion {
            x_min_m: 0.0,
            x_max_m: 0.2,
            y_min_m: 0.0,
            y_max_m: 0.2,
            z_m: 0.0,
        };
        let mut r = Raster::default();
        r.generate(&region, &CoverageParams::default());
        let s = r.project_ahead(&Vector3::new(0.0, 0.0, 0.0), 0.3, 0.5);
        assert!(s >= 0.3);
    }
}
