//! The compiled model: lookup tables over a lowered [`Model`] that give the
//! exact outcome distribution of any (state, action) and a fast seeded
//! sampler with the same dynamics.
//!
//! Semantics, in the order they apply to one step from state `s` with `a`:
//! 1. A terminal state (one that satisfies a goal) is absorbing: its only
//!    outcome is `(1, none, 0, terminal)`. Episodes never act there.
//! 2. A move picks a direction (intended, or a slip), then follows the grid:
//!    into a cell, blocked (stay), or through a door (the episode ends with
//!    no next state). An object off the grid (an extra value) stays.
//! 3. A rule takes the clause whose guard holds (guards never overlap) and
//!    one of its effects; where no guard holds the action changes nothing.
//! 4. Every step earns the step reward, plus the effect's reward, plus the
//!    exit reward through a door, plus the reward of the first goal the next
//!    state satisfies, which also ends the episode.
//! 5. Outcomes with the same `(next, reward, terminal)` are merged.

use rand::Rng;
use smallvec::SmallVec;

use crate::context::Context;
use crate::diagnostics::Report;
use crate::error::Error;

use super::index::ClauseIndex;
use super::space::{Packed, Space, State, Values};
use super::types::{ActionKind, Dir, Effect, Grid, Model, Placement, Step, Value};

/// One outcome of a (state, action) pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub p: f64,
    /// The next state, or `None` when the episode leaves the state space
    /// (through a door). A terminal outcome that enters a state (a goal
    /// reached, a `terminate` that assigns or stays) names that state, and
    /// a terminal state's own outcome names the state itself.
    pub next: Option<State>,
    pub reward: f64,
    pub terminal: bool,
}

/// One outcome as a change to the current values: the variables it sets
/// (only those that differ), or that it leaves through a door.
#[derive(Clone, Debug, PartialEq)]
pub struct Delta {
    pub p: f64,
    /// `(var, new value)`, sorted by variable, only real changes.
    pub changes: SmallVec<[(usize, Value); 2]>,
    pub reward: f64,
    pub terminal: bool,
    /// Left the state space (a door, or the absorbing terminal state).
    pub left: bool,
}

/// One outcome as [`Compiled::for_each_delta`] hands it over: borrowed
/// from the computation, never stored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeltaRef<'a> {
    pub p: f64,
    /// `(var, new value)`, sorted by variable, only real changes.
    pub changes: &'a [(usize, Value)],
    pub reward: f64,
    pub terminal: bool,
    /// Left the state space (a door).
    pub left: bool,
}

impl DeltaRef<'_> {
    /// The outcome as an owned [`Delta`].
    #[inline]
    pub fn to_delta(self) -> Delta {
        Delta {
            p: self.p,
            changes: SmallVec::from_slice(self.changes),
            reward: self.reward,
            terminal: self.terminal,
            left: self.left,
        }
    }
}

/// Current values with a few changed ones laid over them.
pub struct Overlay<'a> {
    pub base: &'a [Value],
    pub changes: &'a [(usize, Value)],
}

impl Values for Overlay<'_> {
    #[inline]
    fn value(&self, var: usize) -> Value {
        for &(v, x) in self.changes {
            if v == var {
                return x;
            }
        }
        self.base[var]
    }
}

/// One sampled step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    pub next: Option<State>,
    pub reward: f64,
    pub terminal: bool,
}

/// How many states [`Compiled::sample_start`] draws before it gives up.
pub const START_DRAWS: u64 = 1_000_000;

/// Per-object lookup tables.
#[derive(Clone, Debug)]
enum Locator {
    /// The cell is the value of `var` when below `cells`.
    Var { var: usize, cells: u32 },
    /// The cell is `cell_of[sub-index]` over the product of `vars`.
    Table {
        vars: Vec<usize>,
        sub_stride: Vec<u64>,
        cell_of: Vec<u32>,
        codes: Vec<Vec<Value>>,
    },
}

/// A move action, compiled: up to four directions with their probabilities.
#[derive(Clone, Debug)]
struct MoveTable {
    object: usize,
    grid: usize,
    /// `(cumulative probability, direction or None for stay)`.
    choices: Vec<(f64, Option<Dir>)>,
}

