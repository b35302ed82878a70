//! Issue 9, classes 1 and 7: output files that are not plain files (a FIFO,
//! a device, symlinks, a read-only file, a directory, a missing folder), a
//! signal in the middle of a write, and standard streams closed by the
//! reader. The rules are in docs/architecture.md, "Output files".
#![cfg(unix)]

use std::fs;
use std::io::{BufRead, BufReader, Read};
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use assert_cmd::Command;

fn porl() -> Command {
    let mut cmd = Command::cargo_bin("porl").expect("the porl binary is built");
    cmd.env("NO_COLOR", "1").env_remove("RUST_BACKTRACE");
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd.timeout(Duration::from_secs(120));
    cmd
}

/// The binary as a plain `std::process::Command`, for spawning.
fn spawn_porl() -> std::process::Command {
    let mut cmd = std::process::Command::new(assert_cmd::cargo::cargo_bin("porl"));
    cmd.env("NO_COLOR", "1").env_remove("RUST_BACKTRACE");
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd.stdin(Stdio::null());
    cmd
}

/// What `porl generate rooms 1` prints: a small, known output.
fn rooms_1() -> String {
    let out = porl()
        .args(["generate", "rooms", "1"])
        .output()
        .expect("runs");
    assert!(out.status.success());
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// `porl generate rooms 1 -o PATH`.
fn generate_to(path: &Path) -> std::process::Output {
    porl()
        .args(["generate", "rooms", "1", "-o"])
        .arg(path)
        .output()
        .expect("porl runs")
}

/// Entries of `dir` other than `keep`: temporary files left behind.
fn leftovers(dir: &Path, keep: &[&str]) -> Vec<String> {
    fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect()
}

/// Exit status 1, a `porl::` code on stderr, no panic.
fn assert_refused(out: &std::process::Output, code: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr:\n{err}");
    assert!(err.contains(code), "{code} missing from:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn euid_is_root() -> bool {
    let status = fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("Uid:"))
        .and_then(|l| l.split_whitespace().nth(1))
        == Some("0")
}

/// Whether this process ignores signal `sig` (its children inherit that).
fn ignores(sig: u32) -> bool {
    let status = fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("SigIgn:"))
        .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        .is_some_and(|m| m & (1 << (sig - 1)) != 0)
}

fn mode(path: &Path) -> u32 {
    fs::metadata(path).expect("exists").permissions().mode() & 0o7777
}

#[test]
fn a_fifo_is_written_through_not_replaced() {
    let dir = tempfile::tempdir().expect("temp dir");
    let fifo = dir.path().join("pipe");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut s = String::new();
            fs::File::open(&fifo)
                .expect("open the FIFO")
                .read_to_string(&mut s)
                .expect("read");
            s
        })
    };
    let out = generate_to(&fifo);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Checked before joining: had porl renamed a file onto the FIFO, the
    // reader would wait forever.
    let ft = fs::symlink_metadata(&fifo)
        .expect("still there")
        .file_type();
    assert!(ft.is_fifo(), "the FIFO was replaced by {ft:?}");
    assert_eq!(reader.join().expect("reader"), rooms_1());
    assert_eq!(leftovers(dir.path(), &["pipe"]), Vec::<String>::new());
}

/// `-o /dev/null`, on a copy of the device node in the temporary folder (the
/// old code replaced the real one, as root).
#[test]
fn a_character_device_is_written_through_not_replaced() {
    let test = "a_character_device_is_written_through_not_replaced";
    if !euid_is_root() {
        crate::common::skip::required(test, "making a device node (mknod) needs root");
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let null = dir.path().join("null");
    let made = std::process::Command::new("mknod")
        .arg(&null)
        .args(["c", "1", "3"])
        .status()
        .expect("mknod runs");
    if !made.success() {
        crate::common::skip::required(test, "mknod failed (a container without CAP_MKNOD?)");
        return;
    }
    let out = generate_to(&null);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ft = fs::symlink_metadata(&null)
        .expect("still there")
        .file_type();
    assert!(ft.is_char_device(), "the device was replaced by {ft:?}");
    assert_eq!(leftovers(dir.path(), &["null"]), Vec::<String>::new());
}

/// A socket file cannot be opened for writing: an error, and the socket
/// stays (the old code renamed a file onto it).
#[test]
fn a_socket_is_an_error_not_replaced() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sock = dir.path().join("sock");
    let _listener = std::os::unix::net::UnixListener::bind(&sock).expect("bind");
    let out = generate_to(&sock);
    assert_refused(&out, "porl::output_file");
    let ft = fs::symlink_metadata(&sock)
        .expect("still there")
        .file_type();
    assert!(ft.is_socket(), "the socket was replaced by {ft:?}");
    assert_eq!(leftovers(dir.path(), &["sock"]), Vec::<String>::new());
}

