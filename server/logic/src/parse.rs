//! Parsing LTL in Spot's syntax, with byte spans for diagnostics.
//!
//! Owns: the lexer, the precedence-climbing parser, [`ParseError`] and the
//! span map. Must not simplify: the formula returned is exactly what was
//! written (up to the flattening of nested `&` / `|` that [`Formula`] does).
//!
//! # Syntax (after Spot's `parsetl.yy` / `scantl.ll`)
//!
//! | what | spelling |
//! |---|---|
//! | constants | `true` `false` (any case), `1` `0` |
//! | propositions | `[a-zA-Z_][a-zA-Z0-9_]*` (see below), or `"any text"` with `\"` and `\\` escapes |
//! | not | `!` `~` |
//! | and | `&` `&&` `/\` |
//! | or | <code>&#124;</code> <code>&#124;&#124;</code> `\/` |
//! | xor | `xor` `^` |
//! | implies / equivalent | `->` `=>` / `<->` `<=>` |
//! | next, eventually, always | `X`, `F` `<>`, `G` `[]` |
//! | until, release, weak until, strong release | `U`, `R` `V`, `W`, `M` |
//!
//! Precedence, loosest first (as Spot): `->` `<->` (right-associative, one
//! level) < `|` < `xor` (left) < `&` < `U R W M` (right-associative, one level)
//! < prefix `X F G !` (bind tightest: `!a U b` is `(!a) U b`, `F a & b` is
//! `(F a) & b`).
//!
//! Operator letters inside words follow Spot's lexer: where an operand is
//! expected, a word starting with `F`, `G` or `X` not followed by a digit
//! starts with that unary operator (`GFa` is `G F a`, `Xb` is `X b`, but `F1`
//! and `X2y` are propositions); where an operator is expected, a word starting
//! with `U R V W M` starts with that binary operator (`a Ub` is `a U b`),
//! while `aUb` is one proposition. The words `true`, `false` (any case) and
//! `xor` are reserved. Nesting (parentheses, prefix operators, chains of
//! right-associative operators) is limited to [`MAX_DEPTH`] so that hostile
//! input ends with an error, not a stack overflow.

use std::fmt;
use std::ops::Range;

use crate::formula::{Formula, FxHashMap as HashMap};

/// Deepest nesting the parser accepts.
pub const MAX_DEPTH: usize = 256;

/// A syntax error: where (byte span into the source), what was expected and
/// what was found. `Display` shows the message, the source line and a caret
/// line under the span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    pub span: Range<usize>,
    pub expected: String,
    pub found: String,
    source: String,
}

impl ParseError {
    fn new(
        src: &str,
        span: Range<usize>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        ParseError {
            span,
            expected: expected.into(),
            found: found.into(),
            source: src.to_string(),
        }
    }

    /// One line of source and a caret line under `span` (shared with the RTL
    /// diagnostics, which point into the same source).
    pub fn caret_lines(src: &str, span: &Range<usize>) -> String {
        caret_lines(src, span)
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "syntax error at bytes {}..{}: expected {}, found {}",
            self.span.start, self.span.end, self.expected, self.found
        )?;
        write!(f, "{}", caret_lines(&self.source, &self.span))
    }
}

impl std::error::Error for ParseError {}

