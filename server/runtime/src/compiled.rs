//! The compiled specification of a scenario: the "Model" shared by every run of it.
//!
//! Owns what the runs need once, as the one pipeline (`crate::compile`, which also holds
//! `CompiledScenario::new`) produced it: the Büchi automaton (`rtlplan-automaton`), the
//! planner model with its plan tables, the Assumption-1 analysis and the realizability
//! guarantees (`rtlplan-planner`), the motion model, and the AP bit layout that maps the runtime's
//! σ_u / σ_c (bit i = i-th declared proposition) to automaton letters. Immutable; share it with
//! `Arc` across batch runs so that a hundred seeded runs translate the formula once.

use std::sync::Arc;

use rtlplan_automaton::{Automaton, AutomatonJson};
use rtlplan_planner::{Analysis, Guarantees, PlannerModel};

use crate::behaviours::MotionModel;
use crate::error::Error;
use crate::frame::MAX_SAFETY_SETS;
use crate::scenario::{SafetySet, Scenario};

#[derive(Debug)]
pub struct CompiledScenario {
    pub scenario: Scenario,
    pub automaton: Automaton,
    pub planner: PlannerModel,
    pub analysis: Analysis,
    /// Realizability (issue 12); the planner model carries the winning strategy
    /// when the robot wins anywhere (runs then follow it: `StepOutput::guaranteed`).
    pub guarantees: Guarantees,
    /// Learned motions, per-behaviour motion libraries and safety sets.
    pub motion: MotionModel,
    /// Bit of each uncontrollable / controllable proposition in automaton letters.
    u_bits: Vec<u64>,
    c_bits: Vec<u64>,
    /// Declared APs (uncontrollable, then controllable) for the LTL oracle, bit i = i-th.
    pub ap_names: Vec<String>,
    /// For safety set i (scenario order): its rows in the motion planner's barrier list
    /// (first row, number of rows), see [`cbf_layout`].
    pub cbf_layout: Vec<(u8, u8)>,
}

/// Each set's CBF value (the smallest of its rows) from the motion planner's rows, into
/// `out` (rest zeroed); returns the number of sets written (0 when the rows do not match the
/// layout, e.g. on a tick without a motion step). No allocation.
pub fn per_set_cbf(layout: &[(u8, u8)], rows: &[f64], out: &mut [f64; MAX_SAFETY_SETS]) -> u8 {
    *out = [0.0; MAX_SAFETY_SETS];
    let fits = layout.len() <= MAX_SAFETY_SETS
        && layout
            .iter()
            .all(|&(first, n)| usize::from(first) + usize::from(n) <= rows.len());
    if !fits {
        return 0;
    }
    for (slot, &(first, n)) in out.iter_mut().zip(layout) {
        let (a, b) = (usize::from(first), usize::from(first) + usize::from(n));
        *slot = rows[a..b].iter().copied().fold(f64::INFINITY, f64::min);
    }
    layout.len() as u8
}

/// Where each safety set's values sit in `rtlplan_motion::StepOutput::safety()`: the motion
/// planner lists the plane, then the box's six faces, then the spheres in order, whatever
/// the scenario's order.
pub fn cbf_layout(sets: &[SafetySet]) -> Vec<(u8, u8)> {
    let has_plane = sets.iter().any(|s| matches!(s, SafetySet::Plane { .. }));
    let has_box = sets.iter().any(|s| matches!(s, SafetySet::Box { .. }));
    let sphere0 = u8::from(has_plane) + if has_box { 6 } else { 0 };
    let mut k = 0u8;
    sets.iter()
        .map(|s| match s {
            SafetySet::Plane { .. } => (0, 1),
            SafetySet::Box { .. } => (u8::from(has_plane), 6),
            SafetySet::Sphere { .. } => {
                k += 1;
                (sphere0 + k - 1, 1)
            }
        })
        .collect()
}

