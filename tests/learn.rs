//! `porl learn`: flat Q-learning and po-hrl reach the optimum found by flat
//! value iteration, po-hrl in far fewer primitive steps; the CSV, the plot
//! and the command line behave.

mod common;

use std::path::Path;

use assert_cmd::Command;
use porl::learn::{curve, Episode, LearnOptions, Method};
use porl::model::Compiled;
use porl::solve::{solve_flat, SolveOptions};
use predicates::prelude::*;

use common::load;

fn optimum(cm: &Compiled) -> f64 {
    let sol = solve_flat(
        cm,
        &SolveOptions::default(),
        porl::model::DEFAULT_STATE_LIMIT,
    )
    .expect("fits");
    assert!(sol.converged);
    let start = cm.start_states(porl::model::DEFAULT_STATE_LIMIT).unwrap();
    sol.mean_value(cm, &start)
}

fn opts(steps: u64, epsilon: f64, explore: u64) -> LearnOptions {
    LearnOptions {
        steps,
        epsilon,
        episode_cap: 1000,
        explore_steps: explore,
        root_alpha: 0.1,
        strict_subtasks: false,
        max_states: porl::model::DEFAULT_STATE_LIMIT,
    }
}

/// Every run of `method`, episodes pooled.
fn learn(cm: &Compiled, method: Method, runs: u32, o: &LearnOptions) -> Vec<Episode> {
    (0..runs)
        .flat_map(|r| {
            porl::learn::run(cm, method, r, 7, o, &|_| {})
                .expect("learns")
                .episodes
        })
        .collect()
}

fn porl() -> Command {
    Command::cargo_bin("porl").unwrap()
}

#[test]
fn flat_q_learning_reaches_the_optimum_of_one_room() {
    let cm = load("one_room");
    let opt = optimum(&cm);
    assert!((opt - -10.75).abs() < 1e-6, "one_room optimum {opt}");
    let o = opts(300_000, 0.0, 0);
    let eps = learn(&cm, Method::Flat { alpha: 0.1 }, 2, &o);
    let last = curve::final_mean(&eps, o.steps, 0.2).unwrap();
    assert!(
        (last - opt).abs() <= 0.05 * opt.abs(),
        "flat Q-learning ends at {last}, optimum {opt}"
    );
    // Early on it is far from it: the table starts at zero.
    let early: Vec<f64> = eps
        .iter()
        .filter(|e| e.steps <= 2_000)
        .map(|e| e.ret)
        .collect();
    let first = early.iter().sum::<f64>() / early.len() as f64;
    assert!(first < 2.0 * opt, "first episodes average {first}");
}

#[test]
fn po_hrl_reaches_one_room_optimum_far_sooner_than_flat() {
    let cm = load("one_room");
    let opt = optimum(&cm);
    let target = curve::threshold(opt, 0.95);
    let runs = 3;
    let steps = 200_000;
    let e = curve::edges(1, steps, 16, true);
    let flat = learn(
        &cm,
        Method::Flat { alpha: 0.1 },
        runs,
        &opts(steps, 0.01, 0),
    );
    let hrl = learn(&cm, Method::PoHrl, runs, &opts(steps, 0.01, 5_000));
    // po-hrl's first episode ends after its exploration.
    assert!(hrl.iter().all(|ep| ep.steps > 5_000));
    let flat_at = curve::steps_to_reach(&curve::curve(&flat, runs, &e), runs, target)
        .expect("flat reaches 95% within 200k steps");
    let hrl_at = curve::steps_to_reach(&curve::curve(&hrl, runs, &e), runs, target)
        .expect("po-hrl reaches 95%");
    assert!(
        hrl_at * 5.0 < flat_at,
        "po-hrl at {hrl_at} steps, flat at {flat_at}"
    );
    let last = curve::final_mean(&hrl, steps, 0.5).unwrap();
    assert!(
        (last - opt).abs() <= 0.03 * opt.abs(),
        "po-hrl at {last}, optimum {opt}"
    );
}

#[test]
fn po_hrl_discovers_maze_a_and_learns_its_root() {
    let cm = load("maze_a");
    let opt = optimum(&cm);
    let o = opts(120_000, 0.01, 20_000);
    let out = porl::learn::run(&cm, Method::PoHrl, 0, 3, &o, &|_| {}).unwrap();
    assert!(
        out.notes[0].contains("4 abstract states, 41 multi-tasking actions"),
        "{:?}",
        out.notes
    );
    let last = curve::final_mean(&out.episodes, o.steps, 0.3).unwrap();
    assert!(
        (last - opt).abs() <= 0.08 * opt.abs(),
        "po-hrl at {last}, optimum {opt}"
    );
}

