//! The RTL grammar check (paper eq. (6)) against a signature of uncontrollable
//! and controllable propositions.
//!
//! Owns: [`check`], the signature validation and the diagnostics. Must not
//! rewrite the formula: it judges what the user wrote (spans point into it).
//!
//! # Grammar
//!
//! The paper: `Ψ ::= ψ | G(φ ⇒ Ψ) | G(ψ ⇒ Ψ) | Ψ1 ∧ Ψ2`, with `ψ` any LTL over
//! the controllable set A_c and `φ` any LTL over the uncontrollable set A_u
//! (constants belong to both). Accepted as documented extensions, each
//! reported as a [`Severity::Note`] and still valid:
//!
//! - **E1 initial reaction**: `φ ⇒ Ψ` / `ψ ⇒ Ψ` without `G`, a reaction at the
//!   initial instant only (the paper's own whiteboard formula, ANCHORS.md F2,
//!   has `((eraser & stain) -> sp)` and `(!eraser -> ep)`; the authors'
//!   cooking automaton encodes `((x & !y) -> F d)`). It also covers a nested
//!   `ψ ⇒ Ψ` inside a reaction.
//! - **E2 mixed antecedent**: an antecedent that is a conjunction of
//!   uncontrollable-only and controllable-only parts, `(φ ∧ ψ) ⇒ Ψ`, read as
//!   `φ ⇒ (ψ ⇒ Ψ)` (E1 inside). The authors' automata encode such reactions,
//!   e.g. `G((y & z & !d) -> ...)` (AUTHORS-IMPLEMENTATION.md §4.1).
//! - **E3 distributed G**: `G(Ψ1 ∧ Ψ2)` read as `G Ψ1 ∧ G Ψ2`.
//! - **E4 disjunctive reaction**: `φ' ∨ Ψ` with `φ'` over A_u only, read as
//!   `¬φ' ⇒ Ψ` (the NNF spelling of a reaction, e.g. `G(!h | s)`).
//! - **E5 released response**: `φ ⇒ F(ψ ∨ ¬φ)` with `φ` over A_u, the paper's
//!   `φ ⇒ ψ` with the time ψ needs to become true, owed only while φ holds
//!   ([`crate::response::released_response`]; the `¬φ` may be spelled any
//!   equivalent way, e.g. `G(hot -> F(stir | !hot))`). Checked as `φ ⇒ F ψ`.
//!
//! Anything else with an uncontrollable proposition outside an antecedent is
//! an error naming the proposition and the reaction it sits in; with
//! [`CheckOptions::allow_general_ltl`] such grammar errors become warnings.
//! Unknown propositions and propositions declared twice or in both sets are
//! always errors.

use std::collections::BTreeSet;
use std::fmt;
use std::ops::Range;

use crate::formula::{Formula, Kind};
use crate::parse::{Spans, caret_lines};

/// The declared propositions.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Signature {
    /// A_u: environment observations.
    pub uncontrollable: Vec<String>,
    /// A_c: robot behaviours.
    pub controllable: Vec<String>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CheckOptions {
    /// Accept formulas outside the RTL grammar, with warnings.
    pub allow_general_ltl: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// The specification is rejected.
    Error,
    /// Accepted only because general LTL was allowed.
    Warning,
    /// Accepted; says which documented reading was applied.
    Note,
}

/// Machine-readable kind of a diagnostic (stable names via [`Code::as_str`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Code {
    UnknownProposition,
    DeclaredTwice,
    DeclaredInBoth,
    UnusedProposition,
    /// An uncontrollable proposition in a consequent (right of `->`).
    UncontrollableInConsequent,
    /// An antecedent mixing A_u and A_c other than as a conjunction (E2).
    MixedAntecedent,
    /// A conjunct that constrains the environment or is not a reaction.
    NotAReaction,
    /// `<->` / `xor` around uncontrollable propositions.
    UnsupportedOperator,
    InitialReaction,
    CurriedAntecedent,
    DistributedAlways,
    DisjunctiveReaction,
    ReleasedResponse,
}

