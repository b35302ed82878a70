//! `porl fmt` as a library: formatting keeps the model, every comment and
//! itself. Every bundled domain, every fixture (those of compact maps,
//! `unless blocked`, `blocked` and `into GRID` among them), a careless
//! layout of those constructs, and 200 random domains are
//! formatted, compiled again and compared with the original (the lowered
//! model without its spans, and the flat JSON export where it is small);
//! formatting the result again changes nothing. A property test scatters
//! comments, blank lines and line breaks through domains and checks the same.

mod common;

use std::path::{Path, PathBuf};

use miette::Diagnostic;
use porl::format::format;
use porl::model::Compiled;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

/// The `.dom` files of `dir` (relative to the crate), sorted.
fn dom_files(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "dom"))
        .collect();
    files.sort();
    files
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

/// `text` without the `SourceSpan { … }` of its `Debug` form.
fn without_spans(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(k) = rest.find("SourceSpan {") {
        out.push_str(&rest[..k]);
        out.push('_');
        rest = &rest[k..];
        rest = &rest[rest.find('}').map_or(rest.len(), |e| e + 1)..];
    }
    out.push_str(rest);
    out
}

/// What a compiled domain is, apart from where it was written: the lowered
/// model (variables, labels, grids, objects, actions with their clauses,
/// rewards, goals, start) and the codes of its warnings; with the flat JSON
/// export when the domain has at most 50,000 valid states.
fn dump(cm: &Compiled) -> (String, Vec<String>, Option<String>) {
    let warnings = cm.warnings.as_ref().map_or(Vec::new(), |w| {
        w.errors()
            .iter()
            .map(|e| format!("{:?} {e}", e.code().map(|c| c.to_string())))
            .collect()
    });
    let json = (porl::decompose::valid_count(cm) <= 50_000).then(|| {
        let mut out = Vec::new();
        porl::export::write_flat_json(
            cm,
            &mut out,
            &porl::Context::default().with_max_states(1 << 20),
        )
        .expect("the export");
        String::from_utf8(out).expect("UTF-8")
    });
    (without_spans(&format!("{:?}", cm.model)), warnings, json)
}

/// The codes and messages of a failed compile.
fn problems(r: &porl::Report) -> Vec<String> {
    r.errors()
        .iter()
        .map(|e| format!("{:?} {e}", e.code().map(|c| c.to_string())))
        .collect()
}

/// Formats `src`, checks that formatting again changes nothing, and returns
/// the text.
fn formatted(name: &str, src: &str) -> String {
    let out = format(name, src).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let again = format(name, &out).unwrap_or_else(|e| panic!("{name}, formatted: {e:?}"));
    assert_eq!(again, out, "{name}: formatting is not idempotent");
    out
}

/// `src` and its formatted text compile to the same thing (or fail with the
/// same problems).
fn assert_same_model(name: &str, src: &str, out: &str) {
    let set = overrides(src);
    match (
        porl::compile(name, src, &set),
        porl::compile(name, out, &set),
    ) {
        (Ok(a), Ok(b)) => assert!(dump(&a) == dump(&b), "{name}: the formatted model differs"),
        (Err(a), Err(b)) => assert_eq!(problems(&a), problems(&b), "{name}"),
        (Ok(_), Err(e)) => panic!("{name}: the formatted text fails: {e:?}"),
        (Err(e), Ok(_)) => panic!("{name}: only the formatted text compiles ({e:?})"),
    }
}

fn check_file(path: &Path) {
    let name = path
        .file_name()
        .map_or("file".into(), |n| n.to_string_lossy());
    let src = std::fs::read_to_string(path).expect("readable");
    let out = formatted(&name, &src);
    assert_same_model(&name, &src, &out);
}

