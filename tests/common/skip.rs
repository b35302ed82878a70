//! Tests that need what a machine may lack (a Python with stormpy or
//! gymnasium, root): where the need is missing they are skipped, and say
//! so, except under CI, where a missing need fails them. CI is the
//! variable `CI` set to anything but the empty string, as `.ci/run` sets
//! it; nowhere does a test that did not run report a pass in silence.

use std::io::Write;

/// Whether this is CI: `CI` set and not empty.
pub fn in_ci() -> bool {
    std::env::var_os("CI").is_some_and(|v| !v.is_empty())
}

/// `test` cannot run here, for the reason `why`: under CI a failure (this
/// panics), elsewhere skipped with a line on standard error. The caller
/// returns when this returns.
pub fn required(test: &str, why: &str) {
    assert!(
        !in_ci(),
        "{test} cannot run: {why}. Under CI (CI is set) it must run, so this is a failure: \
         give the machine what the test needs"
    );
    say_skipped(test, &format!("{why} (with CI set, a failure)"));
}

/// `test` cannot run here, for the reason `why`, which no machine CI runs
/// on can be counted on to avoid (a folder another user cannot read, a
/// signal the parent process ignores): skipped, under CI too, with a line
/// on standard error.
pub fn skipped(test: &str, why: &str) {
    say_skipped(test, why);
}

fn say_skipped(test: &str, why: &str) {
    // libtest captures `eprintln!` and shows it for failed tests only; a
    // write to the standard error handle itself is not captured, so the
    // line shows in a plain `cargo test` too (and with `--nocapture`).
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
}
