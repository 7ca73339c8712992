//! The robot's parity strategy with a progress rank: per (DPA state, σ_u) the
//! set of slots that keep the play winning *and* make progress, so the
//! planner can take Algorithm 1's slot whenever it is one of them.
//!
//! Owns: [`ParityStrategy`] — Jurdziński's small progress measures (Jurdziński,
//! "Small progress measures for solving parity games", STACS 2000) lifted on
//! the solved [`ParityGame`]'s DPA-state graph, the bitmask of *progressive*
//! slots per (DPA state, σ_u) they give, and the choice among them
//! ([`ParityStrategy::pick`]). Must not build or solve the game (see
//! [`super::parity`]) or step a run (see [`crate::PlannerState`], which keeps
//! the DPA state as memory).
//!
//! # The measure (min-parity, even wins)
//! Positions are DPA states `d`; a round is: the environment picks a legal
//! σ_u `e`, the robot a slot `s`, and the DPA moves `d --(e, s, p)--> d'` with
//! priority `p`. A measure `ρ(d)` is ⊤ or a tuple with one component per odd
//! priority `1, 3, …` (the least priority most significant), component `p`
//! at most the number of distinct `(d', p)` the game's transitions reach
//! (Jurdziński's bound on the game with one position per such pair).
//! `ρ(d) ⊒_p ρ(d')` compares the components of the odd priorities `≤ p`. The
//! least ρ with, at every `d` and legal `e`, some `s` with `ρ(d) ⊒_p ρ(d')`
//! (strictly when `p` is odd) is computed by lifting; it is finite exactly
//! on the robot's winning region (Jurdziński's theorem on the game whose
//! environment and robot positions carry a neutral even priority above all
//! others: every cycle passes a transition, so the winner is the DPA's).
//! The lifting runs on this `d`-graph, not on [`super::parity`]'s arena:
//! there, environment and robot positions carry the DPA's largest *odd*
//! priority, which would count every step as a visit to it and inflate the
//! measure.
//!
//! # Why any progressive slot wins
//! Slot `s` is progressive at `(d, e)` when `ρ(d') ≠ ⊤` and
//! `ρ(d) ⊒_p ρ(d')`, strictly for odd `p` (reference: `ρ(d)`, or at a robot
//! position the environment could not force, the least value the robot can
//! reach from `(d, e)`). On a play taking only progressive slots, let `p` be
//! the least priority seen infinitely often; from some point every priority
//! is `≥ p`, so ρ truncated to the odd priorities `≤ p` never increases and,
//! were `p` odd, strictly decreases at each visit of `p`: impossible in a
//! finite order. So `p` is even and the DPA accepts: every mix of
//! progressive slots wins, whatever the planner prefers among them. Merely
//! staying in the winning region does not (a cycle of winning positions can
//! have an odd least priority); this is the parity game's attractor rank.
//!
//! # Credit: more of Algorithm 1, still winning
//! The least measure is sound, not maximal: a slot whose play wins may not be
//! progressive (see the tests). A run therefore also keeps a *credit*, a
//! tuple like a measure, starting full (every component at its bound): a
//! slot is *affordable* when the credit, after paying the transition's
//! priority (unchanged up to it, one less on its component when it is odd,
//! full above), is still `≥ ρ(d')`. Progressive slots are affordable while
//! the credit is `≥ ρ(d)`, which taking affordable or progressive slots
//! keeps; the credit then descends as a measure does, so those plays win.
//! [`ParityStrategy::pick_with_credit`] takes Algorithm 1's slot when it is
//! affordable (Bernet, Janin and Walukiewicz's permissive strategies, 2002).
//!
//! # Budget
//! Lifting is `O(m·k·Π(bounds))` in the worst case. It starts from ⊤ on the
//! environment's region (known from Zielonka; a value below the least measure,
//! so the result is the same), counts transition evaluations against
//! [`ProgressOptions::max_work`] and polls `cancelled`. When either runs out,
//! the masks hold Zielonka's single positional slot per winning position
//! ([`ParityProgress::Zielonka`]): still winning, but without Algorithm 1's
//! preference. Masks are `u64` (at most 64 slots, [`crate::MAX_CONTROLLABLE`]).

use std::collections::VecDeque;

use serde::Serialize;

use super::parity::ParityGame;

