//! Compliant contact between the arm and the scene's solids, in the style of MuJoCo's soft
//! contacts: the robot carries collision spheres (the tool, the hand, the wrist and the
//! elbow), each sphere that penetrates a solid gets a spring-damper normal force (never
//! pulling) and a regularised Coulomb friction force at its deepest point, and the forces enter
//! the plant as joint torques through the transposed point Jacobians of the contacting bodies.
//!
//! Why a penalty (soft) model and not a complementarity solve: the plant is an explicit 1 kHz
//! integrator with the torque held over the step, and MuJoCo's default contacts are themselves
//! soft (solref/solimp: a spring-damper in constraint space). With the stiffness below, a 60 N
//! push moves the tool 2 mm into a surface; the normal dynamics (≈ 1-3 kg effective mass at the
//! TCP) have ω·dt ≈ 0.1-0.2 and the friction's viscous slope μ f_n / v_slip stays below the
//! step's stability bound up to ~150 N of normal force.
//!
//! Geometry: spheres on the robot vs the scene's primitive solids ([`crate::scene::Shape`]):
//! the supports always, the obstacles with [`ContactConfig::obstacles`] (on by default),
//! with the normal from the solid's signed-distance gradient (central differences). The tool
//! sphere is the held object's pad (centred on the object, radius its half height) while an
//! object is held, and the fingertips (at the TCP) otherwise.
//!
//! A contact with a box keeps the face it began on ([`ContactMemory`]): its depth is measured
//! along that face's normal for as long as it lasts. The nearest face alone flips to the far
//! face once a sphere is driven deeper than half the box's thickness (1 cm into the 2 cm
//! whiteboard, an impact above ~1.2 m/s), and the contact then pulled the tool through the
//! board instead of pushing it out (whiteboard soak seed 283).
//!
//! Owns the contact geometry and force law; must not integrate (that is [`crate::sim`]) and
//! must not know the task: it only sees poses, velocities and the scene. Allocates nothing per
//! step ([`ContactMemory`] is sized once per scene).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::data::Data;
use crate::scene::{Scene, Shape, SolidRole};
use crate::{NJ, Vector7};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactConfig {
    /// Contact between the arm and the scene's solids at all (off = the arm passes through).
    pub enabled: bool,
    /// Normal stiffness of a contact (N/m): 60 N of push ⇒ 2 mm of penetration.
    pub stiffness_n_per_m: f64,
    /// Normal damping while penetrating (N·s/m); the normal force is clamped at ≥ 0.
    pub damping_n_s_per_m: f64,
    /// Coulomb friction coefficient between the tool (felt, towel) and the surfaces.
    pub friction_mu: f64,
    /// Regularisation of Coulomb friction: below this slip speed friction is viscous, above it
    /// its magnitude is μ·f_n (m/s).
    pub slip_speed_m_per_s: f64,
    /// Radius of the fingertip sphere at the TCP when nothing is held (m).
    pub fingertip_radius_m: f64,
    /// Contact with obstacle solids too (mannequin parts, bowl), not only with supports
    /// (board, table, holders). On by default: the shipped mannequin's parts are fitted to the
    /// demonstrated wipes (specs/mannequin.toml), so the towel rides on them; off gives the
    /// old supports-only contact (a scene whose obstacles cut its own motions).
    pub obstacles: bool,
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            enabled: true,
            stiffness_n_per_m: 3.0e4,
            damping_n_s_per_m: 300.0,
            friction_mu: 0.4,
            slip_speed_m_per_s: 0.05,
            fingertip_radius_m: 0.01,
            obstacles: true,
        }
    }
}

impl ContactConfig {
    /// The first invalid field, with the expectation.
    pub fn invalid(&self) -> Option<(&'static str, f64, &'static str)> {
        let pos = [
            ("stiffness_n_per_m", self.stiffness_n_per_m),
            ("slip_speed_m_per_s", self.slip_speed_m_per_s),
            ("fingertip_radius_m", self.fingertip_radius_m),
        ];
        for (f, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Some((f, v, "a positive value"));
            }
        }
        for (f, v) in [
            ("damping_n_s_per_m", self.damping_n_s_per_m),
            ("friction_mu", self.friction_mu),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Some((f, v, "a finite value >= 0"));
            }
        }
        None
    }
}

