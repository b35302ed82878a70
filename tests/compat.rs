//! Files stay valid: the compatibility corpus in `tests/compat/`
//! (docs/language.md, "Compatibility").
//!
//! `tests/compat/corpus/` holds every `.dom` file that ever stood in
//! `domains/` or `tests/fixtures/`, one per distinct content, and
//! `tests/compat/manifest.json` says what the porl of each file's first
//! commit made of it: valid or not, and for a valid file the SHA-256 of its
//! canonical export (`porl_testkit::compat`), or of its `porl check`
//! summary where the file was too large to export. Both were written by
//! `scripts/compat_corpus.py`, which built each of those commits.
//!
//! The property: every file valid then is valid now, with the same
//! canonical export, unless the manifest lists for that file a documented
//! semantic change, and then only as far as that change explains: a change
//! to exports has a view (`compat::View`), and today's export seen through it
//! must hash as the old one (and must not without it); a change to what is
//! valid names the codes the file may be refused with now. Every file that
//! fails is reported with its diagnostics, all of them in one message.
//!
//! `known_regressions` in the manifest lists the files that were valid and
//! are refused today by a known, not yet fixed regression, with the one
//! diagnostic code they are refused with. For those the test asserts the
//! regression as it stands: today's porl refuses them, with that code
//! only. When the fix lands, that assertion fails; the entry is then
//! removed, and the file is held to the full property like every other.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme};
use porl::diagnostics::Report;
use porl_testkit::compat::{self as canon, Summary, View};
use serde::Deserialize;

/// `tests/compat/manifest.json`.
#[derive(Deserialize)]
struct Manifest {
    /// The documented semantic changes, by id.
    changes: Vec<Change>,
    /// Valid files refused today by a regression that is to be fixed.
    known_regressions: Vec<KnownRegression>,
    /// Every corpus file.
    files: Vec<Entry>,
}

/// A deliberate semantic change, documented in docs/language.md.
///
/// A change to exports has a [`View`] (`View::of(id)`), which rewrites
/// today's export back into the old form. A change to what is valid names
/// the `codes` a file valid before may be refused with now.
#[derive(Deserialize)]
#[allow(dead_code)] // `summary` is for the reader of the manifest.
struct Change {
    id: String,
    commit: String,
    /// `docs/language.md#ANCHOR`, the paragraph that explains it.
    doc: String,
    summary: String,
    /// The diagnostic codes of the files the change refuses.
    #[serde(default)]
    codes: Vec<String>,
}

/// A file refused today by a known regression.
#[derive(Deserialize)]
#[allow(dead_code)] // `reason` is for the reader of the manifest.
struct KnownRegression {
    file: String,
    /// The one diagnostic code every error has today.
    code: String,
    reason: String,
}

/// One corpus file and what its first commit made of it.
#[derive(Deserialize)]
#[allow(dead_code)] // `path` and `blob` say where the file came from.
struct Entry {
    file: String,
    path: String,
    blob: String,
    commit: String,
    valid: bool,
    states: Option<u128>,
    /// `export` or `summary`: what `sha256` is of.
    canonical: Option<String>,
    sha256: Option<String>,
    /// The ids of the changes that explain a different export.
    #[serde(default)]
    changes: Vec<String>,
}

fn compat_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/compat")
}

fn manifest() -> Manifest {
    let path = compat_dir().join("manifest.json");
    let text = std::fs::read_to_string(&path).expect("the manifest is readable");
    serde_json::from_str(&text).expect("the manifest parses")
}

fn source(entry: &Entry) -> String {
    std::fs::read_to_string(compat_dir().join("corpus").join(&entry.file))
        .unwrap_or_else(|e| panic!("{}: {e}", entry.file))
}

/// The overrides a file asks for in `# --set NAME=VALUE` lines, as the
/// fixture tests and the script read them.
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

