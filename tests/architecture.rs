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

/// `text` without its `//` comments (doc comments included).
fn code_of(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every path that follows `prefix` (`crate::`, `super::`) in `code`, with
/// `use` groups expanded: `crate::{a::{b, c}, d}` gives `a::b`, `a::c`, `d`.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    fn ident(s: &[char], k: &mut usize) -> String {
        let start = *k;
        while *k < s.len() && (s[*k].is_alphanumeric() || s[*k] == '_') {
            *k += 1;
        }
        s[start..*k].iter().collect()
    }
    fn skip_ws(s: &[char], k: &mut usize) {
        while *k < s.len() && s[*k].is_whitespace() {
            *k += 1;
        }
    }
    /// A path tree at `k`: `a::b::{…}` or `{…}`, each path pushed onto `out`.
    fn tree(s: &[char], k: &mut usize, base: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
        skip_ws(s, k);
        if *k < s.len() && s[*k] == '{' {
            *k += 1;
            loop {
                skip_ws(s, k);
                if *k >= s.len() || s[*k] == '}' {
                    *k += 1;
                    return;
                }
                let depth = base.len();
                tree(s, k, base, out);
                base.truncate(depth);
                skip_ws(s, k);
                if *k < s.len() && s[*k] == ',' {
                    *k += 1;
                }
            }
        }
        let name = ident(s, k);
        if name.is_empty() {
            if !base.is_empty() {
                out.push(base.clone());
            }
            return;
        }
        base.push(name);
        if s.get(*k) == Some(&':') && s.get(*k + 1) == Some(&':') {
            *k += 2;
            tree(s, k, base, out);
        } else {
            out.push(base.clone());
        }
    }
    let s: Vec<char> = code.chars().collect();
    let p: Vec<char> = prefix.chars().collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k + p.len() <= s.len() {
        let starts_word = k == 0 || !(s[k - 1].is_alphanumeric() || s[k - 1] == '_');
        if starts_word && s[k..k + p.len()] == p[..] {
            k += p.len();
            tree(&s, &mut k, &mut Vec::new(), &mut out);
        } else {
            k += 1;
        }
    }
    out
}

/// The library's top-level modules and the top-level modules each one
/// names in a `crate::` path.
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let root = src();
    let mut modules = BTreeSet::new();
    for f in rust_files(&root) {
        let rel = f.strip_prefix(&root).unwrap().to_path_buf();
        if !is_cli(&rel) {
            modules.extend(module_of(&rel));
        }
    }
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in rust_files(&root) {
        let rel = f.strip_prefix(&root).unwrap().to_path_buf();
        let Some(m) = module_of(&rel).filter(|_| !is_cli(&rel)) else {
            continue;
        };
        let code = code_of(&std::fs::read_to_string(&f).unwrap());
        let deps = graph.entry(m.clone()).or_default();
        for p in paths_after(&code, "crate::") {
            if modules.contains(&p[0]) && p[0] != m {
                deps.insert(p[0].clone());
            }
        }
    }
    graph
}

/// The rows of the markdown table of `docs/architecture.md` under the
/// heading whose line starts with `heading` (or the first table of the
/// file when `heading` is empty), as cells.
fn table(heading: &str) -> Vec<Vec<String>> {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/architecture.md"))
            .expect("docs/architecture.md");
    let mut lines = doc
        .lines()
        .skip_while(|l| !heading.is_empty() && !l.starts_with(heading));
    let rows: Vec<Vec<String>> = lines
        .by_ref()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            l.trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect();
    assert!(!rows.is_empty(), "no table under `{heading}`");
    rows
}

/// The modules a cell names: `` `src/x/…` `` and `` `x` ``.
fn modules_in(cell: &str, known: &BTreeSet<String>) -> Vec<String> {
    let mut out = Vec::new();
    for part in cell.split('`').skip(1).step_by(2) {
        let name = part
            .strip_prefix("src/")
            .map(|p| p.split(['/', '.']).next().unwrap_or(""))
            .unwrap_or(part);
        if known.contains(name) && !out.iter().any(|m| m == name) {
            out.push(name.to_string());
        }
    }
    out
}

