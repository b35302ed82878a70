//! The one solver of every [`Ssp`] ([`solve`]: value iteration, as
//! `src/solve/ssp.rs` describes it) and its certified bounds of the values: a lower and an upper bound of
//! every state's value that provably enclose it, found in the manner of
//! optimistic value iteration (Hartmanns & Kaminski, CAV 2020).
//!
//! **The value certified** is the optimum over the proper policies (those
//! that reach the goal with probability 1), the value porl's spec defines;
//! `B` is the Bellman operator over the actions whose successors can still
//! reach the goal surely, `T_π` that of one policy.
//!
//! **Upper bound.** Any `u` with `B(u) ≤ u` bounds every proper policy's
//! value from above: `T_π(u) ≤ B(u) ≤ u`, so `V^π = lim T_π^k(u) ≤ u`. A
//! Gauss–Seidel sweep of `B` in which no value rises leaves such a `u` (at
//! each state, the sweep read values no smaller than the final ones, and `B`
//! is monotone). **Lower bound.** For the proper greedy policy `π`, any `l`
//! with `T_π(l) ≥ l` is at most `V^π`, hence at most the optimum; a sweep
//! of `T_π` in which no value falls leaves one.
//!
//! **The search.** After value iteration to the tolerance, `u = v + δ` and
//! `l = v − δ` (`δ` a quarter of the precision asked for, relative to
//! `max(1, |v|)`) are swept until a sweep verifies each, for at most a
//! quarter of the sweeps so far (at least 32). Where that fails, or the
//! bounds are wider than the precision, value iteration goes on to a
//! tolerance 100 times smaller and the search is repeated, keeping the
//! best bounds verified so far, until the residual reaches the floor of
//! floating point. Bounds that then still miss the precision are reported
//! as not certified.
//!
//! **End components of zero reward.** Where a set of states can be kept
//! forever by actions of reward 0 (FrozenLake's lake edge: a move north
//! along the top row stays on the top row), `B` has many fixpoints above the
//! value and the upper sweeps need not come down. Every such maximal end
//! component is collapsed into one state, whose actions are its members'
//! other actions (the value is the same at every member: moving inside is
//! free and sure), and the bounds are certified on that quotient, which
//! has none. Floating-point rounding of the sweeps themselves (about
//! 10^−16 relative per operation) is outside the proof.

use super::ssp::{
    almost_sure, positive_cycle_possible, proper_policy, ActionRef, SolveOptions, Ssp, SspBuilder,
    SspSolution, DIVERGENCE_WINDOW, GOAL,
};
use crate::context::Context;
use crate::decompose::scc::Graph;
use crate::progress::{sweeps_estimate, Progress};

/// Most rounds of value iteration and verification.
const ROUNDS: usize = 12;

/// `max(1, |v|)`, what relative-or-absolute precision is measured against.
fn scale(v: f64) -> f64 {
    v.abs().max(1.0)
}

/// Solve `ssp`: values, optionally a proper greedy policy, and how the
/// iteration went, telling the context's progress of every sweep in a
/// phase whose total is the estimate of [`sweeps_estimate`], revised after
/// every sweep. With a precision, also certified bounds of every value
/// ([`super::certify`]).
pub fn solve(ssp: &Ssp, opts: &SolveOptions, ctx: &Context) -> SspSolution {
    let progress = ctx.progress();
    let n = ssp.len();
    let ok = almost_sure(ssp);
    let doomed = ok.iter().filter(|&&k| !k).count();
    let mut value: Vec<f64> = ok
        .iter()
        .map(|&k| if k { 0.0 } else { f64::NEG_INFINITY })
        .collect();
    let live: Vec<u32> = (0..n as u32).filter(|&s| ok[s as usize]).collect();
    let mut it = Iteration {
        ssp,
        live: &live,
        watch: positive_cycle_possible(ssp),
        cap: opts.max_sweeps,
        sweeps: 0,
    };
    progress.phase("value iteration", opts.max_sweeps as u64);
    let run = it.until(&mut value, opts.tolerance, progress);
    let mut sol = SspSolution {
        lower: value.clone(),
        upper: value.clone(),
        certified: false,
        value,
        policy: Vec::new(),
        sweeps: it.sweeps,
        residual: run.residual,
        converged: run.converged,
        diverged: run.diverged,
        doomed,
    };
    if let (Some(eps), true) = (opts.precision, sol.converged && !sol.diverged) {
        certify(&mut sol, &mut it, &ok, eps, opts.tolerance, ctx);
        sol.sweeps = it.sweeps;
    }
    sol.policy = if opts.policy && !sol.diverged {
        proper_policy(ssp, &ok, &sol.value, opts.tolerance)
            .into_iter()
            .enumerate()
            .map(|(s, k)| k.and_then(|k| ssp.actions(s).nth(k as usize).map(|a| a.label)))
            .collect()
    } else {
        vec![None; n]
    };
    sol
}

