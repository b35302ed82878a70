//! Solving a domain: the flat optimum by value iteration, the hierarchical
//! value of the decomposition spec §9, and the policy that executes it.

pub mod flat;
pub mod hier;
pub mod policy;
pub mod ssp;

pub use flat::{solve_flat, FlatModel, FlatOptions, FlatSolution};
pub use hier::{
    solve_hierarchical, Episode, HierarchicalPolicy, HierarchicalSolution, RegionModels,
    SubtaskPolicy,
};
pub use policy::{PolicyError, PolicyFile};
pub use ssp::{almost_sure, solve_ssp, Ssp, SspAction, SspSolution};
