//! The clauses of a rule action indexed by the value of one variable, so
//! that finding the clause whose guard holds reads only the clauses that
//! can hold there. A construct lowered to 65,536 cases (a comparison or a
//! copy between variables) is one clause per value it reads: without the
//! index every step of the sampler and every exact outcome scanned them
//! all.
//!
//! **Which variable.** The one that the most guards constrain. For each
//! clause, the values of that variable where its guard can hold are found
//! from the guard's structure, never by evaluating it per value: an
//! interval list, exact where the guard is a function of the variable
//! alone (so that `else`, the negation of the earlier guards, is exact
//! too), and an over-approximation otherwise (an unconstrained clause is a
//! candidate everywhere).
//!
//! **Same answers.** Candidates keep the clauses' order, and each is still
//! evaluated in full, so the first clause that holds is the one a scan
//! finds. The index is built only where it pays and stays small: at least
//! [`MIN_CLAUSES`] clauses, and at most [`SPREAD`] entries per clause and
//! value on average.

use super::types::{Clause, CmpOp, Cond, Model, Placement, Value};

/// Rules with fewer clauses are scanned.
pub const MIN_CLAUSES: usize = 16;

/// The index holds at most this many entries per clause and per value of
/// its variable, on average; above it the clauses are scanned.
pub const SPREAD: usize = 4;

/// The largest domain of an indexed variable.
const MAX_RADIX: usize = 1 << 22;

/// Candidate clauses per value of one variable, in compressed rows.
#[derive(Clone, Debug)]
pub struct ClauseIndex {
    var: usize,
    /// `start[v]..start[v + 1]` in `clauses`: the candidates at value `v`.
    start: Vec<u32>,
    clauses: Vec<u32>,
}

impl ClauseIndex {
    /// The index of `clauses`, where it pays.
    pub fn new(model: &Model, clauses: &[Clause]) -> Option<ClauseIndex> {
        if clauses.len() < MIN_CLAUSES || clauses.len() > u32::MAX as usize {
            return None;
        }
        let var = busiest_var(model, clauses)?;
        let radix = model.vars[var].labels.len();
        if radix > MAX_RADIX {
            return None;
        }
        let sets: Vec<Set> = clauses
            .iter()
            .map(|c| values_where(model, &c.guard, var, radix as Value).set)
            .collect();
        let total: usize = sets.iter().map(|s| s.len()).sum();
        if total > SPREAD * (clauses.len() + radix) {
            return None;
        }
        let mut count = vec![0u32; radix + 1];
        for s in &sets {
            for &(lo, hi) in &s.0 {
                for v in lo..hi {
                    count[v as usize + 1] += 1;
                }
            }
        }
        for v in 0..radix {
            count[v + 1] += count[v];
        }
        let mut fill = count.clone();
        let mut out = vec![0u32; total];
        for (k, s) in sets.iter().enumerate() {
            for &(lo, hi) in &s.0 {
                for v in lo..hi {
                    out[fill[v as usize] as usize] = k as u32;
                    fill[v as usize] += 1;
                }
            }
        }
        Some(ClauseIndex {
            var,
            start: count,
            clauses: out,
        })
    }

