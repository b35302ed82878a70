//! The one episode loop: `porl simulate`, the evaluation of a solved
//! hierarchy, flat Q-learning and po-hrl all run their episodes here.
//!
//! An episode starts from a state drawn from the domain's start
//! distribution. At every step the [`Controller`] names a primitive action,
//! the sampler takes it, and the controller observes the transition. The
//! episode ends when a transition terminates ([`End::Terminal`]), after
//! `episode_cap` primitive steps ([`End::Cut`], which is not a terminal
//! transition), or when the controller has no action ([`End::Stuck`]). The
//! run ends when its step budget or its episode count is spent; an episode
//! still open then is not reported.

use crate::error::Error;
use crate::model::{Compiled, Rng, State, Transition};

/// Steps between two progress reports.
pub const PROGRESS_EVERY: u64 = 1 << 16;

/// A run stops after this many episodes in a row that took no step.
pub const MAX_IDLE: u64 = 10_000;

/// Chooses primitive actions and learns from what they did.
pub trait Controller {
    /// The action to take at `state`, or `None` when there is none (the
    /// episode then ends, [`End::Stuck`]).
    fn act(&mut self, cm: &Compiled, state: State, rng: &mut Rng) -> Option<usize>;

    /// What action `action` at `state` did.
    fn observe(&mut self, _cm: &Compiled, _state: State, _action: usize, _t: &Transition) {}

    /// A new episode begins.
    fn reset(&mut self) {}
}

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// A transition terminated.
    Terminal,
    /// The episode reached its step cap.
    Cut,
    /// The controller had no action.
    Stuck,
}

/// One finished episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeEnd {
    /// Index of the episode within its run, from 0.
    pub index: u64,
    /// Primitive steps of the run when the episode ended (the run's
    /// `offset` included).
    pub steps: u64,
    /// Total reward.
    pub ret: f64,
    /// Primitive steps of the episode.
    pub length: u64,
    pub end: End,
}

/// When a run stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Primitive steps of the run.
    pub steps: u64,
    /// Episodes of the run.
    pub episodes: u64,
    /// Primitive steps of one episode.
    pub episode_cap: u64,
    /// Steps taken before the run (po-hrl's exploration), counted in
    /// [`EpisodeEnd::steps`].
    pub offset: u64,
}

impl Limits {
    /// A budget of `steps` primitive steps, any number of episodes.
    pub fn steps(steps: u64, episode_cap: u64) -> Limits {
        Limits {
            steps,
            episodes: u64::MAX,
            episode_cap,
            offset: 0,
        }
    }

    /// `episodes` episodes, any number of steps.
    pub fn episodes(episodes: u64, episode_cap: u64) -> Limits {
        Limits {
            steps: u64::MAX,
            episodes,
            episode_cap,
            offset: 0,
        }
    }
}

/// What a run did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    /// Primitive steps taken (without the offset).
    pub steps: u64,
    /// Episodes reported.
    pub episodes: u64,
}

/// Run episodes of `ctl` on `cm` from the start distribution until `limits`
/// are reached, telling `on_end` of every finished episode and `progress` of
/// primitive steps in batches of [`PROGRESS_EVERY`].
pub fn run<C: Controller + ?Sized>(
    cm: &Compiled,
    ctl: &mut C,
    rng: &mut Rng,
    limits: Limits,
    on_end: impl FnMut(EpisodeEnd),
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Summary, Error> {
    run_from(
        cm,
        ctl,
        rng,
        limits,
        |cm, g| cm.sample_start(g),
        on_end,
        progress,
    )
}

/// [`run`], with every episode starting where `start` says.
pub fn run_from<C: Controller + ?Sized>(
    cm: &Compiled,
    ctl: &mut C,
    rng: &mut Rng,
    limits: Limits,
    mut start: impl FnMut(&Compiled, &mut Rng) -> Option<State>,
    mut on_end: impl FnMut(EpisodeEnd),
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Summary, Error> {
    let mut sum = Summary::default();
    let mut reported = 0u64;
    if limits.steps == 0 || limits.episodes == 0 {
        return Ok(sum);
    }
    let mut s = start(cm, rng).ok_or(Error::NoStartState)?;
    ctl.reset();
    let (mut ret, mut length) = (0.0f64, 0u64);
    // Episodes in a row that ended before their first step: a controller
    // stuck at every start would otherwise spin forever on a step budget.
    let mut idle = 0u64;
    loop {
        let end = match ctl.act(cm, s, rng) {
            None => Some(End::Stuck),
            Some(a) => {
                let t = cm.step(s, a, rng);
                ctl.observe(cm, s, a, &t);
                sum.steps += 1;
                ret += t.reward;
                length += 1;
                if sum.steps - reported >= PROGRESS_EVERY {
                    progress(sum.steps - reported);
                    reported = sum.steps;
                }
                match (t.terminal, t.next) {
                    (false, Some(n)) if length < limits.episode_cap => {
                        s = n;
                        None
                    }
                    (false, Some(_)) => Some(End::Cut),
                    _ => Some(End::Terminal),
                }
            }
        };
        if let Some(end) = end {
            on_end(EpisodeEnd {
                index: sum.episodes,
                steps: limits.offset + sum.steps,
                ret,
                length,
                end,
            });
            sum.episodes += 1;
            idle = if length == 0 { idle + 1 } else { 0 };
            (ret, length) = (0.0, 0);
            if sum.episodes >= limits.episodes || sum.steps >= limits.steps || idle >= MAX_IDLE {
                break;
            }
            s = start(cm, rng).ok_or(Error::NoStartState)?;
            ctl.reset();
        } else if sum.steps >= limits.steps {
            break;
        }
    }
    progress(sum.steps - reported);
    Ok(sum)
}

/// Uniformly random actions: the policy of `porl simulate`.
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomController;

impl Controller for RandomController {
    fn act(&mut self, cm: &Compiled, _state: State, rng: &mut Rng) -> Option<usize> {
        use rand::Rng as _;
        (cm.num_actions() > 0).then(|| rng.gen_range(0..cm.num_actions()))
    }
}
