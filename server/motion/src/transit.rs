//! Transit paths for reaches and for a track's approach to its motion: a straight way that
//! would sweep the tool through the scene's obstacles goes over them instead (lift,
//! traverse, descend).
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
//! A second pass runs only when that finds nothing (so every path the first pass takes is
//! unchanged): the relaxation near an endpoint runs on along the path's arc length instead
//! of ending with the first leg, from contact (0; 5 mm closer than the endpoint where that
//! is less than 5 mm clear), rising at the clear rate. Why: where a wipe ends inside the body's
//! folds the column can only leave through a channel. At 90a63c3 the hands' wipe ended at
//! (0.35, 0.57, 0.25) (soak seed 79), 16 mm clear, between `back_upper` and the head; the way
//! up stays 8-18 mm clear for 10 cm, which the first pass's bound (11 mm rising at 0.1 m/m
//! from the start) refuses, and the middle legs get no relaxation at all.
//!
//! The track's approach (the planner's `behaviours`) asks the same search for the way from
//! where the track starts to the reference point of its first phase.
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

/// A host without obstacles near: every way is clear, so every path is straight (the
/// planner's outputs are then those without a clearance; tests compare the two).
#[derive(Debug, Clone, Copy, Default)]
pub struct Unobstructed;

impl Clearance for Unobstructed {
    fn clearance_m(&self, _: &Vector3<f64>) -> f64 {
        f64::INFINITY
    }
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

    /// The next point to head for on leg `leg`: its via point, else (all passed) the target.
    pub fn aim(&self, leg: u8, target: &Vector3<f64>) -> Vector3<f64> {
        self.via().get(usize::from(leg)).copied().unwrap_or(*target)
    }

    /// Path length left from `x` on leg `leg` (m): `‖x − target‖` once every via point is
    /// passed.
    pub fn remaining_m(&self, leg: u8, x: &Vector3<f64>, target: &Vector3<f64>) -> f64 {
        let aim = self.aim(leg, target);
        let mut len = (x - aim).norm();
        let mut at = aim;
        for w in self.via().iter().skip(usize::from(leg) + 1) {
            len += (w - at).norm();
            at = *w;
        }
        if usize::from(leg) < self.via().len() {
            len += (target - at).norm();
        }
        len
    }

    /// The leg after `leg` for a TCP at `x`: past every via point within `reached_m`.
    pub fn advance(&self, leg: u8, x: &Vector3<f64>, reached_m: f64) -> u8 {
        let mut leg = leg;
        while usize::from(leg) < self.via().len()
            && (x - self.via[usize::from(leg)]).norm() <= reached_m
        {
            leg += 1;
        }
        leg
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
    /// Speed along a track's approach transit to its motion (m/s; the DS's own pull far
    /// from the reference is saturated at [`crate::motion::MAX_CONTRACTION_MPS`]).
    pub track_speed_mps: f64,
    /// A track's approach leg is done once the TCP is this close to its via point (m;
    /// tighter than a reach's [`crate::stl::VIA_REACHED_M`]: an approach may leave a wipe
    /// through a narrow channel, where cutting the corner by 3 cm would touch the body).
    pub track_via_reached_m: f64,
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
            track_speed_mps: 0.25,
            track_via_reached_m: 0.015,
        }
    }
}

const OFFSETS: usize = 5;
const MAX_LEVELS: u8 = 16;
const MID: f64 = (OFFSETS / 2) as f64;
const MAX_CANDIDATES: usize = MAX_LEVELS as usize * OFFSETS * OFFSETS;
/// How much closer than at a relaxed endpoint the column may come (m).
const RELAX_M: f64 = 0.005;

/// How a relaxed endpoint's bound is measured: along its own leg only (the first pass), or
/// along the whole path's arc length (the second pass, module doc).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Relax {
    Leg,
    Path,
}

/// Whether the leg `a → b` keeps the column `margin` clear, relaxed near a relaxed endpoint
/// (`relax_a` / `relax_b`: the clearance there, and the path length between that endpoint
/// and this leg's end nearer to it) as the module doc says.
fn leg_free(
    c: &dyn Clearance,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    relax_a: Option<(f64, f64)>,
    relax_b: Option<(f64, f64)>,
    p: &TransitParams,
) -> bool {
    let len = (b - a).norm();
    let n = ((len / p.step_m).ceil() as usize).max(1);
    for i in 0..=n {
        let s = len * i as f64 / n as f64;
        let mut need = p.margin_m;
        if let Some((ca, before)) = relax_a {
            need = need.min(ca - RELAX_M + p.clear_rate * (before + s));
        }
        if let Some((cb, after)) = relax_b {
            need = need.min(cb - RELAX_M + p.clear_rate * (after + len - s));
        }
        let x = a + (b - a) * (i as f64 / n as f64);
        if c.clearance_m(&x) < need {
            return false;
        }
    }
    true
}

