//! The one hierarchical policy: subtask policies and root values over a
//! [`Hierarchy`], how a state chooses a multi-tasking action, and the one
//! way a multi-tasking action runs. `porl solve` fills it from the exact
//! region models ([`super::hier`]); po-hrl fills it from the estimated ones
//! and learns its root values ([`crate::learn`]).
//!
//! **Subtasks.** A subtask is keyed by [`SubtaskKey`] `(A, i, v)`: at
//! abstract state `A`, drive variable `i` to `v` inside its region of `A`.
//! Which actions a subtask may use depends on `A` (spec §9), so a subtask
//! belongs to an abstract state; the spec's table counts `(region, target)`
//! pairs, which can serve several abstract states.
//!
//! **Availability (the one rule).** Multi-tasking action `m = (v_1 … v_n, a)`
//! of abstract state `A` is available at a state `s` of `A` when its root
//! value is finite and, running its subtasks in declaration order from `s`,
//! every subtask value `V_{i,v_i}(s^i)` is finite and no subtask finishes on
//! a terminal state: setting `s^i = v_i` (when it changes `s^i`) must not
//! enter a goal state. Such a subtask would end the episode before the
//! multi-tasking action completes, so it is not judged in those contexts
//! ([`super::hier`] explains why deterministic breakfast needs this). Its
//! value there is `Σ_i V_{i,v_i}(s^i) + Q(m)`.
//!
//! **Running an action** (spec §9). At every primitive step the first
//! variable not yet at its target takes its subtask's action; when all are
//! at their targets, the exit action `a` runs once and `m` ends. With exact
//! subtasks a variable, once at its target, stays there (a subtask never
//! changes another variable), so this is the spec's "subtask 1, then 2, …";
//! with estimated subtasks a disturbed variable is driven back. If the state
//! leaves `A`, or a subtask has no action where it stands, `m` ends early
//! and the state chooses again.

use rand::Rng;

use crate::context::Context;
use crate::decompose::Hierarchy;
use crate::episode::{self, Controller, Limits, Returns};
use crate::error::Error;
use crate::model::{Compiled, State, Value};

/// The key of a subtask: at abstract state `abstract_state`, drive `var` to
/// `target`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SubtaskKey {
    pub abstract_state: usize,
    pub var: usize,
    pub target: Value,
}

/// The solved policy of one subtask.
#[derive(Clone, Debug, PartialEq)]
pub struct SubtaskPolicy {
    pub abstract_state: usize,
    pub var: usize,
    pub region: usize,
    pub target: Value,
    /// The region's values, ascending: the subtask's states.
    pub values: Vec<Value>,
    /// `V_{i,target}(u)` per value (0 at the target, `−∞` where the target
    /// cannot be reached with probability 1).
    pub value: Vec<f64>,
    /// The primitive action to take at each value (`None` at the target and
    /// where the value is `−∞`).
    pub policy: Vec<Option<usize>>,
}

impl SubtaskPolicy {
    /// The subtask's key.
    pub fn key(&self) -> SubtaskKey {
        SubtaskKey {
            abstract_state: self.abstract_state,
            var: self.var,
            target: self.target,
        }
    }

    #[inline]
    fn pos(&self, v: Value) -> Option<usize> {
        self.values.binary_search(&v).ok()
    }

    /// The subtask's value at `v` (`−∞` outside its region).
    #[inline]
    pub fn value_at(&self, v: Value) -> f64 {
        self.pos(v).map_or(f64::NEG_INFINITY, |k| self.value[k])
    }

    /// The subtask's action at `v`.
    #[inline]
    pub fn action_at(&self, v: Value) -> Option<usize> {
        self.pos(v).and_then(|k| self.policy[k])
    }

    /// `|region| × |A|` entries.
    pub fn entries(&self, actions: usize) -> u64 {
        (self.values.len() * actions) as u64
    }
}

/// No subtask for this (action, variable).
const MISSING: u32 = u32::MAX;

/// A hierarchical policy: a policy per subtask and a root value per
/// (abstract state, multi-tasking action), over one hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct HierarchicalPolicy {
    /// Sorted by key.
    pub subtasks: Vec<SubtaskPolicy>,
    /// `root_q[A][m]`, aligned with `h.abstract_states[A].actions`; `−∞` for
    /// an action that cannot be completed.
    pub root_q: Vec<Vec<f64>>,
    /// `uses[A][m][i]`: the subtask that drives variable `i` for action `m`
    /// of `A`, or [`MISSING`].
    uses: Vec<Vec<Vec<u32>>>,
}

