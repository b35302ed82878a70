//! The grammar-aware generator of the `pipeline` fuzz target
//! (docs/fuzzing.md): small `.dom` files drawn from the fuzzer's bytes
//! through [`arbitrary::Unstructured`], mostly valid, sometimes with one of
//! the mistakes the checker must catch, and the `--set` overrides to load
//! them with. Only with the feature `arbitrary`.
//!
//! Every size it draws is small (a grid of at most 4 × 4, at most three
//! plain variables of at most four values, a few actions), so that one
//! input runs in milliseconds even under the address sanitizer. The same
//! bytes give the same text.

use std::fmt::Write as _;

use arbitrary::{Result, Unstructured};

use crate::text::{compare, coords, member, Cmp, DIRECTIONS};

/// `--set` overrides drawn from `u`: none mostly; else `slip` or `big`
/// (or a const that does not exist) set to a value that may be out of
/// range or not finite.
pub fn overrides(u: &mut Unstructured) -> Result<Vec<(String, f64)>> {
    let mut out = Vec::new();
    if u.ratio(3, 4)? {
        return Ok(out);
    }
    let name = *u.choose(&["slip", "big", "nothing"])?;
    let value = *u.choose(&[
        0.0,
        0.5,
        1.0,
        1.5,
        -0.5,
        3.0,
        1e308,
        f64::NAN,
        f64::INFINITY,
    ])?;
    out.push((name.to_string(), value));
    Ok(out)
}

/// The values of a variable the generator declared.
#[derive(Clone, Debug)]
enum Kind {
    Range {
        lo: i64,
        hi: i64,
    },
    Named(Vec<String>),
    /// A cell of grid `grid`, or one of the extra named values.
    Cell {
        grid: usize,
        extras: Vec<String>,
    },
}

#[derive(Clone, Debug)]
struct Var {
    name: String,
    kind: Kind,
}

impl Var {
    fn count(&self, grids: &[Grid]) -> u64 {
        match &self.kind {
            Kind::Range { lo, hi } => (hi - lo + 1).max(0) as u64,
            Kind::Named(names) => names.len() as u64,
            Kind::Cell { grid, extras } => grids[*grid].cells() + extras.len() as u64,
        }
    }
}

#[derive(Clone, Debug)]
struct Grid {
    name: String,
    w: u32,
    h: u32,
    /// Named cells: `(name, x, y)`.
    landmarks: Vec<(String, u32, u32)>,
    has_doors: bool,
}

impl Grid {
    fn cells(&self) -> u64 {
        u64::from(self.w * self.h)
    }
}

/// An object on a grid: a cell variable, or encoded into range variables.
#[derive(Clone, Debug)]
struct Object {
    name: String,
    grid: usize,
}

/// The generator's state: what it has declared so far.
struct Gen<'a, 'b> {
    u: &'b mut Unstructured<'a>,
    out: String,
    grids: Vec<Grid>,
    vars: Vec<Var>,
    objects: Vec<Object>,
    has_slip_const: bool,
    has_big: bool,
}

/// The most states the generated domain may have (the product of its
/// variables' domains): small enough for every stage to take milliseconds.
const MAX_STATES: u64 = 400;

/// A small `.dom` text drawn from `u`: mostly valid, sometimes with one of
/// the mistakes the checker must catch (overlapping guards, a bad sum, an
/// encoding that aliases, …).
pub fn domain(u: &mut Unstructured) -> Result<String> {
    let mut g = Gen {
        u,
        out: String::new(),
        grids: Vec::new(),
        vars: Vec::new(),
        objects: Vec::new(),
        has_slip_const: false,
        has_big: false,
    };
    g.file()?;
    Ok(g.out)
}

impl Gen<'_, '_> {
    fn line(&mut self, s: &str) {
        self.out.push_str(s);
        self.out.push('\n');
    }

    /// True with probability `num / den`; true once the input is used up.
    fn chance(&mut self, num: u32, den: u32) -> Result<bool> {
        self.u.ratio(num, den)
    }

    /// True with probability `1 / n`; false once the input is used up, so
    /// that the mistakes it guards stay rare in short inputs too.
    fn rare(&mut self, n: u32) -> Result<bool> {
        Ok(!self.u.ratio(n - 1, n)?)
    }

