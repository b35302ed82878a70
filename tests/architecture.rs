//! The layering of `docs/architecture.md`, checked on the source: the
//! library's top-level modules form no cycle, the library uses none of
//! the command line's dependencies, and nothing shipped uses the test
//! tooling.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("readable source folder") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The binary's files: they may use anything.
fn is_cli(rel: &Path) -> bool {
    rel.starts_with("cmd") || rel == Path::new("main.rs") || rel == Path::new("args.rs")
}

/// The top-level library module a source file belongs to.
fn module_of(rel: &Path) -> Option<String> {
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    match first.strip_suffix(".rs") {
        Some("lib") => None,
        Some(m) => Some(m.to_string()),
        None => Some(first),
    }
}

/// The top-level modules named after `crate::` in `text` (comments
/// skipped).
fn uses(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(k) = rest.find("crate::") {
            rest = &rest[k + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.insert(name);
            }
        }
        // `use crate::{a, b::c}` lists several modules.
        if let Some(k) = code.find("use crate::{") {
            let inner = &code[k + "use crate::{".len()..];
            for part in inner.split(',') {
                let name: String = part
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    out.insert(name);
                }
            }
        }
    }
    out
}

#[test]
fn library_modules_form_no_cycle() {
    let root = src();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in rust_files(&root) {
        let rel = f.strip_prefix(&root).unwrap().to_path_buf();
        if is_cli(&rel) {
            continue;
        }
        let Some(m) = module_of(&rel) else { continue };
        let text = std::fs::read_to_string(&f).unwrap();
        let deps = graph.entry(m.clone()).or_default();
        for d in uses(&text) {
            if d != m {
                deps.insert(d);
            }
        }
    }
    assert!(graph.len() >= 10, "modules found: {:?}", graph.keys());
    // Depth-first search for a back edge.
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) {
        match state.get(m) {
            Some(2) => return,
            Some(1) => {
                path.push(m.to_string());
                panic!("module cycle: {}", path.join(" -> "));
            }
            _ => {}
        }
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for d in graph.get(m).into_iter().flatten() {
            visit(d, graph, state, path);
        }
        path.pop();
        state.insert(m.to_string(), 2);
    }
    let mut state = BTreeMap::new();
    for m in graph.keys() {
        visit(m, &graph, &mut state, &mut Vec::new());
    }
    // The leaves the architecture names.
    for leaf in ["diagnostics", "numeric", "progress"] {
        assert!(
            graph.get(leaf).is_some_and(|d| d.is_empty()),
            "{leaf} must use no other module of porl: {:?}",
            graph.get(leaf)
        );
    }
}

#[test]
fn the_library_uses_no_command_line_dependency() {
    let root = src();
    for f in rust_files(&root) {
        let rel = f.strip_prefix(&root).unwrap().to_path_buf();
        if is_cli(&rel) {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        for dep in ["clap", "indicatif", "plotters", "tempfile"] {
            for pat in [format!("use {dep}"), format!("{dep}::")] {
                assert!(
                    !text.lines().any(|l| {
                        let code = l.split("//").next().unwrap_or("");
                        code.contains(&pat)
                    }),
                    "{} uses `{dep}`, a dependency of the `cli` feature only",
                    rel.display()
                );
            }
        }
        for (k, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            assert!(
                !code.contains("println!") && !code.contains("eprintln!"),
                "{}:{}: the library never prints",
                rel.display(),
                k + 1
            );
        }
    }
}

/// The test tooling (`porl-testkit`, `testkit/`) ships in nothing: the root
/// package names it among its dev-dependencies only, the Python package not
/// at all, and no file of the library or the binary uses it.
#[test]
fn nothing_shipped_depends_on_the_testkit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The `[section]` of each line of a manifest that names the testkit.
    let sections = |manifest: &str| -> Vec<String> {
        let text = std::fs::read_to_string(root.join(manifest)).expect("manifest reads");
        let mut section = String::new();
        let mut out = Vec::new();
        for line in text.lines() {
            let code = line.split('#').next().unwrap_or("").trim();
            if code.starts_with('[') {
                section = code.to_string();
            } else if code.contains("porl-testkit") {
                out.push(section.clone());
            }
        }
        out
    };
    assert_eq!(sections("Cargo.toml"), ["[dev-dependencies]"]);
    assert_eq!(sections("python/Cargo.toml"), Vec::<String>::new());
    for f in rust_files(&src()) {
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(
            !text.contains("porl_testkit"),
            "{} uses the test tooling",
            f.display()
        );
    }
}

/// Every error the library or the CLI can give is a diagnostic with a
/// `porl::` code: in every file that derives `Diagnostic`, each `#[error]`
/// variant carries `code(porl::…)` before its name, or forwards a coded
/// error (`diagnostic(transparent)`).
#[test]
fn every_error_variant_has_a_porl_code() {
    let root = src();
    let mut variants = 0;
    for f in rust_files(&root) {
        let text = std::fs::read_to_string(&f).unwrap();
        if !text.contains("Diagnostic)]") {
            continue;
        }
        let lines: Vec<&str> = text.lines().collect();
        for (k, line) in lines.iter().enumerate() {
            if !line.trim_start().starts_with("#[error(") {
                continue;
            }
            // The attributes up to the item they belong to.
            let mut j = k;
            let mut coded = false;
            while j < lines.len() {
                let l = lines[j].trim_start();
                // A transparent variant wraps an error that has its own code.
                coded |= l.contains("code(porl::") || l.contains("diagnostic(transparent)");
                let attribute = l.starts_with('#')
                    || l.starts_with("code(")
                    || l.starts_with("help(")
                    || l.starts_with(')')
                    || l.starts_with('"')
                    || l.is_empty();
                if !attribute && !lines[j].trim_end().ends_with(',') && !l.starts_with("#[") {
                    break;
                }
                if !attribute {
                    break;
                }
                j += 1;
            }
            let item = lines.get(j).copied().unwrap_or("").trim_start();
            if item.starts_with("pub struct") || item.starts_with("struct") {
                continue; // a container such as `Report`, which relates coded errors
            }
            variants += 1;
            assert!(
                coded,
                "{}:{}: `{item}` has no `porl::` code",
                f.strip_prefix(&root).unwrap().display(),
                j + 1
            );
        }
    }
    assert!(variants >= 60, "only {variants} error variants found");
}
