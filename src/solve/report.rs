//! `porl solve` as one value: the hierarchy from the rules and its value,
//! the flat optimum where its model fits (or why it was refused), and the
//! executed policy's returns. The command line and the Python package
//! render a [`SolveReport`]; neither computes anything of its own.

use std::time::Instant;

use super::flat::{evaluate_flat, solve_flat, FlatModel, FlatSolution};
use super::hier::{solve_hierarchical, HierarchicalSolution};
use super::horizon::{self, solve_horizon};
use super::policy::evaluate;
use super::ssp::SolveOptions;
use crate::context::Context;
use crate::decompose::{decompose, factors, Choice, Fallback, Hierarchy};
use crate::episode::Returns;
use crate::error::Error;
use crate::model::{Compiled, State};

/// What `porl solve` is asked for.
#[derive(Clone, Copy, Debug)]
pub struct SolveRequest {
    /// Value iteration's tolerance and sweep cap.
    pub options: SolveOptions,
    /// Skip the flat optimum.
    pub no_flat: bool,
    /// Episodes of the executed policy: by default none where the flat
    /// optimum is solved, 1,000 where it is refused.
    pub episodes: Option<u64>,
    /// Steps after which an executed episode is cut: by default the
    /// domain's `limit N steps`, else 100,000.
    pub episode_cap: Option<u64>,
    /// Seed of the executed episodes.
    pub seed: u64,
    /// Also the optimum within this many steps (backward induction over
    /// the flat model).
    pub horizon: Option<u64>,
}

impl Default for SolveRequest {
    fn default() -> SolveRequest {
        SolveRequest {
            options: SolveOptions::default(),
            no_flat: false,
            episodes: None,
            episode_cap: None,
            seed: 1,
            horizon: None,
        }
    }
}

/// The flat side of a solve.
pub enum FlatOutcome {
    /// Not asked for.
    Skipped,
    /// Its model does not fit the context's limits.
    Refused {
        states: u128,
        actions: usize,
        /// Bytes of the flat model's arrays.
        needed: u128,
        max_states: u64,
        max_memory: u64,
    },
    /// Solved: the solution, its mean value at the start distribution, and
    /// the seconds of the whole flat solve.
    Solved {
        solution: Box<FlatSolution>,
        value: f64,
        secs: f64,
        /// Certified bounds of `value` (with a precision).
        bounds: Option<(f64, f64)>,
    },
}

/// The optimum within a number of steps: asked for (`--horizon`), or the
/// domain's `limit N steps`.
pub struct HorizonValue {
    pub steps: u64,
    /// Whether this is the domain's `limit N steps`.
    pub of_limit: bool,
    pub outcome: HorizonOutcome,
}

/// How the optimum within a number of steps went.
pub enum HorizonOutcome {
    /// By backward induction: the mean value at the start distribution, a
    /// bound on its rounding error, and the seconds of backward induction.
    Solved {
        value: f64,
        half_width: f64,
        secs: f64,
    },
    /// The flat model and the two value vectors do not fit the context's
    /// limits: this many bytes.
    Refused { needed: u128 },
}

/// The executed policy's episodes.
#[derive(Clone, Copy, Debug)]
pub struct Executed {
    pub returns: Returns,
    pub seed: u64,
}

/// Everything `porl solve` reports.
pub struct SolveReport {
    /// The start distribution.
    pub start: Vec<(State, f64)>,
    pub request: SolveRequest,
    /// The hierarchy (from the rules) and its solution: `None` when its
    /// solve failed and porl fell back to a finite flat optimum
    /// ([`Fallback::Unsolved`], the failure in `hierarchy_failure`).
    pub hierarchy: Hierarchy,
    pub hierarchical: Option<HierarchicalSolution>,
    pub hierarchy_failure: Option<String>,
    /// The hierarchical value at the start distribution.
    pub hierarchical_value: f64,
    /// Its certified bounds (with a precision).
    pub hierarchical_bounds: Option<(f64, f64)>,
    /// Seconds of the decomposition and of the hierarchical solve.
    pub decompose_secs: f64,
    pub hierarchical_secs: f64,
    pub flat: FlatOutcome,
    /// The optimum within `--horizon` steps and within the domain's limit.
    pub horizons: Vec<HorizonValue>,
    /// Why the hierarchy is of no use (docs/decomposition.md, "The
    /// fallback rule"), when it is not.
    pub no_useful_hierarchy: Option<Fallback>,
    /// The number of factors of the decomposition.
    pub factors: usize,
    pub executed: Option<Executed>,
}

