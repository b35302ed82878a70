//! Never worse than flat (docs/decomposition.md, "The fallback rule"):
//! wherever the flat optimum is finite, the value porl reports is finite,
//! and porl never uses a hierarchy whose table the rule rules out; the
//! worked examples of docs/decomposition.md give the numbers it prints;
//! the paper's domains keep their hierarchies.

mod common;

use porl::decompose::Fallback;
use porl::model::Compiled;
use porl::solve::{SolveReport, SolveRequest};
use porl::Context;

fn solve(cm: &Compiled) -> SolveReport {
    porl::solve(cm, &SolveRequest::default(), &Context::default()).expect("solves")
}

/// What the rule promises of one report, or what it broke.
fn broken(r: &SolveReport) -> Option<String> {
    let s = &r.hierarchy.stats;
    let flat = r.flat_value()?;
    if flat.is_finite() && !r.value().is_finite() {
        return Some(format!(
            "value {} where flat is {flat} (hierarchy {})",
            r.value(),
            r.hierarchical_value
        ));
    }
    if r.value() > flat + 1e-6 * flat.abs().max(1.0) {
        return Some(format!("value {} above flat {flat}", r.value()));
    }
    // A hierarchy larger than the flat table is used only where the rule
    // keeps it: more than one abstract state, and a root smaller than flat.
    let kept_larger = s.abstract_states > 1 && s.root_entries < s.flat_entries;
    if r.entries() > s.flat_entries && !kept_larger {
        return Some(format!(
            "uses {} entries against flat {} with {} abstract states",
            r.entries(),
            s.flat_entries,
            s.abstract_states
        ));
    }
    if r.falls_back() && (r.entries() != s.flat_entries || r.value() != flat) {
        return Some("falls back but reports the hierarchy".into());
    }
    None
}

fn compile(name: &str, src: &str) -> Compiled {
    porl::compile(name, src, &[]).unwrap_or_else(|e| panic!("{name} compiles: {e:?}\n{src}"))
}

#[test]
fn every_bundled_domain_is_never_worse_than_flat() {
    for name in common::bundled() {
        if name == "breakfast" {
            continue; // 1,010,000 states: tests/solve.rs solves it in release
        }
        let r = solve(&common::load(&name));
        if let Some(b) = broken(&r) {
            panic!("{name}: {b}");
        }
    }
}

#[test]
fn frozenlake8x8_falls_back_where_the_hierarchy_gives_minus_infinity() {
    let r = solve(&common::load("frozenlake8x8"));
    assert_eq!(r.hierarchical_value, f64::NEG_INFINITY);
    assert!(r.falls_back());
    assert_eq!(
        r.no_useful_hierarchy,
        Some(Fallback::NothingToAmortise {
            total: 645,
            flat: 256
        })
    );
    assert!((r.value() - 0.999_999_99).abs() < 1e-8, "{}", r.value());
    assert_eq!(r.entries(), 256);
}

#[test]
fn the_paper_domains_keep_their_hierarchies() {
    let paper = [
        "maze_a",
        "maze_b",
        "maze_c",
        "maze_d",
        "maze_e",
        "maze_f",
        "one_room",
        "rooms_2",
        "rooms_4",
        "rooms_8",
        "breakfast",
        "tidy_5",
    ];
    for name in paper {
        let h = porl::decompose(
            &common::load(name),
            porl::decompose::Choice::Auto,
            &Context::default(),
        )
        .expect("decomposes");
        assert_eq!(h.fallback(), None, "{name}");
    }
    let one_room = solve(&common::load("one_room"));
    assert!(!one_room.falls_back());
    assert_eq!(one_room.entries(), 81);
}

/// The `dom` block of docs/decomposition.md that declares `domain NAME`.
fn worked_example(name: &str) -> String {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/decomposition.md"
    ))
    .expect("docs/decomposition.md reads");
    doc.split("```dom\n")
        .skip(1)
        .filter_map(|b| b.split("```").next())
        .find(|b| b.lines().any(|l| l.trim() == format!("domain {name}")))
        .unwrap_or_else(|| panic!("docs/decomposition.md has a `domain {name}` block"))
        .to_string()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

