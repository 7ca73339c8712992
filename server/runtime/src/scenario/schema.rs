//! What a validated scenario is: [`Scenario`] and the parts it is made of (propositions and
//! their sources, behaviours and their kinds, safety sets, scene, environment, motion and
//! robot parameters), as the rest of the runtime reads them. The file format these come from
//! is documented in `specs/README.md`.
//!
//! Owns the data types only (plain data, cheap to clone and share). Must not parse or
//! validate (that is [`super::validate`]) nor locate errors ([`super::locate`]).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use rtlplan_logic::Formula;
use serde::{Deserialize, Serialize};

use crate::error::Error;

/// A validated scenario.
#[derive(Clone, Debug, Serialize)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// Where the scenario was read from (used in error messages and to resolve model files).
    pub file: String,
    #[serde(skip)]
    pub base_dir: PathBuf,
    pub formula_text: String,
    #[serde(skip)]
    pub formula: Formula,
    /// Environment assumptions (`assume = ["G F clean", ...]`), formulas over
    /// uncontrollable propositions only: the realizability game is played on
    /// `(∧ assume) -> formula` (issue 12).
    pub assume_text: Vec<String>,
    #[serde(skip)]
    pub assume: Vec<Formula>,
    /// Where `formula_text` starts in the file: byte offset, 1-based line and column (for
    /// diagnostics that point into the formula).
    #[serde(skip)]
    pub formula_at: (usize, usize, usize),
    /// The file's text, to locate a finding about any field after validation (a safety
    /// set the motion planner cannot take, a motion file that does not load).
    #[serde(skip)]
    pub(crate) source: std::sync::Arc<str>,
    pub rates: Rates,
    pub uncontrollable: Vec<Uncontrollable>,
    pub controllable: Vec<BehaviourSpec>,
    pub safety: Vec<SafetySet>,
    pub scene: SceneSpec,
    pub environment: EnvironmentSpec,
    pub motion: MotionParams,
    pub robot: RobotSpec,
}

/// Loop rates. Motion planner, controller and simulator always run at 1 kHz.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Rates {
    /// Task planner rate; must divide 1000 and be at least 200 Hz (the paper's rate).
    pub planner_hz: u32,
    /// Trace rows per simulated second (divides 1000).
    pub trace_hz: u32,
}

impl Default for Rates {
    fn default() -> Rates {
        Rates {
            planner_hz: 500,
            trace_hz: 100,
        }
    }
}

impl Rates {
    /// Simulation ticks between two planner steps.
    pub fn planner_every_ticks(&self) -> u64 {
        u64::from(1000 / self.planner_hz)
    }
    pub fn trace_every_ticks(&self) -> u64 {
        u64::from(1000 / self.trace_hz)
    }
}

/// What produces an uncontrollable proposition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Set and cleared by the user (GUI buttons, timeline `set`/`clear`).
    User,
    /// A stain on the board, as reported by the simulated camera.
    StainCamera,
    /// The gripper holds the scenario's object (eraser / towel).
    GripperObject,
    /// A person's gesture on the mannequin's back, cleared once the back is wiped.
    Gesture,
    /// The towel is wet: false every drying period, true after dipping and squeezing.
    Towel,
    /// A person is in the robot's workspace.
    Presence,
    /// The pan is hot (temperature model heated by pressing the stove button).
    Pan,
}

impl Source {
    pub(super) const NAMES: &'static [(&'static str, Source)] = &[
        ("user", Source::User),
        ("stain_camera", Source::StainCamera),
        ("gripper_object", Source::GripperObject),
        ("gesture", Source::Gesture),
        ("towel", Source::Towel),
        ("presence", Source::Presence),
        ("pan", Source::Pan),
    ];
}

#[derive(Clone, Debug, Serialize)]
pub struct Uncontrollable {
    pub name: String,
    pub source: Source,
    /// Value at t = 0 (for `user` sources; other sources start from their model's state).
    pub initial: bool,
    /// Setting one member of a group clears the others (radio buttons such as left / right).
    pub group: Option<String>,
}

/// A controllable proposition and the behaviour that makes it true.
#[derive(Clone, Debug, Serialize)]
pub struct BehaviourSpec {
    pub name: String,
    pub kind: BehaviourKind,
}

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum BehaviourKind {
    /// Track a learned nominal motion (DS); true while tracked within `tolerance_m`.
    Track {
        /// The learned motion: a model file (`motions/wipe_left.json` in the file, relative to
        /// the scenario's directory), a shipped one, or one learned in memory (teach mode).
        motion: MotionRef,
        tolerance_m: f64,
    },
    /// STL reach F_[0,t*] ‖x − x*‖ ≤ ε with t* = ‖x(0) − x*‖ / v_u; true once within ε in time.
    Reach {
        target: ReachTarget,
        /// Added to the target point (e.g. a hover height above an object).
        offset_m: [f64; 3],
        epsilon_m: f64,
        v_u_mps: f64,
        /// Gripper action once the target is reached (grasp the eraser, ...).
        gripper: GripperAction,
    },
    /// Cover the detected stain's bounding box with a raster; true when covered.
    Cover {
        stripe_m: f64,
        speed_mps: f64,
        /// Fraction of the box that must be wiped.
        coverage: f64,
    },
    /// Zero reference velocity.
    Hold,
}

