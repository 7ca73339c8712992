//! The small mutable planner state of one run, stepped every tick.
//!
//! Owns: the set of automaton states consistent with the observed word, the
//! committed state the plan runs from, the current plan (prefix + cycle, in
//! buffers allocated once) and the progress index. Must not modify the model;
//! [`PlannerState::step`] and [`PlannerState::choose`] allocate nothing.
//!
//! # Algorithm 1, made total
//! Each tick `k` the letter `[σ_c(k), σ_u(k)]` is read (paper line 5), then:
//! - σ_u changed (or first tick): replan from the current state (lines 6-8);
//! - otherwise, if the automaton took the planned edge, advance the progress
//!   index (lines 10-11); if it stayed where it was, keep the plan (the paper's
//!   `s = s'` case); if it moved anywhere else, replan (the paper does not);
//! - no plan from any consistent state: [`Status::Deadlock`], behaviour
//!   [`PlannedBehaviour::Hold`];
//! - the letter has no transition at all (the observed word already violates
//!   the specification): [`Status::Violation`]; the state is kept, as if the
//!   letter had not happened, and the planner replans from it (recovery; the
//!   word read so far is then not a model of the specification).
//!
//! # Nondeterministic automata
//! Never "first matching edge": the state keeps the *set* of automaton states
//! reachable on the observed word (subset construction, one bitset step per
//! tick) and a *committed* member of it. While the planned edge is taken, the
//! committed state follows the plan; otherwise the planner recommits to the
//! member of the set with the shortest plan (ties: lowest state number).
//! Why this preserves satisfaction: every member of the set is the end of a run
//! prefix of the automaton on the word read so far. Once σ_u stops changing,
//! the planner commits once and from then on the letters it asks for are
//! exactly the plan's, so the committed run continues along the plan's lasso
//! forever; that run prefix plus the lasso is an accepting run on the whole
//! word, so the word satisfies the specification, whichever run the other
//! members of the set would have taken.
//!
//! # With a winning strategy (beyond the paper)
//! When the model carries a [`crate::StrategyTable`] (see [`crate::game`]),
//! the plan from a committed state `q` under σ_u index `e` where the robot
//! wins `(q, e)` is the strategy's walk under constant σ_u (closed at the first
//! repeated (state, running slot)), and [`PlannerState::choose`] answers the
//! strategy's move for the σ_u just observed. After a tick whose letter carried
//! the strategy's slot, the committed state is the strategy's destination (on a
//! nondeterministic automaton: the run the strategy resolved). Recommitting
//! prefers winning members of the set (lowest attractor level). So in the
//! Mealy loop (choose, then step with the chosen behaviour), every tick from a
//! winning position takes a progress move and the run is accepting whatever
//! the environment does; [`StepOutput::guaranteed`] says whether the current
//! plan is the strategy's (false: "outside guarantees", Algorithm 1 as before).
//! With [`PlannerState::step`] alone the behaviour is decided one tick before
//! the σ_u it meets (Moore order), which the Mealy game does not cover: that is
//! measured mode's job (below).
//!
//! # Measured mode: sessions (beyond the paper)
//! A session reads measured σ_c: the proposition of the behaviour returned on the
//! previous tick, once that behaviour is done, else none. With
//! [`PlannerState::set_measured`] on, [`PlannerState::step`] follows the
//! measurement-lag strategy the model carries ([`crate::game::lag`]): it keeps
//! that game's memory (the position (state, command) or a counting function),
//! updated by the letter actually read, returns the behaviour computed as
//! above whenever it is a good move of the lag game and the lag strategy's
//! otherwise, and reports `guaranteed` exactly while the run is within the
//! lag game's winning region (so "outside guarantees" in a session means
//! that). The exact method's positions are memoryless, so a run that left
//! them is back within guarantees at the first winning position it reaches,
//! unless a letter without transition was read since the reset.
//!
//! # With a bounded-synthesis strategy (beyond the paper)
//! When the model carries a [`crate::game::counting_strategy::CountingStrategy`]
//! (the verdict came from the robot's counting game on the negation, e.g. a
//! specification with liveness assumptions, which has no deterministic Büchi
//! automaton), the run also keeps the game's node: the counting function of
//! the negation's automaton on the word so far, updated from each tick's
//! observed (σ_u, slot). While the node is safe, [`PlannerState::choose`] and
//! the behaviour [`PlannerState::step`] returns are Algorithm 1's when that
//! slot keeps the node safe (σ_u assumed unchanged for `step`), else the first
//! safe slot in the tie-break order, and the output is `guaranteed`. The
//! automaton states, plan and status are tracked as without a strategy: the
//! plan stays Algorithm 1's (a counting strategy has no walk over this
//! automaton's states: its memory is the negation's counting function), and
//! [`StepOutput::off_plan`] marks the ticks where the strategy's behaviour is
//! not the plan's next edge. A letter that leaves the safe
//! region (a σ_c the strategy did not pick, or several behaviours at once)
//! ends the guarantee for the rest of the run ("outside guarantees",
//! Algorithm 1 from then on) until [`PlannerState::reset`].
//!
//! # With a parity strategy (beyond the paper)
//! When the model carries a [`crate::game::parity_strategy::ParityStrategy`]
//! (only the parity game decided), the run also keeps the parity automaton's
//! state, stepped on every letter it reads (the DPA is complete). While the
//! robot wins (DPA state, σ_u), [`PlannerState::choose`] and the behaviour
//! [`PlannerState::step`] returns are Algorithm 1's when its slot is
//! *progressive* there (keeps the play winning and the progress measure
//! descending) or affordable with the run's credit (a tuple of counters
//! paid on odd priorities, kept in a buffer allocated once), else the first
//! progressive slot in the tie-break order, and the output is `guaranteed`;
//! any mix of such slots wins. As with a
//! counting strategy, the plan shown stays Algorithm 1's and
//! [`StepOutput::off_plan`] marks the deviations.

