//! The automatic partial-order decomposition (the paper's §3, made exact by
//! the decomposition spec): per-variable exits and regions, abstract states,
//! multi-tasking actions, subtasks and table sizes.
//!
//! Both discovery paths produce an [`Evidence`]; everything after that is
//! shared, so the two paths agree whenever their evidence does.

mod evidence;
mod exact;
mod sample;
pub(crate) mod scc;
mod structure;
mod useful;

use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;
use smallvec::SmallVec;

pub use evidence::{ChangedSet, Evidence, PairEvidence, LEFT};
pub use exact::discover_exact;
pub use sample::{default_explore_steps, discover_sampled, PairModel, SampleOptions, VarModels};
pub use structure::discover_structure;
pub use useful::{factors, Fallback};

use crate::context::Context;
use crate::error::Error;
use crate::model::{Compiled, Placement, State, Value};

/// How the evidence was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Discovery {
    /// From the compiled model, reading this many state-action pairs.
    Exact { pairs: u64 },
    /// From random exploration of this many primitive steps.
    Sampled { steps: u64, seed: u64 },
    /// From the compiled rules, asking this many questions of their
    /// decision diagrams.
    Structure { queries: u64 },
}

impl std::fmt::Display for Discovery {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Discovery::Exact { pairs } => write!(f, "exact ({pairs} state-action pairs)"),
            Discovery::Sampled { steps, seed } => {
                write!(f, "sampled ({steps} exploration steps, seed {seed})")
            }
            Discovery::Structure { queries } => {
                write!(f, "structure (from the rules, {queries} queries)")
            }
        }
    }
}

/// An exit `(v, a, C)` of a variable: taking `a` at `s^i = v` may change the
/// variables in `C` (or end the episode, `C = ALL`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Exit {
    pub value: Value,
    pub action: usize,
    pub changed: ChangedSet,
}

/// A region: a strongly connected block of a variable's values.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Region {
    /// Values, ascending.
    pub values: Vec<Value>,
    /// Exits from the region's values, sorted.
    pub exits: Vec<Exit>,
}

/// The projection analysis of one variable.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Projection {
    pub var: usize,
    /// Regions ordered by their smallest value.
    pub regions: Vec<Region>,
    /// `region_of[v]`, or `None` for a value no valid state takes.
    pub region_of: Vec<Option<usize>>,
    /// All exits of the variable, sorted.
    pub exits: Vec<Exit>,
    /// `(v, a)` pairs that are not stationary.
    pub nonstationary: Vec<(Value, usize)>,
}

/// A multi-tasking action `(v_1, …, v_n, a)`: drive each variable to its
/// target in its region, in declaration order, then take `a`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MultiTaskAction {
    pub targets: Vec<Value>,
    pub action: usize,
    /// The changed sets through which the combination qualified.
    pub changed: Vec<ChangedSet>,
}

/// An abstract state: one region per variable, holding some valid state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AbstractState {
    pub regions: Vec<usize>,
    pub actions: Vec<MultiTaskAction>,
}

/// A subtask: drive variable `var` to `target` inside region `region`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Subtask {
    pub var: usize,
    pub region: usize,
    pub target: Value,
    /// `|region| × |A|`.
    pub entries: u64,
}

/// Table sizes, as in the paper's Table 1.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    pub flat_entries: u64,
    pub abstract_states: u64,
    pub root_entries: u64,
    pub mtas_per_state: f64,
    pub subtask_entries: u64,
    pub total_entries: u64,
    pub root_percent: f64,
    pub total_percent: f64,
}

/// The whole partial-order task hierarchy.
#[derive(Clone, Debug)]
pub struct Hierarchy {
    pub discovery: Discovery,
    pub projections: Vec<Projection>,
    pub abstract_states: Vec<AbstractState>,
    pub subtasks: Vec<Subtask>,
    pub stats: Stats,
    index: AbstractIndex,
}

/// Finds the abstract state of a concrete state: a dense table over the
/// tuples of regions when there are few, a binary search otherwise.
#[derive(Clone, Debug, Default)]
struct AbstractIndex {
    /// Mixed-radix strides over the variables' region counts.
    stride: Vec<u64>,
    /// `table[code]`: the abstract state of a region tuple, or `u32::MAX`.
    table: Option<Vec<u32>>,
}

/// The most region tuples tabulated densely.
const DENSE_ABSTRACT: u64 = 1 << 22;

impl AbstractIndex {
    fn new(projections: &[Projection], states: &[AbstractState]) -> AbstractIndex {
        let mut stride = vec![1u64; projections.len()];
        let mut size = Some(1u64);
        for i in (0..projections.len()).rev() {
            stride[i] = size.unwrap_or(0);
            size = size.and_then(|z| z.checked_mul(projections[i].regions.len() as u64));
        }
        let table = size.filter(|&z| z <= DENSE_ABSTRACT).map(|z| {
            let mut t = vec![u32::MAX; z as usize];
            for (k, st) in states.iter().enumerate() {
                let code: u64 = st
                    .regions
                    .iter()
                    .zip(&stride)
                    .map(|(&r, &w)| r as u64 * w)
                    .sum();
                t[code as usize] = k as u32;
            }
            t
        });
        AbstractIndex { stride, table }
    }
}