/// How the progressive slots were found.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ParityProgress {
    /// Small progress measures: every progressive slot is allowed.
    Measure {
        /// Successful lifts (raises of some ρ(d)).
        lifts: usize,
        /// Odd priorities, the measure's tuple length.
        components: usize,
    },
    /// The lifting's budget ran out: Zielonka's one slot per winning position.
    Zielonka { reason: String },
}

/// Budget and start of the lifting.
#[derive(Clone, Debug)]
pub struct ProgressOptions {
    /// Most transition evaluations (one (σ_u, slot) from one DPA state) the
    /// lifting may spend (default 20 000 000).
    pub max_work: u64,
    /// Start from ⊤ on the environment's region as Zielonka solved it (default
    /// true; false lifts from all zeros, so the measure decides the regions
    /// on its own, for the differential against Zielonka).
    pub seed_with_region: bool,
}

impl Default for ProgressOptions {
    fn default() -> Self {
        ProgressOptions {
            max_work: 20_000_000,
            seed_with_region: true,
        }
    }
}

/// The parity game's robot strategy: the solved game (DPA, regions, the
/// memory's transition table) and the progressive slots per (DPA state, σ_u).
#[derive(Clone, Debug)]
pub struct ParityStrategy {
    game: ParityGame,
    /// `masks[d*envs + e]`: bit `s` set iff slot `s` is progressive at `(d, e)`;
    /// 0 where the robot does not win `(d, e)`.
    masks: Vec<u64>,
    /// DPA states with a finite measure (`None`: Zielonka fallback).
    finite: Option<Vec<bool>>,
    /// The measure, `rho[d*k..(d+1)*k]` (empty after the fallback), ⊤ flags,
    /// component bounds and the tuple length `k` (0 after the fallback).
    rho: Vec<u32>,
    top: Vec<bool>,
    bound: Vec<u32>,
    k: usize,
    progress: ParityProgress,
}

impl ParityStrategy {
    /// The strategy of `game` with the default [`ProgressOptions`].
    pub fn new(game: ParityGame, cancelled: &dyn Fn() -> bool) -> ParityStrategy {
        ParityStrategy::with_options(game, &ProgressOptions::default(), cancelled)
    }

    /// The strategy of `game`: lift the progress measure under `opts` and
    /// `cancelled`; on exhaustion fall back to Zielonka's slots.
    pub fn with_options(
        game: ParityGame,
        opts: &ProgressOptions,
        cancelled: &dyn Fn() -> bool,
    ) -> ParityStrategy {
        match Lifting::new(&game, opts.seed_with_region).run(opts.max_work, cancelled) {
            Ok(l) => {
                let masks = l.masks();
                let (lifts, k) = (l.lifts, l.k);
                let finite = l.top.iter().map(|&t| !t).collect();
                let (rho, top, bound) = (l.rho, l.top, l.bound);
                ParityStrategy {
                    game,
                    masks,
                    finite: Some(finite),
                    rho,
                    top,
                    bound,
                    k,
                    progress: ParityProgress::Measure {
                        lifts,
                        components: k,
                    },
                }
            }
            Err(reason) => {
                let (n, envs) = (game.dpa.num_states(), game.envs);
                let masks = (0..n * envs)
                    .map(|p| {
                        game.robot_slot((p / envs) as u32, p % envs)
                            .map_or(0, |s| 1u64 << s)
                    })
                    .collect();
                ParityStrategy {
                    game,
                    masks,
                    finite: None,
                    rho: Vec::new(),
                    top: Vec::new(),
                    bound: Vec::new(),
                    k: 0,
                    progress: ParityProgress::Zielonka { reason },
                }
            }
        }
    }

    /// The solved game (DPA, regions, positional strategies).
    #[inline]
    pub fn game(&self) -> &ParityGame {
        &self.game
    }

    /// How the masks were found.
    pub fn progress(&self) -> &ParityProgress {
        &self.progress
    }

    /// With the measure: the DPA states it is finite on (the robot's winning
    /// region by Jurdziński's theorem); `None` after the Zielonka fallback.
    pub fn measure_finite(&self) -> Option<&[bool]> {
        self.finite.as_deref()
    }

    /// Progressive slots at `(d, e)` as a bitmask (bit `s`: slot `s`).
    #[inline]
    pub fn mask(&self, d: u32, e: usize) -> u64 {
        self.masks[d as usize * self.game.envs + e]
    }

