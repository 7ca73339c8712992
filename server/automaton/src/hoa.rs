//! HOA v1 (Hanoi Omega-Automata format) reader and writer for state-based
//! Büchi automata with explicit edge labels.
//!
//! Owns: the text form `to_hoa` writes (readable by Spot's `autfilt`) and the
//! subset of HOA `parse_hoa` accepts — one initial state, `Acceptance: 1 Inf(0)`
//! (or `0 t`, all states accepting), acceptance marks on states, explicit labels
//! over AP indices with `t f ! & | ( )`. Everything else (aliases, implicit
//! labels, transition-based marks, alternation) is rejected with a positioned
//! error instead of being misread. Must not touch the automaton's semantics:
//! edges to the same destination are merged by disjunction, as
//! [`Automaton::add_edge`] does, and nothing else is simplified.
//!
//! Reference: <https://adl.github.io/hoaf/> (HOA v1).

use std::fmt::{self, Write};

use crate::buchi::{Automaton, StateId};
use crate::label::{Cube, Label, MAX_APS};

/// Most states a HOA input may declare or mention.
pub const MAX_HOA_STATES: u64 = 1 << 20;
/// Most cubes of one label's cover (labels are converted to DNF).
pub const MAX_LABEL_CUBES: usize = 1 << 10;
/// Deepest nesting of `!` and parentheses in a label.
const MAX_LABEL_DEPTH: usize = 200;

/// A HOA input error: where (1-based line and column) and what was expected.
#[derive(Clone, PartialEq, Eq, Debug, thiserror::Error)]
#[error("HOA {line}:{column}: {message}")]
pub struct HoaError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// Write `aut` as HOA v1, state-based Büchi. States keep their indices.
pub fn to_hoa(aut: &Automaton, name: Option<&str>) -> String {
    let mut out = String::new();
    out.push_str("HOA: v1\n");
    if let Some(n) = name {
        let _ = writeln!(out, "name: {}", quote(n));
    }
    let _ = writeln!(out, "States: {}", aut.num_states());
    let _ = writeln!(out, "Start: {}", aut.initial);
    let _ = write!(out, "AP: {}", aut.aps.len());
    for ap in &aut.aps {
        let _ = write!(out, " {}", quote(ap));
    }
    out.push('\n');
    out.push_str("acc-name: Buchi\nAcceptance: 1 Inf(0)\n");
    out.push_str("properties: trans-labels explicit-labels state-acc");
    if aut.is_deterministic() {
        out.push_str(" deterministic");
    }
    out.push_str("\n--BODY--\n");
    for (i, s) in aut.states.iter().enumerate() {
        let _ = write!(out, "State: {i}");
        if s.accepting {
            out.push_str(" {0}");
        }
        out.push('\n');
        for e in &s.edges {
            let _ = writeln!(out, "[{}] {}", HoaLabel(&e.label), e.dst);
        }
    }
    out.push_str("--END--\n");
    out
}

/// A label in HOA syntax: `t`, `f`, or cubes `0&!1 | 2`.
struct HoaLabel<'a>(&'a Label);

impl fmt::Display for HoaLabel<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let cubes = self.0.cubes();
        if cubes.is_empty() {
            return f.write_str("f");
        }
        for (i, c) in cubes.iter().enumerate() {
            if i > 0 {
                f.write_str(" | ")?;
            }
            if c.support() == 0 {
                f.write_str("t")?;
                continue;
            }
            let mut first = true;
            for ap in 0..MAX_APS {
                let bit = 1u64 << ap;
                if c.support() & bit == 0 {
                    continue;
                }
                if !first {
                    f.write_str("&")?;
                }
                first = false;
                if c.neg & bit != 0 {
                    f.write_str("!")?;
                }
                write!(f, "{ap}")?;
            }
        }
        Ok(())
    }
}

fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for ch in s.chars() {
        if ch == '"' || ch == '\\' {
            q.push('\\');
        }
        q.push(ch);
    }
    q.push('"');
    q
}

