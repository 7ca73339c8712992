//! Graphviz DOT output in the style Spot's `print_dot` draws.
//!
//! Owns: the drawing conventions — left-to-right layout, circles numbered as the
//! states are, accepting states double-circled, the initial state marked by an
//! arrow from an invisible node, edge labels over AP names (`a & !b | c`), and an
//! optional highlight of states and edges (the web GUI marks the current state
//! and the planned lasso with it). Must not touch the automaton: output only.

use std::fmt::Write;

use crate::buchi::{Automaton, StateId};

/// What to emphasise in the drawing. The default highlights nothing.
#[derive(Clone, Debug, Default)]
pub struct DotOptions<'a> {
    /// Graph title, drawn on top.
    pub name: Option<&'a str>,
    /// States drawn filled and bold (e.g. the current state).
    pub highlight_states: &'a [StateId],
    /// Edges `(src, dst)` drawn bold and coloured (e.g. the planned path).
    pub highlight_edges: &'a [(StateId, StateId)],
}

impl<'a> DotOptions<'a> {
    /// Highlight a path of states: the states themselves and each consecutive edge.
    pub fn path(states: &'a [StateId]) -> DotOptions<'a> {
        DotOptions {
            highlight_states: states,
            ..DotOptions::default()
        }
    }
}

const HIGHLIGHT: &str = "#1f78b4";

/// DOT text of `aut`, nothing highlighted.
pub fn to_dot(aut: &Automaton) -> String {
    to_dot_with(aut, &DotOptions::default())
}

/// DOT text of `aut` with the highlights of `opts`. When only states are
/// highlighted, the edges between consecutive highlighted states are too, so
/// `DotOptions::path(&[3, 7, 9, 7])` draws a path.
pub fn to_dot_with(aut: &Automaton, opts: &DotOptions<'_>) -> String {
    let mut out = String::new();
    out.push_str("digraph \"\" {\n  rankdir=LR\n");
    if let Some(n) = opts.name {
        let _ = writeln!(out, "  label=\"{}\"\n  labelloc=\"t\"", escape(n));
    }
    out.push_str("  node [shape=\"circle\"]\n");
    out.push_str("  I [label=\"\", style=invis, width=0]\n");
    let _ = writeln!(out, "  I -> {}", aut.initial);
    let path_edges: Vec<(StateId, StateId)> = if opts.highlight_edges.is_empty() {
        opts.highlight_states
            .windows(2)
            .map(|w| (w[0], w[1]))
            .collect()
    } else {
        opts.highlight_edges.to_vec()
    };
    for (i, s) in aut.states.iter().enumerate() {
        let mut attrs = format!("label=\"{i}\"");
        if s.accepting {
            attrs.push_str(", peripheries=2");
        }
        if opts.highlight_states.contains(&(i as StateId)) {
            let _ = write!(
                attrs,
                ", style=\"filled,bold\", fillcolor=\"#a6cee3\", color=\"{HIGHLIGHT}\""
            );
        }
        let _ = writeln!(out, "  {i} [{attrs}]");
    }
    for (i, s) in aut.states.iter().enumerate() {
        for e in &s.edges {
            let label = escape(&e.label.display(&aut.aps).to_string());
            let hl = if path_edges.contains(&(i as StateId, e.dst)) {
                format!(", color=\"{HIGHLIGHT}\", fontcolor=\"{HIGHLIGHT}\", penwidth=2.5")
            } else {
                String::new()
            };
            let _ = writeln!(out, "  {i} -> {} [label=\"{label}\"{hl}]", e.dst);
        }
    }
    out.push_str("}\n");
    out
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::{Cube, Label};

    fn two_states() -> Automaton {
        let mut a = Automaton::new(vec!["a".into(), "b\"q".into()], 2);
        a.states[1].accepting = true;
        let a0 = Cube::literal(0, true);
        let nb = Cube::literal(1, false);
        a.add_edge(0, 1, Label::from_cubes([a0.and(nb).unwrap()]));
        a.add_edge(1, 1, Label::tt());
        a.add_edge(
            1,
            0,
            Label::from_cubes([Cube::literal(0, false), Cube::literal(1, true)]),
        );
        a
    }

    #[test]
    fn spot_style_drawing() {
        let d = to_dot(&two_states());
        assert!(d.starts_with("digraph"));
        assert!(d.trim_end().ends_with('}'));
        assert!(d.contains("I [label=\"\", style=invis, width=0]"));
        assert!(d.contains("I -> 0\n"));
        assert!(d.contains("  1 [label=\"1\", peripheries=2]"));
        assert!(d.contains("  0 [label=\"0\"]"));
        assert!(d.contains("0 -> 1 [label=\"a & !b\\\"q\"]"), "{d}");
        assert!(d.contains("1 -> 1 [label=\"true\"]"));
        assert!(d.contains("1 -> 0 [label=\"!a | b\\\"q\"]"), "{d}");
        assert_eq!(d.matches("->").count(), 4);
        assert!(!d.contains("filled"));
    }

    #[test]
    fn highlighted_path() {
        let a = two_states();
        let d = to_dot_with(&a, &DotOptions::path(&[0, 1, 1]));
        assert_eq!(d.matches("filled,bold").count(), 2);
        assert_eq!(d.matches("penwidth").count(), 2, "{d}");
        assert!(d.contains("0 -> 1 [label=\"a & !b\\\"q\", color"));
        assert!(d.contains("1 -> 0 [label=\"!a | b\\\"q\"]\n"));
    }
}
