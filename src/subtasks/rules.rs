//! The §9 analysis from the rules: which actions each subtask may use at
//! each value of its region, and what they do there, judged over every
//! context at once by the rules' decision diagrams.
//!
//! A subtask `(A, i, target)` is judged at value `u` over its *contexts*:
//! the valid non-terminal states with `s^i = u`, every other variable in
//! its region of `A`, and (when `u ≠ target`) in which putting
//! `s^i = target` does not enter a goal state. These are exactly the states
//! that the reference reading ([`super::RegionModels::analyse`])
//! visits, as one decision diagram `C`. An action is then judged per
//! *case* of its rules, never per state:
//!
//! - a move of another factor's object is allowed only if, at every cell
//!   that the object holds in `C`, every outcome stays put;
//! - a move of `i`'s own factor is judged at each of its cells in `C` (a
//!   cell variable has one, an encoded object the cells on the line
//!   `s^i = u`);
//! - a rule is judged per clause that holds somewhere in `C` (and the case
//!   where none holds): an effect that changes another variable anywhere in
//!   `C ∧ case` bars it, as does one that ends the episode outside a goal.
//!
//! Rewards are the step reward and the effect's reward: a step into a goal
//! state is tolerated without the goal's reward where the goal is one of
//! [`crate::model::Model::tolerated_goals`] (see the module docs of [`super`]),
//! so the goal never changes what a slot holds; a step that may enter any
//! other goal state bars the action, as the spec's rule says.

use std::cell::RefCell;
use std::collections::HashMap;

use biodivine_lib_bdd::Bdd;
use smallvec::SmallVec;

use super::Slot;
use crate::decompose::Hierarchy;
use crate::model::{ActionKind, Clause, Effect, Step, Value};
use crate::symbolic::{add_mass, Rules};

/// The decision diagrams one subtask analysis reuses.
pub struct SubtaskRules<'r, 'a> {
    rules: &'r Rules<'a>,
    /// Per rule action: the case of each clause, then "none holds".
    cases: Vec<Option<Vec<Bdd>>>,
    /// Per move action: the cells of its object where every outcome stays.
    stays: Vec<Option<Bdd>>,
    /// `(var, value)`: the states where `var ≠ value`, as asked.
    differs: RefCell<HashMap<(usize, Value), Bdd>>,
}

impl<'r, 'a> SubtaskRules<'r, 'a> {
    /// Prepare the per-action diagrams of `rules`.
    pub fn new(rules: &'r Rules<'a>) -> SubtaskRules<'r, 'a> {
        let cm = rules.compiled();
        let mut cases = Vec::with_capacity(cm.num_actions());
        let mut stays = Vec::with_capacity(cm.num_actions());
        for (a, action) in cm.model.actions.iter().enumerate() {
            match &action.kind {
                ActionKind::Rule { clauses } => {
                    let guards: Vec<Bdd> = clauses.iter().map(|c| rules.cond(&c.guard)).collect();
                    cases.push(Some(crate::symbolic::cases(rules.vars(), &guards)));
                    stays.push(None);
                }
                ActionKind::Move { object, .. } => {
                    let f = rules.object_factor(*object);
                    let cells = cm.model.grids[cm.model.objects[*object].grid].cells();
                    let encoded = rules.factor_is_encoded(f);
                    let inset: Vec<bool> = (0..rules.factor_size(f))
                        .map(|x| {
                            let cell = if encoded {
                                Some(x)
                            } else {
                                (x < cells).then_some(x)
                            };
                            cell.is_none_or(|c| {
                                cm.move_dist(a, c).iter().all(|&(_, to)| match to {
                                    Step::Blocked => true,
                                    Step::Cell(to) => to == c,
                                    Step::Door => false,
                                })
                            })
                        })
                        .collect();
                    stays.push(Some(rules.set_bdd(f, &inset)));
                    cases.push(None);
                }
            }
        }
        SubtaskRules {
            rules,
            cases,
            stays,
            differs: RefCell::new(HashMap::new()),
        }
    }

    fn differs(&self, var: usize, value: Value) -> Bdd {
        self.differs
            .borrow_mut()
            .entry((var, value))
            .or_insert_with(|| self.rules.var_is(var, value).not())
            .clone()
    }

