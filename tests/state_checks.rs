//! The state checks (overlapping guards, goals no state satisfies, an empty
//! start, outcomes that break an encoding, probability sums with an example
//! state) are answered from the rules' decision diagrams on every domain.
//! Where the product is small enough to enumerate, they give exactly the
//! diagnostics the enumeration gives, example states included; past it,
//! each defect is still found.

use std::path::Path;

use porl::model::Compiled;
use porl::{check_states_by_enumeration, lower, ENUMERATION_LIMIT};

/// Both checks on `src`, as debug strings; `None` when the file does not
/// reach the state checks.
fn both(src: &str) -> Option<(Vec<String>, Vec<String>)> {
    let file = porl::parse(src).ok()?;
    let (model, pending) = lower(&file, &[]).ok()?;
    let cm = Compiled::new(model);
    if cm.space.len() > ENUMERATION_LIMIT {
        return None;
    }
    let by_rules = porl::symbolic::check_states(&cm, &pending);
    let by_states = check_states_by_enumeration(&cm, &pending);
    // The enumeration skips a domain whose conditions cost too much.
    if by_states
        .iter()
        .any(|e| format!("{e:?}").contains("ChecksSkipped"))
    {
        return None;
    }
    let show = |es: Vec<porl::diagnostics::Error>| es.iter().map(|e| format!("{e:?}")).collect();
    Some((show(by_rules), show(by_states)))
}

fn dom_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            dom_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "dom") {
            out.push(path);
        }
    }
}

#[test]
fn the_rules_give_the_enumerations_diagnostics_on_every_fixture_and_domain() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    dom_files(&root.join("tests/fixtures"), &mut files);
    dom_files(&root.join("domains"), &mut files);
    files.sort();
    let mut compared = 0;
    let mut with_findings = 0;
    for path in &files {
        let src = std::fs::read_to_string(path).unwrap();
        let Some((rules, states)) = both(&src) else {
            continue;
        };
        assert_eq!(rules, states, "{}", path.display());
        compared += 1;
        with_findings += usize::from(!rules.is_empty());
    }
    // The fixtures of each state check are among them (39 files when
    // this was written: the others stop before the state checks).
    assert!(compared >= 35, "only {compared} files compared");
    assert!(
        with_findings >= 5,
        "only {with_findings} files with findings"
    );
}

#[test]
fn the_rules_give_the_enumerations_diagnostics_on_random_domains() {
    let mut compared = 0;
    for seed in 0..200 {
        let src = porl_testkit::random_domain(seed);
        if let Some((rules, states)) = both(&src) {
            assert_eq!(rules, states, "seed {seed}:\n{src}");
            compared += 1;
        }
    }
    assert!(compared > 150, "only {compared} random domains compared");
}

/// Planted defects, each in a variant of the same small domain, compared
/// with the enumeration: the example states are the same.
#[test]
fn the_rules_give_the_enumerations_example_states() {
    let base = "domain d\ngrid g 5 x 4\nvar x : 0..4\nvar y : 0..3\n\
                object bot on g : x = col, y = row\nvar k : a | b | c\n\
                grid s 3 x 1\nvar pos : 0..5\nobject dot on s : pos = 2 * col\n";
    let cases = [
        "action p when x > 1 -> k := b\naction q\n  when k = b & y > 0 -> stay\n  when x = 3 -> k := c\n",
        "action p when x = 2 & y = 1 -> 0.5 : k := a | 0.4 : k := b\n",
        "action p when k = c & x > 2 -> pos := 3\naction r -> k := c\n",
        "action p -> y := y - 1\ngoal when k = a & k = b\n",
        "action p -> k := a\nstart k = c & x = 2 & x = 3\n",
        "action p\n  when bot in {(1, 1), (2, 2)} -> x := 4\n  when bot = (2, 2) -> stay\n",
    ];
    for (i, extra) in cases.iter().enumerate() {
        let src = format!("{base}{extra}");
        let (rules, states) = both(&src).unwrap_or_else(|| panic!("case {i} is checked"));
        assert!(!rules.is_empty(), "case {i} finds its defect:\n{src}");
        assert_eq!(rules, states, "case {i}:\n{src}");
    }
}

/// Every state check runs on a domain of 10^10 states, far past what can be
/// enumerated, and finds the defect planted there, with an example state.
#[test]
fn every_state_check_runs_on_ten_billion_states() {
    let vars: String = (0..10).map(|i| format!("var v{i} : 0..9\n")).collect();
    let ok_actions = "action a -> v0 := (v0 + 1) % 10\ngoal when v0 = 9 & v9 = 9\n";
    let planted = [
        (
            "action b\n  when v3 > 4 -> v4 := 0\n  when v5 = 7 -> v4 := 1\n",
            "OverlappingGuards",
            "v3=5",
        ),
        ("goal when v1 = 1 & v1 = 2\n", "UnsatisfiableGoal", ""),
        ("start v2 = 3 & v2 = 4\n", "NoStartState", ""),
        (
            "action b when v6 = 6 -> 0.5 : v7 := 1 | 0.2 : v7 := 2\n",
            "ProbabilitySum",
            "v6=6",
        ),
    ];
    for (extra, code, example) in planted {
        let src = format!("domain big\n{vars}{ok_actions}{extra}");
        let file = porl::parse(&src).unwrap();
        let (model, pending) = lower(&file, &[]).unwrap();
        let cm = Compiled::new(model);
        assert!(cm.space.len() >= 10_000_000_000);
        let t0 = std::time::Instant::now();
        let errors: Vec<String> = porl::symbolic::check_states(&cm, &pending)
            .iter()
            .map(|e| format!("{e:?}"))
            .collect();
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(10),
            "{code}: {:?}",
            t0.elapsed()
        );
        assert_eq!(errors.len(), 1, "{code}: {errors:?}");
        assert!(errors[0].contains(code), "{code}: {errors:?}");
        assert!(errors[0].contains(example), "{code}: {errors:?}");
    }
    // An outcome that leaves an encoded object on no cell: `pos` counts in
    // twos, so an odd value is no cell.
    let src = format!(
        "domain big\n{vars}grid strip 10 x 1\nvar pos : 0..19\n\
         object bot on strip : pos = 2 * col\n{ok_actions}action b when v8 = 8 -> pos := 7\n"
    );
    let file = porl::parse(&src).unwrap();
    let (model, pending) = lower(&file, &[]).unwrap();
    let cm = Compiled::new(model);
    let errors: Vec<String> = porl::symbolic::check_states(&cm, &pending)
        .iter()
        .map(|e| format!("{e:?}"))
        .collect();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("InvalidNextState"), "{errors:?}");
    assert!(errors[0].contains("v8=8"), "{errors:?}");
}
