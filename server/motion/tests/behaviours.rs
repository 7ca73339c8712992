//! Closed-loop behaviour tests on a kinematic (single-integrator, 1 ms) simulation:
//! safety under pushes, STL deadlines, tracking after a perturbation, coverage, mixing.

#![allow(clippy::field_reassign_with_default)]

mod common;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_motion::Clearance;
use rtlplan_motion::planner::Events;
use rtlplan_motion::transit::Unobstructed;
use rtlplan_motion::{
    CoverRegion, MotionBehaviour, MotionLibrary, MotionPlanner, PlannerParams, Scene, Sphere,
};

const DT: f64 = 1e-3;

fn library(params: PlannerParams) -> MotionLibrary {
    let a = common::ellipse_motion("left", Vector3::new(0.45, -0.28, 0.02), 0.12, 0.16, 6.0);
    let b = common::ellipse_motion("right", Vector3::new(0.45, 0.28, 0.02), 0.10, 0.15, 5.0);
    MotionLibrary::new(vec![a, b], params).unwrap()
}

fn rand_vec(rng: &mut ChaCha8Rng, lo: Vector3<f64>, hi: Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        rng.random_range(lo.x..hi.x),
        rng.random_range(lo.y..hi.y),
        rng.random_range(lo.z..hi.z),
    )
}

/// Over 1000 random starts with random pushes (velocity disturbances up to the robust margin
/// δ), every safety barrier — board plane, workspace faces, a static and a moving sphere —
/// stays ≥ −1e-6 at every 1 ms tick. (Discrete-time argument: see `barrier` module docs.)
#[test]
fn safety_barriers_hold_under_random_pushes() {
    let push = 0.3;
    let mut params = PlannerParams::default();
    params.safety.disturbance_bound_mps = push;
    let lib = library(params);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let ws = common::workspace();
    let plane = common::board_plane();
    let mut worst = f64::INFINITY;
    let mut ticks = 0usize;
    for trial in 0..1000 {
        let mut planner = MotionPlanner::new();
        let mut spheres = [
            Sphere {
                centre_m: rand_vec(
                    &mut rng,
                    Vector3::new(0.35, -0.4, 0.0),
                    Vector3::new(0.6, 0.4, 0.1),
                ),
                radius_m: 0.06,
                velocity_mps: Vector3::zeros(),
            },
            Sphere {
                centre_m: rand_vec(
                    &mut rng,
                    Vector3::new(0.35, -0.4, 0.15),
                    Vector3::new(0.6, 0.4, 0.3),
                ),
                radius_m: 0.08,
                velocity_mps: rand_vec(
                    &mut rng,
                    Vector3::new(-0.1, -0.1, -0.05),
                    Vector3::new(0.1, 0.1, 0.05),
                ),
            },
        ];
        let safe = |x: &Vector3<f64>, sp: &[Sphere]| {
            let mut b = (x - plane.point_m).dot(&plane.normal) + plane.depth_m;
            for i in 0..3 {
                b = b.min(x[i] - ws.min_m[i]).min(ws.max_m[i] - x[i]);
            }
            for s in sp {
                b = b.min((x - s.centre_m).norm_squared() - s.radius_m * s.radius_m);
            }
            b
        };
        let mut x;
        loop {
            x = rand_vec(
                &mut rng,
                Vector3::new(0.25, -0.55, 0.0),
                Vector3::new(0.75, 0.55, 0.4),
            );
            if safe(&x, &spheres) > 1e-3 {
                break;
            }
        }
        let behaviour = match trial % 4 {
            0 => MotionBehaviour::Hold,
            1 => MotionBehaviour::Track(0),
            2 => MotionBehaviour::Track(1),
            _ => MotionBehaviour::Reach {
                target_m: rand_vec(
                    &mut rng,
                    Vector3::new(0.3, -0.5, -0.1),
                    Vector3::new(0.7, 0.5, 0.1),
                ),
                drift: None,
            },
        };
        let mut d = Vector3::zeros();
        for k in 0..250 {
            if k % 25 == 0 {
                let dir = rand_vec(&mut rng, Vector3::repeat(-1.0), Vector3::repeat(1.0));
                d = dir.normalize() * rng.random_range(0.0..push);
            }
            let t = k as f64 * DT;
            let scene = Scene {
                plane: Some(plane),
                workspace: Some(ws),
                spheres: &spheres,
                clearance: None,
            };
            let out = planner.step(&lib, behaviour, x, t, &scene).unwrap();
            x += (out.xdot_ref_mps + d) * DT;
            for s in spheres.iter_mut() {
                s.centre_m += s.velocity_mps * DT;
            }
            let b = safe(&x, &spheres);
            worst = worst.min(b);
            ticks += 1;
            assert!(
                b >= -1e-6,
                "trial {trial} tick {k}: barrier {b} (behaviour {behaviour:?}, x {x:?})"
            );
        }
    }
    eprintln!("{ticks} ticks, smallest barrier {worst:.3e}");
}