/// Read a state-based Büchi automaton with explicit labels from HOA v1 text.
pub fn parse_hoa(text: &str) -> Result<Automaton, HoaError> {
    let tokens = lex(text)?;
    Parser {
        toks: &tokens,
        pos: 0,
        end: end_position(text),
        depth: 0,
    }
    .automaton()
}

#[derive(Clone, PartialEq, Debug)]
enum Tok {
    /// `name:` — a header name or `State:`.
    Header(String),
    Ident(String),
    Int(u64),
    Str(String),
    Punct(char),
    Body,
    End,
}

impl fmt::Display for Tok {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Tok::Header(h) => write!(f, "`{h}:`"),
            Tok::Ident(i) => write!(f, "`{i}`"),
            Tok::Int(n) => write!(f, "`{n}`"),
            Tok::Str(s) => write!(f, "string {}", quote(s)),
            Tok::Punct(c) => write!(f, "`{c}`"),
            Tok::Body => f.write_str("`--BODY--`"),
            Tok::End => f.write_str("`--END--`"),
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Pos {
    line: usize,
    column: usize,
}

fn err(p: Pos, message: impl Into<String>) -> HoaError {
    HoaError {
        line: p.line,
        column: p.column,
        message: message.into(),
    }
}

fn end_position(text: &str) -> Pos {
    let line = text.lines().count().max(1);
    let column = text.lines().last().map_or(0, |l| l.chars().count()) + 1;
    Pos { line, column }
}

fn lex(text: &str) -> Result<Vec<(Tok, Pos)>, HoaError> {
    let chars: Vec<char> = text.chars().collect();
    let mut toks = Vec::new();
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
    // Advance over `n` characters keeping line/column.
    let step = |i: &mut usize, line: &mut usize, col: &mut usize, n: usize| {
        for _ in 0..n {
            if chars[*i] == '\n' {
                *line += 1;
                *col = 1;
            } else {
                *col += 1;
            }
            *i += 1;
        }
    };
    while i < chars.len() {
        let c = chars[i];
        let here = Pos { line, column: col };
        if c.is_whitespace() {
            step(&mut i, &mut line, &mut col, 1);
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            // Comments nest in HOA.
            let mut depth = 0usize;
            loop {
                if i >= chars.len() {
                    return Err(err(here, "unterminated comment: expected `*/`"));
                }
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    depth += 1;
                    step(&mut i, &mut line, &mut col, 2);
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    step(&mut i, &mut line, &mut col, 2);
                    if depth == 0 {
                        break;
                    }
                } else {
                    step(&mut i, &mut line, &mut col, 1);
                }
            }
        } else if c == '"' {
            let mut s = String::new();
            step(&mut i, &mut line, &mut col, 1);
            loop {
                match chars.get(i) {
                    None => return Err(err(here, "unterminated string: expected `\"`")),
                    Some('"') => {
                        step(&mut i, &mut line, &mut col, 1);
                        break;
                    }
                    Some('\\') if i + 1 < chars.len() => {
                        s.push(chars[i + 1]);
                        step(&mut i, &mut line, &mut col, 2);
                    }
                    Some(&ch) => {
                        s.push(ch);
                        step(&mut i, &mut line, &mut col, 1);
                    }
                }
            }
            toks.push((Tok::Str(s), here));
        } else if c == '-' {
            let rest: String = chars[i..chars.len().min(i + 8)].iter().collect();
            if rest == "--BODY--" {
                toks.push((Tok::Body, here));
                step(&mut i, &mut line, &mut col, 8);
            } else if rest.starts_with("--END--") {
                toks.push((Tok::End, here));
                step(&mut i, &mut line, &mut col, 7);
            } else {
                return Err(err(
                    here,
                    "unexpected `-`: expected `--BODY--` or `--END--`",
                ));
            }
        } else if c.is_ascii_digit() {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                step(&mut i, &mut line, &mut col, 1);
            }
            let digits: String = chars[start..i].iter().collect();
            let n = digits
                .parse::<u64>()
                .map_err(|_| err(here, format!("integer `{digits}` is too large")))?;
            toks.push((Tok::Int(n), here));
        } else if c.is_ascii_alphabetic() || c == '_' || c == '@' {
            let start = i;
            while i < chars.len()
                && (chars[i].is_ascii_alphanumeric() || matches!(chars[i], '_' | '-' | '@'))
            {
                step(&mut i, &mut line, &mut col, 1);
            }
            let word: String = chars[start..i].iter().collect();
            if chars.get(i) == Some(&':') {
                step(&mut i, &mut line, &mut col, 1);
                toks.push((Tok::Header(word), here));
            } else {
                toks.push((Tok::Ident(word), here));
            }
        } else if "[]{}()!&|".contains(c) {
            toks.push((Tok::Punct(c), here));
            step(&mut i, &mut line, &mut col, 1);
        } else {
            return Err(err(here, format!("unexpected character `{c}`")));
        }
    }
    Ok(toks)
}

