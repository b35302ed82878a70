//! Writing a [`Hierarchy`] as text (for a person), DOT (for Graphviz) or
//! JSON (stable, serde-derived), and drawing it over the domain's grids as
//! SVG ([`draw`]).

pub mod draw;

use std::fmt::Write;

use serde::Serialize;

use crate::baseline::hexq::Hexq;
use crate::decompose::{
    factors, ChangedSet, Discovery, Fallback, Hierarchy, MultiTaskAction, Stats,
};
use crate::model::{Compiled, Value, VariableKind};

pub use draw::{context_state, draw_svg, PolicyOverlay};

/// The variables' names, in declaration order.
fn names(cm: &Compiled) -> Vec<String> {
    cm.model.vars.iter().map(|v| v.name.clone()).collect()
}

/// A set of values as runs of consecutive indices: `0..4, 7`.
pub fn render_values(cm: &Compiled, var: usize, values: &[Value]) -> String {
    // A cell variable that holds every cell of its grid: name the grid.
    if let VariableKind::Cell { grid, .. } = cm.model.vars[var].kind {
        let g = &cm.model.grids[grid];
        let cells = g.cells();
        if (0..cells).all(|c| values.binary_search(&c).is_ok()) {
            let mut parts = vec![format!("{} cells of {}", cells, g.name)];
            parts.extend(
                values
                    .iter()
                    .filter(|&&v| v >= cells)
                    .map(|&v| cm.model.label(var, v).to_string()),
            );
            return format!("[{}]", parts.join(", "));
        }
    }
    let mut runs: Vec<(Value, Value)> = Vec::new();
    for &v in values {
        match runs.last_mut() {
            Some(run) if run.1 + 1 == v => run.1 = v,
            _ => runs.push((v, v)),
        }
    }
    let parts: Vec<String> = runs
        .iter()
        .map(|&(a, b)| {
            let la = cm.model.label(var, a);
            if a == b {
                la.to_string()
            } else {
                format!("{la}..{}", cm.model.label(var, b))
            }
        })
        .collect();
    format!("[{}]", parts.join(", "))
}

/// A multi-tasking action written like `(x=2, y=9, north)`.
pub fn render_mta(cm: &Compiled, m: &MultiTaskAction) -> String {
    let mut parts: Vec<String> = m
        .targets
        .iter()
        .enumerate()
        .map(|(i, &v)| format!("{}={}", cm.model.vars[i].name, cm.model.label(i, v)))
        .collect();
    parts.push(cm.model.actions[m.action].name.clone());
    format!("({})", parts.join(", "))
}

fn changed_list(cm: &Compiled, sets: &[ChangedSet]) -> String {
    let names = names(cm);
    sets.iter()
        .map(|c| c.render(&names))
        .collect::<Vec<_>>()
        .join(" ")
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// How the hierarchy is written: text, Graphviz DOT or JSON.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HierarchyFormat {
    Text,
    Dot,
    Json,
}

/// The render stage: the hierarchy `h` of `cm` (with HEXQ's levels beside
/// it, when given, in text and JSON) as `format` writes it.
pub fn render(
    cm: &Compiled,
    h: &Hierarchy,
    hexq: Option<&Hexq>,
    format: HierarchyFormat,
) -> String {
    match format {
        HierarchyFormat::Text => render_text(cm, h, hexq),
        HierarchyFormat::Dot => render_dot(cm, h),
        HierarchyFormat::Json => render_json(cm, h, hexq),
    }
}