/// The source line holding `span.start` and a line of `^` under the part of
/// `span` on that line (at least one caret, also for an empty span at the end).
pub fn caret_lines(src: &str, span: &Range<usize>) -> String {
    let start = floor_char_boundary(src, span.start.min(src.len()));
    let line_start = src[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = src[start..].find('\n').map_or(src.len(), |i| start + i);
    let line = &src[line_start..line_end];
    let end = floor_char_boundary(src, span.end.clamp(start, line_end));
    let pad = src[line_start..start].chars().count();
    let width = src[start..end].chars().count().max(1);
    format!("  {}\n  {}{}", line, " ".repeat(pad), "^".repeat(width))
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// For each subformula, the byte spans of its occurrences in the source, in
/// source order of completion (a parenthesised subformula's span excludes the
/// parentheses). Hash-consing makes equal subformulas one key.
#[derive(Clone, Debug, Default)]
pub struct Spans(HashMap<Formula, Vec<Range<usize>>>);

impl Spans {
    /// The span of the first occurrence of `f`.
    pub fn get(&self, f: &Formula) -> Option<Range<usize>> {
        self.0
            .get(f)
            .and_then(|v| v.iter().min_by_key(|r| r.start).cloned())
    }
    /// Every occurrence of `f`.
    pub fn all(&self, f: &Formula) -> &[Range<usize>] {
        self.0.get(f).map_or(&[], Vec::as_slice)
    }
    /// The first occurrence of `f` lying inside `within`.
    pub fn get_within(&self, f: &Formula, within: &Range<usize>) -> Option<Range<usize>> {
        self.all(f)
            .iter()
            .filter(|r| r.start >= within.start && r.end <= within.end)
            .min_by_key(|r| r.start)
            .cloned()
    }
    /// Number of distinct subformulas with a span.
    pub fn len(&self) -> usize {
        self.0.len()
    }
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    fn record(&mut self, f: &Formula, span: Range<usize>) {
        let v = self.0.entry(f.clone()).or_default();
        if !v.contains(&span) {
            v.push(span);
        }
    }
}

impl std::str::FromStr for Formula {
    type Err = ParseError;
    fn from_str(s: &str) -> Result<Formula, ParseError> {
        parse(s)
    }
}

/// Parse an LTL formula in Spot's syntax.
pub fn parse(src: &str) -> Result<Formula, ParseError> {
    parse_spanned(src).map(|(f, _)| f)
}

/// Parse, and also return the source span of every subformula.
pub fn parse_spanned(src: &str) -> Result<(Formula, Spans), ParseError> {
    let mut p = Parser {
        src,
        pos: 0,
        spans: Spans::default(),
        depth: 0,
    };
    let (f, _) = p.expr(0)?;
    let (tok, span) = p.peek(Mode::Operator)?;
    match tok {
        Tok::End => Ok((f, p.spans)),
        Tok::Close => Err(ParseError::new(
            src,
            span,
            "a binary operator or end of input",
            "`)` without a matching `(`",
        )),
        t => Err(ParseError::new(
            src,
            span,
            "a binary operator or end of input",
            t.describe(),
        )),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bin {
    Implies,
    Equiv,
    Or,
    Xor,
    And,
    U,
    R,
    W,
    M,
}

impl Bin {
    fn symbol(self) -> &'static str {
        match self {
            Bin::Implies => "->",
            Bin::Equiv => "<->",
            Bin::Or => "|",
            Bin::Xor => "xor",
            Bin::And => "&",
            Bin::U => "U",
            Bin::R => "R",
            Bin::W => "W",
            Bin::M => "M",
        }
    }
    /// Binding strength, loosest 1; and whether the level is right-associative.
    fn prec(self) -> (u8, bool) {
        match self {
            Bin::Implies | Bin::Equiv => (1, true),
            Bin::Or => (2, false),
            Bin::Xor => (3, false),
            Bin::And => (4, false),
            Bin::U | Bin::R | Bin::W | Bin::M => (5, true),
        }
    }
    fn build(self, a: Formula, b: Formula) -> Formula {
        match self {
            Bin::Implies => Formula::implies(a, b),
            Bin::Equiv => Formula::equiv(a, b),
            Bin::Or => Formula::or2(a, b),
            Bin::Xor => Formula::xor(a, b),
            Bin::And => Formula::and2(a, b),
            Bin::U => Formula::until(a, b),
            Bin::R => Formula::release(a, b),
            Bin::W => Formula::weak_until(a, b),
            Bin::M => Formula::strong_release(a, b),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Un {
    Not,
    X,
    F,
    G,
}

impl Un {
    fn symbol(self) -> &'static str {
        match self {
            Un::Not => "!",
            Un::X => "X",
            Un::F => "F",
            Un::G => "G",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Tok {
    Const(bool),
    Ap(String),
    Un(Un),
    Bin(Bin),
    Open,
    Close,
    End,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Const(b) => format!("the constant `{b}`"),
            Tok::Ap(n) => format!("the proposition `{n}`"),
            Tok::Un(u) => format!("the unary operator `{}`", u.symbol()),
            Tok::Bin(b) => format!("the binary operator `{}`", b.symbol()),
            Tok::Open => "`(`".into(),
            Tok::Close => "`)`".into(),
            Tok::End => "end of input".into(),
        }
    }
}

/// What the parser expects next decides how operator letters in words lex.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    Operand,
    Operator,
}

struct Parser<'s> {
    src: &'s str,
    pos: usize,
    spans: Spans,
    depth: usize,
}

const OPERAND: &str = "a proposition, a constant, a unary operator or `(`";

impl<'s> Parser<'s> {
    fn err(&self, span: Range<usize>, expected: &str, found: impl Into<String>) -> ParseError {
        ParseError::new(self.src, span, expected, found)
    }

    fn enter(&mut self, at: usize) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let end = (at + 1).min(self.src.len());
            return Err(self.err(
                at..end.max(at),
                &format!("nesting at most {MAX_DEPTH} deep"),
                "deeper nesting",
            ));
        }
        Ok(())
    }

    /// Operators of precedence at least `min`, then an operand: precedence climbing.
    fn expr(&mut self, min: u8) -> Result<(Formula, Range<usize>), ParseError> {
        let (mut lhs, mut span) = self.unary()?;
        loop {
            let (tok, op_span) = self.peek(Mode::Operator)?;
            let Tok::Bin(op) = tok else { break };
            let (prec, right) = op.prec();
            if prec < min {
                break;
            }
            self.pos = op_span.end;
            self.enter(op_span.start)?;
            let (rhs, rspan) = self.expr(if right { prec } else { prec + 1 })?;
            self.depth -= 1;
            lhs = op.build(lhs, rhs);
            span = span.start..rspan.end;
            self.spans.record(&lhs, span.clone());
        }
        Ok((lhs, span))
    }

    fn unary(&mut self) -> Result<(Formula, Range<usize>), ParseError> {
        let (tok, span) = self.peek(Mode::Operand)?;
        self.pos = span.end;
        let (f, full) = match tok {
            Tok::Const(b) => (Formula::constant(b), span),
            Tok::Ap(name) => (Formula::ap(&name), span),
            Tok::Un(u) => {
                self.enter(span.start)?;
                let (a, aspan) = self.unary()?;
                self.depth -= 1;
                let f = match u {
                    Un::Not => Formula::not(a),
                    Un::X => Formula::next(a),
                    Un::F => Formula::finally(a),
                    Un::G => Formula::globally(a),
                };
                (f, span.start..aspan.end)
            }
            Tok::Open => {
                self.enter(span.start)?;
                let (f, _) = self.expr(0)?;
                self.depth -= 1;
                let (close, cspan) = self.peek(Mode::Operator)?;
                if close != Tok::Close {
                    let found = close.describe();
                    return Err(self.err(
                        cspan,
                        &format!(
                            "`)` to close the `(` at byte {} (or a binary operator)",
                            span.start
                        ),
                        found,
                    ));
                }
                self.pos = cspan.end;
                // The inner formula was recorded without the parentheses.
                return Ok((f, span.start..cspan.end));
            }
            Tok::Close => return Err(self.err(span, OPERAND, "`)`")),
            Tok::End => return Err(self.err(span, OPERAND, "end of input")),
            Tok::Bin(_) => {
                let found = tok.describe();
                return Err(self.err(span, OPERAND, found));
            }
        };
        self.spans.record(&f, full.clone());
        Ok((f, full))
    }

    /// The next token from `self.pos` (not consumed), lexed for `mode`.
    fn peek(&self, mode: Mode) -> Result<(Tok, Range<usize>), ParseError> {
        let bytes = self.src.as_bytes();
        let mut i = self.pos;
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        if i >= bytes.len() {
            return Ok((Tok::End, bytes.len()..bytes.len()));
        }
        let rest = &self.src[i..];
        let sym = |n: usize, t: Tok| Ok((t, i..i + n));
        let next = bytes.get(i + 1).copied();
        let third = bytes.get(i + 2).copied();
        let symbol = match (bytes[i], next, third) {
            (b'<', Some(b'-' | b'='), Some(b'>')) => Some((3, Tok::Bin(Bin::Equiv))),
            (b'<', Some(b'>'), _) => Some((2, Tok::Un(Un::F))),
            (b'-' | b'=', Some(b'>'), _) => Some((2, Tok::Bin(Bin::Implies))),
            (b'[', Some(b']'), _) => Some((2, Tok::Un(Un::G))),
            (b'&', Some(b'&'), _) => Some((2, Tok::Bin(Bin::And))),
            (b'|', Some(b'|'), _) => Some((2, Tok::Bin(Bin::Or))),
            (b'/', Some(b'\\'), _) => Some((2, Tok::Bin(Bin::And))),
            (b'\\', Some(b'/'), _) => Some((2, Tok::Bin(Bin::Or))),
            (b'&', ..) => Some((1, Tok::Bin(Bin::And))),
            (b'|', ..) => Some((1, Tok::Bin(Bin::Or))),
            (b'^', ..) => Some((1, Tok::Bin(Bin::Xor))),
            (b'!' | b'~', ..) => Some((1, Tok::Un(Un::Not))),
            (b'(', ..) => Some((1, Tok::Open)),
            (b')', ..) => Some((1, Tok::Close)),
            _ => None,
        };
        if let Some((n, tok)) = symbol {
            return sym(n, tok);
        }
        let c = bytes[i];
        if c == b'"' {
            return self.quoted(i);
        }
        if c.is_ascii_digit() {
            let n = rest.bytes().take_while(u8::is_ascii_alphanumeric).count();
            return match &rest[..n] {
                "0" => sym(1, Tok::Const(false)),
                "1" => sym(1, Tok::Const(true)),
                w => Err(self.err(
                    i..i + n,
                    OPERAND,
                    format!("`{w}` (only `0` and `1` are numbers; propositions start with a letter or `_`)"),
                )),
            };
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            let n = rest
                .bytes()
                .take_while(|b| b.is_ascii_alphanumeric() || *b == b'_')
                .count();
            let word = &rest[..n];
            let second_is_digit = word.as_bytes().get(1).is_some_and(u8::is_ascii_digit);
            if word == "xor" {
                return sym(3, Tok::Bin(Bin::Xor));
            }
            if word.eq_ignore_ascii_case("true") {
                return sym(n, Tok::Const(true));
            }
            if word.eq_ignore_ascii_case("false") {
                return sym(n, Tok::Const(false));
            }
            let first_bin = match c {
                b'U' => Some(Bin::U),
                b'R' | b'V' => Some(Bin::R),
                b'W' => Some(Bin::W),
                b'M' => Some(Bin::M),
                _ => None,
            };
            match mode {
                Mode::Operand => {
                    let un = match c {
                        b'F' => Some(Un::F),
                        b'G' => Some(Un::G),
                        b'X' => Some(Un::X),
                        _ => None,
                    };
                    if let Some(u) = un.filter(|_| !second_is_digit) {
                        return sym(1, Tok::Un(u));
                    }
                    if let Some(b) = first_bin.filter(|_| n == 1) {
                        return sym(1, Tok::Bin(b));
                    }
                }
                Mode::Operator => {
                    if let Some(b) = first_bin {
                        return sym(1, Tok::Bin(b));
                    }
                }
            }
            return sym(n, Tok::Ap(word.to_string()));
        }
        let ch = rest.chars().next().expect("non-empty rest");
        let span = i..i + ch.len_utf8();
        let expected = match mode {
            Mode::Operand => OPERAND,
            Mode::Operator => "a binary operator, `)` or end of input",
        };
        Err(self.err(
            span,
            expected,
            format!("the character `{}`", ch.escape_debug()),
        ))
    }

    fn quoted(&self, start: usize) -> Result<(Tok, Range<usize>), ParseError> {
        let mut name = String::new();
        let mut chars = self.src[start + 1..].char_indices();
        while let Some((k, ch)) = chars.next() {
            match ch {
                '"' => {
                    let end = start + 1 + k + 1;
                    if name.is_empty() {
                        return Err(self.err(start..end, "a non-empty proposition name", "`\"\"`"));
                    }
                    return Ok((Tok::Ap(name), start..end));
                }
                '\\' => match chars.next() {
                    Some((_, e)) => name.push(e),
                    None => break,
                },
                _ => name.push(ch),
            }
        }
        Err(self.err(
            start..self.src.len(),
            "a closing `\"`",
            "end of input inside a quoted proposition",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn ap(n: &str) -> Formula {
        Formula::ap(n)
    }
    fn p(s: &str) -> Formula {
        parse(s).unwrap_or_else(|e| panic!("{s:?} should parse:\n{e}"))
    }

    #[test]
    fn every_spelling_of_every_operator() {
        let (a, b) = (ap("a"), ap("b"));
        for s in ["true", "TRUE", "True", "1"] {
            assert_eq!(p(s), Formula::tt());
        }
        for s in ["false", "FALSE", "0"] {
            assert_eq!(p(s), Formula::ff());
        }
        for s in ["!a", "~a", "! a"] {
            assert_eq!(p(s), Formula::not(a.clone()));
        }
        for s in ["a & b", "a && b", "a /\\ b", "a&b"] {
            assert_eq!(p(s), Formula::and2(a.clone(), b.clone()), "{s}");
        }
        for s in ["a | b", "a || b", "a \\/ b"] {
            assert_eq!(p(s), Formula::or2(a.clone(), b.clone()), "{s}");
        }
        for s in ["a xor b", "a ^ b"] {
            assert_eq!(p(s), Formula::xor(a.clone(), b.clone()), "{s}");
        }
        for s in ["a -> b", "a => b"] {
            assert_eq!(p(s), Formula::implies(a.clone(), b.clone()), "{s}");
        }
        for s in ["a <-> b", "a <=> b"] {
            assert_eq!(p(s), Formula::equiv(a.clone(), b.clone()), "{s}");
        }
        assert_eq!(p("X a"), Formula::next(a.clone()));
        for s in ["F a", "<> a", "<>a", "Fa"] {
            assert_eq!(p(s), Formula::finally(a.clone()), "{s}");
        }
        for s in ["G a", "[] a", "[]a", "Ga"] {
            assert_eq!(p(s), Formula::globally(a.clone()), "{s}");
        }
        assert_eq!(p("a U b"), Formula::until(a.clone(), b.clone()));
        assert_eq!(p("a R b"), Formula::release(a.clone(), b.clone()));
        assert_eq!(p("a V b"), Formula::release(a.clone(), b.clone()));
        assert_eq!(p("a W b"), Formula::weak_until(a.clone(), b.clone()));
        assert_eq!(p("a M b"), Formula::strong_release(a.clone(), b.clone()));
        assert_eq!(
            p("\"hot pan\" & \"a\\\"b\""),
            Formula::and2(ap("hot pan"), ap("a\"b"))
        );
        assert_eq!(p("((a))"), a);
        assert_eq!(
            "a U b".parse::<Formula>(),
            Ok(Formula::until(a.clone(), b.clone()))
        );
    }

    #[test]
    fn precedence_and_associativity_follow_spot() {
        let (a, b, c) = (ap("a"), ap("b"), ap("c"));
        // & binds tighter than xor, xor tighter than |, | tighter than ->.
        assert_eq!(
            p("a | b & c"),
            Formula::or2(a.clone(), Formula::and2(b.clone(), c.clone()))
        );
        assert_eq!(
            p("a xor b & c"),
            Formula::xor(a.clone(), Formula::and2(b.clone(), c.clone()))
        );
        assert_eq!(
            p("a | b xor c"),
            Formula::or2(a.clone(), Formula::xor(b.clone(), c.clone()))
        );
        assert_eq!(
            p("a -> b | c"),
            Formula::implies(a.clone(), Formula::or2(b.clone(), c.clone()))
        );
        // -> and <-> share a right-associative level.
        assert_eq!(
            p("a -> b -> c"),
            Formula::implies(a.clone(), Formula::implies(b.clone(), c.clone()))
        );
        assert_eq!(
            p("a <-> b -> c"),
            Formula::equiv(a.clone(), Formula::implies(b.clone(), c.clone()))
        );
        assert_eq!(
            p("a -> b <-> c"),
            Formula::implies(a.clone(), Formula::equiv(b.clone(), c.clone()))
        );
        // xor is left-associative.
        assert_eq!(
            p("a xor b xor c"),
            Formula::xor(Formula::xor(a.clone(), b.clone()), c.clone())
        );
        // Binary temporal operators: tighter than &, right-associative, one level.
        assert_eq!(
            p("a U b & c"),
            Formula::and2(Formula::until(a.clone(), b.clone()), c.clone())
        );
        assert_eq!(
            p("a U b U c"),
            Formula::until(a.clone(), Formula::until(b.clone(), c.clone()))
        );
        assert_eq!(
            p("a R b U c"),
            Formula::release(a.clone(), Formula::until(b.clone(), c.clone()))
        );
        // Prefix operators bind tightest.
        assert_eq!(
            p("!a U b"),
            Formula::until(Formula::not(a.clone()), b.clone())
        );
        assert_eq!(
            p("F a U b"),
            Formula::until(Formula::finally(a.clone()), b.clone())
        );
        assert_eq!(
            p("X a & b"),
            Formula::and2(Formula::next(a.clone()), b.clone())
        );
        assert_eq!(
            p("G(a -> F b)"),
            Formula::globally(Formula::implies(a.clone(), Formula::finally(b.clone())))
        );
        assert_eq!(
            p("G a -> F b"),
            Formula::implies(Formula::globally(a.clone()), Formula::finally(b.clone()))
        );
    }

    #[test]
    fn operator_letters_inside_words_lex_like_spot() {
        let (a, b) = (ap("a"), ap("b"));
        assert_eq!(p("GFa"), Formula::globally(Formula::finally(a.clone())));
        assert_eq!(p("XXa"), Formula::next(Formula::next(a.clone())));
        assert_eq!(
            p("FGXa"),
            Formula::finally(Formula::globally(Formula::next(a.clone())))
        );
        assert_eq!(p("X[]a"), Formula::next(Formula::globally(a.clone())));
        assert_eq!(p("Ftrue"), Formula::finally(Formula::tt()));
        assert_eq!(p("F1"), ap("F1"), "F followed by a digit is a proposition");
        assert_eq!(p("X2y"), ap("X2y"));
        assert_eq!(p("aUb"), ap("aUb"), "one word is one proposition");
        assert_eq!(p("a Ub"), Formula::until(a.clone(), b.clone()));
        assert_eq!(
            p("a UFb"),
            Formula::until(a.clone(), Formula::finally(b.clone()))
        );
        assert_eq!(p("Abc"), ap("Abc"));
        assert_eq!(
            p("Ua"),
            ap("Ua"),
            "U can start a proposition where an operand is expected"
        );
        assert_eq!(
            p("wiping_left & _x9"),
            Formula::and2(ap("wiping_left"), ap("_x9"))
        );
    }

    #[test]
    fn anchor_formulas_parse() {
        let f2 = p(
            "G((eraser & left & !stain) -> wl) & G((eraser & right & !stain) -> wr) & ((eraser & stain) -> sp) & (!eraser -> ep) & G((eraser & stain) -> (sp U ws))",
        );
        assert_eq!(f2.children().len(), 5);
        assert_eq!(
            f2.aps(),
            vec![
                "ep", "eraser", "left", "right", "sp", "stain", "wl", "wr", "ws"
            ]
        );
        let f6 = p(
            "G((!a & !b & c) | (!a & b & !c) | (a & !b & !c)) & G(!x -> F c) & G((x & !y) -> X a) & G((x & y) -> F b)",
        );
        assert_eq!(f6.children().len(), 4);
    }

    fn err(s: &str) -> ParseError {
        match parse(s) {
            Ok(f) => panic!("{s:?} should not parse, got {f:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn errors_say_where_and_what() {
        let e = err("a & ");
        assert_eq!(e.span, 4..4);
        assert!(e.expected.contains("proposition"));
        assert_eq!(e.found, "end of input");
        let e = err("G(a -> b");
        assert_eq!(e.span, 8..8);
        assert!(
            e.expected.contains("`)` to close the `(` at byte 1"),
            "{}",
            e.expected
        );
        let e = err("a b");
        assert_eq!(e.span, 2..3);
        assert!(e.found.contains("`b`"));
        let e = err("a)");
        assert_eq!(e.span, 1..2);
        assert!(e.found.contains("without a matching"));
        let e = err("a $ b");
        assert_eq!(e.span, 2..3);
        assert!(e.found.contains('$'));
        let e = err("\"open");
        assert_eq!(e.span, 0..5);
        let e = err("");
        assert_eq!(e.span, 0..0);
        let e = err("a & 12");
        assert_eq!(e.span, 4..6);
        let e = err("a U U b");
        assert_eq!(e.span, 4..5);
        assert!(e.found.contains("`U`"));
        let e = err("\"\"");
        assert!(e.expected.contains("non-empty"));
        let e = err("a & é");
        assert_eq!(e.span, 4..6, "spans are in bytes and whole characters");
        let deep = format!("{}a{}", "(".repeat(400), ")".repeat(400));
        assert!(err(&deep).expected.contains("nesting"));
        let deep = "!".repeat(100_000) + "a";
        assert!(err(&deep).expected.contains("nesting"));
    }

    #[test]
    fn error_display_has_caret_under_the_span() {
        let e = err("G(stir -> ) & hot");
        let shown = e.to_string();
        let lines: Vec<&str> = shown.lines().collect();
        assert_eq!(lines.len(), 3, "{shown}");
        assert!(lines[0].contains("bytes 10..11"), "{shown}");
        assert_eq!(lines[1], "  G(stir -> ) & hot");
        assert_eq!(lines[2], "            ^");
        let e = err("a &\n  b c");
        let shown = e.to_string();
        assert!(shown.contains("\n    b c\n      ^"), "{shown}");
    }

    #[test]
    fn spans_point_at_subformulas() {
        let src = "G(stir -> hot) & F (press)";
        let (f, spans) = parse_spanned(src).unwrap();
        let at = |g: &Formula| &src[spans.get(g).unwrap()];
        assert_eq!(at(&f), src);
        assert_eq!(at(&p("G(stir -> hot)")), "G(stir -> hot)");
        assert_eq!(at(&p("stir -> hot")), "stir -> hot");
        assert_eq!(at(&ap("hot")), "hot");
        assert_eq!(at(&p("F press")), "F (press)");
        assert_eq!(at(&ap("press")), "press");
        assert!(spans.get(&ap("nowhere")).is_none());
        let src = "G(hot -> stir) & G(stir -> hot)";
        let (_, spans) = parse_spanned(src).unwrap();
        assert_eq!(spans.all(&ap("hot")), &[2..5, 27..30]);
        assert_eq!(spans.get_within(&ap("hot"), &(17..31)), Some(27..30));
    }

    #[test]
    fn printer_uses_minimal_parentheses() {
        for (src, shown) in [
            ("G((h) -> (s)) & G(!h -> F(p))", "G(h -> s) & G(!h -> Fp)"),
            ("a U (b U c)", "a U b U c"),
            ("(a U b) U c", "(a U b) U c"),
            ("(a -> b) -> c", "(a -> b) -> c"),
            ("a | (b & c)", "a | b & c"),
            ("(a | b) & c", "(a | b) & c"),
            ("(a xor b) xor c", "a xor b xor c"),
            ("a xor (b xor c)", "a xor (b xor c)"),
            ("G F a", "GFa"),
            ("X !a", "X!a"),
            ("F (a U b)", "F(a U b)"),
            ("F true", "F 1"),
            ("!(a & b)", "!(a & b)"),
            (
                "\"F1 x\" & \"xor\" & \"U\" & \"Fa\"",
                "\"F1 x\" & \"xor\" & \"U\" & \"Fa\"",
            ),
        ] {
            assert_eq!(p(src).to_string(), shown, "{src}");
            assert_eq!(p(shown), p(src));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn printed_formulas_parse_back(seed in any::<u64>(), size in 1usize..30) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let aps = ["a", "b", "F1", "Ua", "hot pan", "x\"y", "_q"];
            let f = random::formula(&mut rng, &aps, size);
            let s = f.to_string();
            let back = parse(&s).map_err(|e| TestCaseError::fail(format!("seed {seed}: {s}\n{e}")))?;
            prop_assert_eq!(back, f, "seed {} printed {}", seed, s);
        }

        #[test]
        fn arbitrary_strings_never_panic(s in "[ -~]{0,40}") {
            let _ = parse(&s);
        }

        #[test]
        fn token_soup_never_panics(toks in proptest::collection::vec(
            proptest::sample::select(vec!["a", "b", "(", ")", "!", "&", "|", "->", "<->", "U", "R", "W", "M",
                "X", "F", "G", "xor", "true", "0", "[]", "<>", "\"q", "\"", " ", "é", "GFa", "=>", "^", "~"]), 0..30)) {
            let s = toks.concat();
            if let Ok(f) = parse(&s) {
                // Whatever parses prints back to the same formula.
                prop_assert_eq!(parse(&f.to_string()).ok(), Some(f));
            }
        }

        #[test]
        fn mutated_valid_formulas_never_panic(seed in any::<u64>(), cut in any::<usize>(), ins in "[ -~é]{0,3}") {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let s = random::formula(&mut rng, &["a", "b", "c"], 12).to_string();
            let mut k = cut % (s.len() + 1);
            while !s.is_char_boundary(k) { k -= 1; }
            let mutated = format!("{}{}{}", &s[..k], ins, &s[(k + 1).min(s.len())..]);
            if let Err(e) = parse(&mutated) {
                prop_assert!(e.span.start <= mutated.len() && e.span.end <= mutated.len());
                let _ = e.to_string();
            }
        }
    }
}