impl Hierarchy {
    /// The structure alone (for comparing two discoveries): everything but
    /// how it was found.
    pub fn same_structure(&self, other: &Hierarchy) -> bool {
        self.projections == other.projections
            && self.abstract_states == other.abstract_states
            && self.subtasks == other.subtasks
    }

    /// Whether the table sizes alone rule this hierarchy out (see
    /// [`Fallback::by_size`]).
    pub fn fallback(&self) -> Option<Fallback> {
        Fallback::by_size(self)
    }

    /// The abstract state holding concrete `state`: `None` when a value
    /// lies in no region or the tuple of regions is no abstract state.
    #[inline]
    pub fn abstract_of(&self, cm: &Compiled, state: State) -> Option<usize> {
        let region = |i: usize| self.projections[i].region_of[cm.space.get(state, i) as usize];
        if let Some(table) = &self.index.table {
            let mut code = 0u64;
            for i in 0..self.projections.len() {
                code += region(i)? as u64 * self.index.stride[i];
            }
            let k = table[code as usize];
            return (k != u32::MAX).then_some(k as usize);
        }
        let regions: SmallVec<[usize; 8]> = (0..self.projections.len())
            .map(region)
            .collect::<Option<_>>()?;
        self.abstract_states
            .binary_search_by(|a| a.regions.as_slice().cmp(regions.as_slice()))
            .ok()
    }
}

/// `present[i][v]`: value `v` of variable `i` occurs in some valid state. An
/// encoded variable takes only its cells' codes; every other value occurs.
pub fn present_values(cm: &Compiled) -> Vec<Vec<bool>> {
    let mut present: Vec<Vec<bool>> = (0..cm.num_vars())
        .map(|i| vec![true; cm.space.radix(i) as usize])
        .collect();
    for obj in &cm.model.objects {
        if let Placement::Encoded { vars, codes } = &obj.placement {
            for &v in vars {
                present[v].iter_mut().for_each(|p| *p = false);
            }
            for code in codes {
                for (k, &v) in vars.iter().enumerate() {
                    present[v][code[k] as usize] = true;
                }
            }
        }
    }
    present
}

/// The number of valid states, from the encodings alone.
pub fn valid_count(cm: &Compiled) -> u128 {
    let mut encoded = vec![false; cm.num_vars()];
    let mut count: u128 = 1;
    for obj in &cm.model.objects {
        if let Placement::Encoded { vars, codes } = &obj.placement {
            vars.iter().for_each(|&v| encoded[v] = true);
            count *= codes.len() as u128;
        }
    }
    for (i, enc) in encoded.iter().enumerate() {
        if !enc {
            count *= cm.space.radix(i) as u128;
        }
    }
    count
}

/// Regions and exits of variable `i` from its evidence (spec §3–4).
pub fn project(ev: &Evidence, present: &[bool], i: usize) -> Projection {
    let radix = present.len();
    let actions = ev.actions;
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(radix * 4);
    let mut exits: BTreeSet<Exit> = BTreeSet::new();
    let mut nonstationary = Vec::new();
    for v in 0..radix {
        for a in 0..actions {
            let pe = ev.pair(i, v as Value, a);
            if !pe.seen {
                continue;
            }
            for &c in &pe.exit_sets {
                exits.insert(Exit {
                    value: v as Value,
                    action: a,
                    changed: c,
                });
            }
            if pe.stationary {
                edges.extend(pe.next.iter().map(|&w| (v as u32, w)));
            } else {
                nonstationary.push((v as Value, a));
                for &c in &pe.change_sets {
                    exits.insert(Exit {
                        value: v as Value,
                        action: a,
                        changed: c,
                    });
                }
            }
        }
    }
    let (sccs, region_of) = scc::regions(radix, &edges, |v| present[v as usize]);
    // An edge across regions is also an exit (v, a, {i}).
    for v in 0..radix {
        for a in 0..actions {
            let pe = ev.pair(i, v as Value, a);
            if pe.seen && pe.stationary {
                for &w in &pe.next {
                    if region_of[v] != region_of[w as usize] {
                        exits.insert(Exit {
                            value: v as Value,
                            action: a,
                            changed: ChangedSet::single(i),
                        });
                    }
                }
            }
        }
    }
    let exits: Vec<Exit> = exits
        .into_iter()
        .filter(|e| region_of[e.value as usize].is_some())
        .collect();
    // One pass hands every exit to its region, in sorted order.
    let mut by_region: Vec<Vec<Exit>> = vec![Vec::new(); sccs.len()];
    for e in &exits {
        if let Some(r) = region_of[e.value as usize] {
            by_region[r].push(*e);
        }
    }
    let regions = sccs
        .into_iter()
        .zip(by_region)
        .map(|(values, exits)| Region { values, exits })
        .collect();
    Projection {
        var: i,
        regions,
        region_of,
        exits,
        nonstationary,
    }
}

