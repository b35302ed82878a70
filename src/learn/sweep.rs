//! Prioritized sweeping (Moore and Atkeson, 1993): flat model-based
//! reinforcement learning, the flat baseline that reuses every sample.
//!
//! The learner keeps, per (state, action) pair it has tried, the counts of
//! the next states it saw (or of the episode ending) and the mean reward.
//! After each real step it backs up, from that learnt model, the pair it
//! just tried and then up to `N` pairs (`sweep:N`) in order of priority:
//! the size of the change a backup would make. When a state's value
//! changes, the pairs seen to lead into it are queued with their own
//! priorities. A backup of pair `(s, a)` with `n` samples is
//!
//! `Q(s, a) = r̄ + Σ_s' (n_s' / n) · max_a' Q(s', a')`,
//!
//! undiscounted, with nothing after an outcome that ended the episode.
//! The model is the empirical one, never the domain's probabilities;
//! actions are ε-greedy on `Q`, from 0, as in [`super::flat`]. A cut
//! episode is no terminal outcome: its last transition is counted like any
//! other.
//!
//! Memory: the table, one model slot per pair (its outcomes inline up to
//! four), one predecessor list per state and the queue. The fixed part is
//! checked against the memory budget before anything is allocated; the
//! predecessor lists and the model's outcomes grow with the distinct
//! transitions seen (each is stored once), and the queue is pruned of
//! outdated entries whenever it holds more than four per queued pair.

use std::collections::BinaryHeap;

use smallvec::SmallVec;

use super::flat::epsilon_greedy;
use super::{flat_episodes, LearnOptions, RunResult};
use crate::context::Context;
use crate::episode::Controller;
use crate::error::Error;
use crate::model::{Compiled, Rng, State, Transition};

/// The next "state" of an outcome that ended the episode.
const END: u32 = u32::MAX;

/// A backup that would change a value by at most this is not queued.
const THETA: f32 = 1e-3;

/// What one pair was seen to do.
#[derive(Clone, Default)]
struct PairModel {
    samples: u32,
    reward_sum: f32,
    /// `(next state or END, count)`.
    outcomes: SmallVec<[(u32, u32); 4]>,
}

/// The prioritized-sweeping learner as a controller of the episode loop.
struct Sweeper {
    actions: usize,
    epsilon: f64,
    backups: u32,
    q: Vec<f32>,
    /// `max_a Q(s, a)` per state.
    v: Vec<f32>,
    model: Vec<PairModel>,
    /// Per state, the pairs seen to lead into it.
    preds: Vec<Vec<u32>>,
    /// The priority a pair is queued with, 0 when it is not queued.
    queued: Vec<f32>,
    waiting: usize,
    /// `(priority bits, pair)`: positive `f32`s order as their bits.
    heap: BinaryHeap<(u32, u32)>,
}

impl Sweeper {
    /// The value pair `p` would get from its model.
    #[inline]
    fn backup_value(&self, p: usize) -> f32 {
        let m = &self.model[p];
        let n = m.samples as f32;
        let mut after = 0.0f32;
        for &(next, c) in &m.outcomes {
            if next != END {
                after += c as f32 * self.v[next as usize];
            }
        }
        (m.reward_sum + after) / n
    }

    fn queue(&mut self, p: usize) {
        if self.model[p].samples == 0 {
            return;
        }
        let priority = (self.backup_value(p) - self.q[p]).abs();
        if priority > THETA && priority > self.queued[p] {
            if self.queued[p] == 0.0 {
                self.waiting += 1;
            }
            self.queued[p] = priority;
            self.heap.push((priority.to_bits(), p as u32));
            if self.heap.len() > 4 * self.waiting.max(1 << 16) {
                let queued = &self.queued;
                self.heap
                    .retain(|&(bits, p)| queued[p as usize].to_bits() == bits);
            }
        }
    }

    /// Back up pair `p` and queue the pairs that lead into its state if
    /// the state's value changed.
    fn sweep(&mut self, p: usize) {
        self.q[p] = self.backup_value(p);
        let s = p / self.actions;
        let row = &self.q[s * self.actions..(s + 1) * self.actions];
        let v = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let changed = (v - self.v[s]).abs() > THETA;
        self.v[s] = v;
        if changed {
            for k in 0..self.preds[s].len() {
                let pred = self.preds[s][k] as usize;
                self.queue(pred);
            }
        }
    }
}

impl Controller for Sweeper {
    #[inline]
    fn act(&mut self, _cm: &Compiled, s: State, g: &mut Rng) -> Option<usize> {
        let row = s as usize * self.actions;
        Some(epsilon_greedy(
            &self.q[row..row + self.actions],
            self.epsilon,
            g,
        ))
    }

    fn observe(&mut self, _cm: &Compiled, s: State, a: usize, t: &Transition) {
        let p = s as usize * self.actions + a;
        let next = match (t.terminal, t.next) {
            (false, Some(n)) => n as u32,
            _ => END,
        };
        let m = &mut self.model[p];
        m.samples += 1;
        m.reward_sum += t.reward as f32;
        match m.outcomes.iter_mut().find(|(n, _)| *n == next) {
            Some((_, c)) => *c += 1,
            None => {
                m.outcomes.push((next, 1));
                if next != END {
                    self.preds[next as usize].push(p as u32);
                }
            }
        }
        self.sweep(p);
        for _ in 0..self.backups {
            let Some((bits, q)) = self.heap.pop() else {
                break;
            };
            let q = q as usize;
            if self.queued[q].to_bits() != bits {
                continue;
            }
            self.queued[q] = 0.0;
            self.waiting -= 1;
            self.sweep(q);
        }
    }
}

/// The bytes a run allocates before its first step: per pair the table,
/// the queue's priority and a model slot, per state its value and an empty
/// predecessor list.
pub fn memory(cm: &Compiled) -> u128 {
    let size = cm.space.len();
    let pairs = size * cm.num_actions() as u128;
    let per_pair = (std::mem::size_of::<f32>() * 2 + std::mem::size_of::<PairModel>()) as u128;
    let per_state = (std::mem::size_of::<f32>() + std::mem::size_of::<Vec<u32>>()) as u128;
    pairs * per_pair + size * per_state
}

/// One run of prioritized sweeping with `backups` queued backups per step.
pub fn run(
    cm: &Compiled,
    backups: u32,
    run: u32,
    seed: u64,
    opts: &LearnOptions,
    ctx: &Context,
) -> Result<RunResult, Error> {
    let size = cm.space.len();
    ctx.with_max_states(ctx.max_states().min(END as u64))
        .enumerate(size)?;
    let actions = cm.num_actions();
    ctx.reserve("the prioritized-sweeping table and model", memory(cm))?;
    let (states, pairs) = (size as usize, size as usize * actions);
    let mut learner = Sweeper {
        actions,
        epsilon: opts.epsilon,
        backups,
        q: vec![0.0; pairs],
        v: vec![0.0; states],
        model: vec![PairModel::default(); pairs],
        preds: vec![Vec::new(); states],
        queued: vec![0.0; pairs],
        waiting: 0,
        heap: BinaryHeap::new(),
    };
    let episodes = flat_episodes(cm, &mut learner, (run, seed), opts, ctx)?;
    let seen = learner.model.iter().filter(|m| m.samples > 0).count();
    let transitions: usize = learner.model.iter().map(|m| m.outcomes.len()).sum();
    Ok(RunResult {
        episodes,
        notes: vec![format!(
            "prioritized sweeping: {seen} of {pairs} pairs tried, {transitions} distinct outcomes, {backups} backups per step"
        )],
    })
}
