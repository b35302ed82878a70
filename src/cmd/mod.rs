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
use porl::decompose::Choice;
use porl::model::Compiled;
use porl::Context;

use crate::args::{DiscoveryArgs, DomainArgs};

pub use output::{emit, write_atomic};

/// Read, parse, check and compile a domain file. Warnings go to standard
/// error, and the load goes on.
pub fn load(file: &Path, set: &[(String, f64)]) -> Result<Compiled> {
    let mut cm = porl::load(file, set).map_err(miette::Report::new)?;
    if let Some(warnings) = cm.warnings.take() {
        output::eprint(&format!("{:?}\n", miette::Report::new(warnings)));
    }
    Ok(cm)
}

/// The run context of the shared domain options: their state limit and
/// memory budget (by default the machine's), reporting to `bar`.
pub fn context<'b>(d: &DomainArgs, bar: &'b Bar) -> Context<'b> {
    limits(d.max_states, d.max_memory).with_progress(bar)
}

/// The run context of a state limit and a memory budget (by default the
/// machine's), without progress.
pub fn limits(max_states: u64, max_memory: Option<u64>) -> Context<'static> {
    let ctx = Context::new().with_max_states(max_states);
    match max_memory {
        Some(m) => ctx.with_max_memory(m),
        None => ctx,
    }
}

/// The discovery path the options ask for.
pub fn choice(cm: &Compiled, d: &DiscoveryArgs) -> Choice {
    Choice::named(d.discovery.name(), cm, d.explore_steps, d.seed)
        .expect("the command line offers only the library's names")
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
