//! Pictures of a domain's grids as SVG (`porl draw`): walls, doors and
//! landmarks, the hierarchy laid over them, and a policy's greedy action per
//! cell when one is given.
//!
//! **Panels.** One panel per object on each grid (a grid without objects gets
//! one bare panel), stacked top to bottom, each with its title and legend.
//! Breakfast's kitchen has three: the bowl, the milk and the cereal.
//!
//! **Regions.** A cell stands for the values the object's variables take
//! there: one value for a cell variable, a code such as `(x, y)` or
//! `(pos, room)` for an encoded object. Its colour is the tuple of those
//! values' regions, so the four rooms of maze (a) are four colours (its
//! `x` region times its `y` region). Up to twelve tuples get a colour each;
//! beyond that neighbouring tuples get different colours, and a dashed line
//! marks every border between two tuples that no wall already shows.
//!
//! **Marks.** An exit `(v, a, C)` of one of the object's variables is a
//! grey bar inside the edge of every cell where the variable is `v`, on the
//! side the object's move `a` goes, or a grey dot for a rule action. Exits
//! through other objects' moves are counted in the legend, not drawn.
//! A multi-tasking action is marked at the cell of its targets: a magenta
//! triangle on the edge its exit move crosses, or a magenta diamond for
//! any other exit action. Every mark has a `<title>` naming what it
//! marks, for a viewer that shows tooltips.
//!
//! **Policy.** With a [`PolicyOverlay`], each cell shows what the policy
//! does first from the state that puts the object there and every other
//! variable at the overlay's context: an arrow for a move of this object, a
//! small labelled glyph for any other action (another object's move, a
//! rule), a ring for a goal state, a cross where no multi-tasking action is
//! available.
//!
//! The library never prints: [`draw_svg`] returns the document as text.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use svg::node::element::{Circle, Group, Line, Path, Polygon, Rectangle, Text, Title};
use svg::Document;

use super::{render_mta, render_values};
use crate::context::Context;
use crate::decompose::{ChangedSet, Hierarchy};
use crate::error::Error;
use crate::model::{ActionKind, Compiled, Dir, Grid, Placement, State, Step, Value, VariableKind};
use crate::solve::policy::Next;
use crate::solve::HierarchicalPolicy;

/// The side of a cell, in pixels.
const CELL: f64 = 32.0;
/// Around a panel and between its parts.
const MARGIN: f64 = 24.0;
const TITLE_SIZE: f64 = 17.0;
const TEXT_SIZE: f64 = 13.0;
/// One line of the subtitle or the legend.
const LINE: f64 = 19.0;
/// An estimate of a character's width, as a fraction of the font size.
const CHAR_WIDTH: f64 = 0.6;
/// Legend lines are wrapped at this many characters.
const WRAP: usize = 56;
const FONT: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";

const WALL: &str = "#1f1f1f";
const DOOR: &str = "#1a9850";
const EXIT: &str = "#4d4d4d";
const MTA: &str = "#c51b7d";
const ARROW: &str = "#111111";
const NO_REGION: &str = "#e0e0e0";

/// Light fills, distinguishable from each other and under black marks
/// (ColorBrewer's Set3 and Pastel1, reordered so that the first few differ
/// most).
const PALETTE: [&str; 12] = [
    "#8dd3c7", "#fdb462", "#bebada", "#b3de69", "#fccde5", "#80b1d3", "#ffffb3", "#fb8072",
    "#ccebc5", "#d9d9d9", "#bc80bd", "#ffed6f",
];

/// At most this many region tuples are listed one by one in a legend.
const LISTED_TUPLES: usize = 16;

/// A policy to draw, and the values of the variables a panel does not set.
#[derive(Clone, Copy, Debug)]
pub struct PolicyOverlay<'a> {
    pub policy: &'a HierarchicalPolicy,
    /// Every variable's value; a panel replaces its object's own.
    pub context: State,
}

/// What an action does, seen from one panel's object.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// Moves this panel's object.
    Own(Dir),
    /// Moves another object.
    OtherMove,
    /// A rule.
    Rule,
}

fn kind(cm: &Compiled, action: usize, object: usize) -> Kind {
    match cm.model.actions[action].kind {
        ActionKind::Move { object: o, dir, .. } if o == object => Kind::Own(dir),
        ActionKind::Move { .. } => Kind::OtherMove,
        ActionKind::Rule { .. } => Kind::Rule,
    }
}

/// An object's variables and, per cell, the values they take there.
struct Piece {
    object: usize,
    vars: Vec<usize>,
    codes: Vec<Vec<Value>>,
}

impl Piece {
    fn new(cm: &Compiled, object: usize) -> Piece {
        let o = &cm.model.objects[object];
        let cells = cm.model.grids[o.grid].cells();
        match &o.placement {
            Placement::CellVar { var } => Piece {
                object,
                vars: vec![*var],
                codes: (0..cells).map(|c| vec![c]).collect(),
            },
            Placement::Encoded { vars, codes } => Piece {
                object,
                vars: vars.clone(),
                codes: codes.clone(),
            },
        }
    }

    /// The cell where the object's variables take these values of all
    /// the variables, if any.
    fn cell_of(&self, values: &[Value]) -> Option<u32> {
        self.codes
            .iter()
            .position(|code| self.vars.iter().zip(code).all(|(&v, &c)| values[v] == c))
            .map(|c| c as u32)
    }

    /// `state` with the object on `cell`.
    fn place(&self, cm: &Compiled, state: State, cell: u32) -> State {
        let mut s = state;
        for (&v, &c) in self.vars.iter().zip(&self.codes[cell as usize]) {
            s = cm.space.set(s, v, c);
        }
        s
    }
}