/// The hierarchy as text for a person, with HEXQ's accounting beside it
/// when given.
pub fn render_text(cm: &Compiled, h: &Hierarchy, hexq: Option<&Hexq>) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "domain     {}", cm.model.name);
    let _ = writeln!(out, "discovery  {}", h.discovery);
    let _ = writeln!(out, "variables  {}", names(cm).join(", "));
    let _ = writeln!(out);
    let _ = writeln!(out, "projections");
    for p in &h.projections {
        let name = &cm.model.vars[p.var].name;
        let _ = writeln!(
            out,
            "  {name}: {}, {}",
            plural(p.regions.len(), "region", "regions"),
            plural(p.exits.len(), "exit", "exits")
        );
        for (r, region) in p.regions.iter().enumerate() {
            let _ = writeln!(
                out,
                "    R{r} {} ({}), {}",
                render_values(cm, p.var, &region.values),
                plural(region.values.len(), "value", "values"),
                plural(region.exits.len(), "exit", "exits")
            );
        }
    }
    let _ = writeln!(out);
    let _ = writeln!(out, "abstract states ({})", h.abstract_states.len());
    for (k, st) in h.abstract_states.iter().enumerate() {
        let regions: Vec<String> = st
            .regions
            .iter()
            .enumerate()
            .map(|(i, &r)| format!("{}∈R{r}", cm.model.vars[i].name))
            .collect();
        let _ = writeln!(
            out,
            "  A{k} ({}): {}",
            regions.join(", "),
            plural(
                st.actions.len(),
                "multi-tasking action",
                "multi-tasking actions"
            )
        );
        for m in &st.actions {
            let _ = writeln!(
                out,
                "    {}  changes {}",
                render_mta(cm, m),
                changed_list(cm, &m.changed)
            );
        }
    }
    let _ = writeln!(out);
    let _ = writeln!(out, "subtasks ({})", h.subtasks.len());
    for s in &h.subtasks {
        let region = &h.projections[s.var].regions[s.region];
        let _ = writeln!(
            out,
            "  {} -> {} in R{} ({}): {} entries",
            cm.model.vars[s.var].name,
            cm.model.label(s.var, s.target),
            s.region,
            plural(region.values.len(), "value", "values"),
            s.entries
        );
    }
    let _ = writeln!(out);
    out.push_str(&render_stats_block(&h.stats, hexq));
    if let Some(f) = h.fallback() {
        let _ = writeln!(out);
        let _ = writeln!(out, "{}", fallback_lines(cm, h, &f));
    }
    out
}

fn render_stats_block(s: &Stats, hexq: Option<&Hexq>) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "table sizes");
    let _ = writeln!(out, "  flat |S|×|A|      {}", s.flat_entries);
    let _ = writeln!(out, "  abstract states   {}", s.abstract_states);
    let _ = writeln!(
        out,
        "  root entries      {} ({:.2} per state, {}% of flat)",
        s.root_entries,
        s.mtas_per_state,
        percent(s.root_percent)
    );
    let _ = writeln!(out, "  subtask entries   {}", s.subtask_entries);
    let _ = writeln!(
        out,
        "  total             {} ({}% of flat)",
        s.total_entries,
        percent(s.total_percent)
    );
    if let Some(hq) = hexq {
        let _ = writeln!(
            out,
            "  HEXQ total        {} (order {})",
            hq.total_entries,
            hq.order.join(", ")
        );
    }
    out
}

/// The factors and the fallback notice of a hierarchy that does not pay,
/// as two lines of text.
pub fn fallback_lines(cm: &Compiled, h: &Hierarchy, f: &Fallback) -> String {
    let fs = factor_names(cm, h);
    format!(
        "factors    {} (one per variable; none joined)\n{} ({})",
        fs.iter()
            .map(|f| f.join(" + "))
            .collect::<Vec<_>>()
            .join(", "),
        Fallback::notice(fs.len()),
        f.why()
    )
}

/// Each factor of `h` as its variables' names.
fn factor_names(cm: &Compiled, h: &Hierarchy) -> Vec<Vec<String>> {
    factors(h)
        .iter()
        .map(|f| f.iter().map(|&v| cm.model.vars[v].name.clone()).collect())
        .collect()
}

