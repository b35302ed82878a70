//! The front end on fixtures: every invalid file fails with rendered
//! diagnostics (snapshotted in `snapshots/`), every file in
//! `fixtures/warning/` loads with rendered warnings (snapshotted too), every
//! valid file and every bundled domain lowers without warnings.
//!
//! A fixture may pass `--set` overrides in a comment line
//! `# --set NAME=VALUE`.

use std::path::Path;

use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme};
use porl::compile;
use porl::diagnostics::Report;
use porl::model::{ActionKind, Dir, Model, Placement, Space, Step, VariableKind};

/// Runs `f` with snapshots stored in the top-level `snapshots/` folder.
fn with_snapshot_settings(f: impl FnOnce()) {
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path(concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots"));
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(f);
}

/// The overrides a fixture asks for in `# --set NAME=VALUE` lines.
fn overrides(src: &str) -> Vec<(String, f64)> {
    src.lines()
        .filter_map(|l| l.trim().strip_prefix("# --set "))
        .filter_map(|kv| {
            let (k, v) = kv.split_once('=')?;
            Some((k.trim().to_string(), v.trim().parse().ok()?))
        })
        .collect()
}

fn render(report: &Report) -> String {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .render_report(&mut out, report)
        .expect("rendering into a String cannot fail");
    out
}

/// Every label of every error lies inside the source.
fn assert_spans_inside(report: &Report, src: &str, path: &Path) {
    for error in report.errors() {
        for label in error.labels().into_iter().flatten() {
            let end = label.offset() + label.len();
            assert!(
                end <= src.len(),
                "{}: label {:?} ends at {end}, past the end of the source ({})",
                path.display(),
                label,
                src.len()
            );
            assert!(
                src.is_char_boundary(label.offset()) && src.is_char_boundary(end),
                "{}: label {label:?} splits a character",
                path.display()
            );
        }
    }
}

#[test]
fn invalid_fixtures_report_errors() {
    with_snapshot_settings(|| {
        insta::glob!("fixtures/invalid/*.dom", |path| {
            let src = std::fs::read_to_string(path).expect("fixture is readable");
            let name = path
                .file_name()
                .map_or("fixture".into(), |n| n.to_string_lossy());
            let result = std::panic::catch_unwind(|| compile(&name, &src, &overrides(&src)));
            let Ok(result) = result else {
                panic!("{}: the front end panicked", path.display());
            };
            let Err(report) = result else {
                panic!(
                    "{}: an invalid fixture compiled without errors",
                    path.display()
                );
            };
            assert!(!report.errors().is_empty(), "{}: no errors", path.display());
            assert_spans_inside(&report, &src, path);
            insta::assert_snapshot!(render(&report));
        });
    });
}

#[test]
fn warning_fixtures_load_with_warnings() {
    with_snapshot_settings(|| {
        insta::glob!("fixtures/warning/*.dom", |path| {
            let src = std::fs::read_to_string(path).expect("fixture is readable");
            let name = path
                .file_name()
                .map_or("fixture".into(), |n| n.to_string_lossy());
            let cm = match compile(&name, &src, &overrides(&src)) {
                Ok(cm) => cm,
                Err(report) => panic!("{}: does not load:\n{}", path.display(), render(&report)),
            };
            let Some(report) = cm.warnings else {
                panic!("{}: no warnings", path.display());
            };
            assert!(report.is_warning(), "{}: not only warnings", path.display());
            assert_spans_inside(&report, &src, path);
            insta::assert_snapshot!(render(&report));
        });
    });
}

#[test]
fn valid_fixtures_lower() {
    insta::glob!("fixtures/valid/*.dom", |path| {
        let src = std::fs::read_to_string(path).expect("fixture is readable");
        match compile("valid.dom", &src, &overrides(&src)) {
            Err(report) => panic!("{}:\n{}", path.display(), render(&report)),
            Ok(cm) => assert!(cm.warnings.is_none(), "{}: warnings", path.display()),
        }
    });
}

/// A clause that reads an encoded object whole (`b := a`) and one of its
/// variables alone (`d := x`) lowers: the cases where the two disagree are
/// no state, so the guard on the variable covers the copy. Found by the
/// random generator, which got `porl::value_out_of_domain` on `d := x`.
#[test]
fn an_object_read_whole_and_by_its_variable_lowers() {
    let src = "domain r\ngrid g 2 x 1\nvar x : 0..1\nobject a on g : x = col\nvar b : g\n\
               var d : 0..0\naction t when x = 0 -> b := a, d := x\n";
    let cm = compile("r.dom", src, &[]).unwrap_or_else(|e| panic!("{e:?}"));
    let mut out = Vec::new();
    // (x, b, d): the agent on (0, 0), b on (1, 0); b follows it.
    cm.outcomes_into(cm.space.encode(&[0, 1, 0]), 0, &mut out);
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].next, Some(cm.space.encode(&[0, 0, 0])));
    // Where x = 1 no clause applies.
    let s = cm.space.encode(&[1, 0, 0]);
    cm.outcomes_into(s, 0, &mut out);
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].next, Some(s));
}

fn compile_domain(name: &str) -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("domains")
        .join(name);
    let src = std::fs::read_to_string(&path).expect("domain is readable");
    match compile(name, &src, &[]) {
        Ok(cm) => cm.model,
        Err(report) => panic!("{name}:\n{}", render(&report)),
    }
}

