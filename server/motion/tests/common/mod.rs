//! Shared helpers: small learned motions and a board scene.
#![allow(dead_code)]

use nalgebra::Vector3;
use rtlplan_motion::{Demo, LearnOptions, LearnedMotion, MotionKind, Plane, Workspace, learn};

/// One loop: an ellipse on the board with a speed that varies along the loop.
pub fn ellipse_motion(
    name: &str,
    centre: Vector3<f64>,
    ax: f64,
    ay: f64,
    period_s: f64,
) -> LearnedMotion {
    let n = 200;
    let t_s: Vec<f64> = (0..n)
        .map(|k| period_s * k as f64 / (n - 1) as f64)
        .collect();
    let pos_m = t_s
        .iter()
        .map(|&t| {
            let u = t / period_s;
            let th =
                2.0 * std::f64::consts::PI * (u + 0.05 * (2.0 * std::f64::consts::PI * u).sin());
            centre + Vector3::new(ax * th.cos(), ay * th.sin(), 0.0)
        })
        .collect();
    let (m, _) = learn(
        name,
        &[Demo::new(t_s, pos_m)],
        &LearnOptions::new(MotionKind::Periodic),
        &mut |_| {},
    )
    .unwrap();
    m
}

pub fn board_plane() -> Plane {
    Plane {
        point_m: Vector3::zeros(),
        normal: Vector3::z(),
        depth_m: 0.0,
    }
}

pub fn workspace() -> Workspace {
    Workspace {
        min_m: Vector3::new(0.2, -0.6, -0.05),
        max_m: Vector3::new(0.8, 0.6, 0.6),
    }
}

/// The authors' demonstrations folder (`rtlplan_testdata`), or None (the test skips).
pub fn shared_demos_dir() -> Option<std::path::PathBuf> {
    rtlplan_testdata::path("demos")
}
