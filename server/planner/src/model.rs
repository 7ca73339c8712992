//! The compiled, immutable planner model: automaton + AP partition + plan tables.
//!
//! Owns: compiling a Büchi automaton for a declared partition of its APs into
//! uncontrollable (σ_u, environment) and controllable (σ_c, robot behaviours)
//! propositions, and precomputing, for every σ_u valuation, the paper's
//! `Graph(B, σ_u)` filtered to one-hot controllable letters (Assumption 1) and
//! the shortest plans on it. Must not hold per-run state (that is
//! [`crate::PlannerState`]); one model is shared by any number of runs.
//!
//! # Plan tables
//! For each σ_u valuation `e` (dense index over the uncontrollables the
//! automaton mentions) and each state `q`, the filtered graph `G_e` has an edge
//! `q → d` when some *slot* `s` (idle = all controllables false, or exactly one
//! controllable true) makes the letter `σ_u | onehot(s)` satisfy the label.
//! An accepting state is a *target* when it lies on a cycle of `G_e`. Tables:
//! - `dist[e][q]`: BFS length of the shortest path from `q` to a target;
//! - `prefix_move[e][q][r]`: the first move of such a path, given running slot `r`;
//! - per (e, target `a`): `cycle_dist[q]` (distance to `a`) and `cycle_move[q][r]`
//!   (the next move towards `a`; at `a` itself, the first edge of a shortest
//!   cycle through `a`, of any length, not only self-loops).
//!
//! A plan (lasso) is read off the tables by following moves, which makes a
//! replan a few table lookups and no search.
//!
//! # Tie-breaking (deterministic, documented)
//! Among the moves that keep the path shortest, prefer: (1) the idle slot when
//! the edge allows every controllable false (a robot that need not act holds,
//! the explicit "idle"); (2) the running behaviour (no needless switch);
//! (3) the lowest controllable index in declaration order; (4) the lowest
//! destination state.

use rtlplan_automaton::{Automaton, StateId, Valuation};

use crate::error::PlannerError;
use crate::game::counting_strategy::CountingStrategy;
use crate::game::lag::LagStrategy;
use crate::game::strategy::StrategyTable;

/// Largest number of uncontrollables the automaton may mention (2^16 tables).
pub const MAX_UNCONTROLLABLE: usize = 16;
/// Largest number of controllables (slot masks are `u64`; slot 0 is idle).
pub const MAX_CONTROLLABLE: usize = 63;
/// Budget on table entries (moves), to fail clearly instead of exhausting memory.
pub const MAX_TABLE_ENTRIES: usize = 1 << 24;

pub(crate) const NONE: u32 = u32::MAX;

/// What the robot is told to do.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum PlannedBehaviour {
    /// Execute controllable `i` (index into [`PlannerModel::controllables`]).
    Run(usize),
    /// The planned edge allows every controllable false: do nothing in particular.
    Idle,
    /// No plan (deadlock): keep the robot in its safe hold.
    Hold,
}

/// A move of a plan table: go to `next` with slot `slot` (0 idle, i+1 controllable i).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) struct Move {
    pub next: StateId,
    pub slot: u16,
}

impl Move {
    pub(crate) const NONE: Move = Move {
        next: NONE,
        slot: 0,
    };
}