impl CompiledScenario {
    /// The compiled specification's parts (from `crate::compile`, the one pipeline:
    /// `CompiledScenario::new` and `compile` live there), with the scenario's motion side
    /// and AP bit layout added.
    pub(crate) fn assemble(
        scenario: &Scenario,
        automaton: Automaton,
        planner: PlannerModel,
        analysis: Analysis,
        guarantees: Guarantees,
    ) -> Result<Arc<CompiledScenario>, Error> {
        let motion = MotionModel::new(scenario)?;
        if scenario.safety.len() > MAX_SAFETY_SETS {
            return Err(Error::Spec(format!(
                "{}: {} safety sets; at most {MAX_SAFETY_SETS}",
                scenario.file,
                scenario.safety.len()
            )));
        }
        let cbf_layout = cbf_layout(&scenario.safety);
        let un: Vec<&str> = scenario
            .uncontrollable
            .iter()
            .map(|u| u.name.as_str())
            .collect();
        let cn: Vec<&str> = scenario
            .controllable
            .iter()
            .map(|b| b.name.as_str())
            .collect();
        let bit = |name: &str| automaton.ap_index(name).map_or(0, |i| 1u64 << i);
        let u_bits = un.iter().map(|n| bit(n)).collect();
        let c_bits = cn.iter().map(|n| bit(n)).collect();
        Ok(Arc::new(CompiledScenario {
            scenario: scenario.clone(),
            ap_names: scenario.ap_names(),
            automaton,
            planner,
            analysis,
            guarantees,
            motion,
            u_bits,
            c_bits,
            cbf_layout,
        }))
    }

    /// The same specification with another motion side: `scenario` must declare the same
    /// formula and propositions (only behaviours' parameters and motions differ), so the
    /// automaton, plan tables and analysis are reused and only the motion model is rebuilt.
    pub fn rebind(&self, scenario: Scenario) -> Result<Arc<CompiledScenario>, Error> {
        if scenario.formula_text != self.scenario.formula_text
            || scenario.ap_names() != self.ap_names
        {
            return Err(Error::Spec(format!(
                "{}: rebinding needs the same formula and propositions",
                scenario.file
            )));
        }
        let motion = MotionModel::new(&scenario)?;
        Ok(Arc::new(CompiledScenario {
            automaton: self.automaton.clone(),
            planner: self.planner.clone(),
            analysis: self.analysis.clone(),
            guarantees: self.guarantees.clone(),
            motion,
            u_bits: self.u_bits.clone(),
            c_bits: self.c_bits.clone(),
            ap_names: self.ap_names.clone(),
            cbf_layout: cbf_layout(&scenario.safety),
            scenario,
        }))
    }

    /// Automaton letter of the runtime's σ_u and σ_c bit sets.
    #[inline]
    pub fn letter(&self, sigma_u: u64, sigma_c: u64) -> (u64, u64) {
        let mut u = 0;
        for (i, b) in self.u_bits.iter().enumerate() {
            if sigma_u >> i & 1 == 1 {
                u |= b;
            }
        }
        let mut c = 0;
        for (i, b) in self.c_bits.iter().enumerate() {
            if sigma_c >> i & 1 == 1 {
                c |= b;
            }
        }
        (u, c)
    }

    /// The oracle's letter: bit i = `ap_names[i]` (uncontrollables, then controllables).
    #[inline]
    pub fn oracle_letter(&self, sigma_u: u64, sigma_c: u64) -> u64 {
        let nu = self.scenario.uncontrollable.len();
        sigma_u | (sigma_c << nu)
    }