/// A symlink to this process's standard output (what `/dev/stdout` is): the
/// text arrives on the pipe and the link stays.
#[test]
fn a_link_to_standard_output_writes_to_the_pipe() {
    let dir = tempfile::tempdir().expect("temp dir");
    let link = dir.path().join("stdout");
    std::os::unix::fs::symlink("/proc/self/fd/1", &link).expect("symlink");
    let out = generate_to(&link);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout), rooms_1());
    assert_eq!(
        fs::read_link(&link).expect("still a link"),
        Path::new("/proc/self/fd/1")
    );
}

/// `-o /dev/stdout` with standard output appended to a log (`>> log`): the
/// output goes after what the log held, and the log is not replaced.
#[test]
fn a_link_to_an_appended_log_appends_to_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let log = dir.path().join("log");
    fs::write(&log, "previous\n").expect("write");
    let link = dir.path().join("stdout");
    std::os::unix::fs::symlink("/proc/self/fd/1", &link).expect("symlink");
    let appended = fs::OpenOptions::new()
        .append(true)
        .open(&log)
        .expect("open the log");
    let status = spawn_porl()
        .args(["generate", "rooms", "1", "-o"])
        .arg(&link)
        .stdout(appended)
        .status()
        .expect("porl runs");
    assert!(status.success());
    assert_eq!(
        fs::read_to_string(&log).expect("read"),
        format!("previous\n{}", rooms_1())
    );
    assert_eq!(
        fs::read_link(&link).expect("still a link"),
        Path::new("/proc/self/fd/1")
    );
}

#[test]
fn a_symlink_is_followed_and_its_target_replaced_keeping_its_mode() {
    let dir = tempfile::tempdir().expect("temp dir");
    let real = dir.path().join("real.txt");
    fs::write(&real, "old contents\n").expect("write");
    fs::set_permissions(&real, fs::Permissions::from_mode(0o640)).expect("chmod");
    let link = dir.path().join("link.txt");
    std::os::unix::fs::symlink("real.txt", &link).expect("symlink");
    let out = generate_to(&link);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        fs::read_link(&link).expect("still a link"),
        Path::new("real.txt")
    );
    assert_eq!(fs::read_to_string(&real).expect("read"), rooms_1());
    assert_eq!(mode(&real), 0o640, "an existing file keeps its mode");
    assert_eq!(
        leftovers(dir.path(), &["real.txt", "link.txt"]),
        Vec::<String>::new()
    );
}

/// A dangling symlink gets its target created, as a shell's `>` does.
#[test]
fn a_dangling_symlink_gets_its_target_created() {
    let dir = tempfile::tempdir().expect("temp dir");
    fs::create_dir(dir.path().join("sub")).expect("mkdir");
    let link = dir.path().join("link.txt");
    std::os::unix::fs::symlink("sub/new.txt", &link).expect("symlink");
    let out = generate_to(&link);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        fs::read_link(&link).expect("still a link"),
        Path::new("sub/new.txt")
    );
    let made = dir.path().join("sub/new.txt");
    assert_eq!(fs::read_to_string(&made).expect("created"), rooms_1());
    assert_eq!(
        leftovers(&dir.path().join("sub"), &["new.txt"]),
        Vec::<String>::new()
    );
}

/// A dangling symlink into a folder that does not exist is refused.
#[test]
fn a_dangling_symlink_into_a_missing_folder_is_an_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let link = dir.path().join("link.txt");
    std::os::unix::fs::symlink("nowhere/new.txt", &link).expect("symlink");
    let out = generate_to(&link);
    assert_refused(&out, "porl::output_missing_directory");
    assert_eq!(
        fs::read_link(&link).expect("still a link"),
        Path::new("nowhere/new.txt")
    );
    assert_eq!(leftovers(dir.path(), &["link.txt"]), Vec::<String>::new());
}