/// The compiled planner model. Cheap to share (`Arc`) between runs.
#[derive(Clone, Debug)]
pub struct PlannerModel {
    aut: Automaton,
    uncontrollable: Vec<String>,
    controllable: Vec<String>,
    /// AP bit of each declared uncontrollable (0 when the automaton lacks it).
    u_bit: Vec<u64>,
    /// AP bit of each declared controllable (0 when the automaton lacks it).
    c_bit: Vec<u64>,
    /// AP indices of the uncontrollables the automaton has: env-index bit i is `u_aps[i]`.
    u_aps: Vec<usize>,
    u_mask: u64,
    c_mask: u64,
    /// Number of slots: idle + one per controllable.
    slots: usize,
    n: usize,
    /// Reachable from the initial state with letters of at most one controllable.
    reachable: Vec<bool>,
    dist: Vec<u32>,
    prefix_move: Vec<Move>,
    /// `[e*n + a]` → cycle table id when `a` is a target under `e`.
    cycle_of: Vec<u32>,
    cycle_dist: Vec<u32>,
    cycle_move: Vec<Move>,
    cycle_target: Vec<StateId>,
    /// The robot's winning strategy, when attached ([`PlannerModel::set_strategy`]).
    strategy: Option<StrategyTable>,
    /// The robot's bounded-synthesis strategy, when attached
    /// ([`PlannerModel::set_counting_strategy`]).
    counting: Option<CountingStrategy>,
    /// The robot's strategy in the measurement-lag game, when attached
    /// ([`PlannerModel::set_lag_strategy`]); only runs in measured mode use it.
    lag: Option<LagStrategy>,
    /// The parity game's strategy ([`PlannerModel::set_parity_strategy`]).
    parity: Option<Box<crate::game::parity_strategy::ParityStrategy>>,
    /// Groups of uncontrollables at most one of which is true at a time (AP
    /// bit masks), an assumption of the game ([`PlannerModel::set_exclusive_groups`]).
    exclusive: Vec<Valuation>,
}

fn index_of(aut: &Automaton, name: &str) -> Option<usize> {
    aut.ap_index(name)
}

impl PlannerModel {
    /// Compile `aut` for the declared partition. Every automaton AP must be
    /// declared exactly once; declared names the automaton lacks are allowed
    /// (they never matter, which [`crate::analyze`] reports).
    pub fn new(
        aut: Automaton,
        uncontrollable: &[&str],
        controllable: &[&str],
    ) -> Result<PlannerModel, PlannerError> {
        let mut seen = std::collections::HashSet::new();
        for name in uncontrollable.iter().chain(controllable) {
            if !seen.insert(*name) {
                return Err(PlannerError::DeclaredTwice(name.to_string()));
            }
        }
        for ap in &aut.aps {
            if !seen.contains(ap.as_str()) {
                return Err(PlannerError::Undeclared(ap.clone()));
            }
        }
        if controllable.len() > MAX_CONTROLLABLE {
            return Err(PlannerError::TooLarge(format!(
                "{} controllables, at most {MAX_CONTROLLABLE}",
                controllable.len()
            )));
        }
        let u_aps: Vec<usize> = uncontrollable
            .iter()
            .filter_map(|u| index_of(&aut, u))
            .collect();
        if u_aps.len() > MAX_UNCONTROLLABLE {
            return Err(PlannerError::TooLarge(format!(
                "{} uncontrollables in the automaton, at most {MAX_UNCONTROLLABLE}",
                u_aps.len()
            )));
        }
        let bit = |name: &&str| index_of(&aut, name).map_or(0, |i| 1u64 << i);
        let u_bit: Vec<u64> = uncontrollable.iter().map(bit).collect();
        let c_bit: Vec<u64> = controllable.iter().map(bit).collect();
        let n = aut.num_states();
        let slots = controllable.len() + 1;
        let envs = 1usize << u_aps.len();
        if envs.saturating_mul(n).saturating_mul(slots) > MAX_TABLE_ENTRIES {
            return Err(PlannerError::TooLarge(format!(
                "plan tables of {envs} σ_u valuations x {n} states x {slots} slots exceed {MAX_TABLE_ENTRIES} entries"
            )));
        }
        let mut m = PlannerModel {
            u_mask: u_bit.iter().fold(0, |a, b| a | b),
            c_mask: c_bit.iter().fold(0, |a, b| a | b),
            aut,
            uncontrollable: uncontrollable.iter().map(|s| s.to_string()).collect(),
            controllable: controllable.iter().map(|s| s.to_string()).collect(),
            u_bit,
            c_bit,
            u_aps,
            slots,
            n,
            reachable: Vec::new(),
            dist: vec![NONE; envs * n],
            prefix_move: vec![Move::NONE; envs * n * slots],
            cycle_of: vec![NONE; envs * n],
            cycle_dist: Vec::new(),
            cycle_move: Vec::new(),
            cycle_target: Vec::new(),
            strategy: None,
            counting: None,
            lag: None,
            parity: None,
            exclusive: Vec::new(),
        };
        let mut any_edge = vec![Vec::new(); n];
        for (q, s) in m.aut.states.iter().enumerate() {
            any_edge[q] = vec![false; s.edges.len()];
        }
        for e in 0..envs {
            m.build_env(e, &mut any_edge)?;
        }
        // One-hot reachability over the union of the filtered graphs.
        m.reachable = m.reach(&|q, k| any_edge[q][k]);
        Ok(m)
    }