impl MoveTable {
    /// The merged distribution over where the move leads from `cell` of
    /// `grid` (`Step::Blocked` stands for staying put). Computed when asked,
    /// from at most four choices, so that a move costs no memory per cell.
    #[inline]
    fn dist_at(&self, grid: &Grid, cell: u32) -> SmallVec<[(f64, Step); 4]> {
        let steps = &grid.steps[cell as usize];
        let mut dist: SmallVec<[(f64, Step); 4]> = SmallVec::new();
        let mut prev = 0.0;
        for &(acc, dir) in &self.choices {
            let to = dir.map_or(Step::Blocked, |d: Dir| steps[d.index()]);
            match dist.iter_mut().find(|e| e.1 == to) {
                Some(e) => e.0 += acc - prev,
                None => dist.push((acc - prev, to)),
            }
            prev = acc;
        }
        dist
    }
}

/// A compiled domain.
#[derive(Clone, Debug)]
pub struct Compiled {
    pub model: Model,
    pub space: Space,
    locators: Vec<Locator>,
    moves: Vec<Option<MoveTable>>,
    /// Per rule action with many clauses: its clauses by the value of the
    /// variable its guards read most (`model/index.rs`).
    clause_index: Vec<Option<ClauseIndex>>,
    /// One bit per product state: does it satisfy a goal? Built when the
    /// product is at most [`TERMINAL_BITS_LIMIT`] states.
    terminal_bits: Option<Vec<u64>>,
    /// The start state, when the start condition pins every variable.
    pinned: Option<State>,
    /// The front end's warnings about the source (`porl::compile` fills
    /// them in), for the caller to show.
    pub warnings: Option<Report>,
}

/// The most condition nodes ([`Cond::size`](super::Cond::size)) a whole-
/// space tabulation may evaluate, states times nodes per state: a second
/// or two. The goal bits here and the front end's state checks keep to it.
pub const EVALUATION_BUDGET: u128 = 400_000_000;

/// The largest product for which terminal states are tabulated: the
/// default state limit (20,000,000 states, 2.5 MB, well under a second), so
/// that loading a domain no command can enumerate costs nothing. Above it
/// `is_terminal` evaluates the goals.
const TERMINAL_BITS_LIMIT: u128 = crate::context::DEFAULT_STATE_LIMIT as u128;

const NO_CELL: u32 = u32::MAX;

impl Compiled {
    /// Build the lookup tables of `model`.
    pub fn new(model: Model) -> Compiled {
        let space = Space::new(&model);
        let locators = model
            .objects
            .iter()
            .map(|obj| match &obj.placement {
                Placement::CellVar { var } => Locator::Var {
                    var: *var,
                    cells: model.grids[obj.grid].cells(),
                },
                Placement::Encoded { vars, codes } => {
                    let radix: Vec<u64> = vars
                        .iter()
                        .map(|&v| model.vars[v].labels.len() as u64)
                        .collect();
                    let sub = Space::from_radix(radix);
                    let sub_stride = (0..vars.len()).map(|k| sub.stride(k)).collect();
                    let entries = usize::try_from(sub.len()).expect(
                        "the front end bounds an encoding's table (porl::encoding_too_large)",
                    );
                    let mut cell_of = vec![NO_CELL; entries];
                    for (cell, code) in codes.iter().enumerate() {
                        cell_of[sub.encode(code) as usize] = cell as u32;
                    }
                    Locator::Table {
                        vars: vars.clone(),
                        sub_stride,
                        cell_of,
                        codes: codes.clone(),
                    }
                }
            })
            .collect();
        let moves = model
            .actions
            .iter()
            .map(|a| match a.kind {
                ActionKind::Move { object, dir, slip } => {
                    let probs = slip.choices(dir);
                    let mut acc = 0.0;
                    let choices: Vec<(f64, Option<Dir>)> = probs
                        .into_iter()
                        .map(|(p, d)| {
                            acc += p;
                            (acc, d)
                        })
                        .collect();
                    Some(MoveTable {
                        object,
                        grid: model.objects[object].grid,
                        choices,
                    })
                }
                ActionKind::Rule { .. } => None,
            })
            .collect();
        let clause_index = model
            .actions
            .iter()
            .map(|a| match &a.kind {
                ActionKind::Rule { clauses } => ClauseIndex::new(&model, clauses),
                ActionKind::Move { .. } => None,
            })
            .collect();
        let mut cm = Compiled {
            model,
            space,
            locators,
            moves,
            clause_index,
            terminal_bits: None,
            pinned: None,
            warnings: None,
        };
        let goal_nodes: u128 = cm
            .model
            .goals
            .iter()
            .map(|g| u128::from(g.cond.size()))
            .sum();
        if cm.space.len() <= TERMINAL_BITS_LIMIT
            && !cm.model.goals.is_empty()
            && cm.space.len().saturating_mul(goal_nodes) <= EVALUATION_BUDGET
        {
            let n = cm.space.len() as u64;
            let mut bits = vec![0u64; n.div_ceil(64) as usize];
            let mut values = vec![0; cm.num_vars()];
            for s in 0..n {
                cm.space.decode(s, &mut values);
                if cm.goal_at(values.as_slice()).is_some() {
                    bits[(s >> 6) as usize] |= 1 << (s & 63);
                }
            }
            cm.terminal_bits = Some(bits);
        }
        cm.pinned = cm.find_pinned_start();
        cm
    }

