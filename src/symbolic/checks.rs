//! The state checks answered from the rules' decision diagrams, on every
//! domain whatever its size: overlapping guards, goals that no state
//! satisfies, an empty start, and outcomes that leave an encoded object on
//! no cell. Each finding carries the first state that shows it, in the
//! order of the state index, so the diagnostics are the ones the
//! enumeration (`crate::check::check_states_by_enumeration`, the tests'
//! reference) gives where it can run.

use std::collections::{HashMap, HashSet};

use biodivine_lib_bdd::Bdd;

use super::Rules;
use crate::check::{show, Findings, Pending};
use crate::diagnostics::Error;
use crate::model::{ActionKind, Clause, Compiled, Placement, Value};

/// Runs the state checks on the compiled model from its rules; returns
/// their errors, after the warnings resolution and lowering found.
pub fn check_states(cm: &Compiled, pending: &Pending) -> Vec<Error> {
    let rules = Rules::new(cm);
    let found = findings(&rules, pending);
    let mut errors = pending.warnings.clone();
    found.report(&cm.model, pending, &mut errors);
    errors
}

/// An outcome that breaks an encoding: the first state showing it, then
/// (action, clause, outcome, object).
type Broken = (Vec<Value>, usize, usize, usize, usize);

fn findings(rules: &Rules<'_>, pending: &Pending) -> Findings {
    let model = &rules.compiled().model;
    let nt = rules.nt();
    let valid = nt.or(rules.goal());
    let first = |b: &Bdd| rules.first_state(b).map(|v| show(model, &v));
    let sum_examples = pending
        .sums
        .iter()
        .map(|s| first(&rules.cond(&s.guard).and(nt)))
        .collect();
    let goal_hit = model
        .goals
        .iter()
        .map(|g| !rules.cond(&g.cond).and(&valid).is_false())
        .collect();
    let start_found = !rules.cond(&model.start.cond).and(nt).is_false();
    let mut encodings = Encodings::new(rules);
    let mut overlaps = vec![None; model.actions.len()];
    let mut broken: Vec<Broken> = Vec::new();
    for (a, action) in model.actions.iter().enumerate() {
        let ActionKind::Rule { clauses } = &action.kind else {
            continue;
        };
        overlaps[a] = first_overlap(rules, clauses);
        for (c, clause) in clauses.iter().enumerate() {
            let mut within: Option<Bdd> = None;
            for (e, effect) in clause.effects.iter().enumerate() {
                if !encodings.touches(&effect.assign) {
                    continue;
                }
                let g = within.get_or_insert_with(|| rules.cond(&clause.guard).and(nt));
                if let Some((values, o)) = encodings.broken(g, &effect.assign) {
                    broken.push((values, a, c, e, o));
                }
            }
        }
    }
    // In the order the enumeration finds them: by state, then outcome.
    broken.sort_by(|x, y| (&x.0, x.1, x.2, x.3).cmp(&(&y.0, y.1, y.2, y.3)));
    let bad_seen = broken.iter().map(|b| (b.1, b.2, b.3)).collect();
    let bad_next = broken
        .into_iter()
        .map(|(values, a, c, e, o)| (a, c, e, o, show(model, &values)))
        .collect();
    Findings {
        sum_examples,
        goal_hit,
        start_found,
        overlaps,
        bad_next,
        bad_seen,
    }
}

/// The first non-terminal state where two guards of one action hold, with
/// the first two clauses that hold there. The lowered clauses of one
/// written clause (its cases, one run of clauses with the same span) are
/// disjoint by construction, so an action of one written clause has no
/// overlap, and otherwise each run is joined first, as a balanced tree of
/// disjunctions, and the runs are swept in order.
fn first_overlap(rules: &Rules<'_>, clauses: &[Clause]) -> Option<(usize, usize, String)> {
    let model = &rules.compiled().model;
    let mut runs = Vec::new();
    let mut start = 0;
    while start < clauses.len() {
        let span = clauses[start].span;
        let end = start
            + clauses[start..]
                .iter()
                .take_while(|c| c.span == span)
                .count();
        runs.push(start..end);
        start = end;
    }
    if runs.len() < 2 {
        return None;
    }
    let mut earlier = rules.mk_false();
    let mut overlap = rules.mk_false();
    for run in runs {
        let guards: Vec<Bdd> = clauses[run].iter().map(|c| rules.cond(&c.guard)).collect();
        let g = union(rules, &guards);
        overlap = overlap.or(&earlier.and(&g));
        earlier = earlier.or(&g);
    }
    let values = rules.first_state(&overlap.and(rules.nt()))?;
    let mut holds = clauses
        .iter()
        .enumerate()
        .filter(|(_, c)| c.guard.eval(model, values.as_slice()))
        .map(|(k, _)| k);
    let (a, b) = (holds.next()?, holds.next()?);
    Some((a, b, show(model, &values)))
}

