//! Small random domains, one per seed, for testing discovery.
//!
//! [`random_domain`] draws a domain of at most [`RandomOptions::max_states`]
//! states (the product of the domains, invalid encodings included), so that
//! exact discovery reads it in milliseconds. The same seed gives the same
//! text (ChaCha8 seeded from the seed). Across seeds the domains use every
//! construct of the language:
//!
//! - grids with and without a map, inner walls and doors in the outer wall;
//!   landmarks by letter and by coordinates, with and without the grid's
//!   name; cell sets, a letter that marks several cells (`cell holes = H`),
//!   used with `in` (`box in holes`, `agent in {holes, (0, 1)}`);
//! - cell variables with and without extra values; encoded objects in four
//!   encodings: `x = col, y = row` (with spare values), one index
//!   `col + W * row`, maze (e)'s position and room (`%`, `/`), maze (f)'s
//!   halves (`if`), and shifted or flipped coordinates (negative ranges);
//! - range variables (offset, negative, bounded by a const) and named
//!   variables, and variables with a single value; named variables that
//!   share values with another, and Taxi's kind, whose values are landmark
//!   names (and maybe one more, as `in_taxi`);
//! - comparisons between operands in guards, goals and start conditions:
//!   `a = b`, `a != b` by value name (an object against a variable of
//!   landmark names among them), `x < y` between range variables;
//! - `move` of one or several objects, with direction words and their
//!   synonyms, `slip stay P`, `slip others P`, `slip sideways P`, the
//!   general form (`slip left 0.1, right 0.05, stay 0.1`, with and without
//!   `forward`), `slip none` or no slip; on grids without doors, `into`
//!   rules (a landmark, a set or a list of cells, maybe `when C`) that are
//!   `blocked` or have outcomes, which may move the object itself;
//! - rule actions with one or several guarded clauses (guards never
//!   overlap), the last maybe `else`, one to three outcomes with
//!   probabilities (even, extreme such as 0.999 / 0.001, zero, or from a
//!   const as `p` and `1 - p`), effects that assign one or two variables,
//!   teleport an encoded object (by its variables or its name), copy
//!   another operand by value name (`a := b`, swaps `a := b, b := a`),
//!   assign an integer expression over range variables (`x := x - 1`,
//!   `y := (x + 1) % 3`, clamped to the range), `stay`, `terminate` or
//!   assign and terminate, with and without rewards (`reward R` and
//!   `reward := R`);
//! - `const`s, plain and computed (`+ - * /`, `if`), used in sizes, bounds,
//!   probabilities, rewards and expressions; a step reward or none; zero to
//!   three goals with and without rewards, and `goal exit`; `limit N steps`
//!   now and then;
//! - every start form: none (the default), `start uniform`,
//!   `start uniform when C`, `start C` and a fixed state.
//!
//! It also draws the cases that are hard for sampled discovery: a variable
//! with a single value used as a context, outcomes that put almost all the
//! probability on one value, guards that depend on two variables jointly
//! (`(y = 0 & z = 0) | (y = 1 & z = 1)`), goal states inside the space, and
//! clauses whose guard never holds (`false`, `v = a & v != a`, `v < lo`, an
//! encoded object's code that no cell has).
//!
//! [`RandomOptions::min_probability`] keeps every outcome at least that
//! likely, for tests of sampled discovery, which needs many steps to see a
//! rare outcome: each way a slip can go, and an `into` rule's outcome
//! times the least likely way of its move.
//!
//! Every domain compiles: the generator picks one valid state first, makes
//! every goal false there and every start condition true, splits each
//! action's clauses on disjoint sets of values (or on `x < y`, `x = y`,
//! `x > y`), only ever gives an encoded object the whole code of one of
//! its cells, and narrows the guard of a clause that copies a source which
//! can hold a value the target has no name for to the source's other
//! values (an `else` clause copies only where every value has a name);
//! the cases a clause reads stay few (at most 256, 16 in an `into` rule).
//! `tests/generate.rs` compiles 2,000 seeds, runs exact discovery on 300,
//! and checks that the constructs above occur; `tests/random.rs` checks
//! that discovery from the rules equals exact discovery on them.
//!
//! The text depends only on the seed and the options, through the ChaCha8
//! stream: a change to the generator changes the domains of every seed.

use std::collections::BTreeSet;
use std::fmt::Write;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use porl::model::CmpOp;

use crate::text::{compare, coords, member, Cmp, DIRECTIONS};

/// How large the random domains may be, and how rare their outcomes.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomOptions {
    /// The most states (the product of the variables' domains). Values
    /// below [`MIN_STATES`] are read as [`MIN_STATES`].
    pub max_states: u64,
    /// The smallest nonzero probability a written outcome may have: a
    /// clause's outcome, a move's intended direction, each slip outcome
    /// (`slip others P` gives each other direction P / 3, `slip sideways
    /// P` each side P / 2), and an `into` rule's outcome times the least
    /// likely way its move can go. `0`
    /// (the default) allows any, down to 0.001, which exact discovery must
    /// see and sampled discovery rarely does; a test that compares sampled
    /// discovery with exact can ask for 0.05. Read as at most
    /// [`MAX_MIN_PROBABILITY`]; not a number reads as 0.
    pub min_probability: f64,
}

impl Default for RandomOptions {
    fn default() -> Self {
        RandomOptions {
            max_states: 4096,
            min_probability: 0.0,
        }
    }
}

/// The largest [`RandomOptions::min_probability`] honoured: below a third,
/// so that three even outcomes always qualify.
pub const MAX_MIN_PROBABILITY: f64 = 0.2;

/// The smallest state budget [`random_domain_with`] works with.
pub const MIN_STATES: u64 = 16;

/// The `.dom` text of the random domain of `seed`, within the default
/// [`RandomOptions`] (at most 4,096 states).
pub fn random_domain(seed: u64) -> String {
    random_domain_with(seed, &RandomOptions::default())
}

/// The `.dom` text of the random domain of `seed`, within `opts`.
pub fn random_domain_with(seed: u64, opts: &RandomOptions) -> String {
    let mut g = Gen {
        rng: ChaCha8Rng::seed_from_u64(seed),
        budget: opts.max_states.max(MIN_STATES),
        min_p: if opts.min_probability.is_nan() {
            0.0
        } else {
            opts.min_probability.clamp(0.0, MAX_MIN_PROBABILITY)
        },
        product: 1,
        names: BTreeSet::new(),
        consts: Vec::new(),
        grids: Vec::new(),
        vars: Vec::new(),
        encs: Vec::new(),
        s0: Vec::new(),
        eq_pairs: Vec::new(),
        ord_pairs: Vec::new(),
    };
    g.draw();
    g.write(seed)
}

// ------------------------------------------------------------------ model

/// A const the generator declared.
struct Const {
    name: String,
    text: String,
    /// Its value, when it is an integer the generator may write in its place.
    int: Option<i64>,
    /// Its value, when it is a probability (`slip`, `p`).
    p: Option<f64>,
}

/// The walls of a drawn map. `true` is a wall.
struct Walls {
    /// East of `(x, y)`, at `y * w + x`; at `x = w - 1` the outer wall.
    east: Vec<bool>,
    /// North of `(x, y)`, at `y * w + x`; at `y = h - 1` the outer wall.
    north: Vec<bool>,
    /// South of `(x, 0)`.
    south: Vec<bool>,
    /// West of `(0, y)`.
    west: Vec<bool>,
}

impl Walls {
    fn has_door(&self, w: u32, h: u32) -> bool {
        let (w, h) = (w as usize, h as usize);
        (0..h).any(|y| !self.east[y * w + w - 1] || !self.west[y])
            || (0..w).any(|x| !self.north[(h - 1) * w + x] || !self.south[x])
    }
}

/// A landmark and how its `cell` statement names the cell.
struct Mark {
    name: String,
    cell: u32,
    letter: Option<char>,
    /// Whether the statement names the grid.
    qualified: bool,
}

/// A map letter that marks several cells, and the set its `cell`
/// statement names.
struct CellSet {
    name: String,
    letter: char,
    /// Sorted.
    cells: Vec<u32>,
    /// Whether the statement names the grid.
    qualified: bool,
}

struct Grid {
    name: String,
    w: u32,
    h: u32,
    /// The const that gives the width, if the width is written as one.
    w_const: Option<String>,
    walls: Option<Walls>,
    marks: Vec<Mark>,
    /// Cell sets, only on a grid with a map; disjoint from the landmarks.
    sets: Vec<CellSet>,
}

impl Grid {
    fn cells(&self) -> u32 {
        self.w * self.h
    }

    fn has_door(&self) -> bool {
        self.walls
            .as_ref()
            .is_some_and(|m| m.has_door(self.w, self.h))
    }

    /// The label of a cell, as the checker gives it: its landmark's name,
    /// or `(x,y)`.
    fn label(&self, cell: u32) -> String {
        match self.marks.iter().find(|m| m.cell == cell) {
            Some(m) => m.name.clone(),
            None => format!("({},{})", cell % self.w, cell / self.w),
        }
    }
}

enum Kind {
    /// `lo..lo + n - 1`; `hi` is the upper bound as written.
    Range {
        lo: i64,
        n: u32,
        hi: String,
    },
    Named(Vec<String>),
    Cell {
        grid: usize,
        extras: Vec<String>,
    },
}

struct Var {
    name: String,
    kind: Kind,
    /// The encoded object this range variable belongs to.
    enc: Option<usize>,
}

/// An object whose cell is encoded in range variables.
struct Enc {
    name: String,
    grid: usize,
    /// Its variables, with the expression of each.
    fields: Vec<(usize, String)>,
    /// Per cell, the value index of each field.
    codes: Vec<Vec<u32>>,
}

/// An operand of a comparison or a copy: a variable (a cell variable
/// included), or an encoded object, whose values are the cells of its grid.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum T {
    Var(usize),
    Obj(usize),
}

/// A condition, on value indices.
#[derive(Clone, Debug)]
enum C {
    True,
    False,
    Cmp(usize, Cmp, u32),
    In(usize, Vec<u32>),
    /// An encoded object on (`true`) or off a cell.
    At(usize, u32, bool),
    /// An encoded object on one of the cells (sorted).
    AtIn(usize, Vec<u32>),
    /// Two operands compared: `=` and `!=` by value name, the others by
    /// integer (range variables only).
    Rel(T, Cmp, T),
    And(Vec<C>),
    Or(Vec<C>),
    Not(Box<C>),
}

// ------------------------------------------------------------- generator

struct Gen {
    rng: ChaCha8Rng,
    budget: u64,
    /// [`RandomOptions::min_probability`], clamped.
    min_p: f64,
    /// The product of the domains declared so far.
    product: u64,
    names: BTreeSet<String>,
    consts: Vec<Const>,
    grids: Vec<Grid>,
    vars: Vec<Var>,
    encs: Vec<Enc>,
    /// One valid state: a value index per variable. Goals are false here and
    /// start conditions true.
    s0: Vec<u32>,
    /// Ordered pairs of distinct operands with a value name in common:
    /// those `=` and `!=` compare and a copy may read.
    eq_pairs: Vec<(T, T)>,
    /// Ordered pairs of distinct range variables, which `<` compares.
    ord_pairs: Vec<(usize, usize)>,
}

