//! The JSON form of an automaton the web GUI draws and inspects.
//!
//! Owns: the serde shape [`AutomatonJson`] — APs, initial state, states with
//! accepting flags, edges with a human-readable label and the machine form of
//! each cube over AP indices — and the checked conversion back. Must not touch
//! the automaton type; the shape is an interface, change it only additively.

use serde::{Deserialize, Serialize};

use crate::buchi::{Automaton, StateId};
use crate::label::{Cube, Label, MAX_APS};

/// Serialisable automaton for the GUI and the REST API.
#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct AutomatonJson {
    pub aps: Vec<String>,
    pub initial: StateId,
    pub deterministic: bool,
    pub states: Vec<StateJson>,
    pub edges: Vec<EdgeJson>,
}

#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct StateJson {
    pub id: StateId,
    pub accepting: bool,
}

#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct EdgeJson {
    pub src: StateId,
    pub dst: StateId,
    /// Over AP names, e.g. `a & !b | c`.
    pub label: String,
    /// The label as a disjunction of cubes.
    pub cubes: Vec<CubeJson>,
}

/// A conjunction of literals: AP indices that must be true / false.
#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct CubeJson {
    pub pos: Vec<usize>,
    pub neg: Vec<usize>,
}

/// A malformed [`AutomatonJson`]: what is wrong and where.
#[derive(Clone, PartialEq, Eq, Debug, thiserror::Error)]
#[error("automaton JSON: {0}")]
pub struct JsonError(pub String);

fn bits(mask: u64) -> Vec<usize> {
    (0..MAX_APS).filter(|i| mask & (1u64 << i) != 0).collect()
}

impl From<Cube> for CubeJson {
    fn from(c: Cube) -> CubeJson {
        CubeJson {
            pos: bits(c.pos),
            neg: bits(c.neg),
        }
    }
}

/// The JSON form of `aut`; edges ordered by source, then as stored.
pub fn to_json(aut: &Automaton) -> AutomatonJson {
    let states = (0..aut.num_states())
        .map(|i| StateJson {
            id: i as StateId,
            accepting: aut.states[i].accepting,
        })
        .collect();
    let edges = aut
        .states
        .iter()
        .enumerate()
        .flat_map(|(i, s)| {
            s.edges.iter().map(move |e| EdgeJson {
                src: i as StateId,
                dst: e.dst,
                label: e.label.display(&aut.aps).to_string(),
                cubes: e.label.cubes().iter().map(|&c| c.into()).collect(),
            })
        })
        .collect();
    AutomatonJson {
        aps: aut.aps.clone(),
        initial: aut.initial,
        deterministic: aut.is_deterministic(),
        states,
        edges,
    }
}

impl AutomatonJson {
    /// Rebuild the automaton (from `cubes`; `label` and `deterministic` are informative).
    pub fn to_automaton(&self) -> Result<Automaton, JsonError> {
        let n = self.states.len();
        if n == 0 {
            return Err(JsonError("`states` is empty".into()));
        }
        if self.aps.len() > MAX_APS {
            return Err(JsonError(format!(
                "{} APs, at most {MAX_APS}",
                self.aps.len()
            )));
        }
        let mut aut = Automaton::new(self.aps.clone(), n);
        if self.initial as usize >= n {
            return Err(JsonError(format!(
                "`initial` {} out of range 0..{n}",
                self.initial
            )));
        }
        aut.initial = self.initial;
        for (k, s) in self.states.iter().enumerate() {
            if s.id as usize != k {
                return Err(JsonError(format!(
                    "states[{k}].id is {}, expected {k}",
                    s.id
                )));
            }
            aut.states[k].accepting = s.accepting;
        }
        for (k, e) in self.edges.iter().enumerate() {
            if e.src as usize >= n || e.dst as usize >= n {
                return Err(JsonError(format!("edges[{k}]: state out of range 0..{n}")));
            }
            let mut cubes = Vec::with_capacity(e.cubes.len());
            for (j, c) in e.cubes.iter().enumerate() {
                let mut cube = Cube::TRUE;
                for (&ap, positive) in c
                    .pos
                    .iter()
                    .map(|a| (a, true))
                    .chain(c.neg.iter().map(|a| (a, false)))
                {
                    if ap >= self.aps.len() {
                        return Err(JsonError(format!(
                            "edges[{k}].cubes[{j}]: AP index {ap} out of range"
                        )));
                    }
                    cube = cube.and(Cube::literal(ap, positive)).ok_or_else(|| {
                        JsonError(format!(
                            "edges[{k}].cubes[{j}]: AP {ap} both positive and negative"
                        ))
                    })?;
                }
                cubes.push(cube);
            }
            aut.add_edge(e.src, e.dst, Label::from_cubes(cubes));
        }
        Ok(aut)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_and_round_trip() {
        let mut a = Automaton::new(vec!["a".into(), "b".into(), "c".into()], 2);
        a.states[1].accepting = true;
        let c = Cube::literal(0, true).and(Cube::literal(1, false)).unwrap();
        a.add_edge(0, 1, Label::from_cubes([c, Cube::literal(2, true)]));
        a.add_edge(1, 1, Label::tt());
        let j = to_json(&a);
        let v = serde_json::to_value(&j).unwrap();
        assert_eq!(v["aps"], serde_json::json!(["a", "b", "c"]));
        assert_eq!(v["initial"], 0);
        assert_eq!(v["deterministic"], true);
        assert_eq!(
            v["states"][1],
            serde_json::json!({"id": 1, "accepting": true})
        );
        assert_eq!(v["edges"].as_array().unwrap().len(), 2);
        let e0 = &v["edges"][0];
        assert_eq!(e0["src"], 0);
        assert_eq!(e0["dst"], 1);
        assert_eq!(
            e0["label"],
            a.states[0].edges[0].label.display(&a.aps).to_string()
        );
        let cubes = e0["cubes"].as_array().unwrap();
        assert!(cubes.contains(&serde_json::json!({"pos": [0], "neg": [1]})));
        assert!(cubes.contains(&serde_json::json!({"pos": [2], "neg": []})));
        assert_eq!(
            v["edges"][1]["cubes"],
            serde_json::json!([{"pos": [], "neg": []}])
        );
        let back: AutomatonJson = serde_json::from_value(v).unwrap();
        assert_eq!(back.to_automaton().unwrap(), a);
    }

    #[test]
    fn malformed_json_is_an_error() {
        let mut j = to_json(&Automaton::new(vec!["a".into()], 1));
        j.edges.push(EdgeJson {
            src: 0,
            dst: 0,
            label: String::new(),
            cubes: vec![CubeJson {
                pos: vec![0],
                neg: vec![0],
            }],
        });
        assert!(
            j.to_automaton()
                .unwrap_err()
                .0
                .contains("both positive and negative")
        );
        j.edges[0].cubes[0] = CubeJson {
            pos: vec![3],
            neg: vec![],
        };
        assert!(j.to_automaton().unwrap_err().0.contains("out of range"));
        j.initial = 4;
        assert!(j.to_automaton().is_err());
    }
}
