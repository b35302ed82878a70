//! `porl._porl`: the extension module behind the `porl` Python package.
//!
//! A thin layer over the library: every question is answered by porl's
//! own functions (`porl::compile`, `Compiled::sample_start`, `Compiled::step`,
//! `Compiled::outcomes_into`, `porl::decompose`, `porl::render`, the solvers
//! and the episode loop's random controller). What lives here is only the
//! conversion to Python objects and NumPy arrays, the Gymnasium conventions
//! (terminated and truncated apart, autoreset), and the ANSI drawing of a
//! state on its grids (`draw.rs`).

mod draw;
mod solution;
mod stepper;

use std::path::PathBuf;
use std::sync::Arc;

use miette::Diagnostic;
use numpy::PyArray1;
use porl::decompose::Choice;
use porl::model::{Compiled, State, Value, VariableKind};
use porl::Context;
use pyo3::exceptions::{PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

include!(concat!(env!("OUT_DIR"), "/bundled.rs"));

/// The diagnostic as porl's command line draws it on a pipe: no colours,
/// 80 columns.
pub(crate) fn render(d: &dyn Diagnostic) -> String {
    let mut out = String::new();
    let handler =
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(80);
    if handler.render_report(&mut out, d).is_err() {
        out = d.to_string();
    }
    out
}

/// The `porl::` codes of a diagnostic and of the problems it bundles.
fn codes(d: &dyn Diagnostic) -> Vec<String> {
    let mut out: Vec<String> = d.code().map(|c| c.to_string()).into_iter().collect();
    if let Some(related) = d.related() {
        for r in related {
            out.extend(codes(r));
        }
    }
    out
}

/// `porl.PorlError` (defined in `porl/_errors.py`) for a diagnostic.
pub(crate) fn porl_error(py: Python<'_>, d: &dyn Diagnostic) -> PyErr {
    let made = py
        .import("porl._errors")
        .and_then(|m| m.getattr("PorlError"))
        .and_then(|class| class.call1((render(d), codes(d))));
    match made {
        Ok(e) => PyErr::from_value(e),
        Err(e) => e,
    }
}

/// The error `porl simulate` gives when the start draws find no state.
pub(crate) fn no_start_found(py: Python<'_>, cm: &Compiled) -> PyErr {
    porl_error(py, &cm.no_start_found())
}

/// A compiled domain, shared by the environments made from it.
#[pyclass(frozen, module = "porl._porl")]
pub struct Domain {
    pub(crate) cm: Arc<Compiled>,
    /// The name the diagnostics use: the path, or `NAME.dom` when bundled.
    file: String,
    /// The run context of every question asked of the domain: its state
    /// limit and memory budget, built once from the options it was loaded
    /// with.
    pub(crate) ctx: Context<'static>,
}

/// The run context of the loading options: the state limit, and the
/// memory budget (by default the machine's).
fn context(max_states: u64, max_memory: Option<u64>) -> PyResult<Context<'static>> {
    if max_memory == Some(0) {
        return Err(PyValueError::new_err("max_memory must be at least 1 byte"));
    }
    let ctx = Context::new().with_max_states(max_states);
    Ok(match max_memory {
        Some(m) => ctx.with_max_memory(m),
        None => ctx,
    })
}

fn domain(file: String, compiled: PyResult<Compiled>, ctx: Context<'static>) -> PyResult<Domain> {
    Ok(Domain {
        cm: Arc::new(compiled?),
        file,
        ctx,
    })
}

fn compile(
    py: Python<'_>,
    file: String,
    src: String,
    set: Vec<(String, f64)>,
    ctx: Context<'static>,
) -> PyResult<Domain> {
    let name = file.clone();
    let compiled = py
        .detach(move || porl::compile(&name, &src, &set))
        .map_err(|report| porl_error(py, &report));
    domain(file, compiled, ctx)
}

impl Domain {
    fn check_state(&self, state: State) -> PyResult<()> {
        if u128::from(state) >= self.cm.space.len() {
            return Err(PyValueError::new_err(format!(
                "state {state} is outside the state space of {} states",
                self.cm.space.len()
            )));
        }
        Ok(())
    }

