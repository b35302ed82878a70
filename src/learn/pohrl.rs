//! po-hrl: the paper's online path, from nothing.
//!
//! 1. **Explore.** [`LearnOptions::explore_steps`] primitive steps of random
//!    exploration through the sampler ([`discover_sampled_with_models`]).
//!    They count on the x-axis before the first learning episode.
//! 2. **Discover.** The hierarchy is built from that evidence
//!    ([`build`]), exactly as `porl compile --discovery sample` does.
//! 3. **Subtask policies** from the estimated per-variable models. A
//!    subtask `(i, region, target)` is an SSP over the region's values: from
//!    value `u`, an action `a` is allowed when the pair `(u, a)` was seen,
//!    judged stationary, none of its samples changed another variable, and
//!    every projected next value it showed lies in the region. Its outcome
//!    distribution is the pooled next-value frequencies of the pair, over
//!    every context it was sampled in, and its reward the mean reward of its
//!    samples that changed nothing else and did not terminate. Reaching
//!    `target` is the goal. Solved by [`solve_ssp`].
//!
//!    **The approximation.** The spec (§9) allows an action only if it never
//!    changes another variable, terminates or leaves the region *in any
//!    context where the other variables lie in their regions of the
//!    abstract state*. Pooled counts cannot split by abstract state, so
//!    the test here is over every sampled context, which is stricter: it
//!    may forbid an action that only misbehaves in another abstract state.
//!    It is looser in one way, on purpose: a sample that *terminated* while
//!    staying in the region (breakfast: the bowl entering the sink while the
//!    milk is in the fridge) does not forbid the action. Under the strict
//!    rule no post-eating subtask could put the milk into the fridge (that
//!    move ends the episode when the bowl is in the sink) nor the bowl into
//!    the sink, so no goal action would be available once they both sit at
//!    the table. A termination during a subtask only ends the episode
//!    early, with its reward. [`LearnOptions::strict_subtasks`] restores the
//!    strict rule. An outcome that left the state space (the one-room door)
//!    has no value in the region, so it always forbids the action.
//! 4. **Root values** by SMDP Q-learning over the multi-tasking actions:
//!    one `Q(X, m)` per abstract state `X` and action `m`, from 0. At a
//!    concrete state `s` in `X`, the available `m` are those whose every
//!    subtask has a finite value from `s`; `m` is chosen ε-greedily on
//!    `Σ_i V_i(s^i) + Q(X, m)`. `m` runs its subtasks in declaration order
//!    (always the first variable not yet at its target, so a disturbed one
//!    is driven back), then its exit action once; with reward `r` and next
//!    state `s'`, `Q(X, m) += α (r + max_{m'} [Σ_i V_i(s'^i) + Q(X', m')] −
//!    Q(X, m))`, the max being 0 when the step terminated. If `m` is cut
//!    short (its abstract state changes before the exit, a subtask has no
//!    action, the episode terminates or hits the cap) there is no update.
//!    Where no multi-tasking action is available (a hierarchy from too
//!    little exploration), a uniformly random primitive action is taken.

use rand::Rng;

use super::{LearnError, LearnOptions, Recorder, RunResult};
use crate::decompose::{
    build, discover_sampled_with_models, ChangedSet, Evidence, Hierarchy, SampleOptions, VarModels,
    LEFT,
};
use crate::model::{rng, Compiled, State, Value};
use crate::solve::{solve_ssp, Ssp, SspAction};

/// Tolerance and sweep cap of the subtask solves.
const TOL: f64 = 1e-9;
const MAX_SWEEPS: usize = 100_000;

/// A solved subtask: value and primitive action per value of its variable.
#[derive(Clone, Debug)]
pub struct SubtaskPolicy {
    pub var: usize,
    pub region: usize,
    pub target: Value,
    /// `value[v]` for every value of the variable (−∞ outside the region or
    /// where the target cannot be reached with probability 1).
    pub value: Vec<f64>,
    /// `action[v]`: the primitive action to take at `v` (none at the target).
    pub action: Vec<Option<usize>>,
    /// Actions the subtask may use, summed over its values.
    pub allowed: usize,
}

