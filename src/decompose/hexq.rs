//! HEXQ, the baseline (spec §8): one level per variable, in order of how
//! often the variables change, with its table-size accounting.
//!
//! Everything is computed exactly from the compiled model.
//!
//! **Order.** For every variable, the expected number of times it changes in
//! one step when the state is drawn uniformly from the valid, non-terminal
//! states and the action uniformly from the primitive actions: the sum, over
//! every such `(s, a)` and every outcome, of the outcome's probability when
//! the variable's next value differs from its current one, divided by the
//! number of pairs. A terminal outcome with no next state (a door) changes
//! nothing; a terminal outcome that enters a state counts what it changes.
//! Each rate is rounded to nine significant digits (1e-9 relative) so that
//! symmetric variables tie exactly; the order is fastest first, ties broken
//! by declaration order.
//!
//! **Level 1** is the fastest variable, with the regions and exits of the
//! projection analysis (spec §3–4), taken from the caller's projections.
//! Every region contributes one subtask per distinct exit value, of
//! `|region| × |A|` entries.
//!
//! **Level e+1.** Its states are the pairs (level-e region, value of the
//! next variable in the order) that hold a valid state. The actions at such a
//! state are the exits `(u, a, C)` of its level-e region, distinct triples,
//! where `u` is an assignment of the first `e` variables (an exit *flattens*
//! to such an assignment plus a primitive action). Taking exit `(u, a, C)` at
//! `(R, v)` in context `c` (values of the variables not yet included) means
//! the concrete state `(u, v, c)` followed by the primitive `a`; exits with
//! the same `(u, a)` share their transitions. On this abstract MDP the rules
//! of spec §3–4 apply unchanged, with the level's state in place of the
//! projected value:
//! - a pair (state, exit) is stationary when the distribution of the next
//!   level state (or of "left the state space") is the same in every valid,
//!   non-terminal context;
//! - an outcome is an exit outcome when it changes a variable not yet
//!   included, terminates, or belongs to a non-stationary pair and changes
//!   the level state; its exit is `(u', a, C)` with `u'` the assignment of the
//!   first `e+1` variables and `C` the outcome's changed set over all
//!   variables (`ALL` when it terminates);
//! - stationary pairs give the edges; the regions are the strongly connected
//!   components; an edge between regions is an exit too, with the changed
//!   set of its outcome restricted to the level's variables (at level 1 that
//!   is `{i}`, as in the projection analysis).
//!
//! The subtasks of level e+1 are, per region, one per distinct exit state,
//! each storing the sum over the region's states of their number of actions.
//!
//! **Top level.** The level that adds the last variable stores, for each of
//! its states, one entry per action there. With a single variable the top
//! level is the variable's own values times `|A|`.

use std::collections::BTreeSet;

use petgraph::algo::tarjan_scc;
use petgraph::graph::DiGraph;
use rayon::prelude::*;
use serde::Serialize;
use smallvec::SmallVec;

use super::{ChangedSet, Projection};
use crate::model::{
    ActionKind, Compiled, Dir, LimitExceeded, Placement, Slip, Space, State, Step as GridStep,
    Value,
};

/// HEXQ's decomposition sizes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Hexq {
    /// Variable names, fastest-changing first.
    pub order: Vec<String>,
    /// Table entries per level, level 1 first; the last is the top level.
    pub level_entries: Vec<u64>,
    /// Sum over the levels.
    pub total_entries: u64,
    /// Each level in detail, level 1 first; the last is the top level.
    pub levels: Vec<HexqLevel>,
}

/// One HEXQ level.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HexqLevel {
    /// The variable this level adds.
    pub var: String,
    /// Its expected number of changes per uniformly random step (rounded to
    /// 1e-9 relative), which fixed its place in the order.
    pub change_rate: f64,
    /// Abstract states of the level (values of the variable at level 1).
    pub states: u64,
    /// Regions of the level; `None` at the top, which has none.
    pub regions: Option<u64>,
    /// Exits (distinct triples) of all regions; `None` at the top.
    pub exits: Option<u64>,
    /// Subtasks: distinct (region, exit state) pairs; 0 at the top.
    pub subtasks: u64,
    /// Table entries: the subtasks' tables, or the top level's table.
    pub entries: u64,
}

/// HEXQ over the compiled model. `level1` holds the projection analysis of
/// every variable (indexed by variable); the fastest one is reused as level 1.
pub fn hexq(cm: &Compiled, level1: &[Projection], limit: u64) -> Result<Hexq, LimitExceeded> {
    cm.check_limit(limit)?;
    let dy = Dynamics::new(cm);
    let rates = change_rates(&dy);
    let order = order_by_rate(&rates);
    hexq_ordered(&dy, level1, &order, &rates, limit)
}

/// No abstract state: the lookup failed.
const NONE: u32 = u32::MAX;
/// Projected symbol of an outcome with no next state.
const LEFT_SYM: u32 = u32::MAX;
/// Projected symbol of a next state outside every level state (a malformed
/// model); it counts as a change.
const LOST_SYM: u32 = u32::MAX - 1;
/// Distributions agree when every probability is within this of the other.
const TOLERANCE: f64 = 1e-9;

/// An exit of one level, flattened: at `at` (the first `e` variables of the
/// order assigned, the rest zero) take primitive `action`, which may change
/// `changed`. `state` is the level state holding `at`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct FlatExit {
    state: u32,
    at: State,
    action: usize,
    changed: ChangedSet,
}

/// One level of the hierarchy.
#[derive(Clone, Debug, Default)]
struct Level {
    /// The variable the level adds.
    var: usize,
    /// Domain size of `var`.
    radix: usize,
    /// `state_of[prev_region * radix + v]`, or [`NONE`]. Level 1 has a single
    /// notional previous region.
    state_of: Vec<u32>,
    /// `(previous region, value)` of every state, in increasing index.
    states: Vec<(u32, Value)>,
    /// Region of each state (empty at the top).
    region_of: Vec<u32>,
    /// States of each region, ascending (empty at the top).
    regions: Vec<Vec<u32>>,
    /// Exits of each region, sorted and distinct (empty at the top).
    exits: Vec<Vec<FlatExit>>,
}

/// The outcomes of one concrete step as a level reads them: next level
/// state, changed set, change restricted to the level's variables, and
/// probability.
type Signature = SmallVec<[(u32, ChangedSet, u64, f64); 8]>;

/// What one (state, exit action) pair of a level shows over its contexts.
#[derive(Default)]
struct PairResult {
    at: State,
    action: usize,
    stationary: bool,
    /// Next level states other than the current one (never the sentinels),
    /// with the changed sets, restricted to the level's variables, of the
    /// outcomes that reach them.
    next: SmallVec<[(u32, SmallVec<[u64; 2]>); 4]>,
    /// Changed sets of outcomes that change a later variable or terminate.
    exit_sets: SmallVec<[ChangedSet; 4]>,
    /// Changed sets of outcomes that change the level state.
    change_sets: SmallVec<[ChangedSet; 4]>,
}

fn push_unique<T: PartialEq, const N: usize>(v: &mut SmallVec<[T; N]>, x: T)
where
    [T; N]: smallvec::Array<Item = T>,
{
    if !v.contains(&x) {
        v.push(x);
    }
}