/// A percentage with two decimals, or two significant digits when smaller
/// than 0.1 (breakfast's root is 0.00013% of its flat table).
fn percent(x: f64) -> String {
    if x == 0.0 || x >= 0.1 || !x.is_finite() {
        return format!("{x:.2}");
    }
    let decimals = (-x.log10()).ceil() as usize + 1;
    format!("{x:.decimals$}")
}

/// Escape a label for DOT.
fn dot_escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// The hierarchy as a Graphviz digraph: root, abstract states, each
/// multi-tasking action as a ⊕ node with edges to its subtasks and its
/// primitive exit action.
pub fn render_dot(cm: &Compiled, h: &Hierarchy) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph \"{}\" {{", dot_escape(&cm.model.name));
    let _ = writeln!(out, "  rankdir=TB;");
    let _ = writeln!(out, "  node [fontname=\"Helvetica\", fontsize=10];");
    let _ = writeln!(
        out,
        "  root [shape=box, style=bold, label=\"root\\n{}\"];",
        dot_escape(&cm.model.name)
    );
    for (k, st) in h.abstract_states.iter().enumerate() {
        let regions: Vec<String> = st
            .regions
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                dot_escape(&format!(
                    "{} ∈ {}",
                    cm.model.vars[i].name,
                    render_values(cm, i, &h.projections[i].regions[r].values)
                ))
            })
            .collect();
        let _ = writeln!(
            out,
            "  a{k} [shape=ellipse, label=\"A{k}\\n{}\"];",
            regions.join("\\n")
        );
        let _ = writeln!(out, "  root -> a{k};");
        for (j, m) in st.actions.iter().enumerate() {
            let _ = writeln!(
                out,
                "  a{k}_m{j} [shape=circle, label=\"⊕\", tooltip=\"{}\"];",
                dot_escape(&render_mta(cm, m))
            );
            let _ = writeln!(
                out,
                "  a{k} -> a{k}_m{j} [label=\"{}\"];",
                dot_escape(&render_mta(cm, m))
            );
            for (i, &v) in m.targets.iter().enumerate() {
                let _ = writeln!(out, "  a{k}_m{j} -> s{i}_{}_{v};", st.regions[i]);
            }
            let _ = writeln!(out, "  a{k}_m{j} -> p{} [style=dashed];", m.action);
        }
    }
    for s in &h.subtasks {
        let _ = writeln!(
            out,
            "  s{}_{}_{} [shape=box, label=\"{} → {}\\nR{} ({} entries)\"];",
            s.var,
            s.region,
            s.target,
            dot_escape(&cm.model.vars[s.var].name),
            dot_escape(cm.model.label(s.var, s.target)),
            s.region,
            s.entries
        );
    }
    let mut used: Vec<usize> = h
        .abstract_states
        .iter()
        .flat_map(|s| s.actions.iter().map(|m| m.action))
        .collect();
    used.sort_unstable();
    used.dedup();
    for a in used {
        let _ = writeln!(
            out,
            "  p{a} [shape=plaintext, label=\"{}\"];",
            dot_escape(&cm.model.actions[a].name)
        );
    }
    if let Some(f) = h.fallback() {
        let _ = writeln!(
            out,
            "  fallback [shape=note, label=\"{}\"];",
            dot_escape(&fallback_lines(cm, h, &f)).replace('\n', "\\n")
        );
        let _ = writeln!(out, "  root -> fallback [style=dotted];");
    }
    let _ = writeln!(out, "}}");
    out
}

/// The stable JSON form of a hierarchy.
#[derive(Serialize)]
pub struct HierarchyJson {
    pub domain: String,
    pub discovery: Discovery,
    pub variables: Vec<VariableJson>,
    pub abstract_states: Vec<AbstractStateJson>,
    pub subtasks: Vec<SubtaskJson>,
    pub stats: Stats,
    /// HEXQ's accounting, when it was asked for.
    pub hexq: Option<Hexq>,
    /// Present only when the hierarchy does not pay and porl falls back to
    /// the flat representation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fallback: Option<FallbackJson>,
}

