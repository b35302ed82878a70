//! The errors the command line itself can give: options out of range,
//! command lines that do not parse, files it cannot read, pictures it
//! cannot draw. Each has a `porl::` code.

use miette::Diagnostic;
use thiserror::Error;

/// A problem with what the command line was asked.
#[derive(Debug, Error, Diagnostic)]
pub enum CliError {
    /// An option's value is out of its range.
    #[error("`--{option}` must be {expected}, found {found}")]
    #[diagnostic(code(porl::invalid_option), help("see `porl help` for the option"))]
    InvalidOption {
        option: &'static str,
        expected: &'static str,
        found: String,
    },

    /// The command line does not parse (clap's message, with the usage).
    #[error("{message}")]
    #[diagnostic(
        code(porl::usage),
        help("`porl help` lists the commands, `porl help COMMAND` their options")
    )]
    Usage { message: String },

    /// An input file other than the domain that cannot be read.
    #[error("cannot read {what} {path}: {reason}")]
    #[diagnostic(
        code(porl::unreadable),
        help("check the path and its permissions; {written_by}")
    )]
    Unreadable {
        what: &'static str,
        path: String,
        reason: String,
        written_by: &'static str,
    },

    /// `porl fmt --check` found files that are not formatted.
    #[error("{count} of {total} files {verb} not formatted")]
    #[diagnostic(
        code(porl::not_formatted),
        help("`porl fmt FILE...` rewrites them in the canonical layout")
    )]
    NotFormatted {
        count: usize,
        total: usize,
        verb: &'static str,
    },

    /// `porl fmt` would rewrite something that is not a regular file.
    #[error("cannot rewrite {path} in place: it is not a regular file")]
    #[diagnostic(
        code(porl::fmt_not_a_file),
        help("`porl fmt --stdout {path}` prints the formatted text instead")
    )]
    NotAFile { path: String },

    /// A plot that cannot be drawn.
    #[error("cannot draw {what}: {why}")]
    #[diagnostic(
        code(porl::draw),
        help("this is a bug in porl's plotting: please report it with the command")
    )]
    Draw { what: String, why: String },
}

impl CliError {
    /// `--option` must be `expected`, but is `found`.
    pub fn option(option: &'static str, expected: &'static str, found: impl ToString) -> Self {
        CliError::InvalidOption {
            option,
            expected,
            found: found.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd::output::OutputError;

    fn variant(e: &CliError) -> usize {
        match e {
            CliError::InvalidOption { .. } => 0,
            CliError::Draw { .. } => 1,
            CliError::Usage { .. } => 2,
            CliError::Unreadable { .. } => 3,
            CliError::NotFormatted { .. } => 4,
            CliError::NotAFile { .. } => 5,
        }
    }

    fn output_variant(e: &OutputError) -> usize {
        match e {
            OutputError::IsDirectory { .. } => 0,
            OutputError::ReadOnly { .. } => 1,
            OutputError::MissingDirectory { .. } => 2,
            OutputError::Io { .. } => 3,
            OutputError::Stdout { .. } => 4,
        }
    }

    fn assert_coded(e: &dyn Diagnostic) {
        let code = e.code().map(|c| c.to_string()).unwrap_or_default();
        assert!(code.starts_with("porl::"), "{e}: `{code}`");
        assert!(e.help().is_some(), "{e}: no help");
    }

    #[test]
    fn every_output_error_has_a_porl_code_and_help() {
        let p = || std::path::PathBuf::from("out.json");
        let all = [
            OutputError::IsDirectory { path: p() },
            OutputError::ReadOnly {
                path: p(),
                mode: 0o444,
            },
            OutputError::MissingDirectory {
                path: p(),
                dir: "nowhere".into(),
            },
            OutputError::Io {
                path: p(),
                what: "write",
                source: std::io::Error::other("full"),
            },
            OutputError::Stdout {
                source: std::io::Error::other("full"),
            },
        ];
        let mut seen = [false; 5];
        for e in &all {
            seen[output_variant(e)] = true;
            assert_coded(e);
        }
        assert!(seen.iter().all(|&s| s));
    }

    #[test]
    fn every_cli_error_has_a_porl_code_and_help() {
        let all = [
            CliError::option("runs", "at least 1", 0),
            CliError::Draw {
                what: "x.svg".into(),
                why: "no font".into(),
            },
            CliError::Usage {
                message: "unexpected argument '--x'".into(),
            },
            CliError::Unreadable {
                what: "the policy",
                path: "p.json".into(),
                reason: "No such file or directory".into(),
                written_by: "policy files are written by `porl solve --policy FILE`",
            },
            CliError::NotFormatted {
                count: 1,
                total: 2,
                verb: "is",
            },
            CliError::NotAFile {
                path: "/dev/stdin".into(),
            },
        ];
        let mut seen = [false; 6];
        for e in &all {
            seen[variant(e)] = true;
            assert_coded(e);
        }
        assert!(seen.iter().all(|&s| s));
    }
}
