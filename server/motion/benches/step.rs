//! One full motion-planner step per behaviour type (goal: under 60 µs), with the closed-form
//! fast path and with clarabel forced, on the board scene with a moving sphere.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use criterion::Criterion;
use nalgebra::Vector3;
use rtlplan_motion::{
    CoverRegion, MotionBehaviour, MotionLibrary, MotionPlanner, Plane, PlannerParams, Scene,
    Sphere, Workspace, model_file,
};

fn library() -> MotionLibrary {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../specs/motions");
    let motions = ["wipe_left", "wipe_right"]
        .iter()
        .map(|n| model_file::load(&dir.join(format!("{n}.json"))).unwrap())
        .collect();
    MotionLibrary::new(motions, PlannerParams::default()).unwrap()
}

/// CPU time of this thread in ns (excludes the time other processes hold the core).
fn cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn main() {
    let lib = library();
    let plane = Plane {
        point_m: Vector3::zeros(),
        normal: Vector3::z(),
        depth_m: 0.005,
    };
    let ws = Workspace {
        min_m: Vector3::new(0.2, -0.6, -0.05),
        max_m: Vector3::new(0.8, 0.6, 0.6),
    };
    let behaviours = [
        ("step_track_under_60us", MotionBehaviour::Track(0)),
        (
            "step_reach_under_60us",
            MotionBehaviour::Reach {
                target_m: Vector3::new(0.5, 0.3, 0.05),
                drift: Some(0),
            },
        ),
        (
            "step_cover_under_60us",
            MotionBehaviour::Cover(CoverRegion {
                x_min_m: 0.4,
                x_max_m: 0.5,
                y_min_m: -0.3,
                y_max_m: -0.15,
                z_m: 0.02,
            }),
        ),
        ("step_hold_under_60us", MotionBehaviour::Hold),
    ];
    let mut c = Criterion::default().configure_from_args();
    for closed in [true, false] {
        for (name, b) in behaviours {
            let mut planner = MotionPlanner::new();
            planner.set_closed_form(closed);
            let mut x = lib.motion(0).unwrap().reference(0.1).pos_m;
            let mut t = 0.0;
            let mut sphere = [Sphere {
                centre_m: Vector3::new(0.45, 0.0, 0.15),
                radius_m: 0.08,
                velocity_mps: Vector3::new(0.0, 0.02, 0.0),
            }];
            let tick = |planner: &mut MotionPlanner,
                        x: &mut Vector3<f64>,
                        t: &mut f64,
                        sphere: &mut [Sphere; 1]| {
                let scene = Scene {
                    plane: Some(plane),
                    workspace: Some(ws),
                    spheres: &sphere[..],
                    clearance: None,
                };
                let out = planner.step(&lib, b, *x, *t, &scene).unwrap();
                *x += out.xdot_ref_mps * 1e-3;
                *t += 1e-3;
                sphere[0].centre_m += sphere[0].velocity_mps * 1e-3;
                if *t > 20.0 {
                    // restart the behaviour periodically so reach/cover stay busy
                    *t = 0.0;
                    *planner = MotionPlanner::new();
                    planner.set_closed_form(closed);
                }
            };
            // own p99 over 20 000 ticks after 1 s of warm-up
            for _ in 0..1000 {
                tick(&mut planner, &mut x, &mut t, &mut sphere);
            }
            let mut ns: Vec<f64> = (0..20_000)
                .map(|_| {
                    let s = Instant::now();
                    tick(&mut planner, &mut x, &mut t, &mut sphere);
                    s.elapsed().as_secs_f64()
                })
                .collect();
            ns.sort_by(f64::total_cmp);
            let label = if closed {
                name.to_string()
            } else {
                format!("{name}_clarabel_only")
            };
            let cpu = cpu_ns().map(|a| {
                for _ in 0..20_000 {
                    tick(&mut planner, &mut x, &mut t, &mut sphere);
                }
                (cpu_ns().unwrap_or(a) - a) as f64 / 20_000.0 / 1e3
            });
            println!(
                "{label}: wall p50 {:.2} µs, p99 {:.2} µs; mean CPU {:.2} µs per step",
                ns[10_000] * 1e6,
                ns[19_800] * 1e6,
                cpu.unwrap_or(f64::NAN)
            );
            c.bench_function(&label, |bch| {
                bch.iter(|| tick(black_box(&mut planner), &mut x, &mut t, &mut sphere))
            });
        }
    }
    c.final_summary();
}
