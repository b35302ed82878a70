//! `porl simulate`: random-policy runs with the seeded sampler.

use miette::Result;

use crate::args::SimulateArgs;
use crate::cmd::error::CliError;

pub fn run(a: SimulateArgs) -> Result<()> {
    if a.episode_cap == Some(0) {
        return Err(CliError::option("episode-cap", "at least 1", 0).into());
    }
    let cm = super::load(&a.domain.file, &a.domain.set)?;
    let ctx = super::limits(a.domain.max_states, a.domain.max_memory);
    let opts = porl::episode::SimulateOptions {
        steps: a.steps,
        cap: a.episode_cap,
        seed: a.seed,
    };
    let r = porl::simulate(&cm, &opts, &ctx)?;
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("{k:<20}{v}\n"));
    line("domain", cm.model.name.clone());
    line("steps", r.steps.to_string());
    line("seed", r.seed.to_string());
    line(
        "steps per second",
        format!("{:.0}", r.steps as f64 / r.secs.max(1e-9)),
    );
    line("episodes completed", r.completed.to_string());
    if r.cap.is_some() {
        line("episodes truncated", r.truncated.to_string());
    }
    if r.completed > 0 {
        let n = r.completed as f64;
        line("mean return", format!("{:.3}", r.return_sum / n));
        line("mean length", format!("{:.3}", r.length_sum as f64 / n));
    } else {
        line("mean return", "n/a (no episode completed)".to_string());
        line(
            "mean length",
            format!(
                "n/a (no episode completed; {} steps in the open one)",
                r.open_steps
            ),
        );
    }
    super::emit(None, &out)
}
