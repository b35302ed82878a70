//! Hostile input, round three: the paths that came after the first rounds
//! (lowering the constructs that read variables, the abstract states of a
//! discovery from the rules, the state checks) count what they build
//! against one budget before they build it. Every input runs under a
//! 4 GiB address-space limit (`prlimit --as`), so a path that allocates
//! before it checks aborts instead of passing.

use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

use super::write;

/// The address space every command here runs in.
const ADDRESS_SPACE: u64 = 4 << 30;

/// Runs `porl ARGS… FILE` under [`ADDRESS_SPACE`], killed after `limit`.
fn run_limited(args: &[&str], file: &Path, limit: Duration) -> Output {
    let mut cmd = assert_cmd::Command::new("prlimit");
    cmd.arg(format!("--as={ADDRESS_SPACE}"))
        .arg(env!("CARGO_BIN_EXE_porl"))
        .args(args)
        .arg(file)
        .env("NO_COLOR", "1")
        .env_remove("RUST_BACKTRACE")
        .timeout(limit);
    let t0 = Instant::now();
    let out = cmd.output().expect("prlimit (util-linux) runs");
    let took = t0.elapsed();
    assert!(
        took < limit,
        "porl {args:?} {} ran for {took:?}",
        file.display()
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "porl {args:?} {}: {:?}\n{stderr}",
        file.display(),
        out.status
    );
    out
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Forty `else` lines: each would be the negation of every clause before
/// it, doubling the guard each time. Only the last clause may be `else`,
/// and a misplaced one is not lowered at all.
#[test]
fn misplaced_elses_are_refused_before_they_are_lowered() {
    let dir = tempfile::tempdir().unwrap();
    let clauses: String = (0..3)
        .map(|k| format!("  when x = {k} -> x := {}\n", k + 1))
        .chain((0..40).map(|_| "  else -> stay\n".to_string()))
        .collect();
    let src = format!(
        "domain d\nvar x : 0..255\naction a\n{clauses}action done when x = 255 -> terminate\n\
         start x = 0\n"
    );
    let file = write(&dir, "else40.dom", &src);
    let out = run_limited(&["check"], &file, Duration::from_secs(10));
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("porl::misplaced_else"),
        "{}",
        stderr(&out)
    );
}

/// 300 comparisons between variables, each of 65,536 cases: each alone is
/// within the case limit, but together they would take gigabytes. The
/// domain's one budget of lowered conditions refuses the comparison that
/// passes it, naming its statement.
#[test]
fn comparisons_share_one_budget() {
    let dir = tempfile::tempdir().unwrap();
    let actions: String = (0..300)
        .map(|i| format!("action a{i} when b < c -> b := {}\n", i % 2))
        .collect();
    let src = format!(
        "domain d\nvar b : 0..1\nvar c : 0..32767\n{actions}\
         action done when b = 1 -> terminate\nstart b = 0 & c = 0\n"
    );
    let file = write(&dir, "compare.dom", &src);
    let out = run_limited(&["check"], &file, Duration::from_secs(20));
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("porl::too_many_cases"), "{text}");
    assert!(text.contains("lowered rules (nodes)"), "{text}");
    // The span points at a comparison past the budget, not at the first.
    assert!(!text.contains("action a0 when"), "{text}");
}

/// A guard that the cases of its clause cannot resolve is copied into
/// each of them: 65,536 copies of 1,000 alternatives are refused by the
/// budget instead of being built.
#[test]
fn a_guard_copied_into_every_case_counts_every_copy() {
    let dir = tempfile::tempdir().unwrap();
    let guard: Vec<String> = (0..1000).map(|k| format!("z = {}", 2 * k)).collect();
    let src = format!(
        "domain d\nvar x : 0..255\nvar y : 0..255\nvar z : 0..1999\n\
         action a when {} -> x := (x + y) % 256\naction done when x = 255 -> terminate\n\
         start x = 0 & y = 0 & z = 0\n",
        guard.join(" | ")
    );
    let file = write(&dir, "expand.dom", &src);
    let out = run_limited(&["check"], &file, Duration::from_secs(20));
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("porl::too_many_cases"), "{text}");
    assert!(text.contains("lowered rules (nodes)"), "{text}");
}