/// What the policy does next within a running multi-tasking action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Next {
    /// Subtask `var` takes primitive `action`.
    Subtask { var: usize, action: usize },
    /// Every variable is at its target: the exit action.
    Exit { action: usize },
    /// The action cannot go on from here.
    Stuck,
}

impl HierarchicalPolicy {
    /// A policy over `h` from subtask policies and root values
    /// (`root_q[A][m]`; missing entries count as `−∞`).
    pub fn new(
        h: &Hierarchy,
        mut subtasks: Vec<SubtaskPolicy>,
        root_q: Vec<Vec<f64>>,
    ) -> HierarchicalPolicy {
        subtasks.sort_by_key(|t| t.key());
        let find = |key: SubtaskKey| {
            subtasks
                .binary_search_by_key(&key, |t| t.key())
                .map_or(MISSING, |k| k as u32)
        };
        let uses = h
            .abstract_states
            .iter()
            .enumerate()
            .map(|(a, st)| {
                st.actions
                    .iter()
                    .map(|m| {
                        m.targets
                            .iter()
                            .enumerate()
                            .map(|(var, &target)| {
                                find(SubtaskKey {
                                    abstract_state: a,
                                    var,
                                    target,
                                })
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        HierarchicalPolicy {
            subtasks,
            root_q,
            uses,
        }
    }

    /// The subtask with this key, if present.
    pub fn subtask(&self, key: SubtaskKey) -> Option<&SubtaskPolicy> {
        self.subtasks
            .binary_search_by_key(&key, |t| t.key())
            .ok()
            .map(|k| &self.subtasks[k])
    }

    /// The subtask that drives variable `i` for action `m` of `a`.
    #[inline]
    fn used(&self, a: usize, m: usize, i: usize) -> Option<&SubtaskPolicy> {
        let k = *self.uses.get(a)?.get(m)?.get(i)?;
        (k != MISSING).then(|| &self.subtasks[k as usize])
    }

    /// The root value `Q(m)` of action `m` of `a` (`−∞` when missing).
    #[inline]
    pub fn q(&self, a: usize, m: usize) -> f64 {
        self.root_q
            .get(a)
            .and_then(|r| r.get(m))
            .copied()
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// `Σ_i V_{i,v_i}(s^i)` for action `m` of abstract state `a` at `state`:
    /// the expected reward of its subtasks, `−∞` when `m` is unavailable
    /// there (see the module docs).
    pub fn subtask_value(
        &self,
        cm: &Compiled,
        h: &Hierarchy,
        a: usize,
        m: usize,
        state: State,
    ) -> f64 {
        let mta = &h.abstract_states[a].actions[m];
        let mut total = 0.0;
        let mut s = state;
        for (i, &t) in mta.targets.iter().enumerate() {
            let v = match self.used(a, m, i) {
                Some(st) => st.value_at(cm.space.get(s, i)),
                None => f64::NEG_INFINITY,
            };
            // NaN (never from a finite model) counts as unavailable too.
            if v.is_nan() || v == f64::NEG_INFINITY {
                return f64::NEG_INFINITY;
            }
            total += v;
            let next = cm.space.set(s, i, t);
            // Goal states are valid states (spec §1).
            if next != s && cm.is_valid(next) && cm.is_terminal(next) {
                return f64::NEG_INFINITY;
            }
            s = next;
        }
        total
    }

    /// `Σ_i V_{i,v_i}(s^i) + Q(m)` for action `m` of abstract state `a` at
    /// `state` (`−∞` when unavailable).
    pub fn action_value(
        &self,
        cm: &Compiled,
        h: &Hierarchy,
        a: usize,
        m: usize,
        state: State,
    ) -> f64 {
        let q = self.q(a, m);
        if q.is_nan() || q == f64::NEG_INFINITY {
            return f64::NEG_INFINITY;
        }
        let v = self.subtask_value(cm, h, a, m, state);
        if v == f64::NEG_INFINITY {
            return v;
        }
        v + q
    }

    /// The available actions of abstract state `a` at `state`, with their
    /// values, into `out` (cleared first).
    pub fn choices(
        &self,
        cm: &Compiled,
        h: &Hierarchy,
        a: usize,
        state: State,
        out: &mut Vec<(usize, f64)>,
    ) {
        out.clear();
        for m in 0..h.abstract_states[a].actions.len() {
            let v = self.action_value(cm, h, a, m, state);
            if v > f64::NEG_INFINITY {
                out.push((m, v));
            }
        }
    }

    /// The best available multi-tasking action at `state`, as `(A, m)`,
    /// with ties to the first. `None` at a terminal state, outside the
    /// abstract states, or where no action is available.
    pub fn choose(&self, cm: &Compiled, h: &Hierarchy, state: State) -> Option<(usize, usize)> {
        self.best(cm, h, state).map(|(a, m, _)| (a, m))
    }

    fn best(&self, cm: &Compiled, h: &Hierarchy, state: State) -> Option<(usize, usize, f64)> {
        if cm.is_terminal(state) {
            return None;
        }
        let a = h.abstract_of(cm, state)?;
        let mut best: Option<(usize, usize, f64)> = None;
        for m in 0..h.abstract_states[a].actions.len() {
            let v = self.action_value(cm, h, a, m, state);
            if v > f64::NEG_INFINITY && best.is_none_or(|b| v > b.2) {
                best = Some((a, m, v));
            }
        }
        best
    }

    /// The hierarchical value `V(s)` of a state: 0 when terminal, `−∞` when
    /// no action is available.
    pub fn value(&self, cm: &Compiled, h: &Hierarchy, state: State) -> f64 {
        if cm.is_terminal(state) {
            return 0.0;
        }
        self.best(cm, h, state).map_or(f64::NEG_INFINITY, |b| b.2)
    }

    /// The mean value over a start distribution.
    pub fn mean_value(&self, cm: &Compiled, h: &Hierarchy, start: &[(State, f64)]) -> f64 {
        start.iter().map(|&(s, p)| p * self.value(cm, h, s)).sum()
    }

    /// What action `m` of abstract state `a` does next at `state` (see the
    /// module docs).
    pub fn next(&self, cm: &Compiled, h: &Hierarchy, a: usize, m: usize, state: State) -> Next {
        if h.abstract_of(cm, state) != Some(a) {
            return Next::Stuck;
        }
        let mta = &h.abstract_states[a].actions[m];
        for (i, &target) in mta.targets.iter().enumerate() {
            let v = cm.space.get(state, i);
            if v == target {
                continue;
            }
            return match self.used(a, m, i).and_then(|st| st.action_at(v)) {
                Some(action) => Next::Subtask { var: i, action },
                None => Next::Stuck,
            };
        }
        Next::Exit { action: mta.action }
    }

    /// Entries of the tables: one root value per multi-tasking action, plus
    /// `|region| × |A|` per subtask.
    pub fn entries(&self, actions: usize) -> (u64, u64) {
        let root = self.root_q.iter().map(|r| r.len() as u64).sum();
        let sub = self.subtasks.iter().map(|t| t.entries(actions)).sum();
        (root, sub)
    }
}

/// How a controller picks among the available multi-tasking actions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pick {
    /// The best, ties to the first.
    Greedy,
    /// With probability ε a uniformly random one, else the best with ties
    /// broken uniformly at random.
    EpsilonGreedy(f64),
}

/// Pick among `choices` (non-empty) by `how`. A NaN value never wins.
pub fn pick<R: Rng + ?Sized>(choices: &[(usize, f64)], how: Pick, g: &mut R) -> usize {
    debug_assert!(!choices.is_empty());
    let best = choices
        .iter()
        .map(|&(_, v)| v)
        .filter(|v| !v.is_nan())
        .fold(f64::NEG_INFINITY, f64::max);
    match how {
        Pick::Greedy => {
            choices
                .iter()
                .find(|c| c.1 == best)
                .unwrap_or(&choices[0])
                .0
        }
        Pick::EpsilonGreedy(eps) => {
            if g.gen::<f64>() < eps {
                return choices[g.gen_range(0..choices.len())].0;
            }
            let ties = choices.iter().filter(|c| c.1 == best).count();
            if ties <= 1 {
                return choices
                    .iter()
                    .find(|c| c.1 == best)
                    .unwrap_or(&choices[0])
                    .0;
            }
            let k = g.gen_range(0..ties);
            choices
                .iter()
                .filter(|c| c.1 == best)
                .nth(k)
                .expect("k < ties")
                .0
        }
    }
}

/// The multi-tasking action a controller is running.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Running {
    pub abstract_state: usize,
    pub action: usize,
}

/// The primitive step a [`Runner`] asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Act {
    pub action: usize,
    /// `Some` when this is the exit action of that multi-tasking action,
    /// which ends it.
    pub exit: Option<Running>,
}

/// Runs a hierarchical policy one primitive step at a time: the one
/// executor of multi-tasking actions (evaluation in `porl solve`, learning
/// in po-hrl).
#[derive(Clone, Debug, Default)]
pub struct Runner {
    running: Option<Running>,
    choices: Vec<(usize, f64)>,
}

impl Runner {
    /// A runner between actions.
    pub fn new() -> Runner {
        Runner::default()
    }

    /// Forget the running action (a new episode).
    pub fn reset(&mut self) {
        self.running = None;
    }

    /// The next primitive action at `state`: continue the running
    /// multi-tasking action, or choose one by `how` when none runs or it
    /// cannot go on. `None` when no multi-tasking action is available.
    pub fn act<R: Rng + ?Sized>(
        &mut self,
        p: &HierarchicalPolicy,
        cm: &Compiled,
        h: &Hierarchy,
        state: State,
        how: Pick,
        g: &mut R,
    ) -> Option<Act> {
        if let Some(r) = self.running {
            match p.next(cm, h, r.abstract_state, r.action, state) {
                Next::Subtask { action, .. } => return Some(Act { action, exit: None }),
                Next::Exit { action } => {
                    self.running = None;
                    return Some(Act {
                        action,
                        exit: Some(r),
                    });
                }
                Next::Stuck => self.running = None,
            }
        }
        if cm.is_terminal(state) {
            return None;
        }
        let a = h.abstract_of(cm, state)?;
        p.choices(cm, h, a, state, &mut self.choices);
        // A chosen action that cannot go on is dropped and the choice made
        // again (with exact policies this never happens: a finite value has
        // an action).
        while !self.choices.is_empty() {
            let m = pick(&self.choices, how, g);
            match p.next(cm, h, a, m, state) {
                Next::Subtask { action, .. } => {
                    self.running = Some(Running {
                        abstract_state: a,
                        action: m,
                    });
                    return Some(Act { action, exit: None });
                }
                Next::Exit { action } => {
                    return Some(Act {
                        action,
                        exit: Some(Running {
                            abstract_state: a,
                            action: m,
                        }),
                    })
                }
                Next::Stuck => self.choices.retain(|c| c.0 != m),
            }
        }
        None
    }
}

/// The greedy hierarchical policy as a controller of the episode loop: what
/// `porl solve --episodes` runs.
pub struct Greedy<'a> {
    policy: &'a HierarchicalPolicy,
    h: &'a Hierarchy,
    runner: Runner,
}

impl<'a> Greedy<'a> {
    /// Run `policy` over `h` greedily.
    pub fn new(policy: &'a HierarchicalPolicy, h: &'a Hierarchy) -> Greedy<'a> {
        Greedy {
            policy,
            h,
            runner: Runner::new(),
        }
    }
}

impl Controller for Greedy<'_> {
    fn act(&mut self, cm: &Compiled, state: State, rng: &mut crate::model::Rng) -> Option<usize> {
        self.runner
            .act(self.policy, cm, self.h, state, Pick::Greedy, rng)
            .map(|a| a.action)
    }

    fn reset(&mut self) {
        self.runner.reset();
    }
}

/// The returns of `episodes` episodes of the greedy policy, from the start
/// distribution, each cut after `episode_cap` steps, streamed into running
/// moments.
pub fn evaluate(
    cm: &Compiled,
    h: &Hierarchy,
    policy: &HierarchicalPolicy,
    (episodes, episode_cap): (u64, u64),
    rng: &mut crate::model::Rng,
    ctx: &Context,
) -> Result<Returns, Error> {
    let mut out = Returns::default();
    episode::run(
        cm,
        &mut Greedy::new(policy, h),
        rng,
        Limits::episodes(episodes, episode_cap),
        |e| out.add(&e),
        ctx,
    )?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rng;

    #[test]
    fn pick_never_chooses_nan_and_never_panics() {
        let mut g = rng(1);
        let c = [(0, f64::NAN), (1, -3.0), (2, f64::NAN)];
        assert_eq!(pick(&c, Pick::Greedy, &mut g), 1);
        for _ in 0..100 {
            let m = pick(&c, Pick::EpsilonGreedy(0.0), &mut g);
            assert_eq!(m, 1);
        }
        let all_nan = [(4, f64::NAN), (5, f64::NAN)];
        assert_eq!(pick(&all_nan, Pick::Greedy, &mut g), 4);
        let m = pick(&all_nan, Pick::EpsilonGreedy(0.0), &mut g);
        assert_eq!(m, 4);
    }

    #[test]
    fn ties_are_broken_at_random_only_when_exploring() {
        let mut g = rng(2);
        let c = [(0, 1.0), (1, 1.0), (2, 0.0)];
        assert_eq!(pick(&c, Pick::Greedy, &mut g), 0);
        let mut seen = [false; 3];
        for _ in 0..200 {
            seen[pick(&c, Pick::EpsilonGreedy(0.0), &mut g)] = true;
        }
        assert_eq!(seen, [true, true, false]);
    }
}
