//! One module per subcommand, plus what they share: loading a domain and
//! writing an output file whole or not at all.

pub mod check;
pub mod compile;
pub mod export;
pub mod generate;
pub mod learn;
pub mod scaling;
pub mod simulate;
pub mod solve;
pub mod stats;

use std::io::Write;
use std::path::Path;

use miette::{miette, IntoDiagnostic, Result, WrapErr};
use porl::decompose::{Choice, SampleOptions};
use porl::model::Compiled;

use crate::args::{DiscoveryArg, DiscoveryArgs, DomainArgs};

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
        eprintln!("{:?}", miette::Report::new(warnings));
    }
    Ok(cm)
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

/// Write `text` to `path` whole or not at all (a temporary file in the same
/// folder, renamed into place), or to standard output.
pub fn emit(path: Option<&Path>, text: &str) -> Result<()> {
    match path {
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes()).into_diagnostic()?;
            out.flush().into_diagnostic()
        }
        Some(p) => write_atomic(p, |w| w.write_all(text.as_bytes())),
    }
}

/// Write through `fill` into a temporary file beside `path`, then rename it.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot create a file in {}", dir.display()))?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w)
            .and_then(|_| w.flush())
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot write {}", path.display()))?;
    }
    // A temporary file is private (0600); the output gets the usual mode.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path)
            .map(|m| m.permissions().mode())
            .unwrap_or(0o644);
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(mode))
            .into_diagnostic()?;
    }
    tmp.persist(path)
        .map_err(|e| miette!("cannot write {}: {}", path.display(), e.error))?;
    Ok(())
}
