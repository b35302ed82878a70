//! The n-room family (Hengst's §4.1: "n rooms of size 5 by 5", `100n` flat
//! against `400 + 8n` decomposed) is written in the (room, position)
//! representation of maze (e).

use std::fmt::Write;

use crate::error::Error;

/// Side of a room, in cells.
pub const ROOM: u32 = 5;

/// The largest grid side the language accepts, in cells.
const MAX_CELLS: u32 = 1000;

/// How `n` rooms are laid out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RoomsLayout {
    /// Rooms across (east-west).
    pub cols: u32,
    /// Rooms up (north-south).
    pub rows: u32,
    /// The rooms in doorway order, as (room column, room row).
    pub order: Vec<(u32, u32)>,
    /// Whether the last room also opens into the first (a ring).
    pub ring: bool,
}

/// No rooms: the family starts at one.
fn empty() -> Error {
    Error::Generate {
        what: "the number of rooms must be at least 1".to_string(),
        help: "ask for `porl generate rooms N` with N >= 1".to_string(),
    }
}

/// `n` rooms whose grid would be wider than a grid may be.
fn too_large(n: u32, cols: u32, rows: u32) -> Error {
    Error::Generate {
        what: format!(
            "{n} rooms do not fit: the nearest-to-square grid of rooms is {cols} x {rows}, \
             {} x {} cells, and a grid side may be at most {MAX_CELLS} cells",
            cols * ROOM,
            rows * ROOM
        ),
        help: "choose an n with a divisor near its square root, or fewer rooms".to_string(),
    }
}

/// The layout of `n` rooms: a grid of `rows × cols` rooms, as close to
/// square as `n`'s divisors allow (`rows <= cols`). When the grid has a
/// cycle through every room (n even, at least two rows) the doorways make a
/// ring; otherwise they make a snake path, row by row.
pub fn rooms_layout(n: u32) -> Result<RoomsLayout, Error> {
    if n == 0 {
        return Err(empty());
    }
    let rows = (1..=n)
        .take_while(|&r| u64::from(r) * u64::from(r) <= u64::from(n))
        .filter(|&r| n.is_multiple_of(r))
        .last()
        .unwrap_or(1);
    let cols = n / rows;
    if cols * ROOM > MAX_CELLS {
        return Err(too_large(n, cols, rows));
    }
    if rows >= 2 && n.is_multiple_of(2) {
        // A Hamiltonian cycle on a grid with an even side: go up the first
        // line, then snake back through the others. Build it with the even
        // side as "rows" and transpose if needed.
        let (r, c, transpose) = if rows.is_multiple_of(2) {
            (rows, cols, false)
        } else {
            (cols, rows, true)
        };
        let mut order: Vec<(u32, u32)> = (0..r).map(|t| (0, t)).collect();
        for t in (0..r).rev() {
            if (r - 1 - t).is_multiple_of(2) {
                order.extend((1..c).map(|k| (k, t)));
            } else {
                order.extend((1..c).rev().map(|k| (k, t)));
            }
        }
        if transpose {
            order.iter_mut().for_each(|p| *p = (p.1, p.0));
        }
        Ok(RoomsLayout {
            cols,
            rows,
            order,
            ring: true,
        })
    } else {
        let mut order = Vec::with_capacity(n as usize);
        for t in 0..rows {
            if t.is_multiple_of(2) {
                order.extend((0..cols).map(|k| (k, t)));
            } else {
                order.extend((0..cols).rev().map(|k| (k, t)));
            }
        }
        Ok(RoomsLayout {
            cols,
            rows,
            order,
            ring: false,
        })
    }
}

/// A cell, `(x, y)`.
type Cell = (u32, u32);

/// The doorways of a layout, in cells: `east` holds `(x, y)` with an opening
/// between `(x, y)` and `(x + 1, y)`; `north` holds `(x, y)` with an opening
/// between `(x, y)` and `(x, y + 1)`.
///
/// Every doorway sits at a corner of both rooms it joins. East-west doorways
/// alternate between the rooms' top and bottom rows, north-south ones
/// between their west and east columns, so that every door is one of the
/// four corner positions 0, 4, 20 and 24, and each direction uses two of
/// them.
fn doorways(layout: &RoomsLayout) -> (Vec<Cell>, Vec<Cell>) {
    let mut east = Vec::new();
    let mut north = Vec::new();
    let n = layout.order.len();
    let links = if layout.ring { n } else { n.saturating_sub(1) };
    for k in 0..links {
        let (a, b) = (layout.order[k], layout.order[(k + 1) % n]);
        if a.1 == b.1 {
            // Side by side: an opening in the wall east of the western room.
            let west = a.0.min(b.0);
            let y = a.1 * ROOM
                + if east.len().is_multiple_of(2) {
                    ROOM - 1
                } else {
                    0
                };
            east.push((west * ROOM + ROOM - 1, y));
        } else {
            let south = a.1.min(b.1);
            let x = a.0 * ROOM
                + if north.len().is_multiple_of(2) {
                    0
                } else {
                    ROOM - 1
                };
            north.push((x, south * ROOM + ROOM - 1));
        }
    }
    (east, north)
}

