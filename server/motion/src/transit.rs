//! Transit paths for reaches: a reach whose straight line would sweep the tool through the
//! scene's obstacles goes over them instead (lift, traverse, descend).
//!
//! Why: the reach's nominal and its STL barrier (paper §V) both pull straight at the target.
//! On the shipped mannequin a reach from the hands or the back to the water bowl runs under
//! the `back_upper` capsule: the hand link hooks beneath it, shoulder joint 2 reaches its stop
//! and the arm presses ~50 N against the solid until the deadline passes (soak seeds 27, 160,
//! 253, … at 79fed7d: every missed mannequin reach stalled at (0.37, 0.47, 0.21)). The
//! planner cannot see the arm, but it can keep the tool column (the tool and the links on the
//! tool axis, a [`Clearance`] the host provides) clear of the obstacles along the path.
//!
//! The search is once per reach start, allocation-free and bounded: the straight line first;
//! otherwise candidate paths `x0 → x0 + (dx, dy, 0) → (x0.xy + (dx, dy), z) → (x*.xy, z) → x*`
//! (slide out sideways, lift, traverse, descend; no slide for a zero offset) over a few lift
//! heights z and offsets, tried shortest first; the first whose legs keep the column at least
//! [`TransitParams::margin_m`] from the obstacles is taken. The margin covers the arm's lag
//! behind the reference (at 79fed7d the stalled reaches left a straight line that kept 1 cm
//! and sank 3.5 cm below it). An endpoint already closer (a reach that starts where a wipe
//! ended, under the back; a target just above the bowl) relaxes the bound near it only: the
//! column may come 5 mm closer than it is there, and the bound rises by
//! [`TransitParams::clear_rate`] per metre away from it. No free candidate: the straight
//! line (the reach behaves as before).
//!
//! Owns the path search; the barrier along the path is [`crate::stl`]'s.

use nalgebra::Vector3;

/// Most via points a transit has.
pub const MAX_VIA: usize = 3;

/// How far the robot's tool column is from the scene's obstacles (the host's geometry: the
/// motion planner knows neither the robot nor the solids).
pub trait Clearance: std::fmt::Debug + Sync {
    /// Smallest distance (m; < 0 = penetrating) between the obstacles and the tool column with
    /// the TCP at `tcp_m` and the tool pointing down.
    fn clearance_m(&self, tcp_m: &Vector3<f64>) -> f64;
}

/// Via points between the start and the target (none: straight).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Transit {
    pub via: [Vector3<f64>; MAX_VIA],
    pub n: u8,
}

impl Transit {
    pub fn via(&self) -> &[Vector3<f64>] {
        &self.via[..usize::from(self.n)]
    }

    /// Length of `x0 → via… → target` (m).
    pub fn length_m(&self, x0: &Vector3<f64>, target: &Vector3<f64>) -> f64 {
        let mut len = 0.0;
        let mut at = *x0;
        for w in self.via() {
            len += (w - at).norm();
            at = *w;
        }
        len + (target - at).norm()
    }

    /// The via points from the `k`-th on.
    pub fn from_leg(&self, k: usize) -> Transit {
        let k = k.min(usize::from(self.n));
        let mut t = Transit::default();
        for (slot, w) in t.via.iter_mut().zip(&self.via[k..usize::from(self.n)]) {
            *slot = *w;
        }
        t.n = self.n - k as u8;
        t
    }
}

/// Parameters of the transit search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransitParams {
    /// Clearance the tool column keeps from the obstacles along a transit (m).
    pub margin_m: f64,
    /// Sampling step along a leg (m).
    pub step_m: f64,
    /// Lift heights: `max(x0.z, x*.z) + k · lift_step_m`, k = 1 ..= `lift_levels`.
    pub lift_step_m: f64,
    pub lift_levels: u8,
    /// Horizontal offsets of the first via point from above the start (m; each of x and y
    /// takes 0, ±offset_m, ±2·offset_m).
    pub offset_m: f64,
    /// A transit longer than this times the straight distance is not taken (the deadline
    /// t* = ‖x0 − x*‖ / v_u does not stretch with the path).
    pub max_stretch: f64,
    /// Near an endpoint closer than the margin, the bound rises from that clearance by this
    /// much per metre along the leg (m/m).
    pub clear_rate: f64,
}

