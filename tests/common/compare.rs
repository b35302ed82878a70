//! Comparing what two discovery paths found: evidence pair by pair, and
//! region models slot by slot.

use porl::decompose::Evidence;
use porl::model::Compiled;
use porl::subtasks::RegionModels;
use porl::subtasks::Slot;

/// The first difference between two evidences, if any: seen, stationarity
/// (where seen), next values, exit sets and change sets, as sets.
pub fn evidence_difference(cm: &Compiled, a: &Evidence, b: &Evidence) -> Option<String> {
    for i in 0..cm.num_vars() {
        for v in 0..cm.space.radix(i) as u32 {
            for act in 0..cm.num_actions() {
                let (x, y) = (a.pair(i, v, act), b.pair(i, v, act));
                let name = format!(
                    "{}={} {}",
                    cm.model.vars[i].name,
                    cm.model.label(i, v),
                    cm.model.actions[act].name
                );
                if x.seen != y.seen {
                    return Some(format!("{name}: seen {} vs {}", x.seen, y.seen));
                }
                if !x.seen {
                    continue;
                }
                if x.stationary != y.stationary {
                    return Some(format!(
                        "{name}: stationary {} vs {}",
                        x.stationary, y.stationary
                    ));
                }
                let sorted = |s: &[u32]| {
                    let mut s = s.to_vec();
                    s.sort();
                    s
                };
                if sorted(&x.next) != sorted(&y.next) {
                    return Some(format!("{name}: next {:?} vs {:?}", x.next, y.next));
                }
                let sets = |s: &[porl::decompose::ChangedSet]| {
                    let mut s: Vec<u64> = s.iter().map(|c| c.0).collect();
                    s.sort();
                    s
                };
                if sets(&x.exit_sets) != sets(&y.exit_sets) {
                    return Some(format!(
                        "{name}: exit sets {:?} vs {:?}",
                        x.exit_sets, y.exit_sets
                    ));
                }
                if sets(&x.change_sets) != sets(&y.change_sets) {
                    return Some(format!(
                        "{name}: change sets {:?} vs {:?}",
                        x.change_sets, y.change_sets
                    ));
                }
            }
        }
    }
    None
}

/// The first slot where two region models of the same hierarchy differ
/// (rewards and probabilities to 1e-9).
pub fn slots_difference(cm: &Compiled, x: &RegionModels, y: &RegionModels) -> Option<String> {
    if x.keys != y.keys {
        return Some(format!("subtasks {:?} vs {:?}", x.keys, y.keys));
    }
    let (xs, ys) = (x.slots(), y.slots());
    if xs.len() != ys.len() {
        return Some(format!("{} slots vs {}", xs.len(), ys.len()));
    }
    for (k, (p, q)) in xs.iter().zip(ys).enumerate() {
        let same = match (p, q) {
            (
                Slot::Allowed {
                    reward: r1,
                    dist: d1,
                },
                Slot::Allowed {
                    reward: r2,
                    dist: d2,
                },
            ) => {
                (r1 - r2).abs() <= 1e-9
                    && d1.len() == d2.len()
                    && d1
                        .iter()
                        .zip(d2)
                        .all(|(a, b)| a.0 == b.0 && (a.1 - b.1).abs() <= 1e-9)
            }
            _ => p == q,
        };
        if !same {
            let a = cm.num_actions();
            return Some(format!(
                "slot {k} (action {}): {p:?} vs {q:?}",
                cm.model.actions[k % a].name
            ));
        }
    }
    None
}