/// The tuples of regions that hold a valid state, in lexicographic order.
/// The product of the groups' region combinations is checked against the
/// context's memory budget before any tuple is built.
fn abstract_tuples(
    cm: &Compiled,
    projections: &[Projection],
    ctx: &Context,
) -> Result<Vec<Vec<usize>>, Error> {
    // Group the variables: one group per encoded object, one per other var.
    let n = cm.num_vars();
    let mut grouped = vec![false; n];
    let mut groups: Vec<(Vec<usize>, BTreeSet<Vec<usize>>)> = Vec::new();
    for obj in &cm.model.objects {
        if let Placement::Encoded { vars, codes } = &obj.placement {
            let combos = codes
                .iter()
                .filter_map(|code| {
                    vars.iter()
                        .zip(code)
                        .map(|(&v, &c)| projections[v].region_of[c as usize])
                        .collect::<Option<Vec<usize>>>()
                })
                .collect();
            vars.iter().for_each(|&v| grouped[v] = true);
            groups.push((vars.clone(), combos));
        }
    }
    for i in 0..n {
        if !grouped[i] {
            let combos = (0..projections[i].regions.len()).map(|r| vec![r]).collect();
            groups.push((vec![i], combos));
        }
    }
    let count = groups.iter().fold(1u128, |acc, (_, combos)| {
        acc.saturating_mul(combos.len() as u128)
    });
    let per_tuple = (std::mem::size_of::<Vec<usize>>() + n * std::mem::size_of::<usize>()) as u128;
    ctx.reserve(
        "the abstract states (tuples of regions)",
        count.saturating_mul(per_tuple),
    )?;
    let mut tuples: Vec<Vec<usize>> = vec![vec![usize::MAX; n]];
    for (vars, combos) in &groups {
        let mut next = Vec::with_capacity(tuples.len() * combos.len());
        for t in &tuples {
            for combo in combos {
                let mut t = t.clone();
                for (&v, &r) in vars.iter().zip(combo) {
                    t[v] = r;
                }
                next.push(t);
            }
        }
        tuples = next;
    }
    tuples.sort();
    if !cm.model.goals.is_empty() {
        // Goal states act on nothing (spec §1, §5): a tuple needs a valid
        // non-terminal state, which the rules' decision diagrams answer
        // without reading the tuple's states.
        let rules = crate::symbolic::Rules::new(cm);
        let region_of: Vec<&[Option<usize>]> =
            projections.iter().map(|p| p.region_of.as_slice()).collect();
        let mut cache = std::collections::HashMap::new();
        tuples.retain(|t| rules.tuple_acts(&region_of, t, &mut cache));
    }
    Ok(tuples)
}

/// The multi-tasking actions of one abstract state (spec §6).
fn multi_tasking_actions(
    cm: &Compiled,
    projections: &[Projection],
    regions: &[usize],
) -> Vec<MultiTaskAction> {
    let n = projections.len();
    let keyed: Vec<BTreeMap<(usize, ChangedSet), Vec<Value>>> = (0..n)
        .map(|i| {
            let mut m: BTreeMap<(usize, ChangedSet), BTreeSet<Value>> = BTreeMap::new();
            for e in &projections[i].regions[regions[i]].exits {
                m.entry((e.action, e.changed)).or_default().insert(e.value);
            }
            m.into_iter()
                .map(|(k, vs)| (k, vs.into_iter().collect::<Vec<Value>>()))
                .collect::<BTreeMap<_, _>>()
        })
        .collect();
    let mut found: BTreeMap<(usize, Vec<Value>), BTreeSet<ChangedSet>> = BTreeMap::new();
    for (key, first) in &keyed[0] {
        let lists: Option<Vec<&Vec<Value>>> = std::iter::once(Some(first))
            .chain(keyed[1..].iter().map(|m| m.get(key)))
            .collect();
        let Some(lists) = lists else { continue };
        let mut idx = vec![0usize; n];
        'product: loop {
            let targets: Vec<Value> = (0..n).map(|i| lists[i][idx[i]]).collect();
            // The joint state must be valid and act (spec §6).
            let joint = cm.space.encode(&targets);
            if cm.is_valid(joint) && !cm.is_terminal(joint) {
                found.entry((key.0, targets)).or_default().insert(key.1);
            }
            for i in (0..n).rev() {
                idx[i] += 1;
                if idx[i] < lists[i].len() {
                    continue 'product;
                }
                idx[i] = 0;
            }
            break;
        }
    }
    let mut mtas: Vec<MultiTaskAction> = found
        .into_iter()
        .map(|((action, targets), changed)| MultiTaskAction {
            targets,
            action,
            changed: changed.into_iter().collect(),
        })
        .collect();
    mtas.sort_by(|a, b| (&a.targets, a.action).cmp(&(&b.targets, b.action)));
    mtas
}

