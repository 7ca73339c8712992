//! The authors' Spot automata (../shared/data/automata) load with their
//! documented counts and determinism, their labels mean what the text says
//! (checked against a direct evaluator of the label text, not the cube cover),
//! and they round-trip through `to_hoa` / `parse_hoa` with the same structure
//! and the same language on random lasso words.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::{Automaton, Valuation, parse_hoa, to_dot, to_hoa, to_json};

/// The text of the authors' automaton `name`, or None when the reference data is absent (skip).
fn data(name: &str) -> Option<String> {
    rtlplan_testdata::read_to_string(&format!("automata/{name}"))
}

/// Evaluate a HOA label text (`!0&1 | (2&t)`) on `v` directly, by recursive descent.
fn eval_text(s: &[u8], i: &mut usize, v: Valuation) -> bool {
    fn skip(s: &[u8], i: &mut usize) {
        while *i < s.len() && s[*i] == b' ' {
            *i += 1;
        }
    }
    fn atom(s: &[u8], i: &mut usize, v: Valuation) -> bool {
        skip(s, i);
        match s[*i] {
            b'!' => {
                *i += 1;
                !atom(s, i, v)
            }
            b'(' => {
                *i += 1;
                let r = eval_text(s, i, v);
                skip(s, i);
                assert_eq!(s[*i], b')');
                *i += 1;
                r
            }
            b't' => {
                *i += 1;
                true
            }
            b'f' => {
                *i += 1;
                false
            }
            _ => {
                let start = *i;
                while *i < s.len() && s[*i].is_ascii_digit() {
                    *i += 1;
                }
                let n: u32 = std::str::from_utf8(&s[start..*i]).unwrap().parse().unwrap();
                v >> n & 1 == 1
            }
        }
    }
    let mut or = false;
    loop {
        let mut and = atom(s, i, v);
        skip(s, i);
        while *i < s.len() && s[*i] == b'&' {
            *i += 1;
            and &= atom(s, i, v);
            skip(s, i);
        }
        or |= and;
        if *i < s.len() && s[*i] == b'|' {
            *i += 1;
        } else {
            return or;
        }
    }
}

/// (src, label text, dst) of every edge line of the body.
fn raw_edges(text: &str) -> Vec<(usize, String, usize)> {
    let mut src = 0;
    let mut out = Vec::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("State: ") {
            src = rest.split_whitespace().next().unwrap().parse().unwrap();
        } else if let Some(rest) = line.strip_prefix('[') {
            let close = rest.rfind(']').unwrap();
            out.push((
                src,
                rest[..close].to_string(),
                rest[close + 1..].trim().parse().unwrap(),
            ));
        }
    }
    out
}

/// A random lasso word: mostly a random walk along edges (so that accepted
/// words occur), sometimes uniformly random letters.
fn random_lasso(a: &Automaton, rng: &mut impl Rng) -> (Vec<Valuation>, Vec<Valuation>) {
    let mask = a.ap_mask();
    let letter_from = |rng: &mut ChaCha8Rng, q: &mut u32| -> Valuation {
        let s = &a.states[*q as usize];
        if s.edges.is_empty() || rng.random_range(0..10) == 0 {
            return rng.random::<u64>() & mask;
        }
        let e = &s.edges[rng.random_range(0..s.edges.len())];
        let c = e.label.cubes()[rng.random_range(0..e.label.cubes().len())];
        *q = e.dst;
        ((rng.random::<u64>() & !c.neg) | c.pos) & mask
    };
    let mut r = ChaCha8Rng::seed_from_u64(rng.random());
    let mut q = a.initial;
    let p = rng.random_range(0..8);
    let c = rng.random_range(1..8);
    let prefix = (0..p).map(|_| letter_from(&mut r, &mut q)).collect();
    let cycle = (0..c).map(|_| letter_from(&mut r, &mut q)).collect();
    (prefix, cycle)
}

