//! The tidy family: breakfast (Hengst §4.2) with K objects in the same
//! 10 × 10 kitchen.
//!
//! Every object is a cell variable of the kitchen, starts on its own start
//! fixture and must end on its own home fixture (a landmark cell). The
//! cereal is the exception, as in breakfast: its home is the extra value
//! `stomach`, which only the action `eat` reaches, and `eat` is enabled
//! only when every object is at the table. That is the family's ordering
//! constraint: everything is laid on the table before anything goes home.
//!
//! Why every object, and not only breakfast's three: an action that changes
//! one variable is an exit (spec §4) of every other variable at each value
//! where it can fire. If `eat` ignored the plate, it would be an exit of the
//! plate at all 100 cells, and the root would need one multi-tasking action
//! per combination of the ignored objects' cells (100^(K−3), spec §6): 10^4
//! at K = 5, 10^10 at K = 8. Gating `eat` on every object keeps the root
//! linear in K.
//!
//! | K | objects | states |
//! |---|---|---|
//! | 1 | cereal | 101 |
//! | 2 | bowl, cereal | 100 · 101 |
//! | 3 | bowl, milk, cereal: `domains/breakfast.dom` | 1,010,000 |
//! | 4 … 9 | then plate, cup, spoon, jug, pan, kettle | 100^(K−1) · 101 |
//!
//! K = 3 is breakfast itself: the same variables in the same order, the
//! same fixtures, dynamics, rewards, goal and start, so the same hierarchy.
//! Each further object adds a start fixture and a home fixture on the
//! kitchen's border. K = 5 (`domains/tidy_5.dom`) has about 10^10 states and
//! K = 9 about 10^18; K = 10 would have 1.01 · 10^20, more than a 64-bit
//! state index holds, so the family stops at 9.

use std::fmt::Write;

use crate::error::Error;

/// Side of the kitchen, in cells.
const SIDE: u32 = 10;

/// A fixture: a landmark cell of the kitchen.
#[derive(Clone, Copy, Debug)]
struct Fixture {
    name: &'static str,
    letter: char,
    cell: (u32, u32),
}

const fn fixture(name: &'static str, letter: char, x: u32, y: u32) -> Fixture {
    Fixture {
        name,
        letter,
        cell: (x, y),
    }
}

const CUPBOARD: Fixture = fixture("cupboard", 'C', 0, 9);
const PANTRY: Fixture = fixture("pantry", 'P', 1, 9);
const FRIDGE: Fixture = fixture("fridge", 'F', 9, 9);
const TABLE: Fixture = fixture("table", 'T', 4, 4);
const SINK: Fixture = fixture("sink", 'S', 9, 0);

/// Where an object must end.
#[derive(Clone, Copy, Debug)]
enum Home {
    Fixture(Fixture),
    /// The cereal: eaten.
    Stomach,
}

/// One object of the family.
#[derive(Clone, Copy, Debug)]
struct Item {
    name: &'static str,
    start: Fixture,
    home: Home,
}

/// Breakfast's three objects, in breakfast's variable order.
const BOWL: Item = Item {
    name: "bowl",
    start: CUPBOARD,
    home: Home::Fixture(SINK),
};
const MILK: Item = Item {
    name: "milk",
    start: FRIDGE,
    home: Home::Fixture(FRIDGE),
};
const CEREAL: Item = Item {
    name: "cereal",
    start: PANTRY,
    home: Home::Stomach,
};

/// The objects after breakfast's three, each with a start and a home
/// fixture of its own on the kitchen's border.
const EXTRAS: [Item; 6] = [
    extra(
        "plate",
        fixture("rack", 'R', 0, 0),
        fixture("dresser", 'D', 5, 9),
    ),
    extra(
        "cup",
        fixture("drainer", 'N', 2, 0),
        fixture("hook", 'H', 0, 6),
    ),
    extra(
        "spoon",
        fixture("tray", 'Y', 4, 0),
        fixture("drawer", 'W', 9, 5),
    ),
    extra(
        "jug",
        fixture("counter", 'U', 9, 3),
        fixture("shelf", 'E', 3, 9),
    ),
    extra(
        "pan",
        fixture("stove", 'V', 0, 3),
        fixture("hanger", 'G', 7, 9),
    ),
    extra(
        "kettle",
        fixture("hob", 'B', 9, 7),
        fixture("sill", 'L', 6, 0),
    ),
];

const fn extra(name: &'static str, start: Fixture, home: Fixture) -> Item {
    Item {
        name,
        start,
        home: Home::Fixture(home),
    }
}

/// The largest K: the three of breakfast and every extra object.
pub const MAX_OBJECTS: u64 = 3 + EXTRAS.len() as u64;

// The fixtures run out exactly where the state index does: K = MAX_OBJECTS
// fits a u64 and K = MAX_OBJECTS + 1 does not.
const _: () = assert!(states(MAX_OBJECTS as u32).is_some());
const _: () = assert!(states(MAX_OBJECTS as u32 + 1).is_none());

