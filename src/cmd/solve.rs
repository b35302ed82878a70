//! `porl solve`: the flat optimum by value iteration against the
//! hierarchical value of the decomposition (spec §9), at the start
//! distribution, with the table entries and the time of each. The library
//! computes the report ([`porl::solve`]); this module renders it.

use miette::Result;
use porl::solve::{
    FlatOutcome, FlatSolution, HorizonOutcome, SolveOptions, SolveReport, SolveRequest,
};

use crate::args::SolveArgs;
use crate::cmd::error::CliError;

fn secs(s: f64) -> String {
    format!("{s:.3} s")
}

/// `value ± half-width` with only the decimals the half-width guarantees
/// (at most nine): the last printed decimal's unit is at least the
/// half-width, which is rounded up to one significant digit.
pub fn certified(value: f64, half_width: f64) -> String {
    if !(half_width.is_finite() && value.is_finite()) {
        return format!("{value} (no certified bound)");
    }
    let hw = round_up(half_width);
    let decimals = if hw > 0.0 {
        (-hw.log10()).floor().clamp(0.0, 9.0) as usize
    } else {
        9
    };
    if hw == 0.0 {
        return format!("{value:.decimals$} ± 0");
    }
    format!("{value:.decimals$} ± {hw:.0e}")
}

/// A value as `solve` prints it: certified, with its half-width, where it
/// has bounds; said so where they miss the precision or where there are
/// none (`--tolerance`).
fn shown(value: f64, bounds: Option<(f64, f64)>, met: bool) -> String {
    match bounds {
        // No policy reaches the goal surely: exactly −∞.
        Some((lo, hi)) if lo == hi && lo.is_infinite() => format!("{lo}"),
        Some((lo, hi)) => {
            let text = certified(0.5 * (lo + hi), 0.5 * (hi - lo));
            if met {
                text
            } else {
                format!("{text} (the precision asked for was not reached)")
            }
        }
        None => format!("{value:.9} (uncertified)"),
    }
}

/// `x > 0` rounded up to one significant digit.
fn round_up(x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let e = x.log10().floor();
    let unit = 10f64.powf(e);
    let digit = (x / unit).ceil();
    // `digit` is 1..=10; 10 units is the next power of ten.
    let r = digit * unit;
    if r < x {
        (digit + 1.0) * unit
    } else {
        r
    }
}

/// The report's lines, `key   value`.
struct Lines(String);

impl Lines {
    fn line(&mut self, k: &str, v: String) {
        self.0.push_str(&format!("{k:<22}{v}\n"));
    }
}

pub fn run(a: SolveArgs) -> Result<()> {
    if let Some(t) = a.tolerance.filter(|t| !(*t > 0.0 && t.is_finite())) {
        return Err(CliError::option("tolerance", "a positive number", t).into());
    }
    if !(a.precision >= 1e-15 && a.precision < 1.0) {
        return Err(
            CliError::option("precision", "a number from 1e-15 to below 1", a.precision).into(),
        );
    }
    if a.max_sweeps == 0 {
        return Err(CliError::option("max-sweeps", "at least 1", a.max_sweeps).into());
    }
    if a.episode_cap == Some(0) {
        return Err(CliError::option("episode-cap", "at least 1", 0).into());
    }
    super::output::preflight(a.policy.as_deref())?;
    let cm = super::load(&a.domain.file, &a.domain.set)?;
    let bar = super::Bar::default();
    let ctx = super::context(&a.domain, &bar);
    let request = SolveRequest {
        options: SolveOptions {
            tolerance: a.tolerance.unwrap_or(porl::numeric::SOLVE_TOLERANCE),
            max_sweeps: a.max_sweeps,
            policy: true,
            precision: a.tolerance.is_none().then_some(a.precision),
        },
        no_flat: a.no_flat,
        episodes: a.episodes,
        episode_cap: a.episode_cap,
        seed: a.seed,
        horizon: a.horizon,
    };
    let r = porl::solve(&cm, &request, &ctx)?;
    drop(bar);
    let mut out = Lines(String::new());
    out.line("domain", cm.model.name.clone());
    out.line(
        "start distribution",
        format!("uniform over {} states", r.start.len()),
    );
    settings_line(&mut out, &a);
    match &r.flat {
        FlatOutcome::Solved {
            solution,
            value,
            secs,
            bounds,
        } => {
            let text = shown(*value, *bounds, solution.certified);
            flat_lines(&mut out, &cm, solution, text.clone(), *secs);
            hierarchy_lines(&mut out, &cm, &r);
            comparison_lines(&mut out, &r, solution, (*value, *bounds, *secs));
            fallback_line(&mut out, &r, &text);
        }
        FlatOutcome::Refused {
            states,
            actions,
            needed,
            max_states,
            max_memory,
        } => {
            out.line(
                "flat optimum",
                format!(
                    "refused: {states} states x {actions} actions would need {} of arrays (state limit {max_states}, memory budget {})",
                    porl::error::bytes(*needed),
                    porl::error::bytes(u128::from(*max_memory))
                ),
            );
            hierarchy_lines(&mut out, &cm, &r);
            unused_fallback(&mut out, &r, "the flat model does not fit");
        }
        FlatOutcome::Skipped => {
            hierarchy_lines(&mut out, &cm, &r);
            unused_fallback(&mut out, &r, "--no-flat");
        }
    }
    horizon_lines(&mut out, &r);
    if let Some(e) = &r.executed {
        let x = &e.returns;
        out.line(
            "executed policy",
            format!(
                "mean return {:.6} ± {:.6} (95% interval) over {} episodes, seed {}; {} cut or stuck",
                x.mean,
                x.half_width_95(),
                x.episodes,
                e.seed,
                x.unfinished
            ),
        );
    }
    if let Some(path) = &a.policy {
        write_policy(&mut out, &cm, &r, path)?;
    }
    super::emit(None, &out.0)
}