/// Where a track behaviour's learned motion comes from.
#[derive(Clone, Debug)]
pub enum MotionRef {
    /// A model file on disk (a scenario loaded from a path).
    File(PathBuf),
    /// A motion embedded in the binary ([`crate::shipped::MOTIONS`]), by its `specs/` path.
    Shipped(&'static str),
    /// A motion learned in this process (teach mode); no file.
    Learned(Arc<rtlplan_motion::LearnedMotion>),
}

impl MotionRef {
    /// Read and validate the motion (`rtlplan-motion`'s versioned JSON format).
    pub fn load(&self) -> Result<rtlplan_motion::LearnedMotion, Error> {
        let block = |e: rtlplan_motion::MotionError| Error::Block {
            block: "motion model",
            message: e.to_string(),
        };
        match self {
            MotionRef::File(p) => rtlplan_motion::model_file::load(p).map_err(block),
            MotionRef::Shipped(rel) => {
                let (name, text) = crate::shipped::motion(rel).ok_or_else(|| Error::Block {
                    block: "motion model",
                    message: format!("`{rel}` is not a shipped motion"),
                })?;
                rtlplan_motion::model_file::from_json(text, name).map_err(block)
            }
            MotionRef::Learned(m) => Ok(m.as_ref().clone()),
        }
    }

    /// How clients see it: the file path, the shipped path, or `learned:<name>`.
    pub fn label(&self) -> String {
        match self {
            MotionRef::File(p) => p.display().to_string(),
            MotionRef::Shipped(rel) => (*rel).to_string(),
            MotionRef::Learned(m) => format!("learned:{}", m.name),
        }
    }
}

impl Serialize for MotionRef {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.label())
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", content = "name", rename_all = "snake_case")]
pub enum ReachTarget {
    /// The start corner of the detected stain's raster.
    Stain,
    /// The scenario's object where it rests (to pick it up).
    Object,
    /// A named point of `[points]`.
    Point(String),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperAction {
    None,
    Close,
    Open,
}

/// A safety set; its CBF must stay ≥ 0 at every tick.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SafetySet {
    /// Stay above the plane through `point_m` with unit `normal`, allowing `depth_m` of
    /// penetration (pressing the eraser into the board): h = nᵀ(x − p) + depth.
    Plane {
        name: String,
        point_m: [f64; 3],
        normal: [f64; 3],
        depth_m: f64,
    },
    /// Stay inside an axis-aligned workspace box.
    Box {
        name: String,
        min_m: [f64; 3],
        max_m: [f64; 3],
    },
    /// Stay outside a sphere; with `follows_person` the centre is the person's hand.
    Sphere {
        name: String,
        center_m: [f64; 3],
        radius_m: f64,
        follows_person: bool,
    },
}

impl SafetySet {
    pub fn name(&self) -> &str {
        match self {
            SafetySet::Plane { name, .. }
            | SafetySet::Box { name, .. }
            | SafetySet::Sphere { name, .. } => name,
        }
    }
}

/// The board the stain appears on: a horizontal rectangle at height `surface_z_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardSpec {
    pub center_m: [f64; 2],
    pub size_m: [f64; 2],
    pub surface_z_m: f64,
}

/// Where things are: the robot crate's scene (support and obstacle solids, graspable objects,
/// floor; simulated, drawn and used for safety), the board the stain appears on, and named
/// points that reach targets and environment models refer to.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SceneSpec {
    pub world: rtlplan_robot::Scene,
    pub board: Option<BoardSpec>,
    pub points: BTreeMap<String, [f64; 3]>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraParams {
    /// Time from a stain's appearance to its detection.
    pub latency_s: f64,
    /// Standard deviation of each bounding-box edge.
    pub noise_m: f64,
}

