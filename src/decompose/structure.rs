//! Discovery from the rules: the exact pass's evidence (spec §3–§4),
//! computed from the compiled rules without enumerating the joint space.
//!
//! **Factors.** The state is read as a product of *factors*: each plain
//! variable is one factor, and each encoded object is one factor whose
//! values are its cells (so that every factor value is valid, and validity
//! is a product of per-factor ranges). Each factor is a few bits of a
//! binary decision diagram (`biodivine-lib-bdd`); conditions (goals,
//! guards) become BDDs over those bits.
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

use biodivine_lib_bdd::{Bdd, BddPartialValuation, BddVariable, BddVariableSet};
use smallvec::SmallVec;

use super::evidence::{ChangedSet, Evidence, PairEvidence, LEFT};
use super::{Discovery, Projection};
use crate::error::Error;
use crate::model::{ActionKind, Compiled, Cond, Effect, Placement, Step, Value};
use crate::numeric::same_dist;

/// A projected next-value distribution, sorted by symbol.
type Dist = SmallVec<[(Value, f64); 4]>;

/// A factor before its bits: its variables, size and codes.
type FactorSpec = (Vec<usize>, u32, Option<Vec<Vec<Value>>>);

/// Current values an effect changes alike: the set, the changed variables,
/// the new factor value (`None` when the new code names no cell).
type Group = (Bdd, u64, Option<u32>);

/// A combination of groups being extended: depth, condition, changed
/// variables, and the factor values fixed so far.
type Partial = (usize, Bdd, u64, Vec<(usize, u32)>);

/// Per variable, the values a set of states takes.
type VarValues = Vec<Vec<Value>>;

/// One factor of the state: a plain variable, or an encoded object.
#[derive(Clone, Debug)]
struct Factor {
    /// The state variables it fixes: one, or the object's encoded variables.
    vars: Vec<usize>,
    /// Number of values: the variable's radix, or the object's cells.
    size: u32,
    /// Its BDD variables, most significant bit first.
    bits: Vec<BddVariable>,
    /// Every other factor's BDD variables.
    others: Vec<BddVariable>,
    /// For an encoded object: `codes[cell][k]`, the value of `vars[k]`.
    codes: Option<Vec<Vec<Value>>>,
}

/// A set of values of one factor, as a bitmap.
type Atom = Vec<bool>;

/// The compiled rules as decision diagrams: validity, goals, and the
/// signatures that make per-cell work cheap. Built once per domain, in time
/// that grows with the description (the factors' sizes and the conditions),
/// not with the state space.
pub struct Rules<'a> {
    cm: &'a Compiled,
    set: BddVariableSet,
    factors: Vec<Factor>,
    /// `place[var] = (factor, position of var in the factor)`.
    place: Vec<(usize, usize)>,
    /// Some goal holds.
    goal: Bdd,
    /// Valid, and the goal that holds first is one a subtask may not step
    /// into (see [`super::regions::tolerated_goals`]).
    untolerated: Bdd,
    /// Valid and not a goal state: where the domain acts.
    nt: Bdd,
    /// `sig[f][x]`: the signature class of value `x` of factor `f` (which
    /// of the goal's atoms over `f` hold there).
    sig: Vec<Vec<u32>>,
    /// `reps[f][s]`: one value of factor `f` with signature `s`.
    reps: Vec<Vec<u32>>,
    /// The factors the goal reads.
    goal_factors: Vec<usize>,
    /// Queries asked so far (reported as the discovery's work).
    queries: std::cell::Cell<u64>,
}

fn bits_for(size: u32) -> usize {
    (u32::BITS - size.saturating_sub(1).leading_zeros()) as usize
}

