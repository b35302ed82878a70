//! Lowering of the constructs that read other variables: comparisons
//! between variables (with `terms`), assignments from variables and
//! expressions, and moves with `into` rules (with `moves`).
//!
//! Each is lowered to guarded clauses whose effects assign constants, the
//! one form of a rule that every later stage reads (the exact model, the
//! sampler, the decision diagrams of discovery, the PRISM export). A clause
//! whose outcomes read variables is split into one clause per combination
//! of the values they read (a *case*), each guarded by the clause's guard
//! and that combination; cases the guard rules out on the values of the
//! case alone are dropped, and so are cases no state has (an encoded
//! object and one of its own variables, both read, disagreeing). The cases
//! of one clause are disjoint, so the lowered clauses of an action never
//! overlap where the written ones do not.

use std::collections::HashMap;

use miette::SourceSpan;

use super::terms::Term;
use super::{Lowerer, MAX_CASES};
use crate::check::expr::Env;
use crate::check::scope::Scope;
use crate::check::{group, quote_list};
use crate::diagnostics::Error;
use crate::model::{Clause, Cond, Effect, Placement, Value, VariableKind};
use crate::syntax::ast;

/// The most clauses all lowered constructs together may produce.
pub const MAX_LOWERED: u64 = 1 << 21;

/// The largest total weight ([`Cond::weight`]) of the guards all lowered
/// clauses together may have: 2^24 nodes, about 600 MiB at the limit.
/// Lowering counts each guard before it builds it, so a domain whose guards
/// would grow past it (a guard copied into every case of a clause that
/// cannot resolve it, many comparisons between variables) is refused
/// before its memory is taken.
pub const MAX_GUARD_WEIGHT: u64 = 1 << 24;

/// An assignment of an outcome before lowering.
#[derive(Clone, Debug)]
pub(super) enum PreAssign {
    /// Constant values: one pair, or an encoded object's whole code.
    Const(Vec<(usize, Value)>),
    /// `target := source`: the value of `source` with the same label.
    Copy {
        target: Term,
        source: Term,
        span: SourceSpan,
    },
    /// `var := EXPR` over range variables, clamped to `var`'s domain.
    Compute {
        var: usize,
        expr: ast::Expr,
        reads: Vec<usize>,
    },
}

/// An outcome before lowering; `reward` is the step's whole reward.
#[derive(Clone, Debug)]
pub(super) struct PreEffect {
    pub p: f64,
    pub assigns: Vec<PreAssign>,
    pub reward: f64,
    pub terminate: bool,
    pub span: SourceSpan,
}

/// One clause being split into cases: its guard, its outcomes, and the
/// operands they read (the dimensions of the cases).
struct Split<'c> {
    guard: &'c Cond,
    /// The weight of `guard`, counted once per case that copies it.
    guard_weight: u64,
    effects: &'c [PreEffect],
    dims: &'c [Term],
    span: SourceSpan,
}

/// What the cases of one clause share, built once per clause: the cost of a
/// case is then the size of its own outcomes, not of the domains or the
/// consts it reads.
struct CaseTables {
    /// Per copy `target := source`: the target's value with the label of
    /// each source value.
    copies: HashMap<(Term, Term), Vec<Option<u32>>>,
    /// The consts, where the variables a computed assignment reads are
    /// defined case by case.
    env: Option<Env>,
}

impl CaseTables {
    fn new(s: &Scope, effects: &[PreEffect]) -> CaseTables {
        let mut copies = HashMap::new();
        let mut computes = false;
        for a in effects.iter().flat_map(|e| &e.assigns) {
            match *a {
                PreAssign::Copy { target, source, .. } => {
                    copies.entry((target, source)).or_insert_with(|| {
                        let to = s.term_labels(target);
                        let index: HashMap<&str, u32> = to
                            .iter()
                            .enumerate()
                            .map(|(i, l)| (l.as_str(), i as u32))
                            .collect();
                        s.term_labels(source)
                            .iter()
                            .map(|l| index.get(l.as_str()).copied())
                            .collect()
                    });
                }
                PreAssign::Compute { .. } => computes = true,
                PreAssign::Const(_) => {}
            }
        }
        CaseTables {
            copies,
            env: computes.then(|| s.env.clone()),
        }
    }
}

