//! The scenario's safety sets, interpreted in one place.
//!
//! Owns everything the runtime derives from `[[safety]]` sets ([`SafetySet`], declared in the
//! scenario schema):
//! - the motion planner's barrier inputs ([`SafetyModel::plane`], [`SafetyModel::workspace`],
//!   the spheres, one of which may follow the person's hand) and the per-tick barrier scene
//!   ([`BarrierScene`]: the hand sphere moved, no allocation);
//! - the row layout: where each set's values sit among the motion planner's barrier rows
//!   ([`SafetyModel::layout`], [`per_set_cbf`]: the motion crate lists the plane, then the
//!   box's six faces, then the spheres, whatever the scenario's order);
//! - the geometric margins (m) the verifier judges, computed from the TCP position and the
//!   sets' geometry, not from the rows ([`SafetyModel::margins`]), with their tolerance
//!   ([`SAFETY_TOLERANCE_M`]) and the perturbation windows ([`Perturbation`]) in which they are
//!   exempt; [`SafetyWatch`] is the run's record of them, stepped once per tick;
//! - moving a reach target into the safe sets ([`SafetyModel::into_safe_set`]).
//!
//! Must not solve anything (the rows are the motion crate's) or decide a verdict (that is
//! the `verify` module's, from the record kept here).

use nalgebra::Vector3;
use rtlplan_motion::barrier::MAX_SPHERES;
use rtlplan_motion::{Plane, Scene, Sphere, Workspace};
use serde::Serialize;

use crate::error::Error;
use crate::scenario::{FieldPath, SafetySet, Scenario};

/// Safety sets a frame reports one by one (1 plane + 1 box + 4 spheres, the motion planner's
/// limit).
pub const MAX_SAFETY_SETS: usize = 6;

/// The safety CBFs constrain the *reference* velocity; the physical TCP follows it through the
/// impedance controller with a lag, and a push moves it by force. A margin down to −5 mm
/// counts as safe; deeper is a violation.
pub const SAFETY_TOLERANCE_M: f64 = 0.005;

/// After a push ends, safety must be back (margin ≥ −[`SAFETY_TOLERANCE_M`]) within this time.
pub const RECOVERY_S: f64 = 1.0;

/// Reach targets keep this far inside the safe sets (m).
pub const TARGET_MARGIN_M: f64 = 0.005;