    /// The contexts of subtask `(a, i, target)` at value `u` (see the module
    /// docs).
    pub fn contexts(&self, h: &Hierarchy, key: (usize, usize, Value), u: Value) -> Bdd {
        let (a, i, target) = key;
        self.exclude_goal_targets(self.base_contexts(h, (a, i), u), i, u, target)
    }

    /// The contexts of every subtask of variable `i` at abstract state `a`
    /// at value `u`, before the goal-entering states of a target are taken
    /// out: they do not depend on the target.
    pub fn base_contexts(&self, h: &Hierarchy, (a, i): (usize, usize), u: Value) -> Bdd {
        let rules = self.rules;
        let regions = &h.abstract_states[a].regions;
        let mut c = rules.nt().clone();
        for f in 0..rules.num_factors() {
            let vars = rules.factor_vars(f);
            let inset: Vec<bool> = (0..rules.factor_size(f))
                .map(|x| {
                    vars.iter().all(|&j| {
                        let w = rules.var_value(j, x);
                        if j == i {
                            w == u
                        } else {
                            h.projections[j].region_of[w as usize] == Some(regions[j])
                        }
                    })
                })
                .collect();
            if inset.iter().all(|&b| b) {
                continue;
            }
            c = c.and(&rules.set_bdd(f, &inset));
        }
        c
    }

    /// The base contexts `c` of a subtask to `target` at `u`, without the
    /// states where putting `s^i = target` enters a goal state.
    pub fn exclude_goal_targets(&self, c: Bdd, i: usize, u: Value, target: Value) -> Bdd {
        if u != target && !c.is_false() {
            return c.and_not(&self.rules.goal_after_set(&c, i, target));
        }
        c
    }

    /// The slot of action `act` for variable `i` in region `region` over
    /// the contexts `c` (all with `s^i = u`).
    pub fn judge(
        &self,
        h: &Hierarchy,
        c: &Bdd,
        i: usize,
        u: Value,
        region: usize,
        act: usize,
    ) -> Slot {
        self.rules.ask();
        if c.is_false() {
            return Slot::Unseen;
        }
        let at = At {
            region_of: &h.projections[i].region_of,
            c,
            i,
            u,
            region,
            step: self.rules.compiled().model.step_reward,
        };
        match &self.rules.compiled().model.actions[act].kind {
            ActionKind::Move { object, .. } => self.judge_move(&at, act, *object),
            ActionKind::Rule { clauses } => self.judge_rule(&at, act, clauses),
        }
    }

    /// A move of `object`: another factor's object is allowed only where it
    /// cannot move; the subtask's own is judged at each of its cells.
    fn judge_move(&self, at: &At, act: usize, object: usize) -> Slot {
        let rules = self.rules;
        let cm = rules.compiled();
        let f = rules.object_factor(object);
        if !rules.factor_vars(f).contains(&at.i) {
            let stays = self.stays[act].as_ref().expect("a move");
            rules.ask();
            return if at.c.and_not(stays).is_false() {
                Slot::stay(at.u, at.step)
            } else {
                Slot::Barred
            };
        }
        let encoded = rules.factor_is_encoded(f);
        let cells = cm.model.grids[cm.model.objects[object].grid].cells();
        // A plain variable is its own factor: `C` fixes it to `u`.
        let xs = if encoded {
            rules.factor_values(at.c, f)
        } else {
            vec![at.u]
        };
        let mut slot = Slot::Unseen;
        for x in xs {
            let here = if !encoded && x >= cells {
                // Off the grid (an extra value): the move leaves it be.
                Slot::stay(at.u, at.step)
            } else {
                self.move_at(at, act, f, x)
            };
            if here == Slot::Barred {
                return Slot::Barred;
            }
            slot = slot.merge(here);
        }
        slot
    }

