//! Lowering of the constructs that read other variables: comparisons
//! between variables, assignments from variables and expressions, and
//! moves with `into` rules.
//!
//! Each is lowered to guarded clauses whose effects assign constants, the
//! one form of a rule that every later stage reads (the exact model, the
//! sampler, the decision diagrams of discovery, the PRISM export). A clause
//! whose outcomes read variables is split into one clause per combination
//! of the values they read (a *case*), each guarded by the clause's guard
//! and that combination; cases the guard rules out on the values of the
//! case alone are dropped, and so are cases no state has (an encoded
//! object and one of its own variables, both read, disagreeing). The cases
//! of one clause are disjoint, so the lowered clauses of an action never
//! overlap where the written ones do not.

use std::collections::HashMap;

use miette::SourceSpan;

use super::{group, quote_list, Lowerer};
use crate::diagnostics::Error;
use crate::model::{Clause, CmpOp, Cond, Dir, Effect, Placement, Slip, Step, Value, VariableKind};
use crate::syntax::ast;

/// The most cases one clause (or one cell of a move with `into` rules) may
/// lower to.
pub const MAX_CASES: u64 = 1 << 16;

/// The most clauses all lowered constructs together may produce.
pub const MAX_LOWERED: u64 = 1 << 21;

/// An operand that takes one of a finite list of labelled values: a
/// variable (a cell variable included), or an object encoded by range
/// variables (its values are the cells of its grid).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Term {
    Var(usize),
    Object(usize),
}

/// An assignment of an outcome before lowering.
#[derive(Clone, Debug)]
pub(super) enum PreAssign {
    /// Constant values: one pair, or an encoded object's whole code.
    Const(Vec<(usize, Value)>),
    /// `target := source`: the value of `source` with the same label.
    Copy {
        target: Term,
        source: Term,
        span: SourceSpan,
    },
    /// `var := EXPR` over range variables, clamped to `var`'s domain.
    Compute {
        var: usize,
        expr: ast::Expr,
        reads: Vec<usize>,
    },
}

/// An outcome before lowering; `reward` is the step's whole reward.
#[derive(Clone, Debug)]
pub(super) struct PreEffect {
    pub p: f64,
    pub assigns: Vec<PreAssign>,
    pub reward: f64,
    pub terminate: bool,
    pub span: SourceSpan,
}

/// A move's `into` rule, resolved for one object.
pub(super) struct EntryRule {
    /// Per cell of the object's grid: does the rule apply to a move into it?
    pub cells: Vec<bool>,
    /// Tested on the state before the move.
    pub guard: Cond,
    /// `None` for `blocked`.
    pub body: Option<Vec<PreEffect>>,
    pub span: SourceSpan,
}

