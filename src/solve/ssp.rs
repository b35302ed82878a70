//! The one stochastic-shortest-path (SSP) form and its one solver. The flat
//! optimum, every subtask's region MDP (exact or estimated) and the root of
//! the hierarchy are all built as an [`Ssp`] and solved by [`solve`].
//!
//! **The form.** States `0..n`, each with its available actions; an action
//! has the caller's label, an expected reward, and a distribution over next
//! states or the goal ([`GOAL`], absorbing, value 0). The value of a state
//! is the largest expected total (undiscounted) reward until the goal.
//!
//! The arrays are compact, because the flat model of a domain has tens of
//! millions of actions: per state, the start of its actions and of its
//! successors; per action, a *pattern* (its expected reward and successor
//! probabilities), interned, because a domain has few distinct ones
//! (breakfast: a few dozen), so each probability is stored once; per
//! successor, one `u32`. Labels are stored only when some state does not
//! offer its actions as `0, 1, 2, …`.
//!
//! **The solve.**
//! 1. *Almost-sure reachability.* The states from which some policy reaches
//!    the goal with probability 1, by the nested attractor fixpoint: start
//!    with `U` = every state; keep only the states that can reach the goal
//!    using actions whose successors all stay in `U` or reach the goal;
//!    repeat until `U` no longer shrinks. Every other state gets the value
//!    `−∞` and no policy. Attractors are computed by alternating sweeps, so
//!    no predecessor lists are built.
//! 2. *Value iteration* on `U`: Gauss–Seidel sweeps, alternating forward and
//!    backward, from 0, with only the actions whose successors stay in `U`,
//!    until the largest Bellman residual of a sweep is at most the tolerance,
//!    or the sweep cap. It converges when every policy that does not reach
//!    the goal almost surely earns `−∞`. When some action with a reward
//!    above 0 can be taken forever (a positive cycle), the values grow
//!    without bound: the solve watches the residual over windows of
//!    [`DIVERGENCE_WINDOW`] sweeps and stops with `diverged` when it stays
//!    flat while the values keep growing.
//! 3. *A proper greedy policy* (on request). Greedy actions are chosen along
//!    an attractor order (each state's action leads, with positive
//!    probability, to a state chosen before it), so the policy reaches the
//!    goal with probability 1 even where zero-reward cycles tie with
//!    progress.

use std::collections::HashMap;

use crate::numeric::{MAX_SWEEPS, SOLVE_PRECISION, SOLVE_TOLERANCE};

/// The goal, as a successor.
pub const GOAL: u32 = u32::MAX;

/// Sweeps per window of the divergence watch.
pub const DIVERGENCE_WINDOW: usize = 256;

/// One interned (expected reward, successor probabilities) pattern.
#[derive(Clone, Debug, PartialEq)]
struct Pattern {
    reward: f64,
    probs: Box<[f64]>,
}

/// A stochastic shortest-path problem in compact arrays. Build it with
/// [`SspBuilder`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ssp {
    /// `act_start[s]..act_start[s + 1]`: the actions of state `s`.
    act_start: Vec<u64>,
    /// `succ_start[s]`: where the successors of `s`'s first action begin.
    succ_start: Vec<u64>,
    /// The pattern of every action.
    pattern: Vec<u32>,
    /// The caller's label of every action; empty when every state offers
    /// its actions as `0, 1, 2, …`.
    label: Vec<u32>,
    /// Successor states ([`GOAL`] for the goal), action after action.
    next: Vec<u32>,
    patterns: Vec<Pattern>,
}

/// One action of a state, as [`Ssp::actions`] lists it.
#[derive(Clone, Copy, Debug)]
pub struct ActionRef<'a> {
    /// The caller's label.
    pub label: usize,
    /// Expected reward.
    pub reward: f64,
    /// Successor probabilities, aligned with `next`.
    pub probs: &'a [f64],
    /// Successors ([`GOAL`] for the goal).
    pub next: &'a [u32],
}

impl ActionRef<'_> {
    /// The Q-value of this action under `value` (indexed by state; the goal
    /// is worth 0).
    #[inline]
    pub fn q(&self, value: &[f64]) -> f64 {
        let mut q = self.reward;
        for (&p, &t) in self.probs.iter().zip(self.next) {
            if t != GOAL {
                q += p * value[t as usize];
            }
        }
        q
    }
}

impl Ssp {
    /// Number of states.
    pub fn len(&self) -> usize {
        self.act_start.len().saturating_sub(1)
    }

