//! Whether a hierarchy pays (docs/decomposition.md, "The fallback rule").
//!
//! The decomposition runs over *factors*. Today every factor is one
//! declared variable: porl does not yet join variables (the joining rule in
//! docs/decomposition.md is written down, not built), so the number of
//! factors is the number of variables.
//!
//! A hierarchy is of no use, and porl falls back to the flat
//! representation, when one of these holds:
//!
//! 1. **Nothing to amortise.** It has one abstract state and its table
//!    (root + subtasks, spec §7) exceeds the flat table. With one abstract
//!    state the root abstracts nothing, so the subtasks' tables are pure
//!    overhead: they cannot be shared by more contexts as the domain grows,
//!    which is the paper's reason for accepting mazes (a), (e) and (f)
//!    above 100% (Table 1 and the n-room count `400 + 8n` against `100n`).
//! 2. **No abstraction.** The root table alone is at least the flat table:
//!    the abstract problem is no smaller than the original (the paper's
//!    "regions will be singleton states and there will be no computational
//!    gain").
//! 3. **Unreachable.** The hierarchical value at the start is `−∞` where the
//!    flat optimum is finite, or the hierarchy's value iteration fails there
//!    (`Unsolved`). Only a solve can say this; see
//!    [`crate::solve::SolveReport`].
//!
//! The first two are decided by the hierarchy's table sizes alone, here, so
//! that `porl compile` can report them without solving.

use serde::Serialize;

use super::Hierarchy;

/// Why a hierarchy is of no use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Fallback {
    /// One abstract state, and more table entries than the flat table.
    NothingToAmortise { total: u64, flat: u64 },
    /// The root table alone is at least the flat table.
    NoAbstraction { root: u64, flat: u64 },
    /// The hierarchical value at the start is `−∞`, the flat optimum finite.
    Unreachable,
    /// The hierarchy's value iteration failed (it read a slow contraction
    /// as divergence, or ran out of sweeps) where the flat optimum is
    /// finite.
    Unsolved,
}

impl Fallback {
    /// The size rules (1 and 2 of the module docs) for `h`, or `None` when
    /// its table sizes do not rule it out.
    pub fn by_size(h: &Hierarchy) -> Option<Fallback> {
        let s = &h.stats;
        if s.abstract_states == 1 && s.total_entries > s.flat_entries {
            Some(Fallback::NothingToAmortise {
                total: s.total_entries,
                flat: s.flat_entries,
            })
        } else if s.flat_entries > 0 && s.root_entries >= s.flat_entries {
            Some(Fallback::NoAbstraction {
                root: s.root_entries,
                flat: s.flat_entries,
            })
        } else {
            None
        }
    }

    /// Why, in words, for the reports.
    pub fn why(&self) -> String {
        match self {
            Fallback::NothingToAmortise { total, flat } => format!(
                "one abstract state, and its {total} table entries exceed the flat table's {flat}"
            ),
            Fallback::NoAbstraction { root, flat } => {
                format!("the root's {root} table entries are no fewer than the flat table's {flat}")
            }
            Fallback::Unreachable => {
                "the hierarchical value is -inf where the flat optimum is finite".to_string()
            }
            Fallback::Unsolved => {
                "the hierarchy's value iteration failed where the flat optimum is finite"
                    .to_string()
            }
        }
    }

    /// The one-line notice every report prints: "no useful hierarchy: N
    /// factors, falling back to flat".
    pub fn notice(factors: usize) -> String {
        let noun = if factors == 1 { "factor" } else { "factors" };
        format!("no useful hierarchy: {factors} {noun}, falling back to flat")
    }
}

/// The factors of `h`: today one per variable, none joined.
pub fn factors(h: &Hierarchy) -> Vec<Vec<usize>> {
    h.projections.iter().map(|p| vec![p.var]).collect()
}