use rtlplan_automaton::{StateId, Valuation};

use crate::game::lag::LagMemory;
use crate::game::strategy::StrategyTable;
use crate::model::{NONE, PlanBuf, PlannedBehaviour, PlannerModel, behaviour_slot, slot_behaviour};

/// What happened on a tick.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Status {
    /// The automaton took the planned edge, or stayed in the planned state.
    Following,
    /// σ_u changed, the automaton left the plan, or this is the first tick: new plan.
    Replanned,
    /// No accepting cycle is reachable under the current σ_u: hold.
    Deadlock,
    /// The observed letter has no transition: the state was kept and replanned from.
    Violation,
}

/// The planner's output for one tick.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct StepOutput {
    /// What to execute next.
    pub behaviour: PlannedBehaviour,
    /// The committed automaton state (the plan runs from it).
    pub state: StateId,
    pub status: Status,
    /// Edges of the current plan already taken (wraps inside the cycle).
    pub progress: usize,
    /// The plan is the winning strategy's (false: outside guarantees, or no strategy).
    pub guaranteed: bool,
    /// The behaviour is a counting strategy's choice and differs from the plan's next
    /// edge (the plan shown is Algorithm 1's; the strategy deviates from it here).
    pub off_plan: bool,
}

/// The current plan, borrowed from a [`PlannerState`].
#[derive(Clone, Copy, Debug)]
pub struct PlanView<'a> {
    /// From the state the plan was made at to an accepting state.
    pub prefix: &'a [StateId],
    /// From that accepting state back to itself.
    pub cycle: &'a [StateId],
    prefix_slots: &'a [u16],
    cycle_slots: &'a [u16],
    /// Edges already taken: `< prefix edges` in the prefix, then inside the cycle.
    pub progress: usize,
    /// The plan is the Büchi strategy's walk under constant σ_u (false: Algorithm 1's
    /// plan, also under a counting strategy, see [`StepOutput::off_plan`]).
    pub strategy_walk: bool,
}

impl PlanView<'_> {
    pub fn prefix_behaviours(&self) -> impl Iterator<Item = PlannedBehaviour> + '_ {
        self.prefix_slots.iter().map(|&s| slot_behaviour(s))
    }

    pub fn cycle_behaviours(&self) -> impl Iterator<Item = PlannedBehaviour> + '_ {
        self.cycle_slots.iter().map(|&s| slot_behaviour(s))
    }
}

