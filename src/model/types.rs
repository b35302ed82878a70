//! The lowered model: plain data that the front end (`lower`) produces from a
//! checked AST, and that every later stage reads.
//!
//! Values are stored as indices into a variable's value list. A state is a
//! mixed-radix index over the full product of the variables (see [`Space`]),
//! first variable most significant.

use miette::SourceSpan;
use serde::Serialize;

/// A value index of one variable.
pub type Value = u32;

/// One state variable with a finite domain.
#[derive(Clone, Debug)]
pub struct Variable {
    /// The name as declared.
    pub name: String,
    /// One label per value, in index order. For a cell variable the first
    /// `width * height` labels are the cells (a landmark's name if it has one,
    /// else `(x,y)`), then the extra values.
    pub labels: Vec<String>,
    /// What the values mean.
    pub kind: VariableKind,
    /// Where the variable is declared.
    pub span: SourceSpan,
}

/// What a variable's values mean.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum VariableKind {
    /// Integers `lo..=hi`; value index `i` is the integer `lo + i`.
    Range { lo: i64 },
    /// Named values.
    Named,
    /// A cell of grid `grid` (index `y * width + x`), then extra named values.
    Cell { grid: usize, extras: usize },
}

/// Where one move in a direction leads from a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Into the cell with this index.
    Cell(u32),
    /// Into a wall or off the grid: the object stays.
    Blocked,
    /// Through a door in the outer wall: the episode ends.
    Door,
}

/// The four compass directions, in the order used by [`Grid::steps`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Dir {
    North,
    East,
    South,
    West,
}

impl Dir {
    /// All four, in index order.
    pub const ALL: [Dir; 4] = [Dir::North, Dir::East, Dir::South, Dir::West];

    /// Index into a `[_; 4]` table.
    pub fn index(self) -> usize {
        self as usize
    }

    /// A quarter turn anticlockwise: the left of north is west.
    pub fn left(self) -> Dir {
        Dir::ALL[(self.index() + 3) % 4]
    }

    /// A quarter turn clockwise: the right of north is east.
    pub fn right(self) -> Dir {
        Dir::ALL[(self.index() + 1) % 4]
    }

    /// The opposite direction.
    pub fn back(self) -> Dir {
        Dir::ALL[(self.index() + 2) % 4]
    }
}

/// A grid drawn as a map, with walls between cells and doors in the border.
#[derive(Clone, Debug)]
pub struct Grid {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// `steps[cell][dir]`: where a move leads. Cell index is `y * width + x`,
    /// with `y` growing north.
    pub steps: Vec<[Step; 4]>,
    /// Landmark names, one per cell (`None` for a plain cell).
    pub landmarks: Vec<Option<String>>,
    /// Named sets of cells: every cell a map marks with the same letter,
    /// named by one `cell` statement (`cell holes = H`).
    pub sets: Vec<CellSet>,
    pub span: SourceSpan,
}

/// A named set of cells of one grid.
#[derive(Clone, Debug)]
pub struct CellSet {
    pub name: String,
    /// Cell indices, ascending.
    pub cells: Vec<u32>,
}

impl Grid {
    /// Number of cells.
    pub fn cells(&self) -> u32 {
        self.width * self.height
    }

    /// The coordinates `(x, y)` of a cell.
    pub fn coords(&self, cell: u32) -> (u32, u32) {
        (cell % self.width, cell / self.width)
    }
}

/// Something that sits on a grid cell and can be moved.
#[derive(Clone, Debug)]
pub struct Object {
    pub name: String,
    pub grid: usize,
    pub placement: Placement,
    pub span: SourceSpan,
}

/// How an object's cell is stored in the state.
#[derive(Clone, Debug)]
pub enum Placement {
    /// A variable of kind [`VariableKind::Cell`] holds the cell directly.
    /// Its extra values (the stomach) are not on the grid: moves leave them be.
    CellVar { var: usize },
    /// Range variables computed from the cell: `codes[cell][k]` is the value
    /// index of `vars[k]` in that cell. No two cells share a code (checked).
    Encoded {
        vars: Vec<usize>,
        codes: Vec<Vec<Value>>,
    },
}

/// How a move may slip: the probability of each direction relative to the
/// intended one, and of staying put. They sum to 1 (checked).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slip {
    pub forward: f64,
    pub left: f64,
    pub right: f64,
    pub back: f64,
    pub stay: f64,
}

impl Slip {
    /// Always as intended.
    pub const NONE: Slip = Slip {
        forward: 1.0,
        left: 0.0,
        right: 0.0,
        back: 0.0,
        stay: 0.0,
    };

    /// As intended with `1 - p`, else the object stays.
    pub fn stay(p: f64) -> Slip {
        Slip {
            forward: 1.0 - p,
            stay: p,
            ..Slip::NONE
        }
    }

