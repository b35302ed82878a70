//! `var NAME : LO..HI` and `var NAME : A | B | …` (a first name that is a
//! grid makes a cell variable, and an object): the variables, their labels,
//! and the count of the state space they span.

use std::collections::HashMap;

use miette::SourceSpan;

use super::{NameKind, Resolver, Scope};
use crate::check::{group, quote_list, MAX_DOMAIN, MAX_VARIABLES};
use crate::diagnostics::{suggest, Error};
use crate::model::{Object, Placement, Value, Variable, VariableKind};
use crate::syntax::ast;

/// A variable's domain: its labels, its kind, and label → value for its
/// named values and extras.
type Domain = (Vec<String>, VariableKind, HashMap<String, Value>);

/// The variables' domain sizes, counted as they are declared so that
/// nothing grows past what a state can hold.
pub(in crate::check) struct Sizes {
    /// Variable declarations seen (admitted or not).
    count: usize,
    /// Where the `MAX_VARIABLES + 1`-th variable is declared.
    too_many: Option<SourceSpan>,
    /// The product of the admitted sizes (at most `u64::MAX`).
    product: u128,
    /// The full product, every size included, while it fits a `u128`.
    exact: Option<u128>,
    /// log10 of the full product, every size included.
    log10: f64,
    /// Where the product passed `u64::MAX`.
    overflow: Option<SourceSpan>,
}

impl Sizes {
    pub(super) fn new() -> Sizes {
        Sizes {
            count: 0,
            too_many: None,
            product: 1,
            exact: Some(1),
            log10: 0.0,
            overflow: None,
        }
    }

    /// Counts a variable of `size` values declared at `span`; false when it
    /// is refused (too many variables, or a product past `u64::MAX`), so
    /// that its labels are never built.
    fn admit(&mut self, size: u64, span: SourceSpan) -> bool {
        self.count += 1;
        self.log10 += (size.max(1) as f64).log10();
        self.exact = self.exact.and_then(|p| p.checked_mul(u128::from(size)));
        if self.count > MAX_VARIABLES {
            self.too_many.get_or_insert(span);
        }
        if self.overflow.is_none() {
            match self.product.checked_mul(u128::from(size)) {
                Some(p) if p <= u128::from(u64::MAX) => self.product = p,
                _ => self.overflow = Some(span),
            }
        }
        self.too_many.is_none() && self.overflow.is_none()
    }

    /// The limits of the representation, reported once each.
    pub(in crate::check) fn report(&self, errors: &mut Vec<Error>) {
        if let Some(span) = self.too_many {
            errors.push(Error::TooManyVariables {
                count: self.count,
                limit: MAX_VARIABLES,
                span,
            });
        }
        if let Some(span) = self.overflow {
            errors.push(Error::StateSpaceTooLarge {
                size: self
                    .exact
                    .map_or_else(|| format!("about 10^{:.1}", self.log10), group),
                span,
            });
        }
    }
}

