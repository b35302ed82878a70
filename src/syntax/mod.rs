//! Parsing `.dom` source into a spanned AST.
