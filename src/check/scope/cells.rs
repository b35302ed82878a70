//! `cell NAME = [GRID] (x, y)` and `cell NAME = [GRID] LETTER`: a landmark
//! (one cell), or a cell set (every cell a map letter marks); and every
//! letter drawn in a map is bound by some `cell`.

use super::{NameKind, Resolver};
use crate::check::expr::Errs;
use crate::diagnostics::Error;
use crate::model::CellSet;
use crate::syntax::ast;

impl Resolver<'_> {
    pub(super) fn cells(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Cell(c) = item else { continue };
            match self.cell_decl(c) {
                Ok((g, cells)) if cells.len() > 1 => {
                    if !self.declare(&c.name, NameKind::Cell) {
                        continue;
                    }
                    self.scope
                        .sets
                        .insert(c.name.name.clone(), (g, cells.clone()));
                    self.scope.grids[g].sets.push(CellSet {
                        name: c.name.name.clone(),
                        cells,
                    });
                }
                Ok((g, cells)) => self.landmark(c, g, cells[0]),
                Err(e) => {
                    self.errors.extend(e);
                    // Keep the name, so later uses do not cascade.
                    self.declare(&c.name, NameKind::Cell);
                }
            }
        }
        for (g, marks) in self.marks.iter().enumerate() {
            for &(letter, _, span) in marks {
                if !self.bound_marks.contains(&(g, letter)) {
                    self.errors.push(Error::UnboundMark { letter, span });
                }
            }
        }
    }

    /// Names `cell` of grid `g` as a landmark, unless another has it.
    fn landmark(&mut self, c: &ast::CellDecl, g: usize, cell: u32) {
        if !self.declare(&c.name, NameKind::Cell) {
            return;
        }
        let grid = &mut self.scope.grids[g];
        if let Some(other) = &grid.landmarks[cell as usize] {
            let first = self.scope.names.get(other).map_or(c.name.span, |n| n.1);
            let (x, y) = grid.coords(cell);
            self.errors.push(Error::SharedCell {
                cell: format!("({x}, {y})"),
                span: c.name.span,
                first,
            });
            return;
        }
        grid.landmarks[cell as usize] = Some(c.name.name.clone());
        self.scope.landmarks.insert(c.name.name.clone(), (g, cell));
    }

    /// The grid and cells a `cell` statement names: one cell, or every cell
    /// its map letter marks.
    fn cell_decl(&mut self, c: &ast::CellDecl) -> Result<(usize, Vec<u32>), Errs> {
        let grid = match &c.grid {
            Some(name) => Some(self.scope.grid_named(name).map_err(|e| vec![e])?),
            None => None,
        };
        match &c.at {
            ast::CellRef::Coord(coord) => {
                let g = match grid {
                    Some(g) => g,
                    None => self.scope.only_grid(c.span).map_err(|e| vec![e])?,
                };
                Ok((g, vec![self.scope.cell_at(g, coord)?]))
            }
            ast::CellRef::Mark(letter) => self.marked(c, grid, letter),
        }
    }

    /// The cells the map letter `letter` marks, in grid `grid` if the
    /// statement names one.
    fn marked(
        &mut self,
        c: &ast::CellDecl,
        grid: Option<usize>,
        letter: &ast::Ident,
    ) -> Result<(usize, Vec<u32>), Errs> {
        let mut chars = letter.name.chars();
        let (Some(ch), None) = (chars.next(), chars.next()) else {
            let help = if self.scope.grids.iter().any(|g| g.name == letter.name) {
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
            .marks
            .iter()
            .enumerate()
            .filter(|(g, _)| grid.is_none_or(|want| want == *g))
            .flat_map(|(g, marks)| {
                marks
                    .iter()
                    .filter(move |m| m.0 == ch)
                    .map(move |m| (g, m.1))
            })
            .collect();
        let unread = (0..self.unread_maps.len())
            .any(|g| self.unread_maps[g] && grid.is_none_or(|want| want == g));
        match found.as_slice() {
            // A map that could not be read was reported; its letters are unknown.
            [] if unread => Err(Vec::new()),
            [] => Err(vec![Error::UnknownName {
                kind: "map letter".to_string(),
                name: letter.name.clone(),
                span: letter.span,
                help: format!(
                    "no map marks a cell with `{ch}`; draw it in the map, or give coordinates"
                ),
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