/// Build the hierarchy from evidence.
pub fn build(cm: &Compiled, ev: &Evidence, ctx: &Context) -> Result<Hierarchy, Error> {
    let present = &ev.present;
    let projections: Vec<Projection> = (0..cm.num_vars())
        .map(|i| project(ev, &present[i], i))
        .collect();
    let abstract_states: Vec<AbstractState> = abstract_tuples(cm, &projections, ctx)?
        .into_iter()
        .map(|regions| {
            let actions = multi_tasking_actions(cm, &projections, &regions);
            AbstractState { regions, actions }
        })
        .collect();
    let a = cm.num_actions() as u64;
    let mut used: BTreeSet<(usize, usize, Value)> = BTreeSet::new();
    for st in &abstract_states {
        for m in &st.actions {
            for (i, &v) in m.targets.iter().enumerate() {
                used.insert((i, st.regions[i], v));
            }
        }
    }
    let subtasks: Vec<Subtask> = used
        .into_iter()
        .map(|(var, region, target)| Subtask {
            var,
            region,
            target,
            entries: projections[var].regions[region].values.len() as u64 * a,
        })
        .collect();
    let flat = (valid_count(cm) as u64).saturating_mul(a);
    let root: u64 = abstract_states.iter().map(|s| s.actions.len() as u64).sum();
    let sub: u64 = subtasks.iter().map(|s| s.entries).sum();
    let pct = |x: u64| {
        if flat == 0 {
            0.0
        } else {
            100.0 * x as f64 / flat as f64
        }
    };
    let stats = Stats {
        flat_entries: flat,
        abstract_states: abstract_states.len() as u64,
        root_entries: root,
        mtas_per_state: if abstract_states.is_empty() {
            0.0
        } else {
            root as f64 / abstract_states.len() as f64
        },
        subtask_entries: sub,
        total_entries: root + sub,
        root_percent: pct(root),
        total_percent: pct(root + sub),
    };
    let index = AbstractIndex::new(&projections, &abstract_states);
    Ok(Hierarchy {
        discovery: ev.how,
        projections,
        abstract_states,
        subtasks,
        stats,
        index,
    })
}

/// Which discovery path to take.
#[derive(Clone, Copy, Debug)]
pub enum Choice {
    /// The default: from the rules ([`Choice::Structure`]), which needs no
    /// enumeration and no exploration, so it never starts a long run.
    Auto,
    /// Every valid non-terminal state-action pair of the compiled model:
    /// the reference, bounded by the state limit.
    Exact,
    /// Random exploration through the sampler: the paper's model-free path.
    Sample(SampleOptions),
    /// From the compiled rules, exactly what [`Choice::Exact`] finds, at a
    /// cost that grows with the description.
    Structure,
}

impl Choice {
    /// The names of the paths, as the command line and Python take them.
    pub const NAMES: [&'static str; 4] = ["auto", "structure", "exact", "sample"];

    /// The path named `name` (one of [`Choice::NAMES`]). A sampled path
    /// explores `explore_steps` steps (by default
    /// [`default_explore_steps`]) seeded with `seed`.
    pub fn named(
        name: &str,
        cm: &Compiled,
        explore_steps: Option<u64>,
        seed: u64,
    ) -> Result<Choice, String> {
        match name {
            "auto" => Ok(Choice::Auto),
            "structure" => Ok(Choice::Structure),
            "exact" => Ok(Choice::Exact),
            "sample" => {
                let steps = explore_steps.unwrap_or_else(|| default_explore_steps(cm));
                Ok(Choice::Sample(SampleOptions::new(steps, seed)))
            }
            other => Err(format!(
                "discovery is one of {}; not `{other}`",
                Choice::NAMES.join(", ")
            )),
        }
    }
}

/// Discover the evidence by the chosen path and build the hierarchy,
/// telling the context's progress of the states read (exact), the steps
/// taken (sampled) or the actions read (from the rules).
pub fn decompose(cm: &Compiled, choice: Choice, ctx: &Context) -> Result<Hierarchy, Error> {
    let ev = match choice {
        Choice::Exact => discover_exact(cm, ctx)?,
        Choice::Auto | Choice::Structure => discover_structure(cm, ctx)?,
        Choice::Sample(opts) => discover_sampled(cm, &opts, ctx)?.0,
    };
    build(cm, &ev, ctx)
}