/// What the values are computed to: a certified precision, or the old
/// residual tolerance (uncertified).
fn settings_line(out: &mut Lines, a: &SolveArgs) {
    match a.tolerance {
        None => out.line(
            "precision",
            format!(
                "{:e} (certified half-width, relative or absolute), sweep cap {}",
                a.precision, a.max_sweeps
            ),
        ),
        Some(t) => out.line(
            "tolerance",
            format!(
                "{t:e} (largest Bellman residual of a sweep; values uncertified), sweep cap {}",
                a.max_sweeps
            ),
        ),
    }
}

/// `--policy FILE`: the hierarchical policy as JSON, where the hierarchy
/// solved.
fn write_policy(
    out: &mut Lines,
    cm: &porl::Compiled,
    r: &SolveReport,
    path: &std::path::Path,
) -> Result<()> {
    let Some(hs) = &r.hierarchical else {
        return Err(CliError::option(
            "policy",
            "a hierarchy that solves",
            r.hierarchy_failure.clone().unwrap_or_default(),
        )
        .into());
    };
    let json = hs.policy.to_json(cm, &r.hierarchy);
    super::write_atomic(path, |w| w.write_all(json.as_bytes()))?;
    out.line("policy", format!("written to {}", path.display()));
    Ok(())
}

/// The notice of a hierarchy of no use, where porl falls back to the flat
/// optimum, shown as `value`.
fn fallback_line(out: &mut Lines, r: &SolveReport, value: &str) {
    if let Some(f) = &r.no_useful_hierarchy {
        out.line(
            "hierarchy",
            format!(
                "{} ({}): the value is the flat optimum, {value}, with {} table entries",
                porl::decompose::Fallback::notice(r.factors),
                f.why(),
                r.entries()
            ),
        );
    }
}

/// A hierarchy of no use that porl keeps, because the flat optimum was not
/// solved (`why_kept`).
fn unused_fallback(out: &mut Lines, r: &SolveReport, why_kept: &str) {
    if let Some(f) = &r.no_useful_hierarchy {
        out.line(
            "hierarchy",
            format!("of no use ({}), but kept: {why_kept}", f.why()),
        );
    }
}

/// The flat optimum and how value iteration found it.
fn flat_lines(out: &mut Lines, cm: &porl::Compiled, fs: &FlatSolution, shown: String, wall: f64) {
    out.line("flat optimum", shown);
    out.line(
        "  value iteration",
        format!(
            "{} Gauss-Seidel sweeps, residual {:.3e}, converged",
            fs.sweeps, fs.residual,
        ),
    );
    out.line(
        "  states",
        format!(
            "{} non-terminal of {} valid; {} cannot reach the goal surely",
            fs.model.len(),
            fs.model.valid,
            fs.doomed
        ),
    );
    out.line(
        "  table entries",
        format!(
            "{} (|S| x |A| = {} x {})",
            fs.entries(),
            fs.model.valid,
            cm.num_actions()
        ),
    );
    out.line(
        "  transitions",
        format!(
            "{} successors, {} patterns, {:.1} MiB of arrays",
            fs.model.ssp.transitions(),
            fs.model.ssp.patterns(),
            fs.model.bytes() as f64 / (1024.0 * 1024.0)
        ),
    );
    out.line(
        "  wall time",
        format!(
            "{} (build {}, sweeps {})",
            secs(wall),
            secs(fs.build_secs),
            secs(fs.solve_secs)
        ),
    );
}

