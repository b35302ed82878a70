//! `action NAME: [when COND | else] OUTCOMES; …`: the clauses of an action,
//! their outcomes and assignments, and the action names (moves included),
//! each declared once.

use miette::SourceSpan;

use super::rules::{PreAssign, PreEffect};
use super::terms::Term;
use super::{source_text, value_name, Lowerer};
use crate::check::states::SumProblem;
use crate::diagnostics::Error;
use crate::model::{Action, ActionKind, Clause, Cond, Placement, VariableKind};
use crate::syntax::ast::{self, CmpOp};

impl Lowerer<'_> {
    /// The moves and actions, in the order written.
    pub(super) fn actions(&mut self) {
        let file = self.file;
        for item in &file.items {
            match item {
                ast::Item::Move(m) => self.move_decl(m),
                ast::Item::Action(a) => self.action_decl(a),
                _ => {}
            }
        }
    }

    /// Adds an action, unless one of its name exists.
    pub(super) fn add_action(&mut self, name: &str, span: SourceSpan, kind: ActionKind) {
        if let Some(&first) = self.action_spans.get(name) {
            self.errors.push(Error::DuplicateAction {
                name: name.to_string(),
                span,
                first,
            });
            return;
        }
        self.action_spans.insert(name.to_string(), span);
        self.out.actions.push(Action {
            name: name.to_string(),
            kind,
            span,
        });
    }

    fn action_decl(&mut self, a: &ast::ActionDecl) {
        let mut clauses = Vec::new();
        let mut spans = Vec::new();
        let mut ok = true;
        // The written guards so far, for `else`.
        let mut prior: Vec<Cond> = Vec::new();
        for (k, c) in a.clauses.iter().enumerate() {
            let guard = match (&c.guard, c.otherwise) {
                (Some(g), _) => self.cond(g),
                (None, Some(span)) => {
                    if k + 1 != a.clauses.len() {
                        // Only the last clause may be `else`: a misplaced one
                        // is reported and not lowered, so that its guard (the
                        // negation of every clause before it) is never built.
                        self.errors.push(Error::MisplacedElse { span });
                        ok = false;
                        continue;
                    }
                    Some(Cond::Not(Box::new(Cond::Or(std::mem::take(&mut prior)))))
                }
                (None, None) => Some(Cond::True),
            };
            if let Some(g) = &guard {
                prior.push(g.clone());
            }
            let span = c
                .guard
                .as_ref()
                .map_or(c.otherwise.unwrap_or(c.span), |g| g.span());
            match self.clause(&a.name.name, c, guard) {
                Some(lowered) => {
                    spans.extend(std::iter::repeat_n(span, lowered.len()));
                    clauses.extend(lowered);
                }
                None => ok = false,
            }
        }
        if ok {
            self.out
                .guard_spans
                .entry(a.name.name.clone())
                .or_insert(spans);
            self.add_action(&a.name.name, a.name.span, ActionKind::Rule { clauses });
        }
    }

    /// One written clause with its lowered guard, as lowered clauses.
    fn clause(
        &mut self,
        action: &str,
        c: &ast::ClauseDecl,
        guard: Option<Cond>,
    ) -> Option<Vec<Clause>> {
        let before = self.out.sums.len();
        let effects = self.pre_effects(action, c.span, &c.outcomes);
        let guard = guard?;
        if let Some(s) = self.out.sums.get_mut(before) {
            s.guard = guard.clone();
        }
        self.expand(guard, effects?, c.span)
    }

    /// The outcomes of a clause, checked, before lowering.
    pub(super) fn pre_effects(
        &mut self,
        action: &str,
        span: SourceSpan,
        outcomes: &[ast::Outcome],
    ) -> Option<Vec<PreEffect>> {
        let many = outcomes.len() > 1;
        let step = self.step();
        let mut effects = Vec::new();
        let mut ok = true;
        for o in outcomes {
            let p = match &o.prob {
                Some(p) => self.probability(p),
                None if many => {
                    self.errors.push(Error::MissingProbability { span: o.span });
                    None
                }
                None => Some(1.0),
            };
            let reward = match &o.reward {
                Some(r) if o.reward_total => self.num(r),
                Some(r) => self.num(r).map(|r| step + r),
                None => Some(step),
            };
            let assigns = self.assigns(o);
            match (p, reward, assigns) {
                (Some(p), Some(reward), Some(assigns)) => effects.push(PreEffect {
                    p,
                    assigns,
                    reward,
                    terminate: o.terminate,
                    span: o.span,
                }),
                _ => ok = false,
            }
        }
        if !ok {
            return None;
        }
        let sum: f64 = effects.iter().map(|e| e.p).sum();
        if (sum - 1.0).abs() > 1e-9 {
            let (first, last) = (outcomes.first(), outcomes.last());
            let span = match (first, last) {
                (Some(f), Some(l)) => {
                    let end = l.span.offset() + l.span.len();
                    SourceSpan::from((f.span.offset(), end - f.span.offset()))
                }
                _ => span,
            };
            self.out.sums.push(SumProblem {
                action: action.to_string(),
                guard: Cond::True,
                sum,
                span,
            });
        }
        Some(effects)
    }

    /// The assignments of one outcome, each target once; `None` if one
    /// failed (every one is checked).
    fn assigns(&mut self, o: &ast::Outcome) -> Option<Vec<PreAssign>> {
        let mut assigns: Vec<PreAssign> = Vec::new();
        let mut targets: Vec<(Term, SourceSpan)> = Vec::new();
        let mut ok = true;
        for a in &o.assigns {
            let Some(target) = self.assign_target(&a.var) else {
                ok = false;
                continue;
            };
            if let Some(&(_, first)) = targets.iter().find(|(t, _)| *t == target) {
                self.errors.push(Error::RepeatedInList {
                    name: a.var.name.clone(),
                    list: "outcome".to_string(),
                    span: a.var.span,
                    first,
                });
                ok = false;
                continue;
            }
            targets.push((target, a.var.span));
            match self.assign_value(target, &a.var, &a.value) {
                Some(x) => assigns.push(x),
                None => ok = false,
            }
        }
        ok.then_some(assigns)
    }

    /// What `VAR :=` assigns: a variable, or an encoded object's cell.
    fn assign_target(&mut self, name: &ast::Ident) -> Option<Term> {
        let s = self.scope;
        if let Some(&o) = s.object_index.get(&name.name) {
            if matches!(s.objects[o].placement, Placement::Encoded { .. }) {
                return Some(Term::Object(o));
            }
        }
        self.var_for(name).map(Term::Var)
    }

    /// The right of `target := VALUE`: a constant, a copy of another
    /// variable or object, or an expression over range variables.
    fn assign_value(
        &mut self,
        target: Term,
        name: &ast::Ident,
        value: &ast::ValueExpr,
    ) -> Option<PreAssign> {
        if let Some(source) = self
            .right_operand(Some(target), &name.name, value, true)
            .ok()?
        {
            return Some(PreAssign::Copy {
                target,
                source,
                span: value.span(),
            });
        }
        if let (ast::ValueExpr::Expr(e), None) = (value, value_name(value)) {
            let mut reads = Vec::new();
            if !self.expr_reads(e, &mut reads) {
                return None;
            }
            if !reads.is_empty() {
                return self.compute(target, name, e, reads);
            }
        }
        match target {
            Term::Var(var) => self
                .value(var, value)
                .map(|x| PreAssign::Const(vec![(var, x)])),
            Term::Object(o) => {
                let cell = match self.object_at(o, name, CmpOp::Eq, value, value.span())? {
                    Cond::At { cell, .. } => cell,
                    _ => return None,
                };
                Some(PreAssign::Const(self.scope.place(o, cell)))
            }
        }
    }

    /// `target := EXPR` where the expression reads the range variables
    /// `reads`: only a range variable takes a number.
    fn compute(
        &mut self,
        target: Term,
        name: &ast::Ident,
        e: &ast::Expr,
        reads: Vec<usize>,
    ) -> Option<PreAssign> {
        let s = self.scope;
        match target {
            Term::Var(var) if matches!(s.vars[var].kind, VariableKind::Range { .. }) => {
                Some(PreAssign::Compute {
                    var,
                    expr: e.clone(),
                    reads,
                })
            }
            Term::Var(var) => {
                self.errors.push(Error::NotANumber {
                    name: name.name.clone(),
                    domain: s.describe_domain(var),
                    span: e.span,
                });
                None
            }
            Term::Object(o) => {
                let grid = &s.grids[s.objects[o].grid];
                self.errors.push(Error::ValueOutOfDomain {
                    var: name.name.clone(),
                    value: source_text(e),
                    domain: format!("a cell of grid `{}`: `(x, y)` or a landmark", grid.name),
                    span: e.span,
                });
                None
            }
        }
    }
}
