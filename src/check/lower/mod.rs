//! Lowering: the statements that use the declared names, read against the
//! [`Scope`] into the model's actions, goals, start and rewards.
//!
//! One file per concern: `goals` (the step reward, read first because an
//! outcome's reward is the step's whole reward; the time limit, the exit,
//! the goals and the start), `actions` (action clauses, `else`, outcomes
//! and assignments), `moves` (move statements, slips, and `into` rules
//! lowered to guarded clauses), `conditions` (conditions and the values
//! they compare with), `terms` (the operands of comparisons and copies
//! between variables and objects) and `rules` (a clause whose outcomes read
//! other variables, split into one clause per case of the values read).
//! The scope is only read: lowering declares no name. Action names are
//! its own, in a namespace apart from the declarations'.

mod actions;
mod conditions;
mod goals;
mod moves;
mod rules;
mod terms;

use std::collections::HashMap;

use miette::SourceSpan;

use super::scope::Scope;
use super::states::SumProblem;
use crate::diagnostics::Error;
use crate::model::{self, Action, Goal, Start};
use crate::syntax::ast::{self, CmpOp};

/// The most cases one clause (or one cell of a move with `into` rules) may
/// lower to: shared by the operands (`terms.rs`) and the clauses split by
/// case (`rules.rs`).
pub const MAX_CASES: u64 = 1 << 16;

/// What lowering produces besides the scope's variables, grids and
/// objects.
pub(super) struct Lowered {
    pub(super) actions: Vec<Action>,
    pub(super) step_reward: Option<(f64, SourceSpan)>,
    pub(super) exit_reward: Option<(f64, SourceSpan)>,
    pub(super) goals: Vec<Goal>,
    pub(super) start: Option<Start>,
    /// `limit N steps`.
    pub(super) time_limit: Option<(u64, SourceSpan)>,
    /// Clauses whose outcome probabilities do not sum to 1.
    pub(super) sums: Vec<SumProblem>,
    /// Per rule action: the span of each clause's guard.
    pub(super) guard_spans: HashMap<String, Vec<SourceSpan>>,
}

/// The lowering pass: the scope it reads, the sink its errors go to, what
/// it has produced so far, and its budgets.
struct Lowerer<'a> {
    file: &'a ast::File,
    scope: &'a Scope,
    errors: &'a mut Vec<Error>,
    out: Lowered,
    /// Action name → where it is declared first.
    action_spans: HashMap<String, SourceSpan>,
    /// Clauses the lowered constructs produced so far.
    lowered: u64,
    /// Whether passing [`rules::MAX_LOWERED`] was reported.
    lowered_reported: bool,
    /// The weight of the lowered clauses' guards so far.
    guard_weight: u64,
    /// Whether passing [`rules::MAX_GUARD_WEIGHT`] was reported.
    guard_weight_reported: bool,
}

/// Lowers the statements of `file` that use the names of `scope`: the step
/// reward, the moves and actions in order, then the time limit, the exit,
/// the goals and the start. Every problem goes to `errors`.
pub(super) fn statements(file: &ast::File, scope: &Scope, errors: &mut Vec<Error>) -> Lowered {
    let mut l = Lowerer {
        file,
        scope,
        errors,
        out: Lowered {
            actions: Vec::new(),
            step_reward: None,
            exit_reward: None,
            goals: Vec::new(),
            start: None,
            time_limit: None,
            sums: Vec::new(),
            guard_spans: HashMap::new(),
        },
        action_spans: HashMap::new(),
        lowered: 0,
        lowered_reported: false,
        guard_weight: 0,
        guard_weight_reported: false,
    };
    l.step_reward();
    l.actions();
    l.rewards_goals_start();
    l.out
}

impl Lowerer<'_> {
    /// The step reward, or 0.
    fn step(&self) -> f64 {
        self.out.step_reward.map_or(0.0, |r| r.0)
    }

    fn num(&mut self, e: &ast::Expr) -> Option<f64> {
        match self.scope.env.num(e) {
            Ok(v) => Some(v),
            Err(err) => {
                self.errors.extend(err);
                None
            }
        }
    }

    fn probability(&mut self, e: &ast::Expr) -> Option<f64> {
        match self.scope.env.num(e) {
            Ok(p) if (0.0..=1.0).contains(&p) => Some(p),
            Ok(p) => {
                self.errors
                    .push(Error::ProbabilityRange { p, span: e.span });
                None
            }
            Err(err) => {
                self.errors.extend(err);
                None
            }
        }
    }

    /// The variable a name refers to, or an error.
    fn var_for(&mut self, name: &ast::Ident) -> Option<usize> {
        let s = self.scope;
        if let Some(&v) = s.var_index.get(&name.name) {
            return Some(v);
        }
        // A variable whose declaration failed was reported already.
        if !matches!(
            s.names.get(&name.name),
            Some((super::scope::NameKind::Var, _))
        ) {
            let names: Vec<String> = s.var_index.keys().cloned().collect();
            let e = s.unknown(
                "variable",
                name,
                names.iter(),
                "declare it with `var NAME : …`",
            );
            self.errors.push(e);
        }
        None
    }
}

/// The name if a value is a bare name.
fn value_name(v: &ast::ValueExpr) -> Option<&ast::Ident> {
    match v {
        ast::ValueExpr::Expr(e) => e.as_name(),
        ast::ValueExpr::Coord(_) => None,
    }
}

/// The model's comparison for the one written.
fn lower_op(op: CmpOp) -> model::CmpOp {
    match op {
        CmpOp::Eq => model::CmpOp::Eq,
        CmpOp::Ne => model::CmpOp::Ne,
        CmpOp::Lt => model::CmpOp::Lt,
        CmpOp::Le => model::CmpOp::Le,
        CmpOp::Gt => model::CmpOp::Gt,
        CmpOp::Ge => model::CmpOp::Ge,
    }
}

/// The model's direction for the one written.
fn lower_dir(d: ast::Dir) -> model::Dir {
    match d {
        ast::Dir::North => model::Dir::North,
        ast::Dir::East => model::Dir::East,
        ast::Dir::South => model::Dir::South,
        ast::Dir::West => model::Dir::West,
    }
}

fn op_text(op: CmpOp) -> &'static str {
    match op {
        CmpOp::Eq => "=",
        CmpOp::Ne => "!=",
        CmpOp::Lt => "<",
        CmpOp::Le => "<=",
        CmpOp::Gt => ">",
        CmpOp::Ge => ">=",
    }
}

/// A short rendering of a value expression for messages.
fn source_text(e: &ast::Expr) -> String {
    match &e.kind {
        ast::ExprKind::Name(n) => n.name.clone(),
        ast::ExprKind::Num(v) => format!("{v}"),
        _ => "this expression".to_string(),
    }
}
