//! Generated domains: `.dom` text for family members too large to write by
//! hand.
//!
//! - [`rooms`]: the n-room family (Hengst §4.1), `porl generate rooms N`.
//! - [`tidy`]: breakfast with K objects to put away, `porl generate tidy K`;
//!   K = 3 is `domains/breakfast.dom`.
//!
//! Each generator returns the text only; `porl::compile` reads it like any
//! file. The family members come in `porl fmt`'s canonical layout, as the
//! bundled ones are checked in. The small random domains of the tests are
//! test tooling, in the `porl-testkit` crate (docs/architecture.md).

pub mod rooms;
pub mod tidy;

pub use rooms::{rooms_domain, rooms_layout, RoomsLayout, ROOM};
pub use tidy::tidy_domain;

/// `text` in the canonical layout of `porl fmt`. The generators' text always
/// parses; should the formatter refuse it, the text stays as written.
fn canonical(name: &str, text: String) -> String {
    crate::syntax::format::format(name, &text).unwrap_or(text)
}
