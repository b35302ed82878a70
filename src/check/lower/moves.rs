//! `move OBJECT, …: DIRS [slip …] [into CELLS [when COND]: OUTCOMES | blocked]`:
//! one move action per object and direction, with its slip. A move with
//! `into` rules is lowered here to guarded clauses: per cell the object can
//! stand on, and per truth value of the guards of the rules its slips can
//! reach, one clause whose outcomes are the plain moves, the blocked ones
//! and the rules' outcomes.

use std::collections::HashMap;

use miette::SourceSpan;

use super::rules::{PreAssign, PreEffect};
use super::{lower_dir, Lowerer};
use crate::check::scope::NameKind;
use crate::check::{group, quote_list};
use crate::diagnostics::Error;
use crate::model::{ActionKind, Clause, Cond, Dir, Slip, Step, Value, VariableKind};
use crate::syntax::ast;

/// A move's `into` rule, resolved for one object.
pub(super) struct EntryRule {
    /// The cells of the object's grid a move into which the rule applies
    /// to, sorted, each once.
    pub cells: Vec<u32>,
    /// Tested on the state before the move.
    pub guard: Cond,
    /// `None` for `blocked`.
    pub body: Option<Vec<PreEffect>>,
    pub span: SourceSpan,
}

/// Per cell some rule names: those rules, in order.
fn rules_by_cell(rules: &[EntryRule]) -> HashMap<u32, Vec<usize>> {
    let mut by_cell: HashMap<u32, Vec<usize>> = HashMap::new();
    for (r, rule) in rules.iter().enumerate() {
        for &c in &rule.cells {
            by_cell.entry(c).or_default().push(r);
        }
    }
    by_cell
}

/// A move of one object in one direction with `into` rules, being lowered.
struct IntoMove<'r> {
    object: usize,
    dir: Dir,
    /// Where the slip sends the object, with what probability.
    choices: Vec<(f64, Option<Dir>)>,
    /// `unless blocked`: the span of the words, if the move has them.
    unless_blocked: Option<SourceSpan>,
    /// The step reward.
    step: f64,
    rules: &'r [EntryRule],
    /// Per cell some rule names: those rules, in order.
    by_cell: &'r HashMap<u32, Vec<usize>>,
    span: SourceSpan,
}

impl IntoMove<'_> {
    /// The rules that apply to a move into cell `t`, in order.
    fn rules_into(&self, t: u32) -> &[usize] {
        self.by_cell.get(&t).map_or(&[], Vec::as_slice)
    }
}

/// From one cell: where each choice leads, and the rules they reach.
struct FromCell {
    cell: u32,
    targets: Vec<(f64, Step)>,
    /// The rules some choice lands in.
    relevant: Vec<usize>,
    /// The relevant rules whose guard is not always true: they split the
    /// cell.
    split: Vec<usize>,
}

impl FromCell {
    /// Where a choice leaves the object: a blocked move leaves it on its own
    /// cell, where a rule applies as well.
    fn landing(&self, to: Step) -> Option<u32> {
        match to {
            Step::Cell(t) => Some(t),
            Step::Blocked => Some(self.cell),
            Step::Door => None,
        }
    }
}

