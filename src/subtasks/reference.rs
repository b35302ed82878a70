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
        let actions = cm.num_actions();
        let (layout, total) = RegionModels::layout(h, actions);
        let mut subs_of: Vec<Vec<usize>> = vec![Vec::new(); h.abstract_states.len()];
        for (t, &(a, _, _)) in layout.keys.iter().enumerate() {
            subs_of[a].push(t);
        }
        let threads = rayon::current_num_threads();
        ctx.reserve(
            "the subtasks' region models",
            (2 * threads as u128 + 1) * total as u128 * std::mem::size_of::<Slot>() as u128,
        )?;
        let reader = Reader {
            cm,
            h,
            layout: &layout,
            subs_of,
            tolerated: cm.model.tolerated_goals(),
        };
        let empty = vec![Slot::Unseen; total];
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
                let mut scratch = Scratch::new(cm.num_vars());
                for &(lo, hi) in g {
                    for s in lo..hi {
                        reader.read(s, &mut scratch, &mut slots);
                    }
                }
                slots
            })
            .reduce(
                || empty.clone(),
                |a, b| a.into_iter().zip(b).map(|(x, y)| x.merge(y)).collect(),
            );
        Ok(RegionModels { slots, ..layout })
    }
}

/// What the reference reads every state with.
struct Reader<'a> {
    cm: &'a Compiled,
    h: &'a Hierarchy,
    /// The subtasks and where their slots lie.
    layout: &'a RegionModels,
    /// The subtasks of each abstract state.
    subs_of: Vec<Vec<usize>>,
    tolerated: Vec<bool>,
}

/// Buffers reused from state to state.
struct Scratch {
    values: Vec<Value>,
    deltas: Vec<Delta>,
    live: Vec<usize>,
    here: Vec<Option<Slot>>,
}

impl Scratch {
    fn new(n: usize) -> Scratch {
        Scratch {
            values: vec![0; n],
            deltas: Vec::with_capacity(8),
            live: Vec::new(),
            here: vec![None; n],
        }
    }
}

impl Reader<'_> {
    /// Merge what state `s` says into the slots of the subtasks it is a
    /// context of: those of its abstract state whose target, put in place,
    /// does not end the episode.
    fn read(&self, s: State, x: &mut Scratch, slots: &mut [Slot]) {
        let (cm, h, rm) = (self.cm, self.h, self.layout);
        if !cm.is_valid(s) || cm.is_terminal(s) {
            return;
        }
        let Some(a) = h.abstract_of(cm, s) else {
            return;
        };
        cm.space.decode(s, &mut x.values);
        let regions = &h.abstract_states[a].regions;
        x.live.clear();
        for &t in &self.subs_of[a] {
            let (_, i, v) = rm.keys[t];
            let set = cm.space.set(s, i, v);
            if v == x.values[i] || !(cm.is_valid(set) && cm.is_terminal(set)) {
                x.live.push(t);
            }
        }
        if x.live.is_empty() {
            return;
        }
        let actions = rm.actions;
        for act in 0..actions {
            cm.deltas_into(s, &x.values, act, &mut x.deltas);
            x.here.iter_mut().for_each(|e| *e = None);
            for &t in &x.live {
                let i = rm.keys[t].1;
                let k = rm.base[t] + rm.pos[i][x.values[i] as usize] * actions + act;
                if slots[k] == Slot::Barred {
                    continue;
                }
                let (deltas, values) = (&x.deltas, &x.values);
                let slot = x.here[i].get_or_insert_with(|| {
                    judge(
                        cm,
                        s,
                        deltas,
                        values,
                        i,
                        regions[i],
                        &h.projections[i].region_of,
                        &self.tolerated,
                    )
                });
                let old = std::mem::replace(&mut slots[k], Slot::Unseen);
                slots[k] = old.merge(slot.clone());
            }
        }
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
