//! `porl learn`: run learning methods, write the episodes as CSV, draw the
//! curves, and summarise how fast each method approached the optimum.

use std::fmt::Write;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use miette::Result;
use porl::learn::{curve, Episode, LearnOptions, Method};
use porl::solve::{solve_flat, SolveOptions};
use rayon::prelude::*;

use super::error::CliError;
use super::plot;
use crate::args::{LearnArgs, MethodRun};

/// Bins per decade of primitive steps, for the plot and the measurements.
const PER_DECADE: u32 = 16;

/// The fraction of the optimal mean return a method must reach.
const FRACTION: f64 = 0.95;

fn validate(a: &LearnArgs) -> Result<()> {
    if a.runs == 0 {
        return Err(CliError::option("runs", "at least 1", a.runs).into());
    }
    if a.steps == 0 {
        return Err(CliError::option("steps", "at least 1", a.steps).into());
    }
    if !(0.0..=1.0).contains(&a.epsilon) {
        return Err(CliError::option("epsilon", "in [0, 1]", a.epsilon).into());
    }
    if !(a.root_alpha > 0.0 && a.root_alpha <= 1.0) {
        return Err(CliError::option("root-alpha", "in (0, 1]", a.root_alpha).into());
    }
    if a.episode_cap == Some(0) {
        return Err(CliError::option("episode-cap", "at least 1", 0).into());
    }
    Ok(())
}

/// The optimal mean return at the start distribution, or why it is missing.
fn optimum(cm: &porl::model::Compiled, limit: u64) -> std::result::Result<f64, String> {
    let sol = solve_flat(cm, &SolveOptions::default(), limit)
        .map_err(|e| format!("optimum omitted: {e}"))?;
    if !sol.converged {
        return Err(format!(
            "optimum omitted: value iteration did not converge in {} sweeps",
            sol.sweeps
        ));
    }
    let start = cm
        .start_states(limit)
        .map_err(|e| format!("optimum omitted: {}", porl::Error::from(e)))?;
    Ok(sol.mean_value(cm, &start))
}

/// A ratio as `62.6x`, with three decimals below 1 (a baseline faster
/// than po-hrl).
fn times(x: f64) -> String {
    if x < 1.0 {
        format!("{x:.3}x")
    } else {
        format!("{x:.1}x")
    }
}

/// How many runs may go at once: one per core, and no more of the
/// largest flat run than the memory budget holds at once.
fn parallel_runs(cm: &porl::model::Compiled, methods: &[MethodRun]) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let largest = methods
        .iter()
        .filter_map(|m| m.method.memory(cm))
        .max()
        .unwrap_or(0);
    let fit = (cm.memory_budget as u128)
        .checked_div(largest)
        .map_or(u128::MAX, |n| n.max(1));
    cores.min(fit.min(usize::MAX as u128) as usize).max(1)
}

