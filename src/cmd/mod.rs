//! One module per subcommand, plus what they share: loading a domain and
//! (in `output`) writing an output file whole or not at all.

pub mod check;
pub mod compile;
pub mod export;
pub mod generate;
pub mod learn;
pub mod output;
pub mod scaling;
pub mod simulate;
pub mod solve;
pub mod stats;

use std::path::Path;

use miette::{IntoDiagnostic, Result, WrapErr};
use porl::decompose::{Choice, SampleOptions};
use porl::model::Compiled;

use crate::args::{DiscoveryArg, DiscoveryArgs, DomainArgs};

pub use output::{emit, write_atomic};

/// Read, parse, check and compile a domain file.
pub fn load(file: &Path, set: &[(String, f64)]) -> Result<Compiled> {
    let src = std::fs::read_to_string(file)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot read {}", file.display()))?;
    let name = file.display().to_string();
    let model = porl::diagnostics::compile_source(&name, &src, set).map_err(miette::Report::new)?;
    Ok(Compiled::new(model))
}

/// Load from the shared domain options.
pub fn load_domain(d: &DomainArgs) -> Result<Compiled> {
    load(&d.file, &d.set)
}

/// The state-space limit error as a diagnostic.
pub fn limit_error(e: porl::model::LimitExceeded) -> miette::Report {
    miette::Report::new(porl::diagnostics::Error::StateLimit {
        size: e.size,
        limit: e.limit,
    })
}

/// The discovery path the options ask for.
pub fn choice(cm: &Compiled, d: &DiscoveryArgs) -> Choice {
    let steps = d
        .explore_steps
        .unwrap_or_else(|| porl::decompose::default_explore_steps(cm));
    let opts = SampleOptions::new(steps, d.seed);
    match d.discovery {
        DiscoveryArg::Auto => Choice::Auto(opts),
        DiscoveryArg::Exact => Choice::Exact,
        DiscoveryArg::Sample => Choice::Sample(opts),
    }
}
