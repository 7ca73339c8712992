//! The tool column's clearance from the scene's obstacles, for the motion planner's reach
//! transits ([`rtlplan_motion::transit`]).
//!
//! Owns [`ColumnModel`]: the scene's obstacle solids (role `obstacle`: mannequin parts, the
//! bowl; supports are the safety sets' business) and the contact model's spheres on the tool
//! axis ([`rtlplan_robot::contact`]: the tool, the hand, the flange), placed for the tool
//! pointing down as a reach commands it; and [`ToolColumn`], its per-tick view with the held
//! object's pad where it is now. Why the column and not the TCP: on the mannequin the tool is
//! free while the hand link, 6.5 cm up the axis, hooks under `back_upper` (soak seed 253).
//!
//! Must not plan (that is the motion crate's) or compute contact forces (the robot's).

use nalgebra::Vector3;
use rtlplan_motion::Clearance;
use rtlplan_robot::contact::{ContactConfig, FLANGE_SPHERE_RADIUS_M, HAND_SPHERE_M};
use rtlplan_robot::scene::{Shape, SolidRole};

use crate::error::Error;
use crate::scenario::Scenario;

/// The obstacles and the tool column's geometry (part of the compiled scenario).
#[derive(Clone, Debug)]
pub struct ColumnModel {
    obstacles: Vec<Shape>,
    /// Radius of the tool sphere: the held object's pad, else the fingertips (m).
    tool_radius_m: f64,
    /// (height above the TCP, radius) of the link spheres on the tool axis (m).
    links: [(f64, f64); 2],
}

impl ColumnModel {
    /// None when the scene has no obstacle solids (nothing to go around).
    pub fn new(s: &Scenario) -> Result<Option<ColumnModel>, Error> {
        let obstacles: Vec<Shape> = s
            .scene
            .world
            .solids
            .iter()
            .filter(|solid| solid.role == SolidRole::Obstacle)
            .map(|solid| solid.shape.clone())
            .collect();
        if obstacles.is_empty() {
            return Ok(None);
        }
        let held = s.robot.holding.as_ref().and_then(|name| {
            s.scene
                .world
                .objects
                .iter()
                .find(|o| &o.name == name)
                .map(|o| o.pad_radius_m())
        });
        let tool_radius_m = held.unwrap_or(ContactConfig::default().fingertip_radius_m);
        // The flange sphere sits on body 6's origin, the TCP's placement away along the axis.
        let model = rtlplan_robot::Model::panda().map_err(|e| Error::Block {
            block: "robot",
            message: e.to_string(),
        })?;
        Ok(Some(ColumnModel {
            obstacles,
            tool_radius_m,
            links: [
                (-HAND_SPHERE_M.0, HAND_SPHERE_M.1),
                (model.tip_placement.trans.norm(), FLANGE_SPHERE_RADIUS_M),
            ],
        }))
    }

    /// The column with the tool's pad `tool_lift_m` below the TCP (what the plant reports).
    pub fn at(&self, tool_lift_m: f64) -> ToolColumn<'_> {
        ToolColumn {
            model: self,
            tool_lift_m,
        }
    }
}

/// The tool column of one tick (no allocation).
#[derive(Clone, Copy, Debug)]
pub struct ToolColumn<'a> {
    model: &'a ColumnModel,
    tool_lift_m: f64,
}

