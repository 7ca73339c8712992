//! The QP of every behaviour: decision z = (v, η) ∈ R³ × R, cost ‖v‖² + λη², linear rows
//! `a_i · z ≤ b_i` (the CLF or STL row with its relaxation η, and the hard safety CBF rows).
//!
//! Two solvers behind one call:
//! - the exact closed form (fast path): with w = (v, √λ η) the problem is the minimum-norm
//!   point of a polyhedron; the solution of a relaxation to one or two rows that satisfies
//!   every row is the global optimum (strict convexity), so enumerating the active sets of
//!   size ≤ 2 (AUTHORS-IMPLEMENTATION §1.4 gives the one-row case) is exact whenever at most
//!   two rows are active at the optimum; otherwise it declines;
//! - clarabel (interior point), set up once with the maximal row count (unused rows are
//!   `0 · z ≤ 1`), its data overwritten in place each solve (`update_P/A/b`, presolve and
//!   zero-dropping off so clarabel accepts the updates).
//!
//! Model/Data: [`QpProblem`] is the per-tick data (fixed capacity, no allocation),
//! [`QpSolver`] the reusable workspace. Never returns a NaN: failures are statuses.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{Vector3, Vector4};

/// Maximal number of rows (1 CLF/STL + 1 plane + 6 box + spheres).
pub const MAX_ROWS: usize = 12;

/// One linear row `a · z ≤ b`, z = (v, η).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    pub a: Vector4<f64>,
    pub b: f64,
}

/// A QP instance (fixed capacity).
#[derive(Debug, Clone, Copy)]
pub struct QpProblem {
    /// Weight λ > 0 of η².
    pub slack_weight: f64,
    rows: [Row; MAX_ROWS],
    len: usize,
}

/// How the QP ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Solved exactly by the closed form.
    ClosedForm,
    /// Solved by clarabel.
    Clarabel,
    /// The hard rows admit no solution (or the solver failed): the result is a fallback.
    Infeasible,
    /// clarabel stopped without a solution (iteration limit, numerical error).
    SolverFailed,
}

impl QpStatus {
    pub fn is_solved(self) -> bool {
        matches!(self, QpStatus::ClosedForm | QpStatus::Clarabel)
    }
}

/// A QP result (finite by construction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSolution {
    pub v: Vector3<f64>,
    pub eta: f64,
    pub status: QpStatus,
    pub solve_time_s: f64,
}

impl Default for QpProblem {
    fn default() -> Self {
        QpProblem::new(1.0)
    }
}

impl QpProblem {
    pub fn new(slack_weight: f64) -> Self {
        QpProblem {
            slack_weight,
            rows: [Row {
                a: Vector4::zeros(),
                b: 0.0,
            }; MAX_ROWS],
            len: 0,
        }
    }

    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Adds a row; returns false (and drops it) when full.
    pub fn push(&mut self, a: Vector4<f64>, b: f64) -> bool {
        if self.len == MAX_ROWS {
            return false;
        }
        self.rows[self.len] = Row { a, b };
        self.len += 1;
        true
    }

    pub fn rows(&self) -> &[Row] {
        &self.rows[..self.len]
    }

    /// True when every number is finite and λ > 0.
    pub fn is_finite(&self) -> bool {
        self.slack_weight.is_finite()
            && self.slack_weight > 0.0
            && self
                .rows()
                .iter()
                .all(|r| r.b.is_finite() && r.a.iter().all(|x| x.is_finite()))
    }

