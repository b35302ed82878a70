//! The checks that look at states, by enumeration: the reference for the
//! same checks answered from the rules (`crate::symbolic::check_states`).
//! They run on the compiled model over every valid state of the product,
//! when it has at most [`super::ENUMERATION_LIMIT`] states; above that they
//! are skipped with the warning `porl::checks_skipped`.
//!
//! Overlapping guards and outcomes that break an encoding only matter where
//! an action can be taken, so terminal (goal) states are not checked for
//! them.

use std::collections::{HashMap, HashSet};

use miette::SourceSpan;

use super::ENUMERATION_LIMIT;
use crate::diagnostics::Error;
use crate::model::{ActionKind, Compiled, Cond, Model, Placement, Value, EVALUATION_BUDGET};

/// What lowering leaves for the state checks: the facts they need that the
/// model does not keep.
pub struct Pending {
    /// The warnings resolution and lowering found (`porl::value_shadows_name`).
    pub(crate) warnings: Vec<Error>,
    /// Clauses whose outcome probabilities do not sum to 1.
    pub(crate) sums: Vec<SumProblem>,
    /// Per rule action: the span of each clause's guard.
    pub(crate) guard_spans: HashMap<String, Vec<SourceSpan>>,
    /// The domain's name, where a warning about the whole file points.
    pub(crate) domain_span: SourceSpan,
}

/// Clause outcomes whose probabilities do not sum to 1, found while lowering.
pub struct SumProblem {
    pub action: String,
    pub guard: Cond,
    pub sum: f64,
    pub span: SourceSpan,
}

impl SumProblem {
    fn error(&self, state: String) -> Error {
        Error::ProbabilitySum {
            action: self.action.clone(),
            sum: (self.sum * 1e9).round() / 1e9,
            state,
            span: self.span,
        }
    }
}

/// Reports the sum problems without an example state.
pub fn report_sums(sums: &[SumProblem], errors: &mut Vec<Error>) {
    for s in sums {
        errors.push(s.error("any state where it applies".to_string()));
    }
}

/// Runs the state checks on the compiled model by enumerating its states;
/// returns their errors and warnings. `porl::compile` answers the same
/// checks from the rules' decision diagrams on every domain
/// (`crate::symbolic::check_states`); this is the tests' reference, and
/// above [`ENUMERATION_LIMIT`] states it skips them with
/// `porl::checks_skipped`.
pub fn check_states_by_enumeration(cm: &Compiled, pending: &Pending) -> Vec<Error> {
    let mut errors = pending.warnings.clone();
    if let Some(reason) = skip_reason(cm, &pending.sums) {
        report_sums(&pending.sums, &mut errors);
        errors.push(Error::ChecksSkipped {
            reason,
            help: format!(
                "not checked: overlapping guards, goals that no state satisfies, an empty \
                 start, outcomes that break an encoding; they run when the product has at \
                 most {} states and testing the conditions in all of them evaluates at most \
                 {} condition nodes",
                super::group(ENUMERATION_LIMIT),
                super::group(EVALUATION_BUDGET)
            ),
            size: super::group(cm.space.len()),
            span: pending.domain_span,
        });
        return errors;
    }
    let found = Findings::scan(cm, &pending.sums);
    found.report(&cm.model, pending, &mut errors);
    errors
}

/// Why the states are not enumerated: too many of them, or too many
/// condition nodes to test in them all; `None` when they are.
fn skip_reason(cm: &Compiled, sums: &[SumProblem]) -> Option<String> {
    let (model, space) = (&cm.model, &cm.space);
    // What one state costs: every goal, the start, every guard.
    let nodes: u128 = model
        .goals
        .iter()
        .map(|g| &g.cond)
        .chain([&model.start.cond])
        .chain(sums.iter().map(|s| &s.guard))
        .chain(model.actions.iter().flat_map(|a| match &a.kind {
            ActionKind::Rule { clauses } => clauses.iter().map(|c| &c.guard).collect(),
            ActionKind::Move { .. } => Vec::new(),
        }))
        .map(|c| u128::from(c.size()))
        .sum::<u128>()
        + effects_work(model);
    let work = space.len().saturating_mul(nodes);
    if space.len() > ENUMERATION_LIMIT {
        Some(format!(
            "the product of the domains has {} states, more than {}",
            super::group(space.len()),
            super::group(ENUMERATION_LIMIT)
        ))
    } else if work > EVALUATION_BUDGET {
        Some(format!(
            "testing the conditions in all {} states means evaluating {} condition nodes, \
             more than {}",
            super::group(space.len()),
            super::group(work),
            super::group(EVALUATION_BUDGET)
        ))
    } else {
        None
    }
}

