//! Learning from experience: flat tabular Q-learning, and po-hrl, the
//! paper's online path (explore, discover, build subtask policies from the
//! estimated per-variable models, learn the root by SMDP Q-learning).
//!
//! Every method reports the same thing: one [`Episode`] per finished (or
//! capped) episode, with the primitive steps the run had taken when it
//! ended. Every primitive step counts, po-hrl's exploration included, so
//! the curves of [`curve`] compare methods on the experience they used.

pub mod curve;
pub mod flat;
pub mod pohrl;
pub mod session;
pub mod sweep;

use std::fmt;
use std::str::FromStr;

use crate::context::Context;
use crate::episode::EpisodeEnd;
use crate::error::Error;
use crate::model::Compiled;
use crate::numeric::{derive_seed, SeedUse};

/// The initial values of a flat Q table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Init {
    /// Every entry 0 (`flat:ALPHA`).
    Zero,
    /// Every entry at the domain's [`crate::model::Model::return_bound`]
    /// (`optimistic:ALPHA`): no action looks worse than it can be, so the
    /// greedy choice tries what it has not tried.
    Bound,
    /// Every entry at this value (`optimistic:ALPHA:Q0`).
    Value(f64),
}

/// A learning method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Tabular ε-greedy Q-learning with this learning rate and these
    /// initial values.
    Flat { alpha: f64, init: Init },
    /// Prioritized sweeping with this many queued backups per step.
    Sweep { backups: u32 },
    /// Partial-order hierarchical RL, from nothing.
    PoHrl,
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Method::Flat {
                alpha,
                init: Init::Zero,
            } => write!(f, "flat:{alpha}"),
            Method::Flat {
                alpha,
                init: Init::Bound,
            } => write!(f, "optimistic:{alpha}"),
            Method::Flat {
                alpha,
                init: Init::Value(q0),
            } => write!(f, "optimistic:{alpha}:{q0}"),
            Method::Sweep { backups } => write!(f, "sweep:{backups}"),
            Method::PoHrl => write!(f, "po-hrl"),
        }
    }
}

impl FromStr for Method {
    type Err = String;

    fn from_str(s: &str) -> Result<Method, String> {
        let s = s.trim();
        if s == "po-hrl" {
            return Ok(Method::PoHrl);
        }
        if let Some(n) = s.strip_prefix("sweep:") {
            return match n.trim().parse::<u32>() {
                Ok(backups) if backups <= 10_000 => Ok(Method::Sweep { backups }),
                _ => Err(format!(
                    "the backups per step of `{s}` must be an integer from 0 to 10000"
                )),
            };
        }
        let (alpha, init) = if let Some(rest) = s.strip_prefix("flat:") {
            (rest, Init::Zero)
        } else if let Some(rest) = s.strip_prefix("optimistic:") {
            match rest.split_once(':') {
                None => (rest, Init::Bound),
                Some((alpha, q0)) => {
                    let q0: f64 = q0
                        .trim()
                        .parse()
                        .ok()
                        .filter(|v: &f64| v.is_finite())
                        .ok_or_else(|| format!("`{q0}` is not a finite initial value"))?;
                    (alpha, Init::Value(q0))
                }
            }
        } else {
            return Err(format!(
                "unknown method `{s}`: expected `flat:ALPHA` (e.g. flat:0.1), `optimistic:ALPHA[:Q0]`, `sweep:N` or `po-hrl`"
            ));
        };
        let alpha: f64 = alpha
            .trim()
            .parse()
            .map_err(|_| format!("`{alpha}` is not a learning rate"))?;
        if !(alpha > 0.0 && alpha <= 1.0) {
            return Err(format!(
                "the learning rate of `{s}` must be in (0, 1], found {alpha}"
            ));
        }
        Ok(Method::Flat { alpha, init })
    }
}

/// Settings shared by every method.
#[derive(Clone, Copy, Debug)]
pub struct LearnOptions {
    /// Primitive steps per run, exploration included.
    pub steps: u64,
    /// ε of every ε-greedy choice (flat actions, po-hrl root choices).
    pub epsilon: f64,
    /// An episode is cut after this many primitive steps (it is reported
    /// with the return it had; it is not a terminal transition).
    pub episode_cap: u64,
    /// po-hrl: primitive steps of random exploration before discovery.
    pub explore_steps: u64,
    /// po-hrl: learning rate of the root SMDP Q-learning.
    pub root_alpha: f64,
    /// po-hrl: forbid subtask actions whose samples ever terminated (the
    /// spec's strict rule, see [`pohrl`]).
    pub strict_subtasks: bool,
    /// The most episodes one run may record: its share of the memory
    /// budget ([`session`](self::session) sets it; `u64::MAX` for none). A
    /// run that ends more is refused with `porl::memory_budget`.
    pub max_records: u64,
}

