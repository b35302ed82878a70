//! Generated domains: `.dom` text for family members too large to write by
//! hand, and small random domains for testing.
//!
//! - [`rooms`]: the n-room family (Hengst §4.1), `porl generate rooms N`.
//! - [`tidy`]: breakfast with K objects to put away, `porl generate tidy K`;
//!   K = 3 is `domains/breakfast.dom`.
//! - [`random`]: small seeded random domains that together use every
//!   construct of the language, `porl generate random SEED`.
//!
//! Each generator returns the text only; `porl::compile` reads it like any
//! file. The family members come in `porl fmt`'s canonical layout, as the
//! bundled ones are checked in; the random domains as drawn.

pub mod random;
pub mod rooms;
pub mod tidy;

pub use random::{random_domain, random_domain_with, RandomOptions};
pub use rooms::{rooms_domain, rooms_layout, RoomsLayout, ROOM};
pub use tidy::tidy_domain;

/// `text` in the canonical layout of `porl fmt`. The generators' text always
/// parses; should the formatter refuse it, the text stays as written.
fn canonical(name: &str, text: String) -> String {
    crate::format::format(name, &text).unwrap_or(text)
}
