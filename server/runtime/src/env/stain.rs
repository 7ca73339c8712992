//! The stain on the board and the camera that sees it.
//!
//! Owns the physical stain (a rectangle on the board, discretised into coverage cells that are
//! wiped when the TCP passes over them in contact) and the simulated camera (reports a noisy
//! bounding box `latency_s` after the stain appears; reports "gone" as soon as the stain is
//! wiped off, because wiping is what removes it). Times are simulated seconds.
//! Must not know about behaviours: coverage is measured from the TCP path alone.

use std::sync::Arc;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::reach::BoardReach;
use crate::scenario::{BoardSpec, CameraParams, StainParams};

/// Most cells a stain can have (1 m × 1 m at 1 cm would be 10 000; sizes are validated).
pub const MAX_CELLS: usize = 4096;

#[derive(Clone, Debug)]
pub struct Stain {
    board: BoardSpec,
    camera: CameraParams,
    params: StainParams,
    /// Physical stain, if any: box (min x, min y, max x, max y).
    present: Option<[f64; 4]>,
    appeared_s: f64,
    /// The camera's box, once detected.
    detected: Option<[f64; 4]>,
    nx: usize,
    ny: usize,
    cells: Vec<bool>,
    wiped: usize,
    /// Where the robot can wipe (a stain elsewhere is refused).
    reach: Arc<BoardReach>,
}

