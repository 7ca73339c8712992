//! The LTL formula type: hash-consed, so clone is a reference-count bump and
//! equality / hashing are O(1) pointer operations.
//!
//! Every formula is built through the constructors below, which intern the node
//! in a process-wide table: two structurally equal formulas are the same
//! allocation. Constructors are purely structural (no simplification) except
//! that n-ary `And` / `Or` flatten directly nested operands of the same kind,
//! since associativity is never worth distinguishing. Simplification lives in
//! its own pass.

use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasherDefault, Hash, Hasher};
use std::sync::{Arc, Mutex, OnceLock, Weak};

/// A hash-consed LTL formula.
#[derive(Clone)]
pub struct Formula(Arc<Node>);

/// The top operator of a formula and its operands.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Kind {
    True,
    False,
    /// An atomic proposition.
    Ap(Arc<str>),
    Not(Formula),
    /// n-ary conjunction (n ≥ 2), operands in source order.
    And(Vec<Formula>),
    /// n-ary disjunction (n ≥ 2), operands in source order.
    Or(Vec<Formula>),
    Xor(Formula, Formula),
    Implies(Formula, Formula),
    Equiv(Formula, Formula),
    /// `X f`
    Next(Formula),
    /// `F f`
    Finally(Formula),
    /// `G f`
    Globally(Formula),
    /// `a U b`
    Until(Formula, Formula),
    /// `a R b`
    Release(Formula, Formula),
    /// `a W b` (weak until)
    WeakUntil(Formula, Formula),
    /// `a M b` (strong release)
    StrongRelease(Formula, Formula),
}

pub struct Node {
    kind: Kind,
    id: u64,
    size: u32,
}

impl Drop for Node {
    fn drop(&mut self) {
        // Remove our entry unless it was already replaced by a live node.
        // Fields (children) drop after this returns, with the lock released.
        if let Ok(mut t) = table().lock()
            && let Some(w) = t.nodes.get(&self.kind)
            && w.strong_count() == 0
        {
            t.nodes.remove(&self.kind);
        }
    }
}

/// A fast non-cryptographic hasher (FxHash's multiply-rotate) for maps keyed
/// by formulas, whose hash is just their id: SipHash showed up as the top
/// cost of the simplifier's memo tables.
#[derive(Default, Clone, Copy)]
pub struct FxHasher(u64);

const FX_K: u64 = 0x517c_c1b7_2722_0a95;

impl Hasher for FxHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut w = [0u8; 8];
            w[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(w));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(FX_K);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
    fn write_u8(&mut self, x: u8) {
        self.write_u64(u64::from(x));
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// `HashMap` with [`FxHasher`].
pub type FxHashMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;

struct Table {
    nodes: FxHashMap<Kind, Weak<Node>>,
    next_id: u64,
}

fn table() -> &'static Mutex<Table> {
    static TABLE: OnceLock<Mutex<Table>> = OnceLock::new();
    TABLE.get_or_init(|| {
        Mutex::new(Table {
            nodes: FxHashMap::default(),
            next_id: 0,
        })
    })
}

fn intern(kind: Kind) -> Formula {
    // Saturating: `<->`/`xor` expansion shares subtrees, so the tree size
    // (not the DAG size) can exceed any integer.
    let size = kind
        .children()
        .iter()
        .fold(1u32, |acc, c| acc.saturating_add(c.0.size));
    let mut t = table().lock().unwrap_or_else(|e| e.into_inner());
    if let Some(node) = t.nodes.get(&kind).and_then(Weak::upgrade) {
        drop(t);
        // `kind` (and the operand references it holds) drops here, unlocked.
        return Formula(node);
    }
    let id = t.next_id;
    t.next_id += 1;
    let node = Arc::new(Node {
        kind: kind.clone(),
        id,
        size,
    });
    t.nodes.insert(kind, Arc::downgrade(&node));
    drop(t);
    Formula(node)
}

impl Kind {
    /// Operands, left to right.
    pub fn children(&self) -> Vec<&Formula> {
        match self {
            Kind::True | Kind::False | Kind::Ap(_) => vec![],
            Kind::Not(a) | Kind::Next(a) | Kind::Finally(a) | Kind::Globally(a) => vec![a],
            Kind::And(v) | Kind::Or(v) => v.iter().collect(),
            Kind::Xor(a, b)
            | Kind::Implies(a, b)
            | Kind::Equiv(a, b)
            | Kind::Until(a, b)
            | Kind::Release(a, b)
            | Kind::WeakUntil(a, b)
            | Kind::StrongRelease(a, b) => vec![a, b],
        }
    }
}

