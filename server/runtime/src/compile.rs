//! The one specification pipeline: parse, RTL check, translate, build the planner, analyse,
//! solve the realizability game.
//!
//! Owns: [`check_spec`] (a formula over a partition, under environment assumptions, every
//! stage's outcome kept for reports), [`compile`] (a scenario into the [`CompiledScenario`]
//! its runs share, also as [`CompiledScenario::new`]), the formula the game is played on
//! ([`game_formula`]) and the one set of limits and budget of a compile
//! ([`CompileOptions`]). Every caller (`rtlplan check` / `plan` / `translate` / `run`,
//! `POST /api/specs/check`, the live formula and scenario loads, `/api/scenarios/{name}`,
//! batch runs) goes through here, so a specification is checked the same way everywhere and
//! translated once per compile. Findings are [`crate::diagnostics`]' structured
//! [`Diagnostics`].
//!
//! Must not: re-implement a stage (parsing and the RTL check are `rtlplan_logic`'s,
//! translation `rtlplan_automaton`'s, plan tables, the analysis and the game
//! `rtlplan_planner`'s), read files (callers hand it a [`Scenario`] or formula text), or
//! know about HTTP.

use std::sync::Arc;
use std::time::Duration;

use rtlplan_automaton::{
    Automaton, MAX_APS, TranslateError, TranslateOptions, TranslateStats, translate,
    translate_with_stats,
};
use rtlplan_budget::{Budget, Exhausted};
use rtlplan_logic::rtl::{self, CheckOptions, RtlReport, Severity, Signature};
use rtlplan_logic::{Formula, ParseError, parse_spanned};
use rtlplan_planner::{
    Analysis, Guarantees, PlannerModel, SolveOptions, Verdict, analyze_within, guarantee, solve,
};

use crate::compiled::CompiledScenario;
pub use crate::diagnostics::{Diagnostics, SpecDiagnostic, Where};
use crate::error::Error;
use crate::scenario::Scenario;

/// The limits and the budget of one compile; the same for every caller.
#[derive(Clone)]
pub struct CompileOptions {
    /// Accept general LTL outside the RTL grammar, with warnings (spec checks only: a
    /// scenario's runs need RTL, so [`compile`] ignores it).
    pub allow_ltl: bool,
    /// Most atomic propositions of the translated formula (at most [`MAX_APS`]).
    pub max_aps: usize,
    /// Wall-clock budget of each translation (the translator's own time limit; never more
    /// than what is left of `budget`).
    pub translate_time: Duration,
    /// Deadline, memory allowance and cancellation of the whole compile: checked between
    /// the stages, inside the analysis (`analyze_within`) and the game solve
    /// (`SolveOptions::budget`); the translations get the time left. Default: unlimited.
    pub budget: Budget,
    /// Groups of uncontrollables the environment sets at most one of at a time (a
    /// scenario's exclusive groups, [`Scenario::exclusive_groups`]): an assumption of the
    /// game (`PlannerModel::set_exclusive_groups`). Default: none.
    pub exclusive_groups: Vec<Vec<String>>,
}

impl Default for CompileOptions {
    fn default() -> Self {
        let t = TranslateOptions::default();
        CompileOptions {
            allow_ltl: false,
            max_aps: t.max_aps,
            translate_time: t.time_budget,
            budget: Budget::unlimited(),
            exclusive_groups: Vec::new(),
        }
    }
}

impl CompileOptions {
    /// Translation options over `aps` under these limits (and the budget's time left).
    fn translate(&self, aps: &[String], determinize: bool) -> TranslateOptions {
        TranslateOptions {
            aps: Some(aps.to_vec()),
            max_aps: self.max_aps.min(MAX_APS),
            time_budget: self
                .budget
                .remaining()
                .map_or(self.translate_time, |r| r.min(self.translate_time)),
            determinize,
            ..TranslateOptions::default()
        }
    }
}

