//! The PRISM export (`porl export --format prism`): the domain as a PRISM
//! MDP written from its rules, never from the enumerated states, so that its
//! size grows with the rules and the grid, not with the state space
//! (breakfast, a million states, is a few KB).
//!
//! The translation, which `docs/interop.md` explains to users:
//! - One module holds every variable: a move of an encoded object and an
//!   effect of a rule set several variables at once. A variable holds porl's
//!   value index, or for a range variable the integer itself.
//! - A variable `porl_done` marks the one sink state where every episode
//!   ends: a door, a `terminate` effect that enters no goal state, and
//!   every action of a terminal (goal) state lead there, with every other variable set to its least
//!   value. The sink loops on itself (unlabelled command), and the label
//!   `"done"` names it.
//! - Moves of an object whose variable is its cell: one command per action
//!   (and per set of cells with the same doors), with one branch per
//!   direction the move may take; walls are the formulas
//!   `porl_open_OBJECT_DIR`, the cells from which that direction leads into
//!   another cell. An encoded object (maze (e), (f)) gets one command per
//!   cell.
//! - Rules: one command per clause, plus the no-op where no guard holds.
//! - Rewards: PRISM's rewards belong to a (state, action), not to the next
//!   state, so a goal's reward is paid by the actions of the goal state on
//!   the way to the sink. Storm cannot maximise a total reward of mixed sign,
//!   so the reward structure `"cost"` holds porl's rewards negated: porl's
//!   optimum is `-Rmin=? [F "done"]` of it, averaged over the initial
//!   states (the uniform start).
//! - The start: `init … endinit`, the valid, non-terminal states that
//!   satisfy the start condition, each an initial state of equal weight.

use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::io::Write;

use crate::error::Error;
use crate::model::{
    ActionKind, Clause, CmpOp, Compiled, Cond, Dir, Effect, Grid, Model, Placement, Step, Value,
    VariableKind,
};

/// Words PRISM or Storm reserve, which a porl name may still be.
const RESERVED: &[&str] = &[
    "A",
    "bool",
    "ceil",
    "clock",
    "const",
    "ctmc",
    "C",
    "double",
    "dtmc",
    "E",
    "endinit",
    "endinvariant",
    "endmodule",
    "endobservables",
    "endplayer",
    "endrewards",
    "endsystem",
    "false",
    "filter",
    "floor",
    "formula",
    "func",
    "F",
    "global",
    "G",
    "init",
    "invariant",
    "I",
    "int",
    "label",
    "log",
    "ma",
    "markov",
    "max",
    "mdp",
    "min",
    "mod",
    "module",
    "nondeterministic",
    "observable",
    "observables",
    "P",
    "Pmax",
    "Pmin",
    "player",
    "pomdp",
    "popta",
    "pow",
    "prob",
    "probabilistic",
    "pta",
    "R",
    "rate",
    "rewards",
    "Rmax",
    "Rmin",
    "round",
    "S",
    "smg",
    "stochastic",
    "system",
    "true",
    "U",
    "W",
    "X",
];

/// Write the PRISM export of `cm` to `w`.
pub fn write_prism<W: Write>(cm: &Compiled, w: &mut W) -> Result<(), Error> {
    let text = prism_text(cm);
    w.write_all(text.as_bytes())
        .and_then(|()| w.flush())
        .map_err(|source| Error::Write {
            what: "the PRISM export".to_string(),
            source,
        })
}

/// The PRISM export of `cm` as text.
pub fn prism_text(cm: &Compiled) -> String {
    Writer::new(cm).write()
}

/// The PRISM names of one domain's identifiers.
struct Names {
    vars: Vec<String>,
    actions: Vec<String>,
    module: String,
}

impl Names {
    fn new(m: &Model) -> Names {
        let mut used: HashSet<String> = HashSet::new();
        let mut fresh = |base: &str| {
            let mut name = base.to_string();
            if name.starts_with("porl_") {
                name.push('_');
            }
            while RESERVED.contains(&name.as_str()) || used.contains(&name) {
                name.push('_');
            }
            used.insert(name.clone());
            name
        };
        let vars = m.vars.iter().map(|v| fresh(&v.name)).collect();
        let actions = m.actions.iter().map(|a| fresh(&a.name)).collect();
        let module = fresh(&m.name);
        Names {
            vars,
            actions,
            module,
        }
    }
}

/// A condition partly evaluated: a constant, or a PRISM expression.
enum Part {
    Const(bool),
    Expr(String),
}

impl Part {
    fn text(self) -> String {
        match self {
            Part::Const(b) => b.to_string(),
            Part::Expr(e) => e,
        }
    }
}

/// `!e`, with `e` in parentheses unless it is one already: PRISM's `!`
/// binds tighter than a comparison.
fn negate(e: &str) -> String {
    if is_wrapped(e) {
        format!("!{e}")
    } else {
        format!("!({e})")
    }
}

/// Whether `e` is one parenthesised expression, `( … )` with the first
/// parenthesis closed by the last.
fn is_wrapped(e: &str) -> bool {
    if !e.starts_with('(') || !e.ends_with(')') {
        return false;
    }
    let mut depth = 0usize;
    for (i, ch) in e.char_indices() {
        match ch {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return i == e.len() - 1;
                }
            }
            _ => {}
        }
    }
    false
}