/// The safety sets of a scenario as the runs use them (part of the compiled scenario).
#[derive(Clone, Debug)]
pub struct SafetyModel {
    sets: Vec<SafetySet>,
    pub plane: Option<Plane>,
    pub workspace: Option<Workspace>,
    /// Spheres at their declared centres, in declaration order among the spheres.
    spheres: Vec<Sphere>,
    /// Index among `spheres` of the one that follows the person, and its radius.
    person_sphere: Option<(usize, f64)>,
    /// For set i (scenario order): (first row, number of rows) in the motion planner's list.
    layout: Vec<(u8, u8)>,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl SafetyModel {
    /// At most one plane, one box, [`MAX_SPHERES`] spheres and [`MAX_SAFETY_SETS`] sets in
    /// all (the motion planner's and the frame's limits); a set beyond them is a file error
    /// located at `safety[i]` ([`Error::File`]).
    pub fn new(s: &Scenario) -> Result<SafetyModel, Error> {
        let (mut plane, mut workspace, mut spheres, mut person_sphere) =
            (None, None, Vec::new(), None);
        // A set the motion planner cannot take, located at `safety[i]` in the file.
        let refuse =
            |i: usize, message: String| s.field_error(&FieldPath::root("safety").index(i), message);
        if s.safety.len() > MAX_SAFETY_SETS {
            return Err(refuse(
                MAX_SAFETY_SETS,
                format!(
                    "{} safety sets; at most {MAX_SAFETY_SETS} (the motion planner's limit)",
                    s.safety.len()
                ),
            ));
        }
        for (i, set) in s.safety.iter().enumerate() {
            let dup = |what: &str| {
                refuse(
                    i,
                    format!("at most one {what} safety set (the motion planner's limit)"),
                )
            };
            match set {
                SafetySet::Plane {
                    point_m,
                    normal,
                    depth_m,
                    ..
                } => {
                    if plane.is_some() {
                        return Err(dup("plane"));
                    }
                    plane = Some(Plane {
                        point_m: v3(*point_m),
                        normal: v3(*normal),
                        depth_m: *depth_m,
                    });
                }
                SafetySet::Box { min_m, max_m, .. } => {
                    if workspace.is_some() {
                        return Err(dup("box"));
                    }
                    workspace = Some(Workspace {
                        min_m: v3(*min_m),
                        max_m: v3(*max_m),
                    });
                }
                SafetySet::Sphere {
                    center_m,
                    radius_m,
                    follows_person,
                    ..
                } => {
                    if spheres.len() == MAX_SPHERES {
                        return Err(refuse(
                            i,
                            format!(
                                "at most {MAX_SPHERES} sphere safety sets (the motion planner's limit)"
                            ),
                        ));
                    }
                    if *follows_person {
                        person_sphere = Some((spheres.len(), *radius_m));
                    }
                    spheres.push(Sphere {
                        centre_m: v3(*center_m),
                        radius_m: *radius_m,
                        velocity_mps: Vector3::zeros(),
                    });
                }
            }
        }
        Ok(SafetyModel {
            layout: layout(&s.safety),
            sets: s.safety.clone(),
            plane,
            workspace,
            spheres,
            person_sphere,
        })
    }

    /// The sets, in the scenario's order (the order of `Frame::cbf` and of the margins).
    pub fn sets(&self) -> &[SafetySet] {
        &self.sets
    }

    /// For set i: its (first row, number of rows) among the motion planner's barrier rows.
    pub fn layout(&self) -> &[(u8, u8)] {
        &self.layout
    }

    /// The spheres at their declared centres (the person's where it was declared).
    pub fn spheres(&self) -> &[Sphere] {
        &self.spheres
    }

    /// Margin of each set at TCP position `x_m` (metres; < 0 = inside the unsafe region),
    /// folded into `mins` (min per set); returns the smallest. A sphere that follows the
    /// person counts only while the hand is there (`hand_m`). NaN counts as −∞. No allocation.
    pub fn margins(&self, x_m: [f64; 3], hand_m: Option<[f64; 3]>, mins: &mut [f64]) -> f64 {
        safety_margins(&self.sets, x_m, hand_m, mins)
    }

    /// `p` moved into the safe sets (plane and workspace box) with [`TARGET_MARGIN_M`] to
    /// spare, so a reach target never asks the robot to leave them.
    pub fn into_safe_set(&self, p: [f64; 3]) -> [f64; 3] {
        let mut q = v3(p);
        if let Some(ws) = &self.workspace {
            for i in 0..3 {
                let (lo, hi) = (ws.min_m[i] + TARGET_MARGIN_M, ws.max_m[i] - TARGET_MARGIN_M);
                if lo <= hi {
                    q[i] = q[i].clamp(lo, hi);
                }
            }
        }
        if let Some(pl) = &self.plane {
            let n = pl.normal.normalize();
            let h = n.dot(&(q - pl.point_m)) + pl.depth_m;
            if h < TARGET_MARGIN_M {
                q += n * (TARGET_MARGIN_M - h);
            }
        }
        [q.x, q.y, q.z]
    }
}

/// Margin of each safety set at TCP position `x` (metres; < 0 = inside the unsafe region),
/// folded into `mins`; returns the smallest. See [`SafetyModel::margins`].
pub fn safety_margins(
    sets: &[SafetySet],
    x: [f64; 3],
    hand: Option<[f64; 3]>,
    mins: &mut [f64],
) -> f64 {
    let mut least = f64::INFINITY;
    for (k, set) in sets.iter().enumerate() {
        let m = match set {
            SafetySet::Plane {
                point_m,
                normal,
                depth_m,
                ..
            } => (0..3).map(|i| normal[i] * (x[i] - point_m[i])).sum::<f64>() + depth_m,
            SafetySet::Box { min_m, max_m, .. } => (0..3)
                .map(|i| (x[i] - min_m[i]).min(max_m[i] - x[i]))
                .fold(f64::INFINITY, f64::min),
            SafetySet::Sphere {
                center_m,
                radius_m,
                follows_person,
                ..
            } => {
                let c = if *follows_person {
                    match hand {
                        Some(h) => h,
                        None => continue,
                    }
                } else {
                    *center_m
                };
                (0..3).map(|i| (x[i] - c[i]).powi(2)).sum::<f64>().sqrt() - radius_m
            }
        };
        let m = if m.is_nan() { f64::NEG_INFINITY } else { m };
        if let Some(slot) = mins.get_mut(k) {
            *slot = slot.min(m);
        }
        least = least.min(m);
    }
    least
}

/// Where each safety set's values sit in `rtlplan_motion::StepOutput::safety()`: the motion
/// planner lists the plane, then the box's six faces, then the spheres in order, whatever
/// the scenario's order.
pub fn layout(sets: &[SafetySet]) -> Vec<(u8, u8)> {
    let has_plane = sets.iter().any(|s| matches!(s, SafetySet::Plane { .. }));
    let has_box = sets.iter().any(|s| matches!(s, SafetySet::Box { .. }));
    let sphere0 = u8::from(has_plane) + if has_box { 6 } else { 0 };
    let mut k = 0u8;
    sets.iter()
        .map(|s| match s {
            SafetySet::Plane { .. } => (0, 1),
            SafetySet::Box { .. } => (u8::from(has_plane), 6),
            SafetySet::Sphere { .. } => {
                k += 1;
                (sphere0 + k - 1, 1)
            }
        })
        .collect()
}

/// Each set's CBF value (the smallest of its rows) from the motion planner's rows, into
/// `out` (rest zeroed); returns the number of sets written (0 when the rows do not match the
/// layout, e.g. on a tick without a motion step). No allocation.
pub fn per_set_cbf(layout: &[(u8, u8)], rows: &[f64], out: &mut [f64; MAX_SAFETY_SETS]) -> u8 {
    *out = [0.0; MAX_SAFETY_SETS];
    let fits = layout.len() <= MAX_SAFETY_SETS
        && layout
            .iter()
            .all(|&(first, n)| usize::from(first) + usize::from(n) <= rows.len());
    if !fits {
        return 0;
    }
    for (slot, &(first, n)) in out.iter_mut().zip(layout) {
        let (a, b) = (usize::from(first), usize::from(first) + usize::from(n));
        *slot = rows[a..b].iter().copied().fold(f64::INFINITY, f64::min);
    }
    layout.len() as u8
}

/// The barrier scene of one tick (Data of [`SafetyModel`]): the spheres with the person's
/// moved to the hand, or parked far away while nobody is there. Fixed size.
#[derive(Clone, Copy, Debug)]
pub struct BarrierScene {
    spheres: [Sphere; MAX_SPHERES],
    n: usize,
}

impl BarrierScene {
    pub fn new(model: &SafetyModel) -> BarrierScene {
        let mut spheres = [Sphere {
            centre_m: Vector3::zeros(),
            radius_m: 0.0,
            velocity_mps: Vector3::zeros(),
        }; MAX_SPHERES];
        for (slot, sp) in spheres.iter_mut().zip(&model.spheres) {
            *slot = *sp;
        }
        BarrierScene {
            spheres,
            n: model.spheres.len(),
        }
    }