/// A hierarchy that does not pay: the notice, the factors (each a list of
/// variable names) and why.
#[derive(Serialize)]
pub struct FallbackJson {
    pub notice: String,
    pub factors: Vec<Vec<String>>,
    #[serde(flatten)]
    pub reason: Fallback,
    pub why: String,
}

/// One variable's projection.
#[derive(Serialize)]
pub struct VariableJson {
    pub name: String,
    pub exits: Vec<ExitJson>,
    pub regions: Vec<RegionJson>,
}

/// One exit `(v, a, C)`.
#[derive(Serialize)]
pub struct ExitJson {
    pub value: String,
    pub action: String,
    pub changed: String,
}

/// One region.
#[derive(Serialize)]
pub struct RegionJson {
    pub values: Vec<String>,
    pub exits: usize,
}

/// One abstract state.
#[derive(Serialize)]
pub struct AbstractStateJson {
    /// Region index per variable.
    pub regions: Vec<usize>,
    pub multi_tasking_actions: Vec<MtaJson>,
}

/// One multi-tasking action.
#[derive(Serialize)]
pub struct MtaJson {
    /// Target value per variable.
    pub targets: Vec<String>,
    pub action: String,
    pub changed: Vec<String>,
}

/// One subtask.
#[derive(Serialize)]
pub struct SubtaskJson {
    pub variable: String,
    pub region: usize,
    pub target: String,
    pub entries: u64,
}

/// The hierarchy as its JSON view.
pub fn hierarchy_json(cm: &Compiled, h: &Hierarchy, hexq: Option<&Hexq>) -> HierarchyJson {
    let names = names(cm);
    let m = &cm.model;
    HierarchyJson {
        domain: m.name.clone(),
        discovery: h.discovery,
        variables: h
            .projections
            .iter()
            .map(|p| VariableJson {
                name: m.vars[p.var].name.clone(),
                exits: p
                    .exits
                    .iter()
                    .map(|e| ExitJson {
                        value: m.label(p.var, e.value).to_string(),
                        action: m.actions[e.action].name.clone(),
                        changed: e.changed.render(&names),
                    })
                    .collect(),
                regions: p
                    .regions
                    .iter()
                    .map(|r| RegionJson {
                        values: r
                            .values
                            .iter()
                            .map(|&v| m.label(p.var, v).to_string())
                            .collect(),
                        exits: r.exits.len(),
                    })
                    .collect(),
            })
            .collect(),
        abstract_states: h
            .abstract_states
            .iter()
            .map(|s| AbstractStateJson {
                regions: s.regions.clone(),
                multi_tasking_actions: s
                    .actions
                    .iter()
                    .map(|a| MtaJson {
                        targets: a
                            .targets
                            .iter()
                            .enumerate()
                            .map(|(i, &v)| m.label(i, v).to_string())
                            .collect(),
                        action: m.actions[a.action].name.clone(),
                        changed: a.changed.iter().map(|c| c.render(&names)).collect(),
                    })
                    .collect(),
            })
            .collect(),
        subtasks: h
            .subtasks
            .iter()
            .map(|s| SubtaskJson {
                variable: m.vars[s.var].name.clone(),
                region: s.region,
                target: m.label(s.var, s.target).to_string(),
                entries: s.entries,
            })
            .collect(),
        stats: h.stats.clone(),
        hexq: hexq.cloned(),
        fallback: h.fallback().map(|f| {
            let factors = factor_names(cm, h);
            FallbackJson {
                notice: Fallback::notice(factors.len()),
                factors,
                reason: f,
                why: f.why(),
            }
        }),
    }
}

/// The hierarchy as pretty JSON.
pub fn render_json(cm: &Compiled, h: &Hierarchy, hexq: Option<&Hexq>) -> String {
    let mut s = serde_json::to_string_pretty(&hierarchy_json(cm, h, hexq))
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s
}
