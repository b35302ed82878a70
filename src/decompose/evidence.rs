//! What the projection analysis needs to know about each projected pair
//! `(v, a)` of each variable, whichever path (exact or sampled) found it.

use smallvec::SmallVec;

use crate::model::Value;

/// A set of changed variables, as a bit mask, or [`ChangedSet::ALL`] when the
/// outcome ends the episode (every variable plus the goal flag).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChangedSet(pub u64);

impl ChangedSet {
    /// Termination: every variable and the goal flag.
    pub const ALL: ChangedSet = ChangedSet(u64::MAX);

    /// The set `{i}`.
    pub fn single(i: usize) -> ChangedSet {
        ChangedSet(1 << i)
    }

    /// Whether the set is `ALL`.
    pub fn is_all(self) -> bool {
        self == ChangedSet::ALL
    }

    /// Whether variable `i` is in the set.
    pub fn contains(self, i: usize) -> bool {
        self.is_all() || self.0 & (1 << i) != 0
    }

    /// Whether some variable other than `i` is in the set.
    pub fn has_other_than(self, i: usize) -> bool {
        self.is_all() || self.0 & !(1 << i) != 0
    }

    /// `{x, y}` or `ALL`, with the variables' names.
    pub fn render(self, names: &[String]) -> String {
        if self.is_all() {
            return "ALL".to_string();
        }
        let parts: Vec<&str> = names
            .iter()
            .enumerate()
            .filter(|&(i, _)| self.contains(i))
            .map(|(_, n)| n.as_str())
            .collect();
        format!("{{{}}}", parts.join(", "))
    }
}

/// The projected next symbol of a terminal outcome that leaves the state
/// space: it has no value of its own.
pub const LEFT: Value = Value::MAX;

/// What is known about one projected pair `(v, a)` of one variable.
#[derive(Clone, Debug, Default)]
pub struct PairEvidence {
    /// Seen in at least one valid, non-terminal context.
    pub seen: bool,
    /// The projected next-value distribution is the same in every context.
    pub stationary: bool,
    /// Projected next values other than `v` (never [`LEFT`]).
    pub next: SmallVec<[Value; 4]>,
    /// Changed sets of outcomes that change another variable or terminate.
    pub exit_sets: SmallVec<[ChangedSet; 4]>,
    /// Changed sets of outcomes that change this variable (exits when the
    /// pair is not stationary).
    pub change_sets: SmallVec<[ChangedSet; 4]>,
}

impl PairEvidence {
    pub(crate) fn add_next(&mut self, v: Value) {
        if !self.next.contains(&v) {
            self.next.push(v);
        }
    }

    pub(crate) fn add_exit(&mut self, c: ChangedSet) {
        if !self.exit_sets.contains(&c) {
            self.exit_sets.push(c);
        }
    }

    pub(crate) fn add_change(&mut self, c: ChangedSet) {
        if !self.change_sets.contains(&c) {
            self.change_sets.push(c);
        }
    }

    /// Union of another chunk's evidence for the same pair; stationarity is
    /// decided by the caller, which compares reference distributions.
    pub(crate) fn absorb(&mut self, other: &PairEvidence) {
        self.seen |= other.seen;
        for &v in &other.next {
            self.add_next(v);
        }
        for &c in &other.exit_sets {
            self.add_exit(c);
        }
        for &c in &other.change_sets {
            self.add_change(c);
        }
    }
}

/// Evidence for every variable: `pairs[i][v * actions + a]`, plus which
/// values of each variable occur in a valid state.
#[derive(Clone, Debug)]
pub struct Evidence {
    pub actions: usize,
    pub pairs: Vec<Vec<PairEvidence>>,
    /// `present[i][v]`: value `v` of variable `i` occurs in some valid state.
    pub present: Vec<Vec<bool>>,
    /// Region-independent abstract-state candidates are found later; this
    /// keeps the distinct value tuples' projections needed for that step.
    pub how: super::Discovery,
}

impl Evidence {
    /// The evidence of pair `(v, a)` of variable `i`.
    pub fn pair(&self, i: usize, v: Value, a: usize) -> &PairEvidence {
        &self.pairs[i][v as usize * self.actions + a]
    }
}