/// The hierarchical value and how its solves went.
fn hierarchy_lines(out: &mut Lines, cm: &porl::Compiled, r: &SolveReport) {
    let h = &r.hierarchy;
    let Some(hs) = &r.hierarchical else {
        out.line(
            "hierarchical value",
            format!(
                "not solved: {}",
                r.hierarchy_failure.as_deref().unwrap_or("")
            ),
        );
        return;
    };
    let (root_entries, sub_entries) = hs.policy.entries(cm.num_actions());
    out.line(
        "hierarchical value",
        shown(r.hierarchical_value, r.hierarchical_bounds, hs.certified),
    );
    out.line(
        "  solves",
        format!(
            "{} subtasks ({} sweeps in all), root over {} decision points ({} sweeps), largest residual {:.3e}, converged",
            hs.policy.subtasks.len(),
            hs.subtask_sweeps,
            hs.decision_points,
            hs.root_sweeps,
            hs.residual,
        ),
    );
    out.line(
        "  allowed actions",
        format!(
            "{} (value, action) pairs allowed, {} barred, {} barred as context-dependent",
            hs.allowed_slots, hs.barred_slots, hs.varying_slots
        ),
    );
    out.line(
        "  table entries",
        format!(
            "{} (spec Table 1: root {} + subtasks {}); solved per abstract state: root {} + subtasks {}",
            h.stats.total_entries, h.stats.root_entries, h.stats.subtask_entries, root_entries, sub_entries
        ),
    );
    out.line(
        "  wall time",
        format!(
            "{} (allowed-action analysis {}, solves {}); decomposition {}",
            secs(r.hierarchical_secs),
            secs(hs.analyse_secs),
            secs(hs.solve_secs),
            secs(r.decompose_secs)
        ),
    );
}

/// The gap, the entries and the times of the two sides.
fn comparison_lines(
    out: &mut Lines,
    r: &SolveReport,
    fs: &FlatSolution,
    (flat_value, flat_bounds, wall): (f64, Option<(f64, f64)>, f64),
) {
    let gap = flat_value - r.hierarchical_value;
    let gap_text = match (flat_bounds, r.hierarchical_bounds) {
        (Some(f), Some(h)) => {
            let (lo, hi) = (f.0 - h.1, f.1 - h.0);
            certified(0.5 * (lo + hi), 0.5 * (hi - lo))
        }
        _ => format!("{gap:.9} (uncertified)"),
    };
    let pct = if flat_value != 0.0 {
        100.0 * gap / flat_value.abs()
    } else {
        0.0
    };
    out.line(
        "gap",
        format!("{gap_text} ({gap:.3e}; {pct:.6}% of |flat optimum|; flat minus hierarchical)"),
    );
    let total = r.hierarchy.stats.total_entries;
    out.line(
        "entries ratio",
        format!(
            "hierarchy {} / flat {} = {:.4}%",
            total,
            fs.entries(),
            100.0 * total as f64 / fs.entries().max(1) as f64
        ),
    );
    let hier = r.hierarchical_secs;
    out.line(
        "wall time ratio",
        format!(
            "flat / hierarchical solve = {:.1}; flat / (decomposition + hierarchical solve) = {:.1}",
            wall / hier.max(1e-9),
            wall / (hier + r.decompose_secs).max(1e-9)
        ),
    );
}

/// The optimum within `--horizon` steps and within the domain's limit.
fn horizon_lines(out: &mut Lines, r: &SolveReport) {
    for h in &r.horizons {
        let key = if h.of_limit {
            format!("within the limit of {} steps", h.steps)
        } else {
            format!("within {} steps", h.steps)
        };
        let text = match &h.outcome {
            HorizonOutcome::Solved {
                value,
                half_width,
                secs: t,
            } => format!(
                "{} (backward induction over the flat model, {})",
                certified(*value, *half_width),
                secs(*t)
            ),
            HorizonOutcome::Refused { needed } => format!(
                "not computed: the flat model and its value vectors would need {}; the executed \
                 policy's mean return under the cap is the figure",
                porl::error::bytes(*needed)
            ),
        };
        out.0.push_str(&format!("{key}: {text}\n"));
    }
}