    /// Largest row violation `max(a·z − b)` (scaled by ‖a‖) at z.
    pub fn max_violation(&self, z: &Vector4<f64>) -> f64 {
        self.rows()
            .iter()
            .map(|r| {
                let n = r.a.norm();
                if n > 0.0 {
                    (r.a.dot(z) - r.b) / n
                } else {
                    -r.b
                }
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Cost ‖v‖² + λη².
    pub fn cost(&self, z: &Vector4<f64>) -> f64 {
        z.x * z.x + z.y * z.y + z.z * z.z + self.slack_weight * z.w * z.w
    }
}

/// Feasibility tolerance of the closed form, relative to the row norm.
const FEAS_TOL: f64 = 1e-10;

/// The exact closed form for optima with at most two active rows. Returns `None` when more
/// rows are active (the caller then uses clarabel) or when the rows are infeasible.
pub fn solve_closed_form(problem: &QpProblem) -> Option<Vector4<f64>> {
    let s = problem.slack_weight.sqrt();
    let scale = Vector4::new(1.0, 1.0, 1.0, 1.0 / s);
    // rows in w-coordinates: ã = a ∘ scale, normalised to unit length.
    let mut at = [Vector4::zeros(); MAX_ROWS];
    let mut bt = [0.0; MAX_ROWS];
    let n = problem.rows().len();
    for (i, r) in problem.rows().iter().enumerate() {
        let a = r.a.component_mul(&scale);
        let norm = a.norm();
        if norm == 0.0 {
            if r.b < 0.0 {
                return None;
            }
            at[i] = Vector4::zeros();
            bt[i] = 1.0;
        } else {
            at[i] = a / norm;
            bt[i] = r.b / norm;
        }
    }
    let feasible =
        |w: &Vector4<f64>| (0..n).all(|i| at[i].dot(w) <= bt[i] + FEAS_TOL * (1.0 + bt[i].abs()));
    let unscale = |w: Vector4<f64>| Vector4::new(w.x, w.y, w.z, w.w / s);
    let w0 = Vector4::zeros();
    if feasible(&w0) {
        return Some(w0);
    }
    for i in 0..n {
        if bt[i] < 0.0 && at[i] != Vector4::zeros() {
            let w = at[i] * bt[i];
            if feasible(&w) {
                return Some(unscale(w));
            }
        }
    }
    for i in 0..n {
        for j in (i + 1)..n {
            let g = at[i].dot(&at[j]);
            let det = 1.0 - g * g;
            if det < 1e-12 || at[i] == Vector4::zeros() || at[j] == Vector4::zeros() {
                continue;
            }
            let mi = (bt[i] - g * bt[j]) / det;
            let mj = (bt[j] - g * bt[i]) / det;
            if mi > 1e-15 || mj > 1e-15 {
                continue; // a multiplier of the wrong sign: not this active set
            }
            let w = at[i] * mi + at[j] * mj;
            if feasible(&w) {
                return Some(unscale(w));
            }
        }
    }
    None
}

/// The reusable clarabel workspace (problem structure built once).
pub struct QpSolver {
    solver: DefaultSolver<f64>,
    p_vals: Vec<f64>,
    a_vals: Vec<f64>,
    b_vals: Vec<f64>,
    last_weight: f64,
    /// Use the closed form when it applies (true by default).
    pub closed_form_first: bool,
}

impl std::fmt::Debug for QpSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpSolver")
            .field("closed_form_first", &self.closed_form_first)
            .finish()
    }
}

impl Default for QpSolver {
    fn default() -> Self {
        Self::new()
    }
}

impl QpSolver {
    /// Builds the clarabel problem structure once: P = 2 diag(1,1,1,λ), dense A of
    /// `MAX_ROWS × 4`, nonnegative cone.
    pub fn new() -> Self {
        let n = 4;
        let m = MAX_ROWS;
        let p_vals = vec![2.0, 2.0, 2.0, 2.0];
        let p = CscMatrix::new(n, n, vec![0, 1, 2, 3, 4], vec![0, 1, 2, 3], p_vals.clone());
        let colptr: Vec<usize> = (0..=n).map(|j| j * m).collect();
        let rowval: Vec<usize> = (0..n).flat_map(|_| 0..m).collect();
        // A placeholder with every entry structurally present (values overwritten per solve).
        let a_vals: Vec<f64> = (0..n * m)
            .map(|k| if k / m == k % m % n { 1.0 } else { 0.0 })
            .collect();
        let a = CscMatrix::new(m, n, colptr, rowval, a_vals.clone());
        let b_vals = vec![1.0; m];
        let settings = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            equilibrate_enable: false,
            max_iter: 50,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            ..DefaultSettings::default()
        };
        let cones = [NonnegativeConeT(m)];
        let solver = DefaultSolver::new(&p, &[0.0; 4], &a, &b_vals, &cones, settings)
            .expect("the fixed QP structure is valid");
        QpSolver {
            solver,
            p_vals,
            a_vals,
            b_vals,
            last_weight: 1.0,
            closed_form_first: true,
        }
    }

