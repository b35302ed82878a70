//! Learning curves: episodes binned on primitive steps, averaged over runs.
//!
//! For each run and each bin `(lo, hi]` of cumulative primitive steps, the
//! run's value is the mean return of its episodes that ended in the bin. A
//! point of the curve is the mean of those run values, with their minimum
//! and maximum as the band. A run with no episode ending in a bin (a long
//! episode spans it) does not count there.

use super::Episode;

/// One point of a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// The bin's upper edge, in primitive steps.
    pub steps: f64,
    pub mean: f64,
    pub min: f64,
    pub max: f64,
    /// Runs with an episode in the bin.
    pub runs: u32,
}

/// Bin edges from `lo` to `hi` primitive steps: geometric with
/// `per_decade` bins per factor of ten when `log`, else `per_decade * 10`
/// equal bins.
pub fn edges(lo: u64, hi: u64, per_decade: u32, log: bool) -> Vec<f64> {
    let lo = lo.max(1) as f64;
    let hi = (hi as f64).max(lo + 1.0);
    if log {
        let decades = (hi / lo).log10();
        let n = ((decades * per_decade as f64).ceil() as usize).max(1);
        let mut e: Vec<f64> = (0..=n)
            .map(|k| lo * 10f64.powf(decades * k as f64 / n as f64))
            .collect();
        // Include the first episode: the first bin starts just below it.
        e[0] = lo - 0.5;
        e
    } else {
        let n = (per_decade * 10).max(1) as usize;
        let width = hi / n as f64;
        (0..=n).map(|k| width * k as f64).collect()
    }
}

/// Whether a log step axis helps: the episodes span over two decades.
pub fn wants_log(episodes: &[&[Episode]]) -> bool {
    let lo = episodes
        .iter()
        .flat_map(|e| e.iter())
        .map(|e| e.steps)
        .min()
        .unwrap_or(1)
        .max(1);
    let hi = episodes
        .iter()
        .flat_map(|e| e.iter())
        .map(|e| e.steps)
        .max()
        .unwrap_or(1);
    hi as f64 / lo as f64 > 100.0
}

/// The curve of one method's episodes (all runs) over `edges`.
pub fn curve(episodes: &[Episode], runs: u32, edges: &[f64]) -> Vec<Point> {
    let bins = edges.len().saturating_sub(1);
    // sums[run][bin], counts[run][bin]
    let mut sums = vec![vec![0.0f64; bins]; runs as usize];
    let mut counts = vec![vec![0u64; bins]; runs as usize];
    for e in episodes {
        let x = e.steps as f64;
        // First edge at or above x.
        let k = edges.partition_point(|&edge| edge < x);
        if k == 0 || k > bins || e.run >= runs {
            continue;
        }
        sums[e.run as usize][k - 1] += e.ret;
        counts[e.run as usize][k - 1] += 1;
    }
    (0..bins)
        .filter_map(|b| {
            let vals: Vec<f64> = (0..runs as usize)
                .filter(|&r| counts[r][b] > 0)
                .map(|r| sums[r][b] / counts[r][b] as f64)
                .collect();
            if vals.is_empty() {
                return None;
            }
            Some(Point {
                steps: edges[b + 1],
                mean: vals.iter().sum::<f64>() / vals.len() as f64,
                min: vals.iter().copied().fold(f64::INFINITY, f64::min),
                max: vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                runs: vals.len() as u32,
            })
        })
        .collect()
}

/// The return that counts as `fraction` of the optimum `opt` (for a
/// negative optimum, within `1 - fraction` of its magnitude below it).
pub fn threshold(opt: f64, fraction: f64) -> f64 {
    opt - (1.0 - fraction) * opt.abs()
}

/// The primitive steps at the end of the first bin where the mean over all
/// `runs` runs reaches `target`, or `None`.
pub fn steps_to_reach(points: &[Point], runs: u32, target: f64) -> Option<f64> {
    points
        .iter()
        .find(|p| p.runs == runs && p.mean >= target)
        .map(|p| p.steps)
}

/// The mean over runs of each run's mean return over its episodes that
/// ended in the last `fraction` of the steps (runs weigh equally, however
/// many episodes they finished).
pub fn final_mean(episodes: &[Episode], steps: u64, fraction: f64) -> Option<f64> {
    let from = steps as f64 * (1.0 - fraction);
    let mut per: std::collections::BTreeMap<u32, (f64, u64)> = Default::default();
    for e in episodes.iter().filter(|e| e.steps as f64 > from) {
        let r = per.entry(e.run).or_default();
        r.0 += e.ret;
        r.1 += 1;
    }
    (!per.is_empty())
        .then(|| per.values().map(|&(s, n)| s / n as f64).sum::<f64>() / per.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(run: u32, steps: u64, ret: f64) -> Episode {
        Episode {
            run,
            episode: 0,
            steps,
            ret,
            length: 1,
        }
    }

    #[test]
    fn bins_average_runs_and_band() {
        let e = edges(1, 100, 1, false); // 10 bins of 10 steps
        assert_eq!(e.len(), 11);
        let eps = [
            ep(0, 5, -10.0),
            ep(0, 7, -20.0),
            ep(1, 9, -30.0),
            ep(0, 15, -1.0),
        ];
        let c = curve(&eps, 2, &e);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].runs, 2);
        assert!((c[0].mean - (-15.0 + -30.0) / 2.0).abs() < 1e-12);
        assert_eq!(c[0].min, -30.0);
        assert_eq!(c[0].max, -15.0);
        assert_eq!(c[1].runs, 1);
        // Only a bin with every run counts towards reaching a target.
        assert_eq!(steps_to_reach(&c, 2, -25.0), Some(10.0));
        assert_eq!(steps_to_reach(&c, 2, -5.0), None);
    }

    #[test]
    fn log_edges_cover_the_range() {
        let e = edges(10, 1_000_000, 5, true);
        assert_eq!(e.len(), 26);
        assert!(e[0] < 10.0);
        assert!((e[25] - 1e6).abs() < 1e-3);
        assert!(e.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn threshold_of_negative_and_positive_optimum() {
        assert!((threshold(-10.0, 0.95) - -10.5).abs() < 1e-12);
        assert!((threshold(900.0, 0.95) - 855.0).abs() < 1e-12);
    }
}
