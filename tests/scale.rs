//! Past enumeration: `domains/tidy_5.dom` (10^10 states) compiles and
//! solves from the rules, flat value iteration is refused with what it
//! would need, and the executed hierarchical policy earns its computed
//! value within the 95% interval.

mod common;

use assert_cmd::Command;

fn porl(args: &[&str]) -> String {
    let out = Command::cargo_bin("porl")
        .expect("the porl binary")
        .args(args)
        .output()
        .expect("porl runs");
    assert!(
        out.status.success(),
        "porl {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// The output with every time (`0.123 s`) replaced, for a stable snapshot.
fn without_times(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for line in s.lines() {
        let words: Vec<&str> = line.split(' ').collect();
        let mut kept = Vec::with_capacity(words.len());
        for (k, w) in words.iter().enumerate() {
            let next_is_s = words.get(k + 1).is_some_and(|n| n.starts_with('s'));
            let number = w.trim_start_matches('(').parse::<f64>().is_ok();
            if number && next_is_s && w.contains('.') {
                kept.push(if w.starts_with('(') { "(T" } else { "T" });
            } else {
                kept.push(w);
            }
        }
        out.push_str(&kept.join(" "));
        out.push('\n');
    }
    out
}

#[test]
fn tidy_5_compiles_from_the_rules() {
    let out = porl(&["compile", "domains/tidy_5.dom"]);
    common::with_snapshots(|| insta::assert_snapshot!("compile@tidy_5", out));
}

#[test]
fn tidy_5_solves_and_its_policy_earns_its_value() {
    // The budget is given: by default it is the machine's, and the
    // refusal names it.
    let out = porl(&["solve", "domains/tidy_5.dom", "--max-memory", "8G"]);
    assert!(out.contains("flat optimum          refused: 10100000000 states x 21 actions"));
    let field = |key: &str| {
        out.lines()
            .find_map(|l| l.strip_prefix(key))
            .unwrap_or_else(|| panic!("no `{key}` in\n{out}"))
            .trim()
            .to_string()
    };
    // The certified value: `V ± half-width`.
    let shown = field("hierarchical value");
    let value: f64 = shown
        .split_once(" ± ")
        .unwrap_or_else(|| panic!("a certified value: {shown}"))
        .0
        .parse()
        .expect("a number");
    let executed = field("executed policy");
    let words: Vec<&str> = executed.split_whitespace().collect();
    assert_eq!(words[0], "mean");
    let mean: f64 = words[2].parse().expect("the mean");
    let half: f64 = words[4].parse().expect("the half-width");
    assert!(executed.contains("over 1000 episodes"), "{executed}");
    assert!(
        (mean - value).abs() <= half,
        "executed {mean} ± {half} against computed {value}"
    );
    common::with_snapshots(|| insta::assert_snapshot!("solve@tidy_5", without_times(&out)));
}
