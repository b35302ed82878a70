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
        DiscoveryArg::Auto => Choice::Auto,
        DiscoveryArg::Exact => Choice::Exact,
        DiscoveryArg::Sample => Choice::Sample(opts),
        DiscoveryArg::Structure => Choice::Structure,
    }
}

/// A progress bar with an ETA on standard error when it is a terminal;
/// hidden (drawing nothing) otherwise, so piped output stays clean.
pub fn bar(total: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let target = if std::io::stderr().is_terminal() {
        indicatif::ProgressDrawTarget::stderr()
    } else {
        indicatif::ProgressDrawTarget::hidden()
    };
    let bar = indicatif::ProgressBar::with_draw_target(Some(total), target);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>12} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} ({per_sec}, eta {eta})",
        )
        .expect("a valid template"),
    );
    bar.set_message(what.to_string());
    bar
}

/// Decompose with a progress bar for the discovery.
pub fn decompose(
    cm: &Compiled,
    choice: porl::decompose::Choice,
    limit: u64,
) -> Result<porl::decompose::Hierarchy> {
    let b = bar(porl::decompose::work(cm, choice, limit), "discovery");
    let h = porl::decompose::decompose_with_progress(cm, choice, limit, &|n| b.inc(n));
    b.finish_and_clear();
    Ok(h?)
}