    fn states(&self) -> u64 {
        self.vars
            .iter()
            .map(|v| v.count(&self.grids))
            .fold(1u64, |a, b| a.saturating_mul(b))
    }

    fn file(&mut self) -> Result<()> {
        self.line("domain fz");
        if self.chance(1, 2)? {
            let k = self.u.int_in_range(0..=9)?;
            self.line(&format!("const slip = 0.{k}"));
            self.has_slip_const = true;
        }
        if self.chance(1, 3)? {
            let k = self.u.int_in_range(1..=5)?;
            if self.chance(1, 3)? {
                self.line(&format!(
                    "const big = if {k} < 3 then {k} * 2 else -(-{k}) % 4 + 1"
                ));
            } else {
                self.line(&format!("const big = {k}"));
            }
            self.has_big = true;
        }
        let ngrids = if self.chance(2, 3)? {
            if self.chance(1, 6)? {
                2
            } else {
                1
            }
        } else {
            0
        };
        for i in 0..ngrids {
            self.grid(i, ngrids > 1)?;
        }
        let mut movers = Vec::new();
        for gi in 0..self.grids.len() {
            let nobj = self.u.int_in_range(1..=2)?;
            for _ in 0..nobj {
                if self.states() * (self.grids[gi].cells() + 1) > MAX_STATES {
                    break;
                }
                let name = self.object(gi)?;
                if self.chance(4, 5)? {
                    movers.push(name);
                }
            }
        }
        let nplain = self.u.int_in_range(0..=3)?;
        for i in 0..nplain {
            if self.states() * 4 > MAX_STATES {
                break;
            }
            self.plain_var(i)?;
        }
        if self.vars.is_empty() && self.chance(15, 16)? {
            self.plain_var(9)?;
        }
        self.moves(&movers)?;
        let nactions = self.u.int_in_range(0..=3)?;
        for i in 0..nactions {
            self.action(i)?;
        }
        if movers.is_empty() && nactions == 0 && self.chance(15, 16)? {
            self.action(9)?;
        }
        if self.chance(4, 5)? {
            let r = if self.chance(1, 12)? {
                "1".to_string()
            } else {
                format!("-{}", self.u.int_in_range(0..=3)?)
            };
            self.line(&format!("reward {r} per step"));
        }
        let ngoals = self.u.int_in_range(0..=2)?;
        for _ in 0..ngoals {
            let c = if self.rare(4)? {
                self.cond(2)?
            } else {
                self.narrow()?
            };
            let mut s = format!("goal when {c}");
            if self.chance(2, 3)? {
                let r = self.reward()?;
                write!(s, " reward {r}").unwrap();
            }
            self.line(&s);
        }
        if self.grids.iter().any(|g| g.has_doors) && self.chance(1, 2)? {
            let r = self.reward()?;
            self.line(&format!("goal exit reward {r}"));
        }
        self.start()?;
        Ok(())
    }

    fn reward(&mut self) -> Result<String> {
        Ok(match self.u.int_in_range(0..=4)? {
            0 => "0".to_string(),
            1 => format!("{}", self.u.int_in_range(1..=20)?),
            2 => format!("-{}", self.u.int_in_range(1..=5)?),
            3 => format!("0.{}", self.u.int_in_range(1..=9)?),
            _ if self.has_big => "big * 2".to_string(),
            _ => "10".to_string(),
        })
    }

