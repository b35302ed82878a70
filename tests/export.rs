//! The PRISM and DRN exports (issue 14): snapshots of their text on small
//! domains, breakfast's PRISM export staying small, and `porl export`
//! writing both. `tests/storm.rs` checks what Storm makes of them.

use std::path::Path;

use assert_cmd::Command;
use porl::model::Compiled;
use porl::Context;

mod common;

const LIMIT: u64 = 20_000_000;

/// The run context of the tests: the state limit, the machine's memory.
fn ctx() -> Context<'static> {
    Context::default().with_max_states(LIMIT)
}

fn fixture(name: &str) -> Compiled {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/valid")
        .join(format!("{name}.dom"));
    let src = std::fs::read_to_string(&path).expect("fixture reads");
    porl::compile(&format!("{name}.dom"), &src, &[]).expect("compiles")
}

fn drn(cm: &Compiled) -> String {
    let mut out = Vec::new();
    porl::export::write_drn(cm, &mut out, &ctx()).expect("DRN export");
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
    let valid = cm.valid_states(&ctx()).expect("fits").len();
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
        porl::export::write_flat_json(&cm, &mut json, &ctx()).expect("JSON");
        let mut npz = Vec::new();
        porl::export::write_npz(&cm, &mut npz, &ctx()).expect("npz");
        for (format, written) in [
            (Format::Json, json.len()),
            (Format::Drn, drn(&cm).len()),
            (Format::Npz, npz.len()),
        ] {
            let said = estimate_size(&cm, format, &ctx()).expect("estimate") as f64;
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
    let h = decompose(&cm, Choice::Exact, &ctx()).expect("decomposes");
    let hs =
        solve_hierarchical(&cm, &h, &SolveOptions::default(), &Context::default()).expect("solves");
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

/// The JSON export of `cm`, parsed.
fn json(cm: &Compiled) -> serde_json::Value {
    let mut out = Vec::new();
    porl::export::write_flat_json(cm, &mut out, &ctx()).expect("JSON export");
    serde_json::from_slice(&out).expect("valid JSON")
}

/// The flat export's outcome contract (docs/language.md, "The flat
/// export"), checked on every (state, action) of `cm`: one outcome per
/// distinct `(next, reward, terminal)`, summing to 1; `next` is `null` only
/// for an outcome through a door; a terminal state's every action is
/// `{p: 1, next: itself, reward: 0, terminal: true}`. Returns how many
/// terminal outcomes enter a state, and how many leave through a door.
fn check_outcome_contract(name: &str, cm: &Compiled, json: &serde_json::Value) -> (usize, usize) {
    let states = cm.valid_states(&ctx()).expect("fits");
    let transitions = json["transitions"].as_array().expect("transitions");
    assert_eq!(transitions.len(), states.len() * cm.num_actions(), "{name}");
    let (mut entering, mut leaving) = (0, 0);
    for t in transitions {
        let k = t["state"].as_u64().expect("state") as usize;
        let a = t["action"].as_u64().expect("action") as usize;
        let s = states[k];
        let outcomes = t["outcomes"].as_array().expect("outcomes");
        let at = format!("{name}: {} {}", cm.show(s), cm.model.actions[a].name);
        if cm.is_terminal(s) {
            assert_eq!(
                outcomes,
                &vec![serde_json::json!({ "p": 1.0, "next": k, "reward": 0.0, "terminal": true })],
                "{at}: a terminal state is absorbing"
            );
            continue;
        }
        let total: f64 = outcomes.iter().map(|o| o["p"].as_f64().expect("p")).sum();
        assert!((total - 1.0).abs() < 1e-12, "{at}: sums to {total}");
        let mut door = false;
        cm.for_each_delta(s, &cm.space.values(s), a, |d| door |= d.left);
        for (i, o) in outcomes.iter().enumerate() {
            let key = |o: &serde_json::Value| {
                (
                    o["next"].clone(),
                    o["reward"].clone(),
                    o["terminal"].clone(),
                )
            };
            assert!(
                outcomes[i + 1..].iter().all(|other| key(other) != key(o)),
                "{at}: two outcomes share (next, reward, terminal): {outcomes:?}"
            );
            let terminal = o["terminal"].as_bool().expect("terminal");
            if o["next"].is_null() {
                assert!(terminal && door, "{at}: next null but no door: {o}");
                leaving += 1;
            } else if terminal {
                entering += 1;
            }
        }
    }
    (entering, leaving)
}

/// Issue 11: a terminal outcome that enters a state names it, as
/// Gymnasium's `P` does; two effects that end in two states stay two
/// outcomes, and two that end in the same one are one. Before, `next` was
/// `null` for every terminal outcome, so `smash` and `switch` listed the
/// same `(null, reward, true)` twice.
#[test]
fn terminal_outcomes_name_the_state_they_enter() {
    use serde_json::json as j;
    let cm = fixture("terminals");
    let flat = json(&cm);
    let states = flat["states"].as_array().expect("states");
    // Export index of (agent cell, lamp, count), value indices.
    let at = |cell: u64, lamp: u64, count: u64| -> u64 {
        states
            .iter()
            .position(|s| s == &j!([cell, lamp, count]))
            .expect("a valid state") as u64
    };
    let row = |s: u64, action: &str| -> serde_json::Value {
        let a = cm
            .model
            .actions
            .iter()
            .position(|x| x.name == action)
            .expect("an action");
        let t = &flat["transitions"][(s as usize) * cm.num_actions() + a];
        assert_eq!(
            (t["state"].as_u64(), t["action"].as_u64()),
            (Some(s), Some(a as u64))
        );
        t["outcomes"].clone()
    };
    let (off, on, broken) = (0, 1, 2);
    let s = at(0, off, 0);
    // Terminations that assign (two different states) and one that stays.
    assert_eq!(
        row(s, "smash"),
        j!([
            { "p": 0.25, "next": at(0, broken, 0), "reward": -1.0, "terminal": true },
            { "p": 0.25, "next": at(0, off, 2), "reward": 0.0, "terminal": true },
            { "p": 0.5, "next": s, "reward": -1.0, "terminal": true },
        ])
    );
    // The lamp already broken: breaking it stays, and merges with `terminate`.
    let b = at(1, broken, 1);
    assert_eq!(
        row(b, "smash"),
        j!([
            { "p": 0.75, "next": b, "reward": -1.0, "terminal": true },
            { "p": 0.25, "next": at(1, broken, 2), "reward": 0.0, "terminal": true },
        ])
    );
    // Two effects entering two goal states, with the goal's reward.
    assert_eq!(
        row(s, "switch"),
        j!([
            { "p": 0.5, "next": at(0, on, 0), "reward": 4.0, "terminal": true },
            { "p": 0.5, "next": at(0, on, 2), "reward": 4.0, "terminal": true },
        ])
    );
    // ... and into the same goal state: one outcome.
    let two = at(2, off, 2);
    assert_eq!(
        row(two, "switch"),
        j!([{ "p": 1.0, "next": at(2, on, 2), "reward": 4.0, "terminal": true }])
    );
    // Through the door: the only `null`.
    assert_eq!(
        row(two, "north"),
        j!([{ "p": 1.0, "next": null, "reward": 1.0, "terminal": true }])
    );
    // A goal state is absorbing on itself, as Gymnasium's `(1.0, s, 0, True)`.
    let goal = at(1, on, 1);
    for a in ["north", "east", "smash", "bump"] {
        assert_eq!(
            row(goal, a),
            j!([{ "p": 1.0, "next": goal, "reward": 0.0, "terminal": true }]),
            "{a}"
        );
    }
    let (entering, leaving) = check_outcome_contract("terminals", &cm, &flat);
    // North from (2, 0) in each of its 6 non-goal states.
    assert!(entering > 0 && leaving == 6, "{entering} {leaving}");
}

/// The same contract on every valid fixture, the small bundled domains and
/// 200 random domains (which have rules with several terminations, goals
/// and doors: issue 11 found repeated terminal outcomes in many of them).
#[test]
fn every_export_merges_outcomes_and_names_next_states() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid");
    let mut domains: Vec<(String, Compiled)> = std::fs::read_dir(dir)
        .expect("fixtures")
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "dom"))
        .map(|p| {
            let name = p.file_stem().expect("stem").to_string_lossy().into_owned();
            (name.clone(), fixture(&name))
        })
        .collect();
    for name in ["one_room", "rooms_2", "maze_e", "maze_f"] {
        domains.push((name.to_string(), common::load(name)));
    }
    for seed in 0..200 {
        let src = porl_testkit::random_domain(seed);
        let cm = porl::compile(&format!("random_{seed}.dom"), &src, &[])
            .unwrap_or_else(|e| panic!("seed {seed} compiles: {e:?}"));
        domains.push((format!("random {seed}"), cm));
    }
    let (mut entering, mut leaving) = (0, 0);
    for (name, cm) in &domains {
        let (e, l) = check_outcome_contract(name, cm, &json(cm));
        entering += e;
        leaving += l;
    }
    assert!(entering > 1000 && leaving > 100, "{entering} {leaving}");
}

