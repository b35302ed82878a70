//! Reading a grid's ASCII map: walls between cells, doors in the border, and
//! letters that mark landmark cells; or, in the compact form, one character
//! per cell and no walls.
//!
//! A `W x H` map has `2H+1` lines of `2W+1` characters. Odd lines are cell
//! rows: the cell `(x, y)` is at column `2x+1` (`.` or a letter) and column
//! `2x` holds the wall to its west (`|` or ` `). Even lines are borders:
//! column `2x+1` holds the wall to the north or south of a cell (`-` or ` `)
//! and even columns are corners (`+` or ` `). The first cell row is
//! `y = H-1`. A gap in the outer border is a door.

use miette::SourceSpan;

use crate::diagnostics::Error;
use crate::model::{Dir, Step};

/// What a map says: where each move leads, and the marked cells.
#[derive(Debug)]
pub struct Map {
    /// `steps[cell][dir]`, cell index `y * width + x`.
    pub steps: Vec<[Step; 4]>,
    /// `(letter, cell, span of the letter)`, in reading order.
    pub marks: Vec<(char, u32, SourceSpan)>,
}

/// Where moves lead in a grid with no map: no inner walls, a solid border.
pub fn open_grid(width: u32, height: u32) -> Vec<[Step; 4]> {
    let mut steps = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let mut s = [Step::Blocked; 4];
            if y + 1 < height {
                s[Dir::North.index()] = Step::Cell((y + 1) * width + x);
            }
            if x + 1 < width {
                s[Dir::East.index()] = Step::Cell(y * width + x + 1);
            }
            if y > 0 {
                s[Dir::South.index()] = Step::Cell((y - 1) * width + x);
            }
            if x > 0 {
                s[Dir::West.index()] = Step::Cell(y * width + x - 1);
            }
            steps.push(s);
        }
    }
    steps
}

/// Reads the map of grid `grid`; `base` is the byte offset of `text` in the
/// source file.
pub fn read_map(
    grid: &str,
    width: u32,
    height: u32,
    text: &str,
    base: usize,
) -> Result<Map, Vec<Error>> {
    let lines = map_lines(text);
    if lines.first().is_some_and(|(_, l)| is_compact(l)) {
        return read_compact(grid, width, height, &lines, base);
    }
    let whole = SourceSpan::from((base, text.len()));
    let expected_lines = 2 * height as usize + 1;
    if lines.len() != expected_lines {
        let span = match (lines.first(), lines.last()) {
            (Some(&(a, _)), Some(&(b, last))) => SourceSpan::from((base + a, b + last.len() - a)),
            _ => whole,
        };
        return Err(vec![Error::MapSize {
            grid: grid.to_string(),
            found: format!("{} lines", lines.len()),
            expected: format!("{expected_lines} lines"),
            width,
            height,
            span,
        }]);
    }
    let drawn = Drawn {
        grid,
        width,
        height,
        base,
        indent: indent_of(&lines),
        lines,
    };
    let chars = drawn.chars()?;
    let marks = drawn.marks(&chars)?;
    Ok(Map {
        steps: steps_of(&chars, width as usize, height as usize),
        marks,
    })
}

/// Whether the first line of a map is a row of cells, so that the map is
/// compact: a walled map starts with its top border, which has no `.` and
/// no letter.
pub fn is_compact(first: &str) -> bool {
    first.bytes().any(|b| b == b'.' || b.is_ascii_alphabetic())
}

