//! The compiled model: lookup tables over a lowered [`Model`] that give the
//! exact outcome distribution of any (state, action) and a fast seeded
//! sampler with the same dynamics.
//!
//! Semantics, in the order they apply to one step from state `s` with `a`:
//! 1. A terminal state (one that satisfies a goal) is absorbing: its only
//!    outcome is `(1, none, 0, terminal)`. Episodes never act there.
//! 2. A move picks a direction (intended, or a slip), then follows the grid:
//!    into a cell, blocked (stay), or through a door (the episode ends with
//!    no next state). An object off the grid (an extra value) stays.
//! 3. A rule takes the clause whose guard holds (guards never overlap) and
//!    one of its effects; where no guard holds the action changes nothing.
//! 4. Every step earns the step reward, plus the effect's reward, plus the
//!    exit reward through a door, plus the reward of the first goal the next
//!    state satisfies, which also ends the episode.
//! 5. Outcomes with the same `(next, reward, terminal)` are merged.

use rand::Rng;

use super::space::{Packed, Space, State};
use super::types::{ActionKind, Dir, Model, Placement, Slip, Step, Value, VariableKind};

/// One outcome of a (state, action) pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub p: f64,
    /// The next state, or `None` when the episode ends outside the state
    /// space (through a door, or from an absorbing terminal state).
    pub next: Option<State>,
    pub reward: f64,
    pub terminal: bool,
}

/// One sampled step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    pub next: Option<State>,
    pub reward: f64,
    pub terminal: bool,
}

/// The default limit on states a command may enumerate.
pub const DEFAULT_STATE_LIMIT: u64 = 20_000_000;

/// A state-space limit was exceeded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LimitExceeded {
    pub size: u128,
    pub limit: u64,
}

/// Per-object lookup tables.
#[derive(Clone, Debug)]
enum Locator {
    /// The cell is the value of `var` when below `cells`.
    Var { var: usize, cells: u32 },
    /// The cell is `cell_of[sub-index]` over the product of `vars`.
    Table {
        vars: Vec<usize>,
        sub_stride: Vec<u64>,
        cell_of: Vec<u32>,
        codes: Vec<Vec<Value>>,
    },
}

/// A move action, compiled: up to four directions with their probabilities.
#[derive(Clone, Debug)]
struct MoveTable {
    object: usize,
    grid: usize,
    /// `(cumulative probability, direction or None for stay)`.
    choices: Vec<(f64, Option<Dir>)>,
}

/// A compiled domain.
#[derive(Clone, Debug)]
pub struct Compiled {
    pub model: Model,
    pub space: Space,
    locators: Vec<Locator>,
    moves: Vec<Option<MoveTable>>,
}

const NO_CELL: u32 = u32::MAX;

impl Compiled {
    /// Build the lookup tables of `model`.
    pub fn new(model: Model) -> Compiled {
        let space = Space::new(&model);
        let locators = model
            .objects
            .iter()
            .map(|obj| match &obj.placement {
                Placement::CellVar { var } => Locator::Var {
                    var: *var,
                    cells: model.grids[obj.grid].cells(),
                },
                Placement::Encoded { vars, codes } => {
                    let radix: Vec<u64> =
                        vars.iter().map(|&v| model.vars[v].labels.len() as u64).collect();
                    let sub = Space::from_radix(radix);
                    let sub_stride = (0..vars.len()).map(|k| sub.stride(k)).collect();
                    let mut cell_of = vec![NO_CELL; sub.len() as usize];
                    for (cell, code) in codes.iter().enumerate() {
                        cell_of[sub.encode(code) as usize] = cell as u32;
                    }
                    Locator::Table {
                        vars: vars.clone(),
                        sub_stride,
                        cell_of,
                        codes: codes.clone(),
                    }
                }
            })
            .collect();
        let moves = model
            .actions
            .iter()
            .map(|a| match a.kind {
                ActionKind::Move { object, dir, slip } => {
                    let mut probs: Vec<(f64, Option<Dir>)> = Vec::new();
                    match slip {
                        Slip::None => probs.push((1.0, Some(dir))),
                        Slip::Stay(p) => {
                            probs.push((1.0 - p, Some(dir)));
                            probs.push((p, None));
                        }
                        Slip::Others(p) => {
                            probs.push((1.0 - p, Some(dir)));
                            for d in Dir::ALL.into_iter().filter(|&d| d != dir) {
                                probs.push((p / 3.0, Some(d)));
                            }
                        }
                    }
                    probs.retain(|&(p, _)| p > 0.0);
                    let mut acc = 0.0;
                    let choices = probs
                        .into_iter()
                        .map(|(p, d)| {
                            acc += p;
                            (acc, d)
                        })
                        .collect();
                    Some(MoveTable {
                        object,
                        grid: model.objects[object].grid,
                        choices,
                    })
                }
                ActionKind::Rule { .. } => None,
            })
            .collect();
        Compiled {
            model,
            space,
            locators,
            moves,
        }
    }