/// What the outcomes of one clause (or one `into` rule) may do, and what
/// they need of its guard.
struct Ctx {
    /// Whether the clause has a guard that conditions may be added to (not
    /// an `else`): a copy whose source can hold a value the target has no
    /// name for needs one.
    guarded: bool,
    /// Conditions the guard must include, one per guarded copy.
    reqs: Vec<C>,
    /// The operands the outcomes read, and the product of their sizes (the
    /// cases the clause is lowered to), at most `limit`.
    reads: Vec<T>,
    product: u64,
    limit: u64,
    /// The objects an `into` rule's move moves.
    moved: Vec<T>,
}

impl Ctx {
    fn new(guarded: bool, limit: u64, moved: Vec<T>) -> Ctx {
        Ctx {
            guarded,
            reqs: Vec::new(),
            reads: Vec::new(),
            product: 1,
            limit,
            moved,
        }
    }
}

/// Words for names, drawn without repeats so that no two things share one.
const THINGS: &[&str] = &[
    "table", "sink", "desk", "shelf", "dock", "gate", "lamp", "well", "bench", "chest", "hatch",
    "vent", "pad", "post", "altar", "forge",
];
const EXTRAS: &[&str] = &["bag", "pocket", "bin", "stomach", "hand", "vault", "cloud"];
const VALUES: &[&str] = &[
    "red", "green", "blue", "low", "mid", "high", "open", "shut", "idle", "busy", "hot", "cold",
    "wet", "dry", "full", "empty", "calm", "windy", "ready", "done", "only",
];
const RANGES: &[&str] = &[
    "level", "fuel", "count", "stage", "depth", "charge", "score",
];
const NAMED: &[&str] = &["light", "valve", "mode", "phase", "weather", "signal"];
const CELL_OBJECTS: &[&str] = &["box", "ball", "key", "cart", "coin", "crate"];
const ENC_OBJECTS: &[&str] = &["agent", "robot", "mouse", "rover"];
const GRIDS: &[&str] = &["room", "yard", "hall", "field"];
const SETS: &[&str] = &["holes", "pits", "traps", "puddles", "mud"];
const RULES: &[&str] = &[
    "push", "pull", "flip", "press", "toggle", "kick", "grab", "drop", "tap", "ring", "nudge",
];

impl Gen {
    fn chance(&mut self, p: f64) -> bool {
        self.rng.gen_bool(p)
    }

    /// Whether an outcome of probability `p` may be written: zero, or at
    /// least the options' smallest probability.
    fn allowed(&self, p: f64) -> bool {
        p <= 0.0 || p >= self.min_p - 1e-9
    }

    /// A name from `pool` not used yet (with a number if all are taken).
    fn fresh(&mut self, pool: &[&str]) -> String {
        self.fresh_where(pool, |_| true)
    }

    /// The first value of a named variable: like [`Gen::fresh`], but never a
    /// name one typo away from a grid's, which the checker reads as a
    /// misspelt grid (`var light : full | calm` beside `grid hall`).
    fn first_value(&mut self) -> String {
        let grids: Vec<String> = self.grids.iter().map(|g| g.name.clone()).collect();
        self.fresh_where(VALUES, |n| {
            porl::diagnostics::suggest(n, grids.iter()).is_none()
        })
    }

    /// A name from `pool` that `keep` accepts and is not used yet (with a
    /// number if all are taken).
    fn fresh_where(&mut self, pool: &[&str], keep: impl Fn(&str) -> bool) -> String {
        let free: Vec<&str> = pool
            .iter()
            .copied()
            .filter(|n| !self.names.contains(*n) && keep(n))
            .collect();
        let name = match free.choose(&mut self.rng) {
            Some(n) => n.to_string(),
            None => {
                let base = pool[0];
                (2..)
                    .map(|k| format!("{base}{k}"))
                    .find(|n| !self.names.contains(n) && keep(n))
                    .expect("an unused number far from every grid exists")
            }
        };
        self.names.insert(name.clone());
        name
    }

    fn fits(&self, size: u64) -> bool {
        self.product.saturating_mul(size) <= self.budget
    }

    fn add_var(&mut self, var: Var) -> usize {
        self.product *= u64::from(self.size(&var));
        self.vars.push(var);
        self.vars.len() - 1
    }

    /// The number of values of `var`.
    fn size(&self, var: &Var) -> u32 {
        match &var.kind {
            Kind::Range { n, .. } => *n,
            Kind::Named(v) => v.len() as u32,
            Kind::Cell { grid, extras } => self.grids[*grid].cells() + extras.len() as u32,
        }
    }

    fn var_size(&self, v: usize) -> u32 {
        self.size(&self.vars[v])
    }

    fn is_range(&self, v: usize) -> bool {
        matches!(self.vars[v].kind, Kind::Range { .. })
    }

    /// An integer const, declared now.
    fn int_const(&mut self, pool: &[&str], value: i64) -> String {
        let name = self.fresh(pool);
        self.consts.push(Const {
            name: name.clone(),
            text: value.to_string(),
            int: Some(value),
            p: None,
        });
        name
    }

    // ------------------------------------------------------------ drawing

    fn draw(&mut self) {
        self.draw_consts();
        let grids = match self.rng.gen_range(0..20) {
            0..=2 => 0,
            3..=16 => 1,
            _ => 2,
        };
        for _ in 0..grids {
            self.draw_grid();
        }
        for g in 0..self.grids.len() {
            self.draw_objects(g);
        }
        self.draw_plain_vars();
        self.draw_pairs();
        self.draw_start_state();
    }

    /// `slip`, a probability `p` and a reward `bonus`, each now and then,
    /// some computed from others.
    fn draw_consts(&mut self) {
        if self.chance(0.5) {
            // A slip used as `slip stay slip` or `slip others slip`.
            let options: Vec<f64> = [0.2, 0.1, 0.05, 0.5, 0.01]
                .into_iter()
                .filter(|&v| self.allowed(v) && self.allowed(1.0 - v) && self.allowed(v / 3.0))
                .collect();
            if let Some(&v) = options.choose(&mut self.rng) {
                self.names.insert("slip".to_string());
                self.consts.push(Const {
                    name: "slip".to_string(),
                    text: v.to_string(),
                    int: None,
                    p: Some(v),
                });
            }
        }
        if self.chance(0.4) {
            let name = self.fresh(&["p", "q"]);
            let (text, p) = match self.rng.gen_range(0..4) {
                0 => ("0.3", 0.3),
                1 => ("0.95", 0.95),
                2 => ("1 / 4", 0.25),
                _ => ("if 2 > 1 then 0.6 else 0.4", 0.6),
            };
            self.consts.push(Const {
                name,
                text: text.to_string(),
                int: None,
                p: Some(p),
            });
        }
        if self.chance(0.4) {
            let value = self.rng.gen_range(1..=10);
            let base = self.int_const(&["bonus", "prize"], value);
            if self.chance(0.5) {
                let name = self.fresh(&["double", "twice"]);
                self.consts.push(Const {
                    name,
                    text: format!("{base} * 2 - 1"),
                    int: None,
                    p: None,
                });
            }
        }
    }

    fn draw_grid(&mut self) {
        let name = self.fresh(GRIDS);
        let w = self.rng.gen_range(1..=4);
        let h = self.rng.gen_range(1..=4);
        let w_const = if self.chance(0.15) {
            Some(self.int_const(&["width", "wide"], i64::from(w)))
        } else {
            None
        };
        let walls = if self.chance(0.75) {
            let n = (w * h) as usize;
            let inner = *[0.0, 0.2, 0.4].choose(&mut self.rng).expect("nonempty");
            let door = *[0.0, 0.0, 0.1, 0.3]
                .choose(&mut self.rng)
                .expect("nonempty");
            let mut m = Walls {
                east: vec![false; n],
                north: vec![false; n],
                south: vec![true; w as usize],
                west: vec![true; h as usize],
            };
            for y in 0..h {
                for x in 0..w {
                    let i = (y * w + x) as usize;
                    m.east[i] = if x + 1 == w {
                        !self.chance(door)
                    } else {
                        self.chance(inner)
                    };
                    m.north[i] = if y + 1 == h {
                        !self.chance(door)
                    } else {
                        self.chance(inner)
                    };
                }
            }
            for k in 0..w as usize {
                m.south[k] = !self.chance(door);
            }
            for k in 0..h as usize {
                m.west[k] = !self.chance(door);
            }
            Some(m)
        } else {
            None
        };
        let mut grid = Grid {
            name,
            w,
            h,
            w_const,
            walls,
            marks: Vec::new(),
            sets: Vec::new(),
        };
        // Landmarks: up to three distinct cells.
        let mut cells: Vec<u32> = (0..grid.cells()).collect();
        cells.shuffle(&mut self.rng);
        let count = self.rng.gen_range(0..=3usize).min(cells.len());
        let letters: &[u8] = if self.grids.is_empty() {
            b"ABCDEFGHIJKLM"
        } else {
            b"NOPQRSTUVWXYZ"
        };
        for (k, &cell) in cells.iter().take(count).enumerate() {
            let name = self.fresh(THINGS);
            let letter = (grid.walls.is_some() && self.chance(0.6)).then(|| letters[k] as char);
            let qualified = self.chance(0.3);
            grid.marks.push(Mark {
                name,
                cell,
                letter,
                qualified,
            });
        }
        // Cell sets: a letter on several cells that no landmark names, now
        // and then two.
        let free = &cells[count..];
        if grid.walls.is_some() && free.len() >= 2 && self.chance(0.35) {
            let sets = if free.len() >= 4 && self.chance(0.25) {
                2
            } else {
                1
            };
            let letters = if self.grids.is_empty() {
                ['H', 'K']
            } else {
                ['W', 'X']
            };
            let mut rest = free;
            for (k, letter) in letters.into_iter().enumerate().take(sets) {
                let room = if k + 1 < sets {
                    rest.len() - 2
                } else {
                    rest.len()
                };
                let size = self.rng.gen_range(2..=room.min(4));
                let (taken, tail) = rest.split_at(size);
                rest = tail;
                let mut set: Vec<u32> = taken.to_vec();
                set.sort_unstable();
                let name = self.fresh(SETS);
                let qualified = self.chance(0.3);
                grid.sets.push(CellSet {
                    name,
                    letter,
                    cells: set,
                    qualified,
                });
            }
        }
        self.grids.push(grid);
    }

