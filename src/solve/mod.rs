//! Solving a domain: the flat optimum by value iteration, the hierarchical
//! value of the decomposition spec §9, and the one hierarchical policy that
//! both `porl solve` and po-hrl fill and execute. Every MDP here (flat,
//! region, root) is one [`Ssp`] solved by [`ssp::solve`].

pub mod flat;
pub mod hier;
pub mod policy;
pub mod policy_file;
pub mod ssp;

pub use flat::{solve_flat, solve_flat_with_progress, FlatModel, FlatSolution};
pub use hier::{solve_hierarchical, solve_hierarchical_with_progress, HierarchicalSolution};
pub use policy::{HierarchicalPolicy, Pick, Runner, SubtaskKey, SubtaskPolicy};
pub use policy_file::PolicyFile;
pub use ssp::{solve, solve_with_progress, SolveOptions, Ssp, SspBuilder, SspSolution, GOAL};
