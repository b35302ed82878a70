//! A solved domain: porl's flat optimum (`porl::solve_flat`) or the
//! hierarchical policy of the decomposition (`porl::solve_hierarchical`),
//! asked for values and actions state by state.

use std::sync::Arc;

use numpy::{PyArray1, PyReadonlyArray1};
use porl::decompose::{factors, Choice, Fallback, Hierarchy};
use porl::model::{Compiled, State};
use porl::solve::flat::FlatSolution;
use porl::solve::policy::{Pick, Runner};
use porl::solve::{HierarchicalPolicy, SolveOptions};
use porl::Context;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

enum Solved {
    Flat(FlatSolution),
    Hierarchical {
        h: Hierarchy,
        policy: HierarchicalPolicy,
    },
}

/// Values and a greedy policy over the state indices.
#[pyclass(frozen, module = "porl._porl")]
pub struct Solution {
    cm: Arc<Compiled>,
    /// The domain's run context.
    ctx: Context<'static>,
    solved: Solved,
    /// Sweeps of value iteration (for the hierarchy: the subtasks' and the
    /// root's together).
    #[pyo3(get)]
    sweeps: usize,
    /// The largest final Bellman residual.
    #[pyo3(get)]
    residual: f64,
    #[pyo3(get)]
    method: &'static str,
    /// Why the flat representation was used where the hierarchy was asked
    /// for ("no useful hierarchy: N factors, falling back to flat (…)"), or
    /// `None`.
    #[pyo3(get)]
    fallback: Option<String>,
}

/// The flat solution to use instead of hierarchy `h` (docs/decomposition.md,
/// "The fallback rule"): when its table sizes rule it out, or its value at
/// the start is `−∞` where flat's is finite, and the flat model fits.
fn fall_back(
    cm: &Compiled,
    h: &Hierarchy,
    policy: &HierarchicalPolicy,
    opts: &SolveOptions,
    ctx: &Context,
) -> Option<(FlatSolution, String)> {
    let start = cm.start_states(ctx).ok()?;
    let unreachable = policy.mean_value(cm, h, &start) == f64::NEG_INFINITY;
    let by_size = h.fallback();
    if by_size.is_none() && !unreachable {
        return None;
    }
    let fs = porl::solve_flat(cm, opts, ctx)
        .ok()
        .filter(|fs| fs.converged)?;
    let why = match by_size {
        Some(f) => f,
        None if fs.mean_value(cm, &start).is_finite() => Fallback::Unreachable,
        None => return None,
    };
    let notice = format!("{} ({})", Fallback::notice(factors(h).len()), why.why());
    Some((fs, notice))
}

impl Solution {
    pub fn new(
        py: Python<'_>,
        cm: Arc<Compiled>,
        method: &str,
        (tolerance, max_sweeps): (Option<f64>, Option<usize>),
        ctx: Context<'static>,
    ) -> PyResult<Solution> {
        let mut opts = SolveOptions::default();
        if let Some(t) = tolerance {
            if !(t > 0.0 && t.is_finite()) {
                return Err(PyValueError::new_err("tolerance must be a positive number"));
            }
            opts.tolerance = t;
            // A residual is not an error bound: values to a tolerance are
            // not certified, as `porl solve --tolerance` says.
            opts.precision = None;
        }
        if let Some(m) = max_sweeps {
            if m == 0 {
                return Err(PyValueError::new_err("max_sweeps must be at least 1"));
            }
            opts.max_sweeps = m;
        }
        let not_converged = |what: &str, sweeps, residual| porl::Error::NotConverged {
            what: what.to_string(),
            sweeps,
            residual,
        };
        let err = |e: porl::Error| crate::porl_error(py, &e);
        match method {
            "flat" => {
                let c = cm.clone();
                let fs = py
                    .detach(move || porl::solve_flat(&c, &opts, &ctx))
                    .map_err(err)?;
                if !fs.converged {
                    return Err(err(not_converged("the flat model", fs.sweeps, fs.residual)));
                }
                Ok(Solution {
                    cm,
                    ctx,
                    sweeps: fs.sweeps,
                    residual: fs.residual,
                    solved: Solved::Flat(fs),
                    method: "flat",
                    fallback: None,
                })
            }
            "hierarchical" => {
                let c = cm.clone();
                let (h, hs) = py
                    .detach(move || {
                        let h = porl::decompose(&c, Choice::Auto, &ctx)?;
                        let hs = porl::solve_hierarchical(&c, &h, &opts, &ctx)?;
                        Ok::<_, porl::Error>((h, hs))
                    })
                    .map_err(err)?;
                let sweeps = hs.subtask_sweeps.max(hs.root_sweeps);
                if !hs.converged {
                    return Err(err(not_converged("the hierarchy", sweeps, hs.residual)));
                }
                let c = cm.clone();
                let policy = hs.policy;
                let (h, policy, flat) = py.detach(move || {
                    let flat = fall_back(&c, &h, &policy, &opts, &ctx);
                    (h, policy, flat)
                });
                if let Some((fs, notice)) = flat {
                    return Ok(Solution {
                        cm,
                        ctx,
                        sweeps: fs.sweeps,
                        residual: fs.residual,
                        solved: Solved::Flat(fs),
                        method: "flat",
                        fallback: Some(notice),
                    });
                }
                Ok(Solution {
                    cm,
                    ctx,
                    sweeps: hs.subtask_sweeps + hs.root_sweeps,
                    residual: hs.residual,
                    solved: Solved::Hierarchical { h, policy },
                    method: "hierarchical",
                    fallback: None,
                })
            }
            other => Err(PyValueError::new_err(format!(
                "method is `hierarchical` or `flat`, not `{other}`"
            ))),
        }
    }

