//! The partial-order decomposition of every bundled domain: text and DOT
//! snapshots, DOT that Graphviz renders, exact and sampled discovery giving
//! the same hierarchy, and the figures of the decomposition spec's worked
//! examples asserted one by one.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use porl::baseline::hexq::{hexq, Hexq};
use porl::decompose::{
    decompose, default_explore_steps, ChangedSet, Choice, Hierarchy, SampleOptions,
};
use porl::model::Compiled;
use porl::render::{render_dot, render_json, render_mta, render_text};
use porl::Context;

fn exact(cm: &Compiled) -> Hierarchy {
    decompose(cm, Choice::Exact, &Context::default()).expect("exact decomposition")
}

/// HEXQ's accounting beside the hierarchy `h` of `cm`.
fn baseline(cm: &Compiled, h: &Hierarchy) -> Hexq {
    hexq(cm, &h.projections, &Context::default()).expect("HEXQ fits")
}

/// Bundled domains small enough for every test here to be quick.
fn quick_domains() -> Vec<String> {
    common::bundled()
        .into_iter()
        .filter(|n| n != "breakfast")
        .collect()
}

#[test]
fn text_and_dot_snapshots_of_every_bundled_domain() {
    common::with_snapshots(|| {
        for name in common::bundled() {
            let cm = common::load(&name);
            let h = exact(&cm);
            let hq = baseline(&cm, &h);
            insta::assert_snapshot!(
                format!("compile_text@{name}"),
                render_text(&cm, &h, Some(&hq))
            );
            insta::assert_snapshot!(format!("compile_dot@{name}"), render_dot(&cm, &h));
        }
    });
}