/// What one choice of a move does on one cell.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord)]
enum Moved {
    /// Leaves through a door: the episode ends.
    Door,
    /// Blocked by a wall or the edge, or a slip that stays.
    Stay,
    /// Changes the object's variables by these amounts.
    By(Vec<i64>),
}

/// A number as PRISM reads it: the shortest text that reads back to the
/// same `f64`, never `-0`.
fn num(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        format!("{x}")
    }
}

/// The entries of the reward structure, `(action, guard, reward)` in
/// porl's sign.
type Rewards = Vec<(usize, String, f64)>;

struct Writer<'a> {
    m: &'a Model,
    names: Names,
    /// The formulas `porl_open_OBJECT_DIR` that the moves use.
    open: BTreeMap<(usize, usize), String>,
}

impl<'a> Writer<'a> {
    fn new(cm: &'a Compiled) -> Writer<'a> {
        Writer {
            m: &cm.model,
            names: Names::new(&cm.model),
            open: BTreeMap::new(),
        }
    }

    /// The PRISM value of value index `v` of `var`.
    fn lit(&self, var: usize, v: Value) -> i64 {
        match self.m.vars[var].kind {
            VariableKind::Range { lo } => lo + i64::from(v),
            _ => i64::from(v),
        }
    }

    fn low(&self, var: usize) -> i64 {
        self.lit(var, 0)
    }

    fn high(&self, var: usize) -> i64 {
        self.lit(var, self.m.vars[var].labels.len() as u32 - 1)
    }

    /// `object = cell` as a condition on the variables.
    fn at_cond(&self, object: usize, cell: u32) -> Cond {
        match &self.m.objects[object].placement {
            Placement::CellVar { var } => Cond::Cmp {
                var: *var,
                op: CmpOp::Eq,
                value: cell,
            },
            Placement::Encoded { vars, codes } => Cond::And(
                vars.iter()
                    .zip(&codes[cell as usize])
                    .map(|(&var, &value)| Cond::Cmp {
                        var,
                        op: CmpOp::Eq,
                        value,
                    })
                    .collect(),
            ),
        }
    }

    /// `name` in a set of integers, as ranges.
    fn in_set(name: &str, mut xs: Vec<i64>) -> Part {
        xs.sort_unstable();
        xs.dedup();
        if xs.is_empty() {
            return Part::Const(false);
        }
        let mut parts = Vec::new();
        let mut k = 0;
        while k < xs.len() {
            let mut j = k;
            while j + 1 < xs.len() && xs[j + 1] == xs[j] + 1 {
                j += 1;
            }
            parts.push(if j == k {
                format!("{name}={}", xs[k])
            } else {
                format!("({name}>={} & {name}<={})", xs[k], xs[j])
            });
            k = j + 1;
        }
        Part::Expr(if parts.len() == 1 {
            parts.pop().unwrap_or_default()
        } else {
            format!("({})", parts.join(" | "))
        })
    }

    /// A conjunction (`absorbing` false, `op` " & ") or disjunction
    /// (`absorbing` true, `op` " | ") of `cs`, constants folded: a part
    /// equal to `absorbing` decides it, the other constant drops out.
    fn junction(&self, cs: &[Cond], assign: &[(usize, Value)], absorbing: bool, op: &str) -> Part {
        let mut parts = Vec::new();
        for c in cs {
            match self.cond_with(c, assign) {
                Part::Const(b) if b == absorbing => return Part::Const(absorbing),
                Part::Const(_) => {}
                Part::Expr(e) => parts.push(e),
            }
        }
        match parts.len() {
            0 => Part::Const(!absorbing),
            1 => Part::Expr(parts.pop().unwrap_or_default()),
            _ => Part::Expr(format!("({})", parts.join(op))),
        }
    }

    /// `c` with the assigned variables replaced by their values.
    fn cond_with(&self, c: &Cond, assign: &[(usize, Value)]) -> Part {
        let known = |var: usize| assign.iter().rev().find(|a| a.0 == var).map(|a| a.1);
        match c {
            Cond::True => Part::Const(true),
            Cond::Cmp { var, op, value } => {
                if let Some(x) = known(*var) {
                    return Part::Const(op.holds(x, *value));
                }
                let op = op.text();
                Part::Expr(format!(
                    "{}{op}{}",
                    self.names.vars[*var],
                    self.lit(*var, *value)
                ))
            }
            Cond::In { var, values } => {
                if let Some(x) = known(*var) {
                    return Part::Const(values.contains(&x));
                }
                let lits = values.iter().map(|&v| self.lit(*var, v)).collect();
                Self::in_set(&self.names.vars[*var], lits)
            }
            Cond::At { object, cell } => self.cond_with(&self.at_cond(*object, *cell), assign),
            Cond::And(cs) => self.junction(cs, assign, false, " & "),
            Cond::Or(cs) => self.junction(cs, assign, true, " | "),
            Cond::Not(c) => match self.cond_with(c, assign) {
                Part::Const(b) => Part::Const(!b),
                Part::Expr(e) => Part::Expr(negate(&e)),
            },
        }
    }

    fn cond(&self, c: &Cond) -> String {
        self.cond_with(c, &[]).text()
    }

    /// The update that ends the episode: into the sink.
    fn sink_update(&self) -> String {
        let mut s = String::from("(porl_done'=true)");
        for (k, name) in self.names.vars.iter().enumerate() {
            let _ = write!(s, " & ({name}'={})", self.low(k));
        }
        s
    }

    /// The update of a rule's effect.
    ///
    /// A `terminate` whose assignment enters a goal state goes there, as a
    /// move into a goal does (the goal state's actions then pay the goal and
    /// end the episode); any other `terminate` goes to the sink. Where that
    /// depends on variables the effect leaves alone, each variable's update
    /// is conditional.
    fn effect_update(&self, eff: &Effect) -> String {
        let mut last: BTreeMap<usize, Value> = BTreeMap::new();
        for &(var, value) in &eff.assign {
            last.insert(var, value);
        }
        let assign = || {
            if last.is_empty() {
                return "true".to_string();
            }
            last.iter()
                .map(|(&var, &value)| {
                    format!("({}'={})", self.names.vars[var], self.lit(var, value))
                })
                .collect::<Vec<_>>()
                .join(" & ")
        };
        if !eff.terminate {
            return assign();
        }
        // Without an assignment the state is the running one: no goal holds.
        if last.is_empty() {
            return self.sink_update();
        }
        let assigned: Vec<(usize, Value)> = last.iter().map(|(&k, &v)| (k, v)).collect();
        let mut enters = Vec::new();
        for goal in &self.m.goals {
            match self.cond_with(&goal.cond, &assigned) {
                Part::Const(true) => return assign(),
                Part::Const(false) => {}
                Part::Expr(e) => enters.push(e),
            }
        }
        if enters.is_empty() {
            return self.sink_update();
        }
        let x = if enters.len() == 1 {
            enters.pop().unwrap_or_default()
        } else {
            format!("({})", enters.join(" | "))
        };
        let mut s = format!("(porl_done'={})", negate(&x));
        for (k, name) in self.names.vars.iter().enumerate() {
            let kept = match last.get(&k) {
                Some(&v) => self.lit(k, v).to_string(),
                None => name.clone(),
            };
            let _ = write!(s, " & ({name}'=({x} ? {kept} : {}))", self.low(k));
        }
        s
    }

    /// A set of cells of `grid` as a condition on the cell variable `name`,
    /// by rows: rows with the same columns share one term, and columns are
    /// read with `mod(name, width)`. `top` is the variable's largest value:
    /// above the last cell are its extra values (off the grid), which no
    /// set of cells holds, so the last row is bounded above unless it ends
    /// at `top`.
    fn cells_expr(name: &str, grid: &Grid, set: &[bool], top: i64) -> Part {
        let (w, h) = (grid.width as i64, grid.height as i64);
        if set.iter().all(|&b| b) {
            return Part::Expr(format!("{name}<={}", w * h - 1));
        }
        if set.iter().all(|&b| !b) {
            return Part::Const(false);
        }
        // columns → rows holding exactly those columns.
        let mut by_cols: BTreeMap<Vec<i64>, Vec<i64>> = BTreeMap::new();
        for y in 0..h {
            let cols: Vec<i64> = (0..w).filter(|&x| set[(y * w + x) as usize]).collect();
            if !cols.is_empty() {
                by_cols.entry(cols).or_default().push(y);
            }
        }
        let mut terms = Vec::new();
        for (cols, rows) in by_cols {
            // Rows as ranges of cell indices.
            let mut row_parts = Vec::new();
            let mut k = 0;
            while k < rows.len() {
                let mut j = k;
                while j + 1 < rows.len() && rows[j + 1] == rows[j] + 1 {
                    j += 1;
                }
                let (lo, hi) = (rows[k] * w, rows[j] * w + w - 1);
                row_parts.push(if lo == 0 {
                    format!("{name}<={hi}")
                } else if hi == top {
                    format!("{name}>={lo}")
                } else {
                    format!("({name}>={lo} & {name}<={hi})")
                });
                k = j + 1;
            }
            let rows_expr = if row_parts.len() == 1 {
                row_parts.pop().unwrap_or_default()
            } else {
                format!("({})", row_parts.join(" | "))
            };
            let all_rows = rows.len() as i64 == h;
            let term = if cols.len() as i64 == w {
                rows_expr
            } else {
                let column = format!("mod({name},{w})");
                let cols_expr = Self::in_set(&column, cols).text();
                if all_rows {
                    format!("({name}<={} & {cols_expr})", w * h - 1)
                } else {
                    format!("({rows_expr} & {cols_expr})")
                }
            };
            terms.push(term);
        }
        Part::Expr(if terms.len() == 1 {
            terms.pop().unwrap_or_default()
        } else {
            format!("({})", terms.join(" | "))
        })
    }

    /// The cell one step in `dir` from `cell`, on the grid's layout.
    fn neighbour(grid: &Grid, cell: u32, dir: Dir) -> Option<u32> {
        let (x, y) = grid.coords(cell);
        let (nx, ny) = match dir {
            Dir::North => (x, y.checked_add(1)?),
            Dir::South => (x, y.checked_sub(1)?),
            Dir::East => (x.checked_add(1)?, y),
            Dir::West => (x.checked_sub(1)?, y),
        };
        (nx < grid.width && ny < grid.height).then_some(ny * grid.width + nx)
    }

    fn offset(grid: &Grid, dir: Dir) -> i64 {
        match dir {
            Dir::North => grid.width as i64,
            Dir::South => -(grid.width as i64),
            Dir::East => 1,
            Dir::West => -1,
        }
    }

    fn dir_word(dir: Dir) -> &'static str {
        match dir {
            Dir::North => "north",
            Dir::East => "east",
            Dir::South => "south",
            Dir::West => "west",
        }
    }

