//! Evaluating number expressions against the consts.
//!
//! Numbers are `f64`. In an integer context (sizes, coordinates, range
//! bounds, encodings) every leaf must be an integer and `/` and `%` are
//! floor division and its remainder, so `col / 5` is the room column.

use std::collections::HashMap;

use miette::SourceSpan;

use crate::diagnostics::Error;
use crate::syntax::ast::{BinOp, BoolExpr, CmpOp, Expr, ExprKind};

/// Errors of an evaluation; empty when the cause was reported before (a use
/// of a const whose own definition failed).
pub type Errs = Vec<Error>;

/// The consts defined so far.
#[derive(Clone, Default)]
pub struct Env {
    consts: HashMap<String, (Option<f64>, SourceSpan)>,
}

/// Integers beyond this lose precision in an `f64`.
const MAX_EXACT: f64 = 9_007_199_254_740_992.0;

impl Env {
    /// Defines a const; `None` if its definition failed (already reported).
    pub fn define(&mut self, name: &str, value: Option<f64>, span: SourceSpan) {
        self.consts.insert(name.to_string(), (value, span));
    }

    /// Whether a const of this name exists.
    pub fn has(&self, name: &str) -> bool {
        self.consts.contains_key(name)
    }

    /// Where a const is declared.
    pub fn span(&self, name: &str) -> Option<SourceSpan> {
        self.consts.get(name).map(|c| c.1)
    }

    /// The const names.
    pub fn names(&self) -> impl Iterator<Item = &String> {
        self.consts.keys()
    }

    /// A real-valued expression (probabilities, rewards, consts).
    /// It must be finite (`porl::non_finite`).
    pub fn num(&self, e: &Expr) -> Result<f64, Errs> {
        let v = self.eval(e, false, None)?;
        if !v.is_finite() {
            return Err(vec![Error::NonFinite {
                what: "this expression".to_string(),
                value: v,
                span: Some(e.span),
            }]);
        }
        Ok(v)
    }

    /// An integer expression with no cell.
    pub fn int(&self, e: &Expr) -> Result<i64, Errs> {
        self.int_at(e, None)
    }

    /// An integer expression where `col` and `row` are the cell `(x, y)`.
    pub fn int_at(&self, e: &Expr, cell: Option<(i64, i64)>) -> Result<i64, Errs> {
        let v = self.eval(e, true, cell)?;
        if v.fract() != 0.0 || v.abs() > MAX_EXACT {
            return Err(vec![Error::NotInteger {
                value: v,
                span: e.span,
            }]);
        }
        Ok(v as i64)
    }

