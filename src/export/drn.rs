//! The DRN export (`porl export --format drn`): Storm's explicit format,
//! state by state, streamed.
//!
//! State `k` is porl's `k`-th valid state, as in the JSON export (mixed-radix
//! order, first variable most significant); state `N` (the number of valid
//! states) is the sink where every episode ends. Every valid state has one
//! choice per action, named after it, so the model has `N + 1` states and
//! `N × |A| + 1` choices. An outcome that ends the episode (a door, a goal
//! entered, a `terminate`) leads to the sink; a terminal state's actions lead
//! there at no cost. A choice's cost is porl's expected reward of that
//! (state, action), negated (its outcomes' rewards, goal rewards included):
//! porl's optimum is `-Rmin=? [F "done"]`, averaged over the states labelled
//! `init` (the start distribution, uniform). Labels: `init`, `goal` (the
//! terminal states) and `done` (the sink).

use std::fmt::Write as _;
use std::io::Write;

use rayon::prelude::*;

use super::{Explicit, Failure};
use crate::context::Context;
use crate::error::Error;
use crate::model::{Compiled, Outcome};

/// States formatted together, in parallel, before they are written.
const BLOCK: usize = 1 << 14;

/// Write the DRN export of `cm` to `w`, within the
/// context's limits, telling its progress how many states each block wrote.
pub fn write_drn<W: Write>(cm: &Compiled, w: &mut W, ctx: &Context) -> Result<(), Error> {
    write(cm, w, ctx).map_err(|e| e.into_error("the DRN export"))
}

fn write<W: Write>(cm: &Compiled, w: &mut W, ctx: &Context) -> Result<(), Failure> {
    let ex = Explicit::new(cm, ctx)?;
    ctx.progress().phase("export", ex.states.len() as u64);
    let n = ex.states.len() as u64;
    let actions = cm.num_actions();
    let start = cm.start_states(ctx)?;
    let mut is_start = vec![false; ex.states.len()];
    for (s, _) in &start {
        is_start[ex.dense(*s) as usize] = true;
    }
    writeln!(
        w,
        "// The domain `{}`, exported by porl {}: state k is porl's k-th valid state\n\
         // (the order of the JSON export), state {n} the sink where episodes end.\n\
         // porl's optimum: -filter(avg, Rmin=? [F \"done\"], \"init\") (docs/interop.md).",
        cm.model.name,
        env!("CARGO_PKG_VERSION"),
    )?;
    writeln!(
        w,
        "@type: MDP\n@value_type: double\n@parameters\n\n@reward_models\ncost\n@nr_states\n{}\n@nr_choices\n{}\n@model",
        n + 1,
        n * actions as u64 + 1
    )?;
    for (b, block) in ex.states.chunks(BLOCK).enumerate() {
        let base = b * BLOCK;
        let texts: Vec<String> = block
            .par_chunks(1024)
            .enumerate()
            .map(|(c, part)| {
                let mut text = String::with_capacity(part.len() * actions * 64);
                let mut outs: Vec<Outcome> = Vec::with_capacity(8);
                for (i, &s) in part.iter().enumerate() {
                    let k = base + c * 1024 + i;
                    state_text(cm, &ex, k, s, is_start[k], &mut outs, &mut text);
                }
                text
            })
            .collect();
        for t in texts {
            w.write_all(t.as_bytes())?;
        }
        ctx.progress().advance(block.len() as u64);
    }
    writeln!(w, "state {n} [0] done\n\taction porl_end [0]\n\t\t{n} : 1")?;
    w.flush()?;
    Ok(())
}

/// The lines of export state `k`, porl's state `s`.
pub(super) fn state_text(
    cm: &Compiled,
    ex: &Explicit,
    k: usize,
    s: crate::model::State,
    start: bool,
    outs: &mut Vec<Outcome>,
    text: &mut String,
) {
    let sink = ex.states.len() as u64;
    let _ = write!(text, "state {k} [0]");
    if start {
        text.push_str(" init");
    }
    if cm.is_terminal(s) {
        text.push_str(" goal");
    }
    text.push('\n');
    let mut succ: Vec<(u64, f64)> = Vec::with_capacity(8);
    for (a, action) in cm.model.actions.iter().enumerate() {
        cm.outcomes_into(s, a, outs);
        succ.clear();
        let mut reward = 0.0;
        for o in outs.iter() {
            reward += o.p * o.reward;
            let t = match (o.terminal, o.next) {
                (false, Some(t)) => ex.dense(t),
                _ => sink,
            };
            match succ.iter_mut().find(|e| e.0 == t) {
                Some(e) => e.1 += o.p,
                None => succ.push((t, o.p)),
            }
        }
        succ.sort_unstable_by_key(|e| e.0);
        let cost = if reward == 0.0 { 0.0 } else { -reward };
        let _ = writeln!(text, "\taction {} [{cost}]", action.name);
        for (t, p) in &succ {
            let _ = writeln!(text, "\t\t{t} : {p}");
        }
    }
}