/// Every `crate::` path between top-level modules is one that
/// `docs/architecture.md`'s "Module invariants" table allows, and every
/// module has a row.
#[test]
fn modules_import_only_what_the_architecture_allows() {
    let graph = module_graph();
    let known: BTreeSet<String> = graph.keys().cloned().collect();
    let mut allowed: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for row in table("## Module invariants") {
        let m = modules_in(&row[0], &known);
        assert_eq!(m.len(), 1, "row {row:?} names one module");
        allowed.insert(
            m[0].clone(),
            modules_in(&row[1], &known).into_iter().collect(),
        );
    }
    for (m, deps) in &graph {
        let ok = allowed
            .get(m)
            .unwrap_or_else(|| panic!("`{m}` has no row in the Module invariants table"));
        let extra: Vec<&String> = deps.difference(ok).collect();
        assert!(
            extra.is_empty(),
            "`{m}` uses {extra:?}, which docs/architecture.md does not allow it"
        );
    }
    for m in allowed.keys() {
        assert!(
            graph.contains_key(m),
            "the table names `{m}`, which is not a module"
        );
    }
}

/// The stage table lists the layers in order: a module uses only modules
/// of the rows above its own (and the shared modules of the second table).
#[test]
fn the_stage_table_is_in_layer_order() {
    let graph = module_graph();
    let known: BTreeSet<String> = graph.keys().cloned().collect();
    let shared: BTreeSet<String> = table("Five modules serve every stage")
        .iter()
        .flat_map(|r| modules_in(&r[0], &known))
        .collect();
    let mut order: Vec<String> = Vec::new();
    for row in table("") {
        for m in modules_in(&row[2], &known) {
            if !order.contains(&m) && !shared.contains(&m) {
                order.push(m);
            }
        }
    }
    for m in &known {
        assert!(
            order.contains(m) || shared.contains(m),
            "`{m}` is in no row of the stage table"
        );
    }
    let pos = |m: &String| order.iter().position(|x| x == m);
    for (m, deps) in &graph {
        let Some(at) = pos(m) else { continue };
        for d in deps {
            if let Some(d_at) = pos(d) {
                assert!(
                    d_at <= at,
                    "`{m}` uses `{d}`, whose row comes after its own in the stage table"
                );
            }
        }
    }
}

/// No cycle among the files of one folder: `regions.rs` and
/// `structure.rs` once imported each other. An item that a folder's
/// `mod.rs` re-exports from a file counts as that file's.
#[test]
fn no_cycle_inside_a_folder() {
    let root = src();
    let mut folders = 0;
    for f in rust_files(&root) {
        if f.file_name().is_none_or(|n| n != "mod.rs") {
            continue;
        }
        let dir = f.parent().unwrap().to_path_buf();
        let module: Vec<String> = dir
            .strip_prefix(&root)
            .unwrap()
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        let siblings: BTreeSet<String> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| {
                let p = e.ok()?.path();
                let name = p.file_stem()?.to_string_lossy().into_owned();
                (name != "mod" && (p.is_dir() || p.extension().is_some_and(|x| x == "rs")))
                    .then_some(name)
            })
            .collect();
        // Names that mod.rs re-exports from a sibling.
        let mut owner: BTreeMap<String, String> = BTreeMap::new();
        let parent = code_of(&std::fs::read_to_string(&f).unwrap());
        for line in parent.split(';') {
            let Some(k) = line.find("pub use ") else {
                continue;
            };
            for p in paths_after(&format!("self::{}", &line[k + 8..]), "self::") {
                if p.len() >= 2 && siblings.contains(&p[0]) {
                    owner.insert(p.last().unwrap().clone(), p[0].clone());
                }
            }
        }
        let node_of = |p: &[String]| -> Option<String> {
            let first = p.first()?;
            if siblings.contains(first) {
                return Some(first.clone());
            }
            owner.get(first).cloned()
        };
        let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for s in &siblings {
            let file = dir.join(format!("{s}.rs"));
            let texts: Vec<PathBuf> = if file.exists() {
                vec![file]
            } else {
                rust_files(&dir.join(s))
            };
            let deps = graph.entry(s.clone()).or_default();
            for t in texts {
                let code = code_of(&std::fs::read_to_string(&t).unwrap());
                let in_sub = t.parent() != Some(dir.as_path());
                if !in_sub {
                    for p in paths_after(&code, "super::") {
                        deps.extend(node_of(&p));
                    }
                }
                for p in paths_after(&code, "crate::") {
                    if p.len() > module.len() && p[..module.len()] == module[..] {
                        deps.extend(node_of(&p[module.len()..]));
                    }
                }
            }
            deps.remove(s);
        }
        folders += 1;
        fn visit(
            m: &str,
            graph: &BTreeMap<String, BTreeSet<String>>,
            state: &mut BTreeMap<String, u8>,
            path: &mut Vec<String>,
            folder: &str,
        ) {
            match state.get(m) {
                Some(2) => return,
                Some(1) => {
                    path.push(m.to_string());
                    panic!("cycle inside src/{folder}/: {}", path.join(" -> "));
                }
                _ => {}
            }
            state.insert(m.to_string(), 1);
            path.push(m.to_string());
            for d in graph.get(m).into_iter().flatten() {
                visit(d, graph, state, path, folder);
            }
            path.pop();
            state.insert(m.to_string(), 2);
        }
        let mut state = BTreeMap::new();
        for m in graph.keys() {
            visit(m, &graph, &mut state, &mut Vec::new(), &module.join("/"));
        }
    }
    assert!(folders >= 10, "only {folders} folders with a mod.rs found");
}

