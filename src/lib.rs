#![doc = include_str!("../docs/architecture.md")]
//! # The public boundary
//!
//! The crate root is the API: one function per stage, each with an options
//! value, in pipeline order ([`parse`], [`compile`] or [`load`],
//! [`decompose`], [`solve`], [`learn`], [`simulate`], [`export`],
//! [`render`], [`draw`]), the run [`Context`] they all take, and the types
//! they take and return. Every module below is internal (`doc(hidden)`):
//! its paths are there for porl's own binary, tests, benches, fuzz
//! targets and Python package, with no promise of stability.

mod check;
mod syntax;

#[doc(hidden)]
pub mod baseline;
#[doc(hidden)]
pub mod context;
#[doc(hidden)]
pub mod decompose;
#[doc(hidden)]
pub mod diagnostics;
#[doc(hidden)]
pub mod episode;
#[doc(hidden)]
pub mod error;
#[doc(hidden)]
pub mod export;
#[doc(hidden)]
pub mod generate;
#[doc(hidden)]
pub mod learn;
#[doc(hidden)]
pub mod model;
#[doc(hidden)]
pub mod numeric;
#[doc(hidden)]
pub mod progress;
#[doc(hidden)]
pub mod render;
#[doc(hidden)]
pub mod solve;
#[doc(hidden)]
pub mod subtasks;
#[doc(hidden)]
pub mod symbolic;

/// The canonical layout of a `.dom` file, comments kept (`porl fmt`).
#[doc(hidden)]
pub use syntax::format;

// The stages.
pub use decompose::decompose;
pub use episode::simulate;
pub use export::write as export;
pub use learn::session::session as learn;
pub use render::draw::draw_svg as draw;
pub use render::render;
pub use solve::report::solve_report as solve;
/// The parse stage alone, for tools that read the spanned AST.
pub use syntax::{ast, parse};

// What they take and return.
/// The front end's two passes and the state checks by enumeration: the
/// tests' reference for the checks from the rules ([`symbolic::check_states`]).
#[doc(hidden)]
pub use check::{check_states_by_enumeration, lower, Pending};
#[doc(hidden)]
pub use check::{group, ENUMERATION_LIMIT};
pub use context::{Context, DEFAULT_STATE_LIMIT};
pub use decompose::{
    AbstractState, ChangedSet, Choice, Discovery, Exit, Hierarchy, MultiTaskAction, Projection,
    Region, SampleOptions, Stats, Subtask,
};
pub use diagnostics::Report;
pub use episode::{Returns, SimulateOptions, SimulateReport, Stepper};
pub use error::Error;
pub use export::Format;
pub use learn::session::{LearnReport, MethodReport, Session};
pub use learn::{LearnOptions, Method};
pub use model::{Compiled, Model, State, Value};
pub use progress::Progress;
pub use render::{HierarchyFormat, PolicyOverlay};
#[doc(hidden)]
pub use solve::{solve_flat, solve_hierarchical};
pub use solve::{
    FlatOutcome, FlatSolution, HierarchicalPolicy, HierarchicalSolution, SolveOptions, SolveReport,
    SolveRequest,
};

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
    let problems = symbolic::check_states(&cm, &pending);
    if problems.iter().any(|e| !e.is_warning()) {
        return Err(report(problems));
    }
    if !problems.is_empty() {
        cm.warnings = Some(report(problems));
    }
    Ok(cm)
}
