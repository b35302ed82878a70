//! Sampled discovery against exact discovery on random small domains, at
//! the default exploration budget (spec §10, issue 12).
//!
//! The domains come from a seeded generator in this file. Each has two to
//! four range variables of one to four values and two to six actions, and
//! every action is one of the kinds below, so that the traps of spec §10
//! occur often:
//!
//! - deterministic changes, unconditional or guarded by the variable itself;
//! - stationary stochastic changes, some with a second variable changed or a
//!   termination as another outcome;
//! - a change whose distribution or target depends on one other variable;
//! - a change whose distribution depends on two other variables jointly,
//!   through `y = z` (stationary against each alone when they have the same
//!   number of values);
//! - a variable with a single value (about a fifth of the domains);
//! - a variable that one context value dominates: an action resets it to 0
//!   and only a rare outcome (probability 0.05) lifts it;
//! - a goal on two variables (about a third of the domains).
//!
//! Probabilities are 0.2, 0.5 or 0.8, and two contexts of one action always
//! differ, so every difference between contexts is at least 0.3.

mod common;

use porl::decompose::{
    decompose, default_explore_steps, discover_exact, discover_sampled, Choice, Hierarchy,
    SampleOptions,
};
use porl::model::Compiled;
use porl::render::render_text;
use porl::Context;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const P: [(&str, &str); 3] = [("0.2", "0.8"), ("0.5", "0.5"), ("0.8", "0.2")];

/// What the generator put in one domain.
#[derive(Default, Debug, Clone, Copy)]
struct Traps {
    single_valued: bool,
    one_context: bool,
    joint: bool,
    dominant: bool,
    terminate: bool,
    goal: bool,
}

/// Two distinct probability pairs.
fn two_probabilities(
    g: &mut ChaCha8Rng,
) -> ((&'static str, &'static str), (&'static str, &'static str)) {
    let mut p = P;
    p.shuffle(g);
    (p[0], p[1])
}

