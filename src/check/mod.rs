//! Name resolution, static checks and lowering of the AST into a [`crate::model::Model`].
//!
//! [`lower`] walks the statements in passes: consts (in order, with
//! overrides), grids and their maps, landmark cells, variables, encoded
//! objects, then actions, rewards, goals and the start. Each pass records
//! every problem it finds and goes on. When the declarations are sound, the
//! model is compiled once (by `porl::compile`) and [`check_states`] runs
//! the checks that need the states (overlapping guards, goals no state
//! satisfies, an empty start, outcomes that break an encoding) over the
//! valid states of the product, if it has at most [`ENUMERATION_LIMIT`]
//! states.

mod expr;
mod map;
mod rules;
mod states;

use std::collections::HashMap;

use miette::SourceSpan;

use crate::diagnostics::{suggest, Error};
use crate::model::{
    self as model, Action, ActionKind, Clause, Cond, Goal, Grid, Model, Object, Placement, Slip,
    Start, Value, Variable, VariableKind,
};
use crate::syntax::ast::{self, CmpOp};

use expr::{Env, Errs};
use rules::{EntryRule, PreAssign, PreEffect, Term};
pub use states::{check_states, Pending};

/// The enumeration checks are skipped above this many product states.
pub const ENUMERATION_LIMIT: u128 = 2_000_000;

/// The largest number of values one variable may have.
const MAX_DOMAIN: i64 = 1_000_000;

/// The most variables a domain may have: the decomposition keeps the set of
/// variables an action changes in one `u64`, whose all-ones value means
/// "every variable" (`ChangedSet::ALL`).
pub const MAX_VARIABLES: usize = 63;

/// The most entries of the encoded objects' lookup tables together (each
/// the product of its encoded variables' domains): 16,777,216, 64 MiB.
pub const MAX_ENCODING: u128 = 1 << 24;

/// The most expression nodes all encodings together may evaluate (cells
/// times the nodes of the object's expressions): a second or two.
pub const MAX_ENCODING_WORK: u128 = 40_000_000;

/// The largest reward one step may earn, in magnitude: values add rewards
/// over episodes of up to billions of steps, and 10^100 leaves room for
/// 10^200 of them before a value overflows to infinity.
pub const MAX_REWARD: f64 = 1e100;

/// The most cells of all grids together: each costs about 60 bytes (its
/// moves and landmark), and a cell variable's labels one string per cell.
pub const MAX_CELLS: u64 = 2_000_000;

/// Lowers a parsed file into a model, replacing `const` values by `overrides`
/// (`--set NAME=VALUE`). Returns every problem found, or the model and what
/// [`check_states`] needs once it is compiled.
pub fn lower(
    file: &ast::File,
    overrides: &[(String, f64)],
) -> Result<(Model, Pending), Vec<Error>> {
    let mut l = Lowerer::new(file);
    l.consts(overrides);
    l.grids();
    l.cells();
    l.vars();
    l.objects();
    l.step_reward();
    l.actions();
    l.rewards_goals_start();
    l.sizes();
    l.rewards_finite();
    if l.errors.is_empty() {
        l.not_empty();
    }
    if !l.errors.is_empty() {
        let mut errors = std::mem::take(&mut l.errors);
        states::report_sums(&l.sums, &mut errors);
        return Err(errors);
    }
    let pending = Pending {
        sums: std::mem::take(&mut l.sums),
        guard_spans: std::mem::take(&mut l.guard_spans),
        domain_span: file.domain.span,
    };
    Ok((l.finish(), pending))
}

pub use crate::diagnostics::group;

/// What a name in the shared namespace denotes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum NameKind {
    Const,
    Grid,
    Cell,
    Var,
    Object,
}

impl NameKind {
    fn describe(self) -> &'static str {
        match self {
            NameKind::Const => "a const",
            NameKind::Grid => "a grid",
            NameKind::Cell => "a landmark cell",
            NameKind::Var => "a variable",
            NameKind::Object => "an object",
        }
    }
}

/// A grid while lowering: the model grid and the letters of its map.
struct GridInfo {
    grid: Grid,
    marks: Vec<(char, u32, SourceSpan)>,
}

struct Lowerer<'a> {
    file: &'a ast::File,
    errors: Vec<Error>,
    names: HashMap<String, (NameKind, SourceSpan)>,
    env: Env,
    grids: Vec<GridInfo>,
    /// Landmark name → (grid, cell).
    landmarks: HashMap<String, (usize, u32)>,
    /// Cell set name → (grid, cells).
    sets: HashMap<String, (usize, Vec<u32>)>,
    /// Letters bound by `cell NAME = LETTER`: (grid, letter).
    bound_marks: Vec<(usize, char)>,
    vars: Vec<Variable>,
    var_index: HashMap<String, usize>,
    /// Per variable: label → value index, for named values and extras.
    var_names: Vec<HashMap<String, Value>>,
    objects: Vec<Object>,
    object_index: HashMap<String, usize>,
    /// Encoded variable → span of the field that encodes it.
    encoded: HashMap<usize, SourceSpan>,
    actions: Vec<Action>,
    action_spans: HashMap<String, SourceSpan>,
    step_reward: Option<(f64, SourceSpan)>,
    exit_reward: Option<(f64, SourceSpan)>,
    goals: Vec<Goal>,
    start: Option<Start>,
    /// Clauses whose outcome probabilities do not sum to 1.
    sums: Vec<states::SumProblem>,
    /// Per rule action: the span of each clause's guard.
    guard_spans: HashMap<String, Vec<SourceSpan>>,
    /// The sizes of the variables admitted so far, and where the product
    /// first passed `u64::MAX` (then no more variables are built).
    sizes: Sizes,
    /// Cells of all grids so far.
    cells: u64,
    /// Expression nodes the encodings so far evaluate.
    encoding_work: u128,
    /// Entries of the encoded objects' lookup tables so far.
    tables: u128,
    /// Clauses the lowered constructs produced so far.
    lowered: u64,
    /// Whether passing [`rules::MAX_LOWERED`] was reported.
    lowered_reported: bool,
    /// `limit N steps`.
    time_limit: Option<(u64, SourceSpan)>,
}

/// The variables' domain sizes, counted as they are declared so that
/// nothing grows past what a state can hold.
#[derive(Default)]
struct Sizes {
    /// Variable declarations seen (admitted or not).
    count: usize,
    /// Where the `MAX_VARIABLES + 1`-th variable is declared.
    too_many: Option<SourceSpan>,
    /// The product of the admitted sizes (at most `u64::MAX`).
    product: u128,
    /// The full product, every size included, while it fits a `u128`.
    exact: Option<u128>,
    /// log10 of the full product, every size included.
    log10: f64,
    /// Where the product passed `u64::MAX`.
    overflow: Option<SourceSpan>,
}