/// Today's front end on a corpus file, a panic caught and told.
fn compile(entry: &Entry) -> Result<Result<porl::Compiled, Report>, String> {
    let src = source(entry);
    std::panic::catch_unwind(|| porl::compile(&entry.file, &src, &overrides(&src)))
        .map_err(|_| format!("{}: the front end panicked", entry.file))
}

/// The diagnostic codes of a report, each once.
fn codes(report: &Report) -> BTreeSet<String> {
    report
        .errors()
        .iter()
        .map(|e| {
            e.code()
                .map_or_else(|| "(no code)".into(), |c| c.to_string())
        })
        .collect()
}

/// The canonical text of today's model of `entry`, in the form its
/// manifest entry was hashed in, seen through `views`.
fn canonical_today(entry: &Entry, cm: &porl::Compiled, views: &[View]) -> String {
    match entry.canonical.as_deref() {
        Some("export") => {
            let mut json = Vec::new();
            porl::export::write_flat_json(cm, &mut json, &porl::Context::new())
                .unwrap_or_else(|e| panic!("{}: the export failed: {e}", entry.file));
            let json = serde_json::from_slice(&json).expect("the export is JSON");
            canon::canonical_export(&json, views).unwrap_or_else(|e| panic!("{}: {e}", entry.file))
        }
        Some("summary") => canon::canonical_summary(&Summary {
            variables: cm
                .model
                .vars
                .iter()
                .map(|v| (v.name.clone(), v.labels.len() as u64))
                .collect(),
            actions: cm.model.actions.iter().map(|a| a.name.clone()).collect(),
            states: porl::decompose::valid_count(cm),
        }),
        other => panic!("{}: no canonical form named {other:?}", entry.file),
    }
}