    /// States reachable from the initial state over the edges `usable(state, edge index)`.
    fn reach(&self, usable: &dyn Fn(usize, usize) -> bool) -> Vec<bool> {
        let mut reach = vec![false; self.n];
        let mut stack = vec![self.aut.initial];
        reach[self.aut.initial as usize] = true;
        while let Some(q) = stack.pop() {
            for (k, edge) in self.aut.states[q as usize].edges.iter().enumerate() {
                if usable(q as usize, k) && !reach[edge.dst as usize] {
                    reach[edge.dst as usize] = true;
                    stack.push(edge.dst);
                }
            }
        }
        reach
    }

    /// Slot mask of edge `k` of `q` under env valuation `base`: bit s when slot s enables it.
    pub(crate) fn slot_mask(&self, q: usize, k: usize, base: Valuation) -> u64 {
        let label = &self.aut.states[q].edges[k].label;
        let mut mask = 0u64;
        for s in 0..self.slots {
            if label.eval(base | self.slot_letter(s as u16)) {
                mask |= 1 << s;
            }
        }
        mask
    }

    /// Tables for env index `e`.
    fn build_env(&mut self, e: usize, any_edge: &mut [Vec<bool>]) -> Result<(), PlannerError> {
        let n = self.n;
        let base = self.env_valuation(e);
        // Filtered graph with slot masks, and its reverse.
        let mut fwd: Vec<Vec<(StateId, u64)>> = vec![Vec::new(); n];
        let mut rev: Vec<Vec<StateId>> = vec![Vec::new(); n];
        for (q, flags) in any_edge.iter_mut().enumerate() {
            for (k, flag) in flags.iter_mut().enumerate() {
                let mask = self.slot_mask(q, k, base);
                if mask != 0 {
                    let d = self.aut.states[q].edges[k].dst;
                    fwd[q].push((d, mask));
                    rev[d as usize].push(q as StateId);
                    *flag = true;
                }
            }
        }
        let bfs = |sources: &[StateId], dist: &mut [u32]| {
            let mut queue: std::collections::VecDeque<StateId> = sources.iter().copied().collect();
            for &s in sources {
                dist[s as usize] = 0;
            }
            while let Some(q) = queue.pop_front() {
                for &p in &rev[q as usize] {
                    if dist[p as usize] == NONE {
                        dist[p as usize] = dist[q as usize] + 1;
                        queue.push_back(p);
                    }
                }
            }
        };
        let mut targets = Vec::new();
        let mut dist_a = vec![NONE; n];
        for a in 0..n {
            if !self.aut.states[a].accepting {
                continue;
            }
            dist_a.fill(NONE);
            bfs(&[a as StateId], &mut dist_a);
            if !fwd[a].iter().any(|&(d, _)| dist_a[d as usize] != NONE) {
                continue; // not on a cycle of G_e
            }
            let cid = self.cycle_target.len();
            if (cid + 1) * n * self.slots + self.prefix_move.len() > MAX_TABLE_ENTRIES {
                return Err(PlannerError::TooLarge(format!(
                    "accepting-cycle tables exceed {MAX_TABLE_ENTRIES} entries"
                )));
            }
            self.cycle_target.push(a as StateId);
            self.cycle_of[e * n + a] = cid as u32;
            self.cycle_dist.extend_from_slice(&dist_a);
            for q in 0..n {
                for r in 0..self.slots {
                    let mv = if dist_a[q] == NONE {
                        Move::NONE
                    } else {
                        best_move(&fwd[q], &dist_a, r)
                    };
                    self.cycle_move.push(mv);
                }
            }
            targets.push(a as StateId);
        }
        let dist = &mut self.dist[e * n..(e + 1) * n];
        bfs(&targets, dist);
        for q in 0..n {
            if dist[q] == NONE || dist[q] == 0 {
                continue;
            }
            for r in 0..self.slots {
                self.prefix_move[(e * n + q) * self.slots + r] = best_move(&fwd[q], dist, r);
            }
        }
        Ok(())
    }

