//! Name resolution: the declarations, read into the [`Scope`] that lowering
//! reads.
//!
//! One file per kind of declaration, read in this order, each able to use
//! the names of those before it: `consts` (with the `--set` overrides),
//! `grids` (with `map`, the reading of a grid's ASCII map), `cells`
//! (landmarks and cell sets), `vars` (with the count of the state space) and
//! `objects` (with their encodings). A name is claimed in the shared
//! namespace even when its declaration fails, so that its uses are not
//! reported again as unknown names.

mod cells;
mod consts;
mod grids;
mod map;
mod objects;
mod vars;

use std::collections::HashMap;

use miette::SourceSpan;

use super::expr::Env;
use crate::diagnostics::{suggest, Error};
use crate::model::{Grid, Object, Value, Variable};
use crate::syntax::ast;

pub(super) use vars::Sizes;

/// What a name in the shared namespace denotes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum NameKind {
    Const,
    Grid,
    Cell,
    Var,
    Object,
}

impl NameKind {
    pub(super) fn describe(self) -> &'static str {
        match self {
            NameKind::Const => "a const",
            NameKind::Grid => "a grid",
            NameKind::Cell => "a landmark cell",
            NameKind::Var => "a variable",
            NameKind::Object => "an object",
        }
    }
}

/// What the declarations define: every name and what it denotes. Built
/// once by [`resolve`]; lowering only reads it.
pub(super) struct Scope {
    /// Every declared name, with where it is declared first.
    pub(super) names: HashMap<String, (NameKind, SourceSpan)>,
    /// The consts.
    pub(super) env: Env,
    /// The grids, with their landmarks and cell sets.
    pub(super) grids: Vec<Grid>,
    /// Landmark name → (grid, cell).
    pub(super) landmarks: HashMap<String, (usize, u32)>,
    /// Cell set name → (grid, cells).
    pub(super) sets: HashMap<String, (usize, Vec<u32>)>,
    pub(super) vars: Vec<Variable>,
    pub(super) var_index: HashMap<String, usize>,
    /// Per variable: label → value index, for named values and extras.
    pub(super) var_names: Vec<HashMap<String, Value>>,
    /// The objects: cell variables and encoded objects.
    pub(super) objects: Vec<Object>,
    pub(super) object_index: HashMap<String, usize>,
    /// The sizes of the variables, whose limits are reported after
    /// lowering.
    pub(super) sizes: Sizes,
}

/// The resolution pass: the scope it builds, and what only the pass needs.
struct Resolver<'a> {
    file: &'a ast::File,
    errors: &'a mut Vec<Error>,
    scope: Scope,
    /// Per grid: the letters of its map, `(letter, cell, span)`.
    marks: Vec<Vec<(char, u32, SourceSpan)>>,
    /// Per grid: its map could not be read (reported), so its letters are
    /// unknown and not reported again.
    unread_maps: Vec<bool>,
    /// Letters bound by `cell NAME = LETTER`: (grid, letter).
    bound_marks: Vec<(usize, char)>,
    /// Encoded variable → span of the field that encodes it.
    encoded: HashMap<usize, SourceSpan>,
    /// Cells of all grids so far.
    cells: u64,
    /// Expression nodes the encodings so far evaluate.
    encoding_work: u128,
    /// Entries of the encoded objects' lookup tables so far.
    tables: u128,
}

/// Reads the declarations of `file` into a scope, replacing `const` values
/// by `overrides`; every problem goes to `errors`.
pub(super) fn resolve(
    file: &ast::File,
    overrides: &[(String, f64)],
    errors: &mut Vec<Error>,
) -> Scope {
    let mut r = Resolver {
        file,
        errors,
        scope: Scope {
            names: HashMap::new(),
            env: Env::default(),
            grids: Vec::new(),
            landmarks: HashMap::new(),
            sets: HashMap::new(),
            vars: Vec::new(),
            var_index: HashMap::new(),
            var_names: Vec::new(),
            objects: Vec::new(),
            object_index: HashMap::new(),
            sizes: Sizes::new(),
        },
        marks: Vec::new(),
        unread_maps: Vec::new(),
        bound_marks: Vec::new(),
        encoded: HashMap::new(),
        cells: 0,
        encoding_work: 0,
        tables: 0,
    };
    r.consts(overrides);
    r.grids();
    r.cells();
    r.vars();
    r.objects();
    r.scope
}

impl Resolver<'_> {
    /// Claims a name in the shared namespace; false if it was taken.
    fn declare(&mut self, name: &ast::Ident, kind: NameKind) -> bool {
        if let Some(&(_, first)) = self.scope.names.get(&name.name) {
            self.errors.push(Error::DuplicateName {
                name: name.name.clone(),
                span: name.span,
                first,
            });
            return false;
        }
        self.scope
            .names
            .insert(name.name.clone(), (kind, name.span));
        true
    }
}

impl Scope {
    /// An unknown-name error, with a suggestion from `candidates`.
    pub(super) fn unknown<'c>(
        &self,
        kind: &str,
        name: &ast::Ident,
        candidates: impl Iterator<Item = &'c String>,
        fallback: &str,
    ) -> Error {
        let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
            "an"
        } else {
            "a"
        };
        let help = if let Some(&(k, _)) = self.names.get(&name.name) {
            format!("`{}` is {}, not {article} {kind}", name.name, k.describe())
        } else if let Some(s) = suggest(&name.name, candidates) {
            format!("did you mean `{s}`?")
        } else {
            fallback.to_string()
        };
        Error::UnknownName {
            kind: kind.to_string(),
            name: name.name.clone(),
            span: name.span,
            help,
        }
    }
}