fn rand_normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller; deterministic for the session's seed.
    let u1: f64 = rng.random::<f64>().max(1e-12);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl Stain {
    pub fn new(board: BoardSpec, camera: CameraParams, params: StainParams) -> Stain {
        let reach = BoardReach::shared(&board, board.surface_z_m + params.tool_height_m);
        Stain {
            reach,
            board,
            camera,
            params,
            present: None,
            appeared_s: 0.0,
            detected: None,
            nx: 0,
            ny: 0,
            cells: Vec::with_capacity(MAX_CELLS),
            wiped: 0,
        }
    }

    /// Place a stain (replacing any other). Returns false when [`Stain::check`] refuses it.
    pub fn place(&mut self, center_m: [f64; 2], size_m: [f64; 2], now_s: f64) -> bool {
        let Ok(bx) = self.check(center_m, size_m) else {
            return false;
        };
        self.place_box(bx, now_s);
        true
    }

    /// The box a stain placed here would have: clipped to the board (ink cannot lie beyond
    /// its edge), and refused with the reason when it misses the board or when any part of it
    /// is out of the robot's reach with the tool down (a stain it cannot wipe would leave the
    /// arm stalled at full stretch with the task owed forever).
    pub fn check(&self, center_m: [f64; 2], size_m: [f64; 2]) -> Result<[f64; 4], String> {
        let b = &self.board;
        let lo = [
            b.center_m[0] - b.size_m[0] / 2.0,
            b.center_m[1] - b.size_m[1] / 2.0,
        ];
        let hi = [
            b.center_m[0] + b.size_m[0] / 2.0,
            b.center_m[1] + b.size_m[1] / 2.0,
        ];
        let bx = [
            (center_m[0] - size_m[0] / 2.0).max(lo[0]),
            (center_m[1] - size_m[1] / 2.0).max(lo[1]),
            (center_m[0] + size_m[0] / 2.0).min(hi[0]),
            (center_m[1] + size_m[1] / 2.0).min(hi[1]),
        ];
        if bx[2] - bx[0] < 1e-3 || bx[3] - bx[1] < 1e-3 {
            return Err(format!(
                "stain at ({:.3}, {:.3}) m of size {:.3} × {:.3} m misses the board \
                 (x {:.3}..{:.3}, y {:.3}..{:.3})",
                center_m[0], center_m[1], size_m[0], size_m[1], lo[0], hi[0], lo[1], hi[1]
            ));
        }
        if !self.reach.contains_box(bx) {
            let r = self.reach.reachable_bounds().unwrap_or([0.0; 4]);
            return Err(format!(
                "stain box x {:.3}..{:.3}, y {:.3}..{:.3} m is partly out of the robot's reach \
                 with the tool down at the wiping height (the reachable part of the board spans \
                 at most x {:.3}..{:.3}, y {:.3}..{:.3} m, less near its far corners); place it \
                 nearer the robot",
                bx[0], bx[2], bx[1], bx[3], r[0], r[2], r[1], r[3]
            ));
        }
        Ok(bx)
    }

    fn place_box(&mut self, bx: [f64; 4], now_s: f64) {
        let mut cell = self.params.cell_m;
        let mut nx = ((bx[2] - bx[0]) / cell).ceil() as usize;
        let mut ny = ((bx[3] - bx[1]) / cell).ceil() as usize;
        while nx * ny > MAX_CELLS {
            cell *= 1.5;
            nx = ((bx[2] - bx[0]) / cell).ceil() as usize;
            ny = ((bx[3] - bx[1]) / cell).ceil() as usize;
        }
        self.nx = nx.max(1);
        self.ny = ny.max(1);
        self.cells.clear();
        self.cells.resize(self.nx * self.ny, false);
        self.wiped = 0;
        self.present = Some(bx);
        self.appeared_s = now_s;
        self.detected = None;
    }

    /// The reachable part of the board.
    pub fn reach(&self) -> &BoardReach {
        &self.reach
    }

    pub fn clear(&mut self) {
        self.present = None;
        self.detected = None;
    }

    /// Advance the camera and the wiping; `tcp` is the tool position.
    pub fn step(&mut self, now_s: f64, tcp: [f64; 3], rng: &mut ChaCha8Rng) {
        let Some(bx) = self.present else { return };
        if self.detected.is_none() && now_s - self.appeared_s >= self.camera.latency_s {
            let n = self.camera.noise_m;
            let mut d = bx;
            for v in &mut d {
                *v += n * rand_normal(rng);
            }
            if d[2] < d[0] {
                d.swap(0, 2);
            }
            if d[3] < d[1] {
                d.swap(1, 3);
            }
            self.detected = Some(d);
        }
        // Wiping: cells within the wipe radius of the TCP, when in contact with the board.
        let h = tcp[2] - self.board.surface_z_m;
        if h > self.params.contact_height_m {
            return;
        }
        let r = self.params.wipe_radius_m;
        let cw = (bx[2] - bx[0]) / self.nx as f64;
        let ch = (bx[3] - bx[1]) / self.ny as f64;
        let i0 = (((tcp[0] - r - bx[0]) / cw).floor().max(0.0)) as usize;
        let i1 = (((tcp[0] + r - bx[0]) / cw).ceil().max(0.0) as usize).min(self.nx);
        let j0 = (((tcp[1] - r - bx[1]) / ch).floor().max(0.0)) as usize;
        let j1 = (((tcp[1] + r - bx[1]) / ch).ceil().max(0.0) as usize).min(self.ny);
        for i in i0..i1 {
            let cx = bx[0] + (i as f64 + 0.5) * cw;
            for j in j0..j1 {
                let cy = bx[1] + (j as f64 + 0.5) * ch;
                let k = i * self.ny + j;
                if !self.cells[k] && (cx - tcp[0]).powi(2) + (cy - tcp[1]).powi(2) <= r * r {
                    self.cells[k] = true;
                    self.wiped += 1;
                }
            }
        }
        if self.covered_fraction() >= self.params.clear_fraction {
            self.clear();
        }
    }

    pub fn present(&self) -> Option<[f64; 4]> {
        self.present
    }

    /// What the camera reports: the proposition `stain`.
    pub fn detected(&self) -> Option<[f64; 4]> {
        self.detected
    }

    pub fn covered_fraction(&self) -> f64 {
        if self.cells.is_empty() {
            0.0
        } else {
            self.wiped as f64 / self.cells.len() as f64
        }
    }

    pub fn board(&self) -> &BoardSpec {
        &self.board
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn stain() -> Stain {
        Stain::new(
            BoardSpec {
                center_m: [0.5, 0.0],
                size_m: [0.6, 1.0],
                surface_z_m: 0.0,
            },
            CameraParams {
                latency_s: 0.3,
                noise_m: 0.002,
            },
            StainParams::default(),
        )
    }

    #[test]
    fn camera_reports_after_latency_and_wiping_clears() {
        let mut s = stain();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert!(s.place([0.5, 0.0], [0.1, 0.1], 1.0));
        s.step(1.2, [0.0, 0.0, 0.5], &mut rng);
        assert!(s.detected().is_none());
        s.step(1.31, [0.0, 0.0, 0.5], &mut rng);
        let d = s.detected().expect("detected after latency");
        assert!(
            (d[0] - 0.45).abs() < 0.02 && (d[3] - 0.05).abs() < 0.02,
            "{d:?}"
        );
        // Hovering above contact height wipes nothing.
        s.step(1.4, [0.5, 0.0, 0.2], &mut rng);
        assert_eq!(s.covered_fraction(), 0.0);
        // A raster in contact, 2 cm stripes, wipes it off.
        let mut x = 0.44;
        while x <= 0.56 && s.present().is_some() {
            let mut y = -0.06;
            while y <= 0.06 && s.present().is_some() {
                s.step(2.0, [x, y, 0.01], &mut rng);
                y += 0.005;
            }
            x += 0.02;
        }
        assert!(s.present().is_none() && s.detected().is_none());
    }

    #[test]
    fn stain_off_the_board_is_refused() {
        let mut s = stain();
        assert!(!s.place([5.0, 5.0], [0.1, 0.1], 0.0));
        assert!(s.present().is_none());
        let e = s.check([5.0, 5.0], [0.1, 0.1]).unwrap_err();
        assert!(e.contains("misses the board"), "{e}");
    }

    /// A stain the robot cannot wipe with the tool down (the whiteboard's far corner, where
    /// the arm stalled at full stretch) is refused with the reason; one in reach is clipped to
    /// the board edge and accepted.
    #[test]
    fn unreachable_stain_is_refused_with_the_reason() {
        let board = BoardSpec {
            center_m: [0.475, 0.0],
            size_m: [0.45, 1.0],
            surface_z_m: 0.0,
        };
        let mut s = Stain::new(
            board,
            CameraParams {
                latency_s: 0.3,
                noise_m: 0.004,
            },
            StainParams::default(),
        );
        let e = s.check([0.68, -0.46], [0.04, 0.04]).unwrap_err();
        assert!(e.contains("out of the robot's reach"), "{e}");
        assert!(!s.place([0.68, -0.46], [0.04, 0.04], 0.0));
        assert!(s.present().is_none());
        // Near the robot-side edge: clipped to the board (x ≥ 0.25), accepted.
        let bx = s.check([0.26, 0.1], [0.06, 0.06]).unwrap();
        assert!((bx[0] - 0.25).abs() < 1e-12, "{bx:?}");
        assert!(s.place([0.45, -0.25], [0.10, 0.12], 0.0));
    }
}
