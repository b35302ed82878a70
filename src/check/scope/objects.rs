//! `object NAME on GRID : VAR = EXPR, …`: an object encoded by range
//! variables, each a function of the cell (`col`, `row`). The encoding is
//! evaluated here, once per cell, into the codes the model keeps; codes out
//! of their variables' ranges and two cells with one code are errors.

use std::collections::HashMap;

use super::{NameKind, Resolver};
use crate::check::{expr, group, MAX_ENCODING, MAX_ENCODING_WORK};
use crate::diagnostics::Error;
use crate::model::{Object, Placement, Value, VariableKind};
use crate::syntax::ast;

/// The codes of an object's cells, as far as they were computed.
struct Codes {
    /// Per cell, in order; after an alias, only the aliased code.
    codes: Vec<Vec<Value>>,
    /// The first two cells found with one code.
    alias: Option<(u32, u32)>,
    /// Whether some field failed to evaluate in range (reported).
    failed: bool,
}

impl Resolver<'_> {
    pub(super) fn objects(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Object(o) = item else { continue };
            let grid = match self.scope.grid_named(&o.grid) {
                Ok(g) => g,
                Err(e) => {
                    self.errors.push(e);
                    self.declare(&o.name, NameKind::Object);
                    continue;
                }
            };
            let (vars, exprs) = self.encoded_fields(o);
            let declared = self.declare(&o.name, NameKind::Object);
            if vars.len() != o.fields.len() || !declared {
                continue;
            }
            if !self.within_tables(o, &vars) {
                continue;
            }
            if let Some(codes) = self.encode(o, grid, &vars, &exprs) {
                let s = &mut self.scope;
                s.object_index.insert(o.name.name.clone(), s.objects.len());
                s.objects.push(Object {
                    name: o.name.name.clone(),
                    grid,
                    placement: Placement::Encoded { vars, codes },
                    span: o.name.span,
                });
            }
        }
    }

    /// The variables an object's fields encode, with their fields; a field
    /// whose variable is unknown, not a range, or encoded by another object
    /// is reported and left out.
    fn encoded_fields<'o>(&mut self, o: &'o ast::ObjectDecl) -> (Vec<usize>, Vec<&'o ast::Field>) {
        let mut vars = Vec::new();
        let mut exprs = Vec::new();
        for f in &o.fields {
            let Some(&var) = self.scope.var_index.get(&f.var.name) else {
                if !matches!(self.scope.names.get(&f.var.name), Some((NameKind::Var, _))) {
                    let names: Vec<String> = self.scope.var_index.keys().cloned().collect();
                    self.errors.push(self.scope.unknown(
                        "variable",
                        &f.var,
                        names.iter(),
                        "declare it with `var NAME : LO..HI`",
                    ));
                }
                continue;
            };
            if !matches!(self.scope.vars[var].kind, VariableKind::Range { .. }) {
                self.errors.push(Error::EncodedNotRange {
                    var: f.var.name.clone(),
                    span: f.var.span,
                });
                continue;
            }
            if let Some(&first) = self.encoded.get(&var) {
                self.errors.push(Error::VarInTwoObjects {
                    var: f.var.name.clone(),
                    span: f.var.span,
                    first,
                });
                continue;
            }
            self.encoded.insert(var, f.var.span);
            vars.push(var);
            exprs.push(f);
        }
        (vars, exprs)
    }

    /// Counts the lookup table of an object encoded by `vars`; false (with
    /// the error) when the tables together pass [`MAX_ENCODING`].
    fn within_tables(&mut self, o: &ast::ObjectDecl, vars: &[usize]) -> bool {
        let table = vars.iter().try_fold(1u128, |acc, &v| {
            acc.checked_mul(self.scope.vars[v].labels.len() as u128)
        });
        let total = table.and_then(|t| t.checked_add(self.tables));
        if total.is_none_or(|t| t > MAX_ENCODING) {
            let size = table.map_or_else(|| "more than 2^128".to_string(), group);
            let others = match self.tables {
                0 => String::new(),
                n => format!(" (and the objects before it {})", group(n)),
            };
            self.errors.push(Error::EncodingTooLarge {
                object: o.name.name.clone(),
                what: format!("a lookup table of {size} entries{others}"),
                limit: group(MAX_ENCODING),
                label: format!("{size} combinations"),
                span: o.span,
            });
            return false;
        }
        self.tables = total.unwrap_or(u128::MAX);
        true
    }

    /// The code of every cell, checked against the ranges and for aliasing.
    /// Aliasing is found as the codes are computed, so a domain that aliases
    /// stores no more codes than it has distinct ones; the cells are still
    /// all evaluated, so every out-of-range value is reported first.
    fn encode(
        &mut self,
        o: &ast::ObjectDecl,
        grid: usize,
        vars: &[usize],
        fields: &[&ast::Field],
    ) -> Option<Vec<Vec<Value>>> {
        if !self.within_work(o, grid, fields) {
            return None;
        }
        let Codes {
            codes,
            alias,
            failed,
        } = self.codes(o, grid, vars, fields);
        if failed {
            return None;
        }
        if let Some((other, cell)) = alias {
            let g = &self.scope.grids[grid];
            let ((ax, ay), (bx, by)) = (g.coords(other), g.coords(cell));
            let shown: Vec<String> = vars
                .iter()
                .zip(&codes[0])
                .map(|(&v, &c)| {
                    let var = &self.scope.vars[v];
                    format!("{}={}", var.name, var.labels[c as usize])
                })
                .collect();
            self.errors.push(Error::Aliasing {
                object: o.name.name.clone(),
                a: format!("({ax}, {ay})"),
                b: format!("({bx}, {by})"),
                code: shown.join(", "),
                span: o.span,
            });
            return None;
        }
        Some(codes)
    }

    /// Counts the expression evaluations an encoding costs; false (with the
    /// error) when the encodings together pass [`MAX_ENCODING_WORK`].
    fn within_work(&mut self, o: &ast::ObjectDecl, grid: usize, fields: &[&ast::Field]) -> bool {
        let cells = self.scope.grids[grid].cells();
        let nodes: u64 = fields.iter().map(|f| expr::size(&f.expr)).sum();
        let work = u128::from(cells) * u128::from(nodes);
        self.encoding_work += work;
        if self.encoding_work > MAX_ENCODING_WORK {
            self.errors.push(Error::EncodingTooLarge {
                object: o.name.name.clone(),
                what: format!(
                    "{} expression evaluations ({} cells, {} nodes each), with the objects \
                     before it {}",
                    group(work),
                    group(u128::from(cells)),
                    group(u128::from(nodes)),
                    group(self.encoding_work)
                ),
                limit: group(MAX_ENCODING_WORK),
                label: format!("{} nodes in every cell", group(u128::from(nodes))),
                span: o.span,
            });
            return false;
        }
        true
    }

    /// Evaluates the fields in every cell of `grid`; an out-of-range value
    /// is reported, and its field is evaluated no further.
    fn codes(
        &mut self,
        o: &ast::ObjectDecl,
        grid: usize,
        vars: &[usize],
        fields: &[&ast::Field],
    ) -> Codes {
        let g = &self.scope.grids[grid];
        let (width, cells) = (g.width, g.cells());
        // Mixed-radix index of a code over the encoded ranges (at most
        // MAX_ENCODING, checked by the caller).
        let sizes: Vec<u64> = vars
            .iter()
            .map(|&v| self.scope.vars[v].labels.len() as u64)
            .collect();
        let mut codes = Vec::with_capacity(cells as usize);
        let mut seen: HashMap<u64, u32> = HashMap::new();
        let mut alias: Option<(u32, u32)> = None;
        let mut failed = vec![false; vars.len()];
        for cell in 0..cells {
            let (x, y) = (cell % width, cell / width);
            let mut code = Vec::with_capacity(vars.len());
            for (k, (&var, f)) in vars.iter().zip(fields).enumerate() {
                if failed[k] {
                    continue;
                }
                match self.field_value(o, var, f, (x, y)) {
                    Some(c) => code.push(c),
                    None => failed[k] = true,
                }
            }
            if alias.is_some() || failed.iter().any(|&f| f) {
                continue;
            }
            let index = code
                .iter()
                .zip(&sizes)
                .fold(0u64, |acc, (&c, &n)| acc * n + u64::from(c));
            match seen.insert(index, cell) {
                Some(other) => {
                    alias = Some((other, cell));
                    codes = Vec::new();
                    seen = HashMap::new();
                    // The aliased code, for the message.
                    codes.push(code);
                }
                None => codes.push(code),
            }
        }
        Codes {
            codes,
            alias,
            failed: failed.iter().any(|&f| f),
        }
    }

    /// The value of field `f` (encoding `var`) in cell `(x, y)`, or an
    /// error (pushed).
    fn field_value(
        &mut self,
        o: &ast::ObjectDecl,
        var: usize,
        f: &ast::Field,
        (x, y): (u32, u32),
    ) -> Option<Value> {
        let v = &self.scope.vars[var];
        let lo = match v.kind {
            VariableKind::Range { lo } => lo,
            _ => 0,
        };
        let size = v.labels.len() as i64;
        match self.scope.env.int_at(&f.expr, Some((x as i64, y as i64))) {
            Ok(value) if (lo..lo + size).contains(&value) => Some((value - lo) as Value),
            Ok(value) => {
                self.errors.push(Error::EncodedOutOfRange {
                    object: o.name.name.clone(),
                    var: f.var.name.clone(),
                    value,
                    cell: format!("({x}, {y})"),
                    lo,
                    hi: lo + size - 1,
                    span: f.expr.span,
                });
                None
            }
            Err(e) => {
                self.errors.extend(e);
                None
            }
        }
    }
}