/// Where a collision sphere sits on the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Anchor {
    /// Origin of body i plus an offset in that body's frame (m).
    Body(usize, [f64; 3]),
    /// The tool: on the TCP, offset along the tool axis (m; > 0 towards the fingertips).
    Tool(f64),
}

/// The arm's collision spheres besides the tool: (anchor, radius m). The elbow (joint 4), the
/// wrist (joints 5/6), the flange body (joint 7) and the hand between flange and fingertips.
/// Sized after the Panda's link housings, slightly inside them, so that the workspace the
/// demonstrations use stays free.
const LINK_SPHERES: [(Anchor, f64); 4] = [
    (Anchor::Body(3, [0.0, 0.0, 0.0]), 0.07),
    (Anchor::Body(5, [0.0, 0.0, 0.0]), 0.065),
    (Anchor::Body(6, [0.0, 0.0, 0.0]), FLANGE_SPHERE_RADIUS_M),
    (Anchor::Tool(HAND_SPHERE_M.0), HAND_SPHERE_M.1),
];

/// The hand sphere: (offset along the tool axis from the TCP, > 0 towards the fingertips;
/// radius), m. Public so that a planner keeping the tool column clear uses these spheres.
pub const HAND_SPHERE_M: (f64, f64) = (-0.065, 0.04);

/// Radius of the flange sphere, centred on body 6's origin (on the tool axis), m.
pub const FLANGE_SPHERE_RADIUS_M: f64 = 0.06;

/// Names of the robot's collision spheres as [`ContactReport::link_sphere`] counts them: the
/// tool first, then [`LINK_SPHERES`] in order.
pub const SPHERE_NAMES: [&str; 1 + LINK_SPHERES.len()] =
    ["tool", "elbow", "wrist", "flange", "hand"];

/// What the contacts did in the last step (for frames, traces and plots).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactReport {
    /// Total force the solids exert on the robot (base frame, N).
    pub force_n: [f64; 3],
    /// Sum of the normal force magnitudes (N).
    pub normal_force_n: f64,
    /// Sum of the friction force magnitudes (N).
    pub friction_force_n: f64,
    /// Deepest penetration of any robot sphere into any solid (m; 0 without contact).
    pub penetration_m: f64,
    /// Number of sphere-solid pairs in contact.
    pub contacts: u32,
    /// Normal force on the tool sphere alone (N): what a wipe presses with.
    pub tool_normal_force_n: f64,
    /// Deepest penetration of the tool sphere alone (m; 0 without contact), and the solid it
    /// is in (index in the scene's solids).
    #[serde(default)]
    pub tool_penetration_m: f64,
    #[serde(default)]
    pub tool_solid: u16,
    /// Deepest penetration of a link sphere (m; 0 without contact), the solid it is in and
    /// which sphere ([`SPHERE_NAMES`], from 1).
    #[serde(default)]
    pub link_penetration_m: f64,
    #[serde(default)]
    pub link_solid: u16,
    #[serde(default)]
    pub link_sphere: u8,
}

/// Per (robot sphere, solid) pair, the face normal a box contact began on (`None` while apart
/// or for other shapes, whose nearest-point normal turns with the surface).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactMemory {
    normals: Vec<Option<Vector3<f64>>>,
    solids: usize,
}

impl ContactMemory {
    /// Room for every pair of `scene` (allocated here, once).
    pub fn new(scene: &Scene) -> ContactMemory {
        ContactMemory {
            normals: vec![None; (1 + LINK_SPHERES.len()) * scene.solids.len()],
            solids: scene.solids.len(),
        }
    }

