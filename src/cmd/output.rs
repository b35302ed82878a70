//! Where the commands' output goes: files written whole or not at all,
//! special files written straight through, and standard streams that may be
//! closed by the reader.
//!
//! The rules (docs/architecture.md, "Output files"):
//!
//! - a regular file, new or existing, is replaced atomically: a temporary
//!   `.NAME.porl-tmp-PID-XXXXXX` beside it, fsynced, renamed onto it;
//! - a symlink is followed, and its final target is replaced (a dangling one
//!   gets its target created); the link itself is left alone;
//! - a character or block device or a FIFO is opened and written straight
//!   through, never replaced, and so is a regular file reached through
//!   /proc (`/dev/stdout` into `>> log`), appended to; a socket cannot be
//!   opened, so it is an error;
//! - a directory, a read-only target or a missing directory is an error, and
//!   the target is left untouched;
//! - a new file gets 0644 minus the umask, an existing one keeps its mode
//!   (and, as root, its owner);
//! - the temporary file is removed on any error and on SIGINT, SIGTERM and
//!   SIGHUP (the process then exits with 128 + the signal). SIGKILL cannot be
//!   caught: a temporary file it leaves is recognisable by its name, and the
//!   next write to the same target removes it once its process is gone.
//!
//! A reader that closes its end early (`porl … | head -1`, a FIFO) is not an
//! error: what is left of the output is dropped and the command exits 0.

use std::ffi::CString;
use std::fs::{File, Metadata, OpenOptions};
use std::io::{self, Write};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard, Once};
use std::time::{Duration, SystemTime};

use miette::Diagnostic;
use thiserror::Error;

/// Why an output could not be written. The target is untouched in every case
/// but [`OutputError::Io`] on a file written straight through.
#[derive(Debug, Error, Diagnostic)]
pub enum OutputError {
    #[error("cannot write {}: it is a directory", path.display())]
    #[diagnostic(
        code(porl::output_is_directory),
        help("give the path of a file, for example {}/out", path.display())
    )]
    IsDirectory { path: PathBuf },

    #[error("cannot write {}: it is read-only (mode {mode:o})", path.display())]
    #[diagnostic(
        code(porl::output_read_only),
        help("porl never overwrites a file without write permission: make it writable (`chmod u+w`) or choose another path")
    )]
    ReadOnly { path: PathBuf, mode: u32 },

    #[error("cannot write {}: the directory {} does not exist", path.display(), dir.display())]
    #[diagnostic(
        code(porl::output_missing_directory),
        help("create the directory first (`mkdir -p {}`)", dir.display())
    )]
    MissingDirectory { path: PathBuf, dir: PathBuf },

    #[error("cannot write {}: {what}", path.display())]
    #[diagnostic(
        code(porl::output_file),
        help("check the path, the permissions of its folder and the free space; a regular file is left as it was")
    )]
    Io {
        path: PathBuf,
        what: &'static str,
        #[source]
        source: io::Error,
    },

    #[error("cannot write to standard output")]
    #[diagnostic(
        code(porl::stdout),
        help("check where standard output goes (a full disk, a closed file); `-o FILE` writes a file instead")
    )]
    Stdout {
        #[source]
        source: io::Error,
    },
}

fn io_err(path: &Path, what: &'static str, source: io::Error) -> OutputError {
    OutputError::Io {
        path: path.to_path_buf(),
        what,
        source,
    }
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

/// Write `text` to `path` (see [`write_atomic`]) or to standard output.
pub fn emit(path: Option<&Path>, text: &str) -> miette::Result<()> {
    match path {
        None => print(text)?,
        Some(p) => write_atomic(p, |w| w.write_all(text.as_bytes()))?,
    }
    Ok(())
}

/// Refuse now a target that [`write_atomic`] would refuse later (a directory,
/// a read-only file, a missing folder), so that a long computation does not
/// end in an error it could have given at the start. Nothing is written;
/// `write_atomic` checks again when it writes.
pub fn preflight(path: Option<&Path>) -> Result<(), OutputError> {
    let Some(path) = path else { return Ok(()) };
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(OutputError::IsDirectory {
            path: path.to_path_buf(),
        }),
        Ok(m) => refuse_read_only(path, &m),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            new_file_folder(path, &dangling_target(path)?).map(drop)
        }
        Err(e) => Err(io_err(path, "cannot inspect it", e)),
    }
}

/// The folder a new file `target` (for the path `path`) goes in, which must
/// exist.
fn new_file_folder<'a>(path: &Path, target: &'a Path) -> Result<&'a Path, OutputError> {
    let dir = parent(target);
    match std::fs::metadata(dir) {
        Ok(d) if d.is_dir() => Ok(dir),
        Ok(_) => Err(io_err(
            path,
            "its parent is not a directory",
            io::Error::from_raw_os_error(libc::ENOTDIR),
        )),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Err(OutputError::MissingDirectory {
            path: path.to_path_buf(),
            dir: dir.to_path_buf(),
        }),
        Err(e) => Err(io_err(path, "cannot inspect its directory", e)),
    }
}