/// Per-run planner state (the "Data" to [`PlannerModel`]'s "Model").
/// Equality and hashing cover what determines future ticks (not the scratch
/// buffer or the last output): equal states step identically, which the
/// closed-loop analysis and tests use to close lasso words.
#[derive(Clone, Debug)]
pub struct PlannerState {
    set: Vec<u64>,
    next: Vec<u64>,
    committed: StateId,
    env: usize,
    has_env: bool,
    has_plan: bool,
    /// Slot observed on the last tick: the running behaviour for tie-breaks.
    running: u16,
    plan: PlanBuf,
    pos: usize,
    /// The current plan is the strategy's walk.
    guided: bool,
    /// Scratch for closing strategy walks: position + 1 per (state, slot).
    walk_seen: Vec<u32>,
    /// The bounded-synthesis strategy's node (`NONE`: none attached, or left).
    count: u32,
    /// Measured mode (sessions): σ_c is the last command's measured proposition.
    measured: bool,
    /// The measurement-lag strategy's memory (node `NONE`: none attached, or left).
    lag: LagMemory,
    /// A letter without transition was read since the reset: the word has no run,
    /// so no position can carry the lag guarantee again.
    lag_void: bool,
    /// The parity strategy's memory: the parity automaton's state (`NONE`:
    /// no parity strategy attached).
    dpa: u32,
    /// The parity strategy's credit (see
    /// [`crate::game::parity_strategy::ParityStrategy::pick_with_credit`]).
    credit: Vec<u32>,
    last: StepOutput,
}

impl PlannerState {
    fn key(&self) -> impl PartialEq + std::hash::Hash + '_ {
        let plan = self.has_plan.then_some(&self.plan);
        (
            &self.set,
            self.committed,
            self.has_env.then_some(self.env),
            plan,
            self.running,
            self.pos,
            self.guided,
            self.count,
            self.measured,
            self.lag,
            self.lag_void,
            (self.dpa, &self.credit),
        )
    }
}

impl PartialEq for PlannerState {
    fn eq(&self, other: &Self) -> bool {
        self.key() == other.key()
    }
}

impl Eq for PlannerState {}

impl std::hash::Hash for PlannerState {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.key().hash(h)
    }
}

impl PlannerState {
    /// A run at the initial state, before the first tick.
    pub fn new(model: &PlannerModel) -> PlannerState {
        let n = model.num_states();
        let words = n.div_ceil(64);
        let q0 = model.automaton().initial;
        // Strategy walks visit each (state, running slot) at most once.
        let cap = match model.strategy() {
            Some(st) => n * st.slots(),
            None => n,
        };
        let mut s = PlannerState {
            set: vec![0; words],
            next: vec![0; words],
            committed: q0,
            env: 0,
            has_env: false,
            has_plan: false,
            running: 0,
            plan: PlanBuf::new(cap),
            pos: 0,
            guided: false,
            walk_seen: vec![0; if model.strategy().is_some() { cap } else { 0 }],
            count: start_node(model),
            measured: false,
            lag: lag_start(model),
            lag_void: false,
            dpa: start_dpa(model),
            credit: start_credit(model),
            last: StepOutput {
                behaviour: PlannedBehaviour::Hold,
                state: q0,
                status: Status::Replanned,
                progress: 0,
                guaranteed: false,
                off_plan: false,
            },
        };
        s.set[q0 as usize / 64] = 1 << (q0 % 64);
        s
    }

    /// Back to the initial state, keeping the buffers.
    pub fn reset(&mut self, model: &PlannerModel) {
        let q0 = model.automaton().initial;
        self.set.fill(0);
        self.set[q0 as usize / 64] = 1 << (q0 % 64);
        self.committed = q0;
        self.has_env = false;
        self.has_plan = false;
        self.running = 0;
        self.pos = 0;
        self.guided = false;
        self.count = start_node(model);
        self.lag = lag_start(model);
        self.lag_void = false;
        self.dpa = start_dpa(model);
        if let Some(ps) = model.parity_strategy() {
            ps.full_credit(&mut self.credit);
        }
        self.plan.clear();
        self.last = StepOutput {
            behaviour: PlannedBehaviour::Hold,
            state: q0,
            status: Status::Replanned,
            progress: 0,
            guaranteed: false,
            off_plan: false,
        };
    }