    /// Number of primitive actions.
    pub fn num_actions(&self) -> usize {
        self.model.actions.len()
    }

    /// Number of variables.
    pub fn num_vars(&self) -> usize {
        self.model.vars.len()
    }

    /// The cell of object `o` in `state`, if it is on its grid.
    #[inline]
    pub fn cell(&self, o: usize, state: State) -> Option<u32> {
        match &self.locators[o] {
            Locator::Var { var, cells } => {
                let v = self.space.get(state, *var);
                (v < *cells).then_some(v)
            }
            Locator::Table {
                vars,
                sub_stride,
                cell_of,
                ..
            } => {
                let mut idx = 0u64;
                for (k, &var) in vars.iter().enumerate() {
                    idx += self.space.get(state, var) as u64 * sub_stride[k];
                }
                let c = cell_of[idx as usize];
                (c != NO_CELL).then_some(c)
            }
        }
    }

    /// `state` with object `o` moved to `cell`.
    #[inline]
    pub fn place(&self, o: usize, state: State, cell: u32) -> State {
        match &self.locators[o] {
            Locator::Var { var, .. } => self.space.set(state, *var, cell),
            Locator::Table { vars, codes, .. } => {
                let mut s = state;
                for (k, &var) in vars.iter().enumerate() {
                    s = self.space.set(s, var, codes[cell as usize][k]);
                }
                s
            }
        }
    }

    /// Whether `state` is valid: every encoded object is on a cell.
    pub fn is_valid(&self, state: State) -> bool {
        self.locators.iter().enumerate().all(|(o, loc)| match loc {
            Locator::Var { .. } => true,
            Locator::Table { .. } => self.cell(o, state).is_some(),
        })
    }

    /// The goal `state` satisfies first, if any.
    #[inline]
    pub fn goal_of(&self, state: State) -> Option<usize> {
        let view = Packed {
            space: &self.space,
            state,
        };
        self.model
            .goals
            .iter()
            .position(|g| g.cond.eval(&self.model, &view))
    }

    /// Whether `state` is terminal (satisfies a goal).
    #[inline]
    pub fn is_terminal(&self, state: State) -> bool {
        self.goal_of(state).is_some()
    }

    /// The outcome of landing in `next` after a step that earned `reward`
    /// and may already have ended the episode.
    #[inline]
    fn land(&self, next: State, reward: f64, terminate: bool) -> Transition {
        match self.goal_of(next) {
            Some(g) => Transition {
                next: Some(next),
                reward: reward + self.model.goals[g].reward,
                terminal: true,
            },
            None => Transition {
                next: Some(next),
                reward,
                terminal: terminate,
            },
        }
    }

    /// The result of moving object `o` in direction `dir` (or staying).
    #[inline]
    fn move_result(&self, mv: &MoveTable, state: State, dir: Option<Dir>) -> Transition {
        let step = self.model.step_reward;
        let Some(dir) = dir else {
            return self.land(state, step, false);
        };
        let Some(cell) = self.cell(mv.object, state) else {
            return self.land(state, step, false);
        };
        match self.model.grids[mv.grid].steps[cell as usize][dir.index()] {
            Step::Cell(c) => self.land(self.place(mv.object, state, c), step, false),
            Step::Blocked => self.land(state, step, false),
            Step::Door => Transition {
                next: None,
                reward: step + self.model.exit_reward,
                terminal: true,
            },
        }
    }

