//! A hard push on a reaching arm (the whiteboard's re-grasp after a push knocked the eraser
//! out, soak seed 283): once the push has ended, the arm must come back to the reach's
//! speeds. The energy the push put in must drain, not feed a limit cycle through the lag of
//! the torque path (rate saturation + low-pass, [`rtlplan_robot::Controller`]).

use nalgebra::Vector3;
use rtlplan_robot::{Command, ControllerConfig, Robot, RobotConfig, Scene, Vector7};

const DT: f64 = 1e-3;

/// The reach's reference: towards `target` with `gain_per_s`, at most 0.4 m/s (the
/// planner's speed cap).
fn reach(x: &Vector3<f64>, target: &Vector3<f64>, gain_per_s: f64) -> Vector3<f64> {
    let v = (target - x) * gain_per_s;
    let n = v.norm();
    if n > 0.4 { v * (0.4 / n) } else { v }
}

#[derive(Debug, Default)]
struct Outcome {
    /// Fastest TCP speed from 0.5 s after the push ended to the end (m/s).
    max_speed_after_mps: f64,
    /// From the push's end on: energy the law's torque did on the arm (J) and what the torque
    /// path (rate limits, low-pass) added to it, ∫ q̇ᵀ(τ_sent − τ_law) dt (J).
    law_work_j: f64,
    path_work_j: f64,
    /// From the push's end on: kinetic energy the joint stops and speed limits took out (J).
    limits_j: f64,
}

impl Outcome {
    /// What the controller gave the arm net of what the arm's own stops took back (J): the
    /// arm's energy balance with the plant's limits counted as part of the plant.
    fn net_j(&self) -> f64 {
        self.law_work_j + self.path_work_j - self.limits_j
    }

    /// What the controller (law and torque path) did on the arm, before the stops (J).
    fn controller_j(&self) -> f64 {
        self.law_work_j + self.path_work_j
    }
}

/// Seed 283's arm pose when the push hit (tool down, 2 cm above the board), no payload (the
/// push knocked it out), the whiteboard's start pose as posture target; reach to `offset_m`
/// from there with `gain_per_s`; push `force_n` for `push_s` at 0.3 s; run 4 s.
fn pushed_reach(
    controller: &ControllerConfig,
    gain_per_s: f64,
    force_n: [f64; 3],
    push_s: f64,
    offset_m: [f64; 3],
) -> Outcome {
    let q0 = Vector7::from_column_slice(&[0.67, 0.63, 0.23, -2.10, -0.33, 2.70, 1.94]);
    let config = RobotConfig {
        controller: controller.clone(),
        ..RobotConfig::default()
    };
    let mut r = Robot::new(config, Scene::whiteboard(), &q0).unwrap();
    r.controller_mut()
        .set_nullspace_posture(&Vector7::from_column_slice(&[
            0.2229, 0.4315, 0.2696, -2.3098, -0.2717, 2.7136, 1.5024,
        ]));
    let target = r.tcp_position() + Vector3::from(offset_m);
    let (push_at, push_end) = (0.3, 0.3 + push_s);
    let mut out = Outcome::default();
    for k in 0..4000 {
        let t = k as f64 * DT;
        if (t - push_at).abs() < 0.5 * DT {
            r.apply_wrench(Vector3::from(force_n), Vector3::zeros(), push_s)
                .unwrap();
        }
        let x = r.tcp_position();
        let v = *r.v();
        r.step(&Command::velocity(reach(&x, &target, gain_per_s)))
            .unwrap();
        let c = r.controller();
        if t >= push_end {
            out.law_work_j += v.dot(&c.terms().tau_raw_nm) * DT;
            out.path_work_j += v.dot(&(c.last_torque_nm() - c.terms().tau_raw_nm)) * DT;
            out.limits_j += r.sim().limits_removed_j();
        }
        if t + DT > push_end + 0.5 {
            out.max_speed_after_mps = out.max_speed_after_mps.max(r.tcp_velocity().norm());
        }
    }
    out
}

const PUSHES: [([f64; 3], f64); 3] = [
    ([-0.46, 53.05, 10.9], 0.16),
    ([42.6, -37.0, 14.2], 0.12),
    ([-60.0, 0.0, 0.0], 0.1),
];

/// The authors' controller: franka_ros's torque path (rate saturation before the low-pass)
/// and no suspension of the dynamical systems.
fn authors_law() -> ControllerConfig {
    ControllerConfig {
        saturate_after_lowpass: false,
        suspend_lag_nm: 0.0,
        ..ControllerConfig::default()
    }
}