impl<'a> Lowerer<'a> {
    fn new(file: &'a ast::File) -> Lowerer<'a> {
        Lowerer {
            file,
            errors: Vec::new(),
            names: HashMap::new(),
            env: Env::default(),
            grids: Vec::new(),
            landmarks: HashMap::new(),
            sets: HashMap::new(),
            bound_marks: Vec::new(),
            vars: Vec::new(),
            var_index: HashMap::new(),
            var_names: Vec::new(),
            objects: Vec::new(),
            object_index: HashMap::new(),
            encoded: HashMap::new(),
            actions: Vec::new(),
            action_spans: HashMap::new(),
            step_reward: None,
            exit_reward: None,
            goals: Vec::new(),
            start: None,
            sums: Vec::new(),
            guard_spans: HashMap::new(),
            sizes: Sizes {
                product: 1,
                exact: Some(1),
                ..Sizes::default()
            },
            cells: 0,
            encoding_work: 0,
            tables: 0,
            lowered: 0,
            lowered_reported: false,
            time_limit: None,
        }
    }

    /// Counts a variable of `size` values declared at `span`; false when it
    /// is refused (too many variables, or a product past `u64::MAX`), so
    /// that its labels are never built.
    fn admit(&mut self, size: u64, span: SourceSpan) -> bool {
        let s = &mut self.sizes;
        s.count += 1;
        s.log10 += (size.max(1) as f64).log10();
        s.exact = s.exact.and_then(|p| p.checked_mul(u128::from(size)));
        if s.count > MAX_VARIABLES {
            s.too_many.get_or_insert(span);
        }
        if s.overflow.is_none() {
            match s.product.checked_mul(u128::from(size)) {
                Some(p) if p <= u128::from(u64::MAX) => s.product = p,
                _ => s.overflow = Some(span),
            }
        }
        s.too_many.is_none() && s.overflow.is_none()
    }

    /// The limits of the representation, reported once each.
    fn sizes(&mut self) {
        let s = &self.sizes;
        if let Some(span) = s.too_many {
            self.errors.push(Error::TooManyVariables {
                count: s.count,
                limit: MAX_VARIABLES,
                span,
            });
        }
        if let Some(span) = s.overflow {
            self.errors.push(Error::StateSpaceTooLarge {
                size: s
                    .exact
                    .map_or_else(|| format!("about 10^{:.1}", s.log10), group),
                span,
            });
        }
    }

    /// Every sum of rewards one step can earn is finite: the step reward,
    /// an outcome's, the exit reward and a goal's, at their largest.
    fn rewards_finite(&mut self) {
        let effects = self.actions.iter().flat_map(|a| match &a.kind {
            ActionKind::Rule { clauses } => clauses.iter().flat_map(|c| &c.effects).collect(),
            ActionKind::Move { .. } => Vec::new(),
        });
        let largest = |it: &mut dyn Iterator<Item = f64>| it.map(f64::abs).fold(0.0, f64::max);
        // An outcome's reward is the step's whole reward, in place of the
        // step reward.
        let total = self
            .step_reward
            .map_or(0.0, |r| r.0.abs())
            .max(largest(&mut effects.map(|e| e.reward)))
            + self.exit_reward.map_or(0.0, |r| r.0.abs())
            + largest(&mut self.goals.iter().map(|g| g.reward));
        let what = "the largest reward of one step (step, outcome, exit and goal rewards added)";
        if !total.is_finite() {
            self.errors.push(Error::NonFinite {
                what: what.to_string(),
                value: total,
                span: self.step_reward.map(|r| r.1),
            });
        } else if total > MAX_REWARD {
            self.errors.push(Error::RewardTooLarge {
                what: what.to_string(),
                value: total,
                limit: MAX_REWARD,
                span: self.step_reward.map(|r| r.1),
            });
        }
    }

    /// A domain needs a state and something to do in it; checked once the
    /// rest is sound.
    fn not_empty(&mut self) {
        let domain = &self.file.domain;
        if self.vars.is_empty() {
            self.errors.push(Error::NoVariables {
                domain: domain.name.clone(),
                span: domain.span,
            });
        }
        if self.actions.is_empty() {
            self.errors.push(Error::NoActions {
                domain: domain.name.clone(),
                span: domain.span,
            });
        }
    }

    /// Claims a name in the shared namespace; false if it was taken.
    fn declare(&mut self, name: &ast::Ident, kind: NameKind) -> bool {
        if let Some(&(_, first)) = self.names.get(&name.name) {
            self.errors.push(Error::DuplicateName {
                name: name.name.clone(),
                span: name.span,
                first,
            });
            return false;
        }
        self.names.insert(name.name.clone(), (kind, name.span));
        true
    }

    /// An unknown-name error, with a suggestion from `candidates`.
    fn unknown<'c>(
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

    // ------------------------------------------------------------ consts

    fn consts(&mut self, overrides: &[(String, f64)]) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Const(c) = item else { continue };
            if !self.declare(&c.name, NameKind::Const) {
                continue;
            }
            let value = match overrides.iter().rev().find(|(n, _)| *n == c.name.name) {
                Some(&(_, v)) if !v.is_finite() => {
                    self.errors.push(Error::NonFinite {
                        what: format!("`--set {}=…`", c.name.name),
                        value: v,
                        span: Some(c.name.span),
                    });
                    None
                }
                Some(&(_, v)) => Some(v),
                None => match self.env.num(&c.value) {
                    Ok(v) => Some(v),
                    Err(e) => {
                        self.errors.extend(e);
                        None
                    }
                },
            };
            // A const whose value failed still counts as declared, so that
            // its uses do not report it as unknown.
            self.env.define(&c.name.name, value, c.name.span);
        }
        for (name, _) in overrides {
            if self.env.has(name) {
                continue;
            }
            let names: Vec<String> = self.env.names().cloned().collect();
            let close = suggest(name, names.iter());
            let help = match (&close, names.is_empty()) {
                (Some(s), _) => format!("did you mean `--set {s}=…`?"),
                (None, true) => "this domain declares no const".to_string(),
                (None, false) => format!("the consts are {}", quote_list(&names)),
            };
            self.errors.push(Error::UnknownOverride {
                name: name.clone(),
                help,
                span: close.and_then(|s| self.env.span(&s)),
            });
        }
    }

    // ------------------------------------------------------------- grids

    fn grids(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Grid(g) = item else { continue };
            let size = (self.env.int(&g.width), self.env.int(&g.height));
            let (width, height) = match size {
                (Ok(w), Ok(h)) => (w, h),
                (w, h) => {
                    self.errors.extend(w.err().unwrap_or_default());
                    self.errors.extend(h.err().unwrap_or_default());
                    continue;
                }
            };
            if !(1..=1000).contains(&width) || !(1..=1000).contains(&height) {
                let start = g.width.span.offset();
                let end = g.height.span.offset() + g.height.span.len();
                self.errors.push(Error::GridSize {
                    width,
                    height,
                    span: SourceSpan::from((start, end - start)),
                });
                continue;
            }
            if !self.declare(&g.name, NameKind::Grid) {
                continue;
            }
            let cells = (width * height) as u64;
            if self.cells + cells > MAX_CELLS {
                // Reported once, at the grid that passes the limit.
                if self.cells > MAX_CELLS {
                    continue;
                }
                self.cells += cells;
                let start = g.width.span.offset();
                let end = g.height.span.offset() + g.height.span.len();
                self.errors.push(Error::TooManyCells {
                    total: group(u128::from(self.cells)),
                    limit: group(u128::from(MAX_CELLS)),
                    span: SourceSpan::from((start, end - start)),
                });
                continue;
            }
            self.cells += cells;
            let (width, height) = (width as u32, height as u32);
            let (steps, marks) = match &g.map {
                None => (map::open_grid(width, height), Vec::new()),
                Some(m) => {
                    match map::read_map(&g.name.name, width, height, &m.text, m.span.offset()) {
                        Ok(map) => (map.steps, map.marks),
                        Err(es) => {
                            self.errors.extend(es);
                            (map::open_grid(width, height), Vec::new())
                        }
                    }
                }
            };
            self.grids.push(GridInfo {
                grid: Grid {
                    name: g.name.name.clone(),
                    width,
                    height,
                    steps,
                    landmarks: vec![None; (width * height) as usize],
                    sets: Vec::new(),
                    span: g.name.span,
                },
                marks,
            });
        }
    }

    fn grid_named(&self, name: &ast::Ident) -> Result<usize, Error> {
        self.grids
            .iter()
            .position(|g| g.grid.name == name.name)
            .ok_or_else(|| {
                let names: Vec<String> = self.grids.iter().map(|g| g.grid.name.clone()).collect();
                self.unknown(
                    "grid",
                    name,
                    names.iter(),
                    "declare it with `grid NAME W x H`",
                )
            })
    }

    /// The cell `(x, y)` of grid `g`, or an error.
    fn cell_at(&self, g: usize, coord: &ast::Coord) -> Result<u32, Errs> {
        let x = self.env.int(&coord.x)?;
        let y = self.env.int(&coord.y)?;
        let grid = &self.grids[g].grid;
        if x < 0 || y < 0 || x >= grid.width as i64 || y >= grid.height as i64 {
            return Err(vec![Error::CellOutOfGrid {
                x,
                y,
                grid: grid.name.clone(),
                width: grid.width,
                height: grid.height,
                max_x: grid.width as i64 - 1,
                max_y: grid.height as i64 - 1,
                span: coord.span,
            }]);
        }
        Ok(y as u32 * grid.width + x as u32)
    }

    // ------------------------------------------------------------- cells

    fn cells(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Cell(c) = item else { continue };
            match self.cell_decl(c) {
                Ok((g, cells)) if cells.len() > 1 => {
                    if !self.declare(&c.name, NameKind::Cell) {
                        continue;
                    }
                    self.sets.insert(c.name.name.clone(), (g, cells.clone()));
                    self.grids[g].grid.sets.push(model::CellSet {
                        name: c.name.name.clone(),
                        cells,
                    });
                }
                Ok((g, cells)) => {
                    let cell = cells[0];
                    if !self.declare(&c.name, NameKind::Cell) {
                        continue;
                    }
                    let grid = &mut self.grids[g].grid;
                    if let Some(other) = &grid.landmarks[cell as usize] {
                        let first = self.names.get(other).map_or(c.name.span, |n| n.1);
                        let (x, y) = grid.coords(cell);
                        self.errors.push(Error::SharedCell {
                            cell: format!("({x}, {y})"),
                            span: c.name.span,
                            first,
                        });
                        continue;
                    }
                    grid.landmarks[cell as usize] = Some(c.name.name.clone());
                    self.landmarks.insert(c.name.name.clone(), (g, cell));
                }
                Err(e) => {
                    self.errors.extend(e);
                    // Keep the name, so later uses do not cascade.
                    self.declare(&c.name, NameKind::Cell);
                }
            }
        }
        for (g, info) in self.grids.iter().enumerate() {
            for &(letter, _, span) in &info.marks {
                if !self.bound_marks.contains(&(g, letter)) {
                    self.errors.push(Error::UnboundMark { letter, span });
                }
            }
        }
    }

    /// The grid and cells a `cell` statement names: one cell, or every cell
    /// its map letter marks.
    fn cell_decl(&mut self, c: &ast::CellDecl) -> Result<(usize, Vec<u32>), Errs> {
        let grid = match &c.grid {
            Some(name) => Some(self.grid_named(name).map_err(|e| vec![e])?),
            None => None,
        };
        match &c.at {
            ast::CellRef::Coord(coord) => {
                let g = match grid {
                    Some(g) => g,
                    None => self.only_grid(c.span).map_err(|e| vec![e])?,
                };
                Ok((g, vec![self.cell_at(g, coord)?]))
            }
            ast::CellRef::Mark(letter) => {
                let mut chars = letter.name.chars();
                let (Some(ch), None) = (chars.next(), chars.next()) else {
                    let help = if self.grids.iter().any(|g| g.grid.name == letter.name) {
                        format!(
                            "give the cell's coordinates: `cell {} = {} (x, y)`",
                            c.name.name, letter.name
                        )
                    } else {
                        "a landmark is `cell NAME = (x, y)`, or `cell NAME = L` for a letter L drawn in the map".to_string()
                    };
                    return Err(vec![Error::UnknownName {
                        kind: "map letter".to_string(),
                        name: letter.name.clone(),
                        span: letter.span,
                        help,
                    }]);
                };
                let found: Vec<(usize, u32)> = self
                    .grids
                    .iter()
                    .enumerate()
                    .filter(|(g, _)| grid.is_none_or(|want| want == *g))
                    .flat_map(|(g, info)| {
                        info.marks
                            .iter()
                            .filter(move |m| m.0 == ch)
                            .map(move |m| (g, m.1))
                    })
                    .collect();
                match found.as_slice() {
                    [] => Err(vec![Error::UnknownName {
                        kind: "map letter".to_string(),
                        name: letter.name.clone(),
                        span: letter.span,
                        help: format!("no map marks a cell with `{ch}`; draw it in the map, or give coordinates"),
                    }]),
                    [(g, _), rest @ ..] => {
                        if rest.iter().any(|(g2, _)| g2 != g) {
                            return Err(vec![Error::WhichGrid {
                                message: format!("several maps mark a cell with `{ch}`"),
                                help: format!("name the grid: `cell {} = GRID {ch}`", c.name.name),
                                span: letter.span,
                            }]);
                        }
                        self.bound_marks.push((*g, ch));
                        let mut cells: Vec<u32> = found.iter().map(|&(_, cell)| cell).collect();
                        cells.sort_unstable();
                        Ok((*g, cells))
                    }
                }
            }
        }
    }

    /// The grid to use when a statement does not name one.
    fn only_grid(&self, span: SourceSpan) -> Result<usize, Error> {
        match self.grids.len() {
            1 => Ok(0),
            0 => Err(Error::WhichGrid {
                message: "there is no grid for this cell".to_string(),
                help: "declare one with `grid NAME W x H`".to_string(),
                span,
            }),
            _ => Err(Error::WhichGrid {
                message: "there are several grids; this cell does not say which".to_string(),
                help: "name the grid: `cell NAME = GRID (x, y)`".to_string(),
                span,
            }),
        }
    }

    // -------------------------------------------------------------- vars

    fn vars(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Var(v) = item else { continue };
            let Some((labels, kind, names)) = self.var_type(v) else {
                self.declare(&v.name, NameKind::Var);
                continue;
            };
            if !self.declare(&v.name, NameKind::Var) {
                continue;
            }
            let index = self.vars.len();
            if let VariableKind::Cell { grid, .. } = kind {
                self.object_index
                    .insert(v.name.name.clone(), self.objects.len());
                self.objects.push(Object {
                    name: v.name.name.clone(),
                    grid,
                    placement: Placement::CellVar { var: index },
                    span: v.name.span,
                });
            }
            self.var_index.insert(v.name.name.clone(), index);
            self.var_names.push(names);
            self.vars.push(Variable {
                name: v.name.name.clone(),
                labels,
                kind,
                span: v.name.span,
            });
        }
    }

    /// The labels, kind and name → value table of a variable's domain.
    fn var_type(
        &mut self,
        v: &ast::VarDecl,
    ) -> Option<(Vec<String>, VariableKind, HashMap<String, Value>)> {
        match &v.ty {
            ast::VarType::Range { lo, hi, span } => {
                let (lo, hi) = match (self.env.int(lo), self.env.int(hi)) {
                    (Ok(lo), Ok(hi)) => (lo, hi),
                    (a, b) => {
                        self.errors.extend(a.err().unwrap_or_default());
                        self.errors.extend(b.err().unwrap_or_default());
                        return None;
                    }
                };
                if hi < lo {
                    self.errors.push(Error::EmptyDomain {
                        var: v.name.name.clone(),
                        lo,
                        hi,
                        span: *span,
                    });
                    return None;
                }
                if hi - lo >= MAX_DOMAIN {
                    self.errors.push(Error::ValueOutOfDomain {
                        var: v.name.name.clone(),
                        value: format!("{hi}"),
                        domain: format!("at most {MAX_DOMAIN} values"),
                        span: *span,
                    });
                    return None;
                }
                if !self.admit((hi - lo + 1) as u64, v.name.span) {
                    return None;
                }
                let labels = (lo..=hi).map(|i| i.to_string()).collect();
                Some((labels, VariableKind::Range { lo }, HashMap::new()))
            }
            ast::VarType::Names(names) => {
                let first = names.first()?;
                let grid = self.grids.iter().position(|g| g.grid.name == first.name);
                // `var bowl : kitchn` would quietly declare a named value:
                // a first name one typo away from a grid is refused.
                // Short names (`x`, `on`) are plausible values, not typos.
                if grid.is_none() && first.name.chars().count() >= 3 {
                    let grids: Vec<String> =
                        self.grids.iter().map(|g| g.grid.name.clone()).collect();
                    if let Some(s) = suggest(&first.name, grids.iter()) {
                        self.errors.push(Error::UnknownName {
                            kind: "grid".into(),
                            name: first.name.clone(),
                            span: first.span,
                            help: format!(
                                "did you mean `{s}`? A variable's first alternative names a grid, \
                                 or starts its list of named values"
                            ),
                        });
                        return None;
                    }
                }
                let mut labels = Vec::new();
                let mut table = HashMap::new();
                let mut spans: HashMap<&str, SourceSpan> = HashMap::new();
                let size = grid.map_or(0, |g| u64::from(self.grids[g].grid.cells()))
                    + names.len() as u64
                    - u64::from(grid.is_some());
                if !self.admit(size, v.name.span) {
                    return None;
                }
                let extras_from = if let Some(g) = grid {
                    let grid = &self.grids[g].grid;
                    for cell in 0..grid.cells() {
                        match &grid.landmarks[cell as usize] {
                            Some(name) => labels.push(name.clone()),
                            None => {
                                let (x, y) = grid.coords(cell);
                                labels.push(format!("({x},{y})"));
                            }
                        }
                    }
                    1
                } else {
                    0
                };
                for name in &names[extras_from..] {
                    if let Some(&first) = spans.get(name.name.as_str()) {
                        self.errors.push(Error::RepeatedInList {
                            name: name.name.clone(),
                            list: format!("list of values of `{}`", v.name.name),
                            span: name.span,
                            first,
                        });
                        continue;
                    }
                    if let Some(g) = grid {
                        if self
                            .landmarks
                            .get(&name.name)
                            .is_some_and(|&(lg, _)| lg == g)
                        {
                            let first = self.names.get(&name.name).map_or(name.span, |n| n.1);
                            self.errors.push(Error::RepeatedInList {
                                name: name.name.clone(),
                                list: format!(
                                    "values of `{}` (it is a cell of `{}`)",
                                    v.name.name,
                                    first_name(names)
                                ),
                                span: name.span,
                                first,
                            });
                            continue;
                        }
                    }
                    spans.insert(&name.name, name.span);
                    table.insert(name.name.clone(), labels.len() as Value);
                    labels.push(name.name.clone());
                }
                let kind = match grid {
                    Some(grid) => VariableKind::Cell {
                        grid,
                        extras: names.len() - 1,
                    },
                    None => VariableKind::Named,
                };
                Some((labels, kind, table))
            }
        }
    }

    // ----------------------------------------------------------- objects

    fn objects(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Object(o) = item else { continue };
            let grid = match self.grid_named(&o.grid) {
                Ok(g) => g,
                Err(e) => {
                    self.errors.push(e);
                    self.declare(&o.name, NameKind::Object);
                    continue;
                }
            };
            let mut vars = Vec::new();
            let mut exprs = Vec::new();
            for f in &o.fields {
                let Some(&var) = self.var_index.get(&f.var.name) else {
                    if !matches!(self.names.get(&f.var.name), Some((NameKind::Var, _))) {
                        let names: Vec<String> = self.var_index.keys().cloned().collect();
                        self.errors.push(self.unknown(
                            "variable",
                            &f.var,
                            names.iter(),
                            "declare it with `var NAME : LO..HI`",
                        ));
                    }
                    continue;
                };
                if !matches!(self.vars[var].kind, VariableKind::Range { .. }) {
                    self.errors.push(Error::EncodedNotRange {
                        var: f.var.name.clone(),
                        span: f.var.span,
                    });
                    continue;
                }
                if let Some(&first) = self.encoded.get(&var) {
                    self.errors.push(Error::VarInTwoObjects {
                        var: f.var.name.clone(),
                        span: f.var.span,
                        first,
                    });
                    continue;
                }
                self.encoded.insert(var, f.var.span);
                vars.push(var);
                exprs.push(f);
            }
            let declared = self.declare(&o.name, NameKind::Object);
            if vars.len() != o.fields.len() || !declared {
                continue;
            }
            let table = vars.iter().try_fold(1u128, |acc, &v| {
                acc.checked_mul(self.vars[v].labels.len() as u128)
            });
            let total = table.and_then(|t| t.checked_add(self.tables));
            if total.is_none_or(|t| t > MAX_ENCODING) {
                let size = table.map_or_else(|| "more than 2^128".to_string(), group);
                let others = match self.tables {
                    0 => String::new(),
                    n => format!(" (and the objects before it {})", group(n)),
                };
                self.errors.push(Error::EncodingTooLarge {
                    object: o.name.name.clone(),
                    what: format!("a lookup table of {size} entries{others}"),
                    limit: group(MAX_ENCODING),
                    label: format!("{size} combinations"),
                    span: o.span,
                });
                continue;
            }
            self.tables = total.unwrap_or(u128::MAX);
            if let Some(codes) = self.encode(o, grid, &vars, &exprs) {
                self.object_index
                    .insert(o.name.name.clone(), self.objects.len());
                self.objects.push(Object {
                    name: o.name.name.clone(),
                    grid,
                    placement: Placement::Encoded { vars, codes },
                    span: o.name.span,
                });
            }
        }
    }

    /// The code of every cell, checked against the ranges and for aliasing.
    /// Aliasing is found as the codes are computed, so a domain that aliases
    /// stores no more codes than it has distinct ones; the cells are still
    /// all evaluated, so every out-of-range value is reported first.
    fn encode(
        &mut self,
        o: &ast::ObjectDecl,
        grid: usize,
        vars: &[usize],
        fields: &[&ast::Field],
    ) -> Option<Vec<Vec<Value>>> {
        let g = &self.grids[grid].grid;
        let (width, cells) = (g.width, g.cells());
        let nodes: u64 = fields.iter().map(|f| expr::size(&f.expr)).sum();
        let work = u128::from(cells) * u128::from(nodes);
        self.encoding_work += work;
        if self.encoding_work > MAX_ENCODING_WORK {
            self.errors.push(Error::EncodingTooLarge {
                object: o.name.name.clone(),
                what: format!(
                    "{} expression evaluations ({} cells, {} nodes each), with the objects \
                     before it {}",
                    group(work),
                    group(u128::from(cells)),
                    group(u128::from(nodes)),
                    group(self.encoding_work)
                ),
                limit: group(MAX_ENCODING_WORK),
                label: format!("{} nodes in every cell", group(u128::from(nodes))),
                span: o.span,
            });
            return None;
        }
        // Mixed-radix index of a code over the encoded ranges (at most
        // MAX_ENCODING, checked by the caller).
        let sizes: Vec<u64> = vars
            .iter()
            .map(|&v| self.vars[v].labels.len() as u64)
            .collect();
        let mut codes = Vec::with_capacity(cells as usize);
        let mut seen: HashMap<u64, u32> = HashMap::new();
        let mut alias: Option<(u32, u32)> = None;
        let mut failed = vec![false; vars.len()];
        for cell in 0..cells {
            let (x, y) = (cell % width, cell / width);
            let mut code = Vec::with_capacity(vars.len());
            for (k, (&var, f)) in vars.iter().zip(fields).enumerate() {
                if failed[k] {
                    continue;
                }
                let lo = match self.vars[var].kind {
                    VariableKind::Range { lo } => lo,
                    _ => 0,
                };
                let size = self.vars[var].labels.len() as i64;
                match self.env.int_at(&f.expr, Some((x as i64, y as i64))) {
                    Ok(value) if (lo..lo + size).contains(&value) => {
                        code.push((value - lo) as Value)
                    }
                    Ok(value) => {
                        failed[k] = true;
                        self.errors.push(Error::EncodedOutOfRange {
                            object: o.name.name.clone(),
                            var: f.var.name.clone(),
                            value,
                            cell: format!("({x}, {y})"),
                            lo,
                            hi: lo + size - 1,
                            span: f.expr.span,
                        });
                    }
                    Err(e) => {
                        failed[k] = true;
                        self.errors.extend(e);
                    }
                }
            }
            if alias.is_some() || failed.iter().any(|&f| f) {
                continue;
            }
            let index = code
                .iter()
                .zip(&sizes)
                .fold(0u64, |acc, (&c, &n)| acc * n + u64::from(c));
            match seen.insert(index, cell) {
                Some(other) => {
                    alias = Some((other, cell));
                    codes = Vec::new();
                    seen = HashMap::new();
                    // The aliased code, for the message.
                    codes.push(code);
                }
                None => codes.push(code),
            }
        }
        if failed.iter().any(|&f| f) {
            return None;
        }
        if let Some((other, cell)) = alias {
            let g = &self.grids[grid].grid;
            let ((ax, ay), (bx, by)) = (g.coords(other), g.coords(cell));
            let shown: Vec<String> = vars
                .iter()
                .zip(&codes[0])
                .map(|(&v, &c)| {
                    format!("{}={}", self.vars[v].name, self.vars[v].labels[c as usize])
                })
                .collect();
            self.errors.push(Error::Aliasing {
                object: o.name.name.clone(),
                a: format!("({ax}, {ay})"),
                b: format!("({bx}, {by})"),
                code: shown.join(", "),
                span: o.span,
            });
            return None;
        }
        Some(codes)
    }

    // ----------------------------------------------------------- actions

    fn add_action(&mut self, name: &str, span: SourceSpan, kind: ActionKind) {
        if let Some(&first) = self.action_spans.get(name) {
            self.errors.push(Error::DuplicateAction {
                name: name.to_string(),
                span,
                first,
            });
            return;
        }
        self.action_spans.insert(name.to_string(), span);
        self.actions.push(Action {
            name: name.to_string(),
            kind,
            span,
        });
    }

    fn actions(&mut self) {
        let file = self.file;
        for item in &file.items {
            match item {
                ast::Item::Move(m) => self.move_decl(m),
                ast::Item::Action(a) => {
                    let mut clauses = Vec::new();
                    let mut spans = Vec::new();
                    let mut ok = true;
                    // The written guards so far, for `else`.
                    let mut prior: Vec<Cond> = Vec::new();
                    for (k, c) in a.clauses.iter().enumerate() {
                        let guard = match (&c.guard, c.otherwise) {
                            (Some(g), _) => self.cond(g),
                            (None, Some(span)) => {
                                if k + 1 != a.clauses.len() {
                                    self.errors.push(Error::MisplacedElse { span });
                                    ok = false;
                                }
                                Some(Cond::Not(Box::new(Cond::Or(prior.clone()))))
                            }
                            (None, None) => Some(Cond::True),
                        };
                        if let Some(g) = &guard {
                            prior.push(g.clone());
                        }
                        let span = c
                            .guard
                            .as_ref()
                            .map_or(c.otherwise.unwrap_or(c.span), |g| g.span());
                        match self.clause(&a.name.name, c, guard) {
                            Some(lowered) => {
                                spans.extend(std::iter::repeat_n(span, lowered.len()));
                                clauses.extend(lowered);
                            }
                            None => ok = false,
                        }
                    }
                    if ok {
                        self.guard_spans.entry(a.name.name.clone()).or_insert(spans);
                        self.add_action(&a.name.name, a.name.span, ActionKind::Rule { clauses });
                    }
                }
                _ => {}
            }
        }
    }

    /// The slip of a move statement.
    fn slip(&mut self, decl: Option<&ast::SlipDecl>) -> Option<Slip> {
        match decl {
            None | Some(ast::SlipDecl::None(_)) => Some(Slip::NONE),
            Some(ast::SlipDecl::Others(p)) => self.probability(p).map(Slip::others),
            Some(ast::SlipDecl::Sideways(p)) => self.probability(p).map(Slip::sideways),
            Some(ast::SlipDecl::Relative(parts)) => {
                let mut slip = Slip {
                    forward: 0.0,
                    ..Slip::NONE
                };
                let mut seen: Vec<(ast::RelDir, SourceSpan)> = Vec::new();
                let mut ok = true;
                for part in parts {
                    if let Some(&(_, first)) = seen.iter().find(|(d, _)| *d == part.dir) {
                        self.errors.push(Error::RepeatedInList {
                            name: format!("{:?}", part.dir).to_lowercase(),
                            list: "slip".to_string(),
                            span: part.span,
                            first,
                        });
                        ok = false;
                        continue;
                    }
                    seen.push((part.dir, part.span));
                    let Some(p) = self.probability(&part.p) else {
                        ok = false;
                        continue;
                    };
                    let slot = match part.dir {
                        ast::RelDir::Forward => &mut slip.forward,
                        ast::RelDir::Left => &mut slip.left,
                        ast::RelDir::Right => &mut slip.right,
                        ast::RelDir::Back => &mut slip.back,
                        ast::RelDir::Stay => &mut slip.stay,
                    };
                    *slot = p;
                }
                if !ok {
                    return None;
                }
                let named_forward = seen.iter().any(|(d, _)| *d == ast::RelDir::Forward);
                let others = slip.left + slip.right + slip.back + slip.stay;
                if !named_forward {
                    slip.forward = 1.0 - others;
                }
                let sum = slip.forward + others;
                if (sum - 1.0).abs() > 1e-9 || slip.forward < -1e-9 {
                    let (first, last) = (parts[0].span, parts[parts.len() - 1].span);
                    let end = last.offset() + last.len();
                    self.errors.push(Error::SlipSum {
                        sum: if named_forward { sum } else { others },
                        span: SourceSpan::from((first.offset(), end - first.offset())),
                    });
                    return None;
                }
                slip.forward = slip.forward.max(0.0);
                Some(slip)
            }
        }
    }

    fn move_decl(&mut self, m: &ast::MoveDecl) {
        let slip = self.slip(m.slip.as_ref());
        let mut objects = Vec::new();
        for name in &m.objects {
            match self.object_index.get(&name.name) {
                Some(&o) => objects.push((o, name)),
                None => {
                    let what = match self.names.get(&name.name) {
                        Some((NameKind::Var, _)) => match self.var_index.get(&name.name) {
                            Some(&v) => match self.vars[v].kind {
                                VariableKind::Range { .. } => {
                                    "a range variable (encode it in an `object`)".to_string()
                                }
                                _ => format!(
                                    "a variable with named values ({})",
                                    quote_list(&self.vars[v].labels)
                                ),
                            },
                            None => "a variable".to_string(),
                        },
                        // An object whose declaration failed was reported.
                        Some((NameKind::Object, _)) => continue,
                        Some((kind, _)) => kind.describe().to_string(),
                        None => {
                            let names: Vec<String> = self.object_index.keys().cloned().collect();
                            self.errors.push(self.unknown(
                                "object",
                                name,
                                names.iter(),
                                "declare it with `object NAME on GRID : …` or `var NAME : GRID`",
                            ));
                            continue;
                        }
                    };
                    self.errors.push(Error::MoveNonObject {
                        name: name.name.clone(),
                        what,
                        span: name.span,
                    });
                }
            }
        }
        let mut seen: Vec<(ast::Dir, SourceSpan)> = Vec::new();
        let mut dirs = Vec::new();
        for d in &m.dirs {
            if let Some(&(_, first)) = seen.iter().find(|(dir, _)| *dir == d.dir) {
                self.errors.push(Error::RepeatedInList {
                    name: format!("{:?}", d.dir).to_lowercase(),
                    list: "move".to_string(),
                    span: d.span,
                    first,
                });
                continue;
            }
            seen.push((d.dir, d.span));
            dirs.push(d);
        }
        let Some(slip) = slip else { return };
        let single = m.objects.len() == 1;
        for &(object, obj_name) in &objects {
            let rules = if m.into.is_empty() {
                Vec::new()
            } else {
                match self.entry_rules(object, &m.into) {
                    Some(r) => r,
                    None => continue,
                }
            };
            for d in &dirs {
                let name = if single {
                    d.word.clone()
                } else {
                    format!("{}_{}", obj_name.name, d.word)
                };
                let dir = lower_dir(d.dir);
                if rules.is_empty() {
                    self.add_action(&name, d.span, ActionKind::Move { object, dir, slip });
                    continue;
                }
                // A move with `into` rules is lowered to guarded clauses.
                if let Some(clauses) = self.move_clauses(object, dir, slip, &rules, m.span) {
                    self.guard_spans
                        .entry(name.clone())
                        .or_insert_with(|| vec![d.span; clauses.len()]);
                    self.add_action(&name, d.span, ActionKind::Rule { clauses });
                }
            }
        }
    }

    fn probability(&mut self, e: &ast::Expr) -> Option<f64> {
        match self.env.num(e) {
            Ok(p) if (0.0..=1.0).contains(&p) => Some(p),
            Ok(p) => {
                self.errors
                    .push(Error::ProbabilityRange { p, span: e.span });
                None
            }
            Err(err) => {
                self.errors.extend(err);
                None
            }
        }
    }

    /// The `into` rules of a move statement, for one object.
    fn entry_rules(&mut self, object: usize, rules: &[ast::IntoRule]) -> Option<Vec<EntryRule>> {
        let g = self.objects[object].grid;
        let cells = self.grids[g].grid.cells() as usize;
        let mut out = Vec::new();
        let mut ok = true;
        for r in rules {
            let mut inset = vec![false; cells];
            for v in &r.cells {
                match self.cells_of(object, v) {
                    Some(cs) => {
                        for c in cs {
                            inset[c as usize] = true;
                        }
                    }
                    None => ok = false,
                }
            }
            let guard = match &r.guard {
                Some(g) => self.cond(g),
                None => Some(Cond::True),
            };
            let body = match &r.body {
                ast::IntoBody::Blocked(_) => Some(None),
                ast::IntoBody::Outcomes(outs) => self.pre_effects("into", r.span, outs).map(Some),
            };
            match (guard, body) {
                (Some(guard), Some(body)) => out.push(EntryRule {
                    cells: inset,
                    guard,
                    body,
                    span: r.span,
                }),
                _ => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// The cells of `object`'s grid a value names: a cell, a landmark or a
    /// set.
    fn cells_of(&mut self, object: usize, v: &ast::ValueExpr) -> Option<Vec<u32>> {
        let g = self.objects[object].grid;
        if let Some(n) = value_name(v) {
            if let Some((sg, cells)) = self.sets.get(&n.name) {
                if *sg == g {
                    return Some(cells.clone());
                }
            }
        }
        let name = self.objects[object].name.clone();
        let ident = ast::Ident {
            name,
            span: v.span(),
        };
        match self.object_at(object, &ident, CmpOp::Eq, v, v.span())? {
            Cond::At { cell, .. } => Some(vec![cell]),
            _ => None,
        }
    }

    /// The outcomes of a clause, checked, before lowering.
    fn pre_effects(
        &mut self,
        action: &str,
        span: SourceSpan,
        outcomes: &[ast::Outcome],
    ) -> Option<Vec<PreEffect>> {
        let many = outcomes.len() > 1;
        let step = self.step_reward.map_or(0.0, |r| r.0);
        let mut effects = Vec::new();
        let mut ok = true;
        for o in outcomes {
            let p = match &o.prob {
                Some(p) => self.probability(p),
                None if many => {
                    self.errors.push(Error::MissingProbability { span: o.span });
                    None
                }
                None => Some(1.0),
            };
            let reward = match &o.reward {
                Some(r) if o.reward_total => self.num(r),
                Some(r) => self.num(r).map(|r| step + r),
                None => Some(step),
            };
            let mut assigns: Vec<PreAssign> = Vec::new();
            let mut targets: Vec<(Term, SourceSpan)> = Vec::new();
            let mut assigns_ok = true;
            for a in &o.assigns {
                let Some(target) = self.assign_target(&a.var) else {
                    assigns_ok = false;
                    continue;
                };
                if let Some(&(_, first)) = targets.iter().find(|(t, _)| *t == target) {
                    self.errors.push(Error::RepeatedInList {
                        name: a.var.name.clone(),
                        list: "outcome".to_string(),
                        span: a.var.span,
                        first,
                    });
                    assigns_ok = false;
                    continue;
                }
                targets.push((target, a.var.span));
                match self.assign_value(target, &a.var, &a.value) {
                    Some(x) => assigns.push(x),
                    None => assigns_ok = false,
                }
            }
            match (p, reward, assigns_ok) {
                (Some(p), Some(reward), true) => effects.push(PreEffect {
                    p,
                    assigns,
                    reward,
                    terminate: o.terminate,
                    span: o.span,
                }),
                _ => ok = false,
            }
        }
        if !ok {
            return None;
        }
        let sum: f64 = effects.iter().map(|e| e.p).sum();
        if (sum - 1.0).abs() > 1e-9 {
            let (first, last) = (outcomes.first(), outcomes.last());
            let span = match (first, last) {
                (Some(f), Some(l)) => {
                    let end = l.span.offset() + l.span.len();
                    SourceSpan::from((f.span.offset(), end - f.span.offset()))
                }
                _ => span,
            };
            self.sums.push(states::SumProblem {
                action: action.to_string(),
                guard: Cond::True,
                sum,
                span,
            });
        }
        Some(effects)
    }

    /// One written clause with its lowered guard, as lowered clauses.
    fn clause(
        &mut self,
        action: &str,
        c: &ast::ClauseDecl,
        guard: Option<Cond>,
    ) -> Option<Vec<Clause>> {
        let before = self.sums.len();
        let effects = self.pre_effects(action, c.span, &c.outcomes);
        let guard = guard?;
        if let Some(s) = self.sums.get_mut(before) {
            s.guard = guard.clone();
        }
        self.expand(guard, effects?, c.span)
    }

    /// What `VAR :=` assigns: a variable, or an encoded object's cell.
    fn assign_target(&mut self, name: &ast::Ident) -> Option<Term> {
        if let Some(&o) = self.object_index.get(&name.name) {
            if matches!(self.objects[o].placement, Placement::Encoded { .. }) {
                return Some(Term::Object(o));
            }
        }
        self.var_for(name).map(Term::Var)
    }

    /// The right of `target := VALUE`: a constant, a copy of another
    /// variable or object, or an expression over range variables.
    fn assign_value(
        &mut self,
        target: Term,
        name: &ast::Ident,
        value: &ast::ValueExpr,
    ) -> Option<PreAssign> {
        if let Some(source) = self.right_operand(Some(target), &name.name, value).ok()? {
            return Some(PreAssign::Copy {
                target,
                source,
                span: value.span(),
            });
        }
        if let (ast::ValueExpr::Expr(e), None) = (value, value_name(value)) {
            let mut reads = Vec::new();
            if !self.expr_reads(e, &mut reads) {
                return None;
            }
            if !reads.is_empty() {
                return match target {
                    Term::Var(var) if matches!(self.vars[var].kind, VariableKind::Range { .. }) => {
                        Some(PreAssign::Compute {
                            var,
                            expr: e.clone(),
                            reads,
                        })
                    }
                    Term::Var(var) => {
                        self.errors.push(Error::NotANumber {
                            name: name.name.clone(),
                            domain: self.describe_domain(var),
                            span: e.span,
                        });
                        None
                    }
                    Term::Object(o) => {
                        let grid = &self.grids[self.objects[o].grid].grid;
                        self.errors.push(Error::ValueOutOfDomain {
                            var: name.name.clone(),
                            value: source_text(e),
                            domain: format!(
                                "a cell of grid `{}`: `(x, y)` or a landmark",
                                grid.name
                            ),
                            span: e.span,
                        });
                        None
                    }
                };
            }
        }
        match target {
            Term::Var(var) => self
                .value(var, value)
                .map(|x| PreAssign::Const(vec![(var, x)])),
            Term::Object(o) => {
                let cell = match self.object_at(o, name, CmpOp::Eq, value, value.span())? {
                    Cond::At { cell, .. } => cell,
                    _ => return None,
                };
                Some(PreAssign::Const(self.place(o, cell)))
            }
        }
    }

    fn num(&mut self, e: &ast::Expr) -> Option<f64> {
        match self.env.num(e) {
            Ok(v) => Some(v),
            Err(err) => {
                self.errors.extend(err);
                None
            }
        }
    }

    /// The variable a name refers to, or an error.
    fn var_for(&mut self, name: &ast::Ident) -> Option<usize> {
        if let Some(&v) = self.var_index.get(&name.name) {
            return Some(v);
        }
        // A variable whose declaration failed was reported already.
        if !matches!(self.names.get(&name.name), Some((NameKind::Var, _))) {
            let names: Vec<String> = self.var_index.keys().cloned().collect();
            let e = self.unknown(
                "variable",
                name,
                names.iter(),
                "declare it with `var NAME : …`",
            );
            self.errors.push(e);
        }
        None
    }

    // -------------------------------------------------------- conditions

    fn cond(&mut self, c: &ast::Cond) -> Option<Cond> {
        match c {
            ast::Cond::True(_) => Some(Cond::True),
            ast::Cond::False(_) => Some(Cond::Not(Box::new(Cond::True))),
            ast::Cond::And(cs, _) | ast::Cond::Or(cs, _) => {
                let parts: Vec<Option<Cond>> = cs.iter().map(|c| self.cond(c)).collect();
                let parts: Option<Vec<Cond>> = parts.into_iter().collect();
                let parts = parts?;
                Some(if matches!(c, ast::Cond::And(..)) {
                    Cond::And(parts)
                } else {
                    Cond::Or(parts)
                })
            }
            ast::Cond::Not(inner, _) => Some(Cond::Not(Box::new(self.cond(inner)?))),
            ast::Cond::Cmp {
                var,
                op,
                value,
                span,
            } => {
                let left = self.term_of(&var.name);
                if let Some(b) = self.right_operand(left, &var.name, value).ok()? {
                    let a = left?;
                    return self.compare_terms(a, lower_op(*op), b, *span);
                }
                if let Some(&o) = self.object_index.get(&var.name) {
                    if matches!(self.objects[o].placement, Placement::Encoded { .. }) {
                        let at = self.object_at(o, var, *op, value, *span)?;
                        return Some(at);
                    }
                }
                let v = self.var_for(var)?;
                if !matches!(op, CmpOp::Eq | CmpOp::Ne)
                    && !matches!(self.vars[v].kind, VariableKind::Range { .. })
                {
                    self.errors.push(Error::OrderOnNonRange {
                        var: var.name.clone(),
                        op: op_text(*op).to_string(),
                        span: *span,
                    });
                    return None;
                }
                let value = self.value(v, value)?;
                Some(Cond::Cmp {
                    var: v,
                    op: lower_op(*op),
                    value,
                })
            }
            ast::Cond::In { var, values, .. } => {
                if let Some(&o) = self.object_index.get(&var.name) {
                    if matches!(self.objects[o].placement, Placement::Encoded { .. }) {
                        let mut alts = Vec::new();
                        let mut ok = true;
                        for v in values {
                            match self.cells_of(o, v) {
                                Some(cells) => alts.extend(
                                    cells.into_iter().map(|cell| Cond::At { object: o, cell }),
                                ),
                                None => ok = false,
                            }
                        }
                        return ok.then_some(Cond::Or(alts));
                    }
                }
                let v = self.var_for(var)?;
                let mut out = Vec::new();
                let mut ok = true;
                for value in values {
                    if let (Some(n), VariableKind::Cell { grid, .. }) =
                        (value_name(value), &self.vars[v].kind)
                    {
                        if let Some((sg, cells)) = self.sets.get(&n.name) {
                            if sg == grid {
                                out.extend(cells.iter().copied());
                                continue;
                            }
                        }
                    }
                    match self.value(v, value) {
                        Some(x) => out.push(x),
                        None => ok = false,
                    }
                }
                ok.then_some(Cond::In {
                    var: v,
                    values: out,
                })
            }
        }
    }

    /// `OBJECT = CELL` for an encoded object.
    fn object_at(
        &mut self,
        o: usize,
        name: &ast::Ident,
        op: CmpOp,
        value: &ast::ValueExpr,
        span: SourceSpan,
    ) -> Option<Cond> {
        if !matches!(op, CmpOp::Eq | CmpOp::Ne) {
            self.errors.push(Error::OrderOnNonRange {
                var: name.name.clone(),
                op: op_text(op).to_string(),
                span,
            });
            return None;
        }
        let g = self.objects[o].grid;
        let cell = match value {
            ast::ValueExpr::Coord(c) => match self.cell_at(g, c) {
                Ok(cell) => cell,
                Err(e) => {
                    self.errors.extend(e);
                    return None;
                }
            },
            ast::ValueExpr::Expr(e) => {
                match e.as_name().and_then(|n| self.landmarks.get(&n.name)) {
                    Some(&(lg, cell)) if lg == g => cell,
                    _ => {
                        let grid = &self.grids[g].grid;
                        self.errors.push(Error::ValueOutOfDomain {
                            var: name.name.clone(),
                            value: source_text(e),
                            domain: format!(
                                "a cell of grid `{}`: `(x, y)` or a landmark",
                                grid.name
                            ),
                            span: e.span,
                        });
                        return None;
                    }
                }
            }
        };
        let at = Cond::At { object: o, cell };
        Some(if op == CmpOp::Ne {
            Cond::Not(Box::new(at))
        } else {
            at
        })
    }

    /// The value index of `value` for variable `var`, or an error.
    fn value(&mut self, var: usize, value: &ast::ValueExpr) -> Option<Value> {
        let v = &self.vars[var];
        let out_of_domain = |shown: String, span: SourceSpan, l: &Self| Error::ValueOutOfDomain {
            var: l.vars[var].name.clone(),
            value: shown,
            domain: l.describe_domain(var),
            span,
        };
        match (&v.kind, value) {
            (VariableKind::Range { lo }, ast::ValueExpr::Expr(e)) => {
                let lo = *lo;
                let size = v.labels.len() as i64;
                if let Some(n) = e.as_name() {
                    if !self.env.has(&n.name) {
                        self.errors
                            .push(out_of_domain(n.name.clone(), e.span, self));
                        return None;
                    }
                }
                match self.env.int(e) {
                    Ok(i) if (lo..lo + size).contains(&i) => Some((i - lo) as Value),
                    Ok(i) => {
                        self.errors.push(out_of_domain(i.to_string(), e.span, self));
                        None
                    }
                    Err(err) => {
                        self.errors.extend(err);
                        None
                    }
                }
            }
            (VariableKind::Cell { grid, .. }, ast::ValueExpr::Coord(c)) => {
                let g = *grid;
                match self.cell_at(g, c) {
                    Ok(cell) => Some(cell),
                    Err(e) => {
                        self.errors.extend(e);
                        None
                    }
                }
            }
            (VariableKind::Cell { grid, .. }, ast::ValueExpr::Expr(e)) => {
                let g = *grid;
                let found = e.as_name().and_then(|n| {
                    self.var_names[var].get(&n.name).copied().or_else(|| {
                        match self.landmarks.get(&n.name) {
                            Some(&(lg, cell)) if lg == g => Some(cell),
                            _ => None,
                        }
                    })
                });
                if found.is_none() {
                    self.errors
                        .push(out_of_domain(source_text(e), e.span, self));
                }
                found
            }
            (VariableKind::Named, ast::ValueExpr::Expr(e)) => {
                let found = e
                    .as_name()
                    .and_then(|n| self.var_names[var].get(&n.name).copied());
                if found.is_none() {
                    self.errors
                        .push(out_of_domain(source_text(e), e.span, self));
                }
                found
            }
            (_, ast::ValueExpr::Coord(c)) => {
                self.errors
                    .push(out_of_domain("a cell".to_string(), c.span, self));
                None
            }
        }
    }

    /// The values of a variable, in words, for help texts.
    fn describe_domain(&self, var: usize) -> String {
        let v = &self.vars[var];
        match v.kind {
            VariableKind::Range { lo } => {
                format!("the integers {lo}..{}", lo + v.labels.len() as i64 - 1)
            }
            VariableKind::Named => format!("one of {}", quote_list(&v.labels)),
            VariableKind::Cell { grid, extras } => {
                let g = &self.grids[grid].grid;
                let marks: Vec<String> = g.landmarks.iter().flatten().cloned().collect();
                let mut s = format!("a cell of grid `{}` (`(x, y)`", g.name);
                if !marks.is_empty() {
                    s.push_str(&format!(" or a landmark: {}", quote_list(&marks)));
                }
                s.push(')');
                if extras > 0 {
                    let extra = &v.labels[v.labels.len() - extras..];
                    s.push_str(&format!(", or {}", quote_list(extra)));
                }
                s
            }
        }
    }

    // ------------------------------------------- rewards, goals and start

    /// The step reward, read before the actions: an outcome's reward is
    /// lowered to the step's whole reward.
    fn step_reward(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Reward(r) = item else { continue };
            if let Some((_, first)) = self.step_reward {
                self.errors.push(Error::DuplicateStatement {
                    what: "reward … per step".to_string(),
                    span: r.span,
                    first,
                });
                continue;
            }
            if let Some(v) = self.num(&r.value) {
                self.step_reward = Some((v, r.span));
            }
        }
    }

    fn rewards_goals_start(&mut self) {
        let file = self.file;
        for item in &file.items {
            match item {
                ast::Item::Limit(lim) => {
                    if let Some((_, first)) = self.time_limit {
                        self.errors.push(Error::DuplicateStatement {
                            what: "limit … steps".to_string(),
                            span: lim.span,
                            first,
                        });
                        continue;
                    }
                    match self.env.num(&lim.steps) {
                        Ok(n) if n >= 1.0 && n.fract() == 0.0 && n <= 1e15 => {
                            self.time_limit = Some((n as u64, lim.span));
                        }
                        Ok(n) => self.errors.push(Error::TimeLimit {
                            value: n.to_string(),
                            span: lim.steps.span,
                        }),
                        Err(e) => self.errors.extend(e),
                    }
                }
                ast::Item::Goal(ast::GoalDecl::Exit { reward, span }) => {
                    if let Some((_, first)) = self.exit_reward {
                        self.errors.push(Error::DuplicateStatement {
                            what: "goal exit".to_string(),
                            span: *span,
                            first,
                        });
                        continue;
                    }
                    if let Some(v) = self.num(reward) {
                        self.exit_reward = Some((v, *span));
                    }
                }
                ast::Item::Goal(ast::GoalDecl::When { cond, reward, span }) => {
                    let c = self.cond(cond);
                    let r = match reward {
                        Some(r) => self.num(r),
                        None => Some(0.0),
                    };
                    if let (Some(cond), Some(reward)) = (c, r) {
                        self.goals.push(Goal {
                            cond,
                            reward,
                            span: *span,
                        });
                    }
                }
                ast::Item::Start(s) => {
                    if let Some(first) = &self.start {
                        self.errors.push(Error::DuplicateStatement {
                            what: "start".to_string(),
                            span: s.span,
                            first: first.span,
                        });
                        continue;
                    }
                    let cond = match &s.cond {
                        Some(c) => self.cond(c),
                        None => Some(Cond::True),
                    };
                    if let Some(cond) = cond {
                        self.start = Some(Start { cond, span: s.span });
                    }
                }
                _ => {}
            }
        }
    }

    fn finish(&mut self) -> Model {
        Model {
            name: self.file.domain.name.clone(),
            vars: std::mem::take(&mut self.vars),
            grids: self.grids.drain(..).map(|g| g.grid).collect(),
            objects: std::mem::take(&mut self.objects),
            actions: std::mem::take(&mut self.actions),
            step_reward: self.step_reward.map_or(0.0, |r| r.0),
            goals: std::mem::take(&mut self.goals),
            exit_reward: self.exit_reward.map_or(0.0, |r| r.0),
            start: self.start.take().unwrap_or(Start {
                cond: Cond::True,
                span: self.file.domain.span,
            }),
            time_limit: self.time_limit.map(|t| t.0),
        }
    }
}

/// The name if a value is a bare name.
fn value_name(v: &ast::ValueExpr) -> Option<&ast::Ident> {
    match v {
        ast::ValueExpr::Expr(e) => e.as_name(),
        ast::ValueExpr::Coord(_) => None,
    }
}

fn first_name(names: &[ast::Ident]) -> &str {
    names.first().map_or("", |n| n.name.as_str())
}

/// The model's comparison for the one written.
fn lower_op(op: CmpOp) -> model::CmpOp {
    match op {
        CmpOp::Eq => model::CmpOp::Eq,
        CmpOp::Ne => model::CmpOp::Ne,
        CmpOp::Lt => model::CmpOp::Lt,
        CmpOp::Le => model::CmpOp::Le,
        CmpOp::Gt => model::CmpOp::Gt,
        CmpOp::Ge => model::CmpOp::Ge,
    }
}

/// The model's direction for the one written.
fn lower_dir(d: ast::Dir) -> model::Dir {
    match d {
        ast::Dir::North => model::Dir::North,
        ast::Dir::East => model::Dir::East,
        ast::Dir::South => model::Dir::South,
        ast::Dir::West => model::Dir::West,
    }
}

fn op_text(op: CmpOp) -> &'static str {
    match op {
        CmpOp::Eq => "=",
        CmpOp::Ne => "!=",
        CmpOp::Lt => "<",
        CmpOp::Le => "<=",
        CmpOp::Gt => ">",
        CmpOp::Ge => ">=",
    }
}

/// A short rendering of a value expression for messages.
fn source_text(e: &ast::Expr) -> String {
    match &e.kind {
        ast::ExprKind::Name(n) => n.name.clone(),
        ast::ExprKind::Num(v) => format!("{v}"),
        _ => "this expression".to_string(),
    }
}

/// `` `a`, `b`, `c` `` (at most eight, then `…`).
fn quote_list(names: &[String]) -> String {
    let mut parts: Vec<String> = names.iter().take(8).map(|n| format!("`{n}`")).collect();
    if names.len() > 8 {
        parts.push("…".to_string());
    }
    parts.join(", ")
}