    /// One command: `[label] guard -> branches;`, with branches of the same
    /// update merged.
    fn command(out: &mut String, label: &str, guard: &str, branches: &[(f64, String)]) {
        let mut merged: Vec<(f64, &str)> = Vec::new();
        for (p, u) in branches {
            match merged.iter_mut().find(|m| m.1 == u.as_str()) {
                Some(m) => m.0 += p,
                None => merged.push((*p, u.as_str())),
            }
        }
        let rhs = if merged.len() == 1 {
            merged[0].1.to_string()
        } else {
            merged
                .iter()
                .map(|(p, u)| format!("{} : {u}", num(*p)))
                .collect::<Vec<_>>()
                .join(" + ")
        };
        let _ = writeln!(out, "  [{label}] {guard} -> {rhs};");
    }

    /// The commands of move action `a`, and its door rewards as
    /// `(guard, reward)`.
    fn move_commands(
        &mut self,
        out: &mut String,
        a: usize,
        object: usize,
        dir: Dir,
        slip: crate::model::Slip,
    ) -> Vec<(String, f64)> {
        let label = self.names.actions[a].clone();
        let choices = slip.choices(dir);
        let rewards = match self.compact_var(object, &choices) {
            Some(var) => self.cell_moves(out, &label, object, var, &choices),
            None => self.coded_moves(out, &label, object, &choices),
        };
        self.extras_command(out, &label, object);
        rewards
    }