/// Per-case work reads tables built once per clause: a copy between two
/// variables of 65,536 values, and an assignment from an expression beside
/// 20,000 consts, each lower 65,536 cases in seconds (they took minutes
/// when each case searched the labels or cloned the consts).
#[test]
fn cases_read_shared_tables() {
    let dir = tempfile::tempdir().unwrap();
    let copy = "domain copy\nvar p : 0..65535\nvar q : 0..65535\naction c -> p := q\n\
                action d -> q := (q + 1) % 65536\naction done when p = 65535 -> terminate\n\
                start p = 0 & q = 0\n";
    let consts: String = (0..20_000).map(|i| format!("const c{i} = {i}\n")).collect();
    let dec = format!(
        "domain consts\n{consts}var x : 0..65535\naction dec -> x := x - 1\n\
         action done when x = 0 -> terminate\nstart x = 65535\n"
    );
    for (name, src) in [("copy.dom", copy.to_string()), ("consts.dom", dec)] {
        let file = write(&dir, name, &src);
        let out = run_limited(&["check"], &file, Duration::from_secs(40));
        assert!(out.status.success(), "{name}: {}", stderr(&out));
    }
}

/// 5,000 `into` rules on a 1000×1000 grid: each rule keeps the cells it
/// names, not a flag per cell of the grid (5 GB before), and a move whose
/// clauses cannot fit the domain's total is refused before it builds them.
#[test]
fn into_rules_keep_what_they_name() {
    let dir = tempfile::tempdir().unwrap();
    let rules: String = (0..5000)
        .map(|i| format!("  into {{({}, {})}} -> blocked\n", i % 1000, i / 1000))
        .collect();
    let src = format!(
        "domain d\ngrid g 1000 x 1000\nvar agent : g\nmove agent : north south east west\n\
         {rules}action leave when agent = (999, 999) -> terminate\nstart agent = (0, 0)\n"
    );
    let file = write(&dir, "into.dom", &src);
    let out = run_limited(&["check"], &file, Duration::from_secs(60));
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("porl::too_many_cases"), "{text}");
    assert!(text.contains("the domain's lowered rules"), "{text}");
}

/// The abstract states are the product of the variables' regions: three
/// variables of 10,000 singleton regions each would be 10^12 tuples. Their
/// count is checked against the memory budget before any is built.
#[test]
fn abstract_states_are_counted_before_they_are_built() {
    let dir = tempfile::tempdir().unwrap();
    let src = "domain three\nvar a : 0..9999\nvar b : 0..9999\nvar c : 0..9999\n\
               action sa -> a := 0\naction sb -> b := 0\naction sc -> c := 0\n\
               goal when a = 1 & b = 1 & c = 1\nreward -1 per step\n\
               start a = 5 & b = 5 & c = 5\n";
    let file = write(&dir, "three.dom", src);
    let out = run_limited(&["compile"], &file, Duration::from_secs(30));
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("porl::memory_budget"), "{text}");
    assert!(text.contains("the abstract states"), "{text}");
}

/// `#` starts a comment everywhere, a map included: right after the
/// opening brace and after a row.
#[test]
fn a_hash_in_a_map_is_a_comment() {
    let dir = tempfile::tempdir().unwrap();
    let src = "domain d\ngrid g 3 x 2 { # the room, } and all\n  +-+-+-+\n  |. . .| # north row\n\
               \x20 + + + +\n  |. . .|\n  +-+-+-+\n}\nvar agent : g\n\
               move agent : north south east west\n\
               action leave when agent = (2, 1) -> terminate\nstart agent = (0, 0)\n";
    let file = write(&dir, "hash.dom", src);
    let out = run_limited(&["check"], &file, Duration::from_secs(10));
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run_limited(&["fmt", "--check"], &file, Duration::from_secs(10));
    assert!(
        !stderr(&out).contains("porl::format_failed"),
        "{}",
        stderr(&out)
    );
}