/// Read-only by its mode bits, even for root (whom access(2) lets write).
#[test]
fn a_read_only_file_is_an_error_and_left_untouched() {
    let dir = tempfile::tempdir().expect("temp dir");
    let ro = dir.path().join("ro.txt");
    fs::write(&ro, "keep me\n").expect("write");
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o444)).expect("chmod");
    let out = generate_to(&ro);
    assert_refused(&out, "porl::output_read_only");
    assert_eq!(fs::read_to_string(&ro).expect("read"), "keep me\n");
    assert_eq!(mode(&ro), 0o444);
    assert_eq!(leftovers(dir.path(), &["ro.txt"]), Vec::<String>::new());
}

/// A user other than root, in a folder they may write, and a file they may
/// not (root's, 0644): the rename would succeed, so porl must check.
#[test]
fn another_users_file_is_read_only_to_a_non_root_user() {
    let test = "another_users_file_is_read_only_to_a_non_root_user";
    if !euid_is_root() {
        crate::common::skip::required(test, "switching to user nobody (setpriv) needs root");
        return;
    }
    let as_nobody = || {
        let mut c = std::process::Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups"]);
        c.arg(assert_cmd::cargo::cargo_bin("porl"));
        c.current_dir(env!("CARGO_MANIFEST_DIR"));
        c
    };
    match as_nobody().arg("--version").output() {
        Ok(o) if o.status.success() => {}
        _ => {
            // Whether user nobody may reach the build folder depends on
            // where the clone lies, which no test can choose.
            crate::common::skip::skipped(
                test,
                "user nobody cannot run porl here (no setpriv, or the binary is private)",
            );
            return;
        }
    }
    let dir = tempfile::tempdir().expect("temp dir");
    fs::set_permissions(dir.path(), fs::Permissions::from_mode(0o777)).expect("chmod");
    let theirs = dir.path().join("root.txt");
    fs::write(&theirs, "root's\n").expect("write");
    fs::set_permissions(&theirs, fs::Permissions::from_mode(0o644)).expect("chmod");
    let out = as_nobody()
        .args(["generate", "rooms", "1", "-o"])
        .arg(&theirs)
        .env("NO_COLOR", "1")
        .output()
        .expect("porl runs");
    assert_refused(&out, "porl::output_read_only");
    assert_eq!(fs::read_to_string(&theirs).expect("read"), "root's\n");
    assert_eq!(leftovers(dir.path(), &["root.txt"]), Vec::<String>::new());
}

#[test]
fn a_directory_is_an_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sub = dir.path().join("sub");
    fs::create_dir(&sub).expect("mkdir");
    fs::write(sub.join("inside"), "x").expect("write");
    let out = generate_to(&sub);
    assert_refused(&out, "porl::output_is_directory");
    assert!(sub.is_dir());
    assert_eq!(leftovers(&sub, &["inside"]), Vec::<String>::new());
    assert_eq!(leftovers(dir.path(), &["sub"]), Vec::<String>::new());
}

#[test]
fn a_path_in_a_missing_folder_is_an_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = generate_to(&dir.path().join("missing/out.dom"));
    assert_refused(&out, "porl::output_missing_directory");
    assert_eq!(leftovers(dir.path(), &[]), Vec::<String>::new());
}

/// A target that would be refused is refused before the computation, and
/// then no other file is written: learn's CSV is not left without its plot.
#[test]
fn a_bad_target_is_refused_before_any_work_or_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let csv = dir.path().join("episodes.csv");
    let t0 = Instant::now();
    let out = porl()
        .args([
            "learn",
            "domains/one_room.dom",
            "--method",
            "flat:0.1",
            "--runs",
            "1",
            "--steps",
            "5000",
            "--csv",
        ])
        .arg(&csv)
        .arg("--plot")
        .arg(dir.path().join("missing/curve.svg"))
        .output()
        .expect("porl runs");
    assert_refused(&out, "porl::output_missing_directory");
    assert!(
        !csv.exists(),
        "the CSV was written although the plot cannot be"
    );
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("optimum"),
        "the optimum was computed before the refusal"
    );
    assert!(t0.elapsed() < Duration::from_secs(60));
}