    /// Number of primitive actions.
    pub fn num_actions(&self) -> usize {
        self.model.actions.len()
    }

    /// Number of variables.
    pub fn num_vars(&self) -> usize {
        self.model.vars.len()
    }

    /// The cell of object `o` in these values, if it is on its grid.
    #[inline]
    pub fn cell_of<V: Values + ?Sized>(&self, o: usize, values: &V) -> Option<u32> {
        match &self.locators[o] {
            Locator::Var { var, cells } => {
                let v = values.value(*var);
                (v < *cells).then_some(v)
            }
            Locator::Table {
                vars,
                sub_stride,
                cell_of,
                ..
            } => {
                let mut idx = 0u64;
                for (k, &var) in vars.iter().enumerate() {
                    idx += values.value(var) as u64 * sub_stride[k];
                }
                let c = cell_of[idx as usize];
                (c != NO_CELL).then_some(c)
            }
        }
    }

    /// The cell of object `o` in `state`, if it is on its grid.
    #[inline]
    pub fn cell(&self, o: usize, state: State) -> Option<u32> {
        self.cell_of(
            o,
            &Packed {
                space: &self.space,
                state,
            },
        )
    }

    /// The changes that put object `o` on `cell`, relative to `values`.
    #[inline]
    fn place(&self, o: usize, values: &[Value], cell: u32) -> SmallVec<[(usize, Value); 2]> {
        let mut changes = SmallVec::new();
        match &self.locators[o] {
            Locator::Var { var, .. } => {
                if values[*var] != cell {
                    changes.push((*var, cell));
                }
            }
            Locator::Table { vars, codes, .. } => {
                for (k, &var) in vars.iter().enumerate() {
                    let c = codes[cell as usize][k];
                    if values[var] != c {
                        changes.push((var, c));
                    }
                }
                changes.sort_unstable_by_key(|&(v, _)| v);
            }
        }
        changes
    }

    /// Whether these values form a valid state: every encoded object is on a cell.
    #[inline]
    pub fn is_valid_values<V: Values + ?Sized>(&self, values: &V) -> bool {
        self.locators.iter().enumerate().all(|(o, loc)| match loc {
            Locator::Var { .. } => true,
            Locator::Table { .. } => self.cell_of(o, values).is_some(),
        })
    }

    /// Whether `state` is valid: every encoded object is on a cell.
    pub fn is_valid(&self, state: State) -> bool {
        self.is_valid_values(&Packed {
            space: &self.space,
            state,
        })
    }

    /// The goal these values satisfy first, if any.
    #[inline]
    pub fn goal_at<V: Values + ?Sized>(&self, values: &V) -> Option<usize> {
        self.model
            .goals
            .iter()
            .position(|g| g.cond.eval(&self.model, values))
    }

    /// The goal `state` satisfies first, if any.
    pub fn goal_of(&self, state: State) -> Option<usize> {
        self.goal_at(&Packed {
            space: &self.space,
            state,
        })
    }

