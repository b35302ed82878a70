//! The canonical form of a flat export, the thing the compatibility corpus
//! compares (docs/language.md, "Compatibility").
//!
//! Two exports of one file are the same when their canonical texts are:
//! the domain's name, its variables with their value labels, its action
//! names, the number of states, the start distribution and the
//! transitions, the last two as sets of lines. A state is written as its
//! tuple of value indices (not its position in `states`), an action by its
//! name, and probabilities and rewards rounded to 10^-9; outcomes of one
//! state and action that end alike (same `next`, reward and `terminal`) are
//! merged, their probabilities summed. So the order of the states, of the
//! transitions and of the outcomes, and the JSON layout, do not count.
//!
//! A file too large to export is compared by its summary, what `porl check`
//! prints: the variables with their numbers of values, the actions and the
//! number of valid states.
//!
//! A [`View`] rewrites today's export into the form an older porl wrote,
//! for a file whose export a documented semantic change altered; the
//! canonical text of the view must then be the old one.
//!
//! `tests/compat.rs` runs it on today's exports and `porl-compat-canon`
//! on the old ones, for `scripts/compat_corpus.py`, so that both sides hash
//! one text made by one function.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;

use serde_json::Value;
use sha2::{Digest, Sha256};

/// A documented semantic change that an export can be rewritten back over
/// (docs/language.md, "Compatibility").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Before fa510c4 a terminal outcome had `next: null`, and two terminal
    /// outcomes with one reward were one outcome.
    TerminalNextNull,
}

impl View {
    /// The view of a change's id in the manifest, if the change has one.
    pub fn of(id: &str) -> Option<View> {
        match id {
            "terminal-next" => Some(View::TerminalNextNull),
            _ => None,
        }
    }
}

/// The summary of a file too large to export.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Summary {
    /// Each variable's name and number of values.
    pub variables: Vec<(String, u64)>,
    /// The action names, in order.
    pub actions: Vec<String>,
    /// The number of valid states.
    pub states: u128,
}

/// The summary's canonical text.
pub fn canonical_summary(s: &Summary) -> String {
    let mut out = String::from("summary\n");
    for (name, n) in &s.variables {
        let _ = writeln!(out, "variable {name} {n}");
    }
    for a in &s.actions {
        let _ = writeln!(out, "action {a}");
    }
    let _ = writeln!(out, "states {}", s.states);
    out
}

/// A number rounded to 10^-9, with no negative zero.
fn round(x: f64) -> String {
    let s = format!("{x:.9}");
    if s.trim_start_matches('-')
        .bytes()
        .all(|b| b == b'0' || b == b'.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// The canonical text of a flat export (JSON as `porl export --format
/// json` writes it), seen through `views`.
pub fn canonical_export(export: &Value, views: &[View]) -> Result<String, String> {
    let field = |v: &'_ Value, k: &str| -> Result<Value, String> {
        v.get(k).cloned().ok_or_else(|| format!("no `{k}`"))
    };
    let list = |v: Value, what: &str| -> Result<Vec<Value>, String> {
        match v {
            Value::Array(a) => Ok(a),
            _ => Err(format!("`{what}` is not a list")),
        }
    };
    let num = |v: &Value, what: &str| {
        v.as_f64()
            .ok_or_else(|| format!("`{what}` is not a number"))
    };
    let index = |v: &Value, what: &str| {
        v.as_u64()
            .map(|i| i as usize)
            .ok_or_else(|| format!("`{what}` is not an index"))
    };
    let mut out = String::new();
    let _ = writeln!(out, "domain {}", field(export, "domain")?);
    for var in list(field(export, "variables")?, "variables")? {
        let _ = writeln!(
            out,
            "variable {} {}",
            field(&var, "name")?,
            field(&var, "values")?
        );
    }
    let actions: Vec<String> = list(field(export, "actions")?, "actions")?
        .iter()
        .map(|a| {
            a.as_str()
                .map(str::to_string)
                .ok_or("an action is not a name")
        })
        .collect::<Result<_, _>>()?;
    for a in &actions {
        let _ = writeln!(out, "action {a}");
    }
    let states: Vec<String> = list(field(export, "states")?, "states")?
        .iter()
        .map(|s| serde_json::to_string(s).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let state = |i: usize| {
        states
            .get(i)
            .ok_or_else(|| format!("state {i} is not in `states`"))
    };
    let _ = writeln!(out, "states {}", states.len());
    let mut start = BTreeSet::new();
    for entry in list(field(export, "start")?, "start")? {
        let pair = list(entry, "start entry")?;
        let [s, p] = pair.as_slice() else {
            return Err("a start entry is not [state, p]".into());
        };
        start.insert(format!(
            "start {} {}",
            state(index(s, "start state")?)?,
            round(num(p, "start p")?)
        ));
    }
    let mut lines = BTreeSet::new();
    for t in list(field(export, "transitions")?, "transitions")? {
        let s = state(index(&field(&t, "state")?, "state")?)?;
        let a = index(&field(&t, "action")?, "action")?;
        let a = actions
            .get(a)
            .ok_or_else(|| format!("action {a} is not in `actions`"))?;
        // (next, reward, terminal) -> p, merged as the export merges them.
        let mut merged: BTreeMap<(String, String, bool), f64> = BTreeMap::new();
        for o in list(field(&t, "outcomes")?, "outcomes")? {
            let terminal = field(&o, "terminal")?
                .as_bool()
                .ok_or("`terminal` is not a boolean")?;
            let next = match field(&o, "next")? {
                _ if terminal && views.contains(&View::TerminalNextNull) => "-".to_string(),
                Value::Null => "-".to_string(),
                n => state(index(&n, "next")?)?.clone(),
            };
            let reward = round(num(&field(&o, "reward")?, "reward")?);
            *merged.entry((next, reward, terminal)).or_default() += num(&field(&o, "p")?, "p")?;
        }
        for ((next, reward, terminal), p) in merged {
            lines.insert(format!(
                "t {s} {a} {} {next} {reward} {}",
                round(p),
                u8::from(terminal)
            ));
        }
    }
    for line in start.iter().chain(&lines) {
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// The SHA-256 of `text`, in hexadecimal.
pub fn sha256(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .fold(String::new(), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}
