//! Printing formulas in Spot's syntax with the fewest parentheses that make
//! [`crate::parse`] read the same formula back.
//!
//! Owns: `Display for Formula`. The precedence table is the parser's
//! (see [`crate::parse`]): `-> <->` < `|` < `xor` < `&` < `U R W M` < prefix.
//! Prefix operators are written without a space (`GFa`, `!a`, `X!b`), except
//! before an operand starting with a digit (`F 1`: `F1` would be a
//! proposition). Propositions that would not lex back as the same bare word
//! are double-quoted.

use std::fmt;

use crate::formula::{Formula, Kind};

/// Binding strength of the top operator (atoms 7).
fn prec(f: &Formula) -> u8 {
    match f.kind() {
        Kind::Implies(..) | Kind::Equiv(..) => 1,
        Kind::Or(_) => 2,
        Kind::Xor(..) => 3,
        Kind::And(_) => 4,
        Kind::Until(..) | Kind::Release(..) | Kind::WeakUntil(..) | Kind::StrongRelease(..) => 5,
        Kind::Not(_) | Kind::Next(_) | Kind::Finally(_) | Kind::Globally(_) => 6,
        Kind::True | Kind::False | Kind::Ap(_) => 7,
    }
}

/// Whether `name` lexes back, where an operand is expected, as exactly the
/// proposition `name`.
pub fn is_bare_ap(name: &str) -> bool {
    let b = name.as_bytes();
    let Some(&c) = b.first() else { return false };
    if !(c.is_ascii_alphabetic() || c == b'_')
        || !b.iter().all(|x| x.is_ascii_alphanumeric() || *x == b'_')
    {
        return false;
    }
    if name == "xor" || name.eq_ignore_ascii_case("true") || name.eq_ignore_ascii_case("false") {
        return false;
    }
    let second_digit = b.get(1).is_some_and(u8::is_ascii_digit);
    match c {
        b'F' | b'G' | b'X' => second_digit,
        b'U' | b'R' | b'V' | b'W' | b'M' => b.len() > 1,
        _ => true,
    }
}

fn write_ap(out: &mut fmt::Formatter<'_>, name: &str) -> fmt::Result {
    if is_bare_ap(name) {
        return out.write_str(name);
    }
    out.write_str("\"")?;
    for ch in name.chars() {
        if ch == '"' || ch == '\\' {
            out.write_str("\\")?;
        }
        write!(out, "{ch}")?;
    }
    out.write_str("\"")
}

fn write_child(out: &mut fmt::Formatter<'_>, f: &Formula, parens: bool) -> fmt::Result {
    if parens {
        write!(out, "({f})")
    } else {
        write!(out, "{f}")
    }
}

fn write_binary(
    out: &mut fmt::Formatter<'_>,
    op: &str,
    a: &Formula,
    b: &Formula,
    p: u8,
    right_assoc: bool,
) -> fmt::Result {
    write_child(out, a, prec(a) < p || (prec(a) == p && right_assoc))?;
    write!(out, " {op} ")?;
    write_child(out, b, prec(b) < p || (prec(b) == p && !right_assoc))
}

fn write_unary(out: &mut fmt::Formatter<'_>, op: &str, a: &Formula) -> fmt::Result {
    out.write_str(op)?;
    if prec(a) < 6 {
        return write!(out, "({a})");
    }
    if matches!(a.kind(), Kind::True | Kind::False) && op != "!" {
        out.write_str(" ")?;
    }
    write!(out, "{a}")
}

impl fmt::Display for Formula {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind() {
            Kind::True => out.write_str("1"),
            Kind::False => out.write_str("0"),
            Kind::Ap(n) => write_ap(out, n),
            Kind::Not(a) => write_unary(out, "!", a),
            Kind::Next(a) => write_unary(out, "X", a),
            Kind::Finally(a) => write_unary(out, "F", a),
            Kind::Globally(a) => write_unary(out, "G", a),
            Kind::And(v) | Kind::Or(v) => {
                let (op, p) = if matches!(self.kind(), Kind::And(_)) {
                    ("&", 4)
                } else {
                    ("|", 2)
                };
                for (i, c) in v.iter().enumerate() {
                    if i > 0 {
                        write!(out, " {op} ")?;
                    }
                    write_child(out, c, prec(c) <= p)?;
                }
                Ok(())
            }
            Kind::Xor(a, b) => write_binary(out, "xor", a, b, 3, false),
            Kind::Implies(a, b) => write_binary(out, "->", a, b, 1, true),
            Kind::Equiv(a, b) => write_binary(out, "<->", a, b, 1, true),
            Kind::Until(a, b) => write_binary(out, "U", a, b, 5, true),
            Kind::Release(a, b) => write_binary(out, "R", a, b, 5, true),
            Kind::WeakUntil(a, b) => write_binary(out, "W", a, b, 5, true),
            Kind::StrongRelease(a, b) => write_binary(out, "M", a, b, 5, true),
        }
    }
}

/// `text` cut to at most `max_chars` characters for display, with how much was
/// left out (`… (+1 234 chars)`), or `text` itself when it fits. Cuts on a
/// character boundary, preferring the last space before the limit.
pub fn shorten(text: &str, max_chars: usize) -> std::borrow::Cow<'_, str> {
    let total = text.chars().count();
    if total <= max_chars {
        return std::borrow::Cow::Borrowed(text);
    }
    let keep = max_chars.saturating_sub(24).max(8).min(total);
    let end = text.char_indices().nth(keep).map_or(text.len(), |(i, _)| i);
    let head = &text[..end];
    let head = match head.rfind(' ') {
        Some(i) if i > end / 2 => &head[..i],
        _ => head,
    };
    let left = total - head.chars().count();
    std::borrow::Cow::Owned(format!("{head} … (+{left} chars)"))
}

#[cfg(test)]
mod shorten_tests {
    use super::shorten;

    #[test]
    fn short_text_is_kept_and_long_text_is_cut_within_the_limit() {
        assert_eq!(shorten("G(a -> F b)", 80), "G(a -> F b)");
        let long = (0..200)
            .map(|i| format!("p{i}"))
            .collect::<Vec<_>>()
            .join(" xor ");
        let s = shorten(&long, 120);
        assert!(s.chars().count() <= 120, "{s}");
        assert!(s.starts_with("p0 xor p1 xor"), "{s}");
        let left: usize = s
            .rsplit("(+")
            .next()
            .unwrap()
            .trim_end_matches(" chars)")
            .parse()
            .unwrap();
        let head = s.split(" … ").next().unwrap();
        assert_eq!(head.chars().count() + left, long.chars().count(), "{s}");
        // Multi-byte characters are not split.
        let greek = "σ".repeat(100);
        assert!(shorten(&greek, 50).starts_with("σσσ"));
    }
}
