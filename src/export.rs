//! The flat export (`porl export --format json`): the contract other tools
//! read, exactly as the language spec fixes it.
//!
//! States are the valid states in mixed-radix order (first variable most
//! significant); a state's index is its position in `states`. There is one
//! `transitions` entry per (state, action), state-major, with merged
//! outcomes; `next` is `null` for a terminal outcome.

use std::io::Write;

use serde::Serialize;

use crate::error::Error;
use crate::model::{Compiled, LimitExceeded};

/// One variable of the export.
#[derive(Serialize)]
struct VariableOut<'a> {
    name: &'a str,
    values: &'a [String],
}

/// One outcome of the export.
#[derive(Serialize)]
struct OutcomeOut {
    p: f64,
    next: Option<u64>,
    reward: f64,
    terminal: bool,
}

/// One (state, action) entry.
#[derive(Serialize)]
struct TransitionOut {
    state: u64,
    action: usize,
    outcomes: Vec<OutcomeOut>,
}

/// Write the flat export of `cm` as JSON to `w`, streaming the transitions.
pub fn write_flat_json<W: Write>(cm: &Compiled, limit: u64, w: &mut W) -> Result<(), Error> {
    write_json(cm, limit, w).map_err(|e| match e {
        Failure::Limit(l) => Error::from(l),
        Failure::Io(source) => Error::Write {
            what: "the export".to_string(),
            source,
        },
    })
}

/// An export stopped by the state limit or by the writer.
enum Failure {
    Limit(LimitExceeded),
    Io(std::io::Error),
}

impl From<LimitExceeded> for Failure {
    fn from(e: LimitExceeded) -> Self {
        Failure::Limit(e)
    }
}

impl From<std::io::Error> for Failure {
    fn from(e: std::io::Error) -> Self {
        Failure::Io(e)
    }
}

impl From<serde_json::Error> for Failure {
    fn from(e: serde_json::Error) -> Self {
        Failure::Io(std::io::Error::other(e))
    }
}

fn write_json<W: Write>(cm: &Compiled, limit: u64, w: &mut W) -> Result<(), Failure> {
    let states = cm.valid_states(limit)?;
    // Dense index of each valid state.
    let mut dense = vec![u32::MAX; cm.space.len() as usize];
    for (k, &s) in states.iter().enumerate() {
        dense[s as usize] = k as u32;
    }
    let m = &cm.model;
    let vars: Vec<VariableOut> = m
        .vars
        .iter()
        .map(|v| VariableOut {
            name: &v.name,
            values: &v.labels,
        })
        .collect();
    let actions: Vec<&str> = m.actions.iter().map(|a| a.name.as_str()).collect();
    write!(
        w,
        "{{\n  \"domain\": {},\n",
        serde_json::to_string(&m.name)?
    )?;
    writeln!(w, "  \"variables\": {},", serde_json::to_string(&vars)?)?;
    writeln!(w, "  \"actions\": {},", serde_json::to_string(&actions)?)?;
    w.write_all(b"  \"states\": [")?;
    for (k, &s) in states.iter().enumerate() {
        let sep = if k == 0 { "\n    " } else { ",\n    " };
        write!(w, "{sep}{}", serde_json::to_string(&cm.space.values(s))?)?;
    }
    w.write_all(b"\n  ],\n  \"start\": [")?;
    let start = cm.start_states(limit)?;
    for (k, (s, p)) in start.iter().enumerate() {
        let sep = if k == 0 { "\n    " } else { ",\n    " };
        write!(
            w,
            "{sep}[{}, {}]",
            dense[*s as usize],
            serde_json::to_string(p)?
        )?;
    }
    w.write_all(b"\n  ],\n  \"transitions\": [")?;
    let mut buf = Vec::new();
    let mut first = true;
    for &s in &states {
        for a in 0..m.actions.len() {
            cm.outcomes_into(s, a, &mut buf);
            let entry = TransitionOut {
                state: dense[s as usize] as u64,
                action: a,
                outcomes: buf
                    .iter()
                    .map(|o| OutcomeOut {
                        p: o.p,
                        next: if o.terminal {
                            None
                        } else {
                            o.next.map(|n| dense[n as usize] as u64)
                        },
                        reward: o.reward,
                        terminal: o.terminal,
                    })
                    .collect(),
            };
            let sep = if first { "\n    " } else { ",\n    " };
            first = false;
            write!(w, "{sep}{}", serde_json::to_string(&entry)?)?;
        }
    }
    w.write_all(b"\n  ]\n}\n")?;
    Ok(())
}