    /// `grid gI W x H`, with a map most of the time, and its landmarks.
    /// With `several` grids, a landmark names its grid (else it is
    /// `porl::which_grid`), except now and then.
    fn grid(&mut self, i: usize, several: bool) -> Result<()> {
        let w = self.u.int_in_range(1..=4)?;
        let h = self.u.int_in_range(1..=4)?;
        let name = format!("g{i}");
        let mut grid = Grid {
            name: name.clone(),
            w,
            h,
            landmarks: Vec::new(),
            has_doors: false,
        };
        if self.chance(1, 6)? {
            self.line(&format!("grid {name} {w} x {h}"));
            self.grids.push(grid);
            return Ok(());
        }
        self.line(&format!("grid {name} {w} x {h} {{"));
        let (cols, rows) = (2 * w as usize + 1, 2 * h as usize + 1);
        let mut marks: Vec<(char, u32, u32)> = Vec::new();
        for r in 0..rows {
            let mut line = String::from("  ");
            for c in 0..cols {
                let outer_row = r == 0 || r == rows - 1;
                let outer_col = c == 0 || c == cols - 1;
                let ch = match (r % 2, c % 2) {
                    (0, 0) => '+',
                    (0, _) => {
                        if outer_row {
                            if self.chance(1, 8)? {
                                grid.has_doors = true;
                                ' '
                            } else {
                                '-'
                            }
                        } else if self.chance(1, 4)? {
                            '-'
                        } else {
                            ' '
                        }
                    }
                    (_, 0) => {
                        if outer_col {
                            if self.chance(1, 8)? {
                                grid.has_doors = true;
                                ' '
                            } else {
                                '|'
                            }
                        } else if self.chance(1, 4)? {
                            '|'
                        } else {
                            ' '
                        }
                    }
                    _ => {
                        if marks.len() < 3 && self.chance(1, 6)? {
                            let letter = (b'A' + marks.len() as u8) as char;
                            let x = (c / 2) as u32;
                            let y = h - 1 - (r / 2) as u32;
                            marks.push((letter, x, y));
                            letter
                        } else {
                            '.'
                        }
                    }
                };
                line.push(ch);
            }
            if self.chance(1, 10)? {
                // Missing trailing characters count as spaces.
                let t = line.trim_end().len();
                line.truncate(t);
            }
            self.line(&line);
        }
        self.line("}");
        for (letter, x, y) in marks {
            let lm = format!("l{i}{}", letter.to_ascii_lowercase());
            let bare = if several {
                self.rare(30)?
            } else {
                self.chance(1, 2)?
            };
            if bare {
                self.line(&format!("cell {lm} = {letter}"));
            } else {
                self.line(&format!("cell {lm} = {name} {letter}"));
            }
            grid.landmarks.push((lm, x, y));
        }
        if self.chance(1, 3)? {
            let x = self.u.int_in_range(0..=w - 1)?;
            let y = self.u.int_in_range(0..=h - 1)?;
            if !grid.landmarks.iter().any(|l| (l.1, l.2) == (x, y)) {
                let lm = format!("l{i}p");
                let bare = if several {
                    self.rare(30)?
                } else {
                    self.chance(1, 2)?
                };
                if bare {
                    self.line(&format!("cell {lm} = {}", coords(x, y)));
                } else {
                    self.line(&format!("cell {lm} = {name} {}", coords(x, y)));
                }
                grid.landmarks.push((lm, x, y));
            }
        }
        self.grids.push(grid);
        Ok(())
    }

