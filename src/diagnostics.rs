//! Diagnostics: one error enum with codes `porl::…`, rendered at the edge.
