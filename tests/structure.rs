//! Discovery from the rules equals exact discovery: the evidence pair by
//! pair, and the hierarchy as JSON, on every bundled domain and valid
//! fixture (and, in `tests/random.rs`, on generated domains).

mod common;

use common::compare;
use porl::decompose::{decompose, discover_exact, discover_structure, Choice};
use porl::model::Compiled;
use porl::render::render_json;
use porl::subtasks::RegionModels;
use porl::Context;

/// The hierarchy JSON without the line that says how it was found.
fn json_without_discovery(cm: &Compiled, choice: Choice) -> serde_json::Value {
    let h = decompose(cm, choice, &Context::default()).expect("decomposes");
    let mut j: serde_json::Value =
        serde_json::from_str(&render_json(cm, &h, None)).expect("valid JSON");
    j.as_object_mut().expect("an object").remove("discovery");
    j
}

fn check(name: &str, cm: &Compiled) {
    let exact = discover_exact(cm, &Context::default()).expect("exact");
    let structure = discover_structure(cm, &Context::default()).expect("structure");
    if let Some(d) = compare::evidence_difference(cm, &exact, &structure) {
        panic!("{name}: exact and structure differ at {d}");
    }
    assert_eq!(
        json_without_discovery(cm, Choice::Exact),
        json_without_discovery(cm, Choice::Structure),
        "{name}: the hierarchy JSON differs"
    );
}

#[test]
fn structure_equals_exact_on_every_bundled_domain() {
    for name in common::bundled() {
        if name.starts_with("tidy_") {
            continue;
        }
        check(&name, &common::load(&name));
    }
}

#[test]
fn structure_equals_exact_on_every_valid_fixture() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid");
    let mut n = 0;
    for e in std::fs::read_dir(dir).expect("fixtures") {
        let p = e.expect("entry").path();
        let src = std::fs::read_to_string(&p).expect("reads");
        let cm = porl::compile(&p.display().to_string(), &src, &[]).expect("compiles");
        check(&p.display().to_string(), &cm);
        n += 1;
    }
    assert!(n >= 5, "the valid fixtures are there");
}

#[test]
fn deterministic_breakfast_and_the_mazes_without_slips() {
    for name in ["breakfast", "maze_a", "maze_e", "one_room"] {
        let cm = common::load_with(name, &[("slip", 0.0)]);
        check(name, &cm);
    }
}

#[test]
fn region_models_from_the_rules_equal_the_reference() {
    let mut domains: Vec<(String, Compiled)> = common::bundled()
        .into_iter()
        .filter(|n| !n.starts_with("tidy_"))
        .map(|n| {
            let cm = common::load(&n);
            (n, cm)
        })
        .collect();
    for name in ["breakfast", "maze_a", "one_room"] {
        domains.push((
            format!("{name} slip=0"),
            common::load_with(name, &[("slip", 0.0)]),
        ));
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid");
    for e in std::fs::read_dir(dir).expect("fixtures") {
        let p = e.expect("entry").path();
        let src = std::fs::read_to_string(&p).expect("reads");
        let name = p.display().to_string();
        let cm = porl::compile(&name, &src, &[]).expect("compiles");
        domains.push((name, cm));
    }
    for (name, cm) in &domains {
        let h = decompose(cm, Choice::Exact, &Context::default()).expect("decomposes");
        let reference = RegionModels::analyse(cm, &h, &Context::default()).expect("fits");
        let rules = RegionModels::from_rules(cm, &h, &Context::default()).expect("fits");
        if let Some(d) = compare::slots_difference(cm, &reference, &rules) {
            panic!("{name}: {d}");
        }
    }
}