    /// Solves with the closed form when it applies, else clarabel. Never yields NaN.
    pub fn solve(&mut self, problem: &QpProblem) -> QpSolution {
        let start = Instant::now();
        let fail = |status, start: Instant| QpSolution {
            v: Vector3::zeros(),
            eta: 0.0,
            status,
            solve_time_s: start.elapsed().as_secs_f64(),
        };
        if !problem.is_finite() {
            return fail(QpStatus::SolverFailed, start);
        }
        if self.closed_form_first
            && let Some(z) = solve_closed_form(problem)
        {
            return QpSolution {
                v: z.xyz(),
                eta: z.w,
                status: QpStatus::ClosedForm,
                solve_time_s: start.elapsed().as_secs_f64(),
            };
        }
        match self.solve_clarabel(problem) {
            Ok(z) => QpSolution {
                v: z.xyz(),
                eta: z.w,
                status: QpStatus::Clarabel,
                solve_time_s: start.elapsed().as_secs_f64(),
            },
            Err(status) => fail(status, start),
        }
    }

    /// Interior-point iterations of the last clarabel solve.
    pub fn iterations(&self) -> u32 {
        self.solver.solution.iterations
    }

    /// Solves with clarabel only (tests and benches cross-check with this).
    pub fn solve_clarabel(&mut self, problem: &QpProblem) -> Result<Vector4<f64>, QpStatus> {
        let m = MAX_ROWS;
        if (problem.slack_weight - self.last_weight).abs() > 0.0 {
            self.p_vals[3] = 2.0 * problem.slack_weight;
            self.solver
                .update_P(&self.p_vals)
                .map_err(|_| QpStatus::SolverFailed)?;
            self.last_weight = problem.slack_weight;
        }
        for (i, slot) in self.b_vals.iter_mut().enumerate() {
            let (a, b) = match problem.rows().get(i) {
                Some(r) => {
                    let n = r.a.norm();
                    if n > 0.0 {
                        (r.a / n, r.b / n)
                    } else {
                        (Vector4::zeros(), r.b.signum())
                    }
                }
                None => (Vector4::zeros(), 1.0),
            };
            *slot = b;
            for j in 0..4 {
                self.a_vals[j * m + i] = a[j];
            }
        }
        self.solver
            .update_A(&self.a_vals)
            .map_err(|_| QpStatus::SolverFailed)?;
        self.solver
            .update_b(&self.b_vals)
            .map_err(|_| QpStatus::SolverFailed)?;
        self.solver.solve();
        let sol = &self.solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let z = Vector4::new(sol.x[0], sol.x[1], sol.x[2], sol.x[3]);
                if z.iter().all(|v| v.is_finite()) {
                    Ok(z)
                } else {
                    Err(QpStatus::SolverFailed)
                }
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Err(QpStatus::Infeasible)
            }
            _ => Err(QpStatus::SolverFailed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_problem(rng: &mut ChaCha8Rng, rows: usize) -> QpProblem {
        let mut p = QpProblem::new(10f64.powf(rng.random_range(-1.0..4.0)));
        for k in 0..rows {
            let mut a = Vector4::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                0.0,
            );
            a *= 10f64.powf(rng.random_range(-2.0..1.0));
            if k == 0 {
                a.w = -1.0; // the CLF row carries the relaxation
            }
            let b = rng.random_range(-2.0..1.0) * a.norm();
            p.push(a, b);
        }
        p
    }

