//! `porl simulate`: random-policy runs with the seeded sampler.

use std::time::Instant;

use miette::Result;
use porl::episode::{self, End, Limits, RandomController};

use crate::args::SimulateArgs;
use crate::cmd::error::CliError;

pub fn run(a: SimulateArgs) -> Result<()> {
    if a.episode_cap == Some(0) {
        return Err(CliError::option("episode-cap", "at least 1", 0).into());
    }
    let cm = super::load_domain(&a.domain)?;
    let mut rng = porl::model::rng(a.seed);
    // Say what the random start draws found before any episode runs.
    cm.sample_start(&mut porl::model::rng(0))
        .ok_or_else(|| no_start_found(&cm))?;
    let (mut episodes, mut truncated) = (0u64, 0u64);
    let (mut sum_ret, mut sum_len, mut ended_len) = (0.0f64, 0u64, 0u64);
    let t0 = Instant::now();
    let cap = a.episode_cap.or(cm.model.time_limit);
    let limits = Limits::steps(a.steps, cap.unwrap_or(u64::MAX));
    let done = episode::run(
        &cm,
        &mut RandomController,
        &mut rng,
        limits,
        |e| {
            ended_len += e.length;
            match e.end {
                End::Terminal => {
                    episodes += 1;
                    sum_ret += e.ret;
                    sum_len += e.length;
                }
                End::Cut | End::Stuck => truncated += 1,
            }
        },
        &|_| {},
    )?;
    let secs = t0.elapsed().as_secs_f64();
    let open = done.steps - ended_len;
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("{k:<20}{v}\n"));
    line("domain", cm.model.name.clone());
    line("steps", a.steps.to_string());
    line("seed", a.seed.to_string());
    line(
        "steps per second",
        format!("{:.0}", a.steps as f64 / secs.max(1e-9)),
    );
    line("episodes completed", episodes.to_string());
    if cap.is_some() {
        line("episodes truncated", truncated.to_string());
    }
    if episodes > 0 {
        line("mean return", format!("{:.3}", sum_ret / episodes as f64));
        line(
            "mean length",
            format!("{:.3}", sum_len as f64 / episodes as f64),
        );
    } else {
        line("mean return", "n/a (no episode completed)".to_string());
        line(
            "mean length",
            format!("n/a (no episode completed; {open} steps in the open one)"),
        );
    }
    super::emit(None, &out)
}

/// Drawing a start state failed: say how hard it tried, over how many states.
pub fn no_start_found(cm: &porl::model::Compiled) -> miette::Report {
    miette::Report::new(porl::diagnostics::Error::NoStartFound {
        draws: porl::group(u128::from(porl::model::START_DRAWS)),
        size: porl::group(cm.space.len()),
    })
}