impl Lowerer<'_> {
    pub(super) fn move_decl(&mut self, m: &ast::MoveDecl) {
        let slip = self.slip(m.slip.as_ref());
        let objects = self.move_objects(m);
        let dirs = self.move_dirs(m);
        let Some(slip) = slip else { return };
        let single = m.objects.len() == 1;
        for &(object, obj_name) in &objects {
            let rules = if m.into.is_empty() {
                Vec::new()
            } else {
                match self.entry_rules(object, &m.into) {
                    Some(r) => r,
                    None => continue,
                }
            };
            let by_cell = rules_by_cell(&rules);
            for d in &dirs {
                let name = if single {
                    d.word.clone()
                } else {
                    format!("{}_{}", obj_name.name, d.word)
                };
                let dir = lower_dir(d.dir);
                if rules.is_empty() && m.unless_blocked.is_none() {
                    self.add_action(&name, d.span, ActionKind::Move { object, dir, slip });
                    continue;
                }
                // A move with `into` rules or `unless blocked` is lowered to
                // guarded clauses.
                let mv = IntoMove {
                    object,
                    dir,
                    choices: slip.choices(dir),
                    unless_blocked: m.unless_blocked,
                    step: self.step(),
                    rules: &rules,
                    by_cell: &by_cell,
                    span: m.span,
                };
                if let Some(clauses) = self.move_clauses(&mv) {
                    self.out
                        .guard_spans
                        .entry(name.clone())
                        .or_insert_with(|| vec![d.span; clauses.len()]);
                    self.add_action(&name, d.span, ActionKind::Rule { clauses });
                }
            }
        }
    }

    /// The objects a move statement names; a name that is no object is
    /// reported, and left out.
    fn move_objects<'m>(&mut self, m: &'m ast::MoveDecl) -> Vec<(usize, &'m ast::Ident)> {
        let s = self.scope;
        let mut objects = Vec::new();
        for name in &m.objects {
            if let Some(&o) = s.object_index.get(&name.name) {
                objects.push((o, name));
                continue;
            }
            let what = match s.names.get(&name.name) {
                Some((NameKind::Var, _)) => match s.var_index.get(&name.name) {
                    Some(&v) => match s.vars[v].kind {
                        VariableKind::Range { .. } => {
                            "a range variable (encode it in an `object`)".to_string()
                        }
                        _ => format!(
                            "a variable with named values ({})",
                            quote_list(&s.vars[v].labels)
                        ),
                    },
                    None => "a variable".to_string(),
                },
                // An object whose declaration failed was reported.
                Some((NameKind::Object, _)) => continue,
                Some((kind, _)) => kind.describe().to_string(),
                None => {
                    let names: Vec<String> = s.object_index.keys().cloned().collect();
                    self.errors.push(s.unknown(
                        "object",
                        name,
                        names.iter(),
                        "declare it with `object NAME on GRID : …` or `var NAME : GRID`",
                    ));
                    continue;
                }
            };
            self.errors.push(Error::MoveNonObject {
                name: name.name.clone(),
                what,
                span: name.span,
            });
        }
        objects
    }

    /// The directions of a move statement, each once.
    fn move_dirs<'m>(&mut self, m: &'m ast::MoveDecl) -> Vec<&'m ast::DirWord> {
        let mut seen: Vec<(ast::Dir, SourceSpan)> = Vec::new();
        let mut dirs = Vec::new();
        for d in &m.dirs {
            if let Some(&(_, first)) = seen.iter().find(|(dir, _)| *dir == d.dir) {
                self.errors.push(Error::RepeatedInList {
                    name: format!("{:?}", d.dir).to_lowercase(),
                    list: "move".to_string(),
                    span: d.span,
                    first,
                });
                continue;
            }
            seen.push((d.dir, d.span));
            dirs.push(d);
        }
        dirs
    }

    /// The slip of a move statement.
    fn slip(&mut self, decl: Option<&ast::SlipDecl>) -> Option<Slip> {
        match decl {
            None | Some(ast::SlipDecl::None(_)) => Some(Slip::NONE),
            Some(ast::SlipDecl::Others(p)) => self.probability(p).map(Slip::others),
            Some(ast::SlipDecl::Sideways(p)) => self.probability(p).map(Slip::sideways),
            Some(ast::SlipDecl::Relative(parts)) => self.relative_slip(parts),
        }
    }

    /// `slip forward P, left P, …`: the forward share is what the others
    /// leave, unless it is named.
    fn relative_slip(&mut self, parts: &[ast::RelSlip]) -> Option<Slip> {
        let mut slip = Slip {
            forward: 0.0,
            ..Slip::NONE
        };
        let mut seen: Vec<(ast::RelDir, SourceSpan)> = Vec::new();
        let mut ok = true;
        for part in parts {
            if let Some(&(_, first)) = seen.iter().find(|(d, _)| *d == part.dir) {
                self.errors.push(Error::RepeatedInList {
                    name: format!("{:?}", part.dir).to_lowercase(),
                    list: "slip".to_string(),
                    span: part.span,
                    first,
                });
                ok = false;
                continue;
            }
            seen.push((part.dir, part.span));
            let Some(p) = self.probability(&part.p) else {
                ok = false;
                continue;
            };
            let slot = match part.dir {
                ast::RelDir::Forward => &mut slip.forward,
                ast::RelDir::Left => &mut slip.left,
                ast::RelDir::Right => &mut slip.right,
                ast::RelDir::Back => &mut slip.back,
                ast::RelDir::Stay => &mut slip.stay,
            };
            *slot = p;
        }
        if !ok {
            return None;
        }
        let named_forward = seen.iter().any(|(d, _)| *d == ast::RelDir::Forward);
        let others = slip.left + slip.right + slip.back + slip.stay;
        if !named_forward {
            slip.forward = 1.0 - others;
        }
        let sum = slip.forward + others;
        if (sum - 1.0).abs() > 1e-9 || slip.forward < -1e-9 {
            let (first, last) = (parts[0].span, parts[parts.len() - 1].span);
            let end = last.offset() + last.len();
            self.errors.push(Error::SlipSum {
                sum: if named_forward { sum } else { others },
                span: SourceSpan::from((first.offset(), end - first.offset())),
            });
            return None;
        }
        slip.forward = slip.forward.max(0.0);
        Some(slip)
    }

    /// The `into` rules of a move statement, for one object.
    fn entry_rules(&mut self, object: usize, rules: &[ast::IntoRule]) -> Option<Vec<EntryRule>> {
        let mut out = Vec::new();
        let mut ok = true;
        for r in rules {
            let mut inset = Vec::new();
            for v in &r.cells {
                match self.cells_of(object, v, true) {
                    Some(cs) => inset.extend(cs),
                    None => ok = false,
                }
            }
            inset.sort_unstable();
            inset.dedup();
            // The cells the rules name, counted against the domain's budget
            // of lowered conditions: the index of the cells by rule grows
            // with them.
            if !self.count_guards(inset.len() as u64, r.span) {
                return None;
            }
            let guard = match &r.guard {
                Some(g) => self.cond(g),
                None => Some(Cond::True),
            };
            let body = match &r.body {
                ast::IntoBody::Blocked(_) => Some(None),
                ast::IntoBody::Outcomes(outs) => self.pre_effects("into", r.span, outs).map(Some),
            };
            match (guard, body) {
                (Some(guard), Some(body)) => out.push(EntryRule {
                    cells: inset,
                    guard,
                    body,
                    span: r.span,
                }),
                _ => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// The clauses of a move with `into` rules or `unless blocked`: per
    /// cell the object can stand on, and per truth value of the guards of
    /// the rules its slips can reach, one clause whose outcomes are the
    /// plain moves, the blocked ones and the rules' outcomes.
    fn move_clauses(&mut self, mv: &IntoMove<'_>) -> Option<Vec<Clause>> {
        let (object, rules, span) = (mv.object, mv.rules, mv.span);
        let cells = self.scope.grids[self.scope.objects[object].grid].cells();
        // At least one clause per cell: refuse before building any when
        // they cannot fit the domain's total.
        if self.lowered.saturating_add(u64::from(cells)) > super::rules::MAX_LOWERED {
            self.count_lowered(u64::from(cells), span);
            return None;
        }
        let mut clauses = Vec::new();
        let mut ok = true;
        for c in 0..cells {
            let from = self.leaving(mv, c);
            if from.split.len() > 16 {
                self.errors.push(Error::TooManyCases {
                    what: "the `into` rules a move can reach from one cell".to_string(),
                    count: group(1u128 << from.split.len()),
                    limit: group(1u128 << 16),
                    span,
                });
                return None;
            }
            for signs in 0u32..(1u32 << from.split.len()) {
                let effects = self.entry_effects(mv, &from, signs, &mut ok);
                if !ok {
                    continue;
                }
                let mut parts = vec![Cond::At { object, cell: c }];
                for (i, &r) in from.split.iter().enumerate() {
                    let guard = rules[r].guard.clone();
                    parts.push(if signs >> i & 1 == 1 {
                        guard
                    } else {
                        Cond::Not(Box::new(guard))
                    });
                }
                let guard = Cond::And(parts);
                clauses.extend(self.expand(guard, effects, span)?);
            }
        }
        ok.then_some(clauses)
    }

    /// Where the choices of a move lead from cell `c`, and the rules they
    /// reach.
    fn leaving(&self, mv: &IntoMove<'_>, c: u32) -> FromCell {
        let g = self.scope.objects[mv.object].grid;
        let steps = self.scope.grids[g].steps[c as usize];
        // `unless blocked`: a blocked intended move stays, without slipping.
        let held = mv.unless_blocked.is_some() && steps[mv.dir.index()] == Step::Blocked;
        let mut from = FromCell {
            cell: c,
            targets: if held {
                vec![(1.0, Step::Blocked)]
            } else {
                mv.choices
                    .iter()
                    .map(|&(p, d)| (p, d.map_or(Step::Blocked, |d| steps[d.index()])))
                    .collect()
            },
            relevant: Vec::new(),
            split: Vec::new(),
        };
        let mut relevant: Vec<usize> = from
            .targets
            .iter()
            .filter_map(|&(_, t)| from.landing(t))
            .flat_map(|t| mv.rules_into(t).iter().copied())
            .collect();
        relevant.sort_unstable();
        relevant.dedup();
        from.relevant = relevant;
        // Only rules whose guard is not always true split the cell.
        from.split = from
            .relevant
            .iter()
            .copied()
            .filter(|&r| !matches!(mv.rules[r].guard, Cond::True))
            .collect();
        from
    }

    /// The outcomes of a move from one cell where the splitting rules whose
    /// bit is set in `signs` hold; a choice through a door is an error
    /// (reported once, then `ok` is false).
    fn entry_effects(
        &mut self,
        mv: &IntoMove<'_>,
        from: &FromCell,
        signs: u32,
        ok: &mut bool,
    ) -> Vec<PreEffect> {
        let on = |r: usize| match from.split.iter().position(|&x| x == r) {
            Some(i) => signs >> i & 1 == 1,
            None => true,
        };
        let (rules, step, span) = (mv.rules, mv.step, mv.span);
        let mut effects: Vec<PreEffect> = Vec::new();
        for &(p, to) in &from.targets {
            if to == Step::Door {
                if *ok {
                    self.report_door(mv);
                }
                *ok = false;
                continue;
            }
            let t = from.landing(to).unwrap_or(from.cell);
            let rule = mv.rules_into(t).iter().copied().find(|&r| on(r));
            let moved = self.scope.place(mv.object, t);
            match rule.map(|r| &rules[r].body) {
                None if to == Step::Blocked => add(&mut effects, stay(p, step, span)),
                None => add(
                    &mut effects,
                    PreEffect {
                        p,
                        assigns: vec![PreAssign::Const(moved)],
                        reward: step,
                        terminate: false,
                        span,
                    },
                ),
                Some(None) => add(&mut effects, stay(p, step, span)),
                Some(Some(outs)) => {
                    for o in outs {
                        let mut assigns = vec![PreAssign::Const(moved.clone())];
                        assigns.extend(o.assigns.iter().cloned());
                        add(
                            &mut effects,
                            PreEffect {
                                p: p * o.p,
                                assigns,
                                reward: o.reward,
                                terminate: o.terminate,
                                span: o.span,
                            },
                        );
                    }
                }
            }
        }
        effects
    }

    /// A move with `into` rules or `unless blocked` whose slip can leave
    /// the grid by a door.
    fn report_door(&mut self, mv: &IntoMove<'_>) {
        let grid = &self.scope.grids[self.scope.objects[mv.object].grid];
        let doors = grid
            .steps
            .iter()
            .flatten()
            .filter(|s| **s == Step::Door)
            .count();
        let (what, label, span) = match (mv.rules.first(), mv.unless_blocked) {
            (Some(r), _) => ("`into` rules", "a rule of a move", r.span),
            (None, Some(s)) => ("`unless blocked` slips", "a slip", s),
            (None, None) => ("`into` rules", "a move", mv.span),
        };
        self.errors.push(Error::IntoDoor {
            what: what.to_string(),
            grid: grid.name.clone(),
            doors: format!("{doors} door{}", if doors == 1 { "" } else { "s" }),
            span,
            label: label.to_string(),
        });
    }
}

/// Adds an outcome; choices with the same plain result are one outcome.
fn add(effects: &mut Vec<PreEffect>, e: PreEffect) {
    let plain = |x: &PreEffect| {
        x.assigns.len() <= 1 && x.assigns.iter().all(|a| matches!(a, PreAssign::Const(_)))
    };
    if plain(&e) {
        if let Some(same) = effects.iter_mut().find(|x| {
            plain(x)
                && x.reward == e.reward
                && x.terminate == e.terminate
                && consts(&x.assigns) == consts(&e.assigns)
        }) {
            same.p += e.p;
            return;
        }
    }
    effects.push(e);
}

/// Staying put with probability `p`.
fn stay(p: f64, reward: f64, span: SourceSpan) -> PreEffect {
    PreEffect {
        p,
        assigns: Vec::new(),
        reward,
        terminate: false,
        span,
    }
}

/// The constant pairs of a list of assignments.
fn consts(assigns: &[PreAssign]) -> Vec<(usize, Value)> {
    assigns
        .iter()
        .flat_map(|a| match a {
            PreAssign::Const(pairs) => pairs.clone(),
            _ => Vec::new(),
        })
        .collect()
}
