//! The symbolic model: the compiled rules as binary decision diagrams.
//!
//! **Factors.** The state is read as a product of *factors*: each plain
//! variable is one factor, and each encoded object is one factor whose
//! values are its cells (so that every factor value is valid, and validity
//! is a product of per-factor ranges). Each factor is a few bits of a
//! binary decision diagram (`biodivine-lib-bdd`); conditions (goals,
//! guards) become BDDs over those bits.
//!
//! **Signatures.** The goal restricted to one value of a factor depends
//! only on which of the goal's atoms over that factor the value satisfies
//! (its *signature*), so per-value work (a move read once per cell) costs
//! one restriction per distinct signature.
//!
//! **Architecture invariant.** This module reads the compiled model and
//! nothing above it: discovery from the rules ([`crate::decompose`]) and the
//! subtask analysis ([`crate::subtasks`]) ask it existence questions, and it
//! knows neither regions nor subtasks (a tuple of regions reaches it as the
//! per-variable region of each value).

mod checks;

use std::collections::HashMap;

use biodivine_lib_bdd::{Bdd, BddPartialValuation, BddVariable, BddVariableSet};
use smallvec::SmallVec;

use crate::model::{CmpOp, Compiled, Cond, Placement, Value};
pub use checks::check_states;

/// A projected next-value distribution, sorted by symbol.
pub(crate) type Dist = SmallVec<[(Value, f64); 4]>;

/// A factor before its bits: its variables, size and codes.
type FactorSpec = (Vec<usize>, u32, Option<Vec<Vec<Value>>>);

