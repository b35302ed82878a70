//! Issue 9, class 7: standard streams closed by the reader. The rules are in
//! src/cmd/output.rs.
#![cfg(unix)]

use std::fs;
use std::io::{BufRead, BufReader, Read};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// The binary as a plain `std::process::Command`, for spawning.
fn spawn_porl() -> std::process::Command {
    let mut cmd = std::process::Command::new(assert_cmd::cargo::cargo_bin("porl"));
    cmd.env("NO_COLOR", "1").env_remove("RUST_BACKTRACE");
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd.stdin(Stdio::null());
    cmd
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
