//! Discovery from the rules: the exact pass's evidence (spec §3–§4),
//! computed from the compiled rules without enumerating the joint space.
//!
//! The questions are asked of the symbolic model ([`crate::symbolic::Rules`]:
//! the rules as decision diagrams over per-object factors).
//!
//! **Questions asked.** Every fact the exact pass finds by reading states is
//! an existence question over the valid non-terminal states `NT = valid ∧
//! ¬goal`, answered by a BDD:
//! - a pair `(v, a)` of variable `i` is seen when `NT ∧ s^i = v` holds
//!   somewhere;
//! - an outcome of `a` occurs at `s^i = v` without ending the episode when
//!   `NT ∧ case ∧ s^i = v ∧ ¬goal(next)` holds somewhere, and ends it when
//!   `… ∧ goal(next)` does, where `case` is the condition under which `a`
//!   produces that outcome (the object's cell for a move, a clause's guard
//!   and the assigned variables' current values for a rule), and
//!   `goal(next)` is the goal with the changed factors fixed to their new
//!   values;
//! - a pair is stationary when every case that holds somewhere at `s^i = v`
//!   gives `s^i` the same next-value distribution. Rewards and termination
//!   never change that distribution (spec §3), so the cases of the action
//!   alone decide it.
//!
//! **Cost.** A move is read once per cell of its object, not per state: the
//! goal restricted to a cell depends only on which of the goal's atoms the
//! cell satisfies (its *signature*), so each distinct signature costs one
//! restriction and each distinct pair of signatures one pair of queries. A
//! rule costs a few queries per clause, effect and combination of which
//! assigned variables actually change. Projections onto each variable read
//! a BDD's paths, so they cost what the answer holds.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use biodivine_lib_bdd::Bdd;
use smallvec::SmallVec;

use super::evidence::{ChangedSet, Evidence, PairEvidence, LEFT};
use super::Discovery;
use crate::context::Context;
use crate::error::Error;
use crate::model::{ActionKind, Compiled, Effect, Step, Value};
use crate::numeric::same_dist;
use crate::symbolic::{add_mass, cases, Dist, Rules};

/// Current values an effect changes alike: the set, the changed variables,
/// the new factor value (`None` when the new code names no cell).
type Group = (Bdd, u64, Option<u32>);

/// A combination of groups being extended: depth, condition, changed
/// variables, and the factor values fixed so far.
type Partial = (usize, Bdd, u64, Vec<(usize, u32)>);

/// Per variable, the values a set of states takes.
type VarValues = Vec<Vec<Value>>;

/// Discovery from the rules: the questions of the exact pass, asked of
/// the symbolic model.
struct FromRules<'r, 'a> {
    rules: &'r Rules<'a>,
    ctx: &'r Context<'r>,
}

impl FromRules<'_, '_> {
    /// Exact evidence for every variable, from the rules (spec §3).
    fn evidence(&self) -> Result<Evidence, Error> {
        let cm = self.rules.compiled();
        let per_pair = std::mem::size_of::<PairEvidence>() + std::mem::size_of::<Option<Dist>>();
        self.ctx.reserve(
            "the evidence tables",
            super::exact::pair_tables(cm, per_pair),
        )?;
        let mut acc = Acc::new(cm);
        let seen = self.rules.var_values(self.rules.nt());
        for (i, vs) in seen.iter().enumerate() {
            for &v in vs {
                for a in 0..acc.actions {
                    let p = acc.pair(i, v, a);
                    p.seen = true;
                    p.stationary = true;
                }
            }
        }
        let mut memo: HashMap<usize, FactorMemo> = HashMap::new();
        let progress = self.ctx.progress();
        progress.phase("discovery", cm.num_actions() as u64);
        for (a, action) in cm.model.actions.iter().enumerate() {
            match &action.kind {
                ActionKind::Move { object, .. } => {
                    let f = self.rules.object_factor(*object);
                    let fm = memo.entry(f).or_insert_with(|| self.factor_memo(f));
                    self.move_evidence(a, *object, f, fm, &mut acc);
                }
                ActionKind::Rule { clauses } => {
                    let guards: Vec<Bdd> =
                        clauses.iter().map(|c| self.rules.cond(&c.guard)).collect();
                    let cases = cases(self.rules.vars(), &guards);
                    let effects: Vec<Option<&[Effect]>> = clauses
                        .iter()
                        .map(|c| Some(c.effects.as_slice()))
                        .chain(std::iter::once(None))
                        .collect();
                    self.rule_evidence(a, &cases, &effects, &mut acc)?;
                }
            }
            progress.advance(1);
        }
        Ok(Evidence {
            actions: acc.actions,
            pairs: acc.pairs,
            present: super::present_values(cm),
            how: Discovery::Structure {
                queries: self.rules.queries(),
            },
        })
    }