impl Lowerer<'_> {
    /// Counts guards of total weight `w` about to be built; false (with the
    /// error, once, naming the statement at `span`) past
    /// [`MAX_GUARD_WEIGHT`].
    pub(super) fn count_guards(&mut self, w: u64, span: SourceSpan) -> bool {
        self.guard_weight = self.guard_weight.saturating_add(w);
        if self.guard_weight > MAX_GUARD_WEIGHT {
            if !self.guard_weight_reported {
                self.guard_weight_reported = true;
                self.errors.push(Error::TooManyCases {
                    what: "the conditions of the domain's lowered rules (nodes)".to_string(),
                    count: group(u128::from(self.guard_weight)),
                    limit: group(u128::from(MAX_GUARD_WEIGHT)),
                    span,
                });
            }
            return false;
        }
        true
    }

    /// Counts `n` more lowered clauses; false (with the error, once) past
    /// [`MAX_LOWERED`].
    pub(super) fn count_lowered(&mut self, n: u64, span: SourceSpan) -> bool {
        self.lowered = self.lowered.saturating_add(n);
        if self.lowered > MAX_LOWERED {
            if !self.lowered_reported {
                self.lowered_reported = true;
                self.errors.push(Error::TooManyCases {
                    what: "the domain's lowered rules".to_string(),
                    count: group(u128::from(self.lowered)),
                    limit: group(u128::from(MAX_LOWERED)),
                    span,
                });
            }
            return false;
        }
        true
    }

    /// The clauses of one written clause: `guard` with outcomes `effects`,
    /// split into one clause per case of the values the outcomes read.
    pub(super) fn expand(
        &mut self,
        guard: Cond,
        effects: Vec<PreEffect>,
        span: SourceSpan,
    ) -> Option<Vec<Clause>> {
        let dims = read_terms(&effects);
        let guard_weight = guard.weight();
        if dims.is_empty() {
            if !self.count_lowered(1, span) || !self.count_guards(guard_weight, span) {
                return None;
            }
            return Some(vec![constant_clause(guard, effects, span)]);
        }
        let s = self.scope;
        let sizes: Vec<u64> = dims.iter().map(|&t| s.term_size(t)).collect();
        let count = sizes
            .iter()
            .try_fold(1u64, |acc, &n| acc.checked_mul(n))
            .unwrap_or(u64::MAX);
        if count > MAX_CASES {
            let names: Vec<String> = dims.iter().map(|&t| s.term_name(t)).collect();
            self.errors.push(Error::TooManyCases {
                what: format!("reading {}", quote_list(&names)),
                count: group(u128::from(count)),
                limit: group(u128::from(MAX_CASES)),
                span,
            });
            return None;
        }
        let split = Split {
            guard: &guard,
            guard_weight,
            effects: &effects,
            dims: &dims,
            span,
        };
        let mut tables = CaseTables::new(s, &effects);
        let mut clauses = Vec::new();
        let mut combo = vec![0u32; dims.len()];
        let mut reported = false;
        loop {
            match self.case(&split, &mut tables, &combo, &mut reported) {
                Case::Clause(c) => clauses.push(c),
                Case::None => {}
                Case::OverBudget => return None,
            }
            if !next_combination(&mut combo, &sizes) {
                break;
            }
        }
        if reported {
            return None;
        }
        if !self.count_lowered(clauses.len() as u64, span) {
            return None;
        }
        Some(clauses)
    }

    /// The clause of one case, the operands taking the values `combo`:
    /// none when no state has the case, when the guard rules it out, or
    /// when an assignment fails (reported once per written clause).
    fn case(
        &mut self,
        split: &Split<'_>,
        tables: &mut CaseTables,
        combo: &[u32],
        reported: &mut bool,
    ) -> Case {
        let s = self.scope;
        let known: Vec<(Term, u32)> = split
            .dims
            .iter()
            .copied()
            .zip(combo.iter().copied())
            .collect();
        // A case that no state has (an object and one of its encoded
        // variables, both read, disagreeing) is dropped, unresolved.
        let holds = if s.consistent(&known) {
            s.eval3(split.guard, &known)
        } else {
            Some(false)
        };
        if holds == Some(false) {
            return Case::None;
        }
        let mut lowered = Vec::with_capacity(split.effects.len());
        let mut ok = true;
        for e in split.effects {
            let mut assign = Vec::new();
            for a in &e.assigns {
                match s.resolve(a, &known, tables) {
                    Ok(pairs) => assign.extend(pairs),
                    Err(err) => {
                        if !*reported {
                            self.errors.extend(err);
                            *reported = true;
                        }
                        ok = false;
                    }
                }
            }
            lowered.push(Effect {
                p: e.p,
                assign,
                reward: e.reward,
                terminate: e.terminate,
                span: e.span,
            });
        }
        if !ok {
            return Case::None;
        }
        // The case's own tests, and the guard where the case leaves it open.
        let copied = if holds == Some(true) {
            0
        } else {
            split.guard_weight
        };
        if !self.count_guards(known.len() as u64 + 1 + copied, split.span) {
            return Case::OverBudget;
        }
        let mut parts: Vec<Cond> = known.iter().map(|&(t, k)| s.term_is(t, k)).collect();
        if holds != Some(true) {
            parts.insert(0, split.guard.clone());
        }
        Case::Clause(Clause {
            guard: Cond::And(parts),
            effects: lowered,
            span: split.span,
        })
    }
}