impl Lowerer<'_> {
    /// The operand a name refers to, if it is a variable or an object.
    pub(super) fn term_of(&self, name: &str) -> Option<Term> {
        if let Some(&o) = self.object_index.get(name) {
            return Some(match &self.objects[o].placement {
                Placement::Encoded { .. } => Term::Object(o),
                Placement::CellVar { var } => Term::Var(*var),
            });
        }
        self.var_index.get(name).map(|&v| Term::Var(v))
    }

    pub(super) fn term_name(&self, t: Term) -> String {
        match t {
            Term::Var(v) => self.vars[v].name.clone(),
            Term::Object(o) => self.objects[o].name.clone(),
        }
    }

    /// The label of every value of a term, in value order.
    fn term_labels(&self, t: Term) -> Vec<String> {
        match t {
            Term::Var(v) => self.vars[v].labels.clone(),
            Term::Object(o) => {
                let grid = &self.grids[self.objects[o].grid].grid;
                (0..grid.cells())
                    .map(|c| match &grid.landmarks[c as usize] {
                        Some(name) => name.clone(),
                        None => {
                            let (x, y) = grid.coords(c);
                            format!("({x},{y})")
                        }
                    })
                    .collect()
            }
        }
    }

    fn term_size(&self, t: Term) -> u64 {
        match t {
            Term::Var(v) => self.vars[v].labels.len() as u64,
            Term::Object(o) => u64::from(self.grids[self.objects[o].grid].grid.cells()),
        }
    }

    /// The condition that term `t` takes its value `k`.
    fn term_is(&self, t: Term, k: u32) -> Cond {
        match t {
            Term::Var(var) => Cond::Cmp {
                var,
                op: CmpOp::Eq,
                value: k,
            },
            Term::Object(object) => Cond::At { object, cell: k },
        }
    }

    /// Whether `name` is a value of term `t`: one of its named values or
    /// extras, or a landmark or set of its grid.
    pub(super) fn is_value_of(&self, t: Term, name: &str) -> bool {
        let grid = match t {
            Term::Var(v) => {
                if self.var_names[v].contains_key(name) {
                    return true;
                }
                match self.vars[v].kind {
                    VariableKind::Cell { grid, .. } => Some(grid),
                    _ => None,
                }
            }
            Term::Object(o) => Some(self.objects[o].grid),
        };
        grid.is_some_and(|g| {
            self.landmarks.get(name).is_some_and(|l| l.0 == g)
                || self.sets.get(name).is_some_and(|s| s.0 == g)
        })
    }

    /// The operand the right of `left_name OP NAME` or `left_name := NAME`
    /// names, when it is a variable or an object: `Ok(None)` when it is
    /// neither, an error (pushed) when it is also a value of the left side
    /// or a set of cells where one cell is meant.
    pub(super) fn right_operand(
        &mut self,
        left: Option<Term>,
        left_name: &str,
        value: &ast::ValueExpr,
    ) -> Result<Option<Term>, ()> {
        let Some(n) = super::value_name(value) else {
            return Ok(None);
        };
        if let (Some(a), Some(b)) = (left, self.term_of(&n.name)) {
            if self.is_value_of(a, &n.name) {
                self.errors.push(Error::AmbiguousName {
                    name: n.name.clone(),
                    var: left_name.to_string(),
                    other: "variable".to_string(),
                    span: n.span,
                });
                return Err(());
            }
            return Ok(Some(b));
        }
        if let Some((_, cells)) = self.sets.get(&n.name) {
            self.errors.push(Error::SetAsValue {
                name: n.name.clone(),
                var: left_name.to_string(),
                count: cells.len(),
                span: n.span,
            });
            return Err(());
        }
        Ok(None)
    }

    /// `a OP b` between two operands: equal when their values have the
    /// same label; ordered only between range variables, by integer.
    pub(super) fn compare_terms(
        &mut self,
        a: Term,
        op: CmpOp,
        b: Term,
        span: SourceSpan,
    ) -> Option<Cond> {
        let (an, bn) = (self.term_name(a), self.term_name(b));
        let range = |l: &Self, t: Term| match t {
            Term::Var(v) => match l.vars[v].kind {
                VariableKind::Range { lo } => Some((v, lo, l.vars[v].labels.len() as i64)),
                _ => None,
            },
            Term::Object(_) => None,
        };
        let size = self.term_size(a).saturating_mul(self.term_size(b));
        if size > MAX_CASES {
            self.errors.push(Error::TooManyCases {
                what: format!("comparing `{an}` with `{bn}`"),
                count: group(u128::from(size)),
                limit: group(u128::from(MAX_CASES)),
                span,
            });
            return None;
        }
        if !matches!(op, CmpOp::Eq | CmpOp::Ne) {
            let (Some((va, lo_a, n_a)), Some((vb, lo_b, n_b))) = (range(self, a), range(self, b))
            else {
                self.errors.push(Error::Incomparable {
                    left: an,
                    right: bn,
                    why: "only range variables are ordered".to_string(),
                    span,
                });
                return None;
            };
            let alts = (0..n_b)
                .map(|j| {
                    Cond::And(vec![
                        Cond::Cmp {
                            var: vb,
                            op: CmpOp::Eq,
                            value: j as Value,
                        },
                        cmp_const(va, lo_a, n_a, op, lo_b + j),
                    ])
                })
                .collect();
            return Some(Cond::Or(alts));
        }
        let bl = self.term_labels(b);
        let index: HashMap<&str, u32> = bl
            .iter()
            .enumerate()
            .map(|(k, l)| (l.as_str(), k as u32))
            .collect();
        let mut alts = Vec::new();
        for (i, label) in self.term_labels(a).iter().enumerate() {
            if let Some(&j) = index.get(label.as_str()) {
                alts.push(Cond::And(vec![
                    self.term_is(a, i as u32),
                    self.term_is(b, j),
                ]));
            }
        }
        if alts.is_empty() {
            self.errors.push(Error::Incomparable {
                left: an,
                right: bn,
                why: "no value of one has the name of a value of the other".to_string(),
                span,
            });
            return None;
        }
        let eq = Cond::Or(alts);
        Some(if op == CmpOp::Ne {
            Cond::Not(Box::new(eq))
        } else {
            eq
        })
    }

    /// The range variables an expression reads, or an error for a name that
    /// is a variable without integer values.
    pub(super) fn expr_reads(&mut self, e: &ast::Expr, out: &mut Vec<usize>) -> bool {
        let mut ok = true;
        let mut stack = vec![e];
        let mut bools: Vec<&ast::BoolExpr> = Vec::new();
        while !stack.is_empty() || !bools.is_empty() {
            if let Some(b) = bools.pop() {
                match b {
                    ast::BoolExpr::Cmp(_, x, y) => {
                        stack.push(x);
                        stack.push(y);
                    }
                    ast::BoolExpr::And(ps) | ast::BoolExpr::Or(ps) => bools.extend(ps),
                    ast::BoolExpr::Not(inner) => bools.push(inner),
                }
                continue;
            }
            let Some(e) = stack.pop() else { break };
            match &e.kind {
                ast::ExprKind::Name(id) => {
                    if let Some(&v) = self.var_index.get(&id.name) {
                        if matches!(self.vars[v].kind, VariableKind::Range { .. }) {
                            if !out.contains(&v) {
                                out.push(v);
                            }
                        } else {
                            self.errors.push(Error::NotANumber {
                                name: id.name.clone(),
                                domain: self.describe_domain(v),
                                span: id.span,
                            });
                            ok = false;
                        }
                    }
                }
                ast::ExprKind::Num(_) | ast::ExprKind::Col | ast::ExprKind::Row => {}
                ast::ExprKind::Neg(inner) => stack.push(inner),
                ast::ExprKind::Chain(first, rest) => {
                    stack.push(first);
                    stack.extend(rest.iter().map(|(_, x)| x));
                }
                ast::ExprKind::If(test, then, other) => {
                    bools.push(test);
                    stack.push(then);
                    stack.push(other);
                }
            }
        }
        out.sort_unstable();
        ok
    }

    /// Where an object on `cell` puts its variables.
    pub(super) fn place(&self, object: usize, cell: u32) -> Vec<(usize, Value)> {
        match &self.objects[object].placement {
            Placement::CellVar { var } => vec![(*var, cell)],
            Placement::Encoded { vars, codes } => vars
                .iter()
                .copied()
                .zip(codes[cell as usize].iter().copied())
                .collect(),
        }
    }

    /// Counts `n` more lowered clauses; false (with the error, once) past
    /// [`MAX_LOWERED`].
    fn count_lowered(&mut self, n: u64, span: SourceSpan) -> bool {
        self.lowered = self.lowered.saturating_add(n);
        if self.lowered > MAX_LOWERED {
            if !self.lowered_reported {
                self.lowered_reported = true;
                self.errors.push(Error::TooManyCases {
                    what: "the domain's lowered rules".to_string(),
                    count: group(u128::from(self.lowered)),
                    limit: group(u128::from(MAX_LOWERED)),
                    span,
                });
            }
            return false;
        }
        true
    }

    /// The clauses of one written clause: `guard` with outcomes `effects`,
    /// split into one clause per case of the values the outcomes read.
    pub(super) fn expand(
        &mut self,
        guard: Cond,
        effects: Vec<PreEffect>,
        span: SourceSpan,
    ) -> Option<Vec<Clause>> {
        let mut dims: Vec<Term> = Vec::new();
        for e in &effects {
            for a in &e.assigns {
                match a {
                    PreAssign::Const(_) => {}
                    PreAssign::Copy { source, .. } => {
                        if !dims.contains(source) {
                            dims.push(*source);
                        }
                    }
                    PreAssign::Compute { reads, .. } => {
                        for &v in reads {
                            if !dims.contains(&Term::Var(v)) {
                                dims.push(Term::Var(v));
                            }
                        }
                    }
                }
            }
        }
        if dims.is_empty() {
            if !self.count_lowered(1, span) {
                return None;
            }
            let effects = effects
                .into_iter()
                .map(|e| Effect {
                    p: e.p,
                    assign: e
                        .assigns
                        .into_iter()
                        .flat_map(|a| match a {
                            PreAssign::Const(pairs) => pairs,
                            _ => Vec::new(),
                        })
                        .collect(),
                    reward: e.reward,
                    terminate: e.terminate,
                    span: e.span,
                })
                .collect();
            return Some(vec![Clause {
                guard,
                effects,
                span,
            }]);
        }
        let sizes: Vec<u64> = dims.iter().map(|&t| self.term_size(t)).collect();
        let count = sizes
            .iter()
            .try_fold(1u64, |acc, &n| acc.checked_mul(n))
            .unwrap_or(u64::MAX);
        if count > MAX_CASES {
            let names: Vec<String> = dims.iter().map(|&t| self.term_name(t)).collect();
            self.errors.push(Error::TooManyCases {
                what: format!("reading {}", quote_list(&names)),
                count: group(u128::from(count)),
                limit: group(u128::from(MAX_CASES)),
                span,
            });
            return None;
        }
        let mut clauses = Vec::new();
        let mut combo = vec![0u32; dims.len()];
        let mut reported = false;
        'cases: loop {
            let known: Vec<(Term, u32)> = dims.iter().copied().zip(combo.iter().copied()).collect();
            // A case that no state has (an object and one of its encoded
            // variables, both read, disagreeing) is dropped, unresolved.
            let holds = if self.consistent(&known) {
                self.eval3(&guard, &known)
            } else {
                Some(false)
            };
            if holds != Some(false) {
                let mut lowered = Vec::with_capacity(effects.len());
                let mut ok = true;
                for e in &effects {
                    let mut assign = Vec::new();
                    for a in &e.assigns {
                        match self.resolve(a, &known) {
                            Ok(pairs) => assign.extend(pairs),
                            Err(err) => {
                                if !reported {
                                    self.errors.extend(err);
                                    reported = true;
                                }
                                ok = false;
                            }
                        }
                    }
                    lowered.push(Effect {
                        p: e.p,
                        assign,
                        reward: e.reward,
                        terminate: e.terminate,
                        span: e.span,
                    });
                }
                if ok {
                    let mut parts: Vec<Cond> =
                        known.iter().map(|&(t, k)| self.term_is(t, k)).collect();
                    if holds != Some(true) {
                        parts.insert(0, guard.clone());
                    }
                    clauses.push(Clause {
                        guard: Cond::And(parts),
                        effects: lowered,
                        span,
                    });
                }
            }
            // The next combination, last dimension fastest.
            for d in (0..dims.len()).rev() {
                combo[d] += 1;
                if u64::from(combo[d]) < sizes[d] {
                    continue 'cases;
                }
                combo[d] = 0;
            }
            break;
        }
        if reported {
            return None;
        }
        if !self.count_lowered(clauses.len() as u64, span) {
            return None;
        }
        Some(clauses)
    }

    /// The constant pairs of one assignment in a case.
    fn resolve(
        &self,
        a: &PreAssign,
        known: &[(Term, u32)],
    ) -> Result<Vec<(usize, Value)>, Vec<Error>> {
        let value_of = |t: Term| known.iter().find(|k| k.0 == t).map(|k| k.1);
        match a {
            PreAssign::Const(pairs) => Ok(pairs.clone()),
            PreAssign::Copy {
                target,
                source,
                span,
            } => {
                let k = value_of(*source).unwrap_or(0);
                let label = &self.term_labels(*source)[k as usize];
                let to = self
                    .term_labels(*target)
                    .iter()
                    .position(|l| l == label)
                    .map(|i| i as u32);
                match (to, *target) {
                    (Some(i), Term::Var(v)) => Ok(vec![(v, i)]),
                    (Some(i), Term::Object(o)) => Ok(self.place(o, i)),
                    (None, _) => {
                        let (tn, sn) = (self.term_name(*target), self.term_name(*source));
                        let domain = match *target {
                            Term::Var(v) => self.describe_domain(v),
                            Term::Object(o) => format!(
                                "a cell of grid `{}`",
                                self.grids[self.objects[o].grid].grid.name
                            ),
                        };
                        Err(vec![Error::ValueOutOfDomain {
                            var: tn,
                            value: label.clone(),
                            domain: format!(
                                "{domain}; guard the clause so that `{sn}` cannot be `{label}` here"
                            ),
                            span: *span,
                        }])
                    }
                }
            }
            PreAssign::Compute { var, expr, reads } => {
                let mut env = self.env.clone();
                for &r in reads {
                    let VariableKind::Range { lo } = self.vars[r].kind else {
                        continue;
                    };
                    let k = value_of(Term::Var(r)).unwrap_or(0);
                    env.define(
                        &self.vars[r].name,
                        Some((lo + i64::from(k)) as f64),
                        expr.span,
                    );
                }
                let v = env.int(expr)?;
                let VariableKind::Range { lo } = self.vars[*var].kind else {
                    return Ok(Vec::new());
                };
                let hi = lo + self.vars[*var].labels.len() as i64 - 1;
                Ok(vec![(*var, (v.clamp(lo, hi) - lo) as Value)])
            }
        }
    }

    /// Whether some state has the values of a case: an encoded object read
    /// whole and one of its variables read alone agree.
    fn consistent(&self, known: &[(Term, u32)]) -> bool {
        known.iter().all(|&(t, k)| {
            let Term::Object(o) = t else { return true };
            let Placement::Encoded { vars, codes } = &self.objects[o].placement else {
                return true;
            };
            vars.iter().zip(&codes[k as usize]).all(|(&v, &x)| {
                known
                    .iter()
                    .all(|&(u, value)| u != Term::Var(v) || value == x)
            })
        })
    }

    /// The value of `cond` where only the values in `known` are known:
    /// `None` when it depends on others.
    pub(super) fn eval3(&self, cond: &Cond, known: &[(Term, u32)]) -> Option<bool> {
        let var_value = |var: usize| -> Option<Value> {
            for &(t, k) in known {
                match t {
                    Term::Var(v) if v == var => return Some(k),
                    Term::Object(o) => {
                        if let Placement::Encoded { vars, codes } = &self.objects[o].placement {
                            if let Some(i) = vars.iter().position(|&x| x == var) {
                                return Some(codes[k as usize][i]);
                            }
                        }
                    }
                    Term::Var(_) => {}
                }
            }
            None
        };
        match cond {
            Cond::True => Some(true),
            Cond::Cmp { var, op, value } => var_value(*var).map(|x| op.holds(x, *value)),
            Cond::In { var, values } => var_value(*var).map(|x| values.contains(&x)),
            Cond::At { object, cell } => {
                if let Some(&(_, k)) = known.iter().find(|k| k.0 == Term::Object(*object)) {
                    return Some(k == *cell);
                }
                match &self.objects[*object].placement {
                    Placement::CellVar { var } => var_value(*var).map(|x| x == *cell),
                    Placement::Encoded { vars, codes } => {
                        let code: Option<Vec<Value>> = vars.iter().map(|&v| var_value(v)).collect();
                        code.map(|c| c == codes[*cell as usize])
                    }
                }
            }
            Cond::And(parts) => {
                let mut all = Some(true);
                for p in parts {
                    match self.eval3(p, known) {
                        Some(false) => return Some(false),
                        None => all = None,
                        Some(true) => {}
                    }
                }
                all
            }
            Cond::Or(parts) => {
                let mut any = Some(false);
                for p in parts {
                    match self.eval3(p, known) {
                        Some(true) => return Some(true),
                        None => any = None,
                        Some(false) => {}
                    }
                }
                any
            }
            Cond::Not(inner) => self.eval3(inner, known).map(|b| !b),
        }
    }

    /// The clauses of a move of `object` in `dir` with `into` rules: per
    /// cell the object can stand on, and per truth value of the guards of
    /// the rules its slips can reach, one clause whose outcomes are the
    /// plain moves, the blocked ones and the rules' outcomes.
    pub(super) fn move_clauses(
        &mut self,
        object: usize,
        dir: Dir,
        slip: Slip,
        rules: &[EntryRule],
        span: SourceSpan,
    ) -> Option<Vec<Clause>> {
        let g = self.objects[object].grid;
        let cells = self.grids[g].grid.cells();
        let choices = slip.choices(dir);
        let step = self.step_reward.map_or(0.0, |r| r.0);
        let mut clauses = Vec::new();
        let mut ok = true;
        for c in 0..cells {
            let steps = self.grids[g].grid.steps[c as usize];
            let targets: Vec<(f64, Step)> = choices
                .iter()
                .map(|&(p, d)| (p, d.map_or(Step::Blocked, |d| steps[d.index()])))
                .collect();
            // Where each choice leaves the object: a blocked move leaves it
            // on its own cell, where a rule applies as well.
            let landing = |to: Step| match to {
                Step::Cell(t) => Some(t),
                Step::Blocked => Some(c),
                Step::Door => None,
            };
            let relevant: Vec<usize> = (0..rules.len())
                .filter(|&r| {
                    targets
                        .iter()
                        .any(|&(_, t)| landing(t).is_some_and(|t| rules[r].cells[t as usize]))
                })
                .collect();
            // Only rules whose guard is not always true split the cell.
            let split: Vec<usize> = relevant
                .iter()
                .copied()
                .filter(|&r| !matches!(rules[r].guard, Cond::True))
                .collect();
            if split.len() > 16 {
                self.errors.push(Error::TooManyCases {
                    what: "the `into` rules a move can reach from one cell".to_string(),
                    count: group(1u128 << split.len()),
                    limit: group(1u128 << 16),
                    span,
                });
                return None;
            }
            for signs in 0u32..(1u32 << split.len()) {
                let on = |r: usize| match split.iter().position(|&x| x == r) {
                    Some(i) => signs >> i & 1 == 1,
                    None => true,
                };
                let mut effects: Vec<PreEffect> = Vec::new();
                let add = |effects: &mut Vec<PreEffect>, e: PreEffect| {
                    // Choices with the same plain result are one outcome.
                    let plain = |x: &PreEffect| {
                        x.assigns.len() <= 1
                            && x.assigns.iter().all(|a| matches!(a, PreAssign::Const(_)))
                    };
                    if plain(&e) {
                        if let Some(same) = effects.iter_mut().find(|x| {
                            plain(x)
                                && x.reward == e.reward
                                && x.terminate == e.terminate
                                && consts(&x.assigns) == consts(&e.assigns)
                        }) {
                            same.p += e.p;
                            return;
                        }
                    }
                    effects.push(e);
                };
                for &(p, to) in &targets {
                    match to {
                        Step::Door => {
                            if ok {
                                let grid = &self.grids[g].grid;
                                let doors = grid
                                    .steps
                                    .iter()
                                    .flatten()
                                    .filter(|s| **s == Step::Door)
                                    .count();
                                self.errors.push(Error::IntoDoor {
                                    grid: grid.name.clone(),
                                    doors: format!(
                                        "{doors} door{}",
                                        if doors == 1 { "" } else { "s" }
                                    ),
                                    span: rules[0].span,
                                });
                            }
                            ok = false;
                        }
                        Step::Blocked | Step::Cell(_) => {
                            let t = landing(to).unwrap_or(c);
                            let rule = relevant
                                .iter()
                                .copied()
                                .find(|&r| rules[r].cells[t as usize] && on(r));
                            let moved = self.place(object, t);
                            match rule.map(|r| &rules[r].body) {
                                None if to == Step::Blocked => {
                                    add(&mut effects, stay(p, step, span))
                                }
                                None => add(
                                    &mut effects,
                                    PreEffect {
                                        p,
                                        assigns: vec![PreAssign::Const(moved)],
                                        reward: step,
                                        terminate: false,
                                        span,
                                    },
                                ),
                                Some(None) => add(&mut effects, stay(p, step, span)),
                                Some(Some(outs)) => {
                                    for o in outs {
                                        let mut assigns = vec![PreAssign::Const(moved.clone())];
                                        assigns.extend(o.assigns.iter().cloned());
                                        add(
                                            &mut effects,
                                            PreEffect {
                                                p: p * o.p,
                                                assigns,
                                                reward: o.reward,
                                                terminate: o.terminate,
                                                span: o.span,
                                            },
                                        );
                                    }
                                }
                            }
                        }
                    }
                }
                if !ok {
                    continue;
                }
                let mut parts = vec![Cond::At { object, cell: c }];
                for (i, &r) in split.iter().enumerate() {
                    let guard = rules[r].guard.clone();
                    parts.push(if signs >> i & 1 == 1 {
                        guard
                    } else {
                        Cond::Not(Box::new(guard))
                    });
                }
                let guard = Cond::And(parts);
                clauses.extend(self.expand(guard, effects, span)?);
            }
        }
        ok.then_some(clauses)
    }
}

/// Staying put with probability `p`.
fn stay(p: f64, reward: f64, span: SourceSpan) -> PreEffect {
    PreEffect {
        p,
        assigns: Vec::new(),
        reward,
        terminate: false,
        span,
    }
}

/// The constant pairs of a list of assignments.
fn consts(assigns: &[PreAssign]) -> Vec<(usize, Value)> {
    assigns
        .iter()
        .flat_map(|a| match a {
            PreAssign::Const(pairs) => pairs.clone(),
            _ => Vec::new(),
        })
        .collect()
}

/// `var OP k` for a range variable `lo..lo+n-1` and any integer `k`: a
/// constant where `k` lies outside the range.
fn cmp_const(var: usize, lo: i64, n: i64, op: CmpOp, k: i64) -> Cond {
    let idx = k - lo;
    if (0..n).contains(&idx) {
        return Cond::Cmp {
            var,
            op,
            value: idx as Value,
        };
    }
    // Every value lies on the same side of k: test one.
    if op.holds(lo, k) {
        Cond::True
    } else {
        Cond::Not(Box::new(Cond::True))
    }
}