    fn factor_memo(&self, f: usize) -> FactorMemo {
        let nt: Vec<Bdd> = self
            .rules
            .representatives(f)
            .iter()
            .map(|&x| self.rules.fix(self.rules.nt(), f, x))
            .collect();
        let goal: Vec<Bdd> = self
            .rules
            .representatives(f)
            .iter()
            .map(|&x| self.rules.fix(self.rules.goal(), f, x))
            .collect();
        let live: Vec<bool> = nt.iter().map(|b| !b.is_false()).collect();
        FactorMemo {
            nt,
            goal,
            live,
            pairs: HashMap::new(),
            values: HashMap::new(),
        }
    }

    /// The evidence of move `a` of object `o` (factor `f`): one reading per
    /// value of the factor, and one query per class of outcomes.
    fn move_evidence(&self, a: usize, o: usize, f: usize, fm: &mut FactorMemo, acc: &mut Acc) {
        let cm = self.rules.compiled();
        let fac = self.rules.factor(f);
        let cells = cm.model.grids[cm.model.objects[o].grid].cells();
        let cell_var = fac.codes.is_none();
        let mut classes = MoveClasses::default();
        for x in 0..fac.size {
            let s = self.rules.signature(f, x);
            if !fm.live[s as usize] {
                continue;
            }
            if cell_var && x >= cells {
                // Off the grid (an extra value): the move leaves it be.
                for &i in &fac.vars {
                    acc.observe(i, x, a, smallvec::smallvec![(x, 1.0)]);
                }
                classes.stays.insert((s, 0f64.to_bits()), 0.0);
                continue;
            }
            self.move_from(a, f, (x, s), fm, acc, &mut classes);
        }
        self.move_outside(a, f, classes, fm, acc);
    }

    /// Move `a` from value `x` (signature `s`) of factor `f`: the
    /// projected distribution of each of the factor's variables, its exits,
    /// and the classes of outcomes for the other variables.
    fn move_from(
        &self,
        a: usize,
        f: usize,
        (x, s): (u32, u32),
        fm: &mut FactorMemo,
        acc: &mut Acc,
        classes: &mut MoveClasses,
    ) {
        let cm = self.rules.compiled();
        let fac = self.rules.factor(f);
        let dist = cm.move_dist(a, x);
        for &i in &fac.vars {
            let v = self.rules.var_value(i, x);
            let mut d: Dist = SmallVec::new();
            for &(p, to) in &dist {
                let sym = match to {
                    Step::Cell(c) => self.rules.var_value(i, c),
                    Step::Blocked => v,
                    Step::Door => LEFT,
                };
                add_mass(&mut d, sym, p);
            }
            d.sort_unstable_by_key(|e| e.0);
            acc.observe(i, v, a, d);
        }
        let mut pdoor = 0.0;
        for &(p, to) in &dist {
            match to {
                Step::Blocked => {}
                Step::Door => {
                    pdoor += p;
                    classes.doors.insert(s);
                    for &i in &fac.vars {
                        let v = self.rules.var_value(i, x);
                        acc.exit(i, v, a, ChangedSet::ALL);
                        acc.change(i, v, a, ChangedSet::ALL, None);
                    }
                }
                Step::Cell(c) if c == x => {}
                Step::Cell(c) => {
                    let s2 = self.rules.signature(f, c);
                    let bits = self.move_into(a, f, (x, s), (c, s2), fm, acc);
                    classes.moved.insert((s, s2, bits));
                }
            }
        }
        classes.stays.insert((s, pdoor.to_bits()), pdoor);
    }

