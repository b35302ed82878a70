//! `porl solve`: the flat optimum by value iteration against the
//! hierarchical value of the decomposition (spec §9), at the start
//! distribution, with the table entries and the time of each.

use std::time::Instant;

use miette::Result;
use porl::decompose::Choice;
use porl::episode::End;
use porl::solve::policy::evaluate;
use porl::solve::{
    solve_flat_with_progress, solve_hierarchical_with_progress, FlatModel, SolveOptions,
};

use crate::args::SolveArgs;
use crate::cmd::error::CliError;

fn secs(s: f64) -> String {
    format!("{s:.3} s")
}

pub fn run(a: SolveArgs) -> Result<()> {
    if !(a.tolerance > 0.0 && a.tolerance.is_finite()) {
        return Err(CliError::option("tolerance", "a positive number", a.tolerance).into());
    }
    if a.max_sweeps == 0 {
        return Err(CliError::option("max-sweeps", "at least 1", a.max_sweeps).into());
    }
    if a.episode_cap == Some(0) {
        return Err(CliError::option("episode-cap", "at least 1", 0).into());
    }
    super::output::preflight(a.policy.as_deref())?;
    let cm = super::load_domain(&a.domain)?;
    let episode_cap = a.episode_cap.or(cm.model.time_limit).unwrap_or(100_000);
    let limit = a.domain.max_states;
    let start = cm.start_states(limit).map_err(porl::Error::from)?;
    if start.is_empty() {
        return Err(porl::Error::NoStartState.into());
    }
    let opts = SolveOptions {
        tolerance: a.tolerance,
        max_sweeps: a.max_sweeps,
        policy: true,
    };
    // The hierarchy, from the rules.
    let t0 = Instant::now();
    let h = super::decompose(&cm, Choice::Auto, limit)?;
    let decompose_secs = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let hs = solve_hierarchical_with_progress(&cm, &h, &opts, &super::Bar::default())?;
    let hier_secs = t1.elapsed().as_secs_f64();
    if !hs.converged {
        return Err(porl::Error::NotConverged {
            what: "the hierarchy".to_string(),
            sweeps: hs.subtask_sweeps.max(hs.root_sweeps),
            residual: hs.residual,
        }
        .into());
    }
    let hier_value = hs.policy.mean_value(&cm, &h, &start);
    let (root_entries, sub_entries) = hs.policy.entries(cm.num_actions());

    // Flat value iteration only where its model fits: at scale it is
    // refused with what it would need, and the policy runs instead.
    let needed = FlatModel::bytes_needed(&cm);
    let refused = (!a.no_flat
        && (cm.check_limit(limit).is_err() || needed > cm.memory_budget as u128))
        .then(|| {
            format!(
                "refused: {} states x {} actions would need {} of arrays (state limit {}, memory budget {})",
                cm.space.len(),
                cm.num_actions(),
                porl::error::bytes(needed),
                limit,
                porl::error::bytes(cm.memory_budget as u128)
            )
        });
    let episodes = a
        .episodes
        .unwrap_or(if refused.is_some() { 1000 } else { 0 });
    let flat = if a.no_flat || refused.is_some() {
        None
    } else {
        let t2 = Instant::now();
        let fs = solve_flat_with_progress(&cm, &opts, limit, &super::Bar::default())?;
        if !fs.converged {
            return Err(porl::Error::NotConverged {
                what: "the flat model".to_string(),
                sweeps: fs.sweeps,
                residual: fs.residual,
            }
            .into());
        }
        Some((fs, t2.elapsed().as_secs_f64()))
    };

    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("{k:<22}{v}\n"));
    line("domain", cm.model.name.clone());
    line(
        "start distribution",
        format!("uniform over {} states", start.len()),
    );
    line(
        "tolerance",
        format!(
            "{:e} (largest Bellman residual of a sweep), sweep cap {}",
            a.tolerance, a.max_sweeps
        ),
    );
    if let Some((fs, wall)) = &flat {
        let flat_value = fs.mean_value(&cm, &start);
        line("flat optimum", format!("{flat_value:.9}"));
        line(
            "  value iteration",
            format!(
                "{} Gauss-Seidel sweeps, residual {:.3e}, converged",
                fs.sweeps, fs.residual,
            ),
        );
        line(
            "  states",
            format!(
                "{} non-terminal of {} valid; {} cannot reach the goal surely",
                fs.model.len(),
                fs.model.valid,
                fs.doomed
            ),
        );
        line(
            "  table entries",
            format!(
                "{} (|S| x |A| = {} x {})",
                fs.entries(),
                fs.model.valid,
                cm.num_actions()
            ),
        );
        line(
            "  transitions",
            format!(
                "{} successors, {} patterns, {:.1} MiB of arrays",
                fs.model.ssp.transitions(),
                fs.model.ssp.patterns(),
                fs.model.bytes() as f64 / (1024.0 * 1024.0)
            ),
        );
        line(
            "  wall time",
            format!(
                "{} (build {}, sweeps {})",
                secs(*wall),
                secs(fs.build_secs),
                secs(fs.solve_secs)
            ),
        );
        line("hierarchical value", format!("{hier_value:.9}"));
        let gap = flat_value - hier_value;
        let pct = if flat_value != 0.0 {
            100.0 * gap / flat_value.abs()
        } else {
            0.0
        };
        hier_lines(
            &mut line,
            &hs,
            &h,
            hier_secs,
            decompose_secs,
            root_entries,
            sub_entries,
        );
        line(
            "gap",
            format!("{gap:.9} ({gap:.3e}; {pct:.6}% of |flat optimum|; flat minus hierarchical)"),
        );
        line(
            "entries ratio",
            format!(
                "hierarchy {} / flat {} = {:.4}%",
                h.stats.total_entries,
                fs.entries(),
                100.0 * h.stats.total_entries as f64 / fs.entries().max(1) as f64
            ),
        );
        line(
            "wall time ratio",
            format!(
                "flat / hierarchical solve = {:.1}; flat / (decomposition + hierarchical solve) = {:.1}",
                wall / hier_secs.max(1e-9),
                wall / (hier_secs + decompose_secs).max(1e-9)
            ),
        );
    } else {
        if let Some(why) = refused {
            line("flat optimum", why);
        }
        line("hierarchical value", format!("{hier_value:.9}"));
        hier_lines(
            &mut line,
            &hs,
            &h,
            hier_secs,
            decompose_secs,
            root_entries,
            sub_entries,
        );
    }
    if episodes > 0 {
        let mut g = porl::model::rng(a.seed);
        let eps = evaluate(&cm, &h, &hs.policy, episodes, episode_cap, &mut g)?;
        let n = eps.len() as f64;
        let mean = eps.iter().map(|e| e.ret).sum::<f64>() / n;
        let var = eps.iter().map(|e| (e.ret - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        let half = 1.96 * (var / n).sqrt();
        let unfinished = eps.iter().filter(|e| e.end != End::Terminal).count();
        line(
            "executed policy",
            format!(
                "mean return {mean:.6} ± {half:.6} (95% interval) over {} episodes, seed {}; {} cut or stuck",
                eps.len(),
                a.seed,
                unfinished
            ),
        );
    }
    if let Some(path) = &a.policy {
        let json = hs.policy.to_json(&cm, &h);
        super::write_atomic(path, |w| w.write_all(json.as_bytes()))?;
        line("policy", format!("written to {}", path.display()));
    }
    super::emit(None, &out)
}

fn hier_lines(
    line: &mut impl FnMut(&str, String),
    hs: &porl::solve::HierarchicalSolution,
    h: &porl::decompose::Hierarchy,
    wall: f64,
    decompose_secs: f64,
    root_entries: u64,
    sub_entries: u64,
) {
    line(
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
    line(
        "  allowed actions",
        format!(
            "{} (value, action) pairs allowed, {} barred, {} barred as context-dependent",
            hs.allowed_slots, hs.barred_slots, hs.varying_slots
        ),
    );
    line(
        "  table entries",
        format!(
            "{} (spec Table 1: root {} + subtasks {}); solved per abstract state: root {} + subtasks {}",
            h.stats.total_entries, h.stats.root_entries, h.stats.subtask_entries, root_entries, sub_entries
        ),
    );
    line(
        "  wall time",
        format!(
            "{} (allowed-action analysis {}, solves {}); decomposition {}",
            secs(wall),
            secs(hs.analyse_secs),
            secs(hs.solve_secs),
            secs(decompose_secs)
        ),
    );
}