    /// The automaton the model was compiled from.
    pub fn automaton(&self) -> &Automaton {
        &self.aut
    }

    pub fn uncontrollables(&self) -> &[String] {
        &self.uncontrollable
    }

    pub fn controllables(&self) -> &[String] {
        &self.controllable
    }

    pub fn num_states(&self) -> usize {
        self.n
    }

    /// Number of distinct σ_u valuations the tables distinguish (2^k, k the
    /// uncontrollables the automaton mentions).
    pub fn num_envs(&self) -> usize {
        1 << self.u_aps.len()
    }

    /// Is `q` reachable from the initial state by letters with at most one controllable true
    /// (and, with exclusive groups, σ_u the environment can produce)?
    pub fn is_reachable(&self, q: StateId) -> bool {
        self.reachable[q as usize]
    }

    /// AP bits of the uncontrollables (the part of a letter σ_u owns).
    pub fn uncontrollable_mask(&self) -> u64 {
        self.u_mask
    }

    /// AP bits of the controllables.
    pub fn controllable_mask(&self) -> u64 {
        self.c_mask
    }

    /// σ_u as automaton-AP bits from one bool per declared uncontrollable.
    pub fn env_from_bools(&self, values: &[bool]) -> Valuation {
        self.u_bit
            .iter()
            .zip(values)
            .fold(0, |v, (b, &on)| if on { v | b } else { v })
    }

    /// σ_u from a bit per declared uncontrollable (bit i = `uncontrollables()[i]`).
    pub fn env_from_declared_bits(&self, bits: u64) -> Valuation {
        (0..self.u_bit.len())
            .filter(|i| bits >> i & 1 == 1)
            .fold(0, |v, i| v | self.u_bit[i])
    }

    /// The letter's controllable part for a behaviour (idle and hold: all false).
    pub fn behaviour_letter(&self, b: PlannedBehaviour) -> Valuation {
        match b {
            PlannedBehaviour::Run(i) => self.c_bit[i],
            PlannedBehaviour::Idle | PlannedBehaviour::Hold => 0,
        }
    }

    /// Attach (or drop) the robot's winning strategy: from then on runs follow
    /// it from every winning (state, σ_u) and report `guaranteed` (see
    /// [`crate::state`]). Build it with [`StrategyTable::new`] from this model's
    /// [`crate::game::solve`].
    /// Attaching one drops a [`CountingStrategy`].
    pub fn set_strategy(&mut self, strategy: Option<StrategyTable>) {
        if strategy.is_some() {
            self.counting = None;
        }
        self.strategy = strategy;
    }

    /// Attach (or drop) the robot's bounded-synthesis strategy
    /// ([`crate::Method::BoundedRobot`]; build it with [`CountingStrategy::new`]
    /// from the solve's `robot_game`): runs then keep a counting node and take
    /// only safe slots while it is safe (see [`crate::state`]). Attaching one
    /// drops a [`StrategyTable`].
    pub fn set_counting_strategy(&mut self, counting: Option<CountingStrategy>) {
        if counting.is_some() {
            self.strategy = None;
        }
        self.counting = counting;
    }

    /// Attach (or drop) the robot's strategy in the measurement-lag game
    /// ([`crate::game::lag`]): runs in measured mode
    /// ([`crate::PlannerState::set_measured`], the runtime's sessions) then
    /// command its behaviours and report `guaranteed` while they follow it.
    /// Independent of the Mealy strategies above.
    pub fn set_lag_strategy(&mut self, lag: Option<LagStrategy>) {
        self.lag = lag;
    }

    /// The attached measurement-lag strategy.
    #[inline]
    pub fn lag_strategy(&self) -> Option<&LagStrategy> {
        self.lag.as_ref()
    }

