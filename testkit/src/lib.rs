//! Test tooling of porl: generated `.dom` domains that the tests, the
//! benchmarks and the fuzz harness read.
//!
//! - [`random`]: small seeded random domains that together use every
//!   construct of the language, for the discovery tests;
//!   `cargo run -p porl-testkit --bin porl-random -- SEED` writes one.
//! - `fuzz` (feature `arbitrary`): the grammar-aware generator of the
//!   `pipeline` fuzz target, driven by the fuzzer's bytes.
//! - [`text`]: what both write alike, comparisons with the library's
//!   [`porl::model::CmpOp`] among them.
//! - `compat` (feature `compat`): the canonical form of a flat export, which
//!   the compatibility corpus compares (`tests/compat.rs`);
//!   `porl-compat-canon` hashes old exports with it for
//!   `scripts/compat_corpus.py`.
//!
//! Only the root package's dev-dependencies and the fuzz crate depend on
//! this crate: nothing shipped contains it (docs/architecture.md).

#[cfg(feature = "compat")]
pub mod compat;
#[cfg(feature = "arbitrary")]
pub mod fuzz;
pub mod random;
pub mod text;

pub use random::{random_domain, random_domain_with, RandomOptions};