    /// The clause of rule `clauses` that holds in `state`.
    fn clause_index(&self, action: usize, state: State) -> Option<usize> {
        let ActionKind::Rule { clauses } = &self.model.actions[action].kind else {
            return None;
        };
        let view = Packed {
            space: &self.space,
            state,
        };
        clauses.iter().position(|c| c.guard.eval(&self.model, &view))
    }

    /// Apply effect `e` of clause `c` of rule `action`.
    fn effect_result(&self, action: usize, c: usize, e: usize, state: State) -> Transition {
        let ActionKind::Rule { clauses } = &self.model.actions[action].kind else {
            unreachable!("effect_result is only called on rules")
        };
        let eff = &clauses[c].effects[e];
        let mut next = state;
        for &(var, value) in &eff.assign {
            next = self.space.set(next, var, value);
        }
        self.land(next, self.model.step_reward + eff.reward, eff.terminate)
    }

    /// The exact, merged outcome distribution of `action` in `state`, into
    /// `out` (cleared first).
    pub fn outcomes_into(&self, state: State, action: usize, out: &mut Vec<Outcome>) {
        out.clear();
        if self.is_terminal(state) {
            out.push(Outcome {
                p: 1.0,
                next: None,
                reward: 0.0,
                terminal: true,
            });
            return;
        }
        let mut push = |p: f64, t: Transition| {
            if let Some(o) = out
                .iter_mut()
                .find(|o| o.next == t.next && o.reward == t.reward && o.terminal == t.terminal)
            {
                o.p += p;
            } else {
                out.push(Outcome {
                    p,
                    next: t.next,
                    reward: t.reward,
                    terminal: t.terminal,
                });
            }
        };
        if let Some(mv) = &self.moves[action] {
            let mut prev = 0.0;
            for &(acc, dir) in &mv.choices {
                push(acc - prev, self.move_result(mv, state, dir));
                prev = acc;
            }
            return;
        }
        match self.clause_index(action, state) {
            None => push(1.0, self.land(state, self.model.step_reward, false)),
            Some(c) => {
                let ActionKind::Rule { clauses } = &self.model.actions[action].kind else {
                    unreachable!("only rules have clauses")
                };
                for (e, eff) in clauses[c].effects.iter().enumerate() {
                    if eff.p > 0.0 {
                        push(eff.p, self.effect_result(action, c, e, state));
                    }
                }
            }
        }
    }

    /// The exact, merged outcome distribution of `action` in `state`.
    pub fn outcomes(&self, state: State, action: usize) -> Vec<Outcome> {
        let mut out = Vec::with_capacity(4);
        self.outcomes_into(state, action, &mut out);
        out
    }

    /// Sample one step of `action` from non-terminal `state`.
    #[inline]
    pub fn step<R: Rng + ?Sized>(&self, state: State, action: usize, rng: &mut R) -> Transition {
        let u: f64 = rng.gen();
        if let Some(mv) = &self.moves[action] {
            let dir = mv
                .choices
                .iter()
                .find(|&&(acc, _)| u < acc)
                .or(mv.choices.last())
                .map(|&(_, d)| d)
                .unwrap_or(None);
            return self.move_result(mv, state, dir);
        }
        match self.clause_index(action, state) {
            None => self.land(state, self.model.step_reward, false),
            Some(c) => {
                let ActionKind::Rule { clauses } = &self.model.actions[action].kind else {
                    unreachable!("only rules have clauses")
                };
                let effects = &clauses[c].effects;
                let mut acc = 0.0;
                let mut chosen = effects.len() - 1;
                for (e, eff) in effects.iter().enumerate() {
                    acc += eff.p;
                    if u < acc {
                        chosen = e;
                        break;
                    }
                }
                self.effect_result(action, c, chosen, state)
            }
        }
    }

    /// Fail if the full product is larger than `limit`.
    pub fn check_limit(&self, limit: u64) -> Result<(), LimitExceeded> {
        if self.space.len() > limit as u128 {
            Err(LimitExceeded {
                size: self.space.len(),
                limit,
            })
        } else {
            Ok(())
        }
    }

