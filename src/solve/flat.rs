//! The flat optimum: the whole model as one [`Ssp`] over the valid,
//! non-terminal states (every terminal outcome leads to the goal), solved by
//! the one solver of [`super::ssp`].
//!
//! The transitions are read once, in parallel chunks of states, each into
//! its own [`SspBuilder`]; the chunks are then appended in order, so the
//! arrays are the same whatever the number of threads.

use std::time::Instant;

use rayon::prelude::*;

use super::solver::solve;
use super::ssp::{SolveOptions, Ssp, SspBuilder, GOAL};
use crate::context::Context;
use crate::error::Error;
use crate::model::{Compiled, Outcome, State};
use crate::numeric::CHUNK;

/// The flat model in compact arrays.
pub struct FlatModel {
    /// The valid, non-terminal states, ascending.
    pub states: Vec<State>,
    /// Number of primitive actions.
    pub actions: usize,
    /// `index[product state]`: position in `states`, or `u32::MAX`.
    index: Vec<u32>,
    /// Every (state, action) of `states`, actions in declaration order.
    pub ssp: Ssp,
    /// Number of valid states (terminal ones included).
    pub valid: u64,
}

const NONE: u32 = u32::MAX;

impl FlatModel {
    /// The bytes the flat model of `cm` takes: the index (4 bytes a
    /// state), the state lists (8 + 8) and the arrays: a pattern id and
    /// about four successors per pair, two offsets per state. Breakfast
    /// holds 3.4 successors a pair.
    pub fn bytes_needed(cm: &Compiled) -> u128 {
        let product = cm.space.len();
        let pairs = product.saturating_mul(cm.num_actions() as u128);
        product
            .saturating_mul(4 + 16 + 16)
            .saturating_add(pairs.saturating_mul(4 + 16))
    }

    /// Read every valid, non-terminal (state, action) of `cm`, telling the
    /// context's progress of the non-terminal states read, chunk by chunk,
    /// in a phase of their number.
    pub fn build(cm: &Compiled, ctx: &Context) -> Result<FlatModel, Error> {
        cm.check_limit(ctx)?;
        ctx.reserve("the flat model's arrays", FlatModel::bytes_needed(cm))?;
        let progress = ctx.progress();
        let valid = cm.valid_states(ctx)?;
        let states: Vec<State> = valid
            .par_iter()
            .copied()
            .filter(|&s| !cm.is_terminal(s))
            .collect();
        let n = states.len();
        if u32::try_from(n).map_or(true, |n| n == GOAL) {
            return Err(Error::StateLimit {
                size: n as u128,
                limit: u64::from(GOAL) - 1,
            });
        }
        let mut index = vec![NONE; cm.space.len() as usize];
        for (k, &s) in states.iter().enumerate() {
            index[s as usize] = k as u32;
        }
        let actions = cm.num_actions();
        progress.phase("flat model", n as u64);
        let parts: Vec<SspBuilder> = states
            .par_chunks(CHUNK as usize)
            .map(|chunk| {
                let mut b = SspBuilder::with_capacity(chunk.len(), chunk.len() * actions);
                let mut outs: Vec<Outcome> = Vec::with_capacity(8);
                for &s in chunk {
                    b.state();
                    for a in 0..actions {
                        cm.outcomes_into(s, a, &mut outs);
                        let reward = outs.iter().map(|o| o.p * o.reward).sum();
                        let succ = outs.iter().map(|o| {
                            let t = match (o.terminal, o.next) {
                                (false, Some(t)) => {
                                    let k = index[t as usize];
                                    debug_assert!(k != NONE, "an outcome left the valid states");
                                    k
                                }
                                _ => GOAL,
                            };
                            (o.p, t)
                        });
                        b.action(a, reward, succ);
                    }
                }
                progress.advance(chunk.len() as u64);
                b
            })
            .collect();
        let mut all = SspBuilder::with_capacity(n, n * actions);
        for part in parts {
            all.append(part);
        }
        Ok(FlatModel {
            states,
            actions,
            index,
            ssp: all.finish(),
            valid: valid.len() as u64,
        })
    }

    /// Number of (non-terminal) states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether there are no non-terminal states.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.ssp.bytes() + self.index.len() * 4 + self.states.len() * 8
    }

    /// A model of `ssp` alone, its states numbered as in `ssp` (tests).
    #[cfg(test)]
    pub fn from_ssp(ssp: Ssp) -> FlatModel {
        let n = ssp.len();
        FlatModel {
            states: (0..n as State).collect(),
            actions: 1,
            index: (0..n as u32).collect(),
            ssp,
            valid: n as u64,
        }
    }

    /// The position of `state` among the non-terminal states.
    pub fn position(&self, state: State) -> Option<usize> {
        self.index
            .get(state as usize)
            .filter(|&&k| k != NONE)
            .map(|&k| k as usize)
    }
}

