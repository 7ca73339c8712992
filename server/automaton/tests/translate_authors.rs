//! Language comparison of our translations of the §4.1 reconstructed formulas
//! (AUTHORS-IMPLEMENTATION.md) with the authors' Spot automata
//! (../shared/data/automata/*.hoa), on random lasso words biased towards the
//! automata's alphabet (one-hot behaviours) and on words read off random
//! accepting lassos of either automaton. Each disagreement is also checked
//! against the lasso evaluator, so a mismatch says whether the reconstructed
//! formula or the authors' automaton differs, not whether we translated wrongly.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::translate::anchors;
use rtlplan_automaton::{Automaton, TranslateOptions, parse_hoa, translate};
use rtlplan_logic::{lasso, parse};

/// The authors' automaton `name`, or None when the reference data is absent (skip).
fn data(name: &str) -> Option<Automaton> {
    let text = rtlplan_testdata::read_to_string(&format!("automata/{name}"))?;
    Some(parse_hoa(&text).unwrap_or_else(|e| panic!("{name}: {e}")))
}

/// A letter with exactly one of the first five APs (the behaviours a..e) and
/// random environment bits.
fn one_hot(rng: &mut impl Rng, n_aps: usize) -> u64 {
    let env = rng.random::<u64>() & (((1u64 << n_aps) - 1) & !0b11111);
    env | (1u64 << rng.random_range(0..5))
}

/// A random accepting lasso of `a` (random walk until a state repeats with an
/// accepting state in between), if one turns up.
fn accepted_word(rng: &mut impl Rng, a: &Automaton) -> Option<(Vec<u64>, Vec<u64>)> {
    let mask = a.ap_mask();
    let mut states = vec![a.initial];
    let mut letters = Vec::new();
    for _ in 0..40 {
        let s = *states.last().unwrap();
        let edges = &a.states[s as usize].edges;
        if edges.is_empty() {
            return None;
        }
        let e = &edges[rng.random_range(0..edges.len())];
        let cubes = e.label.cubes();
        let c = cubes[rng.random_range(0..cubes.len())];
        let free = mask & !c.support();
        letters.push(c.pos | (rng.random::<u64>() & free));
        states.push(e.dst);
        let j = states.len() - 1;
        for i in 0..j {
            if states[i] == states[j] && (i..j).any(|k| a.states[states[k] as usize].accepting) {
                return Some((letters[..i].to_vec(), letters[i..j].to_vec()));
            }
        }
    }
    None
}

struct Report {
    words: usize,
    ours_only: usize,
    theirs_only: usize,
}

/// None: the reference data is absent (the test skips).
fn compare(name: &str, file: &str, seed: u64) -> Option<Report> {
    let theirs = data(file)?;
    let an = anchors::authors()
        .into_iter()
        .find(|a| a.name == name)
        .unwrap();
    let f = parse(&an.formula).unwrap();
    let opts = TranslateOptions {
        aps: Some(theirs.aps.clone()),
        ..Default::default()
    };
    let ours = translate(&f, &opts).unwrap();
    let n = theirs.aps.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut r = Report {
        words: 0,
        ours_only: 0,
        theirs_only: 0,
    };
    for i in 0..3000 {
        let (u, v) = match i % 3 {
            0 => accepted_word(&mut rng, &theirs),
            1 => accepted_word(&mut rng, &ours),
            _ => {
                let p = rng.random_range(0..5);
                let c = rng.random_range(1..5);
                Some((
                    (0..p).map(|_| one_hot(&mut rng, n)).collect(),
                    (0..c).map(|_| one_hot(&mut rng, n)).collect(),
                ))
            }
        }
        .unwrap_or_else(|| (vec![], vec![one_hot(&mut rng, n)]));
        let (a, b) = (ours.accepts_lasso(&u, &v), theirs.accepts_lasso(&u, &v));
        assert_eq!(
            a,
            lasso::holds(&f, &theirs.aps, &u, &v),
            "{name}: our automaton disagrees with the evaluator on {u:?} {v:?}"
        );
        r.words += 1;
        match (a, b) {
            (true, false) => r.ours_only += 1,
            (false, true) => r.theirs_only += 1,
            _ => {}
        }
    }
    println!(
        "{name}: {} words, {} accepted only by the formula, {} only by the authors' automaton",
        r.words, r.ours_only, r.theirs_only
    );
    Some(r)
}

#[test]
fn two_ds_matches_the_authors_automaton() {
    let Some(r) = compare("two_DS", "two_DS.hoa", 1) else {
        return;
    };
    assert_eq!((r.ours_only, r.theirs_only), (0, 0));
}

#[test]
fn mannequin_matches_the_authors_automaton() {
    let Some(r) = compare("mannequin", "mannequin.hoa", 2) else {
        return;
    };
    assert_eq!((r.ours_only, r.theirs_only), (0, 0));
}

/// The notes report 5 mismatches in ~19 500 words for cooking, all words the
/// authors' automaton rejects and the reconstructed formula accepts. We
/// assert that shape: never a word only the authors' automaton accepts.
#[test]
fn cooking_differs_from_the_authors_automaton_only_as_documented() {
    let Some(r) = compare("cooking", "cooking.hoa", 3) else {
        return;
    };
    assert_eq!(r.theirs_only, 0);
    assert!(
        r.ours_only * 100 <= r.words,
        "{} of {} words differ",
        r.ours_only,
        r.words
    );
}
