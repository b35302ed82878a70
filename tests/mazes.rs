//! The paper's six mazes (Figure 3, Table 1): the figures of maze (a)
//! asserted one by one. The text and DOT snapshots of every bundled domain,
//! and the exact-against-sampled comparison, are in `tests/hierarchy.rs`.

mod common;

use common::load;
use porl::decompose::{decompose, Choice, Hierarchy};
use porl::model::{Compiled, DEFAULT_STATE_LIMIT};

const MAZES: [&str; 6] = ["maze_a", "maze_b", "maze_c", "maze_d", "maze_e", "maze_f"];

/// The exact hierarchy, without the HEXQ baseline.
fn hierarchy(cm: &Compiled) -> Hierarchy {
    let mut h = decompose(cm, Choice::Exact, DEFAULT_STATE_LIMIT).expect("exact decomposition");
    h.hexq = None;
    h.stats.hexq_entries = None;
    h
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
