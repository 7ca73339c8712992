//! Scenario files (`specs/<name>.toml`): parsed, validated, and located errors.
//!
//! Owns the file schema (documented in `specs/README.md`) and its validation: proposition names
//! and kinds, the formula (parsed, its APs declared), behaviour parameters, safety sets, scene,
//! environment parameters and the robot's initial configuration. Every error names the file,
//! line, column and field. Must not compile the specification or build blocks: that is
//! [`crate::Session`]'s job; a `Scenario` is plain data, cheap to clone and share.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rtlplan_logic::Formula;
use serde::{Deserialize, Serialize};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::error::{Error, Located};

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
    pub rates: Rates,
    pub uncontrollable: Vec<Uncontrollable>,
    pub controllable: Vec<Behaviour>,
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
    const NAMES: &'static [(&'static str, Source)] = &[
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
pub struct Behaviour {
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

/// Where the model files a scenario names may come from.
#[derive(Clone, Debug)]
enum Models<'a> {
    /// From this directory, else from the shipped motions (a scenario file on disk).
    Disk(&'a Path),
    /// Only the shipped motions (inline text from a client, the shipped scenarios).
    ShippedOnly,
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

// ---------------------------------------------------------------------------------------------
// Raw file shapes

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    #[serde(default)]
    description: String,
    formula: Spanned<String>,
    #[serde(default)]
    assume: Vec<Spanned<String>>,
    #[serde(default)]
    rates: Rates,
    #[serde(default)]
    uncontrollable: Vec<RawUncontrollable>,
    #[serde(default)]
    controllable: Vec<RawBehaviour>,
    #[serde(default)]
    safety: Vec<RawSafety>,
    scene: rtlplan_robot::Scene,
    board: Option<BoardSpec>,
    #[serde(default)]
    points: BTreeMap<String, [f64; 3]>,
    #[serde(default)]
    environment: EnvironmentSpec,
    #[serde(default)]
    motion: MotionParams,
    robot: RobotSpec,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUncontrollable {
    name: String,
    source: String,
    #[serde(default)]
    initial: bool,
    group: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBehaviour {
    name: String,
    behaviour: String,
    motion: Option<String>,
    tolerance_m: Option<f64>,
    target: Option<String>,
    offset_m: Option<[f64; 3]>,
    epsilon_m: Option<f64>,
    v_u_mps: Option<f64>,
    gripper: Option<String>,
    stripe_m: Option<f64>,
    speed_mps: Option<f64>,
    coverage: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSafety {
    name: String,
    kind: String,
    point_m: Option<[f64; 3]>,
    normal: Option<[f64; 3]>,
    depth_m: Option<f64>,
    min_m: Option<[f64; 3]>,
    max_m: Option<[f64; 3]>,
    center_m: Option<[f64; 3]>,
    radius_m: Option<f64>,
    #[serde(default)]
    follows_person: bool,
}

// ---------------------------------------------------------------------------------------------
// Locating fields

/// A path into the TOML document, e.g. `controllable[2].epsilon_m`.
#[derive(Clone, Debug, Default)]
pub(crate) struct FieldPath(Vec<Seg>);

#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

impl FieldPath {
    pub(crate) fn key(&self, k: &str) -> FieldPath {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }
    pub(crate) fn index(&self, i: usize) -> FieldPath {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }
    pub(crate) fn root(k: &str) -> FieldPath {
        FieldPath::default().key(k)
    }
    fn display(&self) -> String {
        let mut s = String::new();
        for seg in &self.0 {
            match seg {
                Seg::Key(k) => {
                    if !s.is_empty() {
                        s.push('.');
                    }
                    s.push_str(k);
                }
                Seg::Index(i) => s.push_str(&format!("[{i}]")),
            }
        }
        s
    }

    /// Byte offset of the value at this path (or of its deepest existing ancestor).
    fn offset(&self, doc: &Spanned<DeTable<'_>>) -> Option<usize> {
        let mut best = doc.span().start;
        let mut table: Option<&DeTable<'_>> = Some(doc.get_ref());
        let mut array: Option<&[Spanned<DeValue<'_>>]> = None;
        for seg in &self.0 {
            let value = match seg {
                Seg::Key(k) => {
                    table.and_then(|t| t.iter().find(|(key, _)| key.get_ref() == k).map(|(_, v)| v))
                }
                Seg::Index(i) => array.and_then(|a| a.get(*i)),
            };
            let Some(v) = value else { break };
            best = v.span().start;
            table = None;
            array = None;
            match v.get_ref() {
                DeValue::Table(t) => table = Some(t),
                DeValue::Array(a) => array = Some(a),
                _ => {}
            }
        }
        Some(best)
    }
}

/// Collects the context needed to turn a field path into a [`Located`] error.
pub(crate) struct Locator<'a> {
    pub(crate) file: &'a str,
    pub(crate) src: &'a str,
    doc: Option<Spanned<DeTable<'a>>>,
}

impl<'a> Locator<'a> {
    pub(crate) fn new(file: &'a str, src: &'a str) -> Locator<'a> {
        Locator {
            file,
            src,
            doc: DeTable::parse(src).ok(),
        }
    }

    pub(crate) fn err(&self, path: &FieldPath, message: impl Into<String>) -> Error {
        let off = self.doc.as_ref().and_then(|d| path.offset(d));
        Error::File(Located::at(
            self.file,
            self.src,
            off,
            &path.display(),
            message,
        ))
    }

    pub(crate) fn at_offset(
        &self,
        off: usize,
        path: &FieldPath,
        message: impl Into<String>,
    ) -> Error {
        Error::File(Located::at(
            self.file,
            self.src,
            Some(off),
            &path.display(),
            message,
        ))
    }

    /// A serde/TOML error at its span.
    pub(crate) fn toml(&self, e: &toml::de::Error) -> Error {
        let off = e.span().map(|s| s.start);
        Error::File(Located::at(
            self.file,
            self.src,
            off,
            "",
            e.message().trim().to_string(),
        ))
    }
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn positive(loc: &Locator<'_>, path: &FieldPath, v: f64, what: &str) -> Result<f64, Error> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(loc.err(
            path,
            format!("{what} must be a positive finite number, got {v}"),
        ))
    }
}

pub(crate) fn name_ok(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_lowercase() || c == '_')
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

impl Scenario {
    /// Read and validate a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, Error> {
        let src = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Scenario::parse(&src, &path.display().to_string(), &base)
    }

    /// A shipped scenario by name (`whiteboard`, `mannequin`, `cooking`), from the copy
    /// embedded in the binary (no file is read).
    pub fn shipped(name: &str) -> Result<Scenario, Error> {
        let src = crate::shipped::scenario_source(name).ok_or_else(|| Error::Io {
            path: format!("specs/{name}.toml"),
            message: format!(
                "no shipped scenario named `{name}` (shipped: {})",
                crate::shipped::scenario_names().join(", ")
            ),
        })?;
        Scenario::parse_with(src, &format!("specs/{name}.toml"), Models::ShippedOnly)
    }

    /// Parse and validate scenario text; `file` names it in errors, `base_dir` resolves
    /// relative model paths (falling back to the shipped motions of the same name).
    pub fn parse(src: &str, file: &str, base_dir: &Path) -> Result<Scenario, Error> {
        Scenario::parse_with(src, file, Models::Disk(base_dir))
    }

    /// Parse scenario text from an untrusted client: its `motion` fields may name only the
    /// shipped motions (`motions/wipe_left.json`, ...), never a file; anything else is an
    /// error at `controllable[i].motion`.
    pub fn parse_inline(src: &str, file: &str) -> Result<Scenario, Error> {
        Scenario::parse_with(src, file, Models::ShippedOnly)
    }

    fn parse_with(src: &str, file: &str, models: Models<'_>) -> Result<Scenario, Error> {
        let base_dir = match models {
            Models::Disk(d) => d.to_path_buf(),
            Models::ShippedOnly => PathBuf::new(),
        };
        let loc = Locator::new(file, src);
        let raw: RawScenario = toml::from_str(src).map_err(|e| loc.toml(&e))?;

        if raw.name.trim().is_empty() {
            return Err(loc.err(&FieldPath::root("name"), "the scenario needs a name"));
        }

        // Rates.
        let rp = FieldPath::root("rates");
        let hz = raw.rates.planner_hz;
        if !(200..=1000).contains(&hz) || 1000 % hz != 0 {
            return Err(loc.err(
                &rp.key("planner_hz"),
                format!("planner_hz must divide 1000 and be within [200, 1000] Hz, got {hz}"),
            ));
        }
        let th = raw.rates.trace_hz;
        if th == 0 || th > 1000 || 1000 % th != 0 {
            return Err(loc.err(
                &rp.key("trace_hz"),
                format!("trace_hz must divide 1000, got {th}"),
            ));
        }

        // Propositions.
        let mut names: BTreeMap<String, FieldPath> = BTreeMap::new();
        let mut check_name = |name: &str, path: FieldPath| -> Result<(), Error> {
            if !name_ok(name) {
                return Err(loc.err(
                    &path,
                    format!("proposition name `{name}` must be lower-case letters, digits and `_`, starting with a letter"),
                ));
            }
            if let Some(prev) = names.get(name) {
                return Err(loc.err(
                    &path,
                    format!(
                        "proposition `{name}` is declared twice (first at {})",
                        prev.display()
                    ),
                ));
            }
            names.insert(name.to_string(), path);
            Ok(())
        };
        let mut uncontrollable = Vec::new();
        for (i, u) in raw.uncontrollable.iter().enumerate() {
            let p = FieldPath::root("uncontrollable").index(i);
            check_name(&u.name, p.key("name"))?;
            let source = Source::NAMES
                .iter()
                .find(|(n, _)| *n == u.source)
                .map(|(_, s)| *s)
                .ok_or_else(|| {
                    let known: Vec<&str> = Source::NAMES.iter().map(|(n, _)| *n).collect();
                    loc.err(
                        &p.key("source"),
                        format!(
                            "unknown source `{}`; expected one of {}",
                            u.source,
                            known.join(", ")
                        ),
                    )
                })?;
            uncontrollable.push(Uncontrollable {
                name: u.name.clone(),
                source,
                initial: u.initial,
                group: u.group.clone(),
            });
        }
        for s in [
            Source::StainCamera,
            Source::GripperObject,
            Source::Gesture,
            Source::Towel,
            Source::Presence,
            Source::Pan,
        ] {
            let n = uncontrollable.iter().filter(|u| u.source == s).count();
            if n > 1 {
                let i = uncontrollable
                    .iter()
                    .rposition(|u| u.source == s)
                    .unwrap_or(0);
                return Err(loc.err(
                    &FieldPath::root("uncontrollable").index(i).key("source"),
                    "at most one proposition per environment model source",
                ));
            }
        }

        let mut controllable = Vec::new();
        for (i, b) in raw.controllable.iter().enumerate() {
            let p = FieldPath::root("controllable").index(i);
            check_name(&b.name, p.key("name"))?;
            controllable.push(Behaviour {
                name: b.name.clone(),
                kind: behaviour_kind(&loc, &p, b, &raw.points, &models)?,
            });
        }
        if controllable.is_empty() {
            return Err(loc.err(
                &FieldPath::root("controllable"),
                "a scenario needs at least one controllable proposition",
            ));
        }
        if uncontrollable.len() + controllable.len() > 64 {
            return Err(loc.err(
                &FieldPath::root("controllable"),
                "at most 64 propositions in total",
            ));
        }

        // Formula: parse, then every AP must be declared.
        let fp = FieldPath::root("formula");
        let formula_text = raw.formula.get_ref().clone();
        let content_off = formula_content_offset(src, raw.formula.span().start);
        let (formula_line, formula_col) = crate::error::line_col(src, content_off);
        let formula = rtlplan_logic::parse(&formula_text).map_err(|e| {
            let off = content_off + e.span.start.min(formula_text.len());
            loc.at_offset(
                off,
                &fp,
                format!("formula: expected {}, found {}", e.expected, e.found),
            )
        })?;
        for ap in formula.aps() {
            if !names.contains_key(&ap) {
                return Err(loc.err(
                    &fp,
                    format!("the formula uses `{ap}`, which is not a declared proposition"),
                ));
            }
        }

        // Assumptions: formulas over uncontrollable propositions only (the
        // robot must not be able to falsify them).
        let mut assume = Vec::new();
        let mut assume_text = Vec::new();
        for (i, a) in raw.assume.iter().enumerate() {
            let p = FieldPath::root("assume").index(i);
            let text = a.get_ref().clone();
            let off = formula_content_offset(src, a.span().start);
            let f = rtlplan_logic::parse(&text).map_err(|e| {
                loc.at_offset(
                    off + e.span.start.min(text.len()),
                    &p,
                    format!("assumption: expected {}, found {}", e.expected, e.found),
                )
            })?;
            for ap in f.aps() {
                if !uncontrollable.iter().any(|u| u.name == ap) {
                    return Err(loc.err(
                        &p,
                        format!(
                            "the assumption uses `{ap}`, which is not an uncontrollable proposition (assumptions may only constrain the environment)"
                        ),
                    ));
                }
            }
            assume.push(f);
            assume_text.push(text);
        }

        // Safety sets.
        let mut safety = Vec::new();
        for (i, s) in raw.safety.iter().enumerate() {
            let p = FieldPath::root("safety").index(i);
            safety.push(safety_set(&loc, &p, s)?);
        }

        // Scene.
        for (name, pt) in &raw.points {
            if !finite3(pt) {
                return Err(loc.err(
                    &FieldPath::root("points").key(name),
                    "point coordinates must be finite",
                ));
            }
        }
        raw.scene
            .validate()
            .map_err(|e| loc.err(&FieldPath::root("scene"), e.to_string()))?;
        if let Some(b) = &raw.board
            && (b.size_m.iter().any(|s| !(s.is_finite() && *s > 0.0)) || !b.surface_z_m.is_finite())
        {
            return Err(loc.err(
                &FieldPath::root("board"),
                "board size must be positive and its height finite",
            ));
        }
        if let Some(h) = &raw.robot.holding
            && !raw.scene.objects.iter().any(|o| &o.name == h)
        {
            return Err(loc.err(
                &FieldPath::root("robot").key("holding"),
                format!("`{h}` is not an object of [[scene.objects]]"),
            ));
        }

        // Sources need their scene parts.
        let env = &raw.environment;
        let ep = FieldPath::root("environment");
        let need_point = |name: &str, path: FieldPath| -> Result<(), Error> {
            if raw.points.contains_key(name) {
                Ok(())
            } else {
                Err(loc.err(
                    &path,
                    format!("names point `{name}`, which is not in [points]"),
                ))
            }
        };
        for (i, u) in uncontrollable.iter().enumerate() {
            let up = FieldPath::root("uncontrollable").index(i).key("source");
            match u.source {
                Source::StainCamera => {
                    if raw.board.is_none() {
                        return Err(loc.err(&up, "a stain_camera source needs a [board]"));
                    }
                    positive(
                        &loc,
                        &ep.key("stain").key("cell_m"),
                        env.stain.cell_m,
                        "cell_m",
                    )?;
                    if !(env.camera.latency_s >= 0.0 && env.camera.noise_m >= 0.0) {
                        return Err(
                            loc.err(&ep.key("camera"), "camera latency and noise must be ≥ 0")
                        );
                    }
                }
                Source::GripperObject => {
                    if raw.robot.holding.is_none() {
                        return Err(loc.err(
                            &up,
                            "a gripper_object source needs [robot] holding = \"<object>\"",
                        ));
                    }
                }
                Source::Towel => {
                    need_point(&env.towel.water_point, ep.key("towel").key("water_point"))?;
                    need_point(
                        &env.towel.squeeze_point,
                        ep.key("towel").key("squeeze_point"),
                    )?;
                    positive(
                        &loc,
                        &ep.key("towel").key("dry_period_s"),
                        env.towel.dry_period_s,
                        "dry_period_s",
                    )?;
                }
                Source::Presence => {
                    need_point(
                        &env.presence.hand_point,
                        ep.key("presence").key("hand_point"),
                    )?;
                }
                Source::Pan => {
                    need_point(&env.pan.button_point, ep.key("pan").key("button_point"))?;
                    if env.pan.hot_off_c > env.pan.hot_on_c {
                        return Err(loc.err(
                            &ep.key("pan").key("hot_off_c"),
                            "hot_off_c must not exceed hot_on_c",
                        ));
                    }
                }
                Source::Gesture => {
                    let g = &env.gesture;
                    if (0..3).any(|k| g.region_min_m[k] >= g.region_max_m[k]) {
                        return Err(loc.err(
                            &ep.key("gesture"),
                            "region_min_m must be below region_max_m on every axis",
                        ));
                    }
                }
                Source::User => {}
            }
        }
        for (i, b) in controllable.iter().enumerate() {
            let p = FieldPath::root("controllable").index(i);
            match &b.kind {
                BehaviourKind::Reach {
                    target: ReachTarget::Stain,
                    ..
                }
                | BehaviourKind::Cover { .. }
                    if raw.board.is_none() =>
                {
                    return Err(loc.err(&p, "stain behaviours need a [board]"));
                }
                BehaviourKind::Reach {
                    target: ReachTarget::Object,
                    ..
                } if raw.robot.holding.is_none() => {
                    return Err(loc.err(
                        &p.key("target"),
                        "target `object` needs [robot] holding = \"<object>\"",
                    ));
                }
                _ => {}
            }
        }

        // Motion parameters and the robot.
        let mp = FieldPath::root("motion");
        let m = &raw.motion;
        if !(m.mixing_s.is_finite() && m.mixing_s >= 0.0) {
            return Err(loc.err(&mp.key("mixing_s"), "mixing_s must be ≥ 0"));
        }
        positive(
            &loc,
            &mp.key("alpha_v_per_s"),
            m.alpha_v_per_s,
            "alpha_v_per_s",
        )?;
        positive(
            &loc,
            &mp.key("alpha_b_per_s"),
            m.alpha_b_per_s,
            "alpha_b_per_s",
        )?;
        positive(&loc, &mp.key("lambda"), m.lambda, "lambda")?;
        positive(&loc, &mp.key("v_max_mps"), m.v_max_mps, "v_max_mps")?;
        let rp = FieldPath::root("robot");
        match (&raw.robot.q0_rad, &raw.robot.tcp_start_m) {
            (Some(q0), None) => {
                // Panda joint limits (PANDA.md §2).
                const Q_MIN: [f64; 7] = [
                    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
                ];
                const Q_MAX: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
                for (j, q) in q0.iter().enumerate() {
                    if !q.is_finite() || *q < Q_MIN[j] || *q > Q_MAX[j] {
                        return Err(loc.err(
                            &rp.key("q0_rad").index(j),
                            format!(
                                "joint {} at {q} rad is outside [{}, {}]",
                                j + 1,
                                Q_MIN[j],
                                Q_MAX[j]
                            ),
                        ));
                    }
                }
            }
            (None, Some(x)) => {
                if !finite3(x) {
                    return Err(loc.err(&rp.key("tcp_start_m"), "must be finite"));
                }
            }
            _ => return Err(loc.err(&rp, "give exactly one of q0_rad and tcp_start_m")),
        }

        Ok(Scenario {
            name: raw.name,
            description: raw.description,
            file: file.to_string(),
            base_dir,
            formula_text,
            formula,
            assume_text,
            assume,
            formula_at: (content_off, formula_line, formula_col),
            rates: raw.rates,
            uncontrollable,
            controllable,
            safety,
            scene: SceneSpec {
                world: raw.scene,
                board: raw.board,
                points: raw.points,
            },
            environment: raw.environment,
            motion: raw.motion,
            robot: raw.robot,
        })
    }

    /// All propositions in automaton order: uncontrollable first, then controllable.
    pub fn ap_names(&self) -> Vec<String> {
        self.uncontrollable
            .iter()
            .map(|u| u.name.clone())
            .chain(self.controllable.iter().map(|b| b.name.clone()))
            .collect()
    }

    pub fn uncontrollable_id(&self, name: &str) -> Option<u16> {
        self.uncontrollable
            .iter()
            .position(|u| u.name == name)
            .map(|i| i as u16)
    }

    pub fn controllable_id(&self, name: &str) -> Option<u16> {
        self.controllable
            .iter()
            .position(|b| b.name == name)
            .map(|i| i as u16)
    }

    /// The index of the first uncontrollable proposition with this source.
    pub fn source_id(&self, source: Source) -> Option<u16> {
        self.uncontrollable
            .iter()
            .position(|u| u.source == source)
            .map(|i| i as u16)
    }

    pub fn point(&self, name: &str) -> Option<[f64; 3]> {
        self.scene.points.get(name).copied()
    }
}

/// The repository's `specs/` directory at build time (tests and benches; the binary uses the
/// embedded copies, [`crate::shipped`]).
pub fn specs_dir() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs");
    p.canonicalize().unwrap_or(p)
}