/// How one run of value iteration ended.
pub(super) struct Run {
    pub residual: f64,
    pub converged: bool,
    pub diverged: bool,
}

/// Gauss–Seidel value iteration over the live states of one problem.
pub(super) struct Iteration<'a> {
    pub ssp: &'a Ssp,
    pub live: &'a [u32],
    /// Whether a positive cycle is possible (the divergence watch).
    watch: bool,
    /// The sweep cap over all runs.
    pub cap: usize,
    /// Sweeps over all runs.
    pub sweeps: usize,
}

impl Iteration<'_> {
    /// Sweep `value` until the largest residual of a sweep is at most
    /// `tolerance`, the sweep cap, or divergence.
    pub fn until(&mut self, value: &mut [f64], tolerance: f64, progress: &dyn Progress) -> Run {
        let (ssp, live) = (self.ssp, self.live);
        let mut residual = 0.0f64;
        let mut converged = live.is_empty();
        let mut diverged = false;
        // The residual and the largest value at the start of the window.
        let mut window = (f64::INFINITY, f64::NEG_INFINITY);
        // The largest residual so far and its sweep: from 0 the residual
        // first grows as values spread, then shrinks geometrically.
        let mut peak = (self.sweeps, f64::NAN);
        let mut run = 0usize;
        while !converged && self.sweeps < self.cap {
            residual = 0.0;
            let forward = self.sweeps.is_multiple_of(2);
            for idx in 0..live.len() {
                let s = if forward {
                    live[idx]
                } else {
                    live[live.len() - 1 - idx]
                } as usize;
                // An action with a successor outside `ok` is worth −∞
                // there, so the plain maximum already leaves it out.
                let best = ssp.best(s, value);
                let d = (best - value[s]).abs();
                if d > residual || d.is_nan() {
                    residual = d;
                }
                value[s] = best;
            }
            self.sweeps += 1;
            run += 1;
            converged = residual <= tolerance;
            if peak.1.is_nan() || residual > peak.1 {
                peak = (self.sweeps, residual);
            }
            let since = self.sweeps - peak.0;
            let left = sweeps_estimate(since + 1, peak.1, residual, tolerance, self.cap);
            progress.estimate((peak.0 + left - 1).min(self.cap) as u64);
            progress.advance(1);
            if self.watch && !converged && run.is_multiple_of(DIVERGENCE_WINDOW) {
                let top = live
                    .iter()
                    .map(|&s| value[s as usize])
                    .fold(f64::NEG_INFINITY, f64::max);
                // A contraction shrinks the residual; a positive cycle
                // keeps it (at least the cycle's gain per sweep) while the
                // values climb.
                let grew = top - window.1 >= 0.5 * residual * DIVERGENCE_WINDOW as f64;
                if residual >= (1.0 - 1e-6) * window.0 && grew || !top.is_finite() {
                    diverged = true;
                    break;
                }
                window = (residual, top);
            }
        }
        Run {
            residual,
            converged,
            diverged,
        }
    }
}