    /// The cell variable of `object` when its moves have the compact form:
    /// a cell variable on a grid whose steps are its neighbours.
    fn compact_var(&self, object: usize, choices: &[(f64, Option<Dir>)]) -> Option<usize> {
        let obj = &self.m.objects[object];
        let grid = &self.m.grids[obj.grid];
        match obj.placement {
            Placement::CellVar { var } => {
                let regular = (0..grid.cells()).all(|c| {
                    choices.iter().all(|&(_, d)| match d {
                        Some(d) => match grid.steps[c as usize][d.index()] {
                            Step::Cell(n) => Self::neighbour(grid, c, d) == Some(n),
                            _ => true,
                        },
                        None => true,
                    })
                });
                regular.then_some(var)
            }
            Placement::Encoded { .. } => None,
        }
    }

    /// The compact moves of `object`, whose cell is `var`: one command per
    /// set of cells with the same doors, a step an offset of the cell.
    fn cell_moves(
        &mut self,
        out: &mut String,
        label: &str,
        object: usize,
        var: usize,
        choices: &[(f64, Option<Dir>)],
    ) -> Vec<(String, f64)> {
        let m = self.m;
        let grid = &m.grids[m.objects[object].grid];
        let cells = grid.cells();
        let name = self.names.vars[var].clone();
        // Cells grouped by which choices leave through a door.
        let mut groups: BTreeMap<Vec<bool>, Vec<bool>> = BTreeMap::new();
        for c in 0..cells {
            let doors: Vec<bool> = choices
                .iter()
                .map(|&(_, d)| d.is_some_and(|d| grid.steps[c as usize][d.index()] == Step::Door))
                .collect();
            groups
                .entry(doors)
                .or_insert_with(|| vec![false; cells as usize])[c as usize] = true;
        }
        let mut rewards = Vec::new();
        for (doors, set) in groups {
            let members: Vec<u32> = (0..cells).filter(|&c| set[c as usize]).collect();
            let top = m.vars[var].labels.len() as i64 - 1;
            let at = Self::cells_expr(&name, grid, &set, top).text();
            let guard = format!("porl_running & {at}");
            let mut branches = Vec::new();
            let mut p_door = 0.0;
            for (k, &(p, d)) in choices.iter().enumerate() {
                if doors[k] {
                    p_door += p;
                    branches.push((p, self.sink_update()));
                    continue;
                }
                let update = match d {
                    Some(d) => self.cell_step_update(object, &name, &members, d),
                    None => "true".to_string(),
                };
                branches.push((p, update));
            }
            Self::command(out, label, &guard, &branches);
            if p_door > 0.0 && m.exit_reward != 0.0 {
                rewards.push((guard, p_door * m.exit_reward));
            }
        }
        rewards
    }