/// Every feasible random reach task (target in the workspace, v_u ≤ the speed limit) ends
/// within ε by its deadline, with the behaviour reporting true; infeasible ones are reported.
#[test]
fn reach_tasks_meet_their_deadlines() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let ws = common::workspace();
    let plane = common::board_plane();
    let mut infeasible = 0;
    for task in 0..150 {
        let mut params = PlannerParams::default();
        params.reach.v_u_mps = rng.random_range(0.05..0.35);
        if task % 3 == 0 {
            params.reach.gamma = rtlplan_motion::stl::Gamma::Linear;
        }
        let lib = library(params);
        let mut planner = MotionPlanner::new();
        let x0 = rand_vec(
            &mut rng,
            Vector3::new(0.3, -0.5, 0.02),
            Vector3::new(0.7, 0.5, 0.4),
        );
        let target = rand_vec(
            &mut rng,
            Vector3::new(0.3, -0.5, 0.02),
            Vector3::new(0.7, 0.5, 0.4),
        );
        let drift = if task % 2 == 0 {
            Some(task % 4 / 2)
        } else {
            None
        };
        let behaviour = MotionBehaviour::Reach {
            target_m: target,
            drift,
        };
        let scene = Scene {
            plane: Some(plane),
            workspace: Some(ws),
            spheres: &[],
            clearance: None,
        };
        let mut x = x0;
        let deadline = ((x0 - target).norm() / params.reach.v_u_mps).max(1e-3);
        let steps = (deadline / DT).ceil() as usize + 1;
        let mut reached_at = None;
        let first = planner.step(&lib, behaviour, x, 0.0, &scene).unwrap();
        if first.events.contains(Events::REACH_INFEASIBLE) {
            infeasible += 1;
            continue;
        }
        for k in 0..=steps {
            let out = planner
                .step(&lib, behaviour, x, k as f64 * DT, &scene)
                .unwrap();
            assert!(
                !out.events.contains(Events::DEADLINE_MISSED),
                "task {task} missed its deadline {deadline:.3} s"
            );
            if let Some(b) = out.stl_barrier
                && reached_at.is_none()
            {
                // concave barrier: up to dt²‖ẋ‖² per tick below the continuous bound (stl
                // docs); once the reach is true the row is dropped (F_[0,t*] holds) and the
                // robot converges on the target
                assert!(b >= -1e-5, "task {task} tick {k}: STL barrier {b}");
            }
            if out.truth && reached_at.is_none() {
                reached_at = Some(k as f64 * DT);
            }
            x += out.xdot_ref_mps * DT;
        }
        let t = reached_at.unwrap_or_else(|| {
            panic!(
                "task {task} not reached (distance {:.3} m, t* {deadline:.2} s)",
                (x - target).norm()
            )
        });
        assert!(
            t <= deadline + DT,
            "task {task}: reached at {t} after deadline {deadline}"
        );
        assert!((x - target).norm() <= params.reach.epsilon_m + 1e-6);
    }
    eprintln!("{infeasible} of 150 random tasks reported infeasible");
    assert!(
        infeasible < 30,
        "{infeasible} of 150 tasks judged infeasible"
    );
    // infeasible: faster than the speed limit, or a target outside the workspace
    let mut params = PlannerParams::default();
    params.max_speed_mps = 0.5;
    params.reach.v_u_mps = 0.8;
    let lib = library(params);
    let scene = Scene {
        plane: Some(plane),
        workspace: Some(ws),
        spheres: &[],
        clearance: None,
    };
    let mut planner = MotionPlanner::new();
    let out = planner
        .step(
            &lib,
            MotionBehaviour::Reach {
                target_m: Vector3::new(0.5, 0.0, 0.2),
                drift: None,
            },
            Vector3::new(0.4, 0.0, 0.2),
            0.0,
            &scene,
        )
        .unwrap();
    assert!(out.events.contains(Events::REACH_INFEASIBLE));
    let lib = library(PlannerParams::default());
    let mut planner = MotionPlanner::new();
    let out = planner
        .step(
            &lib,
            MotionBehaviour::Reach {
                target_m: Vector3::new(0.5, 0.0, -0.3),
                drift: None,
            },
            Vector3::new(0.4, 0.0, 0.2),
            0.0,
            &scene,
        )
        .unwrap();
    assert!(out.events.contains(Events::REACH_INFEASIBLE));
}