/// Certify `sol` (value iteration converged on `it`'s live states `ok`) to
/// `eps`, relative or absolute: fill its bounds and say whether they meet
/// the precision. More value iteration may refine `sol.value`.
pub(super) fn certify(
    sol: &mut SspSolution,
    it: &mut Iteration,
    ok: &[bool],
    eps: f64,
    tolerance: f64,
    ctx: &Context,
) {
    let ssp = it.ssp;
    // The component search holds about 64 bytes a state (candidate
    // actions, Tarjan's arrays, the classes) besides the successors; where
    // that does not fit, the bounds are searched without it (and may miss
    // the precision, which is then said).
    let fits = ctx.fits((ssp.len() as u128).saturating_mul(64));
    let components = if fits {
        zero_reward_components(ssp, ok)
    } else {
        None
    };
    if let Some(class) = components {
        let (q, members) = quotient(ssp, ok, &class);
        let opts = SolveOptions {
            tolerance,
            max_sweeps: it.cap.saturating_sub(it.sweeps).max(1),
            policy: false,
            precision: Some(eps),
        };
        let qs = solve(&q, &opts, &ctx.quiet());
        it.sweeps += qs.sweeps;
        for (c, ms) in members.iter().enumerate() {
            for &s in ms {
                sol.lower[s as usize] = qs.lower[c];
                sol.upper[s as usize] = qs.upper[c];
            }
        }
        sol.certified = qs.certified;
        return;
    }
    let n = ssp.len();
    let live = it.live;
    let mut lower: Vec<f64> = vec![f64::NEG_INFINITY; n];
    let mut upper: Vec<f64> = (0..n)
        .map(|s| {
            if ok[s] {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            }
        })
        .collect();
    let top = live
        .iter()
        .map(|&s| scale(sol.value[s as usize]))
        .fold(1.0, f64::max);
    let floor = 8.0 * f64::EPSILON * top;
    let mut tol = tolerance;
    for _ in 0..ROUNDS {
        let pos = proper_policy(ssp, ok, &sol.value, tol);
        let budget = (it.sweeps / 4)
            .max(32)
            .min(it.cap.saturating_sub(it.sweeps).max(1));
        let v = verify(ssp, live, &sol.value, &pos, (0.25 * eps, eps), budget);
        it.sweeps += v.sweeps;
        for &s in live {
            let s = s as usize;
            if v.lower_ok {
                lower[s] = lower[s].max(v.lower[s]);
            }
            if v.upper_ok {
                upper[s] = upper[s].min(v.upper[s]);
            }
        }
        let tight = live.iter().all(|&s| {
            let s = s as usize;
            upper[s] - lower[s] <= 2.0 * eps * scale(sol.value[s])
        });
        if tight {
            sol.certified = true;
            break;
        }
        if tol <= floor || it.sweeps >= it.cap {
            break;
        }
        tol = (tol / 100.0).max(floor);
        let run = it.until(&mut sol.value, tol, ctx.progress());
        if run.diverged {
            break;
        }
    }
    sol.lower = lower;
    sol.upper = upper;
}

/// What one verification found.
struct Verified {
    lower: Vec<f64>,
    upper: Vec<f64>,
    lower_ok: bool,
    upper_ok: bool,
    sweeps: usize,
}

/// Sweep `value ± rel × max(1, |value|)` until a sweep verifies each bound
/// (see the module docs), then on while they are wider than `2 eps` (a
/// verified bound stays one: a sweep from it only tightens it), for at most
/// `budget` sweeps.
fn verify(
    ssp: &Ssp,
    live: &[u32],
    value: &[f64],
    pos: &[Option<u32>],
    (rel, eps): (f64, f64),
    budget: usize,
) -> Verified {
    let mut upper = value.to_vec();
    let mut lower = value.to_vec();
    for &s in live {
        let s = s as usize;
        let d = rel * scale(value[s]);
        upper[s] += d;
        lower[s] -= d;
    }
    let (mut upper_ok, mut lower_ok) = (false, false);
    let mut sweeps = 0;
    while sweeps < budget {
        let forward = sweeps % 2 == 0;
        let (mut rose, mut fell) = (false, false);
        for idx in 0..live.len() {
            let s = if forward {
                live[idx]
            } else {
                live[live.len() - 1 - idx]
            } as usize;
            let b = ssp.best(s, &upper);
            rose |= b > upper[s];
            upper[s] = b;
            let q = match pos[s].and_then(|k| ssp.actions(s).nth(k as usize)) {
                Some(a) => a.q(&lower),
                None => f64::NEG_INFINITY,
            };
            fell |= q.partial_cmp(&lower[s]).is_none_or(|o| o.is_lt());
            lower[s] = q;
        }
        sweeps += 1;
        upper_ok |= !rose;
        lower_ok |= !fell;
        let tight = || {
            live.iter().all(|&s| {
                let s = s as usize;
                upper[s] - lower[s] <= 2.0 * eps * scale(value[s])
            })
        };
        if upper_ok && lower_ok && tight() {
            break;
        }
    }
    Verified {
        lower,
        upper,
        lower_ok,
        upper_ok,
        sweeps,
    }
}

