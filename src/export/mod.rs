//! The exports of `porl export`: the flat JSON (`--format json`, here), the
//! contract other tools read, exactly as the language spec fixes it; the
//! PRISM language ([`prism`]) written from the rules; Storm's explicit DRN
//! ([`drn`]).
//!
//! The JSON export (its schema is `docs/export.schema.json`):
//! States are the valid states in mixed-radix order (first variable most
//! significant); a state's index is its position in `states`. There is one
//! `transitions` entry per (state, action), state-major. Outcomes are
//! merged, one per distinct `(next, reward, terminal)` with the
//! probabilities summed ([`Compiled::outcomes_into`]). A terminal outcome
//! that enters a state (a goal reached, a `terminate` that assigns or
//! stays) names that state as `next`, as Gymnasium's `P` does; `next` is
//! `null` only when the outcome leaves the state space (a door). A terminal
//! state is absorbing: each of its actions has the one outcome
//! `{p: 1, next: itself, reward: 0, terminal: true}`, Gymnasium's
//! `(1.0, s, 0, True)`.

use std::io::Write;

use serde::Serialize;

use crate::context::Context;
use crate::error::Error;
use crate::model::{Compiled, State};

pub mod drn;
pub mod npz;
pub mod prism;

pub use drn::write_drn;
pub use npz::write_npz;
pub use prism::{prism_text, write_prism};

/// The valid states of an explicit export and their dense indices.
pub(crate) struct Explicit {
    /// The valid states, ascending: export state `k` is `states[k]`.
    pub states: Vec<State>,
    /// `dense[product state]`: its export index, or `u32::MAX`.
    dense: Vec<u32>,
}

impl Explicit {
    /// Enumerate the valid states of `cm`, within the context's limits.
    pub fn new(cm: &Compiled, ctx: &Context) -> Result<Explicit, Failure> {
        cm.check_limit(ctx)?;
        // 4 bytes of index per product state, 8 per valid state.
        ctx.reserve("the export's state index", cm.space.len() * 12)?;
        let states = cm.valid_states(ctx)?;
        let mut dense = vec![u32::MAX; cm.space.len() as usize];
        for (k, &s) in states.iter().enumerate() {
            dense[s as usize] = k as u32;
        }
        Ok(Explicit { states, dense })
    }

    /// The export index of valid state `s`.
    #[inline]
    pub fn dense(&self, s: State) -> u64 {
        u64::from(self.dense[s as usize])
    }
}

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

/// Write the flat export of `cm` as JSON to `w`, streaming the
/// transitions, telling the context's progress how many states it has
/// written.
pub fn write_flat_json<W: Write>(cm: &Compiled, w: &mut W, ctx: &Context) -> Result<(), Error> {
    write_json(cm, w, ctx).map_err(|e| e.into_error("the export"))
}

/// An export stopped by the state limit, the memory budget or the writer.
pub(crate) enum Failure {
    Io(std::io::Error),
    Other(Error),
}