impl SolveReport {
    /// `flat − hierarchical` at the start distribution, where both are
    /// known.
    pub fn gap(&self) -> Option<f64> {
        self.flat_value().map(|v| v - self.hierarchical_value)
    }

    /// The flat optimum at the start distribution, where it was solved.
    pub fn flat_value(&self) -> Option<f64> {
        match &self.flat {
            FlatOutcome::Solved { value, .. } => Some(*value),
            _ => None,
        }
    }

    /// Whether porl uses the flat representation: the hierarchy is of no
    /// use and the flat optimum was solved.
    pub fn falls_back(&self) -> bool {
        self.no_useful_hierarchy.is_some() && self.flat_value().is_some()
    }

    /// The value porl reports for the domain: the flat optimum when it
    /// falls back, the hierarchical value otherwise.
    pub fn value(&self) -> f64 {
        match self.flat_value() {
            Some(v) if self.falls_back() => v,
            _ => self.hierarchical_value,
        }
    }

    /// The table entries of the representation porl uses.
    pub fn entries(&self) -> u64 {
        if self.falls_back() {
            self.hierarchy.stats.flat_entries
        } else {
            self.hierarchy.stats.total_entries
        }
    }
}

/// A hierarchical solve that converged, or the error that says it did not.
fn converged(hs: HierarchicalSolution) -> Result<HierarchicalSolution, Error> {
    if hs.converged {
        return Ok(hs);
    }
    Err(Error::NotConverged {
        what: "the hierarchy".to_string(),
        sweeps: hs.subtask_sweeps.max(hs.root_sweeps),
        residual: hs.residual,
    })
}

/// Whether the flat optimum was solved and is finite.
fn flat_finite(flat: &FlatOutcome) -> bool {
    matches!(flat, FlatOutcome::Solved { value, .. } if value.is_finite())
}

/// The fallback rule: the size rules of the hierarchy, then the value
/// rule, `−∞` where the flat optimum is finite.
fn no_useful(h: &Hierarchy, hierarchical: f64, flat: &FlatOutcome) -> Option<Fallback> {
    h.fallback().or_else(|| match flat {
        FlatOutcome::Solved { value, .. } if value.is_finite() && !hierarchical.is_finite() => {
            Some(Fallback::Unreachable)
        }
        _ => None,
    })
}

/// Decompose `cm` from the rules, solve the hierarchy, the flat model where
/// it fits, and run the policy as `request` asks.
pub fn solve_report(
    cm: &Compiled,
    request: &SolveRequest,
    ctx: &Context,
) -> Result<SolveReport, Error> {
    let start = cm.start_states(ctx)?;
    if start.is_empty() {
        return Err(Error::NoStartState);
    }
    let opts = SolveOptions {
        policy: true,
        ..request.options
    };
    let t0 = Instant::now();
    let hierarchy = decompose(cm, Choice::Auto, ctx)?;
    let decompose_secs = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let solved = solve_hierarchical(cm, &hierarchy, &opts, ctx).and_then(converged);
    let hierarchical_secs = t1.elapsed().as_secs_f64();
    let flat = flat_outcome(cm, request, &opts, &start, ctx)?;
    // A hierarchy whose solve fails (value iteration misreads a slow
    // contraction as divergence, or runs out of sweeps) is of no use where
    // the flat optimum is finite; elsewhere its error is the answer.
    let (hs, unsolved) = match solved {
        Ok(hs) => (Some(hs), None),
        Err(e @ (Error::Diverged { .. } | Error::NotConverged { .. })) if flat_finite(&flat) => {
            (None, Some(e.to_string()))
        }
        Err(e) => return Err(e),
    };
    let hierarchical_value = hs.as_ref().map_or(f64::NEG_INFINITY, |hs| {
        hs.policy.mean_value(cm, &hierarchy, &start)
    });
    let hierarchical_bounds = hs
        .as_ref()
        .and_then(|hs| hs.mean_bounds(cm, &hierarchy, &start));
    let horizons = horizon_values(cm, request, &flat, &start, ctx)?;
    let no_useful_hierarchy = match unsolved {
        Some(_) => Some(Fallback::Unsolved),
        None => no_useful(&hierarchy, hierarchical_value, &flat),
    };
    let episodes = request.episodes.unwrap_or(match flat {
        FlatOutcome::Refused { .. } => 1000,
        _ => 0,
    });
    let executed = if episodes > 0 {
        let cap = request
            .episode_cap
            .or(cm.model.time_limit)
            .unwrap_or(100_000);
        let mut g = crate::model::rng(request.seed);
        let run = (episodes, cap);
        let returns = match (&flat, no_useful_hierarchy, &hs) {
            (FlatOutcome::Solved { solution, .. }, Some(_), _)
            | (FlatOutcome::Solved { solution, .. }, None, None) => {
                evaluate_flat(cm, solution, run, &mut g, &ctx.quiet())?
            }
            (_, _, Some(hs)) => evaluate(cm, &hierarchy, &hs.policy, run, &mut g, &ctx.quiet())?,
            (_, _, None) => {
                unreachable!("an unsolved hierarchy is kept only beside a solved flat optimum")
            }
        };
        Some(Executed {
            returns,
            seed: request.seed,
        })
    } else {
        None
    };
    let factors = factors(&hierarchy).len();
    Ok(SolveReport {
        no_useful_hierarchy,
        factors,
        hierarchy_failure: unsolved,
        start,
        request: *request,
        hierarchy,
        hierarchical: hs,
        hierarchical_value,
        hierarchical_bounds,
        decompose_secs,
        hierarchical_secs,
        flat,
        horizons,
        executed,
    })
}