#[test]
fn subtask_policies_reach_their_targets_in_one_room() {
    let cm = load("one_room");
    let (agent, _) = porl::learn::pohrl::prepare(&cm, 1, &opts(0, 0.0, 20_000), &|_| {}).unwrap();
    assert_eq!(agent.solved_subtasks, 2);
    assert_eq!(agent.policy.subtasks.len(), 2);
    for st in 0..100 {
        assert_eq!(agent.hierarchy.abstract_of(&cm, st), Some(0));
    }
    for st in &agent.policy.subtasks {
        // x -> 2 and y -> 9, each reachable from all ten values; the
        // expected cost of moving d cells at 80% success is d / 0.8.
        for v in 0..10u32 {
            let d = (v as f64 - st.target as f64).abs();
            let got = st.value_at(v);
            assert!(
                (got + d / 0.8).abs() < 0.1 * d.max(1.0),
                "{} from {v}: {got}",
                cm.model.vars[st.var].name
            );
        }
    }
}

fn run_csv(dir: &Path, name: &str, seed: u64) -> String {
    let csv = dir.join(name);
    porl()
        .args([
            "learn",
            "domains/one_room.dom",
            "--method",
            "flat:0.1,po-hrl",
        ])
        .args(["--runs", "2", "--steps", "20000", "--explore-steps", "3000"])
        .args(["--seed", &seed.to_string()])
        .arg("--csv")
        .arg(&csv)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .assert()
        .success()
        .stdout(predicate::str::contains("optimum    -10.7500"));
    std::fs::read_to_string(csv).unwrap()
}

#[test]
fn csv_rows_add_up_and_the_seed_fixes_them() {
    let dir = tempfile::tempdir().unwrap();
    let a = run_csv(dir.path(), "a.csv", 5);
    let b = run_csv(dir.path(), "b.csv", 5);
    let c = run_csv(dir.path(), "c.csv", 6);
    assert_eq!(a, b, "same seed, same CSV");
    assert_ne!(a, c, "another seed, another CSV");
    let mut lines = a.lines();
    assert_eq!(lines.next(), Some("run,method,episode,steps,return,length"));
    // Per (method, run): episodes count from 0, cumulative steps are the
    // running sum of lengths (after po-hrl's 3000 exploration steps), and
    // one_room returns -1 per step.
    let mut seen = std::collections::BTreeMap::<(String, String), (u64, u64)>::new();
    let mut rows = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 6, "{line}");
        let (ep, steps, ret, len): (u64, u64, f64, u64) = (
            f[2].parse().unwrap(),
            f[3].parse().unwrap(),
            f[4].parse().unwrap(),
            f[5].parse().unwrap(),
        );
        let key = (f[1].to_string(), f[0].to_string());
        let base = if f[1] == "po-hrl" { 3000 } else { 0 };
        let e = seen.entry(key).or_insert((0, base));
        assert_eq!(ep, e.0, "{line}");
        e.0 += 1;
        e.1 += len;
        assert_eq!(steps, e.1, "{line}");
        assert!(steps <= 20_000);
        assert!((1..=1000).contains(&len));
        assert_eq!(ret, -(len as f64), "{line}");
        rows += 1;
    }
    assert_eq!(seen.len(), 4, "two methods x two runs");
    assert!(rows > 100);
}

#[test]
fn plot_is_an_svg_with_every_method_and_the_optimum() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("curve.svg");
    porl()
        .args(["learn", "domains/maze_a.dom", "--method", "po-hrl,flat:0.5"])
        .args([
            "--runs",
            "2",
            "--steps",
            "30000",
            "--explore-steps",
            "10000",
        ])
        .arg("--plot")
        .arg(&svg)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .assert()
        .success();
    let text = std::fs::read_to_string(svg).unwrap();
    assert!(text.starts_with("<svg"));
    assert!(text.contains("po-hrl"));
    assert!(text.contains("flat:0.5"));
    assert!(text.contains("optimum -13.25"));
    assert!(text.contains("<polygon"), "a band across runs");
}

#[test]
fn cli_rejects_bad_input() {
    let root = env!("CARGO_MANIFEST_DIR");
    // An unknown method is a usage error: exit status 1 and a porl:: code,
    // like every other bad input.
    porl()
        .args(["learn", "domains/one_room.dom", "--method", "sarsa"])
        .current_dir(root)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("porl::usage"))
        .stderr(predicate::str::contains("unknown method"))
        .stderr(predicate::str::contains("`sarsa`"));
    porl()
        .args(["learn", "domains/one_room.dom", "--method", "flat:0"])
        .current_dir(root)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("(0, 1]"));
    porl()
        .args(["learn", "domains/one_room.dom", "--method", "flat:0.1"])
        .args(["--epsilon", "1.5"])
        .current_dir(root)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("--epsilon"));
    porl()
        .args(["learn", "domains/no_such.dom", "--method", "flat:0.1"])
        .current_dir(root)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("cannot read"));
    // A flat table over the limit is refused, not allocated.
    porl()
        .args(["learn", "domains/breakfast.dom", "--method", "flat:0.1"])
        .args(["--max-states", "1000", "--no-optimum", "--steps", "10"])
        .current_dir(root)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("1010000 states"));
}