/// Graphviz must draw the DOT of every bundled domain.
#[test]
fn dot_renders_with_graphviz() {
    for name in common::bundled() {
        let cm = common::load(&name);
        let dot = render_dot(&cm, &exact(&cm));
        // Graphviz lays out a large graph for minutes (Taxi's 230 KB take
        // 84 s): those are parsed by `nop`, which reads the same language
        // without the layout, and the others are drawn.
        let large = dot.len() > LARGE_DOT;
        let mut child = Command::new(if large { "nop" } else { "dot" })
            .args(if large { &[][..] } else { &["-Tsvg"][..] })
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("Graphviz `dot` must be installed (apt-get install graphviz)");
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(dot.as_bytes())
            .expect("write DOT");
        let out = child.wait_with_output().expect("dot runs");
        assert!(
            out.status.success(),
            "{name}: dot failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(large || text.contains("<svg"), "{name}: no SVG");
        assert!(text.contains("⊕"), "{name}: no multi-tasking action node");
    }
}

/// The size of DOT text above which the test parses instead of drawing.
const LARGE_DOT: usize = 100_000;

/// The JSON is stable, parses, and carries the stats contract.
#[test]
fn json_has_the_stats_contract() {
    for name in quick_domains() {
        let cm = common::load(&name);
        let h = exact(&cm);
        let hq = baseline(&cm, &h);
        let json: serde_json::Value =
            serde_json::from_str(&render_json(&cm, &h, Some(&hq))).expect("valid JSON");
        let stats = &json["stats"];
        for key in [
            "flat_entries",
            "abstract_states",
            "root_entries",
            "mtas_per_state",
            "subtask_entries",
            "total_entries",
            "root_percent",
            "total_percent",
        ] {
            assert!(
                stats.get(key).is_some_and(|v| !v.is_null()),
                "{name}: stats.{key}"
            );
        }
        assert_eq!(stats["total_entries"], h.stats.total_entries);
        assert_eq!(json["hexq"]["total_entries"], hq.total_entries, "{name}");
        // Without the baseline, the hierarchy says so, and nothing else moves.
        let plain: serde_json::Value =
            serde_json::from_str(&render_json(&cm, &h, None)).expect("valid JSON");
        assert!(plain["hexq"].is_null(), "{name}");
        assert_eq!(plain["stats"], json["stats"], "{name}");
        assert_eq!(
            render_json(&cm, &h, None),
            render_json(&cm, &exact(&cm), None),
            "{name}: stable"
        );
    }
}

/// Sampled discovery at the default budget finds exactly the exact
/// hierarchy. Breakfast has its own test below: it needs a far larger
/// budget.
#[test]
fn sampled_discovery_matches_exact_on_bundled_domains() {
    for name in quick_domains() {
        let cm = common::load(&name);
        let e = exact(&cm);
        let opts = SampleOptions::new(default_explore_steps(&cm), 0);
        let s = decompose(&cm, Choice::Sample(opts), &Context::default()).expect("sampled");
        assert!(
            e.same_structure(&s),
            "{name}: sampled discovery differs from exact\n--- exact\n{}\n--- sampled\n{}",
            render_text(&cm, &e, None),
            render_text(&cm, &s, None)
        );
    }
}

/// Too small a budget misses structure: the comparison above can fail.
#[test]
fn a_tiny_exploration_budget_misses_structure() {
    let cm = common::load("one_room");
    let s = decompose(
        &cm,
        Choice::Sample(SampleOptions::new(200, 0)),
        &Context::default(),
    )
    .expect("sampled");
    assert!(!exact(&cm).same_structure(&s));
}

#[test]
fn one_room_matches_the_worked_example() {
    let cm = common::load("one_room");
    let h = exact(&cm);
    for p in &h.projections {
        assert_eq!(p.regions.len(), 1);
        assert_eq!(p.regions[0].values, (0..10).collect::<Vec<u32>>());
        assert_eq!(
            p.exits.len(),
            21,
            "21 exits per variable (the paper prints 21 and 20)"
        );
        let all: Vec<_> = p
            .exits
            .iter()
            .filter(|e| e.changed == ChangedSet::ALL)
            .collect();
        assert_eq!(all.len(), 1);
    }
    assert_eq!(h.abstract_states.len(), 1);
    let mtas = &h.abstract_states[0].actions;
    assert_eq!(mtas.len(), 1);
    assert_eq!(render_mta(&cm, &mtas[0]), "(x=2, y=9, north)");
    let s = &h.stats;
    assert_eq!(
        (
            s.flat_entries,
            s.root_entries,
            s.subtask_entries,
            s.total_entries
        ),
        (400, 1, 80, 81)
    );
    assert!((s.total_percent - 20.25).abs() < 1e-12);
    assert!((s.root_percent - 0.25).abs() < 1e-12);
    assert_eq!(baseline(&cm, &h).total_entries, 610);
}

#[test]
fn breakfast_has_two_abstract_states_and_eats_first() {
    let cm = common::load("breakfast");
    let h = exact(&cm);
    assert_eq!(h.stats.flat_entries, 13_130_000);
    assert_eq!(h.abstract_states.len(), 2);
    let before = &h.abstract_states[0].actions;
    assert_eq!(before.len(), 1);
    assert_eq!(
        render_mta(&cm, &before[0]),
        "(bowl=table, milk=table, cereal=table, eat)"
    );
    assert_eq!(before[0].changed, vec![ChangedSet::single(2)]);
    // After eating: one goal action per (neighbour cell, action) of the bowl
    // and of the milk (spec §11), all changing ALL.
    let after = &h.abstract_states[1].actions;
    assert_eq!(after.len(), 16);
    assert!(after.iter().all(|m| m.changed == vec![ChangedSet::ALL]));
    assert_eq!(
        h.projections[2].regions.len(),
        2,
        "cereal: kitchen and stomach"
    );
    assert_eq!(h.stats.total_entries, 11_730);
}

/// Breakfast's sampled discovery at its default budget. Slow: run with
/// `cargo test --release -- --ignored breakfast_sampled`.
#[test]
#[ignore = "1.3e9 exploration steps, about 6 minutes on 2 cores; see docs/benchmarks.md"]
fn breakfast_sampled_matches_exact() {
    let cm = common::load("breakfast");
    let opts = SampleOptions::new(default_explore_steps(&cm), 0);
    let s = decompose(&cm, Choice::Sample(opts), &Context::default()).expect("sampled");
    assert!(exact(&cm).same_structure(&s));
}

/// Every valid fixture through the pipeline, snapshotted: its hierarchy as
/// text (which starts with the domain's sizes), and the same hierarchy
/// from a second decomposition.
#[test]
fn valid_fixtures_decompose_as_snapshotted() {
    common::with_snapshots(|| {
        insta::glob!("fixtures/valid/*.dom", |path| {
            let src = std::fs::read_to_string(path).expect("fixture is readable");
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let cm = porl::compile(&name, &src, &[])
                .unwrap_or_else(|e| panic!("{name} compiles: {e:?}"));
            let h = exact(&cm);
            let text = render_text(&cm, &h, None);
            assert_eq!(text, render_text(&cm, &exact(&cm), None), "{name}: stable");
            assert!(h.stats.total_entries > 0, "{name}: an empty hierarchy");
            insta::assert_snapshot!(text);
        });
    });
}

/// Goal states act on nothing (spec §1, §5, §6): every abstract state holds
/// a valid state that is not a goal state, and no multi-tasking action's
/// joint state is invalid or a goal, on every bundled domain and valid
/// fixture.
#[test]
fn goal_states_make_no_abstract_state_and_no_action() {
    let mut domains: Vec<Compiled> = quick_domains().iter().map(|n| common::load(n)).collect();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid");
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let src = std::fs::read_to_string(&p).unwrap();
        domains.push(porl::compile("fixture.dom", &src, &[]).expect("valid fixture"));
    }
    let mut joint_goals_seen = 0;
    for cm in &domains {
        let h = exact(cm);
        let valid = cm.valid_states(&Context::default()).unwrap();
        for (k, a) in h.abstract_states.iter().enumerate() {
            let acts = valid
                .iter()
                .any(|&s| !cm.is_terminal(s) && h.abstract_of(cm, s) == Some(k));
            assert!(acts, "{}: A{k} holds only goal states", cm.model.name);
            for m in &a.actions {
                let joint = cm.space.encode(&m.targets);
                assert!(
                    cm.is_valid(joint) && !cm.is_terminal(joint),
                    "{}",
                    cm.model.name
                );
            }
        }
        // Goal states exist among these domains: the rule is exercised.
        joint_goals_seen += valid.iter().filter(|&&s| cm.is_terminal(s)).count();
    }
    assert!(joint_goals_seen > 0);
}