    /// The slot to play at `(d, e)`: `preferred` (Algorithm 1's) when it is
    /// progressive, else the progressive slot first in Algorithm 1's
    /// tie-break (idle, then the running slot `running`, then declaration
    /// order, as [`super::counting_strategy::CountingStrategy::pick`]).
    /// `None` where the robot does not win `(d, e)`. O(1), no allocation.
    #[inline]
    pub fn pick(&self, d: u32, e: usize, preferred: u16, running: u16) -> Option<u16> {
        let m = self.mask(d, e);
        let has = |s: u16| (s as u32) < 64 && m >> s & 1 == 1;
        if m == 0 {
            None
        } else if has(preferred) {
            Some(preferred)
        } else if has(0) {
            Some(0)
        } else if has(running) {
            Some(running)
        } else {
            Some(m.trailing_zeros() as u16)
        }
    }

    /// Length of the credit a run keeps ([`Self::pick_with_credit`]; 0 after
    /// the Zielonka fallback, where the credit plays no part).
    pub fn credit_len(&self) -> usize {
        self.k
    }

    /// The credit a run starts with, and is refilled to: every component at
    /// its bound (the most permissive).
    pub fn full_credit(&self, credit: &mut [u32]) {
        credit.copy_from_slice(&self.bound);
    }

    /// Slot `s` at `(d, e)` is affordable with `credit`: it leads to a finite
    /// measure `ρ(d')` with `prog(ρ(d'), p) ≤ credit`, i.e. the credit left
    /// after paying `p` ([`Self::spend`]) is still `≥ ρ(d')`.
    #[inline]
    pub fn affordable(&self, d: u32, e: usize, s: u16, credit: &[u32]) -> bool {
        if self.k == 0 || s as usize >= self.game.slots {
            return false;
        }
        let (t, p) = (self.game.next(d, e, s), self.game.priority(d, e, s));
        if self.top[t as usize] {
            return false;
        }
        let keep = (p as usize).div_ceil(2).min(self.k);
        let r = &self.rho[t as usize * self.k..t as usize * self.k + keep];
        if p % 2 == 1 {
            r < &credit[..keep]
        } else {
            r <= &credit[..keep]
        }
    }

    /// The slot to play at `(d, e)` for a run holding `credit` (the
    /// permissive strategy of Bernet, Janin and Walukiewicz, "Permissive
    /// strategies: from parity games to safety games", RAIRO-ITA 36(3), 2002,
    /// on the measure's bounds): `preferred` when it is progressive or
    /// affordable, else [`Self::pick`]'s. Affordable is wider than
    /// progressive while the run keeps `credit ≥ ρ(d)` (which
    /// [`Self::spend`] keeps), so Algorithm 1 is followed more often; it
    /// still wins: along a play that takes only such slots the credit never
    /// refills completely, and each step leaves it unchanged on the odd
    /// priorities up to the one seen, one less there when that is odd
    /// (components above refill), so the descent argument of the module doc
    /// applies to the credit itself. `None` where the robot does not win
    /// `(d, e)`. O(k), no allocation.
    #[inline]
    pub fn pick_with_credit(
        &self,
        d: u32,
        e: usize,
        preferred: u16,
        running: u16,
        credit: &[u32],
    ) -> Option<u16> {
        if self.mask(d, e) != 0 && self.affordable(d, e, preferred, credit) {
            return Some(preferred);
        }
        self.pick(d, e, preferred, running)
    }

    /// Pay for the letter that moved the DPA to `t` with priority `p`:
    /// components of odd priorities above `p` refill to their bounds; an odd
    /// `p` takes one from its component (borrowing from more significant
    /// ones). When the credit cannot pay, or is below `ρ(t)` (the letter was
    /// not the strategy's), it refills completely: a fresh start from `t`.
    #[inline]
    pub fn spend(&self, p: u32, t: u32, credit: &mut [u32]) {
        if self.k == 0 {
            return;
        }
        let keep = (p as usize).div_ceil(2).min(self.k);
        credit[keep..].copy_from_slice(&self.bound[keep..]);
        let mut paid = true;
        if p % 2 == 1 {
            paid = false;
            let mut j = keep;
            while j > 0 {
                j -= 1;
                if credit[j] > 0 {
                    credit[j] -= 1;
                    paid = true;
                    break;
                }
                credit[j] = self.bound[j];
            }
        }
        let t = t as usize;
        if !paid || (!self.top[t] && self.rho[t * self.k..(t + 1) * self.k] > credit[..]) {
            credit.copy_from_slice(&self.bound);
        }
    }
}

