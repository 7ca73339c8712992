//! The shipped scenarios, their learned motions and timelines, embedded in the binary.
//!
//! Owns the table of files compiled in from `specs/` (so `rtlplan` runs from any directory
//! and in the container without `specs/` next to it) and the lookups by name. A scenario given
//! by path still loads from disk ([`crate::Scenario::load`]); inline scenario text
//! ([`crate::Scenario::parse_inline`]) can name only the motions listed here. Must not parse
//! anything: that is `scenario` / `timeline`'s job. A test checks that this table lists
//! exactly the files in `specs/`, so a new shipped file cannot be forgotten here.

/// `(name, text)` of each shipped scenario (`specs/<name>.toml`), sorted by name.
pub const SCENARIOS: &[(&str, &str)] = &[
    ("cooking", include_str!("../../../specs/cooking.toml")),
    ("mannequin", include_str!("../../../specs/mannequin.toml")),
    ("whiteboard", include_str!("../../../specs/whiteboard.toml")),
];

/// `(path relative to specs/, text)` of each shipped motion model.
pub const MOTIONS: &[(&str, &str)] = &[
    (
        "motions/stir.json",
        include_str!("../../../specs/motions/stir.json"),
    ),
    (
        "motions/wipe_back.json",
        include_str!("../../../specs/motions/wipe_back.json"),
    ),
    (
        "motions/wipe_hands.json",
        include_str!("../../../specs/motions/wipe_hands.json"),
    ),
    (
        "motions/wipe_left.json",
        include_str!("../../../specs/motions/wipe_left.json"),
    ),
    (
        "motions/wipe_legs.json",
        include_str!("../../../specs/motions/wipe_legs.json"),
    ),
    (
        "motions/wipe_right.json",
        include_str!("../../../specs/motions/wipe_right.json"),
    ),
];

/// `(name, text)` of each shipped timeline (`specs/timelines/<name>.toml`).
pub const TIMELINES: &[(&str, &str)] = &[
    (
        "mannequin_fig7",
        include_str!("../../../specs/timelines/mannequin_fig7.toml"),
    ),
    (
        "whiteboard_fig6",
        include_str!("../../../specs/timelines/whiteboard_fig6.toml"),
    ),
];

/// Names of the shipped scenarios, sorted.
pub fn scenario_names() -> Vec<&'static str> {
    SCENARIOS.iter().map(|(n, _)| *n).collect()
}

/// The text of a shipped scenario.
pub fn scenario_source(name: &str) -> Option<&'static str> {
    SCENARIOS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The shipped motion a scenario names (`motions/wipe_left.json`, also `./motions/...`),
/// returned with its canonical name.
pub fn motion(rel: &str) -> Option<(&'static str, &'static str)> {
    let rel = rel.trim_start_matches("./");
    MOTIONS.iter().find(|(n, _)| *n == rel).copied()
}

/// The text of a shipped timeline, by name (`whiteboard_fig6`).
pub fn timeline_source(name: &str) -> Option<&'static str> {
    TIMELINES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn listed(dir: &Path, ext: &str) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .flatten()
            .filter_map(|e| {
                let p = e.path();
                (p.extension()? == ext).then(|| p.file_stem()?.to_str().map(String::from))?
            })
            .collect();
        v.sort();
        v
    }

    /// The embedded copies are the files in specs/, and every file there is embedded.
    #[test]
    fn the_table_is_exactly_specs() {
        let specs = crate::scenario::specs_dir();
        assert_eq!(listed(&specs, "toml"), scenario_names());
        let motions: Vec<String> = MOTIONS
            .iter()
            .map(|(n, _)| {
                n.trim_start_matches("motions/")
                    .trim_end_matches(".json")
                    .to_string()
            })
            .collect();
        assert_eq!(listed(&specs.join("motions"), "json"), motions);
        let timelines: Vec<&str> = TIMELINES.iter().map(|(n, _)| *n).collect();
        assert_eq!(listed(&specs.join("timelines"), "toml"), timelines);
        for (name, text) in SCENARIOS {
            let disk = std::fs::read_to_string(specs.join(format!("{name}.toml"))).unwrap();
            assert_eq!(&disk, text, "{name}");
        }
        for (rel, text) in MOTIONS {
            assert_eq!(
                &std::fs::read_to_string(specs.join(rel)).unwrap(),
                text,
                "{rel}"
            );
        }
    }
}