    /// The move `act` of factor `f`'s object from its value `x` (a cell).
    fn move_at(&self, at: &At, act: usize, f: usize, x: u32) -> Slot {
        let rules = self.rules;
        let mut dist = SmallVec::new();
        for (p, to) in rules.compiled().move_dist(act, x) {
            match to {
                Step::Blocked => add_mass(&mut dist, at.u, p),
                Step::Door => return Slot::Barred,
                Step::Cell(to) => {
                    let others_change = rules
                        .factor_vars(f)
                        .iter()
                        .any(|&j| j != at.i && rules.var_value(j, x) != rules.var_value(j, to));
                    let w = rules.var_value(at.i, to);
                    if others_change
                        || !at.in_region(w)
                        || rules.untolerated_after_move(at.c, f, x, to)
                    {
                        return Slot::Barred;
                    }
                    add_mass(&mut dist, w, p);
                }
            }
        }
        dist.sort_unstable_by_key(|e| e.0);
        Slot::Allowed {
            reward: at.step,
            dist,
        }
    }

    /// A rule: judged per case of its clauses that holds somewhere in the
    /// contexts (and the case where none holds, which stays).
    fn judge_rule(&self, at: &At, act: usize, clauses: &[Clause]) -> Slot {
        let cases = self.cases[act].as_ref().expect("a rule");
        let mut slot = Slot::Unseen;
        for (k, case) in cases.iter().enumerate() {
            let cc = at.c.and(case);
            self.rules.ask();
            if cc.is_false() {
                continue;
            }
            let here = match clauses.get(k) {
                None => Slot::stay(at.u, at.step),
                Some(clause) => self.clause_slot(at, &cc, clause),
            };
            if here == Slot::Barred {
                return Slot::Barred;
            }
            slot = slot.merge(here);
        }
        slot
    }

    /// One clause over the contexts `cc` where it is the one that holds.
    fn clause_slot(&self, at: &At, cc: &Bdd, clause: &Clause) -> Slot {
        let mut reward = 0.0;
        let mut dist = SmallVec::new();
        for e in clause.effects.iter().filter(|e| e.p > 0.0) {
            let Some(w) = self.effect_target(at, cc, e) else {
                return Slot::Barred;
            };
            reward += e.p * e.reward;
            add_mass(&mut dist, w, e.p);
        }
        dist.sort_unstable_by_key(|e| e.0);
        Slot::Allowed { reward, dist }
    }

    /// The value of `s^i` that effect `e` leaves over the contexts `cc`, or
    /// `None` where it bars the action: it changes another variable, leaves
    /// the region, steps into a goal that is not tolerated, or ends the
    /// episode outside a goal.
    fn effect_target(&self, at: &At, cc: &Bdd, e: &Effect) -> Option<Value> {
        let rules = self.rules;
        // The assignment, last one winning.
        let mut assign: SmallVec<[(usize, Value); 4]> = SmallVec::new();
        for &(var, val) in &e.assign {
            match assign.iter_mut().find(|x| x.0 == var) {
                Some(x) => x.1 = val,
                None => assign.push((var, val)),
            }
        }
        let (i, u) = (at.i, at.u);
        let mut w = u;
        for &(j, val) in &assign {
            if j == i {
                w = val;
                continue;
            }
            rules.ask();
            if !cc.and(&self.differs(j, val)).is_false() {
                return None;
            }
        }
        if !at.in_region(w) {
            return None;
        }
        // A step into a goal state is tolerated only into a tolerated goal.
        let untolerated = if w == u {
            rules.mk_false()
        } else {
            cc.and(&rules.untolerated_after_set(cc, i, w))
        };
        rules.ask();
        if !untolerated.is_false() {
            return None;
        }
        if e.terminate {
            // Ends the episode: tolerated only into a goal.
            let into_goal = if w == u {
                rules.mk_false()
            } else {
                rules.goal_after_set(cc, i, w)
            };
            rules.ask();
            if !cc.and_not(&into_goal).is_false() {
                return None;
            }
        }
        Some(w)
    }
}

/// Where one slot is judged: the contexts `c`, all with `s^i = u`, in
/// region `region` of variable `i`.
struct At<'h> {
    region_of: &'h [Option<usize>],
    c: &'h Bdd,
    i: usize,
    u: Value,
    region: usize,
    /// The domain's step reward.
    step: f64,
}

impl At<'_> {
    fn in_region(&self, w: Value) -> bool {
        self.region_of[w as usize] == Some(self.region)
    }
}
