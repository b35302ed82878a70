//! The hierarchical value of the decomposition spec §9, and the policy that
//! executes it.
//!
//! **Subtasks.** A subtask is `(A, i, v)`: at abstract state `A`, drive
//! variable `i` to `v` inside its region `r_i` of `A`. Its MDP has the values
//! of `r_i` as states and, at `u`, the *allowed* actions: those whose outcomes,
//! in every context (every valid, non-terminal state with `s^i = u` and every
//! other variable in its region of `A`),
//! - change no other variable,
//! - never terminate (nor leave the state space),
//! - never take `s^i` out of `r_i`,
//!
//! and, so that the region MDP is well defined, whose projected next-value
//! distribution and expected reward are the same (to 1e-12) in all those
//! contexts. An action that passes the first three tests but whose projected
//! dynamics depend on the context is not allowed: the region MDP could not
//! say what it does. `porl solve` prints how many
//! (value, action) pairs this bars; on the bundled domains, none (the test
//! `no_allowed_action_varies_with_context` checks it).
//! **Contexts.** The contexts of subtask `(A, i, v)` are the valid,
//! non-terminal states with every other variable in its region of `A`,
//! *except* those in which putting `s^i = v` ends the episode (breakfast,
//! after eating: the bowl's subtask to the sink is not judged with the milk
//! already in the fridge). The subtask never runs in such a context: a
//! multi-tasking action is unavailable at `s` when, running its subtasks in
//! order from `s`, some subtask would finish on a terminal state (see
//! [`HierarchicalPolicy::subtask_value`]). Without this exception the
//! fixture subtasks of breakfast could never reach their targets (the last
//! step into the sink ends the episode in one context), even with
//! deterministic moves. With it, deterministic breakfast's hierarchical value
//! equals its flat optimum. The allowed actions depend on `A` and the target,
//! so a subtask belongs to an abstract state; the spec's table counts
//! `(region, target)` pairs, which can serve several abstract states.
//!
//! **Goal steps are tolerated, where that is safe.** An outcome that ends
//! the episode by entering the state of a *tolerated* goal
//! ([`crate::decompose::tolerated_goals`]: no step pays a positive reward,
//! and the goal's reward is the largest an episode can end with) does not
//! bar its action: the region MDP sees the move it makes (the projected
//! next value), without the goal's reward. A step that may enter any other
//! goal state (a hole beside a goal worth more) bars its action. The
//! spec's rule bars every terminating action, and on stochastic breakfast
//! that leaves no hierarchy at all: after eating, every move of the bowl
//! next to the sink may slip into it, which ends the episode when the milk
//! is in the fridge; such a cell has no allowed action, every move from a
//! neighbouring cell may slip into it, and so on, so no after-eating subtask
//! reaches its target with probability 1 and the value is `−∞`. With the
//! tolerance, the additive value `Σ V_i + Q(m)` ignores the chance that a
//! subtask finishes the task early (which only shortens the episode and
//! earns the goal sooner), so for breakfast it is a lower estimate of what
//! the policy earns; `docs/results.md` reports both. On domains whose goal
//! steps are the exit actions themselves (the rooms and mazes) nothing
//! changes.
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
use smallvec::SmallVec;

use super::policy::{HierarchicalPolicy, SubtaskPolicy};
use super::ssp::{solve, solve_with_progress, SolveOptions, SspBuilder, GOAL};
use crate::decompose::{Hierarchy, Rules, Slot, SubtaskRules};
use crate::error::Error;
use crate::model::{Compiled, Delta, State, Value};
use crate::numeric::CHUNK;
use crate::progress::{Progress, Quiet};

/// The region MDPs of every needed subtask `(A, i, target)`: which actions
/// are allowed at each value of the region, and what they do.
pub struct RegionModels {
    actions: usize,
    /// The subtasks, sorted.
    pub keys: Vec<(usize, usize, Value)>,
    /// `base[t]`: first slot of subtask `t`.
    base: Vec<usize>,
    /// `pos[i][v]`: position of value `v` in its region.
    pos: Vec<Vec<usize>>,
    slots: Vec<Slot>,
}

impl RegionModels {
    /// The allowed action `act` at value `v` of subtask `t` (an index into
    /// `keys`): its expected reward and projected next-value distribution.
    pub fn allowed(&self, t: usize, v: Value, act: usize) -> Option<(f64, &[(Value, f64)])> {
        let k = self.base[t] + self.pos[self.keys[t].1][v as usize] * self.actions + act;
        match &self.slots[k] {
            Slot::Allowed { reward, dist } => Some((*reward, dist.as_slice())),
            _ => None,
        }
    }