/// Write through `fill` to `path` by the rules of this module: a regular
/// file (or a new one) whole or not at all, a special file straight through.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(OutputError::IsDirectory {
            path: path.to_path_buf(),
        }),
        Ok(m) => {
            refuse_read_only(path, &m)?;
            if m.is_file() && !through_proc(path) {
                let real = std::fs::canonicalize(path)
                    .map_err(|e| io_err(path, "cannot resolve the path", e))?;
                replace(path, &real, Some(&m), fill)
            } else {
                straight_through(path, &m, fill)
            }
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            let target = dangling_target(path)?;
            new_file_folder(path, &target)?;
            replace(path, &target, None, fill)
        }
        Err(e) => Err(io_err(path, "cannot inspect it", e)),
    }
}

/// Whether [`write_atomic`] would replace `path` whole: an existing regular
/// file (through symlinks), not one reached through /proc, which is written
/// straight through.
pub fn replaced_whole(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.is_file()) && !through_proc(path)
}

/// The folder of `path`, `.` for a bare file name.
fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// For a path that does not exist: itself, or, when it is a dangling
/// symlink, the missing file at the end of its chain (which is created).
fn dangling_target(path: &Path) -> Result<PathBuf, OutputError> {
    let mut at = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&at)
                    .map_err(|e| io_err(path, "cannot read the symlink", e))?;
                at = if to.is_absolute() {
                    to
                } else {
                    parent(&at).join(to)
                };
            }
            _ => return Ok(at),
        }
    }
    Err(io_err(
        path,
        "cannot follow the symlink",
        io::Error::from_raw_os_error(libc::ELOOP),
    ))
}

/// Whether following `path` goes through /proc: `/dev/stdout`, `/dev/fd/N`
/// and `/proc/self/fd/N` name a file some process has open (say, a shell's
/// `>> log`), and that open file, not its name, is the target. Renaming a
/// new file onto the name would throw away what the log held.
fn through_proc(path: &Path) -> bool {
    let mut at = path.to_path_buf();
    for _ in 0..40 {
        if std::fs::canonicalize(parent(&at)).is_ok_and(|d| d.starts_with("/proc")) {
            return true;
        }
        match std::fs::read_link(&at) {
            Ok(to) if to.is_absolute() => at = to,
            Ok(to) => at = parent(&at).join(to),
            Err(_) => return false,
        }
    }
    false
}

/// An existing target the user may not write is refused. Root may write
/// anything, so for root the owner's write bit decides.
fn refuse_read_only(path: &Path, m: &Metadata) -> Result<(), OutputError> {
    let read_only = || OutputError::ReadOnly {
        path: path.to_path_buf(),
        mode: m.mode() & 0o7777,
    };
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 && m.mode() & 0o200 == 0 {
        return Err(read_only());
    }
    let c = CString::new(path.as_os_str().as_bytes())
        .map_err(|e| io_err(path, "invalid path", io::Error::other(e)))?;
    // SAFETY: `c` is a valid NUL-terminated string for the duration of the call.
    let r = unsafe { libc::faccessat(libc::AT_FDCWD, c.as_ptr(), libc::W_OK, libc::AT_EACCESS) };
    if r != 0 {
        let e = io::Error::last_os_error();
        return match e.raw_os_error() {
            Some(libc::EACCES) | Some(libc::EPERM) | Some(libc::EROFS) => Err(read_only()),
            _ => Err(io_err(path, "cannot check its permissions", e)),
        };
    }
    Ok(())
}

/// A device, FIFO or a file reached through /proc: opened for writing (a
/// FIFO waits for its reader) and written in place; a reader that leaves
/// early ends it quietly. A socket
/// is never replaced either, but open(2) refuses it (ENXIO): an error.
fn straight_through(
    path: &Path,
    m: &Metadata,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let ft = m.file_type();
    let what = if ft.is_socket() {
        "cannot open the socket for writing"
    } else {
        "cannot open it for writing"
    };
    // A regular file reached through /proc is appended to, as writes to
    // the open file would be (a `>` redirection truncated it already).
    let f = OpenOptions::new()
        .write(true)
        .append(m.is_file())
        .open(path)
        .map_err(|e| io_err(path, what, e))?;
    let mut w = io::BufWriter::new(f);
    match fill(&mut w).and_then(|_| w.flush()) {
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
        r => r.map_err(|e| io_err(path, "write failed", e)),
    }
}