    /// The update of a step toward `dir` of `object`, whose cell variable is
    /// `name`, from the cells `members`: the cell moves by its offset where
    /// that side is open, through the formula `porl_open_OBJECT_DIR` when
    /// only some of them are.
    fn cell_step_update(&mut self, object: usize, name: &str, members: &[u32], dir: Dir) -> String {
        let grid = &self.m.grids[self.m.objects[object].grid];
        let open: Vec<bool> = members
            .iter()
            .map(|&c| matches!(grid.steps[c as usize][dir.index()], Step::Cell(_)))
            .collect();
        let delta = Self::offset(grid, dir);
        let moved = if delta < 0 {
            format!("{name}-{}", -delta)
        } else {
            format!("{name}+{delta}")
        };
        if open.iter().all(|&o| o) {
            format!("({name}'={moved})")
        } else if open.iter().all(|&o| !o) {
            "true".to_string()
        } else {
            let f = self.open_formula(object, dir);
            format!("({name}'=({f} ? {moved} : {name}))")
        }
    }

    /// The moves of `object` in general (an encoded object, or irregular
    /// steps): cells grouped by what each choice does there, leave by a
    /// door, stay, or change the object's variables by the same amounts. A
    /// group is one command, its guard the group's values of those
    /// variables.
    fn coded_moves(
        &mut self,
        out: &mut String,
        label: &str,
        object: usize,
        choices: &[(f64, Option<Dir>)],
    ) -> Vec<(String, f64)> {
        let vars = self.object_vars(object);
        let cells = self.m.grids[self.m.objects[object].grid].cells();
        let mut groups: BTreeMap<Vec<Moved>, Vec<Vec<Value>>> = BTreeMap::new();
        for c in 0..cells {
            let sig = self.moved_from(object, &vars, c, choices);
            groups
                .entry(sig)
                .or_default()
                .push(self.object_code(object, c));
        }
        let mut rewards = Vec::new();
        for (sig, codes) in groups {
            let at = self.tuples_expr(&vars, &codes).text();
            let guard = format!("porl_running & {at}");
            let mut branches = Vec::new();
            let mut p_door = 0.0;
            for (&(p, _), moved) in choices.iter().zip(&sig) {
                let update = match moved {
                    Moved::Stay => "true".to_string(),
                    Moved::Door => {
                        p_door += p;
                        self.sink_update()
                    }
                    Moved::By(delta) => self.by_update(&vars, delta),
                };
                branches.push((p, update));
            }
            Self::command(out, label, &guard, &branches);
            if p_door > 0.0 && self.m.exit_reward != 0.0 {
                rewards.push((guard, p_door * self.m.exit_reward));
            }
        }
        rewards
    }

    /// What each of `choices` does to `object` on `cell`, its variables
    /// `vars`.
    fn moved_from(
        &self,
        object: usize,
        vars: &[usize],
        cell: u32,
        choices: &[(f64, Option<Dir>)],
    ) -> Vec<Moved> {
        let grid = &self.m.grids[self.m.objects[object].grid];
        let here = self.object_code(object, cell);
        choices
            .iter()
            .map(|&(_, d)| {
                match d.map_or(Step::Blocked, |d| grid.steps[cell as usize][d.index()]) {
                    Step::Blocked => Moved::Stay,
                    Step::Door => Moved::Door,
                    Step::Cell(n) => {
                        let there = self.object_code(object, n);
                        let delta: Vec<i64> = vars
                            .iter()
                            .zip(here.iter().zip(&there))
                            .map(|(&v, (&a, &b))| self.lit(v, b) - self.lit(v, a))
                            .collect();
                        if delta.iter().all(|&x| x == 0) {
                            Moved::Stay
                        } else {
                            Moved::By(delta)
                        }
                    }
                }
            })
            .collect()
    }

    /// The update that changes `vars` by the amounts `delta`.
    fn by_update(&self, vars: &[usize], delta: &[i64]) -> String {
        vars.iter()
            .zip(delta)
            .filter(|(_, &d)| d != 0)
            .map(|(&v, &d)| {
                let name = &self.names.vars[v];
                if d < 0 {
                    format!("({name}'={name}-{})", -d)
                } else {
                    format!("({name}'={name}+{d})")
                }
            })
            .collect::<Vec<_>>()
            .join(" & ")
    }

    /// The move where `object`'s cell variable holds an extra value (off
    /// the grid): it stays.
    fn extras_command(&self, out: &mut String, label: &str, object: usize) {
        let m = self.m;
        let cells = m.grids[m.objects[object].grid].cells();
        if let Placement::CellVar { var } = m.objects[object].placement {
            if let VariableKind::Cell { extras, .. } = m.vars[var].kind {
                if extras > 0 {
                    let guard = format!("porl_running & {}>={cells}", self.names.vars[var]);
                    Self::command(out, label, &guard, &[(1.0, "true".to_string())]);
                }
            }
        }
    }

    /// The variables that place `object`.
    fn object_vars(&self, object: usize) -> Vec<usize> {
        match &self.m.objects[object].placement {
            Placement::CellVar { var } => vec![*var],
            Placement::Encoded { vars, .. } => vars.clone(),
        }
    }