/// After a 5 cm push off the cycle, the state is back within 1 cm of the nominal cycle
/// within one period; the phase never runs backwards.
#[test]
fn tracking_recovers_from_a_5cm_perturbation_within_one_period() {
    let lib = library(PlannerParams::default());
    let scene = Scene {
        plane: Some(common::board_plane()),
        workspace: Some(common::workspace()),
        spheres: &[],
        clearance: None,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (trial, id) in [0usize, 1, 0, 1, 0, 1].into_iter().enumerate() {
        let m = lib.motion(id).unwrap();
        let mut planner = MotionPlanner::new();
        let mut x = m.reference(rng.random_range(0.0..1.0)).pos_m;
        let mut t = 0.0;
        let mut last_phase = None::<f64>;
        let mut step = |planner: &mut MotionPlanner, x: &mut Vector3<f64>, t: &mut f64| {
            let out = planner
                .step(&lib, MotionBehaviour::Track(id), *x, *t, &scene)
                .unwrap();
            if let Some(lp) = last_phase {
                let dp = (out.phase - lp).rem_euclid(1.0);
                assert!(dp < 0.5, "phase went backwards: {lp} → {}", out.phase);
            }
            last_phase = Some(out.phase);
            *x += out.xdot_ref_mps * DT;
            *t += DT;
        };
        for _ in 0..1500 {
            step(&mut planner, &mut x, &mut t);
        }
        let dist = |x: &Vector3<f64>| (m.reference(m.project_global(x)).pos_m - x).norm();
        assert!(
            dist(&x) < 2e-3,
            "not on the cycle before the push: {}",
            dist(&x)
        );
        // a 5 cm push in a random direction (kept above the board)
        let mut dir = rand_vec(&mut rng, Vector3::repeat(-1.0), Vector3::repeat(1.0));
        dir.z = dir.z.abs();
        x += dir.normalize() * 0.05;
        let mut back_at = None;
        for k in 0..(m.period_s / DT) as usize {
            step(&mut planner, &mut x, &mut t);
            if back_at.is_none() && dist(&x) <= 0.01 {
                back_at = Some(k as f64 * DT);
            }
        }
        assert!(
            dist(&x) <= 0.01,
            "trial {trial}: {:.1} mm from the cycle one period after the push",
            dist(&x) * 1e3
        );
        eprintln!(
            "trial {trial}: back within 1 cm after {:.2} s",
            back_at.unwrap()
        );
    }
}

/// The commanded velocity is continuous across switches: with mixing the per-tick jump is
/// bounded by ‖ẋ_b − ẋ_a‖·dt/Δt; without mixing (Δt = 0) the same switch jumps.
#[test]
fn mixing_keeps_the_command_continuous() {
    let scene = Scene {
        plane: Some(common::board_plane()),
        workspace: Some(common::workspace()),
        spheres: &[],
        clearance: None,
    };
    let run = |mix: f64, to: MotionBehaviour| -> f64 {
        let mut params = PlannerParams::default();
        params.mix_duration_s = mix;
        let lib = library(params);
        let mut planner = MotionPlanner::new();
        let mut x = lib.motion(0).unwrap().reference(0.3).pos_m;
        let mut prev: Option<Vector3<f64>> = None;
        let mut max_jump: f64 = 0.0;
        for k in 0..4000 {
            let t = k as f64 * DT;
            let b = if k < 2000 {
                MotionBehaviour::Track(0)
            } else {
                to
            };
            let out = planner.step(&lib, b, x, t, &scene).unwrap();
            if let Some(p) = prev
                && k > 1000
            {
                max_jump = max_jump.max((out.xdot_ref_mps - p).norm());
            }
            prev = Some(out.xdot_ref_mps);
            x += out.xdot_ref_mps * DT;
        }
        max_jump
    };
    for to in [
        MotionBehaviour::Track(1),
        MotionBehaviour::Hold,
        MotionBehaviour::Reach {
            target_m: Vector3::new(0.6, 0.3, 0.1),
            drift: None,
        },
        MotionBehaviour::Cover(CoverRegion {
            x_min_m: 0.4,
            x_max_m: 0.5,
            y_min_m: 0.0,
            y_max_m: 0.15,
            z_m: 0.02,
        }),
    ] {
        let mixed = run(0.67, to);
        let abrupt = run(0.0, to);
        eprintln!("{to:?}: max per-tick jump mixed {mixed:.4} m/s, unmixed {abrupt:.4} m/s");
        assert!(
            mixed < 0.01,
            "{to:?}: jump {mixed} m/s in one tick with mixing"
        );
        assert!(
            abrupt > 5.0 * mixed,
            "{to:?}: the unmixed switch should jump ({abrupt})"
        );
    }
}

/// Coverage: starting at the raster's first point the box is covered (every point of it
/// within a stripe of the executed path) and the behaviour turns true.
#[test]
fn coverage_covers_the_region_and_reports_it() {
    let lib = library(PlannerParams::default());
    let scene = Scene {
        plane: Some(common::board_plane()),
        workspace: Some(common::workspace()),
        spheres: &[],
        clearance: None,
    };
    let region = CoverRegion {
        x_min_m: 0.40,
        x_max_m: 0.52,
        y_min_m: -0.30,
        y_max_m: -0.12,
        z_m: 0.02,
    };
    let mut planner = MotionPlanner::new();
    let mut x = Vector3::new(0.40, -0.28, 0.02);
    let mut path = vec![];
    let mut done_at = None;
    for k in 0..40_000 {
        let out = planner
            .step(
                &lib,
                MotionBehaviour::Cover(region),
                x,
                k as f64 * DT,
                &scene,
            )
            .unwrap();
        // True once 95 % is wiped; the raster is still followed to its end.
        if out.truth && done_at.is_none() {
            done_at = Some(k as f64 * DT);
        }
        if done_at.is_some_and(|t| k as f64 * DT > t + 3.0) {
            break;
        }
        x += out.xdot_ref_mps * DT;
        if k % 10 == 0 {
            path.push(x);
        }
    }
    let len = planner.raster().length_m();
    let t = done_at.expect("coverage never reported covered");
    assert!(
        t < 1.5 * len / 0.1 + 1.0,
        "covered after {t} s for a {len} m raster"
    );
    for i in 0..=12 {
        for j in 0..=18 {
            let p = Vector3::new(0.40 + 0.01 * i as f64, -0.30 + 0.01 * j as f64, 0.02);
            let d = path
                .iter()
                .map(|q| (q - p).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                d <= 0.04,
                "({:.2}, {:.2}) left uncovered ({d:.3} m from the path)",
                p.x,
                p.y
            );
        }
    }
}

/// The coverage's truth is the wiped fraction, measured from the path: when the tool is
/// lifted off the board for part of the raster (a push, a lagging controller), the raster's
/// end is not "covered"; the raster restarts over what is left and the behaviour turns true
/// only once the fraction is wiped. (Before, reaching the raster's end was the truth, and a
/// stain wiped to 93 % stayed on the board with its behaviour reported done.)
#[test]
fn coverage_that_misses_cells_restarts_over_the_rest() {
    let lib = library(PlannerParams::default());
    let scene = Scene {
        plane: Some(common::board_plane()),
        workspace: Some(common::workspace()),
        spheres: &[],
        clearance: None,
    };
    let region = CoverRegion {
        x_min_m: 0.40,
        x_max_m: 0.52,
        y_min_m: -0.30,
        y_max_m: -0.12,
        z_m: 0.02,
    };
    let mut planner = MotionPlanner::new();
    let mut x = Vector3::new(0.40, -0.28, 0.02);
    let mut done_at = None;
    let mut first_len = None;
    for k in 0..120_000 {
        let t = k as f64 * DT;
        // Held 3 cm up (out of contact) between 2 and 4 s: that stretch wipes nothing.
        if (2.0..4.0).contains(&t) {
            x.z = 0.05;
        }
        let out = *planner
            .step(&lib, MotionBehaviour::Cover(region), x, t, &scene)
            .unwrap();
        first_len.get_or_insert(planner.raster().length_m());
        if out.truth {
            done_at = Some(t);
            break;
        }
        assert!(
            planner.cover_monitor().fraction() < 0.95,
            "not true at fraction {}",
            planner.cover_monitor().fraction()
        );
        x += out.xdot_ref_mps * DT;
    }
    let t = done_at.expect("coverage never reported covered");
    assert!(planner.cover_monitor().fraction() >= 0.95);
    assert!(
        planner.cover_restarts() >= 1,
        "the raster should have restarted (done at {t} s)"
    );
    // The restart covers the rest, not the whole box again.
    assert!(planner.raster().length_m() < first_len.unwrap());
    assert!(t < 60.0, "covered after {t} s");
}

/// A reach approaches the target at about 2 v_u (arriving well before t*, not riding the
/// shrinking ball to the deadline, where the paper's γ makes the ball outrun any arm), and
/// once true it holds at the target with a calm command: the barrier row, singular at the
/// ball's centre, is no longer imposed. Short reaches blend out of the previous motion over a
/// quarter of their deadline, so they too arrive in time.
#[test]
fn reach_arrives_early_and_holds_calmly() {
    let lib = library(PlannerParams::default());
    let scene = Scene {
        plane: Some(common::board_plane()),
        workspace: Some(common::workspace()),
        spheres: &[],
        clearance: None,
    };
    for (dist, v_prev) in [(0.12, 0.0), (0.3, 0.0), (0.06, 0.15), (0.2, 0.2)] {
        let target = Vector3::new(0.45, 0.1, 0.05);
        let mut x = target + Vector3::new(0.0, -dist, 0.0);
        let mut planner = MotionPlanner::new();
        // A previous behaviour moving away from the target (a reach further on, for 0.8 s).
        let mut t = 0.0;
        if v_prev > 0.0 {
            let away = MotionBehaviour::Reach {
                target_m: x + (x - target).normalize() * 0.4,
                drift: None,
            };
            for _ in 0..800 {
                let out = *planner.step(&lib, away, x, t, &scene).unwrap();
                x += out.xdot_ref_mps * DT;
                t += DT;
            }
            let v = planner.output().xdot_ref_mps.norm();
            assert!(v > v_prev, "moving away at {v} m/s");
        }
        let b = MotionBehaviour::Reach {
            target_m: target,
            drift: None,
        };
        let t0 = t;
        let deadline = (x - target).norm() / lib.params.reach.v_u_mps;
        let mut reached = None;
        let mut peak: f64 = 0.0;
        while t < t0 + deadline + 1.0 {
            let out = *planner.step(&lib, b, x, t, &scene).unwrap();
            if out.truth && reached.is_none() {
                reached = Some(t - t0);
            }
            if reached.is_some() {
                peak = peak.max(out.xdot_ref_mps.norm());
            }
            x += out.xdot_ref_mps * DT;
            t += DT;
        }
        let r = reached.expect("reached");
        assert!(
            r <= 0.75 * deadline,
            "{dist} m: reached at {r:.3} s of t* = {deadline:.3} s"
        );
        assert!(
            peak <= 2.0 * lib.params.reach.v_u_mps + 1e-9,
            "{dist} m: {peak} m/s after the reach was true"
        );
        assert!((x - target).norm() < 0.005, "{dist} m: holds at {x:?}");
    }
}

/// Nothing to cover (the stain is gone): true at once, and the robot holds.
#[test]
fn empty_coverage_is_done_at_once_and_holds() {
    let lib = library(PlannerParams::default());
    let scene = Scene::default();
    let mut planner = MotionPlanner::new();
    let x = Vector3::new(0.45, 0.1, 0.02);
    for k in 0..2000 {
        let out = planner
            .step(
                &lib,
                MotionBehaviour::Cover(CoverRegion::empty(0.02)),
                x,
                k as f64 * DT,
                &scene,
            )
            .unwrap();
        assert!(out.truth);
        assert!(out.xdot_ref_mps.norm() < 1e-12, "{:?}", out.xdot_ref_mps);
    }
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let lib = library(PlannerParams::default());
    let scene = Scene::default();
    let mut planner = MotionPlanner::new();
    assert!(
        planner
            .step(
                &lib,
                MotionBehaviour::Hold,
                Vector3::new(f64::NAN, 0.0, 0.0),
                0.0,
                &scene
            )
            .is_err()
    );
    assert!(
        planner
            .step(
                &lib,
                MotionBehaviour::Hold,
                Vector3::zeros(),
                f64::INFINITY,
                &scene
            )
            .is_err()
    );
    assert!(
        planner
            .step(
                &lib,
                MotionBehaviour::Track(7),
                Vector3::zeros(),
                0.0,
                &scene
            )
            .is_err()
    );
    assert!(
        planner
            .step(
                &lib,
                MotionBehaviour::Reach {
                    target_m: Vector3::new(0.0, f64::NAN, 0.0),
                    drift: None
                },
                Vector3::zeros(),
                0.0,
                &scene
            )
            .is_err()
    );
    let bad = [Sphere {
        centre_m: Vector3::zeros(),
        radius_m: -1.0,
        velocity_mps: Vector3::zeros(),
    }];
    assert!(
        planner
            .step(
                &lib,
                MotionBehaviour::Hold,
                Vector3::zeros(),
                0.0,
                &Scene {
                    spheres: &bad,
                    ..Scene::default()
                }
            )
            .is_err()
    );
    planner
        .step(&lib, MotionBehaviour::Hold, Vector3::zeros(), 1.0, &scene)
        .unwrap();
    assert!(
        planner
            .step(&lib, MotionBehaviour::Hold, Vector3::zeros(), 0.5, &scene)
            .is_err(),
        "time going backwards"
    );
    let mut p = PlannerParams::default();
    p.max_speed_mps = f64::NAN;
    assert!(MotionLibrary::new(vec![], p).is_err());
}

/// A wall (box obstacle x ∈ [0.4, 0.5], z ≤ 0.3) between the start and the target, seen
/// through the host's clearance (the tool a point).
#[derive(Debug)]
struct Wall;
impl Clearance for Wall {
    fn clearance_m(&self, p: &Vector3<f64>) -> f64 {
        let q = [(p.x - 0.45).abs() - 0.05, p.y.abs() - 1.0, p.z.abs() - 0.3];
        let out = Vector3::new(q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)).norm();
        out + q[0].max(q[1]).max(q[2]).min(0.0)
    }
}

