//! The shipped scenarios run from the copies embedded in the binary (from a directory without
//! `specs/`), a scenario file on disk still reads its own model files, and inline scenario
//! text can name only the embedded motions, never a file.

use std::path::{Path, PathBuf};

use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::scenario::{BehaviourKind, MotionRef, specs_dir};
use rtlplan_runtime::{CompiledScenario, Error, Scenario, Timeline, shipped};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rtlplan-runtime-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn track_motions(s: &Scenario) -> Vec<&MotionRef> {
    s.controllable
        .iter()
        .filter_map(|b| match &b.kind {
            BehaviourKind::Track { motion, .. } => Some(motion),
            _ => None,
        })
        .collect()
}

/// One test changes the working directory, so this binary holds only tests that do not care.
#[test]
fn shipped_scenarios_run_from_an_empty_directory() {
    let empty = temp_dir("cwd");
    std::env::set_current_dir(&empty).unwrap();
    assert!(!Path::new("specs").exists());
    for name in shipped::scenario_names() {
        let s = Scenario::shipped(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let motions = track_motions(&s);
        assert!(!motions.is_empty(), "{name}");
        for m in &motions {
            assert!(matches!(m, MotionRef::Shipped(_)), "{name}: {m:?}");
        }
        let model = CompiledScenario::new(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        let t = match shipped::timeline_source(&format!(
            "{name}_fig{}",
            if name == "whiteboard" { 6 } else { 7 }
        )) {
            Some(src) => Timeline::parse(src, "timeline", &s).unwrap(),
            None => Timeline::default(),
        };
        let out = run(
            &model,
            &t,
            &RunOptions {
                duration_s: 3.0,
                seed: 1,
                record_trace: false,
                keep_notifications: false,
            },
        )
        .unwrap();
        assert!(out.summary.sim_seconds >= 3.0);
        // Clients see the shipped path, never a path on the server's disk.
        let d = serde_json::to_value(rtlplan_runtime::session::describe(&model)).unwrap();
        let text = d["behaviours"].to_string();
        assert!(text.contains("\"motions/"), "{text}");
        assert!(!text.contains(&*specs_dir().to_string_lossy()), "{text}");
    }
    assert!(Scenario::shipped("../whiteboard").is_err());
    let e = Scenario::shipped("nosuch").unwrap_err().to_string();
    assert!(e.contains("whiteboard"), "{e}");
}

const WB: &str = include_str!("../../../specs/whiteboard.toml");

fn motion_field_error(e: Error) -> (String, String) {
    match e {
        Error::File(l) => (l.field, l.message),
        e => panic!("expected a located error, got {e}"),
    }
}

#[test]
fn inline_scenarios_name_only_shipped_motions() {
    // As shipped: fine, and the motions are the embedded ones.
    let s = Scenario::parse_inline(WB, "scenario_toml").unwrap();
    assert!(
        track_motions(&s)
            .iter()
            .all(|m| matches!(m, MotionRef::Shipped(_)))
    );
    CompiledScenario::new(&s).unwrap();
    let abs = specs_dir().join("motions/wipe_left.json");
    assert!(abs.is_file());
    for bad in [
        abs.display().to_string(),
        "../motions/wipe_left.json".into(),
        "motions/../../Cargo.toml".into(),
        "/etc/passwd".into(),
        "motions/nosuch.json".into(),
    ] {
        let src = WB.replace("\"motions/wipe_left.json\"", &format!("{bad:?}"));
        assert_ne!(src, WB);
        let (field, message) =
            motion_field_error(Scenario::parse_inline(&src, "scenario_toml").unwrap_err());
        assert_eq!(field, "controllable[0].motion", "{bad}: {message}");
        assert!(message.contains("not a shipped motion"), "{bad}: {message}");
        assert!(
            message.contains("motions/wipe_left.json"),
            "lists the shipped ones: {message}"
        );
    }
    // "./motions/x.json" is the same shipped file.
    let src = WB.replace("\"motions/wipe_left.json\"", "\"./motions/wipe_left.json\"");
    assert!(Scenario::parse_inline(&src, "scenario_toml").is_ok());
}

#[test]
fn scenario_files_read_their_own_models_then_the_shipped_ones() {
    let dir = temp_dir("disk");
    // A scenario copied elsewhere without its motions: falls back to the shipped motions.
    std::fs::write(dir.join("wb.toml"), WB).unwrap();
    let s = Scenario::load(&dir.join("wb.toml")).unwrap();
    assert!(
        track_motions(&s)
            .iter()
            .all(|m| matches!(m, MotionRef::Shipped(_)))
    );
    // With a model file of its own next to it, that file is used (renamed to tell).
    std::fs::create_dir_all(dir.join("motions")).unwrap();
    let own = std::fs::read_to_string(specs_dir().join("motions/wipe_left.json"))
        .unwrap()
        .replacen("\"name\": \"wipe_left\"", "\"name\": \"my_left\"", 1);
    assert!(own.contains("my_left"));
    std::fs::write(dir.join("motions/wipe_left.json"), own).unwrap();
    let s = Scenario::load(&dir.join("wb.toml")).unwrap();
    let m = track_motions(&s);
    assert!(
        matches!(m[0], MotionRef::File(p) if p.starts_with(&dir)),
        "{:?}",
        m[0]
    );
    assert_eq!(m[0].load().unwrap().name, "my_left");
    let model = CompiledScenario::new(&s).unwrap();
    assert_eq!(model.motion.libraries[0].motions()[0].name, "my_left");
    // A file path from a scenario on disk is allowed (the user's own machine)...
    let abs = dir.join("motions/wipe_left.json");
    let src = WB.replace(
        "\"motions/wipe_left.json\"",
        &format!("{:?}", abs.display().to_string()),
    );
    assert!(Scenario::parse(&src, "x.toml", Path::new("/")).is_ok());
    // ...but a missing one is a located error naming the field.
    let src = WB.replace("\"motions/wipe_left.json\"", "\"motions/nosuch.json\"");
    let (field, message) = motion_field_error(Scenario::parse(&src, "x.toml", &dir).unwrap_err());
    assert_eq!(field, "controllable[0].motion");
    assert!(message.contains("not found"), "{message}");
    let _ = std::fs::remove_dir_all(&dir);
}