    /// Move `a` of factor `f` from value `x` (signature `s`) into `c`
    /// (signature `s2`): the exits and changes of the factor's variables.
    /// Returns the variables that change.
    fn move_into(
        &self,
        a: usize,
        f: usize,
        (x, s): (u32, u32),
        (c, s2): (u32, u32),
        fm: &mut FactorMemo,
        acc: &mut Acc,
    ) -> u64 {
        let fac = self.rules.factor(f);
        let (nonterm, term) = fm.pair(self.rules, s, s2);
        let mut bits = 0u64;
        for &i in &fac.vars {
            if self.rules.var_value(i, x) != self.rules.var_value(i, c) {
                bits |= 1 << i;
            }
        }
        let changed = ChangedSet(bits);
        for &i in &fac.vars {
            let v = self.rules.var_value(i, x);
            let next = (bits >> i & 1 == 1).then(|| self.rules.var_value(i, c));
            if nonterm {
                if changed.has_other_than(i) {
                    acc.exit(i, v, a, changed);
                }
                if next.is_some() {
                    acc.change(i, v, a, changed, next);
                }
            }
            if term {
                acc.exit(i, v, a, ChangedSet::ALL);
                if next.is_some() {
                    acc.change(i, v, a, ChangedSet::ALL, next);
                }
            }
        }
        bits
    }

    /// What the classes of move `a`'s outcomes say about the variables
    /// outside factor `f`: one query per class, not per value.
    fn move_outside(
        &self,
        a: usize,
        f: usize,
        classes: MoveClasses,
        fm: &mut FactorMemo,
        acc: &mut Acc,
    ) {
        let n = self.rules.compiled().num_vars();
        let outside = |i: usize| self.rules.place(i).0 != f;
        for (s, s2, bits) in classes.moved {
            let (nonterm, term) = fm.pair_values(self.rules, s, s2);
            for i in (0..n).filter(|&i| outside(i)) {
                for &v in &nonterm[i] {
                    acc.exit(i, v, a, ChangedSet(bits));
                }
                for &v in &term[i] {
                    acc.exit(i, v, a, ChangedSet::ALL);
                }
            }
        }
        // Leaving through a door takes every variable to the symbol LEFT.
        for s in classes.doors {
            let vals = fm.values_of(self.rules, s);
            for i in (0..n).filter(|&i| outside(i)) {
                for &v in &vals[i] {
                    acc.exit(i, v, a, ChangedSet::ALL);
                    acc.change(i, v, a, ChangedSet::ALL, None);
                }
            }
        }
        for ((s, _), pdoor) in classes.stays {
            let vals = fm.values_of(self.rules, s);
            for i in (0..n).filter(|&i| outside(i)) {
                for &v in &vals[i] {
                    let d: Dist = if pdoor > 0.0 {
                        smallvec::smallvec![(v, 1.0 - pdoor), (LEFT, pdoor)]
                    } else {
                        smallvec::smallvec![(v, 1.0)]
                    };
                    acc.observe(i, v, a, d);
                }
            }
        }
    }

    /// How one effect can change one factor: the groups of current values
    /// that it changes alike, as `(set of values, changed variables, new
    /// factor value)`, the new value `None` when it names no cell.
    fn groups(&self, f: usize, assign: &[(usize, Value)]) -> Vec<Group> {
        let fac = self.rules.factor(f);
        match &fac.codes {
            None => {
                let (var, val) = assign[0];
                let is = self.rules.is(f, val);
                let domain = self.rules.set_bdd(f, &vec![true; fac.size as usize]);
                vec![
                    (is.clone(), 0, Some(val)),
                    (domain.and_not(&is), 1 << var, Some(val)),
                ]
            }
            Some(codes) => {
                let index: HashMap<&[Value], u32> = codes
                    .iter()
                    .enumerate()
                    .map(|(c, code)| (code.as_slice(), c as u32))
                    .collect();
                let mut by: BTreeMap<(u64, Option<u32>), Vec<bool>> = BTreeMap::new();
                for (x, code) in codes.iter().enumerate() {
                    let mut new = code.clone();
                    let mut bits = 0u64;
                    for &(var, val) in assign {
                        let k = self.rules.place(var).1;
                        if new[k] != val {
                            new[k] = val;
                            bits |= 1 << var;
                        }
                    }
                    let to = index.get(new.as_slice()).copied();
                    // Group by the new value's signature: the goal sees
                    // only that. The changed variables' new values follow
                    // from the assignment itself.
                    let key = (
                        bits,
                        to.map(|c| {
                            self.rules.representatives(f)[self.rules.signature(f, c) as usize]
                        }),
                    );
                    by.entry(key).or_insert_with(|| vec![false; codes.len()])[x] = true;
                }
                by.into_iter()
                    .map(|((bits, to), inset)| (self.rules.set_bdd(f, &inset), bits, to))
                    .collect()
            }
        }
    }