    /// The subtasks that some multi-tasking action of `h` uses, where each
    /// one's slots start, and how many slots there are (not yet allocated).
    fn layout(h: &Hierarchy, actions: usize) -> (RegionModels, usize) {
        let mut needed: Vec<(usize, usize, Value)> = Vec::new();
        for (a, st) in h.abstract_states.iter().enumerate() {
            for m in &st.actions {
                for (i, &t) in m.targets.iter().enumerate() {
                    needed.push((a, i, t));
                }
            }
        }
        needed.sort_unstable();
        needed.dedup();
        let keys = needed;
        let mut pos = Vec::with_capacity(h.projections.len());
        for p in &h.projections {
            let mut v = vec![usize::MAX; p.region_of.len()];
            for r in &p.regions {
                for (k, &x) in r.values.iter().enumerate() {
                    v[x as usize] = k;
                }
            }
            pos.push(v);
        }
        let mut base = Vec::with_capacity(keys.len());
        let mut total = 0usize;
        for &(a, i, _) in &keys {
            base.push(total);
            let r = h.abstract_states[a].regions[i];
            total += h.projections[i].regions[r].values.len() * actions;
        }
        let rm = RegionModels {
            actions,
            keys,
            base,
            pos,
            slots: Vec::new(),
        };
        (rm, total)
    }

    /// The region models from the rules (see [`SubtaskRules`]): per
    /// subtask, value and action, a few questions to the rules' decision
    /// diagrams over all its contexts at once, and no pass over the joint
    /// space.
    pub fn from_rules(cm: &Compiled, h: &Hierarchy) -> Result<RegionModels, Error> {
        let actions = cm.num_actions();
        let (mut rm, total) = RegionModels::layout(h, actions);
        Error::check_memory(
            cm,
            "the subtasks' region models",
            total as u128 * std::mem::size_of::<Slot>() as u128,
        )?;
        rm.slots = vec![Slot::Unseen; total];
        let rules = Rules::new(cm);
        let judge = SubtaskRules::new(&rules);
        for (t, &(a, i, target)) in rm.keys.iter().enumerate() {
            let region = h.abstract_states[a].regions[i];
            for (k, &u) in h.projections[i].regions[region].values.iter().enumerate() {
                let c = judge.contexts(h, (a, i, target), u);
                for act in 0..actions {
                    rm.slots[rm.base[t] + k * actions + act] =
                        judge.judge(h, &c, i, u, region, act);
                }
            }
        }
        Ok(rm)
    }

