//! Exact discovery: every valid, non-terminal (state, action) pair of the
//! compiled model, projected onto every variable.

use rayon::prelude::*;
use smallvec::SmallVec;

use super::evidence::{ChangedSet, Evidence, PairEvidence, LEFT};
use super::Discovery;
use crate::context::Context;
use crate::error::Error;
use crate::model::{Compiled, Value};
use crate::numeric::{same_dist, CHUNK};

/// A projected next-value distribution, sorted by symbol.
type Dist = SmallVec<[(Value, f64); 4]>;

fn same(a: &Dist, b: &Dist) -> bool {
    same_dist(a, b)
}

/// One outcome of a pair, as the exact pass keeps it: no copy of its
/// changes (they sit in one buffer per pair), no reward.
#[derive(Clone, Copy)]
struct Out {
    p: f64,
    /// The variables it changes.
    bits: u64,
    /// Its changed set: `bits`, or `ALL` when it ends the episode.
    changed: ChangedSet,
    left: bool,
    /// Its changes, as a range of the pair's buffer.
    changes: (u32, u32),
}

/// One chunk's findings: evidence plus the first context's distribution of
/// every pair (to compare chunks).
struct Chunk {
    actions: usize,
    read: u64,
    pairs: Vec<Vec<PairEvidence>>,
    reference: Vec<Vec<Option<Dist>>>,
}

impl Chunk {
    fn new(cm: &Compiled) -> Chunk {
        let a = cm.num_actions();
        let pairs = (0..cm.num_vars())
            .map(|i| vec![PairEvidence::default(); cm.space.radix(i) as usize * a])
            .collect();
        let reference = (0..cm.num_vars())
            .map(|i| vec![None; cm.space.radix(i) as usize * a])
            .collect();
        Chunk {
            actions: a,
            read: 0,
            pairs,
            reference,
        }
    }

    /// Fold the outcomes of one pair, in `outs` (their changes in `changes`),
    /// into every variable's evidence at its value in `values`.
    fn observe(&mut self, values: &[Value], a: usize, outs: &[Out], changes: &[(usize, Value)]) {
        let actions = self.actions;
        // What every variable's projection shares, computed once: the
        // variables some outcome changes, whether one leaves, and the
        // distinct changed sets.
        let mut touched = 0u64;
        let mut any_left = false;
        let mut sets: SmallVec<[ChangedSet; 8]> = SmallVec::new();
        for o in outs {
            touched |= o.bits;
            any_left |= o.left;
            if !sets.contains(&o.changed) {
                sets.push(o.changed);
            }
        }
        for (i, &v) in values.iter().enumerate() {
            let idx = v as usize * actions + a;
            let ev = &mut self.pairs[i][idx];
            ev.seen = true;
            for &c in &sets {
                if c.has_other_than(i) {
                    ev.add_exit(c);
                }
            }
            let reference = &mut self.reference[i][idx];
            if touched & (1 << i) == 0 && !any_left {
                // Fast path: the variable stays put in every outcome.
                match reference {
                    None => {
                        *reference = Some(smallvec::smallvec![(v, 1.0)]);
                        ev.stationary = true;
                    }
                    Some(r) => {
                        if !(r.len() == 1 && r[0].0 == v) {
                            ev.stationary = false;
                        }
                    }
                }
                continue;
            }
            let mut dist: Dist = SmallVec::new();
            for o in outs {
                let sym = if o.left {
                    LEFT
                } else if o.bits & (1 << i) == 0 {
                    v
                } else {
                    changes[o.changes.0 as usize..o.changes.1 as usize]
                        .iter()
                        .find(|&&(j, _)| j == i)
                        .map_or(v, |&(_, x)| x)
                };
                match dist.iter_mut().find(|(x, _)| *x == sym) {
                    Some(e) => e.1 += o.p,
                    None => dist.push((sym, o.p)),
                }
                if sym != v {
                    if sym != LEFT {
                        ev.add_next(sym);
                    }
                    ev.add_change(o.changed);
                }
            }
            dist.sort_unstable_by_key(|e| e.0);
            match reference {
                None => {
                    *reference = Some(dist);
                    ev.stationary = true;
                }
                Some(r) => {
                    if ev.stationary && !same(r, &dist) {
                        ev.stationary = false;
                    }
                }
            }
        }
    }

