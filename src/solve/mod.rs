//! Solving a domain: the flat optimum by value iteration, the hierarchical
//! value of the decomposition spec §9, and the policy that executes it.

pub mod ssp;

pub use ssp::{almost_sure, solve_ssp, Ssp, SspAction, SspSolution};
