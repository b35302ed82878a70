//! The optimum within a finite number of steps: backward induction over the
//! flat model with the time in the state.
//!
//! The time-expanded model has the states `(s, k)`, `k` the steps left:
//! `V_0 = 0`, and `V_k(s) = max_a [r(s, a) + Σ p(t) V_{k−1}(t)]`, the goal
//! (and every terminal outcome) worth 0. Each layer reads only the one
//! before, so two value vectors of the flat model's states hold the whole
//! expansion; they are reserved against the context's memory budget before
//! they are allocated. This is the value of an episode cut after `N` steps,
//! as `limit N steps` and the `--episode-cap` of the episode loop cut it.
//!
//! **Error.** Backward induction is exact but for the floating-point
//! rounding of its sums. A layer's sum of `k` successors has a rounding
//! error of at most `(k + 1) u (|r| + Σ p |V|)` (`u` = 2^−53, the unit
//! roundoff), and the error of the layer before passes through with a weight
//! of at most 1, so after `N` layers the error is at most
//! `N (K + 2) u (R + M)`, `K` the most successors of an action, `R` the
//! largest `|r|` and `M` the largest `|V_k|` of any layer. That is the
//! half-width reported.

use rayon::prelude::*;

use super::flat::FlatModel;
use super::ssp::GOAL;
use crate::context::Context;
use crate::error::Error;
use crate::model::{Compiled, State};

/// The optimum within `steps` steps of the flat model.
pub struct HorizonSolution {
    pub steps: u64,
    /// The value per position of the flat model's states.
    pub value: Vec<f64>,
    /// A bound on the rounding error of every value.
    pub half_width: f64,
}

impl HorizonSolution {
    /// The mean value over a start distribution (terminal states are
    /// worth 0).
    pub fn mean_value(&self, model: &FlatModel, start: &[(State, f64)]) -> f64 {
        start
            .iter()
            .map(|&(s, p)| p * model.position(s).map_or(0.0, |k| self.value[k]))
            .sum()
    }
}

/// The bytes of backward induction beyond the flat model: two value
/// vectors.
pub fn bytes_needed(cm: &Compiled) -> u128 {
    cm.space.len().saturating_mul(16)
}

/// The optimum within `steps` steps over `model` (the flat model of a
/// domain), telling the context's progress of every layer.
pub fn solve_horizon(
    model: &FlatModel,
    steps: u64,
    ctx: &Context,
) -> Result<HorizonSolution, Error> {
    let n = model.len();
    ctx.reserve(
        "the value vectors of backward induction",
        (n as u128).saturating_mul(16),
    )?;
    let progress = ctx.progress();
    progress.phase("backward induction", steps);
    let ssp = &model.ssp;
    let mut value = vec![0.0f64; n];
    let mut next = vec![0.0f64; n];
    let mut widest = 0usize;
    let mut reward = 0.0f64;
    for s in 0..n {
        for a in ssp.actions(s) {
            widest = widest.max(a.next.len());
            reward = reward.max(a.reward.abs());
        }
    }
    let mut largest = 0.0f64;
    for _ in 0..steps {
        next.par_iter_mut().enumerate().for_each(|(s, out)| {
            let mut best = f64::NEG_INFINITY;
            for a in ssp.actions(s) {
                let mut q = a.reward;
                for (&p, &t) in a.probs.iter().zip(a.next) {
                    if t != GOAL {
                        q += p * value[t as usize];
                    }
                }
                best = best.max(q);
            }
            *out = if best == f64::NEG_INFINITY { 0.0 } else { best };
        });
        std::mem::swap(&mut value, &mut next);
        largest = value.iter().fold(largest, |m, v| m.max(v.abs()));
        progress.advance(1);
    }
    let u = f64::EPSILON / 2.0;
    let half_width = steps as f64 * (widest as f64 + 2.0) * u * (reward + largest);
    Ok(HorizonSolution {
        steps,
        value,
        half_width,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::ssp::SspBuilder;

    #[test]
    fn a_slipping_chain_within_two_steps() {
        // 0 -> goal with reward 1, succeeding half the time, staying
        // otherwise: within k steps the value is 1 - 2^-k.
        let mut b = SspBuilder::new();
        b.state();
        b.action(0, 0.5, [(0.5, GOAL), (0.5, 0)]);
        let model = FlatModel::from_ssp(b.finish());
        for (k, want) in [(0, 0.0), (1, 0.5), (2, 0.75), (3, 0.875)] {
            let h = solve_horizon(&model, k, &Context::default()).unwrap();
            assert_eq!(h.value[0], want);
            assert!(h.half_width < 1e-14);
        }
    }
}