/// Whether some policy can stay forever among states that can reach the
/// goal surely, at no reward: then the optimum over the policies that
/// reach the goal (which is certified) can be below what value iteration
/// from 0 finds, the value of never ending.
pub fn zero_reward_cycles(ssp: &Ssp) -> bool {
    zero_reward_components(ssp, &almost_sure(ssp)).is_some()
}

/// The zero-reward end components of `ssp` among the live states `ok`: a
/// class per state (one per maximal end component, every other state its
/// own), or `None` when there is none.
fn zero_reward_components(ssp: &Ssp, ok: &[bool]) -> Option<Vec<u32>> {
    let n = ssp.len();
    let inside =
        |a: &ActionRef| a.reward == 0.0 && a.next.iter().all(|&t| t != GOAL && ok[t as usize]);
    if !(0..n).any(|s| ok[s] && ssp.actions(s).any(|a| inside(&a))) {
        return None;
    }
    // The candidate actions (positions) of each state, pruned until every
    // one stays inside its state's strongly connected component.
    let mut acts: Vec<Vec<u32>> = (0..n)
        .map(|s| {
            if !ok[s] {
                return Vec::new();
            }
            ssp.actions(s)
                .enumerate()
                .filter(|(_, a)| inside(a))
                .map(|(k, _)| k as u32)
                .collect()
        })
        .collect();
    loop {
        let comp = components(ssp, &acts);
        let alive: Vec<bool> = acts.iter().map(|a| !a.is_empty()).collect();
        let mut changed = false;
        for s in 0..n {
            let before = acts[s].len();
            acts[s].retain(|&k| {
                let a = ssp.actions(s).nth(k as usize).expect("an action");
                a.next
                    .iter()
                    .all(|&t| comp[t as usize] == comp[s] && alive[t as usize])
            });
            changed |= acts[s].len() != before;
        }
        if !changed {
            let mut class = vec![u32::MAX; n];
            let mut by_comp: std::collections::HashMap<u32, u32> = Default::default();
            let mut next = 0u32;
            for s in 0..n {
                let key = if acts[s].is_empty() {
                    None
                } else {
                    Some(comp[s])
                };
                class[s] = match key.and_then(|c| by_comp.get(&c).copied()) {
                    Some(c) => c,
                    None => {
                        if let Some(c) = key {
                            by_comp.insert(c, next);
                        }
                        next += 1;
                        next - 1
                    }
                };
            }
            return (!by_comp.is_empty()).then_some(class);
        }
    }
}

/// The strongly connected components of the graph whose edges are the
/// successors of the actions `acts`, by the one SCC search of the crate
/// (`decompose::scc`, iterative Tarjan): a component id per state.
fn components(ssp: &Ssp, acts: &[Vec<u32>]) -> Vec<u32> {
    let n = ssp.len();
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for (s, ks) in acts.iter().enumerate().take(n) {
        for &k in ks {
            let a = ssp.actions(s).nth(k as usize).expect("an action");
            edges.extend(
                a.next
                    .iter()
                    .copied()
                    .filter(|&t| t != GOAL)
                    .map(|t| (s as u32, t)),
            );
        }
    }
    let mut comp = vec![0u32; n];
    for (c, members) in Graph::new(n, &edges).sccs().into_iter().enumerate() {
        for s in members {
            comp[s as usize] = c as u32;
        }
    }
    comp
}

/// The quotient of `ssp` by `class`: one state per class, with its members'
/// actions except those inside a zero-reward end component, successors
/// renamed to classes; and each class's members.
fn quotient(ssp: &Ssp, ok: &[bool], class: &[u32]) -> (Ssp, Vec<Vec<u32>>) {
    let classes = class.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); classes];
    for (s, &c) in class.iter().enumerate() {
        members[c as usize].push(s as u32);
    }
    let mut b = SspBuilder::new();
    for ms in &members {
        b.state();
        let collapsed = ms.len() > 1 || self_loop_class(ssp, ok, ms);
        for &s in ms {
            let s = s as usize;
            if !ok[s] {
                continue;
            }
            let c = class[s];
            for (k, a) in ssp.actions(s).enumerate() {
                let internal = collapsed
                    && a.reward == 0.0
                    && a.next.iter().all(|&t| t != GOAL && class[t as usize] == c);
                if internal {
                    continue;
                }
                let outs = a
                    .probs
                    .iter()
                    .zip(a.next)
                    .map(|(&p, &t)| (p, if t == GOAL { GOAL } else { class[t as usize] }));
                b.action(k, a.reward, outs);
            }
        }
    }
    (b.finish(), members)
}