/// One factor of the state: a plain variable, or an encoded object.
#[derive(Clone, Debug)]
pub(crate) struct Factor {
    /// The state variables it fixes: one, or the object's encoded variables.
    pub(crate) vars: Vec<usize>,
    /// Number of values: the variable's radix, or the object's cells.
    pub(crate) size: u32,
    /// Its BDD variables, most significant bit first.
    bits: Vec<BddVariable>,
    /// Every other factor's BDD variables.
    others: Vec<BddVariable>,
    /// For an encoded object: `codes[cell][k]`, the value of `vars[k]`.
    pub(crate) codes: Option<Vec<Vec<Value>>>,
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
    /// into (see [`crate::model::Model::tolerated_goals`]).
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

/// The factors of `cm`: one per encoded object, one per other variable,
/// ordered by their first variable.
fn factor_specs(cm: &Compiled) -> Vec<FactorSpec> {
    let model = &cm.model;
    let n = cm.num_vars();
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
    specs
}

/// The factors with their bits, in one variable set, most significant bit
/// of each factor first.
fn factors_with_bits(specs: Vec<FactorSpec>) -> (BddVariableSet, Vec<Factor>) {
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
    (set, factors)
}

impl<'a> Rules<'a> {
    /// The rules of `cm` as decision diagrams.
    pub fn new(cm: &'a Compiled) -> Rules<'a> {
        let (set, factors) = factors_with_bits(factor_specs(cm));
        let mut place = vec![(0, 0); cm.num_vars()];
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
        let atoms = rules.goals();
        rules.signatures(atoms);
        rules
    }

    /// Validity, the goal, the goals a subtask may not step into and the
    /// factors the goal reads; the goal's atoms per factor.
    fn goals(&mut self) -> Vec<Vec<Atom>> {
        let model = &self.cm.model;
        let mut valid = self.set.mk_true();
        for f in 0..self.factors.len() {
            let size = self.factors[f].size as usize;
            valid = valid.and(&self.set_bdd(f, &vec![true; size]));
        }
        let mut atoms: Vec<Vec<Atom>> = vec![Vec::new(); self.factors.len()];
        let mut goal = self.set.mk_false();
        let mut untolerated = self.set.mk_false();
        let tolerated = model.tolerated_goals();
        for (k, g) in model.goals.iter().enumerate() {
            let holds = self.cond_atoms(&g.cond, &mut atoms);
            if !tolerated[k] {
                // The first goal that holds gives the reward: this one,
                // where no earlier one holds.
                untolerated = untolerated.or(&holds.and_not(&goal));
            }
            goal = goal.or(&holds);
        }
        self.untolerated = untolerated.and(&valid);
        self.goal = goal.and(&valid);
        self.nt = valid.and_not(&self.goal);
        let support = goal.support_set();
        self.goal_factors = (0..self.factors.len())
            .filter(|&f| self.factors[f].bits.iter().any(|b| support.contains(b)))
            .collect();
        atoms
    }

    /// Signatures: values of a factor that satisfy the same goal atoms
    /// restrict the goal (and validity) to the same function.
    fn signatures(&mut self, mut atoms: Vec<Vec<Atom>>) {
        for (f, fac_atoms) in atoms.iter_mut().enumerate() {
            fac_atoms.sort();
            fac_atoms.dedup();
            let size = self.factors[f].size as usize;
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
            self.sig.push(sig);
            self.reps.push(reps);
        }
    }

    pub(crate) fn ask(&self) {
        self.queries.set(self.queries.get() + 1);
    }

    /// The value of variable `i` when its factor has value `x`.
    #[inline]
    pub(crate) fn var_value(&self, i: usize, x: u32) -> Value {
        let (f, k) = self.place[i];
        match &self.factors[f].codes {
            Some(codes) => codes[x as usize][k],
            None => x,
        }
    }

    /// The BDD of the values `x` of factor `f` with `inset[x]`.
    pub(crate) fn set_bdd(&self, f: usize, inset: &[bool]) -> Bdd {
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
    pub(crate) fn is(&self, f: usize, x: u32) -> Bdd {
        self.set
            .mk_conjunctive_clause(&BddPartialValuation::from_values(&self.bits_of(f, x)))
    }

    /// `b` with factor `f` fixed to `x` (a function of the other factors).
    pub(crate) fn fix(&self, b: &Bdd, f: usize, x: u32) -> Bdd {
        b.restrict(&self.bits_of(f, x))
    }

    /// The values of factor `f` that `b` allows (with some other values).
    pub(crate) fn factor_values(&self, b: &Bdd, f: usize) -> Vec<u32> {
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
    pub(crate) fn var_values(&self, b: &Bdd) -> Vec<Vec<Value>> {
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

    /// A condition as a BDD. A leaf over a plain variable is built from
    /// its bits directly, in time that grows with the bits and not with the
    /// variable's values: lowered rules test one value per case.
    pub(crate) fn cond(&self, c: &Cond) -> Bdd {
        match c {
            Cond::True => self.set.mk_true(),
            Cond::And(cs) => match cs.split_first() {
                Some((first, rest)) => rest
                    .iter()
                    .fold(self.cond(first), |acc, c| acc.and(&self.cond(c))),
                None => self.set.mk_true(),
            },
            Cond::Or(cs) => match cs.split_first() {
                Some((first, rest)) => rest
                    .iter()
                    .fold(self.cond(first), |acc, c| acc.or(&self.cond(c))),
                None => self.set.mk_false(),
            },
            Cond::Not(c) => self.cond(c).not(),
            leaf => self.plain_leaf(leaf).unwrap_or_else(|| {
                let (f, inset) = self.atom(leaf).expect("every other condition is a leaf");
                self.set_bdd(f, &inset)
            }),
        }
    }

    /// A leaf over a plain variable's factor, from its bits: `None` for a
    /// leaf over an encoded object's variables.
    fn plain_leaf(&self, c: &Cond) -> Option<Bdd> {
        let model = &self.cm.model;
        let var = match c {
            Cond::Cmp { var, .. } | Cond::In { var, .. } => *var,
            Cond::At { object, .. } => match &model.objects[*object].placement {
                Placement::CellVar { var } => *var,
                Placement::Encoded { .. } => {
                    let Cond::At { cell, .. } = c else {
                        return None;
                    };
                    return Some(self.is(self.object_factor(*object), *cell));
                }
            },
            _ => return None,
        };
        let (f, _) = self.place[var];
        if self.factors[f].codes.is_some() {
            return None;
        }
        let top = self.factors[f].size.checked_sub(1)?;
        let range = |lo: u32, hi: u32| self.interval(f, lo, hi);
        // The values below `v`.
        let below = |v: u32| match v.checked_sub(1) {
            Some(hi) => range(0, hi),
            None => self.set.mk_false(),
        };
        Some(match c {
            Cond::Cmp { op, value, .. } => {
                let v = *value;
                match op {
                    CmpOp::Eq if v < self.factors[f].size => self.is(f, v),
                    CmpOp::Eq => range(v, v),
                    CmpOp::Ne => below(v).or(&range(v.saturating_add(1), top)),
                    CmpOp::Lt => below(v),
                    CmpOp::Le => range(0, v),
                    CmpOp::Gt => range(v.saturating_add(1), top),
                    CmpOp::Ge => range(v, top),
                }
            }
            Cond::In { values, .. } => values
                .iter()
                .fold(self.set.mk_false(), |acc, &v| acc.or(&range(v, v))),
            Cond::At { cell, .. } => range(*cell, *cell),
            _ => return None,
        })
    }

    /// The values `lo..=hi` of factor `f` that lie below its size (empty
    /// when `lo > hi`): a disjunction of at most two cubes per bit, the
    /// aligned blocks the range splits into.
    fn interval(&self, f: usize, lo: u32, hi: u32) -> Bdd {
        let fac = &self.factors[f];
        let hi = hi.min(fac.size.saturating_sub(1));
        if lo > hi || fac.size == 0 {
            return self.set.mk_false();
        }
        let w = fac.bits.len() as u32;
        let (mut at, end) = (u64::from(lo), u64::from(hi));
        let mut cubes = Vec::new();
        while at <= end {
            // The largest aligned block that starts at `at` and ends by `end`.
            let mut k = if at == 0 {
                w
            } else {
                at.trailing_zeros().min(w)
            };
            while at + (1u64 << k) - 1 > end {
                k -= 1;
            }
            let fixed: Vec<(BddVariable, bool)> = fac.bits[..(w - k) as usize]
                .iter()
                .enumerate()
                .map(|(j, &b)| (b, at >> (w - 1 - j as u32) & 1 == 1))
                .collect();
            cubes.push(BddPartialValuation::from_values(&fixed));
            at += 1u64 << k;
        }
        self.set.mk_dnf(&cubes)
    }

    /// The first state of `b` in the order of the state index (the first
    /// variable most significant), as values; `None` when `b` is empty. `b`
    /// must lie within the valid states.
    pub(crate) fn first_state(&self, b: &Bdd) -> Option<Vec<Value>> {
        if b.is_false() {
            return None;
        }
        let mut b = b.clone();
        let mut values = vec![0; self.cm.num_vars()];
        for (i, value) in values.iter_mut().enumerate() {
            let (f, k) = self.place[i];
            let fac = &self.factors[f];
            match &fac.codes {
                None => {
                    let w = fac.bits.len();
                    let mut x = 0u32;
                    for (j, &bit) in fac.bits.iter().enumerate() {
                        let zero = b.restrict(&[(bit, false)]);
                        if zero.is_false() {
                            b = b.restrict(&[(bit, true)]);
                            x |= 1 << (w - 1 - j);
                        } else {
                            b = zero;
                        }
                    }
                    *value = x;
                }
                Some(codes) => {
                    let cells = self.factor_values(&b, f);
                    let least = cells.iter().map(|&c| codes[c as usize][k]).min()?;
                    let inset: Vec<bool> = (0..fac.size as usize)
                        .map(|c| codes[c][k] == least)
                        .collect();
                    b = b.and(&self.set_bdd(f, &inset));
                    *value = least;
                }
            }
        }
        Some(values)
    }

    /// The factor that holds object `o`'s cell.
    pub(crate) fn object_factor(&self, o: usize) -> usize {
        match &self.cm.model.objects[o].placement {
            Placement::CellVar { var } => self.place[*var].0,
            Placement::Encoded { vars, .. } => self.place[vars[0]].0,
        }
    }

    pub(crate) fn compiled(&self) -> &'a Compiled {
        self.cm
    }

    pub(crate) fn vars(&self) -> &BddVariableSet {
        &self.set
    }

    pub(crate) fn mk_false(&self) -> Bdd {
        self.set.mk_false()
    }

    /// Valid and not a goal state.
    pub(crate) fn nt(&self) -> &Bdd {
        &self.nt
    }

    pub(crate) fn num_factors(&self) -> usize {
        self.factors.len()
    }

    pub(crate) fn factor_size(&self, f: usize) -> u32 {
        self.factors[f].size
    }

    pub(crate) fn factor_vars(&self, f: usize) -> &[usize] {
        &self.factors[f].vars
    }

    pub(crate) fn factor_is_encoded(&self, f: usize) -> bool {
        self.factors[f].codes.is_some()
    }

    /// The states where variable `var` has value `value`.
    pub(crate) fn var_is(&self, var: usize, value: Value) -> Bdd {
        let f = self.place[var].0;
        let inset: Vec<bool> = (0..self.factors[f].size)
            .map(|x| self.var_value(var, x) == value)
            .collect();
        self.set_bdd(f, &inset)
    }

    /// The states of `within` (all with one value of `i`) that, with
    /// `s^i = w` put in place, are valid goal states.
    pub(crate) fn goal_after_set(&self, within: &Bdd, i: usize, w: Value) -> Bdd {
        self.after_set(&self.goal, within, i, w)
    }

    /// The states of `within` where setting `s^i = w` enters a goal state
    /// that a subtask may not step into.
    pub(crate) fn untolerated_after_set(&self, within: &Bdd, i: usize, w: Value) -> Bdd {
        self.after_set(&self.untolerated, within, i, w)
    }

    /// Whether some state of `within` with factor `f` at `x` enters a goal
    /// state that a subtask may not step into when the factor moves to `to`.
    pub(crate) fn untolerated_after_move(&self, within: &Bdd, f: usize, x: u32, to: u32) -> bool {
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

    /// Questions asked so far (reported as the discovery's work).
    pub(crate) fn queries(&self) -> u64 {
        self.queries.get()
    }

    /// Some goal holds (and the state is valid).
    pub(crate) fn goal(&self) -> &Bdd {
        &self.goal
    }

    /// The factor of variable `var`, and its position in the factor.
    pub(crate) fn place(&self, var: usize) -> (usize, usize) {
        self.place[var]
    }

    /// Factor `f`: its variables, size and codes.
    pub(crate) fn factor(&self, f: usize) -> &Factor {
        &self.factors[f]
    }

    /// The signature class of value `x` of factor `f`.
    pub(crate) fn signature(&self, f: usize, x: u32) -> u32 {
        self.sig[f][x as usize]
    }

    /// One value of factor `f` per signature class, by class.
    pub(crate) fn representatives(&self, f: usize) -> &[u32] {
        &self.reps[f]
    }

    /// Whether the tuple of regions holds a valid non-terminal state (spec
    /// §5), where `region_of[i][v]` is the region of value `v` of variable
    /// `i`. Factors the goal does not read cannot decide it: every region
    /// tuple holds valid values of them.
    pub fn tuple_acts(
        &self,
        region_of: &[&[Option<usize>]],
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
                    fac.vars
                        .iter()
                        .all(|&i| region_of[i][self.var_value(i, x) as usize] == Some(tuple[i]))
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
pub(crate) fn cases(set: &BddVariableSet, guards: &[Bdd]) -> Vec<Bdd> {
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
pub(crate) fn add_mass(d: &mut Dist, w: Value, p: f64) {
    match d.iter_mut().find(|e| e.0 == w) {
        Some(e) => e.1 += p,
        None => d.push((w, p)),
    }
}