    /// Objects on grid `g`: an encoded one now and then, and cell variables.
    fn draw_objects(&mut self, g: usize) {
        if self.chance(0.6) {
            self.draw_encoded(g);
        }
        let count = self.rng.gen_range(0..=2);
        for _ in 0..count {
            let extras = match self.rng.gen_range(0..10) {
                0..=5 => 0,
                6..=8 => 1,
                _ => 2,
            };
            let size = u64::from(self.grids[g].cells()) + extras;
            if !self.fits(size) {
                continue;
            }
            let name = self.fresh(CELL_OBJECTS);
            let extras = (0..extras).map(|_| self.fresh(EXTRAS)).collect();
            self.add_var(Var {
                name,
                kind: Kind::Cell { grid: g, extras },
                enc: None,
            });
        }
    }

    /// An encoded object on grid `g`, in one of five encodings.
    fn draw_encoded(&mut self, g: usize) {
        let (w, h) = (self.grids[g].w as i64, self.grids[g].h as i64);
        let cells: Vec<(i64, i64)> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).collect();
        // Each field: a suffix, the expression, and its value per cell.
        type Field = (&'static str, String, Box<dyn Fn(i64, i64) -> i64>);
        let pick = self.rng.gen_range(0..5);
        let fields: Vec<Field> = match pick {
            0 => vec![
                ("x", "col".into(), Box::new(|c, _| c)),
                ("y", "row".into(), Box::new(|_, r| r)),
            ],
            1 => vec![(
                "cell",
                format!("col + {w} * row"),
                Box::new(move |c, r| c + w * r),
            )],
            2 => {
                let k = 2;
                let across = (w + k - 1) / k;
                vec![
                    (
                        "pos",
                        format!("col % {k} + {k} * (row % {k})"),
                        Box::new(move |c, r| c % k + k * (r % k)),
                    ),
                    (
                        "room",
                        format!("col / {k} + {across} * (row / {k})"),
                        Box::new(move |c, r| c / k + across * (r / k)),
                    ),
                ]
            }
            3 if w >= 2 => {
                let m = self.rng.gen_range(1..w);
                vec![
                    (
                        "a",
                        format!("if col < {m} then col else {m} + row"),
                        Box::new(move |c, r| if c < m { c } else { m + r }),
                    ),
                    (
                        "b",
                        format!("if col < {m} then row else col - {m}"),
                        Box::new(move |c, r| if c < m { r } else { c - m }),
                    ),
                ]
            }
            _ => vec![
                ("x", "col - 1".into(), Box::new(|c, _| c - 1)),
                (
                    "y",
                    format!("{} - row", h - 1),
                    Box::new(move |_, r| h - 1 - r),
                ),
            ],
        };
        let mut ranges = Vec::new();
        let mut size = 1u64;
        for f in &fields {
            let vals: Vec<i64> = cells.iter().map(|&(c, r)| (f.2)(c, r)).collect();
            let lo = *vals.iter().min().expect("a grid has a cell");
            let hi = *vals.iter().max().expect("a grid has a cell");
            let spare = i64::from(self.chance(0.3));
            ranges.push((lo, hi + spare, vals));
            size *= (hi + spare - lo + 1) as u64;
        }
        if !self.fits(size) {
            return;
        }
        let name = self.fresh(ENC_OBJECTS);
        let e = self.encs.len();
        let mut out = Vec::new();
        let mut codes = vec![Vec::new(); cells.len()];
        for ((suffix, expr, _), (lo, hi, vals)) in fields.into_iter().zip(ranges) {
            let vname = format!("{name}_{suffix}");
            self.names.insert(vname.clone());
            let v = self.add_var(Var {
                name: vname,
                kind: Kind::Range {
                    lo,
                    n: (hi - lo + 1) as u32,
                    hi: hi.to_string(),
                },
                enc: Some(e),
            });
            for (cell, val) in vals.iter().enumerate() {
                codes[cell].push((val - lo) as u32);
            }
            out.push((v, expr));
        }
        self.encs.push(Enc {
            name,
            grid: g,
            fields: out,
            codes,
        });
    }

    /// Range and named variables; at least one variable in all.
    fn draw_plain_vars(&mut self) {
        if self.chance(0.2) {
            // A single value: a context that never varies.
            let name = self.fresh(RANGES);
            let kind = if self.chance(0.5) {
                Kind::Range {
                    lo: 0,
                    n: 1,
                    hi: "0".into(),
                }
            } else {
                Kind::Named(vec![self.first_value()])
            };
            self.add_var(Var {
                name,
                kind,
                enc: None,
            });
        }
        if self.chance(0.35) {
            self.draw_landmark_var();
        }
        let count = self.rng.gen_range(0..=3);
        for _ in 0..count {
            if self.chance(0.55) {
                let n = self.rng.gen_range(2..=5u32);
                if !self.fits(u64::from(n)) {
                    continue;
                }
                let lo = *[0, 0, 0, 1, -1, -2]
                    .choose(&mut self.rng)
                    .expect("nonempty");
                let hi_value = lo + i64::from(n) - 1;
                let hi = if self.chance(0.2) {
                    self.int_const(&["top", "cap"], hi_value)
                } else {
                    hi_value.to_string()
                };
                let name = self.fresh(RANGES);
                self.add_var(Var {
                    name,
                    kind: Kind::Range { lo, n, hi },
                    enc: None,
                });
            } else {
                let n = self.rng.gen_range(2..=4);
                if !self.fits(n) {
                    continue;
                }
                let name = self.fresh(NAMED);
                // Now and then some values of another named variable, which
                // comparisons and copies between the two match by name.
                let others: Vec<usize> = (0..self.vars.len())
                    .filter(|&v| matches!(self.vars[v].kind, Kind::Named(_)))
                    .collect();
                let mut values: Vec<String> = match others.choose(&mut self.rng) {
                    Some(&o) if self.chance(0.5) => {
                        let Kind::Named(theirs) = &self.vars[o].kind else {
                            unreachable!("a named variable")
                        };
                        let mut theirs = theirs.clone();
                        theirs.shuffle(&mut self.rng);
                        theirs.truncate(self.rng.gen_range(1..=theirs.len().min(n as usize)));
                        theirs
                    }
                    _ => vec![self.first_value()],
                };
                while (values.len() as u64) < n {
                    values.push(self.fresh(VALUES));
                }
                self.safe_first(&mut values);
                self.add_var(Var {
                    name,
                    kind: Kind::Named(values),
                    enc: None,
                });
            }
        }
        if self.vars.is_empty() {
            let name = self.fresh(RANGES);
            self.add_var(Var {
                name,
                kind: Kind::Range {
                    lo: 0,
                    n: 2,
                    hi: "1".into(),
                },
                enc: None,
            });
        }
    }

    /// A variable whose values are landmark names of one grid, and maybe
    /// one more (Taxi's `passenger : R | G | Y | B | in_taxi`): objects on
    /// that grid compare with it and copy from and to it by name.
    fn draw_landmark_var(&mut self) {
        let grids: Vec<usize> = (0..self.grids.len())
            .filter(|&g| !self.grids[g].marks.is_empty())
            .collect();
        let Some(&g) = grids.choose(&mut self.rng) else {
            return;
        };
        let mut values: Vec<String> = self.grids[g].marks.iter().map(|m| m.name.clone()).collect();
        values.shuffle(&mut self.rng);
        values.truncate(self.rng.gen_range(1..=values.len()));
        let extra = self.chance(0.5);
        if !self.fits(values.len() as u64 + u64::from(extra)) {
            return;
        }
        let name = self.fresh(NAMED);
        if extra {
            values.push(self.fresh(VALUES));
        }
        self.safe_first(&mut values);
        self.add_var(Var {
            name,
            kind: Kind::Named(values),
            enc: None,
        });
    }

    /// Puts first a value that is no typo of a grid's name (see
    /// [`Gen::first_value`]), or replaces the first by a fresh one.
    fn safe_first(&mut self, values: &mut [String]) {
        let grids: Vec<String> = self.grids.iter().map(|g| g.name.clone()).collect();
        match values
            .iter()
            .position(|n| porl::diagnostics::suggest(n, grids.iter()).is_none())
        {
            Some(k) => values.swap(0, k),
            None => values[0] = self.first_value(),
        }
    }

    /// Every operand: the variables, then the encoded objects.
    fn terms(&self) -> Vec<T> {
        (0..self.vars.len())
            .map(T::Var)
            .chain((0..self.encs.len()).map(T::Obj))
            .collect()
    }

    /// The labels of an operand's values, as the checker gives them.
    fn labels(&self, t: T) -> Vec<String> {
        match t {
            T::Var(v) => match &self.vars[v].kind {
                Kind::Range { lo, n, .. } => {
                    (0..i64::from(*n)).map(|k| (lo + k).to_string()).collect()
                }
                Kind::Named(values) => values.clone(),
                Kind::Cell { grid, extras } => {
                    let g = &self.grids[*grid];
                    (0..g.cells())
                        .map(|c| g.label(c))
                        .chain(extras.iter().cloned())
                        .collect()
                }
            },
            T::Obj(e) => {
                let g = &self.grids[self.encs[e].grid];
                (0..g.cells()).map(|c| g.label(c)).collect()
            }
        }
    }

    fn term_size(&self, t: T) -> u32 {
        match t {
            T::Var(v) => self.var_size(v),
            T::Obj(e) => self.encs[e].codes.len() as u32,
        }
    }

    fn term_name(&self, t: T) -> &str {
        match t {
            T::Var(v) => &self.vars[v].name,
            T::Obj(e) => &self.encs[e].name,
        }
    }

    /// Whether `t` may be assigned: a variable outside any encoding, or an
    /// encoded object (its whole code).
    fn assignable(&self, t: T) -> bool {
        match t {
            T::Var(v) => self.vars[v].enc.is_none(),
            T::Obj(_) => true,
        }
    }

    /// The grid an operand's values are cells of, if any.
    fn term_grid(&self, t: T) -> Option<usize> {
        match t {
            T::Var(v) => match self.vars[v].kind {
                Kind::Cell { grid, .. } => Some(grid),
                _ => None,
            },
            T::Obj(e) => Some(self.encs[e].grid),
        }
    }

    /// The pairs of operands that comparisons and copies may relate.
    fn draw_pairs(&mut self) {
        let terms = self.terms();
        let labels: Vec<BTreeSet<String>> = terms
            .iter()
            .map(|&t| self.labels(t).into_iter().collect())
            .collect();
        for (i, &a) in terms.iter().enumerate() {
            for (j, &b) in terms.iter().enumerate() {
                if i != j && !labels[i].is_disjoint(&labels[j]) {
                    self.eq_pairs.push((a, b));
                }
            }
        }
        let ranges: Vec<usize> = (0..self.vars.len()).filter(|&v| self.is_range(v)).collect();
        for &a in &ranges {
            for &b in &ranges {
                if a != b {
                    self.ord_pairs.push((a, b));
                }
            }
        }
    }

