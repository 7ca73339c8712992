//! The scenario file's validation: raw shapes ([`super::raw`]) to a [`Scenario`], with every
//! rule of the format (proposition names and kinds, the formula parsed with its APs
//! declared, assumptions over uncontrollables only, behaviour parameters, safety sets, scene,
//! environment and robot) and an error at file:line:column and field for each.
//!
//! Owns the rules. Must not compile the specification (that is [`crate::compile`]) or build
//! blocks.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::locate::{FieldPath, Locator};
use super::raw::{RawBehaviour, RawSafety, RawScenario};
use super::schema::*;
use crate::error::Error;

/// Where the model files a scenario names may come from.
#[derive(Clone, Debug)]
pub(super) enum Models<'a> {
    /// From this directory, else from the shipped motions (a scenario file on disk).
    Disk(&'a Path),
    /// Only the shipped motions (inline text from a client, the shipped scenarios).
    ShippedOnly,
}

pub(super) fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

pub(super) fn positive(
    loc: &Locator<'_>,
    path: &FieldPath,
    v: f64,
    what: &str,
) -> Result<f64, Error> {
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

/// Parse and validate scenario text (every check of the format, every error located).
pub(super) fn parse(src: &str, file: &str, models: Models<'_>) -> Result<Scenario, Error> {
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
        controllable.push(BehaviourSpec {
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
                    return Err(loc.err(&ep.key("camera"), "camera latency and noise must be ≥ 0"));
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
        source: src.into(),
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