/// Whether a one-state class is an end component: a live state with an
/// action of reward 0 that surely stays.
fn self_loop_class(ssp: &Ssp, ok: &[bool], ms: &[u32]) -> bool {
    let s = ms[0] as usize;
    ok[s]
        && ssp
            .actions(s)
            .any(|a| a.reward == 0.0 && a.next.iter().all(|&t| t as usize == s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(label, reward, [(p, next or None)])`.
    type Act = (usize, f64, Vec<(f64, Option<u32>)>);

    /// A problem from its actions, state by state.
    fn ssp(states: Vec<Vec<Act>>) -> Ssp {
        let mut b = SspBuilder::new();
        for acts in states {
            b.state();
            for (label, reward, outs) in acts {
                b.action(
                    label,
                    reward,
                    outs.into_iter().map(|(p, t)| (p, t.unwrap_or(GOAL))),
                );
            }
        }
        b.finish()
    }

    fn exact(tol: f64, max_sweeps: usize) -> SolveOptions {
        SolveOptions {
            tolerance: tol,
            max_sweeps,
            policy: true,
            precision: None,
        }
    }

    #[test]
    fn chain_with_slip() {
        // 0 -> 1 -> goal, each step succeeds with 0.8 and stays otherwise.
        let p = ssp(vec![
            vec![(0, -1.0, vec![(0.8, Some(1)), (0.2, Some(0))])],
            vec![(0, -1.0, vec![(0.8, None), (0.2, Some(1))])],
        ]);
        let sol = solve(&p, &exact(1e-12, 10_000), &Context::default());
        assert!(sol.converged && !sol.diverged);
        assert!((sol.value[1] + 1.25).abs() < 1e-10);
        assert!((sol.value[0] + 2.5).abs() < 1e-10);
        assert_eq!(sol.policy, vec![Some(0), Some(0)]);
        // Both states share one pattern: reward -1, probabilities (0.8, 0.2).
        assert_eq!(p.patterns(), 1);
    }

    #[test]
    fn trap_and_risky_states_are_minus_infinity() {
        // 0: a gamble into the trap 2, or a safe action to the goal (-5).
        // 1: only the gamble. 2: a trap that loops forever.
        let p = ssp(vec![
            vec![
                (0, -1.0, vec![(0.5, None), (0.5, Some(2))]),
                (1, -5.0, vec![(1.0, None)]),
            ],
            vec![(0, -1.0, vec![(0.5, None), (0.5, Some(2))])],
            vec![(0, -1.0, vec![(1.0, Some(2))])],
        ]);
        assert_eq!(almost_sure(&p), vec![true, false, false]);
        let sol = solve(&p, &exact(1e-12, 1000), &Context::default());
        assert_eq!(sol.value[0], -5.0);
        assert_eq!(sol.policy[0], Some(1));
        assert_eq!(sol.value[1], f64::NEG_INFINITY);
        assert_eq!(sol.value[2], f64::NEG_INFINITY);
        assert_eq!(sol.policy[1], None);
        assert_eq!(sol.doomed, 2);
    }

    #[test]
    fn zero_reward_loop_does_not_trap_the_policy() {
        // A free self-loop ties with a free step to the goal.
        let p = ssp(vec![vec![
            (7, 0.0, vec![(1.0, Some(0))]),
            (8, 0.0, vec![(1.0, None)]),
        ]]);
        let sol = solve(&p, &exact(1e-12, 100), &Context::default());
        assert_eq!(sol.value[0], 0.0);
        assert_eq!(sol.policy[0], Some(8));
    }

    #[test]
    fn positive_cycle_is_detected_as_divergence() {
        // A reward of 1 for staying, or a free step to the goal: the value
        // is +∞, and the solve says so long before the sweep cap.
        let p = ssp(vec![
            vec![(0, 1.0, vec![(1.0, Some(1))]), (1, 0.0, vec![(1.0, None)])],
            vec![(0, 1.0, vec![(1.0, Some(0))]), (1, 0.0, vec![(1.0, None)])],
        ]);
        let sol = solve(&p, &exact(1e-9, 1_000_000), &Context::default());
        assert!(sol.diverged && !sol.converged);
        assert!(sol.sweeps <= 4 * DIVERGENCE_WINDOW, "{} sweeps", sol.sweeps);
    }

    #[test]
    fn a_positive_reward_into_the_goal_still_converges() {
        // +10 on success (which ends), -1 on a slip back.
        let p = ssp(vec![vec![(
            0,
            0.9 * 10.0 - 0.1,
            vec![(0.9, None), (0.1, Some(0))],
        )]]);
        let sol = solve(&p, &exact(1e-12, 100_000), &Context::default());
        assert!(sol.converged && !sol.diverged);
        // v = 8.9 + 0.1 v.
        assert!((sol.value[0] - 8.9 / 0.9).abs() < 1e-9);
    }

    #[test]
    fn no_sweep_is_not_converged() {
        let p = ssp(vec![vec![(0, -1.0, vec![(1.0, None)])]]);
        let sol = solve(&p, &exact(1e-9, 0), &Context::default());
        assert!(!sol.converged);
        assert_eq!(sol.sweeps, 0);
    }

    #[test]
    fn appended_parts_equal_one_build() {
        let states = || {
            vec![
                vec![(0, -1.0, vec![(0.8, Some(1)), (0.2, Some(0))])],
                vec![(0, -1.0, vec![(0.8, Some(2)), (0.2, Some(1))])],
                vec![(0, -1.0, vec![(0.8, None), (0.2, Some(2))])],
            ]
        };
        let whole = ssp(states());
        let mut parts = SspBuilder::new();
        for (k, acts) in states().into_iter().enumerate() {
            let mut b = SspBuilder::new();
            b.state();
            for (label, reward, outs) in acts {
                b.action(
                    label,
                    reward,
                    outs.into_iter().map(|(p, t)| (p, t.unwrap_or(GOAL))),
                );
            }
            assert_eq!(parts.len(), k);
            parts.append(b);
        }
        let joined = parts.finish();
        assert_eq!(joined, whole);
    }

    fn certified(ssp: &Ssp) -> SspSolution {
        solve(ssp, &SolveOptions::default(), &Context::default())
    }

    #[test]
    fn a_slipping_chain_is_enclosed() {
        // 0 -> 1 -> goal, each step succeeds with 0.8 and stays otherwise:
        // -2.5 and -1.25.
        let mut b = SspBuilder::new();
        b.state();
        b.action(0, -1.0, [(0.8, 1), (0.2, 0)]);
        b.state();
        b.action(0, -1.0, [(0.8, GOAL), (0.2, 1)]);
        let sol = certified(&b.finish());
        assert!(sol.certified);
        for (s, v) in [(0, -2.5), (1, -1.25)] {
            assert!(sol.lower[s] <= v && v <= sol.upper[s], "{s}: {sol:?}");
            assert!(sol.upper[s] - sol.lower[s] <= 2e-9 * 2.5);
        }
    }

    #[test]
    fn a_zero_reward_loop_is_collapsed() {
        // 0 and 1 swap for free; from 1 a gamble reaches the goal with 1
        // half the time and returns to 0 otherwise; from 0 a sure 0.25.
        // The value is 1 at both (keep gambling).
        let mut b = SspBuilder::new();
        b.state();
        b.action(0, 0.0, [(1.0, 1)]);
        b.action(1, 0.25, [(1.0, GOAL)]);
        b.state();
        b.action(0, 0.0, [(1.0, 0)]);
        b.action(1, 0.5, [(0.5, GOAL), (0.5, 0)]);
        let sol = certified(&b.finish());
        assert!(sol.certified, "{sol:?}");
        for s in 0..2 {
            assert!(sol.lower[s] <= 1.0 && 1.0 <= sol.upper[s], "{sol:?}");
            assert!(sol.upper[s] - sol.lower[s] <= 2e-9);
        }
    }
}