pub fn run(a: LearnArgs) -> Result<()> {
    validate(&a)?;
    super::output::preflight(a.csv.as_deref())?;
    super::output::preflight(a.plot.as_deref())?;
    let cm = super::load_domain(&a.domain)?;
    cm.sample_start(&mut porl::model::rng(0))
        .ok_or_else(|| super::simulate::no_start_found(&cm))?;
    let episode_cap = a.episode_cap.or(cm.model.time_limit).unwrap_or(1000);
    let opts = LearnOptions {
        steps: a.steps,
        epsilon: a.epsilon,
        episode_cap,
        explore_steps: a.explore_steps,
        root_alpha: a.root_alpha,
        strict_subtasks: a.strict_subtasks,
        max_states: a.domain.max_states,
    };

    let opt = if a.no_optimum {
        Err("optimum omitted (--no-optimum)".to_string())
    } else {
        let t0 = Instant::now();
        let o = optimum(&cm, a.domain.max_states);
        if let Ok(v) = &o {
            super::output::eprint(&format!(
                "optimum (flat value iteration, mean over the start distribution): {v:.4} in {:.1}s\n",
                t0.elapsed().as_secs_f64()
            ));
        }
        o
    };

    // Steps per run of each method: its own `@STEPS`, else `--steps`.
    let budgets: Vec<u64> = a
        .method
        .iter()
        .map(|m| m.steps.unwrap_or(a.steps))
        .collect();
    let total: u64 = budgets
        .iter()
        .map(|&b| b.saturating_mul(a.runs as u64))
        .sum();
    let target = if super::show_progress() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} steps ({per_sec}, eta {eta})",
        )
        .expect("a valid template"),
    );
    bar.set_message("learning");
    let progress = |n: u64| bar.inc(n);

    // Every (method, run) is independent and seeded on its own, so the runs
    // go in parallel and give the same episodes in any order. A flat run
    // holds a whole Q table: no more of them run at once than the memory
    // budget holds.
    let jobs: Vec<(usize, u32)> = (0..a.method.len())
        .flat_map(|k| (0..a.runs).map(move |r| (k, r)))
        .collect();
    let threads = parallel_runs(&cm, &a.method);
    let work = || -> Vec<std::result::Result<(porl::learn::RunResult, f64), porl::Error>> {
        jobs.par_iter()
            .map(|&(k, r)| {
                let opts = LearnOptions {
                    steps: budgets[k],
                    ..opts
                };
                let t0 = Instant::now();
                let out = porl::learn::run(&cm, a.method[k].method, r, a.seed, &opts, &progress)?;
                Ok((out, t0.elapsed().as_secs_f64()))
            })
            .collect()
    };
    // Without a pool of its own (the system refused the threads) the runs
    // share rayon's global one.
    let outs = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(work),
        Err(_) => work(),
    };
    bar.finish_and_clear();

    let mut results: Vec<(Method, Vec<Episode>)> =
        a.method.iter().map(|m| (m.method, Vec::new())).collect();
    let mut notes: Vec<String> = Vec::new();
    let mut secs = vec![0.0; a.method.len()];
    for (&(k, r), out) in jobs.iter().zip(outs) {
        let (out, t) = out?;
        let m = a.method[k].method;
        for n in out.notes {
            notes.push(format!("{m} run {r}: {n}"));
        }
        results[k].1.extend(out.episodes);
        secs[k] += t;
    }
    let longest = budgets.iter().copied().max().unwrap_or(a.steps);

    let all: Vec<&[Episode]> = results.iter().map(|(_, e)| e.as_slice()).collect();
    let log = curve::wants_log(&all);
    let lo = all
        .iter()
        .flat_map(|e| e.iter())
        .map(|e| e.steps)
        .min()
        .unwrap_or(1);
    let edges = curve::edges(if log { lo } else { 0 }, longest, PER_DECADE, log);
    let curves: Vec<Vec<curve::Point>> = results
        .iter()
        .map(|(_, e)| curve::curve(e, a.runs, &edges))
        .collect();

    // The drawing is the last step that can fail: every file is written
    // after it, so a failure leaves no file behind.
    let svg = match &a.plot {
        None => None,
        Some(path) => {
            let fig = plot::Figure {
                title: format!(
                    "{}: {} runs each, epsilon {}",
                    cm.model.name, a.runs, a.epsilon
                ),
                series: results
                    .iter()
                    .zip(&curves)
                    .map(|((m, _), c)| plot::Series {
                        label: m.to_string(),
                        points: c,
                    })
                    .collect(),
                optimum: opt.as_ref().ok().copied(),
                log_x: log,
                note: opt.as_ref().err().cloned(),
            };
            Some(plot::svg(&fig).map_err(|e| CliError::Draw {
                what: path.display().to_string(),
                why: e.to_string(),
            })?)
        }
    };
    if let Some(path) = &a.csv {
        super::write_atomic(path, |w| porl::learn::write_csv(w, &results))?;
    }

    let mut out = String::new();
    macro_rules! say {
        ($($t:tt)*) => {{
            let _ = writeln!(out, $($t)*);
        }};
    }
    say!("domain     {}", cm.model.name);
    say!(
        "runs       {}   steps per run {}   seed {}   epsilon {}   episode cap {}",
        a.runs,
        budgets
            .iter()
            .map(|b| b.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        a.seed,
        a.epsilon,
        episode_cap
    );
    match &opt {
        Ok(v) => say!(
            "optimum    {v:.4} (flat value iteration at the start distribution); {:.0}% target {:.4}",
            FRACTION * 100.0,
            curve::threshold(*v, FRACTION)
        ),
        Err(why) => say!("{why}"),
    }
    for n in &notes {
        say!("note       {n}");
    }
    let mut reach: Vec<Option<f64>> = Vec::new();
    for (k, (m, e)) in results.iter().enumerate() {
        let finished = e.len();
        let fin = curve::final_mean(e, budgets[k], 0.1);
        let r = opt.as_ref().ok().and_then(|&o| {
            curve::steps_to_reach(&curves[k], a.runs, curve::threshold(o, FRACTION))
        });
        reach.push(r);
        say!(
            "{:<16} episodes {finished:>9}   mean return (per run, then over runs) in the last 10% of steps {}   {}   {:.1}s",
            m.to_string(),
            fin.map_or("n/a".to_string(), |f| format!("{f:.3}")),
            match (&opt, r) {
                (Err(_), _) => "no optimum to reach".to_string(),
                (Ok(_), Some(s)) => format!("reaches {:.0}% of the optimum by {s:.0} steps", FRACTION * 100.0),
                (Ok(_), None) => format!("not within {} steps", budgets[k]),
            },
            secs[k]
        );
    }
    for (k, (m, _)) in results.iter().enumerate() {
        if *m != Method::PoHrl {
            continue;
        }
        for (j, (f, _)) in results.iter().enumerate() {
            if *f != Method::PoHrl {
                let line = match (reach[k], reach[j]) {
                    (Some(p), Some(q)) => times(q / p),
                    (Some(p), None) => format!(
                        "more than {} ({f} not within {} steps)",
                        times(budgets[j] as f64 / p),
                        budgets[j]
                    ),
                    (None, _) => "n/a (po-hrl did not reach the target)".to_string(),
                };
                say!(
                    "ratio      steps to {:.0}% of the optimum, {f} : po-hrl = {line}",
                    FRACTION * 100.0
                );
            }
        }
    }
    super::emit(None, &out)?;

    if let (Some(path), Some(svg)) = (&a.plot, &svg) {
        super::write_atomic(path, |w| w.write_all(svg.as_bytes()))?;
    }
    Ok(())
}
