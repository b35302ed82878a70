//! `porl learn` as one value: every (method, run) of a session, run in
//! parallel, their learning curves on shared bins, the steps each method
//! took to reach a fraction of the optimum, and po-hrl's ratios against the
//! others. The command line renders a [`LearnReport`] (text, CSV, plot).

use std::time::Instant;

use rayon::prelude::*;

use super::{curve, run, Episode, LearnOptions, Method};
use crate::context::Context;
use crate::error::Error;
use crate::model::Compiled;
use crate::progress::Steps;
use crate::solve::{solve_flat, SolveOptions};

/// Bins per decade of primitive steps, for the curves and the measurements.
pub const PER_DECADE: u32 = 16;

/// The fraction of the optimal mean return a method must reach.
pub const FRACTION: f64 = 0.95;

/// A learning session: which methods, with how many steps per run each,
/// how many runs, and the settings they share.
#[derive(Clone, Debug)]
pub struct Session {
    /// Each method with its own steps per run.
    pub methods: Vec<(Method, u64)>,
    pub runs: u32,
    pub seed: u64,
    /// Shared settings (`steps` is replaced by each method's own).
    pub options: LearnOptions,
}

/// One method's runs.
#[derive(Clone, Debug)]
pub struct MethodReport {
    pub method: Method,
    /// Steps per run.
    pub steps: u64,
    /// Every episode of every run, by run.
    pub episodes: Vec<Episode>,
    /// Facts about the runs, `RUN: note`.
    pub notes: Vec<(u32, String)>,
    /// Seconds of all its runs together.
    pub secs: f64,
    /// The curve on the session's bins.
    pub curve: Vec<curve::Point>,
    /// Mean return (per run, then over runs) in the last 10% of steps.
    pub final_mean: Option<f64>,
    /// Steps to reach [`FRACTION`] of the optimum, if it did.
    pub reach: Option<f64>,
}

/// Everything `porl learn` reports.
#[derive(Clone, Debug)]
pub struct LearnReport {
    /// The optimum at the start distribution, or why there is none.
    pub optimum: Result<f64, String>,
    pub methods: Vec<MethodReport>,
    /// The bins' edges, and whether they are logarithmic.
    pub edges: Vec<f64>,
    pub log: bool,
}

/// A ratio of steps to the target, `other : po-hrl`.
#[derive(Clone, Debug, PartialEq)]
pub enum Ratio {
    /// Both reached it: `other / po-hrl`.
    Measured(f64),
    /// po-hrl reached it, the other not within its budget: more than this.
    MoreThan(f64),
    /// po-hrl did not reach it.
    Unknown,
}

impl LearnReport {
    /// po-hrl's ratio against every other method: `(po-hrl's index, the
    /// other's index, ratio)`.
    pub fn ratios(&self) -> Vec<(usize, usize, Ratio)> {
        let mut out = Vec::new();
        for (k, p) in self.methods.iter().enumerate() {
            if p.method != Method::PoHrl {
                continue;
            }
            for (j, o) in self.methods.iter().enumerate() {
                if o.method == Method::PoHrl {
                    continue;
                }
                let r = match (p.reach, o.reach) {
                    (Some(a), Some(b)) => Ratio::Measured(b / a),
                    (Some(a), None) => Ratio::MoreThan(o.steps as f64 / a),
                    (None, _) => Ratio::Unknown,
                };
                out.push((k, j, r));
            }
        }
        out
    }

    /// The target return: [`FRACTION`] of the optimum.
    pub fn target(&self) -> Option<f64> {
        self.optimum
            .as_ref()
            .ok()
            .map(|&o| curve::threshold(o, FRACTION))
    }
}

/// The optimal mean return at the start distribution by flat value
/// iteration, with its seconds, or why it is missing.
pub fn optimum(cm: &Compiled, ctx: &Context) -> Result<(f64, f64), String> {
    let t = Instant::now();
    let sol = solve_flat(cm, &SolveOptions::default(), &ctx.quiet())
        .map_err(|e| format!("optimum omitted: {e}"))?;
    if !sol.converged {
        return Err(format!(
            "optimum omitted: value iteration did not converge in {} sweeps",
            sol.sweeps
        ));
    }
    let start = cm
        .start_states(ctx)
        .map_err(|e| format!("optimum omitted: {e}"))?;
    Ok((sol.mean_value(cm, &start), t.elapsed().as_secs_f64()))
}

/// How many runs may go at once: one per core, and no more of the largest
/// flat run than the memory budget holds at once.
fn parallel_runs(cm: &Compiled, methods: &[(Method, u64)], ctx: &Context) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let largest = methods
        .iter()
        .filter_map(|(m, _)| m.memory(cm))
        .max()
        .unwrap_or(0);
    let fit = (ctx.max_memory() as u128)
        .checked_div(largest)
        .map_or(u128::MAX, |n| n.max(1));
    cores.min(fit.min(usize::MAX as u128) as usize).max(1)
}