    /// As intended with `1 - p`, else one of the other three directions,
    /// each with `p / 3`.
    pub fn others(p: f64) -> Slip {
        Slip {
            forward: 1.0 - p,
            left: p / 3.0,
            right: p / 3.0,
            back: p / 3.0,
            stay: 0.0,
        }
    }

    /// As intended with `1 - p`, else one of the two perpendicular
    /// directions, each with `p / 2` (FrozenLake's slip with `p = 2/3`).
    pub fn sideways(p: f64) -> Slip {
        Slip {
            forward: 1.0 - p,
            left: p / 2.0,
            right: p / 2.0,
            back: 0.0,
            stay: 0.0,
        }
    }

    /// The probability of going in absolute direction `d` when `dir` is
    /// intended.
    fn toward(self, dir: Dir, d: Dir) -> f64 {
        if d == dir {
            self.forward
        } else if d == dir.left() {
            self.left
        } else if d == dir.right() {
            self.right
        } else {
            self.back
        }
    }

    /// Where a move in `dir` goes, as `(probability, direction)` with
    /// `None` for staying put, the choices of zero probability left out:
    /// the one reading of a slip that the compiled model and the exports
    /// share. The intended direction comes first, then the other three in
    /// compass order, then staying put: the sampler draws in this order.
    pub fn choices(self, dir: Dir) -> Vec<(f64, Option<Dir>)> {
        let mut probs: Vec<(f64, Option<Dir>)> = vec![(self.forward, Some(dir))];
        for d in Dir::ALL.into_iter().filter(|&d| d != dir) {
            probs.push((self.toward(dir, d), Some(d)));
        }
        probs.push((self.stay, None));
        probs.retain(|&(p, _)| p > 0.0);
        probs
    }
}

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

impl CmpOp {
    /// Whether `a OP b`.
    pub fn holds<T: PartialOrd>(self, a: T, b: T) -> bool {
        match self {
            CmpOp::Eq => a == b,
            CmpOp::Ne => a != b,
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Gt => a > b,
            CmpOp::Ge => a >= b,
        }
    }

    /// The operator as `.dom` writes it (`=`, `!=`, `<`, `<=`, `>`, `>=`),
    /// which PRISM writes alike.
    pub fn text(self) -> &'static str {
        match self {
            CmpOp::Eq => "=",
            CmpOp::Ne => "!=",
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }

    /// The operator that holds exactly where this one does not.
    pub fn negated(self) -> CmpOp {
        match self {
            CmpOp::Eq => CmpOp::Ne,
            CmpOp::Ne => CmpOp::Eq,
            CmpOp::Lt => CmpOp::Ge,
            CmpOp::Le => CmpOp::Gt,
            CmpOp::Gt => CmpOp::Le,
            CmpOp::Ge => CmpOp::Lt,
        }
    }
}

/// A condition over a state, on value indices.
#[derive(Clone, Debug)]
pub enum Cond {
    True,
    /// `var OP value`, comparing value indices (monotone in the integer for a
    /// range variable).
    Cmp {
        var: usize,
        op: CmpOp,
        value: Value,
    },
    /// `var in {…}`.
    In {
        var: usize,
        values: Vec<Value>,
    },
    /// An object stands on a cell.
    At {
        object: usize,
        cell: u32,
    },
    And(Vec<Cond>),
    Or(Vec<Cond>),
    Not(Box<Cond>),
}

impl Cond {
    /// The size of the condition: its nodes, and the values its `In` lists
    /// hold. Lowering counts it against one budget for the whole domain.
    pub fn weight(&self) -> u64 {
        let mut total = 0u64;
        let mut stack = vec![self];
        while let Some(c) = stack.pop() {
            total = total.saturating_add(1);
            match c {
                Cond::True | Cond::Cmp { .. } | Cond::At { .. } => {}
                Cond::In { values, .. } => total = total.saturating_add(values.len() as u64),
                Cond::And(parts) | Cond::Or(parts) => stack.extend(parts),
                Cond::Not(inner) => stack.push(inner),
            }
        }
        total
    }
}

/// One stochastic outcome of a rule: a simultaneous assignment.
#[derive(Clone, Debug)]
pub struct Effect {
    pub p: f64,
    /// `(var, value)` pairs; an empty list means `stay`.
    pub assign: Vec<(usize, Value)>,
    /// The reward of the step, the step reward included (`reward R` is
    /// lowered to the step reward plus `R`, `reward := R` to `R`); a goal
    /// the next state satisfies adds its own.
    pub reward: f64,
    /// Ends the episode after the assignment.
    pub terminate: bool,
    pub span: SourceSpan,
}