    /// Whether there are no states.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of actions over all states.
    pub fn num_actions(&self) -> usize {
        self.pattern.len()
    }

    /// Stored successors over all actions.
    pub fn transitions(&self) -> usize {
        self.next.len()
    }

    /// Distinct (reward, probabilities) patterns.
    pub fn patterns(&self) -> usize {
        self.patterns.len()
    }

    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        8 * (self.act_start.len() + self.succ_start.len())
            + 4 * (self.pattern.len() + self.label.len() + self.next.len())
            + self
                .patterns
                .iter()
                .map(|p| 8 * (p.probs.len() + 1))
                .sum::<usize>()
    }

    /// The actions of state `s`, in the order they were added.
    #[inline]
    pub fn actions(&self, s: usize) -> impl Iterator<Item = ActionRef<'_>> + '_ {
        let lo = self.act_start[s] as usize;
        let hi = self.act_start[s + 1] as usize;
        let mut off = self.succ_start[s] as usize;
        (lo..hi).map(move |k| {
            let p = &self.patterns[self.pattern[k] as usize];
            let len = p.probs.len();
            let a = ActionRef {
                label: if self.label.is_empty() {
                    k - lo
                } else {
                    self.label[k] as usize
                },
                reward: p.reward,
                probs: &p.probs,
                next: &self.next[off..off + len],
            };
            off += len;
            a
        })
    }

    /// The best Q-value at `s` under `value`, `−∞` with no action.
    #[inline]
    pub(super) fn best(&self, s: usize, value: &[f64]) -> f64 {
        let mut best = f64::NEG_INFINITY;
        for a in self.actions(s) {
            let q = a.q(value);
            if q > best {
                best = q;
            }
        }
        best
    }
}

/// Builds an [`Ssp`] state by state, interning patterns.
#[derive(Debug, Default)]
pub struct SspBuilder {
    ssp: Ssp,
    seen: HashMap<Box<[u64]>, u32>,
    /// Whether some state offers its actions other than as `0, 1, 2, …`.
    labelled: bool,
    /// Every action's label so far (dropped at the end when not needed).
    labels: Vec<u32>,
    succ: Vec<(u32, f64)>,
    key: Vec<u64>,
}

impl SspBuilder {
    /// An empty problem.
    pub fn new() -> SspBuilder {
        let mut b = SspBuilder::default();
        b.ssp.act_start.push(0);
        b
    }

    /// An empty problem with room for `states` states and `actions` actions.
    pub fn with_capacity(states: usize, actions: usize) -> SspBuilder {
        let mut b = SspBuilder::new();
        b.ssp.act_start.reserve(states + 1);
        b.ssp.succ_start.reserve(states);
        b.ssp.pattern.reserve(actions);
        b.labels.reserve(actions);
        b
    }

    /// Number of states begun so far.
    pub fn len(&self) -> usize {
        self.ssp.succ_start.len()
    }

    /// Whether no state has been begun.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Begin the next state; the actions added until the next call are its.
    pub fn state(&mut self) -> usize {
        if !self.ssp.succ_start.is_empty() {
            self.ssp.act_start.push(self.ssp.pattern.len() as u64);
        }
        self.ssp.succ_start.push(self.ssp.next.len() as u64);
        self.ssp.succ_start.len() - 1
    }

    /// Add an action to the current state: its label, expected reward, and
    /// `(probability, successor)` pairs ([`GOAL`] for the goal). Repeated
    /// successors are merged, in first-seen order; zero probabilities are
    /// dropped.
    pub fn action(
        &mut self,
        label: usize,
        reward: f64,
        outcomes: impl IntoIterator<Item = (f64, u32)>,
    ) {
        debug_assert!(!self.ssp.succ_start.is_empty(), "call state() first");
        self.succ.clear();
        for (p, t) in outcomes.into_iter().filter(|o| o.0 > 0.0) {
            match self.succ.iter_mut().find(|x| x.0 == t) {
                Some(x) => x.1 += p,
                None => self.succ.push((t, p)),
            }
        }
        self.key.clear();
        self.key.push(reward.to_bits());
        self.key.extend(self.succ.iter().map(|x| x.1.to_bits()));
        let id = match self.seen.get(self.key.as_slice()) {
            Some(&id) => id,
            None => {
                let id = self.ssp.patterns.len() as u32;
                self.ssp.patterns.push(Pattern {
                    reward,
                    probs: self.succ.iter().map(|x| x.1).collect(),
                });
                self.seen.insert(self.key.clone().into_boxed_slice(), id);
                id
            }
        };
        let position = self.ssp.pattern.len() as u64 - *self.ssp.act_start.last().unwrap_or(&0);
        if label as u64 != position {
            self.labelled = true;
        }
        self.ssp.pattern.push(id);
        self.labels.push(label as u32);
        self.ssp.next.extend(self.succ.iter().map(|x| x.0));
    }