/// Whether sampled pair `(u, a)` of variable `i` may be used inside region
/// `region` (see the module documentation).
fn allowed(
    (ev, models, h): (&Evidence, &VarModels, &Hierarchy),
    (i, region): (usize, usize),
    (u, a): (Value, usize),
    strict: bool,
) -> bool {
    let pe = ev.pair(i, u, a);
    let pm = models.pair(i, u, a);
    if !pe.seen || !pe.stationary || pm.internal == 0 {
        return false;
    }
    let other = |c: &ChangedSet| if strict { true } else { !c.is_all() };
    if pe.exit_sets.iter().any(other) {
        return false;
    }
    let region_of = &h.projections[i].region_of;
    pm.next
        .iter()
        .all(|&(w, _)| w != LEFT && region_of.get(w as usize).copied().flatten() == Some(region))
}

/// Solve every subtask of `h` on the estimated models.
pub fn subtask_policies(
    cm: &Compiled,
    ev: &Evidence,
    models: &VarModels,
    h: &Hierarchy,
    strict: bool,
) -> Result<Vec<SubtaskPolicy>, LearnError> {
    let na = cm.num_actions();
    h.subtasks
        .iter()
        .map(|st| {
            let (i, r) = (st.var, st.region);
            let values = &h.projections[i].regions[r].values;
            let pos = |w: Value| values.binary_search(&w).ok();
            let mut used = 0;
            let actions: Vec<Vec<SspAction>> = values
                .iter()
                .map(|&u| {
                    if u == st.target {
                        return Vec::new();
                    }
                    (0..na)
                        .filter(|&a| allowed((ev, models, h), (i, r), (u, a), strict))
                        .map(|a| {
                            used += 1;
                            let pm = models.pair(i, u, a);
                            let n = pm.samples as f64;
                            SspAction {
                                action: a,
                                reward: pm.internal_reward,
                                outcomes: pm
                                    .next
                                    .iter()
                                    .map(|&(w, c)| {
                                        let to = if w == st.target { None } else { pos(w) };
                                        (c as f64 / n, to)
                                    })
                                    .collect(),
                            }
                        })
                        .collect()
                })
                .collect();
            let ssp = Ssp { actions };
            let sol = solve_ssp(&ssp, TOL, MAX_SWEEPS);
            if !sol.converged {
                return Err(LearnError::Solve(format!(
                    "subtask {} -> {} did not converge in {} sweeps (residual {:e})",
                    cm.model.vars[i].name,
                    cm.model.label(i, st.target),
                    sol.sweeps,
                    sol.residual
                )));
            }
            let radix = cm.space.radix(i) as usize;
            let mut value = vec![f64::NEG_INFINITY; radix];
            let mut action = vec![None; radix];
            for (k, &u) in values.iter().enumerate() {
                if u == st.target {
                    value[u as usize] = 0.0;
                } else if let Some(p) = sol.policy[k] {
                    value[u as usize] = sol.value[k];
                    action[u as usize] = Some(ssp.actions[k][p].action);
                }
            }
            Ok(SubtaskPolicy {
                var: i,
                region: r,
                target: st.target,
                value,
                action,
                allowed: used,
            })
        })
        .collect()
}

/// The hierarchy, its subtask policies and the root table.
pub struct Agent<'a> {
    cm: &'a Compiled,
    pub hierarchy: Hierarchy,
    pub subtasks: Vec<SubtaskPolicy>,
    /// `mta_subtasks[X][m][i]`: index into `subtasks`.
    mta_subtasks: Vec<Vec<Vec<usize>>>,
    /// `q[X][m]`.
    pub q: Vec<Vec<f64>>,
    /// The abstract state of each tuple of regions, mixed radix over the
    /// variables' region counts (`None`: the tuple holds no valid state).
    abs_table: Vec<Option<usize>>,
    abs_stride: Vec<usize>,
}

