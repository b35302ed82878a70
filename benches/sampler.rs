//! The compiled sampler against a hand-written step function for the same
//! breakfast dynamics, in one run. `cargo bench --bench sampler`.

mod common;

use common::breakfast;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::Rng;

#[path = "handwritten.rs"]
mod handwritten;

const STEPS: u64 = 100_000;

fn bench(c: &mut Criterion) {
    let cm = breakfast();
    let hand = handwritten::Breakfast::new(0.2);
    let start = cm.pinned_start().expect("fixed start");
    assert_eq!(start, handwritten::START);
    let mut group = c.benchmark_group("breakfast_step");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function(BenchmarkId::new("compiled", STEPS), |b| {
        b.iter(|| {
            let mut rng = porl::model::rng(7);
            let mut s = start;
            let mut total = 0.0;
            for _ in 0..STEPS {
                let a = rng.gen_range(0..13);
                let t = cm.step(s, a, &mut rng);
                total += t.reward;
                s = if t.terminal {
                    start
                } else {
                    t.next.unwrap_or(start)
                };
            }
            total
        })
    });
    group.bench_function(BenchmarkId::new("handwritten", STEPS), |b| {
        b.iter(|| {
            let mut rng = porl::model::rng(7);
            let mut s = start;
            let mut total = 0.0;
            for _ in 0..STEPS {
                let a = rng.gen_range(0..13);
                let (next, r, terminal) = hand.step(s, a, &mut rng);
                total += r;
                s = if terminal {
                    start
                } else {
                    next.unwrap_or(start)
                };
            }
            total
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