    /// This tick's scene for the motion planner, the person's hand at `hand_m` (if present).
    pub fn scene(&mut self, model: &SafetyModel, hand_m: Option<[f64; 3]>) -> Scene<'_> {
        match (model.person_sphere, hand_m) {
            (Some((k, r)), Some(h)) => {
                self.spheres[k] = Sphere {
                    centre_m: Vector3::from(h),
                    radius_m: r,
                    velocity_mps: Vector3::zeros(),
                };
            }
            // Nobody there: park the sphere far away.
            (Some((k, _)), None) => self.spheres[k].centre_m = Vector3::new(0.0, 0.0, -100.0),
            (None, _) => {}
        }
        Scene {
            plane: model.plane,
            workspace: model.workspace,
            spheres: &self.spheres[..self.n],
            clearance: None,
        }
    }
}

/// Upper edges (s) of the recovery-time bins of [`Perturbation::recovery_hist`]: a push whose
/// window saw a margin below the tolerance lands in the first bin whose edge its recovery time
/// does not exceed, and in the last bin when safety was not back when its window closed.
pub const RECOVERY_BIN_EDGES_S: [f64; 5] = [0.0, 0.1, 0.25, 0.5, RECOVERY_S];

/// Bins of [`Perturbation::recovery_hist`]: one per edge, then "not recovered".
pub const RECOVERY_BINS: usize = RECOVERY_BIN_EDGES_S.len() + 1;

