//! Hostile input (issue 9): every case is refused with a `porl::` code and
//! exit status 1 by every subcommand, in bounded time: never a panic (101),
//! an abort (134), an out-of-memory kill or a hang.
//!
//! Each test builds its input in code, writes it to a temporary directory
//! and runs `check`, `compile`, `stats`, `solve`, `simulate`, `export` and
//! `learn` on it.

mod common;

/// Round three: one budget for what lowering builds, the abstract states
/// counted before they are built, `#` in maps, all under a 4 GiB address
/// space.
#[path = "hostile/budgets.rs"]
mod budgets;
/// Class 1 and 7: output files and closed pipes.
#[path = "hostile/files.rs"]
mod files;
/// Past the front end: the memory budget, a large grid's regions, positive
/// cycles, zero sweeps and spaces too large to enumerate (classes 2, 5, 6, 8).
#[path = "hostile/runtime.rs"]
mod runtime;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use assert_cmd::Command;

/// How long one command may run before the test kills it.
const LIMIT: Duration = Duration::from_secs(20);

/// Every subcommand that loads a domain, with the arguments it needs.
const SUBCOMMANDS: [&[&str]; 7] = [
    &["check"],
    &["compile"],
    &["stats"],
    &["solve"],
    &["simulate", "--steps", "1000"],
    &["export"],
    &[
        "learn",
        "--method",
        "flat:0.1,po-hrl",
        "--runs",
        "1",
        "--steps",
        "1000",
    ],
];

/// Runs `porl ARGS… FILE EXTRA…`, killed after [`LIMIT`].
fn run(args: &[&str], file: &Path, extra: &[&str]) -> Output {
    let mut cmd = Command::cargo_bin("porl").expect("the porl binary is built");
    cmd.env("NO_COLOR", "1").env_remove("RUST_BACKTRACE");
    cmd.args(args).arg(file).args(extra).timeout(LIMIT);
    let t0 = Instant::now();
    let out = cmd.output();
    let took = t0.elapsed();
    let out = out.unwrap_or_else(|e| panic!("porl {args:?} {}: {e}", file.display()));
    assert!(
        took < LIMIT,
        "porl {args:?} {} ran for {took:?}, more than {LIMIT:?}",
        file.display()
    );
    out
}

/// Writes `src` to `name` in `dir`.
fn write(dir: &tempfile::TempDir, name: &str, src: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, src).expect("the temporary file is written");
    path
}

/// Every subcommand refuses `src` with exit status 1 and the diagnostic
/// `code` on standard error.
fn refused(name: &str, src: &str, extra: &[&str], code: &str) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let file = write(&dir, name, src);
    for args in SUBCOMMANDS {
        let out = run(args, &file, extra);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(1),
            "porl {args:?} on {name}: exit status {:?}, stderr:\n{}",
            out.status,
            tail(&stderr)
        );
        assert!(
            stderr.contains(code),
            "porl {args:?} on {name}: no `{code}` in stderr:\n{}",
            tail(&stderr)
        );
    }
}

/// The end of a long text, for messages.
fn tail(s: &str) -> &str {
    let mut start = s.len().saturating_sub(3000);
    while !s.is_char_boundary(start) {
        start += 1;
    }
    &s[start..]
}

/// A valid domain around a const definition.
fn with_const(value: &str) -> String {
    format!("domain d\nconst c = {value}\nvar x : 0..1\naction a -> x := 0\n")
}

/// `n` binary variables and one action.
fn binary_vars(n: usize) -> String {
    let mut src = String::from("domain d\n");
    for i in 0..n {
        src.push_str(&format!("var v{i} : 0..1\n"));
    }
    src.push_str("action a -> v0 := 1\n");
    src
}

