//! Discovery from the rules against the exact pass on breakfast, in one run:
//! `cargo bench --bench structure`. Four in-process figures on the same
//! compiled model: the evidence by `discover_exact` (every state-action
//! pair) and by `discover_structure` (the rules' decision diagrams), and the
//! §9 region models by `RegionModels::analyse` (every state) and by
//! `RegionModels::from_rules`. The ratios of the medians are the speed-ups;
//! `docs/benchmarks.md` quotes them.

mod common;

use common::breakfast;
use criterion::{criterion_group, criterion_main, Criterion};
use porl::decompose::{decompose, discover_exact, discover_structure, Choice};
use porl::subtasks::RegionModels;
use porl::Context;

fn bench(c: &mut Criterion) {
    let cm = breakfast();
    let h = decompose(&cm, Choice::Structure, &Context::default()).expect("decomposes");
    let mut group = c.benchmark_group("breakfast_discovery");
    group.sample_size(10);
    group.bench_function("evidence_exact", |b| {
        b.iter(|| discover_exact(&cm, &Context::default()).expect("fits"))
    });
    group.bench_function("evidence_structure", |b| {
        b.iter(|| discover_structure(&cm, &Context::default()).expect("from the rules"))
    });
    group.bench_function("region_models_analyse", |b| {
        b.iter(|| RegionModels::analyse(&cm, &h, &Context::default()).expect("fits"))
    });
    group.bench_function("region_models_from_rules", |b| {
        b.iter(|| RegionModels::from_rules(&cm, &h, &Context::default()).expect("from the rules"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