    fn check_action(&self, action: usize) -> PyResult<()> {
        if action >= self.cm.num_actions() {
            return Err(PyValueError::new_err(format!(
                "action {action} is not one of the {} actions",
                self.cm.num_actions()
            )));
        }
        Ok(())
    }

    /// The value index of `value` for variable `var`: a label (`str`), an
    /// integer of a range variable, or `(x, y)` of a cell.
    fn value_index(&self, var: usize, value: &Bound<'_, PyAny>) -> PyResult<Value> {
        let v = &self.cm.model.vars[var];
        let label: String = if let Ok(s) = value.extract::<String>() {
            s
        } else if let Ok((x, y)) = value.extract::<(i64, i64)>() {
            format!("({x},{y})")
        } else if let Ok(i) = value.extract::<i64>() {
            match v.kind {
                VariableKind::Range { .. } => i.to_string(),
                _ => {
                    return Err(PyTypeError::new_err(format!(
                        "variable `{}` takes one of its labels, not the integer {i}",
                        v.name
                    )))
                }
            }
        } else {
            return Err(PyTypeError::new_err(format!(
                "a value of `{}` is a label, an integer or (x, y)",
                v.name
            )));
        };
        v.labels
            .iter()
            .position(|l| *l == label)
            .map(|k| k as Value)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "`{label}` is not a value of `{}` (its values: {})",
                    v.name,
                    shorten(&v.labels)
                ))
            })
    }
}

/// The first labels, for a message.
fn shorten(labels: &[String]) -> String {
    let mut s = labels
        .iter()
        .take(12)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if labels.len() > 12 {
        s.push_str(&format!(", … ({} in all)", labels.len()));
    }
    s
}

