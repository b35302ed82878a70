//! Flat tabular Q-learning: one `f32` per (state, action) over the full
//! mixed-radix product, undiscounted, ε-greedy with ties broken uniformly
//! at random.
//!
//! The table starts at 0 (`flat:ALPHA`), or optimistic (`optimistic:ALPHA`)
//! at an upper bound of the return: the greedy choice then prefers what it
//! has not tried until experience lowers it, a directed exploration that
//! plain ε-greedy lacks. The bound comes from the rules
//! ([`crate::model::Model::return_bound`]: the best goal or exit reward,
//! when no step pays), never from the model's probabilities; where no step
//! is known not to pay, the value must be given (`optimistic:ALPHA:Q0`).
//!
//! An episode starts from the domain's start distribution and ends when a
//! transition terminates (the target is then the reward alone) or after
//! [`LearnOptions::episode_cap`] steps (a cut, not a terminal transition:
//! its target still bootstraps from the next state).

use super::{flat_episodes, Init, LearnOptions, Method, RunResult};
use crate::context::Context;
use crate::episode::Controller;
use crate::error::Error;
use crate::model::{Compiled, Rng, State, Transition};

/// The index of a greedy action of `row`, ties broken at random.
#[inline]
pub fn greedy<R: rand::Rng + ?Sized>(row: &[f32], rng: &mut R) -> usize {
    let mut best = f32::NEG_INFINITY;
    let mut ties = 0u32;
    let mut pick = 0;
    for (a, &q) in row.iter().enumerate() {
        if q > best {
            best = q;
            ties = 1;
            pick = a;
        } else if q == best {
            ties += 1;
        }
    }
    if ties > 1 {
        let mut k = rng.gen_range(0..ties);
        for (a, &q) in row.iter().enumerate() {
            if q == best {
                if k == 0 {
                    return a;
                }
                k -= 1;
            }
        }
    }
    pick
}

/// With probability `epsilon` a uniformly random index of `row`, else a
/// greedy one ([`greedy`]).
#[inline]
pub fn epsilon_greedy<R: rand::Rng + ?Sized>(row: &[f32], epsilon: f64, rng: &mut R) -> usize {
    if rng.gen::<f64>() < epsilon {
        rng.gen_range(0..row.len())
    } else {
        greedy(row, rng)
    }
}

#[inline]
fn max_of(row: &[f32]) -> f32 {
    row.iter().copied().fold(f32::NEG_INFINITY, f32::max)
}

/// The bytes of a flat Q table of `cm`.
pub fn memory(cm: &Compiled) -> u128 {
    cm.space.len() * cm.num_actions() as u128 * std::mem::size_of::<f32>() as u128
}

/// The flat Q table of `cm`, every entry `init`, or why it cannot be built.
pub fn table(cm: &Compiled, init: f32, ctx: &Context) -> Result<Vec<f32>, Error> {
    let size = cm.space.len();
    cm.check_limit(ctx)?;
    ctx.reserve("the flat Q table", memory(cm))?;
    Ok(vec![init; size as usize * cm.num_actions()])
}

/// ε-greedy tabular Q-learning as a controller of the episode loop.
pub(crate) struct QLearner {
    q: Vec<f32>,
    actions: usize,
    alpha: f32,
    epsilon: f64,
}

impl Controller for QLearner {
    #[inline]
    fn act(&mut self, _cm: &Compiled, s: State, g: &mut Rng) -> Option<usize> {
        let row = s as usize * self.actions;
        Some(epsilon_greedy(
            &self.q[row..row + self.actions],
            self.epsilon,
            g,
        ))
    }

    #[inline]
    fn observe(&mut self, _cm: &Compiled, s: State, a: usize, t: &Transition) {
        let na = self.actions;
        let r = t.reward as f32;
        // A cut episode is no terminal transition: it still bootstraps.
        let target = match (t.terminal, t.next) {
            (false, Some(n)) => r + max_of(&self.q[n as usize * na..n as usize * na + na]),
            _ => r,
        };
        let e = &mut self.q[s as usize * na + a];
        *e += self.alpha * (target - *e);
    }
}

/// The initial value of every entry of a table started with `init`.
pub fn initial_value(cm: &Compiled, alpha: f64, init: Init) -> Result<f64, Error> {
    match init {
        Init::Zero => Ok(0.0),
        Init::Value(v) => Ok(v),
        Init::Bound => cm.model.return_bound().ok_or_else(|| Error::NoReturnBound {
            method: Method::Flat { alpha, init }.to_string(),
            domain: cm.model.name.clone(),
        }),
    }
}

/// One run of Q-learning with learning rate `alpha` from a table started
/// with `init`.
/// A flat ε-greedy Q-learner of `cm` (its table checked against the
/// context's budget), for a session that falls back to flat.
pub(crate) fn learner(
    cm: &Compiled,
    (alpha, init): (f64, Init),
    epsilon: f64,
    ctx: &Context,
) -> Result<(QLearner, f64), Error> {
    let q0 = initial_value(cm, alpha, init)?;
    let learner = QLearner {
        q: table(cm, q0 as f32, ctx)?,
        actions: cm.num_actions(),
        alpha: alpha as f32,
        epsilon,
    };
    Ok((learner, q0))
}

pub fn run(
    cm: &Compiled,
    (alpha, init): (f64, Init),
    run: u32,
    seed: u64,
    opts: &LearnOptions,
    ctx: &Context,
) -> Result<RunResult, Error> {
    let q0 = initial_value(cm, alpha, init)?;
    let mut learner = QLearner {
        q: table(cm, q0 as f32, ctx)?,
        actions: cm.num_actions(),
        alpha: alpha as f32,
        epsilon: opts.epsilon,
    };
    let episodes = flat_episodes(cm, &mut learner, (run, seed), opts, ctx)?;
    let entries = learner.q.len();
    Ok(RunResult {
        episodes,
        notes: vec![format!(
            "flat Q table: {} entries ({} MiB as f32), started at {q0}",
            entries,
            entries * 4 / (1 << 20)
        )],
    })
}