    /// Declare groups of uncontrollables of which the environment sets at most
    /// one at a time (a scenario's exclusive groups: setting one member clears
    /// the others). The game ([`crate::game::solve`]) then never lets the
    /// environment play a σ_u with two members of a group: an assumption on
    /// the environment, exact because the session cannot produce such a σ_u.
    /// Names the model does not know are ignored (a group then constrains its
    /// known members). Set it before solving; the plan tables do not change, reachability
    /// ([`Self::is_reachable`]) does.
    pub fn set_exclusive_groups(&mut self, groups: &[Vec<String>]) {
        self.exclusive = groups
            .iter()
            .map(|g| {
                g.iter()
                    .filter_map(|name| self.uncontrollable.iter().position(|u| u == name))
                    .fold(0, |m, i| m | self.u_bit[i])
            })
            .filter(|m: &Valuation| m.count_ones() > 1)
            .collect();
        // Reachable with the letters the environment can produce (one-hot σ_c as always).
        let legal = self.env_legality();
        let usable = |q: usize, k: usize| {
            (0..self.num_envs())
                .any(|e| legal[e] && self.slot_mask(q, k, self.env_valuation(e)) != 0)
        };
        self.reachable = self.reach(&usable);
    }

    /// Whether the environment can produce σ_u index `e` (no exclusive group
    /// with two members true).
    pub fn env_legal(&self, e: usize) -> bool {
        let v = self.env_valuation(e);
        self.exclusive.iter().all(|g| (v & g).count_ones() <= 1)
    }

    /// [`Self::env_legal`] for every σ_u index.
    pub fn env_legality(&self) -> Vec<bool> {
        (0..self.num_envs()).map(|e| self.env_legal(e)).collect()
    }

    /// Whether exclusive groups restrict the environment.
    pub fn has_exclusive_groups(&self) -> bool {
        !self.exclusive.is_empty()
    }

    /// The attached bounded-synthesis strategy.
    #[inline]
    pub fn counting_strategy(&self) -> Option<&CountingStrategy> {
        self.counting.as_ref()
    }

    /// Attach (or drop) the parity game's strategy (the verdict came from
    /// [`crate::Method::ParityGame`]): runs then keep the parity automaton's
    /// state as memory, follow it on every letter they read (the DPA is
    /// complete, so any measured letter has a successor) and, while the robot
    /// wins from (DPA state, σ_u), take Algorithm 1's slot when it is
    /// progressive there, else the first progressive slot
    /// ([`crate::game::parity_strategy::ParityStrategy::pick`]).
    pub fn set_parity_strategy(
        &mut self,
        parity: Option<crate::game::parity_strategy::ParityStrategy>,
    ) {
        self.parity = parity.map(Box::new);
    }

    pub fn parity_strategy(&self) -> Option<&crate::game::parity_strategy::ParityStrategy> {
        self.parity.as_deref()
    }

    /// The attached strategy.
    #[inline]
    pub fn strategy(&self) -> Option<&StrategyTable> {
        self.strategy.as_ref()
    }

    /// Name of a behaviour: the controllable's name, `idle` or `hold`.
    pub fn behaviour_name(&self, b: PlannedBehaviour) -> &str {
        match b {
            PlannedBehaviour::Run(i) => &self.controllable[i],
            PlannedBehaviour::Idle => "idle",
            PlannedBehaviour::Hold => "hold",
        }
    }

    /// Dense table index of a σ_u valuation (automaton-AP bits; other bits ignored).
    #[inline]
    pub fn env_index(&self, sigma_u: Valuation) -> usize {
        let mut e = 0;
        for (i, &ap) in self.u_aps.iter().enumerate() {
            e |= ((sigma_u >> ap & 1) as usize) << i;
        }
        e
    }

    /// Names of the uncontrollables true in table index `e` (for reports).
    pub fn env_names(&self, e: usize) -> Vec<String> {
        let v = self.env_valuation(e);
        self.uncontrollable
            .iter()
            .filter(|u| self.aut.ap_index(u).is_some_and(|i| v >> i & 1 == 1))
            .cloned()
            .collect()
    }

