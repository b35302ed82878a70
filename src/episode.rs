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

use crate::context::Context;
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

/// The returns of many episodes, kept as running moments (Welford's
/// update), so that their memory does not grow with the episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Returns {
    /// Episodes seen.
    pub episodes: u64,
    /// Episodes that did not end by a terminal transition (cut or stuck).
    pub unfinished: u64,
    /// Mean return.
    pub mean: f64,
    /// Sum of squared deviations from the mean.
    m2: f64,
}

impl Returns {
    /// Count one more episode.
    pub fn add(&mut self, e: &EpisodeEnd) {
        self.episodes += 1;
        if e.end != End::Terminal {
            self.unfinished += 1;
        }
        let d = e.ret - self.mean;
        self.mean += d / self.episodes as f64;
        self.m2 += d * (e.ret - self.mean);
    }

    /// The sample variance of the returns (0 below two episodes).
    pub fn variance(&self) -> f64 {
        if self.episodes < 2 {
            0.0
        } else {
            self.m2 / (self.episodes - 1) as f64
        }
    }

    /// Half the width of the normal 95% confidence interval of the mean.
    pub fn half_width_95(&self) -> f64 {
        1.96 * (self.variance() / self.episodes.max(1) as f64).sqrt()
    }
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
/// are reached, telling `on_end` of every finished episode and the context's
/// progress of primitive steps in batches of [`PROGRESS_EVERY`].
pub fn run<C: Controller + ?Sized>(
    cm: &Compiled,
    ctl: &mut C,
    rng: &mut Rng,
    limits: Limits,
    on_end: impl FnMut(EpisodeEnd),
    ctx: &Context,
) -> Result<Summary, Error> {
    run_from(
        cm,
        ctl,
        rng,
        limits,
        |cm, g| cm.sample_start(g),
        on_end,
        ctx,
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
    ctx: &Context,
) -> Result<Summary, Error> {
    let progress = ctx.progress();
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
                    progress.advance(sum.steps - reported);
                    reported = sum.steps;
                }
                let end = ending(&t, length, limits.episode_cap);
                if let (None, Some(n)) = (end, t.next) {
                    s = n;
                }
                end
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
    progress.advance(sum.steps - reported);
    Ok(sum)
}

/// How a step of an episode's `length`-th primitive step ends it, under a
/// cap of `cap` steps: the one rule of the loop and of [`Stepper`]. A
/// terminal transition, or one that leaves the state space through a
/// door, ends it ([`End::Terminal`]); reaching the cap cuts it.
fn ending(t: &Transition, length: u64, cap: u64) -> Option<End> {
    match (t.terminal, t.next) {
        (false, Some(_)) if length < cap => None,
        (false, Some(_)) => Some(End::Cut),
        _ => Some(End::Terminal),
    }
}

/// One episode stepped from outside (a Gymnasium environment), under the
/// episode loop's rules: a start from [`Compiled::sample_start`], steps by
/// [`Compiled::step`], the end by the same rule as [`run`], and a state that
/// stays where it is after the episode ended (through a door the object
/// leaves, and the state is the last one inside).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stepper {
    /// The current state.
    pub state: State,
    /// Primitive steps of this episode.
    pub steps: u64,
    /// The last step ended the episode: the state is absorbing until a
    /// reset.
    pub terminated: bool,
    /// Steps after which an episode is cut (truncated, not terminated).
    pub cap: u64,
}

/// What one step of a [`Stepper`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    pub reward: f64,
    /// The episode ended by a terminal transition or a door.
    pub terminated: bool,
    /// The episode reached its cap.
    pub truncated: bool,
}

impl Stepper {
    /// A stepper whose episodes are cut after `max_steps` steps, or after
    /// the domain's `limit N steps`, or never.
    pub fn new(cm: &Compiled, max_steps: Option<u64>) -> Stepper {
        Stepper {
            state: 0,
            steps: 0,
            terminated: false,
            cap: max_steps.or(cm.model.time_limit).unwrap_or(u64::MAX),
        }
    }