/// The text of random small domain `seed`, and the traps it holds.
fn random_small_domain(seed: u64) -> (String, Traps) {
    let mut g = ChaCha8Rng::seed_from_u64(seed);
    let mut traps = Traps::default();
    let n: usize = g.gen_range(2..=4);
    let mut radix: Vec<u32> = (0..n).map(|_| g.gen_range(2..=4)).collect();
    if n >= 3 && g.gen_bool(0.2) {
        radix[g.gen_range(0..n)] = 1;
        traps.single_valued = true;
    }
    let movable: Vec<usize> = (0..n).filter(|&i| radix[i] >= 2).collect();
    let mut out = format!("domain random_{seed}\n\n");
    for (i, &r) in radix.iter().enumerate() {
        out += &format!("var v{i} : 0..{}\n", r - 1);
    }
    out += "\n";
    let actions = g.gen_range(2..=5);
    for a in 0..actions {
        let x = *movable.choose(&mut g).expect("a variable with two values");
        let others: Vec<usize> = movable.iter().copied().filter(|&j| j != x).collect();
        let c = g.gen_range(0..radix[x]);
        let c2 = (c + g.gen_range(1..radix[x])) % radix[x];
        let kind = g.gen_range(0..7);
        let body = match kind {
            1 => format!("when v{x} = {c} -> v{x} := {c2}"),
            2 => {
                let (p, q) = P[g.gen_range(0..3)];
                format!("-> {p} : v{x} := {c} | {q} : stay")
            }
            3 if !others.is_empty() => {
                let y = *others.choose(&mut g).expect("nonempty");
                let w = g.gen_range(0..radix[y]);
                let ((p1, q1), (p2, q2)) = two_probabilities(&mut g);
                traps.one_context = true;
                format!(
                    "\n  when v{y} = {w} -> {p1} : v{x} := {c} | {q1} : stay\
                     \n  when v{y} != {w} -> {p2} : v{x} := {c} | {q2} : stay"
                )
            }
            4 if others.len() >= 2 => {
                let mut pair: Vec<usize> = others.clone();
                pair.shuffle(&mut g);
                // Prefer two variables of the same size: then each alone
                // carries no information about `y = z`.
                let y = pair[0];
                let z = pair[1..]
                    .iter()
                    .copied()
                    .find(|&z| radix[z] == radix[y])
                    .unwrap_or(pair[1]);
                let same: Vec<String> = (0..radix[y].min(radix[z]))
                    .map(|u| format!("v{y} = {u} & v{z} = {u}"))
                    .collect();
                let same = same.join(" | ");
                let ((p1, q1), (p2, q2)) = two_probabilities(&mut g);
                traps.joint = true;
                format!(
                    "\n  when {same} -> {p1} : v{x} := {c} | {q1} : stay\
                     \n  when !({same}) -> {p2} : v{x} := {c} | {q2} : stay"
                )
            }
            5 if !others.is_empty() => {
                let y = *others.choose(&mut g).expect("nonempty");
                let w = g.gen_range(0..radix[y]);
                traps.one_context = true;
                format!("\n  when v{y} = {w} -> v{x} := {c}\n  when v{y} != {w} -> v{x} := {c2}")
            }
            6 if !others.is_empty() => {
                let y = *others.choose(&mut g).expect("nonempty");
                let d = g.gen_range(0..radix[y]);
                let (p, q) = P[g.gen_range(0..3)];
                if g.gen_bool(0.5) {
                    traps.terminate = true;
                    format!("-> {p} : v{x} := {c} | {q} : terminate")
                } else {
                    format!("-> {p} : v{x} := {c}, v{y} := {d} | {q} : stay")
                }
            }
            _ => format!("-> v{x} := {c}"),
        };
        out += &format!("action a{a} {body}\n");
    }
    if g.gen_bool(0.4) {
        let d = *movable.choose(&mut g).expect("nonempty");
        traps.dominant = true;
        out += &format!("action reset -> v{d} := 0\n");
        out += &format!("action lift when v{d} = 0 -> 0.05 : v{d} := 1 | 0.95 : stay\n");
    }
    out += "\nreward -1 per step\n";
    if movable.len() >= 2 && g.gen_bool(0.33) {
        let (x, y) = (movable[0], movable[1]);
        let (u, w) = (g.gen_range(0..radix[x]), g.gen_range(0..radix[y]));
        traps.goal = true;
        out += &format!("goal when v{x} = {u} & v{y} = {w} reward 10\n");
    }
    (out, traps)
}

fn compile(seed: u64) -> (Compiled, Traps) {
    let (src, traps) = random_small_domain(seed);
    let cm = porl::compile(&format!("random_{seed}"), &src, &[])
        .unwrap_or_else(|e| panic!("random domain {seed} compiles: {e:?}\n{src}"));
    (cm, traps)
}

fn exact(cm: &Compiled) -> Hierarchy {
    decompose(cm, Choice::Exact, &Context::default()).expect("exact")
}

fn sampled(cm: &Compiled, seed: u64) -> Hierarchy {
    let opts = SampleOptions::new(default_explore_steps(cm), seed);
    decompose(cm, Choice::Sample(opts), &Context::default()).expect("sampled")
}

/// Whether two lists hold the same elements (each list has no repeats).
fn same_sets<T: PartialEq>(a: &[T], b: &[T]) -> bool {
    a.len() == b.len() && a.iter().all(|c| b.contains(c))
}