impl Formula {
    pub fn tt() -> Formula {
        intern(Kind::True)
    }
    pub fn ff() -> Formula {
        intern(Kind::False)
    }
    pub fn constant(b: bool) -> Formula {
        if b { Formula::tt() } else { Formula::ff() }
    }
    pub fn ap(name: &str) -> Formula {
        intern(Kind::Ap(Arc::from(name)))
    }
    #[allow(clippy::should_implement_trait)] // a constructor, named like its siblings
    pub fn not(a: Formula) -> Formula {
        intern(Kind::Not(a))
    }
    /// Conjunction of `ops`; nested conjunctions are flattened. One operand is
    /// returned as is; none gives `true`.
    pub fn and(ops: Vec<Formula>) -> Formula {
        Self::nary(ops, true)
    }
    /// Disjunction of `ops`; nested disjunctions are flattened. One operand is
    /// returned as is; none gives `false`.
    pub fn or(ops: Vec<Formula>) -> Formula {
        Self::nary(ops, false)
    }
    fn nary(ops: Vec<Formula>, conj: bool) -> Formula {
        let mut flat = Vec::with_capacity(ops.len());
        for f in ops {
            match (f.kind(), conj) {
                (Kind::And(v), true) | (Kind::Or(v), false) => flat.extend(v.iter().cloned()),
                _ => flat.push(f),
            }
        }
        match flat.len() {
            0 => Formula::constant(conj),
            1 => flat.pop().expect("one operand"),
            _ if conj => intern(Kind::And(flat)),
            _ => intern(Kind::Or(flat)),
        }
    }
    pub fn and2(a: Formula, b: Formula) -> Formula {
        Formula::and(vec![a, b])
    }
    pub fn or2(a: Formula, b: Formula) -> Formula {
        Formula::or(vec![a, b])
    }
    pub fn xor(a: Formula, b: Formula) -> Formula {
        intern(Kind::Xor(a, b))
    }
    pub fn implies(a: Formula, b: Formula) -> Formula {
        intern(Kind::Implies(a, b))
    }
    pub fn equiv(a: Formula, b: Formula) -> Formula {
        intern(Kind::Equiv(a, b))
    }
    pub fn next(a: Formula) -> Formula {
        intern(Kind::Next(a))
    }
    pub fn finally(a: Formula) -> Formula {
        intern(Kind::Finally(a))
    }
    pub fn globally(a: Formula) -> Formula {
        intern(Kind::Globally(a))
    }
    pub fn until(a: Formula, b: Formula) -> Formula {
        intern(Kind::Until(a, b))
    }
    pub fn release(a: Formula, b: Formula) -> Formula {
        intern(Kind::Release(a, b))
    }
    pub fn weak_until(a: Formula, b: Formula) -> Formula {
        intern(Kind::WeakUntil(a, b))
    }
    pub fn strong_release(a: Formula, b: Formula) -> Formula {
        intern(Kind::StrongRelease(a, b))
    }

    /// The top operator and operands.
    pub fn kind(&self) -> &Kind {
        &self.0.kind
    }

    /// Unique id of this formula while it is alive (stable order key).
    pub fn id(&self) -> u64 {
        self.0.id
    }

    /// Number of nodes of the syntax tree (shared subtrees counted each time).
    pub fn size(&self) -> usize {
        self.0.size as usize
    }

    /// Operands, left to right.
    pub fn children(&self) -> Vec<&Formula> {
        self.0.kind.children()
    }

    /// The AP name when this is an atomic proposition.
    pub fn as_ap(&self) -> Option<&str> {
        match &self.0.kind {
            Kind::Ap(n) => Some(n),
            _ => None,
        }
    }

    /// Names of the APs occurring in the formula, sorted and without duplicates.
    /// Visits each shared subformula once (linear in the DAG, not the tree).
    pub fn aps(&self) -> Vec<String> {
        let mut out = std::collections::BTreeSet::new();
        let mut seen = std::collections::HashSet::<u64, BuildHasherDefault<FxHasher>>::default();
        let mut stack = vec![self];
        while let Some(f) = stack.pop() {
            if !seen.insert(f.id()) {
                continue;
            }
            if let Some(n) = f.as_ap() {
                out.insert(n.to_string());
            }
            stack.extend(f.children());
        }
        out.into_iter().collect()
    }
}

impl PartialEq for Formula {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}
impl Eq for Formula {}

impl Hash for Formula {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.0.id.hash(state)
    }
}

impl PartialOrd for Formula {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Formula {
    /// Order by creation id: stable within a process, cheap, arbitrary.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.id.cmp(&other.0.id)
    }
}

impl fmt::Debug for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.0.kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_shares_nodes() {
        let a = Formula::ap("a");
        let f1 = Formula::until(a.clone(), Formula::globally(Formula::ap("b")));
        let f2 = Formula::until(Formula::ap("a"), Formula::globally(Formula::ap("b")));
        assert_eq!(f1, f2);
        assert!(Arc::ptr_eq(&f1.0, &f2.0));
        assert_ne!(f1, Formula::until(Formula::ap("b"), Formula::globally(a)));
        assert_eq!(f1.size(), 4);
    }

    #[test]
    fn nary_flattens_and_handles_units() {
        let (a, b, c) = (Formula::ap("a"), Formula::ap("b"), Formula::ap("c"));
        let f = Formula::and(vec![Formula::and2(a.clone(), b.clone()), c.clone()]);
        assert_eq!(f.children().len(), 3);
        assert_eq!(Formula::and(vec![]), Formula::tt());
        assert_eq!(Formula::or(vec![a.clone()]), a);
        assert_eq!(f.aps(), vec!["a", "b", "c"]);
    }

    #[test]
    fn dropped_formulas_leave_the_table() {
        let key = Kind::Ap(Arc::from("only_in_this_test"));
        {
            let _f = Formula::next(Formula::ap("only_in_this_test"));
            assert!(table().lock().unwrap().nodes.contains_key(&key));
        }
        assert!(!table().lock().unwrap().nodes.contains_key(&key));
    }
}