    /// A new episode from the start distribution.
    pub fn reset<R: rand::Rng + ?Sized>(
        &mut self,
        cm: &Compiled,
        rng: &mut R,
    ) -> Result<State, crate::diagnostics::Error> {
        let s = cm.sample_start(rng).ok_or_else(|| cm.no_start_found())?;
        *self = Stepper {
            state: s,
            steps: 0,
            terminated: false,
            cap: self.cap,
        };
        Ok(s)
    }

    /// Put the episode in valid state `state` (its steps go on).
    pub fn put(&mut self, cm: &Compiled, state: State) {
        self.state = state;
        self.terminated = cm.is_terminal(state);
    }

    /// One step of `action`. After the end, the state stays and the step
    /// pays nothing.
    pub fn step<R: rand::Rng + ?Sized>(
        &mut self,
        cm: &Compiled,
        action: usize,
        rng: &mut R,
    ) -> StepOutcome {
        if self.terminated {
            return StepOutcome {
                reward: 0.0,
                terminated: true,
                truncated: false,
            };
        }
        let t = cm.step(self.state, action, rng);
        self.steps += 1;
        if let Some(n) = t.next {
            self.state = n;
        }
        let end = ending(&t, self.steps, self.cap);
        self.terminated = end == Some(End::Terminal);
        StepOutcome {
            reward: t.reward,
            terminated: self.terminated,
            truncated: end == Some(End::Cut),
        }
    }
}

/// What `porl simulate` reports: random-policy episodes over a step budget.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SimulateReport {
    /// The step budget and the seed.
    pub steps: u64,
    pub seed: u64,
    /// The cap of an episode, if any.
    pub cap: Option<u64>,
    /// Episodes that ended by a terminal transition, and their returns and
    /// lengths summed.
    pub completed: u64,
    pub return_sum: f64,
    pub length_sum: u64,
    /// Episodes cut by the cap or stuck.
    pub truncated: u64,
    /// Steps of the episode still open when the budget ran out.
    pub open_steps: u64,
    /// Seconds of the run.
    pub secs: f64,
}

/// What `porl simulate` runs: random-policy episodes for `steps` primitive
/// steps, seeded with `seed`, each cut after `cap` steps (by default the
/// domain's `limit N steps`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimulateOptions {
    pub steps: u64,
    pub cap: Option<u64>,
    pub seed: u64,
}

/// Random-policy episodes of `cm` as `opts` says. Fails with
/// `porl::no_start_found` when no start can be drawn.
pub fn simulate(
    cm: &Compiled,
    opts: &SimulateOptions,
    ctx: &Context,
) -> Result<SimulateReport, crate::diagnostics::Error> {
    let SimulateOptions { steps, cap, seed } = *opts;
    // Say what the random start draws found before any episode runs.
    cm.sample_start(&mut crate::model::rng(0))
        .ok_or_else(|| cm.no_start_found())?;
    let cap = cap.or(cm.model.time_limit);
    let mut r = SimulateReport {
        steps,
        seed,
        cap,
        ..SimulateReport::default()
    };
    let mut ended_len = 0;
    let t0 = std::time::Instant::now();
    let limits = Limits::steps(steps, cap.unwrap_or(u64::MAX));
    let mut rng = crate::model::rng(seed);
    let on_end = |e: EpisodeEnd| {
        ended_len += e.length;
        match e.end {
            End::Terminal => {
                r.completed += 1;
                r.return_sum += e.ret;
                r.length_sum += e.length;
            }
            End::Cut | End::Stuck => r.truncated += 1,
        }
    };
    // The start was drawn above: the loop cannot fail to find one.
    let done = run(cm, &mut RandomController, &mut rng, limits, on_end, ctx)
        .map_err(|_| cm.no_start_found())?;
    r.open_steps = done.steps - ended_len;
    r.secs = t0.elapsed().as_secs_f64();
    Ok(r)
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
