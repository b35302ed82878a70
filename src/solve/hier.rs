//! The hierarchical value of the decomposition spec §9, and the policy that
//! executes it.
//!
//! The subtasks' region MDPs come from [`crate::subtasks`], which
//! states what each subtask may do (spec §9).
//!
//! Each subtask is solved by [`solve`]; a value it cannot reach with
//! probability 1 has value `−∞` there.
//!
//! **Root.** `Q(m) = Σ_o p_o (r_o + [not terminal] V(s'_o))` for the outcomes
//! of the exit action of `m` from the full state `(v_1 … v_n)`, with
//! `V(s) = max over m available at abstract(s) of [Σ_i V_{i,v_i}(s^i) + Q(m)]`,
//! `m` unavailable where a subtask value is `−∞`. The states `s'_o` that
//! matter are the outcomes of the exit actions (the decision points), so the
//! root is itself a small SSP over them, solved with [`solve`] (value
//! iteration after the almost-sure reachability test), and `Q(m)` follows.

use std::collections::HashMap;
use std::time::Instant;

use rayon::prelude::*;

use super::policy::{HierarchicalPolicy, SubtaskPolicy};
use super::solver::solve;
use super::ssp::{SolveOptions, SspBuilder, GOAL};
use crate::context::Context;
use crate::decompose::Hierarchy;
use crate::error::Error;
use crate::model::{Compiled, State, Value};
use crate::subtasks::RegionModels;

/// The hierarchical solution and how it was found.
pub struct HierarchicalSolution {
    pub policy: HierarchicalPolicy,
    /// Sweeps of all subtask solves together, and of the root.
    pub subtask_sweeps: usize,
    pub root_sweeps: usize,
    /// The largest final residual of any solve.
    pub residual: f64,
    /// Whether every solve converged.
    pub converged: bool,
    /// Decision points of the root (distinct non-terminal exit outcomes).
    pub decision_points: usize,
    /// (value, action) slots over all region MDPs: allowed, barred by the
    /// spec's tests, barred because their dynamics depend on the context.
    pub allowed_slots: usize,
    pub barred_slots: usize,
    pub varying_slots: usize,
    /// Seconds reading the model for the allowed actions, then solving.
    pub analyse_secs: f64,
    pub solve_secs: f64,
    /// With a precision: the policy's values replaced by certified lower
    /// and upper bounds (subtask bounds, and the root solved on each), so
    /// `mean_value` of each bounds the hierarchical value (spec §9).
    pub bounds: Option<Box<(HierarchicalPolicy, HierarchicalPolicy)>>,
    /// Whether every solve's bounds met the precision.
    pub certified: bool,
}

impl HierarchicalSolution {
    /// Certified bounds of the hierarchical value at a start distribution.
    pub fn mean_bounds(
        &self,
        cm: &Compiled,
        h: &Hierarchy,
        start: &[(State, f64)],
    ) -> Option<(f64, f64)> {
        self.bounds
            .as_ref()
            .map(|b| (b.0.mean_value(cm, h, start), b.1.mean_value(cm, h, start)))
    }
}

