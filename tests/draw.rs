//! `porl draw` (issue 14): every picture of a bundled domain is SVG that
//! usvg reads, its structure (what each group holds) is snapshotted, the
//! figures in `docs/figures/` are what porl draws now, and the command
//! writes its file whole or refuses with a coded diagnostic.

use std::collections::BTreeMap;
use std::path::Path;

use assert_cmd::Command;
use porl::decompose::{decompose, Choice, Hierarchy};
use porl::model::Compiled;
use porl::render::{context_state, draw_svg, PolicyOverlay};
use porl::solve::{solve_hierarchical, HierarchicalPolicy, SolveOptions};
use porl::Context;

mod common;

const LIMIT: u64 = 20_000_000;

/// The run context of the tests: the state limit, the machine's memory.
fn ctx() -> Context<'static> {
    Context::default().with_max_states(LIMIT)
}

fn porl() -> Command {
    let mut cmd = Command::cargo_bin("porl").expect("the porl binary is built");
    cmd.env("NO_COLOR", "1").env_remove("RUST_BACKTRACE");
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd
}

fn hierarchy(cm: &Compiled) -> Hierarchy {
    decompose(cm, Choice::Auto, &ctx()).expect("decomposes")
}

fn policy(cm: &Compiled, h: &Hierarchy) -> HierarchicalPolicy {
    solve_hierarchical(cm, h, &SolveOptions::default(), &Context::default())
        .expect("solves")
        .policy
}

/// `svg` read by usvg.
fn parse(svg: &str) -> Result<usvg::Tree, usvg::Error> {
    usvg::Tree::from_str(svg, &usvg::Options::default(), &usvg::Resolvers::default())
}

/// The picture, checked to be SVG that usvg reads.
fn draw(cm: &Compiled, h: &Hierarchy, overlay: Option<&PolicyOverlay<'_>>) -> String {
    let svg = draw_svg(cm, h, overlay).expect("draws");
    parse(&svg).unwrap_or_else(|e| panic!("{}: not SVG usvg reads: {e}", cm.model.name));
    svg
}

/// The document's outline: its size, then per group with an id, how many
/// elements of each kind it holds (groups without an id counted as `g`,
/// their insides left out), and the texts of the titles and legends.
fn outline(svg: &str) -> String {
    let doc = roxmltree::Document::parse(svg).expect("well-formed XML");
    let root = doc.root_element();
    let mut out = format!(
        "svg {} x {}\n",
        root.attribute("width").unwrap_or("?"),
        root.attribute("height").unwrap_or("?")
    );
    for g in root
        .descendants()
        .filter(|n| n.has_tag_name("g") && n.attribute("id").is_some())
    {
        let id = g.attribute("id").expect("an id");
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for c in g.children().filter(|c| c.is_element()) {
            if c.has_tag_name("g") && c.attribute("id").is_some() {
                continue;
            }
            *counts.entry(c.tag_name().name()).or_default() += 1;
        }
        let parts: Vec<String> = counts.iter().map(|(k, n)| format!("{k} {n}")).collect();
        let parts = if parts.is_empty() {
            "-".to_string()
        } else {
            parts.join(", ")
        };
        out.push_str(&format!("{id}: {parts}\n"));
        if id.ends_with("-title") || id.ends_with("-legend") {
            for t in g.children().filter(|c| c.has_tag_name("text")) {
                out.push_str(&format!("  | {}\n", t.text().unwrap_or("").trim()));
            }
        }
    }
    out
}

/// Every bundled domain's picture is SVG, and its structure is as
/// snapshotted.
#[test]
fn every_bundled_picture_is_svg_with_a_stable_structure() {
    common::with_snapshots(|| {
        for name in common::bundled_all() {
            let cm = common::load(&name);
            let h = hierarchy(&cm);
            let svg = draw(&cm, &h, None);
            insta::assert_snapshot!(format!("draw@{name}"), outline(&svg));
        }
    });
}

