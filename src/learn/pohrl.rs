//! po-hrl: the paper's online path, from nothing.
//!
//! 1. **Explore.** [`LearnOptions::explore_steps`] primitive steps of random
//!    exploration through the sampler ([`discover_sampled`]).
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
//!    `target` is the goal. Solved by the one SSP solver
//!    ([`crate::solve::solve`]). A subtask `(i, r, v)` solved this way
//!    serves every abstract state whose region of `i` is `r`: the
//!    estimated model cannot tell abstract states apart.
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
//! 4. **Root values** by SMDP Q-learning over the multi-tasking actions,
//!    in the one [`HierarchicalPolicy`]: one `Q(X, m)` per abstract state
//!    `X` and action `m`, from 0. Availability and execution are those of
//!    [`crate::solve::policy`] (the same rule and the same [`Runner`] as
//!    `porl solve`): at a concrete state `s` in `X`, `m` is chosen
//!    ε-greedily on `Σ_i V_i(s^i) + Q(X, m)` among the available actions;
//!    it runs its subtasks, then its exit action once; with the exit
//!    step's reward `r` and next state `s'`, `Q(X, m) += α (r + max_{m'}
//!    [Σ_i V_i(s'^i) + Q(X', m')] − Q(X, m))`, the max being 0 when the step
//!    terminated or nothing is available at `s'`. If `m` is cut short (its
//!    abstract state changes before the exit, a subtask has no action, the
//!    episode terminates or hits the cap) there is no update. Where no
//!    multi-tasking action is available (a hierarchy from too little
//!    exploration), a uniformly random primitive action is taken.

use rand::Rng as _;

use super::{Init, LearnOptions, RunResult};
use crate::context::Context;
use crate::decompose::{
    build, discover_sampled, factors, ChangedSet, Evidence, Fallback, Hierarchy, SampleOptions,
    VarModels, LEFT,
};
use crate::episode::{self, Controller, Limits};
use crate::error::Error;
use crate::model::{rng, Compiled, Rng, State, Transition, Value};
use crate::numeric::{derive_seed, SeedUse};
use crate::solve::policy::Running;
use crate::solve::{
    solve, HierarchicalPolicy, Pick, Runner, SolveOptions, SspBuilder, SubtaskPolicy, GOAL,
};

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

/// Solve every subtask `(i, r, v)` of `h` on the estimated models, then
/// hand each to every abstract state that uses it.
pub fn subtask_policies(
    cm: &Compiled,
    ev: &Evidence,
    models: &VarModels,
    h: &Hierarchy,
    strict: bool,
    ctx: &Context,
) -> Result<Vec<SubtaskPolicy>, Error> {
    let na = cm.num_actions();
    // The models are estimates: their values are not certified.
    let opts = SolveOptions {
        precision: None,
        ..SolveOptions::default()
    };
    let pooled: Vec<SubtaskPolicy> = h
        .subtasks
        .iter()
        .map(|st| {
            let (i, r) = (st.var, st.region);
            let values = h.projections[i].regions[r].values.clone();
            let pos = |w: Value| values.binary_search(&w).ok();
            let mut b = SspBuilder::new();
            for &u in &values {
                b.state();
                if u == st.target {
                    continue;
                }
                for a in (0..na).filter(|&a| allowed((ev, models, h), (i, r), (u, a), strict)) {
                    let pm = models.pair(i, u, a);
                    let n = pm.samples as f64;
                    let outs = pm.next.iter().map(|&(w, c)| {
                        let to = if w == st.target {
                            GOAL
                        } else {
                            pos(w).map_or(GOAL, |k| k as u32)
                        };
                        (c as f64 / n, to)
                    });
                    b.action(a, pm.internal_reward, outs);
                }
            }
            let sol = solve(&b.finish(), &opts, &ctx.quiet());
            if !sol.converged || sol.diverged {
                return Err(Error::NotConverged {
                    what: format!(
                        "the estimated subtask {} -> {}",
                        cm.model.vars[i].name,
                        cm.model.label(i, st.target)
                    ),
                    sweeps: sol.sweeps,
                    residual: sol.residual,
                });
            }
            let mut value = sol.value;
            let mut policy = sol.policy;
            if let Some(k) = pos(st.target) {
                value[k] = 0.0;
                policy[k] = None;
            }
            Ok(SubtaskPolicy {
                abstract_state: usize::MAX,
                var: i,
                region: r,
                target: st.target,
                values,
                value,
                policy,
            })
        })
        .collect::<Result<_, Error>>()?;
    let mut out = Vec::new();
    for (a, x) in h.abstract_states.iter().enumerate() {
        let mut used: Vec<(usize, Value)> = x
            .actions
            .iter()
            .flat_map(|m| m.targets.iter().copied().enumerate())
            .collect();
        used.sort_unstable();
        used.dedup();
        for (i, t) in used {
            let k = pooled
                .binary_search_by(|p| (p.var, p.region, p.target).cmp(&(i, x.regions[i], t)))
                .expect("every target of a multi-tasking action is a subtask");
            out.push(SubtaskPolicy {
                abstract_state: a,
                ..pooled[k].clone()
            });
        }
    }
    Ok(out)
}

/// The hierarchy found by exploration and the policy learnt over it.
pub struct Agent {
    pub hierarchy: Hierarchy,
    pub policy: HierarchicalPolicy,
    /// Distinct subtasks `(i, r, v)` solved on the estimated models.
    pub solved_subtasks: usize,
}