/// The episodes one run may keep: an equal share, for every run of the
/// session, of the memory budget left when the largest tables of the runs
/// that go at once are set aside. The same for every run, so that the
/// outcome does not depend on the schedule.
fn record_share(cm: &Compiled, session: &Session, threads: usize, ctx: &Context) -> u64 {
    let tables = session
        .methods
        .iter()
        .filter_map(|(m, _)| m.memory(cm))
        .max()
        .unwrap_or(0)
        .saturating_mul(threads as u128);
    let left = u128::from(ctx.max_memory()).saturating_sub(tables);
    let runs = u128::from(session.runs) * session.methods.len().max(1) as u128;
    let each = left / runs.max(1) / std::mem::size_of::<Episode>() as u128;
    u64::try_from(each).unwrap_or(u64::MAX)
}

/// The outcome of one (method, run) job: its episodes, notes and seconds.
type Job = (Vec<Episode>, Vec<String>, f64);

/// Run every (method, run) of `session`, in parallel, and measure the
/// curves against `optimum`. The context's progress is told of the steps of
/// every run, in one phase of their total.
pub fn session(
    cm: &Compiled,
    session: &Session,
    optimum: Result<f64, String>,
    ctx: &Context,
) -> Result<LearnReport, Error> {
    let total: u64 = session
        .methods
        .iter()
        .map(|&(_, steps)| steps.saturating_mul(u64::from(session.runs)))
        .sum();
    let jobs = u128::from(session.runs) * session.methods.len() as u128;
    let per_job = (std::mem::size_of::<(usize, u32)>() + std::mem::size_of::<Job>()) as u128;
    ctx.reserve("the session's table of runs", jobs * per_job)?;
    let threads = parallel_runs(cm, &session.methods, ctx);
    let options = LearnOptions {
        max_records: record_share(cm, session, threads, ctx),
        ..session.options
    };
    ctx.progress().phase("learning", total);
    // Each run only counts its steps into the session's one phase.
    let steps = Steps(ctx.progress());
    let run_ctx = ctx.with_progress(&steps);
    let jobs: Vec<(usize, u32)> = (0..session.methods.len())
        .flat_map(|k| (0..session.runs).map(move |r| (k, r)))
        .collect();
    // The first run that fails stops the others from starting.
    let work = || -> Result<Vec<Job>, Error> {
        jobs.par_iter()
            .map(|&(k, r)| {
                let (method, steps) = session.methods[k];
                let opts = LearnOptions { steps, ..options };
                let t0 = Instant::now();
                let out = run(cm, method, r, session.seed, &opts, &run_ctx)?;
                Ok((out.episodes, out.notes, t0.elapsed().as_secs_f64()))
            })
            .collect()
    };
    // Every (method, run) is seeded on its own, so the runs give the same
    // episodes in any order. Without a pool of its own (the system refused
    // the threads) they share rayon's global one.
    let outs = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(work),
        Err(_) => work(),
    }?;
    let mut methods: Vec<MethodReport> = session
        .methods
        .iter()
        .map(|&(method, steps)| MethodReport {
            method,
            steps,
            episodes: Vec::new(),
            notes: Vec::new(),
            secs: 0.0,
            curve: Vec::new(),
            final_mean: None,
            reach: None,
        })
        .collect();
    for (&(k, r), (episodes, notes, secs)) in jobs.iter().zip(outs) {
        let m = &mut methods[k];
        m.episodes.extend(episodes);
        m.notes.extend(notes.into_iter().map(|n| (r, n)));
        m.secs += secs;
    }
    Ok(measure(methods, session.runs, optimum))
}

/// The curves on shared bins, and what each method reached.
fn measure(mut methods: Vec<MethodReport>, runs: u32, optimum: Result<f64, String>) -> LearnReport {
    let longest = methods.iter().map(|m| m.steps).max().unwrap_or(1);
    let all: Vec<&[Episode]> = methods.iter().map(|m| m.episodes.as_slice()).collect();
    let log = curve::wants_log(&all);
    let lo = all
        .iter()
        .flat_map(|e| e.iter())
        .map(|e| e.steps)
        .min()
        .unwrap_or(1);
    let edges = curve::edges(if log { lo } else { 0 }, longest, PER_DECADE, log);
    let target = optimum
        .as_ref()
        .ok()
        .map(|&o| curve::threshold(o, FRACTION));
    for m in &mut methods {
        m.curve = curve::curve(&m.episodes, runs, &edges);
        m.final_mean = curve::final_mean(&m.episodes, m.steps, 0.1);
        m.reach = target.and_then(|t| curve::steps_to_reach(&m.curve, runs, t));
    }
    LearnReport {
        optimum,
        methods,
        edges,
        log,
    }
}