    fn check(&self, state: State) -> PyResult<()> {
        if u128::from(state) >= self.cm.space.len() || !self.cm.is_valid(state) {
            return Err(PyValueError::new_err(format!(
                "{state} is not a valid state"
            )));
        }
        Ok(())
    }

    /// The value of a valid state: 0 at a goal, `-inf` where the goal
    /// cannot be reached for sure.
    fn value_at(&self, state: State) -> f64 {
        match &self.solved {
            Solved::Flat(fs) => fs.value_of(&self.cm, state).unwrap_or(f64::NEG_INFINITY),
            Solved::Hierarchical { h, policy } => policy.value(&self.cm, h, state),
        }
    }

    /// The greedy primitive action at a valid state; `None` at a goal or
    /// where no action reaches it. For the hierarchy: the first step of the
    /// multi-tasking action the policy chooses there afresh.
    fn action_at(&self, state: State) -> Option<usize> {
        match &self.solved {
            Solved::Flat(fs) => {
                if fs.value_of(&self.cm, state)? == f64::NEG_INFINITY {
                    return None;
                }
                fs.greedy(state).map(|(a, _)| a)
            }
            Solved::Hierarchical { h, policy } => Runner::new()
                .act(
                    policy,
                    &self.cm,
                    h,
                    state,
                    Pick::Greedy,
                    &mut porl::model::rng(0),
                )
                .map(|a| a.action),
        }
    }
}

#[pymethods]
impl Solution {
    /// The value of state index `state`.
    fn value(&self, state: State) -> PyResult<f64> {
        self.check(state)?;
        Ok(self.value_at(state))
    }

    /// The greedy action at state index `state` (`None` at a goal).
    fn action(&self, state: State) -> PyResult<Option<usize>> {
        self.check(state)?;
        Ok(self.action_at(state))
    }

    /// `value` of each state of an array (NaN for an invalid index).
    fn values<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray1<'py, u64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let states = states.as_array();
        let out: Vec<f64> = states
            .iter()
            .map(|&s| match self.check(s) {
                Ok(()) => self.value_at(s),
                Err(_) => f64::NAN,
            })
            .collect();
        Ok(PyArray1::from_vec(py, out))
    }

    /// `action` of each state of an array (-1 where there is none).
    fn actions<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray1<'py, u64>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let states = states.as_array();
        let out: Vec<i64> = states
            .iter()
            .map(|&s| match self.check(s) {
                Ok(()) => self.action_at(s).map_or(-1, |a| a as i64),
                Err(_) => -1,
            })
            .collect();
        Ok(PyArray1::from_vec(py, out))
    }

    /// The mean value over the start distribution (enumerated within
    /// `limit`), as `porl solve` reports it.
    #[pyo3(signature = (limit = porl::context::DEFAULT_STATE_LIMIT))]
    fn start_value(&self, py: Python<'_>, limit: u64) -> PyResult<f64> {
        let start = self
            .cm
            .start_states(&self.ctx.with_max_states(limit))
            .map_err(|e| crate::porl_error(py, &e))?;
        if start.is_empty() {
            return Err(crate::porl_error(py, &porl::Error::NoStartState));
        }
        Ok(match &self.solved {
            Solved::Flat(fs) => fs.mean_value(&self.cm, &start),
            Solved::Hierarchical { h, policy } => policy.mean_value(&self.cm, h, &start),
        })
    }
}
