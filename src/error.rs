//! The errors of every stage after the front end, each a diagnostic with a
//! `porl::` code and help. (Problems in a `.dom` file are
//! [`crate::diagnostics::Error`]s, with spans into the source.)

use miette::Diagnostic;
use thiserror::Error as ThisError;

/// Why a stage after the front end could not finish.
#[derive(Debug, ThisError, Diagnostic)]
pub enum Error {
    /// A state space too large for a command that enumerates it.
    #[error("the state space has {size} states, more than the limit of {limit}")]
    #[diagnostic(
        code(porl::state_limit),
        help("raise the limit with `--max-states N` (memory grows with the number of states)")
    )]
    StateLimit { size: u128, limit: u64 },

    /// A table that would not fit the memory budget.
    #[error("{what} would need {}, more than the memory budget of {}", bytes(*needed), bytes(*budget as u128))]
    #[diagnostic(
        code(porl::memory_budget),
        help("raise the budget with `--max-memory BYTES` (for example `--max-memory 16G`), or make the domain smaller")
    )]
    MemoryBudget {
        what: String,
        needed: u128,
        budget: u64,
    },

    /// No start state could be drawn.
    #[error("no valid, non-terminal state satisfies the start condition")]
    #[diagnostic(
        code(porl::no_start_state),
        help("episodes start in a state that satisfies the start condition and no goal")
    )]
    NoStartState,

    /// Sampled discovery found no state to explore from.
    #[error("no valid, non-terminal state to explore from")]
    #[diagnostic(
        code(porl::nothing_to_explore),
        help("every valid state satisfies a goal, so there is nothing to decide")
    )]
    NothingToExplore,

    /// A projected pair showed more next values than sampled discovery can
    /// tell apart.
    #[error("a projected pair of `{var}` showed more than {limit} distinct next values")]
    #[diagnostic(
        code(porl::too_many_symbols),
        help("sampled discovery cannot test such a pair; use `--discovery exact`")
    )]
    TooManySymbols { var: String, limit: usize },

    /// Value iteration did not reach its tolerance.
    #[error(
        "value iteration on {what} did not converge in {sweeps} sweeps (residual {residual:e})"
    )]
    #[diagnostic(
        code(porl::not_converged),
        help("raise `--max-sweeps`, or loosen `--tolerance`")
    )]
    NotConverged {
        what: String,
        sweeps: usize,
        residual: f64,
    },

    /// The values grow without bound: some policy earns a positive reward
    /// forever without reaching the goal.
    #[error("value iteration on {what} diverges: the values keep growing after {sweeps} sweeps")]
    #[diagnostic(
        code(porl::diverged),
        help("some policy can collect a positive reward forever without ending the episode; make every cycle cost something (a negative step reward), or add a goal that ends it")
    )]
    Diverged { what: String, sweeps: usize },

    /// A policy file that is not JSON of the right shape.
    #[error("not a policy file: {0}")]
    #[diagnostic(
        code(porl::policy_json),
        help("policy files are written by `porl solve --policy FILE`")
    )]
    PolicyJson(String),

    /// A policy file of another format or version.
    #[error("expected a policy file of format `{expected}`, version 1 to {version}, found `{found}` version {found_version}")]
    #[diagnostic(
        code(porl::policy_format),
        help("write the policy again with this version of `porl solve --policy FILE`")
    )]
    PolicyFormat {
        expected: &'static str,
        version: u32,
        found: String,
        found_version: u32,
    },

    /// A policy written for another domain or hierarchy.
    #[error("the policy was written for {domain}, which does not match this domain: {why}")]
    #[diagnostic(
        code(porl::policy_mismatch),
        help("a policy fits only the domain (with the same `--set` values) and hierarchy it was solved for")
    )]
    PolicyMismatch { domain: String, why: String },

    /// A generated family member that cannot exist.
    #[error("{what}")]
    #[diagnostic(code(porl::generate), help("{help}"))]
    Generate { what: String, help: String },

    /// An effect of a rule can give an encoded object a code that names no
    /// cell: found by discovery from the rules, on a domain too large for
    /// the front end's state checks.
    #[error("effect {effect} of action `{action}` can leave an encoded object on no cell")]
    #[diagnostic(
        code(porl::invalid_next_state),
        help("assign encoded variables only where the new code is a cell of the grid, or guard the clause so that it is")
    )]
    InvalidNextState { action: String, effect: usize },

    /// A `--context` that names no variable or value, or puts an object
    /// on no cell.
    #[error("bad context: {what}")]
    #[diagnostic(code(porl::context), help("{help}"))]
    Context { what: String, help: String },

    /// A domain without a grid has nothing to draw.
    #[error("{domain} has no grid to draw")]
    #[diagnostic(
        code(porl::no_grid),
        help("`porl draw` pictures grids; `porl compile --format dot` draws any hierarchy as a graph")
    )]
    NoGrid { domain: String },

    /// Optimistic Q-learning without a known bound of the return.
    #[error("`{method}` needs an initial value: in `{domain}` a step that does not end the episode can earn a positive reward, so the rules give no bound of the return")]
    #[diagnostic(
        code(porl::no_return_bound),
        help("give the initial value after the learning rate, for example `optimistic:0.1:1000`")
    )]
    NoReturnBound { method: String, domain: String },

    /// Writing an output failed.
    #[error("cannot write {what}: {source}")]
    #[diagnostic(
        code(porl::write),
        help("check that the disk has room and the destination can be written")
    )]
    Write {
        what: String,
        #[source]
        source: std::io::Error,
    },
}