    /// The evidence of a rule action: per case (a clause that holds, or
    /// none), per effect, per combination of changed factors.
    fn rule_evidence(
        &self,
        a: usize,
        cases: &[Bdd],
        effects: &[Option<&[Effect]>],
        acc: &mut Acc,
    ) -> Result<(), Error> {
        let cm = self.rules.compiled();
        let n = cm.num_vars();
        let mut assigned_anywhere = vec![false; n];
        for e in effects.iter().flatten().flat_map(|es| es.iter()) {
            for &(v, _) in &e.assign {
                assigned_anywhere[v] = true;
            }
        }
        for (case, effs) in cases.iter().zip(effects) {
            let base = self.rules.nt().and(case);
            self.rules.ask();
            if base.is_false() {
                continue;
            }
            // Stationarity: each case gives each assigned variable one
            // projected distribution.
            let vals = self.rules.var_values(&base);
            for i in (0..n).filter(|&i| assigned_anywhere[i]) {
                for &v in &vals[i] {
                    let mut d: Dist = SmallVec::new();
                    match effs {
                        None => d.push((v, 1.0)),
                        Some(es) => {
                            for e in es.iter().filter(|e| e.p > 0.0) {
                                let sym = last_assigned(e, i).unwrap_or(v);
                                add_mass(&mut d, sym, e.p);
                            }
                        }
                    }
                    d.sort_unstable_by_key(|e| e.0);
                    acc.observe(i, v, a, d);
                }
            }
            let Some(es) = effs else { continue };
            for (k, e) in es.iter().enumerate().filter(|(_, e)| e.p > 0.0) {
                // The assignment, last one winning, grouped by factor.
                let mut by_factor: BTreeMap<usize, Vec<(usize, Value)>> = BTreeMap::new();
                for &(var, val) in &e.assign {
                    let list = by_factor.entry(self.rules.place(var).0).or_default();
                    match list.iter_mut().find(|x| x.0 == var) {
                        Some(x) => x.1 = val,
                        None => list.push((var, val)),
                    }
                }
                let touched: Vec<(usize, Vec<Group>)> = by_factor
                    .iter()
                    .map(|(&f, assign)| (f, self.groups(f, assign)))
                    .collect();
                let mut next_of = vec![None; n];
                for list in by_factor.values() {
                    for &(var, val) in list {
                        next_of[var] = Some(val);
                    }
                }
                let mut stack: Vec<Partial> = vec![(0, base.clone(), 0, Vec::new())];
                while let Some((depth, cond, bits, fixed)) = stack.pop() {
                    if depth == touched.len() {
                        self.effect_outcome(a, e, &cond, bits, &fixed, &next_of, acc);
                        continue;
                    }
                    let (f, groups) = &touched[depth];
                    for (set, gbits, to) in groups {
                        let c = cond.and(set);
                        self.rules.ask();
                        if c.is_false() {
                            continue;
                        }
                        let Some(to) = to else {
                            return Err(Error::InvalidNextState {
                                action: cm.model.actions[a].name.clone(),
                                effect: k + 1,
                            });
                        };
                        let mut fixed = fixed.clone();
                        fixed.push((*f, *to));
                        stack.push((depth + 1, c, bits | gbits, fixed));
                    }
                }
            }
        }
        Ok(())
    }

    /// One outcome class of a rule: `cond` holds, the variables in `bits`
    /// change, and the touched factors take the values `fixed`.
    #[allow(clippy::too_many_arguments)]
    fn effect_outcome(
        &self,
        a: usize,
        e: &Effect,
        cond: &Bdd,
        bits: u64,
        fixed: &[(usize, u32)],
        next_of: &[Option<Value>],
        acc: &mut Acc,
    ) {
        let n = self.rules.compiled().num_vars();
        let (term, nonterm) = if e.terminate {
            (cond.clone(), self.rules.mk_false())
        } else {
            let mut next_goal = self.rules.goal().clone();
            for &(f, x) in fixed {
                next_goal = self.rules.fix(&next_goal, f, x);
            }
            (cond.and(&next_goal), cond.and_not(&next_goal))
        };
        let changed = ChangedSet(bits);
        let term_vals = self.rules.var_values(&term);
        let nonterm_vals = self.rules.var_values(&nonterm);
        for i in 0..n {
            let next = if bits >> i & 1 == 1 { next_of[i] } else { None };
            for &v in &term_vals[i] {
                acc.exit(i, v, a, ChangedSet::ALL);
                if next.is_some() {
                    acc.change(i, v, a, ChangedSet::ALL, next);
                }
            }
            if bits == 0 {
                continue;
            }
            for &v in &nonterm_vals[i] {
                if changed.has_other_than(i) {
                    acc.exit(i, v, a, changed);
                }
                if next.is_some() {
                    acc.change(i, v, a, changed, next);
                }
            }
        }
    }
}