/// The flat optimum where its model fits the context's limits.
fn flat_outcome(
    cm: &Compiled,
    request: &SolveRequest,
    opts: &SolveOptions,
    start: &[(State, f64)],
    ctx: &Context,
) -> Result<FlatOutcome, Error> {
    if request.no_flat {
        return Ok(FlatOutcome::Skipped);
    }
    let needed = FlatModel::bytes_needed(cm);
    if cm.check_limit(ctx).is_err() || !ctx.fits(needed) {
        return Ok(FlatOutcome::Refused {
            states: cm.space.len(),
            actions: cm.num_actions(),
            needed,
            max_states: ctx.max_states(),
            max_memory: ctx.max_memory(),
        });
    }
    let t = Instant::now();
    let fs = solve_flat(cm, opts, ctx)?;
    if !fs.converged {
        return Err(Error::NotConverged {
            what: "the flat model".to_string(),
            sweeps: fs.sweeps,
            residual: fs.residual,
        });
    }
    let value = fs.mean_value(cm, start);
    let bounds = opts.precision.map(|_| fs.mean_bounds(cm, start));
    Ok(FlatOutcome::Solved {
        solution: Box::new(fs),
        value,
        secs: t.elapsed().as_secs_f64(),
        bounds,
    })
}

/// The optimum within `--horizon` steps and within the domain's `limit N
/// steps` (once when they are the same), each by backward induction over
/// the flat model where it fits: the solved one's, or one built for it.
fn horizon_values(
    cm: &Compiled,
    request: &SolveRequest,
    flat: &FlatOutcome,
    start: &[(State, f64)],
    ctx: &Context,
) -> Result<Vec<HorizonValue>, Error> {
    let mut asked: Vec<(u64, bool)> = request.horizon.map(|n| (n, false)).into_iter().collect();
    if let Some(limit) = cm.model.time_limit {
        match asked.first_mut() {
            Some(h) if h.0 == limit => h.1 = true,
            _ => asked.push((limit, true)),
        }
    }
    if asked.is_empty() {
        return Ok(Vec::new());
    }
    let needed = FlatModel::bytes_needed(cm).saturating_add(horizon::bytes_needed(cm));
    let built;
    let model = match flat {
        FlatOutcome::Solved { solution, .. } if ctx.fits(needed) => &solution.model,
        FlatOutcome::Skipped if cm.check_limit(ctx).is_ok() && ctx.fits(needed) => {
            built = FlatModel::build(cm, ctx)?;
            &built
        }
        _ => {
            return Ok(asked
                .into_iter()
                .map(|(steps, of_limit)| HorizonValue {
                    steps,
                    of_limit,
                    outcome: HorizonOutcome::Refused { needed },
                })
                .collect())
        }
    };
    asked
        .into_iter()
        .map(|(steps, of_limit)| {
            let t = Instant::now();
            let h = solve_horizon(model, steps, ctx)?;
            Ok(HorizonValue {
                steps,
                of_limit,
                outcome: HorizonOutcome::Solved {
                    value: h.mean_value(model, start),
                    half_width: h.half_width,
                    secs: t.elapsed().as_secs_f64(),
                },
            })
        })
        .collect()
}