    /// The values of [`Self::object_vars`] that put `object` on `cell`.
    fn object_code(&self, object: usize, cell: u32) -> Vec<Value> {
        match &self.m.objects[object].placement {
            Placement::CellVar { .. } => vec![cell],
            Placement::Encoded { codes, .. } => codes[cell as usize].clone(),
        }
    }

    /// `var` takes one of the value indices `values`, as ranges of its
    /// PRISM values; `true` when they are all of its values.
    fn var_in(&self, var: usize, values: &[Value]) -> Part {
        let (lo, hi) = (self.low(var), self.high(var));
        let mut xs: Vec<i64> = values.iter().map(|&v| self.lit(var, v)).collect();
        xs.sort_unstable();
        xs.dedup();
        if xs.is_empty() {
            return Part::Const(false);
        }
        if xs.len() as i64 == hi - lo + 1 {
            return Part::Const(true);
        }
        let name = &self.names.vars[var];
        let mut parts = Vec::new();
        let mut k = 0;
        while k < xs.len() {
            let mut j = k;
            while j + 1 < xs.len() && xs[j + 1] == xs[j] + 1 {
                j += 1;
            }
            let (a, b) = (xs[k], xs[j]);
            parts.push(if a == b {
                format!("{name}={a}")
            } else if a == lo {
                format!("{name}<={b}")
            } else if b == hi {
                format!("{name}>={a}")
            } else {
                format!("({name}>={a} & {name}<={b})")
            });
            k = j + 1;
        }
        Part::Expr(if parts.len() == 1 {
            parts.pop().unwrap_or_default()
        } else {
            format!("({})", parts.join(" | "))
        })
    }

    /// The variables `vars` hold one of the value tuples `tuples`: the
    /// tuples grouped by the rest of the tuple that each first value goes
    /// with, recursively, so that a product of ranges stays a product.
    fn tuples_expr(&self, vars: &[usize], tuples: &[Vec<Value>]) -> Part {
        let Some((&first, rest)) = vars.split_first() else {
            return Part::Const(!tuples.is_empty());
        };
        if rest.is_empty() {
            let values: Vec<Value> = tuples.iter().map(|t| t[0]).collect();
            return self.var_in(first, &values);
        }
        let mut by_first: BTreeMap<Value, Vec<Vec<Value>>> = BTreeMap::new();
        for t in tuples {
            by_first.entry(t[0]).or_default().push(t[1..].to_vec());
        }
        let mut by_rest: BTreeMap<Vec<Vec<Value>>, Vec<Value>> = BTreeMap::new();
        for (v, mut tails) in by_first {
            tails.sort_unstable();
            tails.dedup();
            by_rest.entry(tails).or_default().push(v);
        }
        let mut terms = Vec::new();
        for (tails, firsts) in by_rest {
            let parts = [self.var_in(first, &firsts), self.tuples_expr(rest, &tails)];
            let mut es = Vec::new();
            let mut never = false;
            for part in parts {
                match part {
                    Part::Const(true) => {}
                    Part::Const(false) => never = true,
                    Part::Expr(e) => es.push(e),
                }
            }
            if never {
                continue;
            }
            match es.len() {
                0 => return Part::Const(true),
                1 => terms.push(es.pop().unwrap_or_default()),
                _ => terms.push(format!("({})", es.join(" & "))),
            }
        }
        match terms.len() {
            0 => Part::Const(false),
            1 => Part::Expr(terms.pop().unwrap_or_default()),
            _ => Part::Expr(format!("({})", terms.join(" | "))),
        }
    }

    /// The name of the formula "the cell `dir` of `object` is open", made
    /// on first use.
    fn open_formula(&mut self, object: usize, dir: Dir) -> String {
        let obj = &self.m.objects[object];
        let name = format!("porl_open_{}_{}", obj.name, Self::dir_word(dir));
        self.open.insert((object, dir.index()), name.clone());
        name
    }

    /// The whole export: the header and formulas, the module, the start,
    /// the labels and the reward structure.
    fn write(mut self) -> String {
        // The commands come first: they make the `porl_open_…` formulas
        // that the header declares.
        let mut rewards: Rewards = Vec::new();
        let module = self.commands(&mut rewards);
        let mut text = self.header();
        self.goal_formulas(&mut text);
        let valid = self.valid_formula(&mut text);
        self.open_formulas(&mut text);
        let _ = writeln!(text);
        let _ = writeln!(text, "module {}", self.names.module);
        for (k, name) in self.names.vars.iter().enumerate() {
            let _ = writeln!(text, "  {name} : [{}..{}];", self.low(k), self.high(k));
        }
        let _ = writeln!(text, "  porl_done : bool;\n");
        text.push_str(&module);
        let _ = writeln!(text, "endmodule\n");
        self.init_and_rewards(&mut text, valid, rewards);
        text
    }