#[test]
fn bundled_domains_are_formatted() {
    for path in dom_files("domains") {
        let src = std::fs::read_to_string(&path).expect("readable");
        let name = path.display().to_string();
        let out = format(&name, &src).unwrap_or_else(|e| panic!("{e:?}"));
        assert!(
            out == src,
            "{name} is not formatted: run `porl fmt domains/`\n{}",
            porl::format::unified_diff(&src, &out, &name, "formatted")
        );
    }
}

#[test]
fn formatting_keeps_the_model_of_every_bundled_domain() {
    for path in dom_files("domains") {
        check_file(&path);
    }
}

#[test]
fn formatting_keeps_the_model_of_every_valid_and_warning_fixture() {
    for dir in [
        "tests/fixtures/valid",
        "tests/fixtures/warning",
        "tests/fixtures/gym",
    ] {
        for path in dom_files(dir) {
            check_file(&path);
        }
    }
}

/// An invalid fixture keeps its problems; one that does not parse gets the
/// syntax errors the compiler gives.
#[test]
fn formatting_keeps_the_problems_of_every_invalid_fixture() {
    let mut parsed = 0;
    for path in dom_files("tests/fixtures/invalid") {
        let name = path
            .file_name()
            .map_or("file".into(), |n| n.to_string_lossy());
        let src = std::fs::read_to_string(&path).expect("readable");
        if porl::parse(&src).is_ok() {
            parsed += 1;
            let out = formatted(&name, &src);
            assert_same_model(&name, &src, &out);
        } else {
            let fmt = format(&name, &src).expect_err("a syntax error");
            let compile = porl::compile(&name, &src, &overrides(&src)).expect_err("an error");
            assert_eq!(problems(&fmt), problems(&compile), "{name}");
        }
    }
    assert!(parsed > 40, "{parsed} invalid fixtures parse");
}

#[test]
fn formatting_keeps_the_model_of_200_random_domains() {
    for seed in 0..200 {
        let src = porl_testkit::random_domain(seed);
        let name = format!("random_{seed}.dom");
        let out = formatted(&name, &src);
        assert_same_model(&name, &src, &out);
    }
}

/// Issue 24's constructs in a careless layout: a compact map indented by
/// six spaces stays compact, re-indented by two; `unless blocked`,
/// `OBJECT blocked DIR` and `into GRID` are laid out as the words around
/// them, and the model stays the same.
#[test]
fn the_constructs_of_issue_24_format_in_place() {
    let src = "domain d\ngrid lake 4 x 2 {\n\n      SF.F   \n      ..HG\n}\n\
               cell S = S\ncell G = G\ncell frozen = F\ncell H = H\nvar a : lake\n\
               var n : 0..2\nmove a : east west slip sideways 0.2\n   unless\n blocked\n\
               \x20 into   lake when a  blocked\n east -> n := 1\n\
               action look when !(a blocked north)&a blocked   south -> n := 2\n\
               start a = S & n = 0\n";
    let want = "domain d\ngrid lake 4 x 2 {\n  SF.F\n  ..HG\n}\n\
                cell S = S\ncell G = G\ncell frozen = F\ncell H = H\nvar a : lake\n\
                var n : 0..2\nmove a : east west slip sideways 0.2 unless blocked\n\
                \x20 into lake when a blocked east -> n := 1\n\
                action look\n  when !(a blocked north) & a blocked south -> n := 2\n\
                start a = S & n = 0\n";
    let out = formatted("issue24.dom", src);
    assert_eq!(out, want);
    assert_same_model("issue24.dom", src, &out);
    // The compact map is read as one: S is (0, 1), H is (2, 0).
    let cm = porl::compile("issue24.dom", &out, &[]).expect("compiles");
    let lake = &cm.model.grids[0];
    assert_eq!(lake.landmarks[4].as_deref(), Some("S"));
    assert_eq!(lake.landmarks[2].as_deref(), Some("H"));
}

