//! A state drawn as text (`render_mode="ansi"`): each grid as its map in
//! the `.dom` file draws it, north at the top, walls and doors from the
//! grid's moves, the objects on their cells (a capital letter of the name
//! each, `*` for several on one cell), the landmarks (a one-letter name as
//! it is, a longer one by its initial in lower case) and the cells of a
//! cell set (the set's initial in lower case), then a legend and the values
//! of the variables that are not an object's cell.

use std::fmt::Write as _;

use porl::model::{Compiled, Dir, Placement, State, Step};

/// One letter per object, distinct: a letter of its name, in capitals.
fn letters(names: &[&str]) -> Vec<char> {
    let mut taken: Vec<char> = Vec::new();
    for name in names {
        let pick = name
            .chars()
            .filter(|c| c.is_ascii_alphanumeric())
            .map(|c| c.to_ascii_uppercase())
            .chain('A'..='Z')
            .chain('0'..='9')
            .find(|c| !taken.contains(c))
            .unwrap_or('?');
        taken.push(pick);
    }
    taken
}

/// The lower-case initial of a name.
fn initial(name: &str) -> char {
    name.chars().next().map_or('.', |c| c.to_ascii_lowercase())
}

/// A landmark's mark: its name when it is one character, else its initial.
fn mark(name: &str) -> char {
    let mut chars = name.chars();
    match (chars.next(), chars.next()) {
        (Some(c), None) => c,
        _ => initial(name),
    }
}

pub fn draw(cm: &Compiled, state: State) -> String {
    let m = &cm.model;
    let names: Vec<&str> = m.objects.iter().map(|o| o.name.as_str()).collect();
    let letter = letters(&names);
    let cells: Vec<Option<u32>> = (0..m.objects.len()).map(|o| cm.cell(o, state)).collect();
    let mut out = String::new();
    for (g, grid) in m.grids.iter().enumerate() {
        if m.grids.len() > 1 {
            let _ = writeln!(out, "{}", grid.name);
        }
        let (w, h) = (grid.width, grid.height);
        let at = |x: u32, y: u32| y * w + x;
        let step = |x: u32, y: u32, d: Dir| grid.steps[at(x, y) as usize][d.index()];
        let wall = |s: Step, c: char| if matches!(s, Step::Blocked) { c } else { ' ' };
        let mut line = String::from("+");
        for x in 0..w {
            line.push(wall(step(x, h - 1, Dir::North), '-'));
            line.push('+');
        }
        let _ = writeln!(out, "{line}");
        for y in (0..h).rev() {
            let mut line = String::new();
            line.push(wall(step(0, y, Dir::West), '|'));
            for x in 0..w {
                let c = at(x, y);
                let here: Vec<usize> = (0..m.objects.len())
                    .filter(|&o| m.objects[o].grid == g && cells[o] == Some(c))
                    .collect();
                let ch = match here.as_slice() {
                    [o] => letter[*o],
                    [] => match &grid.landmarks[c as usize] {
                        Some(name) => mark(name),
                        None => grid
                            .sets
                            .iter()
                            .find(|set| set.cells.binary_search(&c).is_ok())
                            .map_or('.', |set| initial(&set.name)),
                    },
                    _ => '*',
                };
                line.push(ch);
                line.push(wall(step(x, y, Dir::East), '|'));
            }
            let _ = writeln!(out, "{line}");
            let mut line = String::from("+");
            for x in 0..w {
                line.push(wall(step(x, y, Dir::South), '-'));
                line.push('+');
            }
            let _ = writeln!(out, "{line}");
        }
    }
    // What the letters of the map stand for: landmarks of more than one
    // character and cell sets, then the objects, then every variable that
    // is not an object's cell.
    let mut keys: Vec<String> = Vec::new();
    for grid in &m.grids {
        for name in grid.landmarks.iter().flatten() {
            let key = format!("{} {name}", mark(name));
            if name.chars().count() > 1 && !keys.contains(&key) {
                keys.push(key);
            }
        }
        for set in &grid.sets {
            let key = format!("{} {}", initial(&set.name), set.name);
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
    }
    if !keys.is_empty() {
        let _ = writeln!(out, "{}", keys.join(", "));
    }
    let mut object_vars = Vec::new();
    for (o, obj) in m.objects.iter().enumerate() {
        let grid = &m.grids[obj.grid];
        let place = match (cells[o], &obj.placement) {
            (Some(c), _) => match &grid.landmarks[c as usize] {
                Some(name) => name.clone(),
                None => {
                    let (x, y) = grid.coords(c);
                    format!("({x},{y})")
                }
            },
            (None, Placement::CellVar { var }) => {
                m.label(*var, cm.space.get(state, *var)).to_string()
            }
            (None, Placement::Encoded { .. }) => "off the grid".to_string(),
        };
        match &obj.placement {
            Placement::CellVar { var } => object_vars.push(*var),
            Placement::Encoded { vars, .. } => object_vars.extend(vars.iter().copied()),
        }
        let _ = writeln!(out, "{} {} at {place}", letter[o], obj.name);
    }
    let rest: Vec<String> = (0..cm.num_vars())
        .filter(|i| !object_vars.contains(i))
        .map(|i| {
            format!(
                "{} = {}",
                m.vars[i].name,
                m.label(i, cm.space.get(state, i))
            )
        })
        .collect();
    if !rest.is_empty() {
        let _ = writeln!(out, "{}", rest.join(", "));
    }
    out
}