/// Perturbation windows for the safety check (issue 15: "safety is required outside
/// perturbation windows and restored within 1 s after a push ends"): a window opens when a
/// push starts and closes [`RECOVERY_S`] after it ended (a new push before then extends it).
/// Margins inside a window are exempt, so a rebound of the arm after the push is part of the
/// perturbation; on the first tick after the window the margins must be back (≥
/// −[`SAFETY_TOLERANCE_M`]), else the push counts as not recovered, and from then on they are
/// checked again. A push's recovery time is the time from its end to the last tick of its
/// window with a margin below the tolerance (0 when there is none after the end): when safety
/// was back for good. Records the pushes whose window saw such a margin
/// ([`Perturbation::breaching`]), their recovery times ([`Perturbation::recovery_hist`]) and
/// the deepest margin inside the windows. Allocation-free, one call per tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    /// End of the last push (s), while its window is open.
    ended_s: Option<f64>,
    pushing: bool,
    /// The open window has seen a margin below the tolerance.
    breached: bool,
    /// The last tick of the open window after its push ended with a margin below the
    /// tolerance (s).
    last_unsafe_s: Option<f64>,
    /// Longest recovery time of a push (s).
    pub recovery_max_s: f64,
    /// Pushes after which safety was not back when their window closed.
    pub unrecovered: u32,
    /// Pushes seen.
    pub pushes: u32,
    /// Pushes whose window saw a margin below the tolerance (during the push or after it).
    pub breaching: u32,
    /// The breaching pushes by recovery time ([`RECOVERY_BIN_EDGES_S`]).
    pub recovery_hist: [u32; RECOVERY_BINS],
    /// Smallest margin inside the windows (m; +inf without pushes).
    pub window_min_m: f64,
}

impl Default for Perturbation {
    fn default() -> Perturbation {
        Perturbation {
            ended_s: None,
            pushing: false,
            breached: false,
            last_unsafe_s: None,
            recovery_max_s: 0.0,
            unrecovered: 0,
            pushes: 0,
            breaching: 0,
            recovery_hist: [0; RECOVERY_BINS],
            window_min_m: f64::INFINITY,
        }
    }
}

impl Perturbation {
    /// Tick at time `t_s` with a push acting or not and the tick's smallest margin `margin_m`;
    /// returns whether the tick lies in a perturbation window (its margins exempt).
    pub fn step(&mut self, t_s: f64, pushing: bool, margin_m: f64) -> bool {
        let safe = margin_m >= -SAFETY_TOLERANCE_M;
        if pushing {
            if !self.pushing {
                self.pushes += 1;
            }
            self.pushing = true;
            self.ended_s = None;
            self.last_unsafe_s = None;
            self.note(safe, margin_m);
            return true;
        }
        if self.pushing {
            self.pushing = false;
            self.ended_s = Some(t_s);
        }
        let Some(t0) = self.ended_s else {
            return false;
        };
        if t_s - t0 <= RECOVERY_S + 1e-9 {
            self.note(safe, margin_m);
            if !safe {
                self.last_unsafe_s = Some(t_s);
            }
            return true;
        }
        self.close(t0, t_s, safe);
        false
    }

    /// A push acts, or the window after one is still open: its recovery is not judged yet.
    pub fn window_open(&self) -> bool {
        self.pushing || self.ended_s.is_some()
    }

    /// When the push whose window is open ended (s; `None` while it acts or with no window).
    pub fn open_push_end_s(&self) -> Option<f64> {
        self.ended_s
    }