/// A new file gets 0644 minus the umask.
#[test]
fn a_new_file_gets_0644_minus_the_umask() {
    let dir = tempfile::tempdir().expect("temp dir");
    let new = dir.path().join("new.dom");
    let bin = assert_cmd::cargo::cargo_bin("porl");
    let status = std::process::Command::new("sh")
        .arg("-c")
        .arg("umask 027 && exec \"$0\" generate rooms 1 -o \"$1\"")
        .arg(&bin)
        .arg(&new)
        .status()
        .expect("sh runs");
    assert!(status.success());
    assert_eq!(mode(&new), 0o640);
}

/// A write that fails half-way (here the file size limit, `ulimit -f`, with
/// SIGXFSZ ignored so that write(2) returns EFBIG) removes the temporary
/// file, leaves the target as it was and says `porl::output_file`.
#[test]
fn a_failed_write_removes_the_temporary_file_and_keeps_the_target() {
    let dir = tempfile::tempdir().expect("temp dir");
    let target = dir.path().join("flat.json");
    fs::write(&target, "old export\n").expect("write");
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 100 && exec \"$0\" export domains/breakfast.dom -o \"$1\"")
        .arg(assert_cmd::cargo::cargo_bin("porl"))
        .arg(&target)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .output()
        .expect("sh runs");
    assert_refused(&out, "porl::output_file");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("File too large"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(fs::read_to_string(&target).expect("read"), "old export\n");
    assert_eq!(leftovers(dir.path(), &["flat.json"]), Vec::<String>::new());
}

/// A temporary file that a SIGKILLed porl left beside the target is removed
/// by the next write once its process is gone; a live one is kept.
#[test]
fn a_stale_temporary_file_of_a_dead_porl_is_removed() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out.dom");
    // Above the largest pid Linux hands out (2^22): no such process.
    let dead = dir.path().join(".out.dom.porl-tmp-4194999-AbCdEf");
    let live = dir
        .path()
        .join(format!(".out.dom.porl-tmp-{}-AbCdEf", std::process::id()));
    let young = dir.path().join(".out.dom.porl-tmp-4194998-AbCdEf");
    for p in [&dead, &live, &young] {
        fs::write(p, "partial").expect("write");
    }
    for p in [&dead, &live] {
        let touched = std::process::Command::new("touch")
            .args(["-d", "2 hours ago"])
            .arg(p)
            .status()
            .expect("touch runs");
        assert!(touched.success());
    }
    let o = generate_to(&out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dead.exists(), "the dead process's file is removed");
    assert!(live.exists(), "a live process's file is kept");
    assert!(
        young.exists(),
        "a file written to within the minute is kept"
    );
}

