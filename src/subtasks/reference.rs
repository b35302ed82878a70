//! The reference subtask analysis: every valid, non-terminal state read
//! once, in parallel. [`RegionModels::from_rules`] computes the same
//! without the pass; the tests compare the two.

use rayon::prelude::*;
use smallvec::SmallVec;

use super::{RegionModels, Slot};
use crate::context::Context;
use crate::decompose::Hierarchy;
use crate::error::Error;
use crate::model::{Compiled, Delta, State, Value};
use crate::numeric::CHUNK;

impl RegionModels {
    /// The reference: read every valid, non-terminal (state, action) once,
    /// in parallel, for the subtasks that some multi-tasking action of `h`
    /// uses. [`RegionModels::from_rules`] computes the same without the
    /// pass; the tests compare the two.
    pub fn analyse(cm: &Compiled, h: &Hierarchy, ctx: &Context) -> Result<RegionModels, Error> {
        cm.check_limit(ctx)?;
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
        ctx.reserve(
            "the subtasks' region models",
            (2 * threads as u128 + 1) * total as u128 * std::mem::size_of::<Slot>() as u128,
        )?;
        let empty = vec![Slot::Unseen; total];
        let tolerated = cm.model.tolerated_goals();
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
