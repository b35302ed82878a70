//! Episodes one step at a time, as Gymnasium asks for them: a single
//! environment ([`Stepper`]) and a batch stepped together ([`Batch`]).
//!
//! Both step with the library's `porl::episode::Stepper` (the episode
//! loop's rules, `porl::episode::run_from`): a start
//! drawn by `Compiled::sample_start`, steps by `Compiled::step`, all from
//! one seeded generator per environment, and an episode cut (truncated,
//! not terminated) after `max_episode_steps` steps, the domain's
//! `limit N steps` by default. Seeded with `porl simulate`'s seed and
//! driven by [`Stepper::sample_action`], a stepper walks exactly the
//! episodes `porl simulate` walks.

use std::sync::Arc;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use porl::episode::{Controller, RandomController, Stepper as Walk};
use porl::model::{Compiled, Rng, State, Value};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One environment's episode: its generator and the library's stepper
/// (the episode loop's rules).
struct Slot {
    rng: Rng,
    walk: Walk,
}

impl Slot {
    fn new(cm: &Compiled, max_episode_steps: Option<u64>) -> Slot {
        Slot {
            rng: porl::model::rng(0),
            walk: Walk::new(cm, max_episode_steps),
        }
    }

    /// A new episode from the start distribution; `false` when the start
    /// draws found no state.
    fn reset(&mut self, cm: &Compiled) -> bool {
        self.walk.reset(cm, &mut self.rng).is_ok()
    }

    /// One step of `action`: `(reward, terminated, truncated)`.
    #[inline]
    fn step(&mut self, cm: &Compiled, action: usize) -> (f64, bool, bool) {
        let o = self.walk.step(cm, action, &mut self.rng);
        (o.reward, o.terminated, o.truncated)
    }
}

/// How an observation is given: the state index or its value indices.
fn observe<'py>(
    py: Python<'py>,
    cm: &Compiled,
    state: State,
    values: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if values {
        let mut v: Vec<Value> = vec![0; cm.num_vars()];
        cm.space.decode(state, &mut v);
        let v: Vec<i64> = v.into_iter().map(i64::from).collect();
        Ok(PyArray1::from_vec(py, v).into_any())
    } else {
        Ok(state.into_pyobject(py)?.into_any())
    }
}

fn cap_of(cm: &Compiled, max_episode_steps: Option<u64>) -> u64 {
    Walk::new(cm, max_episode_steps).cap
}

/// A single environment.
#[pyclass(module = "porl._porl")]
pub struct Stepper {
    cm: Arc<Compiled>,
    slot: Slot,
    cap: u64,
    values: bool,
    seeded: bool,
    started: bool,
}

impl Stepper {
    pub fn new(cm: Arc<Compiled>, max_episode_steps: Option<u64>, values: bool) -> Stepper {
        Stepper {
            cap: cap_of(&cm, max_episode_steps),
            slot: Slot::new(&cm, max_episode_steps),
            cm,
            values,
            seeded: false,
            started: false,
        }
    }

    fn check_started(&self) -> PyResult<()> {
        if self.started {
            Ok(())
        } else {
            Err(PyRuntimeError::new_err(
                "the environment has not been reset: call reset() first",
            ))
        }
    }
}

