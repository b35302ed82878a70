//! The subtask analysis of spec §9: for every subtask that some
//! multi-tasking action uses, which primitive actions it may take at each
//! value of its region, and what they do there (a [`Slot`]). The region
//! MDPs it builds are what [`crate::solve`] solves.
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
//!
//! **Contexts.** The contexts of subtask `(A, i, v)` are the valid,
//! non-terminal states with every other variable in its region of `A`,
//! *except* those in which putting `s^i = v` ends the episode (breakfast,
//! after eating: the bowl's subtask to the sink is not judged with the milk
//! already in the fridge). The subtask never runs in such a context: a
//! multi-tasking action is unavailable at `s` when, running its subtasks in
//! order from `s`, some subtask would finish on a terminal state (see
//! [`crate::solve::HierarchicalPolicy::subtask_value`]). Without this exception the
//! fixture subtasks of breakfast could never reach their targets (the last
//! step into the sink ends the episode in one context), even with
//! deterministic moves. With it, deterministic breakfast's hierarchical value
//! equals its flat optimum. The allowed actions depend on `A` and the target,
//! so a subtask belongs to an abstract state; the spec's table counts
//! `(region, target)` pairs, which can serve several abstract states.
//!
//! **Goal steps are tolerated, where that is safe.** An outcome that ends
//! the episode by entering the state of a *tolerated* goal
//! ([`crate::model::Model::tolerated_goals`]: no step pays a positive reward,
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
//! **Architecture invariant.** `subtasks` reads the model, the symbolic
//! model and the hierarchy; it never reads `solve`. Two implementations
//! answer the same question: [`RegionModels::from_rules`] asks the rules'
//! decision diagrams over every context at once (`rules.rs`), and
//! [`RegionModels::analyse`] reads every state (`reference.rs`), the tests'
//! reference.

mod reference;
mod rules;

use std::collections::HashMap;

use biodivine_lib_bdd::Bdd;
use smallvec::SmallVec;

use crate::context::Context;
use crate::decompose::Hierarchy;
use crate::error::Error;
use crate::model::{Compiled, Value};
use crate::numeric::{same_dist, SAME};
use crate::symbolic::Rules;

pub use rules::SubtaskRules;

/// What is known of one projected pair `(u, a)` of variable `i` at an
/// abstract state (spec §9).
#[derive(Clone, Debug, PartialEq)]
pub enum Slot {
    /// No context seen.
    Unseen,
    /// Allowed so far, with this expected reward and projected distribution.
    Allowed {
        reward: f64,
        dist: SmallVec<[(Value, f64); 4]>,
    },
    /// Not allowed: changes another variable, terminates or leaves the
    /// region in some context.
    Barred,
    /// Not allowed: otherwise fine, but what it does depends on the context.
    Varies,
}

impl Slot {
    /// The slot of two sets of contexts together.
    pub fn merge(self, other: Slot) -> Slot {
        match (self, other) {
            (Slot::Barred, _) | (_, Slot::Barred) => Slot::Barred,
            (Slot::Varies, _) | (_, Slot::Varies) => Slot::Varies,
            (Slot::Unseen, x) | (x, Slot::Unseen) => x,
            (
                Slot::Allowed {
                    reward: r1,
                    dist: d1,
                },
                Slot::Allowed {
                    reward: r2,
                    dist: d2,
                },
            ) => {
                if (r1 - r2).abs() <= SAME && same_dist(&d1, &d2) {
                    Slot::Allowed {
                        reward: r1,
                        dist: d1,
                    }
                } else {
                    Slot::Varies
                }
            }
        }
    }

    /// Allowed, staying at `u` with reward `reward`.
    fn stay(u: Value, reward: f64) -> Slot {
        Slot::Allowed {
            reward,
            dist: smallvec::smallvec![(u, 1.0)],
        }
    }
}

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
    pub fn from_rules(cm: &Compiled, h: &Hierarchy, ctx: &Context) -> Result<RegionModels, Error> {
        let actions = cm.num_actions();
        let (mut rm, total) = RegionModels::layout(h, actions);
        ctx.reserve(
            "the subtasks' region models",
            total as u128 * std::mem::size_of::<Slot>() as u128,
        )?;
        rm.slots = vec![Slot::Unseen; total];
        let rules = Rules::new(cm);
        let judge = SubtaskRules::new(&rules);
        // Work shared across the subtasks of one (abstract state, variable):
        // the contexts at a value do not depend on the target until its
        // goal-entering states are taken out, and the slots at a value
        // depend only on the contexts (a subtask whose target enters no
        // goal there reuses another's judgement).
        let mut base: HashMap<(usize, usize, Value), Bdd> = HashMap::new();
        let mut judged: HashMap<(usize, usize, Value, Bdd), usize> = HashMap::new();
        for (t, &(a, i, target)) in rm.keys.iter().enumerate() {
            let region = h.abstract_states[a].regions[i];
            for (k, &u) in h.projections[i].regions[region].values.iter().enumerate() {
                let b = base
                    .entry((a, i, u))
                    .or_insert_with(|| judge.base_contexts(h, (a, i), u))
                    .clone();
                let c = judge.exclude_goal_targets(b, i, u, target);
                let at = rm.base[t] + k * actions;
                if let Some(&from) = judged.get(&(i, region, u, c.clone())) {
                    for act in 0..actions {
                        rm.slots[at + act] = rm.slots[from + act].clone();
                    }
                    continue;
                }
                for act in 0..actions {
                    rm.slots[at + act] = judge.judge(h, &c, i, u, region, act);
                }
                judged.insert((i, region, u, c), at);
            }
        }
        Ok(rm)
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