    /// Whether `state`, decoded as `values`, is terminal: the terminal bits
    /// answer where they are tabulated, the goals otherwise.
    #[inline]
    pub fn is_terminal_values(&self, state: State, values: &[Value]) -> bool {
        match &self.terminal_bits {
            Some(bits) => bits[(state >> 6) as usize] >> (state & 63) & 1 == 1,
            None => self.goal_at(values).is_some(),
        }
    }

    /// Whether `state` is terminal (satisfies a goal).
    pub fn is_terminal(&self, state: State) -> bool {
        match &self.terminal_bits {
            Some(bits) => bits[(state >> 6) as usize] >> (state & 63) & 1 == 1,
            None => self.goal_of(state).is_some(),
        }
    }

    /// Where a step that makes `changes` and earned `reward` lands, as
    /// `(reward, terminal)`: the next state's goal, if any, ends the episode
    /// and adds its reward. Where the terminal bits are tabulated, the goal
    /// is evaluated only for a next state they mark (to find its reward).
    #[inline]
    fn land(
        &self,
        (state, values): (State, &[Value]),
        changes: &[(usize, Value)],
        reward: f64,
        terminate: bool,
    ) -> (f64, bool) {
        let overlay = Overlay {
            base: values,
            changes,
        };
        let goal = match &self.terminal_bits {
            Some(bits) => {
                let next = self.apply(state, values, changes);
                if bits[(next >> 6) as usize] >> (next & 63) & 1 == 1 {
                    self.goal_at(&overlay)
                } else {
                    None
                }
            }
            None => self.goal_at(&overlay),
        };
        match goal {
            Some(g) => (reward + self.model.goals[g].reward, true),
            None => (reward, terminate),
        }
    }