#[pymethods]
impl Stepper {
    /// Start an episode; `seed` reseeds the generator (porl's ChaCha8, as
    /// `porl simulate --seed`), otherwise its stream goes on. The first
    /// reset needs a seed.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(seed) = seed {
            self.slot.rng = porl::model::rng(seed);
            self.seeded = true;
        }
        if !self.seeded {
            return Err(PyRuntimeError::new_err("the first reset needs a seed"));
        }
        if !self.slot.reset(&self.cm) {
            return Err(crate::no_start_found(py, &self.cm));
        }
        self.started = true;
        observe(py, &self.cm, self.slot.walk.state, self.values)
    }

    /// One step: `(observation, reward, terminated, truncated, info)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: usize,
    ) -> PyResult<(Bound<'py, PyAny>, f64, bool, bool, Bound<'py, PyDict>)> {
        if action >= self.cm.num_actions() {
            return Err(PyValueError::new_err(format!(
                "action {action} is not one of the {} actions",
                self.cm.num_actions()
            )));
        }
        self.check_started()?;
        let (reward, terminated, truncated) = self.slot.step(&self.cm, action);
        Ok((
            observe(py, &self.cm, self.slot.walk.state, self.values)?,
            reward,
            terminated,
            truncated,
            PyDict::new(py),
        ))
    }

    /// A uniformly random action drawn from the environment's own
    /// generator, as `porl simulate`'s random policy draws it. It advances
    /// the stream that the steps use.
    fn sample_action(&mut self) -> PyResult<usize> {
        self.check_started()?;
        RandomController
            .act(&self.cm, self.slot.walk.state, &mut self.slot.rng)
            .ok_or_else(|| PyRuntimeError::new_err("the domain has no action"))
    }

    /// The current state index.
    #[getter]
    fn get_state(&self) -> PyResult<State> {
        self.check_started()?;
        Ok(self.slot.walk.state)
    }

    /// Put the environment in a valid state (the episode's steps go on).
    #[setter]
    fn set_state(&mut self, state: State) -> PyResult<()> {
        if u128::from(state) >= self.cm.space.len() || !self.cm.is_valid(state) {
            return Err(PyValueError::new_err(format!(
                "{state} is not a valid state"
            )));
        }
        self.slot.walk.put(&self.cm, state);
        self.started = true;
        Ok(())
    }

    /// Steps taken in this episode.
    #[getter]
    fn steps(&self) -> u64 {
        self.slot.walk.steps
    }

    /// The step at which an episode is truncated (`None`: never).
    #[getter]
    fn max_episode_steps(&self) -> Option<u64> {
        (self.cap != u64::MAX).then_some(self.cap)
    }

    /// The observation of `state`.
    fn observation<'py>(&self, py: Python<'py>, state: State) -> PyResult<Bound<'py, PyAny>> {
        observe(py, &self.cm, state, self.values)
    }
}

/// Environments stepped together, with Gymnasium's next-step autoreset:
/// the step after an episode ends resets it (its action ignored, reward
/// 0, neither terminated nor truncated).
#[pyclass(module = "porl._porl")]
pub struct Batch {
    cm: Arc<Compiled>,
    slots: Vec<Slot>,
    /// `pending[i]`: environment `i` ended and resets at its next step.
    pending: Vec<bool>,
    cap: u64,
    values: bool,
    autoreset: bool,
    seeded: bool,
}

impl Batch {
    pub fn new(
        cm: Arc<Compiled>,
        num_envs: usize,
        max_episode_steps: Option<u64>,
        values: bool,
        autoreset: bool,
    ) -> Batch {
        Batch {
            cap: cap_of(&cm, max_episode_steps),
            slots: (0..num_envs)
                .map(|_| Slot::new(&cm, max_episode_steps))
                .collect(),
            cm,
            pending: vec![false; num_envs],
            values,
            autoreset,
            seeded: false,
        }
    }

    /// The observations of every environment.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.slots.len();
        if self.values {
            let k = self.cm.num_vars();
            let mut out = vec![0i64; n * k];
            let mut v: Vec<Value> = vec![0; k];
            for (i, slot) in self.slots.iter().enumerate() {
                self.cm.space.decode(slot.walk.state, &mut v);
                for (o, &x) in out[i * k..(i + 1) * k].iter_mut().zip(&v) {
                    *o = i64::from(x);
                }
            }
            Ok(PyArray1::from_vec(py, out).reshape([n, k])?.into_any())
        } else {
            let out: Vec<i64> = self.slots.iter().map(|s| s.walk.state as i64).collect();
            Ok(PyArray1::from_vec(py, out).into_any())
        }
    }
}