/// The planner stage of a check: the planner model (with the winning strategy attached
/// when the robot wins anywhere), Algorithm 1's Assumption-1 analysis (before the strategy
/// is attached) and the realizability report.
pub struct Planned {
    pub model: PlannerModel,
    pub analysis: Analysis,
    pub guarantees: Guarantees,
}

/// Every stage's outcome for one formula over a partition; later stages are `None` when an
/// earlier one failed.
pub struct SpecCheck {
    pub parsed: Result<Formula, ParseError>,
    pub rtl: Option<RtlReport>,
    /// The automaton of the [`game_formula`] (the formula itself without assumptions).
    pub translation: Option<Result<(Automaton, TranslateStats), TranslateError>>,
    /// The planner, its analysis and realizability, or why the planner refused.
    pub planner: Option<Result<Planned, String>>,
    /// The findings, located.
    pub diagnostics: Diagnostics,
}

impl SpecCheck {
    /// Parses, is RTL (or allowed LTL), translates and the planner accepts it.
    pub fn ok(&self) -> bool {
        matches!(self.planner, Some(Ok(_)))
    }
}

/// The formula the planner compiles and the game is played on: `formula` under the
/// environment `assume`ptions, `(∧ assume) -> formula` (the robot cannot falsify them: they
/// range over uncontrollables only).
pub fn game_formula(formula: &Formula, assume: &[Formula]) -> Formula {
    if assume.is_empty() {
        formula.clone()
    } else {
        Formula::implies(Formula::and(assume.to_vec()), formula.clone())
    }
}

/// Parse and RTL-check `at.formula` over `sig`, translate it under `assume`
/// ([`game_formula`]), build the planner, analyse it (Assumption 1) and solve its game
/// (realizability; bounded synthesis on the negation when the automaton is nondeterministic
/// on legal letters), all under `opts`. A bad specification is `Ok` with error
/// diagnostics; `Err` only when `opts.budget` ran out.
pub fn check_spec(
    at: Where<'_>,
    sig: &Signature,
    assume: &[Formula],
    opts: &CompileOptions,
) -> Result<SpecCheck, Exhausted> {
    let budget = &opts.budget;
    let mut diags = Diagnostics::default();
    let (f, spans) = match parse_spanned(at.formula) {
        Ok(x) => x,
        Err(e) => {
            diags.push(
                at,
                "error",
                "syntax",
                format!("expected {}, found {}", e.expected, e.found),
                Some(e.span.clone()),
            );
            return Ok(SpecCheck {
                parsed: Err(e),
                rtl: None,
                translation: None,
                planner: None,
                diagnostics: diags,
            });
        }
    };
    let report = rtl::check_spanned(
        &f,
        &spans,
        sig,
        &CheckOptions {
            allow_general_ltl: opts.allow_ltl,
        },
    );
    for d in &report.diagnostics {
        let sev = match d.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Note => "note",
        };
        diags.push(at, sev, d.code.as_str(), d.message.clone(), d.span.clone());
    }
    let valid = report.valid;
    let mut out = SpecCheck {
        parsed: Ok(f),
        rtl: Some(report),
        translation: None,
        planner: None,
        diagnostics: diags,
    };
    if !valid {
        return Ok(out);
    }
    let Ok(f) = &out.parsed else {
        unreachable!("parsed above")
    };
    let spec = game_formula(f, assume);
    let mut aps: Vec<String> = sig
        .uncontrollable
        .iter()
        .chain(&sig.controllable)
        .cloned()
        .collect();
    aps.dedup();
    budget.check()?;
    // The parsed formula, as the runtime runs it (the translator rewrites it first).
    let translated = translate_with_stats(&spec, &opts.translate(&aps, true));
    let aut = match &translated {
        Ok((aut, _)) => aut.clone(),
        Err(e) => {
            out.diagnostics
                .push(at, "error", "translation", e.to_string(), None);
            out.translation = Some(translated);
            return Ok(out);
        }
    };
    out.translation = Some(translated);
    let negation = || translate(&Formula::not(spec.clone()), &opts.translate(&aps, false)).ok();
    let mut planned = match plan_stage(aut, sig, &negation, at, &mut out.diagnostics, opts)? {
        Ok(p) => p,
        Err(e) => {
            out.planner = Some(Err(e));
            return Ok(out);
        }
    };
    if !assume.is_empty() {
        // Does the verdict hold only thanks to the assumptions?
        let u: Vec<&str> = sig.uncontrollable.iter().map(String::as_str).collect();
        let c: Vec<&str> = sig.controllable.iter().map(String::as_str).collect();
        let solve_opts = SolveOptions {
            budget: budget.clone(),
            ..SolveOptions::default()
        };
        let alone = translate(f, &opts.translate(&aps, true))
            .ok()
            .and_then(|aut| PlannerModel::new(aut, &u, &c).ok())
            .map(|mut m| {
                m.set_exclusive_groups(&opts.exclusive_groups);
                solve(&m, None, &solve_opts).verdict
            });
        budget.check()?;
        planned.guarantees.depends_on_assumptions = alone.map(|v| v != planned.guarantees.verdict);
    }
    planner_findings(&planned, at, &mut out.diagnostics);
    out.planner = Some(Ok(planned));
    Ok(out)
}