    /// The module's commands, action by action, then those of the terminal
    /// states and the sink; the reward structure's entries go to `rewards`.
    fn commands(&mut self, rewards: &mut Rewards) -> String {
        let m = self.m;
        let mut module = String::new();
        for (a, action) in m.actions.iter().enumerate() {
            let _ = writeln!(module, "  // {}", action.name);
            match &action.kind {
                ActionKind::Move { object, dir, slip } => {
                    if m.step_reward != 0.0 {
                        rewards.push((a, "porl_running".to_string(), m.step_reward));
                    }
                    for (guard, r) in self.move_commands(&mut module, a, *object, *dir, *slip) {
                        rewards.push((a, guard, r));
                    }
                }
                ActionKind::Rule { clauses } => {
                    self.rule_commands(&mut module, a, clauses, rewards);
                }
            }
        }
        self.terminal_commands(&mut module, rewards);
        let _ = writeln!(module, "  // the sink, where every episode has ended");
        let _ = writeln!(module, "  [] porl_done -> true;");
        module
    }

    /// The commands of rule action `a`: one per clause that may hold, and
    /// the no-op where none holds.
    fn rule_commands(&self, out: &mut String, a: usize, clauses: &[Clause], rewards: &mut Rewards) {
        let label = &self.names.actions[a];
        let mut guards = Vec::new();
        let mut always = false;
        for clause in clauses {
            let g = match self.cond_with(&clause.guard, &[]) {
                Part::Const(false) => continue,
                Part::Const(true) => {
                    always = true;
                    "true".to_string()
                }
                Part::Expr(e) => e,
            };
            guards.push(g.clone());
            let guard = if g == "true" {
                "porl_running".to_string()
            } else {
                format!("porl_running & {g}")
            };
            let effects: Vec<&Effect> = clause.effects.iter().filter(|e| e.p > 0.0).collect();
            let branches: Vec<(f64, String)> = effects
                .iter()
                .map(|e| (e.p, self.effect_update(e)))
                .collect();
            Self::command(out, label, &guard, &branches);
            // An effect's reward is the step's whole reward.
            let r: f64 = effects.iter().map(|e| e.p * e.reward).sum();
            if r != 0.0 {
                rewards.push((a, guard.clone(), r));
            }
        }
        if !always {
            let guard = if guards.is_empty() {
                "porl_running".to_string()
            } else {
                format!("porl_running & !({})", guards.join(" | "))
            };
            Self::command(out, label, &guard, &[(1.0, "true".to_string())]);
            if self.m.step_reward != 0.0 {
                rewards.push((a, guard, self.m.step_reward));
            }
        }
    }

    /// Terminal states: every action leads to the sink, paying the goal.
    fn terminal_commands(&self, out: &mut String, rewards: &mut Rewards) {
        let m = self.m;
        if m.goals.is_empty() {
            return;
        }
        let _ = writeln!(
            out,
            "  // terminal (goal) states: every action ends the episode"
        );
        for label in &self.names.actions {
            Self::command(out, label, "porl_terminal", &[(1.0, self.sink_update())]);
        }
        for (k, goal) in m.goals.iter().enumerate() {
            if goal.reward != 0.0 {
                for a in 0..m.actions.len() {
                    rewards.push((a, format!("porl_goal_{}", k + 1), goal.reward));
                }
            }
        }
    }

    /// The header: where the export comes from, how to read porl's optimum,
    /// and what the variables' values and the renamed actions mean.
    fn header(&self) -> String {
        let m = self.m;
        let mut head = String::new();
        let _ = writeln!(
            head,
            "// The domain `{}`, exported by porl {} from its rules.",
            m.name,
            env!("CARGO_PKG_VERSION")
        );
        let _ = writeln!(
            head,
            "// porl's optimum from its start distribution is -V, V the mean over the"
        );
        let _ = writeln!(
            head,
            "// initial states of Rmin=? [F \"done\"] (reward structure \"cost\"):"
        );
        let _ = writeln!(
            head,
            "//   filter(avg, Rmin=? [F \"done\"], \"init\")   (docs/interop.md)"
        );
        let _ = writeln!(head, "//");
        let _ = writeln!(
            head,
            "// Variables (porl's value index; a range holds its integer):"
        );
        for k in 0..m.vars.len() {
            self.describe_var(&mut head, k);
        }
        for (a, action) in m.actions.iter().enumerate() {
            if self.names.actions[a] != action.name {
                let _ = writeln!(
                    head,
                    "// Action `{}` is [{}] here.",
                    action.name, self.names.actions[a]
                );
            }
        }
        let _ = writeln!(head, "\nmdp\n");
        head
    }

