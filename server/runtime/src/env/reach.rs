//! The part of the board the robot can wipe: where the TCP reaches the wiping height with the
//! tool pointing down, worked out from the robot's kinematics (inverse kinematics of the
//! simulated Panda on a grid), not from a magic radius.
//!
//! Owns the reachability grid of a board and its queries; computed once per (board, wiping
//! height) and shared (a process-wide cache: sessions, timelines and live placements ask for
//! the same board). A grid node counts as reachable when IK converges, within the joint limits'
//! margin, both at the node and 3 cm further out from the robot's base: the arm must not be at
//! full stretch there (at full stretch, q4 ≈ −0.47 at about 0.82 m, the impedance-controlled
//! arm stalls while the planner still asks for 0.16 m/s — the live stain found last session).
//! Must not know about stains or sessions.

use std::sync::{Arc, Mutex, OnceLock};

use nalgebra::Vector3;
use rtlplan_robot::{Model, Robot, RobotConfig, Scene, Vector7};

use crate::scenario::BoardSpec;

/// Grid spacing of the reachability map (m).
pub const GRID_M: f64 = 0.02;
/// A reachable point keeps this much reach in reserve, radially outward (m).
pub const STRETCH_MARGIN_M: f64 = 0.03;

/// Reachable grid nodes over a board at one height.
#[derive(Debug, PartialEq)]
pub struct BoardReach {
    lo_m: [f64; 2],
    /// Board extent: the grid's nodes span it evenly (spacing about [`GRID_M`]).
    size_m: [f64; 2],
    n: [usize; 2],
    z_m: f64,
    ok: Vec<bool>,
}

