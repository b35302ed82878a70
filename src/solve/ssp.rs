//! A small, generic stochastic-shortest-path (SSP) solver: the building block
//! of the subtask policies (exact models here, estimated models in learning)
//! and of the root of the hierarchy.
//!
//! The problem: states `0..n`, each with its available actions; an action
//! earns an expected `reward` and moves to a next state or to the goal
//! (`None`, absorbing, value 0). The value of a state is the largest expected
//! total (undiscounted) reward until the goal.
//!
//! The solve has three steps:
//! 1. **Almost-sure reachability.** The states from which some policy reaches
//!    the goal with probability 1, by the standard nested attractor fixpoint:
//!    start with `U` = every state; repeatedly keep only the states that can
//!    reach the goal while using actions whose outcomes all stay in `U` or
//!    reach the goal; stop when `U` no longer shrinks. Every other state gets
//!    the value `f64::NEG_INFINITY` and no policy.
//! 2. **Value iteration** on `U`, with Gauss–Seidel sweeps (alternating
//!    forward and backward), from zero, using only the actions whose outcomes
//!    stay in `U`, until the largest Bellman residual of a sweep is at most
//!    `tol`, or `max_sweeps` sweeps. It converges when every policy that does
//!    not reach the goal almost surely earns `−∞` (every cycle costs, as with
//!    a negative step reward); `converged` says whether it did.
//! 3. **A proper greedy policy.** Greedy actions are chosen along an
//!    attractor order (each state's action leads, with positive probability,
//!    to a state chosen before it), so the policy reaches the goal with
//!    probability 1 even where zero-reward cycles tie with progress.

/// One action available in a state.
#[derive(Clone, Debug, PartialEq)]
pub struct SspAction {
    /// The caller's label of the action (a primitive action index, say).
    pub action: usize,
    /// Expected reward of taking it.
    pub reward: f64,
    /// `(probability, next state)`, `None` for the goal. Probabilities sum to 1.
    pub outcomes: Vec<(f64, Option<usize>)>,
}

/// A stochastic shortest-path problem: per state, its available actions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ssp {
    pub actions: Vec<Vec<SspAction>>,
}

/// The solution of an [`Ssp`].
#[derive(Clone, Debug, PartialEq)]
pub struct SspSolution {
    /// Optimal value per state; `f64::NEG_INFINITY` where no policy reaches
    /// the goal with probability 1.
    pub value: Vec<f64>,
    /// Greedy action per state, as an index into `actions[s]`; `None` where
    /// the value is `−∞` (or the state has no action).
    pub policy: Vec<Option<usize>>,
    /// Gauss–Seidel sweeps run.
    pub sweeps: usize,
    /// Largest Bellman residual of the last sweep (0 with no sweep).
    pub residual: f64,
    /// Whether the residual reached the tolerance within the sweep cap.
    pub converged: bool,
}

impl Ssp {
    /// Number of states.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether there are no states.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

/// The states from which some policy reaches the goal with probability 1.
pub fn almost_sure(ssp: &Ssp) -> Vec<bool> {
    let n = ssp.len();
    let mut keep = vec![true; n];
    loop {
        // Reachable within `keep`, through actions that stay in `keep`.
        let safe = |a: &SspAction| a.outcomes.iter().all(|&(_, t)| t.is_none_or(|t| keep[t]));
        let mut reach = attractor(ssp, |s, k| keep[s] && safe(&ssp.actions[s][k]));
        for (s, r) in reach.iter_mut().enumerate() {
            *r &= keep[s];
        }
        if reach == keep {
            return keep;
        }
        keep = reach;
    }
}

/// Backward attractor of the goal using the actions `usable(s, a)`: a state
/// joins when one of its usable actions reaches the goal or a joined state
/// with positive probability. Returns membership.
fn attractor(ssp: &Ssp, usable: impl Fn(usize, usize) -> bool) -> Vec<bool> {
    attractor_order(ssp, usable).0
}

/// The attractor, with, for each joined state, the usable action through
/// which it joined (index into `actions[s]`), in join order.
fn attractor_order(
    ssp: &Ssp,
    usable: impl Fn(usize, usize) -> bool,
) -> (Vec<bool>, Vec<Option<usize>>) {
    let n = ssp.len();
    // Predecessors: for each target state, the (state, action) pairs that
    // reach it with positive probability.
    let mut preds: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n];
    let mut queue: Vec<usize> = Vec::new();
    let mut joined = vec![false; n];
    let mut via = vec![None; n];
    for (s, acts) in ssp.actions.iter().enumerate() {
        for (k, a) in acts.iter().enumerate() {
            if !usable(s, k) {
                continue;
            }
            let mut to_goal = false;
            for &(p, t) in &a.outcomes {
                if p <= 0.0 {
                    continue;
                }
                match t {
                    None => to_goal = true,
                    Some(t) => preds[t].push((s as u32, k as u32)),
                }
            }
            if to_goal && !joined[s] {
                joined[s] = true;
                via[s] = Some(k);
                queue.push(s);
            }
        }
    }
    let mut head = 0;
    while head < queue.len() {
        let t = queue[head];
        head += 1;
        for &(s, k) in &preds[t] {
            let s = s as usize;
            if !joined[s] {
                joined[s] = true;
                via[s] = Some(k as usize);
                queue.push(s);
            }
        }
    }
    (joined, via)
}

