//! porl: a declarative language and compiler for factored Markov decision
//! problems, solved with partial-order hierarchical reinforcement learning.
//!
//! The pipeline, stage by stage, is in `docs/architecture.md`.

pub mod baseline;
pub mod check;
pub mod decompose;
pub mod diagnostics;
pub mod episode;
pub mod error;
pub mod export;
pub mod generate;
pub mod learn;
pub mod model;
pub mod numeric;
pub mod render;
pub mod solve;
pub mod syntax;

pub use error::Error;
