//! The canonical hashes of old checks, for `scripts/compat_corpus.py`.
//!
//! Reads a file that lists one result per line (`BLOB.json`, written by the
//! script with what the porl of the file's own commit said) and prints, for
//! each valid one, `BLOB export SHA256` (from its JSON export, `BLOB.export.json`
//! beside it) or `BLOB summary SHA256` (from its `porl check` summary, for a
//! file too large to export). The canonical form is
//! `porl_testkit::compat`, the same code `tests/compat.rs` runs on today's
//! exports.

use std::path::Path;

use porl_testkit::compat as canon;
use serde_json::Value;

fn main() -> Result<(), String> {
    let listing = std::env::args()
        .nth(1)
        .ok_or("usage: porl-compat-canon LISTING")?;
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()));
    let parse = |p: &Path| -> Result<Value, String> {
        serde_json::from_str(&read(p)?).map_err(|e| format!("{}: {e}", p.display()))
    };
    for line in read(Path::new(&listing))?.lines().filter(|l| !l.is_empty()) {
        let path = Path::new(line);
        let result = parse(path)?;
        if result["check_rc"] != 0 {
            continue;
        }
        let blob = result["blob"].as_str().ok_or("a result without its blob")?;
        let (kind, text) = match result["export"].as_str() {
            Some(export) => {
                let export = parse(&path.with_file_name(export))?;
                let text = canon::canonical_export(&export, &[])
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                ("export", text)
            }
            None => (
                "summary",
                canon::canonical_summary(&summary(&result["summary"])?),
            ),
        };
        println!("{blob} {kind} {}", canon::sha256(&text));
    }
    Ok(())
}

/// The summary the script read from `porl check`'s output.
fn summary(s: &Value) -> Result<canon::Summary, String> {
    let bad = || format!("a malformed summary: {s}");
    let variables = s["variables"]
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .map(|v| Some((v[0].as_str()?.to_string(), v[1].as_u64()?)))
        .collect::<Option<_>>()
        .ok_or_else(bad)?;
    let actions = s["actions"]
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .map(|a| a.as_str().map(str::to_string))
        .collect::<Option<_>>()
        .ok_or_else(bad)?;
    let states = s["states"].as_u64().ok_or_else(bad)?;
    Ok(canon::Summary {
        variables,
        actions,
        states: u128::from(states),
    })
}