/// The reach as stiff as a safety barrier near its boundary (20 /s): after the seed-283 push
/// the authors' law gives the arm net energy once the push has ended (the lagging torque path
/// puts back more than the law dissipates) and is still fast half a second later; with the
/// dynamical systems suspended while the path lags, every push drains within half a second.
///
/// The premise was restated in session 8 (issue 15), when the simulator's stops and speed
/// limits became an energy-consistent impulse ([`rtlplan_robot::limits`]). Under the old
/// per-joint clamp the authors' law swung at up to 2 m/s for seconds (path work > 100 J), but
/// part of that energy was the clamp's own: it can raise the kinetic energy through M's
/// coupling. With the projection the authors' law still takes net energy from its controller
/// (law −51.2 J, path +62.8 J after the push's end) and is at 0.40 m/s half a second after it,
/// then settles within about 1.5 s (`cargo test -p rtlplan-robot --test push_recovery
/// a_hard -- --nocapture` prints the figures). So the premise now asks for what the
/// suspension is there to prevent, net energy from the controller (law + path > 5 J, ten times
/// the property's bound; here the stops then take about as much out, 11.6 J, so the figure net
/// of the stops that the property bounds reads 0) and speed half a second after (> 0.3 m/s,
/// three times the bound), not for a sustained limit cycle.
#[test]
fn a_hard_push_on_a_reaching_arm_drains_instead_of_feeding_a_limit_cycle() {
    let o = pushed_reach(&authors_law(), 20.0, PUSHES[0].0, PUSHES[0].1, [0.0; 3]);
    eprintln!("authors' law, seed-283 push: {o:?}");
    assert!(
        o.max_speed_after_mps > 0.3 && o.controller_j() > 5.0,
        "the controller's energy gain this guards against did not appear: {o:?}"
    );
    for (f, s) in PUSHES {
        let o = pushed_reach(&ControllerConfig::default(), 20.0, f, s, [0.0; 3]);
        eprintln!("push {f:?} N for {s} s: {o:?}");
        assert!(o.max_speed_after_mps < 0.1, "push {f:?} N for {s} s: {o:?}");
        assert!(
            o.net_j() < 0.5,
            "the controller fed the arm energy after the push: {o:?}"
        );
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
    /// Passivity after a push: holding still (ẋ_ref = 0) or reaching stiffly, a push of up to
    /// 60 N in any direction for 0.05-0.3 s; once it has ended, the controller (law and torque
    /// path together) gives the arm no net energy (at most 0.5 J, what the orientation spring
    /// and the reach store) beyond what the arm's joint stops take back, and the arm is back
    /// below 0.1 m/s half a second later.
    ///
    /// Restated in session 8 with the energy-consistent stops ([`rtlplan_robot::limits`]): a
    /// push that drives a joint into its stop leaves the energy of the controller's springs
    /// (posture, orientation, reach) to the stop instead of the damping, so the controller's
    /// own work after the push grows by what the stop absorbs (2 of 1 000 random pushes: +1.17
    /// and +0.62 J of controller work, with 1.38 and 0.84 J taken by the stops; pinned in
    /// `the_pushes_that_drive_a_joint_into_its_stop_drain`). The old per-joint clamp could add
    /// or remove energy, so this quantity was not defined under it.
    #[test]
    fn after_a_push_the_controller_gives_the_arm_no_net_energy(
        dir in proptest::array::uniform3(-1.0f64..1.0),
        magnitude in 10.0f64..60.0,
        push_s in 0.05f64..0.3,
        reaching in proptest::bool::ANY,
    ) {
        let d = Vector3::from(dir);
        proptest::prop_assume!(d.norm() > 0.2);
        let f = d * (magnitude / d.norm());
        let gain = if reaching { 20.0 } else { 0.0 };
        let o = pushed_reach(&ControllerConfig::default(), gain, f.into(), push_s, [0.0; 3]);
        proptest::prop_assert!(o.net_j() < 0.5, "{:?}", o);
        proptest::prop_assert!(o.max_speed_after_mps < 0.1, "{:?}", o);
    }
}

/// The property's inputs that failed in the lead's and parity's workspace runs on main abb1a21 (the
/// lag taken behind the τ_max-clamped law, since reverted): 0.34 and 0.28 m/s half a second
/// after the push; pinned here because the property's cases are random per run.
#[test]
fn the_pushes_that_broke_the_property_once_drain() {
    let cases: [([f64; 3], f64, f64); 2] = [
        ([0.7325, 0.6563, 0.1320], 58.67, 0.1952),
        ([0.5887, 0.7238, 0.7671], 59.58, 0.2162),
    ];
    for (dir, magnitude, push_s) in cases {
        let d = Vector3::from(dir);
        let f = d * (magnitude / d.norm());
        let o = pushed_reach(
            &ControllerConfig::default(),
            20.0,
            f.into(),
            push_s,
            [0.0; 3],
        );
        assert!(o.net_j() < 0.5, "{dir:?} {magnitude} N: {o:?}");
        assert!(o.max_speed_after_mps < 0.1, "{dir:?} {magnitude} N: {o:?}");
    }
}

/// Two of 1 000 random pushes (session 8, the stops as an impulse) that drive a joint into its
/// stop: the controller's own work after the push is positive (+1.17 and +0.62 J, the springs'
/// energy the stop absorbed instead of the damping: 1.38 and 0.84 J), its net of the stops'
/// share is not, and the arm is still within half a second.
#[test]
fn the_pushes_that_drive_a_joint_into_its_stop_drain() {
    let cases: [([f64; 3], f64, f64, f64); 2] = [
        ([-0.3085, -0.8893, 0.0059], 57.90, 0.2927, 0.0),
        ([-0.8579, -0.6104, 0.1587], 59.94, 0.2852, 20.0),
    ];
    for (dir, magnitude, push_s, gain) in cases {
        let d = Vector3::from(dir);
        let f = d * (magnitude / d.norm());
        let o = pushed_reach(
            &ControllerConfig::default(),
            gain,
            f.into(),
            push_s,
            [0.0; 3],
        );
        eprintln!("{dir:?} {magnitude} N for {push_s} s: {o:?}");
        assert!(o.limits_j > 0.2, "no stop was hit: {o:?}");
        assert!(o.net_j() < 0.5, "{dir:?} {magnitude} N: {o:?}");
        assert!(o.max_speed_after_mps < 0.1, "{dir:?} {magnitude} N: {o:?}");
    }
}
