//! `porl solve`: the flat optimum, the hierarchical value of spec §9, and the
//! policy that executes it.

use porl::decompose::{decompose, Choice, Hierarchy};
use porl::episode::{self, End, EpisodeEnd, Limits};
use porl::model::{Compiled, State};
use porl::solve::policy::Greedy;
use porl::solve::{
    solve_flat, solve_hierarchical, HierarchicalPolicy, HierarchicalSolution, SolveOptions,
};
use porl::Context;

const LIMIT: u64 = 20_000_000;

/// The run context of the tests: the state limit, the machine's memory.
fn ctx() -> Context<'static> {
    Context::default().with_max_states(LIMIT)
}

/// Solve options with this tolerance.
fn tol(tolerance: f64) -> SolveOptions {
    SolveOptions {
        tolerance,
        ..SolveOptions::default()
    }
}

fn solve_h(cm: &Compiled, h: &Hierarchy, tolerance: f64) -> HierarchicalSolution {
    solve_hierarchical(cm, h, &tol(tolerance), &Context::default()).expect("fits")
}

/// One greedy episode of `p` from `start`, cut after `cap` steps.
fn episode_from(
    cm: &Compiled,
    h: &Hierarchy,
    p: &HierarchicalPolicy,
    start: State,
    rng: &mut porl::model::Rng,
    cap: u64,
) -> EpisodeEnd {
    let mut out = None;
    episode::run_from(
        cm,
        &mut Greedy::new(p, h),
        rng,
        Limits::episodes(1, cap),
        |_, _| Some(start),
        |e| out = Some(e),
        &ctx(),
    )
    .expect("runs");
    out.expect("one episode")
}

mod common;

/// A bundled domain with constant overrides.
fn load(name: &str, set: &[(&str, f64)]) -> Compiled {
    common::load_with(name, set)
}

fn deterministic() -> Vec<(&'static str, f64)> {
    vec![("slip", 0.0)]
}

fn hierarchy(cm: &Compiled) -> Hierarchy {
    decompose(cm, Choice::Exact, &ctx()).expect("decomposes")
}

/// Hierarchical value equals the flat optimum at every start state.
fn assert_hierarchy_optimal(name: &str) {
    let cm = load(name, &deterministic());
    let h = hierarchy(&cm);
    let flat = solve_flat(&cm, &SolveOptions::default(), &ctx()).expect("fits");
    assert!(flat.converged, "{name}: flat VI did not converge");
    let hs = solve_h(&cm, &h, 1e-9);
    assert!(hs.converged, "{name}: hierarchical solve did not converge");
    let starts = cm.start_states(&ctx()).unwrap();
    assert!(!starts.is_empty());
    for &(s, _) in &starts {
        let f = flat.value_of(&cm, s).unwrap();
        let v = hs.policy.value(&cm, &h, s);
        assert!(f.is_finite(), "{name}: flat value at {} is {f}", cm.show(s));
        assert!(
            (f - v).abs() <= 1e-9,
            "{name}: at {} flat {f} vs hierarchical {v}",
            cm.show(s)
        );
    }
}

#[test]
fn one_room_deterministic_hierarchy_is_optimal() {
    assert_hierarchy_optimal("one_room");
}

#[test]
fn maze_a_deterministic_hierarchy_is_optimal() {
    assert_hierarchy_optimal("maze_a");
}

#[test]
fn breakfast_deterministic_hierarchy_is_optimal() {
    assert_hierarchy_optimal("breakfast");
}

#[test]
fn flat_one_room_matches_the_closed_form() {
    let cm = load("one_room", &deterministic());
    let flat = solve_flat(&cm, &SolveOptions::default(), &ctx()).unwrap();
    assert!(flat.converged);
    assert_eq!(flat.model.len(), 100);
    for x in 0..10u32 {
        for y in 0..10u32 {
            let s = cm.space.encode(&[x, y]);
            let want = -((x as f64 - 2.0).abs() + (9.0 - y as f64) + 1.0);
            let got = flat.value_of(&cm, s).unwrap();
            assert!((got - want).abs() <= 1e-9, "({x},{y}): {got} vs {want}");
        }
    }
    // 4 actions per valid state, as Table 1 counts.
    assert_eq!(flat.entries(), 400);
}