impl BoardReach {
    /// The shared map for `board` at tool height `z_m` (computed on first use).
    pub fn shared(board: &BoardSpec, z_m: f64) -> Arc<BoardReach> {
        type Cache = Mutex<Vec<([f64; 5], Arc<BoardReach>)>>;
        static CACHE: OnceLock<Cache> = OnceLock::new();
        let key = [
            board.center_m[0],
            board.center_m[1],
            board.size_m[0],
            board.size_m[1],
            z_m,
        ];
        let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
        let mut c = cache.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, m)) = c.iter().find(|(k, _)| *k == key) {
            return Arc::clone(m);
        }
        let m = Arc::new(BoardReach::compute(board, z_m));
        c.push((key, Arc::clone(&m)));
        m
    }

    /// Solve IK at every node (warm-started along each row from the previous solution).
    pub fn compute(board: &BoardSpec, z_m: f64) -> BoardReach {
        let lo_m = [
            board.center_m[0] - board.size_m[0] / 2.0,
            board.center_m[1] - board.size_m[1] / 2.0,
        ];
        let n = [
            (board.size_m[0] / GRID_M).round() as usize + 1,
            (board.size_m[1] / GRID_M).round() as usize + 1,
        ];
        let mut ok = vec![false; n[0] * n[1]];
        let Ok(robot) = Robot::new(
            RobotConfig::default(),
            Scene {
                name: "reach".into(),
                solids: vec![],
                objects: vec![],
                floor_z_m: -10.0,
            },
            &Model::home_configuration(),
        ) else {
            return BoardReach {
                lo_m,
                size_m: board.size_m,
                n,
                z_m,
                ok,
            };
        };
        let down = robot.controller().desired_orientation();
        let home = Model::home_configuration();
        let solve = |p: Vector3<f64>, seed: &Vector7| robot.solve_ik(&p, &down, seed).ok();
        for i in 0..n[0] {
            let mut seed = home;
            for j in 0..n[1] {
                let (x, y) = (
                    lo_m[0] + board.size_m[0] * i as f64 / (n[0] - 1).max(1) as f64,
                    lo_m[1] + board.size_m[1] * j as f64 / (n[1] - 1).max(1) as f64,
                );
                let p = Vector3::new(x, y, z_m);
                let r = (x * x + y * y).sqrt().max(1e-9);
                let out = Vector3::new(
                    x + STRETCH_MARGIN_M * x / r,
                    y + STRETCH_MARGIN_M * y / r,
                    z_m,
                );
                let here = solve(p, &seed).or_else(|| solve(p, &home));
                if let Some(q) = here {
                    seed = q;
                    ok[i * n[1] + j] = solve(out, &q).is_some();
                }
            }
        }
        BoardReach {
            lo_m,
            size_m: board.size_m,
            n,
            z_m,
            ok,
        }
    }

    fn node(&self, i: usize, j: usize) -> bool {
        self.ok[i * self.n[1] + j]
    }

    /// Position of node (i, j).
    fn at(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.lo_m[0] + self.size_m[0] * i as f64 / (self.n[0] - 1).max(1) as f64,
            self.lo_m[1] + self.size_m[1] * j as f64 / (self.n[1] - 1).max(1) as f64,
        )
    }

    /// Is every point of the box (min x, min y, max x, max y) reachable? The box must lie on
    /// the board and every grid cell it touches must have all four corners reachable.
    pub fn contains_box(&self, bx: [f64; 4]) -> bool {
        let s = self.size_m;
        let step = [
            s[0] / (self.n[0] - 1).max(1) as f64,
            s[1] / (self.n[1] - 1).max(1) as f64,
        ];
        let idx = |v: f64, k: usize| (v - self.lo_m[k]) / step[k];
        let (fx0, fy0, fx1, fy1) = (idx(bx[0], 0), idx(bx[1], 1), idx(bx[2], 0), idx(bx[3], 1));
        let tol = 1e-9;
        if fx0 < -tol
            || fy0 < -tol
            || fx1 > (self.n[0] - 1) as f64 + tol
            || fy1 > (self.n[1] - 1) as f64 + tol
        {
            return false;
        }
        let clamp = |v: f64, k: usize| (v.max(0.0) as usize).min(self.n[k] - 1);
        let (i0, j0) = (clamp(fx0.floor(), 0), clamp(fy0.floor(), 1));
        let (i1, j1) = (clamp(fx1.ceil(), 0), clamp(fy1.ceil(), 1));
        (i0..=i1).all(|i| (j0..=j1).all(|j| self.node(i, j)))
    }

    /// Is the point (x, y) reachable?
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.contains_box([x, y, x, y])
    }

    /// Fraction of the board's grid nodes that are reachable.
    pub fn reachable_fraction(&self) -> f64 {
        self.ok.iter().filter(|&&b| b).count() as f64 / self.ok.len().max(1) as f64
    }

    /// Bounding box of the reachable nodes (for error messages).
    pub fn reachable_bounds(&self) -> Option<[f64; 4]> {
        let mut b: Option<[f64; 4]> = None;
        for i in 0..self.n[0] {
            for j in 0..self.n[1] {
                if self.node(i, j) {
                    let (x, y) = self.at(i, j);
                    b = Some(match b {
                        None => [x, y, x, y],
                        Some(v) => [v[0].min(x), v[1].min(y), v[2].max(x), v[3].max(y)],
                    });
                }
            }
        }
        b
    }

    /// Height of the map (m).
    pub fn z_m(&self) -> f64 {
        self.z_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn board() -> BoardSpec {
        BoardSpec {
            center_m: [0.475, 0.0],
            size_m: [0.45, 1.0],
            surface_z_m: 0.0,
        }
    }

    /// The whiteboard: its middle is reachable, the far corners (where the live stain stalled
    /// the arm at full stretch) are not; the map is cached.
    #[test]
    fn whiteboard_middle_reachable_far_corners_not() {
        let r = BoardReach::shared(&board(), 0.02);
        assert!(r.contains(0.475, 0.0));
        assert!(r.contains(0.45, -0.25), "the paper's stain position");
        assert!(r.contains_box([0.40, 0.05, 0.50, 0.15]));
        assert!(!r.contains(0.68, -0.46), "corner at full stretch");
        assert!(!r.contains(0.70, 0.50));
        assert!(!r.contains_box([0.60, -0.50, 0.70, -0.40]));
        assert!(!r.contains(0.9, 0.0), "off the board");
        let f = r.reachable_fraction();
        assert!(f > 0.6 && f < 1.0, "reachable fraction {f}");
        assert!(Arc::ptr_eq(&r, &BoardReach::shared(&board(), 0.02)));
    }
}
