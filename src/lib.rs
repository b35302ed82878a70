//! porl: a declarative language and compiler for factored Markov decision
//! problems, solved with partial-order hierarchical reinforcement learning.
//!
//! The pipeline, stage by stage, is in `docs/architecture.md`.

pub mod check;
pub mod decompose;
pub mod diagnostics;
pub mod export;
pub mod generate;
pub mod learn;
pub mod model;
pub mod render;
pub mod solve;
pub mod syntax;
