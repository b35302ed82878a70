//! The `porl` binary itself: exit codes, what it prints, and files written
//! whole or not at all.

mod common;

use assert_cmd::Command;
use predicates::prelude::*;

fn porl() -> Command {
    let mut cmd = Command::cargo_bin("porl").expect("the porl binary is built");
    cmd.env("NO_COLOR", "1").env_remove("RUST_BACKTRACE");
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd
}

fn stdout_of(args: &[&str]) -> String {
    let out = porl().args(args).output().expect("porl runs");
    assert!(
        out.status.success(),
        "porl {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

/// `porl check` on every bundled domain, snapshotted.
#[test]
fn check_summarises_every_bundled_domain() {
    common::with_snapshots(|| {
        for name in common::bundled_all() {
            let path = format!("domains/{name}.dom");
            insta::assert_snapshot!(format!("check@{name}"), stdout_of(&["check", &path]));
        }
    });
}

#[test]
fn check_reports_the_flat_sizes_of_the_issue() {
    let one = stdout_of(&["check", "domains/one_room.dom"]);
    assert!(one.contains("flat |S|×|A|       400"), "{one}");
    let breakfast = stdout_of(&["check", "domains/breakfast.dom"]);
    assert!(
        breakfast.contains("flat |S|×|A|       13,130,000"),
        "{breakfast}"
    );
    assert!(
        breakfast.contains("valid states |S|   1,010,000"),
        "{breakfast}"
    );
}

/// Every invalid fixture exits 1 with its diagnostic code on stderr and
/// nothing on stdout.
#[test]
fn invalid_fixtures_exit_one_with_a_coded_diagnostic() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/invalid");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).expect("fixtures") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "dom") {
            continue;
        }
        let src = std::fs::read_to_string(&path).expect("fixture reads");
        let mut args = vec!["check".to_string(), path.display().to_string()];
        for line in src.lines() {
            if let Some(kv) = line.trim().strip_prefix("# --set ") {
                args.push("--set".into());
                args.push(kv.trim().into());
            }
        }
        porl()
            .args(&args)
            .assert()
            .code(1)
            .stdout(predicate::str::is_empty())
            .stderr(predicate::str::contains("porl::"));
        seen += 1;
    }
    assert!(seen >= 25, "at least 25 invalid fixtures, found {seen}");
}

#[test]
fn a_missing_file_is_an_error_not_a_panic() {
    porl()
        .args(["check", "domains/no_such.dom"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("cannot read domains/no_such.dom"))
        .stderr(predicate::str::contains("panicked").not());
}

#[test]
fn an_unknown_override_is_a_diagnostic() {
    porl()
        .args(["check", "domains/one_room.dom", "--set", "slpi=0"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("porl::unknown_override"));
    porl()
        .args(["check", "domains/one_room.dom", "--set", "slip"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("porl::usage"))
        .stderr(predicate::str::contains("expected NAME=VALUE"));
}

#[test]
fn the_state_limit_is_a_clear_error() {
    porl()
        .args(["export", "domains/breakfast.dom", "--max-states", "1000"])
        .assert()
        .code(1)
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("porl::state_limit"))
        .stderr(predicate::str::contains("--max-states"));
    porl()
        .args([
            "compile",
            "domains/breakfast.dom",
            "--discovery",
            "exact",
            "--max-states",
            "1000",
        ])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("porl::state_limit"));
}

#[test]
fn stats_prints_the_one_room_row() {
    let out = stdout_of(&["stats", "domains/one_room.dom"]);
    let row = out.lines().nth(1).expect("a row");
    let cols: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(
        &cols[..9],
        ["one_room", "400", "1", "1.00", "1", "0.250", "20.25", "81", "610"]
    );
    let json: serde_json::Value = serde_json::from_str(&stdout_of(&[
        "stats",
        "domains/one_room.dom",
        "--format",
        "json",
    ]))
    .expect("JSON rows");
    assert_eq!(json[0]["domain"], "one_room");
    assert_eq!(json[0]["total_entries"], 81);
    assert_eq!(json[0]["hexq_entries"], 610);
}

#[test]
fn compile_writes_the_output_file_whole() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("one_room.json");
    porl()
        .args(["compile", "domains/one_room.dom", "--format", "json", "-o"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::is_empty());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("written")).expect("JSON");
    assert_eq!(json["stats"]["total_entries"], 81);
    // Nothing but the output is left in the folder.
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 1);
}

#[test]
fn a_failing_compile_leaves_no_output_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("bad.txt");
    porl()
        .args(["compile", "tests/fixtures/invalid/aliasing.dom", "-o"])
        .arg(&out)
        .assert()
        .code(1);
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
}

/// The output without its first two lines (domain and discovery).
fn strip_discovery(s: &str) -> String {
    s.lines().skip(2).collect::<Vec<_>>().join("\n")
}