/// The states of member `k >= 1`: 100 cells for every object but the
/// cereal, which has 101 values. `None` past what a u64 holds.
const fn states(k: u32) -> Option<u64> {
    let mut n: u64 = 101;
    let mut i = 1;
    while i < k {
        n = match n.checked_mul(100) {
            Some(n) => n,
            None => return None,
        };
        i += 1;
    }
    Some(n)
}

/// The objects of member `k` (1 to [`MAX_OBJECTS`]), in variable order.
fn items(k: u64) -> Vec<Item> {
    let mut out = match k {
        1 => vec![CEREAL],
        2 => vec![BOWL, CEREAL],
        _ => vec![BOWL, MILK, CEREAL],
    };
    out.extend(EXTRAS.iter().take(k.saturating_sub(3) as usize));
    out
}

/// The refusal of a member that does not exist.
fn refuse(k: u64) -> Error {
    if k == 0 {
        return Error::Generate {
            what: "the number of objects must be at least 1".to_string(),
            help: "ask for `porl generate tidy K` with K from 1 to 9 (K = 3 is breakfast)"
                .to_string(),
        };
    }
    Error::Generate {
        what: format!(
            "tidy {k} would have 101 x 100^{} = 1.01e{} states, more than a state index holds \
             (2^64 - 1 = {}); the kitchen's fixtures, like the index, stop at {MAX_OBJECTS} objects",
            k - 1,
            2 * u128::from(k),
            u64::MAX
        ),
        help: format!("ask for K from 1 to {MAX_OBJECTS}"),
    }
}

/// The `.dom` text of the tidy problem with `k` objects: breakfast's
/// kitchen, dynamics and rewards, one start and one home fixture per object,
/// and `eat`. `k` = 3 is `domains/breakfast.dom`.
pub fn tidy_domain(k: u64) -> Result<String, Error> {
    if k == 0 || k > MAX_OBJECTS {
        return Err(refuse(k));
    }
    let items = items(k);
    let fixtures = fixtures(&items);
    let mut s = String::new();
    write_header(&mut s, k, &items, &fixtures);
    write_kitchen(&mut s, k, &fixtures);
    write_objects(&mut s, &items);
    Ok(super::canonical(&format!("tidy_{k}.dom"), s))
}

/// The fixtures that `items` use and the table, each once: breakfast's
/// first (cupboard, pantry, fridge, table, sink), then the extras' in the
/// order they come.
fn fixtures(items: &[Item]) -> Vec<Fixture> {
    let mut fixtures: Vec<Fixture> = Vec::new();
    let mut add = |f: Fixture| {
        if !fixtures.iter().any(|g| g.name == f.name) {
            fixtures.push(f);
        }
    };
    for it in items {
        add(it.start);
        if let Home::Fixture(h) = it.home {
            add(h);
        }
    }
    add(TABLE);
    let rank = |f: &Fixture| {
        ["cupboard", "pantry", "fridge", "table", "sink"]
            .iter()
            .position(|n| *n == f.name)
            .unwrap_or(5)
    };
    fixtures.sort_by_key(rank);
    fixtures
}

/// The comment that opens member `k`: what the problem is, its fixtures,
/// its objects and its dynamics.
fn write_header(s: &mut String, k: u64, items: &[Item], fixtures: &[Fixture]) {
    let states = states(k as u32).expect("checked against MAX_OBJECTS");
    let _ = writeln!(
        s,
        "# The tidy problem with {k} object{plural} (generated by `porl generate tidy {k}`):\n\
         # breakfast (Hengst, \"Partial order hierarchical reinforcement learning\",\n\
         # section 4.2) with more things to put away. Every object starts on its own\n\
         # fixture and must end on its home fixture. The cereal ends in the stomach:\n\
         # `eat` is possible only when every object is at the table.\n\
         # tidy 3 is domains/breakfast.dom. This one has {states} states.\n\
         #\n\
         # The kitchen, {SIDE} x {SIDE}, x east and y north. The fixtures:\n\
         #",
        plural = if k == 1 { "" } else { "s" },
        states = crate::diagnostics::group(u128::from(states)),
    );
    for f in fixtures {
        let _ = writeln!(
            s,
            "#   {} {:<9} ({}, {})",
            f.letter, f.name, f.cell.0, f.cell.1
        );
    }
    s.push_str("#\n# The objects:\n#\n");
    for it in items {
        let home = match it.home {
            Home::Fixture(h) => h.name,
            Home::Stomach => "the stomach",
        };
        let _ = writeln!(s, "#   {:<7} from {} to {home}", it.name, it.start.name);
    }
    s.push_str(
        "#\n\
         # Each object moves as intended 80% of the time, and 20% of the time in one\n\
         # of the other three directions (each 1/15 of the time); a move into the wall\n\
         # leaves the object where it is. Every step costs 1; finishing earns 1000.\n",
    );
}

