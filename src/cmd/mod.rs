//! One module per subcommand, plus what they share: loading a domain and
//! (in `output`) writing an output file whole or not at all.

pub mod check;
pub mod compile;
pub mod draw;
pub mod error;
pub mod export;
pub mod fmt;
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

/// Whether progress bars are drawn: only when both standard output and
/// standard error are terminals, so that piped or redirected output (of
/// either stream) never holds a bar.
pub fn show_progress() -> bool {
    use std::io::IsTerminal;
    std::io::stdout().is_terminal() && std::io::stderr().is_terminal()
}

/// A progress bar with an ETA on standard error when [`show_progress`];
/// hidden (drawing nothing) otherwise.
pub fn bar(total: u64, what: &str) -> indicatif::ProgressBar {
    let bar = unnamed_bar(total);
    bar.set_message(what.to_string());
    bar
}

/// [`bar`] before anything names it.
fn unnamed_bar(total: u64) -> indicatif::ProgressBar {
    let target = if show_progress() {
        indicatif::ProgressDrawTarget::stderr()
    } else {
        indicatif::ProgressDrawTarget::hidden()
    };
    let bar = indicatif::ProgressBar::with_draw_target(Some(total), target);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>20} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} ({per_sec}, eta {eta})",
        )
        .expect("a valid template"),
    );
    bar
}

/// The library's [`porl::progress::Progress`] drawn as one bar: each phase
/// starts it afresh (its own length, rate and ETA), and an estimate
/// revises its length.
pub struct Bar(pub indicatif::ProgressBar);

/// A bar that the first phase names and sizes.
impl Default for Bar {
    fn default() -> Bar {
        Bar(unnamed_bar(0))
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

impl porl::progress::Progress for Bar {
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }

    fn phase(&self, what: &str, total: u64) {
        self.0.set_message(what.to_string());
        self.0.set_length(total);
        self.0.reset();
    }

    fn estimate(&self, total: u64) {
        self.0.set_length(total);
    }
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