#[pymethods]
impl Batch {
    /// Reset the environments (those of `mask`, when given). `seeds`, one
    /// per environment, reseed their generators; without them the streams
    /// go on. The first reset needs seeds.
    #[pyo3(signature = (seeds = None, mask = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<Option<u64>>>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.slots.len();
        let mask = mask.unwrap_or_else(|| vec![true; n]);
        if mask.len() != n {
            return Err(PyValueError::new_err(format!(
                "{} mask entries for {n} environments",
                mask.len()
            )));
        }
        if let Some(seeds) = &seeds {
            if seeds.len() != n {
                return Err(PyValueError::new_err(format!(
                    "{} seeds for {n} environments",
                    seeds.len()
                )));
            }
        }
        if !self.seeded && (seeds.is_none() || mask.contains(&false)) {
            return Err(PyRuntimeError::new_err(
                "the first reset resets every environment, each with a seed",
            ));
        }
        for (i, slot) in self.slots.iter_mut().enumerate() {
            if let (true, Some(seed)) = (mask[i], seeds.as_ref().and_then(|s| s[i])) {
                slot.rng = porl::model::rng(seed);
            } else if mask[i] && !self.seeded {
                return Err(PyRuntimeError::new_err(
                    "the first reset needs a seed for every environment",
                ));
            }
        }
        self.seeded = true;
        for ((slot, pending), reset) in self.slots.iter_mut().zip(&mut self.pending).zip(&mask) {
            if *reset {
                if !slot.reset(&self.cm) {
                    return Err(crate::no_start_found(py, &self.cm));
                }
                *pending = false;
            }
        }
        self.observations(py)
    }

    /// One step of every environment:
    /// `(observations, rewards, terminations, truncations)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        if !self.seeded {
            return Err(PyRuntimeError::new_err(
                "the environments have not been reset: call reset() first",
            ));
        }
        let actions = actions
            .as_slice()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let n = self.slots.len();
        if actions.len() != n {
            return Err(PyValueError::new_err(format!(
                "{} actions for {n} environments",
                actions.len()
            )));
        }
        let num_actions = self.cm.num_actions() as i64;
        if let Some(a) = actions.iter().find(|&&a| a < 0 || a >= num_actions) {
            return Err(PyValueError::new_err(format!(
                "action {a} is not one of the {num_actions} actions"
            )));
        }
        if !self.autoreset {
            if let Some(i) = self.pending.iter().position(|&p| p) {
                return Err(PyRuntimeError::new_err(format!(
                    "environment {i} ended and autoreset is off: reset it first (options={{'reset_mask': …}})"
                )));
            }
        }
        let mut rewards = vec![0.0f64; n];
        let mut terms = vec![false; n];
        let mut truncs = vec![false; n];
        let cm = &*self.cm;
        let slots = &mut self.slots;
        let pending = &mut self.pending;
        let autoreset = self.autoreset;
        let ok = py.detach(|| {
            for i in 0..n {
                if pending[i] && autoreset {
                    if !slots[i].reset(cm) {
                        return false;
                    }
                    pending[i] = false;
                    continue;
                }
                let (r, te, tr) = slots[i].step(cm, actions[i] as usize);
                rewards[i] = r;
                terms[i] = te;
                truncs[i] = tr;
                pending[i] = te || tr;
            }
            true
        });
        if !ok {
            return Err(crate::no_start_found(py, &self.cm));
        }
        Ok((
            self.observations(py)?,
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, terms),
            PyArray1::from_vec(py, truncs),
        ))
    }

    /// Uniformly random actions, one per environment, each drawn from that
    /// environment's own generator (as `Stepper::sample_action`).
    fn sample_actions<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        if !self.seeded {
            return Err(PyRuntimeError::new_err(
                "the environments have not been reset: call reset() first",
            ));
        }
        let cm = &*self.cm;
        let out: Vec<i64> = self
            .slots
            .iter_mut()
            .map(|s| {
                RandomController
                    .act(cm, s.walk.state, &mut s.rng)
                    .map_or(0, |a| a as i64)
            })
            .collect();
        Ok(PyArray1::from_vec(py, out))
    }

    /// The current state indices.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_vec(py, self.slots.iter().map(|s| s.walk.state).collect())
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// The step at which an episode is truncated (`None`: never).
    #[getter]
    fn max_episode_steps(&self) -> Option<u64> {
        (self.cap != u64::MAX).then_some(self.cap)
    }
}