/// A reach whose straight line runs through an obstacle goes over it (a transit, with the
/// STL barrier on the remaining path) and still meets the specification's deadline
/// t* = ‖x0 − x*‖ / v_u: the kinematic robot never enters the wall, arrives within ε before
/// t*, and no step allocates. Without the clearance the same reach runs straight through.
#[test]
fn a_reach_goes_over_an_obstacle_in_time() {
    let lib = library(PlannerParams::default());
    let p = lib.params;
    let (x0, target) = (Vector3::new(0.2, 0.0, 0.2), Vector3::new(0.7, 0.1, 0.2));
    let deadline = (target - x0).norm() / p.reach.v_u_mps;
    let ws = rtlplan_motion::Workspace {
        min_m: Vector3::new(0.0, -1.0, 0.0),
        max_m: Vector3::new(1.0, 1.0, 0.75),
    };
    for with_wall in [true, false] {
        let scene = Scene {
            workspace: Some(ws),
            clearance: with_wall.then_some(&Wall as &dyn Clearance),
            ..Scene::default()
        };
        let mut planner = MotionPlanner::new();
        let b = MotionBehaviour::Reach {
            target_m: target,
            drift: None,
        };
        let mut x = x0;
        let (mut deepest, mut reached) = (f64::INFINITY, None);
        // A hold first (the solver's first use), then the reach from the next tick on: its
        // switch (where the transit is planned) is counted.
        planner
            .step(&lib, MotionBehaviour::Hold, x, 0.0, &scene)
            .unwrap();
        let mut k = 1;
        let allocs = allocation_counter::measure(|| {
            while k <= (deadline / DT) as usize {
                let out = planner.step(&lib, b, x, k as f64 * DT, &scene).unwrap();
                assert!(!out.events.contains(Events::DEADLINE_MISSED));
                x += out.xdot_ref_mps * DT;
                deepest = deepest.min(Wall.clearance_m(&x));
                if reached.is_none() && (x - target).norm() <= p.reach.epsilon_m {
                    reached = Some((k - 1) as f64 * DT);
                }
                k += 1;
            }
        })
        .count_total;
        if with_wall {
            assert_eq!(allocs, 0);
            assert!(deepest >= 0.0, "into the wall: {deepest}");
            let t = reached.expect("reached");
            assert!(t <= deadline, "{t} s > t* {deadline} s");
        } else {
            assert!(deepest < -0.04, "straight through the wall: {deepest}");
        }
    }
}