/// The planner stage of a check, on an automaton (translated, or read from HOA): the planner
/// model over `sig`, Algorithm 1's Assumption-1 analysis and the realizability game
/// (`negation` gives the negation's automaton for bounded synthesis when the automaton is
/// nondeterministic on legal letters). A refusal is an error finding (code `planner`) and
/// `Ok(Err(_))`; `Err` only when the budget ran out.
fn plan_stage(
    aut: Automaton,
    sig: &Signature,
    negation: &dyn Fn() -> Option<Automaton>,
    at: Where<'_>,
    diags: &mut Diagnostics,
    opts: &CompileOptions,
) -> Result<Result<Planned, String>, Exhausted> {
    let budget = &opts.budget;
    let u: Vec<&str> = sig.uncontrollable.iter().map(String::as_str).collect();
    let c: Vec<&str> = sig.controllable.iter().map(String::as_str).collect();
    let mut model = match PlannerModel::new(aut, &u, &c) {
        Ok(m) => m,
        Err(e) => {
            diags.push(at, "error", "planner", e.to_string(), None);
            return Ok(Err(e.to_string()));
        }
    };
    budget.check()?;
    // Groups first: the analysis, like the game, ranges over the σ_u they allow.
    model.set_exclusive_groups(&opts.exclusive_groups);
    let analysis = analyze_within(&model, budget)?;
    let solve_opts = SolveOptions {
        budget: budget.clone(),
        ..SolveOptions::default()
    };
    let free = model.has_exclusive_groups().then(|| model.clone());
    let (mut guarantees, _) = guarantee(&mut model, negation, &solve_opts);
    budget.check()?;
    if let Some(mut free) = free {
        // Does the verdict hold only because a group's members are never set together?
        free.set_exclusive_groups(&[]);
        let (g, _) = guarantee(&mut free, negation, &solve_opts);
        budget.check()?;
        guarantees.depends_on_groups = Some(g.verdict != guarantees.verdict);
    }
    Ok(Ok(Planned {
        model,
        analysis,
        guarantees,
    }))
}

/// The planner stage's warnings: an unrealizable (or undecided) game with its
/// counter-strategy's story, an Assumption-1 violation.
fn planner_findings(p: &Planned, at: Where<'_>, diags: &mut Diagnostics) {
    if p.guarantees.verdict != Verdict::Realizable {
        let why = p
            .guarantees
            .counter_strategy
            .as_ref()
            .map_or(String::new(), |c| format!(": {}", c.story));
        diags.push(
            at,
            "warning",
            "realizability",
            format!(
                "the specification is {}{why}",
                p.guarantees.verdict.as_str()
            ),
            None,
        );
    }
    if !p.analysis.assumption1 {
        diags.push(
            at,
            "warning",
            "assumption1",
            format!(
                "Assumption 1 fails in {} (state, σ_u) pairs: the planner can deadlock",
                p.analysis.violations.len()
            ),
            None,
        );
    }
}