/// The Q-value of `a` under values `v` (−∞ when an outcome is −∞).
#[inline]
fn q_of(a: &SspAction, v: &[f64]) -> f64 {
    let mut q = a.reward;
    for &(p, t) in &a.outcomes {
        if let Some(t) = t {
            q += p * v[t];
        }
    }
    q
}

/// Solve `ssp`: values, a proper greedy policy, and how the iteration went.
pub fn solve_ssp(ssp: &Ssp, tol: f64, max_sweeps: usize) -> SspSolution {
    let n = ssp.len();
    let ok = almost_sure(ssp);
    let mut value: Vec<f64> = ok
        .iter()
        .map(|&k| if k { 0.0 } else { f64::NEG_INFINITY })
        .collect();
    // Only actions that stay inside the almost-sure set.
    let inside = |a: &SspAction| a.outcomes.iter().all(|&(_, t)| t.is_none_or(|t| ok[t]));
    let usable: Vec<Vec<usize>> = ssp
        .actions
        .iter()
        .enumerate()
        .map(|(s, acts)| {
            if !ok[s] {
                return Vec::new();
            }
            (0..acts.len()).filter(|&k| inside(&acts[k])).collect()
        })
        .collect();
    let live: Vec<usize> = (0..n).filter(|&s| ok[s]).collect();
    let mut sweeps = 0;
    let mut residual = 0.0f64;
    let mut converged = live.is_empty();
    while !converged && sweeps < max_sweeps {
        residual = 0.0;
        let forward = sweeps.is_multiple_of(2);
        for idx in 0..live.len() {
            let s = if forward {
                live[idx]
            } else {
                live[live.len() - 1 - idx]
            };
            let mut best = f64::NEG_INFINITY;
            for &k in &usable[s] {
                let q = q_of(&ssp.actions[s][k], &value);
                if q > best {
                    best = q;
                }
            }
            let d = (best - value[s]).abs();
            if d > residual || d.is_nan() {
                residual = d;
            }
            value[s] = best;
        }
        sweeps += 1;
        converged = residual <= tol;
    }
    // Greedy, proper policy: near-greedy actions along an attractor order,
    // widening the slack until every live state is covered (at infinite
    // slack this is the almost-sure attractor itself, which covers them).
    let q: Vec<Vec<f64>> = ssp
        .actions
        .iter()
        .map(|acts| acts.iter().map(|a| q_of(a, &value)).collect())
        .collect();
    let scale = value
        .iter()
        .filter(|v| v.is_finite())
        .fold(1.0f64, |m, v| m.max(v.abs()));
    // The plain greedy policy (first best action) when it is proper.
    let greedy: Vec<Option<usize>> = (0..n)
        .map(|s| {
            usable[s]
                .iter()
                .copied()
                .fold(None, |best: Option<usize>, k| match best {
                    Some(b) if q[s][b] >= q[s][k] => Some(b),
                    _ => Some(k),
                })
        })
        .collect();
    let (reached, _) = attractor_order(ssp, |s, k| greedy[s] == Some(k));
    if live.iter().all(|&s| reached[s]) {
        return SspSolution {
            value,
            policy: greedy,
            sweeps,
            residual,
            converged,
        };
    }
    let mut slack = (tol.max(0.0) * 10.0).max(scale * 1e-12);
    let policy = loop {
        let near =
            |s: usize, k: usize| ok[s] && inside(&ssp.actions[s][k]) && q[s][k] >= value[s] - slack;
        let (joined, via) = attractor_order(ssp, near);
        if live.iter().all(|&s| joined[s]) {
            // Every near-greedy action is within `slack` of the optimum;
            // `via` is one that also makes progress towards the goal.
            break (0..n)
                .map(|s| if ok[s] { via[s] } else { None })
                .collect::<Vec<_>>();
        }
        if !slack.is_finite() {
            break (0..n).map(|s| if ok[s] { via[s] } else { None }).collect();
        }
        slack = if slack > scale * 1e6 {
            f64::INFINITY
        } else {
            slack * 10.0
        };
    };
    SspSolution {
        value,
        policy,
        sweeps,
        residual,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn act(action: usize, reward: f64, outcomes: Vec<(f64, Option<usize>)>) -> SspAction {
        SspAction {
            action,
            reward,
            outcomes,
        }
    }

    #[test]
    fn chain_with_slip() {
        // 0 -> 1 -> goal, each step succeeds with 0.8 and stays otherwise.
        let ssp = Ssp {
            actions: vec![
                vec![act(0, -1.0, vec![(0.8, Some(1)), (0.2, Some(0))])],
                vec![act(0, -1.0, vec![(0.8, None), (0.2, Some(1))])],
            ],
        };
        let sol = solve_ssp(&ssp, 1e-12, 10_000);
        assert!(sol.converged);
        assert!((sol.value[1] + 1.25).abs() < 1e-10);
        assert!((sol.value[0] + 2.5).abs() < 1e-10);
        assert_eq!(sol.policy, vec![Some(0), Some(0)]);
    }

    #[test]
    fn trap_and_risky_states_are_minus_infinity() {
        // 0: safe action to goal (-5) or a gamble into the trap 2.
        // 1: only the gamble (half goal, half trap).
        // 2: a trap that loops forever.
        let ssp = Ssp {
            actions: vec![
                vec![
                    act(0, -1.0, vec![(0.5, None), (0.5, Some(2))]),
                    act(1, -5.0, vec![(1.0, None)]),
                ],
                vec![act(0, -1.0, vec![(0.5, None), (0.5, Some(2))])],
                vec![act(0, -1.0, vec![(1.0, Some(2))])],
            ],
        };
        assert_eq!(almost_sure(&ssp), vec![true, false, false]);
        let sol = solve_ssp(&ssp, 1e-12, 1000);
        assert_eq!(sol.value[0], -5.0);
        assert_eq!(sol.policy[0], Some(1));
        assert_eq!(sol.value[1], f64::NEG_INFINITY);
        assert_eq!(sol.value[2], f64::NEG_INFINITY);
        assert_eq!(sol.policy[1], None);
    }

    #[test]
    fn zero_reward_loop_does_not_trap_the_policy() {
        // A free self-loop ties with a free step to the goal.
        let ssp = Ssp {
            actions: vec![vec![
                act(7, 0.0, vec![(1.0, Some(0))]),
                act(8, 0.0, vec![(1.0, None)]),
            ]],
        };
        let sol = solve_ssp(&ssp, 1e-12, 100);
        assert_eq!(sol.value[0], 0.0);
        assert_eq!(sol.policy[0], Some(1));
    }

    #[test]
    fn positive_cycle_reports_non_convergence() {
        let ssp = Ssp {
            actions: vec![vec![
                act(0, 1.0, vec![(1.0, Some(0))]),
                act(1, 0.0, vec![(1.0, None)]),
            ]],
        };
        let sol = solve_ssp(&ssp, 1e-9, 50);
        assert!(!sol.converged);
        assert_eq!(sol.sweeps, 50);
    }
}