impl<'a> Agent<'a> {
    /// Build from evidence and models (steps 2 and 3).
    pub fn new(
        cm: &'a Compiled,
        ev: &Evidence,
        models: &VarModels,
        strict: bool,
    ) -> Result<Agent<'a>, LearnError> {
        let hierarchy = build(cm, ev);
        let subtasks = subtask_policies(cm, ev, models, &hierarchy, strict)?;
        let find = |var: usize, region: usize, target: Value| {
            subtasks
                .binary_search_by(|s| (s.var, s.region, s.target).cmp(&(var, region, target)))
                .expect("every target of a multi-tasking action is a subtask")
        };
        let mta_subtasks = hierarchy
            .abstract_states
            .iter()
            .map(|x| {
                x.actions
                    .iter()
                    .map(|m| {
                        m.targets
                            .iter()
                            .enumerate()
                            .map(|(i, &v)| find(i, x.regions[i], v))
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let q = hierarchy
            .abstract_states
            .iter()
            .map(|x| vec![0.0; x.actions.len()])
            .collect();
        let counts: Vec<usize> = hierarchy
            .projections
            .iter()
            .map(|p| p.regions.len())
            .collect();
        let mut abs_stride = vec![1usize; counts.len()];
        for i in (0..counts.len().saturating_sub(1)).rev() {
            abs_stride[i] = abs_stride[i + 1].saturating_mul(counts[i + 1]);
        }
        let len = counts.iter().product::<usize>();
        let mut abs_table = vec![None; len];
        for (k, x) in hierarchy.abstract_states.iter().enumerate() {
            let idx: usize = x.regions.iter().zip(&abs_stride).map(|(r, s)| r * s).sum();
            abs_table[idx] = Some(k);
        }
        Ok(Agent {
            cm,
            hierarchy,
            subtasks,
            mta_subtasks,
            q,
            abs_table,
            abs_stride,
        })
    }

    /// The abstract state of `s` (as [`Hierarchy::abstract_of`], by table).
    #[inline]
    pub fn abstract_of(&self, s: State) -> Option<usize> {
        let mut idx = 0;
        for (i, p) in self.hierarchy.projections.iter().enumerate() {
            idx += p.region_of[self.cm.space.get(s, i) as usize]? * self.abs_stride[i];
        }
        self.abs_table[idx]
    }

    /// `Σ_i V_i(s^i)` for action `m` of abstract state `x`, or `None` when a
    /// subtask cannot reach its target from `s`.
    fn subtask_sum(&self, x: usize, m: usize, s: State) -> Option<f64> {
        let mut sum = 0.0;
        for (i, &k) in self.mta_subtasks[x][m].iter().enumerate() {
            let v = self.subtasks[k].value[self.cm.space.get(s, i) as usize];
            if v == f64::NEG_INFINITY {
                return None;
            }
            sum += v;
        }
        Some(sum)
    }

    /// The available actions at `s` (in abstract state `x`) with their
    /// values `Σ V + Q`.
    fn choices(&self, x: usize, s: State, out: &mut Vec<(usize, f64)>) {
        out.clear();
        for m in 0..self.q[x].len() {
            if let Some(sum) = self.subtask_sum(x, m, s) {
                out.push((m, sum + self.q[x][m]));
            }
        }
    }

    /// The value of `s`: the best available `Σ V + Q`, if any is available.
    pub fn value(&self, s: State) -> Option<f64> {
        let x = self.abstract_of(s)?;
        let mut c = Vec::new();
        self.choices(x, s, &mut c);
        c.iter().map(|&(_, v)| v).reduce(f64::max)
    }

    /// Table entries: root plus subtasks.
    pub fn entries(&self) -> u64 {
        self.hierarchy.stats.total_entries
    }
}

/// Pick ε-greedily among `choices` (non-empty), ties at random.
fn pick<R: Rng + ?Sized>(choices: &[(usize, f64)], eps: f64, g: &mut R) -> usize {
    if g.gen::<f64>() < eps {
        return choices[g.gen_range(0..choices.len())].0;
    }
    let best = choices
        .iter()
        .map(|&(_, v)| v)
        .fold(f64::NEG_INFINITY, f64::max);
    let ties: Vec<usize> = choices
        .iter()
        .filter(|&&(_, v)| v == best)
        .map(|&(m, _)| m)
        .collect();
    if ties.len() == 1 {
        ties[0]
    } else {
        ties[g.gen_range(0..ties.len())]
    }
}

/// Explore and build the agent (steps 1–3); returns it with notes.
pub fn prepare<'a>(
    cm: &'a Compiled,
    seed: u64,
    opts: &LearnOptions,
) -> Result<(Agent<'a>, Vec<String>), LearnError> {
    let sample = SampleOptions::new(opts.explore_steps, seed);
    let (ev, models) = discover_sampled_with_models(cm, &sample).map_err(LearnError::Discovery)?;
    let agent = Agent::new(cm, &ev, &models, opts.strict_subtasks)?;
    let st = &agent.hierarchy.stats;
    let notes = vec![format!(
        "po-hrl after {} exploration steps: {} abstract states, {} multi-tasking actions, {} subtasks, {} table entries",
        opts.explore_steps,
        st.abstract_states,
        st.root_entries,
        agent.subtasks.len(),
        st.total_entries
    )];
    Ok((agent, notes))
}

/// One run of po-hrl.
pub fn run(
    cm: &Compiled,
    run: u32,
    seed: u64,
    opts: &LearnOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RunResult, LearnError> {
    let mut rec = Recorder::new(run);
    let explore = opts.explore_steps.min(opts.steps);
    let explore_opts = LearnOptions {
        explore_steps: explore,
        ..*opts
    };
    let (mut agent, notes) = prepare(cm, seed, &explore_opts)?;
    rec.skip(explore, progress);
    let mut g = rng(seed ^ 0x5851_F42D_4C95_7F2D);
    let na = cm.num_actions();
    let start = |g: &mut crate::model::Rng| cm.sample_start(g).ok_or(LearnError::NoStart);
    let mut s = start(&mut g)?;
    let mut choices = Vec::new();
    let mut next_choices = Vec::new();
    // One decision (or fallback primitive step) per iteration.
    'run: while rec.steps < opts.steps {
        let x = agent.abstract_of(s);
        if let Some(x) = x {
            agent.choices(x, s, &mut choices);
        } else {
            choices.clear();
        }
        if choices.is_empty() {
            let t = cm.step(s, g.gen_range(0..na), &mut g);
            rec.step(t.reward, progress);
            match (t.terminal, t.next) {
                (false, Some(n)) if rec.length() < opts.episode_cap => s = n,
                _ => {
                    rec.end_episode();
                    s = start(&mut g)?;
                }
            }
            continue;
        }
        let x = x.expect("choices come from an abstract state");
        let m = pick(&choices, opts.epsilon, &mut g);
        let mta = &agent.hierarchy.abstract_states[x].actions[m];
        let targets = mta.targets.clone();
        let exit_action = mta.action;
        loop {
            if rec.steps >= opts.steps {
                break 'run;
            }
            let pending = (0..targets.len()).find(|&i| cm.space.get(s, i) != targets[i]);
            let a = match pending {
                None => exit_action,
                Some(i) => {
                    let k = agent.mta_subtasks[x][m][i];
                    match agent.subtasks[k].action[cm.space.get(s, i) as usize] {
                        Some(a) => a,
                        None => break, // the subtask cannot go on: choose again
                    }
                }
            };
            let t = cm.step(s, a, &mut g);
            rec.step(t.reward, progress);
            let cut = rec.length() >= opts.episode_cap;
            if pending.is_none() {
                let after = match (t.terminal, t.next) {
                    (false, Some(n)) => match agent.abstract_of(n) {
                        Some(nx) => {
                            agent.choices(nx, n, &mut next_choices);
                            next_choices
                                .iter()
                                .map(|&(_, v)| v)
                                .reduce(f64::max)
                                .unwrap_or(0.0)
                        }
                        None => 0.0,
                    },
                    _ => 0.0,
                };
                let e = &mut agent.q[x][m];
                *e += opts.root_alpha * (t.reward + after - *e);
            }
            match (t.terminal, t.next) {
                (false, Some(n)) if !cut => {
                    s = n;
                    if pending.is_none() || agent.abstract_of(n) != Some(x) {
                        break;
                    }
                }
                _ => {
                    rec.end_episode();
                    s = start(&mut g)?;
                    break;
                }
            }
        }
    }
    let mut notes = notes;
    let best = agent.value(start(&mut rng(seed))?);
    if let Some(v) = best {
        notes.push(format!("po-hrl learnt value at a start state: {v:.3}"));
    }
    Ok(RunResult {
        episodes: rec.finish(progress),
        notes,
    })
}