#[test]
fn compile_says_which_discovery_it_used() {
    let auto = stdout_of(&["compile", "domains/one_room.dom"]);
    assert!(
        auto.contains("discovery  structure (from the rules, 4 queries)"),
        "{auto}"
    );
    let exact = stdout_of(&["compile", "domains/one_room.dom", "--discovery", "exact"]);
    assert!(
        exact.contains("discovery  exact (400 state-action pairs)"),
        "{exact}"
    );
    assert_eq!(strip_discovery(&auto), strip_discovery(&exact));
    let sampled = stdout_of(&[
        "compile",
        "domains/one_room.dom",
        "--discovery",
        "sample",
        "--explore-steps",
        "200000",
        "--seed",
        "3",
    ]);
    assert!(
        sampled.contains("discovery  sampled (200000 exploration steps, seed 3)"),
        "{sampled}"
    );
    // Past the enumeration limit the default still decomposes, from the
    // rules; exact discovery refuses, and no long run starts unasked.
    let small = stdout_of(&["compile", "domains/one_room.dom", "--max-states", "10"]);
    assert!(
        small.contains("discovery  structure (from the rules"),
        "{small}"
    );
    porl()
        .args(["compile", "domains/one_room.dom", "--max-states", "10"])
        .args(["--discovery", "exact"])
        .assert()
        .code(1)
        .stdout("")
        .stderr(predicate::str::contains("porl::state_limit"));
    assert_eq!(strip_discovery(&exact), strip_discovery(&sampled));
}

#[test]
fn dot_output_names_the_multi_tasking_action() {
    let dot = stdout_of(&["compile", "domains/one_room.dom", "--format", "dot"]);
    assert!(dot.starts_with("digraph \"one_room\" {"));
    assert!(dot.contains("label=\"(x=2, y=9, north)\""));
}

#[test]
fn simulate_reports_rates_and_returns() {
    const ARGS: [&str; 6] = [
        "simulate",
        "domains/one_room.dom",
        "--steps",
        "200000",
        "--seed",
        "5",
    ];
    let out = stdout_of(&ARGS);
    let field = |out: &str, key: &str| -> f64 {
        let line = out
            .lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("{key} missing from\n{out}"));
        line[key.len()..].trim().parse().expect("a number")
    };
    let episodes = field(&out, "episodes completed");
    let ret = field(&out, "mean return");
    let len = field(&out, "mean length");
    assert!(field(&out, "steps per second") > 0.0);
    // A random walk leaves the room now and then; every step costs 1, so
    // the mean return is minus the mean length, and the episodes and their
    // lengths fit in the 200,000 steps.
    assert!(episodes >= 10.0, "{out}");
    assert!((ret + len).abs() < 1e-3, "{out}");
    assert!(episodes * len <= 200_000.0 + 1e-6, "{out}");
    // The same seed gives the same episodes; only the speed differs.
    let again = stdout_of(&ARGS);
    let stable = |s: &str| {
        s.lines()
            .filter(|l| !l.starts_with("steps per second"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(stable(&out), stable(&again));
    let episodes: u64 = out
        .lines()
        .find_map(|l| l.strip_prefix("episodes completed"))
        .and_then(|v| v.trim().parse().ok())
        .expect("a count");
    assert!(
        episodes > 100,
        "a random walk leaves the room often: {episodes}"
    );
}

#[test]
fn export_writes_json_to_a_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("flat.json");
    porl()
        .args(["export", "domains/one_room.dom", "--format", "json", "-o"])
        .arg(&out)
        .assert()
        .success();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("written")).expect("JSON");
    assert_eq!(json["transitions"].as_array().map(Vec::len), Some(400));
}

/// Output files get the usual permissions, not the temporary file's 0600.
#[cfg(unix)]
#[test]
fn output_files_are_readable_by_others() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("one_room.txt");
    porl()
        .args(["compile", "domains/one_room.dom", "-o"])
        .arg(&out)
        .assert()
        .success();
    let mode = std::fs::metadata(&out)
        .expect("written")
        .permissions()
        .mode();
    assert_eq!(mode & 0o044, 0o044, "mode {mode:o}");
}

// ---------------------------------------------------------------- porl fmt

/// A domain in no particular layout, and the same in porl's.
const MESSY: &str = "domain  d # the name\nvar x:0..3\naction go when x<3 -> x:=3\n";
const TIDY: &str = "domain d  # the name\nvar x : 0..3\naction go\n  when x < 3 -> x := 3\n";