/// The flat solution.
pub struct FlatSolution {
    pub model: FlatModel,
    /// Value per position in `model.states`.
    pub value: Vec<f64>,
    /// Certified bounds per position (the values without a precision), and
    /// whether they meet the precision.
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub certified: bool,
    pub sweeps: usize,
    pub residual: f64,
    pub converged: bool,
    pub tolerance: f64,
    /// States from which no policy reaches the goal with probability 1.
    pub doomed: usize,
    /// Seconds to read the model into the arrays.
    pub build_secs: f64,
    /// Seconds of reachability and value iteration.
    pub solve_secs: f64,
}

impl FlatSolution {
    /// The optimal value of `state` (0 for a terminal state).
    pub fn value_of(&self, cm: &Compiled, state: State) -> Option<f64> {
        match self.model.position(state) {
            Some(k) => Some(self.value[k]),
            None => (cm.is_valid(state) && cm.is_terminal(state)).then_some(0.0),
        }
    }

    /// A greedy action at `state` and the Q-values of all actions.
    pub fn greedy(&self, state: State) -> Option<(usize, Vec<f64>)> {
        let k = self.model.position(state)?;
        let q: Vec<f64> = self
            .model
            .ssp
            .actions(k)
            .map(|a| a.q(&self.value))
            .collect();
        let best = (0..q.len()).fold(0, |b, a| if q[a] > q[b] { a } else { b });
        Some((best, q))
    }

    /// The mean optimal value over a start distribution.
    pub fn mean_value(&self, cm: &Compiled, start: &[(State, f64)]) -> f64 {
        start
            .iter()
            .map(|&(s, p)| p * self.value_of(cm, s).unwrap_or(f64::NEG_INFINITY))
            .sum()
    }

    /// The mean of the bounds over a start distribution.
    pub fn mean_bounds(&self, cm: &Compiled, start: &[(State, f64)]) -> (f64, f64) {
        let of = |v: &[f64], s: State| match self.model.position(s) {
            Some(k) => v[k],
            None if cm.is_valid(s) && cm.is_terminal(s) => 0.0,
            None => f64::NEG_INFINITY,
        };
        start.iter().fold((0.0, 0.0), |(lo, hi), &(s, p)| {
            (lo + p * of(&self.lower, s), hi + p * of(&self.upper, s))
        })
    }

    /// `|S| × |A|` over the valid states, as the spec's Table 1 counts.
    pub fn entries(&self) -> u64 {
        self.model.valid * self.model.actions as u64
    }
}

/// The flat optimum of `cm` by value iteration, within the context's
/// limits, telling its progress of the model's reading (a phase of states)
/// and of value iteration (a phase of sweeps). Fails when the values grow
/// without bound.
pub fn solve_flat(
    cm: &Compiled,
    opts: &SolveOptions,
    ctx: &Context,
) -> Result<FlatSolution, Error> {
    let t0 = Instant::now();
    let model = FlatModel::build(cm, ctx)?;
    let build_secs = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let sol = solve(
        &model.ssp,
        &SolveOptions {
            policy: false,
            ..*opts
        },
        ctx,
    );
    if sol.diverged {
        return Err(Error::Diverged {
            what: "the flat model".to_string(),
            sweeps: sol.sweeps,
        });
    }
    Ok(FlatSolution {
        model,
        value: sol.value,
        lower: sol.lower,
        upper: sol.upper,
        certified: sol.certified,
        sweeps: sol.sweeps,
        residual: sol.residual,
        converged: sol.converged,
        tolerance: opts.tolerance,
        doomed: sol.doomed,
        build_secs,
        solve_secs: t1.elapsed().as_secs_f64(),
    })
}

/// The flat optimum's greedy policy as an episode controller: at each state
/// the action of the highest Q-value (the first of equals), none outside
/// the model.
pub struct FlatGreedy<'a>(pub &'a FlatSolution);

impl crate::episode::Controller for FlatGreedy<'_> {
    fn act(&mut self, _cm: &Compiled, state: State, _rng: &mut crate::model::Rng) -> Option<usize> {
        let k = self.0.model.position(state)?;
        let mut best: Option<(usize, f64)> = None;
        for a in self.0.model.ssp.actions(k) {
            let q = a.q(&self.0.value);
            if best.is_none_or(|(_, b)| q > b) {
                best = Some((a.label, q));
            }
        }
        best.map(|(label, _)| label)
    }
}

/// The returns of `episodes` episodes of the flat optimum's greedy policy
/// from the start distribution, each cut after `episode_cap` steps.
pub fn evaluate_flat(
    cm: &Compiled,
    fs: &FlatSolution,
    (episodes, episode_cap): (u64, u64),
    rng: &mut crate::model::Rng,
    ctx: &Context,
) -> Result<crate::episode::Returns, Error> {
    let mut out = crate::episode::Returns::default();
    crate::episode::run(
        cm,
        &mut FlatGreedy(fs),
        rng,
        crate::episode::Limits::episodes(episodes, episode_cap),
        |e| out.add(&e),
        ctx,
    )?;
    Ok(out)
}