#[test]
fn worked_example_frozenlake_4x4() {
    let r = solve(&compile("frozenlake4x4", &worked_example("frozenlake4x4")));
    let s = &r.hierarchy.stats;
    assert_eq!(
        (
            s.flat_entries,
            s.abstract_states,
            s.root_entries,
            s.subtask_entries
        ),
        (64, 1, 40, 128)
    );
    assert!(close(r.flat_value().unwrap(), 14.0 / 17.0));
    assert!(
        close(r.hierarchical_value, 0.754_098_339),
        "{}",
        r.hierarchical_value
    );
    assert_eq!(
        r.no_useful_hierarchy,
        Some(Fallback::NothingToAmortise {
            total: 168,
            flat: 64
        })
    );
    assert!(close(r.value(), 14.0 / 17.0));
    assert_eq!((r.factors, r.entries()), (2, 64));
    assert_eq!(r.hierarchical.as_ref().unwrap().allowed_slots, 7);
}

#[test]
fn worked_example_slippery_one_room() {
    let r = solve(&compile(
        "one_room_slippery",
        &worked_example("one_room_slippery"),
    ));
    let s = &r.hierarchy.stats;
    assert_eq!(
        (
            s.flat_entries,
            s.abstract_states,
            s.root_entries,
            s.subtask_entries
        ),
        (400, 1, 48, 800)
    );
    assert!(close(r.flat_value().unwrap(), -11.330_197_695));
    assert_eq!(r.hierarchical_value, f64::NEG_INFINITY);
    assert_eq!(
        {
            let hs = r.hierarchical.as_ref().unwrap();
            (hs.allowed_slots, hs.barred_slots)
        },
        (0, 800)
    );
    assert!(r.falls_back());
    assert!(close(r.value(), -11.330_197_695));
    assert_eq!(r.entries(), 400);
}

#[test]
fn worked_example_breakfast_keeps_its_hierarchy() {
    let cm = common::load("breakfast");
    let h = porl::decompose(&cm, porl::decompose::Choice::Auto, &Context::default())
        .expect("decomposes");
    let s = &h.stats;
    assert_eq!(
        (
            s.flat_entries,
            s.abstract_states,
            s.root_entries,
            s.total_entries
        ),
        (13_130_000, 2, 17, 11_730)
    );
    assert_eq!(h.fallback(), None);
}

/// The value rule alone: maze (a) with a slip sideways keeps four
/// abstract states and a root smaller than flat, so the size rules keep
/// its hierarchy, but every move may change the other coordinate, every
/// subtask is barred and the hierarchy's value is `−∞`.
#[test]
fn the_value_rule_falls_back_on_minus_infinity() {
    let src = std::fs::read_to_string(common::domain_path("maze_a")).expect("reads");
    assert!(src.contains("slip stay slip"));
    let cm = compile(
        "maze_a_sideways",
        &src.replace("slip stay slip", "slip sideways slip"),
    );
    let r = solve(&cm);
    assert_eq!(r.hierarchy.stats.abstract_states, 4);
    assert_eq!(r.hierarchy.fallback(), None);
    assert_eq!(r.hierarchical_value, f64::NEG_INFINITY);
    assert_eq!(r.no_useful_hierarchy, Some(Fallback::Unreachable));
    assert!(close(r.value(), -14.145_496_044), "{}", r.value());
    assert_eq!(r.entries(), 400);
}

fn random_domains(seeds: std::ops::Range<u64>) {
    let (mut fell_back, mut diverged) = (0, 0);
    for seed in seeds.clone() {
        let src = porl_testkit::random_domain(seed);
        let cm = compile(&format!("random_{seed}.dom"), &src);
        let r = match porl::solve(&cm, &SolveRequest::default(), &Context::default()) {
            Ok(r) => r,
            // porl::solve falls back wherever the flat optimum is solved and
            // finite, so an error here means flat has no finite value either.
            Err(porl::Error::Diverged { .. } | porl::Error::NotConverged { .. }) => {
                let start = cm.start_states(&Context::default()).expect("start");
                let flat =
                    porl::solve_flat(&cm, &porl::SolveOptions::default(), &Context::default())
                        .map(|f| (f.converged, f.mean_value(&cm, &start)));
                assert!(
                    matches!(flat, Err(porl::Error::Diverged { .. }))
                        || matches!(flat, Ok((converged, v)) if !converged || !v.is_finite()),
                    "seed {seed}: the hierarchy does not solve, flat does: {flat:?}\n{src}"
                );
                diverged += 1;
                continue;
            }
            Err(e) => panic!("seed {seed}: {e}\n{src}"),
        };
        if let Some(b) = broken(&r) {
            panic!("seed {seed}: {b}\n{src}");
        }
        fell_back += usize::from(r.falls_back());
    }
    eprintln!(
        "{fell_back} of {} random domains fall back, {diverged} have no finite value (flat neither)",
        seeds.count()
    );
}