impl<'a> Rules<'a> {
    /// The rules of `cm` as decision diagrams.
    pub fn new(cm: &'a Compiled) -> Rules<'a> {
        let model = &cm.model;
        let n = cm.num_vars();
        // Factors: one per encoded object, one per other variable, ordered
        // by their first variable.
        let mut owner: Vec<Option<usize>> = vec![None; n];
        for (o, obj) in model.objects.iter().enumerate() {
            if let Placement::Encoded { vars, .. } = &obj.placement {
                for &v in vars {
                    owner[v] = Some(o);
                }
            }
        }
        let mut specs: Vec<FactorSpec> = Vec::new();
        let mut done = vec![false; n];
        for i in 0..n {
            if done[i] {
                continue;
            }
            match owner[i] {
                Some(o) => {
                    let Placement::Encoded { vars, codes } = &model.objects[o].placement else {
                        unreachable!("owner points at encoded objects only")
                    };
                    vars.iter().for_each(|&v| done[v] = true);
                    specs.push((vars.clone(), codes.len() as u32, Some(codes.clone())));
                }
                None => {
                    done[i] = true;
                    specs.push((vec![i], cm.space.radix(i) as u32, None));
                }
            }
        }
        let widths: Vec<usize> = specs.iter().map(|s| bits_for(s.1)).collect();
        let total: usize = widths.iter().sum();
        let set = BddVariableSet::new_anonymous(total as u16);
        let all = set.variables();
        let mut factors = Vec::with_capacity(specs.len());
        let mut at = 0;
        for ((vars, size, codes), w) in specs.into_iter().zip(widths) {
            let bits = all[at..at + w].to_vec();
            let others = all[..at].iter().chain(&all[at + w..]).copied().collect();
            at += w;
            factors.push(Factor {
                vars,
                size,
                bits,
                others,
                codes,
            });
        }
        let mut place = vec![(0, 0); n];
        for (f, fac) in factors.iter().enumerate() {
            for (k, &v) in fac.vars.iter().enumerate() {
                place[v] = (f, k);
            }
        }
        let mut rules = Rules {
            cm,
            goal: set.mk_false(),
            untolerated: set.mk_false(),
            nt: set.mk_false(),
            set,
            factors,
            place,
            sig: Vec::new(),
            reps: Vec::new(),
            goal_factors: Vec::new(),
            queries: std::cell::Cell::new(0),
        };
        let mut valid = rules.set.mk_true();
        for f in 0..rules.factors.len() {
            let size = rules.factors[f].size as usize;
            valid = valid.and(&rules.set_bdd(f, &vec![true; size]));
        }
        let mut atoms: Vec<Vec<Atom>> = vec![Vec::new(); rules.factors.len()];
        let mut goal = rules.set.mk_false();
        let mut untolerated = rules.set.mk_false();
        let tolerated = super::regions::tolerated_goals(cm);
        for (k, g) in model.goals.iter().enumerate() {
            let holds = rules.cond_atoms(&g.cond, &mut atoms);
            if !tolerated[k] {
                // The first goal that holds gives the reward: this one,
                // where no earlier one holds.
                untolerated = untolerated.or(&holds.and_not(&goal));
            }
            goal = goal.or(&holds);
        }
        rules.untolerated = untolerated.and(&valid);
        rules.goal = goal.and(&valid);
        rules.nt = valid.and_not(&rules.goal);
        let support = goal.support_set();
        rules.goal_factors = (0..rules.factors.len())
            .filter(|&f| rules.factors[f].bits.iter().any(|b| support.contains(b)))
            .collect();
        // Signatures: values of a factor that satisfy the same goal atoms
        // restrict the goal (and validity) to the same function.
        for (f, fac_atoms) in atoms.iter_mut().enumerate() {
            fac_atoms.sort();
            fac_atoms.dedup();
            let size = rules.factors[f].size as usize;
            let mut ids: HashMap<Vec<bool>, u32> = HashMap::new();
            let mut sig = Vec::with_capacity(size);
            let mut reps = Vec::new();
            for x in 0..size {
                let key: Vec<bool> = fac_atoms.iter().map(|a| a[x]).collect();
                let next = ids.len() as u32;
                let id = *ids.entry(key).or_insert_with(|| {
                    reps.push(x as u32);
                    next
                });
                sig.push(id);
            }
            rules.sig.push(sig);
            rules.reps.push(reps);
        }
        rules
    }

    pub(super) fn ask(&self) {
        self.queries.set(self.queries.get() + 1);
    }

    /// The value of variable `i` when its factor has value `x`.
    #[inline]
    pub(super) fn var_value(&self, i: usize, x: u32) -> Value {
        let (f, k) = self.place[i];
        match &self.factors[f].codes {
            Some(codes) => codes[x as usize][k],
            None => x,
        }
    }

    /// The BDD of the values `x` of factor `f` with `inset[x]`.
    pub(super) fn set_bdd(&self, f: usize, inset: &[bool]) -> Bdd {
        let fac = &self.factors[f];
        let mut prefix = Vec::with_capacity(inset.len() + 1);
        prefix.push(0u32);
        for &b in inset {
            prefix.push(prefix.last().copied().unwrap_or(0) + b as u32);
        }
        self.set_rec(fac, &prefix, 0, 0)
    }

    fn set_rec(&self, fac: &Factor, prefix: &[u32], level: usize, lo: u64) -> Bdd {
        let width = 1u64 << (fac.bits.len() - level);
        let size = fac.size as u64;
        let end = (lo + width).min(size);
        let count = if lo >= size {
            0
        } else {
            (prefix[end as usize] - prefix[lo as usize]) as u64
        };
        if count == 0 {
            return self.set.mk_false();
        }
        if count == width {
            return self.set.mk_true();
        }
        let half = width / 2;
        let hi = self.set_rec(fac, prefix, level + 1, lo + half);
        let low = self.set_rec(fac, prefix, level + 1, lo);
        Bdd::if_then_else(&self.set.mk_var(fac.bits[level]), &hi, &low)
    }

    /// The bits of factor `f` at value `x`.
    fn bits_of(&self, f: usize, x: u32) -> Vec<(BddVariable, bool)> {
        let bits = &self.factors[f].bits;
        let w = bits.len();
        bits.iter()
            .enumerate()
            .map(|(k, &b)| (b, x >> (w - 1 - k) & 1 == 1))
            .collect()
    }

    /// Factor `f` has value `x`.
    fn is(&self, f: usize, x: u32) -> Bdd {
        self.set
            .mk_conjunctive_clause(&BddPartialValuation::from_values(&self.bits_of(f, x)))
    }

    /// `b` with factor `f` fixed to `x` (a function of the other factors).
    fn fix(&self, b: &Bdd, f: usize, x: u32) -> Bdd {
        b.restrict(&self.bits_of(f, x))
    }

    /// The values of factor `f` that `b` allows (with some other values).
    pub(super) fn factor_values(&self, b: &Bdd, f: usize) -> Vec<u32> {
        self.ask();
        if b.is_false() {
            return Vec::new();
        }
        let fac = &self.factors[f];
        let p = b.exists(&fac.others);
        let w = fac.bits.len();
        let mut out = Vec::new();
        for clause in p.sat_clauses() {
            let mut base = 0u32;
            let mut free = Vec::new();
            for (k, &bit) in fac.bits.iter().enumerate() {
                match clause.get_value(bit) {
                    Some(true) => base |= 1 << (w - 1 - k),
                    Some(false) => {}
                    None => free.push(w - 1 - k),
                }
            }
            for m in 0..(1u64 << free.len()) {
                let mut x = base;
                for (j, &shift) in free.iter().enumerate() {
                    if m >> j & 1 == 1 {
                        x |= 1 << shift;
                    }
                }
                if x < fac.size {
                    out.push(x);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// The values of every variable that `b` allows, sorted.
    fn var_values(&self, b: &Bdd) -> Vec<Vec<Value>> {
        let mut out = vec![Vec::new(); self.cm.num_vars()];
        if b.is_false() {
            return out;
        }
        for f in 0..self.factors.len() {
            let xs = self.factor_values(b, f);
            for &i in &self.factors[f].vars {
                let mut vs: Vec<Value> = xs.iter().map(|&x| self.var_value(i, x)).collect();
                vs.sort_unstable();
                vs.dedup();
                out[i] = vs;
            }
        }
        out
    }

    /// The leaf condition as a set of values of one factor.
    fn atom(&self, c: &Cond) -> Option<(usize, Atom)> {
        let model = &self.cm.model;
        let over = |var: usize, test: &dyn Fn(Value) -> bool| {
            let (f, _) = self.place[var];
            let size = self.factors[f].size;
            let inset = (0..size).map(|x| test(self.var_value(var, x))).collect();
            (f, inset)
        };
        match c {
            Cond::Cmp { var, op, value } => {
                let value = *value;
                Some(over(*var, &|v| op.holds(v, value)))
            }
            Cond::In { var, values } => Some(over(*var, &|v| values.contains(&v))),
            Cond::At { object, cell } => match &model.objects[*object].placement {
                Placement::CellVar { var } => Some(over(*var, &|v| v == *cell)),
                Placement::Encoded { vars, .. } => {
                    let (f, _) = self.place[vars[0]];
                    let size = self.factors[f].size;
                    Some((f, (0..size).map(|x| x == *cell).collect()))
                }
            },
            _ => None,
        }
    }

    /// A condition as a BDD, collecting its atoms per factor.
    fn cond_atoms(&self, c: &Cond, atoms: &mut [Vec<Atom>]) -> Bdd {
        match c {
            Cond::True => self.set.mk_true(),
            Cond::And(cs) => cs.iter().fold(self.set.mk_true(), |acc, c| {
                acc.and(&self.cond_atoms(c, atoms))
            }),
            Cond::Or(cs) => cs.iter().fold(self.set.mk_false(), |acc, c| {
                acc.or(&self.cond_atoms(c, atoms))
            }),
            Cond::Not(c) => self.cond_atoms(c, atoms).not(),
            leaf => {
                let (f, inset) = self.atom(leaf).expect("every other condition is a leaf");
                let b = self.set_bdd(f, &inset);
                atoms[f].push(inset);
                b
            }
        }
    }

    /// A condition as a BDD.
    pub(super) fn cond(&self, c: &Cond) -> Bdd {
        let mut sink = vec![Vec::new(); self.factors.len()];
        self.cond_atoms(c, &mut sink)
    }

    /// The factor that holds object `o`'s cell.
    pub(super) fn object_factor(&self, o: usize) -> usize {
        match &self.cm.model.objects[o].placement {
            Placement::CellVar { var } => self.place[*var].0,
            Placement::Encoded { vars, .. } => self.place[vars[0]].0,
        }
    }

    pub(super) fn compiled(&self) -> &'a Compiled {
        self.cm
    }

    pub(super) fn vars(&self) -> &BddVariableSet {
        &self.set
    }

    pub(super) fn mk_false(&self) -> Bdd {
        self.set.mk_false()
    }

    /// Valid and not a goal state.
    pub(super) fn nt(&self) -> &Bdd {
        &self.nt
    }

    pub(super) fn num_factors(&self) -> usize {
        self.factors.len()
    }

    pub(super) fn factor_size(&self, f: usize) -> u32 {
        self.factors[f].size
    }

    pub(super) fn factor_vars(&self, f: usize) -> &[usize] {
        &self.factors[f].vars
    }

    pub(super) fn factor_is_encoded(&self, f: usize) -> bool {
        self.factors[f].codes.is_some()
    }

    /// The states where variable `var` has value `value`.
    pub(super) fn var_is(&self, var: usize, value: Value) -> Bdd {
        let f = self.place[var].0;
        let inset: Vec<bool> = (0..self.factors[f].size)
            .map(|x| self.var_value(var, x) == value)
            .collect();
        self.set_bdd(f, &inset)
    }

    /// The states of `within` (all with one value of `i`) that, with
    /// `s^i = w` put in place, are valid goal states.
    pub(super) fn goal_after_set(&self, within: &Bdd, i: usize, w: Value) -> Bdd {
        self.after_set(&self.goal, within, i, w)
    }

    /// The states of `within` where setting `s^i = w` enters a goal state
    /// that a subtask may not step into.
    pub(super) fn untolerated_after_set(&self, within: &Bdd, i: usize, w: Value) -> Bdd {
        self.after_set(&self.untolerated, within, i, w)
    }

    /// Whether some state of `within` with factor `f` at `x` enters a goal
    /// state that a subtask may not step into when the factor moves to `to`.
    pub(super) fn untolerated_after_move(&self, within: &Bdd, f: usize, x: u32, to: u32) -> bool {
        self.ask();
        !within
            .and(&self.is(f, x))
            .and(&self.fix(&self.untolerated, f, to))
            .is_false()
    }

    /// The states of `within` where setting `s^i = w` enters `target`.
    fn after_set(&self, target: &Bdd, within: &Bdd, i: usize, w: Value) -> Bdd {
        let (f, k) = self.place[i];
        let fac = &self.factors[f];
        let Some(codes) = &fac.codes else {
            return self.fix(target, f, w);
        };
        let mut out = self.set.mk_false();
        for x in self.factor_values(within, f) {
            let mut code = codes[x as usize].clone();
            code[k] = w;
            // A code that names no cell is no state, so no goal state.
            if let Some(to) = codes.iter().position(|c| *c == code) {
                out = out.or(&self.is(f, x).and(&self.fix(target, f, to as u32)));
            }
        }
        out
    }

    /// Exact evidence for every variable, from the rules (spec §3).
    pub fn evidence(&self) -> Result<Evidence, Error> {
        let cm = self.cm;
        let per_pair = std::mem::size_of::<PairEvidence>() + std::mem::size_of::<Option<Dist>>();
        Error::check_memory(
            cm,
            "the evidence tables",
            super::exact::pair_tables(cm, per_pair),
        )?;
        let mut acc = Acc::new(cm);
        let seen = self.var_values(&self.nt);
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
        for (a, action) in cm.model.actions.iter().enumerate() {
            match &action.kind {
                ActionKind::Move { object, .. } => {
                    let f = self.object_factor(*object);
                    let fm = memo.entry(f).or_insert_with(|| self.factor_memo(f));
                    self.move_evidence(a, *object, f, fm, &mut acc);
                }
                ActionKind::Rule { clauses } => {
                    let guards: Vec<Bdd> = clauses.iter().map(|c| self.cond(&c.guard)).collect();
                    let cases = cases(&self.set, &guards);
                    let effects: Vec<Option<&[Effect]>> = clauses
                        .iter()
                        .map(|c| Some(c.effects.as_slice()))
                        .chain(std::iter::once(None))
                        .collect();
                    self.rule_evidence(a, &cases, &effects, &mut acc)?;
                }
            }
        }
        Ok(Evidence {
            actions: acc.actions,
            pairs: acc.pairs,
            present: super::present_values(cm),
            how: Discovery::Structure {
                queries: self.queries.get(),
            },
        })
    }

    fn factor_memo(&self, f: usize) -> FactorMemo {
        let nt: Vec<Bdd> = self.reps[f]
            .iter()
            .map(|&x| self.fix(&self.nt, f, x))
            .collect();
        let goal: Vec<Bdd> = self.reps[f]
            .iter()
            .map(|&x| self.fix(&self.goal, f, x))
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
        let cm = self.cm;
        let fac = &self.factors[f];
        let cells = cm.model.grids[cm.model.objects[o].grid].cells();
        let cell_var = fac.codes.is_none();
        // Classes of outcomes, for the variables outside the factor.
        let mut moved: BTreeSet<(u32, u32, u64)> = BTreeSet::new();
        let mut doors: BTreeSet<u32> = BTreeSet::new();
        let mut stays: BTreeMap<(u32, u64), f64> = BTreeMap::new();
        for x in 0..fac.size {
            let s = self.sig[f][x as usize];
            if !fm.live[s as usize] {
                continue;
            }
            let cell = if cell_var {
                (x < cells).then_some(x)
            } else {
                Some(x)
            };
            let Some(cell) = cell else {
                // Off the grid (an extra value): the move leaves it be.
                for &i in &fac.vars {
                    acc.observe(i, x, a, smallvec::smallvec![(x, 1.0)]);
                }
                stays.insert((s, 0f64.to_bits()), 0.0);
                continue;
            };
            let dist = cm.move_dist(a, cell);
            for &i in &fac.vars {
                let v = self.var_value(i, x);
                let mut d: Dist = SmallVec::new();
                for &(p, to) in &dist {
                    let sym = match to {
                        Step::Cell(c) => self.var_value(i, c),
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
                        doors.insert(s);
                        for &i in &fac.vars {
                            let v = self.var_value(i, x);
                            acc.exit(i, v, a, ChangedSet::ALL);
                            acc.change(i, v, a, ChangedSet::ALL, None);
                        }
                    }
                    Step::Cell(c) if c == x => {}
                    Step::Cell(c) => {
                        let s2 = self.sig[f][c as usize];
                        let (nonterm, term) = fm.pair(self, s, s2);
                        let mut bits = 0u64;
                        for &i in &fac.vars {
                            if self.var_value(i, x) != self.var_value(i, c) {
                                bits |= 1 << i;
                            }
                        }
                        let changed = ChangedSet(bits);
                        for &i in &fac.vars {
                            let v = self.var_value(i, x);
                            let next = (bits >> i & 1 == 1).then(|| self.var_value(i, c));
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
                        moved.insert((s, s2, bits));
                    }
                }
            }
            stays.insert((s, pdoor.to_bits()), pdoor);
        }
        let outside = |i: usize| self.place[i].0 != f;
        for (s, s2, bits) in moved {
            let (nonterm, term) = fm.pair_values(self, s, s2);
            for i in (0..cm.num_vars()).filter(|&i| outside(i)) {
                for &v in &nonterm[i] {
                    acc.exit(i, v, a, ChangedSet(bits));
                }
                for &v in &term[i] {
                    acc.exit(i, v, a, ChangedSet::ALL);
                }
            }
        }
        // Leaving through a door takes every variable to the symbol LEFT.
        for s in doors {
            let vals = fm.values_of(self, s);
            for i in (0..cm.num_vars()).filter(|&i| outside(i)) {
                for &v in &vals[i] {
                    acc.exit(i, v, a, ChangedSet::ALL);
                    acc.change(i, v, a, ChangedSet::ALL, None);
                }
            }
        }
        for ((s, _), pdoor) in stays {
            let vals = fm.values_of(self, s);
            for i in (0..cm.num_vars()).filter(|&i| outside(i)) {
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
        let fac = &self.factors[f];
        match &fac.codes {
            None => {
                let (var, val) = assign[0];
                let is = self.is(f, val);
                let domain = self.set_bdd(f, &vec![true; fac.size as usize]);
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
                        let k = self.place[var].1;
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
                        to.map(|c| self.reps[f][self.sig[f][c as usize] as usize]),
                    );
                    by.entry(key).or_insert_with(|| vec![false; codes.len()])[x] = true;
                }
                by.into_iter()
                    .map(|((bits, to), inset)| (self.set_bdd(f, &inset), bits, to))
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
        let cm = self.cm;
        let n = cm.num_vars();
        let mut assigned_anywhere = vec![false; n];
        for e in effects.iter().flatten().flat_map(|es| es.iter()) {
            for &(v, _) in &e.assign {
                assigned_anywhere[v] = true;
            }
        }
        for (case, effs) in cases.iter().zip(effects) {
            let base = self.nt.and(case);
            self.ask();
            if base.is_false() {
                continue;
            }
            // Stationarity: each case gives each assigned variable one
            // projected distribution.
            let vals = self.var_values(&base);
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
                    let list = by_factor.entry(self.place[var].0).or_default();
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
                        self.ask();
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
        let n = self.cm.num_vars();
        let (term, nonterm) = if e.terminate {
            (cond.clone(), self.set.mk_false())
        } else {
            let mut next_goal = self.goal.clone();
            for &(f, x) in fixed {
                next_goal = self.fix(&next_goal, f, x);
            }
            (cond.and(&next_goal), cond.and_not(&next_goal))
        };
        let changed = ChangedSet(bits);
        let term_vals = self.var_values(&term);
        let nonterm_vals = self.var_values(&nonterm);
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

    /// Whether the tuple of regions holds a valid non-terminal state (spec
    /// §5). Factors the goal does not read cannot decide it: every region
    /// tuple holds valid values of them.
    pub fn tuple_acts(
        &self,
        projections: &[Projection],
        tuple: &[usize],
        cache: &mut HashMap<Vec<usize>, bool>,
    ) -> bool {
        let key: Vec<usize> = self
            .goal_factors
            .iter()
            .flat_map(|&f| self.factors[f].vars.iter().map(|&i| tuple[i]))
            .collect();
        if let Some(&hit) = cache.get(&key) {
            return hit;
        }
        let mut cond = self.nt.clone();
        for &f in &self.goal_factors {
            let fac = &self.factors[f];
            let inset: Vec<bool> = (0..fac.size)
                .map(|x| {
                    fac.vars.iter().all(|&i| {
                        projections[i].region_of[self.var_value(i, x) as usize] == Some(tuple[i])
                    })
                })
                .collect();
            cond = cond.and(&self.set_bdd(f, &inset));
        }
        self.ask();
        let acts = !cond.is_false();
        cache.insert(key, acts);
        acts
    }
}

/// The case of each clause (its guard, and no earlier guard: the first
/// that holds is taken), then the case where none holds.
pub(super) fn cases(set: &BddVariableSet, guards: &[Bdd]) -> Vec<Bdd> {
    let mut prior = set.mk_false();
    let mut out = Vec::with_capacity(guards.len() + 1);
    for g in guards {
        out.push(g.and_not(&prior));
        prior = prior.or(g);
    }
    out.push(prior.not());
    out
}

/// Add probability `p` to symbol `w` of the distribution `d`.
pub(super) fn add_mass(d: &mut Dist, w: Value, p: f64) {
    match d.iter_mut().find(|e| e.0 == w) {
        Some(e) => e.1 += p,
        None => d.push((w, p)),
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
pub fn discover_structure(cm: &Compiled) -> Result<Evidence, Error> {
    Rules::new(cm).evidence()
}