impl Resolver<'_> {
    pub(super) fn vars(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Var(v) = item else { continue };
            let Some((labels, kind, names)) = self.var_type(v) else {
                self.declare(&v.name, NameKind::Var);
                continue;
            };
            if !self.declare(&v.name, NameKind::Var) {
                continue;
            }
            let s = &mut self.scope;
            let index = s.vars.len();
            if let VariableKind::Cell { grid, .. } = kind {
                s.object_index.insert(v.name.name.clone(), s.objects.len());
                s.objects.push(Object {
                    name: v.name.name.clone(),
                    grid,
                    placement: Placement::CellVar { var: index },
                    span: v.name.span,
                });
            }
            s.var_index.insert(v.name.name.clone(), index);
            s.var_names.push(names);
            s.vars.push(Variable {
                name: v.name.name.clone(),
                labels,
                kind,
                span: v.name.span,
            });
        }
    }

    /// The labels, kind and name → value table of a variable's domain.
    fn var_type(&mut self, v: &ast::VarDecl) -> Option<Domain> {
        match &v.ty {
            ast::VarType::Range { lo, hi, span } => self.range_type(v, lo, hi, *span),
            ast::VarType::Names(names) => self.names_type(v, names),
        }
    }

    /// The domain of `var NAME : LO..HI`.
    fn range_type(
        &mut self,
        v: &ast::VarDecl,
        lo: &ast::Expr,
        hi: &ast::Expr,
        span: SourceSpan,
    ) -> Option<Domain> {
        let (lo, hi) = match (self.scope.env.int(lo), self.scope.env.int(hi)) {
            (Ok(lo), Ok(hi)) => (lo, hi),
            (a, b) => {
                self.errors.extend(a.err().unwrap_or_default());
                self.errors.extend(b.err().unwrap_or_default());
                return None;
            }
        };
        if hi < lo {
            self.errors.push(Error::EmptyDomain {
                var: v.name.name.clone(),
                lo,
                hi,
                span,
            });
            return None;
        }
        if hi - lo >= MAX_DOMAIN {
            self.errors.push(Error::ValueOutOfDomain {
                var: v.name.name.clone(),
                value: format!("{hi}"),
                domain: format!("at most {MAX_DOMAIN} values"),
                span,
            });
            return None;
        }
        if !self.scope.sizes.admit((hi - lo + 1) as u64, v.name.span) {
            return None;
        }
        let labels = (lo..=hi).map(|i| i.to_string()).collect();
        Some((labels, VariableKind::Range { lo }, HashMap::new()))
    }

    /// The domain of `var NAME : A | B | …`: named values, or the cells of
    /// the grid `A` and the extras `B | …`.
    fn names_type(&mut self, v: &ast::VarDecl, names: &[ast::Ident]) -> Option<Domain> {
        let first = names.first()?;
        let grid = self.scope.grids.iter().position(|g| g.name == first.name);
        // `var bowl : kitchn` would quietly declare a named value:
        // a first name one typo away from a grid is refused.
        // Short names (`x`, `on`) are plausible values, not typos.
        if grid.is_none() && first.name.chars().count() >= 3 {
            let grids: Vec<String> = self.scope.grids.iter().map(|g| g.name.clone()).collect();
            if let Some(s) = suggest(&first.name, grids.iter()) {
                self.errors.push(Error::UnknownName {
                    kind: "grid".into(),
                    name: first.name.clone(),
                    span: first.span,
                    help: format!(
                        "did you mean `{s}`? A variable's first alternative names a grid, \
                         or starts its list of named values"
                    ),
                });
                return None;
            }
        }
        let size = grid.map_or(0, |g| u64::from(self.scope.grids[g].cells())) + names.len() as u64
            - u64::from(grid.is_some());
        if !self.scope.sizes.admit(size, v.name.span) {
            return None;
        }
        let mut labels = Vec::new();
        if let Some(g) = grid {
            let grid = &self.scope.grids[g];
            for cell in 0..grid.cells() {
                match &grid.landmarks[cell as usize] {
                    Some(name) => labels.push(name.clone()),
                    None => {
                        let (x, y) = grid.coords(cell);
                        labels.push(format!("({x},{y})"));
                    }
                }
            }
        }
        let extras_from = usize::from(grid.is_some());
        let table = self.named_values(v, names, grid, extras_from, &mut labels);
        let kind = match grid {
            Some(grid) => VariableKind::Cell {
                grid,
                extras: names.len() - 1,
            },
            None => VariableKind::Named,
        };
        Some((labels, kind, table))
    }

    /// The named values `names[from..]`, appended to `labels`, and their
    /// table; a name repeated, or a landmark of the variable's own grid,
    /// is refused.
    fn named_values(
        &mut self,
        v: &ast::VarDecl,
        names: &[ast::Ident],
        grid: Option<usize>,
        from: usize,
        labels: &mut Vec<String>,
    ) -> HashMap<String, Value> {
        let mut table = HashMap::new();
        let mut spans: HashMap<&str, SourceSpan> = HashMap::new();
        for name in &names[from..] {
            if let Some(&first) = spans.get(name.name.as_str()) {
                self.errors.push(Error::RepeatedInList {
                    name: name.name.clone(),
                    list: format!("list of values of `{}`", v.name.name),
                    span: name.span,
                    first,
                });
                continue;
            }
            if let Some(g) = grid {
                if self
                    .scope
                    .landmarks
                    .get(&name.name)
                    .is_some_and(|&(lg, _)| lg == g)
                {
                    let first = self.scope.names.get(&name.name).map_or(name.span, |n| n.1);
                    self.errors.push(Error::RepeatedInList {
                        name: name.name.clone(),
                        list: format!(
                            "values of `{}` (it is a cell of `{}`)",
                            v.name.name,
                            first_name(names)
                        ),
                        span: name.span,
                        first,
                    });
                    continue;
                }
            }
            spans.insert(&name.name, name.span);
            table.insert(name.name.clone(), labels.len() as Value);
            labels.push(name.name.clone());
        }
        table
    }
}

impl Scope {
    /// The values of a variable, in words, for help texts.
    pub(in crate::check) fn describe_domain(&self, var: usize) -> String {
        let v = &self.vars[var];
        match v.kind {
            VariableKind::Range { lo } => {
                format!("the integers {lo}..{}", lo + v.labels.len() as i64 - 1)
            }
            VariableKind::Named => format!("one of {}", quote_list(&v.labels)),
            VariableKind::Cell { grid, extras } => {
                let g = &self.grids[grid];
                let marks: Vec<String> = g.landmarks.iter().flatten().cloned().collect();
                let mut s = format!("a cell of grid `{}` (`(x, y)`", g.name);
                if !marks.is_empty() {
                    s.push_str(&format!(" or a landmark: {}", quote_list(&marks)));
                }
                s.push(')');
                if extras > 0 {
                    let extra = &v.labels[v.labels.len() - extras..];
                    s.push_str(&format!(", or {}", quote_list(extra)));
                }
                s
            }
        }
    }
}

fn first_name(names: &[ast::Ident]) -> &str {
    names.first().map_or("", |n| n.name.as_str())
}
