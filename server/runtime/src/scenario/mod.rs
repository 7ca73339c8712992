//! Scenario files (`specs/<name>.toml`): read, validated, errors located.
//!
//! Owns the scenario file format (documented in `specs/README.md`), in one file per concept:
//! [`schema`] (what a validated [`Scenario`] is), `raw` (the file's shapes as serde reads
//! them), `validate` (every rule, each error at file:line:column and field) and `locate`
//! (TOML field paths to positions, shared with timeline files). This file holds the ways in
//! (a file, a shipped name, text) and the lookups on a scenario. Must not compile the
//! specification or build blocks: that is [`crate::compile`]'s and [`crate::Session`]'s
//! job; a `Scenario` is plain data, cheap to clone and share.

use std::path::{Path, PathBuf};

use crate::diagnostics::Where;
use crate::error::Error;

mod locate;
mod raw;
pub mod schema;
mod validate;

pub(crate) use locate::{FieldPath, Locator};
pub use schema::*;
use validate::Models;
pub(crate) use validate::name_ok;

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
        validate::parse(src, &format!("specs/{name}.toml"), Models::ShippedOnly)
    }

    /// Parse and validate scenario text; `file` names it in errors, `base_dir` resolves
    /// relative model paths (falling back to the shipped motions of the same name).
    pub fn parse(src: &str, file: &str, base_dir: &Path) -> Result<Scenario, Error> {
        validate::parse(src, file, Models::Disk(base_dir))
    }

    /// Parse scenario text from an untrusted client: its `motion` fields may name only the
    /// shipped motions (`motions/wipe_left.json`, ...), never a file; anything else is an
    /// error at `controllable[i].motion`.
    pub fn parse_inline(src: &str, file: &str) -> Result<Scenario, Error> {
        validate::parse(src, file, Models::ShippedOnly)
    }

    /// The formula located in the file: spans of a check of `formula_text` then point into
    /// the TOML text.
    pub fn formula_where(&self) -> Where<'_> {
        let (offset, line, column) = self.formula_at;
        Where {
            file: &self.file,
            field: Some("formula"),
            formula: &self.formula_text,
            offset,
            line,
            column,
        }
    }

    /// A problem with the field at `path` (`safety[4]`, `controllable[1].motion`) found after
    /// validation, located in this scenario's file like the validator's own errors.
    pub(crate) fn field_error(&self, path: &FieldPath, message: impl Into<String>) -> Error {
        Locator::new(&self.file, &self.source).err(path, message)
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
    /// The exclusive groups of uncontrollables (members in declaration order; setting one
    /// clears the others), groups with at least two members, in order of first appearance.
    pub fn exclusive_groups(&self) -> Vec<Vec<String>> {
        let mut groups: Vec<(&str, Vec<String>)> = Vec::new();
        for u in &self.uncontrollable {
            let Some(g) = &u.group else { continue };
            match groups.iter_mut().find(|(n, _)| n == g) {
                Some((_, m)) => m.push(u.name.clone()),
                None => groups.push((g, vec![u.name.clone()])),
            }
        }
        groups
            .into_iter()
            .map(|(_, m)| m)
            .filter(|m| m.len() > 1)
            .collect()
    }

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Located;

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