/// A Büchi automaton the user brings (HOA v1 text) through the same pipeline as a formula:
/// read, then, over a partition, the planner stage (Assumption-1 analysis, realizability)
/// under the same limits (`max_aps`), budget and diagnostics; there is nothing to translate.
pub struct AutomatonCheck {
    /// The automaton read, `None` when the text is not HOA the reader takes.
    pub automaton: Option<Automaton>,
    /// The planner, its analysis and realizability, or why the planner refused; `None`
    /// without a partition or when an earlier stage failed.
    pub planner: Option<Result<Planned, String>>,
    /// The findings, located in the HOA text (code `hoa` for a reader error, `limit` past
    /// `max_aps`, then the planner stage's).
    pub diagnostics: Diagnostics,
}

/// Read `at.formula` as HOA and, when `sig` is given, run the planner stage on it (as
/// [`check_spec`] does after its translation: no assumptions, and no bounded synthesis on a
/// negation, which an automaton does not have). `Err` only when `opts.budget` ran out.
pub fn check_automaton(
    at: Where<'_>,
    sig: Option<&Signature>,
    opts: &CompileOptions,
) -> Result<AutomatonCheck, Exhausted> {
    opts.budget.check()?;
    let mut out = AutomatonCheck {
        automaton: None,
        planner: None,
        diagnostics: Diagnostics::default(),
    };
    let aut = match rtlplan_automaton::parse_hoa(at.formula) {
        Ok(a) => a,
        Err(e) => {
            let off = offset_of(at.formula, e.line, e.column);
            let end = at.formula[off..]
                .chars()
                .next()
                .map_or(off, |c| off + c.len_utf8());
            out.diagnostics
                .push(at, "error", "hoa", e.message.clone(), Some(off..end));
            return Ok(out);
        }
    };
    let max_aps = opts.max_aps.min(MAX_APS);
    if aut.aps.len() > max_aps {
        out.diagnostics.push(
            at,
            "error",
            "limit",
            format!(
                "{} atomic propositions; at most {max_aps} are allowed",
                aut.aps.len()
            ),
            None,
        );
        out.automaton = Some(aut);
        return Ok(out);
    }
    out.automaton = Some(aut.clone());
    if let Some(sig) = sig {
        let planned = plan_stage(aut, sig, &|| None, at, &mut out.diagnostics, opts)?;
        out.planner = Some(planned);
    }
    Ok(out)
}

/// Byte offset of 1-based (`line`, `column`) (columns in characters) in `src`.
fn offset_of(src: &str, line: usize, column: usize) -> usize {
    let mut off = 0;
    for (i, l) in src.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return off
                + l.char_indices()
                    .nth(column.saturating_sub(1))
                    .map_or(l.trim_end_matches('\n').len(), |(b, _)| b);
        }
        off += l.len();
    }
    src.len()
}

/// Check exclusive groups given with a bare formula or an automaton (a scenario's come from
/// its uncontrollables' `group`): every member an uncontrollable of `sig`, at least two
/// members, none twice. `Err((group index, message))`.
pub fn check_exclusive_groups(
    groups: &[Vec<String>],
    sig: &Signature,
) -> Result<(), (usize, String)> {
    for (i, g) in groups.iter().enumerate() {
        if g.len() < 2 {
            return Err((
                i,
                format!(
                    "exclusive group {:?} needs at least two uncontrollables",
                    g.join(",")
                ),
            ));
        }
        for (j, name) in g.iter().enumerate() {
            if !sig.uncontrollable.contains(name) {
                let what = if sig.controllable.contains(name) {
                    "is controllable (only the environment's propositions form groups)"
                } else {
                    "is not a declared uncontrollable"
                };
                return Err((i, format!("exclusive group member `{name}` {what}")));
            }
            if g[..j].contains(name) {
                return Err((i, format!("exclusive group lists `{name}` twice")));
            }
        }
    }
    Ok(())
}

