//! The hierarchical policy as JSON: indices, with the variables' and
//! actions' labels beside them so that a reader needs no other file. `−∞`
//! (an unreachable target, an unavailable action) is written `null`.
//!
//! Loading checks the file against the domain and its hierarchy (same
//! variables, actions, abstract states and multi-tasking actions), so a
//! replayed policy means what it meant when it was written.
//!
//! Version 2 names the root's side as well: each abstract state lists its
//! regions by their values' labels and its greedy multi-tasking action.
//! Version 1 files (without those) are still read: the loader takes the
//! values from the indices and checks the names only where they are given.

use serde::{Deserialize, Serialize};

use super::policy::{HierarchicalPolicy, SubtaskPolicy};
use crate::decompose::Hierarchy;
use crate::error::Error;
use crate::model::{Compiled, Value};

/// The `format` field of a policy file.
pub const FORMAT: &str = "porl-hierarchical-policy";
/// The `version` field this code writes.
pub const VERSION: u32 = 2;
/// The versions this code reads: 1 lacks the root's names, which are
/// derived data, so it loads the same.
pub const READS: [u32; 2] = [1, 2];

/// A policy file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PolicyFile {
    pub format: String,
    pub version: u32,
    pub domain: String,
    pub variables: Vec<VariableInfo>,
    pub actions: Vec<String>,
    pub abstract_states: Vec<RootState>,
    pub subtasks: Vec<SubtaskEntry>,
}

/// A variable: its name and value labels.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct VariableInfo {
    pub name: String,
    pub labels: Vec<String>,
}

/// The root values of one abstract state.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RootState {
    pub index: usize,
    /// One region index per variable.
    pub regions: Vec<usize>,
    /// The same regions by name, one per variable (version 2; empty in
    /// version 1 files).
    #[serde(default)]
    pub region_names: Vec<RegionName>,
    pub actions: Vec<RootEntry>,
    /// The root table's greedy choice (version 2): the multi-tasking action
    /// with the largest root value `Q(m)`, ties to the first; `null` when no
    /// action can be completed. At a state `s` of the abstract state the
    /// policy adds the subtask values `Σ_i V_{i,v_i}(s^i)` to `Q(m)` (spec
    /// §9), so this is its choice where those costs are equal.
    #[serde(default)]
    pub greedy: Option<RootChoice>,
}

/// One variable's region of an abstract state, by name.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RegionName {
    pub var_name: String,
    /// The region's index (`R0`, `R1`, … of `porl compile`).
    pub region: usize,
    /// The labels of the region's values, ascending by index.
    pub value_labels: Vec<String>,
}

/// The greedy multi-tasking action of an abstract state.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RootChoice {
    /// Its index in the abstract state's `actions`.
    pub mta: usize,
    /// Its targets, exit action and root value, as in `actions`.
    #[serde(flatten)]
    pub entry: RootEntry,
}

/// One multi-tasking action and its root value `Q(m)`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RootEntry {
    pub targets: Vec<Value>,
    pub target_labels: Vec<String>,
    pub action: usize,
    pub action_name: String,
    /// `null` when the action cannot be completed.
    pub q: Option<f64>,
}

/// One subtask's values and greedy actions.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SubtaskEntry {
    pub abstract_state: usize,
    pub var: usize,
    pub var_name: String,
    pub region: usize,
    pub target: Value,
    pub target_label: String,
    /// The region's values.
    pub values: Vec<Value>,
    /// Their labels (`values` by name); absent in files written before them.
    #[serde(default)]
    pub value_labels: Vec<String>,
    /// Value per region value; `null` where the target is unreachable.
    pub value: Vec<Option<f64>>,
    /// Primitive action per region value.
    pub policy: Vec<Option<usize>>,
    pub policy_names: Vec<Option<String>>,
}

fn finite(x: f64) -> Option<f64> {
    (x > f64::NEG_INFINITY).then_some(x)
}

fn unfinite(x: Option<f64>) -> f64 {
    x.unwrap_or(f64::NEG_INFINITY)
}

/// The regions of an abstract state by name.
fn region_names(cm: &Compiled, h: &Hierarchy, regions: &[usize]) -> Vec<RegionName> {
    regions
        .iter()
        .enumerate()
        .map(|(i, &r)| RegionName {
            var_name: cm.model.vars[i].name.clone(),
            region: r,
            value_labels: h.projections[i].regions[r]
                .values
                .iter()
                .map(|&v| cm.model.label(i, v).to_string())
                .collect(),
        })
        .collect()
}

