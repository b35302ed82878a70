//! The PRISM and DRN exports (issue 14): snapshots of their text on small
//! domains, breakfast's PRISM export staying small, and `porl export`
//! writing both. `tests/storm.rs` checks what Storm makes of them.

use std::path::Path;

use assert_cmd::Command;
use porl::model::Compiled;

mod common;

const LIMIT: u64 = 20_000_000;

fn fixture(name: &str) -> Compiled {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/valid")
        .join(format!("{name}.dom"));
    let src = std::fs::read_to_string(&path).expect("fixture reads");
    porl::compile(&format!("{name}.dom"), &src, &[]).expect("compiles")
}

fn drn(cm: &Compiled) -> String {
    let mut out = Vec::new();
    porl::export::write_drn(cm, LIMIT, &mut out, &|_| {}).expect("DRN export");
    String::from_utf8(out).expect("UTF-8")
}

/// PRISM of the domains that show each translation: an encoded object
/// (one_room's x and y, maze (e)'s room and position), cell variables with
/// walls and doors (rooms_2), rules with stochastic outcomes and
/// `terminate` (rules), extras, landmarks and an exit reward (kitchen).
#[test]
fn prism_snapshots() {
    common::with_snapshots(|| {
        for name in ["one_room", "rooms_2", "maze_e", "breakfast"] {
            let text = porl::export::prism_text(&common::load(name));
            insta::assert_snapshot!(format!("export_prism@{name}"), text);
        }
        for name in ["rules", "kitchen"] {
            let text = porl::export::prism_text(&fixture(name));
            insta::assert_snapshot!(format!("export_prism@fixture_{name}"), text);
        }
    });
}

/// DRN of a domain small enough to read whole, and of one with rules.
#[test]
fn drn_snapshots() {
    common::with_snapshots(|| {
        insta::assert_snapshot!("export_drn@fixture_mixed", drn(&fixture("mixed")));
        insta::assert_snapshot!("export_drn@rooms_2", drn(&common::load("rooms_2")));
    });
}

/// Breakfast's million states stay a few KB in PRISM: the export grows with
/// the rules, not the states.
#[test]
fn breakfast_prism_is_small() {
    let text = porl::export::prism_text(&common::load("breakfast"));
    assert!(text.len() < 16 * 1024, "{} bytes", text.len());
    // `eat`: three commands (its clause, the no-op where it does not hold,
    // the end of an episode in the goal) and three rewards (the clause's,
    // the no-op's step reward, and the goal's).
    assert_eq!(text.matches("[eat]").count(), 6, "{text}");
}

/// The DRN header counts what its body holds: one state per valid state and
/// the sink, one choice per action.
#[test]
fn drn_counts_match_its_body() {
    let cm = fixture("rules");
    let text = drn(&cm);
    let valid = cm.valid_states(LIMIT).expect("fits").len();
    let field = |name: &str| -> usize {
        let mut lines = text.lines();
        lines.find(|l| *l == name).expect("the field");
        lines.next().expect("its value").parse().expect("a number")
    };
    assert_eq!(field("@nr_states"), valid + 1);
    assert_eq!(field("@nr_choices"), valid * cm.num_actions() + 1);
    assert_eq!(
        text.lines().filter(|l| l.starts_with("state ")).count(),
        valid + 1
    );
    assert_eq!(
        text.lines().filter(|l| l.starts_with("\taction ")).count(),
        valid * cm.num_actions() + 1
    );
    // Every choice's probabilities sum to one.
    let mut sum = None::<f64>;
    for line in text.lines().skip_while(|l| *l != "@model") {
        if line.starts_with("\t\t") {
            let p: f64 = line.rsplit(" : ").next().expect("p").parse().expect("p");
            sum = Some(sum.unwrap_or(0.0) + p);
        } else if let Some(s) = sum.take() {
            assert!((s - 1.0).abs() < 1e-12, "a choice sums to {s}");
        }
    }
}

fn porl() -> Command {
    let mut c = Command::cargo_bin("porl").expect("the binary");
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn cli_writes_prism_to_a_file_and_drn_to_stdout() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("one_room.nm");
    porl()
        .args(["export", "domains/one_room.dom", "--format", "prism", "-o"])
        .arg(&out)
        .assert()
        .success();
    let written = std::fs::read_to_string(&out).expect("written");
    assert_eq!(written, porl::export::prism_text(&common::load("one_room")));

    let run = porl()
        .args(["export", "domains/rooms_2.dom", "--format", "drn"])
        .assert()
        .success();
    let o = run.get_output();
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        drn(&common::load("rooms_2"))
    );
    // Standard error is no terminal here: no size line, no bar.
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The size said before an explicit export is within 15% of what it writes.
#[test]
fn size_estimates_are_close() {
    use porl::export::{estimate_size, Format};
    for cm in [
        fixture("rules"),
        fixture("kitchen"),
        common::load("rooms_8"),
    ] {
        let mut json = Vec::new();
        porl::export::write_flat_json(&cm, LIMIT, &mut json).expect("JSON");
        let mut npz = Vec::new();
        porl::export::write_npz(&cm, LIMIT, &mut npz, &|_| {}).expect("npz");
        for (format, written) in [
            (Format::Json, json.len()),
            (Format::Drn, drn(&cm).len()),
            (Format::Npz, npz.len()),
        ] {
            let said = estimate_size(&cm, format, LIMIT).expect("estimate") as f64;
            let ratio = said / written as f64;
            assert!(
                (0.85..1.15).contains(&ratio),
                "{} {format:?}: said {said}, wrote {written}",
                cm.model.name
            );
        }
    }
}

/// A DRN export past the state limit fails before writing anything.
#[test]
fn cli_drn_respects_the_state_limit() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("breakfast.drn");
    porl()
        .args(["export", "domains/breakfast.dom", "--format", "drn"])
        .args(["--max-states", "1000", "-o"])
        .arg(&out)
        .assert()
        .failure();
    assert!(!out.exists());
}

/// The policy file names every region value beside its index (issue 14,
/// policies by name): rules' `door` subtasks read `shut`, `open`, `broken`.
#[test]
fn policy_file_names_region_values() {
    use porl::decompose::{decompose, Choice};
    use porl::solve::{solve_hierarchical, SolveOptions};
    let cm = fixture("rules");
    let h = decompose(&cm, Choice::Exact, LIMIT).expect("decomposes");
    let hs = solve_hierarchical(&cm, &h, &SolveOptions::default()).expect("solves");
    let file = hs.policy.to_file(&cm, &h);
    assert!(!file.subtasks.is_empty());
    let mut door = Vec::new();
    for t in &file.subtasks {
        assert_eq!(t.value_labels.len(), t.values.len(), "{}", t.var_name);
        for (&v, label) in t.values.iter().zip(&t.value_labels) {
            assert_eq!(label, &file.variables[t.var].labels[v as usize]);
        }
        if t.var_name == "door" {
            door.extend(t.value_labels.iter().cloned());
        }
    }
    assert!(door.iter().any(|l| l == "shut"), "{door:?}");
}