    fn eval(&self, e: &Expr, int: bool, cell: Option<(i64, i64)>) -> Result<f64, Errs> {
        let need_int = |v: f64| exact_int(v, int, e.span);
        match &e.kind {
            ExprKind::Num(v) => need_int(*v),
            ExprKind::Name(id) => match self.consts.get(&id.name) {
                Some((Some(v), _)) => need_int(*v),
                Some((None, _)) => Err(Vec::new()),
                None => {
                    let names: Vec<&String> = self.consts.keys().collect();
                    let help = match crate::diagnostics::suggest(&id.name, names.into_iter()) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => {
                            "declare it above its first use with `const NAME = VALUE`".to_string()
                        }
                    };
                    Err(vec![Error::UnknownName {
                        kind: "const".to_string(),
                        name: id.name.clone(),
                        span: id.span,
                        help,
                    }])
                }
            },
            ExprKind::Col | ExprKind::Row => match cell {
                Some((x, y)) => Ok(if matches!(e.kind, ExprKind::Col) {
                    x
                } else {
                    y
                } as f64),
                None => Err(vec![Error::ColRowOutsideEncoding {
                    word: if matches!(e.kind, ExprKind::Col) {
                        "col"
                    } else {
                        "row"
                    }
                    .to_string(),
                    span: e.span,
                }]),
            },
            ExprKind::Neg(inner) => Ok(-self.eval(inner, int, cell)?),
            ExprKind::Chain(first, rest) => {
                // Left to right, as `((first op e) op e) …` would be: every
                // operand's errors are kept, and a division by zero is
                // reported where both of its sides evaluated.
                let mut acc = self.eval(first, int, cell);
                for (op, b) in rest {
                    acc = match (acc, self.eval(b, int, cell)) {
                        (Ok(x), Ok(y)) => {
                            apply(*op, x, y, int, b.span).and_then(|v| exact_int(v, int, e.span))
                        }
                        (x, y) => {
                            let mut errs = x.err().unwrap_or_default();
                            errs.extend(y.err().unwrap_or_default());
                            Err(errs)
                        }
                    };
                }
                acc
            }
            ExprKind::If(test, then, other) => {
                if self.test(test, int, cell)? {
                    self.eval(then, int, cell)
                } else {
                    self.eval(other, int, cell)
                }
            }
        }
    }

    fn test(&self, b: &BoolExpr, int: bool, cell: Option<(i64, i64)>) -> Result<bool, Errs> {
        Ok(match b {
            BoolExpr::Cmp(op, x, y) => {
                let (x, y) = (self.eval(x, int, cell)?, self.eval(y, int, cell)?);
                match op {
                    CmpOp::Eq => x == y,
                    CmpOp::Ne => x != y,
                    CmpOp::Lt => x < y,
                    CmpOp::Le => x <= y,
                    CmpOp::Gt => x > y,
                    CmpOp::Ge => x >= y,
                }
            }
            BoolExpr::And(parts) => {
                for p in parts {
                    if !self.test(p, int, cell)? {
                        return Ok(false);
                    }
                }
                true
            }
            BoolExpr::Or(parts) => {
                for p in parts {
                    if self.test(p, int, cell)? {
                        return Ok(true);
                    }
                }
                false
            }
            BoolExpr::Not(inner) => !self.test(inner, int, cell)?,
        })
    }
}

/// `v` where an integer is needed (`int`): whole, and below 2^53 in
/// magnitude, where every integer and every sum, difference and product
/// that stays there is exact in an `f64`. Elsewhere `v` as it is.
fn exact_int(v: f64, int: bool, span: SourceSpan) -> Result<f64, Errs> {
    if !int {
        return Ok(v);
    }
    if v.fract() != 0.0 || !v.is_finite() {
        return Err(vec![Error::NotInteger { value: v, span }]);
    }
    if v.abs() >= MAX_EXACT {
        return Err(vec![Error::IntegerTooLarge { value: v, span }]);
    }
    Ok(v)
}

/// `x op y`; `y_span` is where a zero divisor is written.
fn apply(op: BinOp, x: f64, y: f64, int: bool, y_span: SourceSpan) -> Result<f64, Errs> {
    if matches!(op, BinOp::Div | BinOp::Rem) && y == 0.0 {
        return Err(vec![Error::DivisionByZero { span: y_span }]);
    }
    Ok(match op {
        BinOp::Add => x + y,
        BinOp::Sub => x - y,
        BinOp::Mul => x * y,
        BinOp::Div if int => (x / y).floor(),
        BinOp::Div => x / y,
        BinOp::Rem if int => x.rem_euclid(y),
        BinOp::Rem => x % y,
    })
}

/// The number of nodes of an expression: what one evaluation costs, at
/// most. (Recursion is bounded by the parser's nesting limit; a chain is
/// summed in a loop.)
pub fn size(e: &Expr) -> u64 {
    match &e.kind {
        ExprKind::Num(_) | ExprKind::Name(_) | ExprKind::Col | ExprKind::Row => 1,
        ExprKind::Neg(inner) => 1 + size(inner),
        ExprKind::Chain(first, rest) => {
            1 + size(first) + rest.iter().map(|(_, e)| size(e)).sum::<u64>()
        }
        ExprKind::If(test, then, other) => 1 + bool_size(test) + size(then) + size(other),
    }
}

fn bool_size(b: &BoolExpr) -> u64 {
    match b {
        BoolExpr::Cmp(_, x, y) => 1 + size(x) + size(y),
        BoolExpr::And(parts) | BoolExpr::Or(parts) => 1 + parts.iter().map(bool_size).sum::<u64>(),
        BoolExpr::Not(inner) => 1 + bool_size(inner),
    }
}