/// The entry with the largest finite root value, ties to the first.
fn greedy(actions: &[RootEntry]) -> Option<RootChoice> {
    let mut best: Option<(usize, f64)> = None;
    for (j, e) in actions.iter().enumerate() {
        if let Some(q) = e.q {
            if best.is_none_or(|b| q > b.1) {
                best = Some((j, q));
            }
        }
    }
    best.map(|(j, _)| RootChoice {
        mta: j,
        entry: actions[j].clone(),
    })
}

impl HierarchicalPolicy {
    /// The policy as a file, labelled from `cm` and `h`.
    pub fn to_file(&self, cm: &Compiled, h: &Hierarchy) -> PolicyFile {
        let m = &cm.model;
        PolicyFile {
            format: FORMAT.to_string(),
            version: VERSION,
            domain: m.name.clone(),
            variables: m
                .vars
                .iter()
                .map(|v| VariableInfo {
                    name: v.name.clone(),
                    labels: v.labels.clone(),
                })
                .collect(),
            actions: m.actions.iter().map(|a| a.name.clone()).collect(),
            abstract_states: h
                .abstract_states
                .iter()
                .enumerate()
                .map(|(k, st)| {
                    let actions: Vec<RootEntry> = st
                        .actions
                        .iter()
                        .enumerate()
                        .map(|(j, mta)| RootEntry {
                            targets: mta.targets.clone(),
                            target_labels: mta
                                .targets
                                .iter()
                                .enumerate()
                                .map(|(i, &v)| m.label(i, v).to_string())
                                .collect(),
                            action: mta.action,
                            action_name: m.actions[mta.action].name.clone(),
                            q: finite(self.q(k, j)),
                        })
                        .collect();
                    RootState {
                        index: k,
                        regions: st.regions.clone(),
                        region_names: region_names(cm, h, &st.regions),
                        greedy: greedy(&actions),
                        actions,
                    }
                })
                .collect(),
            subtasks: self
                .subtasks
                .iter()
                .map(|t| SubtaskEntry {
                    abstract_state: t.abstract_state,
                    var: t.var,
                    var_name: m.vars[t.var].name.clone(),
                    region: t.region,
                    target: t.target,
                    target_label: m.label(t.var, t.target).to_string(),
                    values: t.values.clone(),
                    value_labels: t
                        .values
                        .iter()
                        .map(|&v| m.label(t.var, v).to_string())
                        .collect(),
                    value: t.value.iter().copied().map(finite).collect(),
                    policy: t.policy.clone(),
                    policy_names: t
                        .policy
                        .iter()
                        .map(|p| p.map(|a| m.actions[a].name.clone()))
                        .collect(),
                })
                .collect(),
        }
    }

    /// The policy as pretty JSON, with a final newline.
    pub fn to_json(&self, cm: &Compiled, h: &Hierarchy) -> String {
        let mut s = serde_json::to_string_pretty(&self.to_file(cm, h))
            .expect("a policy file always serializes");
        s.push('\n');
        s
    }

    /// Read a policy written by [`Self::to_json`], checking it against the
    /// domain and its hierarchy.
    pub fn from_json(
        text: &str,
        cm: &Compiled,
        h: &Hierarchy,
    ) -> Result<HierarchicalPolicy, Error> {
        let f: PolicyFile =
            serde_json::from_str(text).map_err(|e| Error::PolicyJson(e.to_string()))?;
        HierarchicalPolicy::from_file(f, cm, h)
    }

