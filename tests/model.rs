//! The compiled model: exact outcome distributions, the sampler's agreement
//! with them, and the flat JSON export contract.

mod common;

use proptest::prelude::*;
use serde_json::Value as Json;
use std::path::Path;

use porl::model::{Compiled, Outcome, State};
use porl::Context;

/// Every (state, action) of every bundled domain has merged outcomes with
/// probabilities in (0, 1] summing to 1.
#[test]
fn every_outcome_distribution_sums_to_one() {
    for name in common::bundled() {
        let cm = common::load(&name);
        let mut buf = Vec::new();
        let mut pairs = 0u64;
        for s in cm.valid_states(&Context::default()).expect("fits") {
            for a in 0..cm.num_actions() {
                cm.outcomes_into(s, a, &mut buf);
                let total: f64 = buf.iter().map(|o| o.p).sum();
                assert!(
                    (total - 1.0).abs() < 1e-12,
                    "{name}: {} {} sums to {total}",
                    cm.show(s),
                    cm.model.actions[a].name
                );
                for (k, o) in buf.iter().enumerate() {
                    assert!(o.p > 0.0 && o.p <= 1.0 + 1e-12, "{name}: p = {}", o.p);
                    if let Some(n) = o.next {
                        assert!(cm.is_valid(n), "{name}: invalid next state {n}");
                    }
                    // Merged: no two outcomes share (next, reward, terminal).
                    for other in &buf[k + 1..] {
                        assert!(
                            !(other.next == o.next
                                && other.reward == o.reward
                                && other.terminal == o.terminal),
                            "{name}: unmerged outcomes at {}",
                            cm.show(s)
                        );
                    }
                }
                pairs += 1;
            }
        }
        assert!(pairs > 0, "{name} has state-action pairs");
    }
}

/// Draw `n` samples of `(s, a)` and compare frequencies with the exact
/// distribution: every empirical frequency lies within 5 standard errors
/// (plus a small floor) of its probability, and nothing unlisted appears.
fn sampler_agrees(cm: &Compiled, s: State, a: usize, seed: u64, n: u32) -> Result<(), String> {
    let exact: Vec<Outcome> = cm.outcomes(s, a);
    let mut counts = vec![0u32; exact.len()];
    let mut rng = porl::model::rng(seed);
    for _ in 0..n {
        let t = cm.step(s, a, &mut rng);
        let k = exact
            .iter()
            .position(|o| o.next == t.next && o.reward == t.reward && o.terminal == t.terminal)
            .ok_or_else(|| format!("sampled an outcome the exact model lacks: {t:?}"))?;
        counts[k] += 1;
    }
    for (o, &c) in exact.iter().zip(&counts) {
        let f = c as f64 / n as f64;
        let se = (o.p * (1.0 - o.p) / n as f64).sqrt();
        if (f - o.p).abs() > 5.0 * se + 1e-3 {
            return Err(format!("frequency {f} against probability {}", o.p));
        }
    }
    Ok(())
}

fn non_terminal_states(cm: &Compiled) -> Vec<State> {
    cm.valid_states(&Context::default())
        .expect("fits")
        .into_iter()
        .filter(|&s| !cm.is_terminal(s))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn one_room_sampler_matches_exact(k in 0usize..100, a in 0usize..4, seed in any::<u64>()) {
        let cm = common::load("one_room");
        let states = non_terminal_states(&cm);
        let s = states[k % states.len()];
        prop_assert_eq!(sampler_agrees(&cm, s, a, seed, 4000), Ok(()));
    }

    #[test]
    fn breakfast_sampler_matches_exact(
        bowl in 0u32..100, milk in 0u32..100, cereal in 0u32..101,
        a in 0usize..13, seed in any::<u64>(),
    ) {
        let cm = common::load("breakfast");
        let s = cm.space.encode(&[bowl, milk, cereal]);
        prop_assume!(!cm.is_terminal(s));
        prop_assert_eq!(sampler_agrees(&cm, s, a, seed, 4000), Ok(()));
    }
}