impl Scope {
    /// The constant pairs of one assignment in a case.
    fn resolve(
        &self,
        a: &PreAssign,
        known: &[(Term, u32)],
        tables: &mut CaseTables,
    ) -> Result<Vec<(usize, Value)>, Vec<Error>> {
        let value_of = |t: Term| known.iter().find(|k| k.0 == t).map(|k| k.1);
        match a {
            PreAssign::Const(pairs) => Ok(pairs.clone()),
            PreAssign::Copy {
                target,
                source,
                span,
            } => {
                let k = value_of(*source).unwrap_or(0);
                let to = tables
                    .copies
                    .get(&(*target, *source))
                    .and_then(|m| m[k as usize]);
                match (to, *target) {
                    (Some(i), Term::Var(v)) => Ok(vec![(v, i)]),
                    (Some(i), Term::Object(o)) => Ok(self.place(o, i)),
                    (None, _) => {
                        let label = &self.term_labels(*source)[k as usize];
                        let (tn, sn) = (self.term_name(*target), self.term_name(*source));
                        let domain = match *target {
                            Term::Var(v) => self.describe_domain(v),
                            Term::Object(o) => format!(
                                "a cell of grid `{}`",
                                self.grids[self.objects[o].grid].name
                            ),
                        };
                        Err(vec![Error::ValueOutOfDomain {
                            var: tn,
                            value: label.clone(),
                            domain: format!(
                                "{domain}; guard the clause so that `{sn}` cannot be `{label}` here"
                            ),
                            span: *span,
                        }])
                    }
                }
            }
            PreAssign::Compute { var, expr, reads } => {
                let env = tables.env.get_or_insert_with(|| self.env.clone());
                for &r in reads {
                    let VariableKind::Range { lo } = self.vars[r].kind else {
                        continue;
                    };
                    let k = value_of(Term::Var(r)).unwrap_or(0);
                    env.define(
                        &self.vars[r].name,
                        Some((lo + i64::from(k)) as f64),
                        expr.span,
                    );
                }
                let v = env.int(expr)?;
                let VariableKind::Range { lo } = self.vars[*var].kind else {
                    return Ok(Vec::new());
                };
                let hi = lo + self.vars[*var].labels.len() as i64 - 1;
                Ok(vec![(*var, (v.clamp(lo, hi) - lo) as Value)])
            }
        }
    }

    /// Whether some state has the values of a case: an encoded object read
    /// whole and one of its variables read alone agree.
    fn consistent(&self, known: &[(Term, u32)]) -> bool {
        known.iter().all(|&(t, k)| {
            let Term::Object(o) = t else { return true };
            let Placement::Encoded { vars, codes } = &self.objects[o].placement else {
                return true;
            };
            vars.iter().zip(&codes[k as usize]).all(|(&v, &x)| {
                known
                    .iter()
                    .all(|&(u, value)| u != Term::Var(v) || value == x)
            })
        })
    }

