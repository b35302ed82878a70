//! One module per subcommand, plus what they share: loading a domain and
//! (in `output`) writing an output file whole or not at all.

pub mod check;
pub mod compile;
pub mod error;
pub mod export;
pub mod generate;
pub mod learn;
pub mod output;
pub mod plot;
pub mod scaling;
pub mod simulate;
pub mod solve;
pub mod stats;

use std::path::Path;

use miette::Result;
use porl::decompose::{Choice, SampleOptions};
use porl::model::Compiled;

use crate::args::{DiscoveryArg, DiscoveryArgs, DomainArgs};

pub use output::{emit, write_atomic};

/// Read, parse, check and compile a domain file. Warnings go to standard
/// error, and the load goes on.
pub fn load(file: &Path, set: &[(String, f64)]) -> Result<Compiled> {
    let name = file.display().to_string();
    let src = std::fs::read_to_string(file).map_err(|e| {
        miette::Report::new(porl::diagnostics::Error::Unreadable {
            path: name.clone(),
            reason: e.to_string(),
        })
    })?;
    let mut cm = porl::compile(&name, &src, set).map_err(miette::Report::new)?;
    if let Some(warnings) = cm.warnings.take() {
        output::eprint(&format!("{:?}\n", miette::Report::new(warnings)));
    }
    Ok(cm)
}

/// Load from the shared domain options, with their memory budget.
pub fn load_domain(d: &DomainArgs) -> Result<Compiled> {
    let mut cm = load(&d.file, &d.set)?;
    cm.memory_budget = d.max_memory;
    Ok(cm)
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