/// Bytes in a readable unit: `3.2 GiB`.
pub fn bytes(n: u128) -> String {
    let units = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut x = n as f64;
    let mut k = 0;
    while x >= 1024.0 && k + 1 < units.len() {
        x /= 1024.0;
        k += 1;
    }
    if k == 0 {
        format!("{n} bytes")
    } else {
        format!("{x:.1} {}", units[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The position of `e`'s variant. No wildcard: a new variant does not
    /// compile until it is listed here and in [`examples`].
    fn variant(e: &Error) -> usize {
        match e {
            Error::StateLimit { .. } => 0,
            Error::NoStartState => 1,
            Error::NothingToExplore => 2,
            Error::TooManySymbols { .. } => 3,
            Error::NotConverged { .. } => 4,
            Error::Diverged { .. } => 5,
            Error::PolicyJson(_) => 6,
            Error::PolicyFormat { .. } => 7,
            Error::PolicyMismatch { .. } => 8,
            Error::Generate { .. } => 9,
            Error::Write { .. } => 10,
            Error::MemoryBudget { .. } => 11,
            Error::InvalidNextState { .. } => 12,
            Error::Context { .. } => 13,
            Error::NoGrid { .. } => 14,
            Error::NoReturnBound { .. } => 15,
        }
    }

    const VARIANTS: usize = 16;

    fn examples() -> Vec<Error> {
        vec![
            Error::StateLimit { size: 10, limit: 1 },
            Error::NoStartState,
            Error::NothingToExplore,
            Error::TooManySymbols {
                var: "x".into(),
                limit: 8,
            },
            Error::NotConverged {
                what: "the flat model".into(),
                sweeps: 0,
                residual: 1.0,
            },
            Error::Diverged {
                what: "the flat model".into(),
                sweeps: 512,
            },
            Error::PolicyJson("expected value".into()),
            Error::PolicyFormat {
                expected: "porl-hierarchical-policy",
                version: 1,
                found: "x".into(),
                found_version: 0,
            },
            Error::PolicyMismatch {
                domain: "d".into(),
                why: "other variables".into(),
            },
            Error::Generate {
                what: "no rooms".into(),
                help: "n >= 1".into(),
            },
            Error::Write {
                what: "x.json".into(),
                source: std::io::Error::other("disk full"),
            },
            Error::MemoryBudget {
                what: "the flat Q table".into(),
                needed: 8 << 30,
                budget: 1 << 30,
            },
            Error::InvalidNextState {
                action: "jump".into(),
                effect: 1,
            },
            Error::Context {
                what: "`z` is not a variable".into(),
                help: "the variables are `x`, `y`".into(),
            },
            Error::NoGrid { domain: "d".into() },
            Error::NoReturnBound {
                method: "optimistic:0.1".into(),
                domain: "d".into(),
            },
        ]
    }

    #[test]
    fn sizes_read_as_units() {
        assert_eq!(bytes(512), "512 bytes");
        assert_eq!(bytes(3 << 30), "3.0 GiB");
        assert_eq!(bytes(1536), "1.5 KiB");
    }

    #[test]
    fn every_error_has_a_porl_code_and_help() {
        let all = examples();
        let mut seen = [false; VARIANTS];
        for e in &all {
            seen[variant(e)] = true;
            let code = e.code().map(|c| c.to_string()).unwrap_or_default();
            assert!(code.starts_with("porl::"), "{e}: code `{code}`");
            assert!(e.help().is_some(), "{e}: no help");
            assert!(!e.to_string().is_empty());
        }
        assert!(seen.iter().all(|&s| s), "an error variant has no example");
    }
}