    /// The anchor state: every encoded object on some cell, every other
    /// variable on any value.
    fn draw_start_state(&mut self) {
        self.s0 = vec![0; self.vars.len()];
        for v in 0..self.vars.len() {
            if self.vars[v].enc.is_none() {
                self.s0[v] = self.rng.gen_range(0..self.var_size(v));
            }
        }
        for e in 0..self.encs.len() {
            let cell = self.rng.gen_range(0..self.encs[e].codes.len());
            for (k, &(v, _)) in self.encs[e].fields.iter().enumerate() {
                self.s0[v] = self.encs[e].codes[cell][k];
            }
        }
    }

    // --------------------------------------------------------- conditions

    /// The cell of encoded object `e` in the state `st`, if its code is one.
    fn cell_of(&self, e: usize, st: &[u32]) -> Option<u32> {
        let enc = &self.encs[e];
        enc.codes
            .iter()
            .position(|code| code.iter().zip(&enc.fields).all(|(&c, &(v, _))| st[v] == c))
            .map(|c| c as u32)
    }

    fn eval(&self, c: &C, st: &[u32]) -> bool {
        match c {
            C::True => true,
            C::False => false,
            C::Cmp(v, op, x) => op.holds(st[*v], *x),
            C::In(v, xs) => xs.contains(&st[*v]),
            C::At(e, cell, on) => (self.cell_of(*e, st) == Some(*cell)) == *on,
            C::AtIn(e, cells) => self.cell_of(*e, st).is_some_and(|c| cells.contains(&c)),
            C::Rel(a, op, b) => self.relates(*a, *op, *b, st),
            C::And(cs) => cs.iter().all(|c| self.eval(c, st)),
            C::Or(cs) => cs.iter().any(|c| self.eval(c, st)),
            C::Not(c) => !self.eval(c, st),
        }
    }

    /// The label of an operand's value in the state `st`: none for an
    /// encoded object whose code no cell has.
    fn label_at(&self, t: T, st: &[u32]) -> Option<String> {
        match t {
            T::Var(v) => self.labels(t).into_iter().nth(st[v] as usize),
            T::Obj(e) => self
                .cell_of(e, st)
                .map(|c| self.grids[self.encs[e].grid].label(c)),
        }
    }

    /// `a OP b` in the state `st`, as the checker lowers it.
    fn relates(&self, a: T, op: Cmp, b: T, st: &[u32]) -> bool {
        if !op.is_order() {
            let same = match (self.label_at(a, st), self.label_at(b, st)) {
                (Some(x), Some(y)) => x == y,
                _ => false,
            };
            return same == (op.op == CmpOp::Eq);
        }
        let int = |t: T| match t {
            T::Var(v) => match self.vars[v].kind {
                Kind::Range { lo, .. } => lo + i64::from(st[v]),
                _ => unreachable!("only range variables are ordered"),
            },
            T::Obj(_) => unreachable!("only range variables are ordered"),
        };
        op.holds(int(a), int(b))
    }

    /// A comparison between two operands, if any two are comparable:
    /// by value name, or by integer between range variables.
    fn relation(&mut self) -> Option<C> {
        if !self.ord_pairs.is_empty() && (self.eq_pairs.is_empty() || self.chance(0.35)) {
            let &(a, b) = self.ord_pairs.choose(&mut self.rng).expect("nonempty");
            let op = *Cmp::ORDERS.choose(&mut self.rng).expect("nonempty");
            return Some(C::Rel(T::Var(a), op, T::Var(b)));
        }
        // Pairs matched by name rather than integer, mostly.
        let named: Vec<(T, T)> = self
            .eq_pairs
            .iter()
            .copied()
            .filter(|&(a, b)| !(self.is_term_range(a) && self.is_term_range(b)))
            .collect();
        let pool = if !named.is_empty() && self.chance(0.7) {
            named
        } else {
            self.eq_pairs.clone()
        };
        let &(a, b) = pool.choose(&mut self.rng)?;
        let op = match self.rng.gen_range(0..10) {
            0..=5 => Cmp::EQ,
            6..=8 => Cmp::NE,
            _ => Cmp::EQ_EQ,
        };
        Some(C::Rel(a, op, b))
    }

    fn is_term_range(&self, t: T) -> bool {
        matches!(t, T::Var(v) if self.is_range(v))
    }

    /// An operand on a grid with cell sets in one of them (and maybe one
    /// more cell), if there is such an operand.
    fn set_atom(&mut self) -> Option<C> {
        let cands: Vec<(T, usize)> = self
            .terms()
            .into_iter()
            .filter_map(|t| self.term_grid(t).map(|g| (t, g)))
            .filter(|&(_, g)| !self.grids[g].sets.is_empty())
            .collect();
        let &(t, g) = cands.choose(&mut self.rng)?;
        let k = self.rng.gen_range(0..self.grids[g].sets.len());
        let mut cells = self.grids[g].sets[k].cells.clone();
        if self.chance(0.3) {
            let other = self.rng.gen_range(0..self.grids[g].cells());
            if !cells.contains(&other) {
                cells.push(other);
                cells.sort_unstable();
            }
        }
        Some(match t {
            T::Var(v) => C::In(v, cells),
            T::Obj(e) => C::AtIn(e, cells),
        })
    }

    /// A random atom over any variable or encoded object.
    fn atom(&mut self) -> C {
        if self.chance(0.12) {
            if let Some(c) = self.relation() {
                return c;
            }
        }
        if self.chance(0.1) {
            if let Some(c) = self.set_atom() {
                return c;
            }
        }
        if !self.encs.is_empty() && self.chance(0.15) {
            let e = self.rng.gen_range(0..self.encs.len());
            let cells = self.encs[e].codes.len() as u32;
            if cells >= 3 && self.chance(0.25) {
                let mut xs: Vec<u32> = (0..cells).collect();
                xs.shuffle(&mut self.rng);
                xs.truncate(self.rng.gen_range(2..cells as usize));
                xs.sort_unstable();
                return C::AtIn(e, xs);
            }
            let cell = self.rng.gen_range(0..cells);
            return C::At(e, cell, self.chance(0.7));
        }
        let v = self.rng.gen_range(0..self.vars.len());
        let n = self.var_size(v);
        let x = self.rng.gen_range(0..n);
        let range = self.is_range(v);
        match self.rng.gen_range(0..10) {
            0..=3 => C::Cmp(
                v,
                if self.chance(0.1) {
                    Cmp::EQ_EQ
                } else {
                    Cmp::EQ
                },
                x,
            ),
            4 => C::Cmp(v, Cmp::NE, x),
            5..=7 if range => {
                let op = *Cmp::ORDERS.choose(&mut self.rng).expect("nonempty");
                C::Cmp(v, op, x)
            }
            _ if n >= 3 => {
                let mut xs: Vec<u32> = (0..n).collect();
                xs.shuffle(&mut self.rng);
                xs.truncate(self.rng.gen_range(2..n as usize));
                xs.sort_unstable();
                C::In(v, xs)
            }
            _ => C::Cmp(v, Cmp::EQ, x),
        }
    }

    /// The negation of `c`, written without `!` where an operator can say it.
    fn negate(&mut self, c: C) -> C {
        match c {
            C::True => C::False,
            C::False => C::True,
            C::Cmp(v, op, x) if self.chance(0.7) => C::Cmp(v, op.negated(), x),
            C::At(e, cell, on) if self.chance(0.7) => C::At(e, cell, !on),
            C::Rel(a, op, b) if self.chance(0.7) => C::Rel(a, op.negated(), b),
            other => C::Not(Box::new(other)),
        }
    }

    /// An atom that holds in the anchor state (`want`) or does not.
    fn atom_with(&mut self, want: bool) -> C {
        let a = self.atom();
        if self.eval(&a, &self.s0.clone()) == want {
            a
        } else {
            self.negate(a)
        }
    }

    /// A small condition that holds in the anchor state (`want`) or not.
    fn cond_with(&mut self, want: bool, depth: u32) -> C {
        if depth == 0 {
            return self.atom_with(want);
        }
        match self.rng.gen_range(0..10) {
            0..=4 => self.atom_with(want),
            5..=6 => {
                // An `&`: all hold, or one fails.
                let (a, b) = if want {
                    (true, true)
                } else {
                    (false, self.chance(0.5))
                };
                let mut parts = vec![self.cond_with(a, depth - 1), self.cond_with(b, depth - 1)];
                parts.shuffle(&mut self.rng);
                C::And(parts)
            }
            7..=8 => {
                let (a, b) = if want {
                    (true, self.chance(0.5))
                } else {
                    (false, false)
                };
                let mut parts = vec![self.cond_with(a, depth - 1), self.cond_with(b, depth - 1)];
                parts.shuffle(&mut self.rng);
                C::Or(parts)
            }
            _ => C::Not(Box::new(self.cond_with(!want, depth - 1))),
        }
    }

    /// A condition that holds exactly for the values `set` (sorted, neither
    /// empty nor every value) of variable `v`.
    fn set_cond(&mut self, v: usize, set: &[u32]) -> C {
        let n = self.var_size(v);
        let range = self.is_range(v);
        let (first, last) = (set[0], set[set.len() - 1]);
        let contiguous = last - first + 1 == set.len() as u32;
        if set.len() == 1 {
            return C::Cmp(v, Cmp::EQ, first);
        }
        if set.len() as u32 == n - 1 && self.chance(0.5) {
            let missing = (0..n).find(|x| !set.contains(x)).expect("one is missing");
            return C::Cmp(v, Cmp::NE, missing);
        }
        if range && contiguous {
            if first == 0 {
                return if self.chance(0.5) {
                    C::Cmp(v, Cmp::LT, last + 1)
                } else {
                    C::Cmp(v, Cmp::LE, last)
                };
            }
            if last == n - 1 {
                return if self.chance(0.5) {
                    C::Cmp(v, Cmp::GT, first - 1)
                } else {
                    C::Cmp(v, Cmp::GE, first)
                };
            }
            return C::And(vec![C::Cmp(v, Cmp::GE, first), C::Cmp(v, Cmp::LE, last)]);
        }
        match self.rng.gen_range(0..3) {
            0 => C::Or(set.iter().map(|&x| C::Cmp(v, Cmp::EQ, x)).collect()),
            1 => {
                let rest: Vec<u32> = (0..n).filter(|x| !set.contains(x)).collect();
                C::Not(Box::new(C::In(v, rest)))
            }
            _ => C::In(v, set.to_vec()),
        }
    }

    /// A guard that no valid state satisfies.
    fn never(&mut self) -> C {
        let v = self.rng.gen_range(0..self.vars.len());
        let x = self.rng.gen_range(0..self.var_size(v));
        let n = self.var_size(v);
        match self.rng.gen_range(0..5) {
            0 => C::False,
            1 => C::And(vec![C::Cmp(v, Cmp::EQ, x), C::Cmp(v, Cmp::NE, x)]),
            2 if self.is_range(v) => {
                if self.chance(0.5) {
                    C::Cmp(v, Cmp::LT, 0)
                } else {
                    C::Cmp(v, Cmp::GT, n - 1)
                }
            }
            3 => self.spare_code().unwrap_or(C::Not(Box::new(C::True))),
            _ => C::Not(Box::new(C::True)),
        }
    }