/// Class 2: recursion on user input is bounded by a nesting limit with its
/// own diagnostic, and a long flat sum is no recursion at all.
#[test]
fn deep_nesting_is_refused_and_long_sums_are_fine() {
    let ifs = format!(
        "{}1{}",
        "if 1 < 2 then ".repeat(3000),
        " else 2".repeat(3000)
    );
    refused("ifs.dom", &with_const(&ifs), &[], "porl::nesting_too_deep");
    refused(
        "minus.dom",
        &with_const(&format!("{}1", "-".repeat(30_000))),
        &[],
        "porl::nesting_too_deep",
    );
    let bangs = format!(
        "domain d\nvar x : 0..1\naction a -> x := 0\ngoal when {}x = 1\n",
        "!".repeat(20_000)
    );
    refused("bangs.dom", &bangs, &[], "porl::nesting_too_deep");
    let brackets = with_const(&format!("{}1{}", "(".repeat(5000), ")".repeat(5000)));
    refused("brackets.dom", &brackets, &[], "porl::nesting_too_deep");

    // 30,000 terms on one line, and brackets in a comment: both load, and
    // the sum has its value (x : 0..1, two values).
    let dir = tempfile::tempdir().expect("a temporary directory");
    let sum = vec!["1"; 30_000].join(" + ");
    let src = format!(
        "domain d\n# {}\nconst n = {sum}\nvar x : 0..n - 29999\naction a -> x := 0\n",
        "(".repeat(500)
    );
    let file = write(&dir, "sum.dom", &src);
    let out = run(&["check"], &file, &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        tail(&String::from_utf8_lossy(&out.stderr))
    );
    assert!(stdout.contains("2 values"), "{stdout}");
}

/// Class 2, in-process: nesting at the limit parses, evaluates and drops on
/// the 2 MiB stack of a spawned thread, and a long sum needs no stack.
#[test]
fn nesting_at_the_limit_fits_a_small_stack() {
    let depth = 100;
    let cases = [
        with_const(&format!("{}1{}", "(".repeat(depth), ")".repeat(depth))),
        with_const(&format!("{}1", "-".repeat(depth))),
        with_const(&format!(
            "{}1{}",
            "if 1 < 2 then ".repeat(depth),
            " else 2".repeat(depth)
        )),
        with_const(&format!(
            "{}1{}",
            "-(".repeat(depth / 2),
            ")".repeat(depth / 2)
        )),
        format!(
            "domain d\nvar x : 0..1\naction a -> x := 0\ngoal when {}x = 1{}\n",
            "!(".repeat(depth / 2),
            ")".repeat(depth / 2)
        ),
        with_const(&vec!["1"; 100_000].join(" * ")),
    ];
    for (k, src) in cases.into_iter().enumerate() {
        let result = std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn(move || porl::compile("deep.dom", &src, &[]).map(|_| ()))
            .expect("a thread starts")
            .join()
            .expect("no stack overflow or panic");
        if let Err(report) = result {
            panic!("case {k} does not load: {report:?}");
        }
    }
}

/// Class 3: degenerate domains and unrenderable positions.
#[test]
fn degenerate_domains_are_refused() {
    refused("empty.dom", "domain d\n", &[], "porl::no_variables");
    refused(
        "no_actions.dom",
        "domain d\nvar x : 0..3\n",
        &[],
        "porl::no_actions",
    );
    // An error label at column 70,000: miette cannot pad that far.
    let long = format!(
        "domain d\nvar x : 0..1\naction a -> x := 0\n{}goal when y = 1\n",
        " ".repeat(70_000)
    );
    refused("long_line.dom", &long, &[], "porl::unknown_name");
    // Not text at all, and no file at all.
    let dir = tempfile::tempdir().expect("a temporary directory");
    let binary = dir.path().join("binary.dom");
    std::fs::write(&binary, b"domain d\n\xff\xfe\x00\n").expect("written");
    let missing = dir.path().join("missing.dom");
    for file in [&binary, &missing] {
        for args in SUBCOMMANDS {
            let out = run(args, file, &[]);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "porl {args:?}: {stderr}");
            assert!(
                stderr.contains("porl::unreadable"),
                "porl {args:?}: {stderr}"
            );
        }
    }
}

