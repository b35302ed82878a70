//! Progress bars: drawn on a terminal, never in piped or redirected output.
//!
//! The terminal cases run `porl` under `script(1)` (util-linux), which gives
//! it a pseudo-terminal and copies what it draws to `script`'s standard
//! output.

use std::process::Command;

/// What a drawn bar leaves in the output: carriage returns and cursor
/// movement, the bar's characters, and the template's ETA.
fn has_bar(out: &str) -> bool {
    out.contains('\r')
        || out.contains("\u{1b}[")
        || out.contains("eta ")
        || out.chars().any(|c| ('\u{2580}'..='\u{259f}').contains(&c))
}

fn porl() -> &'static str {
    env!("CARGO_BIN_EXE_porl")
}

/// The commands whose long passes report progress: the exact pass, the
/// flat model and value iteration, the region models and the root, HEXQ.
const RUNS: &[&[&str]] = &[
    &["solve", "domains/maze_e.dom"],
    &["compile", "--hexq", "domains/maze_e.dom"],
    &["stats", "domains/maze_e.dom"],
];

#[test]
fn piped_output_holds_no_progress_bar() {
    for args in RUNS {
        let out = Command::new(porl())
            .args(*args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .env("NO_COLOR", "1")
            .output()
            .expect("porl runs");
        assert!(out.status.success(), "porl {args:?} failed");
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stdout.is_empty(), "porl {args:?} printed nothing");
        assert!(!has_bar(&stdout), "porl {args:?} stdout: {stdout:?}");
        assert!(!has_bar(&stderr), "porl {args:?} stderr: {stderr:?}");
    }
}

/// `command` run by `sh` on a 100-column pseudo-terminal: what reached
/// the terminal, with the terminal's line ends (`\r\n`) made plain.
fn on_terminal(command: &str) -> String {
    let out = Command::new("script")
        .args([
            "-qefc",
            &format!("stty cols 100 rows 40; {command}"),
            "/dev/null",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .output()
        .expect("script(1) from util-linux must be installed");
    assert!(out.status.success(), "{command} failed under script(1)");
    String::from_utf8_lossy(&out.stdout).replace("\r\n", "\n")
}

#[test]
fn a_terminal_shows_the_bar_and_a_redirected_stdout_hides_it() {
    let solve = format!("{} solve domains/maze_e.dom", porl());
    // Both streams on the terminal: the bar of some phase is drawn.
    let shown = on_terminal(&solve);
    assert!(has_bar(&shown), "no bar on a terminal: {shown:?}");
    assert!(shown.contains("eta"), "no ETA on a terminal: {shown:?}");
    // Standard error still on the terminal, standard output to a file: no
    // bar, and nothing else on the terminal.
    let dir = tempfile::tempdir().expect("a temporary directory");
    let file = dir.path().join("solve.txt");
    let hidden = on_terminal(&format!("{solve} > {}", file.display()));
    assert!(
        !has_bar(&hidden),
        "a bar with stdout redirected: {hidden:?}"
    );
    let text = std::fs::read_to_string(&file).expect("the redirected output");
    assert!(text.contains("hierarchical value"), "{text}");
    assert!(!has_bar(&text), "a bar in the redirected output: {text:?}");
}