/// Write a temporary file beside `real`, fsync it and rename it onto `real`.
/// `shown` is the path as the user gave it, for messages; `old` the current
/// target's metadata, whose mode (and owner, as root) the new file keeps.
fn replace(
    shown: &Path,
    real: &Path,
    old: Option<&Metadata>,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let dir = parent(real);
    let name = real
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}{TMP_MARK}");
    clean_stale(dir, &prefix);
    let pid_prefix = format!("{prefix}{}-", std::process::id());
    let mut tmp = {
        // The handler first, then the file created and registered under the
        // lock: a signal in between would otherwise leave the file behind.
        let mut reg = registry();
        install_handler();
        let tmp = tempfile::Builder::new()
            .prefix(&pid_prefix)
            .rand_bytes(6)
            // open(2)'s mode, so the umask applies as for any new file; an
            // existing file's own mode from the start, so that a private
            // file's contents are never readable by others on the way.
            .permissions(std::fs::Permissions::from_mode(
                old.map_or(0o644, |m| m.mode() & 0o777),
            ))
            .tempfile_in(dir)
            .map_err(|e| io_err(shown, "cannot create a temporary file beside it", e))?;
        reg.push(tmp.path().to_path_buf());
        tmp
    };
    // From here on the temporary file is removed on any error: dropping a
    // `NamedTempFile` deletes it.
    let result = (|| {
        {
            let mut w = io::BufWriter::new(tmp.as_file_mut());
            fill(&mut w)
                .and_then(|_| w.flush())
                .map_err(|e| io_err(shown, "write failed", e))?;
        }
        if let Some(m) = old {
            let f = tmp.as_file();
            // SAFETY: geteuid has no preconditions.
            if unsafe { libc::geteuid() } == 0 {
                // Best effort: the file keeps its owner when root rewrites
                // it. Before the mode, since a chown clears set-id bits.
                let _ = std::os::unix::fs::fchown(f, Some(m.uid()), Some(m.gid()));
            }
            f.set_permissions(std::fs::Permissions::from_mode(m.mode() & 0o7777))
                .map_err(|e| io_err(shown, "cannot keep its mode", e))?;
        }
        tmp.as_file()
            .sync_all()
            .map_err(|e| io_err(shown, "fsync failed", e))
    })();
    // Renamed or removed under the lock, so that the signal handler either
    // sees the file registered or finds it gone.
    let tmp_path = tmp.path().to_path_buf();
    let mut reg = registry();
    reg.retain(|p| p != &tmp_path);
    let done = match result {
        Ok(()) => tmp.persist(real).map(drop).map_err(|e| {
            let source = e.error;
            drop(e.file);
            io_err(shown, "cannot rename the temporary file onto it", source)
        }),
        Err(e) => {
            drop(tmp);
            Err(e)
        }
    };
    drop(reg);
    done?;
    // The rename itself is durable once the folder is synced; not every
    // file system can sync a folder, and the data is already safe.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Temporary files and signals.

/// What every temporary file's name has after `.NAME`.
const TMP_MARK: &str = ".porl-tmp-";

/// A stale temporary file is removed only when this old as well.
const STALE_AGE: Duration = Duration::from_secs(60);

/// The temporary files that exist now, removed by the signal handler.
static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn registry() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPS.lock().unwrap_or_else(|e| e.into_inner())
}

/// On SIGINT, SIGTERM or SIGHUP: remove the registered temporary files and
/// exit with 128 + the signal. A signal the process inherited as ignored
/// (`nohup`, a background job) stays ignored. Installed with the first
/// temporary file; a failure to install leaves the default behaviour.
fn install_handler() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let wanted: Vec<i32> = [SIGINT, SIGTERM, SIGHUP]
            .into_iter()
            .filter(|&s| !ignored(s))
            .collect();
        let Ok(mut signals) = signal_hook::iterator::Signals::new(&wanted) else {
            return;
        };
        let _ = std::thread::Builder::new()
            .name("porl-signals".into())
            .spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    // Held until exit, so no rename can follow the removal.
                    let reg = registry();
                    for p in reg.iter() {
                        let _ = std::fs::remove_file(p);
                    }
                    std::process::exit(128 + sig);
                }
            });
    });
}

/// Whether `sig` is ignored now.
fn ignored(sig: i32) -> bool {
    // SAFETY: a zeroed sigaction is a valid out-parameter; a null `act` only
    // queries the current action.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(sig, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Remove the temporary files of this target that a killed porl left behind:
/// named `PREFIX PID-XXXXXX`, owned by us, their process gone, and untouched
/// for a minute. Anything else is left alone; failures are ignored.
fn clean_stale(dir: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    // SAFETY: geteuid has no preconditions.
    let euid = unsafe { libc::geteuid() };
    let now = SystemTime::now();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else {
            continue;
        };
        let Some(pid) = rest
            .split_once('-')
            .and_then(|(p, _)| p.parse::<libc::pid_t>().ok())
            .filter(|&p| p > 0)
        else {
            continue;
        };
        let Ok(m) = entry.metadata() else { continue };
        let old = m
            .modified()
            .ok()
            .and_then(|t| now.duration_since(t).ok())
            .is_some_and(|age| age >= STALE_AGE);
        if !m.is_file() || m.uid() != euid || !old || alive(pid) {
            continue;
        }
        let _ = std::fs::remove_file(entry.path());
    }
}

/// Whether a process `pid` exists (as far as this pid namespace can tell).
fn alive(pid: libc::pid_t) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}