    /// One tick: read the letter `[sigma_c, sigma_u]` (AP bits of the automaton;
    /// bits outside each part's mask are ignored), update the plan, and say
    /// what to execute next.
    pub fn step(
        &mut self,
        model: &PlannerModel,
        sigma_u: Valuation,
        sigma_c: Valuation,
    ) -> StepOutput {
        let letter =
            (sigma_u & model.uncontrollable_mask()) | (sigma_c & model.controllable_mask());
        let e = model.env_index(sigma_u);
        let r = model.slot_of(sigma_c);
        let (prev_committed, prev_running) = (self.committed, self.running);
        self.running = r;
        if let Some(cs) = model.counting_strategy() {
            self.count = match model.exact_slot_of(sigma_c) {
                Some(s) => cs.next(self.count, e, s),
                None => NONE,
            };
        }
        if let Some(ps) = model.parity_strategy() {
            let (t, p) = ps.game().dpa.step(self.dpa, letter);
            ps.spend(p, t, &mut self.credit);
            self.dpa = t;
        }
        let planned = if self.has_plan && self.has_env && self.env == e {
            let (from, to, _) = self.next_edge();
            Some((from, to))
        } else {
            None
        };
        let aut = model.automaton();
        self.next.fill(0);
        let (mut any, mut took_plan, mut stayed) = (false, false, false);
        for w in 0..self.set.len() {
            let mut bits = self.set[w];
            while bits != 0 {
                let q = (w * 64 + bits.trailing_zeros() as usize) as StateId;
                bits &= bits - 1;
                for edge in &aut.states[q as usize].edges {
                    if edge.label.eval(letter) {
                        let d = edge.dst as usize;
                        self.next[d / 64] |= 1 << (d % 64);
                        any = true;
                        if q == self.committed {
                            took_plan |= planned == Some((q, edge.dst));
                            stayed |= edge.dst == q;
                        }
                    }
                }
            }
        }
        self.env = e;
        self.has_env = true;
        let status = if !any {
            self.replan(model, e, r);
            Status::Violation
        } else if let Some(st) = model.strategy() {
            std::mem::swap(&mut self.set, &mut self.next);
            self.settle_guided(
                model,
                st,
                e,
                r,
                prev_committed,
                prev_running,
                took_plan,
                stayed && planned.is_some(),
            )
        } else {
            std::mem::swap(&mut self.set, &mut self.next);
            if took_plan {
                self.advance();
                Status::Following
            } else if stayed && planned.is_some() {
                Status::Following
            } else if self.replan(model, e, r) {
                Status::Replanned
            } else {
                Status::Deadlock
            }
        };
        let planned = self.next_behaviour();
        let pick = self
            .counting_pick(model, e, planned)
            .or_else(|| self.parity_pick(model, e, planned));
        let (mut behaviour, mut guaranteed) = match pick {
            Some(b) => (b, true),
            None => (planned, self.has_plan && self.guided),
        };
        if self.measured {
            if status == Status::Violation {
                self.lag.node = NONE;
                self.lag_void = true;
            }
            (behaviour, guaranteed) = self.lag_pick(model, e, sigma_c, prev_committed, behaviour);
        }
        self.last = StepOutput {
            behaviour,
            state: self.committed,
            status,
            progress: self.pos,
            guaranteed,
            off_plan: behaviour != planned,
        };
        self.last
    }