/// A short mark in the legend, drawn in a 20 × 14 box.
#[derive(Clone, Debug)]
enum Swatch {
    Fill(&'static str),
    Wall,
    Door,
    Border,
    Landmark(String),
    ExitBar,
    ExitDot,
    MtaTriangle,
    MtaDiamond,
    Arrow,
    Glyph(String),
    Goal,
    NoAction,
    /// A heading: text only, in bold.
    Heading,
    /// Text only.
    None,
}

/// The picture of every grid of `cm` with the hierarchy `h` over it, and
/// the policy when given, as one SVG document.
pub fn draw_svg(
    cm: &Compiled,
    h: &Hierarchy,
    overlay: Option<&PolicyOverlay<'_>>,
) -> Result<String, Error> {
    let m = &cm.model;
    if m.grids.is_empty() {
        return Err(Error::NoGrid {
            domain: m.name.clone(),
        });
    }
    let codes = glyph_codes(cm);
    let mut panels = Vec::new();
    for g in 0..m.grids.len() {
        let objects: Vec<usize> = (0..m.objects.len())
            .filter(|&o| m.objects[o].grid == g)
            .collect();
        if objects.is_empty() {
            panels.push((g, None));
        }
        panels.extend(objects.into_iter().map(|o| (g, Some(o))));
    }
    let mut doc_children = Vec::new();
    let mut top = 0.0;
    let mut width: f64 = 0.0;
    for (k, &(g, o)) in panels.iter().enumerate() {
        let piece = o.map(|o| Piece::new(cm, o));
        let (group, w, hgt) = draw_panel(cm, h, overlay, &codes, k, g, piece.as_ref());
        doc_children.push(group.set("transform", format!("translate(0 {})", r(top))));
        top += hgt;
        width = width.max(w);
    }
    let mut doc = Document::new()
        .set("width", r(width))
        .set("height", r(top))
        .set("viewBox", format!("0 0 {} {}", r(width), r(top)))
        .set("font-family", FONT)
        .add(Title::new(format!("porl draw: {}", m.name)))
        .add(
            Rectangle::new()
                .set("width", r(width))
                .set("height", r(top))
                .set("fill", "#ffffff"),
        );
    for c in doc_children {
        doc = doc.add(c);
    }
    let mut text = doc.to_string();
    text.push('\n');
    Ok(text)
}

/// The values of `pairs` (`variable`, `value label`) laid over a state to
/// draw a policy in: the first start state that agrees with them, else the
/// first start state with them laid over it, else each other variable's
/// first value (an encoded object on its first cell). Unknown names and
/// values are errors that list what there is.
pub fn context_state(
    cm: &Compiled,
    pairs: &[(String, String)],
    ctx: &Context,
) -> Result<State, Error> {
    let m = &cm.model;
    let mut fixed: Vec<Option<Value>> = vec![None; m.vars.len()];
    for (name, label) in pairs {
        let Some(var) = m.vars.iter().position(|v| v.name == *name) else {
            return Err(Error::Context {
                what: format!("`{name}` is not a variable of {}", m.name),
                help: format!("the variables are {}", list(m.vars.iter().map(|v| &v.name))),
            });
        };
        let Some(value) = m.vars[var].labels.iter().position(|l| l == label) else {
            return Err(Error::Context {
                what: format!("`{label}` is not a value of `{name}`"),
                help: format!("the values of `{name}` are {}", list(&m.vars[var].labels)),
            });
        };
        if fixed[var].is_some_and(|v| v != value as Value) {
            return Err(Error::Context {
                what: format!("`{name}` is given two values"),
                help: "give each variable at most one `--context VAR=VALUE`".to_string(),
            });
        }
        fixed[var] = Some(value as Value);
    }
    let agrees = |s: State| {
        fixed
            .iter()
            .enumerate()
            .all(|(i, f)| f.is_none_or(|v| cm.space.get(s, i) == v))
    };
    // A start state that fits, when the start distribution can be listed;
    // else the first start state with the given values laid over it.
    let starts = cm.start_states(ctx).unwrap_or_default();
    if let Some(&(s, _)) = starts.iter().find(|&&(s, _)| agrees(s)) {
        return Ok(s);
    }
    let mut values: Vec<Value> = match starts.first() {
        Some(&(s, _)) => cm.space.values(s),
        None => {
            let mut values = vec![0; m.vars.len()];
            for o in &m.objects {
                if let Placement::Encoded { vars, codes } = &o.placement {
                    for (&v, &c) in vars.iter().zip(&codes[0]) {
                        values[v] = c;
                    }
                }
            }
            values
        }
    };
    for (i, f) in fixed.iter().enumerate() {
        if let Some(v) = f {
            values[i] = *v;
        }
    }
    let s = cm.space.encode(&values);
    if !cm.is_valid(s) {
        let bad = m
            .objects
            .iter()
            .enumerate()
            .find(|&(o, _)| m.object_cell(o, &values).is_none())
            .map_or("an object", |(_, o)| o.name.as_str());
        return Err(Error::Context {
            what: format!("the context puts `{bad}` on no cell of its grid"),
            help: "give all of an encoded object's variables, or none of them".to_string(),
        });
    }
    Ok(s)
}

/// Up to twelve items, quoted and comma separated.
fn list<S: AsRef<str>>(items: impl IntoIterator<Item = S>) -> String {
    let all: Vec<String> = items
        .into_iter()
        .map(|s| format!("`{}`", s.as_ref()))
        .collect();
    if all.len() > 12 {
        format!("{}, … ({} in all)", all[..12].join(", "), all.len())
    } else {
        all.join(", ")
    }
}

/// A short code per action for the policy glyphs: the name when it has at
/// most four characters, else the initials of its `_`-separated parts,
/// made unique with the action's index.
fn glyph_codes(cm: &Compiled) -> Vec<String> {
    let mut codes: Vec<String> = cm
        .model
        .actions
        .iter()
        .map(|a| {
            if a.name.chars().count() <= 4 {
                a.name.clone()
            } else {
                let parts: Vec<&str> = a.name.split('_').filter(|p| !p.is_empty()).collect();
                if parts.len() > 1 {
                    parts
                        .iter()
                        .filter_map(|p| p.chars().next())
                        .take(4)
                        .collect()
                } else {
                    a.name.chars().take(3).collect()
                }
            }
        })
        .collect();
    let mut seen: HashMap<String, usize> = HashMap::new();
    for c in &codes {
        *seen.entry(c.clone()).or_default() += 1;
    }
    for (k, c) in codes.iter_mut().enumerate() {
        if seen[c.as_str()] > 1 {
            *c = format!("a{k}");
        }
    }
    codes
}

/// Rounded to a tenth of a pixel, for short and stable output.
fn r(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

/// The unit step of a direction on the page (y grows downward).
fn unit(d: Dir) -> (f64, f64) {
    match d {
        Dir::North => (0.0, -1.0),
        Dir::East => (1.0, 0.0),
        Dir::South => (0.0, 1.0),
        Dir::West => (-1.0, 0.0),
    }
}

fn dir_name(d: Dir) -> &'static str {
    match d {
        Dir::North => "north",
        Dir::East => "east",
        Dir::South => "south",
        Dir::West => "west",
    }
}

/// Where a grid's cells go on the page.
struct Frame {
    x0: f64,
    y0: f64,
    height: u32,
    width: u32,
}

impl Frame {
    /// The top-left corner of a cell.
    fn corner(&self, cell: u32) -> (f64, f64) {
        let (x, y) = (cell % self.width, cell / self.width);
        (
            self.x0 + x as f64 * CELL,
            self.y0 + (self.height - 1 - y) as f64 * CELL,
        )
    }