/// A label expression before conversion to a cube cover.
enum Expr {
    Const(bool),
    Ap(usize),
    Not(Box<Expr>),
    And(Box<Expr>, Box<Expr>),
    Or(Box<Expr>, Box<Expr>),
}

impl Expr {
    /// Cube cover of the expression (negated when `neg`), via negation normal
    /// form; `None` when a cover would exceed [`MAX_LABEL_CUBES`].
    fn to_label(&self, neg: bool) -> Option<Label> {
        let l = match (self, neg) {
            (Expr::Const(b), _) => {
                if *b != neg {
                    Label::tt()
                } else {
                    Label::ff()
                }
            }
            (Expr::Ap(i), _) => Label::from_cubes([Cube::literal(*i, !neg)]),
            (Expr::Not(e), _) => e.to_label(!neg)?,
            (Expr::And(a, b), false) | (Expr::Or(a, b), true) => {
                let (x, y) = (a.to_label(neg)?, b.to_label(neg)?);
                if x.cubes().len().saturating_mul(y.cubes().len()) > MAX_LABEL_CUBES {
                    return None;
                }
                x.and(&y)
            }
            (Expr::Or(a, b), false) | (Expr::And(a, b), true) => {
                a.to_label(neg)?.or(&b.to_label(neg)?)
            }
        };
        (l.cubes().len() <= MAX_LABEL_CUBES).then_some(l)
    }
}

/// A parsed `State:` block: id, accepting, edges (label, destination, where).
type BodyState = (u64, bool, Vec<(Label, u64, Pos)>);