    /// The value of `cond` where only the values in `known` are known:
    /// `None` when it depends on others.
    fn eval3(&self, cond: &Cond, known: &[(Term, u32)]) -> Option<bool> {
        let var_value = |var: usize| -> Option<Value> {
            for &(t, k) in known {
                match t {
                    Term::Var(v) if v == var => return Some(k),
                    Term::Object(o) => {
                        if let Placement::Encoded { vars, codes } = &self.objects[o].placement {
                            if let Some(i) = vars.iter().position(|&x| x == var) {
                                return Some(codes[k as usize][i]);
                            }
                        }
                    }
                    Term::Var(_) => {}
                }
            }
            None
        };
        match cond {
            Cond::True => Some(true),
            Cond::Cmp { var, op, value } => var_value(*var).map(|x| op.holds(x, *value)),
            Cond::In { var, values } => var_value(*var).map(|x| values.contains(&x)),
            Cond::At { object, cell } => {
                if let Some(&(_, k)) = known.iter().find(|k| k.0 == Term::Object(*object)) {
                    return Some(k == *cell);
                }
                match &self.objects[*object].placement {
                    Placement::CellVar { var } => var_value(*var).map(|x| x == *cell),
                    Placement::Encoded { vars, codes } => {
                        let code: Option<Vec<Value>> = vars.iter().map(|&v| var_value(v)).collect();
                        code.map(|c| c == codes[*cell as usize])
                    }
                }
            }
            Cond::And(parts) => {
                let mut all = Some(true);
                for p in parts {
                    match self.eval3(p, known) {
                        Some(false) => return Some(false),
                        None => all = None,
                        Some(true) => {}
                    }
                }
                all
            }
            Cond::Or(parts) => {
                let mut any = Some(false);
                for p in parts {
                    match self.eval3(p, known) {
                        Some(true) => return Some(true),
                        None => any = None,
                        Some(false) => {}
                    }
                }
                any
            }
            Cond::Not(inner) => self.eval3(inner, known).map(|b| !b),
        }
    }
}

/// What one case of a clause lowers to.
enum Case {
    Clause(Clause),
    /// No state has the case, the guard rules it out, or an assignment
    /// failed (reported).
    None,
    /// The guards would pass [`MAX_GUARD_WEIGHT`] (reported).
    OverBudget,
}

/// The operands the outcomes read, in the order first read.
fn read_terms(effects: &[PreEffect]) -> Vec<Term> {
    let mut dims: Vec<Term> = Vec::new();
    for e in effects {
        for a in &e.assigns {
            match a {
                PreAssign::Const(_) => {}
                PreAssign::Copy { source, .. } => {
                    if !dims.contains(source) {
                        dims.push(*source);
                    }
                }
                PreAssign::Compute { reads, .. } => {
                    for &v in reads {
                        if !dims.contains(&Term::Var(v)) {
                            dims.push(Term::Var(v));
                        }
                    }
                }
            }
        }
    }
    dims
}

/// The one clause of outcomes that read nothing.
fn constant_clause(guard: Cond, effects: Vec<PreEffect>, span: SourceSpan) -> Clause {
    let effects = effects
        .into_iter()
        .map(|e| Effect {
            p: e.p,
            assign: e
                .assigns
                .into_iter()
                .flat_map(|a| match a {
                    PreAssign::Const(pairs) => pairs,
                    _ => Vec::new(),
                })
                .collect(),
            reward: e.reward,
            terminate: e.terminate,
            span: e.span,
        })
        .collect();
    Clause {
        guard,
        effects,
        span,
    }
}

/// Steps `combo` to the next combination of values below `sizes`, the last
/// dimension fastest; false after the last.
fn next_combination(combo: &mut [u32], sizes: &[u64]) -> bool {
    for d in (0..combo.len()).rev() {
        combo[d] += 1;
        if u64::from(combo[d]) < sizes[d] {
            return true;
        }
        combo[d] = 0;
    }
    false
}