#[pymethods]
impl Domain {
    /// Read, check and compile a `.dom` file, with `set` overriding its
    /// constants (`porl check FILE --set NAME=VALUE`).
    #[staticmethod]
    #[pyo3(signature = (path, set = Vec::new(), max_states = porl::context::DEFAULT_STATE_LIMIT, max_memory = None))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        set: Vec<(String, f64)>,
        max_states: u64,
        max_memory: Option<u64>,
    ) -> PyResult<Domain> {
        let ctx = context(max_states, max_memory)?;
        let file = path.display().to_string();
        let compiled = py
            .detach(|| porl::load(&path, &set))
            .map_err(|e| porl_error(py, &e));
        domain(file, compiled, ctx)
    }

    /// Compile `source`, named `name` in diagnostics.
    #[staticmethod]
    #[pyo3(signature = (name, source, set = Vec::new(), max_states = porl::context::DEFAULT_STATE_LIMIT, max_memory = None))]
    fn from_source(
        py: Python<'_>,
        name: String,
        source: String,
        set: Vec<(String, f64)>,
        max_states: u64,
        max_memory: Option<u64>,
    ) -> PyResult<Domain> {
        compile(py, name, source, set, context(max_states, max_memory)?)
    }

    /// Compile the bundled domain `name` (a file of the repository's
    /// `domains/`, embedded when the package was built).
    #[staticmethod]
    #[pyo3(signature = (name, set = Vec::new(), max_states = porl::context::DEFAULT_STATE_LIMIT, max_memory = None))]
    fn bundled(
        py: Python<'_>,
        name: &str,
        set: Vec<(String, f64)>,
        max_states: u64,
        max_memory: Option<u64>,
    ) -> PyResult<Domain> {
        let src = bundled_source(name)?;
        let ctx = context(max_states, max_memory)?;
        compile(py, format!("{name}.dom"), src.to_string(), set, ctx)
    }

    /// The state limit the domain was loaded with.
    #[getter]
    fn max_states(&self) -> u64 {
        self.ctx.max_states()
    }

    /// The memory budget the domain was loaded with, in bytes.
    #[getter]
    fn max_memory(&self) -> u64 {
        self.ctx.max_memory()
    }

    /// The domain's name (`domain NAME`).
    #[getter]
    fn name(&self) -> &str {
        &self.cm.model.name
    }

    /// The file name its diagnostics use.
    #[getter]
    fn file(&self) -> &str {
        &self.file
    }

    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.cm
            .model
            .actions
            .iter()
            .map(|a| a.name.clone())
            .collect()
    }

    #[getter]
    fn variable_names(&self) -> Vec<String> {
        self.cm.model.vars.iter().map(|v| v.name.clone()).collect()
    }

    /// The labels of each variable's values, in value-index order.
    #[getter]
    fn labels(&self) -> Vec<Vec<String>> {
        self.cm
            .model
            .vars
            .iter()
            .map(|v| v.labels.clone())
            .collect()
    }

    /// The number of values of each variable (the radices of the index).
    #[getter]
    fn radix(&self) -> Vec<u64> {
        (0..self.cm.num_vars())
            .map(|i| self.cm.space.radix(i))
            .collect()
    }

    /// The size of the product of the variables: state indices are below it.
    #[getter]
    fn num_states(&self) -> u128 {
        self.cm.space.len()
    }

    #[getter]
    fn num_actions(&self) -> usize {
        self.cm.num_actions()
    }

    /// `limit N steps`, if the domain has one.
    #[getter]
    fn time_limit(&self) -> Option<u64> {
        self.cm.model.time_limit
    }

    /// The front end's warnings, rendered, and their codes.
    #[getter]
    fn warnings(&self) -> Option<(String, Vec<String>)> {
        self.cm.warnings.as_ref().map(|w| (render(w), codes(w)))
    }

    fn is_valid(&self, state: State) -> PyResult<bool> {
        self.check_state(state)?;
        Ok(self.cm.is_valid(state))
    }

    /// Whether `state` satisfies a goal (and is valid).
    fn is_terminal(&self, state: State) -> PyResult<bool> {
        self.check_state(state)?;
        Ok(self.cm.is_valid(state) && self.cm.is_terminal(state))
    }

    /// The value indices of `state`.
    fn decode(&self, state: State) -> PyResult<Vec<Value>> {
        self.check_state(state)?;
        Ok(self.cm.space.values(state))
    }

    /// `state` as a dict from variable names to values: integers for range
    /// variables, labels otherwise.
    fn named<'py>(&self, py: Python<'py>, state: State) -> PyResult<Bound<'py, PyDict>> {
        self.check_state(state)?;
        let d = PyDict::new(py);
        for (i, v) in self.cm.model.vars.iter().enumerate() {
            let k = self.cm.space.get(state, i);
            match v.kind {
                VariableKind::Range { lo } => d.set_item(&v.name, lo + i64::from(k))?,
                _ => d.set_item(&v.name, &v.labels[k as usize])?,
            }
        }
        Ok(d)
    }

    /// The index of the state with these value indices.
    fn encode(&self, values: Vec<Value>) -> PyResult<State> {
        if values.len() != self.cm.num_vars() {
            return Err(PyValueError::new_err(format!(
                "{} values for {} variables",
                values.len(),
                self.cm.num_vars()
            )));
        }
        for (i, &v) in values.iter().enumerate() {
            if u64::from(v) >= self.cm.space.radix(i) {
                return Err(PyValueError::new_err(format!(
                    "value index {v} of `{}` is not below {}",
                    self.cm.model.vars[i].name,
                    self.cm.space.radix(i)
                )));
            }
        }
        Ok(self.cm.space.encode(&values))
    }

    /// The index of the state named by a mapping from every variable's
    /// name to its value (a label, an integer of a range variable, or
    /// `(x, y)` of a cell).
    fn state_of(&self, values: &Bound<'_, PyDict>) -> PyResult<State> {
        let m = &self.cm.model;
        let mut out = vec![0; self.cm.num_vars()];
        let mut seen = vec![false; out.len()];
        for (k, v) in values.iter() {
            let name: String = k.extract()?;
            let var = m.vars.iter().position(|x| x.name == name).ok_or_else(|| {
                PyKeyError::new_err(format!("`{name}` is not a variable of `{}`", m.name))
            })?;
            out[var] = self.value_index(var, &v)?;
            seen[var] = true;
        }
        if let Some(i) = seen.iter().position(|s| !s) {
            return Err(PyKeyError::new_err(format!(
                "no value for variable `{}`",
                m.vars[i].name
            )));
        }
        Ok(self.cm.space.encode(&out))
    }

    /// `(x=2, y=9)`.
    fn show(&self, state: State) -> PyResult<String> {
        self.check_state(state)?;
        Ok(self.cm.show(state))
    }

    /// The state drawn on its grids, with its objects and other values.
    fn draw(&self, state: State) -> PyResult<String> {
        self.check_state(state)?;
        Ok(draw::draw(&self.cm, state))
    }

    /// The exact outcomes of `action` in `state`:
    /// `[(p, next, reward, terminated)]`, as in `P` (see `transitions`).
    fn outcomes<'py>(
        &self,
        py: Python<'py>,
        state: State,
        action: usize,
    ) -> PyResult<Bound<'py, PyList>> {
        self.check_state(state)?;
        self.check_action(action)?;
        let mut buf = Vec::new();
        row(py, &self.cm, state, action, &mut buf)
    }

    /// The whole exact model as toy_text's `P`: `P[s][a]` is a list of
    /// `(p, s', r, terminated)` for every valid state `s`. Refused when the
    /// product of the variables times the actions is above `limit`.
    fn transitions<'py>(&self, py: Python<'py>, limit: u64) -> PyResult<Bound<'py, PyDict>> {
        let cm = &self.cm;
        let pairs = cm.space.len().saturating_mul(cm.num_actions() as u128);
        if pairs > u128::from(limit) {
            return Err(py
                .import("porl._errors")?
                .getattr("ModelTooLarge")?
                .call1((cm.space.len(), cm.num_actions(), limit))
                .map(PyErr::from_value)?);
        }
        let states = cm
            .valid_states(&self.ctx.with_max_states(u64::MAX))
            .map_err(|e| porl_error(py, &e))?;
        let p = PyDict::new(py);
        let mut buf = Vec::new();
        for s in states {
            let rows = PyDict::new(py);
            for a in 0..cm.num_actions() {
                rows.set_item(a, row(py, cm, s, a, &mut buf)?)?;
            }
            p.set_item(s, rows)?;
        }
        Ok(p)
    }

    /// The valid states, ascending (at most `limit` in the product).
    fn valid_states<'py>(
        &self,
        py: Python<'py>,
        limit: u64,
    ) -> PyResult<Bound<'py, PyArray1<u64>>> {
        let cm = self.cm.clone();
        let ctx = self.ctx.with_max_states(limit);
        let states = py
            .detach(move || cm.valid_states(&ctx))
            .map_err(|e| porl_error(py, &e))?;
        Ok(PyArray1::from_vec(py, states))
    }

    /// The start distribution: `[(state, probability)]`.
    fn start_states(&self, py: Python<'_>, limit: u64) -> PyResult<Vec<(State, f64)>> {
        let cm = self.cm.clone();
        let ctx = self.ctx.with_max_states(limit);
        py.detach(move || cm.start_states(&ctx))
            .map_err(|e| porl_error(py, &e))
    }

    /// The hierarchy: `(json, dot, text)` as `porl compile --format …`
    /// writes them. `discovery` is `auto`, `structure`, `exact` or `sample`.
    #[pyo3(signature = (discovery = "auto", explore_steps = None, seed = 0))]
    fn hierarchy(
        &self,
        py: Python<'_>,
        discovery: &str,
        explore_steps: Option<u64>,
        seed: u64,
    ) -> PyResult<(String, String, String)> {
        let cm = self.cm.clone();
        let choice =
            Choice::named(discovery, &cm, explore_steps, seed).map_err(PyValueError::new_err)?;
        let ctx = self.ctx;
        let h = py
            .detach(|| porl::decompose(&cm, choice, &ctx))
            .map_err(|e| porl_error(py, &e))?;
        Ok((
            porl::render::render_json(&cm, &h, None),
            porl::render::render_dot(&cm, &h),
            porl::render::render_text(&cm, &h, None),
        ))
    }

    /// Solve the domain: `method` is `hierarchical` (the decomposition's
    /// policy, as `porl solve` reports it) or `flat` (value iteration).
    #[pyo3(signature = (method = "hierarchical", tolerance = None, max_sweeps = None))]
    fn solve(
        &self,
        py: Python<'_>,
        method: &str,
        tolerance: Option<f64>,
        max_sweeps: Option<usize>,
    ) -> PyResult<solution::Solution> {
        solution::Solution::new(
            py,
            self.cm.clone(),
            method,
            (tolerance, max_sweeps),
            self.ctx,
        )
    }

    /// A single environment's stepper over this domain.
    #[pyo3(signature = (max_episode_steps = None, values = false))]
    fn stepper(&self, max_episode_steps: Option<u64>, values: bool) -> stepper::Stepper {
        stepper::Stepper::new(self.cm.clone(), max_episode_steps, values)
    }

    /// `num_envs` environments stepped together.
    #[pyo3(signature = (num_envs, max_episode_steps = None, values = false, autoreset = true))]
    fn batch(
        &self,
        num_envs: usize,
        max_episode_steps: Option<u64>,
        values: bool,
        autoreset: bool,
    ) -> PyResult<stepper::Batch> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        Ok(stepper::Batch::new(
            self.cm.clone(),
            num_envs,
            max_episode_steps,
            values,
            autoreset,
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Domain({:?}: {} variables, {} actions, {} states)",
            self.cm.model.name,
            self.cm.num_vars(),
            self.cm.num_actions(),
            self.cm.space.len()
        )
    }
}