    /// The code of an encoded object that no cell has (a combination of
    /// its variables' values that is never a valid state), if one exists.
    fn spare_code(&self) -> Option<C> {
        self.encs.iter().find_map(|enc| {
            let sizes: Vec<u32> = enc.fields.iter().map(|&(v, _)| self.var_size(v)).collect();
            let total: u32 = sizes.iter().product();
            (0..total).find_map(|index| {
                // Mixed radix, the last field fastest.
                let mut rest = index;
                let mut tuple = vec![0; sizes.len()];
                for (k, &size) in sizes.iter().enumerate().rev() {
                    tuple[k] = rest % size;
                    rest /= size;
                }
                (!enc.codes.contains(&tuple)).then(|| {
                    C::And(
                        enc.fields
                            .iter()
                            .zip(&tuple)
                            .map(|(&(v, _), &t)| C::Cmp(v, Cmp::EQ, t))
                            .collect(),
                    )
                })
            })
        })
    }

    /// The guards of an action's clauses: disjoint, some maybe never true;
    /// and whether the last must be written `else` (its guard is then
    /// `None`: it holds where no other does).
    fn guards(&mut self, clauses: usize) -> (Vec<Option<C>>, bool) {
        if clauses == 1 {
            let guard = match self.rng.gen_range(0..10) {
                0..=2 => None,
                3 => Some(self.never()),
                _ => {
                    let want = self.chance(0.5);
                    Some(self.cond_with(want, 2))
                }
            };
            return (vec![guard], false);
        }
        if clauses == 2 && self.chance(0.15) {
            // Any condition, and `else` for the rest.
            let want = self.chance(0.5);
            return (vec![Some(self.cond_with(want, 2)), None], true);
        }
        let split = if self.chance(0.25) {
            self.relation_split(clauses)
        } else {
            None
        };
        let keyed: Vec<usize> = (0..self.vars.len())
            .filter(|&v| self.var_size(v) >= 2)
            .collect();
        let small: Vec<usize> = keyed
            .iter()
            .copied()
            .filter(|&v| self.var_size(v) <= 5)
            .collect();
        let mut out: Vec<Option<C>> = if let Some(split) = split {
            split
        } else if small.len() >= 2 && self.chance(0.4) {
            // Two variables jointly: each clause a set of value pairs.
            let mut pair = small.clone();
            pair.shuffle(&mut self.rng);
            let (y, z) = (pair[0], pair[1]);
            let (ny, nz) = (self.var_size(y), self.var_size(z));
            let style = self.rng.gen_range(0..3);
            let mut sets: Vec<Vec<(u32, u32)>> = vec![Vec::new(); clauses];
            for i in 0..ny {
                for j in 0..nz {
                    let k = match style {
                        // The diagonal and the rest.
                        0 => Some(if i == j { 0 } else { 1 }),
                        // Parity: (y + z) mod the number of clauses.
                        1 => Some(((i + j) as usize) % clauses),
                        _ => {
                            let k = self.rng.gen_range(0..=clauses);
                            (k < clauses).then_some(k)
                        }
                    };
                    if let Some(k) = k {
                        sets[k].push((i, j));
                    }
                }
            }
            sets.into_iter()
                .map(|set| Some(self.pairs_cond(y, z, &set)))
                .collect()
        } else if let Some(&v) = keyed.choose(&mut self.rng) {
            // One variable: a partition of its values.
            let n = self.var_size(v);
            let mut sets: Vec<Vec<u32>> = vec![Vec::new(); clauses];
            let mut values: Vec<u32> = (0..n).collect();
            values.shuffle(&mut self.rng);
            for (i, x) in values.into_iter().enumerate() {
                // Every clause gets a value first, then any, or none.
                let k = if i < clauses {
                    i
                } else {
                    self.rng.gen_range(0..=clauses)
                };
                if k < clauses {
                    sets[k].push(x);
                }
            }
            sets.into_iter()
                .map(|mut set| {
                    set.sort_unstable();
                    Some(if set.is_empty() {
                        self.never()
                    } else if set.len() as u32 == n {
                        C::True
                    } else {
                        self.set_cond(v, &set)
                    })
                })
                .collect()
        } else {
            // Nothing to split on: one clause may hold, the others never.
            (0..clauses)
                .map(|k| Some(if k == 0 { C::True } else { self.never() }))
                .collect()
        };
        // Narrow some clauses further: they stay disjoint.
        for g in out.iter_mut() {
            if self.chance(0.3) {
                let extra = self.atom();
                let guard = g.take().expect("every clause has a guard");
                *g = Some(C::And(vec![guard, extra]));
            }
        }
        if self.chance(0.2) {
            let k = self.rng.gen_range(0..clauses);
            out[k] = Some(self.never());
        }
        (out, false)
    }

    /// Clauses split on a comparison between two operands (`x < y`,
    /// `x = y`, `x > y`; `a = b`, `a != b`), if two are comparable.
    fn relation_split(&mut self, clauses: usize) -> Option<Vec<Option<C>>> {
        let ordered = !self.ord_pairs.is_empty()
            && (clauses == 3 || self.eq_pairs.is_empty() || self.chance(0.4));
        let mut parts = if ordered {
            let &(x, y) = self.ord_pairs.choose(&mut self.rng).expect("nonempty");
            let (x, y) = (T::Var(x), T::Var(y));
            if clauses == 3 {
                // `=` needs an integer in common (`porl::incomparable`).
                let eq = if self.eq_pairs.contains(&(x, y)) {
                    C::Rel(x, Cmp::EQ, y)
                } else {
                    C::And(vec![C::Rel(x, Cmp::LE, y), C::Rel(x, Cmp::GE, y)])
                };
                vec![C::Rel(x, Cmp::LT, y), eq, C::Rel(x, Cmp::GT, y)]
            } else if self.chance(0.5) {
                vec![C::Rel(x, Cmp::LT, y), C::Rel(x, Cmp::GE, y)]
            } else {
                vec![C::Rel(x, Cmp::LE, y), C::Rel(x, Cmp::GT, y)]
            }
        } else {
            let &(a, b) = self.eq_pairs.choose(&mut self.rng)?;
            let ne = C::Rel(a, Cmp::NE, b);
            let mut parts = vec![C::Rel(a, Cmp::EQ, b)];
            if clauses == 3 {
                let extra = self.atom();
                parts.push(C::And(vec![ne.clone(), extra.clone()]));
                parts.push(C::And(vec![ne, C::Not(Box::new(extra))]));
            } else {
                parts.push(ne);
            }
            parts
        };
        parts.shuffle(&mut self.rng);
        Some(parts.into_iter().map(Some).collect())
    }

    /// `guard` with the conditions `reqs` a clause's outcomes need.
    fn with_reqs(&mut self, guard: Option<C>, reqs: Vec<C>) -> Option<C> {
        if reqs.is_empty() {
            return guard;
        }
        let mut parts: Vec<C> = guard.into_iter().chain(reqs).collect();
        parts.shuffle(&mut self.rng);
        Some(if parts.len() == 1 {
            parts.pop().expect("one part")
        } else {
            C::And(parts)
        })
    }

    /// The pairs `set` of values of `y` and `z`, grouped by `y`.
    fn pairs_cond(&mut self, y: usize, z: usize, set: &[(u32, u32)]) -> C {
        if set.is_empty() {
            return self.never();
        }
        let nz = self.var_size(z);
        let mut parts = Vec::new();
        let ys: BTreeSet<u32> = set.iter().map(|p| p.0).collect();
        for a in ys {
            let zs: Vec<u32> = set.iter().filter(|p| p.0 == a).map(|p| p.1).collect();
            let head = C::Cmp(y, Cmp::EQ, a);
            if zs.len() as u32 == nz {
                parts.push(head);
            } else {
                let tail = self.set_cond(z, &zs);
                parts.push(C::And(vec![head, tail]));
            }
        }
        if parts.len() == 1 {
            parts.pop().expect("one part")
        } else {
            C::Or(parts)
        }
    }

    // ------------------------------------------------------------ writing

    /// The text of value `x` of variable `v`.
    fn value(&mut self, v: usize, x: u32) -> String {
        match &self.vars[v].kind {
            Kind::Range { lo, .. } => {
                let value = lo + i64::from(x);
                let named = self
                    .consts
                    .iter()
                    .find(|c| c.int == Some(value))
                    .map(|c| c.name.clone());
                match named {
                    Some(name) if self.rng.gen_bool(0.5) => name,
                    _ => value.to_string(),
                }
            }
            Kind::Named(values) => values[x as usize].clone(),
            Kind::Cell { grid, extras } => {
                let grid = *grid;
                let cells = self.grids[grid].cells();
                if x >= cells {
                    extras[(x - cells) as usize].clone()
                } else {
                    self.cell_text(grid, x)
                }
            }
        }
    }

    /// A cell of grid `g`: its landmark's name or its coordinates.
    fn cell_text(&mut self, g: usize, cell: u32) -> String {
        let grid = &self.grids[g];
        let (x, y) = (cell % grid.w, cell / grid.w);
        let mark = grid
            .marks
            .iter()
            .find(|m| m.cell == cell)
            .map(|m| m.name.clone());
        match mark {
            Some(name) if self.rng.gen_bool(0.8) => name,
            _ => coords(x, y),
        }
    }

    fn cond_text(&mut self, c: &C) -> String {
        match c {
            C::True => "true".into(),
            C::False => "false".into(),
            C::Cmp(v, op, x) => {
                let value = self.value(*v, *x);
                compare(&self.vars[*v].name, *op, &value)
            }
            C::In(v, xs) => {
                let name = self.vars[*v].name.clone();
                if let Kind::Cell { grid, .. } = self.vars[*v].kind {
                    let cells = self.grids[grid].cells();
                    let (on, off): (Vec<u32>, Vec<u32>) = xs.iter().partition(|&&x| x < cells);
                    let extras: Vec<String> = off.iter().map(|&x| self.value(*v, x)).collect();
                    return self.in_text(&name, grid, &on, extras);
                }
                let values: Vec<String> = xs.iter().map(|&x| self.value(*v, x)).collect();
                member(&name, &values)
            }
            C::At(e, cell, on) => {
                let g = self.encs[*e].grid;
                let text = self.cell_text(g, *cell);
                let op = if *on { Cmp::EQ } else { Cmp::NE };
                compare(&self.encs[*e].name, op, &text)
            }
            C::AtIn(e, cells) => {
                let name = self.encs[*e].name.clone();
                self.in_text(&name, self.encs[*e].grid, cells, Vec::new())
            }
            C::Rel(a, op, b) => compare(self.term_name(*a), *op, self.term_name(*b)),
            C::And(cs) => cs
                .iter()
                .map(|c| match c {
                    C::Or(_) => format!("({})", self.cond_text(c)),
                    _ => self.cond_text(c),
                })
                .collect::<Vec<_>>()
                .join(" & "),
            C::Or(cs) => cs
                .iter()
                .map(|c| self.cond_text(c))
                .collect::<Vec<_>>()
                .join(" | "),
            C::Not(c) => match **c {
                C::And(_) | C::Or(_) => format!("!({})", self.cond_text(c)),
                _ => format!("!{}", self.cond_text(c)),
            },
        }
    }