/// The sampler agrees on the rare outcomes too: eat at the table, and a bowl
/// slipping into the sink to finish the task.
#[test]
fn breakfast_rare_outcomes_sample_correctly() {
    let cm = common::load("breakfast");
    let idx = |var: usize, label: &str| {
        cm.model.vars[var]
            .labels
            .iter()
            .position(|l| l == label)
            .unwrap_or_else(|| panic!("label {label}")) as u32
    };
    let table = idx(0, "table");
    let eat = cm
        .model
        .actions
        .iter()
        .position(|a| a.name == "eat")
        .expect("eat");
    let at_table = cm.space.encode(&[table, table, idx(2, "table")]);
    let out = cm.outcomes(at_table, eat);
    assert_eq!(out.len(), 1);
    assert_eq!(
        cm.space.get(out[0].next.expect("stays in space"), 2),
        idx(2, "stomach")
    );
    assert_eq!(sampler_agrees(&cm, at_table, eat, 1, 2000), Ok(()));

    // Bowl at (8,0), milk in the fridge, cereal eaten: bowl_up slips east
    // into the sink with 0.2/3, which ends the episode with +1000.
    let near = cm
        .space
        .encode(&[idx(0, "(8,0)"), idx(1, "fridge"), idx(2, "stomach")]);
    let up = cm
        .model
        .actions
        .iter()
        .position(|a| a.name == "bowl_up")
        .expect("bowl_up");
    let out = cm.outcomes(near, up);
    let finish: Vec<&Outcome> = out.iter().filter(|o| o.terminal).collect();
    assert_eq!(finish.len(), 1, "{out:?}");
    assert!((finish[0].p - 0.2 / 3.0).abs() < 1e-12);
    assert_eq!(finish[0].reward, 999.0);
    assert_eq!(sampler_agrees(&cm, near, up, 2, 20000), Ok(()));
}

/// The same seed gives the same trajectory; another seed a different one.
#[test]
fn seeded_runs_repeat() {
    let cm = common::load("breakfast");
    let run = |seed: u64| {
        let mut rng = porl::model::rng(seed);
        let mut s = cm.pinned_start().expect("fixed start");
        let mut trace = Vec::new();
        for k in 0..2000 {
            let t = cm.step(s, k % 13, &mut rng);
            s = t.next.expect("breakfast never leaves the space");
            trace.push(s);
        }
        trace
    };
    assert_eq!(run(42), run(42));
    assert_ne!(run(42), run(43));
}

/// The JSON export of one_room follows the contract: 100 states in
/// mixed-radix order, 400 transition entries state-major, merged outcomes,
/// `next` null exactly for the outcomes through the door, its only terminal
/// outcomes.
#[test]
fn one_room_export_follows_the_contract() {
    let cm = common::load("one_room");
    let mut out = Vec::new();
    porl::export::write_flat_json(&cm, &mut out, &Context::default()).expect("export");
    let json: Json = serde_json::from_slice(&out).expect("valid JSON");
    assert_eq!(json["domain"], "one_room");
    let vars = json["variables"].as_array().expect("variables");
    assert_eq!(vars.len(), 2);
    assert_eq!(vars[0]["name"], "x");
    let values: Vec<&str> = vars[0]["values"]
        .as_array()
        .expect("values")
        .iter()
        .map(|v| v.as_str().expect("values are strings"))
        .collect();
    assert_eq!(values, ["0", "1", "2", "3", "4", "5", "6", "7", "8", "9"]);
    assert_eq!(
        json["actions"],
        serde_json::json!(["north", "south", "east", "west"])
    );
    let states = json["states"].as_array().expect("states");
    assert_eq!(states.len(), 100);
    for (k, st) in states.iter().enumerate() {
        assert_eq!(
            st,
            &serde_json::json!([k / 10, k % 10]),
            "mixed-radix order"
        );
    }
    let start = json["start"].as_array().expect("start");
    assert_eq!(start.len(), 100);
    let total: f64 = start.iter().map(|e| e[1].as_f64().expect("p")).sum();
    assert!((total - 1.0).abs() < 1e-12);
    let transitions = json["transitions"].as_array().expect("transitions");
    assert_eq!(transitions.len(), 400);
    for (k, t) in transitions.iter().enumerate() {
        assert_eq!(t["state"], k / 4, "state-major");
        assert_eq!(t["action"], k % 4);
        let outcomes = t["outcomes"].as_array().expect("outcomes");
        let p: f64 = outcomes.iter().map(|o| o["p"].as_f64().expect("p")).sum();
        assert!((p - 1.0).abs() < 1e-12);
        for o in outcomes {
            assert_eq!(
                o["next"].is_null(),
                o["terminal"].as_bool().expect("terminal")
            );
            assert_eq!(o["reward"], -1.0);
        }
    }
    // North from (2, 9), state 29: 80% through the door, 20% stay.
    let door = &transitions[29 * 4]["outcomes"];
    assert_eq!(
        door,
        &serde_json::json!([
            { "p": 0.8, "next": null, "reward": -1.0, "terminal": true },
            { "p": 0.19999999999999996, "next": 29, "reward": -1.0, "terminal": false },
        ])
    );
    // East from (3, 4), state 34: 80% to (4, 4), 20% stay.
    let east = &transitions[34 * 4 + 2]["outcomes"];
    assert_eq!(east[0]["next"], 44);
    assert_eq!(east[1]["next"], 34);
}

