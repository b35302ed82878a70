//! The paper's six mazes (Figure 3, Table 1): the figures of maze (a)
//! asserted one by one. The text and DOT snapshots of every bundled domain,
//! and the exact-against-sampled comparison, are in `tests/hierarchy.rs`.

mod common;

use common::load;
use porl::decompose::{decompose, Choice, Hierarchy};
use porl::model::Compiled;
use porl::Context;

const MAZES: [&str; 6] = ["maze_a", "maze_b", "maze_c", "maze_d", "maze_e", "maze_f"];

/// The exact hierarchy.
fn hierarchy(cm: &Compiled) -> Hierarchy {
    decompose(cm, Choice::Exact, &Context::default()).expect("exact decomposition")
}

/// Each maze is a 10x10 grid with four moves: 400 flat entries.
#[test]
fn every_maze_is_the_one_room_size() {
    for name in MAZES {
        let cm = load(name);
        let h = hierarchy(&cm);
        assert_eq!(h.stats.flat_entries, 400, "{name}");
        assert_eq!(cm.num_actions(), 4, "{name}");
    }
}

#[test]
fn maze_a_matches_its_table_1_row() {
    let cm = load("maze_a");
    let h = hierarchy(&cm);
    // Two regions for each of x and y: [0..4] and [5..9].
    for p in &h.projections {
        let regions: Vec<Vec<u32>> = p.regions.iter().map(|r| r.values.clone()).collect();
        assert_eq!(
            regions,
            vec![(0..5).collect::<Vec<u32>>(), (5..10).collect()]
        );
    }
    // Four abstract states, one per room.
    assert_eq!(h.abstract_states.len(), 4);
    let room = |x: usize, y: usize| {
        h.abstract_states
            .iter()
            .find(|a| a.regions == vec![x, y])
            .unwrap_or_else(|| panic!("no abstract state for room ({x}, {y})"))
    };
    // 11 multi-tasking actions in the top-left room, 10 in each other.
    assert_eq!(room(0, 1).actions.len(), 11);
    assert_eq!(room(1, 1).actions.len(), 10);
    assert_eq!(room(0, 0).actions.len(), 10);
    assert_eq!(room(1, 0).actions.len(), 10);
    // The top-left room's extra action is the goal, north from (0, 9).
    let north = cm
        .model
        .actions
        .iter()
        .position(|a| a.name == "north")
        .expect("north");
    assert!(room(0, 1)
        .actions
        .iter()
        .any(|m| m.targets == vec![0, 9] && m.action == north));
    let s = &h.stats;
    assert_eq!(s.abstract_states, 4);
    assert_eq!(s.root_entries, 41);
    assert!((s.mtas_per_state - 10.25).abs() < 1e-12);
    assert!((s.root_percent - 10.25).abs() < 1e-12);
    // Every region uses its five values as exit states: 4 x 5 x 20.
    assert_eq!(h.subtasks.len(), 20);
    assert_eq!(s.subtask_entries, 400);
    assert_eq!(s.total_entries, 441);
    assert!((s.total_percent - 110.25).abs() < 1e-12);
}

/// One row of Table 1 as `docs/results.md` gives porl's figures: abstract
/// states, root entries (Σ|S||A|), subtask entries and total, with HEXQ's
/// total beside them.
struct Row {
    name: &'static str,
    abstract_states: u64,
    root: u64,
    subtasks: u64,
    total: u64,
    hexq: u64,
}

/// Every row of Table 1 (`docs/results.md`), maze (a) to (f) and the
/// one-room of Figure 2. Rows (e) and (f) are porl's documented figures,
/// which differ from the paper's (17 root entries for (e), not 16; 19 for
/// (f), not 27): `docs/results.md` explains why.
const TABLE_1: [Row; 7] = [
    Row {
        name: "one_room",
        abstract_states: 1,
        root: 1,
        subtasks: 80,
        total: 81,
        hexq: 610,
    },
    Row {
        name: "maze_a",
        abstract_states: 4,
        root: 41,
        subtasks: 400,
        total: 441,
        hexq: 430,
    },
    Row {
        name: "maze_b",
        abstract_states: 9,
        root: 81,
        subtasks: 288,
        total: 369,
        hexq: 394,
    },
    Row {
        name: "maze_c",
        abstract_states: 10,
        root: 37,
        subtasks: 160,
        total: 197,
        hexq: 170,
    },
    Row {
        name: "maze_d",
        abstract_states: 90,
        root: 305,
        subtasks: 88,
        total: 393,
        hexq: 378,
    },
    Row {
        name: "maze_e",
        abstract_states: 4,
        root: 17,
        subtasks: 416,
        total: 433,
        hexq: 436,
    },
    Row {
        name: "maze_f",
        abstract_states: 4,
        root: 19,
        subtasks: 608,
        total: 627,
        hexq: 628,
    },
];

