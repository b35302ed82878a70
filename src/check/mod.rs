//! Name resolution, static checks and lowering of the AST into a [`crate::model::Model`].
