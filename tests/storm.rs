//! The cross-check against Storm (issue 14): every bundled domain up to 10^5
//! valid states, and the valid fixtures (which have the rules, goals,
//! terminations and extras that the bundled mazes lack), exported as PRISM
//! and as DRN, built by Storm through stormpy (`scripts/storm_check.py`),
//! must give porl's state and choice counts and porl's flat optimum within
//! 1e-6 relative.
//!
//! The Python with stormpy is `$PORL_PYTHON`, which `.ci/run` sets after
//! installing stormpy in a virtual environment. Without it these tests are
//! skipped and say so, or fail under CI (`CI` set, as `.ci/run` sets it);
//! with it set, a Python that cannot run stormpy fails them.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use porl::model::{Compiled, State};
use porl::solve::{solve_flat, SolveOptions};
use porl::Context;

mod common;

const LIMIT: u64 = 20_000_000;

/// The run context of the tests: the state limit, the machine's memory.
fn ctx() -> Context<'static> {
    Context::default().with_max_states(LIMIT)
}
/// The largest domain that CI checks; breakfast (10^6) is the ignored test.
const CI_STATES: u64 = 100_000;
const REL: f64 = 1e-6;

/// The Python that runs stormpy, or `None` when `PORL_PYTHON` is unset:
/// then `test` is skipped, or fails under CI (`common::skip`).
fn python(test: &str) -> Option<PathBuf> {
    match std::env::var_os("PORL_PYTHON") {
        Some(p) if !p.is_empty() => Some(PathBuf::from(p)),
        _ => {
            common::skip::required(
                test,
                "PORL_PYTHON is not set (.ci/run sets it to a Python with stormpy; see \
                 docs/interop.md)",
            );
            None
        }
    }
}

/// What Storm built and computed for one export.
#[derive(Debug)]
struct Storm {
    states: u64,
    choices: u64,
    value: f64,
}

/// Run `scripts/storm_check.py` on `(kind, file)` pairs, one result each.
fn storm(py: &Path, files: &[(&str, PathBuf)]) -> Vec<Storm> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/storm_check.py");
    let mut cmd = Command::new(py);
    cmd.arg(script);
    for (kind, f) in files {
        cmd.arg(kind).arg(f);
    }
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{} runs: {e}", py.display()));
    assert!(
        out.status.success(),
        "storm_check.py failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("UTF-8 output");
    let rows: Vec<Storm> = text
        .lines()
        .map(|line| {
            let v: serde_json::Value = serde_json::from_str(line).expect("one JSON object a line");
            let value = match &v["value"] {
                serde_json::Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
                serde_json::Value::String(s) if s == "inf" => f64::INFINITY,
                x => x.as_f64().expect("a number"),
            };
            Storm {
                states: v["states"].as_u64().expect("states"),
                choices: v["choices"].as_u64().expect("choices"),
                value,
            }
        })
        .collect();
    assert_eq!(rows.len(), files.len(), "one result per file:\n{text}");
    rows
}

/// The states that PRISM's model reaches from the start (porl's states,
/// goal states included), and whether it reaches the sink.
fn reachable(cm: &Compiled) -> (u64, bool) {
    let start: Vec<State> = cm
        .start_states(&ctx())
        .expect("fits")
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    let mut seen: HashSet<State> = start.iter().copied().collect();
    let mut stack = start;
    let mut ends = false;
    let mut outs = Vec::new();
    while let Some(s) = stack.pop() {
        if cm.is_terminal(s) {
            ends = true;
            continue;
        }
        for a in 0..cm.num_actions() {
            cm.outcomes_into(s, a, &mut outs);
            for o in &outs {
                // PRISM enters a goal state (whose actions end the
                // episode); other ends of an episode go to the sink.
                match o.next {
                    Some(t) if !o.terminal || cm.is_terminal(t) => {
                        if seen.insert(t) {
                            stack.push(t);
                        }
                    }
                    _ => ends = true,
                }
            }
        }
    }
    (seen.len() as u64, ends)
}

fn close(porl: f64, storm: f64) -> bool {
    if porl.is_infinite() || storm.is_infinite() {
        return porl == storm;
    }
    (porl - storm).abs() <= REL * porl.abs().max(1.0)
}

/// Export `cm` both ways into `dir`, check both with Storm, and compare.
fn cross_check(py: &Path, name: &str, cm: &Compiled, dir: &Path) -> String {
    let prism = dir.join(format!("{name}.nm"));
    let drn = dir.join(format!("{name}.drn"));
    let mut f = std::fs::File::create(&prism).expect("temp file");
    porl::export::write_prism(cm, &mut f).expect("PRISM export");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&drn).expect("temp file"));
    porl::export::write_drn(cm, &mut f, &ctx()).expect("DRN export");
    drop(f);

    let valid = cm.valid_states(&ctx()).expect("fits").len() as u64;
    let actions = cm.num_actions() as u64;
    let start = cm.start_states(&ctx()).expect("fits");
    let flat = solve_flat(cm, &SolveOptions::default(), &ctx()).expect("solves");
    let optimum = flat.mean_value(cm, &start);
    let (reach, ends) = reachable(cm);

    let r = storm(py, &[("prism", prism), ("drn", drn)]);
    let (p, d) = (&r[0], &r[1]);
    // DRN: every valid state, one choice per action, and the sink.
    assert_eq!(d.states, valid + 1, "{name}: DRN states");
    assert_eq!(d.choices, valid * actions + 1, "{name}: DRN choices");
    // PRISM: Storm builds the states reachable from `init`.
    let sink = u64::from(ends);
    assert_eq!(p.states, reach + sink, "{name}: PRISM states");
    assert_eq!(p.choices, reach * actions + sink, "{name}: PRISM choices");
    assert!(
        close(optimum, d.value),
        "{name}: porl {optimum} against Storm's DRN {}",
        d.value
    );
    assert!(
        close(optimum, p.value),
        "{name}: porl {optimum} against Storm's PRISM {}",
        p.value
    );
    format!(
        "{name}: {valid} valid ({reach} reachable) states, porl {optimum:.9}, \
         Storm PRISM {:.9}, DRN {:.9}",
        p.value, d.value
    )
}