    /// The reference: read every valid, non-terminal (state, action) once,
    /// in parallel, for the subtasks that some multi-tasking action of `h`
    /// uses. [`RegionModels::from_rules`] computes the same without the
    /// pass; the tests compare the two.
    pub fn analyse(cm: &Compiled, h: &Hierarchy, limit: u64) -> Result<RegionModels, Error> {
        cm.check_limit(limit)?;
        let n = cm.num_vars();
        let actions = cm.num_actions();
        let (
            RegionModels {
                keys, base, pos, ..
            },
            total,
        ) = RegionModels::layout(h, actions);
        let mut subs_of: Vec<Vec<usize>> = vec![Vec::new(); h.abstract_states.len()];
        for (t, &(a, _, _)) in keys.iter().enumerate() {
            subs_of[a].push(t);
        }
        let threads = rayon::current_num_threads();
        Error::check_memory(
            cm,
            "the subtasks' region models",
            (2 * threads as u128 + 1) * total as u128 * std::mem::size_of::<Slot>() as u128,
        )?;
        let empty = vec![Slot::Unseen; total];
        let tolerated = crate::decompose::tolerated_goals(cm);
        let size = cm.space.len() as u64;
        let chunks: Vec<(u64, u64)> = (0..size)
            .step_by(CHUNK as usize)
            .map(|lo| (lo, (lo + CHUNK).min(size)))
            .collect();
        // A few groups of chunks per thread, each folded into one table.
        let group = chunks.len().div_ceil(2 * threads).max(1);
        let slots = chunks
            .par_chunks(group)
            .map(|g| {
                let mut slots = empty.clone();
                for &(lo, hi) in g {
                    let mut values = vec![0 as Value; n];
                    let mut regions = vec![0usize; n];
                    let mut deltas: Vec<Delta> = Vec::with_capacity(8);
                    let mut live: Vec<usize> = Vec::new();
                    let mut here: Vec<Option<Slot>> = vec![None; n];
                    for s in lo..hi {
                        if !cm.is_valid(s) || cm.is_terminal(s) {
                            continue;
                        }
                        let Some(a) = h.abstract_of(cm, s) else {
                            continue;
                        };
                        cm.space.decode(s, &mut values);
                        regions.copy_from_slice(&h.abstract_states[a].regions);
                        // The subtasks this state is a context of: those
                        // whose target, put in place, does not end the
                        // episode.
                        live.clear();
                        for &t in &subs_of[a] {
                            let (_, i, v) = keys[t];
                            let set = cm.space.set(s, i, v);
                            if v == values[i] || !(cm.is_valid(set) && cm.is_terminal(set)) {
                                live.push(t);
                            }
                        }
                        if live.is_empty() {
                            continue;
                        }
                        for act in 0..actions {
                            cm.deltas_into(s, &values, act, &mut deltas);
                            here.iter_mut().for_each(|x| *x = None);
                            for &t in &live {
                                let i = keys[t].1;
                                let k = base[t] + pos[i][values[i] as usize] * actions + act;
                                if slots[k] == Slot::Barred {
                                    continue;
                                }
                                let slot = here[i].get_or_insert_with(|| {
                                    judge(
                                        cm,
                                        s,
                                        &deltas,
                                        &values,
                                        i,
                                        regions[i],
                                        &h.projections[i].region_of,
                                        &tolerated,
                                    )
                                });
                                let old = std::mem::replace(&mut slots[k], Slot::Unseen);
                                slots[k] = old.merge(slot.clone());
                            }
                        }
                    }
                }
                slots
            })
            .reduce(
                || empty.clone(),
                |a, b| a.into_iter().zip(b).map(|(x, y)| x.merge(y)).collect(),
            );
        Ok(RegionModels {
            actions,
            keys,
            base,
            pos,
            slots,
        })
    }

    /// Every slot: per subtask (in `keys` order), per value of its region
    /// (ascending), per action.
    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    /// Counts of (value, action) slots over all region MDPs: allowed,
    /// barred by the spec's three tests, and barred only because their
    /// projected dynamics depend on the context.
    pub fn counts(&self) -> (usize, usize, usize) {
        let count = |f: fn(&Slot) -> bool| self.slots.iter().filter(|s| f(s)).count();
        (
            count(|s| matches!(s, Slot::Allowed { .. })),
            count(|s| *s == Slot::Barred),
            count(|s| *s == Slot::Varies),
        )
    }
}

/// What the outcomes `deltas` of one (state, action) say about variable `i`
/// in region `region`: barred, or allowed with this reward and projection.
#[allow(clippy::too_many_arguments)]
fn judge(
    cm: &Compiled,
    s: State,
    deltas: &[Delta],
    values: &[Value],
    i: usize,
    region: usize,
    region_of: &[Option<usize>],
    tolerated: &[bool],
) -> Slot {
    let mut reward = 0.0;
    let mut dist: SmallVec<[(Value, f64); 4]> = SmallVec::new();
    for d in deltas {
        let mut w = values[i];
        for &(j, x) in &d.changes {
            if j != i {
                return Slot::Barred;
            }
            w = x;
        }
        if d.left || region_of[w as usize] != Some(region) {
            return Slot::Barred;
        }
        // A step that reaches a goal state is tolerated (see the module
        // docs): the region MDP sees the move it makes, without the goal's
        // reward. Any other termination bars the action.
        let mut r = d.reward;
        if d.terminal {
            match cm.goal_of(cm.apply(s, values, &d.changes)) {
                Some(g) if tolerated[g] => r -= cm.model.goals[g].reward,
                _ => return Slot::Barred,
            }
        }
        reward += d.p * r;
        match dist.iter_mut().find(|e| e.0 == w) {
            Some(e) => e.1 += d.p,
            None => dist.push((w, d.p)),
        }
    }
    dist.sort_unstable_by_key(|e| e.0);
    Slot::Allowed { reward, dist }
}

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
}