/// Offset of the first character of a TOML string's content given the offset of its quote.
fn formula_content_offset(src: &str, quote: usize) -> usize {
    let rest = &src[quote.min(src.len())..];
    if rest.starts_with("\"\"\"") || rest.starts_with("'''") {
        let after = quote + 3;
        if src[after..].starts_with("\r\n") {
            after + 2
        } else if src[after..].starts_with('\n') {
            after + 1
        } else {
            after
        }
    } else {
        quote + 1
    }
}

fn behaviour_kind(
    loc: &Locator<'_>,
    p: &FieldPath,
    b: &RawBehaviour,
    points: &BTreeMap<String, [f64; 3]>,
    models: &Models<'_>,
) -> Result<BehaviourKind, Error> {
    let unexpected = |field: &str, present: bool| -> Result<(), Error> {
        if present {
            Err(loc.err(
                &p.key(field),
                format!("`{field}` does not apply to a `{}` behaviour", b.behaviour),
            ))
        } else {
            Ok(())
        }
    };
    match b.behaviour.as_str() {
        "track" => {
            let motion = b.motion.as_ref().ok_or_else(|| {
                loc.err(
                    &p.key("motion"),
                    "a track behaviour needs `motion` (a model file under motions/)",
                )
            })?;
            unexpected("target", b.target.is_some())?;
            unexpected("stripe_m", b.stripe_m.is_some())?;
            let shipped = || crate::shipped::motion(motion).map(|(n, _)| MotionRef::Shipped(n));
            let known = || {
                crate::shipped::MOTIONS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let motion = match models {
                Models::Disk(dir) => {
                    let path = dir.join(motion);
                    if path.is_file() {
                        MotionRef::File(path)
                    } else {
                        shipped().ok_or_else(|| {
                            loc.err(
                                &p.key("motion"),
                                format!(
                                    "motion model `{}` not found (nor a shipped motion: {})",
                                    path.display(),
                                    known()
                                ),
                            )
                        })?
                    }
                }
                Models::ShippedOnly => shipped().ok_or_else(|| {
                    loc.err(
                        &p.key("motion"),
                        format!(
                            "`{motion}` is not a shipped motion; this scenario may only name {}",
                            known()
                        ),
                    )
                })?,
            };
            Ok(BehaviourKind::Track {
                motion,
                tolerance_m: positive(
                    loc,
                    &p.key("tolerance_m"),
                    b.tolerance_m.unwrap_or(0.03),
                    "tolerance_m",
                )?,
            })
        }
        "reach" => {
            unexpected("motion", b.motion.is_some())?;
            unexpected("stripe_m", b.stripe_m.is_some())?;
            let t = b.target.as_deref().ok_or_else(|| {
                loc.err(
                    &p.key("target"),
                    "a reach behaviour needs `target` (stain, object, or a point name)",
                )
            })?;
            let target = match t {
                "stain" => ReachTarget::Stain,
                "object" => ReachTarget::Object,
                name if points.contains_key(name) => ReachTarget::Point(name.to_string()),
                name => {
                    return Err(loc.err(
                        &p.key("target"),
                        format!("unknown target `{name}`: expected stain, object, or a name from [points]"),
                    ));
                }
            };
            let offset_m = b.offset_m.unwrap_or([0.0; 3]);
            if !finite3(&offset_m) {
                return Err(loc.err(&p.key("offset_m"), "offset must be finite"));
            }
            let gripper = match b.gripper.as_deref().unwrap_or("none") {
                "none" => GripperAction::None,
                "close" => GripperAction::Close,
                "open" => GripperAction::Open,
                other => {
                    return Err(loc.err(
                        &p.key("gripper"),
                        format!("unknown gripper action `{other}`; expected none, close or open"),
                    ));
                }
            };
            Ok(BehaviourKind::Reach {
                target,
                offset_m,
                epsilon_m: positive(
                    loc,
                    &p.key("epsilon_m"),
                    b.epsilon_m.unwrap_or(0.05),
                    "epsilon_m",
                )?,
                v_u_mps: positive(loc, &p.key("v_u_mps"), b.v_u_mps.unwrap_or(0.2), "v_u_mps")?,
                gripper,
            })
        }
        "cover" => {
            unexpected("motion", b.motion.is_some())?;
            unexpected("target", b.target.is_some())?;
            let coverage = b.coverage.unwrap_or(0.95);
            if !(coverage > 0.0 && coverage <= 1.0) {
                return Err(loc.err(
                    &p.key("coverage"),
                    format!("coverage must be within (0, 1], got {coverage}"),
                ));
            }
            Ok(BehaviourKind::Cover {
                stripe_m: positive(
                    loc,
                    &p.key("stripe_m"),
                    b.stripe_m.unwrap_or(0.04),
                    "stripe_m",
                )?,
                speed_mps: positive(
                    loc,
                    &p.key("speed_mps"),
                    b.speed_mps.unwrap_or(0.1),
                    "speed_mps",
                )?,
                coverage,
            })
        }
        "hold" => Ok(BehaviourKind::Hold),
        other => Err(loc.err(
            &p.key("behaviour"),
            format!("unknown behaviour `{other}`; expected track, reach, cover or hold"),
        )),
    }
}

fn safety_set(loc: &Locator<'_>, p: &FieldPath, s: &RawSafety) -> Result<SafetySet, Error> {
    let need3 = |v: Option<[f64; 3]>, field: &str| -> Result<[f64; 3], Error> {
        let v = v.ok_or_else(|| {
            loc.err(
                &p.key(field),
                format!("a `{}` safety set needs `{field}`", s.kind),
            )
        })?;
        if finite3(&v) {
            Ok(v)
        } else {
            Err(loc.err(&p.key(field), "must be finite"))
        }
    };
    match s.kind.as_str() {
        "plane" => {
            let n = need3(s.normal, "normal")?;
            let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if norm < 1e-9 {
                return Err(loc.err(&p.key("normal"), "the normal must not be zero"));
            }
            let depth_m = s.depth_m.unwrap_or(0.0);
            if !(depth_m.is_finite() && depth_m >= 0.0) {
                return Err(loc.err(&p.key("depth_m"), "depth_m must be ≥ 0"));
            }
            Ok(SafetySet::Plane {
                name: s.name.clone(),
                point_m: need3(s.point_m, "point_m")?,
                normal: [n[0] / norm, n[1] / norm, n[2] / norm],
                depth_m,
            })
        }
        "box" => {
            let min_m = need3(s.min_m, "min_m")?;
            let max_m = need3(s.max_m, "max_m")?;
            if (0..3).any(|k| min_m[k] >= max_m[k]) {
                return Err(loc.err(&p.key("max_m"), "max_m must exceed min_m on every axis"));
            }
            Ok(SafetySet::Box {
                name: s.name.clone(),
                min_m,
                max_m,
            })
        }
        "sphere" => Ok(SafetySet::Sphere {
            name: s.name.clone(),
            center_m: need3(s.center_m, "center_m")?,
            radius_m: positive(
                loc,
                &p.key("radius_m"),
                s.radius_m.unwrap_or(f64::NAN),
                "radius_m",
            )?,
            follows_person: s.follows_person,
        }),
        other => Err(loc.err(
            &p.key("kind"),
            format!("unknown safety set `{other}`; expected plane, box or sphere"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
name = "tiny"
formula = "G(hot -> F stir) & G(!hot -> F press)"

[[uncontrollable]]
name = "hot"
source = "user"
initial = true

[[controllable]]
name = "stir"
behaviour = "hold"

[[controllable]]
name = "press"
behaviour = "reach"
target = "button"

[points]
button = [0.5, 0.2, 0.1]

[scene]
name = "tiny"
solids = []
objects = []
floor_z_m = -0.9

[robot]
q0_rad = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
"#;

    fn parse(src: &str) -> Result<Scenario, Error> {
        Scenario::parse(src, "tiny.toml", Path::new("."))
    }

    fn located(src: &str) -> Located {
        match parse(src) {
            Err(Error::File(l)) => l,
            other => panic!("expected a located error, got {other:?}"),
        }
    }

    #[test]
    fn minimal_scenario_parses() {
        let s = parse(MINIMAL).unwrap();
        assert_eq!(s.ap_names(), vec!["hot", "stir", "press"]);
        assert_eq!(s.rates.planner_hz, 500);
        match &s.controllable[1].kind {
            BehaviourKind::Reach {
                target,
                epsilon_m,
                v_u_mps,
                ..
            } => {
                assert_eq!(target, &ReachTarget::Point("button".into()));
                assert_eq!(*epsilon_m, 0.05);
                assert_eq!(*v_u_mps, 0.2);
            }
            k => panic!("{k:?}"),
        }
    }

    #[test]
    fn bad_epsilon_points_at_its_line_and_field() {
        let src = MINIMAL.replace(
            "target = \"button\"",
            "target = \"button\"\nepsilon_m = -1.0",
        );
        let l = located(&src);
        assert_eq!(l.field, "controllable[1].epsilon_m");
        let line = src
            .lines()
            .position(|x| x.starts_with("epsilon_m"))
            .unwrap()
            + 1;
        assert_eq!(l.line, line);
        assert!(l.message.contains("positive"), "{l}");
    }

    #[test]
    fn unknown_field_is_a_located_toml_error() {
        let src = MINIMAL.replace("initial = true", "initial = true\ncolour = \"red\"");
        let l = located(&src);
        let line = src.lines().position(|x| x.starts_with("colour")).unwrap() + 1;
        assert_eq!(l.line, line, "{l}");
        assert!(l.message.contains("colour"), "{l}");
    }

    #[test]
    fn undeclared_ap_in_formula_is_reported() {
        let src = MINIMAL.replace("F press)", "F pres)");
        let l = located(&src);
        assert_eq!(l.field, "formula");
        assert!(l.message.contains("`pres`"), "{l}");
    }

    #[test]
    fn formula_syntax_error_points_into_the_formula() {
        let src = MINIMAL.replace("G(hot -> F stir)", "G(hot -> F stir))");
        let l = located(&src);
        assert_eq!(l.field, "formula");
        assert_eq!(l.line, 3);
        assert!(l.col > 10, "{l}");
    }

    #[test]
    fn unknown_target_and_source_and_duplicate_names() {
        let l = located(&MINIMAL.replace("target = \"button\"", "target = \"buton\""));
        assert_eq!(l.field, "controllable[1].target");
        assert!(l.message.contains("buton"));
        let l = located(&MINIMAL.replace("source = \"user\"", "source = \"telepathy\""));
        assert_eq!(l.field, "uncontrollable[0].source");
        let l = located(&MINIMAL.replace("name = \"press\"", "name = \"stir\""));
        assert_eq!(l.field, "controllable[1].name");
        assert!(l.message.contains("twice"));
    }

    #[test]
    fn planner_rate_and_joint_limits_are_checked() {
        let l = located(&format!("{MINIMAL}\n[rates]\nplanner_hz = 100\n"));
        assert_eq!(l.field, "rates.planner_hz");
        let l = located(&MINIMAL.replace("-2.356", "0.5"));
        assert_eq!(l.field, "robot.q0_rad[3]");
    }

    #[test]
    fn nan_in_numbers_is_rejected() {
        let l = located(&MINIMAL.replace("button = [0.5, 0.2, 0.1]", "button = [0.5, nan, 0.1]"));
        assert_eq!(l.field, "points.button");
    }
}