/// How the sampled evidence of a disagreeing domain differs from the exact
/// one, pair by pair.
fn kinds(cm: &Compiled, seed: u64) -> Vec<&'static str> {
    let e = discover_exact(cm, &Context::default()).expect("exact");
    let s = discover_sampled(
        cm,
        &SampleOptions::new(default_explore_steps(cm), seed),
        &Context::default(),
    )
    .expect("sampled")
    .0;
    let mut out = Vec::new();
    for (pe, ps) in e.pairs.iter().zip(&s.pairs) {
        for (x, y) in pe.iter().zip(ps) {
            if x.seen != y.seen {
                out.push("a pair seen by one path only");
            } else if !x.seen {
                continue;
            }
            if x.stationary && !y.stationary {
                out.push("a stationary pair called non-stationary");
            }
            if !x.stationary && y.stationary {
                out.push("a context dependence missed");
            }
            if !same_sets(&x.next, &y.next)
                || !same_sets(&x.exit_sets, &y.exit_sets)
                || !same_sets(&x.change_sets, &y.change_sets)
            {
                out.push("an outcome not seen");
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The seeds among `seeds` whose sampled hierarchy differs from the exact
/// one, with the kinds of difference.
fn disagreements(seeds: std::ops::Range<u64>) -> Vec<(u64, Vec<&'static str>)> {
    seeds
        .filter_map(|seed| {
            let (cm, _) = compile(seed);
            let (e, s) = (exact(&cm), sampled(&cm, seed));
            (!e.same_structure(&s)).then(|| (seed, kinds(&cm, seed)))
        })
        .collect()
}

fn assert_rate(seeds: std::ops::Range<u64>, goal: f64) {
    let n = seeds.end - seeds.start;
    let bad = disagreements(seeds.clone());
    let rate = 1.0 - bad.len() as f64 / n as f64;
    eprintln!(
        "seeds {seeds:?}: agreement {rate:.4} ({} of {n} differ): {bad:?}",
        bad.len()
    );
    if let Some((seed, _)) = bad.first() {
        let (cm, _) = compile(*seed);
        eprintln!(
            "first disagreement, seed {seed}:\n{}\n--- exact\n{}\n--- sampled\n{}",
            random_small_domain(*seed).0,
            render_text(&cm, &exact(&cm), None),
            render_text(&cm, &sampled(&cm, *seed), None)
        );
    }
    assert!(rate >= goal, "agreement {rate} below {goal}: {bad:?}");
}

/// The generator holds every trap of spec §10 over the seeds the tests use,
/// and its domains are not trivial: exact discovery finds non-stationary
/// pairs in many of them.
#[test]
fn the_generator_covers_the_traps() {
    let mut seen = Traps::default();
    let mut nonstationary = 0;
    for seed in 0..40 {
        let (cm, t) = compile(seed);
        seen.single_valued |= t.single_valued;
        seen.one_context |= t.one_context;
        seen.joint |= t.joint;
        seen.dominant |= t.dominant;
        seen.terminate |= t.terminate;
        seen.goal |= t.goal;
        let e = discover_exact(&cm, &Context::default()).expect("exact");
        if e.pairs.iter().flatten().any(|p| p.seen && !p.stationary) {
            nonstationary += 1;
        }
    }
    assert!(
        seen.single_valued
            && seen.one_context
            && seen.joint
            && seen.dominant
            && seen.terminate
            && seen.goal,
        "{seen:?}"
    );
    assert!(
        nonstationary >= 15,
        "{nonstationary} of 40 have a non-stationary pair"
    );
}

/// Agreement on at least 99% of random small domains at the default
/// budget: over these 40 seeds, every one.
#[test]
fn sampled_discovery_agrees_with_exact_on_random_small_domains() {
    assert_rate(0..40, 0.99);
}

/// The same over 500 seeds. Slow: `cargo test --test sampled_agreement --
/// --ignored many`.
#[test]
#[ignore]
fn sampled_discovery_agrees_with_exact_on_many_random_small_domains() {
    assert_rate(0..500, 0.99);
}

/// The joint trap by itself: `x` moves with probability 0.8 where `y = z`
/// and 0.2 elsewhere, so against `y` alone or `z` alone it looks
/// stationary. Both paths must call it non-stationary.
#[test]
fn a_joint_dependence_is_found() {
    let src = "domain joint\nvar x : 0..1\nvar y : 0..2\nvar z : 0..2\n\
               action go\n  when y = 0 & z = 0 | y = 1 & z = 1 | y = 2 & z = 2 -> 0.8 : x := 1 | 0.2 : stay\n\
               \x20 when !(y = 0 & z = 0 | y = 1 & z = 1 | y = 2 & z = 2) -> 0.2 : x := 1 | 0.8 : stay\n\
               action back -> x := 0\naction ny -> 0.5 : y := 0 | 0.5 : y := 2\naction nz -> z := 1\n";
    let cm = porl::compile("joint", src, &[]).expect("compiles");
    let s = discover_sampled(
        &cm,
        &SampleOptions::new(default_explore_steps(&cm), 3),
        &Context::default(),
    )
    .expect("sampled")
    .0;
    let e = discover_exact(&cm, &Context::default()).expect("exact");
    assert!(!e.pair(0, 0, 0).stationary);
    assert!(!s.pair(0, 0, 0).stationary);
    assert!(exact(&cm).same_structure(&sampled(&cm, 3)));
}

/// A single-valued context variable and a dominant context value leave a
/// stationary stochastic pair stationary.
#[test]
fn traps_of_the_old_test_stay_stationary() {
    let src = "domain traps\nvar x : 0..1\nvar one : 0..0\nvar d : 0..2\n\
               action flip -> 0.5 : x := 1 | 0.5 : x := 0\n\
               action reset -> d := 0\naction lift when d = 0 -> 0.05 : d := 1 | 0.95 : stay\n";
    let cm = porl::compile("traps", src, &[]).expect("compiles");
    for seed in 0..4 {
        let s = discover_sampled(
            &cm,
            &SampleOptions::new(default_explore_steps(&cm), seed),
            &Context::default(),
        )
        .expect("sampled")
        .0;
        assert!(
            s.pair(0, 0, 0).stationary && s.pair(0, 1, 0).stationary,
            "seed {seed}"
        );
        assert!(
            exact(&cm).same_structure(&sampled(&cm, seed)),
            "seed {seed}"
        );
    }
}

/// Sample efficiency (issue 12): breakfast's exact hierarchy from 2·10^7
/// exploration steps, revisits included, for at least 9 of 10 seeds. Slow:
/// `cargo test --test sampled_agreement -- --ignored breakfast`
/// (about 45 s of CPU per seed).
#[test]
#[ignore]
fn breakfast_is_recovered_in_twenty_million_steps() {
    let cm = common::load("breakfast");
    let e = exact(&cm);
    let mut good = Vec::new();
    // `BREAKFAST_SEEDS=a..b` runs part of the ten seeds (to split the run).
    let seeds = std::env::var("BREAKFAST_SEEDS").map_or(0..10, |v| {
        let (a, b) = v.split_once("..").expect("BREAKFAST_SEEDS=a..b");
        a.parse().expect("a number")..b.parse().expect("a number")
    });
    let n = seeds.end - seeds.start;
    for seed in seeds {
        let t0 = std::time::Instant::now();
        let opts = SampleOptions::new(20_000_000, seed);
        let s = decompose(&cm, Choice::Sample(opts), &Context::default()).expect("sampled");
        let same = e.same_structure(&s);
        eprintln!(
            "breakfast seed {seed}: same {same} in {:.1}s",
            t0.elapsed().as_secs_f64()
        );
        if same {
            good.push(seed);
        } else {
            eprintln!(
                "--- exact\n{}\n--- sampled\n{}",
                render_text(&cm, &e, None),
                render_text(&cm, &s, None)
            );
        }
    }
    assert!(
        good.len() as u64 * 10 >= n * 9,
        "recovered for seeds {good:?} only"
    );
}

/// The domains written after Gymnasium's grid worlds and MiniGrid's
/// DoorKey: sampled discovery at its default budget finds the hierarchy
/// exact discovery finds, for three seeds each.
#[test]
fn sampled_discovery_agrees_on_the_grid_world_domains() {
    for name in ["taxi", "frozenlake8x8", "cliffwalking", "doorkey"] {
        let cm = common::load(name);
        let e = exact(&cm);
        for seed in 0..3 {
            let s = sampled(&cm, seed);
            assert!(
                e.same_structure(&s),
                "{name}, seed {seed}: sampled differs from exact\nexact:\n{}\nsampled:\n{}",
                render_text(&cm, &e, None),
                render_text(&cm, &s, None)
            );
        }
    }
}