/// With a policy: one arrow per cell where the policy moves the object,
/// a glyph for another action, and the context named in the subtitle.
#[test]
fn policies_draw_as_arrows_per_cell() {
    common::with_snapshots(|| {
        for (name, context) in [
            ("maze_a", vec![]),
            ("maze_e", vec![]),
            ("breakfast", vec![("bowl", "table"), ("milk", "table")]),
        ] {
            let cm = common::load(name);
            let h = hierarchy(&cm);
            let p = policy(&cm, &h);
            let pairs: Vec<(String, String)> = context
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect();
            let context = context_state(&cm, &pairs, &ctx()).expect("a context");
            let overlay = PolicyOverlay {
                policy: &p,
                context,
            };
            let svg = draw(&cm, &h, Some(&overlay));
            let text = outline(&svg);
            insta::assert_snapshot!(format!("draw_policy@{name}"), text);
        }
    });
    // Maze (a): the agent moves from every one of its 100 cells.
    let cm = common::load("maze_a");
    let h = hierarchy(&cm);
    let p = policy(&cm, &h);
    let context = context_state(&cm, &[], &ctx()).expect("a context");
    let svg = draw(
        &cm,
        &h,
        Some(&PolicyOverlay {
            policy: &p,
            context,
        }),
    );
    let doc = roxmltree::Document::parse(&svg).expect("XML");
    let group = doc
        .descendants()
        .find(|n| n.attribute("id") == Some("p0-policy"))
        .expect("a policy group");
    let arrows = group.children().filter(|c| c.has_tag_name("path")).count();
    assert_eq!(arrows, 100);
}

/// The context: the start state by default, named values laid over it,
/// and unknown names refused with `porl::context` and what there is.
#[test]
fn contexts_are_named_values_and_bad_ones_are_refused() {
    let cm = common::load("breakfast");
    let start = cm.pinned_start().expect("breakfast starts in one state");
    assert_eq!(context_state(&cm, &[], &ctx()).expect("default"), start);
    let pair = |a: &str, b: &str| vec![(a.to_string(), b.to_string())];
    let s = context_state(&cm, &pair("milk", "table"), &ctx()).expect("milk on the table");
    assert_eq!(cm.show(s), "(bowl=cupboard, milk=table, cereal=pantry)");
    for (pairs, says) in [
        (pair("spoon", "table"), "`spoon` is not a variable"),
        (
            pair("milk", "stomach"),
            "`stomach` is not a value of `milk`",
        ),
        (
            vec![
                ("milk".to_string(), "table".to_string()),
                ("milk".to_string(), "sink".to_string()),
            ],
            "two values",
        ),
    ] {
        let err = context_state(&cm, &pairs, &ctx()).unwrap_err();
        let code = miette::Diagnostic::code(&err).map(|c| c.to_string());
        assert_eq!(code.as_deref(), Some("porl::context"), "{err}");
        assert!(err.to_string().contains(says), "{err}");
        assert!(miette::Diagnostic::help(&err).is_some());
    }
    // Maze (f)'s `a = 0` (column 0) and `b = 11` (a top-right row) name
    // no cell together.
    let cm = common::load("maze_f");
    let mut pairs = pair("a", "0");
    pairs.extend(pair("b", "11"));
    let err = context_state(&cm, &pairs, &ctx()).unwrap_err();
    assert!(err.to_string().contains("on no cell"), "{err}");
}

/// A domain without a grid has nothing to draw.
#[test]
fn a_domain_without_a_grid_is_refused() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid/rules.dom");
    let src = std::fs::read_to_string(&path).expect("fixture");
    let cm = porl::compile("rules.dom", &src, &[]).expect("compiles");
    let h = hierarchy(&cm);
    let err = draw_svg(&cm, &h, None).unwrap_err();
    let code = miette::Diagnostic::code(&err).map(|c| c.to_string());
    assert_eq!(code.as_deref(), Some("porl::no_grid"), "{err}");
}