    pub fn automaton_json(&self) -> AutomatonJson {
        rtlplan_automaton::to_json(&self.automaton)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::behaviours::MotionModel;
    use proptest::prelude::*;
    use rtlplan_motion::barrier::{SafetyParams, SafetyRows};
    use std::path::Path;

    const HEAD: &str = r#"
name = "sets"
formula = "G F stir"

[[controllable]]
name = "stir"
behaviour = "hold"

[scene]
name = "sets"
solids = []
objects = []
floor_z_m = -0.9

[robot]
q0_rad = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
"#;

    const ASSUMING: &str = r#"
name = "assume"
formula = "G(hot -> stir) & G F press"
assume = ASSUMPTIONS

[[uncontrollable]]
name = "hot"
source = "user"

[[controllable]]
name = "stir"
behaviour = "hold"

[[controllable]]
name = "press"
behaviour = "hold"

[scene]
name = "assume"
solids = []
objects = []
floor_z_m = -0.9

[robot]
q0_rad = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
"#;

    /// Issue 12: `hot` forever blocks `press` (one behaviour at a time), so the
    /// guarantee alone is unrealizable; assuming `hot` drops infinitely often
    /// makes it realizable, and the report says the verdict depends on it.
    #[test]
    fn assumptions_decide_realizability_and_are_reported() {
        use rtlplan_planner::Verdict;
        let compile = |assume: &str| {
            let src = ASSUMING.replace("ASSUMPTIONS", assume);
            let sc = Scenario::parse(&src, "assume.toml", Path::new(".")).unwrap();
            CompiledScenario::new(&sc).unwrap()
        };
        let none = compile("[]");
        assert_eq!(none.guarantees.verdict, Verdict::Unrealizable);
        assert_eq!(none.guarantees.depends_on_assumptions, None);
        let fair = compile(r#"["G F !hot"]"#);
        assert_eq!(fair.guarantees.verdict, Verdict::Realizable);
        assert_eq!(fair.guarantees.depends_on_assumptions, Some(true));
        // `(G F !hot) -> …` has no deterministic Büchi automaton: bounded
        // synthesis on the negation decides it. The planner's strategy tables
        // come from the Büchi game only, so this run is "outside guarantees"
        // (Algorithm 1) although the specification is realizable.
        assert!(
            matches!(
                fair.guarantees.method,
                rtlplan_planner::Method::BoundedRobot { .. }
            ),
            "{:?}",
            fair.guarantees
        );
        // An assumption may not mention a behaviour.
        let src = ASSUMING.replace("ASSUMPTIONS", r#"["G F press"]"#);
        let err = Scenario::parse(&src, "assume.toml", Path::new(".")).unwrap_err();
        assert!(err.to_string().contains("assume[0]"), "{err}");
        assert!(err.to_string().contains("not an uncontrollable"), "{err}");
    }

    fn by_hand(set: &SafetySet, x: [f64; 3]) -> f64 {
        match set {
            SafetySet::Plane {
                point_m,
                normal,
                depth_m,
                ..
            } => (0..3).map(|k| normal[k] * (x[k] - point_m[k])).sum::<f64>() + depth_m,
            SafetySet::Box { min_m, max_m, .. } => (0..3)
                .flat_map(|k| [x[k] - min_m[k], max_m[k] - x[k]])
                .fold(f64::INFINITY, f64::min),
            SafetySet::Sphere {
                center_m, radius_m, ..
            } => (0..3).map(|k| (x[k] - center_m[k]).powi(2)).sum::<f64>() - radius_m * radius_m,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// Differential: the per-set values picked out of the motion planner's own rows equal
        /// each set's formula, whatever the order the scenario lists them in.
        #[test]
        fn per_set_values_match_each_sets_formula(
            plane in any::<bool>(),
            boxed in any::<bool>(),
            spheres in 0usize..=4,
            order in any::<u64>(),
            x in prop::array::uniform3(-1.0f64..1.0),
            c in prop::array::uniform3(-0.5f64..0.5),
        ) {
            let mut sets = Vec::new();
            if plane {
                sets.push(format!("[[safety]]\nname = \"p\"\nkind = \"plane\"\npoint_m = [0.0, 0.0, {}]\nnormal = [{}, 0.3, 1.0]\ndepth_m = 0.01\n", c[2], c[0]));
            }
            if boxed {
                sets.push(format!("[[safety]]\nname = \"b\"\nkind = \"box\"\nmin_m = [{}, -0.7, -0.6]\nmax_m = [0.9, {}, 0.7]\n", c[0] - 0.6, c[1] + 0.6));
            }
            for k in 0..spheres {
                sets.push(format!("[[safety]]\nname = \"s{k}\"\nkind = \"sphere\"\ncenter_m = [{}, {}, {}]\nradius_m = 0.{}\n", c[0] + k as f64 * 0.1, c[1], c[2], k + 1));
            }
            // A seeded shuffle of the declaration order.
            let mut seed = order;
            for i in (1..sets.len()).rev() {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                sets.swap(i, (seed >> 33) as usize % (i + 1));
            }
            let src = format!("{HEAD}\n{}", sets.join("\n"));
            let s = Scenario::parse(&src, "sets.toml", Path::new(".")).unwrap();
            let m = MotionModel::new(&s).unwrap();
            let scene = rtlplan_motion::Scene {
                plane: m.plane,
                workspace: m.workspace,
                spheres: &m.spheres,
            };
            let mut rows = SafetyRows::default();
            rows.build(&scene, &nalgebra::Vector3::from(x), &SafetyParams::default());
            let values: Vec<f64> = rows.rows().iter().map(|r| r.value).collect();
            let mut out = [0.0; MAX_SAFETY_SETS];
            let n = per_set_cbf(&cbf_layout(&s.safety), &values, &mut out);
            prop_assert_eq!(usize::from(n), s.safety.len());
            for (i, set) in s.safety.iter().enumerate() {
                let h = by_hand(set, x);
                prop_assert!((out[i] - h).abs() < 1e-12, "set {} ({}): {} vs {}", i, set.name(), out[i], h);
            }
            prop_assert!(out[s.safety.len()..].iter().all(|v| *v == 0.0));
            // Too few rows (no motion step): nothing is reported.
            if !values.is_empty() {
                prop_assert_eq!(per_set_cbf(&cbf_layout(&s.safety), &values[..values.len() - 1], &mut out), 0);
            }
        }
    }
}
