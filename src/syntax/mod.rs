//! Parsing `.dom` source into a spanned AST.
//!
//! [`parse`] runs the pest grammar in `grammar/porl.pest` and converts its
//! parse tree into [`ast::File`], whose spans are plain byte ranges. Syntax
//! errors name what was expected in words; after one, parsing resumes at the
//! next statement so that a file's syntax errors are reported together.

pub mod ast;
mod diff;
pub mod format;
mod parser;

pub use parser::parse;