/// One guarded clause of a rule action.
#[derive(Clone, Debug)]
pub struct Clause {
    pub guard: Cond,
    pub effects: Vec<Effect>,
    pub span: SourceSpan,
}

/// What an action does.
#[derive(Clone, Debug)]
pub enum ActionKind {
    /// Move an object one cell.
    Move { object: usize, dir: Dir, slip: Slip },
    /// Guarded clauses; guards never overlap (checked). Where no guard holds
    /// the action changes nothing and costs the step reward.
    Rule { clauses: Vec<Clause> },
}

/// A primitive action.
#[derive(Clone, Debug)]
pub struct Action {
    pub name: String,
    pub kind: ActionKind,
    pub span: SourceSpan,
}

/// Entering a state that satisfies `cond` ends the episode with `reward`
/// added to the step reward. The first goal that holds gives the reward.
#[derive(Clone, Debug)]
pub struct Goal {
    pub cond: Cond,
    pub reward: f64,
    pub span: SourceSpan,
}

/// The start distribution: uniform over the valid, non-terminal states that
/// satisfy `cond` (a fixed state is a condition that pins every variable).
#[derive(Clone, Debug)]
pub struct Start {
    pub cond: Cond,
    pub span: SourceSpan,
}

/// A whole lowered domain.
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub vars: Vec<Variable>,
    pub grids: Vec<Grid>,
    pub objects: Vec<Object>,
    pub actions: Vec<Action>,
    /// Added on every step.
    pub step_reward: f64,
    pub goals: Vec<Goal>,
    /// Added when an object leaves through a door (which always terminates).
    pub exit_reward: f64,
    pub start: Start,
    /// `limit N steps`: episodes of simulation, evaluation and learning are
    /// cut (truncated, not terminated) after N steps. Not part of the MDP:
    /// the exact model, the solvers and the exports ignore it.
    pub time_limit: Option<u64>,
}

impl Model {
    /// Whether some step can earn a positive reward: the step reward, or
    /// an outcome of a rule.
    pub fn some_step_pays(&self) -> bool {
        self.step_reward > 0.0
            || self.actions.iter().any(|a| match &a.kind {
                ActionKind::Rule { clauses } => clauses
                    .iter()
                    .flat_map(|c| &c.effects)
                    .any(|e| e.p > 0.0 && e.reward > 0.0),
                ActionKind::Move { .. } => false,
            })
    }

    /// The largest reward an episode can end with: every goal's, and the
    /// exit reward where a grid has a door; −∞ when there is neither.
    pub fn best_ending(&self) -> f64 {
        let doors = self
            .grids
            .iter()
            .any(|g| g.steps.iter().flatten().any(|s| *s == Step::Door));
        self.goals
            .iter()
            .map(|g| g.reward)
            .chain(doors.then_some(self.exit_reward))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Per goal: may a subtask step into it? Only where ending the episode
    /// there is at least as good as any way of going on: no step can earn a
    /// positive reward (the step reward and every outcome's reward are at
    /// most 0), and the goal's reward is the largest any episode can end
    /// with (every goal's, and the exit reward where a grid has a door).
    /// Then a subtask that ends the task early only shortens the episode,
    /// and its value is a lower estimate of what the policy earns.
    /// Elsewhere (a hole of FrozenLake beside a goal worth more, or a
    /// domain that pays on the way) stepping into a goal state bars the
    /// action, as spec §9 says.
    pub fn tolerated_goals(&self) -> Vec<bool> {
        let pays = self.some_step_pays();
        let best = self.best_ending();
        self.goals
            .iter()
            .map(|g| !pays && g.reward >= best)
            .collect()
    }

    /// An upper bound of any episode's return, where one is known from the
    /// rules alone: when no step that goes on pays a positive reward, the
    /// best an episode can end with (a goal's or the exit reward, or a
    /// terminating outcome's with the best goal's on top), or 0 for an
    /// episode that is cut. `None` when some step that goes on pays.
    pub fn return_bound(&self) -> Option<f64> {
        let effects = || {
            self.actions
                .iter()
                .flat_map(|a| match &a.kind {
                    ActionKind::Rule { clauses } => clauses.as_slice(),
                    ActionKind::Move { .. } => &[],
                })
                .flat_map(|c| &c.effects)
                .filter(|e| e.p > 0.0)
        };
        if self.step_reward > 0.0 || effects().any(|e| !e.terminate && e.reward > 0.0) {
            return None;
        }
        let goal = self.goals.iter().map(|g| g.reward).fold(0.0, f64::max);
        let ends = effects()
            .filter(|e| e.terminate)
            .map(|e| e.reward + goal)
            .fold(f64::NEG_INFINITY, f64::max);
        Some(self.best_ending().max(ends).max(0.0))
    }
}