struct Parser<'a> {
    toks: &'a [(Tok, Pos)],
    pos: usize,
    end: Pos,
    /// Current nesting of `!` / `(` in a label.
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }

    fn here(&self) -> Pos {
        self.toks.get(self.pos).map_or(self.end, |t| t.1)
    }

    fn found(&self) -> String {
        match self.peek() {
            Some(t) => t.to_string(),
            None => "end of input".to_string(),
        }
    }

    fn expected(&self, what: &str) -> HoaError {
        err(
            self.here(),
            format!("expected {what}, found {}", self.found()),
        )
    }

    fn bump(&mut self) -> Option<(Tok, Pos)> {
        let t = self.toks.get(self.pos).cloned();
        self.pos += 1;
        t
    }

    fn int(&mut self, what: &str) -> Result<(u64, Pos), HoaError> {
        match self.peek() {
            Some(Tok::Int(n)) => {
                let n = *n;
                let p = self.here();
                self.pos += 1;
                Ok((n, p))
            }
            _ => Err(self.expected(what)),
        }
    }

    fn punct(&mut self, c: char) -> Result<(), HoaError> {
        if self.peek() == Some(&Tok::Punct(c)) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.expected(&format!("`{c}`")))
        }
    }

    /// Skip the values of a header item up to the next header or `--BODY--`.
    fn skip_values(&mut self) {
        while let Some(t) = self.peek() {
            if matches!(t, Tok::Header(_) | Tok::Body) {
                break;
            }
            self.pos += 1;
        }
    }

    fn automaton(mut self) -> Result<Automaton, HoaError> {
        match self.bump() {
            Some((Tok::Header(h), _)) if h == "HOA" => {}
            _ => {
                self.pos = 0;
                return Err(self.expected("`HOA: v1` at the start"));
            }
        }
        match self.bump() {
            Some((Tok::Ident(v), _)) if v == "v1" => {}
            Some((t, p)) => return Err(err(p, format!("expected version `v1`, found {t}"))),
            None => return Err(err(self.end, "expected version `v1`, found end of input")),
        }
        let mut states: Option<(u64, Pos)> = None;
        let mut start: Option<(u64, Pos)> = None;
        let mut aps: Option<Vec<String>> = None;
        let mut acceptance_all = false;
        let mut saw_acceptance = false;
        loop {
            let (tok, p) = match self.bump() {
                Some(t) => t,
                None => return Err(err(self.end, "expected a header item or `--BODY--`")),
            };
            let name = match tok {
                Tok::Body => break,
                Tok::Header(h) => h,
                t => {
                    return Err(err(
                        p,
                        format!("expected a header item or `--BODY--`, found {t}"),
                    ));
                }
            };
            match name.as_str() {
                "States" => {
                    if states.is_some() {
                        return Err(err(p, "`States:` given twice"));
                    }
                    states = Some(self.int("the number of states after `States:`")?);
                }
                "Start" => {
                    if start.is_some() {
                        return Err(err(
                            p,
                            "a second `Start:`: several initial states are not supported",
                        ));
                    }
                    start = Some(self.int("a state number after `Start:`")?);
                    if self.peek() == Some(&Tok::Punct('&')) {
                        return Err(err(
                            self.here(),
                            "alternating automata (conjunctive `Start:`) are not supported",
                        ));
                    }
                }
                "AP" => {
                    if aps.is_some() {
                        return Err(err(p, "`AP:` given twice"));
                    }
                    let (n, np) = self.int("the number of atomic propositions after `AP:`")?;
                    if n as usize > MAX_APS {
                        return Err(err(np, format!("{n} APs: at most {MAX_APS} are supported")));
                    }
                    let mut names = Vec::with_capacity(n as usize);
                    for k in 0..n {
                        match self.peek() {
                            Some(Tok::Str(s)) => {
                                if names.contains(s) {
                                    return Err(err(
                                        self.here(),
                                        format!("AP {s:?} declared twice"),
                                    ));
                                }
                                names.push(s.clone());
                                self.pos += 1;
                            }
                            _ => {
                                return Err(self.expected(&format!(
                                    "AP name {} of {n} (a double-quoted string)",
                                    k + 1
                                )));
                            }
                        }
                    }
                    if matches!(self.peek(), Some(Tok::Str(_))) {
                        return Err(err(
                            self.here(),
                            format!("more AP names than the {n} declared"),
                        ));
                    }
                    aps = Some(names);
                }
                "acc-name" => {
                    let ap = self.here();
                    match self.bump() {
                        Some((Tok::Ident(a), _)) if a == "Buchi" || a == "all" => {
                            self.skip_values();
                        }
                        Some((t, _)) => {
                            return Err(err(
                                ap,
                                format!(
                                    "expected `acc-name: Buchi` (state-based Büchi), found {t}"
                                ),
                            ));
                        }
                        None => return Err(err(ap, "expected an acceptance name")),
                    }
                }
                "Acceptance" => {
                    saw_acceptance = true;
                    let (n, np) = self.int("the number of acceptance sets after `Acceptance:`")?;
                    match n {
                        0 => {
                            match self.bump() {
                                Some((Tok::Ident(t), _)) if t == "t" => {}
                                _ => {
                                    return Err(err(
                                        np,
                                        "expected `Acceptance: 0 t` or `1 Inf(0)`",
                                    ));
                                }
                            }
                            acceptance_all = true;
                        }
                        1 => {
                            let cp = self.here();
                            let ok = matches!(self.bump(), Some((Tok::Ident(ref i), _)) if i == "Inf")
                                && self.punct('(').is_ok()
                                && matches!(self.bump(), Some((Tok::Int(0), _)))
                                && self.punct(')').is_ok();
                            if !ok || !matches!(self.peek(), Some(Tok::Header(_) | Tok::Body)) {
                                return Err(err(
                                    cp,
                                    "expected `Inf(0)`: only Büchi acceptance is supported",
                                ));
                            }
                        }
                        _ => {
                            return Err(err(
                                np,
                                format!(
                                    "{n} acceptance sets: only Büchi (`1 Inf(0)`) is supported"
                                ),
                            ));
                        }
                    }
                }
                "properties" => {
                    while let Some(Tok::Ident(prop)) = self.peek() {
                        if matches!(
                            prop.as_str(),
                            "implicit-labels" | "state-labels" | "trans-acc"
                        ) {
                            return Err(err(
                                self.here(),
                                format!(
                                    "property `{prop}` is not supported (explicit edge labels, state-based acceptance only)"
                                ),
                            ));
                        }
                        self.pos += 1;
                    }
                }
                "Alias" => {
                    return Err(err(
                        p,
                        "`Alias:` is not supported: write labels over AP indices",
                    ));
                }
                other => {
                    // HOA: unknown headers starting with a lower-case letter may be ignored.
                    if other.starts_with(|c: char| c.is_ascii_uppercase()) {
                        return Err(err(p, format!("unsupported header `{other}:`")));
                    }
                    self.skip_values();
                }
            }
        }
        let aps = aps.unwrap_or_default();
        if !saw_acceptance {
            return Err(err(
                self.here(),
                "missing `Acceptance:` header (expected `1 Inf(0)`)",
            ));
        }
        let (start, start_pos) =
            start.ok_or_else(|| err(self.here(), "missing `Start:` header"))?;
        if start >= MAX_HOA_STATES {
            return Err(err(
                start_pos,
                format!("initial state {start} too large (at most {MAX_HOA_STATES} states)"),
            ));
        }
        let declared = states.map(|s| s.0);
        if let Some(n) = declared {
            if n == 0 {
                return Err(err(
                    states.unwrap().1,
                    "an automaton needs at least one state",
                ));
            }
            if start >= n {
                return Err(err(
                    start_pos,
                    format!("initial state {start} out of range 0..{n}"),
                ));
            }
        }
        if let Some((n, np)) = states
            && n > MAX_HOA_STATES
        {
            return Err(err(
                np,
                format!("too many states (at most {MAX_HOA_STATES})"),
            ));
        }

        // Body: `State: n ["name"] [{0}]` followed by `[label] dst` edges.
        let mut body: Vec<BodyState> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        loop {
            match self.peek() {
                Some(Tok::End) => {
                    self.pos += 1;
                    break;
                }
                Some(Tok::Header(h)) if h == "State" => {
                    self.pos += 1;
                }
                _ => return Err(self.expected("`State:` or `--END--`")),
            }
            if self.peek() == Some(&Tok::Punct('[')) {
                return Err(err(
                    self.here(),
                    "state labels are not supported: label the edges",
                ));
            }
            let (id, idp) = self.int("a state number after `State:`")?;
            if declared.is_some_and(|n| id >= n) {
                return Err(err(
                    idp,
                    format!("state {id} out of range 0..{}", declared.unwrap()),
                ));
            }
            if id >= MAX_HOA_STATES {
                return Err(err(
                    idp,
                    format!("state number too large (at most {MAX_HOA_STATES} states)"),
                ));
            }
            if !seen.insert(id) {
                return Err(err(idp, format!("state {id} defined twice")));
            }
            if matches!(self.peek(), Some(Tok::Str(_))) {
                self.pos += 1;
            }
            let mut accepting = acceptance_all;
            if self.peek() == Some(&Tok::Punct('{')) {
                self.pos += 1;
                while let Some(Tok::Int(k)) = self.peek() {
                    if *k != 0 {
                        return Err(err(
                            self.here(),
                            format!("acceptance set {k} does not exist (only 0)"),
                        ));
                    }
                    accepting = true;
                    self.pos += 1;
                }
                self.punct('}')?;
            }
            let mut edges = Vec::new();
            while self.peek() == Some(&Tok::Punct('[')) {
                self.pos += 1;
                let lp = self.here();
                let e = self.label_or(aps.len())?;
                self.punct(']')?;
                let (dst, dp) = self.int("a destination state number after the label")?;
                if self.peek() == Some(&Tok::Punct('&')) {
                    return Err(err(
                        self.here(),
                        "alternating edges (`&` between destinations) are not supported",
                    ));
                }
                if self.peek() == Some(&Tok::Punct('{')) {
                    return Err(err(
                        self.here(),
                        "transition-based acceptance marks are not supported (state-based only)",
                    ));
                }
                if dst >= MAX_HOA_STATES {
                    return Err(err(
                        dp,
                        format!("state number too large (at most {MAX_HOA_STATES} states)"),
                    ));
                }
                let label = e.to_label(false).ok_or_else(|| {
                    err(
                        lp,
                        format!("label too complex: its cover exceeds {MAX_LABEL_CUBES} cubes"),
                    )
                })?;
                edges.push((label, dst, dp));
            }
            if matches!(self.peek(), Some(Tok::Int(_))) {
                return Err(err(
                    self.here(),
                    "implicit labels are not supported: expected `[label]`",
                ));
            }
            body.push((id, accepting, edges));
        }
        if self.pos < self.toks.len() {
            return Err(self.expected("end of input after `--END--`"));
        }
        let n = match declared {
            Some(n) => n as usize,
            None => {
                let max_id = body.iter().map(|b| b.0).max().unwrap_or(0);
                let max_dst = body
                    .iter()
                    .flat_map(|b| b.2.iter().map(|e| e.1))
                    .max()
                    .unwrap_or(0);
                (max_id.max(max_dst).max(start) + 1) as usize
            }
        };
        let mut aut = Automaton::new(aps, n);
        aut.initial = start as StateId;
        for (id, accepting, edges) in body {
            aut.states[id as usize].accepting = accepting;
            for (label, dst, dp) in edges {
                if dst as usize >= n {
                    return Err(err(
                        dp,
                        format!("destination state {dst} out of range 0..{n}"),
                    ));
                }
                aut.add_edge(id as StateId, dst as StateId, label);
            }
        }
        Ok(aut)
    }

    fn label_or(&mut self, naps: usize) -> Result<Expr, HoaError> {
        let mut e = self.label_and(naps)?;
        while self.peek() == Some(&Tok::Punct('|')) {
            self.pos += 1;
            e = Expr::Or(Box::new(e), Box::new(self.label_and(naps)?));
        }
        Ok(e)
    }

    fn label_and(&mut self, naps: usize) -> Result<Expr, HoaError> {
        let mut e = self.label_atom(naps)?;
        while self.peek() == Some(&Tok::Punct('&')) {
            self.pos += 1;
            e = Expr::And(Box::new(e), Box::new(self.label_atom(naps)?));
        }
        Ok(e)
    }

    fn label_atom(&mut self, naps: usize) -> Result<Expr, HoaError> {
        let p = self.here();
        if self.depth >= MAX_LABEL_DEPTH {
            return Err(err(
                p,
                format!("label nested deeper than {MAX_LABEL_DEPTH}"),
            ));
        }
        match self.bump() {
            Some((Tok::Punct('!'), _)) => {
                self.depth += 1;
                let e = self.label_atom(naps);
                self.depth -= 1;
                Ok(Expr::Not(Box::new(e?)))
            }
            Some((Tok::Punct('('), _)) => {
                self.depth += 1;
                let e = self.label_or(naps);
                self.depth -= 1;
                let e = e?;
                self.punct(')')?;
                Ok(e)
            }
            Some((Tok::Ident(t), _)) if t == "t" => Ok(Expr::Const(true)),
            Some((Tok::Ident(f), _)) if f == "f" => Ok(Expr::Const(false)),
            Some((Tok::Int(i), _)) => {
                if (i as usize) < naps {
                    Ok(Expr::Ap(i as usize))
                } else {
                    Err(err(
                        p,
                        format!("AP index {i} out of range: {naps} APs declared"),
                    ))
                }
            }
            Some((Tok::Ident(a), _)) if a.starts_with('@') => {
                Err(err(p, format!("alias `{a}` is not supported")))
            }
            _ => {
                self.pos -= 1;
                Err(self.expected("an AP index, `t`, `f`, `!` or `(` in the label"))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_expressions_become_cube_covers() {
        let text = "HOA: v1\nStates: 2\nStart: 0\nAP: 3 \"a\" \"b\" \"c\"\nacc-name: Buchi\n\
                    Acceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[!(0 | 1) & t] 1\n[0 & (1 | !2)] 1\n\
                    [f] 0\nState: 1\n[t] 1\n--END--\n";
        let a = parse_hoa(text).unwrap();
        assert_eq!(a.num_edges(), 2);
        assert!(a.states[0].accepting && !a.states[1].accepting);
        let l = &a.states[0].edges[0].label;
        for v in 0..8u64 {
            let (x, y, z) = (v & 1 != 0, v & 2 != 0, v & 4 != 0);
            let want = (!(x || y)) || (x && (y || !z));
            assert_eq!(l.eval(v), want, "valuation {v:03b}");
        }
        assert!(a.states[1].edges[0].label.is_true());
    }

    fn error_at(text: &str) -> (usize, usize, String) {
        let e = parse_hoa(text).unwrap_err();
        (e.line, e.column, e.message)
    }

    #[test]
    fn errors_say_where_and_what() {
        let head = "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\n";
        let (l, c, m) = error_at(&format!("{head}State: 0\n[0 & ] 0\n--END--\n"));
        assert_eq!((l, c), (8, 6));
        assert!(m.contains("expected an AP index"), "{m}");
        let (l, c, m) = error_at(&format!("{head}State: 0\n[3] 0\n--END--\n"));
        assert_eq!((l, c), (8, 2));
        assert!(m.contains("out of range"), "{m}");
        let (l, _, m) = error_at(&format!("{head}State: 0\n[0] 5\n--END--\n"));
        assert_eq!(l, 8);
        assert!(m.contains("destination state 5"), "{m}");
        let (_, _, m) = error_at(&format!("{head}State: 0\n[0] 0\n"));
        assert!(m.contains("`--END--`"), "{m}");
        let (l, _, m) = error_at(
            "HOA: v1\nStates: 1\nStart: 0\nAP: 0\nAcceptance: 2 Inf(0)&Inf(1)\n--BODY--\n--END--\n",
        );
        assert_eq!(l, 5);
        assert!(m.contains("Büchi"), "{m}");
        let (_, _, m) = error_at(
            "HOA: v1\nStates: 1\nStart: 0\nAP: 0\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[t] 0 {0}\n--END--\n",
        );
        assert!(m.contains("transition-based"), "{m}");
        let (_, _, m) = error_at("hello");
        assert!(m.contains("HOA: v1"), "{m}");
        let (l, c, m) = error_at("HOA: v1 /* open");
        assert_eq!((l, c), (1, 9));
        assert!(m.contains("comment"), "{m}");
        assert!(parse_hoa("").is_err());
        assert!(
            parse_hoa("HOA: v1\nStates: 0\nStart: 0\nAcceptance: 1 Inf(0)\n--BODY--\n--END--")
                .is_err()
        );
    }

    #[test]
    fn comments_nest_and_parallel_edges_merge() {
        let text = "HOA: v1 /* a /* nested */ comment */\nStates: 1\nStart: 0\nAP: 1 \"a\"\n\
                    tool: \"x\" \"1\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 \"s\" {0}\n[0] 0\n[!0] 0\n--END--\n";
        let a = parse_hoa(text).unwrap();
        assert_eq!(a.num_edges(), 1);
        assert!(a.states[0].edges[0].label.eval(0) && a.states[0].edges[0].label.eval(1));
    }
}