    /// The candidate clauses (indices, in order) where the indexed
    /// variable has the value it has in `values`.
    #[inline]
    pub fn candidates(&self, values: &[Value]) -> &[u32] {
        let v = values[self.var] as usize;
        &self.clauses[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// The variable whose value the most guards constrain, if enough do for
/// an index to discriminate.
fn busiest_var(model: &Model, clauses: &[Clause]) -> Option<usize> {
    let mut count = vec![0usize; model.vars.len()];
    for c in clauses {
        let mut seen = vec![false; model.vars.len()];
        mentioned(model, &c.guard, &mut seen);
        for (n, s) in count.iter_mut().zip(seen) {
            *n += usize::from(s);
        }
    }
    let (var, &n) = count
        .iter()
        .enumerate()
        .max_by_key(|&(i, &n)| (n, usize::MAX - i))?;
    (n * 2 >= clauses.len()).then_some(var)
}

/// The variables `c` compares directly.
fn mentioned(model: &Model, c: &Cond, seen: &mut [bool]) {
    match c {
        Cond::True => {}
        Cond::Cmp { var, .. } | Cond::In { var, .. } => seen[*var] = true,
        Cond::At { object, .. } => match &model.objects[*object].placement {
            Placement::CellVar { var } => seen[*var] = true,
            // An encoded object on a cell pins each of its variables.
            Placement::Encoded { vars, .. } => vars.iter().for_each(|&v| seen[v] = true),
        },
        Cond::And(cs) | Cond::Or(cs) => cs.iter().for_each(|c| mentioned(model, c, seen)),
        Cond::Not(c) => mentioned(model, c, seen),
    }
}

/// A set of values as sorted, disjoint, non-adjacent half-open intervals.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Set(Vec<(Value, Value)>);

impl Set {
    fn all(radix: Value) -> Set {
        Set(if radix == 0 { vec![] } else { vec![(0, radix)] })
    }

    fn interval(lo: Value, hi: Value) -> Set {
        Set(if lo < hi { vec![(lo, hi)] } else { vec![] })
    }

    fn len(&self) -> usize {
        self.0.iter().map(|&(lo, hi)| (hi - lo) as usize).sum()
    }

    /// From any intervals: sorted and merged.
    fn normal(mut v: Vec<(Value, Value)>) -> Set {
        v.retain(|&(lo, hi)| lo < hi);
        v.sort_unstable();
        let mut out: Vec<(Value, Value)> = Vec::with_capacity(v.len());
        for (lo, hi) in v {
            match out.last_mut() {
                Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
                _ => out.push((lo, hi)),
            }
        }
        Set(out)
    }

    fn union(&self, o: &Set) -> Set {
        Set::normal(self.0.iter().chain(&o.0).copied().collect())
    }

    fn intersect(&self, o: &Set) -> Set {
        let (mut i, mut j, mut out) = (0, 0, Vec::new());
        while i < self.0.len() && j < o.0.len() {
            let (a, b) = (self.0[i], o.0[j]);
            let (lo, hi) = (a.0.max(b.0), a.1.min(b.1));
            if lo < hi {
                out.push((lo, hi));
            }
            if a.1 < b.1 {
                i += 1;
            } else {
                j += 1;
            }
        }
        Set(out)
    }

    fn complement(&self, radix: Value) -> Set {
        let mut out = Vec::with_capacity(self.0.len() + 1);
        let mut at = 0;
        for &(lo, hi) in &self.0 {
            if at < lo {
                out.push((at, lo));
            }
            at = hi;
        }
        if at < radix {
            out.push((at, radix));
        }
        Set(out)
    }
}

/// The values of `var` where `c` can hold, and whether that is exact (`c`
/// holds at exactly those values, whatever the other variables).
struct Where {
    set: Set,
    exact: bool,
}

fn values_where(model: &Model, c: &Cond, var: usize, radix: Value) -> Where {
    let exact = |set| Where { set, exact: true };
    let anywhere = || Where {
        set: Set::all(radix),
        exact: false,
    };
    match c {
        Cond::True => exact(Set::all(radix)),
        Cond::Cmp { var: v, op, value } if *v == var => {
            let x = (*value).min(radix);
            exact(match op {
                CmpOp::Eq => Set::interval(x, (x + 1).min(radix)),
                CmpOp::Ne => Set::interval(x, (x + 1).min(radix)).complement(radix),
                CmpOp::Lt => Set::interval(0, x),
                CmpOp::Le => Set::interval(0, (x + 1).min(radix)),
                CmpOp::Gt => Set::interval((x + 1).min(radix), radix),
                CmpOp::Ge => Set::interval(x, radix),
            })
        }
        Cond::In { var: v, values } if *v == var => exact(Set::normal(
            values
                .iter()
                .filter(|&&x| x < radix)
                .map(|&x| (x, x + 1))
                .collect(),
        )),
        Cond::At { object, cell } => match &model.objects[*object].placement {
            Placement::CellVar { var: v } if *v == var && *cell < radix => {
                exact(Set::interval(*cell, *cell + 1))
            }
            // The cell's code of `var`: exact when it is the object's only
            // variable, an over-approximation otherwise (other cells share
            // that value of `var`).
            Placement::Encoded { vars, codes } => match vars.iter().position(|&v| v == var) {
                Some(k) => {
                    let x = codes[*cell as usize][k].min(radix);
                    Where {
                        set: Set::interval(x, (x + 1).min(radix)),
                        exact: vars.len() == 1,
                    }
                }
                None => anywhere(),
            },
            _ => anywhere(),
        },
        Cond::And(cs) => {
            let mut set = Set::all(radix);
            let mut all_exact = true;
            for c in cs {
                let w = values_where(model, c, var, radix);
                all_exact &= w.exact;
                set = set.intersect(&w.set);
            }
            Where {
                set,
                exact: all_exact,
            }
        }
        Cond::Or(cs) => {
            let mut set = Set(Vec::new());
            let mut all_exact = true;
            for c in cs {
                let w = values_where(model, c, var, radix);
                all_exact &= w.exact;
                set = set.union(&w.set);
            }
            Where {
                set,
                exact: all_exact,
            }
        }
        Cond::Not(c) => {
            let w = values_where(model, c, var, radix);
            if w.exact {
                exact(w.set.complement(radix))
            } else {
                anywhere()
            }
        }
        _ => anywhere(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_combine_as_intervals() {
        let a = Set::normal(vec![(5, 8), (0, 2), (1, 3)]);
        assert_eq!(a, Set(vec![(0, 3), (5, 8)]));
        assert_eq!(a.complement(10), Set(vec![(3, 5), (8, 10)]));
        let b = Set::interval(2, 6);
        assert_eq!(a.intersect(&b), Set(vec![(2, 3), (5, 6)]));
        assert_eq!(a.union(&b), Set(vec![(0, 8)]));
        assert_eq!(a.len(), 6);
    }
}