    fn centre(&self, cell: u32) -> (f64, f64) {
        let (x, y) = self.corner(cell);
        (x + CELL / 2.0, y + CELL / 2.0)
    }

    /// The two ends of a cell's edge on side `d`, moved `inset` pixels
    /// into the cell.
    fn edge(&self, cell: u32, d: Dir, inset: f64) -> ((f64, f64), (f64, f64)) {
        let (x, y) = self.corner(cell);
        match d {
            Dir::North => ((x, y + inset), (x + CELL, y + inset)),
            Dir::South => ((x, y + CELL - inset), (x + CELL, y + CELL - inset)),
            Dir::East => ((x + CELL - inset, y), (x + CELL - inset, y + CELL)),
            Dir::West => ((x + inset, y), (x + inset, y + CELL)),
        }
    }

    /// The neighbour of `cell` on side `d`, if it is on the grid.
    fn neighbour(&self, cell: u32, d: Dir) -> Option<u32> {
        let (x, y) = (cell % self.width, cell / self.width);
        match d {
            Dir::North => (y + 1 < self.height).then(|| cell + self.width),
            Dir::South => (y > 0).then(|| cell - self.width),
            Dir::East => (x + 1 < self.width).then(|| cell + 1),
            Dir::West => (x > 0).then(|| cell - 1),
        }
    }
}

fn line(a: (f64, f64), b: (f64, f64), colour: &str, width: f64) -> Line {
    Line::new()
        .set("x1", r(a.0))
        .set("y1", r(a.1))
        .set("x2", r(b.0))
        .set("y2", r(b.1))
        .set("stroke", colour)
        .set("stroke-width", width)
}

/// Part of the segment `a`–`b`, from fraction `s` to `t`.
fn part(a: (f64, f64), b: (f64, f64), s: f64, t: f64) -> ((f64, f64), (f64, f64)) {
    let at = |f: f64| (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f);
    (at(s), at(t))
}

fn points(ps: &[(f64, f64)]) -> String {
    ps.iter()
        .map(|p| format!("{},{}", r(p.0), r(p.1)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn text(x: f64, y: f64, size: f64, content: impl Into<String>) -> Text {
    Text::new(content)
        .set("x", r(x))
        .set("y", r(y))
        .set("font-size", size)
}

/// A triangle on the edge `d` of a box centred at `c` with half-side
/// `half`, pointing out of it.
fn edge_triangle(c: (f64, f64), d: Dir, half: f64, size: f64) -> Polygon {
    let (ux, uy) = unit(d);
    let (px, py) = (-uy, ux);
    let tip = (c.0 + ux * (half - 1.0), c.1 + uy * (half - 1.0));
    let base = (
        c.0 + ux * (half - 1.0 - size),
        c.1 + uy * (half - 1.0 - size),
    );
    Polygon::new()
        .set(
            "points",
            points(&[
                tip,
                (base.0 + px * size, base.1 + py * size),
                (base.0 - px * size, base.1 - py * size),
            ]),
        )
        .set("fill", MTA)
        .set("stroke", "#ffffff")
        .set("stroke-width", 0.8)
}

fn diamond(c: (f64, f64), size: f64) -> Polygon {
    Polygon::new()
        .set(
            "points",
            points(&[
                (c.0, c.1 - size),
                (c.0 + size, c.1),
                (c.0, c.1 + size),
                (c.0 - size, c.1),
            ]),
        )
        .set("fill", MTA)
        .set("stroke", "#ffffff")
        .set("stroke-width", 0.8)
}

/// An arrow through `c` in direction `d`, `len` pixels long.
fn arrow(c: (f64, f64), d: Dir, len: f64) -> Path {
    let (ux, uy) = unit(d);
    let (px, py) = (-uy, ux);
    let tail = (c.0 - ux * len / 2.0, c.1 - uy * len / 2.0);
    let tip = (c.0 + ux * len / 2.0, c.1 + uy * len / 2.0);
    let head = 5.0;
    let back = (tip.0 - ux * head, tip.1 - uy * head);
    let data = format!(
        "M{} {}L{} {}M{} {}L{} {}L{} {}",
        r(tail.0),
        r(tail.1),
        r(back.0),
        r(back.1),
        r(back.0 + px * head),
        r(back.1 + py * head),
        r(tip.0),
        r(tip.1),
        r(back.0 - px * head),
        r(back.1 - py * head),
    );
    Path::new()
        .set("d", data)
        .set("fill", "none")
        .set("stroke", ARROW)
        .set("stroke-width", 2.2)
        .set("stroke-linecap", "round")
        .set("stroke-linejoin", "round")
}

/// A small box with a code, centred at `c`.
fn glyph(c: (f64, f64), code: &str) -> Group {
    let w = code.chars().count() as f64 * 9.0 * CHAR_WIDTH + 6.0;
    Group::new()
        .add(
            Rectangle::new()
                .set("x", r(c.0 - w / 2.0))
                .set("y", r(c.1 - 7.0))
                .set("width", r(w))
                .set("height", 14)
                .set("rx", 3)
                .set("fill", "#ffffff")
                .set("stroke", ARROW)
                .set("stroke-width", 1),
        )
        .add(
            text(c.0, c.1 + 3.5, 9.0, code)
                .set("text-anchor", "middle")
                .set("fill", ARROW),
        )
}

fn ring(c: (f64, f64)) -> Circle {
    Circle::new()
        .set("cx", r(c.0))
        .set("cy", r(c.1))
        .set("r", 5)
        .set("fill", "none")
        .set("stroke", ARROW)
        .set("stroke-width", 2)
}

fn cross(c: (f64, f64)) -> Path {
    let s = 4.0;
    Path::new()
        .set(
            "d",
            format!(
                "M{} {}L{} {}M{} {}L{} {}",
                r(c.0 - s),
                r(c.1 - s),
                r(c.0 + s),
                r(c.1 + s),
                r(c.0 - s),
                r(c.1 + s),
                r(c.0 + s),
                r(c.1 - s)
            ),
        )
        .set("stroke", "#777777")
        .set("stroke-width", 1.5)
}

fn dot(c: (f64, f64)) -> Circle {
    Circle::new()
        .set("cx", r(c.0))
        .set("cy", r(c.1))
        .set("r", 3)
        .set("fill", EXIT)
}

fn landmark_box(x: f64, y: f64) -> Rectangle {
    Rectangle::new()
        .set("x", r(x + 1.5))
        .set("y", r(y + 1.5))
        .set("width", CELL - 3.0)
        .set("height", CELL - 3.0)
        .set("fill", "none")
        .set("stroke", ARROW)
        .set("stroke-width", 1)
}

fn landmark_letter(x: f64, y: f64, letter: &str) -> Text {
    text(x + 4.0, y + 13.0, 11.0, letter)
        .set("font-weight", "bold")
        .set("fill", ARROW)
}

fn with_title<T: svg::Node>(mut node: T, title: &str) -> T {
    node.append(Title::new(title));
    node
}

/// Word-wrap `s` at `width` characters, breaking after a comma or a
/// space (after a comma first, so that `R6 [6]` stays whole).
fn wrap(s: &str, width: usize, indent: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    let comma = s.contains(", ");
    let words: Vec<&str> = if comma {
        s.split_inclusive(", ").collect()
    } else {
        s.split_inclusive(' ').collect()
    };
    for word in words {
        if !cur.trim().is_empty() && cur.chars().count() + word.trim_end().chars().count() > width {
            out.push(cur.trim_end().to_string());
            cur = indent.to_string();
        }
        cur.push_str(word);
    }
    if !cur.trim().is_empty() {
        out.push(cur.trim_end().to_string());
    }
    out
}

fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * CHAR_WIDTH
}

/// The swatch of a legend line, in the box whose left middle is `(x, y)`.
fn swatch(s: &Swatch, x: f64, y: f64) -> Option<Group> {
    let g = Group::new();
    let mid = (x + 10.0, y);
    let box_ = |fill: &str| {
        Rectangle::new()
            .set("x", r(x))
            .set("y", r(y - 7.0))
            .set("width", 20)
            .set("height", 14)
            .set("fill", fill.to_string())
            .set("stroke", "#999999")
            .set("stroke-width", 0.5)
    };
    Some(match s {
        Swatch::Fill(c) => g.add(box_(c)),
        Swatch::Wall => g.add(line((x, y), (x + 20.0, y), WALL, 4.0)),
        Swatch::Door => g.add(line((x, y), (x + 20.0, y), DOOR, 5.0)),
        Swatch::Border => {
            g.add(line((x, y), (x + 20.0, y), "#555555", 1.5).set("stroke-dasharray", "4 3"))
        }
        Swatch::Landmark(l) => g
            .add(box_("#ffffff").set("stroke", ARROW).set("stroke-width", 1))
            .add(
                text(mid.0, y + 4.0, 11.0, l.as_str())
                    .set("font-weight", "bold")
                    .set("text-anchor", "middle"),
            ),
        Swatch::ExitBar => {
            g.add(box_("#ffffff"))
                .add(line((x + 17.0, y - 5.0), (x + 17.0, y + 5.0), EXIT, 3.0))
        }
        Swatch::ExitDot => g.add(box_("#ffffff")).add(dot(mid)),
        Swatch::MtaTriangle => g
            .add(box_("#ffffff"))
            .add(edge_triangle(mid, Dir::East, 10.0, 5.0)),
        Swatch::MtaDiamond => g.add(box_("#ffffff")).add(diamond(mid, 5.0)),
        Swatch::Arrow => g.add(arrow(mid, Dir::East, 18.0)),
        Swatch::Glyph(code) => g.add(glyph(mid, code)),
        Swatch::Goal => g.add(ring(mid)),
        Swatch::NoAction => g.add(cross(mid)),
        Swatch::Heading | Swatch::None => return None,
    })
}

/// A legend: swatches and their lines, in order.
type Legend = Vec<(Swatch, String)>;

/// What every part of one panel reads.
struct Panel<'a> {
    cm: &'a Compiled,
    h: &'a Hierarchy,
    grid: &'a Grid,
    piece: Option<&'a Piece>,
    frame: Frame,
    /// The panel's number, which prefixes its groups' ids.
    k: usize,
}

/// One variable's exits, by (value, action): their changed sets.
type ExitsByPair = BTreeMap<(Value, usize), Vec<ChangedSet>>;

/// The hierarchy's marks on one panel's grid, each with the lines of its
/// tooltip.
#[derive(Default)]
struct HierarchyMarks {
    /// Exit bars, by (cell, direction index): the object's own move.
    bars: BTreeMap<(u32, usize), Vec<String>>,
    /// Exit dots, by cell: another action.
    dots: BTreeMap<u32, Vec<String>>,
    /// Multi-tasking actions that end with the object's own move.
    tris: BTreeMap<(u32, usize), Vec<String>>,
    /// Multi-tasking actions that end with another action.
    dias: BTreeMap<u32, Vec<String>>,
    /// The exits by other objects' moves, which are not drawn.
    others: usize,
}

impl HierarchyMarks {
    /// The legend's lines on the hierarchy: the kinds of mark drawn.
    fn legend(&self, legend: &mut Legend) {
        legend.push((Swatch::Heading, "The hierarchy".to_string()));
        let lines = [
            (
                !self.bars.is_empty(),
                Swatch::ExitBar,
                "exit by this object's move, on its side",
            ),
            (
                !self.dots.is_empty(),
                Swatch::ExitDot,
                "exit by another action",
            ),
            (
                !self.tris.is_empty(),
                Swatch::MtaTriangle,
                "multi-tasking action: its targets, then this move",
            ),
            (
                !self.dias.is_empty(),
                Swatch::MtaDiamond,
                "multi-tasking action: its targets, then another action",
            ),
        ];
        let mut none = true;
        for (shown, s, what) in lines {
            if shown {
                none = false;
                legend.push((s, what.to_string()));
            }
        }
        if self.others > 0 {
            legend.push((
                Swatch::None,
                format!(
                    "{} exits by other objects' moves are not drawn.",
                    self.others
                ),
            ));
        }
        if none {
            legend.push((
                Swatch::None,
                "no exit or multi-tasking action on the grid".to_string(),
            ));
        }
    }
}

/// Draw one panel: grid `g`, with `piece`'s regions and marks when it has
/// an object. Returns the group, its width and its height.
fn draw_panel(
    cm: &Compiled,
    h: &Hierarchy,
    overlay: Option<&PolicyOverlay<'_>>,
    codes: &[String],
    k: usize,
    g: usize,
    piece: Option<&Piece>,
) -> (Group, f64, f64) {
    let grid = &cm.model.grids[g];
    let (head, head_width, bottom) = heading(cm, h, grid, piece, overlay, k);
    let panel = Panel {
        cm,
        h,
        grid,
        piece,
        frame: Frame {
            x0: MARGIN + 12.0,
            y0: bottom + 18.0,
            width: grid.width,
            height: grid.height,
        },
        k,
    };
    let mut legend = Legend::new();
    let tuples = panel.tuples();
    let fills = panel.regions(&tuples, &mut legend);
    let (borders, walls, doors) = panel.walls(&tuples, &mut legend);
    let marks = panel.landmarks(&mut legend);
    // A hierarchy of no use is not drawn: the flat representation has no
    // exits and no multi-tasking actions.
    let (exits, mtas) = if h.fallback().is_some() {
        (
            Group::new().set("id", panel.id("exits")),
            Group::new().set("id", panel.id("mtas")),
        )
    } else {
        panel.hierarchy(&mut legend)
    };
    let pol = match overlay {
        Some(ov) => panel.policy(ov, codes, &mut legend),
        None => Group::new().set("id", panel.id("policy")),
    };
    let f = &panel.frame;
    let lx = f.x0 + grid.width as f64 * CELL + MARGIN + 12.0;
    let (leg, legend_width, legend_bottom) =
        legend_group(&legend, lx, f.y0 + 4.0, panel.id("legend"));
    let group = Group::new()
        .set("id", format!("panel-{k}"))
        .add(head)
        .add(fills)
        .add(borders)
        .add(exits)
        .add(walls)
        .add(doors)
        .add(marks)
        .add(mtas)
        .add(pol)
        .add(leg);
    let width = (lx + legend_width + MARGIN).max(head_width + MARGIN);
    let height = (f.y0 + grid.height as f64 * CELL + 18.0).max(legend_bottom) + MARGIN;
    (group, width, height)
}

/// The title and subtitle lines of a panel: the group, its width and
/// where it ends.
fn heading(
    cm: &Compiled,
    h: &Hierarchy,
    grid: &Grid,
    piece: Option<&Piece>,
    overlay: Option<&PolicyOverlay<'_>>,
    k: usize,
) -> (Group, f64, f64) {
    let m = &cm.model;
    let mut title = format!(
        "{}: grid {} ({} × {})",
        m.name, grid.name, grid.width, grid.height
    );
    let mut sub: Vec<String> = Vec::new();
    if let Some(p) = piece {
        let o = &m.objects[p.object];
        let vars: Vec<&str> = p.vars.iter().map(|&v| m.vars[v].name.as_str()).collect();
        if vars.len() == 1 && vars[0] == o.name {
            title.push_str(&format!(", {}", o.name));
        } else {
            title.push_str(&format!(", {} ({})", o.name, vars.join(", ")));
        }
        sub.push(if vars.len() == 1 {
            format!("A cell's colour is the region of {} there.", vars[0])
        } else {
            format!(
                "A cell's colour is its tuple of regions ({}).",
                vars.iter()
                    .map(|v| format!("{v} region"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        });
        // Values off the grid (a cell variable's extras).
        for &v in &p.vars {
            if let VariableKind::Cell { extras, .. } = m.vars[v].kind {
                let cells = grid.cells();
                let off: Vec<String> = (cells..cells + extras as u32)
                    .map(|x| {
                        let region = h.projections[v].region_of[x as usize]
                            .map_or("no region".to_string(), |r| format!("R{r}"));
                        format!("{} ({region})", m.label(v, x))
                    })
                    .collect();
                if !off.is_empty() {
                    sub.push(format!(
                        "Off the grid: {} = {}.",
                        m.vars[v].name,
                        off.join(", ")
                    ));
                }
            }
        }
        if let Some(ov) = overlay {
            let others: Vec<String> = (0..m.vars.len())
                .filter(|i| !p.vars.contains(i))
                .map(|i| {
                    format!(
                        "{}={}",
                        m.vars[i].name,
                        m.label(i, cm.space.get(ov.context, i))
                    )
                })
                .collect();
            sub.push(if others.is_empty() {
                "Arrows: the policy's first primitive action from each cell.".to_string()
            } else {
                format!(
                    "Arrows: the policy's first primitive action from each cell, with {}.",
                    others.join(", ")
                )
            });
        }
    } else {
        sub.push("No object stands on this grid.".to_string());
    }
    sub.extend(fallback_note(h));
    let sub: Vec<String> = sub.iter().flat_map(|s| wrap(s, 90, "")).collect();
    let mut head = Group::new().set("id", format!("p{k}-title")).add(
        text(MARGIN, MARGIN + TITLE_SIZE - 3.0, TITLE_SIZE, title.clone())
            .set("font-weight", "bold"),
    );
    let mut y = MARGIN + TITLE_SIZE + 6.0;
    for s in &sub {
        y += LINE;
        head = head.add(text(MARGIN, y - 5.0, TEXT_SIZE, s.as_str()).set("fill", "#333333"));
    }
    let width = MARGIN
        + text_width(&title, TITLE_SIZE).max(
            sub.iter()
                .map(|s| text_width(s, TEXT_SIZE))
                .fold(0.0, f64::max),
        );
    (head, width, y)
}

/// The notice of a hierarchy of no use, which the picture does not draw.
fn fallback_note(h: &Hierarchy) -> Option<String> {
    h.fallback().map(|f| {
        format!(
            "{} ({}): no exits or multi-tasking actions are drawn.",
            crate::decompose::Fallback::notice(crate::decompose::factors(h).len()),
            f.why()
        )
    })
}

/// The legend's lines from `(x, y)` down: the group, its width and where
/// it ends.
fn legend_group(legend: &Legend, x: f64, y: f64, id: String) -> (Group, f64, f64) {
    let mut ly = y;
    let mut leg = Group::new().set("id", id);
    let mut width: f64 = 0.0;
    for (s, label) in legend {
        let indent = if matches!(s, Swatch::Heading | Swatch::None) {
            0.0
        } else {
            28.0
        };
        if matches!(s, Swatch::Heading) && ly > y + 6.0 {
            ly += 6.0;
        }
        let mid = ly + LINE / 2.0;
        if let Some(sw) = swatch(s, x, mid) {
            leg = leg.add(sw);
        }
        let mut t = text(x + indent, mid + 4.5, TEXT_SIZE, label.as_str());
        if matches!(s, Swatch::Heading) {
            t = t.set("font-weight", "bold");
        }
        leg = leg.add(t);
        width = width.max(indent + text_width(label, TEXT_SIZE));
        ly += LINE;
    }
    (leg, width, ly)
}

impl Panel<'_> {
    fn id(&self, part: &str) -> String {
        format!("p{}-{part}", self.k)
    }

    /// Whether a move from `c` towards `d` is blocked by a wall.
    fn blocked(&self, c: u32, d: Dir) -> bool {
        self.grid.steps[c as usize][d.index()] == Step::Blocked
    }

    /// Each cell's tuple of regions of the object's variables (empty
    /// without an object).
    fn tuples(&self) -> Vec<Vec<Option<usize>>> {
        (0..self.grid.cells())
            .map(|c| match self.piece {
                Some(p) => p
                    .vars
                    .iter()
                    .zip(&p.codes[c as usize])
                    .map(|(&v, &x)| self.h.projections[v].region_of[x as usize])
                    .collect(),
                None => Vec::new(),
            })
            .collect()
    }

    /// The cells, filled with their region tuple's colour, and the legend of
    /// the regions.
    fn regions(&self, tuples: &[Vec<Option<usize>>], legend: &mut Legend) -> Group {
        let (cm, h, m) = (self.cm, self.h, &self.cm.model);
        let distinct: BTreeSet<&Vec<Option<usize>>> = tuples.iter().collect();
        let colour = colours(&self.frame, tuples, &distinct);
        let mut fills = Group::new().set("id", self.id("cells"));
        for c in 0..self.grid.cells() {
            let (x, y) = self.frame.corner(c);
            let fill = if self.piece.is_none() {
                "#ffffff"
            } else {
                colour[&tuples[c as usize]]
            };
            fills = fills.add(
                Rectangle::new()
                    .set("x", r(x))
                    .set("y", r(y))
                    .set("width", CELL)
                    .set("height", CELL)
                    .set("fill", fill)
                    .set("stroke", "#a0a0a0")
                    .set("stroke-width", 0.5),
            );
        }
        let Some(p) = self.piece else { return fills };
        legend.push((Swatch::Heading, "Regions".to_string()));
        let vars: Vec<&str> = p.vars.iter().map(|&v| m.vars[v].name.as_str()).collect();
        let real: Vec<&&Vec<Option<usize>>> = distinct
            .iter()
            .filter(|t| t.iter().all(Option::is_some))
            .collect();
        if real.len() <= LISTED_TUPLES {
            for t in &real {
                let parts: Vec<String> = t
                    .iter()
                    .zip(&vars)
                    .map(|(reg, v)| format!("{v} ∈ R{}", reg.unwrap_or(0)))
                    .collect();
                let mut label = parts.join(", ");
                // Where the object's variables are all the variables, a
                // tuple is an abstract state.
                let states: Vec<usize> = h
                    .abstract_states
                    .iter()
                    .enumerate()
                    .filter(|(_, st)| {
                        p.vars
                            .iter()
                            .zip(t.iter())
                            .all(|(&v, reg)| Some(st.regions[v]) == *reg)
                    })
                    .map(|(a, _)| a)
                    .collect();
                if states.len() == 1 && p.vars.len() == m.vars.len() {
                    label.push_str(&format!("  (abstract state A{})", states[0]));
                }
                legend.push((Swatch::Fill(colour[**t]), label));
            }
        } else {
            legend.push((
                Swatch::None,
                format!("{} region tuples; neighbours differ in colour.", real.len()),
            ));
        }
        if distinct.iter().any(|t| t.iter().any(Option::is_none)) {
            legend.push((
                Swatch::Fill(NO_REGION),
                "no region (no valid state)".to_string(),
            ));
        }
        for &v in &p.vars {
            let parts: Vec<String> = h.projections[v]
                .regions
                .iter()
                .enumerate()
                .map(|(ri, reg)| format!("R{ri} {}", render_values(cm, v, &reg.values)))
                .collect();
            let s = format!("{}: {}", m.vars[v].name, parts.join(", "));
            for l in wrap(&s, WRAP, "    ") {
                legend.push((Swatch::None, l));
            }
        }
        fills
    }

    /// Region borders (where no wall stands), walls and doors.
    fn walls(&self, tuples: &[Vec<Option<usize>>], legend: &mut Legend) -> (Group, Group, Group) {
        let (grid, frame) = (self.grid, &self.frame);
        let mut borders = Group::new().set("id", self.id("borders"));
        let mut walls = Group::new().set("id", self.id("walls"));
        let mut doors = Group::new().set("id", self.id("doors"));
        let mut any_border = false;
        let mut any_door = false;
        for c in 0..grid.cells() {
            for d in Dir::ALL {
                let (a, b) = frame.edge(c, d, 0.0);
                match frame.neighbour(c, d) {
                    Some(n) => {
                        // Each inner edge once: from its north or east cell.
                        let back = match d {
                            Dir::North => Dir::South,
                            Dir::East => Dir::West,
                            _ => continue,
                        };
                        if self.blocked(c, d) || self.blocked(n, back) {
                            walls =
                                walls.add(line(a, b, WALL, 4.0).set("stroke-linecap", "square"));
                        } else if self.piece.is_some() && tuples[c as usize] != tuples[n as usize] {
                            any_border = true;
                            borders = borders
                                .add(line(a, b, "#555555", 1.5).set("stroke-dasharray", "4 3"));
                        }
                    }
                    None => match grid.steps[c as usize][d.index()] {
                        Step::Door => {
                            any_door = true;
                            let (p, q) = part(a, b, 0.12, 0.88);
                            let (ux, uy) = unit(d);
                            let mid = ((a.0 + b.0) / 2.0 + ux * 5.0, (a.1 + b.1) / 2.0 + uy * 5.0);
                            let label = format!("door {} of {}", dir_name(d), cell_name(grid, c));
                            doors = doors.add(with_title(line(p, q, DOOR, 5.0), &label)).add(
                                with_title(
                                    edge_triangle(mid, d, 6.0, 5.0).set("fill", DOOR),
                                    &label,
                                ),
                            );
                        }
                        _ => {
                            walls =
                                walls.add(line(a, b, WALL, 4.0).set("stroke-linecap", "square"));
                        }
                    },
                }
            }
        }
        legend.push((Swatch::Heading, "The grid".to_string()));
        legend.push((Swatch::Wall, "wall".to_string()));
        if any_door {
            legend.push((Swatch::Door, "door in the outer wall".to_string()));
        }
        if any_border {
            legend.push((Swatch::Border, "border between regions".to_string()));
        }
        (borders, walls, doors)
    }

    /// The landmarks: a framed cell with a letter, named in the legend in
    /// reading order (the top row first).
    fn landmarks(&self, legend: &mut Legend) -> Group {
        let grid = self.grid;
        let mut marks = Group::new().set("id", self.id("landmarks"));
        let letters = landmark_letters(grid);
        for (&c, l) in &letters {
            let (x, y) = self.frame.corner(c);
            marks = marks.add(landmark_box(x, y)).add(landmark_letter(x, y, l));
        }
        let mut by_letter: Vec<(&String, u32)> = letters.iter().map(|(&c, l)| (l, c)).collect();
        by_letter.sort_by_key(|&(_, c)| (grid.height - 1 - c / grid.width, c % grid.width));
        for (l, c) in by_letter {
            let (x, y) = grid.coords(c);
            legend.push((
                Swatch::Landmark(l.clone()),
                format!("{} ({x},{y})", cell_name(grid, c)),
            ));
        }
        // A cell set: each of its cells framed with the set's initial in
        // lower case, so that it never reads as a landmark's.
        for set in &grid.sets {
            let l: String = set
                .name
                .chars()
                .take(1)
                .flat_map(char::to_lowercase)
                .collect();
            for &c in &set.cells {
                let (x, y) = self.frame.corner(c);
                marks = marks.add(landmark_box(x, y)).add(landmark_letter(x, y, &l));
            }
            let n = set.cells.len();
            legend.push((
                Swatch::Landmark(l),
                format!("{} (a set of {n} cells)", set.name),
            ));
        }
        marks
    }

    /// The exits of the object's variables and the multi-tasking actions
    /// at their targets' cells (see the module docs).
    fn hierarchy(&self, legend: &mut Legend) -> (Group, Group) {
        let mut exits = Group::new().set("id", self.id("exits"));
        let mut mtas = Group::new().set("id", self.id("mtas"));
        let Some(p) = self.piece else {
            return (exits, mtas);
        };
        let frame = &self.frame;
        let marks = self.hierarchy_marks(p);
        for (&(c, d), what) in &marks.bars {
            let (a, b) = frame.edge(c, Dir::ALL[d], 3.5);
            let (a, b) = part(a, b, 0.2, 0.8);
            exits = exits.add(with_title(line(a, b, EXIT, 3.0), &what.join("\n")));
        }
        for (&c, what) in &marks.dots {
            let (x, y) = frame.corner(c);
            exits = exits.add(with_title(dot((x + 7.0, y + CELL - 7.0)), &what.join("\n")));
        }
        for (&(c, d), what) in &marks.tris {
            mtas = mtas.add(with_title(
                edge_triangle(frame.centre(c), Dir::ALL[d], CELL / 2.0, 5.0),
                &what.join("\n"),
            ));
        }
        for (&c, what) in &marks.dias {
            let (x, y) = frame.corner(c);
            mtas = mtas.add(with_title(
                diamond((x + CELL - 8.0, y + CELL - 8.0), 5.0),
                &what.join("\n"),
            ));
        }
        marks.legend(legend);
        (exits, mtas)
    }

    /// Where the hierarchy's marks go on the grid of `p`'s object, each
    /// with the lines of its tooltip.
    fn hierarchy_marks(&self, p: &Piece) -> HierarchyMarks {
        let mut marks = HierarchyMarks::default();
        let by_pair = self.exits_by_pair(p, &mut marks.others);
        self.exit_marks(p, &by_pair, &mut marks);
        for (a, st) in self.h.abstract_states.iter().enumerate() {
            for mta in &st.actions {
                let Some(c) = p.cell_of(&mta.targets) else {
                    continue;
                };
                let what = format!("A{a}: {}", render_mta(self.cm, mta));
                match kind(self.cm, mta.action, p.object) {
                    Kind::Own(d) => marks.tris.entry((c, d.index())).or_default().push(what),
                    _ => marks.dias.entry(c).or_default().push(what),
                }
            }
        }
        marks
    }

    /// Per variable of `p`'s object: its exits by (value, action), but for
    /// those by other objects' moves, which are counted in `others`.
    fn exits_by_pair(&self, p: &Piece, others: &mut usize) -> Vec<ExitsByPair> {
        let mut by_pair: Vec<ExitsByPair> = vec![BTreeMap::new(); p.vars.len()];
        for (j, &v) in p.vars.iter().enumerate() {
            for e in &self.h.projections[v].exits {
                if kind(self.cm, e.action, p.object) == Kind::OtherMove {
                    *others += 1;
                } else {
                    by_pair[j]
                        .entry((e.value, e.action))
                        .or_default()
                        .push(e.changed);
                }
            }
        }
        by_pair
    }

    /// The exit bars and dots: a cell and action where every variable of
    /// `p`'s object has an exit, a bar on the side of the object's own
    /// move that moves it, a dot for another action.
    fn exit_marks(&self, p: &Piece, by_pair: &[ExitsByPair], marks: &mut HierarchyMarks) {
        let (cm, m) = (self.cm, &self.cm.model);
        let names: Vec<String> = m.vars.iter().map(|v| v.name.clone()).collect();
        for c in 0..self.grid.cells() {
            let code = &p.codes[c as usize];
            for a in 0..m.actions.len() {
                let k = kind(cm, a, p.object);
                if k == Kind::OtherMove {
                    continue;
                }
                // Every variable of the object must have an exit here by `a`.
                let sets: Option<Vec<&Vec<ChangedSet>>> = by_pair
                    .iter()
                    .zip(code)
                    .map(|(pairs, &x)| pairs.get(&(x, a)))
                    .collect();
                let Some(sets) = sets else { continue };
                let what: Vec<String> = p
                    .vars
                    .iter()
                    .zip(code)
                    .zip(&sets)
                    .flat_map(|((&v, &x), cs)| cs.iter().map(move |ch| (v, x, *ch)))
                    .map(|(v, x, ch)| {
                        format!(
                            "exit of {0}: ({0}={1}, {2}, {3})",
                            m.vars[v].name,
                            m.label(v, x),
                            m.actions[a].name,
                            ch.render(&names)
                        )
                    })
                    .collect();
                match k {
                    Kind::Own(d) => {
                        // One variable's exit of an encoded object spans a
                        // row or a column of cells: where it meets a wall
                        // it is not crossed.
                        if p.vars.len() > 1 && self.blocked(c, d) {
                            continue;
                        }
                        let moves_object = sets
                            .iter()
                            .flat_map(|cs| cs.iter())
                            .any(|ch| p.vars.iter().any(|&v| ch.contains(v)));
                        if moves_object {
                            marks.bars.entry((c, d.index())).or_default().extend(what);
                        }
                    }
                    _ => marks.dots.entry(c).or_default().extend(what),
                }
            }
        }
    }

    /// What the policy does first from each cell, the other variables at
    /// the overlay's context.
    fn policy(&self, ov: &PolicyOverlay<'_>, codes: &[String], legend: &mut Legend) -> Group {
        let mut pol = Group::new().set("id", self.id("policy"));
        let Some(p) = self.piece else { return pol };
        let (cm, h) = (self.cm, self.h);
        let mut used: BTreeSet<usize> = BTreeSet::new();
        let (mut arrows, mut goals, mut stuck) = (false, false, false);
        for c in 0..self.grid.cells() {
            let s = p.place(cm, ov.context, c);
            if !cm.is_valid(s) {
                continue;
            }
            let centre = self.frame.centre(c);
            if cm.is_terminal(s) {
                goals = true;
                pol = pol.add(ring(centre));
                continue;
            }
            let action = ov.policy.choose(cm, h, s).and_then(|(a, mi)| {
                match ov.policy.next(cm, h, a, mi, s) {
                    Next::Subtask { action, .. } | Next::Exit { action } => Some(action),
                    Next::Stuck => None,
                }
            });
            match action {
                None => {
                    stuck = true;
                    pol = pol.add(cross(centre));
                }
                Some(a) => match kind(cm, a, p.object) {
                    Kind::Own(d) => {
                        arrows = true;
                        pol = pol.add(arrow(centre, d, 16.0));
                    }
                    _ => {
                        used.insert(a);
                        pol = pol.add(glyph(centre, &codes[a]));
                    }
                },
            }
        }
        legend.push((Swatch::Heading, "The policy".to_string()));
        if arrows {
            legend.push((Swatch::Arrow, "this object's move".to_string()));
        }
        for a in used {
            legend.push((
                Swatch::Glyph(codes[a].clone()),
                cm.model.actions[a].name.clone(),
            ));
        }
        if goals {
            legend.push((Swatch::Goal, "goal state".to_string()));
        }
        if stuck {
            legend.push((
                Swatch::NoAction,
                "no multi-tasking action available".to_string(),
            ));
        }
        pol
    }
}

/// A colour per region tuple: each its own while the palette lasts, else
/// neighbours apart (greedy, in tuple order). Tuples with a value in no
/// region are grey.
fn colours<'t>(
    frame: &Frame,
    tuples: &'t [Vec<Option<usize>>],
    distinct: &BTreeSet<&'t Vec<Option<usize>>>,
) -> HashMap<&'t Vec<Option<usize>>, &'static str> {
    let mut out: HashMap<&Vec<Option<usize>>, &'static str> = HashMap::new();
    let real: Vec<&Vec<Option<usize>>> = distinct
        .iter()
        .copied()
        .filter(|t| t.iter().all(Option::is_some))
        .collect();
    for t in distinct.iter().filter(|t| t.iter().any(Option::is_none)) {
        out.insert(t, NO_REGION);
    }
    if real.len() <= PALETTE.len() {
        for (i, t) in real.into_iter().enumerate() {
            out.insert(t, PALETTE[i]);
        }
        return out;
    }
    // Which tuples touch which.
    let index: HashMap<&Vec<Option<usize>>, usize> =
        real.iter().enumerate().map(|(i, &t)| (t, i)).collect();
    let mut touch: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); real.len()];
    let cells = frame.width * frame.height;
    for c in 0..cells {
        for d in [Dir::North, Dir::East] {
            if let Some(n) = frame.neighbour(c, d) {
                let (a, b) = (&tuples[c as usize], &tuples[n as usize]);
                if let (Some(&i), Some(&j)) = (index.get(a), index.get(b)) {
                    if i != j {
                        touch[i].insert(j);
                        touch[j].insert(i);
                    }
                }
            }
        }
    }
    let mut pick: Vec<usize> = vec![usize::MAX; real.len()];
    let mut uses = [0usize; PALETTE.len()];
    for i in 0..real.len() {
        let taken: BTreeSet<usize> = touch[i].iter().map(|&j| pick[j]).collect();
        // The least used colour that no neighbour has, for an even spread.
        let k = (0..PALETTE.len())
            .filter(|k| !taken.contains(k))
            .min_by_key(|&k| (uses[k], k))
            .unwrap_or_else(|| {
                (0..PALETTE.len())
                    .min_by_key(|&k| (uses[k], k))
                    .unwrap_or(0)
            });
        pick[i] = k;
        uses[k] += 1;
        out.insert(real[i], PALETTE[k]);
    }
    out
}

/// A cell by name: its landmark, else `(x,y)`.
fn cell_name(grid: &Grid, cell: u32) -> String {
    match &grid.landmarks[cell as usize] {
        Some(name) => name.clone(),
        None => {
            let (x, y) = grid.coords(cell);
            format!("({x},{y})")
        }
    }
}

/// A unique short label per landmark cell: its name's first letter, upper
/// case, or more letters when two share it.
fn landmark_letters(grid: &Grid) -> BTreeMap<u32, String> {
    let mut out = BTreeMap::new();
    let mut taken: BTreeSet<String> = BTreeSet::new();
    for (c, name) in grid.landmarks.iter().enumerate() {
        let Some(name) = name else { continue };
        let chars: Vec<char> = name.chars().collect();
        let mut label = String::new();
        for n in 1..=chars.len().max(1) {
            let mut l: String = chars.iter().take(n).collect();
            if let Some(first) = l.chars().next() {
                l = first.to_uppercase().chain(l.chars().skip(1)).collect();
            }
            if !taken.contains(&l) {
                label = l;
                break;
            }
        }
        if label.is_empty() {
            label = format!("L{c}");
        }
        taken.insert(label.clone());
        out.insert(c as u32, label);
    }
    out
}