    /// Every valid state, in increasing index (mixed-radix) order.
    pub fn valid_states(&self, limit: u64) -> Result<Vec<State>, LimitExceeded> {
        self.check_limit(limit)?;
        let n = self.space.len() as u64;
        Ok((0..n).filter(|&s| self.is_valid(s)).collect())
    }

    /// The start distribution: uniform over the valid non-terminal states that
    /// satisfy the start condition, as `(state, probability)`.
    pub fn start_states(&self, limit: u64) -> Result<Vec<(State, f64)>, LimitExceeded> {
        let states: Vec<State> = self
            .valid_states(limit)?
            .into_iter()
            .filter(|&s| !self.is_terminal(s) && self.starts_in(s))
            .collect();
        let p = 1.0 / states.len().max(1) as f64;
        Ok(states.into_iter().map(|s| (s, p)).collect())
    }

    /// Whether `state` satisfies the start condition.
    pub fn starts_in(&self, state: State) -> bool {
        let view = Packed {
            space: &self.space,
            state,
        };
        self.model.start.cond.eval(&self.model, &view)
    }

    /// Draw a state from the start distribution without enumerating: by
    /// rejection over the product, which needs no table.
    pub fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<State> {
        self.sample_where(rng, |s| self.starts_in(s))
    }

    /// Draw a valid non-terminal state uniformly at random, by rejection.
    pub fn sample_any<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<State> {
        self.sample_where(rng, |_| true)
    }

    fn sample_where<R: Rng + ?Sized>(&self, rng: &mut R, keep: impl Fn(State) -> bool) -> Option<State> {
        let n = u64::try_from(self.space.len()).ok()?;
        if n == 0 {
            return None;
        }
        // A fixed start pins every variable: find it directly.
        if let Some(s) = self.pinned_start() {
            return keep(s).then_some(s);
        }
        for _ in 0..1_000_000 {
            let s = rng.gen_range(0..n);
            if self.is_valid(s) && !self.is_terminal(s) && keep(s) {
                return Some(s);
            }
        }
        None
    }

    /// The single start state when the start condition pins every variable
    /// with equalities (or objects with cells).
    pub fn pinned_start(&self) -> Option<State> {
        use super::types::{CmpOp, Cond};
        let mut vals: Vec<Option<Value>> = vec![None; self.num_vars()];
        fn collect(c: &Cond, vals: &mut Vec<Option<Value>>, cc: &Compiled) -> bool {
            match c {
                Cond::Cmp {
                    var,
                    op: CmpOp::Eq,
                    value,
                } => {
                    vals[*var] = Some(*value);
                    true
                }
                Cond::At { object, cell } => match &cc.model.objects[*object].placement {
                    Placement::CellVar { var } => {
                        vals[*var] = Some(*cell);
                        true
                    }
                    Placement::Encoded { vars, codes } => {
                        for (k, &v) in vars.iter().enumerate() {
                            vals[v] = Some(codes[*cell as usize][k]);
                        }
                        true
                    }
                },
                Cond::And(cs) => cs.iter().all(|c| collect(c, vals, cc)),
                _ => false,
            }
        }
        if !collect(&self.model.start.cond, &mut vals, self) {
            return None;
        }
        let values: Option<Vec<Value>> = vals.into_iter().collect();
        let s = self.space.encode(&values?);
        (self.is_valid(s) && self.starts_in(s)).then_some(s)
    }

    /// A readable rendering of a state: `(x=2, y=9)`.
    pub fn show(&self, state: State) -> String {
        let parts: Vec<String> = (0..self.num_vars())
            .map(|i| {
                format!(
                    "{}={}",
                    self.model.vars[i].name,
                    self.model.label(i, self.space.get(state, i))
                )
            })
            .collect();
        format!("({})", parts.join(", "))
    }

    /// The number of cells of a cell variable, or `None` for other kinds.
    pub fn cell_count(&self, var: usize) -> Option<u32> {
        match self.model.vars[var].kind {
            VariableKind::Cell { grid, .. } => Some(self.model.grids[grid].cells()),
            _ => None,
        }
    }
}