#[test]
fn random_domains_are_never_worse_than_flat() {
    random_domains(0..300);
}

#[test]
#[ignore = "5,000 random domains: run with --ignored"]
fn five_thousand_random_domains_are_never_worse_than_flat() {
    random_domains(0..5000);
}

/// Why the joining rule leaves the paper's domains alone: every subtask
/// their hierarchies need reaches its target with probability 1 from every
/// value of its region, so no subtask is barred, for coupling or anything
/// else.
#[test]
fn every_subtask_of_the_paper_domains_reaches_its_target() {
    let paper = [
        "maze_a", "maze_b", "maze_c", "maze_d", "maze_e", "maze_f", "one_room", "rooms_2",
        "rooms_4", "rooms_8",
    ];
    for name in paper {
        let r = solve(&common::load(name));
        for st in &r.hierarchical.as_ref().expect("solved").policy.subtasks {
            assert!(
                st.value.iter().all(|v| v.is_finite()),
                "{name}: subtask of variable {} to {} in abstract state {}",
                st.var,
                st.target,
                st.abstract_state
            );
        }
    }
}

/// A slippery FrozenLake on an `n × n` map with holes drawn by `seed`
/// (each cell but S and G a hole with probability 1/5, as Gymnasium's
/// `generate_random_map`, from a small linear congruential stream), in the
/// layout of the worked example: coupled slips and hazards everywhere.
fn random_lake(n: usize, seed: u64) -> String {
    let mut x = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    let mut next = move || {
        x = x
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (x >> 33) % 5
    };
    let wall = format!("+{}\n", "-+".repeat(n));
    let inner = format!("+{}\n", " +".repeat(n));
    let mut map = String::new();
    for r in 0..n {
        map.push_str(if r == 0 { &wall } else { &inner });
        let cells: Vec<&str> = (0..n)
            .map(|c| match (r, c) {
                (0, 0) => "S",
                _ if r == n - 1 && c == n - 1 => "G",
                _ if next() == 0 => "H",
                _ => ".",
            })
            .collect();
        map.push_str(&format!("|{}|\n", cells.join(" ")));
    }
    map.push_str(&wall);
    let top = n - 1;
    format!(
        "domain lake_{seed}\n\ngrid lake {n} x {n} {{\n{map}}}\n\n\
         cell S = S\ncell G = G\ncell holes = H\n\n\
         var agent_row : 0..{top}\nvar agent_col : 0..{top}\n\
         object agent on lake : agent_row = {top} - row, agent_col = col\n\n\
         move agent : west south east north slip sideways 2 / 3\n\n\
         goal when agent = G reward 1\ngoal when agent in holes\nstart agent = S\n"
    )
}

/// Random slippery lakes, 4×4 to 8×8: wherever the flat optimum is finite,
/// so is the value porl reports, and porl never uses the hierarchy's larger
/// table (one abstract state).
#[test]
fn random_slippery_lakes_fall_back_to_flat() {
    let mut fell_back = 0;
    for (k, n) in [4, 5, 6, 8].into_iter().cycle().take(40).enumerate() {
        let src = random_lake(n, k as u64);
        let cm = compile(&format!("lake_{k}"), &src);
        let r = solve(&cm);
        if let Some(b) = broken(&r) {
            panic!("lake {k}: {b}\n{src}");
        }
        assert!(
            r.hierarchy.stats.abstract_states != 1 || r.falls_back(),
            "lake {k}: one abstract state, {} entries against {}\n{src}",
            r.hierarchy.stats.total_entries,
            r.hierarchy.stats.flat_entries
        );
        fell_back += usize::from(r.falls_back());
    }
    assert!(fell_back > 0, "some lake falls back");
}
