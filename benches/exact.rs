//! The exact pass over breakfast against its floor, in one run, each on one
//! thread. `cargo bench --bench exact`.
//!
//! - `floor`: a tight, hand-written loop over breakfast's 1,010,000 states ×
//!   13 actions that does only what any exact pass must do to know each
//!   pair's outcomes: decode the state (division by constants), skip the
//!   terminal state, and for every action compute each merged outcome's
//!   probability, changed-variable bits, the new value of the changed
//!   variable and whether the next state is terminal. Nothing is allocated
//!   or stored; a checksum keeps the work from being optimised away.
//! - `for_each_delta`: the same pairs through the compiled dynamics
//!   (`Compiled::for_each_delta`, the one implementation every caller uses).
//! - `discover_exact`: the whole exact pass, which adds the per-variable
//!   projection (evidence) to each pair.

mod common;

use common::breakfast;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

const W: u64 = 10;
const CELLS: u64 = 100;
const STOMACH: u64 = 100;
const TABLE: u64 = 4 * W + 4;
const FRIDGE: u64 = 9 * W + 9;
const SINK: u64 = 9;
const STATES: u64 = CELLS * CELLS * 101;
/// Valid non-terminal states × actions: 1,009,999 × 13.
const PAIRS: u64 = 13_129_987;

/// North, east, south, west: `(dx, dy)`.
const DIRS: [(i64, i64); 4] = [(0, 1), (1, 0), (0, -1), (-1, 0)];
/// `up down left right` as indices into [`DIRS`].
const INTENDED: [usize; 4] = [0, 2, 3, 1];

fn terminal(v: [u64; 3]) -> bool {
    v[2] == STOMACH && v[1] == FRIDGE && v[0] == SINK
}

/// The floor: every pair's merged outcomes, `(pairs, checksum)`.
fn floor() -> (u64, f64) {
    // Each move's four directions with their probabilities (0.8, then the
    // other three at 0.2 / 3), as breakfast declares them.
    let mut choices = [[(0.0, 0usize); 4]; 4];
    for (k, &intended) in INTENDED.iter().enumerate() {
        choices[k][0] = (0.8, intended);
        for (j, d) in (1..).zip((0..4).filter(|&d| d != intended)) {
            choices[k][j] = (0.2 / 3.0, d);
        }
    }
    let mut pairs = 0u64;
    let mut sum = 0.0;
    let mut bits_sum = 0u64;
    for s in 0..STATES {
        let v = [s / (CELLS * 101), (s / 101) % CELLS, s % 101];
        if terminal(v) {
            continue;
        }
        for a in 0..13usize {
            pairs += 1;
            if a == 12 {
                let eats = v[0] == TABLE && v[1] == TABLE && v[2] == TABLE;
                let (bits, new) = if eats { (4u64, STOMACH) } else { (0, v[2]) };
                let next = [v[0], v[1], new];
                sum += new as f64 + terminal(next) as u64 as f64;
                bits_sum += bits;
                continue;
            }
            let obj = a / 4;
            if v[obj] >= CELLS {
                // The cereal in the stomach: every move stays.
                sum += v[obj] as f64;
                continue;
            }
            let (x, y) = ((v[obj] % W) as i64, (v[obj] / W) as i64);
            // Merge outcomes with the same destination (a blocked
            // direction stays put), at most four.
            let mut outs = [(0.0f64, 0u64); 4];
            let mut n = 0;
            for &(p, d) in &choices[a % 4] {
                let (nx, ny) = (x + DIRS[d].0, y + DIRS[d].1);
                let to = if (0..W as i64).contains(&nx) && (0..W as i64).contains(&ny) {
                    ny as u64 * W + nx as u64
                } else {
                    v[obj]
                };
                match outs[..n].iter_mut().find(|o| o.1 == to) {
                    Some(o) => o.0 += p,
                    None => {
                        outs[n] = (p, to);
                        n += 1;
                    }
                }
            }
            for &(p, to) in &outs[..n] {
                let mut next = v;
                next[obj] = to;
                let bits = u64::from(to != v[obj]) << obj;
                sum += p * to as f64 + terminal(next) as u64 as f64;
                bits_sum += bits;
            }
        }
    }
    (pairs, sum + bits_sum as f64)
}

/// The same pairs through `Compiled::for_each_delta`.
fn compiled(cm: &porl::model::Compiled) -> (u64, f64) {
    let mut values = vec![0; cm.num_vars()];
    let mut pairs = 0u64;
    let mut sum = 0.0;
    let mut bits_sum = 0u64;
    for s in 0..cm.space.len() as u64 {
        cm.space.decode(s, &mut values);
        if !cm.is_valid_values(values.as_slice()) || cm.is_terminal_values(s, &values) {
            continue;
        }
        for a in 0..cm.num_actions() {
            pairs += 1;
            cm.for_each_delta(s, &values, a, |d| {
                let bits = d.changes.iter().fold(0u64, |b, &(j, _)| b | 1 << j);
                let new = d.changes.first().map_or(0, |&(_, x)| x);
                sum += d.p * new as f64 + d.terminal as u64 as f64;
                bits_sum += bits;
            });
        }
    }
    (pairs, sum + bits_sum as f64)
}

fn bench(c: &mut Criterion) {
    let cm = breakfast();
    assert_eq!(cm.space.len(), STATES as u128);
    assert_eq!(floor().0, PAIRS);
    assert_eq!(compiled(&cm).0, PAIRS);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let mut group = c.benchmark_group("breakfast_exact");
    group.throughput(Throughput::Elements(PAIRS));
    group.sample_size(10);
    group.bench_function("floor", |b| b.iter(|| black_box(floor())));
    group.bench_function("for_each_delta", |b| {
        b.iter(|| black_box(compiled(black_box(&cm))))
    });
    group.bench_function("discover_exact", |b| {
        b.iter(|| {
            one.install(|| {
                let ev = porl::decompose::discover_exact(&cm, &porl::Context::unlimited())
                    .expect("breakfast is small enough");
                assert_eq!(
                    ev.how,
                    porl::decompose::Discovery::Exact { pairs: PAIRS },
                    "every pair read"
                );
                black_box(ev)
            })
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