/// Solve the hierarchy `h` of `cm`: every needed subtask, then the root,
/// telling the context's progress of the root's value iteration (the region
/// models from the rules and the subtasks' solves are small and
/// unreported).
pub fn solve_hierarchical(
    cm: &Compiled,
    h: &Hierarchy,
    opts: &SolveOptions,
    ctx: &Context,
) -> Result<HierarchicalSolution, Error> {
    let t0 = Instant::now();
    let rm = RegionModels::from_rules(cm, h, ctx)?;
    let analyse_secs = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let opts = SolveOptions {
        policy: true,
        ..*opts
    };
    let subtasks = solve_subtasks(cm, h, &rm, &opts, ctx);
    let mut policy = HierarchicalPolicy::new(h, subtasks.policies, Vec::new());
    let root = Root::new(cm, h);
    let sol = solve(&root.ssp(cm, h, &policy).finish(), &opts, ctx);
    if sol.diverged {
        return Err(Error::Diverged {
            what: "the root of the hierarchy".to_string(),
            sweeps: sol.sweeps,
        });
    }
    policy.root_q = root.q(&sol.value);
    let mut certified = subtasks.certified && sol.certified;
    let bounds = if opts.precision.is_some() {
        let quiet = ctx.quiet();
        let mut side = |bounds: &[Vec<f64>], lower: bool| {
            let mut p = policy.clone();
            for (st, b) in p.subtasks.iter_mut().zip(bounds) {
                st.value.clone_from(b);
            }
            let r = solve(&root.ssp(cm, h, &p).finish(), &opts, &quiet);
            certified &= r.certified && !r.diverged;
            p.root_q = root.q(if lower { &r.lower } else { &r.upper });
            p
        };
        let lo = side(&subtasks.lower, true);
        let hi = side(&subtasks.upper, false);
        Some(Box::new((lo, hi)))
    } else {
        None
    };
    let (allowed_slots, barred_slots, varying_slots) = rm.counts();
    Ok(HierarchicalSolution {
        policy,
        subtask_sweeps: subtasks.sweeps,
        root_sweeps: sol.sweeps,
        residual: subtasks.residual.max(sol.residual),
        converged: subtasks.converged && sol.converged,
        decision_points: root.order.len(),
        allowed_slots,
        barred_slots,
        varying_slots,
        analyse_secs,
        solve_secs: t1.elapsed().as_secs_f64(),
        bounds,
        certified,
    })
}

/// Every needed subtask solved, and how their solves went together.
struct Subtasks {
    policies: Vec<SubtaskPolicy>,
    /// Each subtask's certified bounds (its values without a precision).
    lower: Vec<Vec<f64>>,
    upper: Vec<Vec<f64>>,
    sweeps: usize,
    residual: f64,
    converged: bool,
    certified: bool,
}

/// One subtask solved: its policy, bounds, and how the solve went.
struct Solved {
    policy: SubtaskPolicy,
    lower: Vec<f64>,
    upper: Vec<f64>,
    sweeps: usize,
    residual: f64,
    converged: bool,
    certified: bool,
}

/// Solve every subtask of `rm` on its region MDP, in parallel.
fn solve_subtasks(
    cm: &Compiled,
    h: &Hierarchy,
    rm: &RegionModels,
    opts: &SolveOptions,
    ctx: &Context,
) -> Subtasks {
    let solved: Vec<Solved> = rm
        .keys
        .par_iter()
        .enumerate()
        .map(|(t, &key)| solve_subtask(cm, h, rm, (t, key), opts, ctx))
        .collect();
    let mut out = Subtasks {
        policies: Vec::with_capacity(solved.len()),
        lower: Vec::with_capacity(solved.len()),
        upper: Vec::with_capacity(solved.len()),
        sweeps: 0,
        residual: 0.0,
        converged: true,
        certified: true,
    };
    for t in solved {
        out.sweeps += t.sweeps;
        out.residual = out.residual.max(t.residual);
        out.converged &= t.converged;
        out.certified &= t.certified;
        out.policies.push(t.policy);
        out.lower.push(t.lower);
        out.upper.push(t.upper);
    }
    out
}