/// Round to nine significant digits.
fn round_rel(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32;
    let scale = 10f64.powi(8 - e);
    let r = (x * scale).round() / scale;
    if r.is_finite() {
        r
    } else {
        x
    }
}

/// `flags` bit: the state is valid.
const VALID: u8 = 1;
/// `flags` bit: the state is terminal (satisfies a goal).
const TERMINAL: u8 = 2;

/// One outcome as the analysis sees it.
#[derive(Clone, Copy, Debug)]
struct Out {
    p: f64,
    /// `None` when the episode leaves the state space (a door).
    next: Option<State>,
    terminal: bool,
    /// The variables whose value differs in `next` (0 without a next state).
    bits: u64,
    /// For a move that changed something, the object's new cell, else
    /// `u32::MAX`: it gives the new values without decoding `next`.
    moved: u32,
}

/// Where an object's cell is stored (mirrors the compiled model's locators).
enum Locate {
    Var {
        var: usize,
        cells: u32,
    },
    Table {
        vars: Vec<usize>,
        sub_stride: Vec<u64>,
        cell_of: Vec<u32>,
        codes: Vec<Vec<Value>>,
    },
}

/// The model's dynamics, with the semantics of [`Compiled::outcomes_into`]
/// (the unit tests compare the two on every state and action), restated
/// for speed: validity and termination of every state are tabulated once,
/// and a step reads the decoded values of its state, so it costs a few
/// table lookups instead of a goal evaluation and several divisions per
/// outcome. Rewards are left out: nothing in HEXQ's structure reads them.
struct Dynamics<'a> {
    cm: &'a Compiled,
    flags: Vec<u8>,
    locate: Vec<Locate>,
    /// Per action: `(object, choices)` for a move, each choice a probability
    /// and a direction (`None`: the object stays).
    moves: Vec<Option<(usize, Choices)>>,
    /// `resolved[action][cell]`: a move's choices from each cell of its
    /// object (empty for a rule).
    resolved: Vec<Vec<SmallVec<[Resolved; 4]>>>,
}

/// A move's choices: probability and direction (`None`: stay).
type Choices = SmallVec<[(f64, Option<Dir>); 4]>;

/// One choice of a move from one cell, resolved.
#[derive(Clone, Copy, Debug)]
struct Resolved {
    p: f64,
    /// Through a door: the episode ends with no next state.
    door: bool,
    /// Added to the state index.
    delta: i64,
    /// Variables changed.
    bits: u64,
    /// The new cell when something changed, else `u32::MAX`.
    moved: u32,
}