    /// The outcome of a step that makes `changes` (only real changes),
    /// with probability `p`, handed to `f`.
    #[inline]
    fn visit_land<R>(
        &self,
        at: (State, &[Value]),
        p: f64,
        changes: &[(usize, Value)],
        reward: f64,
        terminate: bool,
        f: impl FnOnce(DeltaRef<'_>) -> R,
    ) -> R {
        let (reward, terminal) = self.land(at, changes, reward, terminate);
        f(DeltaRef {
            p,
            changes,
            reward,
            terminal,
            left: false,
        })
    }

    /// The outcome of moving `mv`'s object to `to` (`Step::Blocked`:
    /// staying put), with probability `p`, handed to `f`.
    #[inline]
    fn visit_step<R>(
        &self,
        at: (State, &[Value]),
        mv: &MoveTable,
        p: f64,
        to: Step,
        f: impl FnOnce(DeltaRef<'_>) -> R,
    ) -> R {
        let step = self.model.step_reward;
        match to {
            Step::Cell(c) => {
                let changes = self.place(mv.object, at.1, c);
                self.visit_land(at, p, &changes, step, false, f)
            }
            Step::Blocked => self.visit_land(at, p, &[], step, false, f),
            Step::Door => f(DeltaRef {
                p,
                changes: &[],
                reward: step + self.model.exit_reward,
                terminal: true,
                left: true,
            }),
        }
    }

    /// The clauses of rule `action` and the one whose guard holds.
    #[inline]
    fn clause_at(&self, action: usize, values: &[Value]) -> Option<&[Effect]> {
        let ActionKind::Rule { clauses } = &self.model.actions[action].kind else {
            return None;
        };
        let holds = |c: &&crate::model::Clause| c.guard.eval(&self.model, values);
        match &self.clause_index[action] {
            Some(index) => index
                .candidates(values)
                .iter()
                .map(|&k| &clauses[k as usize])
                .find(holds),
            None => clauses.iter().find(holds),
        }
        .map(|c| c.effects.as_slice())
    }

    /// The outcome of one effect of a rule, with probability `p`, handed
    /// to `f`.
    #[inline]
    fn visit_effect<R>(
        &self,
        at: (State, &[Value]),
        eff: &Effect,
        p: f64,
        f: impl FnOnce(DeltaRef<'_>) -> R,
    ) -> R {
        let values = at.1;
        let mut changes: SmallVec<[(usize, Value); 2]> = SmallVec::new();
        for &(var, value) in &eff.assign {
            match changes.iter_mut().find(|c| c.0 == var) {
                Some(c) => c.1 = value,
                None => changes.push((var, value)),
            }
        }
        changes.retain(|c| values[c.0] != c.1);
        changes.sort_unstable_by_key(|&(v, _)| v);
        self.visit_land(at, p, &changes, eff.reward, eff.terminate, f)
    }

    /// Every outcome of `action` on decoded, non-terminal `values`, handed
    /// to `f` as it is computed: nothing is stored or copied. This is the
    /// one implementation of the exact dynamics; [`Compiled::deltas_into`],
    /// [`Compiled::outcomes_into`] and [`Compiled::sample_delta`] are built
    /// on its parts. A move's outcomes are already merged (its destinations
    /// are distinct); two effects of a rule with the same result come as two
    /// outcomes, which `deltas_into` merges.
    #[inline]
    pub fn for_each_delta(
        &self,
        state: State,
        values: &[Value],
        action: usize,
        mut f: impl FnMut(DeltaRef<'_>),
    ) {
        let at = (state, values);
        if let Some(mv) = &self.moves[action] {
            let Some(cell) = self.cell_of(mv.object, values) else {
                return self.visit_step(at, mv, 1.0, Step::Blocked, f);
            };
            for (p, to) in mv.dist_at(&self.model.grids[mv.grid], cell) {
                self.visit_step(at, mv, p, to, &mut f);
            }
            return;
        }
        match self.clause_at(action, values) {
            None => self.visit_land(at, 1.0, &[], self.model.step_reward, false, f),
            Some(effects) => {
                for eff in effects.iter().filter(|e| e.p > 0.0) {
                    self.visit_effect(at, eff, eff.p, &mut f);
                }
            }
        }
    }

    /// The exact, merged outcomes of `action` on decoded, non-terminal
    /// `values`, as changes (cleared first).
    pub fn deltas_into(&self, state: State, values: &[Value], action: usize, out: &mut Vec<Delta>) {
        out.clear();
        // A move's destinations are distinct: only a rule's effects merge.
        let merge = self.moves[action].is_none();
        self.for_each_delta(state, values, action, |d| {
            if merge {
                if let Some(o) = out.iter_mut().find(|o| {
                    o.changes.as_slice() == d.changes
                        && o.reward == d.reward
                        && o.terminal == d.terminal
                        && o.left == d.left
                }) {
                    o.p += d.p;
                    return;
                }
            }
            out.push(d.to_delta());
        });
    }

    /// Sample one outcome of `action` on decoded, non-terminal `values`.
    #[inline]
    pub fn sample_delta<R: Rng + ?Sized>(
        &self,
        state: State,
        values: &[Value],
        action: usize,
        rng: &mut R,
    ) -> Delta {
        let at = (state, values);
        let u: f64 = rng.gen();
        let keep = |d: DeltaRef<'_>| d.to_delta();
        if let Some(mv) = &self.moves[action] {
            let dir = mv
                .choices
                .iter()
                .find(|&&(acc, _)| u < acc)
                .or(mv.choices.last())
                .and_then(|&(_, d)| d);
            let to = match (dir, self.cell_of(mv.object, values)) {
                (Some(dir), Some(cell)) => {
                    self.model.grids[mv.grid].steps[cell as usize][dir.index()]
                }
                _ => Step::Blocked,
            };
            return self.visit_step(at, mv, 1.0, to, keep);
        }
        match self.clause_at(action, values) {
            None => self.visit_land(at, 1.0, &[], self.model.step_reward, false, keep),
            Some(effects) => {
                let mut acc = 0.0;
                let mut chosen = &effects[effects.len() - 1];
                for eff in effects {
                    acc += eff.p;
                    if u < acc {
                        chosen = eff;
                        break;
                    }
                }
                self.visit_effect(at, chosen, 1.0, keep)
            }
        }
    }

    /// `state` with `changes` applied.
    #[inline]
    pub fn apply(&self, state: State, values: &[Value], changes: &[(usize, Value)]) -> State {
        let mut s = state;
        for &(var, v) in changes {
            // Take the old digit out first: `s + new` can pass u64::MAX in
            // a product near 2^64, `s - old` never goes below 0.
            s = s - values[var] as u64 * self.space.stride(var) + v as u64 * self.space.stride(var);
        }
        s
    }

    /// The exact, merged outcome distribution of `action` in `state`, into
    /// `out` (cleared first): one outcome per distinct `(next, reward,
    /// terminal)`, probabilities summed. A terminal state is absorbing: its
    /// one outcome is `(1, Some(state), 0, terminal)`.
    pub fn outcomes_into(&self, state: State, action: usize, out: &mut Vec<Outcome>) {
        out.clear();
        let mut values: SmallVec<[Value; 8]> = SmallVec::from_elem(0, self.num_vars());
        self.space.decode(state, &mut values);
        // Absorbing, as Gymnasium's `P[s][a] = [(1.0, s, 0, True)]`.
        if self.is_terminal_values(state, &values) {
            out.push(Outcome {
                p: 1.0,
                next: Some(state),
                reward: 0.0,
                terminal: true,
            });
            return;
        }
        // Merged on `(next, reward, terminal)`, which is what `deltas_into`
        // merges on: only real changes are listed, so the next state of a
        // delta that stays in the space determines its changes.
        let merge = self.moves[action].is_none();
        self.for_each_delta(state, &values, action, |d| {
            let o = Outcome {
                p: d.p,
                next: (!d.left).then(|| self.apply(state, &values, d.changes)),
                reward: d.reward,
                terminal: d.terminal,
            };
            if merge {
                if let Some(e) = out
                    .iter_mut()
                    .find(|e| e.next == o.next && e.reward == o.reward && e.terminal == o.terminal)
                {
                    e.p += o.p;
                    return;
                }
            }
            out.push(o);
        });
    }

    /// The exact, merged outcome distribution of `action` in `state`.
    pub fn outcomes(&self, state: State, action: usize) -> Vec<Outcome> {
        let mut out = Vec::with_capacity(4);
        self.outcomes_into(state, action, &mut out);
        out
    }

    /// Sample one step of `action` from non-terminal `state`.
    #[inline]
    pub fn step<R: Rng + ?Sized>(&self, state: State, action: usize, rng: &mut R) -> Transition {
        let mut values: SmallVec<[Value; 8]> = SmallVec::from_elem(0, self.num_vars());
        self.space.decode(state, &mut values);
        let d = self.sample_delta(state, &values, action, rng);
        Transition {
            next: (!d.left).then(|| self.apply(state, &values, &d.changes)),
            reward: d.reward,
            terminal: d.terminal,
        }
    }

    /// Fail (`porl::state_limit`) if the full product is larger than the
    /// context's state limit.
    pub fn check_limit(&self, ctx: &Context) -> Result<(), Error> {
        ctx.enumerate(self.space.len())
    }

    /// Every valid state, in increasing index (mixed-radix) order.
    pub fn valid_states(&self, ctx: &Context) -> Result<Vec<State>, Error> {
        self.check_limit(ctx)?;
        ctx.reserve(
            "the list of valid states",
            self.space.len() * std::mem::size_of::<State>() as u128,
        )?;
        let n = self.space.len() as u64;
        Ok((0..n).filter(|&s| self.is_valid(s)).collect())
    }

    /// The start distribution: uniform over the valid non-terminal states that
    /// satisfy the start condition, as `(state, probability)`.
    pub fn start_states(&self, ctx: &Context) -> Result<Vec<(State, f64)>, Error> {
        // A fixed start needs no enumeration.
        if let Some(s) = self.pinned {
            return Ok(if self.is_terminal(s) {
                Vec::new()
            } else {
                vec![(s, 1.0)]
            });
        }
        let states: Vec<State> = self
            .valid_states(ctx)?
            .into_iter()
            .filter(|&s| !self.is_terminal(s) && self.starts_in(s))
            .collect();
        let p = 1.0 / states.len().max(1) as f64;
        Ok(states.into_iter().map(|s| (s, p)).collect())
    }

    /// Whether `state` satisfies the start condition.
    pub fn starts_in(&self, state: State) -> bool {
        let view = Packed {
            space: &self.space,
            state,
        };
        self.model.start.cond.eval(&self.model, &view)
    }

    /// The same model with its rules scanned clause by clause instead of
    /// through their index: the tests' reference for the index.
    #[doc(hidden)]
    pub fn without_clause_index(mut self) -> Compiled {
        self.clause_index.iter_mut().for_each(|x| *x = None);
        self
    }

    /// How many rule actions have their clauses indexed.
    #[doc(hidden)]
    pub fn indexed_rules(&self) -> usize {
        self.clause_index.iter().filter(|x| x.is_some()).count()
    }

    /// The error of a start that [`Compiled::sample_start`] could not
    /// draw: how hard it tried, over how many states.
    pub fn no_start_found(&self) -> crate::diagnostics::Error {
        crate::diagnostics::Error::NoStartFound {
            draws: crate::diagnostics::group(u128::from(START_DRAWS)),
            size: crate::diagnostics::group(self.space.len()),
        }
    }

    /// Draw a state from the start distribution without enumerating: by
    /// rejection over the product, which needs no table.
    pub fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<State> {
        // A fixed start pins every variable: take it directly.
        if let Some(s) = self.pinned_start() {
            return (!self.is_terminal(s)).then_some(s);
        }
        self.sample_where(rng, |s| self.starts_in(s))
    }

    /// Draw a valid non-terminal state uniformly at random, by rejection.
    pub fn sample_any<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<State> {
        self.sample_where(rng, |_| true)
    }

    fn sample_where<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        keep: impl Fn(State) -> bool,
    ) -> Option<State> {
        let n = u64::try_from(self.space.len()).ok()?;
        if n == 0 {
            return None;
        }
        for _ in 0..START_DRAWS {
            let s = rng.gen_range(0..n);
            if self.is_valid(s) && !self.is_terminal(s) && keep(s) {
                return Some(s);
            }
        }
        None
    }

    /// The single start state when the start condition pins every variable
    /// with equalities (or objects with cells).
    pub fn pinned_start(&self) -> Option<State> {
        self.pinned
    }

    fn find_pinned_start(&self) -> Option<State> {
        use super::types::{CmpOp, Cond};
        let mut vals: Vec<Option<Value>> = vec![None; self.num_vars()];
        fn collect(c: &Cond, vals: &mut Vec<Option<Value>>, cc: &Compiled) -> bool {
            match c {
                Cond::Cmp {
                    var,
                    op: CmpOp::Eq,
                    value,
                } => {
                    vals[*var] = Some(*value);
                    true
                }
                Cond::At { object, cell } => match &cc.model.objects[*object].placement {
                    Placement::CellVar { var } => {
                        vals[*var] = Some(*cell);
                        true
                    }
                    Placement::Encoded { vars, codes } => {
                        for (k, &v) in vars.iter().enumerate() {
                            vals[v] = Some(codes[*cell as usize][k]);
                        }
                        true
                    }
                },
                Cond::And(cs) => cs.iter().all(|c| collect(c, vals, cc)),
                _ => false,
            }
        }
        if !collect(&self.model.start.cond, &mut vals, self) {
            return None;
        }
        let values: Option<Vec<Value>> = vals.into_iter().collect();
        let s = self.space.encode(&values?);
        (self.is_valid(s) && self.starts_in(s)).then_some(s)
    }

    /// Where move `action` leads its object from `cell`: the merged
    /// distribution over steps (`Step::Blocked` for staying put). Empty for
    /// a rule action.
    pub fn move_dist(&self, action: usize, cell: u32) -> SmallVec<[(f64, Step); 4]> {
        match &self.moves[action] {
            Some(mv) => mv.dist_at(&self.model.grids[mv.grid], cell),
            None => SmallVec::new(),
        }
    }

    /// A readable rendering of a state: `(x=2, y=9)`.
    pub fn show(&self, state: State) -> String {
        let parts: Vec<String> = (0..self.num_vars())
            .map(|i| {
                format!(
                    "{}={}",
                    self.model.vars[i].name,
                    self.model.label(i, self.space.get(state, i))
                )
            })
            .collect();
        format!("({})", parts.join(", "))
    }
}
