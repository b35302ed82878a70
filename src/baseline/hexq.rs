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

use rayon::prelude::*;
use serde::Serialize;
use smallvec::SmallVec;

use crate::context::Context;
use crate::decompose::scc::regions;
use crate::decompose::{ChangedSet, Projection};
use crate::error::Error;
use crate::model::{ActionKind, Compiled, Delta, Overlay, Placement, State, Value, Values};
use crate::numeric::{same_dist, CHUNK};
use crate::progress::Progress;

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
/// every variable (indexed by variable); the fastest one is reused as the
/// first level. The context's progress is told of each pass: the change
/// rates and each level's valid states over the product's states, each
/// level's analysis over its level states.
pub fn hexq(cm: &Compiled, level1: &[Projection], ctx: &Context) -> Result<Hexq, Error> {
    cm.check_limit(ctx)?;
    // The levels' tables: at most a few words per product state.
    ctx.reserve("HEXQ's level tables", cm.space.len() * 16)?;
    let tab = Tables {
        cm,
        progress: ctx.progress(),
    };
    let rates = change_rates(&tab);
    let order = order_by_rate(&rates);
    hexq_ordered(&tab, level1, &order, &rates, ctx)
}

/// No abstract state: the lookup failed.
const NONE: u32 = u32::MAX;
/// Projected symbol of an outcome with no next state.
const LEFT_SYM: u32 = u32::MAX;
/// Projected symbol of a next state outside every level state (a malformed
/// model); it counts as a change.
const LOST_SYM: u32 = u32::MAX - 1;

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

/// Some variables' new values, as in [`Delta::changes`].
type Changes = SmallVec<[(usize, Value); 2]>;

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

/// The compiled model as the analysis reads it: validity from the
/// encodings' lookup tables, termination from the model's one terminal
/// table (no copy of either). All dynamics come from
/// [`Compiled::deltas_into`] and [`Compiled::apply`].
struct Tables<'a> {
    cm: &'a Compiled,
    /// Told of each pass over the states or level states.
    progress: &'a dyn Progress,
}