    /// `NAME in {…}` over cells of grid `g` (and extra values): a cell set
    /// whose cells are all in the list is written by its name, mostly, and
    /// a list of one set alone as `NAME in SET` now and then.
    fn in_text(&mut self, name: &str, g: usize, cells: &[u32], extras: Vec<String>) -> String {
        let mut rest = cells.to_vec();
        let mut parts = Vec::new();
        for k in 0..self.grids[g].sets.len() {
            let set = &self.grids[g].sets[k];
            if set.cells.iter().all(|c| rest.contains(c)) && self.rng.gen_bool(0.8) {
                rest.retain(|c| !set.cells.contains(c));
                parts.push(set.name.clone());
            }
        }
        let sets = parts.len();
        for c in rest {
            let text = self.cell_text(g, c);
            parts.push(text);
        }
        parts.extend(extras);
        if sets == 1 && parts.len() == 1 && self.chance(0.6) {
            return format!("{name} in {}", parts[0]);
        }
        member(name, &parts)
    }

    /// A number written as a literal or with a const.
    fn probability_text(&self, thousandths: u32) -> String {
        if thousandths == 1000 {
            "1".into()
        } else {
            (f64::from(thousandths) / 1000.0).to_string()
        }
    }

    fn reward_text(&mut self) -> String {
        let ints: Vec<String> = self
            .consts
            .iter()
            .filter(|c| c.int.is_some())
            .map(|c| c.name.clone())
            .collect();
        match ints.choose(&mut self.rng) {
            Some(name) if self.rng.gen_bool(0.4) => {
                let name = name.clone();
                match self.rng.gen_range(0..3) {
                    0 => name,
                    1 => format!("-{name}"),
                    _ => format!("{name} * 2"),
                }
            }
            _ => self.rng.gen_range(-5..=10).to_string(),
        }
    }

    /// A move's slip clause, and the smallest nonzero probability of the
    /// ways a move can go.
    fn slip_text(&mut self) -> (String, f64) {
        let slip = self
            .consts
            .iter()
            .find(|c| c.name == "slip")
            .and_then(|c| c.p);
        let kind = self.rng.gen_range(0..20);
        let (word, ways) = match kind {
            0..=3 => return (String::new(), 1.0),
            4..=5 => return (" slip none".into(), 1.0),
            6..=10 => ("stay", 1.0),
            11..=12 => ("others", 3.0),
            13..=15 => ("sideways", 2.0),
            _ => return self.relative_slip(slip),
        };
        // Slip `p`: the intended move with `1 - p`, each of the `ways`
        // others with `p / ways`.
        let fine = |g: &Gen, p: f64| g.allowed(1.0 - p) && g.allowed(p / ways);
        let (text, p) = match slip {
            Some(v) if fine(self, v) && self.chance(0.5) => ("slip".to_string(), v),
            _ => {
                let mut options: Vec<(String, f64)> = [0.2, 0.1, 0.01, 0.5, 0.0, 1.0]
                    .into_iter()
                    .map(|v| (v.to_string(), v))
                    .collect();
                if word == "sideways" {
                    // FrozenLake's slippery ice.
                    options.push(("2 / 3".into(), 2.0 / 3.0));
                }
                options.retain(|&(_, v)| fine(self, v));
                options
                    .choose(&mut self.rng)
                    .expect("0 and 1 are always allowed")
                    .clone()
            }
        };
        let least = [1.0 - p, p / ways]
            .into_iter()
            .filter(|&q| q > 0.0)
            .fold(1.0, f64::min);
        (format!(" slip {word} {text}"), least)
    }

    /// The general slip: some of `left`, `right`, `back` and `stay` with
    /// their probabilities, now and then with `forward` (then the list sums
    /// to 1), or all off the intended way (`left 0.5, right 0.5`).
    fn relative_slip(&mut self, slip: Option<f64>) -> (String, f64) {
        let floor = self.min_p * 1000.0 - 1e-6;
        let options: Vec<u32> = [10, 50, 100, 150, 200, 250]
            .into_iter()
            .filter(|&t| f64::from(t) >= floor)
            .collect();
        let mut dirs = vec!["left", "right", "back", "stay"];
        dirs.shuffle(&mut self.rng);
        let mut parts: Vec<(&str, String, u32)> = Vec::new();
        let mut total = 0;
        if self.chance(0.1) {
            parts.push(("left", "0.5".into(), 500));
            parts.push(("right", "0.5".into(), 500));
            total = 1000;
        } else {
            let take = self.rng.gen_range(1..=dirs.len());
            for (k, d) in dirs.into_iter().take(take).enumerate() {
                let (text, t) = match slip {
                    Some(v) if k == 0 && self.allowed(v) && self.chance(0.25) => {
                        ("slip".to_string(), (v * 1000.0).round() as u32)
                    }
                    _ => {
                        let t = *options.choose(&mut self.rng).expect("0.25 is allowed");
                        (self.probability_text(t), t)
                    }
                };
                if k > 0 && total + t > 700 {
                    break;
                }
                total += t;
                parts.push((d, text, t));
            }
        }
        let forward = 1000 - total;
        let least = std::iter::once(forward)
            .chain(parts.iter().map(|p| p.2))
            .filter(|&t| t > 0)
            .map(|t| f64::from(t) / 1000.0)
            .fold(1.0, f64::min);
        let mut texts: Vec<String> = parts
            .into_iter()
            .map(|(d, text, _)| format!("{d} {text}"))
            .collect();
        if self.chance(0.35) {
            let at = self.rng.gen_range(0..=texts.len());
            let p = if forward == 0 {
                "0".to_string()
            } else {
                self.probability_text(forward)
            };
            texts.insert(at, format!("forward {p}"));
        }
        (format!(" slip {}", texts.join(", ")), least)
    }