/// What the state checks found, each with the first state (in the order of
/// the state index) that shows it: by enumeration here, or from the rules
/// (`crate::symbolic::check_states`).
pub(crate) struct Findings {
    /// Per sum problem: a state where its clause applies.
    pub(crate) sum_examples: Vec<Option<String>>,
    /// Per goal: whether some state satisfies it.
    pub(crate) goal_hit: Vec<bool>,
    pub(crate) start_found: bool,
    /// Per rule action: the first overlap found.
    pub(crate) overlaps: Vec<Option<(usize, usize, String)>>,
    /// (action, clause, effect, object, state): an outcome that leaves an
    /// encoded object on no cell, once per outcome, in the order of the
    /// states that show them, then of the outcomes.
    pub(crate) bad_next: Vec<(usize, usize, usize, usize, String)>,
    /// The (action, clause, effect) of `bad_next`.
    pub(crate) bad_seen: HashSet<(usize, usize, usize)>,
}

impl Findings {
    /// Tests every valid state of the product (at most
    /// [`ENUMERATION_LIMIT`], checked by the caller).
    fn scan(cm: &Compiled, sums: &[SumProblem]) -> Findings {
        let (model, space) = (&cm.model, &cm.space);
        let mut found = Findings {
            sum_examples: vec![None; sums.len()],
            goal_hit: vec![false; model.goals.len()],
            start_found: false,
            overlaps: vec![None; model.actions.len()],
            bad_next: Vec::new(),
            bad_seen: HashSet::new(),
        };
        let encoded: Vec<bool> = (0..model.vars.len())
            .map(|v| {
                model.objects.iter().any(|o| match &o.placement {
                    Placement::Encoded { vars, .. } => vars.contains(&v),
                    Placement::CellVar { .. } => false,
                })
            })
            .collect();
        let mut values: Vec<Value> = vec![0; model.vars.len()];
        let mut scratch = Scratch {
            next: vec![0; model.vars.len()],
            holds: Vec::new(),
        };
        // At most ENUMERATION_LIMIT, checked by the caller.
        let len = space.len() as u64;
        for state in 0..len {
            space.decode(state, &mut values);
            if !cm.is_valid_values(values.as_slice()) {
                continue;
            }
            let mut terminal = false;
            for (g, goal) in model.goals.iter().enumerate() {
                if goal.cond.eval(model, values.as_slice()) {
                    found.goal_hit[g] = true;
                    terminal = true;
                }
            }
            if terminal {
                continue;
            }
            if !found.start_found && model.start.cond.eval(model, values.as_slice()) {
                found.start_found = true;
            }
            for (s, sum) in sums.iter().enumerate() {
                if found.sum_examples[s].is_none() && sum.guard.eval(model, values.as_slice()) {
                    found.sum_examples[s] = Some(show(model, &values));
                }
            }
            for a in 0..model.actions.len() {
                found.action(cm, a, &values, &encoded, &mut scratch);
            }
        }
        found
    }