    /// An object on grid `gi`: a cell variable, or an encoding.
    fn object(&mut self, gi: usize) -> Result<String> {
        let k = self.objects.len();
        let name = format!("o{k}");
        let (gname, w, h) = {
            let g = &self.grids[gi];
            (g.name.clone(), g.w as i64, g.h as i64)
        };
        match self.u.int_in_range(0..=3)? {
            0 | 1 => {
                let mut extras = Vec::new();
                if self.chance(1, 3)? {
                    extras.push(format!("away{k}"));
                }
                let mut decl = format!("var {name} : {gname}");
                for e in &extras {
                    write!(decl, " | {e}").unwrap();
                }
                self.line(&decl);
                self.vars.push(Var {
                    name: name.clone(),
                    kind: Kind::Cell { grid: gi, extras },
                });
            }
            2 => {
                let (x, y) = (format!("x{k}"), format!("y{k}"));
                self.line(&format!("var {x} : 0..{}", w - 1));
                self.line(&format!("var {y} : 0..{}", h - 1));
                let fields = if self.chance(1, 2)? {
                    format!("{x} = col, {y} = row")
                } else {
                    format!("{y} = row, {x} = col")
                };
                self.line(&format!("object {name} on {gname} : {fields}"));
                self.vars.push(Var {
                    name: x,
                    kind: Kind::Range { lo: 0, hi: w - 1 },
                });
                self.vars.push(Var {
                    name: y,
                    kind: Kind::Range { lo: 0, hi: h - 1 },
                });
            }
            _ => {
                // One variable for the whole cell; now and then with a
                // mistake: an encoding that aliases or leaves the range.
                let c = format!("c{k}");
                let n = w * h;
                let mistake = if self.rare(8)? {
                    self.u.int_in_range(0..=1)?
                } else {
                    2
                };
                let (hi, expr) = match mistake.max(self.u.int_in_range(0..=3)?) {
                    0 => (n - 1, format!("col % 2 + {w} * row")),
                    1 => (n - 2, format!("col + {w} * row")),
                    2 => (
                        n - 1,
                        format!("if col < 1 then row else {h} + (col - 1) + {} * row", w - 1),
                    ),
                    _ => (n - 1, format!("col + {w} * row")),
                };
                let hi = hi.max(0);
                self.line(&format!("var {c} : 0..{hi}"));
                self.line(&format!("object {name} on {gname} : {c} = {expr}"));
                self.vars.push(Var {
                    name: c,
                    kind: Kind::Range { lo: 0, hi },
                });
            }
        }
        self.objects.push(Object {
            name: name.clone(),
            grid: gi,
        });
        Ok(name)
    }

    /// `var vI : LO..HI` or `var vI : a | b | c`.
    fn plain_var(&mut self, i: u32) -> Result<()> {
        let name = format!("v{i}");
        if self.chance(1, 2)? {
            let lo = self.u.int_in_range(-2..=2)?;
            let width = self.u.int_in_range(0..=3)?;
            let hi = if self.rare(100)? { lo - 1 } else { lo + width };
            self.line(&format!("var {name} : {lo}..{hi}"));
            self.vars.push(Var {
                name,
                kind: Kind::Range { lo, hi },
            });
        } else {
            let n = self.u.int_in_range(1..=3)?;
            let names: Vec<String> = (0..n).map(|j| format!("{name}n{j}")).collect();
            self.line(&format!("var {name} : {}", names.join(" | ")));
            self.vars.push(Var {
                name,
                kind: Kind::Named(names),
            });
        }
        Ok(())
    }

    fn prob(&mut self) -> Result<String> {
        Ok(if self.has_slip_const && self.chance(1, 2)? {
            "slip".to_string()
        } else {
            format!("0.{}", self.u.int_in_range(0..=9)?)
        })
    }

    /// `move` statements for the objects that move.
    fn moves(&mut self, movers: &[String]) -> Result<()> {
        let mut rest = movers.to_vec();
        while !rest.is_empty() {
            // Two single-object moves would both name their actions by the
            // direction word: split the group only rarely.
            let take = if self.rare(20)? {
                self.u.int_in_range(1..=rest.len())?
            } else {
                rest.len()
            };
            let group: Vec<String> = rest.drain(..take).collect();
            let mut dirs = Vec::new();
            for w in DIRECTIONS {
                if self.chance(3, 4)? {
                    dirs.push(*self.u.choose(&w)?);
                }
            }
            if dirs.is_empty() || self.rare(40)? {
                dirs.push("north");
            }
            let slip = match self.u.int_in_range(0..=5)? {
                0 => String::new(),
                1 => " slip none".to_string(),
                2 => format!(" slip stay {}", self.prob()?),
                3 => format!(" slip others {}", self.prob()?),
                4 => format!(" slip sideways {}", self.prob()?),
                // Where the intended move is blocked, no slip either (a
                // grid with doors refuses it: porl::into_door).
                _ => format!(" slip sideways {} unless blocked", self.prob()?),
            };
            self.line(&format!(
                "move {} : {}{slip}",
                group.join(", "),
                dirs.join(" ")
            ));
        }
        Ok(())
    }

