//! How deep the robot went into the scene's solids, for the verdict.
//!
//! Owns [`PenetrationWatch`]: per tick, the contact model's deepest penetration of the tool
//! and of the links ([`rtlplan_robot::contact::SPHERE_NAMES`]) into any solid (board, table,
//! holders, mannequin parts, …), kept separately inside and outside push windows (the windows
//! are [`crate::safety::Perturbation`]'s), each with the solid, the sphere and the time of
//! the deepest, and the bound the verdict holds the tool to ([`PENETRATION_BOUND_M`]).
//!
//! Must not compute contact (that is `rtlplan_robot::contact`) or decide a verdict (that is
//! `verify`'s, from the record kept here). Allocation-free, one call per tick.

use rtlplan_robot::contact::ContactReport;

/// Deepest the tool may be inside a solid, at any time (m). Issue 15: "a push never moves the
/// tool more than a few millimetres into a surface". 5 mm because
/// - the contact is a 3·10⁴ N/m spring (`ContactConfig::stiffness_n_per_m`): resting at 5 mm
///   takes 150 N, 2.5 times the soak's largest push (60 N, 2 mm at rest), so a push alone
///   stays inside it and only an impact (the arm arriving fast) or a runaway goes deeper;
/// - it is the tolerance the safety margins already allow the physical TCP
///   ([`crate::safety::SAFETY_TOLERANCE_M`]): the same few millimetres of lag and compliance.
///
/// Deeper, inside a push window or outside, the run is violated. The links' depths are
/// reported beside it, not bounded (the issue bounds the tool; a link deeper than this gets a
/// note in the verdict's reasons).
pub const PENETRATION_BOUND_M: f64 = 0.005;

/// The deepest penetration seen over a stretch of the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Deepest {
    /// Depth (m; 0 when nothing touched).
    pub depth_m: f64,
    /// When (s).
    pub t_s: f64,
    /// Index of the solid in the scene (`scene.world.solids`).
    pub solid: u16,
    /// Which robot sphere ([`rtlplan_robot::contact::SPHERE_NAMES`]; 0 = the tool).
    pub sphere: u8,
}

impl Deepest {
    fn note(&mut self, t_s: f64, depth_m: f64, solid: u16, sphere: u8) {
        if depth_m > self.depth_m {
            *self = Deepest {
                depth_m,
                t_s,
                solid,
                sphere,
            };
        }
    }
}

/// The deepest penetrations of one part of the robot, inside and outside push windows.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Windows {
    pub outside: Deepest,
    /// Inside push windows (a push and the second after it).
    pub inside: Deepest,
}

impl Windows {
    fn note(&mut self, in_window: bool, t_s: f64, depth_m: f64, solid: u16, sphere: u8) {
        let d = if in_window {
            &mut self.inside
        } else {
            &mut self.outside
        };
        d.note(t_s, depth_m, solid, sphere);
    }
}

/// The run's record of penetrations (Data, stepped once per tick after the plant moved).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PenetrationWatch {
    /// The tool (fingertips or the held object's pad): bounded by [`PENETRATION_BOUND_M`].
    pub tool: Windows,
    /// The link spheres (elbow, wrist, flange, hand): reported.
    pub links: Windows,
}

impl PenetrationWatch {
    /// The contact report of the tick ending at `t_s`, inside a push window or not.
    pub fn step(&mut self, t_s: f64, in_window: bool, c: &ContactReport) {
        self.tool
            .note(in_window, t_s, c.tool_penetration_m, c.tool_solid, 0);
        self.links.note(
            in_window,
            t_s,
            c.link_penetration_m,
            c.link_solid,
            c.link_sphere,
        );
    }
}