/// A track whose motion lies behind an obstacle goes over it to the motion (a transit from
/// where it starts to the reference point of its first phase), then tracks: the kinematic
/// robot never enters the wall, is on the reference (the behaviour true) within 6 s and
/// stays on it, and no step allocates (the switch, where the transit is planned, included).
/// Without the clearance the DS's pull runs straight through the wall; with a clearance that
/// leaves the straight way free, every output is what it is without one (the old path).
#[test]
fn a_track_goes_over_an_obstacle_to_its_motion() {
    let beyond = common::ellipse_motion("beyond", Vector3::new(0.75, 0.0, 0.2), 0.08, 0.08, 4.0);
    let lib = MotionLibrary::new(vec![beyond], PlannerParams::default()).unwrap();
    let x0 = Vector3::new(0.2, 0.0, 0.2);
    let ws = rtlplan_motion::Workspace {
        min_m: Vector3::new(0.0, -1.0, 0.0),
        max_m: Vector3::new(1.0, 1.0, 0.75),
    };
    let run = |clearance: Option<&dyn Clearance>| {
        let scene = Scene {
            workspace: Some(ws),
            clearance,
            ..Scene::default()
        };
        let mut planner = MotionPlanner::new();
        let mut x = x0;
        let mut outs = Vec::with_capacity(10_000);
        planner
            .step(&lib, MotionBehaviour::Hold, x, 0.0, &scene)
            .unwrap();
        let (mut deepest, mut first_true) = (f64::INFINITY, None);
        let mut k = 1;
        let allocs = allocation_counter::measure(|| {
            while k <= 10_000 {
                let out = planner
                    .step(&lib, MotionBehaviour::Track(0), x, k as f64 * DT, &scene)
                    .unwrap();
                x += out.xdot_ref_mps * DT;
                deepest = deepest.min(Wall.clearance_m(&x));
                if out.truth && first_true.is_none() {
                    first_true = Some(k as f64 * DT);
                }
                if outs.len() < outs.capacity() {
                    let mut o = *out;
                    o.qp.solve_time_s = 0.0; // wall time, not behaviour
                    outs.push(o);
                }
                k += 1;
            }
        })
        .count_total;
        (allocs, deepest, first_true, outs)
    };
    let (allocs, deepest, first_true, outs) = run(Some(&Wall));
    assert_eq!(allocs, 0);
    assert!(deepest >= 0.0, "into the wall: {deepest}");
    let t = first_true.expect("on the motion");
    assert!(t <= 6.0, "on the motion after {t} s");
    assert!(
        outs[8000..].iter().all(|o| o.truth),
        "tracking after the approach"
    );
    let (_, straight, ..) = run(None);
    assert!(straight < -0.04, "straight through the wall: {straight}");
    // A free way: the approach is the DS's, output for output.
    let (_, _, _, free) = run(Some(&Unobstructed));
    let (_, _, _, none) = run(None);
    assert_eq!(free, none);
}

