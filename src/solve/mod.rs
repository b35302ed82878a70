//! Solving a domain: the flat optimum by value iteration, the hierarchical
//! value of the decomposition spec §9, and the one hierarchical policy that
//! both `porl solve` and po-hrl fill and execute. Every MDP here (flat,
//! region, root) is one [`Ssp`] solved by [`solver::solve`].

pub mod flat;
pub mod hier;
pub mod horizon;
pub mod policy;
pub mod policy_file;
pub mod report;
pub mod solver;
pub mod ssp;

pub use flat::{solve_flat, FlatModel, FlatSolution};
pub use hier::{solve_hierarchical, HierarchicalSolution};
pub use horizon::{solve_horizon, HorizonSolution};
pub use policy::{HierarchicalPolicy, Pick, Runner, SubtaskKey, SubtaskPolicy};
pub use policy_file::PolicyFile;
pub use report::{
    solve_report, FlatOutcome, HorizonOutcome, HorizonValue, SolveReport, SolveRequest,
};
pub use solver::solve;
pub use ssp::{SolveOptions, Ssp, SspBuilder, SspSolution, GOAL};