    /// The header's line on variable `k`: its PRISM name and what its
    /// values mean.
    fn describe_var(&self, head: &mut String, k: usize) {
        let var = &self.m.vars[k];
        let name = &self.names.vars[k];
        let renamed = if *name != var.name {
            format!(" (porl's `{}`)", var.name)
        } else {
            String::new()
        };
        match &var.kind {
            VariableKind::Range { lo } => {
                let _ = writeln!(
                    head,
                    "//   {name}{renamed}: the integers {lo}..{}",
                    self.high(k)
                );
            }
            VariableKind::Named => {
                let vals: Vec<String> = var
                    .labels
                    .iter()
                    .enumerate()
                    .map(|(i, l)| format!("{i} = {l}"))
                    .collect();
                let _ = writeln!(head, "//   {name}{renamed}: {}", vals.join(", "));
            }
            VariableKind::Cell { grid, extras } => {
                let g = &self.m.grids[*grid];
                let _ = write!(
                    head,
                    "//   {name}{renamed}: a cell of {} ({} x {}), x + {}*y with y north",
                    g.name, g.width, g.height, g.width
                );
                let marks: Vec<String> = g
                    .landmarks
                    .iter()
                    .enumerate()
                    .filter_map(|(c, l)| l.as_ref().map(|l| format!("{l} = {c}")))
                    .collect();
                if !marks.is_empty() {
                    let _ = write!(head, "; {}", marks.join(", "));
                }
                for e in 0..*extras {
                    let v = g.cells() as usize + e;
                    let _ = write!(head, "; {v} = {}", var.labels[v]);
                }
                let _ = writeln!(head);
            }
        }
    }

    /// The formulas `porl_terminal` and `porl_running`, and one
    /// `porl_goal_K` per rewarded goal: the first goal that holds pays.
    fn goal_formulas(&self, head: &mut String) {
        let m = self.m;
        let goals: Vec<String> = m.goals.iter().map(|g| self.cond(&g.cond)).collect();
        let any_goal = if goals.is_empty() {
            "false".to_string()
        } else {
            format!("({})", goals.join(" | "))
        };
        let _ = writeln!(head, "// A goal holds: the episode has ended there.");
        if goals.is_empty() {
            let _ = writeln!(head, "formula porl_terminal = false;");
            let _ = writeln!(head, "formula porl_running = !porl_done;");
        } else {
            let _ = writeln!(head, "formula porl_terminal = !porl_done & {any_goal};");
            let _ = writeln!(head, "formula porl_running = !porl_done & !{any_goal};");
        }
        for (k, goal) in m.goals.iter().enumerate() {
            if goal.reward == 0.0 {
                continue;
            }
            let mut f = format!("!porl_done & {}", goals[k]);
            for earlier in &goals[..k] {
                let _ = write!(f, " & {}", negate(earlier));
            }
            let _ = writeln!(head, "formula porl_goal_{} = {f};", k + 1);
        }
    }

    /// The formula `porl_valid`, that every encoded object whose codes do
    /// not fill its variables stands on a cell; whether there is one.
    fn valid_formula(&self, head: &mut String) -> bool {
        let m = self.m;
        let mut valid = Vec::new();
        for (o, obj) in m.objects.iter().enumerate() {
            if let Placement::Encoded { vars, codes } = &obj.placement {
                let product: u64 = vars
                    .iter()
                    .map(|&v| m.vars[v].labels.len() as u64)
                    .product();
                if product != codes.len() as u64 {
                    let cells: Vec<String> = (0..codes.len() as u32)
                        .map(|c| self.cond(&self.at_cond(o, c)))
                        .collect();
                    valid.push(format!("({})", cells.join(" | ")));
                }
            }
        }
        if !valid.is_empty() {
            let _ = writeln!(
                head,
                "// Every encoded object stands on a cell.\nformula porl_valid = {};",
                valid.join(" & ")
            );
        }
        !valid.is_empty()
    }

    /// The formulas `porl_open_OBJECT_DIR` that the moves used.
    fn open_formulas(&self, head: &mut String) {
        let m = self.m;
        for (&(object, d), name) in &self.open {
            let obj = &m.objects[object];
            let grid = &m.grids[obj.grid];
            let Placement::CellVar { var } = obj.placement else {
                continue;
            };
            let set: Vec<bool> = (0..grid.cells())
                .map(|c| matches!(grid.steps[c as usize][d], Step::Cell(_)))
                .collect();
            let _ = writeln!(
                head,
                "formula {name} = {};",
                Self::cells_expr(
                    &self.names.vars[var],
                    grid,
                    &set,
                    m.vars[var].labels.len() as i64 - 1
                )
                .text()
            );
        }
    }

    /// The start (`init … endinit`), the labels and the reward structure
    /// `"cost"`, porl's rewards negated; `valid` says whether the start
    /// needs `porl_valid`.
    fn init_and_rewards(&self, text: &mut String, valid: bool, rewards: Rewards) {
        let start = match self.cond(&self.m.start.cond).as_str() {
            "true" => String::new(),
            c => format!(" & {c}"),
        };
        let valid = if valid { " & porl_valid" } else { "" };
        let _ = writeln!(
            text,
            "// The start: uniform over these states.\ninit porl_running{valid}{start} endinit\n"
        );
        let _ = writeln!(text, "label \"done\" = porl_done;");
        let _ = writeln!(text, "label \"goal\" = porl_terminal;\n");
        let _ = writeln!(text, "// porl's rewards, negated.");
        let _ = writeln!(text, "rewards \"cost\"");
        for (a, guard, r) in rewards {
            let _ = writeln!(text, "  [{}] {guard} : {};", self.names.actions[a], num(-r));
        }
        let _ = writeln!(text, "endrewards");
    }
}
