//! `porl learn`: flat Q-learning and po-hrl reach the optimum found by flat
//! value iteration, po-hrl in far fewer primitive steps; the CSV, the plot
//! and the command line behave.

mod common;

use std::path::Path;

use assert_cmd::Command;
use porl::learn::{curve, Episode, Init, LearnOptions, Method};
use porl::model::Compiled;
use porl::solve::{solve_flat, SolveOptions};
use porl::Context;
use predicates::prelude::*;

use common::load;

fn optimum(cm: &Compiled) -> f64 {
    let sol = solve_flat(cm, &SolveOptions::default(), &Context::default()).expect("fits");
    assert!(sol.converged);
    let start = cm.start_states(&Context::default()).unwrap();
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
        max_records: u64::MAX,
    }
}

/// Every run of `method`, episodes pooled.
fn learn(cm: &Compiled, method: Method, runs: u32, o: &LearnOptions) -> Vec<Episode> {
    (0..runs)
        .flat_map(|r| {
            porl::learn::run(cm, method, r, 7, o, &Context::default())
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
    let eps = learn(
        &cm,
        Method::Flat {
            alpha: 0.1,
            init: Init::Zero,
        },
        2,
        &o,
    );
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
        Method::Flat {
            alpha: 0.1,
            init: Init::Zero,
        },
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
    let out = porl::learn::run(&cm, Method::PoHrl, 0, 3, &o, &Context::default()).unwrap();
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
    let (agent, _) =
        porl::learn::pohrl::prepare(&cm, 1, &opts(0, 0.0, 20_000), &Context::default()).unwrap();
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

#[test]
fn the_rules_bound_the_return_where_no_step_pays_on_the_way() {
    // The goal's reward; the exit's 0 (one_room pays nothing to leave);
    // Taxi's terminating drop-off; the best of a goal, an exit and a
    // terminating outcome with a goal on top.
    for (name, bound) in [("breakfast", 1000.0), ("one_room", 0.0), ("taxi", 20.0)] {
        assert_eq!(load(name).model.return_bound(), Some(bound), "{name}");
    }
    let fixture = |name: &str| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/valid")
            .join(format!("{name}.dom"));
        let src = std::fs::read_to_string(&path).unwrap();
        porl::compile(name, &src, &[]).unwrap()
    };
    assert_eq!(fixture("terminals").model.return_bound(), Some(5.0));
    // `reward 0.5` on a step that costs 1 is still a cost.
    assert_eq!(fixture("total_reward").model.return_bound(), Some(1.0));
    // A step that pays and goes on: no bound, and `optimistic:ALPHA`
    // says so instead of guessing.
    let pays = porl::compile(
        "pays",
        "domain pays\nvar n : 0..2\naction up\n  when n < 2 -> n := n + 1 reward := 1\ngoal when n = 2 reward 0\n",
        &[],
    )
    .unwrap();
    assert_eq!(pays.model.return_bound(), None);
    let m: Method = "optimistic:0.1".parse().unwrap();
    let e = porl::learn::run(&pays, m, 0, 1, &opts(10, 0.1, 0), &Context::default()).unwrap_err();
    assert!(matches!(e, porl::Error::NoReturnBound { .. }), "{e}");
    // With the value given it learns.
    let m: Method = "optimistic:0.1:3".parse().unwrap();
    let out = porl::learn::run(&pays, m, 0, 1, &opts(1000, 0.1, 0), &Context::default()).unwrap();
    assert!(out.notes[0].contains("started at 3"), "{:?}", out.notes);
}

#[test]
fn methods_parse_and_print_back() {
    for s in [
        "flat:0.1",
        "optimistic:0.1",
        "optimistic:0.5:1000",
        "po-hrl",
    ] {
        let m: Method = s.parse().unwrap();
        assert_eq!(m.to_string(), s);
    }
    assert_eq!(
        "optimistic:0.1:-5".parse::<Method>().unwrap(),
        Method::Flat {
            alpha: 0.1,
            init: Init::Value(-5.0)
        }
    );
    for bad in [
        "optimistic:0",
        "optimistic:0.1:inf",
        "optimistic:0.1:x",
        "flat:",
        "q:0.1",
    ] {
        assert!(bad.parse::<Method>().is_err(), "{bad}");
    }
}

/// Optimism explores where a table from 0 does not. On a chain whose
/// steps cost 1, with a goal worth 100 thirty steps away and an action that
/// ends the episode for nothing, a table from 0 learns that moving costs
/// and quitting does not, and quits for ever; values started at the bound
/// of the return (100) keep the untried moves above quitting until the goal
/// is found.
#[test]
fn optimistic_values_find_a_distant_goal_that_a_table_from_zero_misses() {
    let src = "domain chain\nvar x : 0..30\naction right\n  when x < 30 -> x := x + 1\naction left\n  when x > 0 -> x := x - 1\naction quit -> terminate reward := 0\nreward -1 per step\ngoal when x = 30 reward 100\nstart x = 0\n";
    let cm = porl::compile("chain", src, &[]).unwrap();
    assert_eq!(cm.model.return_bound(), Some(100.0));
    let o = opts(20_000, 0.0, 0);
    let mean = |m: &str| {
        let eps = learn(&cm, m.parse().unwrap(), 3, &o);
        curve::final_mean(&eps, o.steps, 0.5).unwrap()
    };
    let zero = mean("flat:0.5");
    let optimistic = mean("optimistic:0.5");
    // The optimum is 100 - 30 = 70.
    assert!(optimistic > 69.0, "optimistic ends at {optimistic}");
    assert!(zero.abs() < 1e-9, "from zero it ends at {zero}");
}

#[test]
fn each_method_can_have_its_own_steps() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("r.csv");
    porl()
        .args(["learn", "domains/one_room.dom", "--method"])
        .arg("po-hrl@6e3,flat:0.1@2500,optimistic:0.1")
        .args(["--runs", "2", "--steps", "4000", "--explore-steps", "3000"])
        .arg("--csv")
        .arg(&csv)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .assert()
        .success()
        .stdout(predicate::str::contains("steps per run 6000, 2500, 4000"))
        .stdout(predicate::str::contains("started at 0"));
    let text = std::fs::read_to_string(csv).unwrap();
    let most = |method: &str| {
        text.lines()
            .skip(1)
            .filter(|l| l.split(',').nth(1) == Some(method))
            .map(|l| l.split(',').nth(3).unwrap().parse::<u64>().unwrap())
            .max()
            .unwrap()
    };
    assert!(most("po-hrl") <= 6000 && most("po-hrl") > 4000);
    assert!(most("flat:0.1") <= 2500);
    assert!(most("optimistic:0.1") <= 4000 && most("optimistic:0.1") > 2500);
    for bad in ["flat:0.1@0", "flat:0.1@1.5", "flat:0.1@many", "po-hrl@-3"] {
        porl()
            .args(["learn", "domains/one_room.dom", "--method", bad])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .assert()
            .code(1)
            .stderr(predicate::str::contains("porl::usage"))
            .stderr(predicate::str::contains("number of steps"));
    }
}

/// Prioritized sweeping learns from its own model of what it saw: on maze
/// (a) it is near the optimum within a few thousand steps (the plot of
/// `porl learn`): within 10% of it over the second half of 20,000 steps,
/// where flat Q-learning is still far off, and within 5% over the second
/// half of 200,000; its summary says how much it tried.
#[test]
fn prioritized_sweeping_learns_maze_a_from_its_model() {
    let cm = load("maze_a");
    let opt = optimum(&cm);
    let o = opts(200_000, 0.01, 0);
    let m: Method = "sweep:5".parse().unwrap();
    assert_eq!(m, Method::Sweep { backups: 5 });
    assert_eq!(m.to_string(), "sweep:5");
    let sweep = learn(&cm, m, 3, &o);
    let last = curve::final_mean(&sweep, o.steps, 0.5).unwrap();
    assert!(
        (last - opt).abs() <= 0.05 * opt.abs(),
        "sweeping ends at {last}, optimum {opt}"
    );
    // Over its first 20,000 steps sweeping is already within 10% (at
    // 5.03% here), and flat Q-learning far off.
    let o = opts(20_000, 0.01, 0);
    let early = curve::final_mean(&learn(&cm, m, 3, &o), o.steps, 0.5).unwrap();
    assert!(
        (early - opt).abs() <= 0.1 * opt.abs(),
        "sweeping at {early} after 20,000 steps"
    );
    let flat = learn(
        &cm,
        Method::Flat {
            alpha: 0.1,
            init: Init::Zero,
        },
        3,
        &o,
    );
    let flat_last = curve::final_mean(&flat, o.steps, 0.5).unwrap();
    assert!(
        flat_last < 2.0 * opt,
        "flat Q-learning at {flat_last} already"
    );
    let out = porl::learn::run(&cm, m, 0, 1, &o, &Context::default()).unwrap();
    assert!(
        out.notes[0].starts_with("prioritized sweeping: ")
            && out.notes[0].contains("5 backups per step"),
        "{:?}",
        out.notes
    );
    for bad in ["sweep:", "sweep:-1", "sweep:10001", "sweep:2.5"] {
        assert!(bad.parse::<Method>().is_err(), "{bad}");
    }
    // Its model is checked against the memory budget before it exists.
    let small = load("breakfast");
    let budget = Context::default().with_max_memory(1 << 20);
    let e = porl::learn::run(&small, m, 0, 1, &opts(10, 0.1, 0), &budget).unwrap_err();
    assert!(matches!(e, porl::Error::MemoryBudget { .. }), "{e}");
}