/// `P[s][a]`: porl's exact outcomes, with toy_text's next state always an
/// index. A goal state is absorbing, `(1, s, 0, True)`; an outcome that
/// leaves through a door ends the episode where the object stood, as the
/// environment does.
fn row<'py>(
    py: Python<'py>,
    cm: &Compiled,
    s: State,
    a: usize,
    buf: &mut Vec<porl::model::Outcome>,
) -> PyResult<Bound<'py, PyList>> {
    if !cm.is_valid(s) {
        return Err(PyValueError::new_err(format!(
            "state {s} is not a valid state (an encoded object is off its grid)"
        )));
    }
    cm.outcomes_into(s, a, buf);
    let list = PyList::empty(py);
    for o in buf.iter() {
        let next = o.next.unwrap_or(s);
        list.append(PyTuple::new(
            py,
            [
                o.p.into_pyobject(py)?.into_any(),
                next.into_pyobject(py)?.into_any(),
                o.reward.into_pyobject(py)?.into_any(),
                pyo3::types::PyBool::new(py, o.terminal)
                    .to_owned()
                    .into_any(),
            ],
        )?)?;
    }
    Ok(list)
}

fn bundled_source(name: &str) -> PyResult<&'static str> {
    BUNDLED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, src)| *src)
        .ok_or_else(|| {
            let names: Vec<&str> = BUNDLED.iter().map(|(n, _)| *n).collect();
            PyKeyError::new_err(format!(
                "`{name}` is not a bundled domain (they are: {})",
                names.join(", ")
            ))
        })
}

/// The names of the bundled domains.
#[pyfunction]
fn bundled_names() -> Vec<&'static str> {
    BUNDLED.iter().map(|(n, _)| *n).collect()
}

/// The source of a bundled domain.
#[pyfunction]
fn bundled_text(name: &str) -> PyResult<&'static str> {
    bundled_source(name)
}

#[pymodule]
fn _porl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Domain>()?;
    m.add_class::<stepper::Stepper>()?;
    m.add_class::<stepper::Batch>()?;
    m.add_class::<solution::Solution>()?;
    m.add_function(wrap_pyfunction!(bundled_names, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_text, m)?)?;
    m.add("DEFAULT_STATE_LIMIT", porl::context::DEFAULT_STATE_LIMIT)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