    fn merge(mut self, other: Chunk) -> Chunk {
        self.read += other.read;
        for i in 0..self.pairs.len() {
            for idx in 0..self.pairs[i].len() {
                let theirs = &other.pairs[i][idx];
                if !theirs.seen {
                    continue;
                }
                let mine_seen = self.pairs[i][idx].seen;
                let stationary = if mine_seen {
                    let agree = match (&self.reference[i][idx], &other.reference[i][idx]) {
                        (Some(x), Some(y)) => same(x, y),
                        _ => true,
                    };
                    self.pairs[i][idx].stationary && theirs.stationary && agree
                } else {
                    self.reference[i][idx] = other.reference[i][idx].clone();
                    theirs.stationary
                };
                self.pairs[i][idx].absorb(theirs);
                self.pairs[i][idx].stationary = stationary;
            }
        }
        self
    }
}

/// Evidence tables alive at once: one per group of chunks, and the merge.
pub(crate) fn accumulators() -> u128 {
    2 * rayon::current_num_threads() as u128 + 1
}

/// Bytes of one set of per-pair tables of `cm`, `per_pair` bytes a pair.
pub(crate) fn pair_tables(cm: &Compiled, per_pair: usize) -> u128 {
    let pairs: u128 = (0..cm.num_vars())
        .map(|i| cm.space.radix(i) as u128 * cm.num_actions() as u128)
        .sum();
    pairs * per_pair as u128
}

/// Run the exact analysis over every valid, non-terminal state.
pub fn discover_exact(cm: &Compiled, ctx: &Context) -> Result<Evidence, Error> {
    cm.check_limit(ctx)?;
    let per_pair = std::mem::size_of::<PairEvidence>() + std::mem::size_of::<Option<Dist>>();
    ctx.reserve(
        "the exact discovery's evidence tables",
        accumulators() * pair_tables(cm, per_pair),
    )?;
    let total = cm.space.len() as u64;
    let progress = ctx.progress();
    progress.phase("discovery", total);
    let chunk = CHUNK;
    let chunks: Vec<(u64, u64)> = (0..total.div_ceil(chunk))
        .map(|k| (k * chunk, ((k + 1) * chunk).min(total)))
        .collect();
    // A few groups of chunks per thread, each folded into one table: the
    // number of tables alive stays bounded whatever rayon's splitting.
    let group = chunks
        .len()
        .div_ceil(2 * rayon::current_num_threads())
        .max(1);
    let merged = chunks
        .par_chunks(group)
        .map(|g| {
            let mut acc = Chunk::new(cm);
            let mut outs: SmallVec<[Out; 8]> = SmallVec::new();
            let mut changes: SmallVec<[(usize, Value); 16]> = SmallVec::new();
            let mut values = vec![0; cm.num_vars()];
            for &(lo, hi) in g {
                for s in lo..hi {
                    cm.space.decode(s, &mut values);
                    if !cm.is_valid_values(values.as_slice()) || cm.is_terminal_values(s, &values) {
                        continue;
                    }
                    for a in 0..cm.num_actions() {
                        outs.clear();
                        changes.clear();
                        cm.for_each_delta(s, &values, a, |d| {
                            let lo = changes.len() as u32;
                            changes.extend_from_slice(d.changes);
                            let bits = d.changes.iter().fold(0u64, |b, &(j, _)| b | 1 << j);
                            outs.push(Out {
                                p: d.p,
                                bits,
                                changed: if d.terminal || d.left {
                                    ChangedSet::ALL
                                } else {
                                    ChangedSet(bits)
                                },
                                left: d.left,
                                changes: (lo, changes.len() as u32),
                            });
                        });
                        acc.observe(&values, a, &outs, &changes);
                        acc.read += 1;
                    }
                }
                progress.advance(hi - lo);
            }
            acc
        })
        .reduce(|| Chunk::new(cm), Chunk::merge);
    Ok(Evidence {
        actions: cm.num_actions(),
        pairs: merged.pairs,
        present: super::present_values(cm),
        how: Discovery::Exact { pairs: merged.read },
    })
}
