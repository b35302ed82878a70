//! Flat tabular Q-learning: one `f32` per (state, action) over the full
//! mixed-radix product, initialised to 0, undiscounted, ε-greedy with ties
//! broken uniformly at random.
//!
//! An episode starts from the domain's start distribution and ends when a
//! transition terminates (the target is then the reward alone) or after
//! [`LearnOptions::episode_cap`] steps (a cut, not a terminal transition:
//! its target still bootstraps from the next state).

use rand::Rng;

use super::{LearnError, LearnOptions, Recorder, RunResult};
use crate::model::{rng, Compiled, State};

/// The index of a greedy action of `row`, ties broken at random.
#[inline]
pub fn greedy<R: Rng + ?Sized>(row: &[f32], rng: &mut R) -> usize {
    let mut best = f32::NEG_INFINITY;
    let mut ties = 0u32;
    let mut pick = 0;
    for (a, &q) in row.iter().enumerate() {
        if q > best {
            best = q;
            ties = 1;
            pick = a;
        } else if q == best {
            ties += 1;
        }
    }
    if ties > 1 {
        let mut k = rng.gen_range(0..ties);
        for (a, &q) in row.iter().enumerate() {
            if q == best {
                if k == 0 {
                    return a;
                }
                k -= 1;
            }
        }
    }
    pick
}

#[inline]
fn max_of(row: &[f32]) -> f32 {
    row.iter().copied().fold(f32::NEG_INFINITY, f32::max)
}

/// The flat Q table of `cm`, all zero, or why it cannot be built.
pub fn table(cm: &Compiled, max_states: u64) -> Result<Vec<f32>, LearnError> {
    let size = cm.space.len();
    if size > max_states as u128 {
        return Err(LearnError::TooLarge {
            size,
            limit: max_states,
        });
    }
    Ok(vec![0.0; size as usize * cm.num_actions()])
}

/// One run of Q-learning with learning rate `alpha`.
pub fn run(
    cm: &Compiled,
    alpha: f64,
    run: u32,
    seed: u64,
    opts: &LearnOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RunResult, LearnError> {
    let mut q = table(cm, opts.max_states)?;
    let mut g = rng(seed);
    let na = cm.num_actions();
    let alpha = alpha as f32;
    let eps = opts.epsilon;
    let mut rec = Recorder::new(run);
    let start = |g: &mut crate::model::Rng| cm.sample_start(g).ok_or(LearnError::NoStart);
    let mut s: State = start(&mut g)?;
    while rec.steps < opts.steps {
        let row = s as usize * na;
        let a = if g.gen::<f64>() < eps {
            g.gen_range(0..na)
        } else {
            greedy(&q[row..row + na], &mut g)
        };
        let t = cm.step(s, a, &mut g);
        let r = t.reward as f32;
        let target = match (t.terminal, t.next) {
            (false, Some(n)) => r + max_of(&q[n as usize * na..n as usize * na + na]),
            _ => r,
        };
        let e = &mut q[row + a];
        *e += alpha * (target - *e);
        rec.step(t.reward, progress);
        match (t.terminal, t.next) {
            (false, Some(n)) if rec.length() < opts.episode_cap => s = n,
            _ => {
                rec.end_episode();
                s = start(&mut g)?;
            }
        }
    }
    Ok(RunResult {
        episodes: rec.finish(progress),
        notes: vec![format!(
            "flat Q table: {} entries ({} MiB as f32)",
            q.len(),
            q.len() * 4 / (1 << 20)
        )],
    })
}
