//! Where the commands' output goes: files written whole or not at all, and
//! standard streams that may be closed by the reader.
//!
//! A reader that closes its end early (`porl … | head -1`) is not an error:
//! what is left of the output is dropped and the command exits 0, as GNU
//! tools treat EPIPE. Nothing written to standard error may panic.

use std::io::{self, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use miette::{miette, Diagnostic, IntoDiagnostic, Result, WrapErr};
use thiserror::Error;

/// Why an output could not be written.
#[derive(Debug, Error, Diagnostic)]
pub enum OutputError {
    #[error("cannot write to standard output: {source}")]
    #[diagnostic(
        code(porl::stdout),
        help("check where standard output goes (a full disk, a closed file); `-o FILE` writes a file instead")
    )]
    Stdout {
        #[source]
        source: io::Error,
    },
}

// ---------------------------------------------------------------------------
// Standard output and standard error.

/// Set once a write to standard output met a closed pipe.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Print `text` on standard output. A closed pipe is not an error: the
/// reader is done, so this and every later print are dropped.
pub fn print(text: &str) -> Result<(), OutputError> {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = io::stdout().lock();
    quiet_on_broken_pipe(out.write_all(text.as_bytes()).and_then(|_| out.flush()))
        .map_err(|source| OutputError::Stdout { source })
}

/// Stream `fill` to standard output, buffered; a closed pipe stops it quietly.
pub fn stream_stdout(
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut w = io::BufWriter::new(io::stdout().lock());
    quiet_on_broken_pipe(fill(&mut w).and_then(|_| w.flush()))
        .map_err(|source| OutputError::Stdout { source })
}

fn quiet_on_broken_pipe(r: io::Result<()>) -> io::Result<()> {
    match r {
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        other => other,
    }
}

/// Write `text` to standard error, ignoring failure: a progress line or an
/// error report has nowhere else to go when standard error is closed, and
/// must not turn into a panic (as `eprintln!` does).
pub fn eprint(text: &str) {
    let mut err = io::stderr().lock();
    let _ = err.write_all(text.as_bytes()).and_then(|_| err.flush());
}

// ---------------------------------------------------------------------------
// Files.

/// Write `text` to `path` whole or not at all (a temporary file in the same
/// folder, renamed into place), or to standard output.
pub fn emit(path: Option<&Path>, text: &str) -> Result<()> {
    match path {
        None => Ok(print(text)?),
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