/// The domain's name, the slip, the kitchen's grid and its fixtures' cells.
fn write_kitchen(s: &mut String, k: u64, fixtures: &[Fixture]) {
    let _ = writeln!(s, "domain tidy_{k}\n");
    s.push_str("const slip = 0.2\n\n");
    let _ = writeln!(s, "grid kitchen {SIDE} x {SIDE} {{");
    s.push_str(&kitchen_map(fixtures));
    s.push_str("}\n\n");
    for f in fixtures {
        let _ = writeln!(s, "cell {} = {}", f.name, f.letter);
    }
    s.push('\n');
}

/// The objects' variables and moves, `eat`, the reward, the goal and the
/// start.
fn write_objects(s: &mut String, items: &[Item]) {
    for it in items {
        match it.home {
            Home::Fixture(_) => {
                let _ = writeln!(s, "var {} : kitchen", it.name);
            }
            Home::Stomach => {
                let _ = writeln!(s, "var {} : kitchen | stomach", it.name);
            }
        }
    }
    let names: Vec<&str> = items.iter().map(|i| i.name).collect();
    let _ = writeln!(
        s,
        "\nmove {} : up down left right slip others slip\n",
        names.join(", ")
    );
    let at_table: Vec<String> = items
        .iter()
        .map(|i| format!("{} = table", i.name))
        .collect();
    let _ = writeln!(
        s,
        "action eat when {} -> cereal := stomach\n",
        at_table.join(" & ")
    );
    s.push_str("reward -1 per step\n");
    // Breakfast's goal order (cereal, milk, bowl), then the extra objects.
    let (first, rest) = items.split_at(items.len().min(3));
    let mut goal: Vec<String> = vec!["cereal = stomach".to_string()];
    for it in first.iter().rev().chain(rest) {
        if let Home::Fixture(h) = it.home {
            goal.push(format!("{} = {}", it.name, h.name));
        }
    }
    let _ = writeln!(s, "goal when {} reward 1000\n", goal.join(" & "));
    let start: Vec<String> = items
        .iter()
        .map(|i| format!("{} = {}", i.name, i.start.name))
        .collect();
    let _ = writeln!(s, "start {}", start.join(" & "));
}

/// The kitchen: no inner walls, a solid border, the fixtures' letters.
fn kitchen_map(fixtures: &[Fixture]) -> String {
    let border = format!("  +{}\n", "-+".repeat(SIDE as usize));
    let inner = format!("  +{}\n", " +".repeat(SIDE as usize));
    let mut out = border.clone();
    for y in (0..SIDE).rev() {
        out.push_str("  |");
        for x in 0..SIDE {
            let mark = fixtures
                .iter()
                .find(|f| f.cell == (x, y))
                .map_or('.', |f| f.letter);
            out.push(mark);
            out.push(if x + 1 == SIDE { '|' } else { ' ' });
        }
        out.push('\n');
        out.push_str(if y == 0 { &border } else { &inner });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixtures_are_distinct_cells_with_distinct_letters() {
        let mut all = vec![CUPBOARD, PANTRY, FRIDGE, TABLE, SINK];
        for e in EXTRAS {
            all.push(e.start);
            if let Home::Fixture(h) = e.home {
                all.push(h);
            }
        }
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert_ne!(a.cell, b.cell, "{} and {}", a.name, b.name);
                assert_ne!(a.letter, b.letter, "{} and {}", a.name, b.name);
                assert_ne!(a.name, b.name);
            }
        }
        // Every fixture but the table is on the border.
        for f in all.iter().filter(|f| f.name != "table") {
            let (x, y) = f.cell;
            assert!(
                x == 0 || y == 0 || x == SIDE - 1 || y == SIDE - 1,
                "{}",
                f.name
            );
        }
    }

    #[test]
    fn state_counts_follow_the_family() {
        assert_eq!(states(1), Some(101));
        assert_eq!(states(3), Some(1_010_000));
        assert_eq!(states(5), Some(10_100_000_000));
        assert_eq!(states(9), Some(101 * 10u64.pow(16)));
        assert_eq!(states(10), None);
    }

    #[test]
    fn members_outside_the_family_are_refused_with_their_size() {
        let what = |k| match tidy_domain(k) {
            Err(Error::Generate { what, .. }) => what,
            other => panic!("tidy {k}: {other:?}"),
        };
        assert!(what(0).contains("at least 1"));
        let ten = what(10);
        assert!(ten.contains("1.01e20 states"), "{ten}");
        assert!(ten.contains("18446744073709551615"), "{ten}");
        assert!(what(u64::MAX).contains("more than a state index holds"));
        for k in 1..=MAX_OBJECTS {
            assert!(tidy_domain(k).is_ok(), "tidy {k}");
        }
    }
}