#[test]
fn one_room_lowers_as_in_the_paper() {
    let m = compile_domain("one_room.dom");
    assert_eq!(m.name, "one_room");
    assert_eq!(Space::new(&m).len(), 100);
    let names: Vec<&str> = m.actions.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["north", "south", "east", "west"]);
    assert_eq!(m.actions.len() * 100, 400);
    for a in &m.actions {
        assert!(matches!(a.kind, ActionKind::Move { slip, .. } if (slip.stay - 0.2).abs() < 1e-12));
    }
    assert_eq!(m.step_reward, -1.0);
    let grid = &m.grids[0];
    // The door is north of (2, 9); the rest of the border is wall.
    let cell = |x: u32, y: u32| (y * grid.width + x) as usize;
    assert_eq!(grid.steps[cell(2, 9)][Dir::North.index()], Step::Door);
    assert_eq!(grid.steps[cell(3, 9)][Dir::North.index()], Step::Blocked);
    assert_eq!(grid.steps[cell(0, 0)][Dir::West.index()], Step::Blocked);
    assert_eq!(
        grid.steps[cell(4, 4)][Dir::North.index()],
        Step::Cell(cell(4, 5) as u32)
    );
    let doors = grid
        .steps
        .iter()
        .flatten()
        .filter(|s| **s == Step::Door)
        .count();
    assert_eq!(doors, 1);
    let Placement::Encoded { vars, codes } = &m.objects[0].placement else {
        panic!("agent is encoded");
    };
    assert_eq!(vars, &[0, 1]);
    assert_eq!(codes[cell(3, 7)], vec![3, 7]);
}

#[test]
fn breakfast_lowers_as_in_the_paper() {
    let m = compile_domain("breakfast.dom");
    let space = Space::new(&m);
    assert_eq!(space.len(), 100 * 100 * 101);
    assert_eq!(space.len() * m.actions.len() as u128, 13_130_000);
    let names: Vec<&str> = m.actions.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "bowl_up",
            "bowl_down",
            "bowl_left",
            "bowl_right",
            "milk_up",
            "milk_down",
            "milk_left",
            "milk_right",
            "cereal_up",
            "cereal_down",
            "cereal_left",
            "cereal_right",
            "eat"
        ]
    );
    assert_eq!(m.vars[2].kind, VariableKind::Cell { grid: 0, extras: 1 });
    assert_eq!(m.vars[2].labels[100], "stomach");
    assert_eq!(m.vars[0].labels[9 * 10], "cupboard");
    assert_eq!(m.vars[0].labels[1], "(1,0)");
    assert_eq!(m.goals.len(), 1);
    assert_eq!(m.goals[0].reward, 1000.0);
    assert_eq!(m.objects.len(), 3);
}

#[test]
fn overrides_replace_consts() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("domains/one_room.dom");
    let src = std::fs::read_to_string(path).expect("domain is readable");
    let m = compile("one_room.dom", &src, &[("slip".into(), 0.3)])
        .expect("compiles")
        .model;
    assert!(
        matches!(m.actions[0].kind, ActionKind::Move { slip, .. } if (slip.stay - 0.3).abs() < 1e-12)
    );
}

#[test]
fn doc_map_walls_and_doors() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/valid/doc_map.dom");
    let src = std::fs::read_to_string(path).expect("fixture is readable");
    let m = compile("doc_map.dom", &src, &[]).expect("compiles").model;
    let g = &m.grids[0];
    let at = |x: u32, y: u32, d: Dir| g.steps[(y * g.width + x) as usize][d.index()];
    assert_eq!(at(2, 2, Dir::North), Step::Door);
    assert_eq!(at(3, 0, Dir::East), Step::Door);
    assert_eq!(at(1, 1, Dir::South), Step::Cell(1));
    assert_eq!(at(0, 1, Dir::South), Step::Blocked);
    assert_eq!(at(1, 1, Dir::East), Step::Blocked);
    assert_eq!(at(1, 0, Dir::East), Step::Cell(2));
    assert_eq!(g.landmarks[7].as_deref(), Some("treasure"));
    assert_eq!(m.vars[2].labels[7], "treasure");
    assert_eq!(m.exit_reward, 5.0);
}

/// Every prefix of every fixture and domain goes through the front end
/// without a panic, and its labels stay inside the source.
#[test]
fn truncated_sources_never_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["tests/fixtures/valid", "tests/fixtures/invalid", "domains"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for entry in entries.flatten() {
            if entry.path().extension().is_some_and(|e| e == "dom") {
                files.push((dir == "domains", entry.path()));
            }
        }
    }
    for (is_domain, path) in files {
        let src = std::fs::read_to_string(&path).expect("readable");
        for end in (0..=src.len()).filter(|&i| src.is_char_boundary(i)) {
            let prefix = &src[..end];
            // Whole domains can have large state spaces: parse them only.
            let result = if is_domain {
                porl::parse(prefix)
                    .map(|_| ())
                    .map_err(|e| Report::new("p.dom", prefix, e))
            } else {
                compile("p.dom", prefix, &[]).map(|_| ())
            };
            if let Err(report) = result {
                assert!(!report.errors().is_empty());
                assert_spans_inside(&report, prefix, &path);
            }
        }
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let src = format!(
        "domain d\nconst c = {}1{}\n",
        "(".repeat(5000),
        ")".repeat(5000)
    );
    let report = compile("deep.dom", &src, &[]).expect_err("too deep");
    assert_eq!(report.errors().len(), 1);
    let ok = format!(
        "domain d\nconst c = {}1{}\nvar x : 0..c\naction a -> x := 0\n",
        "(".repeat(50),
        ")".repeat(50)
    );
    assert!(compile("ok.dom", &ok, &[]).is_ok());
}
