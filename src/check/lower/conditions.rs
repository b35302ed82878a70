//! Conditions (`when …`, goals, the start, `into` guards): comparisons of a
//! variable or an object with a value or with another variable, `in`
//! lists, and the values a variable's domain names.

use miette::SourceSpan;

use super::{lower_dir, lower_op, op_text, source_text, value_name, Lowerer};
use crate::check::scope::NameKind;
use crate::diagnostics::Error;
use crate::model::{Cond, Placement, Step, Value, VariableKind};
use crate::syntax::ast::{self, CmpOp};

impl Lowerer<'_> {
    pub(super) fn cond(&mut self, c: &ast::Cond) -> Option<Cond> {
        match c {
            ast::Cond::True(_) => Some(Cond::True),
            ast::Cond::False(_) => Some(Cond::Not(Box::new(Cond::True))),
            ast::Cond::And(cs, _) | ast::Cond::Or(cs, _) => {
                let parts: Vec<Option<Cond>> = cs.iter().map(|c| self.cond(c)).collect();
                let parts: Option<Vec<Cond>> = parts.into_iter().collect();
                let parts = parts?;
                Some(if matches!(c, ast::Cond::And(..)) {
                    Cond::And(parts)
                } else {
                    Cond::Or(parts)
                })
            }
            ast::Cond::Not(inner, _) => Some(Cond::Not(Box::new(self.cond(inner)?))),
            ast::Cond::Cmp {
                var,
                op,
                value,
                span,
            } => self.compare(var, *op, value, *span),
            ast::Cond::In { var, values, .. } => self.member(var, values),
            ast::Cond::Blocked { object, dir, .. } => self.blocked(object, dir),
        }
    }

    /// `OBJECT blocked DIR`: the object stands on a cell from which a move
    /// in `dir` is blocked by a wall or the edge (a door is not blocked).
    /// Off the grid (a cell variable's extra values) nothing is blocked.
    fn blocked(&mut self, name: &ast::Ident, dir: &ast::DirWord) -> Option<Cond> {
        let s = self.scope;
        let Some(&o) = s.object_index.get(&name.name) else {
            let known = matches!(s.names.get(&name.name), Some((NameKind::Object, _)));
            if !known {
                let names: Vec<String> = s.object_index.keys().cloned().collect();
                self.errors.push(s.unknown(
                    "object",
                    name,
                    names.iter(),
                    "`blocked` asks about an object: `OBJECT blocked DIR`",
                ));
            }
            return None;
        };
        let d = lower_dir(dir.dir).index();
        let grid = &s.grids[s.objects[o].grid];
        let cells: Vec<u32> = (0..grid.cells())
            .filter(|&c| grid.steps[c as usize][d] == Step::Blocked)
            .collect();
        Some(match s.objects[o].placement {
            Placement::CellVar { var } => Cond::In { var, values: cells },
            Placement::Encoded { .. } => Cond::Or(
                cells
                    .into_iter()
                    .map(|cell| Cond::At { object: o, cell })
                    .collect(),
            ),
        })
    }

    /// `NAME OP VALUE`: between two operands, an encoded object and a cell,
    /// or a variable and one of its values.
    fn compare(
        &mut self,
        var: &ast::Ident,
        op: CmpOp,
        value: &ast::ValueExpr,
        span: SourceSpan,
    ) -> Option<Cond> {
        let s = self.scope;
        let left = s.term_of(&var.name);
        if let Some(b) = self.right_operand(left, &var.name, value, false).ok()? {
            let a = left?;
            return self.compare_terms(a, lower_op(op), b, span);
        }
        if let Some(&o) = s.object_index.get(&var.name) {
            if matches!(s.objects[o].placement, Placement::Encoded { .. }) {
                let at = self.object_at(o, var, op, value, span)?;
                return Some(at);
            }
        }
        let v = self.var_for(var)?;
        if !matches!(op, CmpOp::Eq | CmpOp::Ne)
            && !matches!(s.vars[v].kind, VariableKind::Range { .. })
        {
            self.errors.push(Error::OrderOnNonRange {
                var: var.name.clone(),
                op: op_text(op).to_string(),
                span,
            });
            return None;
        }
        let value = self.value(v, value)?;
        Some(Cond::Cmp {
            var: v,
            op: lower_op(op),
            value,
        })
    }

    /// `NAME in VALUE, …`: a set of cells stands for its cells.
    fn member(&mut self, var: &ast::Ident, values: &[ast::ValueExpr]) -> Option<Cond> {
        let s = self.scope;
        if let Some(&o) = s.object_index.get(&var.name) {
            if matches!(s.objects[o].placement, Placement::Encoded { .. }) {
                let mut alts = Vec::new();
                let mut ok = true;
                for v in values {
                    match self.cells_of(o, v, false) {
                        Some(cells) => {
                            alts.extend(cells.into_iter().map(|cell| Cond::At { object: o, cell }))
                        }
                        None => ok = false,
                    }
                }
                return ok.then_some(Cond::Or(alts));
            }
        }
        let v = self.var_for(var)?;
        let mut out = Vec::new();
        let mut ok = true;
        for value in values {
            if let (Some(n), VariableKind::Cell { grid, .. }) = (value_name(value), &s.vars[v].kind)
            {
                if let Some((sg, cells)) = s.sets.get(&n.name) {
                    if sg == grid {
                        out.extend(cells.iter().copied());
                        continue;
                    }
                }
            }
            match self.value(v, value) {
                Some(x) => out.push(x),
                None => ok = false,
            }
        }
        ok.then_some(Cond::In {
            var: v,
            values: out,
        })
    }

    /// The cells of `object`'s grid a value names: a cell, a landmark or a
    /// set, or, where `grid_cells` (an `into` rule), the grid: every cell.
    pub(super) fn cells_of(
        &mut self,
        object: usize,
        v: &ast::ValueExpr,
        grid_cells: bool,
    ) -> Option<Vec<u32>> {
        let s = self.scope;
        let g = s.objects[object].grid;
        if let Some(n) = value_name(v) {
            if let Some((sg, cells)) = s.sets.get(&n.name) {
                if *sg == g {
                    return Some(cells.clone());
                }
            }
            if grid_cells && s.grids[g].name == n.name {
                return Some((0..s.grids[g].cells()).collect());
            }
        }
        let ident = ast::Ident {
            name: s.objects[object].name.clone(),
            span: v.span(),
        };
        match self.object_at(object, &ident, CmpOp::Eq, v, v.span())? {
            Cond::At { cell, .. } => Some(vec![cell]),
            _ => None,
        }
    }

    /// `OBJECT = CELL` for an encoded object.
    pub(super) fn object_at(
        &mut self,
        o: usize,
        name: &ast::Ident,
        op: CmpOp,
        value: &ast::ValueExpr,
        span: SourceSpan,
    ) -> Option<Cond> {
        if !matches!(op, CmpOp::Eq | CmpOp::Ne) {
            self.errors.push(Error::OrderOnNonRange {
                var: name.name.clone(),
                op: op_text(op).to_string(),
                span,
            });
            return None;
        }
        let s = self.scope;
        let g = s.objects[o].grid;
        let cell = match value {
            ast::ValueExpr::Coord(c) => match s.cell_at(g, c) {
                Ok(cell) => cell,
                Err(e) => {
                    self.errors.extend(e);
                    return None;
                }
            },
            ast::ValueExpr::Expr(e) => match e.as_name().and_then(|n| s.landmarks.get(&n.name)) {
                Some(&(lg, cell)) if lg == g => cell,
                _ => {
                    self.errors.push(Error::ValueOutOfDomain {
                        var: name.name.clone(),
                        value: source_text(e),
                        domain: format!(
                            "a cell of grid `{}`: `(x, y)` or a landmark",
                            s.grids[g].name
                        ),
                        span: e.span,
                    });
                    return None;
                }
            },
        };
        let at = Cond::At { object: o, cell };
        Some(if op == CmpOp::Ne {
            Cond::Not(Box::new(at))
        } else {
            at
        })
    }

    /// The value index of `value` for variable `var`, or an error.
    pub(super) fn value(&mut self, var: usize, value: &ast::ValueExpr) -> Option<Value> {
        let s = self.scope;
        let v = &s.vars[var];
        let out_of_domain = |shown: String, span: SourceSpan| Error::ValueOutOfDomain {
            var: v.name.clone(),
            value: shown,
            domain: s.describe_domain(var),
            span,
        };
        match (&v.kind, value) {
            (VariableKind::Range { lo }, ast::ValueExpr::Expr(e)) => self.range_value(var, *lo, e),
            (VariableKind::Cell { grid, .. }, ast::ValueExpr::Coord(c)) => {
                match s.cell_at(*grid, c) {
                    Ok(cell) => Some(cell),
                    Err(e) => {
                        self.errors.extend(e);
                        None
                    }
                }
            }
            (VariableKind::Cell { grid, .. }, ast::ValueExpr::Expr(e)) => {
                let g = *grid;
                let found = e.as_name().and_then(|n| {
                    s.var_names[var].get(&n.name).copied().or_else(|| {
                        match s.landmarks.get(&n.name) {
                            Some(&(lg, cell)) if lg == g => Some(cell),
                            _ => None,
                        }
                    })
                });
                if found.is_none() {
                    self.errors.push(out_of_domain(source_text(e), e.span));
                }
                found
            }
            (VariableKind::Named, ast::ValueExpr::Expr(e)) => {
                let found = e
                    .as_name()
                    .and_then(|n| s.var_names[var].get(&n.name).copied());
                if found.is_none() {
                    self.errors.push(out_of_domain(source_text(e), e.span));
                }
                found
            }
            (_, ast::ValueExpr::Coord(c)) => {
                self.errors
                    .push(out_of_domain("a cell".to_string(), c.span));
                None
            }
        }
    }

    /// The value index of integer `e` for range variable `var` from `lo`.
    fn range_value(&mut self, var: usize, lo: i64, e: &ast::Expr) -> Option<Value> {
        let s = self.scope;
        let v = &s.vars[var];
        let out_of_domain = |shown: String| Error::ValueOutOfDomain {
            var: v.name.clone(),
            value: shown,
            domain: s.describe_domain(var),
            span: e.span,
        };
        let size = v.labels.len() as i64;
        if let Some(n) = e.as_name() {
            if !s.env.has(&n.name) {
                self.errors.push(out_of_domain(n.name.clone()));
                return None;
            }
        }
        match s.env.int(e) {
            Ok(i) if (lo..lo + size).contains(&i) => Some((i - lo) as Value),
            Ok(i) => {
                self.errors.push(out_of_domain(i.to_string()));
                None
            }
            Err(err) => {
                self.errors.extend(err);
                None
            }
        }
    }
}
