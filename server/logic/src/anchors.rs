//! The reference formulas the translation is measured on, as Spot-syntax text:
//! ANCHORS.md F1..F6 (with Spot 2.12.1 `ltl2tgba -B` state counts) and the
//! formulas reconstructed from the authors' automata (AUTHORS-IMPLEMENTATION.md
//! §4.1; their Spot automata have 45, 64 and 43 states).
//!
//! Owns: formula text only, shared by tests, benchmarks and examples.

/// `G(one of names holds, the others do not)`.
pub fn exactly_one(names: &[&str]) -> String {
    let cubes: Vec<String> = (0..names.len())
        .map(|i| {
            let lits: Vec<String> = names
                .iter()
                .enumerate()
                .map(|(j, n)| {
                    if i == j {
                        n.to_string()
                    } else {
                        format!("!{n}")
                    }
                })
                .collect();
            format!("({})", lits.join(" & "))
        })
        .collect();
    format!("G({})", cubes.join(" | "))
}

const F2: &str = "G((eraser & left & !stain) -> wl) & G((eraser & right & !stain) -> wr) & ((eraser & stain) -> sp) & (!eraser -> ep) & G((eraser & stain) -> (sp U ws))";
const F4: &str = "G((wet & leg & !back) -> wleg) & G((wet & hand & !back) -> whand) & G((wet & back) -> wback) & G(!wet -> dp) & G((human & wet) -> bp) & G((!human & wet) -> true)";

/// A named formula and the reference state count.
pub struct Anchor {
    pub name: &'static str,
    pub formula: String,
    /// States of Spot's (or, for §4.1, the authors' Spot) automaton.
    pub reference_states: usize,
}

/// ANCHORS.md F1..F6 with Spot's state counts.
pub fn anchors() -> Vec<Anchor> {
    let f3 = format!("{F2} & {}", exactly_one(&["wl", "wr", "ws", "sp", "ep"]));
    let f5 = format!(
        "{F4} & {}",
        exactly_one(&["wleg", "whand", "wback", "dp", "bp"])
    );
    let f6 = "G((!a & !b & c) | (!a & b & !c) | (a & !b & !c)) & G(!x -> F c) & G((x & !y) -> X a) & G((x & y) -> F b)";
    vec![
        anchor("F1", "G(h -> s) & G(!h -> F p)".into(), 2),
        anchor("F2", F2.into(), 3),
        anchor("F3", f3, 3),
        anchor("F4", F4.into(), 1),
        anchor("F5", f5, 1),
        anchor("F6", f6.into(), 12),
    ]
}

/// The §4.1 reconstructions with the authors' automaton sizes.
pub fn authors() -> Vec<Anchor> {
    let one = exactly_one(&["a", "b", "c", "d", "e"]);
    vec![
        anchor(
            "two_DS",
            format!(
                "{one} & G(!y -> F e) & G((y & w & !z) -> X a) & G((y & x & !z) -> X b) & G((y & z & !d) -> (F(c & X(c U d)) | F(d & F c))) & G(d -> X !c)"
            ),
            45,
        ),
        anchor(
            "mannequin",
            format!(
                "{one} & G(!y -> F e) & G((y & w & !z) -> X a) & G((y & x & !z) -> X b) & G((y & z) -> (X c | F(d & (X c | X X c)) | X F(c & X F d))) & G(c -> X !d)"
            ),
            64,
        ),
        anchor(
            "cooking",
            format!(
                "{one} & G(!x -> F e) & G((x & y & !z) -> X b) & G((x & y & z) -> X c) & ((x & !y) -> F d) & G((x & !y) -> F a) & G((x & !y & !a) -> F d) & G((d & x & !y) -> X(a | F d))"
            ),
            43,
        ),
    ]
}

fn anchor(name: &'static str, formula: String, reference_states: usize) -> Anchor {
    Anchor {
        name,
        formula,
        reference_states,
    }
}