    /// Append every state of `other` (built independently, with successors
    /// already numbered in this problem's terms) after this one's.
    pub fn append(&mut self, other: SspBuilder) {
        let o = other.finish_inner();
        let remap: Vec<u32> = o
            .ssp
            .patterns
            .iter()
            .map(|p| {
                let mut key = Vec::with_capacity(p.probs.len() + 1);
                key.push(p.reward.to_bits());
                key.extend(p.probs.iter().map(|x| x.to_bits()));
                let key = key.into_boxed_slice();
                match self.seen.get(&key) {
                    Some(&id) => id,
                    None => {
                        let id = self.ssp.patterns.len() as u32;
                        self.ssp.patterns.push(p.clone());
                        self.seen.insert(key, id);
                        id
                    }
                }
            })
            .collect();
        let act0 = self.ssp.pattern.len() as u64;
        let succ0 = self.ssp.next.len() as u64;
        let states = o.ssp.len();
        if states == 0 {
            return;
        }
        if !self.ssp.succ_start.is_empty() {
            self.ssp.act_start.push(act0);
        }
        for s in 0..states {
            if s > 0 {
                self.ssp.act_start.push(act0 + o.ssp.act_start[s]);
            }
            self.ssp.succ_start.push(succ0 + o.ssp.succ_start[s]);
        }
        self.ssp
            .pattern
            .extend(o.ssp.pattern.iter().map(|&p| remap[p as usize]));
        self.ssp.next.extend_from_slice(&o.ssp.next);
        self.labelled |= o.labelled;
        self.labels.extend_from_slice(&o.labels);
    }

    fn finish_inner(mut self) -> SspBuilder {
        if !self.ssp.succ_start.is_empty() {
            self.ssp.act_start.push(self.ssp.pattern.len() as u64);
        }
        self
    }

    /// The finished problem.
    pub fn finish(self) -> Ssp {
        let mut b = self.finish_inner();
        if b.labelled {
            b.ssp.label = b.labels;
        }
        b.ssp
    }
}

/// How to solve an [`Ssp`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveOptions {
    /// Stop when the largest Bellman residual of a sweep is at most this.
    pub tolerance: f64,
    /// Stop after this many sweeps regardless.
    pub max_sweeps: usize,
    /// Also extract a proper greedy policy.
    pub policy: bool,
    /// Certify every value to this precision, relative or absolute (a
    /// half-width of at most `precision × max(1, |value|)`); `None`: the
    /// values are not certified.
    pub precision: Option<f64>,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            tolerance: SOLVE_TOLERANCE,
            max_sweeps: MAX_SWEEPS,
            policy: true,
            precision: Some(SOLVE_PRECISION),
        }
    }
}

/// The solution of an [`Ssp`].
#[derive(Clone, Debug, PartialEq)]
pub struct SspSolution {
    /// Optimal value per state; `−∞` where no policy reaches the goal with
    /// probability 1.
    pub value: Vec<f64>,
    /// The label of a proper greedy action per state; `None` where the value
    /// is `−∞`, and everywhere when no policy was asked for.
    pub policy: Vec<Option<usize>>,
    /// Gauss–Seidel sweeps run.
    pub sweeps: usize,
    /// Largest Bellman residual of the last sweep (0 with no sweep).
    pub residual: f64,
    /// Whether the residual reached the tolerance within the sweep cap.
    pub converged: bool,
    /// Whether the values grew without bound (a positive cycle).
    pub diverged: bool,
    /// States from which no policy reaches the goal with probability 1.
    pub doomed: usize,
    /// Bounds that enclose every state's value where `certified` (−∞ where
    /// the value is). Without certification they are the values.
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// Whether the bounds are certified and meet the precision asked for.
    pub certified: bool,
}