    fn note(&mut self, safe: bool, margin_m: f64) {
        self.breached |= !safe;
        self.window_min_m = self.window_min_m.min(margin_m);
    }

    /// The window of the push that ended at `t0` closes at `t_s`, the first tick after it,
    /// with safety back on that tick or not.
    fn close(&mut self, t0: f64, t_s: f64, safe: bool) {
        let recovery = if safe {
            self.last_unsafe_s.map_or(0.0, |u| u - t0)
        } else {
            self.unrecovered += 1;
            t_s - t0
        };
        self.recovery_max_s = self.recovery_max_s.max(recovery);
        if self.breached || !safe {
            self.breaching += 1;
            let bin = if safe {
                RECOVERY_BIN_EDGES_S
                    .iter()
                    .position(|&e| recovery <= e + 1e-9)
                    .unwrap_or(RECOVERY_BINS - 1)
            } else {
                RECOVERY_BINS - 1
            };
            self.recovery_hist[bin] += 1;
        }
        self.breached = false;
        self.ended_s = None;
        self.last_unsafe_s = None;
    }
}

/// The run's record of the margins (Data, stepped once per tick after the plant moved).
#[derive(Clone, Debug, Serialize)]
pub struct SafetyWatch {
    /// Smallest margin on the last tick (m).
    #[serde(skip)]
    pub current_margin_m: f64,
    /// Smallest margin per safety set over the run (m).
    #[serde(rename = "min_cbf")]
    pub min_m: Vec<f64>,
    /// Smallest margin per safety set outside perturbation windows (m).
    #[serde(rename = "min_cbf_unperturbed")]
    pub min_unperturbed_m: Vec<f64>,
    /// Push windows and the recovery after each.
    #[serde(skip)]
    pub perturbation: Perturbation,
    /// The last tick lay in a perturbation window.
    #[serde(skip)]
    pub in_window: bool,
}

impl SafetyWatch {
    pub fn new(model: &SafetyModel) -> SafetyWatch {
        SafetyWatch {
            current_margin_m: f64::INFINITY,
            min_m: vec![f64::INFINITY; model.sets.len()],
            min_unperturbed_m: vec![f64::INFINITY; model.sets.len()],
            perturbation: Perturbation::default(),
            in_window: false,
        }
    }

    /// The margins at TCP `x_m` at time `t_s` (a push acting or not). No allocation.
    pub fn step(
        &mut self,
        model: &SafetyModel,
        t_s: f64,
        x_m: [f64; 3],
        hand_m: Option<[f64; 3]>,
        pushing: bool,
    ) {
        self.current_margin_m = model.margins(x_m, hand_m, &mut self.min_m);
        self.in_window = self.perturbation.step(t_s, pushing, self.current_margin_m);
        if !self.in_window {
            model.margins(x_m, hand_m, &mut self.min_unperturbed_m);
        }
    }