/// The map of a layout, in the language's wall notation. The goal is a door
/// in the north wall above the top-left cell.
fn rooms_map(layout: &RoomsLayout) -> String {
    let w = layout.cols * ROOM;
    let h = layout.rows * ROOM;
    let (east, north) = doorways(layout);
    let east: std::collections::HashSet<(u32, u32)> = east.into_iter().collect();
    let north: std::collections::HashSet<(u32, u32)> = north.into_iter().collect();
    let wall_east =
        |x: u32, y: u32| x + 1 == w || ((x + 1).is_multiple_of(ROOM) && !east.contains(&(x, y)));
    let wall_north = |x: u32, y: u32| {
        if y + 1 == h {
            x != 0 // the goal door
        } else {
            (y + 1).is_multiple_of(ROOM) && !north.contains(&(x, y))
        }
    };
    let mut out = String::with_capacity(((2 * w + 4) * (2 * h + 1)) as usize);
    let border = |out: &mut String, y: Option<u32>| {
        out.push_str("  +");
        for x in 0..w {
            let wall = match y {
                Some(y) => wall_north(x, y),
                None => true, // the south outer wall
            };
            out.push(if wall { '-' } else { ' ' });
            out.push('+');
        }
        out.push('\n');
    };
    border(&mut out, Some(h - 1));
    for y in (0..h).rev() {
        out.push_str("  |");
        for x in 0..w {
            out.push('.');
            out.push(if wall_east(x, y) { '|' } else { ' ' });
        }
        out.push('\n');
        if y > 0 {
            border(&mut out, Some(y - 1));
        } else {
            border(&mut out, None);
        }
    }
    out
}

/// The `.dom` text of the n-room problem: `n` rooms of 5×5 in the (room,
/// position) representation, the one-room dynamics (80% as intended, 20%
/// stay, −1 a step, start anywhere) and one goal door.
pub fn rooms_domain(n: u32) -> Result<String, Error> {
    let layout = rooms_layout(n)?;
    let mut s = String::new();
    let shape = if layout.ring {
        "a ring through every room"
    } else if n == 1 {
        "no inner doorways"
    } else {
        "a snake path through the rooms, row by row"
    };
    let _ = writeln!(
        s,
        "# The n-room problem for n = {n} (generated by `porl generate rooms {n}`).\n\
         #\n\
         # Hengst, \"Partial order hierarchical reinforcement learning\", section 4.1:\n\
         # \"The total memory requirements for n rooms of size 5 by 5 is 100n for\n\
         # the original problem and only 400 + 8n for one decomposed\". The rooms\n\
         # form a grid of {c} x {r} rooms ({w} x {h} cells) whose doorways make\n\
         # {shape}. Every doorway sits at a corner of both rooms it joins, so\n\
         # every door is one of the room positions 0, 4, 20, 24. The goal is the door\n\
         # north of the top-left cell (position 20 of room {top_left}).\n\
         #\n\
         # The agent's cell is encoded as its position in the room (pos, 0..24)\n\
         # and the room (room = room column + {c} x room row). Dynamics as in the\n\
         # one-room problem: 80% as intended, 20% stay, -1 a step, start anywhere.",
        c = layout.cols,
        r = layout.rows,
        w = layout.cols * ROOM,
        h = layout.rows * ROOM,
        top_left = layout.cols * (layout.rows - 1),
    );
    let _ = writeln!(s, "domain rooms_{n}\n");
    let _ = writeln!(s, "const slip = 0.2\n");
    let _ = writeln!(
        s,
        "grid maze {} x {} {{",
        layout.cols * ROOM,
        layout.rows * ROOM
    );
    s.push_str(&rooms_map(&layout));
    s.push_str("}\n\n");
    let _ = writeln!(s, "var pos : 0..{}", ROOM * ROOM - 1);
    let _ = writeln!(s, "var room : 0..{}\n", n - 1);
    let _ = writeln!(
        s,
        "object agent on maze : pos = col % {ROOM} + {ROOM} * (row % {ROOM}), room = col / {ROOM} + {} * (row / {ROOM})\n",
        layout.cols
    );
    s.push_str("move agent : north south east west slip stay slip\n\n");
    s.push_str("reward -1 per step\n");
    s.push_str("goal exit reward 0\n\n");
    s.push_str("start uniform\n");
    Ok(super::canonical(&format!("rooms_{n}.dom"), s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_near_square_and_visit_every_room_once() {
        for n in [1, 2, 3, 4, 6, 7, 8, 9, 12, 15, 16, 18, 1024] {
            let l = rooms_layout(n).unwrap();
            assert_eq!(l.cols * l.rows, n);
            assert!(l.rows <= l.cols);
            let mut seen = l.order.clone();
            seen.sort();
            seen.dedup();
            assert_eq!(seen.len(), n as usize, "n = {n}");
            // Consecutive rooms are neighbours, and so are the ends of a ring.
            let adjacent =
                |a: (u32, u32), b: (u32, u32)| a.0.abs_diff(b.0) + a.1.abs_diff(b.1) == 1;
            for w in l.order.windows(2) {
                assert!(adjacent(w[0], w[1]), "n = {n}: {:?}", w);
            }
            if l.ring {
                assert!(adjacent(l.order[0], l.order[n as usize - 1]), "n = {n}");
            }
        }
        assert!(rooms_layout(16).unwrap().ring);
        assert!(!rooms_layout(9).unwrap().ring);
        assert!(matches!(rooms_layout(0), Err(Error::Generate { .. })));
        assert!(matches!(
            rooms_layout(211),
            Err(Error::Generate { what, .. }) if what.contains("211 rooms do not fit")
        ));
    }

    #[test]
    fn doorways_use_both_corners_in_each_direction() {
        let (east, north) = doorways(&rooms_layout(16).unwrap());
        assert_eq!(east.len() + north.len(), 16);
        assert!(east.iter().any(|&(_, y)| y.is_multiple_of(ROOM)));
        assert!(east.iter().any(|&(_, y)| y % ROOM == ROOM - 1));
        assert!(north.iter().any(|&(x, _)| x.is_multiple_of(ROOM)));
        assert!(north.iter().any(|&(x, _)| x % ROOM == ROOM - 1));
    }
}
