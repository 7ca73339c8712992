//! The shipped URDF and the loader's error reporting: joint names, limits, merged inertias,
//! browser-safe visuals, and malformed inputs reported (never panicking) with what and where.

use rtlplan_robot::model::{LoadOptions, PANDA_URDF};
use rtlplan_robot::{Model, ModelError};

#[test]
fn shipped_urdf_has_the_panda_joints_limits_and_masses() {
    let m = Model::panda().unwrap();
    let names: Vec<&str> = m.joint_names.iter().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "panda_joint1",
            "panda_joint2",
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7"
        ]
    );
    assert_eq!(
        m.q_max_rad.as_slice(),
        &[2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    );
    assert_eq!(
        m.q_min_rad.as_slice(),
        &[
            -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973
        ]
    );
    assert_eq!(
        m.v_max_rad_per_s.as_slice(),
        &[2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
    );
    assert_eq!(
        m.tau_max_nm.as_slice(),
        &[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    );
    // Arm links 16.062 kg (PANDA.md §3.1) + hand 0.73 + fingers 2 × 0.015.
    let arm = Model::panda_arm_only().unwrap();
    assert!((arm.moving_mass_kg() - 16.062).abs() < 1e-3);
    assert!((m.moving_mass_kg() - arm.moving_mass_kg() - 0.76).abs() < 1e-9);
    let f = m.fingers.unwrap();
    assert_eq!((f.max_opening_m, f.speed_m_per_s), (0.04, 0.2));
    assert_eq!(m.tip_frame, "panda_hand_tcp");
    assert!(
        (m.tip_placement.trans - nalgebra::Vector3::new(0.0, 0.0, 0.107 + 0.1034)).norm() < 1e-12
    );
}

#[test]
fn visuals_are_standard_primitives_only() {
    let robot = urdf_rs::read_from_string(PANDA_URDF).unwrap();
    let mut count = 0;
    for l in &robot.links {
        for v in &l.visual {
            count += 1;
            match &v.geometry {
                urdf_rs::Geometry::Box { .. }
                | urdf_rs::Geometry::Cylinder { .. }
                | urdf_rs::Geometry::Sphere { .. } => {}
                other => panic!("link {}: non-standard or mesh visual {other:?}", l.name),
            }
        }
    }
    assert!(count >= 20, "only {count} visuals");
    assert!(!PANDA_URDF.contains("<mesh") && !PANDA_URDF.contains("<capsule"));
}

fn load(text: &str) -> Result<Model, ModelError> {
    Model::from_urdf_str(text, &LoadOptions::default())
}

#[test]
fn malformed_urdfs_are_reported_with_what_and_where() {
    assert!(matches!(
        load("<robot name='x'><link"),
        Err(ModelError::Parse(_))
    ));
    assert!(matches!(load("not xml at all"), Err(ModelError::Parse(_))));

    let bad_mass = PANDA_URDF.replacen("<mass value=\"3.228604\"/>", "<mass value=\"-1\"/>", 1);
    match load(&bad_mass) {
        Err(ModelError::InvalidValue { element, field, .. }) => {
            assert_eq!(element, "link `panda_link3`");
            assert_eq!(field, "mass");
        }
        other => panic!("{other:?}"),
    }
    let nan_mass = PANDA_URDF.replacen("<mass value=\"3.228604\"/>", "<mass value=\"NaN\"/>", 1);
    assert!(matches!(
        load(&nan_mass),
        Err(ModelError::InvalidValue { field: "mass", .. })
    ));

    let bad_inertia = PANDA_URDF.replacen("ixx=\"3.7242e-02\"", "ixx=\"-3.7242e-02\"", 1);
    let e = load(&bad_inertia).unwrap_err();
    assert!(
        e.to_string().contains("panda_link3") && e.to_string().contains("inertia"),
        "{e}"
    );

    let bad_limits = PANDA_URDF.replacen(
        "<limit lower=\"-3.0718\" upper=\"-0.0698\"",
        "<limit lower=\"1.0\" upper=\"-0.0698\"",
        1,
    );
    let e = load(&bad_limits).unwrap_err();
    assert!(e.to_string().contains("panda_joint4"), "{e}");

    let unknown = PANDA_URDF.replacen("<child link=\"panda_link5\"/>", "<child link=\"nope\"/>", 1);
    assert_eq!(
        load(&unknown).unwrap_err(),
        ModelError::UnknownLink {
            joint: "panda_joint5".into(),
            link: "nope".into()
        }
    );

    let six = PANDA_URDF.replacen(
        "<joint name=\"panda_joint7\" type=\"revolute\">",
        "<joint name=\"panda_joint7\" type=\"fixed\">",
        1,
    );
    assert_eq!(
        load(&six).unwrap_err(),
        ModelError::JointCount {
            found: 6,
            expected: 7
        }
    );

    let floating = PANDA_URDF.replacen(
        "<joint name=\"panda_joint3\" type=\"revolute\">",
        "<joint name=\"panda_joint3\" type=\"floating\">",
        1,
    );
    assert!(
        matches!(load(&floating), Err(ModelError::UnsupportedJoint { joint, .. }) if joint == "panda_joint3")
    );

    let zero_axis = PANDA_URDF.replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>", 1);
    assert!(matches!(
        load(&zero_axis),
        Err(ModelError::InvalidValue { field: "axis", .. })
    ));

    let missing = Model::from_urdf_str(
        PANDA_URDF,
        &LoadOptions {
            tip_frame: "panda_tool".into(),
            exclude_subtrees: vec![],
        },
    );
    assert_eq!(
        missing.unwrap_err(),
        ModelError::MissingFrame {
            frame: "panda_tool".into()
        }
    );

    let not_last = Model::from_urdf_str(
        PANDA_URDF,
        &LoadOptions {
            tip_frame: "panda_link3".into(),
            exclude_subtrees: vec![],
        },
    );
    assert!(matches!(
        not_last,
        Err(ModelError::FrameNotOnLastBody { .. })
    ));

    let two_roots = PANDA_URDF.replacen(
        "<link name=\"panda_link8\"/>",
        "<link name=\"panda_link8\"/><link name=\"stray\"/>",
        1,
    );
    assert!(
        matches!(load(&two_roots), Err(ModelError::SeveralRoots(r)) if r.contains(&"stray".to_string()))
    );

    let dup = PANDA_URDF.replacen(
        "<link name=\"panda_link8\"/>",
        "<link name=\"panda_link8\"/><link name=\"panda_link8\"/>",
        1,
    );
    assert!(matches!(
        load(&dup),
        Err(ModelError::Duplicate { kind: "link", .. })
    ));
}