    /// Measured mode: the measurement-lag strategy's command for the letter just
    /// read (`preferred` when it keeps the guarantee) and whether the run is
    /// within its guarantee. `prev`: the committed state before the letter.
    #[inline]
    fn lag_pick(
        &mut self,
        model: &PlannerModel,
        e: usize,
        sigma_c: Valuation,
        prev: StateId,
        preferred: PlannedBehaviour,
    ) -> (PlannedBehaviour, bool) {
        let Some(ls) = model.lag_strategy() else {
            return (preferred, false);
        };
        if self.lag.node == NONE
            && !self.lag_void
            && let Some(mem) = ls.reenter(prev, self.lag.command)
        {
            self.lag = mem;
        }
        let measured = if model.env_legal(e) {
            model.exact_slot_of(sigma_c)
        } else {
            None
        };
        let slot = behaviour_slot(preferred);
        match ls.step(&mut self.lag, e, measured, slot) {
            Some(b) if b == slot => (preferred, true),
            Some(b) => (slot_behaviour(b), true),
            None => (preferred, false),
        }
    }

    /// Measured mode, for the runtime's sessions (default off): each letter's σ_c
    /// is the *measured* proposition of the behaviour this run returned on the
    /// previous tick (or none while it is not done), not a letter the robot picks
    /// within the tick. [`Self::step`] then commands the measurement-lag strategy's
    /// behaviour ([`crate::game::lag`]; Algorithm 1's or the Mealy strategy's
    /// whenever it keeps the guarantee) and [`StepOutput::guaranteed`] says
    /// whether the run is within the lag game's guarantee (false without a lag
    /// strategy). [`Self::choose`] and the Mealy loop are unchanged.
    pub fn set_measured(&mut self, on: bool) {
        self.measured = on;
    }

    /// With a counting strategy and a safe node: `algorithm1` when its slot
    /// keeps the node safe under `e`, else the first safe slot.
    #[inline]
    fn counting_pick(
        &self,
        model: &PlannerModel,
        e: usize,
        algorithm1: PlannedBehaviour,
    ) -> Option<PlannedBehaviour> {
        let cs = model.counting_strategy()?;
        cs.pick(self.count, e, behaviour_slot(algorithm1), self.running)
            .map(slot_behaviour)
    }

    /// With a parity strategy, while the robot wins (DPA state, `e`):
    /// `algorithm1` when its slot is progressive or affordable with the run's
    /// credit, else the first progressive slot in the tie-break order.
    #[inline]
    fn parity_pick(
        &self,
        model: &PlannerModel,
        e: usize,
        algorithm1: PlannedBehaviour,
    ) -> Option<PlannedBehaviour> {
        let ps = model.parity_strategy()?;
        ps.pick_with_credit(
            self.dpa,
            e,
            behaviour_slot(algorithm1),
            self.running,
            &self.credit,
        )
        .map(slot_behaviour)
    }

    /// The parity strategy still guarantees this run: attached and the robot
    /// wins from the current DPA state (false otherwise).
    pub fn parity_guaranteed(&self, model: &PlannerModel) -> bool {
        model
            .parity_strategy()
            .is_some_and(|ps| ps.game().win_state[self.dpa as usize])
    }

    /// The tick's outcome when a strategy is attached (the set is already stepped).
    #[allow(clippy::too_many_arguments)]
    fn settle_guided(
        &mut self,
        model: &PlannerModel,
        st: &StrategyTable,
        e: usize,
        r: u16,
        prev: StateId,
        prev_running: u16,
        took_plan: bool,
        stayed_on_plan: bool,
    ) -> Status {
        // The strategy's move for this tick's σ_u (what `choose` answered) was taken.
        if st.wins(prev, e) {
            let m = st.mv(prev, e, prev_running);
            if m.slot == r && self.contains(m.next) {
                if took_plan && self.guided {
                    self.advance();
                    return Status::Following;
                }
                self.committed = m.next;
                self.pos = 0;
                self.write_guided(st, e, m.next, r);
                return Status::Replanned;
            }
        }
        if (took_plan || stayed_on_plan) && (self.guided || !st.wins(self.next_state(took_plan), e))
        {
            if took_plan {
                self.advance();
            }
            return Status::Following;
        }
        if self.replan(model, e, r) {
            Status::Replanned
        } else {
            Status::Deadlock
        }
    }

    /// The committed state after a tick that took the plan (or stayed).
    fn next_state(&self, took_plan: bool) -> StateId {
        if took_plan {
            self.next_edge().1
        } else {
            self.committed
        }
    }