impl Default for TransitParams {
    fn default() -> Self {
        TransitParams {
            margin_m: 0.02,
            step_m: 0.01,
            lift_step_m: 0.05,
            lift_levels: 10,
            offset_m: 0.05,
            max_stretch: 1.8,
            clear_rate: 0.1,
        }
    }
}

const OFFSETS: usize = 5;
const MAX_LEVELS: u8 = 16;
const MID: f64 = (OFFSETS / 2) as f64;
const MAX_CANDIDATES: usize = MAX_LEVELS as usize * OFFSETS * OFFSETS;
/// How much closer than at a relaxed endpoint the column may come (m).
const RELAX_M: f64 = 0.005;

/// Whether the leg `a → b` keeps the column `margin` clear, relaxed near a relaxed endpoint
/// (`relax_a` / `relax_b`: the clearance there) as the module doc says.
fn leg_free(
    c: &dyn Clearance,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    relax_a: Option<f64>,
    relax_b: Option<f64>,
    p: &TransitParams,
) -> bool {
    let len = (b - a).norm();
    let n = ((len / p.step_m).ceil() as usize).max(1);
    for i in 0..=n {
        let s = len * i as f64 / n as f64;
        let mut need = p.margin_m;
        if let Some(ca) = relax_a {
            need = need.min(ca - RELAX_M + p.clear_rate * s);
        }
        if let Some(cb) = relax_b {
            need = need.min(cb - RELAX_M + p.clear_rate * (len - s));
        }
        let x = a + (b - a) * (i as f64 / n as f64);
        if c.clearance_m(&x) < need {
            return false;
        }
    }
    true
}

/// Whether the polyline `x0 → via… → target` is free (relaxed at its ends).
fn path_free(
    c: &dyn Clearance,
    x0: &Vector3<f64>,
    t: &Transit,
    target: &Vector3<f64>,
    relax: (Option<f64>, Option<f64>),
    p: &TransitParams,
) -> bool {
    let n = t.via().len();
    let mut at = *x0;
    for (i, w) in t.via().iter().chain([target]).enumerate() {
        let ra = if i == 0 { relax.0 } else { None };
        let rb = if i == n { relax.1 } else { None };
        if !leg_free(c, &at, w, ra, rb, p) {
            return false;
        }
        at = *w;
    }
    true
}

