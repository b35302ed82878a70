//! Progress of long work, told to the caller: the library never prints.
//!
//! There is one mechanism. Long work reads a `&dyn Progress` from its run
//! context ([`crate::context::Context::progress`]) and tells it of the units
//! of work done, in batches (every `Fn(u64) + Sync` closure is a
//! [`Progress`] that only counts). Work
//! made of several passes announces each with [`Progress::phase`] and the
//! units it expects; where the end is not known in advance (value iteration
//! stops when it converges), the expected total is an estimate that
//! [`Progress::estimate`] revises as the work goes on. The command line
//! draws a bar from these calls; [`Quiet`] ignores them.

/// A receiver of progress reports. Calls may come from several threads.
pub trait Progress: Sync {
    /// `n` more units of the current phase are done.
    fn advance(&self, n: u64);

    /// A new phase begins, described by `what`, of `total` units (an
    /// estimate where the work's end is not known in advance).
    fn phase(&self, what: &str, total: u64) {
        let _ = (what, total);
    }

    /// The current phase is now expected to take `total` units in all.
    fn estimate(&self, total: u64) {
        let _ = total;
    }
}

/// Every counting closure is a [`Progress`] that ignores phases.
impl<F: Fn(u64) + Sync + ?Sized> Progress for F {
    fn advance(&self, n: u64) {
        self(n)
    }
}

/// Progress that nobody watches.
#[derive(Clone, Copy, Debug, Default)]
pub struct Quiet;

impl Progress for Quiet {
    fn advance(&self, _: u64) {}
}

/// Progress that only counts into another's current phase: for work done
/// in parallel pieces inside one phase (the runs of a learning session),
/// whose own phases would restart the shared bar.
#[derive(Clone, Copy)]
pub struct Steps<'a>(pub &'a dyn Progress);

impl Progress for Steps<'_> {
    fn advance(&self, n: u64) {
        self.0.advance(n);
    }
}

/// The total sweeps that value iteration at `sweeps` sweeps, with Bellman
/// residuals `first` (after the first sweep) and `last` (after the latest),
/// will take to bring the residual to `tolerance`, if the residual keeps
/// shrinking at its average rate so far; at most `cap`. With no shrinking
/// yet, the cap.
pub fn sweeps_estimate(sweeps: usize, first: f64, last: f64, tolerance: f64, cap: usize) -> usize {
    if last <= tolerance {
        return sweeps;
    }
    let shrinking = last.partial_cmp(&first) == Some(std::cmp::Ordering::Less);
    if sweeps < 2
        || !shrinking
        || last.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        || !first.is_finite()
    {
        return cap.max(sweeps);
    }
    // Residual ≈ first · ρ^(k−1).
    let rate = (last / first).ln() / (sweeps - 1) as f64;
    let more = ((tolerance / last).ln() / rate).ceil();
    if !more.is_finite() || more < 0.0 {
        return cap.max(sweeps);
    }
    (sweeps as f64 + more).min(cap as f64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};

    #[test]
    fn closures_count_and_ignore_phases() {
        let seen = AtomicU64::new(0);
        let count = |n: u64| {
            seen.fetch_add(n, Ordering::Relaxed);
        };
        let p: &dyn Progress = &count;
        p.phase("reading", 10);
        p.advance(3);
        p.estimate(20);
        p.advance(4);
        assert_eq!(seen.load(Ordering::Relaxed), 7);
    }

    #[test]
    fn sweep_estimate_follows_a_geometric_residual() {
        // Residual 1 after sweep 1, 0.5 after sweep 2: halving per sweep,
        // 1e-3 is reached after sweep 11 (2^-10 < 1e-3).
        assert_eq!(sweeps_estimate(2, 1.0, 0.5, 1e-3, 1000), 11);
        // Capped.
        assert_eq!(sweeps_estimate(2, 1.0, 0.5, 1e-3, 5), 5);
        // Converged: the sweeps so far.
        assert_eq!(sweeps_estimate(7, 1.0, 1e-4, 1e-3, 1000), 7);
        // Not shrinking, or too early to say: the cap.
        assert_eq!(sweeps_estimate(3, 1.0, 1.0, 1e-3, 1000), 1000);
        assert_eq!(sweeps_estimate(1, 1.0, 1.0, 1e-3, 1000), 1000);
        assert_eq!(sweeps_estimate(3, f64::INFINITY, 1.0, 1e-3, 1000), 1000);
    }
}