/// Class 3, in-process: when pest stops at its own stack limit (a thread
/// with 64 KiB of stack), the report says so and renders.
#[test]
fn the_parser_stack_limit_is_a_diagnostic() {
    let src = with_const(&format!(
        "{}1{}",
        "if 1 < 2 then ".repeat(100),
        " else 2".repeat(100)
    ));
    let rendered = std::thread::Builder::new()
        .stack_size(64 << 10)
        .spawn(move || {
            let errors = porl::parse(&src).expect_err("the stack is too small");
            let report = porl::diagnostics::Report::new("deep.dom", &src, errors);
            let mut out = String::new();
            miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
                .render_report(&mut out, &report)
                .expect("rendering into a String cannot fail");
            out
        })
        .expect("a thread starts")
        .join()
        .expect("no panic");
    assert!(rendered.contains("porl::parser_limit"), "{rendered}");
    assert!(rendered.contains("1 error"), "{rendered}");
}

/// Class 4: sizes the representation cannot hold.
#[test]
fn sizes_past_the_representation_are_refused() {
    refused(
        "vars64.dom",
        &binary_vars(64),
        &[],
        "porl::too_many_variables",
    );
    // 2^128 states: a u128 count of them wraps to 0.
    refused(
        "vars128.dom",
        &binary_vars(128),
        &[],
        "porl::state_space_too_large",
    );
    let huge = "domain d\nvar a : 0..999999\nvar b : 0..999999\nvar c : 0..999999\n\
                var e : 0..999999\naction r -> a := 0\n";
    refused("huge.dom", huge, &[], "porl::state_space_too_large");
    let encoded = "domain d\ngrid g 2 x 2\nvar a : 0..999999\nvar b : 0..999999\n\
                   object o on g : a = col, b = row\nmove o : north south east west\n";
    refused("encoded.dom", encoded, &[], "porl::encoding_too_large");
}

/// Class 5: what grows with the domain is refused before it is allocated,
/// and loading a large (valid) domain does not tabulate it.
#[test]
fn memory_is_bounded_before_it_is_allocated() {
    let mut wide = String::from("domain d\n");
    for i in 0..100 {
        wide.push_str(&format!("var v{i} : 0..999999\n"));
    }
    wide.push_str("action a -> v0 := 1\n");
    refused("wide.dom", &wide, &[], "porl::too_many_variables");
    let mut grids = String::from("domain d\nvar x : 0..1\naction a -> x := 0\n");
    for g in 0..50 {
        grids.push_str(&format!("grid g{g} 1000 x 1000\n"));
    }
    refused("grids.dom", &grids, &[], "porl::too_many_cells");
    // An encoding of 500 nodes evaluated in a million cells.
    let costly = format!(
        "domain d\ngrid g 1000 x 1000\nvar a : 0..999\nvar b : 0..999\n\
         object o on g : a = col + 0 * ({}), b = row\nmove o : north\n",
        vec!["1"; 500].join(" + ")
    );
    refused("costly.dom", &costly, &[], "porl::encoding_too_large");
    // 60 objects that alias at their second cell: no code past it is kept,
    // and the evaluations of all the encodings together are bounded.
    let mut aliased = String::from("domain d\ngrid g 1000 x 1000\n");
    for i in 0..60 {
        aliased.push_str(&format!("var v{i} : 0..1\nobject o{i} on g : v{i} = 0\n"));
    }
    aliased.push_str("move o0 : north\n");
    refused("aliased.dom", &aliased, &[], "porl::aliasing");
    // 20,000 errors in a 320 KB file: a report shows the first 100, since
    // drawing each reads the source up to it (32 s for all of them).
    let many = format!(
        "domain d\nvar x : 0..1\naction a -> x := 0\n{}",
        "goal when y = 1\n".repeat(20_000)
    );
    refused("many.dom", &many, &[], "the first 100 are shown");

    // 10^8 states and 200 goals: too many to tabulate while loading.
    let mut goals =
        String::from("domain d\nvar a : 0..9999\nvar b : 0..9999\naction r -> a := 0\n");
    for g in 0..200 {
        goals.push_str(&format!(
            "goal when a = {g} & b = {g} | a > 9998 & b < {g}\n"
        ));
    }
    let dir = tempfile::tempdir().expect("a temporary directory");
    let file = write(&dir, "goals.dom", &goals);
    let t0 = Instant::now();
    let out = run(&["check"], &file, &[]);
    assert!(
        out.status.success(),
        "{}",
        tail(&String::from_utf8_lossy(&out.stderr))
    );
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "check took {:?}",
        t0.elapsed()
    );

    // 10^6 states, and goals of 1,200 conditions that an enumeration would
    // test in each state (a 23 KB file): the state checks are answered from
    // the rules, in bounded time, and find nothing to warn about.
    let mut heavy = String::from("domain d\nvar a : 0..999\nvar b : 0..999\naction r -> a := 0\n");
    for g in 0..4 {
        let alts: Vec<String> = (0..300)
            .map(|i| format!("a = {i} & b = {}", (i * 7 + g) % 1000))
            .collect();
        heavy.push_str(&format!("goal when {}\n", alts.join(" | ")));
    }
    let file = write(&dir, "heavy.dom", &heavy);
    let t0 = Instant::now();
    let out = run(&["check"], &file, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{}", tail(&stderr));
    assert!(!stderr.contains("porl::"), "{stderr}");
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "check took {:?}",
        t0.elapsed()
    );
}

