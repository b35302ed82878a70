//! The flat optimum: value iteration on the whole model, an undiscounted
//! stochastic shortest path over the valid, non-terminal states.
//!
//! The transitions are read once, in parallel, into compact arrays:
//! - `next`: one `u32` per distinct successor of each (state, action), in
//!   state-major, action-minor order; the goal (any terminal outcome) is the
//!   extra index `n`, whose value is always 0;
//! - `pattern`: one `u32` per (state, action) naming its *pattern*, the pair
//!   (expected reward, successor probabilities), interned: a domain has only
//!   a few distinct ones (breakfast: a few dozen), so each probability is
//!   stored once, exactly, as an `f64`.
//!
//! Then:
//! 1. the states from which the goal is reachable with probability 1 (the
//!    attractor fixpoint of [`super::ssp`], by sweeps over the arrays); the
//!    others get `−∞`;
//! 2. Gauss–Seidel sweeps, alternating forward and backward, from 0, until
//!    the largest Bellman residual of a sweep is at most the tolerance, or the
//!    sweep cap, whichever comes first (`converged` says which).

use std::collections::HashMap;
use std::time::Instant;

use rayon::prelude::*;

use crate::model::{Compiled, LimitExceeded, Outcome, State};

/// Options of the flat solve.
#[derive(Clone, Copy, Debug)]
pub struct FlatOptions {
    /// Stop when the largest Bellman residual of a sweep is at most this.
    pub tolerance: f64,
    /// Stop after this many sweeps regardless.
    pub max_sweeps: usize,
    /// The most states to enumerate.
    pub limit: u64,
}

impl Default for FlatOptions {
    fn default() -> Self {
        FlatOptions {
            tolerance: 1e-9,
            max_sweeps: 100_000,
            limit: crate::model::DEFAULT_STATE_LIMIT,
        }
    }
}

/// One (expected reward, successor probabilities) pattern.
#[derive(Clone, Debug)]
struct Pattern {
    reward: f64,
    probs: Vec<f64>,
}

/// The flat model in compact arrays.
pub struct FlatModel {
    /// The valid, non-terminal states, ascending.
    pub states: Vec<State>,
    /// Number of primitive actions.
    pub actions: usize,
    /// `index[product state]`: position in `states`, or `u32::MAX`.
    index: Vec<u32>,
    /// Start of each state's successors in `next` (`states.len() + 1`).
    row: Vec<u64>,
    pattern: Vec<u32>,
    patterns: Vec<Pattern>,
    next: Vec<u32>,
    /// Number of valid states (terminal ones included).
    pub valid: u64,
}

const NONE: u32 = u32::MAX;

/// One chunk of the parallel build.
struct Part {
    next: Vec<u32>,
    pattern: Vec<u32>,
    patterns: Vec<Pattern>,
    counts: Vec<u32>,
}

fn key(reward: f64, probs: &[f64]) -> Vec<u64> {
    std::iter::once(reward.to_bits())
        .chain(probs.iter().map(|p| p.to_bits()))
        .collect()
}