#[path = "../benches/handwritten.rs"]
mod handwritten;

/// The benchmark's hand-written breakfast step follows the same dynamics as
/// the compiled sampler, draw for draw.
#[test]
fn handwritten_breakfast_matches_the_compiled_sampler() {
    use rand::Rng;
    let cm = common::load("breakfast");
    let hand = handwritten::Breakfast::new(0.2);
    assert_eq!(cm.pinned_start(), Some(handwritten::START));
    let (mut a_rng, mut b_rng) = (porl::model::rng(9), porl::model::rng(9));
    let mut s = handwritten::START;
    for _ in 0..200_000 {
        let a = a_rng.gen_range(0..13);
        assert_eq!(b_rng.gen_range(0..13), a);
        let t = cm.step(s, a, &mut a_rng);
        let (next, reward, terminal) = hand.step(s, a, &mut b_rng);
        assert_eq!((t.next, t.reward, t.terminal), (next, reward, terminal));
        s = if terminal {
            handwritten::START
        } else {
            next.expect("stays in the space")
        };
    }
}

/// The clauses of a rule indexed by one variable give exactly the outcomes
/// and the samples of a scan over them: on domains whose comparisons and
/// copies lower to many clauses, and on 300 random domains.
#[test]
fn the_clause_index_changes_no_outcome() {
    let mut domains: Vec<(String, String)> = (0..300u64)
        .map(|seed| (format!("random_{seed}"), porl_testkit::random_domain(seed)))
        .collect();
    domains.push((
        "compare".to_string(),
        "domain compare\nvar x : 0..63\nvar y : 0..63\n\
         action up when x < y -> x := x + 1 else -> y := y + 1\n\
         action copy -> x := y\naction swap -> 0.5 : x := y, y := x | 0.5 : stay\n\
         goal when x = 63 & y = 63\n"
            .to_string(),
    ));
    // The guards of issue 24's constructs: `unless blocked` and `into GRID`
    // lowered to one clause per cell (of a cell variable and of an encoded
    // object), and `OBJECT blocked DIR`.
    for path in [
        "domains/taxi_rainy.dom",
        "domains/cliffwalking_slippery.dom",
        "tests/fixtures/valid/unless_blocked.dom",
        "tests/fixtures/valid/blocked_condition.dom",
        "tests/fixtures/valid/into_grid.dom",
        "tests/fixtures/gym/taxi_rainy_walls.dom",
    ] {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
        let src = std::fs::read_to_string(&file).expect("the file reads");
        domains.push((path.to_string(), src));
    }
    let mut indexed = 0;
    for (name, src) in &domains {
        let Ok(cm) = porl::compile(name, src, &[]) else {
            continue;
        };
        if cm.space.len() > 50_000 {
            continue;
        }
        indexed += cm.indexed_rules();
        let scan = cm.clone().without_clause_index();
        for s in cm.valid_states(&Context::default()).expect("small") {
            for a in 0..cm.num_actions() {
                assert_eq!(
                    cm.outcomes(s, a),
                    scan.outcomes(s, a),
                    "{name}: state {s}, action {a}"
                );
                let (mut g, mut h) = (porl::model::rng(s), porl::model::rng(s));
                assert_eq!(
                    cm.step(s, a, &mut g),
                    scan.step(s, a, &mut h),
                    "{name}: {s}, {a}"
                );
            }
        }
    }
    assert!(
        indexed >= 3,
        "only {indexed} indexed rules: the test reads no index"
    );
    // Rainy Taxi's four moves (25 clauses each, one per cell of the encoded
    // taxi) are indexed.
    let rainy = common::load("taxi_rainy");
    assert_eq!(rainy.indexed_rules(), 4);
}