    /// A value of variable `v` as the source writes it.
    fn value(&mut self, v: usize) -> Result<String> {
        let var = self.vars[v].clone();
        Ok(match var.kind {
            Kind::Range { lo, hi } => {
                let k = if hi >= lo && !self.rare(200)? {
                    self.u.int_in_range(lo..=hi)?
                } else {
                    hi + 1
                };
                if self.chance(1, 8)? {
                    format!("({} + 1)", k - 1)
                } else {
                    k.to_string()
                }
            }
            Kind::Named(names) => self.u.choose(&names)?.clone(),
            Kind::Cell { grid, extras } => {
                let g = self.grids[grid].clone();
                let pick = self.u.int_in_range(0..=2)?;
                if pick == 0 && !g.landmarks.is_empty() {
                    self.u.choose(&g.landmarks)?.0.clone()
                } else if pick == 1 && !extras.is_empty() {
                    self.u.choose(&extras)?.clone()
                } else {
                    let x = self.u.int_in_range(0..=g.w - 1)?;
                    let y = self.u.int_in_range(0..=g.h - 1)?;
                    coords(x, y)
                }
            }
        })
    }

    /// A condition, at most `depth` levels of `!`, `&`, `|` and brackets.
    fn cond(&mut self, depth: u32) -> Result<String> {
        if depth == 0 || self.chance(1, 2)? {
            return self.atom();
        }
        Ok(match self.u.int_in_range(0..=3)? {
            0 => format!("!{}", self.cond_bracketed(depth - 1)?),
            1 => format!("{} & {}", self.cond(depth - 1)?, self.cond(depth - 1)?),
            2 => format!("{} | {}", self.cond(depth - 1)?, self.cond(depth - 1)?),
            _ => format!("({})", self.cond(depth - 1)?),
        })
    }

    /// A condition few states satisfy: one or two equalities.
    fn narrow(&mut self) -> Result<String> {
        if self.vars.is_empty() {
            return Ok("false".to_string());
        }
        let mut parts = Vec::new();
        for _ in 0..self.u.int_in_range(1..=2)? {
            let v = self.u.int_in_range(0..=self.vars.len() - 1)?;
            let val = self.value(v)?;
            parts.push(compare(&self.vars[v].name, Cmp::EQ, &val));
        }
        Ok(parts.join(" & "))
    }

    fn cond_bracketed(&mut self, depth: u32) -> Result<String> {
        let c = self.cond(depth)?;
        Ok(format!("({c})"))
    }

    fn atom(&mut self) -> Result<String> {
        if self.vars.is_empty() || self.chance(1, 16)? {
            return Ok(if self.chance(1, 2)? { "true" } else { "false" }.to_string());
        }
        // A direction blocked at an encoded object's cell.
        if !self.objects.is_empty() && self.chance(1, 12)? {
            let o = self.u.choose(&self.objects)?.clone();
            let d = *self
                .u
                .choose(&["north", "east", "south", "west", "up", "left"])?;
            return Ok(format!("{} blocked {d}", o.name));
        }
        // An encoded object compared with a cell.
        if !self.objects.is_empty() && self.chance(1, 6)? {
            let o = self.u.choose(&self.objects)?.clone();
            let g = self.grids[o.grid].clone();
            let op = if self.chance(1, 2)? { Cmp::EQ } else { Cmp::NE };
            let cell = if !g.landmarks.is_empty() && self.chance(1, 2)? {
                self.u.choose(&g.landmarks)?.0.clone()
            } else {
                let x = self.u.int_in_range(0..=g.w - 1)?;
                let y = self.u.int_in_range(0..=g.h - 1)?;
                coords(x, y)
            };
            return Ok(compare(&o.name, op, &cell));
        }
        let v = self.u.int_in_range(0..=self.vars.len() - 1)?;
        let name = self.vars[v].name.clone();
        let is_range = matches!(self.vars[v].kind, Kind::Range { .. });
        if self.chance(1, 5)? {
            let n = self.u.int_in_range(1..=3)?;
            let mut vals = Vec::new();
            for _ in 0..n {
                let val = self.value(v)?;
                if !vals.contains(&val) || self.rare(20)? {
                    vals.push(val);
                }
            }
            return Ok(member(&name, &vals));
        }
        let ops: &[Cmp] = if is_range {
            &Cmp::ALL
        } else {
            &Cmp::EQUALITIES
        };
        let op = *self.u.choose(ops)?;
        let val = self.value(v)?;
        Ok(compare(&name, op, &val))
    }