/// Solve the hierarchy `h` of `cm`: every needed subtask, then the root.
pub fn solve_hierarchical(
    cm: &Compiled,
    h: &Hierarchy,
    opts: &SolveOptions,
) -> Result<HierarchicalSolution, Error> {
    solve_hierarchical_with_progress(cm, h, opts, &Quiet)
}

/// [`solve_hierarchical`], telling `progress` of the root's value iteration
/// (the region models from the rules and the subtasks' solves are small and
/// unreported).
pub fn solve_hierarchical_with_progress(
    cm: &Compiled,
    h: &Hierarchy,
    opts: &SolveOptions,
    progress: &dyn Progress,
) -> Result<HierarchicalSolution, Error> {
    let t0 = Instant::now();
    let rm = RegionModels::from_rules(cm, h)?;
    let analyse_secs = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let actions = cm.num_actions();
    let opts = SolveOptions {
        policy: true,
        ..*opts
    };
    let solved: Vec<(SubtaskPolicy, usize, f64, bool)> = rm
        .keys
        .par_iter()
        .enumerate()
        .map(|(t, &(a, i, target))| {
            let region = h.abstract_states[a].regions[i];
            let values = h.projections[i].regions[region].values.clone();
            let index = |v: Value| values.binary_search(&v).ok();
            let mut b = SspBuilder::new();
            for &u in &values {
                b.state();
                if u == target {
                    continue;
                }
                for act in 0..actions {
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
            let sol = solve(&b.finish(), &opts);
            let mut value = sol.value;
            let mut policy = sol.policy;
            if let Some(k) = index(target) {
                value[k] = 0.0;
                policy[k] = None;
            }
            (
                SubtaskPolicy {
                    abstract_state: a,
                    var: i,
                    region,
                    target,
                    values,
                    value,
                    policy,
                },
                sol.sweeps,
                sol.residual,
                sol.converged && !sol.diverged,
            )
        })
        .collect();
    let mut subtask_sweeps = 0;
    let mut residual = 0.0f64;
    let mut converged = true;
    let mut subtasks = Vec::with_capacity(solved.len());
    for (st, sw, res, conv) in solved {
        subtask_sweeps += sw;
        residual = residual.max(res);
        converged &= conv;
        subtasks.push(st);
    }
    // The root: outcomes of every exit action from its full state.
    let mut policy = HierarchicalPolicy::new(h, subtasks, Vec::new());
    struct Exit {
        reward: f64,
        outcomes: Vec<(f64, u32)>,
    }
    let mut points: HashMap<State, u32> = HashMap::new();
    let mut order: Vec<State> = Vec::new();
    let mut exits: Vec<Vec<Option<Exit>>> = Vec::with_capacity(h.abstract_states.len());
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
            row.push(Some(Exit { reward, outcomes }));
        }
        exits.push(row);
    }
    // The root SSP over decision points: an action is an available m.
    let mut root = SspBuilder::new();
    for &d in &order {
        root.state();
        let Some(a) = h.abstract_of(cm, d) else {
            continue;
        };
        for (m, e) in exits[a].iter().enumerate() {
            let Some(e) = e else { continue };
            let cost = policy.subtask_value(cm, h, a, m, d);
            if cost == f64::NEG_INFINITY {
                continue;
            }
            root.action(m, cost + e.reward, e.outcomes.iter().copied());
        }
    }
    let sol = solve_with_progress(&root.finish(), &opts, progress);
    if sol.diverged {
        return Err(Error::Diverged {
            what: "the root of the hierarchy".to_string(),
            sweeps: sol.sweeps,
        });
    }
    residual = residual.max(sol.residual);
    converged &= sol.converged;
    policy.root_q = exits
        .iter()
        .map(|row| {
            row.iter()
                .map(|e| match e {
                    None => f64::NEG_INFINITY,
                    Some(e) => {
                        e.reward
                            + e.outcomes
                                .iter()
                                .map(|&(p, t)| {
                                    if t == GOAL {
                                        0.0
                                    } else {
                                        p * sol.value[t as usize]
                                    }
                                })
                                .sum::<f64>()
                    }
                })
                .collect()
        })
        .collect();
    let (allowed_slots, barred_slots, varying_slots) = rm.counts();
    Ok(HierarchicalSolution {
        policy,
        subtask_sweeps,
        root_sweeps: sol.sweeps,
        residual,
        converged,
        decision_points: order.len(),
        allowed_slots,
        barred_slots,
        varying_slots,
        analyse_secs,
        solve_secs: t1.elapsed().as_secs_f64(),
    })
}
