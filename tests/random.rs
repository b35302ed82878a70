//! Discovery from the rules equals exact discovery on seeded random
//! domains (`porl_testkit::random_domain`), which together use every
//! construct of the language: the evidence pair by pair, the hierarchy JSON,
//! and the §9 region models.

mod common;

use porl::decompose::{decompose, discover_exact, discover_structure, Choice};
use porl::model::Compiled;
use porl::render::render_json;
use porl::subtasks::RegionModels;
use porl::Context;

use common::compare;

/// The first seed in `seeds` where the two paths differ, with what differs.
fn first_difference(seeds: impl Iterator<Item = u64>) -> Option<String> {
    for seed in seeds {
        let src = porl_testkit::random_domain(seed);
        let cm = porl::compile(&format!("random_{seed}.dom"), &src, &[])
            .unwrap_or_else(|e| panic!("seed {seed} compiles: {e:?}\n{src}"));
        if let Some(d) = differs(&cm) {
            return Some(format!("seed {seed}: {d}\n{src}"));
        }
    }
    None
}

fn differs(cm: &Compiled) -> Option<String> {
    let exact = discover_exact(cm, &Context::default()).expect("exact");
    let structure = match discover_structure(cm, &Context::default()) {
        Ok(ev) => ev,
        Err(e) => return Some(format!("structure failed: {e}")),
    };
    if let Some(d) = compare::evidence_difference(cm, &exact, &structure) {
        return Some(format!("evidence differs at {d}"));
    }
    let he = decompose(cm, Choice::Exact, &Context::default()).expect("exact");
    let hs = decompose(cm, Choice::Structure, &Context::default()).expect("structure");
    let json = |h| {
        let mut j: serde_json::Value =
            serde_json::from_str(&render_json(cm, h, None)).expect("JSON");
        j.as_object_mut().expect("object").remove("discovery");
        j
    };
    if json(&he) != json(&hs) {
        return Some("the hierarchy JSON differs".into());
    }
    let reference = RegionModels::analyse(cm, &he, &Context::default()).expect("fits");
    let rules = RegionModels::from_rules(cm, &he, &Context::default()).expect("fits");
    compare::slots_difference(cm, &reference, &rules)
}

#[test]
fn structure_equals_exact_on_300_random_domains() {
    if let Some(d) = first_difference(0..300) {
        panic!("{d}");
    }
}

/// Run with `cargo test --release --test random -- --ignored`.
#[test]
#[ignore = "5,000 domains: about five minutes in release on two cores"]
fn structure_equals_exact_on_5000_random_domains() {
    if let Some(d) = first_difference(0..5000) {
        panic!("{d}");
    }
}