#[test]
fn flat_one_room_stochastic_is_the_deterministic_value_over_success() {
    // Stay-slips only stretch every step by 1 / (1 - slip).
    let cm = load("one_room", &[]);
    let flat = solve_flat(&cm, &SolveOptions::default(), &ctx()).unwrap();
    assert!(flat.converged);
    for x in 0..10u32 {
        for y in 0..10u32 {
            let s = cm.space.encode(&[x, y]);
            let steps = (x as f64 - 2.0).abs() + (9.0 - y as f64) + 1.0;
            let got = flat.value_of(&cm, s).unwrap();
            assert!((got + steps / 0.8).abs() <= 1e-7, "({x},{y}): {got}");
        }
    }
}

/// Mean sampled return of the executed policy against its computed value.
fn assert_execution_matches_value(name: &str, episodes: usize, seed: u64) {
    use rand::Rng;
    let cm = load(name, &[]);
    let h = hierarchy(&cm);
    let hs = solve_h(&cm, &h, 1e-10);
    assert!(hs.converged);
    let starts = cm.start_states(&ctx()).unwrap();
    let value = hs.policy.mean_value(&cm, &h, &starts);
    assert!(value.is_finite(), "{name}: hierarchical value {value}");
    let mut rng = porl::model::rng(seed);
    let mut returns = Vec::with_capacity(episodes);
    for _ in 0..episodes {
        let s = starts[rng.gen_range(0..starts.len())].0;
        let e = episode_from(&cm, &h, &hs.policy, s, &mut rng, 100_000);
        assert!(
            e.end == End::Terminal,
            "{name}: an episode from {} did not finish",
            cm.show(s)
        );
        returns.push(e.ret);
    }
    let n = returns.len() as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let var = returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let se = (var / n).sqrt();
    assert!(se > 0.0, "{name}: no spread in stochastic returns");
    assert!(
        (mean - value).abs() <= 4.0 * se,
        "{name}: mean return {mean} vs value {value} (se {se})"
    );
}

#[test]
fn one_room_execution_matches_the_hierarchical_value() {
    assert_execution_matches_value("one_room", 4000, 11);
}

#[test]
fn maze_a_execution_matches_the_hierarchical_value() {
    assert_execution_matches_value("maze_a", 4000, 12);
}

#[test]
fn deterministic_execution_returns_exactly_the_value() {
    let cm = load("maze_a", &deterministic());
    let h = hierarchy(&cm);
    let hs = solve_h(&cm, &h, 1e-9);
    let mut rng = porl::model::rng(3);
    for (s, _) in cm.start_states(&ctx()).unwrap() {
        let e = episode_from(&cm, &h, &hs.policy, s, &mut rng, 10_000);
        assert_eq!(e.end, End::Terminal);
        assert_eq!(e.ret, hs.policy.value(&cm, &h, s), "from {}", cm.show(s));
        assert_eq!(e.length as f64, -e.ret);
    }
}

#[test]
fn policy_json_round_trips_and_replays() {
    let cm = load("maze_a", &[]);
    let h = hierarchy(&cm);
    let hs = solve_h(&cm, &h, 1e-9);
    let json = hs.policy.to_json(&cm, &h);
    let back = HierarchicalPolicy::from_json(&json, &cm, &h).expect("loads");
    assert_eq!(back, hs.policy);
    let start = cm.start_states(&ctx()).unwrap()[17].0;
    let a = episode_from(&cm, &h, &hs.policy, start, &mut porl::model::rng(5), 10_000);
    let b = episode_from(&cm, &h, &back, start, &mut porl::model::rng(5), 10_000);
    assert_eq!(a, b);
    // A policy for another domain is refused with a reason.
    let other = load("one_room", &[]);
    let oh = hierarchy(&other);
    let err = HierarchicalPolicy::from_json(&json, &other, &oh).unwrap_err();
    assert!(err.to_string().contains("does not match"), "{err}");
}