/// The attractor of the goal through the actions `usable(s, action)`: a
/// state joins when one of its usable actions reaches the goal or a joined
/// state with positive probability. Returns membership and, per joined
/// state, the position (within the state) of the action it joined through;
/// an action's successors are all joined earlier than the state itself, or
/// the goal, for at least one of them.
fn attractor(
    ssp: &Ssp,
    usable: impl Fn(usize, usize, &ActionRef) -> bool,
) -> (Vec<bool>, Vec<Option<u32>>) {
    let n = ssp.len();
    let mut joined = vec![false; n];
    let mut via = vec![None; n];
    let mut sweep = 0usize;
    loop {
        let mut changed = false;
        for idx in 0..n {
            let s = if sweep.is_multiple_of(2) {
                idx
            } else {
                n - 1 - idx
            };
            if joined[s] {
                continue;
            }
            for (k, a) in ssp.actions(s).enumerate() {
                if !usable(s, k, &a) {
                    continue;
                }
                let hits = a
                    .next
                    .iter()
                    .zip(a.probs)
                    .any(|(&t, &p)| p > 0.0 && (t == GOAL || joined[t as usize]));
                if hits {
                    joined[s] = true;
                    via[s] = Some(k as u32);
                    changed = true;
                    break;
                }
            }
        }
        sweep += 1;
        if !changed {
            return (joined, via);
        }
    }
}

/// Whether every successor of `a` is the goal or inside `keep`.
#[inline]
fn stays(a: &ActionRef, keep: &[bool]) -> bool {
    a.next.iter().all(|&t| t == GOAL || keep[t as usize])
}

/// The states from which some policy reaches the goal with probability 1.
pub fn almost_sure(ssp: &Ssp) -> Vec<bool> {
    let mut keep = vec![true; ssp.len()];
    loop {
        let (reach, _) = attractor(ssp, |s, _, a| keep[s] && stays(a, &keep));
        if reach == keep {
            return keep;
        }
        keep = reach;
    }
}

/// Whether some action with a positive reward has a successor other than
/// the goal: only then can the values grow without bound.
pub(super) fn positive_cycle_possible(ssp: &Ssp) -> bool {
    (0..ssp.len()).any(|s| {
        ssp.actions(s)
            .any(|a| a.reward > 0.0 && a.next.iter().any(|&t| t != GOAL))
    })
}

/// A proper greedy policy under `value`: the plain greedy policy (first
/// best action) when it reaches the goal surely, otherwise near-greedy
/// actions along an attractor order, widening the slack until every live
/// state is covered (at infinite slack this is the almost-sure attractor
/// itself, which covers them).
pub(super) fn proper_policy(ssp: &Ssp, ok: &[bool], value: &[f64], tol: f64) -> Vec<Option<u32>> {
    let n = ssp.len();
    let greedy: Vec<Option<u32>> = (0..n)
        .map(|s| {
            if !ok[s] {
                return None;
            }
            let mut best: Option<(u32, f64)> = None;
            for (k, a) in ssp.actions(s).enumerate() {
                if !stays(&a, ok) {
                    continue;
                }
                let q = a.q(value);
                if best.is_none_or(|b| q > b.1) {
                    best = Some((k as u32, q));
                }
            }
            best.map(|b| b.0)
        })
        .collect();
    let (reached, _) = attractor(ssp, |s, k, _| greedy[s] == Some(k as u32));
    let live = |s: usize| ok[s];
    if (0..n).all(|s| !live(s) || reached[s]) {
        return greedy;
    }
    let scale = value
        .iter()
        .filter(|v| v.is_finite())
        .fold(1.0f64, |m, v| m.max(v.abs()));
    let mut slack = (tol.max(0.0) * 10.0).max(scale * 1e-12);
    loop {
        let (joined, via) = attractor(ssp, |s, _, a| {
            ok[s] && stays(a, ok) && a.q(value) >= value[s] - slack
        });
        if (0..n).all(|s| !live(s) || joined[s]) || !slack.is_finite() {
            // Every near-greedy action is within `slack` of the optimum;
            // `via` is one that also makes progress towards the goal.
            return (0..n).map(|s| if ok[s] { via[s] } else { None }).collect();
        }
        slack = if slack > scale * 1e6 {
            f64::INFINITY
        } else {
            slack * 10.0
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_kept_only_when_needed() {
        let mut b = SspBuilder::new();
        b.state();
        b.action(0, -1.0, [(1.0, GOAL)]);
        b.action(1, -2.0, [(1.0, GOAL)]);
        let plain = b.finish();
        assert!(plain.label.is_empty());
        let mut b = SspBuilder::new();
        b.state();
        b.action(3, -1.0, [(1.0, GOAL)]);
        let labelled = b.finish();
        assert_eq!(labelled.actions(0).next().unwrap().label, 3);
    }
}
