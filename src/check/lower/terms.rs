//! The operands of comparisons and copies between variables and objects
//! (`a = b`, `a < b`, `a := b`, `x := y + 1`): what a name denotes as an
//! operand, its values and their labels, and a comparison of two operands
//! lowered to the pairs of values that satisfy it.

use std::collections::HashMap;

use miette::SourceSpan;

use super::{value_name, Lowerer, MAX_CASES};
use crate::check::group;
use crate::check::scope::Scope;
use crate::diagnostics::Error;
use crate::model::{CmpOp, Cond, Placement, Value, VariableKind};
use crate::syntax::ast;

/// An operand that takes one of a finite list of labelled values: a
/// variable (a cell variable included), or an object encoded by range
/// variables (its values are the cells of its grid).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum Term {
    Var(usize),
    Object(usize),
}

impl Scope {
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
    pub(super) fn term_labels(&self, t: Term) -> Vec<String> {
        match t {
            Term::Var(v) => self.vars[v].labels.clone(),
            Term::Object(o) => {
                let grid = &self.grids[self.objects[o].grid];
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

    pub(super) fn term_size(&self, t: Term) -> u64 {
        match t {
            Term::Var(v) => self.vars[v].labels.len() as u64,
            Term::Object(o) => u64::from(self.grids[self.objects[o].grid].cells()),
        }
    }

    /// The condition that term `t` takes its value `k`.
    pub(super) fn term_is(&self, t: Term, k: u32) -> Cond {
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

    /// The range variable `t` is, with its lowest value and its size.
    fn range(&self, t: Term) -> Option<(usize, i64, i64)> {
        match t {
            Term::Var(v) => match self.vars[v].kind {
                VariableKind::Range { lo } => Some((v, lo, self.vars[v].labels.len() as i64)),
                _ => None,
            },
            Term::Object(_) => None,
        }
    }
}

impl Lowerer<'_> {
    /// The operand the right of `left_name OP NAME` or `left_name := NAME`
    /// names, when it is a variable or an object: `Ok(None)` when it is
    /// neither, or when it is also a value of the left side (then it means
    /// the value, with a warning); an error (pushed) when it is a set of
    /// cells where one cell is meant. `assign` says which of the two forms
    /// it is, for the warning's help.
    pub(super) fn right_operand(
        &mut self,
        left: Option<Term>,
        left_name: &str,
        value: &ast::ValueExpr,
        assign: bool,
    ) -> Result<Option<Term>, ()> {
        let Some(n) = value_name(value) else {
            return Ok(None);
        };
        let s = self.scope;
        if let (Some(a), Some(b)) = (left, s.term_of(&n.name)) {
            if !s.is_value_of(a, &n.name) {
                return Ok(Some(b));
            }
            self.errors.push(shadow_warning(s, b, left_name, n, assign));
        }
        if let Some((_, cells)) = s.sets.get(&n.name) {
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
        let s = self.scope;
        let (an, bn) = (s.term_name(a), s.term_name(b));
        let size = s.term_size(a).saturating_mul(s.term_size(b));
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
            let (Some((va, lo_a, n_a)), Some((vb, lo_b, n_b))) = (s.range(a), s.range(b)) else {
                self.errors.push(Error::Incomparable {
                    left: an,
                    right: bn,
                    why: "only range variables are ordered".to_string(),
                    span,
                });
                return None;
            };
            if !self.count_guards(1 + 3 * n_b as u64, span) {
                return None;
            }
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
        // At most one alternative per value of the smaller side.
        let alternatives = s.term_size(a).min(s.term_size(b));
        if !self.count_guards(1 + 3 * alternatives, span) {
            return None;
        }
        let bl = s.term_labels(b);
        let index: HashMap<&str, u32> = bl
            .iter()
            .enumerate()
            .map(|(k, l)| (l.as_str(), k as u32))
            .collect();
        let mut alts = Vec::new();
        for (i, label) in s.term_labels(a).iter().enumerate() {
            if let Some(&j) = index.get(label.as_str()) {
                alts.push(Cond::And(vec![s.term_is(a, i as u32), s.term_is(b, j)]));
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
        let s = self.scope;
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
                    if let Some(&v) = s.var_index.get(&id.name) {
                        if matches!(s.vars[v].kind, VariableKind::Range { .. }) {
                            if !out.contains(&v) {
                                out.push(v);
                            }
                        } else {
                            self.errors.push(Error::NotANumber {
                                name: id.name.clone(),
                                domain: s.describe_domain(v),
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
}

/// The warning that `name`, a value of `left_name`, means that value and
/// not the operand `b` of the same name, with how to write the other
/// meaning.
fn shadow_warning(s: &Scope, b: Term, left_name: &str, name: &ast::Ident, assign: bool) -> Error {
    let n = &name.name;
    let other = if s.object_index.contains_key(n) {
        "object"
    } else {
        "variable"
    };
    let help = if assign {
        format!(
            "the value is assigned, as before comparisons between variables; to copy the {other} \
             `{n}` instead, rename the value `{n}` of `{left_name}` (`in_{n}`, say) and write \
             `{left_name} := {n}`"
        )
    } else {
        let reverse = if s.is_value_of(b, left_name) {
            format!("rename the value `{n}` of `{left_name}`")
        } else {
            format!("write `{n} = {left_name}` (the {other} on the left)")
        };
        format!(
            "the value is compared, as before comparisons between variables; to compare with \
             the {other} `{n}` instead, {reverse}"
        )
    };
    Error::ValueShadowsName {
        name: n.clone(),
        var: left_name.to_string(),
        other: other.to_string(),
        help,
        span: name.span,
    }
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