fn check(file: &str, states: usize, edges: usize, accepting: usize, overlapping: usize) {
    let Some(text) = data(file) else {
        return;
    };
    let a = parse_hoa(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
    assert_eq!(a.num_states(), states, "{file} states");
    assert_eq!(a.num_edges(), edges, "{file} edges");
    assert_eq!(a.num_accepting(), accepting, "{file} accepting");
    assert_eq!(
        a.nondeterministic_pairs(),
        overlapping,
        "{file} overlapping edge pairs"
    );
    assert_eq!(a.is_deterministic(), overlapping == 0);
    assert_eq!(a.initial, 0);
    assert_eq!(a.aps.len(), if file == "cooking.hoa" { 8 } else { 9 });

    // Every label means what its text says, on every valuation.
    let raw = raw_edges(&text);
    assert_eq!(raw.len(), edges);
    for (src, label, dst) in &raw {
        let e = a.states[*src]
            .edges
            .iter()
            .find(|e| e.dst as usize == *dst)
            .expect("edge present");
        for v in 0..(1u64 << a.aps.len()) {
            let mut i = 0;
            assert_eq!(
                e.label.eval(v),
                eval_text(label.as_bytes(), &mut i, v),
                "{file} {src}->{dst} [{label}] at {v:b}"
            );
        }
    }

    // Round trip: same structure, and the same language on random lasso words.
    let out = to_hoa(&a, Some(file));
    assert_eq!(out.contains(" deterministic"), overlapping == 0);
    let b = parse_hoa(&out).unwrap_or_else(|e| panic!("{file} re-read: {e}\n{out}"));
    assert_eq!(a, b, "{file}: structure changed in the round trip");
    assert_eq!(to_hoa(&b, Some(file)), out, "{file}: writer not stable");
    let mut rng = ChaCha8Rng::seed_from_u64(0x40a + states as u64);
    let mut accepted = 0;
    let words = 3000;
    for _ in 0..words {
        let (p, c) = random_lasso(&a, &mut rng);
        let x = a.accepts_lasso(&p, &c);
        assert_eq!(
            x,
            b.accepts_lasso(&p, &c),
            "{file}: languages differ on {p:?} ({c:?})^w"
        );
        accepted += x as usize;
    }
    // Both outcomes exercised.
    assert!(
        accepted > 50 && accepted < words - 50,
        "{file}: {accepted}/{words} accepted"
    );

    // The other two formats cover every state and edge.
    let d = to_dot(&a);
    assert_eq!(d.matches("peripheries=2").count(), accepting);
    assert_eq!(d.matches(" -> ").count(), edges + 1);
    let j = to_json(&a);
    assert_eq!(j.edges.len(), edges);
    assert_eq!(j.deterministic, overlapping == 0);
    assert_eq!(j.to_automaton().unwrap(), a);
}

#[test]
fn two_ds_loads_and_round_trips() {
    check("two_DS.hoa", 45, 309, 11, 0);
}

#[test]
fn mannequin_loads_and_round_trips() {
    check("mannequin.hoa", 64, 510, 15, 148);
}

#[test]
fn cooking_loads_and_round_trips() {
    check("cooking.hoa", 43, 264, 12, 0);
}

/// Random automata (random cube covers, constants, accepting flags) survive
/// the round trip exactly.
#[test]
fn random_automata_round_trip() {
    use rtlplan_automaton::{Cube, Label};
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..500 {
        let naps = rng.random_range(0..7usize);
        let n = rng.random_range(1..8usize);
        let mut a = Automaton::new((0..naps).map(|i| format!("p{i}")).collect(), n);
        a.initial = rng.random_range(0..n) as u32;
        for q in 0..n {
            a.states[q].accepting = rng.random_bool(0.4);
            for _ in 0..rng.random_range(0..5) {
                let mut l = Label::ff();
                for _ in 0..rng.random_range(1..4) {
                    let mut c = Cube::TRUE;
                    for ap in 0..naps {
                        match rng.random_range(0..3) {
                            0 => c = c.and(Cube::literal(ap, true)).unwrap(),
                            1 => c = c.and(Cube::literal(ap, false)).unwrap(),
                            _ => {}
                        }
                    }
                    l.add_cube(c);
                }
                a.add_edge(q as u32, rng.random_range(0..n) as u32, l);
            }
        }
        let text = to_hoa(&a, Some("r\"q"));
        let b = parse_hoa(&text).unwrap_or_else(|e| panic!("case {case}: {e}\n{text}"));
        assert_eq!(a, b, "case {case}\n{text}");
    }
}

/// Mutated HOA text (the authors' files with random deletions, duplications,
/// insertions and replacements) never panics: it parses, and then round-trips,
/// or it is an error with a position inside the input.
#[test]
fn mutated_inputs_never_panic() {
    let Some(texts) = ["two_DS.hoa", "mannequin.hoa", "cooking.hoa"]
        .iter()
        .map(|f| data(f))
        .collect::<Option<Vec<String>>>()
    else {
        return;
    };
    let alphabet: Vec<char> = "0123456789 \n[]{}()!&|\"tfHOA:v1StaeBODYEND-/*Inf"
        .chars()
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let (mut ok, mut errors) = (0, 0);
    for case in 0..900 {
        let mut t: Vec<char> = texts[case % 3].chars().collect();
        for _ in 0..rng.random_range(1..6) {
            let i = rng.random_range(0..t.len());
            let j = (i + rng.random_range(0..40)).min(t.len());
            match rng.random_range(0..4) {
                0 => {
                    t.drain(i..j);
                }
                1 => {
                    let dup: Vec<char> = t[i..j].to_vec();
                    t.splice(i..i, dup);
                }
                2 => t.insert(i, alphabet[rng.random_range(0..alphabet.len())]),
                _ => t[i] = alphabet[rng.random_range(0..alphabet.len())],
            }
            if t.is_empty() {
                t.push('H');
            }
        }
        let text: String = t.into_iter().collect();
        match parse_hoa(&text) {
            Ok(a) => {
                ok += 1;
                assert_eq!(parse_hoa(&to_hoa(&a, None)).unwrap(), a, "case {case}");
            }
            Err(e) => {
                errors += 1;
                assert!(
                    e.line >= 1 && e.line <= text.lines().count() + 1,
                    "case {case}: {e}"
                );
                assert!(!e.message.is_empty());
            }
        }
    }
    assert!(ok > 20 && errors > 300, "{ok} parsed, {errors} errors");
}

/// Pathological inputs end in errors, not in stack overflows or huge allocations.
#[test]
fn pathological_inputs_are_bounded() {
    let head = "HOA: v1\nStart: 0\nAP: 64";
    let aps: String = (0..64).map(|i| format!(" \"p{i}\"")).collect();
    let deep = format!(
        "{head}{aps}\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[{}0{}] 0\n--END--\n",
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    assert!(parse_hoa(&deep).unwrap_err().message.contains("nested"));
    let blowup: String = (0..32)
        .map(|i| format!("({} | {})", 2 * i, 2 * i + 1))
        .collect::<Vec<_>>()
        .join(" & ");
    let wide =
        format!("{head}{aps}\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[{blowup}] 0\n--END--\n");
    assert!(
        parse_hoa(&wide)
            .unwrap_err()
            .message
            .contains("too complex")
    );
    for text in [
        "HOA: v1\nStart: 0\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[t] 99999999999\n--END--\n",
        "HOA: v1\nStart: 99999999999\nAcceptance: 1 Inf(0)\n--BODY--\n--END--\n",
        "HOA: v1\nStates: 99999999999\nStart: 0\nAcceptance: 1 Inf(0)\n--BODY--\n--END--\n",
        "HOA: v1\nStart: 0\nAcceptance: 1 Inf(0)\n--BODY--\nState: 99999999999\n--END--\n",
        "HOA: v1\nStart: 0\nAP: 65\nAcceptance: 1 Inf(0)\n--BODY--\n--END--\n",
    ] {
        let e = parse_hoa(text).unwrap_err();
        assert!(
            e.message.contains("large") || e.message.contains("at most"),
            "{e}"
        );
    }
}