/// Class 6: numbers that are not finite.
#[test]
fn non_finite_numbers_are_refused() {
    let src = "domain d\nconst r = 1\nvar x : 0..1\naction a -> x := 1 reward -r\n\
               goal when x = 1 reward 10\nreward -r per step\n";
    for value in ["nan", "inf", "-inf", "1e308"] {
        refused(
            &format!("set_{value}.dom"),
            src,
            &["--set", &format!("r={value}")],
            "porl::non_finite",
        );
    }
    refused(
        "overflow.dom",
        &with_const("1e308 * 10"),
        &[],
        "porl::non_finite",
    );
    let reward = "domain d\nvar x : 0..1\naction a -> x := 1 reward 1e308 * 1e308\n";
    refused("reward.dom", reward, &[], "porl::non_finite");
    // Finite, but values adding it up would overflow.
    let step = "domain d\nconst r = 1\nvar x : 0..1\naction a -> x := 1\nreward -r per step\n";
    refused(
        "step.dom",
        step,
        &["--set", "r=1e308"],
        "porl::reward_too_large",
    );
}

/// Class 8: too large to enumerate is said as it is; 10^5 variables are
/// refused rather than counted as 0 valid states.
#[test]
fn sizes_are_reported_truthfully() {
    refused(
        "vars100000.dom",
        &binary_vars(100_000),
        &[],
        "porl::too_many_variables",
    );
    let dir = tempfile::tempdir().expect("a temporary directory");
    let file = write(&dir, "vars40.dom", &binary_vars(40));
    let out = run(&["check"], &file, &[]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{}", tail(&stderr));
    assert!(
        stdout.contains("valid states |S|   1,099,511,627,776"),
        "{stdout}"
    );
    assert!(stdout.contains("not enumerated"), "{stdout}");
    // The state checks run from the rules: nothing is skipped.
    assert!(!stderr.contains("porl::checks_skipped"), "{stderr}");
    assert!(!stderr.contains("start condition"), "{stderr}");

    // A start of 2^18 of the 2^40 states: random draws find none, and the
    // commands that draw say so, not that no state satisfies it.
    let mut narrow = binary_vars(40);
    let pins: Vec<String> = (0..22).map(|i| format!("v{i} = 1")).collect();
    narrow.push_str(&format!("start {}\n", pins.join(" & ")));
    let file = write(&dir, "narrow.dom", &narrow);
    for args in [&SUBCOMMANDS[4], &SUBCOMMANDS[6]] {
        let out = run(args, &file, &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(1),
            "porl {args:?}: {}",
            tail(&stderr)
        );
        assert!(
            stderr.contains("porl::no_start_found") && stderr.contains("1,099,511,627,776"),
            "porl {args:?}: {}",
            tail(&stderr)
        );
        assert!(!stderr.contains("holds in no valid"), "{stderr}");
    }
}