#[test]
fn every_row_of_table_1() {
    for row in &TABLE_1 {
        let cm = load(row.name);
        let h = hierarchy(&cm);
        let s = &h.stats;
        assert_eq!(
            (
                s.abstract_states,
                s.root_entries,
                s.subtask_entries,
                s.total_entries
            ),
            (row.abstract_states, row.root, row.subtasks, row.total),
            "{}: (|S|, Σ|S||A|, subtasks, total)",
            row.name
        );
        assert_eq!(s.flat_entries, 400, "{}", row.name);
        let pct = |x: u64| 100.0 * x as f64 / 400.0;
        assert!(
            (s.root_percent - pct(row.root)).abs() < 1e-12,
            "{}",
            row.name
        );
        assert!(
            (s.total_percent - pct(row.total)).abs() < 1e-12,
            "{}",
            row.name
        );
        assert!(
            (s.mtas_per_state - row.root as f64 / row.abstract_states as f64).abs() < 1e-12,
            "{}",
            row.name
        );
        let hq = porl::baseline::hexq::hexq(&cm, &h.projections, &Context::default())
            .expect("HEXQ fits");
        assert_eq!(hq.total_entries, row.hexq, "{}: HEXQ", row.name);
    }
}

/// The paper's own printed Table 1, row by row, against porl's: rows (a) to
/// (d) and the one-room agree in every column the paper prints (A/S and the
/// percentages to the paper's rounding); (e) and (f) differ only where
/// `docs/results.md` says.
#[test]
fn table_1_agrees_with_the_paper_where_documented() {
    // (name, |S|, A/S, Σ|S||A|, Σ%, Tot%) as the paper prints them.
    let paper: [(&str, u64, f64, u64, f64, f64); 7] = [
        ("maze_a", 4, 10.3, 41, 10.25, 110.3),
        ("maze_b", 9, 9.0, 81, 20.25, 92.3),
        ("maze_c", 10, 3.7, 37, 9.250, 49.3),
        ("maze_d", 90, 3.4, 305, 76.25, 98.3),
        ("maze_e", 4, 4.0, 16, 4.000, 110.3),
        ("maze_f", 4, 6.8, 27, 6.750, 158.8),
        ("one_room", 1, 1.0, 1, 0.250, 20.3),
    ];
    for (name, states, a_s, root, root_pct, tot_pct) in paper {
        let cm = load(name);
        let s = hierarchy(&cm).stats;
        let same_to = |x: f64, printed: f64, step: f64| (x - printed).abs() <= step / 2.0 + 1e-9;
        assert_eq!(s.abstract_states, states, "{name}: |S|");
        match name {
            // Documented deviations (docs/results.md, maze (e) and (f)).
            "maze_e" => {
                assert_eq!((s.root_entries, s.total_entries), (17, 433));
                assert!(!same_to(s.total_percent, tot_pct, 0.1));
            }
            "maze_f" => {
                assert_eq!((s.root_entries, s.total_entries), (19, 627));
                assert!(!same_to(s.total_percent, tot_pct, 0.1));
            }
            _ => {
                assert_eq!(s.root_entries, root, "{name}: Σ|S||A|");
                assert!(same_to(s.mtas_per_state, a_s, 0.1), "{name}: A/S");
                assert!(same_to(s.root_percent, root_pct, 0.01), "{name}: Σ%");
                assert!(same_to(s.total_percent, tot_pct, 0.1), "{name}: Tot%");
            }
        }
    }
}
