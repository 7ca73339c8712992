//! The behaviour's QP as rows: the objective of one tick ([`Objective`]: drift, CLF/STL row,
//! slack), the CLF row of DS tracking, the hard safety rows, and their solve with the
//! relax-only-on-conflict rule and the safety-only fallback.
//!
//! Must not: choose behaviours or keep behaviour state (`behaviours`).

use nalgebra::{Vector3, Vector4};

use super::library::PlannerParams;
use super::{Events, MotionPlanner};
use crate::barrier::SafetyRows;
use crate::qp::QpProblem;

/// The per-tick description of the behaviour's QP before solving.
pub(super) struct Objective {
    /// Drift (nominal field) d: the command is d + v.
    pub(super) drift: Vector3<f64>,
    /// The CLF/STL row on v: `a·v − η ≤ b`, if any.
    pub(super) row: Option<(Vector3<f64>, f64)>,
    /// The row is hard (STL): relaxed only if it conflicts with safety.
    pub(super) hard_row: bool,
    pub(super) slack_weight: f64,
    pub(super) target: Vector3<f64>,
    /// The reference point at the tracked phase (a learned motion's x*(φ), what its truth
    /// value is measured against); `target` for the other behaviours.
    pub(super) reference_m: Vector3<f64>,
    pub(super) phase: f64,
    pub(super) clf_v: f64,
}

impl MotionPlanner {
    /// Solves min ‖v‖² + λη² with the behaviour row `a·v (− η) ≤ b` and the hard safety rows
    /// on `drift + v`. A hard row is first tried without relaxation; only if that is
    /// infeasible (it conflicts with safety) is it relaxed, and RELAXED reported.
    pub(super) fn solve_rows(
        &mut self,
        row: Option<(Vector3<f64>, f64)>,
        hard_row: bool,
        slack_weight: f64,
        drift: &Vector3<f64>,
        events: &mut Events,
    ) -> crate::qp::QpSolution {
        let mut total = 0.0;
        for relax in [!hard_row, true] {
            self.problem.clear();
            self.problem.slack_weight = slack_weight;
            if let Some((a, b)) = row {
                self.problem.push(
                    Vector4::new(a.x, a.y, a.z, if relax { -1.0 } else { 0.0 }),
                    b,
                );
            }
            push_safety_rows(&mut self.problem, &self.safety, drift);
            let mut sol = self.solver.solve(&self.problem);
            total += sol.solve_time_s;
            sol.solve_time_s = total;
            if sol.status.is_solved() || relax || row.is_none() {
                if sol.eta > 1e-6 {
                    events.insert(Events::RELAXED);
                }
                return sol;
            }
        }
        unreachable!("the relaxed pass always returns")
    }

    /// The command when a QP fails: the velocity that best satisfies the safety rows alone
    /// (a hold if even that fails). Always finite.
    pub(super) fn fallback(&mut self, events: &mut Events) -> Vector3<f64> {
        self.problem.clear();
        push_safety_rows(&mut self.problem, &self.safety, &Vector3::zeros());
        let s = self.solver.solve(&self.problem);
        if s.status.is_solved() {
            s.v
        } else {
            events.insert(Events::QP_FALLBACK);
            Vector3::zeros()
        }
    }
}

pub(super) fn clf_objective(
    drift: Vector3<f64>,
    target: Vector3<f64>,
    xdot_star: Vector3<f64>,
    x: Vector3<f64>,
    phase: f64,
    p: &PlannerParams,
) -> Objective {
    let e = x - target;
    let v = e.norm_squared();
    let g = 2.0 * e;
    // ∂V·(f̂ − ẋ* + v) ≤ −αV + η  ⇔  ∂V·v − η ≤ −αV − ∂V·(f̂ − ẋ*)
    Objective {
        drift,
        row: Some((g, -p.clf_alpha_per_s * v - g.dot(&(drift - xdot_star)))),
        hard_row: false,
        slack_weight: p.clf_slack_weight,
        target,
        reference_m: target,
        phase,
        clf_v: v,
    }
}

/// Safety rows `g·(d + v) ≥ h` as `−g·v ≤ g·d − h` (hard: no η).
pub(super) fn push_safety_rows(problem: &mut QpProblem, rows: &SafetyRows, drift: &Vector3<f64>) {
    for r in rows.rows() {
        problem.push(
            Vector4::new(-r.g.x, -r.g.y, -r.g.z, 0.0),
            r.g.dot(drift) - r.h,
        );
    }
}