impl Agent {
    /// Build from evidence and models (steps 2 and 3), with every root
    /// value at 0.
    pub fn new(
        cm: &Compiled,
        ev: &Evidence,
        models: &VarModels,
        strict: bool,
        ctx: &Context,
    ) -> Result<Agent, Error> {
        let hierarchy = build(cm, ev, ctx)?;
        let subtasks = subtask_policies(cm, ev, models, &hierarchy, strict, ctx)?;
        let q = hierarchy
            .abstract_states
            .iter()
            .map(|x| vec![0.0; x.actions.len()])
            .collect();
        let policy = HierarchicalPolicy::new(&hierarchy, subtasks, q);
        Ok(Agent {
            solved_subtasks: hierarchy.subtasks.len(),
            hierarchy,
            policy,
        })
    }

    /// The value of `s`: the best available `Σ V + Q`, if any is available.
    pub fn value(&self, cm: &Compiled, s: State) -> Option<f64> {
        let v = self.policy.value(cm, &self.hierarchy, s);
        (v > f64::NEG_INFINITY).then_some(v)
    }

    /// Table entries: root plus subtasks.
    pub fn entries(&self) -> u64 {
        self.hierarchy.stats.total_entries
    }
}

/// po-hrl's learning phase as a controller of the episode loop.
struct Learner<'a> {
    agent: &'a mut Agent,
    runner: Runner,
    epsilon: f64,
    alpha: f64,
    /// The multi-tasking action whose exit action was just taken.
    exiting: Option<Running>,
    choices: Vec<(usize, f64)>,
}

impl Controller for Learner<'_> {
    fn act(&mut self, cm: &Compiled, s: State, g: &mut Rng) -> Option<usize> {
        let a = &*self.agent;
        match self.runner.act(
            &a.policy,
            cm,
            &a.hierarchy,
            s,
            Pick::EpsilonGreedy(self.epsilon),
            g,
        ) {
            Some(act) => {
                self.exiting = act.exit;
                Some(act.action)
            }
            None => {
                self.exiting = None;
                Some(g.gen_range(0..cm.num_actions()))
            }
        }
    }

    fn observe(&mut self, cm: &Compiled, _s: State, _a: usize, t: &Transition) {
        let Some(r) = self.exiting.take() else {
            return;
        };
        let (p, h) = (&self.agent.policy, &self.agent.hierarchy);
        let after = match (t.terminal, t.next) {
            (false, Some(n)) => match h.abstract_of(cm, n) {
                Some(nx) => {
                    p.choices(cm, h, nx, n, &mut self.choices);
                    self.choices
                        .iter()
                        .map(|&(_, v)| v)
                        .reduce(f64::max)
                        .unwrap_or(0.0)
                }
                None => 0.0,
            },
            _ => 0.0,
        };
        let e = &mut self.agent.policy.root_q[r.abstract_state][r.action];
        *e += self.alpha * (t.reward + after - *e);
    }

    fn reset(&mut self) {
        self.runner.reset();
        self.exiting = None;
    }
}

/// Explore and build the agent (steps 1–3), telling `progress` of the
/// exploration steps; returns it with notes.
pub fn prepare(
    cm: &Compiled,
    seed: u64,
    opts: &LearnOptions,
    ctx: &Context,
) -> Result<(Agent, Vec<String>), Error> {
    let sample = SampleOptions::new(opts.explore_steps, seed);
    let (ev, models) = discover_sampled(cm, &sample, ctx)?;
    let agent = Agent::new(cm, &ev, &models, opts.strict_subtasks, ctx)?;
    let st = &agent.hierarchy.stats;
    let notes = vec![format!(
        "po-hrl after {} exploration steps: {} abstract states, {} multi-tasking actions, {} subtasks, {} table entries",
        opts.explore_steps,
        st.abstract_states,
        st.root_entries,
        agent.solved_subtasks,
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
    ctx: &Context,
) -> Result<RunResult, Error> {
    let explore = opts.explore_steps.min(opts.steps);
    let explore_opts = LearnOptions {
        explore_steps: explore,
        ..*opts
    };
    let (mut agent, mut notes) = prepare(cm, seed, &explore_opts, ctx)?;
    let mut g = rng(derive_seed(seed, SeedUse::Learning, 0));
    let mut records = super::Records::new(run, opts.max_records);
    let limits = Limits {
        offset: explore,
        ..Limits::steps(opts.steps - explore, opts.episode_cap)
    };
    if let Some(f) = agent.hierarchy.fallback() {
        // No useful hierarchy: the rest of the run learns the flat table.
        let (mut flat, _) =
            super::flat::learner(cm, (opts.root_alpha, Init::Zero), opts.epsilon, ctx)?;
        notes.push(format!(
            "{} ({}): flat Q-learning (alpha {}, from 0) for the remaining {} steps",
            Fallback::notice(factors(&agent.hierarchy).len()),
            f.why(),
            opts.root_alpha,
            opts.steps - explore
        ));
        episode::run(cm, &mut flat, &mut g, limits, |e| records.push(e), ctx)?;
        let episodes = records.finish()?;
        return Ok(RunResult { episodes, notes });
    }
    let mut learner = Learner {
        agent: &mut agent,
        runner: Runner::new(),
        epsilon: opts.epsilon,
        alpha: opts.root_alpha,
        exiting: None,
        choices: Vec::new(),
    };
    episode::run(cm, &mut learner, &mut g, limits, |e| records.push(e), ctx)?;
    let episodes = records.finish()?;
    let start = cm.sample_start(&mut rng(seed)).ok_or(Error::NoStartState)?;
    if let Some(v) = agent.value(cm, start) {
        notes.push(format!("po-hrl learnt value at a start state: {v:.3}"));
    }
    Ok(RunResult { episodes, notes })
}
