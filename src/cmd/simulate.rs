//! `porl simulate`: random-policy runs with the seeded sampler.

use std::time::Instant;

use miette::Result;
use rand::Rng;

use crate::args::SimulateArgs;

pub fn run(a: SimulateArgs) -> Result<()> {
    let cm = super::load_domain(&a.domain)?;
    let mut rng = porl::model::rng(a.seed);
    let start = || {
        cm.sample_start(&mut porl::model::rng(0))
            .ok_or_else(|| no_start_found(&cm))
    };
    start()?;
    let actions = cm.num_actions();
    let mut state = cm
        .sample_start(&mut rng)
        .ok_or_else(|| no_start_found(&cm))?;
    let (mut ret, mut len) = (0.0f64, 0u64);
    let (mut episodes, mut truncated) = (0u64, 0u64);
    let (mut sum_ret, mut sum_len) = (0.0f64, 0u64);
    let t0 = Instant::now();
    for _ in 0..a.steps {
        let act = rng.gen_range(0..actions);
        let t = cm.step(state, act, &mut rng);
        ret += t.reward;
        len += 1;
        let cut = a.episode_cap.is_some_and(|c| len >= c);
        match (t.terminal, t.next) {
            (false, Some(n)) if !cut => state = n,
            (ended, _) => {
                if ended {
                    episodes += 1;
                    sum_ret += ret;
                    sum_len += len;
                } else {
                    truncated += 1;
                }
                ret = 0.0;
                len = 0;
                state = cm
                    .sample_start(&mut rng)
                    .ok_or_else(|| no_start_found(&cm))?;
            }
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    println!("domain              {}", cm.model.name);
    println!("steps               {}", a.steps);
    println!("seed                {}", a.seed);
    println!("steps per second    {:.0}", a.steps as f64 / secs.max(1e-9));
    println!("episodes completed  {episodes}");
    if a.episode_cap.is_some() {
        println!("episodes truncated  {truncated}");
    }
    if episodes > 0 {
        println!("mean return         {:.3}", sum_ret / episodes as f64);
        println!(
            "mean length         {:.3}",
            sum_len as f64 / episodes as f64
        );
    } else {
        println!("mean return         n/a (no episode completed)");
        println!("mean length         n/a (no episode completed; {len} steps in the open one)");
    }
    Ok(())
}

/// Drawing a start state failed: say how hard it tried, over how many states.
pub fn no_start_found(cm: &porl::model::Compiled) -> miette::Report {
    miette::Report::new(porl::diagnostics::Error::NoStartFound {
        draws: porl::check::group(u128::from(porl::model::START_DRAWS)),
        size: porl::check::group(cm.space.len()),
    })
}