/// Exclusive groups as written on a command line or in a query: groups separated by `;`,
/// members by `,` (blanks trimmed, empty entries dropped).
pub fn parse_exclusive_groups<'a>(groups: impl IntoIterator<Item = &'a str>) -> Vec<Vec<String>> {
    groups
        .into_iter()
        .flat_map(|g| g.split(';'))
        .map(|g| {
            g.split(',')
                .map(str::trim)
                .filter(|x| !x.is_empty())
                .map(String::from)
                .collect::<Vec<_>>()
        })
        .filter(|g| !g.is_empty())
        .collect()
}

/// The scenario's partition as an RTL signature (declaration order).
pub fn signature(s: &Scenario) -> Signature {
    Signature {
        uncontrollable: s.uncontrollable.iter().map(|u| u.name.clone()).collect(),
        controllable: s.controllable.iter().map(|b| b.name.clone()).collect(),
    }
}

/// The scenario's formula located in its file (spans of [`check_spec`] then point into
/// the TOML text): [`Scenario::formula_where`].
pub fn formula_where(s: &Scenario) -> Where<'_> {
    s.formula_where()
}

/// Compile `scenario` for its runs: [`check_spec`] on its formula and assumptions (RTL
/// required), then its motion model and safety-set layout. Specifications with an
/// Assumption-1 violation, or unrealizable ones, are accepted (the planner reports the
/// deadlock at run time); the analysis and the guarantees are kept.
///
/// Errors: the located [`Diagnostics`] of every stage that failed: the formula's (syntax,
/// RTL, translation, planner), the scenario's motions and safety sets (codes `motion`,
/// `safety`, at their field in the file), or a compile stopped at `opts.budget`
/// ([`Diagnostics::exhausted`], code `budget`). `Error::from` turns them into
/// [`Error::Compile`] / [`Error::Exhausted`].
pub fn compile(
    scenario: &Scenario,
    opts: &CompileOptions,
) -> Result<Arc<CompiledScenario>, Diagnostics> {
    let opts = CompileOptions {
        allow_ltl: false,
        exclusive_groups: scenario.exclusive_groups(),
        ..opts.clone()
    };
    let check = check_spec(
        formula_where(scenario),
        &signature(scenario),
        &scenario.assume,
        &opts,
    )
    .map_err(Diagnostics::exhausted)?;
    from_check(scenario, check)
}

/// The compiled scenario of a [`check_spec`] of `scenario`'s formula, assumptions and
/// partition (for callers that also report the check, like the live formula load): nothing
/// is parsed, translated or solved again. The check's diagnostics when it did not pass.
pub fn from_check(
    scenario: &Scenario,
    check: SpecCheck,
) -> Result<Arc<CompiledScenario>, Diagnostics> {
    match check {
        SpecCheck {
            translation: Some(Ok((automaton, _))),
            planner: Some(Ok(p)),
            ..
        } => CompiledScenario::assemble(scenario, automaton, p.model, p.analysis, p.guarantees),
        SpecCheck { diagnostics, .. } => Err(diagnostics),
    }
}

