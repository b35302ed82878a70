#![doc = include_str!("../docs/architecture.md")]

mod check;
mod syntax;

pub mod baseline;
pub mod context;
pub mod decompose;
pub mod diagnostics;
pub mod episode;
pub mod error;
pub mod export;
pub mod generate;
pub mod learn;
pub mod model;
pub mod numeric;
pub mod progress;
pub mod render;
pub mod solve;
pub mod subtasks;
pub mod symbolic;

pub use check::{group, ENUMERATION_LIMIT};
pub use context::Context;
pub use decompose::{decompose, Choice, Hierarchy};
pub use diagnostics::Report;
pub use episode::simulate;
pub use error::Error;
pub use learn::session::session as learn;
pub use model::{Compiled, Model, State, Value};
pub use solve::report::solve_report as solve;
pub use solve::{solve_flat, solve_hierarchical, HierarchicalPolicy, SolveOptions};
/// The canonical layout of a `.dom` file, comments kept (`porl fmt`).
pub use syntax::format;
/// The parse stage alone, for tools that read the spanned AST.
pub use syntax::{ast, parse};

/// Why a domain file could not be loaded.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum LoadError {
    /// The file cannot be read (`porl::unreadable`).
    #[error(transparent)]
    #[diagnostic(transparent)]
    Unreadable(diagnostics::Error),
    /// Its text has problems: every one, under the file's name.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Invalid(Report),
}

/// Read the `.dom` file at `path` and run the front end on it
/// ([`compile`]), naming it by its path in messages.
pub fn load(path: &std::path::Path, overrides: &[(String, f64)]) -> Result<Compiled, LoadError> {
    let name = path.display().to_string();
    let src = std::fs::read_to_string(path).map_err(|e| {
        LoadError::Unreadable(diagnostics::Error::Unreadable {
            path: name.clone(),
            reason: e.to_string(),
        })
    })?;
    compile(&name, &src, overrides).map_err(LoadError::Invalid)
}

/// The front end in one call: parses `src` (named `name` in messages),
/// checks and lowers it with the `--set` `overrides`, compiles the model
/// once and runs the state checks on it.
///
/// Errors come back as one [`Report`] (with any warnings beside them);
/// warnings alone do not stop the load, and the compiled model keeps them
/// in [`Compiled::warnings`] for the caller to show.
pub fn compile(name: &str, src: &str, overrides: &[(String, f64)]) -> Result<Compiled, Report> {
    let report = |errors| Report::new(name, src, errors);
    let file = syntax::parse(src).map_err(report)?;
    let (model, pending) = check::lower(&file, overrides).map_err(report)?;
    let mut cm = Compiled::new(model);
    let problems = check::check_states(&cm, &pending);
    if problems.iter().any(|e| !e.is_warning()) {
        return Err(report(problems));
    }
    if !problems.is_empty() {
        cm.warnings = Some(report(problems));
    }
    Ok(cm)
}
