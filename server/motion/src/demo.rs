//! Demonstrations: timed position samples of one motion, read from and written to CSV.
//!
//! Owns the CSV layout (`demo_index,t,x,y,z,...`, the layout of the authors' exports and of
//! the project's own generated demos). Does not learn anything and does not touch models.

use nalgebra::Vector3;

use crate::MotionError;

/// One demonstration: strictly increasing times (s, starting anywhere), positions (m) and,
/// for full-pose demonstrations, the tool orientation at each sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    pub t_s: Vec<f64>,
    pub pos_m: Vec<Vector3<f64>>,
    /// Orientation quaternions (w, x, y, z), one per sample, or empty (position only).
    pub quat_wxyz: Vec<[f64; 4]>,
}

impl Demo {
    /// A position-only demonstration.
    pub fn new(t_s: Vec<f64>, pos_m: Vec<Vector3<f64>>) -> Self {
        Demo {
            t_s,
            pos_m,
            quat_wxyz: Vec::new(),
        }
    }

    /// Duration from the first to the last sample.
    pub fn duration_s(&self) -> f64 {
        self.t_s.last().copied().unwrap_or(0.0) - self.t_s.first().copied().unwrap_or(0.0)
    }

    /// Polyline length.
    pub fn path_length_m(&self) -> f64 {
        self.pos_m.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }
}

/// Header written by [`write_demos_csv`]; the reader needs only the first five columns.
pub const CSV_HEADER: &str = "demo_index,t,x,y,z,vx,vy,vz,tau,qw,qx,qy,qz";