/// One finished (or capped) episode of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode {
    pub run: u32,
    /// Index of the episode within its run, from 0.
    pub episode: u64,
    /// Primitive steps of the run when the episode ended.
    pub steps: u64,
    pub ret: f64,
    pub length: u64,
}

/// What one run of one method produced.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub episodes: Vec<Episode>,
    /// Free-form facts about the run (po-hrl: what discovery found).
    pub notes: Vec<String>,
}

/// Seed of run `run` of a learning session seeded with `seed`.
pub fn run_seed(seed: u64, run: u32) -> u64 {
    derive_seed(seed, SeedUse::Run, u64::from(run))
}

/// Run `method` once. The context's progress is told of primitive steps
/// as they are taken (in batches).
pub fn run(
    cm: &Compiled,
    method: Method,
    run: u32,
    seed: u64,
    opts: &LearnOptions,
    ctx: &Context,
) -> Result<RunResult, Error> {
    let seed = run_seed(seed, run);
    match method {
        Method::Flat { alpha, init } => flat::run(cm, (alpha, init), run, seed, opts, ctx),
        Method::Sweep { backups } => sweep::run(cm, backups, run, seed, opts, ctx),
        Method::PoHrl => pohrl::run(cm, run, seed, opts, ctx),
    }
}

impl Method {
    /// The bytes one run allocates up front, where that grows with the
    /// state space (the flat methods' tables), else `None`.
    pub fn memory(&self, cm: &Compiled) -> Option<u128> {
        match self {
            Method::Flat { .. } => Some(flat::memory(cm)),
            Method::Sweep { .. } => Some(sweep::memory(cm)),
            Method::PoHrl => None,
        }
    }
}

/// Every episode of run `run` of a flat learner: `controller` through the
/// one episode loop, seeded with `seed`, for the steps and cap of `opts`.
pub(crate) fn flat_episodes(
    cm: &Compiled,
    controller: &mut impl crate::episode::Controller,
    (run, seed): (u32, u64),
    opts: &LearnOptions,
    ctx: &Context,
) -> Result<Vec<Episode>, Error> {
    let mut g = crate::model::rng(seed);
    let mut records = Records::new(run, opts.max_records);
    crate::episode::run(
        cm,
        controller,
        &mut g,
        crate::episode::Limits::steps(opts.steps, opts.episode_cap),
        |e| records.push(e),
        ctx,
    )?;
    records.finish()
}

/// The episodes of one run, at most its share of the memory budget: past
/// it they are counted, not kept, and the run is refused at its end.
pub(crate) struct Records {
    run: u32,
    cap: u64,
    episodes: Vec<Episode>,
    ended: u64,
}

impl Records {
    pub(crate) fn new(run: u32, cap: u64) -> Records {
        Records {
            run,
            cap,
            episodes: Vec::new(),
            ended: 0,
        }
    }

    /// One more finished episode.
    pub(crate) fn push(&mut self, e: EpisodeEnd) {
        self.ended += 1;
        if self.ended <= self.cap {
            self.episodes.push(record(self.run, e));
        }
    }

    /// The episodes, or the budget they would have needed.
    pub(crate) fn finish(self) -> Result<Vec<Episode>, Error> {
        if self.ended > self.cap {
            let size = std::mem::size_of::<Episode>() as u128;
            return Err(Error::MemoryBudget {
                what: format!(
                    "the {} episode records of run {} (its share of the memory budget)",
                    self.ended, self.run
                ),
                needed: u128::from(self.ended) * size,
                budget: self.cap.saturating_mul(size as u64),
            });
        }
        Ok(self.episodes)
    }
}

/// The episode of run `run` that the episode loop reported.
pub(crate) fn record(run: u32, e: EpisodeEnd) -> Episode {
    Episode {
        run,
        episode: e.index,
        steps: e.steps,
        ret: e.ret,
        length: e.length,
    }
}

/// The CSV of a session: `run,method,episode,steps,return,length`.
pub fn write_csv(
    w: &mut dyn std::io::Write,
    results: &[(Method, Vec<Episode>)],
) -> std::io::Result<()> {
    writeln!(w, "run,method,episode,steps,return,length")?;
    for (m, eps) in results {
        for e in eps {
            writeln!(
                w,
                "{},{},{},{},{},{}",
                e.run, m, e.episode, e.steps, e.ret, e.length
            )?;
        }
    }
    Ok(())
}
