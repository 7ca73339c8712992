//! Edge labels: Boolean functions over the AP set as cube covers (DNF).
//!
//! A letter of the alphabet 2^AP is a [`Valuation`]: bit `i` is the truth value
//! of AP `i`. A [`Cube`] is a conjunction of literals, a [`Label`] a disjunction
//! of cubes. Evaluating a label on a letter is a few mask operations, which is
//! what the 200 Hz task planner needs; canonical forms (irredundant covers) are
//! produced by the translation passes, not enforced here.

use std::fmt;

/// A letter: bit `i` set means AP `i` is true.
pub type Valuation = u64;

/// Most APs an automaton may have (one bit of a [`Valuation`] each).
pub const MAX_APS: usize = 64;

/// A conjunction of literals. Invariant: `pos & neg == 0`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug, Default)]
pub struct Cube {
    /// APs that must be true.
    pub pos: u64,
    /// APs that must be false.
    pub neg: u64,
}

impl Cube {
    /// The empty conjunction (true).
    pub const TRUE: Cube = Cube { pos: 0, neg: 0 };

    /// The single literal `ap` (or `!ap` when `positive` is false).
    pub fn literal(ap: usize, positive: bool) -> Cube {
        assert!(ap < MAX_APS, "AP index {ap} out of range");
        let bit = 1u64 << ap;
        if positive {
            Cube { pos: bit, neg: 0 }
        } else {
            Cube { pos: 0, neg: bit }
        }
    }

    /// The cube that holds exactly on `v` among valuations of the APs in `mask`.
    pub fn from_valuation(v: Valuation, mask: u64) -> Cube {
        Cube {
            pos: v & mask,
            neg: !v & mask,
        }
    }

    /// Does the letter satisfy this cube?
    #[inline]
    pub fn matches(self, v: Valuation) -> bool {
        (v & self.pos) == self.pos && (v & self.neg) == 0
    }

    /// Conjunction, `None` when it is unsatisfiable.
    pub fn and(self, other: Cube) -> Option<Cube> {
        let c = Cube {
            pos: self.pos | other.pos,
            neg: self.neg | other.neg,
        };
        (c.pos & c.neg == 0).then_some(c)
    }

    /// Do the two cubes share a satisfying letter?
    #[inline]
    pub fn intersects(self, other: Cube) -> bool {
        (self.pos & other.neg) == 0 && (self.neg & other.pos) == 0
    }

    /// Does every letter of `self` satisfy `other` (self ⊆ other)?
    pub fn implies(self, other: Cube) -> bool {
        (other.pos & !self.pos) == 0 && (other.neg & !self.neg) == 0
    }

    /// APs mentioned by the cube.
    pub fn support(self) -> u64 {
        self.pos | self.neg
    }
}

/// A Boolean function over the APs as a disjunction of cubes. Empty = false.
#[derive(Clone, PartialEq, Eq, Hash, Debug, Default)]
pub struct Label {
    cubes: Vec<Cube>,
}

impl Label {
    /// The constant true.
    pub fn tt() -> Label {
        Label {
            cubes: vec![Cube::TRUE],
        }
    }

    /// The constant false.
    pub fn ff() -> Label {
        Label { cubes: Vec::new() }
    }

    /// A label from cubes; cubes implied by another cube of the list are dropped.
    pub fn from_cubes(cubes: impl IntoIterator<Item = Cube>) -> Label {
        let mut v: Vec<Cube> = cubes.into_iter().collect();
        // Fewer literals first: a cube can only be implied by one with fewer or equal.
        v.sort_unstable_by_key(|c| (c.support().count_ones(), *c));
        v.dedup();
        let mut kept: Vec<Cube> = Vec::with_capacity(v.len());
        for c in v {
            if !kept.iter().any(|d| c.implies(*d)) {
                kept.push(c);
            }
        }
        kept.sort_unstable();
        Label { cubes: kept }
    }

    /// The cubes of the cover, in a stable order.
    pub fn cubes(&self) -> &[Cube] {
        &self.cubes
    }

    /// Evaluate on a letter.
    #[inline]
    pub fn eval(&self, v: Valuation) -> bool {
        self.cubes.iter().any(|c| c.matches(v))
    }

    /// Is this syntactically the constant false (no cube)?
    pub fn is_false(&self) -> bool {
        self.cubes.is_empty()
    }

    /// Is this syntactically the constant true (a cube with no literal)?
    pub fn is_true(&self) -> bool {
        self.cubes.contains(&Cube::TRUE)
    }

    /// Add a cube to the disjunction, keeping the cover free of cubes implied by others.
    pub fn add_cube(&mut self, c: Cube) {
        if self.cubes.iter().any(|d| c.implies(*d)) {
            return;
        }
        self.cubes.retain(|d| !d.implies(c));
        self.cubes.push(c);
        self.cubes.sort_unstable();
    }

    /// Disjunction.
    pub fn or(&self, other: &Label) -> Label {
        let mut l = self.clone();
        for &c in &other.cubes {
            l.add_cube(c);
        }
        l
    }