    /// A policy from a parsed file, checked against the domain and hierarchy.
    pub fn from_file(
        f: PolicyFile,
        cm: &Compiled,
        h: &Hierarchy,
    ) -> Result<HierarchicalPolicy, Error> {
        if f.format != FORMAT || !READS.contains(&f.version) {
            return Err(Error::PolicyFormat {
                expected: FORMAT,
                version: VERSION,
                found: f.format,
                found_version: f.version,
            });
        }
        let bad = |why: String| Error::PolicyMismatch {
            domain: f.domain.clone(),
            why,
        };
        let m = &cm.model;
        same_domain(&f, cm).map_err(bad)?;
        if f.abstract_states.len() != h.abstract_states.len() {
            return Err(bad(format!(
                "{} abstract states, the hierarchy has {}",
                f.abstract_states.len(),
                h.abstract_states.len()
            )));
        }
        let mut root_q = Vec::with_capacity(h.abstract_states.len());
        for (k, (fs, st)) in f.abstract_states.iter().zip(&h.abstract_states).enumerate() {
            let same = fs.index == k
                && fs.regions == st.regions
                && fs.actions.len() == st.actions.len()
                && fs
                    .actions
                    .iter()
                    .zip(&st.actions)
                    .all(|(e, mta)| e.targets == mta.targets && e.action == mta.action);
            if !same {
                return Err(bad(format!(
                    "abstract state {k} has other regions or multi-tasking actions"
                )));
            }
            // The names, where the file has them, must say the same.
            if !fs.region_names.is_empty() && fs.region_names != region_names(cm, h, &st.regions) {
                return Err(bad(format!(
                    "the regions of abstract state {k} hold other values"
                )));
            }
            if fs.greedy.is_some() && fs.greedy != greedy(&fs.actions) {
                return Err(bad(format!(
                    "the greedy action of abstract state {k} is not its best root value"
                )));
            }
            root_q.push(fs.actions.iter().map(|e| unfinite(e.q)).collect());
        }
        let actions = cm.num_actions();
        let mut subtasks = Vec::with_capacity(f.subtasks.len());
        for t in f.subtasks {
            let ok = t.abstract_state < h.abstract_states.len()
                && t.var < m.vars.len()
                && h.abstract_states[t.abstract_state].regions[t.var] == t.region
                && h.projections[t.var].regions[t.region].values == t.values
                && t.value.len() == t.values.len()
                && t.policy.len() == t.values.len()
                && t.policy.iter().flatten().all(|&a| a < actions);
            if !ok {
                return Err(bad(format!(
                    "subtask ({}, {}, {}) does not fit the hierarchy",
                    t.abstract_state, t.var_name, t.target_label
                )));
            }
            subtasks.push(SubtaskPolicy {
                abstract_state: t.abstract_state,
                var: t.var,
                region: t.region,
                target: t.target,
                values: t.values,
                value: t.value.into_iter().map(unfinite).collect(),
                policy: t.policy,
            });
        }
        covers_the_hierarchy(h, &subtasks).map_err(bad)?;
        Ok(HierarchicalPolicy::new(h, subtasks, root_q))
    }
}

/// The file's variables, their values and the actions are the domain's,
/// or what differs.
fn same_domain(f: &PolicyFile, cm: &Compiled) -> Result<(), String> {
    let m = &cm.model;
    let names: Vec<&str> = m.vars.iter().map(|v| v.name.as_str()).collect();
    let file_names: Vec<&str> = f.variables.iter().map(|v| v.name.as_str()).collect();
    if names != file_names {
        return Err(format!(
            "variables {file_names:?}, the domain has {names:?}"
        ));
    }
    for (v, fv) in m.vars.iter().zip(&f.variables) {
        if v.labels != fv.labels {
            return Err(format!("the values of `{}` differ", v.name));
        }
    }
    let acts: Vec<&str> = m.actions.iter().map(|a| a.name.as_str()).collect();
    if acts != f.actions.iter().map(String::as_str).collect::<Vec<_>>() {
        return Err(format!("actions {:?}, the domain has {acts:?}", f.actions));
    }
    Ok(())
}

/// Every subtask `(A, i, v)` that a multi-tasking action of `h` uses has
/// exactly one policy in `subtasks`, and no other is there: a file that
/// drops or repeats one would leave actions without a way to run.
fn covers_the_hierarchy(h: &Hierarchy, subtasks: &[SubtaskPolicy]) -> Result<(), String> {
    let mut needed = std::collections::BTreeSet::new();
    for (a, st) in h.abstract_states.iter().enumerate() {
        for m in &st.actions {
            for (i, &v) in m.targets.iter().enumerate() {
                needed.insert((a, i, v));
            }
        }
    }
    let mut given = std::collections::BTreeSet::new();
    for t in subtasks {
        let key = (t.abstract_state, t.var, t.target);
        if !t.values.contains(&t.target) {
            return Err(format!("subtask {key:?} has a target outside its region"));
        }
        if !given.insert(key) {
            return Err(format!("subtask {key:?} is given twice"));
        }
    }
    if let Some(missing) = needed.difference(&given).next() {
        return Err(format!(
            "it has no policy for subtask {missing:?} (abstract state, variable, target), which the hierarchy uses; {} of {} are given",
            needed.intersection(&given).count(),
            needed.len()
        ));
    }
    if let Some(extra) = given.difference(&needed).next() {
        return Err(format!(
            "subtask {extra:?} is used by no multi-tasking action of the hierarchy"
        ));
    }
    Ok(())
}