    /// Write the strategy's walk from `(q, e)` with running slot `r` as the
    /// plan: prefix up to the first repeated (state, slot), cycle from there.
    fn write_guided(&mut self, st: &StrategyTable, e: usize, q: StateId, r: u16) {
        let slots = st.slots();
        let b = &mut self.plan;
        b.clear();
        let (mut q, mut r) = (q, r);
        let (q0, r0) = (q, r);
        let entry = loop {
            let key = q as usize * slots + r as usize;
            if self.walk_seen[key] != 0 {
                break self.walk_seen[key] as usize - 1;
            }
            self.walk_seen[key] = b.prefix.len() as u32 + 1;
            b.prefix.push(q);
            let m = st.mv(q, e, r);
            b.prefix_slots.push(m.slot);
            q = m.next;
            r = m.slot;
        };
        // Reset the scratch along the walk.
        let (mut wq, mut wr) = (q0, r0);
        for i in 0..b.prefix.len() {
            self.walk_seen[wq as usize * slots + wr as usize] = 0;
            wr = b.prefix_slots[i];
            wq = b.prefix.get(i + 1).copied().unwrap_or(q);
        }
        b.cycle.extend_from_slice(&b.prefix[entry..]);
        b.cycle.push(q);
        b.cycle_slots.extend_from_slice(&b.prefix_slots[entry..]);
        b.prefix.truncate(entry + 1);
        b.prefix_slots.truncate(entry);
        self.has_plan = true;
        self.guided = true;
    }

    /// What to execute *now* if the current σ_u is `sigma_u`, without reading a
    /// letter: for a controller that reacts within the tick (choose, then
    /// [`step`](Self::step) with the chosen behaviour's letter).
    pub fn choose(&self, model: &PlannerModel, sigma_u: Valuation) -> PlannedBehaviour {
        let e = model.env_index(sigma_u);
        let plain = self.choose_index(model, e);
        self.counting_pick(model, e, plain)
            .or_else(|| self.parity_pick(model, e, plain))
            .unwrap_or(plain)
    }

    /// [`Self::choose`] without the counting strategy.
    fn choose_index(&self, model: &PlannerModel, e: usize) -> PlannedBehaviour {
        if let Some(st) = model.strategy() {
            if st.wins(self.committed, e) {
                return slot_behaviour(st.mv(self.committed, e, self.running).slot);
            }
            if let Some(q) = self.best_winning_member(st, e) {
                return slot_behaviour(st.mv(q, e, self.running).slot);
            }
        }
        if self.has_plan && self.has_env && self.env == e {
            return slot_behaviour(self.next_edge().2);
        }
        match self.best_member(model, e) {
            Some(q) => match model.first_move(e, q, self.running) {
                Some(m) => slot_behaviour(m.slot),
                None => PlannedBehaviour::Hold,
            },
            None => PlannedBehaviour::Hold,
        }
    }

    /// The bounded-synthesis strategy still guarantees this run (false: none
    /// attached, or the run left its safe region).
    pub fn counting_guaranteed(&self) -> bool {
        self.count != NONE
    }

    /// The output of the last tick.
    pub fn output(&self) -> StepOutput {
        self.last
    }

    /// The committed automaton state.
    pub fn state(&self) -> StateId {
        self.committed
    }

