//! Discovery from the rules equals exact discovery: the evidence pair by
//! pair, and the hierarchy as JSON, on every bundled domain and valid
//! fixture (and, in `tests/random.rs`, on generated domains).

mod common;

use porl::decompose::{decompose, discover_exact, discover_structure, Choice, Evidence, Slot};
use porl::model::{Compiled, DEFAULT_STATE_LIMIT};
use porl::render::render_json;
use porl::solve::RegionModels;

/// The first difference between two evidences, if any: seen, stationarity
/// (where seen), next values, exit sets and change sets, as sets.
pub fn evidence_difference(cm: &Compiled, a: &Evidence, b: &Evidence) -> Option<String> {
    for i in 0..cm.num_vars() {
        for v in 0..cm.space.radix(i) as u32 {
            for act in 0..cm.num_actions() {
                let (x, y) = (a.pair(i, v, act), b.pair(i, v, act));
                let name = format!(
                    "{}={} {}",
                    cm.model.vars[i].name,
                    cm.model.label(i, v),
                    cm.model.actions[act].name
                );
                if x.seen != y.seen {
                    return Some(format!("{name}: seen {} vs {}", x.seen, y.seen));
                }
                if !x.seen {
                    continue;
                }
                if x.stationary != y.stationary {
                    return Some(format!(
                        "{name}: stationary {} vs {}",
                        x.stationary, y.stationary
                    ));
                }
                let sorted = |s: &[u32]| {
                    let mut s = s.to_vec();
                    s.sort();
                    s
                };
                if sorted(&x.next) != sorted(&y.next) {
                    return Some(format!("{name}: next {:?} vs {:?}", x.next, y.next));
                }
                let sets = |s: &[porl::decompose::ChangedSet]| {
                    let mut s: Vec<u64> = s.iter().map(|c| c.0).collect();
                    s.sort();
                    s
                };
                if sets(&x.exit_sets) != sets(&y.exit_sets) {
                    return Some(format!(
                        "{name}: exit sets {:?} vs {:?}",
                        x.exit_sets, y.exit_sets
                    ));
                }
                if sets(&x.change_sets) != sets(&y.change_sets) {
                    return Some(format!(
                        "{name}: change sets {:?} vs {:?}",
                        x.change_sets, y.change_sets
                    ));
                }
            }
        }
    }
    None
}

/// The hierarchy JSON without the line that says how it was found.
fn json_without_discovery(cm: &Compiled, choice: Choice) -> serde_json::Value {
    let h = decompose(cm, choice, DEFAULT_STATE_LIMIT).expect("decomposes");
    let mut j: serde_json::Value =
        serde_json::from_str(&render_json(cm, &h, None)).expect("valid JSON");
    j.as_object_mut().expect("an object").remove("discovery");
    j
}

fn check(name: &str, cm: &Compiled) {
    let exact = discover_exact(cm, DEFAULT_STATE_LIMIT, &|_| {}).expect("exact");
    let structure = discover_structure(cm).expect("structure");
    if let Some(d) = evidence_difference(cm, &exact, &structure) {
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

/// The first slot where the region models from the rules and from the
/// reference reading differ.
fn region_difference(cm: &Compiled, name: &str) -> Option<String> {
    let h = decompose(cm, Choice::Exact, DEFAULT_STATE_LIMIT).expect("decomposes");
    let reference = RegionModels::analyse(cm, &h, DEFAULT_STATE_LIMIT).expect("fits");
    let rules = RegionModels::from_rules(cm, &h).expect("fits");
    assert_eq!(reference.keys, rules.keys, "{name}: the same subtasks");
    let (x, y) = (reference.slots(), rules.slots());
    assert_eq!(x.len(), y.len());
    for (k, (p, q)) in x.iter().zip(y).enumerate() {
        let same = match (p, q) {
            (
                Slot::Allowed {
                    reward: r1,
                    dist: d1,
                },
                Slot::Allowed {
                    reward: r2,
                    dist: d2,
                },
            ) => {
                (r1 - r2).abs() <= 1e-9
                    && d1.len() == d2.len()
                    && d1
                        .iter()
                        .zip(d2)
                        .all(|(a, b)| a.0 == b.0 && (a.1 - b.1).abs() <= 1e-9)
            }
            _ => p == q,
        };
        if !same {
            let a = cm.num_actions();
            return Some(format!(
                "{name}: slot {k} (action {}): reference {p:?}, rules {q:?}",
                cm.model.actions[k % a].name
            ));
        }
    }
    None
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
        if let Some(d) = region_difference(cm, name) {
            panic!("{d}");
        }
    }
}
