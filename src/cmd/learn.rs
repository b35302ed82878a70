//! `porl learn`: run learning methods, write the episodes as CSV, draw the
//! curves, and summarise how fast each method approached the optimum. The
//! library runs the session ([`porl::learn`]); this module renders it.

use std::fmt::Write;

use miette::Result;
use porl::learn::session::{LearnReport, Ratio, Session, FRACTION};
use porl::learn::{Episode, LearnOptions, Method};

use super::error::CliError;
use super::plot;
use crate::args::LearnArgs;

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

/// A ratio as `62.6x`, with three decimals below 1 (a baseline faster
/// than po-hrl).
fn times(x: f64) -> String {
    if x < 1.0 {
        format!("{x:.3}x")
    } else {
        format!("{x:.1}x")
    }
}

pub fn run(a: LearnArgs) -> Result<()> {
    validate(&a)?;
    super::output::preflight(a.csv.as_deref())?;
    super::output::preflight(a.plot.as_deref())?;
    let cm = super::load(&a.domain.file, &a.domain.set)?;
    cm.sample_start(&mut porl::model::rng(0))
        .ok_or_else(|| miette::Report::new(cm.no_start_found()))?;
    let episode_cap = a.episode_cap.or(cm.model.time_limit).unwrap_or(1000);
    let session = Session {
        methods: a
            .method
            .iter()
            .map(|m| (m.method, m.steps.unwrap_or(a.steps)))
            .collect(),
        runs: a.runs,
        seed: a.seed,
        options: LearnOptions {
            steps: a.steps,
            epsilon: a.epsilon,
            episode_cap,
            explore_steps: a.explore_steps,
            root_alpha: a.root_alpha,
            strict_subtasks: a.strict_subtasks,
            max_records: u64::MAX,
        },
    };
    let bar = super::Bar::default();
    let ctx = super::context(&a.domain, &bar);
    let optimum = if a.no_optimum {
        Err("optimum omitted (--no-optimum)".to_string())
    } else {
        porl::learn::session::optimum(&cm, &ctx).map(|(v, secs)| {
            super::output::eprint(&format!(
                "optimum (flat value iteration, mean over the start distribution): {v:.4} in {secs:.1}s\n"
            ));
            v
        })
    };
    let report = porl::learn(&cm, &session, optimum, &ctx)?;
    drop(bar);
    // The drawing is the last step that can fail: every file is written
    // after it, so a failure leaves no file behind.
    let svg = match &a.plot {
        None => None,
        Some(path) => Some(draw(&cm, &a, &report).map_err(|why| CliError::Draw {
            what: path.display().to_string(),
            why,
        })?),
    };
    if let Some(path) = &a.csv {
        let results: Vec<(Method, Vec<Episode>)> = report
            .methods
            .iter()
            .map(|m| (m.method, m.episodes.clone()))
            .collect();
        super::write_atomic(path, |w| porl::learn::write_csv(w, &results))?;
    }
    super::emit(None, &summary(&cm, &a, episode_cap, &report))?;
    if let (Some(path), Some(svg)) = (&a.plot, &svg) {
        super::write_atomic(path, |w| w.write_all(svg.as_bytes()))?;
    }
    Ok(())
}

/// The learning curves as an SVG plot.
fn draw(cm: &porl::Compiled, a: &LearnArgs, r: &LearnReport) -> Result<String, String> {
    let fig = plot::Figure {
        title: format!(
            "{}: {} runs each, epsilon {}",
            cm.model.name, a.runs, a.epsilon
        ),
        series: r
            .methods
            .iter()
            .map(|m| plot::Series {
                label: m.method.to_string(),
                points: &m.curve,
            })
            .collect(),
        optimum: r.optimum.as_ref().ok().copied(),
        log_x: r.log,
        note: r.optimum.as_ref().err().cloned(),
    };
    plot::svg(&fig).map_err(|e| e.to_string())
}

/// The text summary: the session, the optimum, each method's end and
/// reach, po-hrl's ratios.
fn summary(cm: &porl::Compiled, a: &LearnArgs, cap: u64, r: &LearnReport) -> String {
    let mut out = String::new();
    macro_rules! say {
        ($($t:tt)*) => {{
            let _ = writeln!(out, $($t)*);
        }};
    }
    let budgets: Vec<String> = r.methods.iter().map(|m| m.steps.to_string()).collect();
    say!("domain     {}", cm.model.name);
    say!(
        "runs       {}   steps per run {}   seed {}   epsilon {}   episode cap {cap}",
        a.runs,
        budgets.join(", "),
        a.seed,
        a.epsilon,
    );
    match &r.optimum {
        Ok(v) => say!(
            "optimum    {v:.4} (flat value iteration at the start distribution); {:.0}% target {:.4}",
            FRACTION * 100.0,
            porl::learn::curve::threshold(*v, FRACTION)
        ),
        Err(why) => say!("{why}"),
    }
    for m in &r.methods {
        for (run, n) in &m.notes {
            say!("note       {} run {run}: {n}", m.method);
        }
    }
    for m in &r.methods {
        say!(
            "{:<16} episodes {:>9}   mean return (per run, then over runs) in the last 10% of steps {}   {}   {:.1}s",
            m.method.to_string(),
            m.episodes.len(),
            m.final_mean.map_or("n/a".to_string(), |f| format!("{f:.3}")),
            match (&r.optimum, m.reach) {
                (Err(_), _) => "no optimum to reach".to_string(),
                (Ok(_), Some(s)) => format!("reaches {:.0}% of the optimum by {s:.0} steps", FRACTION * 100.0),
                (Ok(_), None) => format!("not within {} steps", m.steps),
            },
            m.secs
        );
    }
    for (_, j, ratio) in r.ratios() {
        let other = &r.methods[j];
        let line = match ratio {
            Ratio::Measured(x) => times(x),
            Ratio::MoreThan(x) => format!(
                "more than {} ({} not within {} steps)",
                times(x),
                other.method,
                other.steps
            ),
            Ratio::Unknown => "n/a (po-hrl did not reach the target)".to_string(),
        };
        say!(
            "ratio      steps to {:.0}% of the optimum, {} : po-hrl = {line}",
            FRACTION * 100.0,
            other.method
        );
    }
    out
}