#[test]
fn generated_family_members_are_formatted() {
    for n in [1, 3, 6] {
        let text = porl::generate::rooms_domain(n).expect("rooms");
        assert_eq!(format("rooms", &text).expect("formats"), text, "rooms {n}");
    }
    for k in [1, 3, 8] {
        let text = porl::generate::tidy_domain(k).expect("tidy");
        assert_eq!(format("tidy", &text).expect("formats"), text, "tidy {k}");
    }
}

/// `src` with comments, blank lines, indentation and line breaks scattered
/// outside its maps, drawn from `seed`; and the comments it added.
fn scatter(src: &str, seed: u64) -> (String, Vec<String>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = String::new();
    let mut added = Vec::new();
    let mut in_map = false;
    for (n, line) in src.lines().enumerate() {
        let opens = line.trim_start().starts_with("grid") && line.contains('{');
        if in_map || opens {
            in_map = (in_map || opens) && !line.contains('}');
            out.push_str(line);
            out.push('\n');
            continue;
        }
        if rng.gen_bool(0.2) {
            let c = format!("# own {n}");
            out.push_str(&format!("{:w$}{c}\n", "", w = rng.gen_range(0..5)));
            added.push(c);
        }
        if rng.gen_bool(0.1) {
            out.push_str(&"\n".repeat(rng.gen_range(1..4)));
        }
        // A line break, extra spaces or a tab between two tokens.
        let mut text = String::new();
        let code_end = line.find('#').unwrap_or(line.len());
        for (k, ch) in line.char_indices() {
            if ch == ' ' && k < code_end && k > 0 {
                match rng.gen_range(0..10) {
                    0 => text.push_str("\n   "),
                    1 => text.push_str("   "),
                    2 => text.push('\t'),
                    _ => text.push(' '),
                }
            } else {
                text.push(ch);
            }
        }
        out.push_str(&format!("{:w$}", "", w = rng.gen_range(0..3)));
        out.push_str(&text);
        if !line.contains('#') && !line.trim().is_empty() && rng.gen_bool(0.3) {
            let c = format!("# after {n}");
            out.push_str(&format!("{:w$}{c}", "", w = rng.gen_range(0..4)));
            added.push(c);
        }
        out.push('\n');
    }
    (out, added)
}

/// Small domains for the property test: enumerable and quick to compile.
fn small_domains() -> Vec<(String, String)> {
    let mut all = Vec::new();
    for dir in ["domains", "tests/fixtures/valid"] {
        for path in dom_files(dir) {
            let big = ["breakfast.dom", "tidy_5.dom"];
            if !big.iter().any(|b| path.ends_with(b)) {
                let src = std::fs::read_to_string(&path).expect("readable");
                all.push((path.display().to_string(), src));
            }
        }
    }
    for seed in 0..20 {
        all.push((
            format!("random_{seed}.dom"),
            porl_testkit::random_domain(seed),
        ));
    }
    all
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Comments, blank lines and line breaks anywhere outside a map: the
    /// formatted text keeps every comment, compiles to the same model, and
    /// is a fixed point.
    #[test]
    fn scattered_comments_and_breaks_survive(pick in 0usize..1000, seed in any::<u64>()) {
        let domains = small_domains();
        let (name, src) = &domains[pick % domains.len()];
        let (messy, added) = scatter(src, seed);
        let out = formatted(name, &messy);
        for c in &added {
            prop_assert!(
                out.lines().any(|l| l.trim_end().ends_with(c.as_str())),
                "{name}: `{c}` lost from\n{messy}\ngiving\n{out}"
            );
        }
        assert_same_model(name, src, &out);
        // The messy text formats to what the clean one does, but for the
        // comments and where they break lines.
        let clean = formatted(name, src);
        let code = |t: &str| -> String {
            t.lines()
                .map(|l| l.split('#').next().unwrap_or(""))
                .flat_map(|l| l.chars().filter(|c| !c.is_whitespace()))
                .collect()
        };
        prop_assert_eq!(code(&out), code(&clean), "{}", name);
    }
}