/// Version 2 names the root's side: each abstract state's regions by their
/// values' labels and its greedy multi-tasking action (issue 14, policies by
/// name). Version 1 files still load; other versions and edited names are
/// refused with a reason.
#[test]
fn policy_file_names_the_root_choice() {
    use porl::solve::policy_file::{PolicyFile, VERSION};
    let cm = load("maze_a", &[]);
    let h = hierarchy(&cm);
    let hs = solve_h(&cm, &h, 1e-9);
    let file = hs.policy.to_file(&cm, &h);
    assert_eq!(file.version, VERSION);
    assert_eq!(file.abstract_states.len(), 4);
    for (k, st) in file.abstract_states.iter().enumerate() {
        // Each room is x ∈ [0..4] or [5..9] and y likewise, by name.
        assert_eq!(st.region_names.len(), 2);
        for (i, r) in st.region_names.iter().enumerate() {
            assert_eq!(r.var_name, ["x", "y"][i]);
            assert_eq!(r.region, h.abstract_states[k].regions[i]);
            let lo = 5 * r.region;
            let want: Vec<String> = (lo..lo + 5).map(|v| v.to_string()).collect();
            assert_eq!(r.value_labels, want);
        }
        let g = st.greedy.as_ref().expect("every room has a way out");
        let best = hs.policy.root_q[k]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(g.entry.q, Some(best));
        assert_eq!(g.entry, st.actions[g.mta]);
        assert_eq!(g.entry.target_labels.len(), 2);
    }
    // The top-left room (x ∈ [0..4], y ∈ [5..9]) leaves by the goal door,
    // north of (0, 9): one step that succeeds 80% of the time, -1.25.
    let top_left = file
        .abstract_states
        .iter()
        .find(|st| st.regions == [0, 1])
        .expect("the top-left room");
    let g = top_left.greedy.as_ref().expect("a choice");
    assert_eq!(g.entry.target_labels, ["0", "9"]);
    assert_eq!(g.entry.action_name, "north");
    assert_eq!(g.entry.q, Some(-1.25));

    // A version 1 file (no root names) loads to the same policy.
    let mut v1: PolicyFile = file.clone();
    v1.version = 1;
    for st in &mut v1.abstract_states {
        st.region_names.clear();
        st.greedy = None;
    }
    let json = serde_json::to_string(&v1).expect("serializes");
    assert!(!json.contains("region_names\":[{"), "{json}");
    let back = HierarchicalPolicy::from_json(&json, &cm, &h).expect("version 1 loads");
    assert_eq!(back, hs.policy);

    // A later version is refused by its code, and so are edited names.
    let refuse = |f: &PolicyFile| {
        let json = serde_json::to_string(f).expect("serializes");
        let err = HierarchicalPolicy::from_json(&json, &cm, &h).unwrap_err();
        let code = miette::Diagnostic::code(&err).map(|c| c.to_string());
        (code.unwrap_or_default(), err.to_string())
    };
    let mut v3 = file.clone();
    v3.version = VERSION + 1;
    let (code, msg) = refuse(&v3);
    assert_eq!(code, "porl::policy_format", "{msg}");
    assert!(msg.contains("version 1 to 2"), "{msg}");
    let mut renamed = file.clone();
    renamed.abstract_states[0].region_names[0].value_labels[0] = "7".into();
    let (code, msg) = refuse(&renamed);
    assert_eq!(code, "porl::policy_mismatch", "{msg}");
    assert!(msg.contains("hold other values"), "{msg}");
    let mut regreedy = file.clone();
    let other = (regreedy.abstract_states[1].greedy.as_ref().unwrap().mta + 1)
        % regreedy.abstract_states[1].actions.len();
    let entry = regreedy.abstract_states[1].actions[other].clone();
    regreedy.abstract_states[1].greedy =
        Some(porl::solve::policy_file::RootChoice { mta: other, entry });
    let (code, msg) = refuse(&regreedy);
    assert_eq!(code, "porl::policy_mismatch", "{msg}");
    assert!(msg.contains("greedy"), "{msg}");
    // A file that does not cover the hierarchy's subtasks is refused: with
    // none, with one missing, and with one twice.
    let mut none = file.clone();
    none.subtasks.clear();
    let (code, msg) = refuse(&none);
    assert_eq!(code, "porl::policy_mismatch", "{msg}");
    assert!(msg.contains("no policy for subtask"), "{msg}");
    let mut short = file.clone();
    short.subtasks.pop();
    assert_eq!(refuse(&short).0, "porl::policy_mismatch");
    let mut twice = file.clone();
    let first = twice.subtasks[0].clone();
    twice.subtasks.push(first);
    let (code, msg) = refuse(&twice);
    assert_eq!(code, "porl::policy_mismatch", "{msg}");
    assert!(msg.contains("given twice"), "{msg}");
}

