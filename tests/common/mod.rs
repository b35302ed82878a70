//! Shared test helpers: loading bundled domains, binding snapshots to the
//! top-level `snapshots/` folder, and skipping (or, under CI, failing) a
//! test whose needs the machine lacks ([`skip`]).

#![allow(dead_code)]

pub mod compare;
pub mod skip;

use std::path::{Path, PathBuf};

use porl::model::Compiled;
use porl::Context;

/// Runs `f` with snapshots stored in the top-level `snapshots/` folder.
pub fn with_snapshots(f: impl FnOnce()) {
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path(concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots"));
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(f);
}

/// The path of a bundled domain, `domains/NAME.dom`.
pub fn domain_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("domains")
        .join(format!("{name}.dom"))
}

/// Every bundled domain whose state space can be enumerated (at most
/// [`&Context::default()`] states), by file stem, sorted: the ones the exact
/// pass, the flat solvers and per-state tests can walk. `tidy_5` (10^10
/// states) is left out.
pub fn bundled() -> Vec<String> {
    bundled_all()
        .into_iter()
        .filter(|n| load(n).check_limit(&Context::default()).is_ok())
        .collect()
}

/// Every bundled domain, by file stem, sorted.
pub fn bundled_all() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("domains");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("domains/ exists")
        .filter_map(|e| {
            let p = e.ok()?.path();
            if p.extension()? != "dom" {
                return None;
            }
            Some(p.file_stem()?.to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    names
}

/// Compile a bundled domain, with constant overrides.
pub fn load_with(name: &str, set: &[(&str, f64)]) -> Compiled {
    let path = domain_path(name);
    let src = std::fs::read_to_string(&path).expect("domain file reads");
    let set: Vec<(String, f64)> = set.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    porl::compile(&path.display().to_string(), &src, &set)
        .unwrap_or_else(|e| panic!("{name} compiles: {e:?}"))
}

/// Compile a bundled domain.
pub fn load(name: &str) -> Compiled {
    load_with(name, &[])
}