impl<'a> Tables<'a> {
    #[cfg(test)]
    fn new(cm: &'a Compiled) -> Tables<'a> {
        Tables {
            cm,
            progress: &crate::progress::Quiet,
        }
    }

    /// Whether `s` is valid and not terminal: a state the analysis reads.
    #[inline]
    fn live(&self, s: State) -> bool {
        self.cm.is_valid(s) && !self.cm.is_terminal(s)
    }

    /// Whether `s` is valid.
    #[inline]
    fn valid(&self, s: State) -> bool {
        self.cm.is_valid(s)
    }
}

/// The variables an outcome changes.
#[inline]
fn changed_bits(d: &Delta) -> u64 {
    d.changes.iter().fold(0, |b, &(var, _)| b | 1 << var)
}

/// Half-open chunks of the state indices, for the parallel scans.
fn chunks(cm: &Compiled) -> Vec<(u64, u64)> {
    let total = u64::try_from(cm.space.len()).unwrap_or(u64::MAX);
    let chunk = CHUNK;
    (0..total.div_ceil(chunk))
        .map(|k| (k * chunk, ((k + 1) * chunk).min(total)))
        .collect()
}

/// Per variable, the expected number of changes per uniformly random
/// (valid non-terminal state, action) pair, rounded by [`round_rel`].
///
/// A move changes only its object's variables, to values fixed by the
/// object's cell, so each move is evaluated once per cell (at the first live
/// state with the object there; one more slot for off its grid) and weighted
/// by the number of live states with the object there; rules are evaluated
/// state by state.
fn change_rates(tab: &Tables) -> Vec<f64> {
    let cm = tab.cm;
    let n = cm.num_vars();
    let actions = cm.num_actions();
    let cells: Vec<usize> = cm
        .model
        .objects
        .iter()
        .map(|o| cm.model.grids[o.grid].cells() as usize + 1)
        .collect();
    let mover = |a: usize| match cm.model.actions[a].kind {
        ActionKind::Move { object, .. } => Some(object),
        ActionKind::Rule { .. } => None,
    };
    let rules: Vec<usize> = (0..actions).filter(|&a| mover(a).is_none()).collect();
    // Per chunk: live states, live states and the first of them per
    // (object, cell), rule sums. Collected in chunk order and summed
    // sequentially: the same result on any number of threads.
    type Part = (u64, Vec<Vec<(u64, State)>>, Vec<f64>);
    let fresh =
        || -> Vec<Vec<(u64, State)>> { cells.iter().map(|&c| vec![(0, State::MAX); c]).collect() };
    tab.progress
        .phase("HEXQ change rates", chunks(cm).last().map_or(0, |c| c.1));
    let parts: Vec<Part> = chunks(cm)
        .par_iter()
        .map(|&(lo, hi)| {
            let mut live = 0u64;
            let mut at = fresh();
            let mut sums = vec![0.0; n];
            let mut buf: Vec<Delta> = Vec::with_capacity(8);
            let mut vals = vec![0 as Value; n];
            for s in lo..hi {
                if !tab.live(s) {
                    continue;
                }
                live += 1;
                cm.space.decode(s, &mut vals);
                for (o, counts) in at.iter_mut().enumerate() {
                    let off = counts.len() - 1;
                    let c = cm.cell_of(o, vals.as_slice()).map_or(off, |c| c as usize);
                    let e = &mut counts[c];
                    e.0 += 1;
                    e.1 = e.1.min(s);
                }
                for &a in &rules {
                    cm.deltas_into(s, &vals, a, &mut buf);
                    for d in &buf {
                        add_bits(&mut sums, changed_bits(d), d.p);
                    }
                }
            }
            tab.progress.advance(hi - lo);
            (live, at, sums)
        })
        .collect();
    let mut live = 0u64;
    let mut at = fresh();
    let mut sums = vec![0.0; n];
    for (l, a, s) in parts {
        live += l;
        for (acc, x) in at.iter_mut().flatten().zip(a.into_iter().flatten()) {
            acc.0 += x.0;
            acc.1 = acc.1.min(x.1);
        }
        for (acc, x) in sums.iter_mut().zip(s) {
            *acc += x;
        }
    }
    let mut buf: Vec<Delta> = Vec::with_capacity(8);
    let mut vals = vec![0 as Value; n];
    for (o, slots) in at.iter().enumerate() {
        for &(k, s) in slots {
            if k == 0 {
                continue;
            }
            cm.space.decode(s, &mut vals);
            for a in (0..actions).filter(|&a| mover(a) == Some(o)) {
                cm.deltas_into(s, &vals, a, &mut buf);
                for d in &buf {
                    add_bits(&mut sums, changed_bits(d), k as f64 * d.p);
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
/// reference for the per-cell shortcut.
fn change_rates_brute(tab: &Tables) -> Vec<f64> {
    let cm = tab.cm;
    let n = cm.num_vars();
    let actions = cm.num_actions();
    // Collected in chunk order and summed sequentially: the same result on
    // any number of threads.
    let parts: Vec<(u64, Vec<f64>)> = chunks(cm)
        .par_iter()
        .map(|&(lo, hi)| {
            let mut sums = vec![0.0; n];
            let mut pairs = 0u64;
            let mut buf: Vec<Delta> = Vec::new();
            let mut cur = vec![0 as Value; n];
            for s in lo..hi {
                if !tab.live(s) {
                    continue;
                }
                cm.space.decode(s, &mut cur);
                for a in 0..actions {
                    cm.deltas_into(s, &cur, a, &mut buf);
                    pairs += 1;
                    for d in &buf {
                        add_bits(&mut sums, changed_bits(d), d.p);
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
fn next_states(tab: &Tables, levels: &[Level], var: usize) -> Level {
    let cm = tab.cm;
    let prev = levels.last().map_or(1, |l| l.regions.len());
    let radix = cm.space.radix(var) as usize;
    let held: Vec<bool> = if all_valid(cm) {
        vec![true; prev * radix]
    } else {
        let upto = levels.len() - 1;
        let name = format!("HEXQ level {} states", levels.len() + 1);
        tab.progress
            .phase(&name, chunks(cm).last().map_or(0, |c| c.1));
        chunks(cm)
            .par_iter()
            .fold(
                || vec![false; prev * radix],
                |mut held, &(lo, hi)| {
                    for s in lo..hi {
                        if !tab.valid(s) {
                            continue;
                        }
                        let sid = level_state(levels, upto, |j| cm.space.get(s, j));
                        if sid == NONE {
                            continue;
                        }
                        let r = levels[upto].region_of[sid as usize] as usize;
                        held[r * radix + cm.space.get(s, var) as usize] = true;
                    }
                    tab.progress.advance(hi - lo);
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
fn analyse(tab: &Tables, levels: &[Level], level: &mut Level, later: &[usize]) {
    let scan = LevelScan::new(tab, levels, level, later);
    let name = format!("HEXQ level {}", levels.len() + 1);
    tab.progress.phase(&name, level.states.len() as u64);
    let results: Vec<Vec<PairResult>> = level
        .states
        .par_iter()
        .enumerate()
        .map(|(sid, &(r, v))| scan.state_pairs(sid as u32, r, v))
        .collect();
    let (sccs, region_of) = stationary_regions(&results);
    level.exits = region_exits(&results, &region_of, sccs.len());
    level.region_of = region_of;
    level.regions = sccs;
}

/// The regions of a level: the strongly connected components of its
/// stationary edges, and the region of each level state.
fn stationary_regions(results: &[Vec<PairResult>]) -> (Vec<Vec<u32>>, Vec<u32>) {
    let count = results.len();
    let mut edges = Vec::with_capacity(count * 4);
    for (sid, rs) in results.iter().enumerate() {
        for res in rs.iter().filter(|r| r.stationary) {
            edges.extend(res.next.iter().map(|&(w, _)| (sid as u32, w)));
        }
    }
    let (sccs, regions) = regions(count, &edges, |_| true);
    let region_of: Vec<u32> = regions
        .into_iter()
        .map(|r| r.expect("every level state is kept") as u32)
        .collect();
    (sccs, region_of)
}

/// The exits of each of `regions` regions, sorted and distinct: the exit
/// outcomes of every pair, and the stationary edges that leave the region.
fn region_exits(
    results: &[Vec<PairResult>],
    region_of: &[u32],
    regions: usize,
) -> Vec<Vec<FlatExit>> {
    let mut exits: Vec<BTreeSet<FlatExit>> = vec![BTreeSet::new(); regions];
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
    exits.into_iter().map(|s| s.into_iter().collect()).collect()
}

/// What the analysis of one level reads throughout: the level below, the
/// lookup chain through the level itself, and the contexts.
struct LevelScan<'a> {
    tab: &'a Tables<'a>,
    /// The level below, whose exits are this level's actions.
    below: &'a Level,
    /// The levels below and this one (its states only), so that next states
    /// are looked up through this level too.
    chain: Vec<Level>,
    /// This level's index in `chain`.
    upto: usize,
    /// The variables of this level and those below, as bits.
    level_mask: u64,
    /// The stride of this level's variable.
    stride: u64,
    /// The variables not yet included: a pair's contexts.
    later: &'a [usize],
    /// The number of contexts, the product of `later`'s domains.
    contexts: u64,
}

/// The buffers that one level state's pairs reuse.
struct Scratch {
    /// The outcomes of the current step.
    buf: Vec<Delta>,
    /// The current context: the values of the later variables.
    ctx: Vec<Value>,
    /// The current state's values.
    vals: Vec<Value>,
    /// The current context's signature, and the last one that differed.
    sig: Signature,
    last: Signature,
    /// Next level states by the outcome's changes to the level's
    /// variables, for the current pair: the level's values are fixed by
    /// the pair, so those changes determine the next level state.
    memo: SmallVec<[(Changes, u32); 8]>,
}

impl<'a> LevelScan<'a> {
    /// The scan of `level`, the level after `levels`, whose
    /// not-yet-included variables are `later`.
    fn new(
        tab: &'a Tables<'a>,
        levels: &'a [Level],
        level: &Level,
        later: &'a [usize],
    ) -> LevelScan<'a> {
        let cm = tab.cm;
        let mut level_mask = 0u64;
        for lv in levels.iter().chain(std::iter::once(level)) {
            level_mask |= 1 << lv.var;
        }
        let mut chain: Vec<Level> = levels.to_vec();
        chain.push(Level {
            var: level.var,
            radix: level.radix,
            state_of: level.state_of.clone(),
            ..Level::default()
        });
        LevelScan {
            tab,
            below: levels.last().expect("level 1 exists"),
            chain,
            upto: levels.len(),
            level_mask,
            stride: cm.space.stride(level.var),
            later,
            contexts: later.iter().map(|&j| cm.space.radix(j)).product(),
        }
    }

    /// What each exit action of region `r` of the level below shows at
    /// level state `sid`, which pairs `r` with value `v`.
    fn state_pairs(&self, sid: u32, r: u32, v: Value) -> Vec<PairResult> {
        let mut pairs: Vec<(State, usize)> = self.below.exits[r as usize]
            .iter()
            .map(|e| (e.at, e.action))
            .collect();
        pairs.dedup();
        let mut sc = Scratch {
            buf: Vec::with_capacity(8),
            ctx: vec![0 as Value; self.later.len()],
            vals: vec![0 as Value; self.tab.cm.num_vars()],
            sig: SmallVec::new(),
            last: SmallVec::new(),
            memo: SmallVec::new(),
        };
        let done = pairs
            .into_iter()
            .map(|(at, action)| self.pair(sid, at + v as u64 * self.stride, action, &mut sc))
            .collect();
        self.tab.progress.advance(1);
        done
    }

    /// What the pair (`base`, `action`) of level state `sid` shows over
    /// every valid, non-terminal context.
    fn pair(&self, sid: u32, base: State, action: usize, sc: &mut Scratch) -> PairResult {
        let cm = self.tab.cm;
        let mut res = PairResult {
            at: base,
            action,
            stationary: true,
            ..PairResult::default()
        };
        let mut reference: Option<SmallVec<[(u32, f64); 4]>> = None;
        sc.last.clear();
        sc.memo.clear();
        sc.ctx.iter_mut().for_each(|c| *c = 0);
        cm.space.decode(base, &mut sc.vals);
        for k in 0..self.contexts {
            if k > 0 {
                self.next_context(sc);
            }
            let s = self
                .later
                .iter()
                .zip(&sc.ctx)
                .fold(base, |acc, (&j, &c)| acc + c as u64 * cm.space.stride(j));
            if !self.tab.live(s) {
                continue;
            }
            cm.deltas_into(s, &sc.vals, action, &mut sc.buf);
            self.signature(sid, sc);
            // Most contexts repeat the previous one exactly.
            if sc.sig == sc.last {
                continue;
            }
            std::mem::swap(&mut sc.sig, &mut sc.last);
            let dist = self.record(sid, &sc.last, &mut res);
            match &reference {
                None => reference = Some(dist),
                Some(r) => {
                    if !same_dist(r, &dist) {
                        res.stationary = false;
                    }
                }
            }
        }
        res
    }

    /// The next context: an odometer over the later variables, last
    /// fastest.
    fn next_context(&self, sc: &mut Scratch) {
        let later = self.later;
        for i in (0..later.len()).rev() {
            sc.ctx[i] += 1;
            if (sc.ctx[i] as u64) < self.tab.cm.space.radix(later[i]) {
                sc.vals[later[i]] = sc.ctx[i];
                break;
            }
            sc.ctx[i] = 0;
            sc.vals[later[i]] = 0;
        }
    }

    /// What the analysis reads of each outcome in `sc.buf`, into `sc.sig`:
    /// its next level state, changed set, the change restricted to the
    /// level's variables, and probability.
    fn signature(&self, sid: u32, sc: &mut Scratch) {
        let level_mask = self.level_mask;
        let Scratch {
            buf,
            vals,
            sig,
            memo,
            ..
        } = sc;
        sig.clear();
        for d in buf.iter() {
            let bits = changed_bits(d);
            let lbits = bits & level_mask;
            let (sym, changed) = if d.left {
                (LEFT_SYM, ChangedSet::ALL)
            } else {
                // The level state moves only when a level variable does.
                let ours = || d.changes.iter().filter(|c| level_mask >> c.0 & 1 == 1);
                let sym = if lbits == 0 {
                    sid
                } else if let Some(m) = memo.iter().find(|m| m.0.iter().eq(ours())) {
                    m.1
                } else {
                    let next = Overlay {
                        base: vals,
                        changes: &d.changes,
                    };
                    let w = match level_state(&self.chain, self.upto, |j| next.value(j)) {
                        NONE => LOST_SYM,
                        w => w,
                    };
                    memo.push((ours().copied().collect(), w));
                    w
                };
                let c = if d.terminal {
                    ChangedSet::ALL
                } else {
                    ChangedSet(bits)
                };
                (sym, c)
            };
            sig.push((sym, changed, lbits, d.p));
        }
    }

    /// Record the outcomes `sig` of level state `sid` in `res`: the exit
    /// sets, the change sets and the next level states. Returns the
    /// distribution of the next level state, by symbol.
    fn record(&self, sid: u32, sig: &Signature, res: &mut PairResult) -> SmallVec<[(u32, f64); 4]> {
        let level_mask = self.level_mask;
        let mut dist: SmallVec<[(u32, f64); 4]> = SmallVec::new();
        for &(sym, changed, restricted, p) in sig {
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
        dist
    }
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
    tab: &Tables,
    level1: &[Projection],
    order: &[usize],
    rates: &[f64],
    ctx: &Context,
) -> Result<Hexq, Error> {
    let cm = tab.cm;
    cm.check_limit(ctx)?;
    let names: Vec<String> = order
        .iter()
        .map(|&i| cm.model.vars[i].name.clone())
        .collect();
    let a = cm.num_actions() as u64;
    let Some(&first) = order.first() else {
        return Ok(Hexq {
            order: names,
            level_entries: Vec::new(),
            total_entries: 0,
            levels: Vec::new(),
        });
    };
    let projection = first_projection(cm, level1, first, ctx)?;
    let mut levels = vec![first_level(cm, &projection)];
    let rate = |i: usize| rates.get(i).copied().unwrap_or(0.0);
    // At level 1 every state has every primitive action.
    let l1 = &levels[0];
    let all_actions = vec![a; l1.states.len()];
    let mut out: Vec<HexqLevel> = vec![if order.len() == 1 {
        top_row(names[0].clone(), rate(first), l1, &all_actions)
    } else {
        level_row(names[0].clone(), rate(first), l1, &all_actions)
    }];
    for (e, &var) in order.iter().enumerate().skip(1) {
        let mut level = next_states(tab, &levels, var);
        let below = levels.last().expect("level 1 exists");
        let actions_at: Vec<u64> = level
            .states
            .iter()
            .map(|&(r, _)| below.exits[r as usize].len() as u64)
            .collect();
        if e + 1 == order.len() {
            out.push(top_row(names[e].clone(), rate(var), &level, &actions_at));
            break;
        }
        analyse(tab, &levels, &mut level, &order[e + 1..]);
        out.push(level_row(names[e].clone(), rate(var), &level, &actions_at));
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

/// The projection analysis of variable `first`: the caller's, or computed
/// when not given.
fn first_projection(
    cm: &Compiled,
    level1: &[Projection],
    first: usize,
    ctx: &Context,
) -> Result<Projection, Error> {
    match level1.iter().find(|p| p.var == first) {
        Some(p) => Ok(p.clone()),
        None => {
            let ev = crate::decompose::discover_exact(cm, &ctx.quiet())?;
            Ok(crate::decompose::project(&ev, &ev.present[first], first))
        }
    }
}

/// The row of a level below the top, which adds `var`: its regions,
/// exits and subtasks, each subtask storing its region's actions, of which
/// state `s` has `actions_at[s]`.
fn level_row(var: String, change_rate: f64, level: &Level, actions_at: &[u64]) -> HexqLevel {
    let per = exit_states(level);
    HexqLevel {
        var,
        change_rate,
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
    }
}

/// The row of the top level, which adds `var`: one entry per action at
/// each of its states, of which state `s` has `actions_at[s]`.
fn top_row(var: String, change_rate: f64, level: &Level, actions_at: &[u64]) -> HexqLevel {
    HexqLevel {
        var,
        change_rate,
        states: level.states.len() as u64,
        regions: None,
        exits: None,
        subtasks: 0,
        entries: actions_at.iter().sum(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decompose::{discover_exact, present_values, project};
    use crate::model::{
        Action, ActionKind, Clause, CmpOp, Cond, Dir, Effect, Goal, Grid, Model, Object, Slip,
        Start, Step, Variable, VariableKind,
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
            sets: Vec::new(),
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
                    slip: Slip::stay(0.2),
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
            time_limit: None,
            start: Start {
                cond: Cond::True,
                span: span(),
            },
        })
    }

    fn projections(cm: &Compiled) -> Vec<Projection> {
        let ev = discover_exact(cm, &Context::default()).unwrap();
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
                reward: -1.0,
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
            time_limit: None,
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
        let h = hexq(&cm, &p, &Context::default()).unwrap();
        assert_eq!(h.order, vec!["x", "y"]);
        assert_eq!(h.level_entries, vec![400, 210]);
        assert_eq!(h.total_entries, 610);
        assert_eq!(h.levels[0].exits, Some(21));
        assert_eq!(h.levels[0].subtasks, 10);
        assert_eq!(h.levels[1].states, 10);
        assert_eq!(h.levels[0].change_rate, h.levels[1].change_rate);
        assert!((h.levels[0].change_rate - 0.36).abs() < 1e-12);

        let tab = Tables::new(&cm);
        let rates = change_rates(&tab);
        let h = hexq_ordered(&tab, &p, &[1, 0], &rates, &Context::default()).unwrap();
        assert_eq!(h.order, vec!["y", "x"]);
        assert_eq!(h.level_entries, vec![400, 210]);
        assert_eq!(h.total_entries, 610);
    }

    #[test]
    fn three_bits_levels_by_hand() {
        let cm = three_bits();
        let p = projections(&cm);
        let h = hexq(&cm, &p, &Context::default()).unwrap();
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
        let h = hexq(&cm, &p, &Context::default()).unwrap();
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
        let h = hexq(&cm, &p, &Context::default()).unwrap();
        assert_eq!(h.order, vec!["n"]);
        assert_eq!(h.level_entries, vec![4]);
        assert_eq!(h.total_entries, 4);
    }

    #[test]
    fn ordering_rounds_and_breaks_ties() {
        assert_eq!(round_rel(0.1 + 0.2), round_rel(0.3));
        assert_eq!(order_by_rate(&[0.1, 0.3, 0.3, 0.2]), vec![1, 2, 3, 0]);
    }

    /// The `size`×`size` kitchen's grid: open inside, with a door in the
    /// west wall on the second row.
    fn kitchen_grid(size: u32) -> Grid {
        let cells = size * size;
        let steps = (0..cells)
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
        Grid {
            name: "kitchen".into(),
            width: size,
            height: size,
            steps,
            landmarks: vec![None; cells as usize],
            sets: Vec::new(),
            span: span(),
        }
    }

    /// A `size`×`size` kitchen with the breakfast rules: bowl, milk and
    /// cereal (which can also be in the stomach) slip into the other three
    /// directions, `eat` at the table, and the goal with bowl in the sink
    /// and milk in the fridge. A door in the west wall ends the episode.
    fn kitchen(size: u32) -> Compiled {
        let cells = size * size;
        let grid = kitchen_grid(size);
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
                        slip: Slip::others(0.2),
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
            time_limit: None,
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
            reward: -1.0,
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
    fn change_rates_by_cell_match_the_brute_force() {
        for cm in [
            one_room(),
            three_bits(),
            kitchen(3),
            kitchen(4),
            odd_rules(),
        ] {
            let tab = Tables::new(&cm);
            for st in 0..cm.space.len() as u64 {
                assert_eq!(tab.valid(st), cm.is_valid(st));
                assert_eq!(tab.live(st), cm.is_valid(st) && !cm.is_terminal(st));
            }
            let fast = change_rates(&tab);
            let slow = change_rates_brute(&tab);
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
        let h = hexq(&cm, &p, &Context::default()).unwrap();
        assert_eq!(h.order, vec!["bowl", "milk", "cereal"]);
        assert_eq!(h.levels[0].change_rate, h.levels[1].change_rate);
        assert!(h.levels[2].change_rate < h.levels[1].change_rate);
        assert_eq!(h.levels.len(), 3);
        assert_eq!(h.levels[1].states, 16);
        assert_eq!(h.levels[2].states, 17 * h.levels[1].regions.unwrap());
        // Level 1: every bowl cell is an exit state (the other objects'
        // moves change other variables from every cell), so 16 subtasks of
        // 16 cells × 13 actions. The upper levels are pinned as computed.
        assert_eq!(h.level_entries, vec![16 * 16 * 13, 68_864, 37_281]);
        assert_eq!(h.total_entries, 3328 + 68_864 + 37_281);
        // Forcing the order through the same entry agrees.
        let tab = Tables::new(&cm);
        let rates = change_rates(&tab);
        let again = hexq_ordered(&tab, &p, &[0, 1, 2], &rates, &Context::default()).unwrap();
        assert_eq!(again, h);
    }

    #[test]
    fn limit_is_checked() {
        let cm = one_room();
        let p = projections(&cm);
        assert!(hexq(&cm, &p, &Context::default().with_max_states(50)).is_err());
    }
}
