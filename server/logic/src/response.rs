//! The released response `G(φ → F(ψ ∨ ¬φ))`: ψ is owed only while its trigger φ holds.
//!
//! The paper writes a reaction to the environment as `G(φ → ψ)`; with measured behaviours
//! (a motion is true once tracked) ψ needs time to become true, and the shipped
//! specifications give it that time as `F(ψ ∨ ¬φ)`: ψ must follow while φ holds, and a
//! trigger that is gone no longer owes anything (a plain `G(φ → F ψ)` keeps a stale ψ owed,
//! which delays the response to the next trigger).
//!
//! Owns [`released_response`] (recognise the shape, for the RTL check's extension E5 and the
//! verifier's latency check) and [`eval_propositional`] (truth of a propositional formula on
//! a letter). Must not rewrite formulas.

use crate::formula::{Formula, Kind};

/// Triggers over more propositions than this are not compared by truth table.
pub const MAX_TRIGGER_APS: usize = 16;

/// Truth of a propositional formula on `letter` (bit i = `aps[i]`); `None` if `f` is temporal
/// or names a proposition outside `aps`.
pub fn eval_propositional(f: &Formula, aps: &[String], letter: u64) -> Option<bool> {
    let all = |fs: &[Formula], and: bool| -> Option<bool> {
        let mut acc = and;
        for g in fs {
            let v = eval_propositional(g, aps, letter)?;
            acc = if and { acc && v } else { acc || v };
        }
        Some(acc)
    };
    Some(match f.kind() {
        Kind::True => true,
        Kind::False => false,
        Kind::Ap(name) => {
            let i = aps.iter().position(|a| a.as_str() == &**name)?;
            i < 64 && letter >> i & 1 == 1
        }
        Kind::Not(a) => !eval_propositional(a, aps, letter)?,
        Kind::And(ops) => all(ops, true)?,
        Kind::Or(ops) => all(ops, false)?,
        Kind::Xor(a, b) => {
            eval_propositional(a, aps, letter)? != eval_propositional(b, aps, letter)?
        }
        Kind::Implies(a, b) => {
            !eval_propositional(a, aps, letter)? || eval_propositional(b, aps, letter)?
        }
        Kind::Equiv(a, b) => {
            eval_propositional(a, aps, letter)? == eval_propositional(b, aps, letter)?
        }
        _ => return None,
    })
}

/// If `consequent` is `F(ψ ∨ χ)`, where χ is the disjunction of the disjuncts over `trigger`'s
/// propositions only and is equivalent to `¬trigger` (by truth table), return ψ (the other
/// disjuncts): then `G(trigger → consequent)` is the released response. `None` for any other
/// shape, a temporal trigger, or one over more than [`MAX_TRIGGER_APS`] propositions.
pub fn released_response(trigger: &Formula, consequent: &Formula) -> Option<Formula> {
    let Kind::Finally(body) = consequent.kind() else {
        return None;
    };
    let Kind::Or(ops) = body.kind() else {
        return None;
    };
    let aps = trigger.aps();
    if aps.len() > MAX_TRIGGER_APS {
        return None;
    }
    let (release, owed): (Vec<Formula>, Vec<Formula>) = ops
        .iter()
        .cloned()
        .partition(|g| g.aps().iter().all(|a| aps.contains(a)));
    if release.is_empty() || owed.is_empty() {
        return None;
    }
    let release = Formula::or(release);
    for letter in 0..1u64 << aps.len() {
        let t = eval_propositional(trigger, &aps, letter)?;
        let r = eval_propositional(&release, &aps, letter)?;
        if r == t {
            return None;
        }
    }
    Some(Formula::or(owed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse;

    fn shape(src: &str) -> Option<String> {
        let f = parse(src).unwrap();
        let Kind::Implies(t, c) = f.kind() else {
            panic!("{src}")
        };
        released_response(t, c).map(|p| p.to_string())
    }

    #[test]
    fn the_release_is_the_negated_trigger_in_any_spelling() {
        assert_eq!(shape("hot -> F(stir | !hot)").as_deref(), Some("stir"));
        let w = Some("w_left");
        assert_eq!(
            shape("eraser & left & !stain -> F(w_left | !(eraser & left & !stain))").as_deref(),
            w
        );
        assert_eq!(
            shape("eraser & left & !stain -> F(!eraser | w_left | !left | stain)").as_deref(),
            w
        );
        assert_eq!(
            shape("!wet & human -> F(b_p | wet | !human)").as_deref(),
            Some("b_p")
        );
        assert_eq!(shape("a -> F(p | q | !a)").as_deref(), Some("p | q"));
    }

    #[test]
    fn other_shapes_are_not_released_responses() {
        // A plain response, a release that is not ¬φ, one that only weakens, a temporal one.
        assert_eq!(shape("hot -> F stir"), None);
        assert_eq!(shape("a & b -> F(p | !a)"), None);
        assert_eq!(shape("a -> F(p | a)"), None);
        assert_eq!(shape("a -> F(p | X !a)"), None);
        assert_eq!(shape("a -> G(p | !a)"), None);
        assert_eq!(shape("a -> F(!a)"), None);
        assert_eq!(shape("F a -> F(p | !F a)"), None);
    }

    #[test]
    fn propositional_values() {
        let aps: Vec<String> = ["a", "b"].iter().map(|s| s.to_string()).collect();
        let f = parse("a & !b | (a <-> b)").unwrap();
        let v: Vec<bool> = (0..4)
            .map(|l| eval_propositional(&f, &aps, l).unwrap())
            .collect();
        assert_eq!(v, [true, true, false, true]);
        assert_eq!(eval_propositional(&parse("F a").unwrap(), &aps, 1), None);
        assert_eq!(eval_propositional(&parse("c").unwrap(), &aps, 1), None);
    }
}