/// Whether `v` holds to `schema`, for the keywords `docs/export.schema.json`
/// uses; the first violation, with its path.
fn schema_violation(
    schema: &serde_json::Value,
    v: &serde_json::Value,
    path: &str,
) -> Option<String> {
    use serde_json::Value;
    let fail = |what: &str| Some(format!("{path}: {what} ({v})"));
    if let Some(t) = schema.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => return fail("a schema type"),
        };
        let ok = types.iter().any(|t| match *t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "string" => v.is_string(),
            "integer" => v.is_u64() || v.is_i64(),
            "number" => v.is_number(),
            "boolean" => v.is_boolean(),
            "null" => v.is_null(),
            _ => false,
        });
        if !ok {
            return fail(&format!("not of type {t}"));
        }
    }
    if let Some(x) = v.as_f64() {
        let bound = |k: &str| schema.get(k).and_then(Value::as_f64);
        if bound("minimum").is_some_and(|m| x < m)
            || bound("exclusiveMinimum").is_some_and(|m| x <= m)
            || bound("maximum").is_some_and(|m| x > m)
        {
            return fail("out of bounds");
        }
    }
    if let Some(o) = v.as_object() {
        for r in schema["required"].as_array().into_iter().flatten() {
            if !o.contains_key(r.as_str().expect("a key")) {
                return fail(&format!("missing {r}"));
            }
        }
        for (k, x) in o {
            match schema["properties"].get(k) {
                Some(s) => {
                    if let Some(e) = schema_violation(s, x, &format!("{path}.{k}")) {
                        return Some(e);
                    }
                }
                None if schema["additionalProperties"] == false => {
                    return fail(&format!("{k} is not in the schema"))
                }
                None => {}
            }
        }
    }
    if let Some(a) = v.as_array() {
        if schema["minItems"]
            .as_u64()
            .is_some_and(|m| (a.len() as u64) < m)
        {
            return fail("too few items");
        }
        let prefix = schema["prefixItems"]
            .as_array()
            .map_or(&[][..], Vec::as_slice);
        for (i, x) in a.iter().enumerate() {
            let s = match prefix.get(i) {
                Some(s) => s,
                None if schema["items"] == false => return fail("too many items"),
                None => match schema.get("items") {
                    Some(s) => s,
                    None => continue,
                },
            };
            if let Some(e) = schema_violation(s, x, &format!("{path}[{i}]")) {
                return Some(e);
            }
        }
    }
    None
}

/// The exports hold to the schema in `docs/export.schema.json`, which
/// names every field they write and no other.
#[test]
fn json_export_holds_to_its_schema() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/export.schema.json");
    let schema: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("the schema")).expect("JSON");
    for cm in [
        fixture("terminals"),
        fixture("rules"),
        fixture("kitchen"),
        common::load("one_room"),
    ] {
        if let Some(e) = schema_violation(&schema, &json(&cm), "") {
            panic!("{}: {e}", cm.model.name);
        }
    }
    // It catches what it should: a missing field, a field it does not
    // know, a wrong type.
    let mut bad = json(&fixture("terminals"));
    bad["transitions"][0]["outcomes"][0]["next"] = serde_json::json!("7");
    assert!(schema_violation(&schema, &bad, "").is_some());
    bad["transitions"][0]["outcomes"][0]["next"] = serde_json::json!(7);
    bad["extra"] = serde_json::json!(1);
    assert!(schema_violation(&schema, &bad, "").is_some());
    bad.as_object_mut().expect("an object").remove("extra");
    assert!(schema_violation(&schema, &bad, "").is_none());
    bad.as_object_mut().expect("an object").remove("start");
    assert!(schema_violation(&schema, &bad, "").is_some());
}