/// Parses demonstrations from CSV text. The first line must be a header whose first five
/// names are `demo_index,t,x,y,z`; when it also names `qw,qx,qy,qz` those columns are read as
/// the orientation (every row must then hold finite values), other columns are ignored. Rows
/// of one demo are contiguous; times must increase strictly within a demo.
pub fn parse_demos_csv(text: &str, source_name: &str) -> Result<Vec<Demo>, MotionError> {
    let err = |line: usize, message: String| MotionError::Csv {
        source_name: source_name.to_string(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate();
    let (_, header) = lines.next().ok_or_else(|| err(1, "empty file".into()))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let expected = ["demo_index", "t", "x", "y", "z"];
    if names.len() < 5 || names[..5] != expected {
        return Err(err(
            1,
            format!("header must start with demo_index,t,x,y,z, found {header:?}"),
        ));
    }
    let quat_cols: Option<[usize; 4]> = {
        let at = |n: &str| names.iter().position(|h| *h == n);
        match (at("qw"), at("qx"), at("qy"), at("qz")) {
            (Some(w), Some(x), Some(y), Some(z)) => Some([w, x, y, z]),
            _ => None,
        }
    };
    let mut demos: Vec<Demo> = Vec::new();
    let mut current_index: Option<i64> = None;
    for (i, line) in lines {
        let line_no = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() < 5 {
            return Err(err(
                line_no,
                format!("expected at least 5 fields, found {}", fields.len()),
            ));
        }
        let index: i64 = fields[0].parse().map_err(|_| {
            err(
                line_no,
                format!("demo_index {:?} is not an integer", fields[0]),
            )
        })?;
        let mut vals = [0.0f64; 4];
        for (k, name) in ["t", "x", "y", "z"].iter().enumerate() {
            let v: f64 = fields[k + 1].parse().map_err(|_| {
                err(
                    line_no,
                    format!("{name} {:?} is not a number", fields[k + 1]),
                )
            })?;
            if !v.is_finite() {
                return Err(err(line_no, format!("{name} is not finite")));
            }
            vals[k] = v;
        }
        if current_index != Some(index) {
            if current_index.is_some_and(|c| index < c) {
                return Err(err(
                    line_no,
                    format!(
                        "demo_index {index} after {}: demos must be contiguous and increasing",
                        current_index.unwrap_or(0)
                    ),
                ));
            }
            current_index = Some(index);
            demos.push(Demo::new(Vec::new(), Vec::new()));
        }
        let demo = demos.last_mut().expect("pushed above");
        if let Some(&last) = demo.t_s.last()
            && vals[0] <= last
        {
            return Err(err(
                line_no,
                format!("t = {} does not increase (previous {last})", vals[0]),
            ));
        }
        if let Some(cols) = quat_cols {
            let mut q = [0.0f64; 4];
            for (k, (&c, name)) in cols.iter().zip(["qw", "qx", "qy", "qz"]).enumerate() {
                let v: f64 = fields
                    .get(c)
                    .ok_or_else(|| err(line_no, format!("missing column {name}")))?
                    .parse()
                    .map_err(|_| err(line_no, format!("{name} {:?} is not a number", fields[c])))?;
                if !v.is_finite() {
                    return Err(err(line_no, format!("{name} is not finite")));
                }
                q[k] = v;
            }
            if q.iter().map(|v| v * v).sum::<f64>() < 1e-12 {
                return Err(err(line_no, "quaternion qw,qx,qy,qz is zero".into()));
            }
            demo.quat_wxyz.push(q);
        }
        demo.t_s.push(vals[0]);
        demo.pos_m.push(Vector3::new(vals[1], vals[2], vals[3]));
    }
    if demos.is_empty() {
        return Err(err(2, "no samples".into()));
    }
    Ok(demos)
}

/// Reads demonstrations from a CSV file.
pub fn read_demos_csv(path: &std::path::Path) -> Result<Vec<Demo>, MotionError> {
    let text = std::fs::read_to_string(path).map_err(|source| MotionError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_demos_csv(&text, &path.display().to_string())
}

/// Writes demonstrations in the authors' column layout. Velocities are central differences,
/// `tau` the normalised time, orientation the demo's own or, for a position-only demo, the
/// tool pointing down (`qw,qx,qy,qz = 0,1,0,0`).
pub fn write_demos_csv(demos: &[Demo]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for (d, demo) in demos.iter().enumerate() {
        let n = demo.t_s.len();
        let t0 = demo.t_s[0];
        let dur = demo.duration_s().max(f64::MIN_POSITIVE);
        for k in 0..n {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            let v = if b > a {
                (demo.pos_m[b] - demo.pos_m[a]) / (demo.t_s[b] - demo.t_s[a])
            } else {
                Vector3::zeros()
            };
            let p = demo.pos_m[k];
            let q = demo
                .quat_wxyz
                .get(k)
                .copied()
                .unwrap_or([0.0, 1.0, 0.0, 0.0]);
            out.push_str(&format!(
                "{d},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}\n",
                demo.t_s[k] - t0,
                p.x,
                p.y,
                p.z,
                v.x,
                v.y,
                v.z,
                (demo.t_s[k] - t0) / dur,
                q[0],
                q[1],
                q[2],
                q[3]
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let demos = vec![Demo {
            t_s: vec![0.0, 0.1, 0.2],
            pos_m: vec![
                Vector3::new(0.1, 0.2, 0.3),
                Vector3::new(0.2, 0.2, 0.3),
                Vector3::new(0.3, 0.2, 0.3),
            ],
            quat_wxyz: vec![
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.6, 0.8, 0.0, 0.0],
            ],
        }];
        let text = write_demos_csv(&demos);
        let back = parse_demos_csv(&text, "mem").unwrap();
        assert_eq!(back.len(), 1);
        assert!((back[0].pos_m[2] - demos[0].pos_m[2]).norm() < 1e-6);
        assert_eq!(back[0].quat_wxyz, demos[0].quat_wxyz);
        let e = parse_demos_csv(
            "demo_index,t,x,y,z,qw,qx,qy,qz\n0,0,1,2,3,0,0,0,0\n",
            "f.csv",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(":2") && e.contains("zero"), "{e}");

        let e = parse_demos_csv("a,b\n", "f.csv").unwrap_err().to_string();
        assert!(e.contains("f.csv:1"), "{e}");
        let e = parse_demos_csv("demo_index,t,x,y,z\n0,0,1,2,nan\n", "f.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains(":2") && e.contains("z"), "{e}");
        let e = parse_demos_csv("demo_index,t,x,y,z\n0,0,1,2,3\n0,0,1,2,3\n", "f.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains(":3") && e.contains("increase"), "{e}");
        let e = parse_demos_csv("demo_index,t,x,y,z\n0,0,1,2\n", "f.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("5 fields"), "{e}");
    }
}