/// The value an effect assigns to `var` last, if any.
fn last_assigned(e: &Effect, var: usize) -> Option<Value> {
    e.assign.iter().rev().find(|x| x.0 == var).map(|x| x.1)
}

/// Per factor: the goal and `NT` restricted to each signature, and the
/// answers already found.
struct FactorMemo {
    nt: Vec<Bdd>,
    goal: Vec<Bdd>,
    live: Vec<bool>,
    /// `(s, s2)`: whether moving from signature `s` into `s2` can go on,
    /// and can end the episode, with the values where each happens.
    pairs: HashMap<(u32, u32), PairMemo>,
    values: HashMap<u32, Vec<Vec<Value>>>,
}

struct PairMemo {
    nonterm: Bdd,
    term: Bdd,
    values: Option<(VarValues, VarValues)>,
}

impl FactorMemo {
    fn entry(&mut self, rules: &Rules, s: u32, s2: u32) -> &mut PairMemo {
        self.pairs.entry((s, s2)).or_insert_with(|| {
            rules.ask();
            let nt = &self.nt[s as usize];
            let g = &self.goal[s2 as usize];
            PairMemo {
                nonterm: nt.and_not(g),
                term: nt.and(g),
                values: None,
            }
        })
    }

    fn pair(&mut self, rules: &Rules, s: u32, s2: u32) -> (bool, bool) {
        let p = self.entry(rules, s, s2);
        (!p.nonterm.is_false(), !p.term.is_false())
    }

    fn pair_values(
        &mut self,
        rules: &Rules,
        s: u32,
        s2: u32,
    ) -> (Vec<Vec<Value>>, Vec<Vec<Value>>) {
        let p = self.entry(rules, s, s2);
        if p.values.is_none() {
            p.values = Some((rules.var_values(&p.nonterm), rules.var_values(&p.term)));
        }
        p.values.clone().expect("filled above")
    }

    fn values_of(&mut self, rules: &Rules, s: u32) -> Vec<Vec<Value>> {
        let nt = &self.nt[s as usize];
        self.values
            .entry(s)
            .or_insert_with(|| rules.var_values(nt))
            .clone()
    }
}

/// The classes of a move's outcomes, for the variables outside its
/// factor: moves between signatures with the variables they change, the
/// signatures from which it can leave through a door, and the signatures
/// with their chance of leaving, for the projections that stay.
#[derive(Default)]
struct MoveClasses {
    moved: BTreeSet<(u32, u32, u64)>,
    doors: BTreeSet<u32>,
    stays: BTreeMap<(u32, u64), f64>,
}

/// The evidence tables being filled.
struct Acc {
    actions: usize,
    pairs: Vec<Vec<PairEvidence>>,
    reference: Vec<Vec<Option<Dist>>>,
}

impl Acc {
    fn new(cm: &Compiled) -> Acc {
        let a = cm.num_actions();
        Acc {
            actions: a,
            pairs: (0..cm.num_vars())
                .map(|i| vec![PairEvidence::default(); cm.space.radix(i) as usize * a])
                .collect(),
            reference: (0..cm.num_vars())
                .map(|i| vec![None; cm.space.radix(i) as usize * a])
                .collect(),
        }
    }

    fn pair(&mut self, i: usize, v: Value, a: usize) -> &mut PairEvidence {
        &mut self.pairs[i][v as usize * self.actions + a]
    }

    fn observe(&mut self, i: usize, v: Value, a: usize, d: Dist) {
        let k = v as usize * self.actions + a;
        match &self.reference[i][k] {
            None => self.reference[i][k] = Some(d),
            Some(r) => {
                if !same_dist(r, &d) {
                    self.pairs[i][k].stationary = false;
                }
            }
        }
    }

    fn exit(&mut self, i: usize, v: Value, a: usize, c: ChangedSet) {
        self.pair(i, v, a).add_exit(c);
    }

    fn change(&mut self, i: usize, v: Value, a: usize, c: ChangedSet, next: Option<Value>) {
        let p = self.pair(i, v, a);
        p.add_change(c);
        if let Some(w) = next {
            p.add_next(w);
        }
    }
}

/// Exact evidence from the rules alone.
pub fn discover_structure(cm: &Compiled, ctx: &Context) -> Result<Evidence, Error> {
    let rules = Rules::new(cm);
    FromRules { rules: &rules, ctx }.evidence()
}