impl Default for CameraParams {
    fn default() -> Self {
        CameraParams {
            latency_s: 0.3,
            noise_m: 0.004,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StainParams {
    /// Side of a coverage cell.
    pub cell_m: f64,
    /// A cell is wiped when the TCP passes within this radius of it...
    pub wipe_radius_m: f64,
    /// ...while at most this high above the board surface (in contact).
    pub contact_height_m: f64,
    /// The stain is gone once this fraction of its cells is wiped.
    pub clear_fraction: f64,
    /// Height of the tool above the board surface while covering (eraser half-height).
    pub tool_height_m: f64,
}

impl Default for StainParams {
    fn default() -> Self {
        StainParams {
            cell_m: 0.01,
            wipe_radius_m: 0.03,
            contact_height_m: 0.04,
            clear_fraction: 0.95,
            tool_height_m: 0.02,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GripperParams {
    /// A push whose force exceeds this opens the grip: the object drops.
    pub drop_force_n: f64,
    /// Grasping succeeds when the TCP is within this distance of the object.
    pub grasp_radius_m: f64,
}

impl Default for GripperParams {
    fn default() -> Self {
        GripperParams {
            drop_force_n: 25.0,
            grasp_radius_m: 0.04,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TowelParams {
    /// The towel is dry this long after it was last made wet.
    pub dry_period_s: f64,
    /// Named point of the water in the bowl, and the radius within which the towel is dipped.
    pub water_point: String,
    pub dip_radius_m: f64,
    /// Named point where the person squeezes, the radius, and how long the squeeze takes.
    pub squeeze_point: String,
    pub squeeze_radius_m: f64,
    pub squeeze_s: f64,
    /// Wet at t = 0.
    pub initially_wet: bool,
}

impl Default for TowelParams {
    fn default() -> Self {
        TowelParams {
            dry_period_s: 30.0,
            water_point: "water".into(),
            dip_radius_m: 0.06,
            squeeze_point: "squeeze".into(),
            squeeze_radius_m: 0.06,
            squeeze_s: 1.5,
            initially_wet: true,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GestureParams {
    /// The back region; the gesture is cleared after the TCP has wiped inside it this long.
    pub region_min_m: [f64; 3],
    pub region_max_m: [f64; 3],
    pub wipe_s: f64,
}

impl Default for GestureParams {
    fn default() -> Self {
        GestureParams {
            region_min_m: [0.0; 3],
            region_max_m: [0.0; 3],
            wipe_s: 4.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PresenceParams {
    /// Where the person's hand is while they are in the workspace (safety sphere centre).
    pub hand_point: String,
}

impl Default for PresenceParams {
    fn default() -> Self {
        PresenceParams {
            hand_point: "hand".into(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PanParams {
    pub ambient_c: f64,
    pub initial_c: f64,
    /// `hot` becomes true at or above `hot_on_c` and false below `hot_off_c` (hysteresis).
    pub hot_on_c: f64,
    pub hot_off_c: f64,
    /// Newton cooling rate towards ambient (1/s).
    pub cooling_per_s: f64,
    /// Heating rate while the stove is on (°C/s).
    pub heating_c_per_s: f64,
    /// Named point of the stove button, the press radius, and how long the stove stays on.
    pub button_point: String,
    pub button_radius_m: f64,
    pub stove_on_s: f64,
}

impl Default for PanParams {
    fn default() -> Self {
        PanParams {
            ambient_c: 20.0,
            initial_c: 80.0,
            hot_on_c: 75.0,
            hot_off_c: 65.0,
            cooling_per_s: 0.02,
            heating_c_per_s: 8.0,
            button_point: "button".into(),
            button_radius_m: 0.06,
            stove_on_s: 2.0,
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentSpec {
    pub camera: CameraParams,
    pub stain: StainParams,
    pub gripper: GripperParams,
    pub towel: TowelParams,
    pub gesture: GestureParams,
    pub presence: PresenceParams,
    pub pan: PanParams,
}

/// Motion-planner parameters shared by all behaviours (paper §IV-B, §V).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionParams {
    /// Mixing duration Δt on a behaviour switch.
    pub mixing_s: f64,
    /// CLF decay rate (1/s).
    pub alpha_v_per_s: f64,
    /// CBF class-K gain (1/s).
    pub alpha_b_per_s: f64,
    /// Weight of the CLF relaxation η.
    pub lambda: f64,
    /// Cartesian speed limit applied last.
    pub v_max_mps: f64,
}

impl Default for MotionParams {
    fn default() -> Self {
        MotionParams {
            mixing_s: 0.67,
            alpha_v_per_s: 5.0,
            alpha_b_per_s: 5.0,
            lambda: 900.0,
            v_max_mps: 1.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Initial joint configuration (rad), within the Panda's limits...
    pub q0_rad: Option<[f64; 7]>,
    /// ...or the initial TCP position, tool pointing down (solved by IK).
    pub tcp_start_m: Option<[f64; 3]>,
    /// Name of the scene object held in the gripper at t = 0.
    pub holding: Option<String>,
}
