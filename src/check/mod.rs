//! Name resolution, static checks and lowering of the AST into a [`crate::model::Model`].
//!
//! [`lower()`] runs two passes over the statements, each recording every
//! problem it finds and going on:
//!
//! 1. **Resolution** (`scope/`) reads the declarations, in this order:
//!    consts (with the overrides), grids and their maps, landmark cells and
//!    cell sets, variables, and encoded objects. It builds the `Scope`:
//!    what every declared name denotes, and the name table that reports
//!    duplicate and unknown names.
//! 2. **Lowering** (`lower/`) reads the other statements against that
//!    scope, in this order: the step reward, the moves and actions (slips,
//!    `into` rules, `else`, and the constructs that read other variables,
//!    lowered to guarded clauses with constant assignments), then the time
//!    limit, the exit, the goals and the start.
//!
//! The invariant between them: resolution reads only `const`, `grid`,
//! `cell`, `var` and `object` statements, never a move, an action, a
//! reward, a limit, a goal or the start; lowering holds the scope by shared
//! reference, so it never declares a name (the action names it checks for
//! duplicates are a namespace of their own). The limits of the
//! representation counted while resolving (too many variables, a product
//! past `u64::MAX`) are reported after lowering's errors, and the checks of
//! the whole domain (every reward finite, something to do) last.
//!
//! When the declarations are sound, the model is compiled once (by
//! `porl::compile`) and the checks that need the states (overlapping
//! guards, goals no state satisfies, an empty start, outcomes that break an
//! encoding) are answered from the rules' decision diagrams
//! (`crate::symbolic::check_states`). [`check_states_by_enumeration`] runs
//! them over the valid states of the product instead, if it has at most
//! [`ENUMERATION_LIMIT`] states: the tests' reference.

mod expr;
mod lower;
mod scope;
mod states;

use crate::diagnostics::Error;
use crate::model::{Cond, Model, Start};
use crate::syntax::ast;

use lower::Lowered;
use scope::Scope;
pub use states::{check_states_by_enumeration, Pending};
pub(crate) use states::{show, Findings};

/// The enumeration of the reference state checks
/// ([`check_states_by_enumeration`]) stops above this many product states.
pub const ENUMERATION_LIMIT: u128 = 2_000_000;

/// The largest number of values one variable may have.
const MAX_DOMAIN: i64 = 1_000_000;

/// The most variables a domain may have: the decomposition keeps the set of
/// variables an action changes in one `u64`, whose all-ones value means
/// "every variable" (`ChangedSet::ALL`).
pub const MAX_VARIABLES: usize = 63;

/// The most entries of the encoded objects' lookup tables together (each
/// the product of its encoded variables' domains): 16,777,216, 64 MiB.
pub const MAX_ENCODING: u128 = 1 << 24;

/// The most expression nodes all encodings together may evaluate (cells
/// times the nodes of the object's expressions): a second or two.
pub const MAX_ENCODING_WORK: u128 = 40_000_000;

/// The largest reward one step may earn, in magnitude: values add rewards
/// over episodes of up to billions of steps, and 10^100 leaves room for
/// 10^200 of them before a value overflows to infinity.
pub const MAX_REWARD: f64 = 1e100;

/// The most cells of all grids together: each costs about 60 bytes (its
/// moves and landmark), and a cell variable's labels one string per cell.
pub const MAX_CELLS: u64 = 2_000_000;

/// Lowers a parsed file into a model, replacing `const` values by `overrides`
/// (`--set NAME=VALUE`). Returns every problem found, or the model and what
/// the state checks need once it is compiled.
pub fn lower(
    file: &ast::File,
    overrides: &[(String, f64)],
) -> Result<(Model, Pending), Vec<Error>> {
    let mut errors = Vec::new();
    let scope = scope::resolve(file, overrides, &mut errors);
    let lowered = lower::statements(file, &scope, &mut errors);
    scope.sizes.report(&mut errors);
    lowered.rewards_finite(&mut errors);
    let failed = |errors: &[Error]| errors.iter().any(|e| !e.is_warning());
    if !failed(&errors) {
        not_empty(file, &scope, &lowered, &mut errors);
    }
    if failed(&errors) {
        states::report_sums(&lowered.sums, &mut errors);
        return Err(errors);
    }
    Ok(model(file, scope, lowered, errors))
}

/// A domain needs a state and something to do in it; checked once the
/// rest is sound.
fn not_empty(file: &ast::File, scope: &Scope, lowered: &Lowered, errors: &mut Vec<Error>) {
    let domain = &file.domain;
    if scope.vars.is_empty() {
        errors.push(Error::NoVariables {
            domain: domain.name.clone(),
            span: domain.span,
        });
    }
    if lowered.actions.is_empty() {
        errors.push(Error::NoActions {
            domain: domain.name.clone(),
            span: domain.span,
        });
    }
}

/// The model of a sound file, and what the state checks need.
/// `warnings` are those lowering found, shown with the state checks'.
fn model(
    file: &ast::File,
    scope: Scope,
    lowered: Lowered,
    mut warnings: Vec<Error>,
) -> (Model, Pending) {
    // A rule lowered once per object of a move warns once.
    let mut seen = std::collections::HashSet::new();
    warnings.retain(|w| seen.insert(format!("{w:?}")));
    let pending = Pending {
        warnings,
        sums: lowered.sums,
        guard_spans: lowered.guard_spans,
        domain_span: file.domain.span,
    };
    let model = Model {
        name: file.domain.name.clone(),
        vars: scope.vars,
        grids: scope.grids,
        objects: scope.objects,
        actions: lowered.actions,
        step_reward: lowered.step_reward.map_or(0.0, |r| r.0),
        goals: lowered.goals,
        exit_reward: lowered.exit_reward.map_or(0.0, |r| r.0),
        start: lowered.start.unwrap_or(Start {
            cond: Cond::True,
            span: file.domain.span,
        }),
        time_limit: lowered.time_limit.map(|t| t.0),
    };
    (model, pending)
}

pub use crate::diagnostics::group;

/// `` `a`, `b`, `c` `` (at most eight, then `…`).
fn quote_list(names: &[String]) -> String {
    let mut parts: Vec<String> = names.iter().take(8).map(|n| format!("`{n}`")).collect();
    if names.len() > 8 {
        parts.push("…".to_string());
    }
    parts.join(", ")
}