    fn write(&mut self, seed: u64) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# A random domain (generated by `porl-random {seed}`).\n\
             # {} states in the product of the domains.",
            porl::group(u128::from(self.product))
        );
        let _ = writeln!(s, "domain random_{seed}\n");
        for c in &self.consts {
            let _ = writeln!(s, "const {} = {}", c.name, c.text);
        }
        if !self.consts.is_empty() {
            s.push('\n');
        }
        self.write_grids(&mut s);
        self.write_vars(&mut s);
        let moved = self.write_moves(&mut s);
        self.write_rules(&mut s, moved);
        self.write_rewards_goals_start(&mut s);
        s
    }

    fn write_grids(&mut self, s: &mut String) {
        let several = self.grids.len() > 1;
        for g in &self.grids {
            let w = g.w_const.clone().unwrap_or_else(|| g.w.to_string());
            let _ = write!(s, "grid {} {w} x {}", g.name, g.h);
            if let Some(m) = &g.walls {
                s.push_str(" {\n");
                s.push_str(&map_text(g, m));
                s.push('}');
            }
            s.push('\n');
            for m in &g.marks {
                let grid = if m.qualified || (several && m.letter.is_none()) {
                    format!("{} ", g.name)
                } else {
                    String::new()
                };
                let at = match m.letter {
                    Some(l) => l.to_string(),
                    None => coords(m.cell % g.w, m.cell / g.w),
                };
                let _ = writeln!(s, "cell {} = {grid}{at}", m.name);
            }
            for set in &g.sets {
                let grid = if set.qualified {
                    format!("{} ", g.name)
                } else {
                    String::new()
                };
                let _ = writeln!(s, "cell {} = {grid}{}", set.name, set.letter);
            }
            s.push('\n');
        }
    }

    fn write_vars(&mut self, s: &mut String) {
        for v in &self.vars {
            let domain = match &v.kind {
                Kind::Range { lo, hi, .. } => format!("{lo}..{hi}"),
                Kind::Named(values) => values.join(" | "),
                Kind::Cell { grid, extras } => {
                    let mut parts = vec![self.grids[*grid].name.clone()];
                    parts.extend(extras.iter().cloned());
                    parts.join(" | ")
                }
            };
            let _ = writeln!(s, "var {} : {domain}", v.name);
        }
        for e in &self.encs {
            let fields: Vec<String> = e
                .fields
                .iter()
                .map(|(v, expr)| format!("{} = {expr}", self.vars[*v].name))
                .collect();
            let _ = writeln!(
                s,
                "object {} on {} : {}",
                e.name,
                self.grids[e.grid].name,
                fields.join(", ")
            );
        }
        s.push('\n');
    }

    /// The move statements; returns how many actions they declare.
    fn write_moves(&mut self, s: &mut String) -> usize {
        // Every object: cell variables by name, encoded objects by theirs.
        let mut objects: Vec<(String, T)> = self
            .terms()
            .into_iter()
            .filter(|&t| self.term_grid(t).is_some())
            .map(|t| (self.term_name(t).to_string(), t))
            .collect();
        objects.retain(|_| self.rng.gen_bool(0.85));
        objects.shuffle(&mut self.rng);
        let mut used: BTreeSet<&str> = BTreeSet::new();
        let mut actions = 0;
        let mut rest = objects.as_slice();
        while !rest.is_empty() {
            let take = self.rng.gen_range(1..=rest.len().min(3));
            let (group, tail) = rest.split_at(take);
            rest = tail;
            let (names, moved): (Vec<String>, Vec<T>) = group.iter().cloned().unzip();
            let mut dirs: Vec<usize> = (0..4).filter(|_| self.rng.gen_bool(0.7)).collect();
            if dirs.is_empty() {
                dirs.push(self.rng.gen_range(0..4));
            }
            dirs.shuffle(&mut self.rng);
            let mut words = Vec::new();
            for d in dirs {
                let mut choice: Vec<&str> = DIRECTIONS[d].to_vec();
                choice.shuffle(&mut self.rng);
                // One object's actions are named by the words: keep them unique.
                let word = choice
                    .into_iter()
                    .find(|w| group.len() > 1 || !used.contains(w));
                if let Some(w) = word {
                    if group.len() == 1 {
                        used.insert(w);
                    }
                    words.push(w);
                }
            }
            if words.is_empty() {
                continue;
            }
            actions += words.len() * group.len();
            let (slip, least) = self.slip_text();
            let _ = writeln!(s, "move {} : {}{slip}", names.join(", "), words.join(" "));
            // `into` rules, on a grid without doors (`porl::into_door`).
            let grid = self.term_grid(moved[0]).expect("an object");
            let one_grid = moved.iter().all(|&t| self.term_grid(t) == Some(grid));
            if one_grid && !self.grids[grid].has_door() && self.chance(0.35) {
                // A rule's outcomes happen after one of the move's ways.
                let floor = self.min_p / least;
                for _ in 0..self.rng.gen_range(1..=2) {
                    let rule = self.entry_rule(grid, &moved, floor);
                    s.push_str(&rule);
                }
            }
        }
        if actions > 0 {
            s.push('\n');
        }
        actions
    }

    /// One `into` rule of a move of `moved` on grid `g`: `blocked`, or
    /// outcomes each at least `floor` likely, maybe guarded.
    fn entry_rule(&mut self, g: usize, moved: &[T], floor: f64) -> String {
        let cells = self.entry_cells(g);
        let mut guard = if self.chance(0.4) {
            let want = self.chance(0.5);
            Some(self.cond_with(want, 1))
        } else {
            None
        };
        let body = if self.chance(0.3) {
            "blocked".to_string()
        } else {
            let mut ctx = Ctx::new(true, 16, moved.to_vec());
            let text = self.outcomes(&mut ctx, floor);
            guard = self.with_reqs(guard, ctx.reqs);
            text
        };
        let when = match guard {
            Some(c) => format!(" when {}", self.cond_text(&c)),
            None => String::new(),
        };
        format!("  into {cells}{when} -> {body}\n")
    }

    /// The cells of an `into` rule: a landmark, a cell set, or a list of
    /// cells, landmarks and sets of grid `g`.
    fn entry_cells(&mut self, g: usize) -> String {
        let grid = &self.grids[g];
        let mut named: Vec<String> = grid
            .marks
            .iter()
            .map(|m| m.name.clone())
            .chain(grid.sets.iter().map(|s| s.name.clone()))
            .collect();
        // Cells no name covers, by coordinates.
        let plain: Vec<u32> = (0..grid.cells())
            .filter(|&c| {
                !grid.marks.iter().any(|m| m.cell == c)
                    && !grid.sets.iter().any(|s| s.cells.contains(&c))
            })
            .collect();
        let w = grid.w;
        if !named.is_empty() && self.chance(0.5) {
            return named.choose(&mut self.rng).expect("nonempty").clone();
        }
        let mut items: Vec<String> = plain.into_iter().map(|c| coords(c % w, c / w)).collect();
        items.append(&mut named);
        items.shuffle(&mut self.rng);
        items.truncate(self.rng.gen_range(1..=3));
        format!("{{{}}}", items.join(", "))
    }

    /// The rule actions: at least one when no move declared any.
    fn write_rules(&mut self, s: &mut String, moved: usize) {
        let count = self.rng.gen_range(usize::from(moved == 0)..=4);
        for _ in 0..count {
            let name = self.fresh(RULES);
            let clauses = match self.rng.gen_range(0..10) {
                0..=4 => 1,
                5..=7 => 2,
                _ => 3,
            };
            let (guards, force_else) = self.guards(clauses);
            // `else` in place of the last guard: it holds where no other
            // does, a superset of the last clause's values, disjoint from
            // the others still. Alone, it holds everywhere.
            let last_else = force_else
                || (clauses > 1 && self.chance(0.35))
                || (clauses == 1 && self.chance(0.03));
            let _ = write!(s, "action {name}");
            let multiline = clauses > 1;
            for (k, guard) in guards.into_iter().enumerate() {
                let is_else = last_else && k + 1 == clauses;
                let mut ctx = Ctx::new(!is_else, 256, Vec::new());
                let min_p = self.min_p;
                let outcomes = self.outcomes(&mut ctx, min_p);
                s.push_str(if multiline { "\n  " } else { " " });
                if is_else {
                    s.push_str("else ");
                } else if let Some(g) = self.with_reqs(guard, ctx.reqs) {
                    let text = self.cond_text(&g);
                    let _ = write!(s, "when {text} ");
                }
                let _ = write!(s, "-> {outcomes}");
            }
            s.push_str("\n\n");
        }
    }

    /// One clause's outcomes, `P : EFFECTS [reward R | reward := R] | …`,
    /// each but those that never happen at least `floor` likely.
    fn outcomes(&mut self, ctx: &mut Ctx, floor: f64) -> String {
        let allowed = |p: f64| p <= 0.0 || p >= floor - 1e-9;
        let mut n = match self.rng.gen_range(0..20) {
            0..=8 => 1,
            9..=15 => 2,
            _ => 3,
        };
        // Even outcomes are the fallback: they must clear the floor.
        while n > 1 && !allowed(f64::from(1000 / n as u32) / 1000.0) {
            n -= 1;
        }
        let const_p = self
            .consts
            .iter()
            .find(|c| c.name == "p" || c.name == "q")
            .filter(|c| c.p.is_some_and(|p| allowed(p) && allowed(1.0 - p)))
            .map(|c| c.name.clone());
        let probs: Vec<String> = if n == 1 {
            if self.chance(0.8) {
                vec![String::new()]
            } else {
                vec!["1".into()]
            }
        } else {
            let style = self.rng.gen_range(0..10);
            if let Some(p) = const_p.filter(|_| n == 2 && style < 2) {
                let rest = format!("1 - {p}");
                vec![p, rest]
            } else {
                let mut parts: Vec<u32> = match style {
                    // Almost everything on one outcome.
                    2..=3 => {
                        let small = *[1, 10].choose(&mut self.rng).expect("nonempty");
                        let mut v = vec![small; n];
                        v[0] = 1000 - small * (n as u32 - 1);
                        v
                    }
                    // One outcome that never happens.
                    4 => {
                        let mut v = vec![0; n];
                        let k = self.rng.gen_range(1..1000);
                        v[1] = k;
                        v[0] = 1000 - k;
                        if n == 3 {
                            v.swap(1, 2);
                        }
                        v
                    }
                    5..=6 => vec![1000 / n as u32; n],
                    _ => {
                        let mut cuts: Vec<u32> =
                            (0..n - 1).map(|_| self.rng.gen_range(1..1000)).collect();
                        cuts.sort_unstable();
                        cuts.dedup();
                        let mut v = Vec::new();
                        let mut last = 0;
                        for c in cuts {
                            v.push(c - last);
                            last = c;
                        }
                        v.push(1000 - last);
                        v
                    }
                };
                // Rarer than the floor allows: even outcomes instead.
                let rare = |t: &u32| *t > 0 && f64::from(*t) < floor * 1000.0 - 1e-6;
                if parts.iter().any(rare) {
                    parts = vec![1000 / n as u32; n];
                }
                // 1000 / 3 leaves a remainder: the first outcome takes it.
                let total: u32 = parts.iter().sum();
                parts[0] += 1000 - total;
                parts.shuffle(&mut self.rng);
                parts.iter().map(|&t| self.probability_text(t)).collect()
            }
        };
        let mut out = Vec::new();
        for p in probs {
            let effects = self.effects(ctx);
            let reward = if self.chance(0.3) {
                // `reward := R` is the step's whole reward.
                let op = if self.chance(0.3) { ":= " } else { "" };
                format!(" reward {op}{}", self.reward_text())
            } else {
                String::new()
            };
            let prefix = if p.is_empty() {
                String::new()
            } else {
                format!("{p} : ")
            };
            out.push(format!("{prefix}{effects}{reward}"));
        }
        out.join(" | ")
    }

    /// One outcome's effects: `stay`, `terminate`, or one or two
    /// assignments (maybe then `terminate`).
    fn effects(&mut self, ctx: &mut Ctx) -> String {
        let any = self.vars.iter().any(|v| v.enc.is_none()) || !self.encs.is_empty();
        let roll = self.rng.gen_range(0..100);
        if roll < 10 || !any {
            return "stay".into();
        }
        if roll < 16 {
            return "terminate".into();
        }
        let mut parts = Vec::new();
        let mut done: Vec<T> = Vec::new();
        let count = if self.chance(0.3) { 2 } else { 1 };
        for _ in 0..count {
            if let Some(text) = self.assignment(ctx, &mut done) {
                parts.push(text);
            }
        }
        if parts.is_empty() {
            return "stay".into();
        }
        if self.chance(0.07) {
            parts.push("terminate".into());
        }
        parts.join(", ")
    }

    /// One assignment to an operand not in `done` (which it joins): a
    /// constant, a teleport of an encoded object, a copy of another
    /// operand, or an expression over range variables; an `into` rule's
    /// often moves its object.
    fn assignment(&mut self, ctx: &mut Ctx, done: &mut Vec<T>) -> Option<String> {
        let kind = self.rng.gen_range(0..100);
        let first = match kind {
            _ if !ctx.moved.is_empty() && kind < 30 => self.assign_moved(ctx, done),
            0..=17 => self.assign_teleport(done),
            18..=37 => self.assign_copy(ctx, done),
            38..=52 => self.assign_compute(ctx, done),
            _ => None,
        };
        first
            .or_else(|| self.assign_const(done))
            .or_else(|| self.assign_teleport(done))
    }

    /// `VAR := VALUE` for a variable outside any encoding.
    fn assign_const(&mut self, done: &mut Vec<T>) -> Option<String> {
        let plain: Vec<usize> = (0..self.vars.len())
            .filter(|&v| self.vars[v].enc.is_none() && !done.contains(&T::Var(v)))
            .collect();
        let &v = plain.choose(&mut self.rng)?;
        let x = self.rng.gen_range(0..self.var_size(v));
        let value = self.value(v, x);
        done.push(T::Var(v));
        Some(format!("{} := {value}", self.vars[v].name))
    }

    /// An encoded object to one of its cells: by its variables (the whole
    /// code), or by its name.
    fn assign_teleport(&mut self, done: &mut Vec<T>) -> Option<String> {
        let free: Vec<usize> = (0..self.encs.len())
            .filter(|&e| !done.contains(&T::Obj(e)))
            .collect();
        let &e = free.choose(&mut self.rng)?;
        done.push(T::Obj(e));
        let cell = self.rng.gen_range(0..self.encs[e].codes.len());
        if self.chance(0.4) {
            let text = self.cell_text(self.encs[e].grid, cell as u32);
            return Some(format!("{} := {text}", self.encs[e].name));
        }
        let mut parts = Vec::new();
        for k in 0..self.encs[e].fields.len() {
            let (v, x) = (self.encs[e].fields[k].0, self.encs[e].codes[cell][k]);
            let value = self.value(v, x);
            parts.push(format!("{} := {value}", self.vars[v].name));
        }
        Some(parts.join(", "))
    }

    /// One of the objects an `into` rule's move moves, to a cell (or, for a
    /// cell variable, now and then an extra value).
    fn assign_moved(&mut self, ctx: &Ctx, done: &mut Vec<T>) -> Option<String> {
        let free: Vec<T> = ctx
            .moved
            .iter()
            .copied()
            .filter(|t| !done.contains(t))
            .collect();
        let &t = free.choose(&mut self.rng)?;
        done.push(t);
        let g = self.term_grid(t).expect("a moved object is on a grid");
        let cells = self.grids[g].cells();
        let x = match t {
            T::Var(v) if self.chance(0.2) => self.rng.gen_range(0..self.var_size(v)),
            _ => self.rng.gen_range(0..cells),
        };
        let value = match t {
            T::Var(v) => self.value(v, x),
            T::Obj(_) => self.cell_text(g, x),
        };
        Some(format!("{} := {value}", self.term_name(t)))
    }

    /// `TARGET := SOURCE`, copied by value name; where the source can hold
    /// a value the target has no name for, the clause's guard must rule it
    /// out (`porl::value_out_of_domain` otherwise), so the condition joins
    /// the context's requirements. Now and then the swap back as well.
    fn assign_copy(&mut self, ctx: &mut Ctx, done: &mut Vec<T>) -> Option<String> {
        let mut pairs: Vec<(T, T)> = self
            .eq_pairs
            .iter()
            .copied()
            .filter(|&(t, _)| self.assignable(t) && !done.contains(&t))
            .collect();
        pairs.shuffle(&mut self.rng);
        let (t, src) = pairs
            .into_iter()
            .take(4)
            .find(|&(t, src)| self.copy_fits(ctx, t, src))?;
        let mut text = self.copy(ctx, done, t, src);
        if self.assignable(src)
            && !done.contains(&src)
            && self.chance(0.3)
            && self.copy_fits(ctx, src, t)
        {
            text = format!("{text}, {}", self.copy(ctx, done, src, t));
        }
        Some(text)
    }

    /// The values of `src` whose label `t` has too, in order.
    fn matching(&self, t: T, src: T) -> Vec<u32> {
        let theirs: BTreeSet<String> = self.labels(t).into_iter().collect();
        self.labels(src)
            .iter()
            .enumerate()
            .filter(|(_, l)| theirs.contains(*l))
            .map(|(k, _)| k as u32)
            .collect()
    }

    /// Whether `t := src` may be written in the context.
    fn copy_fits(&self, ctx: &Ctx, t: T, src: T) -> bool {
        let total = self.matching(t, src).len() as u32 == self.term_size(src);
        (total || ctx.guarded) && self.reads_fit(ctx, &[src])
    }

    /// `t := src`, which [`Gen::copy_fits`] accepted.
    fn copy(&mut self, ctx: &mut Ctx, done: &mut Vec<T>, t: T, src: T) -> String {
        let m = self.matching(t, src);
        if (m.len() as u32) < self.term_size(src) {
            let req = self.values_cond(src, &m);
            ctx.reqs.push(req);
        }
        self.read(ctx, &[src]);
        done.push(t);
        format!("{} := {}", self.term_name(t), self.term_name(src))
    }

    /// A condition that holds exactly where operand `t` takes one of the
    /// values `m` (sorted, neither empty nor all).
    fn values_cond(&mut self, t: T, m: &[u32]) -> C {
        match t {
            T::Var(v) => self.set_cond(v, m),
            T::Obj(e) => {
                let n = self.term_size(t);
                if m.len() == 1 {
                    C::At(e, m[0], true)
                } else if m.len() as u32 == n - 1 && self.chance(0.5) {
                    let missing = (0..n).find(|c| !m.contains(c)).expect("one is missing");
                    C::At(e, missing, false)
                } else {
                    C::AtIn(e, m.to_vec())
                }
            }
        }
    }

    /// `X := EXPR` over range variables, which the checker clamps to `X`'s
    /// range: `x := x - 1`, `x := (y + 1) % 3`, `x := 4 - y`.
    fn assign_compute(&mut self, ctx: &mut Ctx, done: &mut Vec<T>) -> Option<String> {
        let targets: Vec<usize> = (0..self.vars.len())
            .filter(|&v| {
                self.vars[v].enc.is_none() && self.is_range(v) && !done.contains(&T::Var(v))
            })
            .collect();
        let &x = targets.choose(&mut self.rng)?;
        let ranges: Vec<usize> = (0..self.vars.len()).filter(|&v| self.is_range(v)).collect();
        let &y = ranges.choose(&mut self.rng).expect("x is a range");
        let (xn, yn) = (self.vars[x].name.clone(), self.vars[y].name.clone());
        let ints: Vec<String> = self
            .consts
            .iter()
            .filter(|c| c.int.is_some())
            .map(|c| c.name.clone())
            .collect();
        let k = match ints.choose(&mut self.rng) {
            Some(c) if self.chance(0.15) => c.clone(),
            _ => self.rng.gen_range(1..=2).to_string(),
        };
        let m = self.rng.gen_range(2..=4);
        let (expr, reads) = match self.rng.gen_range(0..10) {
            0..=1 => (format!("{xn} + {k}"), vec![x]),
            2..=3 => (format!("{xn} - {k}"), vec![x]),
            4 => (format!("{yn} + {k}"), vec![y]),
            5 => {
                let Kind::Range { lo, n, .. } = self.vars[x].kind else {
                    unreachable!("a range")
                };
                (format!("{} - {yn}", 2 * lo + i64::from(n) - 1), vec![y])
            }
            6 => (format!("({yn} + 1) % {m}"), vec![y]),
            7 => (format!("({xn} + {yn}) % {m}"), vec![x, y]),
            8 => (format!("{yn} / 2"), vec![y]),
            // A value is no `if`: it needs its parentheses.
            _ => (
                format!("(if {yn} < {k} then {xn} + 1 else {xn} - 1)"),
                vec![x, y],
            ),
        };
        let reads: Vec<T> = reads.into_iter().map(T::Var).collect();
        if !self.read(ctx, &reads) {
            return None;
        }
        done.push(T::Var(x));
        Some(format!("{xn} := {expr}"))
    }

    /// Whether the outcomes may read `ts` too: the cases of the clause stay
    /// within the context's limit.
    fn reads_fit(&self, ctx: &Ctx, ts: &[T]) -> bool {
        let mut product = ctx.product;
        let mut new: Vec<T> = Vec::new();
        for &t in ts {
            if !ctx.reads.contains(&t) && !new.contains(&t) {
                product = product.saturating_mul(u64::from(self.term_size(t)));
                new.push(t);
            }
        }
        product <= ctx.limit
    }

    /// Records that the outcomes read `ts`, if [`Gen::reads_fit`].
    fn read(&self, ctx: &mut Ctx, ts: &[T]) -> bool {
        if !self.reads_fit(ctx, ts) {
            return false;
        }
        for &t in ts {
            if !ctx.reads.contains(&t) {
                ctx.product *= u64::from(self.term_size(t));
                ctx.reads.push(t);
            }
        }
        true
    }

    fn write_rewards_goals_start(&mut self, s: &mut String) {
        match self.rng.gen_range(0..10) {
            0..=1 => {}
            2..=7 => s.push_str("reward -1 per step\n"),
            8 => s.push_str("reward -0.5 per step\n"),
            _ => {
                let r = self.reward_text();
                let _ = writeln!(s, "reward {r} per step");
            }
        }
        let goals = match self.rng.gen_range(0..10) {
            0..=2 => 0,
            3..=6 => 1,
            7..=8 => 2,
            _ => 3,
        };
        for _ in 0..goals {
            let c = if self.chance(0.7) {
                // A conjunction: one part fails in the anchor state.
                let mut parts = vec![self.atom_with(false)];
                if self.chance(0.5) {
                    parts.push(self.atom());
                }
                parts.shuffle(&mut self.rng);
                if parts.len() == 1 {
                    parts.pop().expect("one part")
                } else {
                    C::And(parts)
                }
            } else {
                self.cond_with(false, 2)
            };
            let text = self.cond_text(&c);
            let _ = write!(s, "goal when {text}");
            if self.chance(0.7) {
                let r = self.reward_text();
                let _ = write!(s, " reward {r}");
            }
            s.push('\n');
        }
        let doors = self.grids.iter().any(Grid::has_door);
        if self.chance(if doors { 0.6 } else { 0.1 }) {
            let r = self.reward_text();
            let _ = writeln!(s, "goal exit reward {r}");
        }
        s.push('\n');
        match self.rng.gen_range(0..20) {
            0..=2 => {}
            3..=5 => s.push_str("start uniform\n"),
            6..=9 => {
                let c = self.cond_with(true, 2);
                let text = self.cond_text(&c);
                let _ = writeln!(s, "start uniform when {text}");
            }
            10..=13 => {
                let c = self.cond_with(true, 2);
                let text = self.cond_text(&c);
                let _ = writeln!(s, "start {text}");
            }
            _ => {
                // A fixed state: every variable pinned to the anchor.
                let mut parts = Vec::new();
                for e in 0..self.encs.len() {
                    if self.chance(0.5) {
                        let cell = self.cell_of(e, &self.s0.clone()).expect("s0 is valid");
                        parts.push(C::At(e, cell, true));
                    } else {
                        for k in 0..self.encs[e].fields.len() {
                            let v = self.encs[e].fields[k].0;
                            parts.push(C::Cmp(v, Cmp::EQ, self.s0[v]));
                        }
                    }
                }
                for v in 0..self.vars.len() {
                    if self.vars[v].enc.is_none() {
                        parts.push(C::Cmp(v, Cmp::EQ, self.s0[v]));
                    }
                }
                let c = if parts.len() == 1 {
                    parts.pop().expect("one part")
                } else {
                    C::And(parts)
                };
                let text = self.cond_text(&c);
                let _ = writeln!(s, "start {text}");
            }
        }
        if self.chance(0.15) {
            let n = [10, 50, 100, 200, 1000]
                .choose(&mut self.rng)
                .expect("nonempty");
            let _ = writeln!(s, "limit {n} steps");
        }
    }
}