    /// All automaton states consistent with the word read so far.
    pub fn states(&self) -> impl Iterator<Item = StateId> + '_ {
        self.set.iter().enumerate().flat_map(|(w, &bits)| {
            (0..64)
                .filter(move |b| bits >> b & 1 == 1)
                .map(move |b| (w * 64 + b) as StateId)
        })
    }

    /// The current plan, if any.
    pub fn plan(&self) -> Option<PlanView<'_>> {
        self.has_plan.then_some(PlanView {
            prefix: &self.plan.prefix,
            cycle: &self.plan.cycle,
            prefix_slots: &self.plan.prefix_slots,
            cycle_slots: &self.plan.cycle_slots,
            progress: self.pos,
            strategy_walk: self.guided,
        })
    }

    /// Member of the set with the shortest plan under `e` (ties: lowest number).
    fn best_member(&self, model: &PlannerModel, e: usize) -> Option<StateId> {
        self.min_member(|q| model.plan_distance(e, q))
    }

    /// Member of the set the robot wins from under `e`, lowest attractor level
    /// first (ties: lowest number).
    fn best_winning_member(&self, st: &StrategyTable, e: usize) -> Option<StateId> {
        self.min_member(|q| st.wins(q, e).then(|| st.level(q, e)))
    }

    /// The member with the least `key` (members without one skipped; ties:
    /// lowest number). No allocation.
    fn min_member(&self, key: impl Fn(StateId) -> Option<u32>) -> Option<StateId> {
        let mut best: Option<(u32, StateId)> = None;
        for (w, &word) in self.set.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let q = (w * 64 + bits.trailing_zeros() as usize) as StateId;
                bits &= bits - 1;
                if let Some(d) = key(q)
                    && best.is_none_or(|b| (d, q) < b)
                {
                    best = Some((d, q));
                }
            }
        }
        best.map(|b| b.1)
    }

    /// Commit to the best member and write its plan. False on deadlock.
    fn replan(&mut self, model: &PlannerModel, e: usize, r: u16) -> bool {
        self.pos = 0;
        self.guided = false;
        if let Some(st) = model.strategy()
            && let Some(q) = self.best_winning_member(st, e)
        {
            self.committed = q;
            self.write_guided(st, e, q, r);
            return true;
        }
        match self.best_member(model, e) {
            Some(q) => {
                self.committed = q;
                self.has_plan = model.write_plan(e, q, r, &mut self.plan);
                self.has_plan
            }
            None => {
                if !self.contains(self.committed) {
                    let first = self.states().next();
                    self.committed = first.unwrap_or(self.committed);
                }
                self.has_plan = false;
                self.plan.clear();
                false
            }
        }
    }

    fn contains(&self, q: StateId) -> bool {
        self.set[q as usize / 64] >> (q % 64) & 1 == 1
    }

    /// (from, to, slot) of the next planned edge. Requires a plan.
    #[inline]
    fn next_edge(&self) -> (StateId, StateId, u16) {
        let b = &self.plan;
        let p = b.prefix.len() - 1;
        if self.pos < p {
            (
                b.prefix[self.pos],
                b.prefix[self.pos + 1],
                b.prefix_slots[self.pos],
            )
        } else {
            let k = self.pos - p;
            (b.cycle[k], b.cycle[k + 1], b.cycle_slots[k])
        }
    }

    #[inline]
    fn advance(&mut self) {
        self.committed = self.next_edge().1;
        let p = self.plan.prefix.len() - 1;
        self.pos += 1;
        if self.pos == p + self.plan.cycle.len() - 1 {
            self.pos = p;
        }
    }

    fn next_behaviour(&self) -> PlannedBehaviour {
        if self.has_plan {
            slot_behaviour(self.next_edge().2)
        } else {
            PlannedBehaviour::Hold
        }
    }
}

/// The lag memory a run starts with (node `NONE` without a lag strategy).
fn lag_start(model: &PlannerModel) -> LagMemory {
    match model.lag_strategy() {
        Some(ls) => ls.start(),
        None => LagMemory {
            node: NONE,
            command: 0,
        },
    }
}

/// The parity automaton state a run starts in (`NONE` without a parity strategy).
fn start_dpa(model: &PlannerModel) -> u32 {
    model
        .parity_strategy()
        .map_or(NONE, |ps| ps.game().dpa.initial)
}

/// The parity strategy's credit a run starts with (full; empty without one).
fn start_credit(model: &PlannerModel) -> Vec<u32> {
    match model.parity_strategy() {
        Some(ps) => {
            let mut c = vec![0; ps.credit_len()];
            ps.full_credit(&mut c);
            c
        }
        None => Vec::new(),
    }
}

/// The counting node a run starts in (`NONE` without a counting strategy).
fn start_node(model: &PlannerModel) -> u32 {
    match model.counting_strategy() {
        Some(_) => crate::game::counting_strategy::CountingStrategy::START,
        None => NONE,
    }
}