    fn slot(&mut self, sphere: usize, solid: usize) -> Option<&mut Option<Vector3<f64>>> {
        self.normals.get_mut(sphere * self.solids + solid)
    }
}

/// Depth of a sphere (centre `c`, radius `r`) into a box along the box face normal `n`: the
/// separating-axis distance, valid however deep the sphere is.
fn box_depth_along(
    center_m: [f64; 3],
    half_m: [f64; 3],
    n: &Vector3<f64>,
    c: &Vector3<f64>,
    r: f64,
) -> f64 {
    let reach = n.dot(&Vector3::from(center_m))
        + n.x.abs() * half_m[0]
        + n.y.abs() * half_m[1]
        + n.z.abs() * half_m[2];
    r - (n.dot(c) - reach)
}

/// Unit outward normal of `shape` at `p` (gradient of the signed distance, central differences).
fn normal_at(shape: &Shape, p: [f64; 3]) -> Vector3<f64> {
    const H: f64 = 1e-6;
    let mut g = Vector3::zeros();
    for k in 0..3 {
        let (mut a, mut b) = (p, p);
        a[k] += H;
        b[k] -= H;
        g[k] = shape.signed_distance(a) - shape.signed_distance(b);
    }
    let n = g.norm();
    if n > 0.0 && n.is_finite() {
        g / n
    } else {
        Vector3::z()
    }
}

/// One sphere-solid contact.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PairContact {
    /// Force on the robot (N).
    force: Vector3<f64>,
    /// Where it acts (m).
    point: Vector3<f64>,
    normal_n: f64,
    friction_n: f64,
    depth_m: f64,
}

/// Contact force on one sphere (centre `c`, radius `r`, centre velocity `vel`) against one
/// solid, or `None` when apart. `face` is the pair's remembered box face (updated: set when a
/// box contact begins, cleared when it ends).
fn sphere_vs(
    cfg: &ContactConfig,
    shape: &Shape,
    c: &Vector3<f64>,
    r: f64,
    vel: &Vector3<f64>,
    face: &mut Option<Vector3<f64>>,
) -> Option<PairContact> {
    let p = [c.x, c.y, c.z];
    let sd = shape.signed_distance(p);
    if sd.is_nan() || sd >= r {
        *face = None;
        return None;
    }
    let kept = match (shape, *face) {
        (
            Shape::Box {
                center_m,
                half_extents_m,
            },
            Some(n),
        ) => {
            let d = box_depth_along(*center_m, *half_extents_m, &n, c, r);
            (d > 0.0).then_some((d, n))
        }
        _ => None,
    };
    let (depth, n) = match kept {
        Some(dn) => dn,
        None => {
            let n = normal_at(shape, p);
            *face = matches!(shape, Shape::Box { .. }).then_some(n);
            (r - sd, n)
        }
    };
    let point = c - n * r;
    let vn = n.dot(vel);
    let f_n = (cfg.stiffness_n_per_m * depth - cfg.damping_n_s_per_m * vn).max(0.0);
    let vt = vel - n * vn;
    let slip = vt.norm();
    let ft = if slip > 0.0 {
        -vt * (cfg.friction_mu * f_n / slip.max(cfg.slip_speed_m_per_s))
    } else {
        Vector3::zeros()
    };
    Some(PairContact {
        force: n * f_n + ft,
        point,
        normal_n: f_n,
        friction_n: ft.norm(),
        depth_m: depth,
    })
}

/// Add the joint torques of force `f` applied at point `p` on body `body` (and the bodies
/// before it) to `tau`: τ_j += z_j · ((p − o_j) × f) for j ≤ body.
fn add_point_force(
    data: &Data,
    body: usize,
    p: &Vector3<f64>,
    f: &Vector3<f64>,
    tau: &mut Vector7,
) {
    for j in 0..=body.min(NJ - 1) {
        tau[j] += data.axis_world[j].dot(&(p - data.body_pos_m[j]).cross(f));
    }
}

