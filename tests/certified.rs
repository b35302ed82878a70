//! Certified values (issue 23): every solve's bounds enclose the value, the
//! printed digits are the certified ones, and the values equal exact
//! rationals where they are known.

use porl::model::Compiled;
use porl::solve::{solve_flat, solve_hierarchical, SolveOptions};
use porl::Context;
use std::process::Command;

mod common;

fn compile(path: &str) -> Compiled {
    let src = std::fs::read_to_string(path).expect("domain reads");
    porl::compile(path, &src, &[]).unwrap_or_else(|e| panic!("{path} compiles: {e:?}"))
}

/// The uncertified value iteration of old, to a residual of 1e-13.
fn tight() -> SolveOptions {
    SolveOptions {
        tolerance: 1e-13,
        precision: None,
        ..SolveOptions::default()
    }
}

/// FrozenLake 4x4 (slippery) from its start is worth 14/17 exactly; the
/// flat bounds enclose it within the default precision.
#[test]
fn frozenlake_4x4_is_14_17() {
    let cm = compile("tests/fixtures/gym/frozenlake4x4_slippery.dom");
    let start = cm.start_states(&Context::default()).expect("start");
    let fs = solve_flat(&cm, &SolveOptions::default(), &Context::default()).expect("solves");
    assert!(fs.certified);
    let (lo, hi) = fs.mean_bounds(&cm, &start);
    let exact = 14.0 / 17.0;
    assert!(lo <= exact && exact <= hi, "[{lo}, {hi}]");
    assert!(hi - lo <= 2e-9, "[{lo}, {hi}]");
    // The uncertified value of old is off in the 8th decimal.
    let old = SolveOptions {
        precision: None,
        ..SolveOptions::default()
    };
    let v = solve_flat(&cm, &old, &Context::default()).expect("solves");
    assert!((v.mean_value(&cm, &start) - exact).abs() > 1e-8);
}

/// The bundled grid worlds' optima are rationals with small denominators
/// (a step costs 1, a slip is 1/4 or 1/8): the flat and hierarchical
/// bounds enclose them.
#[test]
fn grid_worlds_equal_their_rationals() {
    for (path, exact) in [
        ("domains/one_room.dom", -43.0 / 4.0),
        ("domains/maze_a.dom", -53.0 / 4.0),
        ("domains/maze_c.dom", -467.0 / 8.0),
        ("domains/rooms_2.dom", -75.0 / 8.0),
        ("domains/cliffwalking.dom", -13.0),
    ] {
        let cm = compile(path);
        let ctx = Context::default();
        let start = cm.start_states(&ctx).expect("start");
        let fs = solve_flat(&cm, &SolveOptions::default(), &ctx).expect("solves");
        let (lo, hi) = fs.mean_bounds(&cm, &start);
        assert!(fs.certified, "{path}");
        assert!(
            lo <= exact && exact <= hi,
            "{path}: [{lo}, {hi}] against {exact}"
        );
        assert!(hi - lo <= 2e-9 * exact.abs(), "{path}: [{lo}, {hi}]");
        let h = porl::decompose(&cm, porl::decompose::Choice::Auto, &ctx).expect("decomposes");
        let hs = solve_hierarchical(&cm, &h, &SolveOptions::default(), &ctx).expect("solves");
        let (lo, hi) = hs.mean_bounds(&cm, &h, &start).expect("bounds");
        assert!(
            lo <= exact && exact <= hi,
            "{path} (hierarchy): [{lo}, {hi}] against {exact}"
        );
    }
}

/// `porl solve` prints the flat optimum with its half-width and only the
/// digits it guarantees: each one right for 14/17.
#[test]
fn every_printed_digit_is_right() {
    let out = Command::new(env!("CARGO_BIN_EXE_porl"))
        .args(["solve", "tests/fixtures/gym/frozenlake4x4_slippery.dom"])
        .output()
        .expect("porl runs");
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("flat optimum"))
        .expect("a flat optimum line");
    let shown = line["flat optimum".len()..].trim();
    assert_eq!(shown, "0.823529412 ± 2e-10", "{text}");
    let (digits, hw) = shown.split_once(" ± ").expect("value ± half-width");
    let decimals = digits.split_once('.').map_or(0, |d| d.1.len());
    let printed: f64 = digits.parse().expect("a number");
    let hw: f64 = hw.parse().expect("a half-width");
    let err = (printed - 14.0 / 17.0).abs();
    assert!(err <= hw + 0.5 * 10f64.powi(-(decimals as i32)), "{shown}");
    // The expert option says what it gives up.
    let out = Command::new(env!("CARGO_BIN_EXE_porl"))
        .args([
            "solve",
            "tests/fixtures/gym/frozenlake4x4_slippery.dom",
            "--tolerance",
            "1e-9",
        ])
        .output()
        .expect("porl runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("flat optimum          0.823529394 (uncertified)"),
        "{text}"
    );
}

/// On 300 random domains (`porl_testkit::random_domain`), every state's
/// flat bounds and the hierarchical value's bounds hold the value that
/// value iteration to a residual of 1e-13 finds. Where a policy can stay
/// forever at no reward, value iteration from 0 finds the value of never
/// ending, not the optimum over the policies that reach the goal that the
/// bounds certify, so those domains are skipped, and counted.
#[test]
fn the_bounds_hold_on_300_random_domains() {
    let ctx = Context::default();
    let (mut checked, mut cycles) = (0, 0);
    for seed in 0..300u64 {
        let src = porl_testkit::random_domain(seed);
        let cm = porl::compile(&format!("random_{seed}.dom"), &src, &[])
            .unwrap_or_else(|e| panic!("seed {seed} compiles: {e:?}"));
        let (Ok(fs), Ok(reference)) = (
            solve_flat(&cm, &SolveOptions::default(), &ctx),
            solve_flat(&cm, &tight(), &ctx),
        ) else {
            continue;
        };
        if porl::solve::solver::zero_reward_cycles(&fs.model.ssp) {
            cycles += 1;
            continue;
        }
        for k in 0..fs.value.len() {
            let v = reference.value[k];
            if v == f64::NEG_INFINITY {
                assert_eq!((fs.lower[k], fs.upper[k]), (v, v), "seed {seed} state {k}");
                continue;
            }
            let slack = 1e-11 * v.abs().max(1.0);
            assert!(
                fs.lower[k] <= v + slack && v - slack <= fs.upper[k],
                "seed {seed} state {k}: [{}, {}] against {v}\n{src}",
                fs.lower[k],
                fs.upper[k]
            );
        }
        let Ok(start) = cm.start_states(&ctx) else {
            continue;
        };
        let h = porl::decompose(&cm, porl::decompose::Choice::Auto, &ctx).expect("decomposes");
        if let (Ok(hs), Ok(hr)) = (
            solve_hierarchical(&cm, &h, &SolveOptions::default(), &ctx),
            solve_hierarchical(&cm, &h, &tight(), &ctx),
        ) {
            let v = hr.policy.mean_value(&cm, &h, &start);
            let (lo, hi) = hs.mean_bounds(&cm, &h, &start).expect("bounds");
            let slack = 1e-11 * v.abs().max(1.0);
            if v.is_finite() {
                assert!(
                    lo <= v + slack && v - slack <= hi,
                    "seed {seed} (hierarchy): [{lo}, {hi}] against {v}\n{src}"
                );
            }
        }
        checked += 1;
    }
    eprintln!("{checked} random domains checked, {cycles} with zero-reward cycles");
    assert!(
        checked >= 200,
        "{checked} of 300 random domains checked ({cycles} with zero-reward cycles)"
    );
}