/// `porl fmt DIR` rewrites the `.dom` files that change, names them on
/// standard error, and leaves the formatted ones and other files alone.
#[cfg(unix)]
#[test]
fn fmt_rewrites_only_the_files_that_change() {
    use std::os::unix::fs::MetadataExt;
    let dir = tempfile::tempdir().expect("temp dir");
    let (a, b, c) = (
        dir.path().join("a.dom"),
        dir.path().join("b.dom"),
        dir.path().join("c.txt"),
    );
    std::fs::write(&a, MESSY).expect("write");
    std::fs::write(&b, TIDY).expect("write");
    std::fs::write(&c, MESSY).expect("write");
    let inode = std::fs::metadata(&b).expect("b").ino();
    let out = porl().arg("fmt").arg(dir.path()).output().expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        format!("formatted {}\n", a.display())
    );
    assert_eq!(std::fs::read_to_string(&a).expect("a"), TIDY);
    assert_eq!(
        std::fs::metadata(&b).expect("b").ino(),
        inode,
        "b was rewritten"
    );
    assert_eq!(std::fs::read_to_string(&c).expect("c"), MESSY);
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 3);
    // A second run has nothing to do.
    porl()
        .arg("fmt")
        .arg(&a)
        .arg(&b)
        .assert()
        .success()
        .stderr(predicate::str::is_empty());
}

/// `--check` changes nothing, prints a diff of each file that would change
/// and exits 1 with `porl::not_formatted`; 0 when every file is formatted.
#[test]
fn fmt_check_prints_a_diff_and_exits_one() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (a, b) = (dir.path().join("a.dom"), dir.path().join("b.dom"));
    std::fs::write(&a, MESSY).expect("write");
    std::fs::write(&b, TIDY).expect("write");
    let out = porl()
        .args(["fmt", "--check"])
        .arg(&a)
        .arg(&b)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let name = a.display();
    assert_eq!(
        stdout,
        format!(
            "--- {name}\n+++ {name} (formatted)\n@@ -1,3 +1,4 @@\n-domain  d # the name\n\
             -var x:0..3\n-action go when x<3 -> x:=3\n+domain d  # the name\n+var x : 0..3\n\
             +action go\n+  when x < 3 -> x := 3\n"
        )
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("porl::not_formatted"), "{stderr}");
    assert!(stderr.contains("1 of 2 files is not formatted"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&a).expect("a"), MESSY);
    porl()
        .args(["fmt", "--check"])
        .arg(&b)
        .assert()
        .success()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::is_empty());
    porl()
        .args(["fmt", "--check", "domains/"])
        .assert()
        .success();
}

/// `-` reads standard input and prints to standard output; `--stdout`
/// prints a file's formatted text and leaves the file alone.
#[test]
fn fmt_prints_to_standard_output() {
    porl()
        .args(["fmt", "-"])
        .write_stdin(MESSY)
        .assert()
        .success()
        .stdout(TIDY);
    porl()
        .args(["fmt", "--check", "-"])
        .write_stdin(MESSY)
        .assert()
        .code(1)
        .stdout(predicate::str::contains("--- <stdin>"));
    let dir = tempfile::tempdir().expect("temp dir");
    let a = dir.path().join("a.dom");
    std::fs::write(&a, MESSY).expect("write");
    porl()
        .args(["fmt", "--stdout"])
        .arg(&a)
        .assert()
        .success()
        .stdout(TIDY)
        .stderr(predicate::str::is_empty());
    assert_eq!(std::fs::read_to_string(&a).expect("a"), MESSY);
}

/// A syntax error is the usual diagnostic: exit 1, the file untouched; the
/// other files are formatted all the same.
#[test]
fn fmt_reports_syntax_errors_and_goes_on() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (bad, good) = (dir.path().join("bad.dom"), dir.path().join("good.dom"));
    let broken = "domain d\nvar x 0..3\n";
    std::fs::write(&bad, broken).expect("write");
    std::fs::write(&good, MESSY).expect("write");
    let out = porl().arg("fmt").arg(dir.path()).output().expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("porl::syntax"), "{stderr}");
    assert!(stderr.contains("formatted"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&bad).expect("bad"), broken);
    assert_eq!(std::fs::read_to_string(&good).expect("good"), TIDY);
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 2);
    porl()
        .args(["fmt", "tests/fixtures/missing.dom"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("porl::unreadable"));
}

/// A symlink's target is rewritten and the link kept; a read-only file and a
/// file that is not a regular one are refused and left as they were.
#[cfg(unix)]
#[test]
fn fmt_rewrites_like_every_output_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("temp dir");
    let (real, link) = (dir.path().join("real.dom"), dir.path().join("link.dom"));
    std::fs::write(&real, MESSY).expect("write");
    std::os::unix::fs::symlink(&real, &link).expect("symlink");
    porl().arg("fmt").arg(&link).assert().success();
    assert_eq!(std::fs::read_to_string(&real).expect("real"), TIDY);
    assert!(std::fs::symlink_metadata(&link)
        .expect("link")
        .file_type()
        .is_symlink());

    let ro = dir.path().join("ro.dom");
    std::fs::write(&ro, MESSY).expect("write");
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o444)).expect("chmod");
    porl()
        .arg("fmt")
        .arg(&ro)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("porl::output_read_only"));
    assert_eq!(std::fs::read_to_string(&ro).expect("ro"), MESSY);

    porl()
        .args(["fmt", "/dev/stdin"])
        .write_stdin(MESSY)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("porl::fmt_not_a_file"));
}