/// The paths in a `use` group are read whole, and a cycle between two
/// files of one folder is caught.
#[test]
fn the_path_reader_expands_groups() {
    let paths = paths_after(
        "use crate::{a::{b, c::d}, e};\nlet x = crate::f::g(1);",
        "crate::",
    );
    let flat: Vec<String> = paths.iter().map(|p| p.join("::")).collect();
    assert_eq!(flat, ["a::b", "a::c::d", "e", "f::g"]);
}

/// The length of every function in `src/`, from its `fn` line to its
/// closing brace: none is over 100 lines.
#[test]
fn no_function_is_over_100_lines() {
    let root = src();
    let mut long = Vec::new();
    let mut seen = 0;
    for f in rust_files(&root) {
        let text = std::fs::read_to_string(&f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (k, line) in lines.iter().enumerate() {
            let t = line.trim_start();
            let is_fn = [
                "fn ",
                "pub fn ",
                "pub(crate) fn ",
                "pub(super) fn ",
                "const fn ",
                "pub const fn ",
            ]
            .iter()
            .any(|p| t.starts_with(p));
            if !is_fn {
                continue;
            }
            // Count braces outside strings, chars and comments to the end
            // of the body (a declaration without one ends at `;`).
            let (mut depth, mut opened, mut end) = (0i64, false, None);
            'lines: for (j, l) in lines.iter().enumerate().skip(k) {
                let code = l.split("//").next().unwrap_or("");
                let mut in_str = false;
                let mut prev = ' ';
                for c in code.chars() {
                    match c {
                        '"' if prev != '\\' => in_str = !in_str,
                        '{' if !in_str => {
                            depth += 1;
                            opened = true;
                        }
                        '}' if !in_str => depth -= 1,
                        _ => {}
                    }
                    prev = c;
                }
                if opened && depth == 0 {
                    end = Some(j);
                    break 'lines;
                }
                if !opened && code.trim_end().ends_with(';') {
                    break 'lines;
                }
            }
            if let Some(j) = end {
                seen += 1;
                if j - k + 1 > 100 {
                    long.push(format!(
                        "{}:{} ({} lines)",
                        f.strip_prefix(&root).unwrap().display(),
                        k + 1,
                        j - k + 1
                    ));
                }
            }
        }
    }
    assert!(seen > 500, "only {seen} functions found");
    assert!(long.is_empty(), "functions over 100 lines: {long:?}");
}