#[test]
fn policy_built_from_other_values_is_executed_as_given() {
    // The learning path builds policies from its own values: with every root
    // value equal, the choice falls to the subtask values alone.
    let cm = load("one_room", &deterministic());
    let h = hierarchy(&cm);
    let hs = solve_h(&cm, &h, 1e-9);
    let flat_q: Vec<Vec<f64>> = hs
        .policy
        .root_q
        .iter()
        .map(|r| vec![0.0; r.len()])
        .collect();
    let p = HierarchicalPolicy::new(&h, hs.policy.subtasks.clone(), flat_q);
    let s = cm.space.encode(&[7, 3]);
    assert_eq!(p.choose(&cm, &h, s), Some((0, 0)));
    assert_eq!(p.value(&cm, &h, s), -(5.0 + 6.0));
}

#[test]
fn no_allowed_action_varies_with_context() {
    for name in ["one_room", "maze_a", "breakfast"] {
        let cm = load(name, &[]);
        let h = hierarchy(&cm);
        let hs = solve_h(&cm, &h, 1e-9);
        assert_eq!(hs.varying_slots, 0, "{name}");
        assert!(hs.allowed_slots > 0, "{name}");
    }
}

#[test]
fn solve_command_prints_both_values_and_writes_the_policy() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.json");
    let bin = assert_cmd::Command::cargo_bin("porl")
        .unwrap()
        .args([
            "solve",
            "domains/one_room.dom",
            "--set",
            "slip=0",
            "--policy",
        ])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .assert()
        .success();
    let text = String::from_utf8(bin.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains("flat optimum          -8.60000000 ± 2e-9"),
        "{text}"
    );
    assert!(
        text.contains("hierarchical value    -8.600000000 ± 1e-9"),
        "{text}"
    );
    assert!(text.contains("table entries       400"), "{text}");
    assert!(text.contains("81 (spec Table 1"), "{text}");
    let json = std::fs::read_to_string(&out).unwrap();
    assert!(json.contains("\"format\": \"porl-hierarchical-policy\""));
}

/// Stochastic breakfast: with goal steps tolerated inside subtasks, the
/// hierarchy finishes the task from the start, and its additive value is a
/// lower estimate of what the executed policy earns (a subtask may finish
/// the task early).
#[test]
fn breakfast_policy_earns_at_least_its_hierarchical_value() {
    let cm = load("breakfast", &[]);
    let h = hierarchy(&cm);
    let hs = solve_h(&cm, &h, 1e-9);
    assert!(hs.converged);
    let start = cm.pinned_start().expect("breakfast starts in one state");
    let value = hs.policy.value(&cm, &h, start);
    // docs/results.md: 936.446478401, 0.150 below the flat optimum.
    assert!(
        (value - 936.446_478_401).abs() < 1e-6,
        "hierarchical value {value}"
    );
    let mut rng = porl::model::rng(11);
    let returns: Vec<f64> = (0..3000)
        .map(|_| {
            let e = episode_from(&cm, &h, &hs.policy, start, &mut rng, 100_000);
            assert_eq!(e.end, End::Terminal, "an episode did not finish");
            e.ret
        })
        .collect();
    let n = returns.len() as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let se = (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    assert!(
        mean >= value - 4.0 * se,
        "mean return {mean} below value {value} (se {se})"
    );
    eprintln!("breakfast: hierarchical value {value}, executed mean {mean} ± {se}");
}

/// The hierarchy restricts the policies, so its value never passes the flat
/// optimum: on every bundled domain of at most 10^5 states and every valid
/// fixture. A subtask that may step into a goal worth less than another
/// (a hole beside the goal) once made the hierarchical value of the
/// `cell_set` fixture 10 where the flat optimum is 0.
#[test]
fn the_hierarchical_value_never_passes_the_flat_optimum() {
    let mut domains: Vec<(String, Compiled)> = Vec::new();
    for name in common::bundled() {
        let cm = load(&name, &[]);
        if cm.space.len() <= 100_000 {
            domains.push((name, cm));
        }
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    for path in files {
        let src = std::fs::read_to_string(&path).unwrap();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        domains.push((
            name.clone(),
            porl::compile(&name, &src, &[]).expect("valid fixture"),
        ));
    }
    for (name, cm) in &domains {
        let h = hierarchy(cm);
        let starts = cm.start_states(&ctx()).unwrap();
        let flat = solve_flat(cm, &tol(1e-10), &ctx()).expect("solves");
        let hs = solve_h(cm, &h, 1e-10);
        let (f, v) = (
            flat.mean_value(cm, &starts),
            hs.policy.mean_value(cm, &h, &starts),
        );
        assert!(
            v <= f + 1e-6 * f.abs().max(1.0) || (f.is_infinite() && v == f),
            "{name}: hierarchical value {v} passes the flat optimum {f}"
        );
    }
}