impl Failure {
    /// The error, with the writer's failure named `what`.
    pub fn into_error(self, what: &str) -> Error {
        match self {
            Failure::Io(source) => Error::Write {
                what: what.to_string(),
                source,
            },
            Failure::Other(e) => e,
        }
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Other(e)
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

/// The `transitions` entries of state `s`, each after its separator.
fn json_transitions(
    cm: &Compiled,
    ex: &Explicit,
    s: State,
    first: bool,
    buf: &mut Vec<crate::model::Outcome>,
    out: &mut Vec<u8>,
) -> Result<(), Failure> {
    for a in 0..cm.num_actions() {
        cm.outcomes_into(s, a, buf);
        let entry = TransitionOut {
            state: ex.dense(s),
            action: a,
            outcomes: buf
                .iter()
                .map(|o| OutcomeOut {
                    p: o.p,
                    next: o.next.map(|n| ex.dense(n)),
                    reward: o.reward,
                    terminal: o.terminal,
                })
                .collect(),
        };
        out.extend_from_slice(if first && a == 0 {
            b"\n    "
        } else {
            b",\n    "
        });
        serde_json::to_writer(&mut *out, &entry)?;
    }
    Ok(())
}

/// The export formats: the explicit ones, whose size grows with the
/// states (the JSON contract, its npz arrays, Storm's DRN), and PRISM,
/// written from the rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Json,
    Drn,
    Npz,
    Prism,
}

impl Format {
    /// Whether the export lists every state (and so is bounded by the
    /// context's state limit).
    pub fn is_explicit(self) -> bool {
        self != Format::Prism
    }
}

/// The export stage: `cm` in `format`, written to `w`. The explicit
/// formats enumerate the valid states within the context's limits and
/// tell its progress of the states written; PRISM reads only the rules.
pub fn write<W: Write>(
    cm: &Compiled,
    format: Format,
    w: &mut W,
    ctx: &Context,
) -> Result<(), Error> {
    match format {
        Format::Json => write_flat_json(cm, w, ctx),
        Format::Drn => write_drn(cm, w, ctx),
        Format::Npz => write_npz(cm, w, ctx),
        Format::Prism => write_prism(cm, w),
    }
}

/// About how many bytes the export of `cm` in `format` takes: the
/// formatted size of up to 2,000 states spread over the valid ones, scaled
/// to all of them. Enumerates the valid states (within the context's
/// limits) but reads the outcomes of the sample only.
pub fn estimate_size(cm: &Compiled, format: Format, ctx: &Context) -> Result<u64, Error> {
    if format == Format::Prism {
        return Ok(prism_text(cm).len() as u64);
    }
    let ex = Explicit::new(cm, ctx).map_err(|e| e.into_error("the estimate"))?;
    let n = ex.states.len();
    if n == 0 {
        return Ok(256);
    }
    let step = n.div_ceil(2000);
    let mut buf = Vec::new();
    let mut text = Vec::new();
    let mut sampled = 0u64;
    let mut drn = String::new();
    for k in (0..n).step_by(step) {
        let s = ex.states[k];
        sampled += 1;
        match format {
            Format::Json => {
                json_transitions(cm, &ex, s, false, &mut buf, &mut text)
                    .map_err(|e| e.into_error("the estimate"))?;
                // The state's line in `states`, and a start entry at most.
                let values = serde_json::to_string(&cm.space.values(s)).unwrap_or_default();
                text.extend_from_slice(values.as_bytes());
                text.extend_from_slice(b",\n    [1234, 0.001],\n    ");
            }
            Format::Drn => drn::state_text(cm, &ex, k, s, false, &mut buf, &mut drn),
            Format::Prism => unreachable!("PRISM is sized above, from the rules"),
            Format::Npz => {
                // Per state: its values (`u8`), an offset per action, and
                // per outcome a `u32` next state and a `u8` kind.
                let values = cm.model.vars.len();
                let mut outcomes = 0;
                for a in 0..cm.num_actions() {
                    cm.outcomes_into(s, a, &mut buf);
                    outcomes += buf.len();
                }
                text.resize(text.len() + values + 4 * cm.num_actions() + 5 * outcomes, 0);
            }
        }
    }
    let per_state = (text.len() + drn.len()) as f64 / sampled as f64;
    let fixed = match format {
        Format::Npz => npz::overhead(cm),
        Format::Json | Format::Drn | Format::Prism => 1024,
    };
    Ok((per_state * n as f64) as u64 + fixed)
}

fn write_json<W: Write>(cm: &Compiled, w: &mut W, ctx: &Context) -> Result<(), Failure> {
    let ex = Explicit::new(cm, ctx)?;
    ctx.progress().phase("export", ex.states.len() as u64);
    let states = &ex.states;
    let dense = &ex.dense;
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
    let start = cm.start_states(ctx)?;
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
    let mut text = Vec::new();
    for (k, &s) in states.iter().enumerate() {
        if k % 4096 == 4095 {
            ctx.progress().advance(4096);
        }
        text.clear();
        json_transitions(cm, &ex, s, k == 0, &mut buf, &mut text)?;
        w.write_all(&text)?;
    }
    w.write_all(b"\n  ]\n}\n")?;
    ctx.progress().advance(states.len() as u64 % 4096);
    w.flush()?;
    Ok(())
}