/// Compile a fixture of `tests/fixtures/valid`.
fn fixture(path: &Path) -> Compiled {
    let src = std::fs::read_to_string(path).expect("fixture reads");
    porl::compile(&path.display().to_string(), &src, &[])
        .unwrap_or_else(|e| panic!("{} compiles: {e:?}", path.display()))
}

#[test]
fn storm_agrees_on_every_small_domain() {
    let Some(py) = python("storm_agrees_on_every_small_domain") else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let mut checked = Vec::new();
    for name in common::bundled() {
        let cm = common::load(&name);
        if cm.space.len() > u128::from(CI_STATES) {
            eprintln!(
                "{name}: {} states, past 10^5: the ignored test",
                cm.space.len()
            );
            continue;
        }
        checked.push(cross_check(&py, &name, &cm, dir.path()));
    }
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(fixtures)
        .expect("fixtures")
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "dom"))
        .collect();
    paths.sort();
    for p in paths {
        let name = format!("fixture_{}", p.file_stem().expect("stem").to_string_lossy());
        checked.push(cross_check(&py, &name, &fixture(&p), dir.path()));
    }
    // The nine mazes and rooms, and the six fixtures.
    assert!(checked.len() >= 15, "checked only {checked:#?}");
    eprintln!("{}", checked.join("\n"));
}

/// Breakfast: about a minute and 4.6 GB in Storm. Run with
/// `PORL_PYTHON=… cargo test --release --test storm -- --ignored`.
#[test]
#[ignore = "breakfast in Storm takes about a minute and 4.6 GB"]
fn storm_agrees_on_breakfast() {
    let Some(py) = python("storm_agrees_on_breakfast") else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let cm = common::load("breakfast");
    eprintln!("{}", cross_check(&py, "breakfast", &cm, dir.path()));
}

/// The npz export, read by numpy (`scripts/npz_check.py`), holds exactly the
/// JSON export: every state, start entry and outcome.
#[test]
fn numpy_reads_the_npz_export_as_the_json() {
    let Some(py) = python("numpy_reads_the_npz_export_as_the_json") else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/npz_check.py");
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid");
    let domains: Vec<(String, Compiled)> = ["rules", "kitchen", "doc_map", "terminals"]
        .iter()
        .map(|n| (n.to_string(), fixture(&fixtures.join(format!("{n}.dom")))))
        .chain(
            ["maze_e", "rooms_2"]
                .iter()
                .map(|n| (n.to_string(), common::load(n))),
        )
        .collect();
    for (name, cm) in domains {
        let npz = dir.path().join(format!("{name}.npz"));
        let json = dir.path().join(format!("{name}.json"));
        let mut f = std::io::BufWriter::new(std::fs::File::create(&npz).expect("temp file"));
        porl::export::write_npz(&cm, &mut f, &ctx()).expect("npz export");
        drop(f);
        let mut f = std::io::BufWriter::new(std::fs::File::create(&json).expect("temp file"));
        porl::export::write_flat_json(&cm, &mut f, &ctx()).expect("JSON export");
        drop(f);
        let out = Command::new(&py)
            .arg(&script)
            .arg(&npz)
            .arg(&json)
            .output()
            .expect("python runs");
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        eprint!("{name}: {}", String::from_utf8_lossy(&out.stdout));
    }
}

/// The optimum within FrozenLake 8x8's limit of 200 steps (`porl solve`'s
/// backward induction) is Storm's `Rmin=? [C<=201]` of the PRISM export's
/// cost, negated: the export pays a goal's reward on the goal state's step
/// to the sink, one step after the step that reached it. That is the same
/// figure only where no step has a reward of its own; in taxi and doorkey,
/// whose steps cost, the 201st step's cost would count too, so they are not
/// compared this way.
#[test]
fn storm_agrees_on_the_optimum_within_the_limit() {
    let Some(py) = python("storm_agrees_on_the_optimum_within_the_limit") else {
        return;
    };
    let cm = common::load_with("frozenlake8x8", &[]);
    let steps = cm.model.time_limit.expect("a limit");
    assert_eq!(cm.model.step_reward, 0.0);
    let dir = tempfile::tempdir().expect("temp dir");
    let prism = dir.path().join("frozenlake8x8.nm");
    let mut f = std::fs::File::create(&prism).expect("temp file");
    porl::export::write_prism(&cm, &mut f).expect("PRISM export");
    drop(f);
    let request = porl::solve::SolveRequest::default();
    let r = porl::solve(&cm, &request, &ctx()).expect("solves");
    let Some(porl::solve::HorizonValue {
        outcome: porl::solve::HorizonOutcome::Solved { value, .. },
        ..
    }) = r.horizons.first()
    else {
        panic!("the optimum within the limit is solved");
    };
    let kind = format!("prism-steps:{}", steps + 1);
    let s = &storm(&py, &[(kind.as_str(), prism)])[0];
    assert!(
        (value - s.value).abs() <= 1e-9,
        "within {steps} steps: porl {value}, Storm {}",
        s.value
    );
}