/// A reach that becomes true while its command is still fast (whiteboard soak seed 865: a
/// short reach restarted after a push, true at 0.88 m/s 6 mm short of the eraser, the
/// barrier's shrinking ball driving it) settles at its target: the settle blend's share of
/// the last command never asks for more travel than a 2 m/s² stop within the distance left.
/// Without the cap the blend's (1 − β)·v over 0.3 s carries the tool centimetres past the
/// target (here 18.5 mm at 0.4 m/s; 3.5 cm in the soak, into the board's edge; with it
/// 0.0 mm; `cargo test -p rtlplan-motion --test behaviours a_reach_true -- --nocapture`).
/// Kinematic: the tool follows the command exactly, so the overshoot here is the command's
/// alone (the arm's lag adds to it). The fast arrival is the approach's (`approach_speed_factor` · v_u = `speed`, with a gain
/// that keeps it at that speed down to ε, as the barrier did).
#[test]
fn a_reach_true_at_speed_stops_at_its_target() {
    let scene = Scene {
        plane: None,
        workspace: None,
        spheres: &[],
        clearance: None,
    };
    let target = Vector3::new(0.45, 0.1, 0.05);
    let b = MotionBehaviour::Reach {
        target_m: target,
        drift: None,
    };
    for speed in [0.4, 0.88] {
        let mut params = PlannerParams::default();
        params.reach.epsilon_m = 0.015;
        params.reach.approach_speed_factor = speed / params.reach.v_u_mps;
        params.reach.approach_gain_per_s = speed / params.reach.epsilon_m;
        let lib = library(params);
        let mut planner = MotionPlanner::new();
        let mut x = target - Vector3::new(0.0, 0.5, 0.0);
        let mut t = 0.0;
        let (mut past, mut true_speed): (f64, Option<f64>) = (0.0, None);
        let mut last = Vector3::zeros();
        for _ in 0..4000 {
            let out = *planner.step(&lib, b, x, t, &scene).unwrap();
            if out.truth && true_speed.is_none() {
                true_speed = Some(last.norm());
            }
            last = out.xdot_ref_mps;
            x += out.xdot_ref_mps * DT;
            t += DT;
            past = past.max(x.y - target.y);
        }
        let true_speed = true_speed.expect("reached");
        eprintln!(
            "reach true at {true_speed:.3} m/s: the tool at most {past:.4} m past the target"
        );
        assert!(true_speed > 0.9 * speed, "true at {true_speed} m/s");
        assert!(past < 0.002, "{speed} m/s: {past} m past the target");
        assert!((x - target).norm() < 0.002, "holds at {x:?}");
    }
}