/// Subtask `t = (a, i, target)` of `rm`: the SSP of its region, solved.
fn solve_subtask(
    cm: &Compiled,
    h: &Hierarchy,
    rm: &RegionModels,
    (t, (a, i, target)): (usize, (usize, usize, Value)),
    opts: &SolveOptions,
    ctx: &Context,
) -> Solved {
    let region = h.abstract_states[a].regions[i];
    let values = h.projections[i].regions[region].values.clone();
    let index = |v: Value| values.binary_search(&v).ok();
    let mut b = SspBuilder::new();
    for &u in &values {
        b.state();
        if u == target {
            continue;
        }
        for act in 0..cm.num_actions() {
            if let Some((reward, dist)) = rm.allowed(t, u, act) {
                let outs = dist.iter().map(|&(w, p)| {
                    let to = if w == target {
                        GOAL
                    } else {
                        index(w).map_or(GOAL, |k| k as u32)
                    };
                    (p, to)
                });
                b.action(act, reward, outs);
            }
        }
    }
    let sol = solve(&b.finish(), opts, &ctx.quiet());
    let mut value = sol.value;
    let mut policy = sol.policy;
    let (mut lower, mut upper) = (sol.lower, sol.upper);
    if let Some(k) = index(target) {
        value[k] = 0.0;
        lower[k] = 0.0;
        upper[k] = 0.0;
        policy[k] = None;
    }
    let st = SubtaskPolicy {
        abstract_state: a,
        var: i,
        region,
        target,
        values,
        value,
        policy,
    };
    Solved {
        policy: st,
        lower,
        upper,
        sweeps: sol.sweeps,
        residual: sol.residual,
        converged: sol.converged && !sol.diverged,
        certified: sol.certified,
    }
}

/// The exit action of one multi-tasking action, from its joint state: its
/// expected reward and its outcomes (a decision point, or [`GOAL`]).
struct RootExit {
    reward: f64,
    outcomes: Vec<(f64, u32)>,
}

/// The root's decision points (the non-terminal outcomes of the exit
/// actions) and each multi-tasking action's exit, by abstract state.
struct Root {
    order: Vec<State>,
    exits: Vec<Vec<Option<RootExit>>>,
}

impl Root {
    /// The outcomes of every exit action from its full state.
    fn new(cm: &Compiled, h: &Hierarchy) -> Root {
        let mut points: HashMap<State, u32> = HashMap::new();
        let mut order: Vec<State> = Vec::new();
        let mut exits = Vec::with_capacity(h.abstract_states.len());
        for st in &h.abstract_states {
            let mut row = Vec::with_capacity(st.actions.len());
            for m in &st.actions {
                let s = cm.space.encode(&m.targets);
                if !cm.is_valid(s) || cm.is_terminal(s) {
                    row.push(None);
                    continue;
                }
                let mut reward = 0.0;
                let mut outcomes = Vec::new();
                for o in cm.outcomes(s, m.action) {
                    reward += o.p * o.reward;
                    let t = match (o.terminal, o.next) {
                        (false, Some(t)) => *points.entry(t).or_insert_with(|| {
                            order.push(t);
                            order.len() as u32 - 1
                        }),
                        _ => GOAL,
                    };
                    outcomes.push((o.p, t));
                }
                row.push(Some(RootExit { reward, outcomes }));
            }
            exits.push(row);
        }
        Root { order, exits }
    }

    /// The root SSP over the decision points: an action is a multi-tasking
    /// action available there, costing its subtasks' values and its exit.
    fn ssp(&self, cm: &Compiled, h: &Hierarchy, policy: &HierarchicalPolicy) -> SspBuilder {
        let mut root = SspBuilder::new();
        for &d in &self.order {
            root.state();
            let Some(a) = h.abstract_of(cm, d) else {
                continue;
            };
            for (m, e) in self.exits[a].iter().enumerate() {
                let Some(e) = e else { continue };
                let cost = policy.subtask_value(cm, h, a, m, d);
                if cost == f64::NEG_INFINITY {
                    continue;
                }
                root.action(m, cost + e.reward, e.outcomes.iter().copied());
            }
        }
        root
    }

    /// `Q(m)` of every multi-tasking action, from the root's values.
    fn q(&self, value: &[f64]) -> Vec<Vec<f64>> {
        let after = |e: &RootExit| {
            e.outcomes
                .iter()
                .map(|&(p, t)| {
                    if t == GOAL {
                        0.0
                    } else {
                        p * value[t as usize]
                    }
                })
                .sum::<f64>()
        };
        self.exits
            .iter()
            .map(|row| {
                row.iter()
                    .map(|e| {
                        e.as_ref()
                            .map_or(f64::NEG_INFINITY, |e| e.reward + after(e))
                    })
                    .collect()
            })
            .collect()
    }
}