/// Small progress measures on the DPA-state graph of a solved game.
struct Lifting<'a> {
    g: &'a ParityGame,
    n: usize,
    /// Odd priorities `1, 3, …, 2k-1`: component `j` is priority `2j+1`.
    k: usize,
    /// Largest value of each component.
    bound: Vec<u32>,
    /// `rho[d*k..(d+1)*k]` (meaningless where `top[d]`).
    rho: Vec<u32>,
    top: Vec<bool>,
    /// DPA states with a legal transition into each state.
    pred_start: Vec<u32>,
    pred: Vec<u32>,
    lifts: usize,
}

impl<'a> Lifting<'a> {
    fn new(g: &'a ParityGame, seed_with_region: bool) -> Lifting<'a> {
        let (n, envs, slots) = (g.dpa.num_states(), g.envs, g.slots);
        let k = (g.dpa.max_priority as usize).div_ceil(2).max(1);
        // Jurdziński's bound: distinct (d', p) per odd p over legal transitions.
        let mut seen = std::collections::HashSet::new();
        let mut bound = vec![0u32; k];
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for d in 0..n {
            for e in (0..envs).filter(|&e| g.legal(e)) {
                for s in 0..slots as u16 {
                    let (t, p) = (g.next(d as u32, e, s), g.priority(d as u32, e, s));
                    if p % 2 == 1 && seen.insert((t, p)) {
                        bound[(p / 2) as usize] += 1;
                    }
                    edges.push((t, d as u32));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut pred_start = vec![0u32; n + 1];
        for &(t, _) in &edges {
            pred_start[t as usize + 1] += 1;
        }
        for i in 0..n {
            pred_start[i + 1] += pred_start[i];
        }
        let pred = edges.iter().map(|&(_, d)| d).collect();
        let top = (0..n)
            .map(|d| seed_with_region && !g.win_state[d])
            .collect();
        Lifting {
            g,
            n,
            k,
            bound,
            rho: vec![0; n * k],
            top,
            pred_start,
            pred,
            lifts: 0,
        }
    }

    /// `prog(ρ(t), p)` into `out`: the least tuple, zero beyond the odd
    /// priorities `≤ p`, that is `⊒_p ρ(t)`, strictly for odd `p`. False: ⊤.
    fn prog(&self, t: usize, p: u32, out: &mut [u32]) -> bool {
        if self.top[t] {
            return false;
        }
        // Components kept: odd priorities ≤ p.
        let keep = (p as usize).div_ceil(2).min(self.k);
        out[..keep].copy_from_slice(&self.rho[t * self.k..t * self.k + keep]);
        out[keep..].fill(0);
        if p.is_multiple_of(2) {
            return true;
        }
        let mut j = keep;
        while j > 0 {
            j -= 1;
            if out[j] < self.bound[j] {
                out[j] += 1;
                return true;
            }
            out[j] = 0;
        }
        false
    }

    /// The least value the robot reaches from `(d, e)` into `best` (false: ⊤);
    /// `work` counts transition evaluations.
    fn best_at(
        &self,
        d: usize,
        e: usize,
        best: &mut [u32],
        tmp: &mut [u32],
        work: &mut u64,
    ) -> bool {
        let mut found = false;
        for s in 0..self.g.slots as u16 {
            *work += 1;
            let (t, p) = (self.g.next(d as u32, e, s), self.g.priority(d as u32, e, s));
            if self.prog(t as usize, p, tmp) && (!found || tmp[..] < best[..]) {
                best.copy_from_slice(tmp);
                found = true;
            }
        }
        found
    }

    /// Lift until stable. `Err` with the reason when the budget runs out.
    fn run(mut self, max_work: u64, cancelled: &dyn Fn() -> bool) -> Result<Self, String> {
        let (n, k, envs) = (self.n, self.k, self.g.envs);
        let mut queue: VecDeque<u32> = (0..n as u32).filter(|&d| !self.top[d as usize]).collect();
        let mut queued: Vec<bool> = (0..n).map(|d| !self.top[d]).collect();
        let (mut new, mut best, mut tmp) = (vec![0u32; k], vec![0u32; k], vec![0u32; k]);
        let mut work = 0u64;
        let mut polls = 0usize;
        while let Some(d) = queue.pop_front() {
            let d = d as usize;
            queued[d] = false;
            polls += 1;
            if work > max_work {
                return Err(format!(
                    "the progress measure's lifting exceeded its budget of {max_work} transition evaluations"
                ));
            }
            if polls % 1024 == 1 && cancelled() {
                return Err("the progress measure's lifting ran out of time".to_string());
            }
            // max over legal σ_u of the least value the robot reaches.
            let mut lifted_top = false;
            new.fill(0);
            for e in (0..envs).filter(|&e| self.g.legal(e)) {
                if !self.best_at(d, e, &mut best, &mut tmp, &mut work) {
                    lifted_top = true;
                    break;
                }
                if best > new {
                    new.copy_from_slice(&best);
                }
            }
            let cur = &mut self.rho[d * k..(d + 1) * k];
            if !lifted_top && new[..] <= cur[..] {
                continue;
            }
            if lifted_top {
                self.top[d] = true;
            } else {
                cur.copy_from_slice(&new);
            }
            self.lifts += 1;
            let (a, b) = (self.pred_start[d] as usize, self.pred_start[d + 1] as usize);
            for i in a..b {
                let u = self.pred[i] as usize;
                if !self.top[u] && !queued[u] {
                    queued[u] = true;
                    queue.push_back(u as u32);
                }
            }
        }
        Ok(self)
    }

    /// Progressive slots per (d, e) from the stable measure.
    fn masks(&self) -> Vec<u64> {
        let (n, k, envs, slots) = (self.n, self.k, self.g.envs, self.g.slots);
        let mut masks = vec![0u64; n * envs];
        let (mut best, mut tmp, mut work) = (vec![0u32; k], vec![0u32; k], 0u64);
        for d in 0..n {
            for e in 0..envs {
                if !self.best_at(d, e, &mut best, &mut tmp, &mut work) {
                    continue;
                }
                // Reference: ρ(d) when finite and reachable from (d, e) (always
                // for legal σ_u), else the least value reachable from (d, e).
                let own = &self.rho[d * k..(d + 1) * k];
                if !self.top[d] && best[..] <= own[..] {
                    best.copy_from_slice(own);
                }
                let mut m = 0u64;
                for s in 0..slots as u16 {
                    let (t, p) = (self.g.next(d as u32, e, s), self.g.priority(d as u32, e, s));
                    if self.prog(t as usize, p, &mut tmp) && tmp[..] <= best[..] {
                        m |= 1 << s;
                    }
                }
                masks[d * envs + e] = m;
            }
        }
        masks
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rtlplan_automaton::{Cube, Label};

    /// One AP `a` the environment sets (bit 1), one `c` the robot sets (bit 2,
    /// slot 1), both σ_u legal; a DPA with the given edges `(dst, label, priority)`.
    fn game(edges: Vec<Vec<(u32, Label, u32)>>) -> ParityGame {
        super::super::parity::tests::game(edges, vec![true, true])
    }

    fn lit(ap: usize, pos: bool) -> Label {
        Label::from_cubes([Cube::literal(ap, pos)])
    }

    /// Both slots stay in the (one-state) winning region, but idle forever sees
    /// only the odd 3: the measure allows `c` alone; Zielonka's slot is `c` too.
    #[test]
    fn staying_winning_is_not_progress() {
        let g = game(vec![vec![(0, lit(1, true), 2), (0, lit(1, false), 3)]]);
        let ps = ParityStrategy::new(g, &|| false);
        assert!(matches!(ps.progress(), ParityProgress::Measure { .. }));
        assert_eq!(ps.mask(0, 0), 0b10);
        assert_eq!(ps.mask(0, 1), 0b10);
        // Algorithm 1 asking for idle gets `c`.
        assert_eq!(ps.pick(0, 0, 0, 0), Some(1));
    }

    /// State 0: `c` goes to 1 with priority 3, idle stays with 4; state 1
    /// returns with priority 2 on anything. Every play wins (3 is always
    /// followed by 2), but the *least* measure is 0 everywhere, so `c` at 0
    /// (which needs ρ(0) ⊐₃ ρ(1)) is not progressive: the masks are sound,
    /// not maximal. At 1 both slots are, and the preferred one is taken.
    #[test]
    fn the_least_measure_is_sound_not_maximal() {
        let g = game(vec![
            vec![(1, lit(1, true), 3), (0, lit(1, false), 4)],
            vec![(0, Label::tt(), 2)],
        ]);
        let ps = ParityStrategy::new(g, &|| false);
        assert_eq!(ps.mask(0, 0), 0b01, "{:?}", ps.progress());
        assert_eq!(ps.pick(0, 0, 1, 1), Some(0));
        assert_eq!(ps.mask(1, 1), 0b11);
        assert_eq!(ps.pick(1, 1, 1, 0), Some(1));
        assert_eq!(ps.pick(1, 1, 0, 1), Some(0));
    }

    /// A loop through two states with least priority 1 is no progress though
    /// both are winning: 0 --c,1--> 1 --any,2--> 0 would see 1 forever;
    /// idle at 0 sees 2. Only idle is progressive at 0.
    #[test]
    fn an_odd_least_priority_on_a_winning_cycle_is_excluded() {
        let g = game(vec![
            vec![(1, lit(1, true), 1), (0, lit(1, false), 2)],
            vec![(0, Label::tt(), 2)],
        ]);
        assert!(g.win_state[0] && g.win_state[1]);
        let ps = ParityStrategy::new(g, &|| false);
        assert_eq!(ps.mask(0, 0), 0b01);
        assert_eq!(ps.pick(0, 0, 1, 1), Some(0));
    }

    /// The unseeded measure finds Zielonka's regions; with the environment
    /// winning (its `a` forces priority 1), masks are empty there.
    #[test]
    fn the_measure_alone_finds_the_regions() {
        let g = game(vec![vec![(0, lit(0, true), 1), (0, lit(0, false), 2)]]);
        assert!(!g.realizable());
        let opts = ProgressOptions {
            seed_with_region: false,
            ..ProgressOptions::default()
        };
        let ps = ParityStrategy::with_options(g, &opts, &|| false);
        assert_eq!(ps.measure_finite(), Some(&[false][..]));
        // Even without `a` now, the play returns to 0, where `a` comes.
        assert_eq!(ps.mask(0, 0), 0);
        assert_eq!(ps.mask(0, 1), 0);
        assert_eq!(ps.pick(0, 1, 0, 0), None);
    }

    /// The credit allows what the least measure forbids (the previous test's
    /// `c` at 0) and refuses an odd self-loop once it has paid for it.
    #[test]
    fn the_credit_allows_more_and_runs_out_on_odd_loops() {
        let g = game(vec![
            vec![(1, lit(1, true), 3), (0, lit(1, false), 4)],
            vec![(0, Label::tt(), 2)],
        ]);
        let ps = ParityStrategy::new(g, &|| false);
        let mut full = vec![0; ps.credit_len()];
        ps.full_credit(&mut full);
        let mut c = full.clone();
        assert_eq!(ps.pick_with_credit(0, 0, 1, 0, &c), Some(1));
        ps.spend(3, 1, &mut c);
        assert_ne!(c, full);
        assert_eq!(ps.pick_with_credit(1, 0, 0, 1, &c), Some(0));
        ps.spend(2, 0, &mut c);
        assert_eq!(c, full, "an even priority below 3 refills 3's component");

        // c: a self-loop with 3; idle: with 2.
        let g = game(vec![vec![(0, lit(1, true), 3), (0, lit(1, false), 2)]]);
        let ps = ParityStrategy::new(g, &|| false);
        assert_eq!(ps.mask(0, 0), 0b01);
        let mut c = vec![0; ps.credit_len()];
        ps.full_credit(&mut c);
        assert_eq!(ps.pick_with_credit(0, 0, 1, 1, &c), Some(1));
        ps.spend(3, 0, &mut c);
        assert_eq!(ps.pick_with_credit(0, 0, 1, 1, &c), Some(0), "paid out");
        ps.spend(2, 0, &mut c);
        assert_eq!(ps.pick_with_credit(0, 0, 1, 0, &c), Some(1), "refilled");
    }

    /// Out of budget: Zielonka's single slot per winning position, said so.
    #[test]
    fn exhausted_budget_falls_back_to_zielonkas_slot() {
        let mk = || {
            game(vec![
                vec![(1, lit(1, true), 3), (0, lit(1, false), 4)],
                vec![(0, Label::tt(), 2)],
            ])
        };
        for (opts, cancel) in [
            (
                ProgressOptions {
                    max_work: 0,
                    ..ProgressOptions::default()
                },
                false,
            ),
            (ProgressOptions::default(), true),
        ] {
            let g = mk();
            let z = g.robot_slot(0, 0).unwrap();
            let ps = ParityStrategy::with_options(g, &opts, &|| cancel);
            assert!(
                matches!(ps.progress(), ParityProgress::Zielonka { .. }),
                "{:?}",
                ps.progress()
            );
            assert!(ps.measure_finite().is_none());
            assert_eq!(ps.mask(0, 0), 1 << z);
            assert_eq!(ps.pick(0, 0, 1 - z, 0), Some(z));
        }
    }
}
