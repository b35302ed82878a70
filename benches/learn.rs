//! Flat Q-learning throughput on breakfast against the raw sampler, in one
//! run: `cargo bench --bench learn`. Both take the same number of primitive
//! steps from the start state with uniformly random (sampler) or ε-greedy
//! (Q-learning, 13.13M-entry f32 table) actions; the ratio of the two medians
//! is the cost of learning per step.

mod common;

use common::breakfast;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use porl::learn::LearnOptions;
use porl::Context;
use rand::Rng;

const STEPS: u64 = 2_000_000;

fn bench(c: &mut Criterion) {
    let cm = breakfast();
    let start = cm.pinned_start().expect("fixed start");
    let mut group = c.benchmark_group("breakfast_learn");
    group.sample_size(10);
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function(BenchmarkId::new("sampler", STEPS), |b| {
        b.iter(|| {
            let mut rng = porl::model::rng(7);
            let (mut s, mut total, mut len) = (start, 0.0, 0u64);
            for _ in 0..STEPS {
                let a = rng.gen_range(0..cm.num_actions());
                let t = cm.step(s, a, &mut rng);
                total += t.reward;
                len += 1;
                s = match t.next {
                    Some(n) if !t.terminal && len < 1000 => n,
                    _ => {
                        len = 0;
                        start
                    }
                };
            }
            total
        })
    });
    let opts = LearnOptions {
        steps: STEPS,
        epsilon: 0.1,
        episode_cap: 1000,
        explore_steps: 0,
        root_alpha: 0.1,
        strict_subtasks: false,
        max_records: u64::MAX,
    };
    group.bench_function(BenchmarkId::new("flat_q_learning", STEPS), |b| {
        b.iter(|| {
            porl::learn::flat::run(
                &cm,
                (0.1, porl::learn::Init::Zero),
                0,
                7,
                &opts,
                &Context::default(),
            )
            .expect("fits")
            .episodes
            .len()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