/// Velocity of point `p` on body `body` (m/s) from the poses in `data` and joint speeds `v`.
fn point_velocity(data: &Data, body: usize, p: &Vector3<f64>, v: &Vector7) -> Vector3<f64> {
    let mut vel = Vector3::zeros();
    for j in 0..=body.min(NJ - 1) {
        vel += data.axis_world[j].cross(&(p - data.body_pos_m[j])) * v[j];
    }
    vel
}

/// Contact torques at the state whose kinematics `data` holds (joint speeds `v`), added to
/// `tau`; `tool` is the tool sphere (centre m, radius m). Returns what the contacts did.
pub fn contact_torques(
    cfg: &ContactConfig,
    scene: &Scene,
    data: &Data,
    v: &Vector7,
    tool: (Vector3<f64>, f64),
    memory: &mut ContactMemory,
    tau: &mut Vector7,
) -> ContactReport {
    let mut rep = ContactReport::default();
    if !cfg.enabled {
        return rep;
    }
    let axis = data.tip_rot.column(2).into_owned();
    let sphere = |k: usize| -> (usize, Vector3<f64>, f64) {
        if k == 0 {
            return (NJ - 1, tool.0, tool.1);
        }
        let (anchor, r) = LINK_SPHERES[k - 1];
        match anchor {
            Anchor::Body(b, off) => (
                b,
                data.body_pos_m[b] + data.body_rot[b] * Vector3::from(off),
                r,
            ),
            Anchor::Tool(s) => (NJ - 1, data.tip_pos_m + axis * s, r),
        }
    };
    let mut total = Vector3::zeros();
    for k in 0..=LINK_SPHERES.len() {
        let (body, c, r) = sphere(k);
        // Velocity of the centre once per sphere, only if some solid is within reach.
        let mut vel: Option<Vector3<f64>> = None;
        for (si, solid) in scene.solids.iter().enumerate() {
            let mut none = None;
            let face = memory.slot(k, si).unwrap_or(&mut none);
            if solid.role != SolidRole::Support && !cfg.obstacles {
                continue;
            }
            let p = [c.x, c.y, c.z];
            if solid.shape.signed_distance(p) >= r {
                *face = None;
                continue;
            }
            let vc = *vel.get_or_insert_with(|| point_velocity(data, body, &c, v));
            // Velocity of the contact point ≈ the centre's (spheres are small; the angular
            // term r·ω is below the regularisation's resolution).
            if let Some(pc) = sphere_vs(cfg, &solid.shape, &c, r, &vc, face) {
                add_point_force(data, body, &pc.point, &pc.force, tau);
                total += pc.force;
                rep.normal_force_n += pc.normal_n;
                rep.friction_force_n += pc.friction_n;
                rep.penetration_m = rep.penetration_m.max(pc.depth_m);
                if k == 0 && pc.depth_m > rep.tool_penetration_m {
                    rep.tool_penetration_m = pc.depth_m;
                    rep.tool_solid = si as u16;
                } else if k > 0 && pc.depth_m > rep.link_penetration_m {
                    rep.link_penetration_m = pc.depth_m;
                    rep.link_solid = si as u16;
                    rep.link_sphere = k as u8;
                }
                rep.contacts += 1;
                if k == 0 {
                    rep.tool_normal_force_n += pc.normal_n;
                }
            }
        }
    }
    rep.force_n = total.into();
    rep
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor() -> Shape {
        Shape::Box {
            center_m: [0.0, 0.0, -0.5],
            half_extents_m: [1.0, 1.0, 0.5],
        }
    }

    #[test]
    fn normal_force_is_a_spring_damper_that_never_pulls() {
        let cfg = ContactConfig::default();
        let c = Vector3::new(0.0, 0.0, 0.018);
        let pc = sphere_vs(&cfg, &floor(), &c, 0.02, &Vector3::zeros(), &mut None).unwrap();
        let (f, p, f_n, f_t, d) = (pc.force, pc.point, pc.normal_n, pc.friction_n, pc.depth_m);
        assert!((d - 0.002).abs() < 1e-9);
        assert!((f_n - 60.0).abs() < 1e-4, "{f_n}");
        assert!((f - Vector3::new(0.0, 0.0, 60.0)).norm() < 1e-4);
        assert!((p - Vector3::new(0.0, 0.0, -0.002)).norm() < 1e-9);
        assert_eq!(f_t, 0.0);
        // Leaving fast: the damper would pull; the force is clamped at zero.
        let up = Vector3::new(0.0, 0.0, 1.0);
        let f_n = sphere_vs(&cfg, &floor(), &c, 0.02, &up, &mut None)
            .unwrap()
            .normal_n;
        assert_eq!(f_n, 0.0);
        let apart = Vector3::new(0.0, 0.0, 0.021);
        assert!(sphere_vs(&cfg, &floor(), &apart, 0.02, &up, &mut None).is_none());
    }

    #[test]
    fn friction_opposes_slip_and_saturates_at_mu_times_normal() {
        let cfg = ContactConfig::default();
        let c = Vector3::new(0.0, 0.0, 0.019);
        let fast = Vector3::new(0.3, -0.4, 0.0);
        let pc = sphere_vs(&cfg, &floor(), &c, 0.02, &fast, &mut None).unwrap();
        let (f, f_n, f_t) = (pc.force, pc.normal_n, pc.friction_n);
        assert!((f_t - cfg.friction_mu * f_n).abs() < 1e-9);
        let tangential = Vector3::new(f.x, f.y, 0.0);
        assert!(tangential.normalize().dot(&fast.normalize()) < -0.999999);
        let slow = Vector3::new(0.01, 0.0, 0.0);
        let pc = sphere_vs(&cfg, &floor(), &c, 0.02, &slow, &mut None).unwrap();
        let (f_n, f_t) = (pc.normal_n, pc.friction_n);
        assert!((f_t - cfg.friction_mu * f_n * 0.01 / cfg.slip_speed_m_per_s).abs() < 1e-9);
    }

    #[test]
    fn normals_of_primitives_point_out_of_the_nearest_face() {
        let b = floor();
        assert!((normal_at(&b, [0.3, 0.2, -0.001]) - Vector3::z()).norm() < 1e-6);
        assert!((normal_at(&b, [0.999, 0.0, -0.5]) - Vector3::x()).norm() < 1e-6);
        let cap = Shape::Capsule {
            a_m: [0.0, -1.0, 0.0],
            b_m: [0.0, 1.0, 0.0],
            radius_m: 0.05,
        };
        let n = normal_at(&cap, [0.03, 0.2, 0.04]);
        assert!((n - Vector3::new(0.6, 0.0, 0.8)).norm() < 1e-6, "{n}");
    }

    /// A 2.5 kg fingertip sphere (r 1 cm) hitting the 2 cm whiteboard (on its table, as in
    /// the whiteboard scene) at 6 m/s goes past the board's mid-plane (the soak's runaway arm
    /// drove it 2.1 cm in). With the face it came
    /// in by kept, it is pushed back out above the board; with the nearest face each step (the
    /// old law) the board's bottom face takes over, pushes down against the table's top and
    /// traps it inside the board.
    #[test]
    fn a_hard_impact_on_a_thin_board_bounces_back_instead_of_being_trapped() {
        let cfg = ContactConfig::default();
        let solids = [
            Shape::Box {
                center_m: [0.475, 0.0, -0.01],
                half_extents_m: [0.225, 0.5, 0.01],
            },
            Shape::Box {
                center_m: [0.475, 0.0, -0.04],
                half_extents_m: [0.475, 0.8, 0.02],
            },
        ];
        let drop = |keep: bool| {
            let (m, r, dt) = (2.5, 0.01, 1e-4);
            let (mut z, mut vz, mut deepest) = (0.012, -6.0, 0.0f64);
            let mut faces = [None, None];
            for _ in 0..3000 {
                let c = Vector3::new(0.5, 0.0, z);
                let mut f = 0.0;
                for (shape, face) in solids.iter().zip(faces.iter_mut()) {
                    if !keep {
                        *face = None;
                    }
                    let v = Vector3::new(0.0, 0.0, vz);
                    f += sphere_vs(&cfg, shape, &c, r, &v, face).map_or(0.0, |pc| pc.force.z);
                }
                vz += f / m * dt;
                z += vz * dt;
                deepest = deepest.max(r - z);
            }
            (z, deepest)
        };
        let (z_kept, deepest) = drop(true);
        assert!(
            z_kept > 0.01,
            "pushed back out above the board: z = {z_kept}"
        );
        let (z_nearest, deepest_nearest) = drop(false);
        assert!(
            deepest_nearest > 0.01 && z_nearest < 0.0,
            "the nearest face alone traps it in the board: z = {z_nearest}"
        );
        assert!(deepest < 0.03, "deepest {deepest}");
    }

    /// Deepest a 2.5 kg body (about the arm's effective mass at the TCP) carrying the
    /// fingertip sphere goes into the mannequin's head (a 9 cm sphere) when it hits it head-on
    /// at `speed` m/s, 1e-4 s steps.
    fn head_impact_depth_m(speed: f64) -> f64 {
        let cfg = ContactConfig::default();
        let head = Shape::Sphere {
            center_m: [0.40, 0.68, 0.24],
            radius_m: 0.09,
        };
        let (m, r, dt) = (2.5, cfg.fingertip_radius_m, 1e-4);
        let dir = Vector3::new(-1.0, 1.0, 0.0).normalize();
        let centre = Vector3::new(0.40, 0.68, 0.24);
        let mut c = centre - dir * (0.09 + r + 1e-3);
        let mut v = dir * speed;
        let mut deepest = 0.0f64;
        for _ in 0..5000 {
            if let Some(pc) = sphere_vs(&cfg, &head, &c, r, &v, &mut None) {
                v += pc.force / m * dt;
                deepest = deepest.max(pc.depth_m);
            }
            c += v * dt;
        }
        deepest
    }

    /// Mannequin soak seeds 18 and 278 (at a96435b): a push threw the tool 22.7 / 24.3 mm
    /// into the head. Same state before the push on main: peak TCP speed 0.42 / 0.52 m/s and
    /// no contact with the head; at a96435b 1.78 / 2.08 m/s, joints 1-5 at their speed limits
    /// at once (the per-joint clamp that added energy, replaced by the kinetic-energy
    /// projection of `crate::limits`). A free impact at main's speed stays well inside the
    /// verifier's 5 mm; one at the runaway's speed goes past it already unpowered (the
    /// runaway drove on, 940 N of contact force at 22.7 mm): the bound rests on the arm not
    /// running away, not on a stiffer contact
    /// (`cargo test -p rtlplan-robot --lib head -- --nocapture`: 2.5 mm / 8.4 mm).
    #[test]
    fn an_impact_at_a_pushs_speed_stays_millimetres_out_of_the_head() {
        let at_push = head_impact_depth_m(0.52);
        let at_runaway = head_impact_depth_m(1.78);
        eprintln!("head impact: 0.52 m/s -> {at_push:.4} m, 1.78 m/s -> {at_runaway:.4} m");
        assert!(at_push < 0.004, "at 0.52 m/s: {at_push} m");
        assert!(at_runaway > 0.005, "at 1.78 m/s: {at_runaway} m");
        // Resting under a 60 N push: 2 mm (the spring alone).
        let cfg = ContactConfig::default();
        assert!((60.0 / cfg.stiffness_n_per_m - 0.002).abs() < 1e-12);
    }

    #[test]
    fn bad_config_is_named() {
        let cfg = ContactConfig {
            friction_mu: -1.0,
            ..ContactConfig::default()
        };
        assert_eq!(cfg.invalid().map(|e| e.0), Some("friction_mu"));
        assert_eq!(ContactConfig::default().invalid(), None);
    }
}
