//! Hostile input past the front end (issue 9): domains that load but whose
//! tables, values or searches would crash, hang or eat the machine. Every
//! case ends with a `porl::` code and exit status 1, in bounded time.

use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

use super::{run, write};

/// Exit status 1 with `code` on standard error, and no panic.
fn assert_refused(out: &Output, what: &str, code: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{what}: {stderr}");
    assert!(stderr.contains(code), "{what}: no `{code}` in\n{stderr}");
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
}

/// An open W×W grid with one agent that leaves from the far corner, and a
/// fixed start.
fn open_grid(w: u32) -> String {
    format!(
        "domain open_{w}\ngrid g {w} x {w}\nvar agent : g\n\
         move agent : north south east west slip stay 0.2\n\
         action leave when agent = ({m}, {m}) -> terminate\n\
         reward -1 per step\nstart agent = (0, 0)\n",
        m = w - 1
    )
}

/// Class 5: with a small `--max-memory`, every command that builds a table
/// growing with the domain refuses before allocating it, saying how much it
/// would need.
#[test]
fn tables_are_checked_against_the_memory_budget() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(&dir, "open_300.dom", &open_grid(300));
    let budget = ["--max-memory", "1M"];
    for args in [
        &["compile"][..],
        &[
            "compile",
            "--discovery",
            "sample",
            "--explore-steps",
            "1000",
        ],
        &["stats"],
        &["solve"],
        &[
            "learn",
            "--method",
            "flat:0.1",
            "--runs",
            "1",
            "--steps",
            "100",
            "--no-optimum",
        ],
        &[
            "learn",
            "--method",
            "po-hrl",
            "--runs",
            "1",
            "--steps",
            "100",
            "--no-optimum",
        ],
    ] {
        let out = run(args, &file, &budget);
        assert_refused(&out, &format!("porl {args:?}"), "porl::memory_budget");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("would need"), "{args:?}: {stderr}");
    }
    // What streams or samples needs no table: it still runs.
    for args in [&["check"][..], &["simulate", "--steps", "1000"]] {
        let out = run(args, &file, &budget);
        assert!(out.status.success(), "porl {args:?}: {out:?}");
    }
}

/// Class 2: the SCC search on an open grid is iterative, and a large open
/// grid decomposes (one region, one abstract state).
#[test]
fn a_large_open_grid_decomposes() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(&dir, "open_300.dom", &open_grid(300));
    let out = run(&["compile", "--format", "json"], &file, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["stats"]["abstract_states"], 1);
    assert_eq!(json["variables"][0]["regions"].as_array().unwrap().len(), 1);
}

/// Class 6: a reward for every step and no cost anywhere makes the value
/// infinite; value iteration says so instead of sweeping for hours.
#[test]
fn positive_cycles_are_divergence_not_a_hang() {
    let src = "domain pay\nvar x : 0..4\naction up when x < 4 -> x := 4\naction wait -> stay\n\
               reward 1 per step\ngoal when x = 4\nstart x = 0\n";
    let dir = tempfile::tempdir().unwrap();
    let file = write(&dir, "pay.dom", src);
    let out = run(&["solve"], &file, &[]);
    assert_refused(&out, "solve", "porl::diverged");
    let out = run(&["solve", "--no-flat"], &file, &[]);
    // The hierarchy of this domain has no cycle to exploit: either it
    // solves, or it says why; it never hangs or panics.
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(matches!(out.status.code(), Some(0 | 1)), "{out:?}");
}

/// Class 6: no sweep is no value.
#[test]
fn zero_sweeps_print_no_value() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("domains/one_room.dom");
    let out = run(&["solve", "--max-sweeps", "0"], &file, &[]);
    assert_refused(&out, "solve --max-sweeps 0", "porl::invalid_option");
    assert!(out.stdout.is_empty());
    let out = run(&["solve", "--max-sweeps", "1"], &file, &[]);
    assert_refused(&out, "solve --max-sweeps 1", "porl::not_converged");
    assert!(out.stdout.is_empty());
}

/// Class 8: a space too large to enumerate is decomposed from the rules at
/// once, instead of starting a long exploration in silence; asking for
/// exact discovery is refused with the size.
#[test]
fn too_large_to_enumerate_is_decomposed_from_the_rules() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("domains/breakfast.dom");
    let t0 = Instant::now();
    let out = run(&["compile"], &file, &["--max-states", "1000"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(t0.elapsed() < Duration::from_secs(10));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("structure (from the rules"), "{stdout}");
    let out = run(
        &["compile"],
        &file,
        &["--max-states", "1000", "--discovery", "exact"],
    );
    assert_refused(&out, "compile --discovery exact", "porl::state_limit");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("1010000 states"), "{stderr}");
}

/// The default memory budget follows the machine: under a 2 GiB
/// address-space limit (`prlimit --as`), an export whose arrays the old
/// fixed 8 GiB default allowed is refused before it allocates them, with
/// the budget named, instead of aborting on a failed allocation.
#[test]
fn the_default_budget_follows_the_address_space_limit() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        &dir,
        "big.dom",
        "domain big\nvar x : 0..9999\nvar y : 0..999\n\
         action a -> x := 0\naction b -> x := 1\naction c -> y := 0\n\
         action d -> y := 1\naction e -> stay\ngoal when x = 5 & y = 5\n",
    );
    let out_file = dir.path().join("big.npz");
    let started = Instant::now();
    let out = std::process::Command::new("prlimit")
        .arg(format!("--as={}", 2u64 << 30))
        .arg(env!("CARGO_BIN_EXE_porl"))
        .args(["export", "--format", "npz", "-o"])
        .arg(&out_file)
        .arg(&file)
        .env("NO_COLOR", "1")
        .output()
        .expect("prlimit (util-linux) runs");
    assert_refused(
        &out,
        "export under a 2 GiB address space",
        "porl::memory_budget",
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Three quarters of 2 GiB, whatever the machine has beyond it.
    let words: String = stderr
        .replace('│', " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(words.contains("memory budget of 1.5 GiB"), "{stderr}");
    assert!(!out_file.exists(), "no partial file is left");
    assert!(started.elapsed() < Duration::from_secs(20));
}
