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
use crate::diagnostics::Diagnostics;
use crate::safety::SafetyModel;
use crate::scenario::Scenario;

#[derive(Debug)]
pub struct CompiledScenario {
    pub scenario: Scenario,
    pub automaton: Automaton,
    pub planner: PlannerModel,
    pub analysis: Analysis,
    /// Realizability (issue 12); the planner model carries the winning strategy
    /// when the robot wins anywhere (runs then follow it: `StepOutput::guaranteed`).
    pub guarantees: Guarantees,
    /// Learned motions and per-behaviour motion libraries.
    pub motion: MotionModel,
    /// The safety sets: barrier inputs, row layout, margins.
    pub safety: SafetyModel,
    /// Bit of each uncontrollable / controllable proposition in automaton letters.
    u_bits: Vec<u64>,
    c_bits: Vec<u64>,
    /// Declared APs (uncontrollable, then controllable) for the LTL oracle, bit i = i-th.
    pub ap_names: Vec<String>,
}

impl CompiledScenario {
    /// The compiled specification's parts (from `crate::compile`, the one pipeline:
    /// `CompiledScenario::new` and `compile` live there), with the scenario's motion side
    /// and AP bit layout added. A motion or safety set the motion planner refuses is a
    /// located finding (code `motion` / `safety`).
    pub(crate) fn assemble(
        scenario: &Scenario,
        automaton: Automaton,
        planner: PlannerModel,
        analysis: Analysis,
        guarantees: Guarantees,
    ) -> Result<Arc<CompiledScenario>, Diagnostics> {
        let (motion, safety) = motion_side(scenario)?;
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
            safety,
            u_bits,
            c_bits,
        }))
    }

    /// The same specification with another motion side: `scenario` must declare the same
    /// formula and propositions (only behaviours' parameters and motions differ), so the
    /// automaton, plan tables and analysis are reused and only the motion model is rebuilt.
    /// Otherwise a finding (code `rebind`) at `scenario`'s formula.
    pub fn rebind(&self, scenario: Scenario) -> Result<Arc<CompiledScenario>, Diagnostics> {
        if scenario.formula_text != self.scenario.formula_text
            || scenario.ap_names() != self.ap_names
        {
            let mut d = Diagnostics::default();
            d.push(
                scenario.formula_where(),
                "error",
                "rebind",
                "rebinding needs the same formula and propositions".into(),
                Some(0..scenario.formula_text.len()),
            );
            return Err(d);
        }
        let (motion, safety) = motion_side(&scenario)?;
        Ok(Arc::new(CompiledScenario {
            automaton: self.automaton.clone(),
            planner: self.planner.clone(),
            analysis: self.analysis.clone(),
            guarantees: self.guarantees.clone(),
            motion,
            u_bits: self.u_bits.clone(),
            c_bits: self.c_bits.clone(),
            ap_names: self.ap_names.clone(),
            safety,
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

    /// Automaton AP bit of each scenario uncontrollable (0: the automaton lacks it).
    pub(crate) fn u_bits(&self) -> &[u64] {
        &self.u_bits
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

/// Whether `s`'s motions and safety sets are ones the motion planner takes (what a compile
/// builds besides the specification), as located findings (codes `motion`, `safety`): for
/// checks that stop before the compile (`rtlplan check <scenario>`).
pub fn check_motion_side(s: &Scenario) -> Result<(), Diagnostics> {
    motion_side(s).map(|_| ())
}

/// The scenario's motion model and safety sets; a refusal as a located finding.
fn motion_side(s: &Scenario) -> Result<(MotionModel, SafetyModel), Diagnostics> {
    let motion = MotionModel::new(s).map_err(|e| e.into_diagnostics("motion", &s.file))?;
    let safety = SafetyModel::new(s).map_err(|e| e.into_diagnostics("safety", &s.file))?;
    Ok((motion, safety))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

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
        // synthesis on the negation decides it, and the planner carries that
        // game's safety strategy (a counting node per run).
        assert!(
            matches!(
                fair.guarantees.method,
                rtlplan_planner::Method::BoundedRobot { .. }
            ),
            "{:?}",
            fair.guarantees
        );
        assert_eq!(fair.guarantees.strategy, "counting");
        assert!(fair.planner.counting_strategy().is_some());
        // An assumption may not mention a behaviour.
        let src = ASSUMING.replace("ASSUMPTIONS", r#"["G F press"]"#);
        let err = Scenario::parse(&src, "assume.toml", Path::new(".")).unwrap_err();
        assert!(err.to_string().contains("assume[0]"), "{err}");
        assert!(err.to_string().contains("not an uncontrollable"), "{err}");
    }
}