    /// The σ_u valuation (automaton-AP bits) of a table index.
    pub fn env_valuation(&self, e: usize) -> Valuation {
        let mut v = 0;
        for (i, &ap) in self.u_aps.iter().enumerate() {
            if e >> i & 1 == 1 {
                v |= 1 << ap;
            }
        }
        v
    }

    #[inline]
    pub(crate) fn slot_letter(&self, slot: u16) -> Valuation {
        if slot == 0 {
            0
        } else {
            self.c_bit[slot as usize - 1]
        }
    }

    pub(crate) fn slots(&self) -> usize {
        self.slots
    }

    /// Slot of an observed controllable valuation: the one-hot controllable, or
    /// 0 (idle / no preference) when none or several are true.
    #[inline]
    pub(crate) fn slot_of(&self, sigma_c: Valuation) -> u16 {
        let c = sigma_c & self.c_mask;
        if c.count_ones() != 1 {
            return 0;
        }
        match self.c_bit.iter().position(|&b| b == c) {
            Some(i) => i as u16 + 1,
            None => 0,
        }
    }

    /// Slot of an observed controllable valuation when it is a robot move of
    /// the game (none or exactly one controllable true: 0 idle, `i + 1` for
    /// controllable `i`); `None` otherwise.
    #[inline]
    pub fn exact_slot_of(&self, sigma_c: Valuation) -> Option<u16> {
        let c = sigma_c & self.c_mask;
        match c.count_ones() {
            0 => Some(0),
            1 => self
                .c_bit
                .iter()
                .position(|&b| b == c)
                .map(|i| i as u16 + 1),
            _ => None,
        }
    }

    /// Shortest-path length from `q` to an accepting state on a cycle of `G_e`.
    #[inline]
    pub fn plan_distance(&self, e: usize, q: StateId) -> Option<u32> {
        let d = self.dist[e * self.n + q as usize];
        (d != NONE).then_some(d)
    }

    #[inline]
    pub(crate) fn prefix_move(&self, e: usize, q: StateId, r: u16) -> Move {
        self.prefix_move[(e * self.n + q as usize) * self.slots + r as usize]
    }

    #[inline]
    pub(crate) fn cycle_id(&self, e: usize, a: StateId) -> u32 {
        self.cycle_of[e * self.n + a as usize]
    }

    #[inline]
    pub(crate) fn cycle_move(&self, cid: u32, q: StateId, r: u16) -> Move {
        self.cycle_move[(cid as usize * self.n + q as usize) * self.slots + r as usize]
    }

    /// First move of the plan from `q` under `e` with running slot `r`, if any.
    #[inline]
    pub(crate) fn first_move(&self, e: usize, q: StateId, r: u16) -> Option<Move> {
        match self.plan_distance(e, q)? {
            0 => Some(self.cycle_move(self.cycle_id(e, q), q, r)),
            _ => Some(self.prefix_move(e, q, r)),
        }
    }

    /// Write the plan from `q` under env index `e` (running slot `r`) into
    /// `buf`, cleared first; no allocation (see [`PlanBuf::new`]). Returns
    /// false (buffers empty) when there is no plan.
    pub(crate) fn write_plan(
        &self,
        e: usize,
        mut q: StateId,
        mut r: u16,
        buf: &mut PlanBuf,
    ) -> bool {
        buf.clear();
        if self.plan_distance(e, q).is_none() {
            return false;
        }
        buf.prefix.push(q);
        while self.dist[e * self.n + q as usize] > 0 {
            let m = self.prefix_move(e, q, r);
            buf.prefix_slots.push(m.slot);
            buf.prefix.push(m.next);
            q = m.next;
            r = m.slot;
        }
        let a = q;
        let cid = self.cycle_id(e, a);
        buf.cycle.push(a);
        loop {
            let m = self.cycle_move(cid, q, r);
            buf.cycle_slots.push(m.slot);
            buf.cycle.push(m.next);
            q = m.next;
            r = m.slot;
            if q == a {
                break;
            }
        }
        true
    }