impl Clearance for ToolColumn<'_> {
    fn clearance_m(&self, tcp_m: &Vector3<f64>) -> f64 {
        let m = self.model;
        let spheres = [(-self.tool_lift_m, m.tool_radius_m), m.links[0], m.links[1]];
        let mut least = f64::INFINITY;
        for shape in &m.obstacles {
            for (h, r) in spheres {
                let d = shape.signed_distance([tcp_m.x, tcp_m.y, tcp_m.z + h]) - r;
                least = least.min(d);
            }
        }
        least
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whiteboard has no obstacles (the cooking scene its pan and button); the mannequin's column is blocked by `back_upper` where the
    /// stalled reaches stood (the links under the capsule, deeper than the tool), and
    /// is clear well above the body.
    #[test]
    fn the_mannequin_column_sees_the_hand_under_the_back() {
        let column = |name| ColumnModel::new(&Scenario::shipped(name).unwrap()).unwrap();
        assert!(column("whiteboard").is_none(), "only supports");
        assert_eq!(column("cooking").map(|c| c.obstacles.len()), Some(2));
        let s = Scenario::shipped("mannequin").unwrap();
        let m = ColumnModel::new(&s).unwrap().unwrap();
        let c = m.at(0.0);
        let stalled = Vector3::new(0.37, 0.47, 0.21);
        assert!(c.clearance_m(&stalled) < 0.0, "{}", c.clearance_m(&stalled));
        let tool_only = s
            .scene
            .world
            .solids
            .iter()
            .filter(|so| so.role == SolidRole::Obstacle)
            .map(|so| so.shape.signed_distance([0.37, 0.47, 0.21]))
            .fold(f64::INFINITY, f64::min);
        // The tool rests 5 mm in the torso; the links up the axis are deeper (under the back).
        assert!(
            c.clearance_m(&stalled) < tool_only - m.tool_radius_m - 0.005,
            "{tool_only}"
        );
        assert!(c.clearance_m(&Vector3::new(0.5, 0.0, 0.7)) > 0.05);
    }

    /// The reaches that stalled at 79fed7d (soak seeds 253, 424, 27, …: d_p / b_p from where
    /// the hands' and the back's wipes end) get a transit around the body: a lift above
    /// `back_upper` whose legs keep the column 2 cm clear, at most 1.8 times the straight line.
    #[test]
    fn the_stalled_mannequin_reaches_get_a_transit() {
        use rtlplan_motion::transit::{TransitParams, plan};
        let s = Scenario::shipped("mannequin").unwrap();
        let m = ColumnModel::new(&s).unwrap().unwrap();
        let c = m.at(0.0);
        let p = TransitParams::default();
        let (water, squeeze) = (s.point("water").unwrap(), s.point("squeeze").unwrap());
        for x0 in [[0.32, 0.56, 0.245], [0.31, 0.56, 0.24], [0.35, 0.57, 0.25]] {
            for t in [water, squeeze] {
                let (a, b) = (Vector3::from(x0), Vector3::from(t));
                let tr = plan(&a, &b, &c, 0.74, [0.11, -0.74, 0.89, 0.74], &p);
                assert!(tr.n >= 2, "{x0:?} -> {t:?}: no transit");
                let top = tr.via()[usize::from(tr.n) - 1];
                assert!(top.z > 0.4, "{x0:?} -> {t:?}: {tr:?}");
                let stretch = tr.length_m(&a, &b) / (b - a).norm();
                assert!(stretch <= p.max_stretch, "{stretch}");
                // The traverse keeps the margin everywhere.
                let up = tr.via()[usize::from(tr.n) - 2];
                for i in 0..=50 {
                    let x = up + (top - up) * (f64::from(i) / 50.0);
                    assert!(c.clearance_m(&x) >= p.margin_m, "{x:?}");
                }
            }
        }
    }

    /// The leg wipe's approach from where the hands' wipe ended (soak seeds 79 and 999 at
    /// 90a63c3; the entry is the w_leg reference point the tracker started with in seed 79's
    /// trace): the straight way runs under `back_upper` (the column 4-5 cm into it); the
    /// transit goes up between the back and the head, over the back and down to the legs,
    /// never touching (column clearance ≥ 0 along every leg), within the stretch bound.
    #[test]
    fn the_leg_wipe_from_the_hands_end_gets_a_transit() {
        use rtlplan_motion::transit::{TransitParams, plan};
        let s = Scenario::shipped("mannequin").unwrap();
        let m = ColumnModel::new(&s).unwrap().unwrap();
        let c = m.at(0.0);
        let p = TransitParams::default();
        let entry = Vector3::new(0.3935, 0.0057, 0.2344);
        for x0 in [[0.346, 0.568, 0.253], [0.379, 0.574, 0.264]] {
            let a = Vector3::from(x0);
            let straight_min = (0..=50)
                .map(|i| c.clearance_m(&(a + (entry - a) * (f64::from(i) / 50.0))))
                .fold(f64::INFINITY, f64::min);
            assert!(straight_min < -0.03, "{x0:?}: {straight_min}");
            let tr = plan(&a, &entry, &c, 0.73, [0.12, -0.73, 0.88, 0.73], &p);
            assert!(tr.n >= 2, "{x0:?}: no transit");
            assert!(tr.via()[usize::from(tr.n) - 1].z > 0.4, "{tr:?}");
            assert!(tr.length_m(&a, &entry) <= p.max_stretch * (entry - a).norm());
            let mut at = a;
            for w in tr.via().iter().chain([&entry]) {
                for i in 0..=50 {
                    let x = at + (w - at) * (f64::from(i) / 50.0);
                    // The entry itself rides on the legs (the wipe presses the surface).
                    if (x - entry).norm() > 0.03 {
                        assert!(c.clearance_m(&x) >= 0.0, "{x:?} in {tr:?}");
                    }
                }
                at = *w;
            }
        }
    }
}