    /// Conjunction (pairwise products of cubes).
    pub fn and(&self, other: &Label) -> Label {
        Label::from_cubes(
            self.cubes
                .iter()
                .flat_map(|a| other.cubes.iter().filter_map(move |b| a.and(*b))),
        )
    }

    /// Is there a letter satisfying both labels?
    pub fn intersects(&self, other: &Label) -> bool {
        self.cubes
            .iter()
            .any(|a| other.cubes.iter().any(|b| a.intersects(*b)))
    }

    /// APs mentioned anywhere in the label.
    pub fn support(&self) -> u64 {
        self.cubes.iter().fold(0, |m, c| m | c.support())
    }

    /// Difference `self & !other` as a cover (Boolean "sharp" of each cube).
    pub fn minus(&self, other: &Label) -> Label {
        let mut cur: Vec<Cube> = self.cubes.clone();
        for &d in &other.cubes {
            let mut next = Vec::with_capacity(cur.len());
            for &c in &cur {
                if !c.intersects(d) {
                    next.push(c);
                    continue;
                }
                // c & !d = OR_i c & l_1 & .. & l_{i-1} & !l_i over d's literals not in c.
                let mut acc = c;
                let lits = d.support() & !c.support();
                for ap in 0..MAX_APS {
                    let bit = 1u64 << ap;
                    if lits & bit == 0 {
                        continue;
                    }
                    let positive = d.pos & bit != 0;
                    if let Some(piece) = acc.and(Cube::literal(ap, !positive)) {
                        next.push(piece);
                    }
                    acc = acc
                        .and(Cube::literal(ap, positive))
                        .expect("literal not in cube");
                }
            }
            cur = next;
        }
        let mut l = Label::from_cubes(cur);
        l.compact();
        l
    }

    /// Does every letter of `self` satisfy `other`?
    pub fn implies(&self, other: &Label) -> bool {
        self.minus(other).is_false()
    }

    /// Same function, fewer cubes: merges pairs `c & x | c & !x` into `c`
    /// (dropping cubes the merged one implies) until no pair merges.
    pub fn compact(&mut self) {
        use std::collections::HashSet;
        if self.cubes.len() < 2 {
            return;
        }
        loop {
            let set: HashSet<Cube> = self.cubes.iter().copied().collect();
            let mut merged: Vec<Cube> = Vec::new();
            for c in &self.cubes {
                let mut lits = c.pos;
                while lits != 0 {
                    let bit = lits & lits.wrapping_neg();
                    lits &= lits - 1;
                    let twin = Cube {
                        pos: c.pos & !bit,
                        neg: c.neg | bit,
                    };
                    if set.contains(&twin) {
                        merged.push(Cube {
                            pos: c.pos & !bit,
                            neg: c.neg,
                        });
                    }
                }
            }
            if merged.is_empty() {
                return;
            }
            let all = self.cubes.iter().copied().chain(merged);
            *self = Label::from_cubes(all);
        }
    }

    /// A letter satisfying the label (the first cube's positive literals).
    pub fn witness(&self) -> Option<Valuation> {
        self.cubes.first().map(|c| c.pos)
    }

    /// Human-readable form over the AP names, e.g. `a & !b | c`.
    pub fn display<'a>(&'a self, aps: &'a [String]) -> impl fmt::Display + 'a {
        LabelDisplay { label: self, aps }
    }
}

struct LabelDisplay<'a> {
    label: &'a Label,
    aps: &'a [String],
}

impl fmt::Display for LabelDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.label.cubes.is_empty() {
            return f.write_str("false");
        }
        for (i, c) in self.label.cubes.iter().enumerate() {
            if i > 0 {
                f.write_str(" | ")?;
            }
            if c.support() == 0 {
                f.write_str("true")?;
                continue;
            }
            let mut first = true;
            for ap in 0..self.aps.len().min(MAX_APS) {
                let bit = 1u64 << ap;
                if c.support() & bit == 0 {
                    continue;
                }
                if !first {
                    f.write_str(" & ")?;
                }
                first = false;
                if c.neg & bit != 0 {
                    f.write_str("!")?;
                }
                f.write_str(&self.aps[ap])?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_semantics() {
        let a = Cube::literal(0, true);
        let nb = Cube::literal(1, false);
        let c = a.and(nb).unwrap();
        assert!(c.matches(0b01));
        assert!(!c.matches(0b11));
        assert!(!c.matches(0b00));
        assert!(a.and(Cube::literal(0, false)).is_none());
        assert!(c.implies(a));
        assert!(!a.implies(c));
    }

    #[test]
    fn label_cover_drops_implied_cubes() {
        let a = Cube::literal(0, true);
        let ab = a.and(Cube::literal(1, true)).unwrap();
        let l = Label::from_cubes([ab, a]);
        assert_eq!(l.cubes(), &[a]);
        let aps = vec!["a".to_string(), "b".to_string()];
        assert_eq!(l.display(&aps).to_string(), "a");
        let l2 = Label::from_cubes([Cube::literal(0, false)]).and(&Label::from_cubes([ab]));
        assert!(l2.is_false());
    }
}