impl<'a> Dynamics<'a> {
    fn new(cm: &'a Compiled) -> Dynamics<'a> {
        let total = cm.space.len() as usize;
        let mut flags = vec![0u8; total];
        flags
            .par_chunks_mut(1 << 14)
            .enumerate()
            .for_each(|(k, chunk)| {
                let lo = (k << 14) as u64;
                for (i, f) in chunk.iter_mut().enumerate() {
                    let s = lo + i as u64;
                    if cm.is_valid(s) {
                        *f = VALID | if cm.is_terminal(s) { TERMINAL } else { 0 };
                    }
                }
            });
        let locate = cm
            .model
            .objects
            .iter()
            .map(|obj| match &obj.placement {
                Placement::CellVar { var } => Locate::Var {
                    var: *var,
                    cells: cm.model.grids[obj.grid].cells(),
                },
                Placement::Encoded { vars, codes } => {
                    let sub = Space::from_radix(vars.iter().map(|&v| cm.space.radix(v)).collect());
                    let mut cell_of = vec![u32::MAX; sub.len() as usize];
                    for (cell, code) in codes.iter().enumerate() {
                        cell_of[sub.encode(code) as usize] = cell as u32;
                    }
                    Locate::Table {
                        vars: vars.clone(),
                        sub_stride: (0..vars.len()).map(|k| sub.stride(k)).collect(),
                        cell_of,
                        codes: codes.clone(),
                    }
                }
            })
            .collect();
        let moves = cm
            .model
            .actions
            .iter()
            .map(|a| match a.kind {
                ActionKind::Move { object, dir, slip } => {
                    let mut choices: Choices = SmallVec::new();
                    match slip {
                        Slip::None => choices.push((1.0, Some(dir))),
                        Slip::Stay(p) => {
                            choices.push((1.0 - p, Some(dir)));
                            choices.push((p, None));
                        }
                        Slip::Others(p) => {
                            choices.push((1.0 - p, Some(dir)));
                            for d in Dir::ALL.into_iter().filter(|&d| d != dir) {
                                choices.push((p / 3.0, Some(d)));
                            }
                        }
                    }
                    choices.retain(|c| c.0 > 0.0);
                    Some((object, choices))
                }
                ActionKind::Rule { .. } => None,
            })
            .collect();
        let mut dy = Dynamics {
            cm,
            flags,
            locate,
            moves,
            resolved: Vec::new(),
        };
        dy.resolved = dy
            .moves
            .iter()
            .map(|mv| {
                let Some((object, choices)) = mv else {
                    return Vec::new();
                };
                let grid = &cm.model.grids[cm.model.objects[*object].grid];
                (0..grid.cells())
                    .map(|from| {
                        choices
                            .iter()
                            .map(|&(p, dir)| {
                                let step = dir.map_or(GridStep::Blocked, |d| {
                                    grid.steps[from as usize][d.index()]
                                });
                                match step {
                                    GridStep::Cell(to) => {
                                        let (delta, bits) = dy.shift(*object, from, to);
                                        Resolved {
                                            p,
                                            door: false,
                                            delta,
                                            bits,
                                            moved: if bits != 0 { to } else { u32::MAX },
                                        }
                                    }
                                    GridStep::Blocked | GridStep::Door => Resolved {
                                        p,
                                        door: step == GridStep::Door,
                                        delta: 0,
                                        bits: 0,
                                        moved: u32::MAX,
                                    },
                                }
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        dy
    }

    /// How the state index and the variables change when object `o` moves
    /// from cell `from` to cell `to`.
    fn shift(&self, o: usize, from: u32, to: u32) -> (i64, u64) {
        let space = &self.cm.space;
        let diff =
            |var: usize, a: Value, b: Value| (b as i64 - a as i64) * space.stride(var) as i64;
        match &self.locate[o] {
            Locate::Var { var, .. } => (diff(*var, from, to), self.code_bits(o, from, to)),
            Locate::Table { vars, codes, .. } => (
                vars.iter()
                    .enumerate()
                    .map(|(k, &v)| diff(v, codes[from as usize][k], codes[to as usize][k]))
                    .sum(),
                self.code_bits(o, from, to),
            ),
        }
    }

    /// Whether `s` is valid and not terminal: a state the analysis reads.
    #[inline]
    fn live(&self, s: State) -> bool {
        self.flags[s as usize] == VALID
    }

    /// Whether `s` is valid.
    #[inline]
    fn valid(&self, s: State) -> bool {
        self.flags[s as usize] & VALID != 0
    }

    /// The cell of object `o` in a state with values `vals`.
    #[inline]
    fn cell(&self, o: usize, vals: &[Value]) -> Option<u32> {
        match &self.locate[o] {
            Locate::Var { var, cells } => (vals[*var] < *cells).then_some(vals[*var]),
            Locate::Table {
                vars,
                sub_stride,
                cell_of,
                ..
            } => {
                let idx: u64 = vars
                    .iter()
                    .zip(sub_stride)
                    .map(|(&v, &st)| vals[v] as u64 * st)
                    .sum();
                let c = cell_of[idx as usize];
                (c != u32::MAX).then_some(c)
            }
        }
    }

    /// The variables that differ between object `o` at cell `from` and at
    /// cell `to`.
    fn code_bits(&self, o: usize, from: u32, to: u32) -> u64 {
        match &self.locate[o] {
            Locate::Var { var, .. } => u64::from(from != to) << var,
            Locate::Table { vars, codes, .. } => vars
                .iter()
                .enumerate()
                .filter(|&(k, _)| codes[from as usize][k] != codes[to as usize][k])
                .fold(0, |b, (_, &v)| b | 1 << v),
        }
    }

    #[inline]
    fn land(&self, p: f64, next: State, bits: u64, terminate: bool) -> Out {
        Out {
            p,
            next: Some(next),
            terminal: terminate || self.flags[next as usize] & TERMINAL != 0,
            bits,
            moved: u32::MAX,
        }
    }

    /// The value of variable `j` after outcome `o` of `action` from a state
    /// with values `vals`.
    #[inline]
    fn value_after(&self, action: usize, o: &Out, vals: &[Value], j: usize) -> Value {
        if o.bits & (1 << j) == 0 {
            return vals[j];
        }
        if let (Some((object, _)), true) = (&self.moves[action], o.moved != u32::MAX) {
            match &self.locate[*object] {
                Locate::Var { .. } => return o.moved,
                Locate::Table { vars, codes, .. } => {
                    if let Some(k) = vars.iter().position(|&v| v == j) {
                        return codes[o.moved as usize][k];
                    }
                }
            }
        }
        o.next.map_or(vals[j], |next| self.cm.space.get(next, j))
    }

    /// The outcomes of `action` in live state `s`, whose values are `vals`,
    /// into `out` (cleared first). Outcomes are not merged; callers
    /// accumulate by symbol.
    fn outcomes(&self, s: State, vals: &[Value], action: usize, out: &mut SmallVec<[Out; 8]>) {
        out.clear();
        let cm = self.cm;
        if let Some((object, choices)) = &self.moves[action] {
            match self.cell(*object, vals) {
                Some(c) => {
                    for r in &self.resolved[action][c as usize] {
                        out.push(if r.door {
                            Out {
                                p: r.p,
                                next: None,
                                terminal: true,
                                bits: 0,
                                moved: u32::MAX,
                            }
                        } else {
                            Out {
                                moved: r.moved,
                                ..self.land(r.p, s.wrapping_add_signed(r.delta), r.bits, false)
                            }
                        });
                    }
                }
                // Off the grid (an extra value): the object stays.
                None => out.extend(choices.iter().map(|&(p, _)| self.land(p, s, 0, false))),
            }
            return;
        }
        let ActionKind::Rule { clauses } = &cm.model.actions[action].kind else {
            return;
        };
        match clauses.iter().find(|c| c.guard.eval(&cm.model, vals)) {
            None => out.push(self.land(1.0, s, 0, false)),
            Some(clause) => {
                for eff in clause.effects.iter().filter(|e| e.p > 0.0) {
                    // As the compiled model reads an assignment: the
                    // values that differ from the current ones, the last
                    // such one per variable.
                    let mut fin: SmallVec<[(usize, Value); 4]> = SmallVec::new();
                    for &(var, value) in &eff.assign {
                        if vals[var] != value {
                            match fin.iter_mut().find(|(v, _)| *v == var) {
                                Some(e) => e.1 = value,
                                None => fin.push((var, value)),
                            }
                        }
                    }
                    let mut next = s;
                    let mut bits = 0u64;
                    for (var, value) in fin {
                        let old = vals[var];
                        if old != value {
                            let st = cm.space.stride(var);
                            next = next - old as u64 * st + value as u64 * st;
                            bits |= 1 << var;
                        }
                    }
                    out.push(self.land(eff.p, next, bits, eff.terminate));
                }
            }
        }
    }
}

/// Per variable, the expected number of changes per uniformly random
/// (valid non-terminal state, action) pair, rounded by [`round_rel`].
///
/// A move changes only its object's variables, by an amount that depends
/// only on the object's cell, so moves are summed per cell, weighted by the
/// number of valid non-terminal states with the object there; rules are
/// evaluated state by state.
fn change_rates(dy: &Dynamics) -> Vec<f64> {
    let cm = dy.cm;
    let n = cm.num_vars();
    let actions = cm.num_actions();
    let cells: Vec<usize> = cm
        .model
        .objects
        .iter()
        .map(|o| cm.model.grids[o.grid].cells() as usize)
        .collect();
    let rules: Vec<usize> = (0..actions).filter(|&a| dy.moves[a].is_none()).collect();
    let total = u64::try_from(cm.space.len()).unwrap_or(u64::MAX);
    let chunk = 1u64 << 14;
    let chunks: Vec<(u64, u64)> = (0..total.div_ceil(chunk))
        .map(|k| (k * chunk, ((k + 1) * chunk).min(total)))
        .collect();
    // Per chunk: live states, live states per (object, cell), rule sums.
    // Collected in chunk order and summed sequentially: the same result on
    // any number of threads.
    type Part = (u64, Vec<Vec<u64>>, Vec<f64>);
    let parts: Vec<Part> = chunks
        .par_iter()
        .map(|&(lo, hi)| {
            let mut live = 0u64;
            let mut at: Vec<Vec<u64>> = cells.iter().map(|&c| vec![0; c]).collect();
            let mut sums = vec![0.0; n];
            let mut buf: SmallVec<[Out; 8]> = SmallVec::new();
            let mut vals = vec![0 as Value; n];
            for s in lo..hi {
                if !dy.live(s) {
                    continue;
                }
                live += 1;
                cm.space.decode(s, &mut vals);
                for (o, counts) in at.iter_mut().enumerate() {
                    if let Some(c) = dy.cell(o, &vals) {
                        counts[c as usize] += 1;
                    }
                }
                for &a in &rules {
                    dy.outcomes(s, &vals, a, &mut buf);
                    for o in &buf {
                        add_bits(&mut sums, o.bits, o.p);
                    }
                }
            }
            (live, at, sums)
        })
        .collect();
    let mut live = 0u64;
    let mut at: Vec<Vec<u64>> = cells.iter().map(|&c| vec![0; c]).collect();
    let mut sums = vec![0.0; n];
    for (l, a, s) in parts {
        live += l;
        for (acc, x) in at.iter_mut().flatten().zip(a.into_iter().flatten()) {
            *acc += x;
        }
        for (acc, x) in sums.iter_mut().zip(s) {
            *acc += x;
        }
    }
    for (object, choices) in dy.moves.iter().flatten() {
        let grid = &cm.model.grids[cm.model.objects[*object].grid];
        for (c, &k) in at[*object].iter().enumerate() {
            if k == 0 {
                continue;
            }
            for &(p, dir) in choices {
                let Some(d) = dir else { continue };
                if let GridStep::Cell(to) = grid.steps[c][d.index()] {
                    add_bits(&mut sums, dy.code_bits(*object, c as u32, to), k as f64 * p);
                }
            }
        }
    }
    let pairs = live as f64 * actions as f64;
    sums.into_iter()
        .map(|x| {
            if pairs == 0.0 {
                0.0
            } else {
                round_rel(x / pairs)
            }
        })
        .collect()
}

/// Add `p` to `sums[j]` for every variable `j` in `bits`.
#[inline]
fn add_bits(sums: &mut [f64], mut bits: u64, p: f64) {
    while bits != 0 {
        sums[bits.trailing_zeros() as usize] += p;
        bits &= bits - 1;
    }
}

#[cfg(test)]
/// [`change_rates`] the slow way, every (state, action) pair: the tests'
/// reference.
///
/// Per variable, the expected number of changes per uniformly random
/// (valid non-terminal state, action) pair, rounded by [`round_rel`].
fn change_rates_brute(dy: &Dynamics) -> Vec<f64> {
    let cm = dy.cm;
    let n = cm.num_vars();
    let actions = cm.num_actions();
    let total = u64::try_from(cm.space.len()).unwrap_or(u64::MAX);
    let chunk = 1u64 << 14;
    let chunks: Vec<(u64, u64)> = (0..total.div_ceil(chunk))
        .map(|k| (k * chunk, ((k + 1) * chunk).min(total)))
        .collect();
    // Collected in chunk order and summed sequentially: the same result on
    // any number of threads.
    let parts: Vec<(u64, Vec<f64>)> = chunks
        .par_iter()
        .map(|&(lo, hi)| {
            let mut sums = vec![0.0; n];
            let mut pairs = 0u64;
            let mut buf: SmallVec<[Out; 8]> = SmallVec::new();
            let mut cur = vec![0 as Value; n];
            for s in lo..hi {
                if !dy.live(s) {
                    continue;
                }
                cm.space.decode(s, &mut cur);
                for a in 0..actions {
                    dy.outcomes(s, &cur, a, &mut buf);
                    pairs += 1;
                    for o in &buf {
                        let mut bits = o.bits;
                        while bits != 0 {
                            sums[bits.trailing_zeros() as usize] += o.p;
                            bits &= bits - 1;
                        }
                    }
                }
            }
            (pairs, sums)
        })
        .collect();
    let mut sums = vec![0.0; n];
    let mut pairs = 0u64;
    for (p, s) in parts {
        pairs += p;
        for (acc, x) in sums.iter_mut().zip(s) {
            *acc += x;
        }
    }
    sums.into_iter()
        .map(|x| {
            if pairs == 0 {
                0.0
            } else {
                round_rel(x / pairs as f64)
            }
        })
        .collect()
}

/// Variables fastest first, ties by declaration order.
fn order_by_rate(rates: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..rates.len()).collect();
    order.sort_by(|&i, &j| {
        rates[j]
            .partial_cmp(&rates[i])
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(i.cmp(&j))
    });
    order
}

/// The level state of concrete `s` at level `upto` (0-based), walking the
/// levels below it.
fn level_state(levels: &[Level], upto: usize, value: impl Fn(usize) -> Value) -> u32 {
    let mut r = 0usize;
    for (k, lv) in levels.iter().enumerate().take(upto + 1) {
        let v = value(lv.var) as usize;
        let sid = lv.state_of[r * lv.radix + v];
        if sid == NONE {
            return NONE;
        }
        if k == upto {
            return sid;
        }
        r = lv.region_of[sid as usize] as usize;
    }
    NONE
}

/// Level 1 from the projection analysis of its variable.
fn first_level(cm: &Compiled, p: &Projection) -> Level {
    let var = p.var;
    let radix = cm.space.radix(var) as usize;
    let stride = cm.space.stride(var);
    let mut state_of = vec![NONE; radix];
    let mut states = Vec::new();
    let mut region_of = Vec::new();
    for (v, slot) in state_of.iter_mut().enumerate() {
        if let Some(Some(r)) = p.region_of.get(v) {
            *slot = states.len() as u32;
            states.push((0, v as Value));
            region_of.push(*r as u32);
        }
    }
    let regions = p
        .regions
        .iter()
        .map(|reg| {
            reg.values
                .iter()
                .filter_map(|&v| state_of.get(v as usize).copied())
                .filter(|&sid| sid != NONE)
                .collect()
        })
        .collect();
    let exits = p
        .regions
        .iter()
        .map(|reg| {
            let mut ex: Vec<FlatExit> = reg
                .exits
                .iter()
                .filter_map(|e| {
                    let sid = *state_of.get(e.value as usize)?;
                    (sid != NONE).then_some(FlatExit {
                        state: sid,
                        at: e.value as u64 * stride,
                        action: e.action,
                        changed: e.changed,
                    })
                })
                .collect();
            ex.sort();
            ex.dedup();
            ex
        })
        .collect();
    Level {
        var,
        radix,
        state_of,
        states,
        region_of,
        regions,
        exits,
    }
}

/// Whether every state of the product is valid (no encoded objects).
fn all_valid(cm: &Compiled) -> bool {
    cm.model
        .objects
        .iter()
        .all(|o| matches!(o.placement, Placement::CellVar { .. }))
}

/// The states of the level after `levels` that adds variable `var`: the pairs
/// (region of the last level, value of `var`) that hold a valid state.
fn next_states(dy: &Dynamics, levels: &[Level], var: usize) -> Level {
    let cm = dy.cm;
    let prev = levels.last().map_or(1, |l| l.regions.len());
    let radix = cm.space.radix(var) as usize;
    let held: Vec<bool> = if all_valid(cm) {
        vec![true; prev * radix]
    } else {
        let total = cm.space.len() as u64;
        let chunk = 1u64 << 14;
        let chunks: Vec<(u64, u64)> = (0..total.div_ceil(chunk))
            .map(|k| (k * chunk, ((k + 1) * chunk).min(total)))
            .collect();
        let upto = levels.len() - 1;
        chunks
            .par_iter()
            .fold(
                || vec![false; prev * radix],
                |mut held, &(lo, hi)| {
                    for s in lo..hi {
                        if !dy.valid(s) {
                            continue;
                        }
                        let sid = level_state(levels, upto, |j| cm.space.get(s, j));
                        if sid == NONE {
                            continue;
                        }
                        let r = levels[upto].region_of[sid as usize] as usize;
                        held[r * radix + cm.space.get(s, var) as usize] = true;
                    }
                    held
                },
            )
            .reduce(
                || vec![false; prev * radix],
                |mut a, b| {
                    a.iter_mut().zip(b).for_each(|(x, y)| *x |= y);
                    a
                },
            )
    };
    let mut state_of = vec![NONE; prev * radix];
    let mut states = Vec::new();
    for (idx, &h) in held.iter().enumerate() {
        if h {
            state_of[idx] = states.len() as u32;
            states.push(((idx / radix) as u32, (idx % radix) as Value));
        }
    }
    Level {
        var,
        radix,
        state_of,
        states,
        ..Level::default()
    }
}

/// The transitions, edges, regions and exits of `level`, the level after
/// `levels`, whose not-yet-included variables are `later`.
fn analyse(dy: &Dynamics, levels: &[Level], level: &mut Level, later: &[usize]) {
    let cm = dy.cm;
    let below = levels.last().expect("level 1 exists");
    let stride = cm.space.stride(level.var);
    let n = cm.num_vars();
    let upto = levels.len();
    let mut level_mask = 0u64;
    for lv in levels.iter().chain(std::iter::once(&*level)) {
        level_mask |= 1 << lv.var;
    }
    let contexts: u64 = later.iter().map(|&j| cm.space.radix(j)).product();
    // The level itself joins the lookup chain for next states.
    let mut chain: Vec<Level> = levels.to_vec();
    chain.push(Level {
        var: level.var,
        radix: level.radix,
        state_of: level.state_of.clone(),
        ..Level::default()
    });
    let chain = &chain;

    let results: Vec<Vec<PairResult>> = level
        .states
        .par_iter()
        .enumerate()
        .map(|(sid, &(r, v))| {
            let sid = sid as u32;
            let mut pairs: Vec<(State, usize)> = below.exits[r as usize]
                .iter()
                .map(|e| (e.at, e.action))
                .collect();
            pairs.dedup();
            let mut buf: SmallVec<[Out; 8]> = SmallVec::new();
            let mut ctx = vec![0 as Value; later.len()];
            let mut vals = vec![0 as Value; n];
            let mut sig: Signature = SmallVec::new();
            let mut last: Signature = SmallVec::new();
            pairs
                .into_iter()
                .map(|(at, action)| {
                    let base = at + v as u64 * stride;
                    let mut res = PairResult {
                        at: base,
                        action,
                        stationary: true,
                        ..PairResult::default()
                    };
                    let mut reference: Option<SmallVec<[(u32, f64); 4]>> = None;
                    last.clear();
                    let mut memo: SmallVec<[(u32, u64, u32); 8]> = SmallVec::new();
                    ctx.iter_mut().for_each(|c| *c = 0);
                    cm.space.decode(base, &mut vals);
                    for k in 0..contexts {
                        if k > 0 {
                            // Odometer over the later variables, last fastest.
                            for i in (0..later.len()).rev() {
                                ctx[i] += 1;
                                if (ctx[i] as u64) < cm.space.radix(later[i]) {
                                    vals[later[i]] = ctx[i];
                                    break;
                                }
                                ctx[i] = 0;
                                vals[later[i]] = 0;
                            }
                        }
                        let s = later
                            .iter()
                            .zip(&ctx)
                            .fold(base, |acc, (&j, &c)| acc + c as u64 * cm.space.stride(j));
                        if !dy.live(s) {
                            continue;
                        }
                        dy.outcomes(s, &vals, action, &mut buf);
                        // What the analysis reads of each outcome: its next
                        // level state, changed set, the change restricted to
                        // the level's variables, and probability.
                        sig.clear();
                        for o in &buf {
                            let (sym, changed) = match o.next {
                                None => (LEFT_SYM, ChangedSet::ALL),
                                Some(_) => {
                                    // The level state moves only when a level
                                    // variable does.
                                    let lbits = o.bits & level_mask;
                                    let cached = memo.iter().find(|m| {
                                        o.moved != u32::MAX && m.0 == o.moved && m.1 == lbits
                                    });
                                    let sym = if lbits == 0 {
                                        sid
                                    } else if let Some(m) = cached {
                                        m.2
                                    } else {
                                        let value = |j: usize| dy.value_after(action, o, &vals, j);
                                        let w = match level_state(chain, upto, value) {
                                            NONE => LOST_SYM,
                                            w => w,
                                        };
                                        // A move's next level state depends
                                        // only on where the object went: the
                                        // level's values are fixed by the pair.
                                        if o.moved != u32::MAX {
                                            memo.push((o.moved, lbits, w));
                                        }
                                        w
                                    };
                                    let c = if o.terminal {
                                        ChangedSet::ALL
                                    } else {
                                        ChangedSet(o.bits)
                                    };
                                    (sym, c)
                                }
                            };
                            sig.push((sym, changed, o.bits & level_mask, o.p));
                        }
                        // Most contexts repeat the previous one exactly.
                        if sig == last {
                            continue;
                        }
                        std::mem::swap(&mut sig, &mut last);
                        let mut dist: SmallVec<[(u32, f64); 4]> = SmallVec::new();
                        for &(sym, changed, restricted, p) in &last {
                            match dist.iter_mut().find(|(x, _)| *x == sym) {
                                Some(e) => e.1 += p,
                                None => dist.push((sym, p)),
                            }
                            if changed.is_all() || changed.0 & !level_mask != 0 {
                                push_unique(&mut res.exit_sets, changed);
                            }
                            if sym != sid {
                                push_unique(&mut res.change_sets, changed);
                                if sym != LEFT_SYM && sym != LOST_SYM {
                                    match res.next.iter_mut().find(|(w, _)| *w == sym) {
                                        Some((_, sets)) => push_unique(sets, restricted),
                                        None => {
                                            let mut sets = SmallVec::new();
                                            sets.push(restricted);
                                            res.next.push((sym, sets));
                                        }
                                    }
                                }
                            }
                        }
                        dist.sort_by_key(|e| e.0);
                        match &reference {
                            None => reference = Some(dist),
                            Some(r) => {
                                let same = r.len() == dist.len()
                                    && r.iter()
                                        .zip(&dist)
                                        .all(|(x, y)| x.0 == y.0 && (x.1 - y.1).abs() <= TOLERANCE);
                                if !same {
                                    res.stationary = false;
                                }
                            }
                        }
                    }
                    res
                })
                .collect()
        })
        .collect();

    // Regions: strongly connected components of the stationary edges.
    let count = level.states.len();
    let mut graph = DiGraph::<u32, ()>::with_capacity(count, count * 4);
    let nodes: Vec<_> = (0..count).map(|s| graph.add_node(s as u32)).collect();
    for (sid, rs) in results.iter().enumerate() {
        for res in rs.iter().filter(|r| r.stationary) {
            for &(w, _) in &res.next {
                graph.add_edge(nodes[sid], nodes[w as usize], ());
            }
        }
    }
    let mut sccs: Vec<Vec<u32>> = tarjan_scc(&graph)
        .into_iter()
        .map(|c| {
            let mut vs: Vec<u32> = c.into_iter().map(|nd| graph[nd]).collect();
            vs.sort_unstable();
            vs
        })
        .collect();
    sccs.sort();
    let mut region_of = vec![0u32; count];
    for (r, c) in sccs.iter().enumerate() {
        for &s in c {
            region_of[s as usize] = r as u32;
        }
    }

    // Exits, per region.
    let mut exits: Vec<BTreeSet<FlatExit>> = vec![BTreeSet::new(); sccs.len()];
    for (sid, rs) in results.iter().enumerate() {
        let set = &mut exits[region_of[sid] as usize];
        let state = sid as u32;
        for res in rs {
            let mut add = |changed: ChangedSet| {
                set.insert(FlatExit {
                    state,
                    at: res.at,
                    action: res.action,
                    changed,
                });
            };
            res.exit_sets.iter().for_each(|&c| add(c));
            if res.stationary {
                for (w, sets) in &res.next {
                    if region_of[*w as usize] != region_of[sid] {
                        sets.iter().for_each(|&b| add(ChangedSet(b)));
                    }
                }
            } else {
                res.change_sets.iter().for_each(|&c| add(c));
            }
        }
    }
    level.region_of = region_of;
    level.regions = sccs;
    level.exits = exits.into_iter().map(|s| s.into_iter().collect()).collect();
}

/// Distinct exit states of each region.
fn exit_states(level: &Level) -> Vec<u64> {
    level
        .exits
        .iter()
        .map(|ex| {
            let states: BTreeSet<u32> = ex.iter().map(|e| e.state).collect();
            states.len() as u64
        })
        .collect()
}

/// HEXQ with a given variable order (the public entry computes it).
fn hexq_ordered(
    dy: &Dynamics,
    level1: &[Projection],
    order: &[usize],
    rates: &[f64],
    limit: u64,
) -> Result<Hexq, LimitExceeded> {
    let cm = dy.cm;
    cm.check_limit(limit)?;
    let names: Vec<String> = order
        .iter()
        .map(|&i| cm.model.vars[i].name.clone())
        .collect();
    let a = cm.num_actions() as u64;
    let mut out: Vec<HexqLevel> = Vec::new();
    let Some(&first) = order.first() else {
        return Ok(Hexq {
            order: names,
            level_entries: Vec::new(),
            total_entries: 0,
            levels: Vec::new(),
        });
    };
    let projection = match level1.iter().find(|p| p.var == first) {
        Some(p) => p.clone(),
        None => {
            // Not given: compute it.
            let ev = super::discover_exact(cm, limit)?;
            super::project(&ev, &ev.present[first], first)
        }
    };
    let mut levels = vec![first_level(cm, &projection)];
    let rate = |i: usize| rates.get(i).copied().unwrap_or(0.0);
    let l1 = &levels[0];
    if order.len() == 1 {
        out.push(HexqLevel {
            var: names[0].clone(),
            change_rate: rate(first),
            states: l1.states.len() as u64,
            regions: None,
            exits: None,
            subtasks: 0,
            entries: l1.states.len() as u64 * a,
        });
    } else {
        let per = exit_states(l1);
        out.push(HexqLevel {
            var: names[0].clone(),
            change_rate: rate(first),
            states: l1.states.len() as u64,
            regions: Some(l1.regions.len() as u64),
            exits: Some(l1.exits.iter().map(|e| e.len() as u64).sum()),
            subtasks: per.iter().sum(),
            entries: l1
                .regions
                .iter()
                .zip(&per)
                .map(|(r, &k)| k * r.len() as u64 * a)
                .sum(),
        });
    }
    for (e, &var) in order.iter().enumerate().skip(1) {
        let mut level = next_states(dy, &levels, var);
        let below = levels.last().expect("level 1 exists");
        let actions_at: Vec<u64> = level
            .states
            .iter()
            .map(|&(r, _)| below.exits[r as usize].len() as u64)
            .collect();
        if e + 1 == order.len() {
            out.push(HexqLevel {
                var: names[e].clone(),
                change_rate: rate(var),
                states: level.states.len() as u64,
                regions: None,
                exits: None,
                subtasks: 0,
                entries: actions_at.iter().sum(),
            });
            break;
        }
        analyse(dy, &levels, &mut level, &order[e + 1..]);
        let per = exit_states(&level);
        out.push(HexqLevel {
            var: names[e].clone(),
            change_rate: rate(var),
            states: level.states.len() as u64,
            regions: Some(level.regions.len() as u64),
            exits: Some(level.exits.iter().map(|x| x.len() as u64).sum()),
            subtasks: per.iter().sum(),
            entries: level
                .regions
                .iter()
                .zip(&per)
                .map(|(states, &k)| k * states.iter().map(|&s| actions_at[s as usize]).sum::<u64>())
                .sum(),
        });
        levels.push(level);
    }
    let level_entries: Vec<u64> = out.iter().map(|l| l.entries).collect();
    Ok(Hexq {
        order: names,
        total_entries: level_entries.iter().sum(),
        level_entries,
        levels: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decompose::{discover_exact, present_values, project};
    use crate::model::{
        Action, ActionKind, Clause, CmpOp, Cond, Dir, Effect, Goal, Grid, Model, Object, Slip,
        Start, Step, Variable, VariableKind, DEFAULT_STATE_LIMIT,
    };
    use miette::SourceSpan;

    fn span() -> SourceSpan {
        (0, 0).into()
    }

    fn range_var(name: &str, size: usize) -> Variable {
        Variable {
            name: name.to_string(),
            labels: (0..size).map(|i| i.to_string()).collect(),
            kind: VariableKind::Range { lo: 0 },
            span: span(),
        }
    }

    /// The one-room of spec §11: a 10×10 grid encoded as two range
    /// variables, four moves that stay with probability 0.2, and a door
    /// north of (2,9).
    fn one_room() -> Compiled {
        let (w, h) = (10u32, 10u32);
        let steps = (0..w * h)
            .map(|cell| {
                let (x, y) = (cell % w, cell / w);
                let north = if y + 1 < h {
                    Step::Cell(cell + w)
                } else if x == 2 {
                    Step::Door
                } else {
                    Step::Blocked
                };
                let east = if x + 1 < w {
                    Step::Cell(cell + 1)
                } else {
                    Step::Blocked
                };
                let south = if y > 0 {
                    Step::Cell(cell - w)
                } else {
                    Step::Blocked
                };
                let west = if x > 0 {
                    Step::Cell(cell - 1)
                } else {
                    Step::Blocked
                };
                [north, east, south, west]
            })
            .collect();
        let grid = Grid {
            name: "room".into(),
            width: w,
            height: h,
            steps,
            landmarks: vec![None; (w * h) as usize],
            span: span(),
        };
        let codes = (0..w * h).map(|c| vec![c % w, c / w]).collect();
        let object = Object {
            name: "agent".into(),
            grid: 0,
            placement: Placement::Encoded {
                vars: vec![0, 1],
                codes,
            },
            span: span(),
        };
        let actions = Dir::ALL
            .iter()
            .map(|&dir| Action {
                name: format!("{dir:?}"),
                kind: ActionKind::Move {
                    object: 0,
                    dir,
                    slip: Slip::Stay(0.2),
                },
                span: span(),
            })
            .collect();
        Compiled::new(Model {
            name: "one_room".into(),
            vars: vec![range_var("x", 10), range_var("y", 10)],
            grids: vec![grid],
            objects: vec![object],
            actions,
            step_reward: -1.0,
            goals: Vec::new(),
            exit_reward: 0.0,
            start: Start {
                cond: Cond::True,
                span: span(),
            },
        })
    }

    fn projections(cm: &Compiled) -> Vec<Projection> {
        let ev = discover_exact(cm, DEFAULT_STATE_LIMIT).unwrap();
        let present = present_values(cm);
        (0..cm.num_vars())
            .map(|i| project(&ev, &present[i], i))
            .collect()
    }

    fn eq(var: usize, value: Value) -> Cond {
        Cond::Cmp {
            var,
            op: CmpOp::Eq,
            value,
        }
    }

    /// A deterministic rule: where `guard` holds, assign `assign`.
    fn clause(guard: Cond, assign: Vec<(usize, Value)>) -> Clause {
        Clause {
            guard,
            effects: vec![Effect {
                p: 1.0,
                assign,
                reward: 0.0,
                terminate: false,
                span: span(),
            }],
            span: span(),
        }
    }

    fn rule(name: &str, clauses: Vec<Clause>) -> Action {
        Action {
            name: name.into(),
            kind: ActionKind::Rule { clauses },
            span: span(),
        }
    }

    fn rules_model(vars: Vec<Variable>, actions: Vec<Action>, goals: Vec<Goal>) -> Compiled {
        Compiled::new(Model {
            name: "rules".into(),
            vars,
            grids: Vec::new(),
            objects: Vec::new(),
            actions,
            step_reward: -1.0,
            goals,
            exit_reward: 0.0,
            start: Start {
                cond: Cond::True,
                span: span(),
            },
        })
    }

    /// Three bits `a, b, c`: `ta` toggles `a`; `tb` toggles `b` when `a = 1`
    /// and `c = 0`; `tc` toggles `c` when `a = b = 1`.
    fn three_bits() -> Compiled {
        let ta = rule(
            "ta",
            vec![
                clause(eq(0, 0), vec![(0, 1)]),
                clause(eq(0, 1), vec![(0, 0)]),
            ],
        );
        let tb = rule(
            "tb",
            (0..2)
                .map(|b| {
                    clause(
                        Cond::And(vec![eq(0, 1), eq(2, 0), eq(1, b)]),
                        vec![(1, 1 - b)],
                    )
                })
                .collect(),
        );
        let tc = rule(
            "tc",
            (0..2)
                .map(|c| {
                    clause(
                        Cond::And(vec![eq(0, 1), eq(1, 1), eq(2, c)]),
                        vec![(2, 1 - c)],
                    )
                })
                .collect(),
        );
        rules_model(
            vec![range_var("a", 2), range_var("b", 2), range_var("c", 2)],
            vec![ta, tb, tc],
            Vec::new(),
        )
    }

    #[test]
    fn one_room_is_610_in_either_order() {
        let cm = one_room();
        let p = projections(&cm);
        let h = hexq(&cm, &p, DEFAULT_STATE_LIMIT).unwrap();
        assert_eq!(h.order, vec!["x", "y"]);
        assert_eq!(h.level_entries, vec![400, 210]);
        assert_eq!(h.total_entries, 610);
        assert_eq!(h.levels[0].exits, Some(21));
        assert_eq!(h.levels[0].subtasks, 10);
        assert_eq!(h.levels[1].states, 10);
        assert_eq!(h.levels[0].change_rate, h.levels[1].change_rate);
        assert!((h.levels[0].change_rate - 0.36).abs() < 1e-12);

        let dy = Dynamics::new(&cm);
        let rates = change_rates(&dy);
        let h = hexq_ordered(&dy, &p, &[1, 0], &rates, DEFAULT_STATE_LIMIT).unwrap();
        assert_eq!(h.order, vec!["y", "x"]);
        assert_eq!(h.level_entries, vec![400, 210]);
        assert_eq!(h.total_entries, 610);
    }

    #[test]
    fn three_bits_levels_by_hand() {
        let cm = three_bits();
        let p = projections(&cm);
        let h = hexq(&cm, &p, DEFAULT_STATE_LIMIT).unwrap();
        // a changes at every `ta` (1/3); b and c each in a quarter of the
        // states under one action (1/12), a tie kept in declaration order.
        assert_eq!(h.order, vec!["a", "b", "c"]);
        let rates: Vec<f64> = h.levels.iter().map(|l| l.change_rate).collect();
        assert!((rates[0] - 1.0 / 3.0).abs() < 1e-9);
        assert_eq!(rates[1], rates[2]);
        // Level 1: a is one region {0, 1} with exits (1, tb, {b}) and
        // (1, tc, {c}): one exit state, 2 values × 3 actions.
        let l = &h.levels[0];
        assert_eq!(
            (l.states, l.regions, l.exits, l.subtasks, l.entries),
            (2, Some(1), Some(2), 1, 6)
        );
        // Level 2: states (R, b=0) and (R, b=1), two actions each. `tb` is
        // not stationary (it depends on c), so there are no edges: two
        // singleton regions, with exits ((1,0), tb, {b}) and ((1,1), tb, {b}),
        // ((1,1), tc, {c}); each region one exit state × 2 actions.
        let l = &h.levels[1];
        assert_eq!(
            (l.states, l.regions, l.exits, l.subtasks, l.entries),
            (2, Some(2), Some(3), 2, 4)
        );
        // Top: (R0, c) × 1 action + (R1, c) × 2 actions.
        let l = &h.levels[2];
        assert_eq!((l.states, l.regions, l.entries), (4, None, 6));
        assert_eq!(h.total_entries, 16);
    }

    #[test]
    fn stationary_level_two_merges_into_one_region() {
        // As three_bits, but `tb` ignores c: level 2 is one region with one
        // exit ((1,1), tc, {c}).
        let ta = rule(
            "ta",
            vec![
                clause(eq(0, 0), vec![(0, 1)]),
                clause(eq(0, 1), vec![(0, 0)]),
            ],
        );
        let tb = rule(
            "tb",
            (0..2)
                .map(|b| clause(Cond::And(vec![eq(0, 1), eq(1, b)]), vec![(1, 1 - b)]))
                .collect(),
        );
        let tc = rule(
            "tc",
            (0..2)
                .map(|c| {
                    clause(
                        Cond::And(vec![eq(0, 1), eq(1, 1), eq(2, c)]),
                        vec![(2, 1 - c)],
                    )
                })
                .collect(),
        );
        let cm = rules_model(
            vec![range_var("a", 2), range_var("b", 2), range_var("c", 2)],
            vec![ta, tb, tc],
            Vec::new(),
        );
        let p = projections(&cm);
        let h = hexq(&cm, &p, DEFAULT_STATE_LIMIT).unwrap();
        assert_eq!(h.order, vec!["a", "b", "c"]);
        let l = &h.levels[1];
        assert_eq!(
            (l.states, l.regions, l.exits, l.subtasks, l.entries),
            (2, Some(1), Some(1), 1, 4)
        );
        assert_eq!(h.level_entries, vec![6, 4, 2]);
        assert_eq!(h.total_entries, 12);
    }

    #[test]
    fn goal_exits_and_single_variable() {
        // One counter 0..3, `up` adds one; reaching 3 is the goal. With one
        // variable the top level is the flat table over its values.
        let up = rule(
            "up",
            (0..3).map(|v| clause(eq(0, v), vec![(0, v + 1)])).collect(),
        );
        let cm = rules_model(
            vec![range_var("n", 4)],
            vec![up],
            vec![Goal {
                cond: eq(0, 3),
                reward: 0.0,
                span: span(),
            }],
        );
        let p = projections(&cm);
        let h = hexq(&cm, &p, DEFAULT_STATE_LIMIT).unwrap();
        assert_eq!(h.order, vec!["n"]);
        assert_eq!(h.level_entries, vec![4]);
        assert_eq!(h.total_entries, 4);
    }

    #[test]
    fn ordering_rounds_and_breaks_ties() {
        assert_eq!(round_rel(0.1 + 0.2), round_rel(0.3));
        assert_eq!(order_by_rate(&[0.1, 0.3, 0.3, 0.2]), vec![1, 2, 3, 0]);
    }

    /// A `size`×`size` kitchen with the breakfast rules: bowl, milk and
    /// cereal (which can also be in the stomach) slip into the other three
    /// directions, `eat` at the table, and the goal with bowl in the sink
    /// and milk in the fridge. A door in the west wall ends the episode.
    fn kitchen(size: u32) -> Compiled {
        let steps = (0..size * size)
            .map(|cell| {
                let (x, y) = (cell % size, cell / size);
                [
                    if y + 1 < size {
                        Step::Cell(cell + size)
                    } else {
                        Step::Blocked
                    },
                    if x + 1 < size {
                        Step::Cell(cell + 1)
                    } else {
                        Step::Blocked
                    },
                    if y > 0 {
                        Step::Cell(cell - size)
                    } else {
                        Step::Blocked
                    },
                    if x > 0 {
                        Step::Cell(cell - 1)
                    } else if y == 1 {
                        Step::Door
                    } else {
                        Step::Blocked
                    },
                ]
            })
            .collect();
        let cells = size * size;
        let grid = Grid {
            name: "kitchen".into(),
            width: size,
            height: size,
            steps,
            landmarks: vec![None; cells as usize],
            span: span(),
        };
        let var = |name: &str, extras: usize| Variable {
            name: name.into(),
            labels: (0..cells as usize + extras)
                .map(|i| i.to_string())
                .collect(),
            kind: VariableKind::Cell { grid: 0, extras },
            span: span(),
        };
        let vars = vec![var("bowl", 0), var("milk", 0), var("cereal", 1)];
        let objects = (0..3)
            .map(|o| Object {
                name: vars[o].name.clone(),
                grid: 0,
                placement: Placement::CellVar { var: o },
                span: span(),
            })
            .collect();
        let mut actions: Vec<Action> = Vec::new();
        for object in 0..3 {
            for dir in Dir::ALL {
                actions.push(Action {
                    name: format!("{object}{dir:?}"),
                    kind: ActionKind::Move {
                        object,
                        dir,
                        slip: Slip::Others(0.2),
                    },
                    span: span(),
                });
            }
        }
        let (table, sink, fridge) = (size + 1, size - 1, cells - 1);
        let at = |object: usize, cell: u32| Cond::At { object, cell };
        actions.push(rule(
            "eat",
            vec![clause(
                Cond::And(vec![at(0, table), at(1, table), at(2, table)]),
                vec![(2, cells)],
            )],
        ));
        let goals = vec![Goal {
            cond: Cond::And(vec![eq(2, cells), at(0, sink), at(1, fridge)]),
            reward: 100.0,
            span: span(),
        }];
        Compiled::new(Model {
            name: "kitchen".into(),
            vars,
            grids: vec![grid],
            objects,
            actions,
            step_reward: -1.0,
            goals,
            exit_reward: 0.0,
            start: Start {
                cond: Cond::True,
                span: span(),
            },
        })
    }

    /// A rule model with a stochastic, terminating effect and a repeated
    /// assignment.
    fn odd_rules() -> Compiled {
        let mut jump = clause(eq(0, 1), vec![(1, 2), (1, 0)]);
        jump.effects[0].p = 0.5;
        jump.effects.push(Effect {
            p: 0.5,
            assign: vec![(0, 2)],
            reward: 0.0,
            terminate: true,
            span: span(),
        });
        let step = rule(
            "step",
            (0..2).map(|v| clause(eq(0, v), vec![(0, v + 1)])).collect(),
        );
        rules_model(
            vec![range_var("a", 3), range_var("b", 3)],
            vec![step, rule("jump", vec![jump])],
            vec![Goal {
                cond: eq(1, 2),
                reward: 0.0,
                span: span(),
            }],
        )
    }

    #[test]
    fn dynamics_match_the_compiled_model() {
        for cm in [one_room(), three_bits(), kitchen(3), odd_rules()] {
            let dy = Dynamics::new(&cm);
            let mut buf = SmallVec::new();
            for s in 0..cm.space.len() as u64 {
                assert_eq!(dy.valid(s), cm.is_valid(s));
                if !cm.is_valid(s) || cm.is_terminal(s) {
                    assert!(!dy.live(s));
                    continue;
                }
                assert!(dy.live(s));
                let vals = cm.space.values(s);
                for a in 0..cm.num_actions() {
                    dy.outcomes(s, &vals, a, &mut buf);
                    let mut mine: Vec<(Option<State>, bool, f64)> = Vec::new();
                    for o in &buf {
                        if let Some(next) = o.next {
                            let bits = (0..cm.num_vars())
                                .filter(|&j| cm.space.get(next, j) != vals[j])
                                .fold(0u64, |b, j| b | 1 << j);
                            assert_eq!(o.bits, bits);
                            for j in 0..cm.num_vars() {
                                assert_eq!(dy.value_after(a, o, &vals, j), cm.space.get(next, j));
                            }
                        }
                        match mine.iter_mut().find(|m| m.0 == o.next && m.1 == o.terminal) {
                            Some(m) => m.2 += o.p,
                            None => mine.push((o.next, o.terminal, o.p)),
                        }
                    }
                    let mut theirs: Vec<(Option<State>, bool, f64)> = Vec::new();
                    for o in cm.outcomes(s, a) {
                        match theirs
                            .iter_mut()
                            .find(|m| m.0 == o.next && m.1 == o.terminal)
                        {
                            Some(m) => m.2 += o.p,
                            None => theirs.push((o.next, o.terminal, o.p)),
                        }
                    }
                    let key = |m: &(Option<State>, bool, f64)| (m.0, m.1);
                    mine.sort_by_key(key);
                    theirs.sort_by_key(key);
                    assert_eq!(mine.len(), theirs.len(), "state {s} action {a}");
                    for (x, y) in mine.iter().zip(&theirs) {
                        assert_eq!(key(x), key(y));
                        assert!((x.2 - y.2).abs() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn change_rates_by_cell_match_the_brute_force() {
        for cm in [
            one_room(),
            three_bits(),
            kitchen(3),
            kitchen(4),
            odd_rules(),
        ] {
            let dy = Dynamics::new(&cm);
            let fast = change_rates(&dy);
            let slow = change_rates_brute(&dy);
            for (f, s) in fast.iter().zip(&slow) {
                assert!(
                    (f - s).abs() <= 1e-9 * s.abs().max(1e-12),
                    "{fast:?} {slow:?}"
                );
            }
        }
    }

    #[test]
    fn kitchen_levels() {
        // Bowl and milk are symmetric (tie, declaration order); the cereal
        // changes less (it rests in the stomach).
        let cm = kitchen(4);
        let p = projections(&cm);
        let h = hexq(&cm, &p, DEFAULT_STATE_LIMIT).unwrap();
        assert_eq!(h.order, vec!["bowl", "milk", "cereal"]);
        assert_eq!(h.levels[0].change_rate, h.levels[1].change_rate);
        assert!(h.levels[2].change_rate < h.levels[1].change_rate);
        assert_eq!(h.levels.len(), 3);
        assert_eq!(h.levels[1].states, 16);
        assert_eq!(h.levels[2].states, 17 * h.levels[1].regions.unwrap());
        assert_eq!(h.total_entries, h.level_entries.iter().sum::<u64>());
        // Forcing the order through the same entry agrees.
        let dy = Dynamics::new(&cm);
        let rates = change_rates(&dy);
        let again = hexq_ordered(&dy, &p, &[0, 1, 2], &rates, DEFAULT_STATE_LIMIT).unwrap();
        assert_eq!(again, h);
    }

    #[test]
    fn limit_is_checked() {
        let cm = one_room();
        let p = projections(&cm);
        assert!(hexq(&cm, &p, 50).is_err());
    }
}