    /// The plan (lasso) from `q` under σ_u, running behaviour `running`
    /// (`None`: no preference). Allocates; for tools, tests and the analysis.
    pub fn plan(&self, sigma_u: Valuation, q: StateId, running: Option<usize>) -> Option<Lasso> {
        let e = self.env_index(sigma_u);
        let r = running.map_or(0, |i| i as u16 + 1);
        let mut buf = PlanBuf::new(self.n);
        if !self.write_plan(e, q, r, &mut buf) {
            return None;
        }
        Some(Lasso {
            prefix_behaviours: buf
                .prefix_slots
                .iter()
                .map(|&s| slot_behaviour(s))
                .collect(),
            cycle_behaviours: buf.cycle_slots.iter().map(|&s| slot_behaviour(s)).collect(),
            prefix: buf.prefix,
            cycle: buf.cycle,
        })
    }
}

/// A plan in slot form: states and one slot per edge, for prefix and cycle.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub(crate) struct PlanBuf {
    pub prefix: Vec<StateId>,
    pub prefix_slots: Vec<u16>,
    pub cycle: Vec<StateId>,
    pub cycle_slots: Vec<u16>,
}

impl PlanBuf {
    /// Buffers big enough for any plan of an `n`-state automaton (each part
    /// visits a state at most once, plus the closing state).
    pub fn new(n: usize) -> PlanBuf {
        PlanBuf {
            prefix: Vec::with_capacity(n + 1),
            prefix_slots: Vec::with_capacity(n + 1),
            cycle: Vec::with_capacity(n + 1),
            cycle_slots: Vec::with_capacity(n + 1),
        }
    }

    pub fn clear(&mut self) {
        self.prefix.clear();
        self.prefix_slots.clear();
        self.cycle.clear();
        self.cycle_slots.clear();
    }
}

/// The slot of a behaviour (idle and hold: 0, the idle letter).
pub(crate) fn behaviour_slot(b: PlannedBehaviour) -> u16 {
    match b {
        PlannedBehaviour::Run(i) => i as u16 + 1,
        PlannedBehaviour::Idle | PlannedBehaviour::Hold => 0,
    }
}

pub(crate) fn slot_behaviour(slot: u16) -> PlannedBehaviour {
    if slot == 0 {
        PlannedBehaviour::Idle
    } else {
        PlannedBehaviour::Run(slot as usize - 1)
    }
}

/// A planned lasso: `prefix` from the state to an accepting state (both
/// included), `cycle` from that state back to itself; one behaviour per edge.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct Lasso {
    pub prefix: Vec<StateId>,
    pub prefix_behaviours: Vec<PlannedBehaviour>,
    pub cycle: Vec<StateId>,
    pub cycle_behaviours: Vec<PlannedBehaviour>,
}

impl Lasso {
    /// The behaviour on the first planned edge.
    pub fn first_behaviour(&self) -> PlannedBehaviour {
        self.prefix_behaviours
            .first()
            .or(self.cycle_behaviours.first())
            .copied()
            .unwrap_or(PlannedBehaviour::Hold)
    }
}

/// Tie-break rank of slot `s` given running slot `r` (lower is preferred).
#[inline]
pub(crate) fn rank(s: u16, r: u16) -> (u8, u16) {
    let class = if s == 0 {
        0
    } else if s == r {
        1
    } else {
        2
    };
    (class, s)
}

/// The preferred move out of a state along `fwd` edges towards `dist` 0:
/// minimal `dist[dst]`, then the tie-break order of the module doc.
fn best_move(fwd: &[(StateId, u64)], dist: &[u32], r: usize) -> Move {
    let r = r as u16;
    type Key = (u32, (u8, u16), StateId);
    let mut best: Option<(Key, Move)> = None;
    for &(d, mask) in fwd {
        let dd = dist[d as usize];
        if dd == NONE {
            continue;
        }
        let mut m = mask;
        while m != 0 {
            let s = m.trailing_zeros() as u16;
            m &= m - 1;
            let key = (dd, rank(s, r), d);
            if best.is_none_or(|(k, _)| key < k) {
                best = Some((key, Move { next: d, slot: s }));
            }
        }
    }
    best.map_or(Move::NONE, |(_, m)| m)
}