/// The map of grid `g` in the language's wall notation.
fn map_text(g: &Grid, m: &Walls) -> String {
    let (w, h) = (g.w as usize, g.h as usize);
    let mut out = String::new();
    let border = |out: &mut String, walls: &dyn Fn(usize) -> bool| {
        out.push_str("  +");
        for x in 0..w {
            out.push(if walls(x) { '-' } else { ' ' });
            out.push('+');
        }
        out.push('\n');
    };
    border(&mut out, &|x| m.north[(h - 1) * w + x]);
    for y in (0..h).rev() {
        out.push_str("  ");
        out.push(if m.west[y] { '|' } else { ' ' });
        for x in 0..w {
            let cell = (y * w + x) as u32;
            let mark = g
                .marks
                .iter()
                .find(|k| k.cell == cell)
                .and_then(|k| k.letter)
                .or_else(|| {
                    g.sets
                        .iter()
                        .find(|k| k.cells.contains(&cell))
                        .map(|k| k.letter)
                })
                .unwrap_or('.');
            out.push(mark);
            out.push(if m.east[y * w + x] { '|' } else { ' ' });
        }
        out.push('\n');
        if y > 0 {
            border(&mut out, &|x| m.north[(y - 1) * w + x]);
        } else {
            border(&mut out, &|x| m.south[x]);
        }
    }
    out
}