/// A child that is killed and reaped when the test ends, passed or failed:
/// a failed assertion must not leave a multi-GB export running.
struct Reaped(Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Start a long export of breakfast (multi-GB of JSON) into `target`, wait
/// until its temporary file exists, send `sig`; for the test `test`.
fn interrupted_export(test: &str, sig: &str, signo: u32, status: i32) {
    if ignores(signo) {
        // Set by whatever started `cargo test`, which no test can choose.
        crate::common::skip::skipped(
            test,
            &format!("this test process ignores SIG{sig}, and porl inherits that"),
        );
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let target = dir.path().join("flat.json");
    fs::write(&target, "old export\n").expect("write");
    let mut guard = Reaped(
        spawn_porl()
            .args(["export", "domains/breakfast.dom", "--format", "json", "-o"])
            .arg(&target)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("porl starts"),
    );
    let child = &mut guard.0;
    let t0 = Instant::now();
    while leftovers(dir.path(), &["flat.json"]).is_empty() && t0.elapsed() < Duration::from_secs(30)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    let tmp = leftovers(dir.path(), &["flat.json"]);
    assert!(!tmp.is_empty(), "no temporary file appeared within 30 s");
    // Some data in it first.
    std::thread::sleep(Duration::from_millis(500));
    let killed = std::process::Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(child.id().to_string())
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let t1 = Instant::now();
    let done = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if t1.elapsed() > Duration::from_secs(30) {
            panic!("porl did not stop within 30 s of SIG{sig}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    let _ = child.stderr.take().map(|mut e| e.read_to_string(&mut err));
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        leftovers(dir.path(), &["flat.json"]),
        Vec::<String>::new(),
        "temporary file left behind"
    );
    assert_eq!(fs::read_to_string(&target).expect("read"), "old export\n");
    assert_eq!(done.code(), Some(status), "status {done:?}, stderr:\n{err}");
    assert!(
        tmp.iter().all(|n| n.starts_with(".flat.json.porl-tmp-")),
        "a file SIGKILL would leave is named recognisably: {tmp:?}"
    );
}

#[test]
fn sigterm_during_an_export_removes_the_temporary_file() {
    interrupted_export(
        "sigterm_during_an_export_removes_the_temporary_file",
        "TERM",
        15,
        143,
    );
}

#[test]
fn sigint_during_an_export_removes_the_temporary_file() {
    interrupted_export(
        "sigint_during_an_export_removes_the_temporary_file",
        "INT",
        2,
        130,
    );
}

/// Run porl with its standard output a pipe whose reader is gone, or that
/// reads one line and leaves: exit 0, no panic, nothing on stderr.
fn closed_stdout(args: &[&str], read_one_line: bool) {
    let mut child = spawn_porl()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("porl starts");
    let stdout = child.stdout.take().expect("piped");
    if read_one_line {
        let mut line = String::new();
        BufReader::new(stdout).read_line(&mut line).expect("a line");
        assert!(!line.is_empty());
    } else {
        drop(stdout);
    }
    let t0 = Instant::now();
    let mut err = String::new();
    child
        .stderr
        .take()
        .expect("piped")
        .read_to_string(&mut err)
        .expect("stderr");
    let status = child.wait().expect("wait");
    assert!(!err.contains("panicked"), "porl {args:?} panicked:\n{err}");
    assert_eq!(status.code(), Some(0), "porl {args:?}: {status:?}\n{err}");
    assert!(err.is_empty(), "porl {args:?} complained:\n{err}");
    assert!(
        t0.elapsed() < Duration::from_secs(60),
        "porl {args:?} went on writing to nobody"
    );
}

#[test]
fn simulate_into_a_closed_pipe_exits_quietly() {
    closed_stdout(
        &["simulate", "domains/one_room.dom", "--steps", "10000"],
        false,
    );
}

#[test]
fn learn_into_a_closed_pipe_exits_quietly() {
    let learn = [
        "learn",
        "domains/one_room.dom",
        "--method",
        "flat:0.1",
        "--runs",
        "1",
        "--steps",
        "5000",
        "--no-optimum",
    ];
    closed_stdout(&learn, false);
    closed_stdout(&learn, true);
}

#[test]
fn check_into_a_closed_pipe_exits_quietly() {
    closed_stdout(&["check", "domains/one_room.dom"], false);
}

/// The multi-GB export stops at the first write to a closed pipe.
#[test]
fn export_into_a_closed_pipe_stops_quietly() {
    closed_stdout(
        &["export", "domains/breakfast.dom", "--format", "json"],
        true,
    );
}

/// The learn command writes its files even when its reader has gone.
#[test]
fn learn_still_writes_its_plot_when_stdout_is_closed() {
    let dir = tempfile::tempdir().expect("temp dir");
    let plot = dir.path().join("curve.svg");
    let mut child = spawn_porl()
        .args([
            "learn",
            "domains/one_room.dom",
            "--method",
            "flat:0.1",
            "--runs",
            "1",
            "--steps",
            "5000",
            "--no-optimum",
            "--plot",
        ])
        .arg(&plot)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("porl starts");
    drop(child.stdout.take());
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(0));
    assert!(fs::read_to_string(&plot).expect("drawn").contains("<svg"));
}

/// Run porl with standard error a pipe whose reader is gone.
fn closed_stderr(args: &[&str]) -> std::process::ExitStatus {
    let mut child = spawn_porl()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("porl starts");
    drop(child.stderr.take());
    child.wait().expect("wait")
}

/// An error report with nowhere to go still ends with status 1, not a panic.
#[test]
fn an_error_with_stderr_closed_exits_one() {
    let status = closed_stderr(&["check", "domains/no_such_file.dom"]);
    assert_eq!(status.code(), Some(1), "{status:?}");
}

/// learn's progress line on stderr (the optimum) must not panic either.
#[test]
fn learn_progress_with_stderr_closed_exits_zero() {
    let status = closed_stderr(&[
        "learn",
        "domains/one_room.dom",
        "--method",
        "flat:0.1",
        "--runs",
        "1",
        "--steps",
        "5000",
    ]);
    assert_eq!(status.code(), Some(0), "{status:?}");
}