    /// Some margin is below the tolerance on the last tick.
    pub fn unsafe_now(&self) -> bool {
        self.current_margin_m < -SAFETY_TOLERANCE_M
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rtlplan_motion::barrier::{SafetyParams, SafetyRows};
    use std::path::Path;

    const HEAD: &str = r#"
name = "sets"
formula = "G F stir"

[[controllable]]
name = "stir"
behaviour = "hold"

[scene]
name = "sets"
solids = []
objects = []
floor_z_m = -0.9

[robot]
q0_rad = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
"#;

    fn by_hand(set: &SafetySet, x: [f64; 3]) -> f64 {
        match set {
            SafetySet::Plane {
                point_m,
                normal,
                depth_m,
                ..
            } => (0..3).map(|k| normal[k] * (x[k] - point_m[k])).sum::<f64>() + depth_m,
            SafetySet::Box { min_m, max_m, .. } => (0..3)
                .flat_map(|k| [x[k] - min_m[k], max_m[k] - x[k]])
                .fold(f64::INFINITY, f64::min),
            SafetySet::Sphere {
                center_m, radius_m, ..
            } => (0..3).map(|k| (x[k] - center_m[k]).powi(2)).sum::<f64>() - radius_m * radius_m,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// Differential: the per-set values picked out of the motion planner's own rows equal
        /// each set's formula, whatever the order the scenario lists them in.
        #[test]
        fn per_set_values_match_each_sets_formula(
            plane in any::<bool>(),
            boxed in any::<bool>(),
            spheres in 0usize..=4,
            order in any::<u64>(),
            x in prop::array::uniform3(-1.0f64..1.0),
            c in prop::array::uniform3(-0.5f64..0.5),
        ) {
            let mut sets = Vec::new();
            if plane {
                sets.push(format!("[[safety]]\nname = \"p\"\nkind = \"plane\"\npoint_m = [0.0, 0.0, {}]\nnormal = [{}, 0.3, 1.0]\ndepth_m = 0.01\n", c[2], c[0]));
            }
            if boxed {
                sets.push(format!("[[safety]]\nname = \"b\"\nkind = \"box\"\nmin_m = [{}, -0.7, -0.6]\nmax_m = [0.9, {}, 0.7]\n", c[0] - 0.6, c[1] + 0.6));
            }
            for k in 0..spheres {
                sets.push(format!("[[safety]]\nname = \"s{k}\"\nkind = \"sphere\"\ncenter_m = [{}, {}, {}]\nradius_m = 0.{}\n", c[0] + k as f64 * 0.1, c[1], c[2], k + 1));
            }
            // A seeded shuffle of the declaration order.
            let mut seed = order;
            for i in (1..sets.len()).rev() {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                sets.swap(i, (seed >> 33) as usize % (i + 1));
            }
            let src = format!("{HEAD}\n{}", sets.join("\n"));
            let s = Scenario::parse(&src, "sets.toml", Path::new(".")).unwrap();
            let m = SafetyModel::new(&s).unwrap();
            let scene = rtlplan_motion::Scene {
                plane: m.plane,
                workspace: m.workspace,
                spheres: m.spheres(),
                clearance: None,
            };
            let mut rows = SafetyRows::default();
            rows.build(&scene, &nalgebra::Vector3::from(x), &SafetyParams::default());
            let values: Vec<f64> = rows.rows().iter().map(|r| r.value).collect();
            let mut out = [0.0; MAX_SAFETY_SETS];
            let n = per_set_cbf(&layout(&s.safety), &values, &mut out);
            prop_assert_eq!(usize::from(n), s.safety.len());
            for (i, set) in s.safety.iter().enumerate() {
                let h = by_hand(set, x);
                prop_assert!((out[i] - h).abs() < 1e-12, "set {} ({}): {} vs {}", i, set.name(), out[i], h);
            }
            prop_assert!(out[s.safety.len()..].iter().all(|v| *v == 0.0));
            // Too few rows (no motion step): nothing is reported.
            if !values.is_empty() {
                prop_assert_eq!(per_set_cbf(&layout(&s.safety), &values[..values.len() - 1], &mut out), 0);
            }
        }
    }

    #[test]
    fn margins_of_plane_box_and_sphere() {
        let sets = vec![
            SafetySet::Plane {
                name: "board".into(),
                point_m: [0.0, 0.0, 0.0],
                normal: [0.0, 0.0, 1.0],
                depth_m: 0.01,
            },
            SafetySet::Box {
                name: "ws".into(),
                min_m: [0.0, -1.0, -1.0],
                max_m: [1.0, 1.0, 1.0],
            },
            SafetySet::Sphere {
                name: "hand".into(),
                center_m: [0.0; 3],
                radius_m: 0.1,
                follows_person: true,
            },
        ];
        let mut mins = vec![f64::INFINITY; 3];
        let m = safety_margins(&sets, [0.5, 0.0, -0.005], None, &mut mins);
        assert!((mins[0] - 0.005).abs() < 1e-12);
        assert!((mins[1] - 0.5).abs() < 1e-12);
        assert!(mins[2].is_infinite(), "absent person: no sphere");
        assert!((m - 0.005).abs() < 1e-12);
        let m = safety_margins(&sets, [0.5, 0.0, 0.2], Some([0.5, 0.0, 0.25]), &mut mins);
        assert!((m + 0.05).abs() < 1e-12, "{m}");
        assert!((mins[2] + 0.05).abs() < 1e-12);
        let m = safety_margins(&sets, [f64::NAN, 0.0, 0.0], None, &mut mins);
        assert_eq!(m, f64::NEG_INFINITY, "NaN positions count as unsafe");
    }

    /// A push opens a window that lasts until 1 s after the push ends; margins inside it are
    /// exempt (also a rebound after a first recovery), and on the first tick after it safety
    /// must be back, else the push counts as not recovered. (Before, the window closed on the
    /// first safe tick after the push, so a rebound within the second was a violation.)
    #[test]
    fn perturbation_windows_last_a_second_after_the_push() {
        let mut p = Perturbation::default();
        assert!(!p.step(0.0, false, -0.1), "no push: not exempt");
        assert!(p.step(1.0, true, -0.1));
        assert!(p.step(1.2, false, -0.1), "recovering");
        assert!(p.step(1.5, false, 0.01), "back, still in the window");
        assert!(p.step(1.6, false, -0.1), "a rebound in the window: exempt");
        assert!(p.step(2.1, false, 0.01));
        assert!(
            !p.step(2.25, false, 0.01),
            "1 s after the push: window closed"
        );
        assert!(!p.step(2.3, false, -0.1), "after the window: not exempt");
        assert!(
            (p.recovery_max_s - 0.4).abs() < 1e-12,
            "back for good after 1.6 s"
        );
        assert_eq!((p.pushes, p.unrecovered, p.breaching), (1, 0, 1));
        assert_eq!(p.recovery_hist, [0, 0, 0, 1, 0, 0]);
        assert!(p.step(3.0, true, 0.0));
        assert!(p.step(3.1, false, -0.1));
        assert!(p.step(4.05, false, -0.1));
        assert!(!p.step(4.2, false, -0.1), "1 s passed: not exempt any more");
        assert_eq!((p.pushes, p.unrecovered, p.breaching), (2, 1, 2));
        assert_eq!(p.recovery_hist, [0, 0, 0, 1, 0, 1]);
        assert!((p.window_min_m + 0.1).abs() < 1e-12);
    }

    /// A push that keeps the margins within the tolerance recovers in 0 s and is not a
    /// breaching push; one that breaks them only while it pushes lands in the 0 s bin.
    #[test]
    fn pushes_that_keep_safety_are_not_counted_as_breaching() {
        let mut p = Perturbation::default();
        assert!(p.step(1.0, true, 0.02));
        assert!(p.step(1.1, true, -0.002));
        assert!(p.step(1.2, false, 0.01));
        assert!(!p.step(2.3, false, 0.01));
        assert_eq!((p.pushes, p.breaching, p.recovery_max_s), (1, 0, 0.0));
        assert!(p.step(3.0, true, -0.03));
        assert!(p.step(3.2, false, 0.0));
        assert!(!p.step(4.3, false, 0.0));
        assert_eq!(p.breaching, 1);
        assert_eq!(p.recovery_hist, [1, 0, 0, 0, 0, 0]);
        assert!((p.window_min_m + 0.03).abs() < 1e-12);
    }

    /// The hand sphere follows the person and is parked while nobody is there; the static
    /// sets pass through unchanged.
    #[test]
    fn the_barrier_scene_moves_the_hand_sphere() {
        let s = Scenario::shipped("mannequin").unwrap();
        let m = SafetyModel::new(&s).unwrap();
        let Some((k, r)) = m.person_sphere else {
            panic!("the mannequin has a hand sphere");
        };
        let mut b = BarrierScene::new(&m);
        let sc = b.scene(&m, Some([0.4, 0.1, 0.3]));
        assert_eq!(sc.spheres[k].centre_m, Vector3::new(0.4, 0.1, 0.3));
        assert_eq!(sc.spheres[k].radius_m, r);
        assert_eq!(sc.plane, m.plane);
        assert_eq!(sc.workspace, m.workspace);
        let sc = b.scene(&m, None);
        assert_eq!(sc.spheres[k].centre_m.z, -100.0);
        assert_eq!(sc.spheres.len(), m.spheres().len());
    }
}