    /// The effects of one outcome.
    fn effects(&mut self) -> Result<String> {
        if self.vars.is_empty() {
            return Ok("stay".to_string());
        }
        Ok(match self.u.int_in_range(0..=7)? {
            0 => "stay".to_string(),
            1 => "terminate".to_string(),
            _ => {
                let n = self.u.int_in_range(1..=2)?.min(self.vars.len());
                let mut picked: Vec<usize> = Vec::new();
                for _ in 0..n {
                    let v = self.u.int_in_range(0..=self.vars.len() - 1)?;
                    if !picked.contains(&v) {
                        picked.push(v);
                    }
                }
                let mut parts = Vec::new();
                for v in picked {
                    let val = self.value(v)?;
                    parts.push(format!("{} := {val}", self.vars[v].name));
                }
                if self.chance(1, 8)? {
                    parts.push("terminate".to_string());
                }
                parts.join(", ")
            }
        })
    }

    /// One clause's outcomes: probabilities in tenths that sum to 1 (now
    /// and then not).
    fn outcomes(&mut self) -> Result<String> {
        let n = self.u.int_in_range(1..=3)?;
        let mut left = 10u32;
        let mut parts = Vec::new();
        for j in 0..n {
            let p = if j + 1 == n {
                if self.rare(100)? {
                    left + 1
                } else {
                    left
                }
            } else {
                self.u.int_in_range(0..=left)?
            };
            left = left.saturating_sub(p);
            let eff = self.effects()?;
            let mut s = if n == 1 && self.chance(2, 3)? {
                eff
            } else if p >= 10 {
                format!("{} : {eff}", p as f64 / 10.0)
            } else {
                format!("0.{p} : {eff}")
            };
            if self.chance(1, 4)? {
                let r = self.reward()?;
                write!(s, " reward {r}").unwrap();
            }
            parts.push(s);
        }
        Ok(parts.join(" | "))
    }

    /// `action aI CLAUSE…`, with guards that partition the states (or,
    /// now and then, overlap).
    fn action(&mut self, i: u32) -> Result<()> {
        let mut s = format!("action a{i}");
        let guards: Vec<Option<String>> = match self.u.int_in_range(0..=3)? {
            0 => vec![None],
            1 => vec![Some(self.cond(2)?)],
            2 => {
                let c = self.cond(2)?;
                vec![Some(c.clone()), Some(format!("!({c})"))]
            }
            _ if !self.vars.is_empty() => {
                // One clause per value of one variable, over a few values.
                let v = self.u.int_in_range(0..=self.vars.len() - 1)?;
                let mut seen = Vec::new();
                for _ in 0..self.u.int_in_range(1..=3)? {
                    let val = self.value(v)?;
                    if !seen.contains(&val) || self.rare(20)? {
                        seen.push(val);
                    }
                }
                let name = self.vars[v].name.clone();
                seen.into_iter()
                    .map(|val| Some(compare(&name, Cmp::EQ, &val)))
                    .collect()
            }
            _ => vec![None],
        };
        for g in guards {
            if let Some(c) = g {
                write!(s, "\n  when {c}").unwrap();
            }
            let o = self.outcomes()?;
            write!(s, " -> {o}").unwrap();
        }
        self.line(&s);
        Ok(())
    }

    fn start(&mut self) -> Result<()> {
        match self.u.int_in_range(0..=4)? {
            0 => {}
            1 => self.line("start uniform"),
            2 => {
                let c = self.cond(2)?;
                self.line(&format!("start uniform when {c}"));
            }
            3 => {
                let c = self.cond(1)?;
                self.line(&format!("start {c}"));
            }
            _ if !self.vars.is_empty() => {
                // A fixed state: every variable pinned.
                let mut parts = Vec::new();
                for v in 0..self.vars.len() {
                    let val = self.value(v)?;
                    parts.push(compare(&self.vars[v].name, Cmp::EQ, &val));
                }
                self.line(&format!("start {}", parts.join(" & ")));
            }
            _ => self.line("start uniform"),
        }
        Ok(())
    }
}