    /// KKT of min ‖v‖²+λη² s.t. Az ≤ b at z with multipliers from an NNLS on the active rows.
    fn kkt_ok(p: &QpProblem, z: &Vector4<f64>) -> bool {
        if p.max_violation(z) > 1e-7 {
            return false;
        }
        let grad = Vector4::new(2.0 * z.x, 2.0 * z.y, 2.0 * z.z, 2.0 * p.slack_weight * z.w);
        let active: Vec<&Row> = p
            .rows()
            .iter()
            .filter(|r| (r.a.dot(z) - r.b).abs() <= 1e-7 * (1.0 + r.a.norm()))
            .collect();
        // grad + Σ μ a = 0, μ ≥ 0: least squares over the (≤ 2 in these tests... or more) active rows
        if active.is_empty() {
            return grad.norm() < 1e-7;
        }
        let m = active.len();
        let a = nalgebra::DMatrix::from_fn(4, m, |i, j| active[j].a[i]);
        let svd = a.clone().svd(true, true);
        let mu = svd
            .solve(
                &(-nalgebra::DVector::from_column_slice(grad.as_slice())),
                1e-12,
            )
            .unwrap();
        let resid = &a * &mu + nalgebra::DVector::from_column_slice(grad.as_slice());
        resid.norm() < 1e-6 * (1.0 + grad.norm()) && mu.iter().all(|&x| x > -1e-6)
    }

    #[test]
    fn closed_form_agrees_with_clarabel_on_random_instances() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut solver = QpSolver::new();
        let (mut compared, mut declined) = (0, 0);
        for case in 0..4000 {
            let rows = 1 + case % 4;
            let p = random_problem(&mut rng, rows);
            let clar = solver.solve_clarabel(&p);
            match solve_closed_form(&p) {
                Some(z) => {
                    assert!(
                        kkt_ok(&p, &z),
                        "closed form fails KKT on case {case}: {p:?} {z:?}"
                    );
                    let zc = clar.unwrap_or_else(|s| {
                        panic!("clarabel {s:?} where the closed form solved case {case}")
                    });
                    assert!(
                        (z - zc).norm() <= 1e-6 * (1.0 + z.norm()),
                        "case {case}: closed {z:?} clarabel {zc:?}"
                    );
                    compared += 1;
                }
                None => {
                    // more than two active rows (or infeasible): clarabel must agree it's not a ≤2-active optimum
                    declined += 1;
                    if let Ok(zc) = clar {
                        assert!(kkt_ok(&p, &zc), "clarabel fails KKT on case {case}");
                        let active = p
                            .rows()
                            .iter()
                            .filter(|r| (r.a.dot(&zc) - r.b).abs() < 1e-6 * (1.0 + r.a.norm()))
                            .count();
                        assert!(
                            active >= 3,
                            "case {case}: closed form declined with {active} active rows"
                        );
                    }
                }
            }
        }
        assert!(
            compared >= 3000,
            "only {compared} compared ({declined} declined)"
        );
    }

    #[test]
    fn non_finite_problem_is_a_status_not_a_nan() {
        let mut solver = QpSolver::new();
        let mut p = QpProblem::new(1.0);
        p.push(Vector4::new(f64::NAN, 0.0, 0.0, 0.0), 1.0);
        let s = solver.solve(&p);
        assert_eq!(s.status, QpStatus::SolverFailed);
        assert!(s.v.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn contradictory_hard_rows_are_infeasible() {
        let mut solver = QpSolver::new();
        let mut p = QpProblem::new(1.0);
        p.push(Vector4::new(1.0, 0.0, 0.0, 0.0), -1.0); // v_x ≤ −1
        p.push(Vector4::new(-1.0, 0.0, 0.0, 0.0), -1.0); // v_x ≥ 1
        p.push(Vector4::new(0.0, 1.0, 0.0, 0.0), -1.0);
        let s = solver.solve(&p);
        assert_eq!(s.status, QpStatus::Infeasible);
        assert!(s.v.iter().all(|x| x.is_finite()));
    }
}