/// The disjunction of `bdds`, joined pairwise so that each step joins
/// diagrams of about the same size.
fn union(rules: &Rules<'_>, bdds: &[Bdd]) -> Bdd {
    match bdds {
        [] => rules.mk_false(),
        [one] => one.clone(),
        _ => {
            let (left, right) = bdds.split_at(bdds.len() / 2);
            union(rules, left).or(&union(rules, right))
        }
    }
}

/// The encoded objects' codes, and per partial assignment the cells it
/// takes off every cell: built once per assignment.
struct Encodings<'r, 'a> {
    rules: &'r Rules<'a>,
    /// Per object: its encoded variables and the set of its codes (empty
    /// for a cell variable).
    objects: Vec<(Vec<usize>, HashSet<Vec<Value>>)>,
    /// Per (object, its assigned variables with their values): the cells
    /// from which the assignment leaves the object on no cell.
    broken_cells: HashMap<(usize, Vec<(usize, Value)>), Bdd>,
}

impl<'r, 'a> Encodings<'r, 'a> {
    fn new(rules: &'r Rules<'a>) -> Encodings<'r, 'a> {
        let objects = rules
            .compiled()
            .model
            .objects
            .iter()
            .map(|o| match &o.placement {
                Placement::Encoded { vars, codes } => {
                    (vars.clone(), codes.iter().cloned().collect())
                }
                Placement::CellVar { .. } => (Vec::new(), HashSet::new()),
            })
            .collect();
        Encodings {
            rules,
            objects,
            broken_cells: HashMap::new(),
        }
    }

    /// Whether `assign` sets a variable of an encoded object.
    fn touches(&self, assign: &[(usize, Value)]) -> bool {
        self.objects
            .iter()
            .any(|(vars, _)| assign.iter().any(|(v, _)| vars.contains(v)))
    }

    /// The first state within `guard` where `assign` leaves some encoded
    /// object on no cell, with the first such object there.
    fn broken(&mut self, guard: &Bdd, assign: &[(usize, Value)]) -> Option<(Vec<Value>, usize)> {
        let mut region = self.rules.mk_false();
        let mut touched = Vec::new();
        for o in 0..self.objects.len() {
            let (vars, _) = &self.objects[o];
            let set: Vec<(usize, Value)> = assign
                .iter()
                .copied()
                .filter(|(v, _)| vars.contains(v))
                .collect();
            if set.is_empty() {
                continue;
            }
            let cells = self.cells_broken_by(o, set);
            region = region.or(&guard.and(&cells));
            touched.push(o);
        }
        let values = self.rules.first_state(&region)?;
        let o = touched.into_iter().find(|&o| {
            let (vars, codes) = &self.objects[o];
            let code: Vec<Value> = vars
                .iter()
                .map(|&v| {
                    assign
                        .iter()
                        .rev()
                        .find(|a| a.0 == v)
                        .map_or(values[v], |a| a.1)
                })
                .collect();
            !codes.contains(&code)
        })?;
        Some((values, o))
    }

    /// The cells of object `o` from which setting its variables as `set`
    /// says leaves it on no cell.
    fn cells_broken_by(&mut self, o: usize, set: Vec<(usize, Value)>) -> Bdd {
        let rules = self.rules;
        let (vars, codes) = &self.objects[o];
        self.broken_cells
            .entry((o, set))
            .or_insert_with_key(|(_, set)| {
                let f = rules.object_factor(o);
                let size = rules.factor_size(f) as usize;
                let table = match &rules.factor(f).codes {
                    Some(t) => t,
                    None => return rules.mk_false(),
                };
                let inset: Vec<bool> = (0..size)
                    .map(|cell| {
                        let code: Vec<Value> = vars
                            .iter()
                            .enumerate()
                            .map(|(k, &v)| {
                                set.iter()
                                    .rev()
                                    .find(|a| a.0 == v)
                                    .map_or(table[cell][k], |a| a.1)
                            })
                            .collect();
                        !codes.contains(&code)
                    })
                    .collect();
                rules.set_bdd(f, &inset)
            })
            .clone()
    }
}
