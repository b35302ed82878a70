//! `porl export`: the flat model as JSON or DRN (streamed, with a progress
//! bar, its size said first), or the rules as PRISM.

use miette::Result;
use porl::export::Format;

use crate::args::{ExportArgs, ExportFormat};

pub fn run(a: ExportArgs) -> Result<()> {
    super::output::preflight(a.output.as_deref())?;
    let cm = super::load(&a.domain.file, &a.domain.set)?;
    let bar = super::Bar::default();
    let ctx = super::context(&a.domain, &bar);
    let (format, name) = match a.format {
        ExportFormat::Json => (Format::Json, "json"),
        ExportFormat::Drn => (Format::Drn, "drn"),
        ExportFormat::Npz => (Format::Npz, "npz"),
        ExportFormat::Prism => (Format::Prism, "prism"),
    };
    if format.is_explicit() {
        // Refused before anything is written, with the limit named.
        cm.check_limit(&ctx)?;
        // The size before the writing, beside the progress bar: on a
        // terminal only, so that scripts and pipes see standard error stay
        // quiet.
        if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            let states = cm.valid_states(&ctx)?.len();
            let estimate = porl::export::estimate_size(&cm, format, &ctx)?;
            super::output::eprint(&format!(
                "{name}: {states} states x {} actions, about {}\n",
                cm.num_actions(),
                porl::error::bytes(u128::from(estimate))
            ));
        }
    }
    // A failure of the writer is the output's; any other (a limit, the
    // memory budget) is kept and reported as itself.
    let failure = std::cell::RefCell::new(None);
    let fill = |w: &mut dyn std::io::Write| {
        porl::export(&cm, format, &mut { w }, &ctx).map_err(|e| match e {
            porl::Error::Write { source, .. } => source,
            other => {
                let why = std::io::Error::other(other.to_string());
                *failure.borrow_mut() = Some(other);
                why
            }
        })
    };
    let r = match &a.output {
        Some(p) => super::write_atomic(p, fill),
        None => super::output::stream_stdout(fill),
    };
    if let Some(e) = failure.into_inner() {
        return Err(e.into());
    }
    Ok(r?)
}