/// Reads a compact map: `H` lines of `W` characters, one per cell (`.` or a
/// letter), the northmost row first, no inner walls and a solid border. The
/// indentation is the first line's.
fn read_compact(
    grid: &str,
    width: u32,
    height: u32,
    lines: &[(usize, &str)],
    base: usize,
) -> Result<Map, Vec<Error>> {
    let (w, h) = (width as usize, height as usize);
    let size = |found: String, expected: String, span: SourceSpan| Error::MapSize {
        grid: grid.to_string(),
        found,
        expected,
        width,
        height,
        span,
    };
    if lines.len() != h {
        let (a, _) = lines[0];
        let (b, last) = lines[lines.len() - 1];
        return Err(vec![size(
            format!("{} lines", lines.len()),
            format!("{h} lines (a compact map, one row of cells per line)"),
            SourceSpan::from((base + a, b + last.len() - a)),
        )]);
    }
    let first = lines[0].1;
    let indent = first.len() - first.trim_start_matches(' ').len();
    let malformed = |message: String, span: SourceSpan| Error::MalformedMap {
        grid: grid.to_string(),
        message,
        span,
    };
    let mut errors = Vec::new();
    let mut marks = Vec::new();
    for (r, &(start, line)) in lines.iter().enumerate() {
        let at = |col: usize, len: usize| SourceSpan::from((base + start + col, len));
        let head = &line[..indent.min(line.len())];
        if let Some(i) = head.find(|c| c != ' ') {
            let len = line[i..].chars().next().map_or(1, char::len_utf8);
            errors.push(malformed(
                format!(
                    "this line starts left of the map's first row (column {})",
                    indent + 1
                ),
                at(i, len),
            ));
            continue;
        }
        let body = line.get(indent..).unwrap_or("").trim_end_matches(' ');
        if let Some(i) = body.find(|c: char| c != '.' && !c.is_ascii_alphabetic()) {
            let len = body[i..].chars().next().map_or(1, char::len_utf8);
            let found = match &body[i..i + len] {
                " " => "a space".to_string(),
                c => format!("`{c}`"),
            };
            errors.push(malformed(
                format!("{found} in a compact map, one character per cell: write `.` or a letter"),
                at(indent + i, len),
            ));
            continue;
        }
        if body.len() != w {
            errors.push(size(
                format!("a row of {} characters", body.len()),
                format!("rows of {w} characters (one per cell)"),
                at(indent, body.len().max(1)),
            ));
            continue;
        }
        for (x, b) in body.bytes().enumerate() {
            if b.is_ascii_alphabetic() {
                let y = h - 1 - r;
                marks.push((b as char, (y * w + x) as u32, at(indent + x, 1)));
            }
        }
        if errors.len() >= 10 {
            break;
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok(Map {
        steps: open_grid(width, height),
        marks,
    })
}

/// The lines of a map's text with their byte offsets, each cut at its `#`
/// (a comment, as everywhere in a file), without surrounding blank lines.
fn map_lines(text: &str) -> Vec<(usize, &str)> {
    let mut lines: Vec<(usize, &str)> = Vec::new();
    let mut offset = 0;
    for raw in text.split_inclusive('\n') {
        let line = raw.trim_end_matches(['\n', '\r']);
        let line = line.find('#').map_or(line, |hash| &line[..hash]);
        lines.push((offset, line));
        offset += raw.len();
    }
    while lines.first().is_some_and(|(_, l)| l.trim().is_empty()) {
        lines.remove(0);
    }
    while lines.last().is_some_and(|(_, l)| l.trim().is_empty()) {
        lines.pop();
    }
    lines
}

/// The common indentation: the column of the first `+` of the top border.
fn indent_of(lines: &[(usize, &str)]) -> usize {
    let first = lines.first().map(|(_, l)| *l).unwrap_or("");
    match first.find('+') {
        Some(i) if first[..i].chars().all(|c| c == ' ') => i,
        _ => lines
            .iter()
            .map(|(_, l)| l.len() - l.trim_start_matches(' ').len())
            .min()
            .unwrap_or(0),
    }
}

/// A map of the right number of lines, being read.
struct Drawn<'t> {
    grid: &'t str,
    width: u32,
    height: u32,
    /// The byte offset of the map's text in the source file.
    base: usize,
    indent: usize,
    lines: Vec<(usize, &'t str)>,
}

impl Drawn<'_> {
    fn malformed(&self, message: String, span: SourceSpan) -> Error {
        Error::MalformedMap {
            grid: self.grid.to_string(),
            message,
            span,
        }
    }

    /// The characters of every line, from the indentation on and padded
    /// with spaces to `2W+1`; or the lines that cannot be read so.
    fn chars(&self) -> Result<Vec<Vec<u8>>, Vec<Error>> {
        let mut errors = Vec::new();
        let width_chars = 2 * self.width as usize + 1;
        let indent = self.indent;
        let mut grid_chars: Vec<Vec<u8>> = Vec::with_capacity(self.lines.len());
        for &(start, line) in &self.lines {
            let at = |col: usize, len: usize| SourceSpan::from((self.base + start + col, len));
            if let Some(i) = line.find(|c: char| !c.is_ascii() || c == '\t') {
                let len = line[i..].chars().next().map_or(1, char::len_utf8);
                errors.push(self.malformed(
                    "only ASCII characters and spaces (no tabs) may draw a map".to_string(),
                    at(i, len),
                ));
                grid_chars.push(Vec::new());
                continue;
            }
            let head = &line[..indent.min(line.len())];
            if let Some(i) = head.find(|c| c != ' ') {
                errors.push(self.malformed(
                    format!(
                        "this line starts left of the map's border (column {})",
                        indent + 1
                    ),
                    at(i, 1),
                ));
                grid_chars.push(Vec::new());
                continue;
            }
            let body = line.get(indent..).unwrap_or("").trim_end();
            if body.len() > width_chars {
                errors.push(Error::MapSize {
                    grid: self.grid.to_string(),
                    found: format!("a line of {} characters", body.len()),
                    expected: format!("{width_chars} characters"),
                    width: self.width,
                    height: self.height,
                    span: at(indent, body.len()),
                });
                grid_chars.push(Vec::new());
                continue;
            }
            let mut chars = body.as_bytes().to_vec();
            chars.resize(width_chars, b' ');
            grid_chars.push(chars);
        }
        if errors.is_empty() {
            Ok(grid_chars)
        } else {
            Err(errors)
        }
    }

    /// The marked cells, once every character is checked against its place
    /// (at most ten wrong ones are reported).
    fn marks(&self, chars: &[Vec<u8>]) -> Result<Vec<(char, u32, SourceSpan)>, Vec<Error>> {
        let (w, h) = (self.width as usize, self.height as usize);
        let span_of = |r: usize, c: usize| {
            SourceSpan::from((self.base + self.lines[r].0 + self.indent + c, 1))
        };
        let mut errors = Vec::new();
        let mut marks = Vec::new();
        for (r, row) in chars.iter().enumerate() {
            for (c, &b) in row.iter().enumerate() {
                let ok = match (r % 2, c % 2) {
                    (0, 1) => b == b'-' || b == b' ',
                    (0, _) => matches!(b, b'+' | b' ' | b'-' | b'|'),
                    (_, 0) => b == b'|' || b == b' ',
                    _ => b == b'.' || b.is_ascii_alphabetic(),
                };
                if ok {
                    if r % 2 == 1 && c % 2 == 1 && b.is_ascii_alphabetic() {
                        let (x, y) = (c / 2, h - 1 - r / 2);
                        marks.push((b as char, (y * w + x) as u32, span_of(r, c)));
                    }
                    continue;
                }
                errors.push(self.malformed(misplaced(b, r, c, h), span_of(r, c)));
                if errors.len() >= 10 {
                    return Err(errors);
                }
            }
        }
        if errors.is_empty() {
            Ok(marks)
        } else {
            Err(errors)
        }
    }
}

/// What is wrong with byte `b` at line `r`, column `c` of a map `h` cells
/// high.
fn misplaced(b: u8, r: usize, c: usize, h: usize) -> String {
    let found = if b == b' ' {
        "a space".to_string()
    } else {
        format!("`{}`", b as char)
    };
    match (r % 2, c % 2) {
        (0, 1) => {
            format!("{found} in a border line: over a cell write `-` (wall) or ` ` (open)")
        }
        (0, _) => format!("{found} at a corner: write `+` or ` `"),
        (_, 0) => format!("{found} between cells: write `|` (wall) or ` ` (open)"),
        _ => format!(
            "{found} where cell ({}, {}) belongs: write `.` or a letter",
            c / 2,
            h - 1 - r / 2
        ),
    }
}

/// Where each move leads, read from the walls and the gaps in the border.
fn steps_of(chars: &[Vec<u8>], w: usize, h: usize) -> Vec<[Step; 4]> {
    let ch = |r: usize, c: usize| chars[r][c];
    let index = |x: usize, y: usize| (y * w + x) as u32;
    let mut steps = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let (r, c) = (2 * (h - 1 - y) + 1, 2 * x + 1);
            let step = |wall: u8, outer: bool, next: u32| {
                if wall != b' ' {
                    Step::Blocked
                } else if outer {
                    Step::Door
                } else {
                    Step::Cell(next)
                }
            };
            let mut s = [Step::Blocked; 4];
            s[Dir::North.index()] = step(ch(r - 1, c), r - 1 == 0, index(x, (y + 1).min(h - 1)));
            s[Dir::South.index()] =
                step(ch(r + 1, c), r + 1 == 2 * h, index(x, y.saturating_sub(1)));
            s[Dir::East.index()] = step(ch(r, c + 1), c + 1 == 2 * w, index((x + 1).min(w - 1), y));
            s[Dir::West.index()] = step(ch(r, c - 1), c - 1 == 0, index(x.saturating_sub(1), y));
            steps.push(s);
        }
    }
    steps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walls_doors_and_marks() {
        let text = "\n  +-+ +\n  |A|.\n  +-+-+\n";
        let map = read_map("g", 2, 1, text, 0).unwrap();
        // Cell (0,0): wall east, wall north, wall south, wall west.
        assert_eq!(map.steps[0], [Step::Blocked; 4]);
        // Cell (1,0): door north, door east (trailing space), wall south, wall west.
        assert_eq!(
            map.steps[1],
            [Step::Door, Step::Door, Step::Blocked, Step::Blocked]
        );
        assert_eq!(map.marks.len(), 1);
        assert_eq!(map.marks[0].0, 'A');
    }

    #[test]
    fn compact_rows_are_cells() {
        let text = "\n    SF\n    HG\n";
        let map = read_map("g", 2, 2, text, 0).unwrap();
        assert_eq!(map.steps, open_grid(2, 2));
        let letters: Vec<(char, u32)> = map.marks.iter().map(|m| (m.0, m.1)).collect();
        assert_eq!(letters, [('S', 2), ('F', 3), ('H', 0), ('G', 1)]);
        // A row of the wrong width, and a character that is no cell.
        assert!(read_map("g", 2, 2, "SFF\nHG\n", 0).is_err());
        assert!(read_map("g", 2, 2, "S-\nHG\n", 0).is_err());
    }

    #[test]
    fn open_grid_has_solid_border() {
        let steps = open_grid(2, 2);
        assert_eq!(steps[0][Dir::North.index()], Step::Cell(2));
        assert_eq!(steps[0][Dir::South.index()], Step::Blocked);
        assert_eq!(steps[3][Dir::West.index()], Step::Cell(2));
    }
}