impl FlatModel {
    /// Read every valid, non-terminal (state, action) of `cm`.
    pub fn build(cm: &Compiled, limit: u64) -> Result<FlatModel, LimitExceeded> {
        let valid = cm.valid_states(limit)?;
        let states: Vec<State> = valid
            .par_iter()
            .copied()
            .filter(|&s| !cm.is_terminal(s))
            .collect();
        let n = states.len();
        let goal = u32::try_from(n).map_err(|_| LimitExceeded {
            size: n as u128,
            limit: u32::MAX as u64 - 1,
        })?;
        let mut index = vec![NONE; cm.space.len() as usize];
        for (k, &s) in states.iter().enumerate() {
            index[s as usize] = k as u32;
        }
        let actions = cm.num_actions();
        let parts: Vec<Part> = states
            .par_chunks(8192)
            .map(|chunk| {
                let mut part = Part {
                    next: Vec::with_capacity(chunk.len() * actions * 3),
                    pattern: Vec::with_capacity(chunk.len() * actions),
                    patterns: Vec::new(),
                    counts: Vec::with_capacity(chunk.len()),
                };
                let mut seen: HashMap<Vec<u64>, u32> = HashMap::new();
                let mut outs: Vec<Outcome> = Vec::with_capacity(8);
                let mut succ: Vec<(u32, f64)> = Vec::with_capacity(8);
                let mut probs: Vec<f64> = Vec::with_capacity(8);
                for &s in chunk {
                    let mut count = 0u32;
                    for a in 0..actions {
                        cm.outcomes_into(s, a, &mut outs);
                        succ.clear();
                        let mut reward = 0.0;
                        for o in &outs {
                            reward += o.p * o.reward;
                            let t = match (o.terminal, o.next) {
                                (false, Some(t)) => index[t as usize],
                                _ => goal,
                            };
                            debug_assert!(t != NONE, "an outcome left the valid states");
                            match succ.iter_mut().find(|x| x.0 == t) {
                                Some(x) => x.1 += o.p,
                                None => succ.push((t, o.p)),
                            }
                        }
                        probs.clear();
                        probs.extend(succ.iter().map(|x| x.1));
                        let k = key(reward, &probs);
                        let id = match seen.get(&k) {
                            Some(&id) => id,
                            None => {
                                let id = part.patterns.len() as u32;
                                part.patterns.push(Pattern {
                                    reward,
                                    probs: probs.clone(),
                                });
                                seen.insert(k, id);
                                id
                            }
                        };
                        part.pattern.push(id);
                        part.next.extend(succ.iter().map(|x| x.0));
                        count += succ.len() as u32;
                    }
                    part.counts.push(count);
                }
                part
            })
            .collect();
        // Merge the parts: one global pattern table.
        let total: usize = parts.iter().map(|p| p.next.len()).sum();
        let mut next = Vec::with_capacity(total);
        let mut pattern = Vec::with_capacity(n * actions);
        let mut row = Vec::with_capacity(n + 1);
        let mut patterns: Vec<Pattern> = Vec::new();
        let mut seen: HashMap<Vec<u64>, u32> = HashMap::new();
        let mut at = 0u64;
        row.push(0);
        for part in parts {
            let remap: Vec<u32> = part
                .patterns
                .iter()
                .map(|p| {
                    let k = key(p.reward, &p.probs);
                    *seen.entry(k).or_insert_with(|| {
                        patterns.push(p.clone());
                        patterns.len() as u32 - 1
                    })
                })
                .collect();
            pattern.extend(part.pattern.iter().map(|&id| remap[id as usize]));
            next.extend_from_slice(&part.next);
            for c in part.counts {
                at += c as u64;
                row.push(at);
            }
        }
        Ok(FlatModel {
            states,
            actions,
            index,
            row,
            pattern,
            patterns,
            next,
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

    /// Stored successors, all (state, action) pairs together.
    pub fn transitions(&self) -> usize {
        self.next.len()
    }

    /// Distinct (reward, probabilities) patterns.
    pub fn patterns(&self) -> usize {
        self.patterns.len()
    }

    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.next.len() * 4
            + self.pattern.len() * 4
            + self.row.len() * 8
            + self.index.len() * 4
            + self.states.len() * 8
            + self
                .patterns
                .iter()
                .map(|p| 8 * (p.probs.len() + 1))
                .sum::<usize>()
    }

    /// The position of `state` among the non-terminal states.
    pub fn position(&self, state: State) -> Option<usize> {
        self.index
            .get(state as usize)
            .filter(|&&k| k != NONE)
            .map(|&k| k as usize)
    }

    /// Q-values of every action at position `k`, under `value` (which has the
    /// goal's 0 at the end).
    fn q_into(&self, k: usize, value: &[f64], out: &mut Vec<f64>) {
        out.clear();
        let mut off = self.row[k] as usize;
        for a in 0..self.actions {
            let p = &self.patterns[self.pattern[k * self.actions + a] as usize];
            let mut q = p.reward;
            for (j, &pr) in p.probs.iter().enumerate() {
                q += pr * value[self.next[off + j] as usize];
            }
            off += p.probs.len();
            out.push(q);
        }
    }

    /// The states from which the goal is reachable with probability 1.
    fn almost_sure(&self) -> Vec<bool> {
        let n = self.len();
        let mut keep = vec![true; n + 1];
        loop {
            let mut reach = vec![false; n + 1];
            reach[n] = true;
            let mut sweep = 0usize;
            loop {
                let mut changed = false;
                for idx in 0..n {
                    let k = if sweep.is_multiple_of(2) {
                        idx
                    } else {
                        n - 1 - idx
                    };
                    if !keep[k] || reach[k] {
                        continue;
                    }
                    let mut off = self.row[k] as usize;
                    for a in 0..self.actions {
                        let len = self.patterns[self.pattern[k * self.actions + a] as usize]
                            .probs
                            .len();
                        let succ = &self.next[off..off + len];
                        off += len;
                        if succ.iter().all(|&t| keep[t as usize])
                            && succ.iter().any(|&t| reach[t as usize])
                        {
                            reach[k] = true;
                            changed = true;
                            break;
                        }
                    }
                }
                sweep += 1;
                if !changed {
                    break;
                }
            }
            if reach == keep {
                return keep;
            }
            keep = reach;
        }
    }
}

/// The flat solution.
pub struct FlatSolution {
    pub model: FlatModel,
    /// Value per position in `model.states`, then the goal's 0.
    pub value: Vec<f64>,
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
        let mut q = Vec::with_capacity(self.model.actions);
        self.model.q_into(k, &self.value, &mut q);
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

    /// `|S| × |A|` over the valid states, as the spec's Table 1 counts.
    pub fn entries(&self) -> u64 {
        self.model.valid * self.model.actions as u64
    }
}

/// The flat optimum of `cm` by value iteration.
pub fn solve_flat(cm: &Compiled, opts: &FlatOptions) -> Result<FlatSolution, LimitExceeded> {
    let t0 = Instant::now();
    let model = FlatModel::build(cm, opts.limit)?;
    let build_secs = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let n = model.len();
    let ok = model.almost_sure();
    let doomed = ok[..n].iter().filter(|&&k| !k).count();
    let mut value: Vec<f64> = ok
        .iter()
        .map(|&k| if k { 0.0 } else { f64::NEG_INFINITY })
        .collect();
    value[n] = 0.0;
    let live: Vec<u32> = (0..n as u32).filter(|&k| ok[k as usize]).collect();
    let a_count = model.actions;
    let (mut sweeps, mut residual) = (0usize, 0.0f64);
    let mut converged = live.is_empty();
    while !converged && sweeps < opts.max_sweeps {
        residual = 0.0;
        let forward = sweeps.is_multiple_of(2);
        for idx in 0..live.len() {
            let k = if forward {
                live[idx]
            } else {
                live[live.len() - 1 - idx]
            } as usize;
            let mut off = model.row[k] as usize;
            let mut best = f64::NEG_INFINITY;
            for &pid in &model.pattern[k * a_count..(k + 1) * a_count] {
                let p = &model.patterns[pid as usize];
                let mut q = p.reward;
                for (j, &pr) in p.probs.iter().enumerate() {
                    q += pr * value[model.next[off + j] as usize];
                }
                off += p.probs.len();
                if q > best {
                    best = q;
                }
            }
            let d = (best - value[k]).abs();
            if d > residual || d.is_nan() {
                residual = d;
            }
            value[k] = best;
        }
        sweeps += 1;
        converged = residual <= opts.tolerance;
    }
    Ok(FlatSolution {
        model,
        value,
        sweeps,
        residual,
        converged,
        tolerance: opts.tolerance,
        doomed,
        build_secs,
        solve_secs: t1.elapsed().as_secs_f64(),
    })
}
