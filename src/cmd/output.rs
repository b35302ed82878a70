//! Where the commands' output goes: files written whole or not at all, or
//! standard output.

use std::io::Write;
use std::path::Path;

use miette::{miette, IntoDiagnostic, Result, WrapErr};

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
