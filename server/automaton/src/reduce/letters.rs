//! Labels as explicit letter sets, for the passes that compare many labels.
//!
//! When the APs that occur in an automaton's labels are few (at most
//! [`MAX_EXPLICIT_APS`]), every label becomes a bitset over the minterms of
//! that support, so inclusion and union are word operations instead of cube
//! cover algebra. Owns that encoding only.

use crate::buchi::Automaton;
use crate::label::{Label, Valuation};

/// Largest support enumerated explicitly (4096 minterms, 64 words per set).
pub const MAX_EXPLICIT_APS: usize = 12;

/// The minterms of an automaton's label support.
pub struct Letters {
    /// Valuation of each minterm (only support bits set).
    pub minterms: Vec<Valuation>,
    pub words: usize,
}

impl Letters {
    /// `None` when the support is too large to enumerate.
    pub fn of(a: &Automaton) -> Option<Letters> {
        Letters::over(
            a.states
                .iter()
                .flat_map(|s| s.edges.iter().map(|e| &e.label)),
        )
    }

    /// Letters of the support of `labels`; `None` when too large.
    pub fn over<'a>(labels: impl Iterator<Item = &'a Label>) -> Option<Letters> {
        let support = labels.fold(0u64, |m, l| m | l.support());
        let bits: Vec<u32> = (0..64).filter(|b| support & (1u64 << b) != 0).collect();
        if bits.len() > MAX_EXPLICIT_APS {
            return None;
        }
        let minterms = (0..1u64 << bits.len())
            .map(|i| {
                bits.iter()
                    .enumerate()
                    .filter(|(k, _)| i & (1 << k) != 0)
                    .fold(0u64, |v, (_, &b)| v | (1u64 << b))
            })
            .collect::<Vec<_>>();
        let words = minterms.len().div_ceil(64);
        Some(Letters { minterms, words })
    }

    /// The letter set of `label`.
    pub fn set(&self, label: &Label) -> Vec<u64> {
        let mut s = vec![0u64; self.words];
        for (i, &v) in self.minterms.iter().enumerate() {
            if label.eval(v) {
                s[i / 64] |= 1u64 << (i % 64);
            }
        }
        s
    }
}

/// `a ⊆ b` for letter sets.
pub fn subset(a: &[u64], b: &[u64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x & !y == 0)
}