impl Code {
    pub fn as_str(self) -> &'static str {
        match self {
            Code::UnknownProposition => "unknown-proposition",
            Code::DeclaredTwice => "declared-twice",
            Code::DeclaredInBoth => "declared-in-both",
            Code::UnusedProposition => "unused-proposition",
            Code::UncontrollableInConsequent => "uncontrollable-in-consequent",
            Code::MixedAntecedent => "mixed-antecedent",
            Code::NotAReaction => "not-a-reaction",
            Code::UnsupportedOperator => "unsupported-operator",
            Code::InitialReaction => "ext-initial-reaction",
            Code::CurriedAntecedent => "ext-mixed-antecedent",
            Code::DistributedAlways => "ext-distributed-always",
            Code::DisjunctiveReaction => "ext-disjunctive-reaction",
            Code::ReleasedResponse => "ext-released-response",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub severity: Severity,
    pub code: Code,
    /// What the diagnostic is about, e.g. "`hot` is uncontrollable and appears
    /// on the right of `->` in `G(stir -> hot)`".
    pub message: String,
    /// The offending subformula (an AP, an antecedent, a conjunct), if any.
    pub subformula: Option<Formula>,
    /// Its byte span in the source, when the source is known.
    pub span: Option<Range<usize>>,
}

impl Diagnostic {
    /// The message, and the source line with carets when `src` and a span are known.
    pub fn render(&self, src: Option<&str>) -> String {
        let head = format!(
            "{}[{}]: {}",
            self.severity,
            self.code.as_str(),
            self.message
        );
        match (src, &self.span) {
            (Some(src), Some(span)) => format!("{head}\n{}", caret_lines(src, span)),
            _ => head,
        }
    }
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Note => "note",
        })
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(None))
    }
}

/// The verdict and everything said on the way.
#[derive(Clone, Debug)]
pub struct RtlReport {
    /// No errors: the formula is an RTL specification over the signature
    /// (possibly via extensions, or as general LTL when allowed).
    pub valid: bool,
    /// Valid with no extension notes and no warnings: in the paper's grammar as written.
    pub strict: bool,
    pub diagnostics: Vec<Diagnostic>,
}

impl RtlReport {
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
    }
    pub fn warnings(&self) -> impl Iterator<Item = &Diagnostic> {
        self.diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Warning)
    }
}

/// Check `f` (no source spans known).
pub fn check(f: &Formula, sig: &Signature, opts: &CheckOptions) -> RtlReport {
    check_spanned(f, &Spans::default(), sig, opts)
}

/// Check `f` with the spans from [`crate::parse_spanned`], so diagnostics point into the source.
pub fn check_spanned(
    f: &Formula,
    spans: &Spans,
    sig: &Signature,
    opts: &CheckOptions,
) -> RtlReport {
    let mut c = Checker {
        sig,
        spans,
        opts,
        diags: Vec::new(),
    };
    let signature_ok = c.signature(f);
    if signature_ok {
        c.psi(f, None);
    }
    let mut diags = c.diags;
    diags.sort_by_key(|d| (d.severity, d.span.as_ref().map_or(usize::MAX, |s| s.start)));
    let valid = diags.iter().all(|d| d.severity != Severity::Error);
    let strict = valid && diags.iter().all(|d| d.code == Code::UnusedProposition);
    RtlReport {
        valid,
        strict,
        diagnostics: diags,
    }
}

/// Parse `src` and check it, with diagnostics pointing into `src`.
pub fn check_source(
    src: &str,
    sig: &Signature,
    opts: &CheckOptions,
) -> Result<RtlReport, crate::ParseError> {
    let (f, spans) = crate::parse_spanned(src)?;
    Ok(check_spanned(&f, &spans, sig, opts))
}

/// Which declared sets a subformula's propositions fall in.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Class {
    /// Constants only.
    Neither,
    Env,
    Robot,
    Mixed,
}

struct Checker<'a> {
    sig: &'a Signature,
    spans: &'a Spans,
    opts: &'a CheckOptions,
    diags: Vec<Diagnostic>,
}

fn quote(f: &Formula) -> String {
    format!("`{f}`")
}

