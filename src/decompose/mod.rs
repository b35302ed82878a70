//! The automatic partial-order decomposition (the paper's §3, made exact by
//! the decomposition spec): per-variable exits and regions, abstract states,
//! multi-tasking actions, subtasks and table sizes.
//!
//! Both discovery paths produce an [`Evidence`]; everything after that is
//! shared, so the two paths agree whenever their evidence does.

mod evidence;
mod exact;
pub mod hexq;
mod sample;

use std::collections::{BTreeMap, BTreeSet};

use petgraph::algo::tarjan_scc;
use petgraph::graph::DiGraph;
use serde::Serialize;

pub use evidence::{ChangedSet, Evidence, PairEvidence, LEFT};
pub use exact::discover_exact;
pub use sample::{default_explore_steps, discover_sampled, SampleOptions};
pub use sample::{discover_sampled_with_models, PairModel, VarModels};

use crate::model::{Compiled, Placement, Value};

/// How the evidence was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Discovery {
    /// From the compiled model, reading this many state-action pairs.
    Exact { pairs: u64 },
    /// From random exploration of this many primitive steps.
    Sampled { steps: u64, seed: u64 },
}

impl std::fmt::Display for Discovery {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Discovery::Exact { pairs } => write!(f, "exact ({pairs} state-action pairs)"),
            Discovery::Sampled { steps, seed } => {
                write!(f, "sampled ({steps} exploration steps, seed {seed})")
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
    /// HEXQ's total, when it was computed.
    pub hexq_entries: Option<u64>,
}

/// The whole partial-order task hierarchy.
#[derive(Clone, Debug)]
pub struct Hierarchy {
    pub discovery: Discovery,
    pub projections: Vec<Projection>,
    pub abstract_states: Vec<AbstractState>,
    pub subtasks: Vec<Subtask>,
    pub stats: Stats,
    pub hexq: Option<hexq::Hexq>,
}

impl Hierarchy {
    /// The structure alone (for comparing two discoveries): everything but
    /// how it was found.
    pub fn same_structure(&self, other: &Hierarchy) -> bool {
        self.projections == other.projections
            && self.abstract_states == other.abstract_states
            && self.subtasks == other.subtasks
    }

    /// The abstract state holding concrete `state`.
    pub fn abstract_of(&self, cm: &Compiled, state: crate::model::State) -> Option<usize> {
        let regions: Option<Vec<usize>> = self
            .projections
            .iter()
            .enumerate()
            .map(|(i, p)| p.region_of[cm.space.get(state, i) as usize])
            .collect();
        let regions = regions?;
        self.abstract_states
            .binary_search_by(|a| a.regions.cmp(&regions))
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
    let mut graph = DiGraph::<Value, ()>::with_capacity(radix, radix * 4);
    let nodes: Vec<_> = (0..radix).map(|v| graph.add_node(v as Value)).collect();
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
                for &w in &pe.next {
                    graph.add_edge(nodes[v], nodes[w as usize], ());
                }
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
    let mut sccs: Vec<Vec<Value>> = tarjan_scc(&graph)
        .into_iter()
        .map(|c| {
            let mut vs: Vec<Value> = c
                .into_iter()
                .map(|n| graph[n])
                .filter(|&v| present[v as usize])
                .collect();
            vs.sort_unstable();
            vs
        })
        .filter(|c| !c.is_empty())
        .collect();
    sccs.sort();
    let mut region_of = vec![None; radix];
    for (r, c) in sccs.iter().enumerate() {
        for &v in c {
            region_of[v as usize] = Some(r);
        }
    }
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
    let regions = sccs
        .into_iter()
        .enumerate()
        .map(|(r, values)| Region {
            values,
            exits: exits
                .iter()
                .copied()
                .filter(|e| region_of[e.value as usize] == Some(r))
                .collect(),
        })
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
fn abstract_tuples(cm: &Compiled, projections: &[Projection]) -> Vec<Vec<usize>> {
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
    tuples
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
            let mut m: BTreeMap<(usize, ChangedSet), Vec<Value>> = BTreeMap::new();
            for e in &projections[i].regions[regions[i]].exits {
                let vs = m.entry((e.action, e.changed)).or_default();
                if !vs.contains(&e.value) {
                    vs.push(e.value);
                }
            }
            m
        })
        .collect();
    let mut found: BTreeMap<(usize, Vec<Value>), Vec<ChangedSet>> = BTreeMap::new();
    for (key, first) in &keyed[0] {
        let lists: Option<Vec<&Vec<Value>>> = std::iter::once(Some(first))
            .chain(keyed[1..].iter().map(|m| m.get(key)))
            .collect();
        let Some(lists) = lists else { continue };
        let mut idx = vec![0usize; n];
        'product: loop {
            let targets: Vec<Value> = (0..n).map(|i| lists[i][idx[i]]).collect();
            if cm.is_valid(cm.space.encode(&targets)) {
                let sets = found.entry((key.0, targets)).or_default();
                if !sets.contains(&key.1) {
                    sets.push(key.1);
                }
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
        .map(|((action, targets), mut changed)| {
            changed.sort();
            MultiTaskAction {
                targets,
                action,
                changed,
            }
        })
        .collect();
    mtas.sort_by(|a, b| (&a.targets, a.action).cmp(&(&b.targets, b.action)));
    mtas
}

/// Build the hierarchy from evidence.
pub fn build(cm: &Compiled, ev: &Evidence) -> Hierarchy {
    let present = &ev.present;
    let projections: Vec<Projection> = (0..cm.num_vars())
        .map(|i| project(ev, &present[i], i))
        .collect();
    let abstract_states: Vec<AbstractState> = abstract_tuples(cm, &projections)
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
        hexq_entries: None,
    };
    Hierarchy {
        discovery: ev.how,
        projections,
        abstract_states,
        subtasks,
        stats,
        hexq: None,
    }
}

/// Which discovery path to take.
#[derive(Clone, Copy, Debug)]
pub enum Choice {
    /// Exact when the state space fits the limit, sampled otherwise.
    Auto(SampleOptions),
    Exact,
    Sample(SampleOptions),
}

/// Why a decomposition could not be built.
#[derive(Debug, thiserror::Error)]
pub enum DecomposeError {
    #[error("state space of {} states exceeds the enumeration limit of {}", .0.size, .0.limit)]
    Limit(crate::model::LimitExceeded),
    #[error("sampled discovery failed: {0}")]
    Sample(String),
}

/// Discover the evidence by the chosen path, build the hierarchy and, when
/// the state space can be enumerated, HEXQ's accounting.
pub fn decompose(cm: &Compiled, choice: Choice, limit: u64) -> Result<Hierarchy, DecomposeError> {
    let fits = cm.check_limit(limit).is_ok();
    let ev = match choice {
        Choice::Exact => discover_exact(cm, limit).map_err(DecomposeError::Limit)?,
        Choice::Auto(_) if fits => discover_exact(cm, limit).map_err(DecomposeError::Limit)?,
        Choice::Auto(opts) | Choice::Sample(opts) => {
            discover_sampled(cm, &opts).map_err(DecomposeError::Sample)?
        }
    };
    let mut h = build(cm, &ev);
    if fits {
        let hq = hexq::hexq(cm, &h.projections, limit).map_err(DecomposeError::Limit)?;
        h.stats.hexq_entries = Some(hq.total_entries);
        h.hexq = Some(hq);
    }
    Ok(h)
}
