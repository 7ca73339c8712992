//! Structured findings about a specification: [`SpecDiagnostic`] (severity, stable code,
//! message, file, field, byte span, 1-based line and column, the rendered carets),
//! [`Diagnostics`] (all of one compile, in stage order, and whether the compile stopped at
//! its budget) and [`Where`] (where a formula sits in the text the user wrote, so spans map
//! to file positions).
//!
//! Owns the shape and the location arithmetic of findings only; the CLI prints them, the
//! server returns them, the GUI shows them. Must not run any stage of the pipeline (that is
//! the `compile` module) or know about HTTP.

use std::fmt;
use std::ops::Range;

use rtlplan_budget::Exhausted;
use rtlplan_logic::caret_lines;

use crate::location::{Located, line_col};

/// One finding, located in the text the user wrote.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SpecDiagnostic {
    /// `error`, `warning` or `note`.
    pub severity: &'static str,
    /// Stable machine code: `syntax`, an RTL code (`uncontrollable-in-consequent`, ...),
    /// `translation`, `planner`, `realizability`, `assumption1`; for the scenario around the
    /// formula `scenario` (a file rule), `safety` (a set the motion planner cannot take),
    /// `motion` (a motion that does not load), `rebind`, `robot`; `budget` when the compile
    /// stopped at its limit.
    pub code: String,
    pub message: String,
    /// Where the text came from: a file name, or a request field (`formula`,
    /// `scenario_toml`).
    pub file: String,
    /// The field of a scenario file the finding is about (`formula`, `safety[4]`,
    /// `controllable[1].motion`); `None` for a formula given on its own.
    pub field: Option<String>,
    /// Byte span in that text, when known.
    pub span: Option<Range<usize>>,
    /// 1-based line and column (characters) of the span's start, when known.
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// `severity[code]: message`, plus the source line with carets when the span is known.
    pub rendered: String,
}

/// Everything a compile said, in stage order. `Err(Diagnostics)` holds at least one error.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
#[serde(transparent)]
pub struct Diagnostics {
    pub items: Vec<SpecDiagnostic>,
    /// The compile stopped at its budget (time, memory, cancelled): the caller's limit, not
    /// the specification's fault; the last item (code `budget`) says so.
    #[serde(skip)]
    pub exhausted: Option<Exhausted>,
}

impl Diagnostics {
    pub fn errors(&self) -> impl Iterator<Item = &SpecDiagnostic> {
        self.items.iter().filter(|d| d.severity == "error")
    }

    /// A compile that ran out of its budget.
    pub fn exhausted(x: Exhausted) -> Diagnostics {
        let message = format!("compile stopped: {x}");
        Diagnostics {
            items: vec![SpecDiagnostic {
                severity: "error",
                code: "budget".into(),
                rendered: format!("error[budget]: {message}"),
                message,
                file: String::new(),
                field: None,
                span: None,
                line: None,
                column: None,
            }],
            exhausted: Some(x),
        }
    }

    /// One error about a field of a scenario file, at the position `l` located.
    pub fn located(code: &str, l: &Located) -> Diagnostics {
        let known = l.line > 0;
        Diagnostics {
            items: vec![SpecDiagnostic {
                severity: "error",
                code: code.into(),
                rendered: format!("error[{code}]: {}", l.message),
                message: l.message.clone(),
                file: l.file.clone(),
                field: (!l.field.is_empty()).then(|| l.field.clone()),
                span: None,
                line: known.then_some(l.line),
                column: known.then_some(l.col),
            }],
            exhausted: None,
        }
    }

    /// One error about `file` as a whole (no position).
    pub fn file_error(file: &str, code: &str, message: String) -> Diagnostics {
        Diagnostics {
            items: vec![SpecDiagnostic {
                severity: "error",
                code: code.into(),
                rendered: format!("error[{code}]: {message}"),
                message,
                file: file.into(),
                field: None,
                span: None,
                line: None,
                column: None,
            }],
            exhausted: None,
        }
    }

    pub(crate) fn push(
        &mut self,
        at: Where<'_>,
        severity: &'static str,
        code: &str,
        message: String,
        span: Option<Range<usize>>,
    ) {
        let rendered = match &span {
            Some(s) => format!(
                "{severity}[{code}]: {message}\n{}",
                caret_lines(at.formula, s)
            ),
            None => format!("{severity}[{code}]: {message}"),
        };
        let (line, column, span) = match span {
            Some(s) => {
                let (l, c) = at.line_col(s.start);
                let shifted = s.start + at.offset..s.end + at.offset;
                (Some(l), Some(c), Some(shifted))
            }
            None => (None, None, None),
        };
        self.items.push(SpecDiagnostic {
            severity,
            code: code.into(),
            message,
            file: at.file.into(),
            field: at.field.map(String::from),
            span,
            line,
            column,
            rendered,
        });
    }
}

impl fmt::Display for Diagnostics {
    /// One line per finding: `file:line:column: [field `f`: ]severity[code]: message`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.items.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            if !d.file.is_empty() {
                write!(f, "{}", d.file)?;
                if let (Some(l), Some(c)) = (d.line, d.column) {
                    write!(f, ":{l}:{c}")?;
                }
                if let Some(field) = d.field.as_deref().filter(|f| *f != "formula") {
                    write!(f, ": field `{field}`")?;
                }
                write!(f, ": ")?;
            }
            write!(f, "{}[{}]: {}", d.severity, d.code, d.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// Where a formula sits: its name, its text, and (inside a scenario file) the offset and
/// line/column of its first character, so spans in the formula map to file positions.
#[derive(Clone, Copy)]
pub struct Where<'a> {
    pub file: &'a str,
    /// The formula's field in a scenario file (`formula`); `None` when it is the whole text.
    pub field: Option<&'a str>,
    pub formula: &'a str,
    /// Byte offset of the formula's first character in the file (0: the formula is the text).
    pub offset: usize,
    /// 1-based line and column of that character.
    pub line: usize,
    pub column: usize,
}

impl<'a> Where<'a> {
    /// The formula is the whole text (a command-line argument, a request field).
    pub fn text(file: &'a str, formula: &'a str) -> Where<'a> {
        Where {
            file,
            field: None,
            formula,
            offset: 0,
            line: 1,
            column: 1,
        }
    }

    /// File line/column of byte `off` of the formula.
    fn line_col(&self, off: usize) -> (usize, usize) {
        let (l, c) = line_col(self.formula, off);
        if l == 1 {
            (self.line, self.column + c - 1)
        } else {
            (self.line + l - 1, c)
        }
    }
}