    /// Tests rule action `a` in a non-terminal state: two guards that hold,
    /// and outcomes that leave an encoded object on no cell.
    fn action(
        &mut self,
        cm: &Compiled,
        a: usize,
        values: &[Value],
        encoded: &[bool],
        scratch: &mut Scratch,
    ) {
        let model = &cm.model;
        let ActionKind::Rule { clauses } = &model.actions[a].kind else {
            return;
        };
        let Scratch { next, holds } = scratch;
        holds.clear();
        for (c, clause) in clauses.iter().enumerate() {
            if clause.guard.eval(model, values) {
                holds.push(c);
            }
        }
        if let [first, second, ..] = holds[..] {
            if self.overlaps[a].is_none() {
                self.overlaps[a] = Some((first, second, show(model, values)));
            }
        }
        for &c in holds.iter() {
            for (e, effect) in clauses[c].effects.iter().enumerate() {
                if !effect.assign.iter().any(|&(v, _)| encoded[v]) {
                    continue;
                }
                if self.bad_seen.contains(&(a, c, e)) {
                    continue;
                }
                next.copy_from_slice(values);
                for &(v, x) in &effect.assign {
                    next[v] = x;
                }
                if let Some(o) = (0..model.objects.len()).find(|&o| {
                    matches!(model.objects[o].placement, Placement::Encoded { .. })
                        && cm.cell_of(o, next.as_slice()).is_none()
                }) {
                    self.bad_seen.insert((a, c, e));
                    self.bad_next.push((a, c, e, o, show(model, values)));
                }
            }
        }
    }

    /// The errors of what was found, in order: sums, overlaps, bad next
    /// states, unsatisfiable goals, an empty start.
    pub(crate) fn report(self, model: &Model, pending: &Pending, errors: &mut Vec<Error>) {
        for (s, sum) in pending.sums.iter().enumerate() {
            let example = self.sum_examples[s]
                .clone()
                .unwrap_or_else(|| "none: the clause never applies".to_string());
            errors.push(sum.error(example));
        }
        for (a, overlap) in self.overlaps.into_iter().enumerate() {
            let (Some((first, second, state)), ActionKind::Rule { clauses }) =
                (overlap, &model.actions[a].kind)
            else {
                continue;
            };
            let name = &model.actions[a].name;
            let guard = |c: usize| {
                pending
                    .guard_spans
                    .get(name)
                    .and_then(|spans| spans.get(c))
                    .copied()
                    .unwrap_or(clauses[c].span)
            };
            errors.push(Error::OverlappingGuards {
                action: name.clone(),
                state,
                span: guard(first),
                other: guard(second),
            });
        }
        for (a, c, e, o, state) in self.bad_next {
            if let ActionKind::Rule { clauses } = &model.actions[a].kind {
                errors.push(Error::InvalidNextState {
                    action: model.actions[a].name.clone(),
                    object: model.objects[o].name.clone(),
                    state,
                    span: clauses[c].effects[e].span,
                });
            }
        }
        for (g, goal) in model.goals.iter().enumerate() {
            if !self.goal_hit[g] {
                errors.push(Error::UnsatisfiableGoal { span: goal.span });
            }
        }
        if !self.start_found {
            errors.push(Error::NoStartState {
                span: model.start.span,
            });
        }
    }
}

/// Buffers the enumeration reuses from state to state.
struct Scratch {
    /// The state after an outcome.
    next: Vec<Value>,
    /// The clauses whose guard holds.
    holds: Vec<usize>,
}

/// What testing the outcomes of every clause against the encodings costs in
/// one state, at most: each effect against each object.
fn effects_work(model: &Model) -> u128 {
    let effects: usize = model
        .actions
        .iter()
        .map(|a| match &a.kind {
            ActionKind::Rule { clauses } => clauses.iter().map(|c| c.effects.len()).sum(),
            ActionKind::Move { .. } => 0,
        })
        .sum();
    (effects as u128).saturating_mul(model.objects.len().max(1) as u128)
}

/// A state for messages: `{x=3, y=4}`.
pub(crate) fn show(model: &Model, values: &[Value]) -> String {
    let parts: Vec<String> = model
        .vars
        .iter()
        .zip(values)
        .map(|(v, &x)| {
            format!(
                "{}={}",
                v.name,
                v.labels.get(x as usize).map_or("?", |s| s.as_str())
            )
        })
        .collect();
    format!("{{{}}}", parts.join(", "))
}