impl Checker<'_> {
    fn push(
        &mut self,
        severity: Severity,
        code: Code,
        message: String,
        sub: Option<&Formula>,
        span: Option<Range<usize>>,
    ) {
        self.diags.push(Diagnostic {
            severity,
            code,
            message,
            subformula: sub.cloned(),
            span,
        });
    }

    /// A grammar violation: an error, or a warning when general LTL is allowed.
    fn violation(
        &mut self,
        code: Code,
        message: String,
        sub: &Formula,
        span: Option<Range<usize>>,
    ) {
        let (sev, message) = if self.opts.allow_general_ltl {
            (
                Severity::Warning,
                format!("{message} (accepted as general LTL)"),
            )
        } else {
            (Severity::Error, message)
        };
        self.push(sev, code, message, Some(sub), span);
    }

    fn note(&mut self, code: Code, message: String, sub: &Formula) {
        let span = self.spans.get(sub);
        self.push(Severity::Note, code, message, Some(sub), span);
    }

    fn signature(&mut self, f: &Formula) -> bool {
        let mut ok = true;
        let mut seen_u = BTreeSet::new();
        for a in &self.sig.uncontrollable {
            if !seen_u.insert(a.as_str()) {
                self.push(
                    Severity::Error,
                    Code::DeclaredTwice,
                    format!("`{a}` is declared uncontrollable twice"),
                    None,
                    None,
                );
                ok = false;
            }
        }
        let mut seen_c = BTreeSet::new();
        for a in &self.sig.controllable {
            if !seen_c.insert(a.as_str()) {
                self.push(
                    Severity::Error,
                    Code::DeclaredTwice,
                    format!("`{a}` is declared controllable twice"),
                    None,
                    None,
                );
                ok = false;
            }
        }
        for a in seen_u.intersection(&seen_c) {
            self.push(
                Severity::Error,
                Code::DeclaredInBoth,
                format!("`{a}` is declared both uncontrollable and controllable (A_u and A_c must be disjoint)"),
                None,
                None,
            );
            ok = false;
        }
        let used = f.aps();
        for a in &used {
            if !seen_u.contains(a.as_str()) && !seen_c.contains(a.as_str()) {
                let ap = Formula::ap(a);
                let span = self.spans.get(&ap);
                self.push(
                    Severity::Error,
                    Code::UnknownProposition,
                    format!("`{a}` is neither a declared uncontrollable nor a declared controllable proposition"),
                    Some(&ap),
                    span,
                );
                ok = false;
            }
        }
        for a in seen_u.iter().chain(&seen_c) {
            if !used.iter().any(|u| u == a) {
                self.push(
                    Severity::Note,
                    Code::UnusedProposition,
                    format!("`{a}` is declared but not used"),
                    None,
                    None,
                );
            }
        }
        ok
    }

    fn is_env(&self, name: &str) -> bool {
        self.sig.uncontrollable.iter().any(|a| a == name)
    }

    fn class(&self, f: &Formula) -> Class {
        let aps = f.aps();
        let env = aps.iter().filter(|a| self.is_env(a)).count();
        match (env, aps.len() - env) {
            (0, 0) => Class::Neither,
            (_, 0) => Class::Env,
            (0, _) => Class::Robot,
            _ => Class::Mixed,
        }
    }

    fn first_env_ap(&self, f: &Formula) -> Formula {
        let name = f
            .aps()
            .into_iter()
            .find(|a| self.is_env(a))
            .expect("has an uncontrollable AP");
        Formula::ap(&name)
    }

    /// The span of `ap` inside the source of `within` (else `ap`'s first span).
    fn span_in(&self, ap: &Formula, within: Option<&Formula>) -> Option<Range<usize>> {
        within
            .and_then(|w| self.spans.get(w))
            .and_then(|r| self.spans.get_within(ap, &r))
            .or_else(|| self.spans.get(ap))
    }

    /// `f` in a Ψ position; `reaction` is the innermost enclosing reaction.
    fn psi(&mut self, f: &Formula, reaction: Option<&Formula>) {
        if matches!(self.class(f), Class::Neither | Class::Robot) {
            return; // ψ
        }
        match f.kind() {
            Kind::And(v) => {
                for g in v {
                    self.psi(g, reaction);
                }
            }
            Kind::Globally(body) => self.always(f, body),
            Kind::Implies(a, c) => {
                self.note(
                    Code::InitialReaction,
                    format!(
                        "{} has no `G`: read as a reaction at the initial instant only (extension E1 of the paper's grammar)",
                        quote(f)
                    ),
                    f,
                );
                self.reaction(f, a, c);
            }
            Kind::Or(_) if self.disjunctive(f).is_some() => {
                let (ante, cons) = self.disjunctive(f).expect("checked");
                self.note(
                    Code::DisjunctiveReaction,
                    format!(
                        "{} is read as `{} -> {}` (extension E4)",
                        quote(f),
                        Formula::not(ante.clone()),
                        cons
                    ),
                    f,
                );
                self.note(
                    Code::InitialReaction,
                    format!("{} has no `G`: read as a reaction at the initial instant only (extension E1)", quote(f)),
                    f,
                );
                self.consequent(&cons, f);
            }
            _ => self.not_psi(f, reaction),
        }
    }

    /// `whole` = `G(body)` in a Ψ position.
    fn always(&mut self, whole: &Formula, body: &Formula) {
        match body.kind() {
            Kind::Implies(a, c) => self.reaction(whole, a, c),
            Kind::And(v) => {
                self.note(
                    Code::DistributedAlways,
                    format!(
                        "{} is read as a conjunction of `G` reactions (extension E3)",
                        quote(whole)
                    ),
                    whole,
                );
                for g in v {
                    if matches!(self.class(g), Class::Neither | Class::Robot) {
                        continue;
                    }
                    match g.kind() {
                        Kind::Implies(a, c) => self.reaction(whole, a, c),
                        Kind::Or(_) if self.disjunctive(g).is_some() => {
                            let (_, cons) = self.disjunctive(g).expect("checked");
                            self.consequent(&cons, whole);
                        }
                        _ => self.not_psi(g, Some(whole)),
                    }
                }
            }
            Kind::Or(_) if self.disjunctive(body).is_some() => {
                let (ante, cons) = self.disjunctive(body).expect("checked");
                self.note(
                    Code::DisjunctiveReaction,
                    format!(
                        "{} is read as `G({} -> {})` (extension E4)",
                        quote(whole),
                        Formula::not(ante.clone()),
                        cons
                    ),
                    whole,
                );
                self.consequent(&cons, whole);
            }
            Kind::Equiv(..) | Kind::Xor(..) => self.not_psi(body, Some(whole)),
            _ => self.not_psi(whole, None),
        }
    }

    /// `φ' ∨ Ψ` with `φ'` the uncontrollable-only disjuncts: `(φ', Ψ)`.
    fn disjunctive(&self, f: &Formula) -> Option<(Formula, Formula)> {
        let Kind::Or(v) = f.kind() else { return None };
        let (env, rest): (Vec<Formula>, Vec<Formula>) =
            v.iter().cloned().partition(|g| self.class(g) == Class::Env);
        if env.is_empty() || rest.is_empty() {
            return None;
        }
        Some((Formula::or(env), Formula::or(rest)))
    }

    /// `whole` is a reaction (with or without `G`) `ante -> cons`.
    fn reaction(&mut self, whole: &Formula, ante: &Formula, cons: &Formula) {
        match self.class(ante) {
            Class::Neither | Class::Env | Class::Robot => {}
            Class::Mixed => {
                let parts_pure = match ante.kind() {
                    Kind::And(v) => v.iter().all(|g| self.class(g) != Class::Mixed),
                    _ => false,
                };
                if parts_pure {
                    let Kind::And(v) = ante.kind() else {
                        unreachable!()
                    };
                    let (env, robot): (Vec<Formula>, Vec<Formula>) =
                        v.iter().cloned().partition(|g| self.class(g) == Class::Env);
                    self.note(
                        Code::CurriedAntecedent,
                        format!(
                            "the antecedent {} mixes uncontrollable and controllable propositions: read as `{} -> ({} -> ...)` (extension E2)",
                            quote(ante),
                            Formula::and(env),
                            Formula::and(robot)
                        ),
                        ante,
                    );
                } else {
                    let span = self.spans.get(ante);
                    self.violation(
                        Code::MixedAntecedent,
                        format!(
                            "the antecedent {} of {} mixes uncontrollable and controllable propositions other than as a conjunction; an antecedent must be over A_u alone, over A_c alone, or a conjunction of such parts",
                            quote(ante),
                            quote(whole)
                        ),
                        ante,
                        span,
                    );
                }
            }
        }
        if matches!(self.class(ante), Class::Env)
            && let Some(owed) = crate::response::released_response(ante, cons)
        {
            self.note(
                Code::ReleasedResponse,
                format!(
                    "{} is read as the paper's `{} -> {}`, owed while the antecedent holds (extension E5)",
                    quote(whole),
                    ante,
                    owed
                ),
                whole,
            );
            self.consequent(&Formula::finally(owed), whole);
            return;
        }
        self.consequent(cons, whole);
    }

    /// `cons` is on the right of `->` in `whole`.
    fn consequent(&mut self, cons: &Formula, whole: &Formula) {
        if matches!(self.class(cons), Class::Neither | Class::Robot) {
            return;
        }
        match cons.kind() {
            Kind::And(_) | Kind::Globally(_) | Kind::Implies(..) => self.psi(cons, Some(whole)),
            Kind::Or(_) if self.disjunctive(cons).is_some() => self.psi(cons, Some(whole)),
            _ => {
                let ap = self.first_env_ap(cons);
                let span = self.span_in(&ap, Some(whole));
                self.violation(
                    Code::UncontrollableInConsequent,
                    format!(
                        "{} is uncontrollable and appears on the right of `->` in {}",
                        quote(&ap),
                        quote(whole)
                    ),
                    &ap,
                    span,
                );
            }
        }
    }

    /// `f` is in a Ψ position but is neither ψ, nor a conjunction, nor a reaction.
    fn not_psi(&mut self, f: &Formula, reaction: Option<&Formula>) {
        let ap = self.first_env_ap(f);
        let span = self.spans.get(f).or_else(|| self.span_in(&ap, reaction));
        let (code, why) = match f.kind() {
            Kind::Equiv(..) | Kind::Xor(..) => (
                Code::UnsupportedOperator,
                "`<->` and `xor` are not part of RTL; write the reactions as implications",
            ),
            _ if self.class(f) == Class::Env => (
                Code::NotAReaction,
                "it constrains the environment, which the robot cannot control; uncontrollable propositions may only appear left of `->` in a reaction `G(φ -> Ψ)`",
            ),
            _ => (
                Code::NotAReaction,
                "it is neither a controllable formula ψ nor a reaction `G(φ -> Ψ)` / `G(ψ -> Ψ)`, so uncontrollable propositions may not appear in it",
            ),
        };
        let inside = reaction
            .map(|r| format!(" (inside {})", quote(r)))
            .unwrap_or_default();
        self.violation(
            code,
            format!(
                "{} uses the uncontrollable {}{}: {}",
                quote(f),
                quote(&ap),
                inside,
                why
            ),
            f,
            span,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse, random, simplify};
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn sig(u: &[&str], c: &[&str]) -> Signature {
        Signature {
            uncontrollable: u.iter().map(|s| s.to_string()).collect(),
            controllable: c.iter().map(|s| s.to_string()).collect(),
        }
    }
    fn run(src: &str, s: &Signature) -> RtlReport {
        check_source(src, s, &CheckOptions::default()).unwrap()
    }
    /// Diagnostics other than unused-proposition notes.
    fn codes(r: &RtlReport) -> Vec<(Severity, Code)> {
        r.diagnostics
            .iter()
            .filter(|d| d.code != Code::UnusedProposition)
            .map(|d| (d.severity, d.code))
            .collect()
    }
    fn codes_all(r: &RtlReport) -> Vec<(Severity, Code)> {
        r.diagnostics.iter().map(|d| (d.severity, d.code)).collect()
    }
    fn cooking() -> Signature {
        sig(&["hot"], &["stir", "press"])
    }

    #[test]
    fn paper_grammar_rules_are_accepted_strictly() {
        for src in [
            // Ψ1 ∧ Ψ2 of G(φ ⇒ ψ)
            "G(hot -> stir) & G(!hot -> F press)",
            // ψ
            "G F stir & (stir U press)",
            "true",
            // G(ψ ⇒ Ψ)
            "G(stir -> X !press)",
            // G(φ ⇒ Ψ) with Ψ itself a reaction, and φ temporal
            "G(hot -> G(X hot -> stir))",
            "G(F hot -> (G(stir -> F press) & G(!hot -> press)))",
        ] {
            let r = run(src, &cooking());
            assert!(r.valid && r.strict, "{src}: {:?}", r.diagnostics);
        }
    }

    #[test]
    fn uncontrollable_consequent_is_named_with_its_reaction() {
        let src = "G(hot -> stir) & G(stir -> hot)";
        let r = run(src, &cooking());
        assert!(!r.valid);
        let e: Vec<_> = r.errors().collect();
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].code, Code::UncontrollableInConsequent);
        assert_eq!(
            e[0].message,
            "`hot` is uncontrollable and appears on the right of `->` in `G(stir -> hot)`"
        );
        assert_eq!(e[0].span, Some(27..30), "the second `hot`, not the first");
        assert_eq!(e[0].subformula, Some(Formula::ap("hot")));
        let shown = e[0].render(Some(src));
        assert!(
            shown.ends_with(&format!("  {src}\n  {}^^^", " ".repeat(27))),
            "{shown}"
        );
        // Mixed consequents too.
        let r = run("G(stir -> (press U hot))", &cooking());
        assert_eq!(
            codes(&r),
            vec![(Severity::Error, Code::UncontrollableInConsequent)]
        );
        // Deep inside nested reactions.
        let r = run("G(hot -> G(stir -> X hot))", &cooking());
        assert_eq!(
            codes(&r),
            vec![(Severity::Error, Code::UncontrollableInConsequent)]
        );
        assert!(
            r.diagnostics[0].message.contains("`G(stir -> Xhot)`"),
            "{}",
            r.diagnostics[0].message
        );
    }

    #[test]
    fn signature_errors() {
        let r = run("G(hot -> stir) & G(cold -> wipe)", &cooking());
        let unknown: Vec<_> = r.errors().map(|d| (d.code, d.span.clone())).collect();
        assert_eq!(
            unknown,
            vec![
                (Code::UnknownProposition, Some(19..23)),
                (Code::UnknownProposition, Some(27..31))
            ]
        );
        let r = run("G(hot -> stir)", &sig(&["hot", "hot"], &["stir"]));
        assert_eq!(codes_all(&r), vec![(Severity::Error, Code::DeclaredTwice)]);
        let r = run("G(hot -> stir)", &sig(&["hot"], &["stir", "stir"]));
        assert_eq!(codes_all(&r), vec![(Severity::Error, Code::DeclaredTwice)]);
        let r = run("G(hot -> stir)", &sig(&["hot", "stir"], &["stir"]));
        assert_eq!(codes_all(&r), vec![(Severity::Error, Code::DeclaredInBoth)]);
        assert!(!r.valid);
        let r = run("G(hot -> stir)", &cooking());
        assert_eq!(
            codes_all(&r),
            vec![(Severity::Note, Code::UnusedProposition)]
        );
        assert!(r.valid && r.strict);
    }

    #[test]
    fn grammar_violations() {
        let s = cooking();
        let r = run("G((hot | stir) -> press)", &s);
        assert_eq!(codes(&r), vec![(Severity::Error, Code::MixedAntecedent)]);
        assert_eq!(r.diagnostics[0].span, Some(3..13), "inside the parentheses");
        let r = run("G F hot & G(hot -> stir)", &s);
        assert_eq!(codes(&r), vec![(Severity::Error, Code::NotAReaction)]);
        assert!(
            r.diagnostics[0]
                .message
                .contains("constrains the environment")
        );
        assert_eq!(r.diagnostics[0].span, Some(0..7));
        let r = run("F(hot & stir) & G press", &s);
        assert_eq!(codes(&r), vec![(Severity::Error, Code::NotAReaction)]);
        let r = run("G(hot <-> stir) & F press", &s);
        assert_eq!(
            codes(&r),
            vec![(Severity::Error, Code::UnsupportedOperator)]
        );
        let r = run("hot U stir & F press", &s);
        assert_eq!(codes(&r), vec![(Severity::Error, Code::NotAReaction)]);
    }

    #[test]
    fn general_ltl_is_allowed_with_warnings_only_on_request() {
        let opts = CheckOptions {
            allow_general_ltl: true,
        };
        let r = check_source("G(stir -> hot) & F press", &cooking(), &opts).unwrap();
        assert!(r.valid && !r.strict);
        assert_eq!(
            codes(&r),
            vec![(Severity::Warning, Code::UncontrollableInConsequent)]
        );
        assert!(
            r.diagnostics[0]
                .message
                .ends_with("(accepted as general LTL)")
        );
        // Signature errors stay errors.
        let r = check_source("G(stir -> foo) & F press & hot", &cooking(), &opts).unwrap();
        assert!(!r.valid);
    }

    #[test]
    fn extensions_are_accepted_with_notes() {
        let s = cooking();
        let r = run("(hot -> stir) & G(!hot -> F press)", &s);
        assert!(r.valid && !r.strict);
        assert_eq!(codes(&r), vec![(Severity::Note, Code::InitialReaction)]);
        assert_eq!(r.diagnostics[0].span, Some(1..12));
        let r = run("G((hot & !stir) -> X press) & G(stir | press)", &s);
        assert!(r.valid);
        assert_eq!(codes(&r), vec![(Severity::Note, Code::CurriedAntecedent)]);
        let r = run("G((hot -> stir) & (!hot -> F press))", &s);
        assert!(r.valid);
        assert_eq!(codes(&r), vec![(Severity::Note, Code::DistributedAlways)]);
        let r = run("G(!hot | stir) & G(hot | F press)", &s);
        assert!(r.valid);
        assert_eq!(
            codes(&r),
            vec![(Severity::Note, Code::DisjunctiveReaction); 2]
        );
        // So a simplified (NNF) specification still checks.
        let f = parse("G(hot -> stir) & G(!hot -> F press)").unwrap();
        assert!(check(&simplify(&f), &s, &CheckOptions::default()).valid);
        let r = run("G((hot & !stir) -> X hot)", &s);
        assert_eq!(r.errors().count(), 1);
    }

    /// E5: the response owed while its trigger holds, `G(φ -> F(ψ | !φ))` (the shipped
    /// specifications' spelling of the paper's `G(φ -> ψ)`), with `!φ` spelled any equivalent
    /// way; an uncontrollable disjunct that is not `!φ` is still an error.
    #[test]
    fn released_responses_are_accepted_with_a_note() {
        let s = sig(&["a", "b"], &["p", "q"]);
        for src in [
            "G(a -> F(p | !a))",
            "G(a & !b -> F(p | !(a & !b)))",
            "G(a & !b -> F(!a | p | b)) & G(b -> F(q | !b))",
        ] {
            let r = run(src, &s);
            assert!(r.valid && !r.strict, "{src}: {:?}", r.diagnostics);
            assert!(
                codes(&r)
                    .iter()
                    .all(|c| *c == (Severity::Note, Code::ReleasedResponse)),
                "{src}: {:?}",
                r.diagnostics
            );
        }
        let r = run("G(a -> F(p | !b))", &s);
        assert_eq!(r.errors().count(), 1, "{:?}", r.diagnostics);
        assert_eq!(
            r.errors().next().unwrap().code,
            Code::UncontrollableInConsequent
        );
        // The owed part is checked as a consequent: `F(b | !a)` owes nothing controllable.
        let r = run("G(a -> F(G b | !a))", &s);
        assert!(!r.valid, "{:?}", r.diagnostics);
    }

    /// A reference formula of `crate::anchors` by name.
    fn anchor(name: &str) -> String {
        crate::anchors::anchors()
            .into_iter()
            .chain(crate::anchors::authors())
            .find(|a| a.name == name)
            .unwrap_or_else(|| panic!("no anchor {name}"))
            .formula
    }

    #[test]
    fn anchor_formulas_check() {
        let wb = sig(
            &["eraser", "left", "right", "stain"],
            &["wl", "wr", "ws", "sp", "ep"],
        );
        let r = run(&anchor("F2"), &wb);
        assert!(r.valid, "{:?}", r.diagnostics);
        assert_eq!(codes(&r), vec![(Severity::Note, Code::InitialReaction); 2]);
        assert!(run(&anchor("F3"), &wb).valid);
        let mq = sig(
            &["wet", "leg", "hand", "back", "human"],
            &["wleg", "whand", "wback", "dp", "bp"],
        );
        let r = run(&anchor("F4"), &mq);
        assert!(r.valid && r.strict, "{:?}", r.diagnostics);
        assert!(run(&anchor("F5"), &mq).strict);
        let r = run(&anchor("F6"), &sig(&["x", "y"], &["a", "b", "c"]));
        assert!(r.valid && r.strict, "{:?}", r.diagnostics);
    }

    #[test]
    fn authors_reconstructed_formulas_check() {
        let ds = sig(&["w", "x", "y", "z"], &["a", "b", "c", "d", "e"]);
        let two_ds = anchor("two_DS");
        let r = run(&two_ds, &ds);
        assert!(r.valid, "{:?}", r.diagnostics);
        assert_eq!(codes(&r), vec![(Severity::Note, Code::CurriedAntecedent)]);
        let mannequin = anchor("mannequin");
        let r = run(&mannequin, &ds);
        assert!(r.valid && r.strict, "{:?}", r.diagnostics);
        let cook = sig(&["x", "y", "z"], &["a", "b", "c", "d", "e"]);
        let cooking = anchor("cooking");
        let r = run(&cooking, &cook);
        assert!(r.valid, "{:?}", r.diagnostics);
        let c = codes(&r);
        assert_eq!(
            c.iter().filter(|x| x.1 == Code::CurriedAntecedent).count(),
            2
        );
        assert_eq!(c.iter().filter(|x| x.1 == Code::InitialReaction).count(), 1);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1500))]
        #[test]
        fn any_formula_gets_a_consistent_verdict(seed in any::<u64>(), size in 1usize..25, general in any::<bool>()) {
            let aps = ["u1", "u2", "c1", "c2", "zz"];
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let f = random::formula(&mut rng, &aps, size);
            let s = sig(&["u1", "u2"], &["c1", "c2"]);
            let r = check(&f, &s, &CheckOptions { allow_general_ltl: general });
            prop_assert_eq!(r.valid, r.errors().count() == 0);
            prop_assert!(!r.strict || r.valid);
            if f.aps().iter().any(|a| a == "zz") {
                prop_assert!(!r.valid, "unknown `zz` must be an error: {}", f);
            } else if general {
                prop_assert!(r.valid, "general LTL over declared APs is accepted: {}", f);
            }
            if !f.aps().iter().any(|a| a.starts_with('u')) && !f.aps().iter().any(|a| a == "zz") {
                prop_assert!(r.valid && r.strict, "ψ over A_c is RTL: {}", f);
            }
            // With spans, every span lies inside the printed source.
            let src = f.to_string();
            let r = check_source(&src, &s, &CheckOptions::default()).unwrap();
            for d in &r.diagnostics {
                if let Some(sp) = &d.span {
                    prop_assert!(sp.start <= sp.end && sp.end <= src.len());
                    let _ = d.render(Some(&src));
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]
        #[test]
        fn random_rtl_specs_are_in_the_grammar(seed in any::<u64>(), size in 1usize..8) {
            let u = ["u1", "u2", "u3"];
            let c = ["c1", "c2", "c3", "c4"];
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let f = random::rtl_spec(&mut rng, &u, &c, size);
            let r = check(&f, &sig(&u, &c), &CheckOptions::default());
            prop_assert!(r.valid && r.errors().count() == 0, "seed {} {}: {:?}", seed, f, r.diagnostics);
            prop_assert!(r.diagnostics.iter().all(|d| d.code == Code::UnusedProposition));
            // And they survive printing.
            prop_assert_eq!(parse(&f.to_string()).unwrap(), f);
        }
    }
}