#[test]
fn files_valid_then_are_valid_now_with_the_same_export() {
    let m = manifest();
    let changes: BTreeMap<&str, &Change> = m.changes.iter().map(|c| (c.id.as_str(), c)).collect();
    let known: BTreeMap<&str, &KnownRegression> = m
        .known_regressions
        .iter()
        .map(|k| (k.file.as_str(), k))
        .collect();
    let mut failures = Vec::new();
    let mut checked = 0;
    for entry in m.files.iter().filter(|e| e.valid) {
        checked += 1;
        let result = match compile(entry) {
            Ok(r) => r,
            Err(panic) => {
                failures.push(panic);
                continue;
            }
        };
        if let Some(k) = known.get(entry.file.as_str()) {
            // A known regression: it must still be refused, with its code
            // alone. When it passes, the fix has landed: remove the entry.
            match result {
                Ok(_) => failures.push(format!(
                    "{}: listed in known_regressions but valid today: the fix has \
                     landed, remove it from the list",
                    entry.file
                )),
                Err(report) if codes(&report) != BTreeSet::from([k.code.clone()]) => {
                    failures.push(format!(
                        "{}: a known regression ({}) now refused otherwise:\n{}",
                        entry.file,
                        k.code,
                        render(&report)
                    ))
                }
                Err(_) => {}
            }
            continue;
        }
        for id in &entry.changes {
            assert!(
                changes.contains_key(id.as_str()),
                "{}: the change `{id}` is not in the manifest's `changes`",
                entry.file
            );
        }
        let cm = match result {
            Ok(cm) => cm,
            Err(report) => {
                // Refused by a listed change: with its codes and no other.
                let allowed: BTreeSet<String> = entry
                    .changes
                    .iter()
                    .flat_map(|id| changes[id.as_str()].codes.iter().cloned())
                    .collect();
                if !allowed.is_empty() && codes(&report).is_subset(&allowed) {
                    continue;
                }
                failures.push(format!(
                    "{} ({} at {}): valid then, refused now:\n{}",
                    entry.file,
                    entry.path,
                    &entry.commit[..7],
                    render(&report)
                ));
                continue;
            }
        };
        let views: Vec<View> = entry.changes.iter().filter_map(|id| View::of(id)).collect();
        let text = canonical_today(entry, &cm, &views);
        let digest = canon::sha256(&text);
        let expected = entry.sha256.as_deref().expect("a valid file has a hash");
        if digest == expected && !views.is_empty() {
            // A listed export change must be what makes the difference.
            if canon::sha256(&canonical_today(entry, &cm, &[])) == expected {
                failures.push(format!(
                    "{}: the same export without the views {views:?}: remove the change \
                     from its entry",
                    entry.file
                ));
            }
        }
        if digest != expected {
            let plain = canon::sha256(&canonical_today(entry, &cm, &[]));
            failures.push(format!(
                "{} ({} at {}, {} states): the {} differs: {digest} today{}, {expected} then \
                 (no listed change explains it)",
                entry.file,
                entry.path,
                &entry.commit[..7],
                entry.states.unwrap_or(0),
                entry.canonical.as_deref().unwrap_or("?"),
                if views.is_empty() {
                    String::new()
                } else {
                    format!(" through {views:?} ({plain} without)")
                },
            ));
        }
    }
    assert!(checked > 0, "the corpus has no valid file");
    assert!(
        failures.is_empty(),
        "{} of {checked} files valid then are not the same today:\n\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

#[test]
fn files_invalid_then_load_without_a_panic() {
    let m = manifest();
    let mut panics = Vec::new();
    let mut invalid = 0;
    for entry in m.files.iter().filter(|e| !e.valid) {
        invalid += 1;
        if let Err(panic) = compile(entry) {
            panics.push(panic);
        }
    }
    assert!(invalid > 0, "the corpus has no invalid file");
    assert!(panics.is_empty(), "{}", panics.join("\n"));
}

#[test]
fn the_manifest_lists_the_corpus_and_documents_its_changes() {
    let m = manifest();
    let listed: BTreeSet<&str> = m.files.iter().map(|e| e.file.as_str()).collect();
    assert_eq!(listed.len(), m.files.len(), "a file is listed twice");
    let on_disk: BTreeSet<String> = std::fs::read_dir(compat_dir().join("corpus"))
        .expect("the corpus folder is readable")
        .map(|f| {
            f.expect("a readable entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    let on_disk: BTreeSet<&str> = on_disk.iter().map(String::as_str).collect();
    assert_eq!(
        listed, on_disk,
        "the manifest and tests/compat/corpus/ differ"
    );
    for entry in &m.files {
        assert_eq!(
            entry.valid,
            entry.sha256.is_some() && entry.canonical.is_some(),
            "{}: a valid file has a hash and only a valid one",
            entry.file
        );
    }
    let language =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/language.md"))
            .expect("docs/language.md is readable");
    let ids: BTreeSet<&str> = m.changes.iter().map(|c| c.id.as_str()).collect();
    for entry in &m.files {
        for id in &entry.changes {
            assert!(
                ids.contains(id.as_str()),
                "{}: no change `{id}`",
                entry.file
            );
        }
    }
    for c in &m.changes {
        assert!(
            View::of(&c.id).is_none() || c.codes.is_empty(),
            "{}: a change has a view or codes, not both",
            c.id
        );
        let anchor = c
            .doc
            .strip_prefix("docs/language.md#")
            .unwrap_or_else(|| panic!("{}: `doc` is not a link into docs/language.md", c.id));
        assert!(
            language.contains(&format!("<a id=\"{anchor}\"></a>")),
            "{}: docs/language.md has no paragraph `{anchor}`",
            c.id
        );
        assert!(
            c.commit.len() >= 7 && c.commit.bytes().all(|b| b.is_ascii_hexdigit()),
            "{}: `commit` is not a commit",
            c.id
        );
    }
    for k in &m.known_regressions {
        let entry = m.files.iter().find(|e| e.file == k.file);
        assert!(
            entry.is_some_and(|e| e.valid),
            "{}: a known regression must be a file valid then",
            k.file
        );
    }
}