/// The figures of `docs/` are what porl draws now: the mazes of the
/// paper's Figure 3 with their policies, and breakfast's kitchen with
/// each object's way to the table. Regenerate them with the commands of
/// `docs/figures/README.md`.
#[test]
fn docs_figures_are_current() {
    let figures = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/figures");
    let mut stale = Vec::new();
    for (name, context) in [
        ("maze_a", vec![]),
        ("maze_b", vec![]),
        ("maze_c", vec![]),
        ("maze_d", vec![]),
        ("maze_e", vec![]),
        ("maze_f", vec![]),
        ("breakfast", vec![("bowl", "table"), ("milk", "table")]),
    ] {
        let cm = common::load(name);
        let h = hierarchy(&cm);
        let p = policy(&cm, &h);
        let pairs: Vec<(String, String)> = context
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        let context = context_state(&cm, &pairs, &ctx()).expect("a context");
        let svg = draw(
            &cm,
            &h,
            Some(&PolicyOverlay {
                policy: &p,
                context,
            }),
        );
        let path = figures.join(format!("{name}.svg"));
        if std::fs::read_to_string(&path).ok().as_deref() != Some(svg.as_str()) {
            stale.push(path.display().to_string());
        }
    }
    assert!(
        stale.is_empty(),
        "stale figures (see docs/figures/README.md): {stale:?}"
    );
}

/// `porl draw -o` writes the picture whole and prints nothing; a
/// directory target, a bad context, a context without a policy and a
/// policy for another domain are refused with their codes, and nothing is
/// written.
#[test]
fn cli_draw_writes_its_file_or_refuses() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("maze_a.svg");
    porl()
        .args(["draw", "domains/maze_a.dom", "-o"])
        .arg(&out)
        .assert()
        .success()
        .stdout("");
    let svg = std::fs::read_to_string(&out).expect("written");
    parse(&svg).expect("SVG");

    // A directory is refused before any work.
    porl()
        .args(["draw", "domains/maze_a.dom", "-o"])
        .arg(dir.path())
        .assert()
        .failure()
        .code(1)
        .stderr(predicates::str::contains("porl::output_is_directory"));

    // A policy, then a bad context for it.
    let policy = dir.path().join("maze_a.json");
    porl()
        .args(["solve", "domains/maze_a.dom", "--no-flat", "--policy"])
        .arg(&policy)
        .assert()
        .success();
    let bad = dir.path().join("bad.svg");
    for (context, code) in [
        ("z=3", "porl::context"),
        ("x=12", "porl::context"),
        ("x", "porl::usage"),
    ] {
        porl()
            .args(["draw", "domains/maze_a.dom", "--policy"])
            .arg(&policy)
            .args(["--context", context, "-o"])
            .arg(&bad)
            .assert()
            .failure()
            .code(1)
            .stderr(predicates::str::contains(code));
    }
    // A context means nothing without a policy.
    porl()
        .args(["draw", "domains/maze_a.dom", "--context", "x=1", "-o"])
        .arg(&bad)
        .assert()
        .failure()
        .code(1)
        .stderr(predicates::str::contains("porl::usage"));
    // maze (a)'s policy does not fit one_room; a missing file cannot be read.
    porl()
        .args(["draw", "domains/one_room.dom", "--policy"])
        .arg(&policy)
        .args(["-o"])
        .arg(&bad)
        .assert()
        .failure()
        .code(1)
        .stderr(predicates::str::contains("porl::policy_mismatch"));
    porl()
        .args(["draw", "domains/maze_a.dom", "--policy"])
        .arg(dir.path().join("none.json"))
        .args(["-o"])
        .arg(&bad)
        .assert()
        .failure()
        .code(1)
        .stderr(predicates::str::contains("porl::unreadable"));
    assert!(!bad.exists());

    // With the policy, to standard output.
    let assert = porl()
        .args(["draw", "domains/maze_a.dom", "--policy"])
        .arg(&policy)
        .assert()
        .success();
    let text = String::from_utf8(assert.get_output().stdout.clone()).expect("UTF-8");
    assert!(text.contains("Arrows: the policy"), "{text}");
}