/// Whether the polyline `x0 → via… → target` is free (relaxed at its ends; with
/// [`Relax::Path`] the relaxation runs on along the legs by arc length).
fn path_free(
    c: &dyn Clearance,
    x0: &Vector3<f64>,
    t: &Transit,
    target: &Vector3<f64>,
    relax: (Option<f64>, Option<f64>),
    how: Relax,
    p: &TransitParams,
) -> bool {
    let n = t.via().len();
    let total = t.length_m(x0, target);
    let mut at = *x0;
    let mut done = 0.0;
    for (i, w) in t.via().iter().chain([target]).enumerate() {
        let len = (w - at).norm();
        let (ra, rb) = match how {
            Relax::Leg => (
                relax.0.filter(|_| i == 0).map(|c| (c, 0.0)),
                relax.1.filter(|_| i == n).map(|c| (c, 0.0)),
            ),
            // An endpoint clear of contact but closer than the margin may be left through a
            // channel down to contact (0), rising at the clear rate from there.
            Relax::Path => (
                relax.0.map(|c| (c.min(RELAX_M), done)),
                relax
                    .1
                    .map(|c| (c.min(RELAX_M), (total - done - len).max(0.0))),
            ),
        };
        if !leg_free(c, &at, w, ra, rb, p) {
            return false;
        }
        done += len;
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
    if path_free(c, x0, &Transit::default(), target, ends, Relax::Leg, p) {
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
    // First pass: the relaxation on the end legs only. Second (only when the first finds
    // nothing, so every path the first pass takes stays as it was): along the path.
    for how in [Relax::Leg, Relax::Path] {
        if how == Relax::Path && ends == (None, None) {
            break;
        }
        for &(_, k, ix, iy) in cand.iter() {
            let t = transit(k, ix, iy);
            if path_free(c, x0, &t, target, ends, how, p) {
                return t;
            }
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

    /// The wall and a second one as high 2.4 cm in front of it: a channel x ∈ [0.376, 0.4].
    #[derive(Debug)]
    struct Channel;
    impl Clearance for Channel {
        fn clearance_m(&self, p: &Vector3<f64>) -> f64 {
            let front = Vector3::new(p.x + 0.45 - 0.326, p.y, p.z);
            Wall.clearance_m(p).min(Wall.clearance_m(&front))
        }
    }

    /// A start at the bottom of a channel (12 mm from both walls, under the margin):
    /// the first pass asks the column to clear up at the clear rate right away, which the
    /// channel's constant 12 mm never does, and sliding out runs into a wall; the second pass
    /// relaxes the bound along the path (from contact, rising at the clear rate), so the way
    /// up the channel and over is taken, and every sample of it stays out of contact.
    #[test]
    fn a_start_in_a_channel_gets_out_on_the_second_pass() {
        let p = TransitParams::default();
        let (a, b) = (Vector3::new(0.388, 0.0, 0.2), Vector3::new(1.0, 0.0, 0.2));
        assert!((Channel.clearance_m(&a) - 0.012).abs() < 1e-9);
        let up = Transit {
            via: [
                Vector3::new(a.x, a.y, 0.35),
                Vector3::new(b.x, b.y, 0.35),
                Vector3::zeros(),
            ],
            n: 2,
        };
        let ends = (Some(0.012), None);
        assert!(!path_free(&Channel, &a, &up, &b, ends, Relax::Leg, &p));
        assert!(path_free(&Channel, &a, &up, &b, ends, Relax::Path, &p));
        let t = plan(&a, &b, &Channel, 0.75, [0.0, -1.0, 1.0, 1.0], &p);
        assert!(t.n >= 2, "{t:?}");
        assert!(t.length_m(&a, &b) <= p.max_stretch * (b - a).norm());
        let mut at = a;
        for w in t.via().iter().chain([&b]) {
            for i in 0..=100 {
                let x = at + (w - at) * (f64::from(i) / 100.0);
                assert!(Channel.clearance_m(&x) >= 0.0, "{x:?} in {t:?}");
            }
            at = *w;
        }
        // Without the walls the same start goes straight (the first pass, as before).
        assert_eq!(
            plan(&a, &b, &Unobstructed, 0.75, [0.0, -1.0, 1.0, 1.0], &p).n,
            0
        );
    }

    /// The legs of a path: the aim is the next via point, then the target; the length left
    /// sums the legs ahead; a via point counts as passed within the given distance only.
    #[test]
    fn legs_advance_near_their_via_points() {
        let t = Transit {
            via: [
                Vector3::new(0.0, 0.0, 1.0),
                Vector3::new(1.0, 0.0, 1.0),
                Vector3::zeros(),
            ],
            n: 2,
        };
        let target = Vector3::new(1.0, 0.0, 0.0);
        let x = Vector3::new(0.0, 0.0, 0.98);
        assert_eq!(t.aim(0, &target), t.via[0]);
        assert!((t.remaining_m(0, &x, &target) - 2.02).abs() < 1e-12);
        assert_eq!(t.advance(0, &x, 0.01), 0);
        assert_eq!(t.advance(0, &x, 0.03), 1);
        assert_eq!(t.aim(2, &target), target);
        assert!((t.remaining_m(2, &x, &target) - (target - x).norm()).abs() < 1e-12);
        assert_eq!(t.advance(2, &target, 1.0), 2);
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