/// The transit from `x0` to `target` (module doc). `z_max_m`: highest a via point may be
/// (the workspace's top); `bounds_xy`: (min x, min y, max x, max y) the via points keep in.
/// No allocation.
pub fn plan(
    x0: &Vector3<f64>,
    target: &Vector3<f64>,
    c: &dyn Clearance,
    z_max_m: f64,
    bounds_xy: [f64; 4],
    p: &TransitParams,
) -> Transit {
    let relax = |v: f64| (v < p.margin_m).then_some(v);
    let ends = (relax(c.clearance_m(x0)), relax(c.clearance_m(target)));
    if path_free(c, x0, &Transit::default(), target, ends, p) {
        return Transit::default();
    }
    let straight = (target - x0).norm();
    let z0 = x0.z.max(target.z);
    let offset = |i: u8| (f64::from(i) - MID) * p.offset_m;
    // Slide out sideways (unless the offset is 0), lift, traverse above the target, descend.
    let transit = |k: u8, ix: u8, iy: u8| {
        let z = z0 + f64::from(k) * p.lift_step_m;
        let out = Vector3::new(x0.x + offset(ix), x0.y + offset(iy), x0.z);
        let (up, over) = (
            Vector3::new(out.x, out.y, z),
            Vector3::new(target.x, target.y, z),
        );
        if ix == MID as u8 && iy == MID as u8 {
            Transit {
                via: [up, over, over],
                n: 2,
            }
        } else {
            Transit {
                via: [out, up, over],
                n: 3,
            }
        }
    };
    // Candidates (length, level, ix, iy), tried shortest first.
    let mut cand = [(f64::INFINITY, 0u8, 0u8, 0u8); MAX_CANDIDATES];
    let mut n = 0;
    for k in 1..=p.lift_levels.min(MAX_LEVELS) {
        for ix in 0..OFFSETS as u8 {
            for iy in 0..OFFSETS as u8 {
                let t = transit(k, ix, iy);
                let w = t.via[0];
                let inside = t.via[1].z <= z_max_m
                    && w.x >= bounds_xy[0]
                    && w.y >= bounds_xy[1]
                    && w.x <= bounds_xy[2]
                    && w.y <= bounds_xy[3];
                let len = t.length_m(x0, target);
                if inside && len <= p.max_stretch * straight {
                    cand[n] = (len, k, ix, iy);
                    n += 1;
                }
            }
        }
    }
    let cand = &mut cand[..n];
    cand.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    for &(_, k, ix, iy) in cand.iter() {
        let t = transit(k, ix, iy);
        if path_free(c, x0, &t, target, ends, p) {
            return t;
        }
    }
    Transit::default()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wall x ∈ [0.4, 0.5], z ≤ 0.3 (a box obstacle's signed distance, the tool a point).
    #[derive(Debug)]
    struct Wall;
    impl Clearance for Wall {
        fn clearance_m(&self, p: &Vector3<f64>) -> f64 {
            let q = [
                (p.x - 0.45).abs() - 0.05,
                (p.y).abs() - 1.0,
                (p.z - 0.0).abs() - 0.3,
            ];
            let out = Vector3::new(q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)).norm();
            out + q[0].max(q[1]).max(q[2]).min(0.0)
        }
    }

    const BOUNDS: [f64; 4] = [0.0, -1.0, 1.0, 1.0];

    /// Over the wall when it stands between start and target: every sample of the path keeps
    /// the margin, the path is not longer than allowed; no via points when the way is free.
    #[test]
    fn a_reach_goes_over_a_wall_and_straight_when_free() {
        let p = TransitParams::default();
        let (a, b) = (Vector3::new(0.2, 0.0, 0.2), Vector3::new(0.7, 0.1, 0.2));
        let t = plan(&a, &b, &Wall, 0.75, BOUNDS, &p);
        assert!(t.n >= 2, "{t:?}");
        let (up, over) = (t.via[usize::from(t.n) - 2], t.via[usize::from(t.n) - 1]);
        assert!(up.z >= 0.3 + p.margin_m && over.z == up.z && over.xy() == b.xy());
        let mut at = a;
        for w in t.via().iter().chain([&b]) {
            for i in 0..=100 {
                let x = at + (w - at) * (f64::from(i) / 100.0);
                assert!(Wall.clearance_m(&x) >= p.margin_m - 1e-9, "{x:?}");
            }
            at = *w;
        }
        assert!(t.length_m(&a, &b) <= p.max_stretch * (b - a).norm());
        // Same side of the wall: straight.
        let c = Vector3::new(0.2, 0.3, 0.1);
        assert_eq!(plan(&a, &c, &Wall, 0.75, BOUNDS, &p).n, 0);
        // No room above the wall within the workspace: straight (as before).
        assert_eq!(plan(&a, &b, &Wall, 0.25, BOUNDS, &p).n, 0);
        // The legs from the second via point on.
        let rest = t.from_leg(1);
        assert_eq!((rest.n, rest.via[0]), (t.n - 1, t.via[1]));
        assert_eq!(t.from_leg(5).n, 0);
    }

    /// A start pressed into the obstacle (a wipe ends on its surface) still finds the way up:
    /// the bound is relaxed near the start only.
    #[test]
    fn a_start_on_the_obstacle_relaxes_the_bound_near_it() {
        let p = TransitParams::default();
        let a = Vector3::new(0.45, 0.0, 0.295); // 5 mm into the wall's top
        let b = Vector3::new(0.7, 0.0, 0.2);
        assert!(Wall.clearance_m(&a) < 0.0);
        let t = plan(&a, &b, &Wall, 0.75, BOUNDS, &p);
        assert!(t.n >= 2, "{t:?}");
        let n = usize::from(t.n);
        assert!(leg_free(
            &Wall,
            &t.via[n - 2],
            &t.via[n - 1],
            None,
            None,
            &p
        ));
    }

    /// The search allocates nothing.
    #[test]
    fn planning_allocates_nothing() {
        let p = TransitParams::default();
        let (a, b) = (Vector3::new(0.2, 0.0, 0.2), Vector3::new(0.7, 0.1, 0.2));
        let info = allocation_counter::measure(|| {
            std::hint::black_box(plan(&a, &b, &Wall, 0.75, BOUNDS, &p));
        });
        assert_eq!(info.count_total, 0);
    }
}