impl CompiledScenario {
    /// [`compile`] with the default options (no limits beyond the translator's own,
    /// unlimited budget): `rtlplan run`, tests, benches.
    pub fn new(scenario: &Scenario) -> Result<Arc<CompiledScenario>, Error> {
        Ok(compile(scenario, &CompileOptions::default())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Differential: every shipped scenario compiles to exactly the automaton a direct
    /// translation of its game formula over its declared APs gives (what runs used before
    /// the one pipeline), with the same analysis and the same realizability report.
    #[test]
    fn shipped_scenarios_compile_to_the_direct_translation() {
        for name in crate::shipped::scenario_names() {
            let s = Scenario::shipped(name).unwrap();
            let m = compile(&s, &CompileOptions::default()).unwrap();
            let spec = game_formula(&s.formula, &s.assume);
            let direct = rtlplan_automaton::translate(
                &spec,
                &TranslateOptions {
                    aps: Some(s.ap_names()),
                    ..TranslateOptions::default()
                },
            )
            .unwrap();
            assert_eq!(m.automaton, direct, "{name}");
            let sig = signature(&s);
            let u: Vec<&str> = sig.uncontrollable.iter().map(String::as_str).collect();
            let c: Vec<&str> = sig.controllable.iter().map(String::as_str).collect();
            let mut model = PlannerModel::new(direct.clone(), &u, &c).unwrap();
            // The scenario's exclusive groups are assumptions of its game and its analysis.
            model.set_exclusive_groups(&s.exclusive_groups());
            let a = rtlplan_planner::analyze(&model);
            assert_eq!(
                serde_json::to_value(&m.analysis).unwrap(),
                serde_json::to_value(&a).unwrap(),
                "{name}"
            );
            let (mut g, _) = guarantee(&mut model, &|| None, &SolveOptions::default());
            if model.has_exclusive_groups() {
                let free = PlannerModel::new(direct, &u, &c).unwrap();
                let alone = rtlplan_planner::solve(&free, None, &SolveOptions::default());
                g.depends_on_groups = Some(alone.verdict != g.verdict);
            }
            let without_time = |g: &Guarantees| {
                let mut v = serde_json::to_value(g).unwrap();
                v["solve_ms"] = 0.into();
                v["lag"]["solve_ms"] = 0.into();
                v
            };
            assert_eq!(without_time(&m.guarantees), without_time(&g), "{name}");
            assert_eq!(
                m.planner.strategy().is_some(),
                model.strategy().is_some(),
                "{name}"
            );
        }
    }

    /// An RTL error in a scenario's (multi-line) formula is located in the file: its
    /// line/column and byte span point at the offending subformula's text in the TOML.
    #[test]
    fn diagnostics_point_into_the_scenario_file() {
        // The shipped cooking scenario with a two-line formula whose second line is wrong.
        let shipped = crate::shipped::scenario_source("cooking").unwrap();
        let formula = Scenario::shipped("cooking").unwrap().formula_text;
        let toml = shipped.replacen(
            &format!("\"\"\"\n{formula}\"\"\""),
            "\"\"\"\nG(hot -> F stir) &\n  G(stir -> hot)\"\"\"",
            1,
        );
        assert_ne!(toml, shipped, "the formula was replaced");
        let s = match Scenario::parse_inline(&toml, "located.toml") {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let Err(d) = compile(&s, &CompileOptions::default()) else {
            panic!("G(stir -> hot) puts an uncontrollable in a consequent");
        };
        let e = d.errors().next().expect("one error");
        assert_eq!(e.code, "uncontrollable-in-consequent", "{d}");
        let span = e.span.clone().unwrap();
        assert_eq!(&toml[span.clone()], "hot", "{d}");
        let (line, col) = (e.line.unwrap(), e.column.unwrap());
        let text_line = toml.lines().nth(line - 1).unwrap();
        assert_eq!(text_line, "  G(stir -> hot)\"\"\"");
        assert_eq!(&text_line[col - 1..col + 2], "hot");
        assert_eq!(crate::error::line_col(&toml, span.start), (line, col));
        let shown = d.to_string();
        assert!(
            shown.starts_with(&format!(
                "located.toml:{line}:{col}: error[uncontrollable-in-consequent]: "
            )),
            "{shown}"
        );
        // A check of the same formula on its own is located in the formula text.
        let f = &s.formula_text;
        let c = check_spec(
            Where::text("formula", f),
            &signature(&s),
            &[],
            &CompileOptions::default(),
        )
        .unwrap();
        let e = c.diagnostics.errors().next().unwrap();
        assert_eq!(&f[e.span.clone().unwrap()], "hot");
        assert_eq!((e.line, e.column), (Some(2), Some(13)));
        assert!(!c.ok() && c.translation.is_none());
    }

    /// Issue 14: a scenario whose safety sets or motions the motion planner refuses does
    /// not compile, with a located finding at the offending field (no unlocated spec error).
    #[test]
    fn motion_side_refusals_are_located() {
        let shipped = crate::shipped::scenario_source("whiteboard").unwrap();
        let toml = format!(
            "{shipped}\n[[safety]]\nname = \"shelf\"\nkind = \"plane\"\npoint_m = [0.0, 0.0, 0.5]\nnormal = [0.0, 0.0, -1.0]\ndepth_m = 0.01\n"
        );
        let s = Scenario::parse_inline(&toml, "planes.toml").unwrap();
        let d = compile(&s, &CompileOptions::default()).unwrap_err();
        let e = d.errors().next().unwrap();
        assert_eq!(
            (e.code.as_str(), e.field.as_deref(), e.file.as_str()),
            ("safety", Some("safety[2]"), "planes.toml"),
            "{d}"
        );
        let line = e.line.unwrap();
        assert!(line > shipped.lines().count(), "{d}");
        assert!(
            d.to_string().starts_with(&format!(
                "planes.toml:{line}:{}: field `safety[2]`: error[safety]: at most one plane",
                e.column.unwrap()
            )),
            "{d}"
        );
        assert!(matches!(Error::from(d), Error::Compile(_)));
        // Rebinding onto another formula is located at the new scenario's formula.
        let m = CompiledScenario::new(&Scenario::shipped("whiteboard").unwrap()).unwrap();
        let other = Scenario::shipped("mannequin").unwrap();
        let d = m.rebind(other.clone()).unwrap_err();
        let e = d.errors().next().unwrap();
        assert_eq!(
            (e.code.as_str(), e.field.as_deref()),
            ("rebind", Some("formula")),
            "{d}"
        );
        assert_eq!(
            (e.line, e.column),
            (Some(other.formula_at.1), Some(other.formula_at.2)),
            "{d}"
        );
    }

    /// Issue 14: an automaton brought as HOA goes through the same planner stage: the
    /// shipped scenarios' automata, written as HOA and read back over their partition, get
    /// the analysis and verdict their compile has (differential); a reader error is located
    /// in the text, and `max_aps` applies.
    #[test]
    fn hoa_automata_go_through_the_planner_stage() {
        for name in crate::shipped::scenario_names() {
            let s = Scenario::shipped(name).unwrap();
            let m = compile(&s, &CompileOptions::default()).unwrap();
            let hoa = rtlplan_automaton::to_hoa(&m.automaton, Some(name));
            // With the scenario's exclusive groups, as its compile applies them.
            let opts = CompileOptions {
                exclusive_groups: s.exclusive_groups(),
                ..CompileOptions::default()
            };
            let c =
                check_automaton(Where::text("body", &hoa), Some(&signature(&s)), &opts).unwrap();
            let p = c.planner.as_ref().unwrap().as_ref().unwrap();
            assert_eq!(
                serde_json::to_value(&p.analysis).unwrap(),
                serde_json::to_value(&m.analysis).unwrap(),
                "{name}"
            );
            assert_eq!(p.guarantees.verdict, m.guarantees.verdict, "{name}");
            assert_eq!(c.automaton.as_ref(), Some(&m.automaton), "{name}");
            // Without a partition: the automaton only.
            let c = check_automaton(Where::text("body", &hoa), None, &CompileOptions::default())
                .unwrap();
            assert!(c.planner.is_none() && c.automaton.is_some() && c.diagnostics.items.is_empty());
        }
        let hoa = "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nacc-name: Buchi\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[0 & ] 0\n--END--\n";
        let c =
            check_automaton(Where::text("body", hoa), None, &CompileOptions::default()).unwrap();
        let d = &c.diagnostics.items[0];
        assert_eq!(
            (d.code.as_str(), d.line),
            ("hoa", Some(9)),
            "{}",
            c.diagnostics
        );
        let ok = hoa.replace("[0 & ] 0", "[0] 0");
        let tight = CompileOptions {
            max_aps: 0,
            ..CompileOptions::default()
        };
        let c = check_automaton(Where::text("body", &ok), None, &tight).unwrap();
        assert_eq!(c.diagnostics.errors().next().unwrap().code, "limit");
        let sig = Signature {
            uncontrollable: vec![],
            controllable: vec!["a".into()],
        };
        let c = check_automaton(
            Where::text("body", &ok),
            Some(&sig),
            &CompileOptions::default(),
        )
        .unwrap();
        let p = c.planner.unwrap().unwrap();
        assert_eq!(p.guarantees.verdict, Verdict::Realizable);
        let spent = CompileOptions {
            budget: Budget::new(Duration::ZERO, usize::MAX),
            ..CompileOptions::default()
        };
        assert!(check_automaton(Where::text("body", &ok), Some(&sig), &spent).is_err());
    }

    /// The limits reach the translator, and a failing stage stops the pipeline with a
    /// located error and no later stage.
    #[test]
    fn limits_and_stage_failures() {
        let sig = Signature {
            uncontrollable: vec!["h".into()],
            controllable: vec!["a".into(), "b".into()],
        };
        let opts = CompileOptions {
            max_aps: 2,
            ..CompileOptions::default()
        };
        let c = check_spec(
            Where::text("formula", "G(h -> a) & G F b"),
            &sig,
            &[],
            &opts,
        )
        .unwrap();
        assert!(
            matches!(c.translation, Some(Err(_))),
            "3 APs over a limit of 2"
        );
        assert!(c.planner.is_none() && !c.ok());
        assert_eq!(c.diagnostics.errors().next().unwrap().code, "translation");
        let c = check_spec(
            Where::text("formula", "G(h -> a) & G F b"),
            &sig,
            &[],
            &CompileOptions::default(),
        )
        .unwrap();
        assert!(c.ok(), "{}", c.diagnostics);
        let c = check_spec(
            Where::text("f", "G(h -> "),
            &sig,
            &[],
            &CompileOptions::default(),
        )
        .unwrap();
        assert!(c.parsed.is_err() && c.rtl.is_none());
        let d = &c.diagnostics.items[0];
        assert_eq!(
            (d.code.as_str(), d.line, d.column),
            ("syntax", Some(1), Some(8))
        );
        // A budget that ran out stops the compile (not a finding about the formula); a
        // cancelled one too, and `compile` says so in its own error kind.
        let spent = CompileOptions {
            budget: Budget::new(Duration::ZERO, usize::MAX),
            ..CompileOptions::default()
        };
        let r = check_spec(
            Where::text("formula", "G(h -> a) & G F b"),
            &sig,
            &[],
            &spent,
        );
        assert!(matches!(r, Err(Exhausted::Time { .. })), "{:?}", r.err());
        let cancelled = CompileOptions::default();
        cancelled.budget.cancel();
        let s = Scenario::shipped("cooking").unwrap();
        let d = compile(&s, &cancelled).unwrap_err();
        assert_eq!(d.exhausted, Some(Exhausted::Cancelled));
        assert_eq!(d.errors().next().unwrap().code, "budget", "{d}");
        assert!(matches!(
            Error::from(d),
            Error::Exhausted(Exhausted::Cancelled)
        ));
    }
}
