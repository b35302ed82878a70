//! `grid NAME W x H`, with its map (read by `map`): the grids, and the
//! lookups of a grid and of a cell in one that resolution and lowering
//! share.

use miette::SourceSpan;

use super::{map, NameKind, Resolver, Scope};
use crate::check::expr::Errs;
use crate::check::{group, MAX_CELLS};
use crate::diagnostics::Error;
use crate::model::Grid;
use crate::syntax::ast;

impl Resolver<'_> {
    pub(super) fn grids(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Grid(g) = item else { continue };
            let size = (self.scope.env.int(&g.width), self.scope.env.int(&g.height));
            let (width, height) = match size {
                (Ok(w), Ok(h)) => (w, h),
                (w, h) => {
                    self.errors.extend(w.err().unwrap_or_default());
                    self.errors.extend(h.err().unwrap_or_default());
                    continue;
                }
            };
            let size_span = || {
                let start = g.width.span.offset();
                let end = g.height.span.offset() + g.height.span.len();
                SourceSpan::from((start, end - start))
            };
            if !(1..=1000).contains(&width) || !(1..=1000).contains(&height) {
                self.errors.push(Error::GridSize {
                    width,
                    height,
                    span: size_span(),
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
                self.errors.push(Error::TooManyCells {
                    total: group(u128::from(self.cells)),
                    limit: group(u128::from(MAX_CELLS)),
                    span: size_span(),
                });
                continue;
            }
            self.cells += cells;
            let (width, height) = (width as u32, height as u32);
            let mut unread = false;
            let (steps, marks) = match &g.map {
                None => (map::open_grid(width, height), Vec::new()),
                Some(m) => {
                    match map::read_map(&g.name.name, width, height, &m.text, m.span.offset()) {
                        Ok(map) => (map.steps, map.marks),
                        Err(es) => {
                            self.errors.extend(es);
                            unread = true;
                            (map::open_grid(width, height), Vec::new())
                        }
                    }
                }
            };
            self.unread_maps.push(unread);
            self.scope.grids.push(Grid {
                name: g.name.name.clone(),
                width,
                height,
                steps,
                landmarks: vec![None; (width * height) as usize],
                sets: Vec::new(),
                span: g.name.span,
            });
            self.marks.push(marks);
        }
    }
}

impl Scope {
    /// The grid a name refers to, or an error.
    pub(super) fn grid_named(&self, name: &ast::Ident) -> Result<usize, Error> {
        self.grids
            .iter()
            .position(|g| g.name == name.name)
            .ok_or_else(|| {
                let names: Vec<String> = self.grids.iter().map(|g| g.name.clone()).collect();
                self.unknown(
                    "grid",
                    name,
                    names.iter(),
                    "declare it with `grid NAME W x H`",
                )
            })
    }

    /// The cell `(x, y)` of grid `g`, or an error.
    pub(in crate::check) fn cell_at(&self, g: usize, coord: &ast::Coord) -> Result<u32, Errs> {
        let x = self.env.int(&coord.x)?;
        let y = self.env.int(&coord.y)?;
        let grid = &self.grids[g];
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

    /// The grid to use when a statement does not name one.
    pub(super) fn only_grid(&self, span: SourceSpan) -> Result<usize, Error> {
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
}
