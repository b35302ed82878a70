//! `porl fmt`: rewrite `.dom` files in the canonical layout
//! (docs/language.md, "Formatting"), check that they are in it, or print it.

use std::io::Read;
use std::path::{Path, PathBuf};

use miette::Result;

use super::error::CliError;
use super::output;
use crate::args::FmtArgs;

/// What to format.
enum Source {
    /// `-`: standard input, printed to standard output.
    Stdin,
    File(PathBuf),
}

impl Source {
    fn name(&self) -> String {
        match self {
            Source::Stdin => "<stdin>".to_string(),
            Source::File(p) => p.display().to_string(),
        }
    }
}

pub fn run(a: FmtArgs) -> Result<()> {
    let sources = expand(&a.files)?;
    let mut failures = Vec::new();
    let mut unformatted = 0;
    for source in &sources {
        match one(source, &a) {
            Ok(changed) => unformatted += usize::from(changed),
            Err(e) => failures.push(e),
        }
    }
    // Every failure is shown; main shows the last and exits 1.
    if let Some(last) = failures.pop() {
        for e in failures {
            output::eprint(&format!("{e:?}\n"));
        }
        return Err(last);
    }
    if a.check && unformatted > 0 {
        return Err(CliError::NotFormatted {
            count: unformatted,
            total: sources.len(),
            verb: if unformatted == 1 { "is" } else { "are" },
        }
        .into());
    }
    Ok(())
}

/// The files named: a directory stands for its `.dom` files, sorted.
fn expand(paths: &[PathBuf]) -> Result<Vec<Source>> {
    let mut out = Vec::new();
    for p in paths {
        if p.as_os_str() == "-" {
            out.push(Source::Stdin);
        } else if p.is_dir() {
            let unreadable = |e: std::io::Error| {
                miette::Report::new(porl::diagnostics::Error::Unreadable {
                    path: p.display().to_string(),
                    reason: e.to_string(),
                })
            };
            let mut files = Vec::new();
            for entry in std::fs::read_dir(p).map_err(unreadable)? {
                let path = entry.map_err(unreadable)?.path();
                if path.extension().is_some_and(|e| e == "dom") && path.is_file() {
                    files.push(path);
                }
            }
            files.sort();
            out.extend(files.into_iter().map(Source::File));
        } else {
            out.push(Source::File(p.clone()));
        }
    }
    Ok(out)
}

/// Formats one source as asked; whether it was (or would be) changed.
fn one(source: &Source, a: &FmtArgs) -> Result<bool> {
    let name = source.name();
    let unreadable = |e: std::io::Error| {
        miette::Report::new(porl::diagnostics::Error::Unreadable {
            path: name.clone(),
            reason: e.to_string(),
        })
    };
    let src = match source {
        Source::Stdin => {
            let mut s = String::new();
            std::io::stdin()
                .read_to_string(&mut s)
                .map_err(unreadable)?;
            s
        }
        Source::File(p) => std::fs::read_to_string(p).map_err(unreadable)?,
    };
    let formatted = porl::format::format(&name, &src).map_err(miette::Report::new)?;
    let changed = formatted != src;
    if a.check {
        if changed {
            let diff =
                porl::format::unified_diff(&src, &formatted, &name, &format!("{name} (formatted)"));
            output::print(&diff)?;
        }
        return Ok(changed);
    }
    match source {
        Source::File(p) if !a.stdout => {
            if changed {
                rewrite(p, &formatted)?;
                output::eprint(&format!("formatted {name}\n"));
            }
        }
        _ => output::print(&formatted)?,
    }
    Ok(changed)
}

/// Replaces a regular file whole; anything else is refused.
fn rewrite(path: &Path, text: &str) -> Result<()> {
    if !output::replaced_whole(path) {
        return Err(CliError::NotAFile {
            path: path.display().to_string(),
        }
        .into());
    }
    output::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
    Ok(())
}
