//! Generated domains: the tidy family (breakfast with K objects, K = 3
//! being breakfast itself, `domains/tidy_5.dom` bundled) and the seeded
//! random domains that the discovery tests read.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use assert_cmd::Command;
use miette::Diagnostic;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use porl::decompose::{decompose, Choice};
use porl::generate::tidy_domain;
use porl::model::Compiled;
use porl::render::render_text;
use porl::Context;
use porl_testkit::{random_domain, random_domain_with, RandomOptions};

fn porl() -> Command {
    let mut cmd = Command::cargo_bin("porl").expect("the porl binary is built");
    cmd.env("NO_COLOR", "1").env_remove("RUST_BACKTRACE");
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd
}

fn compile(name: &str, src: &str) -> Compiled {
    porl::compile(name, src, &[]).unwrap_or_else(|e| panic!("{name} compiles: {e:?}\n{src}"))
}

/// The porl:: codes of the errors compiling `src` gives.
fn error_codes(src: &str) -> Vec<String> {
    match porl::compile("t.dom", src, &[]) {
        Ok(_) => Vec::new(),
        Err(report) => report
            .errors()
            .iter()
            .filter_map(|e| e.code().map(|c| c.to_string()))
            .collect(),
    }
}

// ------------------------------------------------------------------ tidy

/// Tidy 3 has breakfast's hierarchy: its text rendering is breakfast's
/// snapshot (`snapshots/compile_text@breakfast.snap`, which
/// `tests/hierarchy.rs` checks against breakfast's own decomposition) but
/// for the domain's name, and without HEXQ's line. One exact pass, not two.
#[test]
fn tidy_3_is_breakfast() {
    let tidy = compile("tidy_3.dom", &tidy_domain(3).expect("tidy 3"));
    let breakfast = common::load("breakfast");
    assert_eq!(tidy.space.len(), 1_010_000);
    assert_eq!(tidy.space.len(), breakfast.space.len());
    assert_eq!(tidy.num_actions(), breakfast.num_actions());
    assert_eq!(tidy.pinned_start(), breakfast.pinned_start());
    let h = decompose(&tidy, Choice::Exact, &Context::default()).expect("exact decomposition");
    assert_eq!(h.stats.total_entries, 11_730);
    let snapshot = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("snapshots/compile_text@breakfast.snap"),
    )
    .expect("breakfast's snapshot");
    let body = snapshot
        .splitn(3, "---\n")
        .nth(2)
        .expect("an insta snapshot");
    let expected: String = body
        .replace("domain     breakfast\n", "domain     tidy_3\n")
        .lines()
        .filter(|l| !l.starts_with("  HEXQ"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(render_text(&tidy, &h, None).trim_end(), expected.trim_end());
}

#[test]
fn the_bundled_tidy_5_is_the_generators() {
    let bundled =
        std::fs::read_to_string(common::domain_path("tidy_5")).expect("domains/tidy_5.dom");
    assert_eq!(
        bundled,
        tidy_domain(5).expect("tidy 5"),
        "regenerate with `porl generate tidy 5 -o domains/tidy_5.dom`"
    );
}

/// Every member compiles with `101 · 100^(K−1)` states, four moves per
/// object and `eat`; K = 5 has about 10^10 states, K = 8 about 10^16.
#[test]
fn tidy_members_have_the_familys_sizes() {
    for k in 1..=9u32 {
        let cm = compile(
            &format!("tidy_{k}.dom"),
            &tidy_domain(k.into()).expect("member"),
        );
        let states = 101 * 100u128.pow(k - 1);
        assert_eq!(cm.space.len(), states, "tidy {k}");
        assert_eq!(cm.num_vars(), k as usize, "tidy {k}");
        assert_eq!(cm.num_actions(), 4 * k as usize + 1, "tidy {k}");
        assert_eq!(cm.model.actions.last().expect("eat").name, "eat");
    }
    let size = |k| {
        compile("t.dom", &tidy_domain(k).expect("member"))
            .space
            .len()
    };
    assert_eq!(size(5), 10_100_000_000);
    assert_eq!(size(8), 10_100_000_000_000_000);
}

/// Tidy 8 (10^16 states) runs on u64 state indices: its start decodes to
/// every object on its start fixture, the last index is a valid state, and
/// steps stay valid.
#[test]
fn tidy_8_state_indices_hold() {
    let cm = compile("tidy_8.dom", &tidy_domain(8).expect("tidy 8"));
    let last = u64::try_from(cm.space.len() - 1).expect("tidy 8 fits a u64 index");
    assert!(cm.is_valid(last));
    for i in 0..8 {
        let top = if i == 2 { 100 } else { 99 };
        assert_eq!(cm.space.get(last, i), top, "{}", cm.show(last));
    }
    assert_eq!(cm.model.label(2, 100), "stomach");
    let start = cm.pinned_start().expect("tidy starts in one state");
    assert_eq!(
        cm.show(start),
        "(bowl=cupboard, milk=fridge, cereal=pantry, plate=rack, cup=drainer, spoon=tray, \
         jug=counter, pan=stove)"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut s = start;
    for t in 0..2000 {
        let step = cm.step(s, t % cm.num_actions(), &mut rng);
        assert!(!step.terminal, "tidy 8 ended after {t} steps");
        s = step.next.expect("a next state");
        assert!(cm.is_valid(s));
    }
}

/// Past what a state index holds: the generator refuses with the size, and
/// a hand-written tenth object is refused by the checker.
#[test]
fn tidy_beyond_the_index_is_a_diagnostic() {
    for k in [0, 10, 12, u64::MAX] {
        let err = tidy_domain(k).expect_err("not a member");
        assert_eq!(
            err.code().map(|c| c.to_string()).as_deref(),
            Some("porl::generate")
        );
    }
    let twelve = tidy_domain(12).expect_err("tidy 12").to_string();
    assert!(twelve.contains("1.01e24 states"), "{twelve}");
    let nine = tidy_domain(9).expect("tidy 9");
    let ten = nine.replace(
        "var kettle : kitchen\n",
        "var kettle : kitchen\nvar teapot : kitchen\n",
    );
    assert_ne!(ten, nine);
    assert_eq!(error_codes(&ten), ["porl::state_space_too_large"]);
    porl()
        .args(["generate", "tidy", "12"])
        .assert()
        .code(1)
        .stdout("")
        .stderr(predicates::str::contains("porl::generate"));
}

#[test]
fn generate_writes_what_the_library_generates() {
    let out = porl()
        .args(["generate", "tidy", "4"])
        .output()
        .expect("runs");
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        tidy_domain(4).unwrap()
    );
    // The random domains are test tooling, not a family of the binary.
    let out = porl()
        .args(["generate", "random", "42"])
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("porl::usage"), "{err}");
    assert!(err.contains("invalid value 'random'"), "{err}");
    assert!(err.contains("[possible values: rooms, tidy]"), "{err}");
}

// ---------------------------------------------------------------- random

/// The seeds every default run compiles.
const SEEDS: u64 = 2000;

#[test]
fn every_random_domain_compiles_within_its_budget() {
    for seed in 0..SEEDS {
        let src = random_domain(seed);
        let cm = compile(&format!("random_{seed}.dom"), &src);
        assert!(cm.space.len() <= 4096, "seed {seed}: {}", cm.space.len());
        assert!(
            cm.valid_states(&Context::default().with_max_states(4096))
                .expect("small")
                .iter()
                .any(|&s| cm.starts_in(s)),
            "seed {seed}: no start state\n{src}"
        );
    }
}

#[test]
fn random_domains_keep_to_a_smaller_budget() {
    let opts = RandomOptions {
        max_states: 64,
        ..RandomOptions::default()
    };
    for seed in 0..300 {
        let src = random_domain_with(seed, &opts);
        let cm = compile(&format!("random_{seed}.dom"), &src);
        assert!(cm.space.len() <= 64, "seed {seed}: {}", cm.space.len());
    }
}

/// With a floor on probabilities, no outcome of any state and action is
/// rarer than it, while the default draws rare ones.
#[test]
fn random_domains_keep_to_a_probability_floor() {
    let smallest = |opts: &RandomOptions, seeds: std::ops::Range<u64>| {
        let mut least = 1.0f64;
        let mut buf = Vec::new();
        for seed in seeds {
            let cm = compile("r.dom", &random_domain_with(seed, opts));
            for s in cm
                .valid_states(&Context::default().with_max_states(4096))
                .expect("small")
            {
                for a in 0..cm.num_actions() {
                    cm.outcomes_into(s, a, &mut buf);
                    least = buf.iter().map(|o| o.p).fold(least, f64::min);
                }
            }
        }
        least
    };
    let floor = RandomOptions {
        min_probability: 0.05,
        ..RandomOptions::default()
    };
    let least = smallest(&floor, 0..300);
    assert!(least >= 0.05 - 1e-9, "{least}");
    assert!(smallest(&RandomOptions::default(), 0..300) < 0.01);
}

#[test]
fn random_domains_are_deterministic_and_differ_by_seed() {
    let a: Vec<String> = (0..50).map(random_domain).collect();
    let b: Vec<String> = (0..50).map(random_domain).collect();
    assert_eq!(a, b);
    let mut distinct = a.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), a.len());
    // The text is fixed by the seed alone: a change in the generator (or in
    // its PRNG) shows here first.
    assert!(a[0].starts_with("# A random domain (generated by `porl-random 0`)."));
}

/// Whether a domain's text shows a construct.
type Marker = fn(&str) -> bool;

/// Across the seeds every construct of the language occurs, many times.
#[test]
fn random_domains_cover_the_language() {
    let mut seen: BTreeMap<&str, u32> = BTreeMap::new();
    let markers: &[(&str, Marker)] = &[
        ("a grid with a map", |s| {
            s.contains("grid ") && s.contains("{\n  +")
        }),
        ("a grid without a map", |s| {
            s.lines()
                .any(|l| l.starts_with("grid ") && !l.ends_with('{'))
        }),
        ("an inner wall", |s| {
            map_lines(s).any(|l| l.trim().trim_matches('|').contains('|'))
        }),
        ("a door in the outer wall", |s| {
            map_lines(s).any(|l| l.starts_with("   ") || !l.trim_end().ends_with('|'))
        }),
        ("a landmark by letter", |s| {
            s.lines()
                .any(|l| l.starts_with("cell ") && !l.ends_with(')'))
        }),
        ("a landmark by coordinates", |s| {
            s.lines()
                .any(|l| l.starts_with("cell ") && l.ends_with(')'))
        }),
        ("an encoded object", |s| s.contains("\nobject ")),
        ("an encoding with % and /", |s| s.contains("% 2")),
        ("an encoding with if", |s| s.contains("= if col <")),
        ("a cell variable with extra values", |s| {
            s.lines()
                .any(|l| l.starts_with("var ") && l.contains(" | ") && !l.contains(".."))
        }),
        ("a range variable", |s| {
            s.contains("var ") && s.contains("..")
        }),
        ("a negative range", |s| s.contains(": -")),
        ("a move", |s| s.contains("\nmove ")),
        ("a move of several objects", |s| {
            s.lines()
                .any(|l| l.starts_with("move ") && l.contains(", "))
        }),
        ("slip stay", |s| s.contains("slip stay")),
        ("slip others", |s| s.contains("slip others")),
        ("slip none", |s| s.contains("slip none")),
        ("a rule action", |s| s.contains("\naction ")),
        ("guarded clauses", |s| s.contains("\n  when ")),
        ("a stochastic outcome", |s| s.contains(" | 0.")),
        ("an outcome from a const", |s| s.contains(" | 1 - ")),
        ("terminate", |s| s.contains("terminate")),
        ("stay", |s| s.contains("-> stay") || s.contains(": stay")),
        ("an outcome reward", |s| {
            s.lines().any(|l| {
                !l.starts_with("goal") && l.contains(" reward ") && !l.contains("per step")
            })
        }),
        ("a step reward", |s| s.contains("per step")),
        ("a goal", |s| s.contains("\ngoal when ")),
        ("goal exit", |s| s.contains("goal exit")),
        ("const", |s| s.contains("\nconst ")),
        ("a computed const", |s| {
            s.contains("\nconst ") && s.contains(" * 2 - 1")
        }),
        ("`in`", |s| s.contains(" in {")),
        ("`!`", |s| s.contains('!')),
        ("an order comparison", |s| {
            s.contains(" <= ") || s.contains(" >= ")
        }),
        ("`false`", |s| s.contains("false")),
        ("`==`", |s| s.contains(" == ")),
        ("a direction synonym", |s| {
            s.lines()
                .any(|l| l.starts_with("move ") && l.contains(" up"))
        }),
        ("a range bounded by a const", |s| {
            s.contains("..top\n") || s.contains("..cap\n")
        }),
        ("an assignment that terminates", |s| {
            s.contains(", terminate")
        }),
        ("a landmark named with its grid", |s| {
            s.lines().any(|l| {
                l.starts_with("cell ")
                    && ["room", "yard", "hall", "field"]
                        .iter()
                        .any(|g| l.contains(&format!("= {g} ")))
            })
        }),
        ("start (default)", |s| !s.contains("\nstart ")),
        ("start uniform", |s| s.contains("\nstart uniform\n")),
        ("start uniform when", |s| {
            s.contains("\nstart uniform when ")
        }),
        ("start C", |s| {
            s.lines()
                .any(|l| l.starts_with("start ") && !l.starts_with("start uniform"))
        }),
        ("`else`", |s| s.contains(" else -> ")),
        ("`=` or `!=` between variables by value name", |s| {
            let d = Decls::of(s);
            relations(s).any(|(_, a, op, b)| {
                matches!(op, "=" | "!=" | "==") && !(d.is_range(a) && d.is_range(b))
            })
        }),
        ("`<` between range variables", |s| {
            let d = Decls::of(s);
            relations(s).any(|(_, a, op, b)| {
                matches!(op, "<" | "<=" | ">" | ">=") && d.is_range(a) && d.is_range(b)
            })
        }),
        ("an object against a variable of landmark names", |s| {
            let d = Decls::of(s);
            relations(s).any(|(_, a, _, b)| {
                d.objects.contains(a) && d.names_landmarks(b)
                    || d.objects.contains(b) && d.names_landmarks(a)
            })
        }),
        ("a comparison between variables in a guard", |s| {
            relations(s).any(|(l, ..)| {
                l.starts_with("action ") || l.starts_with("  when ") || l.starts_with("  into ")
            })
        }),
        ("a comparison between variables in a goal", |s| {
            relations(s).any(|(l, ..)| l.starts_with("goal "))
        }),
        ("a comparison between variables in a start condition", |s| {
            relations(s).any(|(l, ..)| l.starts_with("start "))
        }),
        ("a copy", |s| copies(s).next().is_some()),
        ("a copy that needs its guard", |s| {
            let d = Decls::of(s);
            copies(s).any(|(t, src)| match (d.values(t), d.values(src)) {
                (Some(t), Some(src)) => src.iter().any(|v| !t.contains(v)),
                _ => false,
            })
        }),
        (
            "a copy between an object and a variable of landmark names",
            |s| {
                let d = Decls::of(s);
                copies(s).any(|(t, src)| {
                    d.objects.contains(t) && d.names_landmarks(src)
                        || d.objects.contains(src) && d.names_landmarks(t)
                })
            },
        ),
        ("a swap", |s| {
            s.lines().map(tokens).any(|t| {
                t.windows(7).any(|w| {
                    w[1] == ":=" && w[3] == "," && w[5] == ":=" && w[0] == w[6] && w[2] == w[4]
                })
            })
        }),
        ("an assignment from an expression", |s| {
            let d = Decls::of(s);
            s.lines().map(tokens).any(|t| {
                (1..t.len()).any(|i| {
                    t[i] == ":=" && d.is_range(t[i - 1]) && {
                        let rhs: Vec<&str> = t[i + 1..]
                            .iter()
                            .copied()
                            .take_while(|x| !matches!(*x, "," | "|" | "reward"))
                            .collect();
                        rhs.iter().any(|x| d.is_range(x))
                            && rhs
                                .iter()
                                .any(|x| matches!(*x, "+" | "-" | "*" | "/" | "%"))
                    }
                })
            })
        }),
        ("`reward :=`", |s| s.contains("reward := ")),
        ("slip sideways", |s| s.contains("slip sideways")),
        ("a general slip without forward", |s| {
            s.lines().any(|l| {
                l.starts_with("move ")
                    && !l.contains("forward")
                    && ["slip left", "slip right", "slip back"]
                        .iter()
                        .any(|w| l.contains(w))
            })
        }),
        ("a general slip with forward", |s| s.contains("forward ")),
        ("a cell set", |s| !Decls::of(s).sets.is_empty()),
        ("a cell set used with `in`", |s| {
            let d = Decls::of(s);
            s.lines().map(tokens).any(|t| {
                (0..t.len()).any(|i| {
                    t[i] == "in"
                        && t[i + 1..]
                            .iter()
                            .take_while(|x| **x != "}")
                            .enumerate()
                            .any(|(k, x)| d.sets.contains(*x) && (k == 0 || t[i + 1] == "{"))
                })
            })
        }),
        ("`into … -> blocked`", |s| {
            s.lines()
                .any(|l| l.starts_with("  into ") && l.ends_with("-> blocked"))
        }),
        ("`into … -> OUTCOMES`", |s| {
            s.lines()
                .any(|l| l.starts_with("  into ") && !l.ends_with("-> blocked"))
        }),
        ("`into … when`", |s| {
            s.lines()
                .any(|l| l.starts_with("  into ") && l.contains(" when "))
        }),
        ("`into` a cell set", |s| {
            let d = Decls::of(s);
            s.lines()
                .map(tokens)
                .any(|t| t.first() == Some(&"into") && t.iter().any(|x| d.sets.contains(*x)))
        }),
        ("an `into` rule that moves its object", |s| {
            let mut moved: Vec<&str> = Vec::new();
            s.lines().any(|l| {
                let t = tokens(l);
                if t.first() == Some(&"move") {
                    moved = t[1..]
                        .iter()
                        .copied()
                        .take_while(|x| *x != ":")
                        .filter(|x| *x != ",")
                        .collect();
                }
                t.first() == Some(&"into")
                    && t.windows(2).any(|w| w[1] == ":=" && moved.contains(&w[0]))
            })
        }),
        ("`limit N steps`", |s| s.contains("\nlimit ")),
    ];
    for seed in 0..SEEDS {
        let src = random_domain(seed);
        for (name, has) in markers {
            if has(&src) {
                *seen.entry(name).or_default() += 1;
            }
        }
    }
    for (name, _) in markers {
        let n = seen.get(name).copied().unwrap_or(0);
        assert!(n >= 10, "{name}: in {n} of {SEEDS} random domains");
    }
}

/// The lines of the maps of `src`.
fn map_lines(src: &str) -> impl Iterator<Item = &str> {
    let mut inside = false;
    src.lines().filter(move |l| {
        if l.starts_with("grid ") && l.ends_with('{') {
            inside = true;
            return false;
        }
        if *l == "}" {
            inside = false;
        }
        inside && l.contains(['.', '|']) && !l.trim_start().starts_with('+')
    })
}

/// The tokens of one line: names and numbers, two-character operators,
/// other characters one by one; a comment ends the line.
fn tokens(line: &str) -> Vec<&str> {
    let line = line.split('#').next().unwrap_or("");
    let b = line.as_bytes();
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start = i;
        if b[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if word(b[i]) {
            while i < b.len() && word(b[i]) {
                i += 1;
            }
        } else if i + 1 < b.len() && [":=", "!=", "<=", ">=", "==", "->"].contains(&&line[i..i + 2])
        {
            i += 2;
        } else {
            i += 1;
        }
        out.push(&line[start..i]);
    }
    out
}

/// What a domain declares: its operands and their values, its landmarks
/// and its cell sets (a letter that marks several cells).
struct Decls {
    ranges: BTreeMap<String, (i64, i64)>,
    named: BTreeMap<String, Vec<String>>,
    /// Encoded objects and cell variables.
    objects: std::collections::BTreeSet<String>,
    landmarks: std::collections::BTreeSet<String>,
    sets: std::collections::BTreeSet<String>,
}

impl Decls {
    fn of(src: &str) -> Decls {
        let mut consts: BTreeMap<&str, i64> = BTreeMap::new();
        let mut grids = Vec::new();
        let mut d = Decls {
            ranges: BTreeMap::new(),
            named: BTreeMap::new(),
            objects: Default::default(),
            landmarks: Default::default(),
            sets: Default::default(),
        };
        let map: String = map_lines(src).collect();
        for l in src.lines() {
            let t = tokens(l);
            match t.first().copied() {
                Some("const") => {
                    if let Some(Ok(v)) = l.split_once(" = ").map(|(_, x)| x.parse()) {
                        consts.insert(t[1], v);
                    }
                }
                Some("grid") => grids.push(t[1]),
                Some("object") => {
                    d.objects.insert(t[1].to_string());
                }
                Some("cell") => {
                    let last = t[t.len() - 1];
                    let letter = last.len() == 1 && last.chars().all(|c| c.is_ascii_uppercase());
                    if letter && map.matches(last).count() >= 2 {
                        d.sets.insert(t[1].to_string());
                    } else {
                        d.landmarks.insert(t[1].to_string());
                    }
                }
                Some("var") if l.contains("..") => {
                    let (_, dom) = l.split_once(" : ").expect("a domain");
                    let (lo, hi) = dom.split_once("..").expect("a range");
                    let int = |x: &str| x.parse().unwrap_or_else(|_| consts[x]);
                    d.ranges.insert(t[1].to_string(), (int(lo), int(hi)));
                }
                Some("var") => {
                    let (_, dom) = l.split_once(" : ").expect("a domain");
                    let values: Vec<String> = dom.split(" | ").map(String::from).collect();
                    if grids.contains(&values[0].as_str()) {
                        d.objects.insert(t[1].to_string());
                    } else {
                        d.named.insert(t[1].to_string(), values);
                    }
                }
                _ => {}
            }
        }
        d
    }

    fn is_range(&self, name: &str) -> bool {
        self.ranges.contains_key(name)
    }

    fn is_operand(&self, name: &str) -> bool {
        self.is_range(name) || self.named.contains_key(name) || self.objects.contains(name)
    }

    /// Whether `name` is a variable with named values, some of them
    /// landmarks' names.
    fn names_landmarks(&self, name: &str) -> bool {
        self.named
            .get(name)
            .is_some_and(|vs| vs.iter().any(|v| self.landmarks.contains(v)))
    }

    /// The values of a range or named variable, by name.
    fn values(&self, name: &str) -> Option<Vec<String>> {
        if let Some(&(lo, hi)) = self.ranges.get(name) {
            return Some((lo..=hi).map(|i| i.to_string()).collect());
        }
        self.named.get(name).cloned()
    }
}

/// The comparisons between two operands in `src`: the line, both names
/// and the operator.
fn relations(src: &str) -> impl Iterator<Item = (&str, &str, &str, &str)> {
    let d = Decls::of(src);
    let mut out = Vec::new();
    for l in src.lines() {
        let t = tokens(l);
        for w in t.windows(3) {
            if matches!(w[1], "=" | "==" | "!=" | "<" | "<=" | ">" | ">=")
                && d.is_operand(w[0])
                && d.is_operand(w[2])
            {
                out.push((l, w[0], w[1], w[2]));
            }
        }
    }
    out.into_iter()
}

/// The copies `TARGET := SOURCE` in `src`.
fn copies(src: &str) -> impl Iterator<Item = (&str, &str)> {
    let d = Decls::of(src);
    let mut out = Vec::new();
    for l in src.lines() {
        let t = tokens(l);
        for i in 1..t.len().saturating_sub(1) {
            let end = t
                .get(i + 2)
                .is_none_or(|x| matches!(*x, "," | "|" | "reward"));
            if t[i] == ":=" && d.is_operand(t[i - 1]) && d.is_operand(t[i + 1]) && end {
                out.push((t[i - 1], t[i + 1]));
            }
        }
    }
    out.into_iter()
}

/// Exact discovery runs on the random domains, and finds structure in
/// most of them: several variables, abstract states and subtasks (on seeds
/// 0..300: 273 with two variables or more, 272 with subtasks, 260 with two
/// abstract states or more).
#[test]
fn exact_discovery_reads_random_domains() {
    let (mut several, mut subtasks, mut abstract_states) = (0, 0, 0);
    let n = 300;
    for seed in 0..n {
        let cm = compile(&format!("random_{seed}.dom"), &random_domain(seed));
        let h = decompose(&cm, Choice::Exact, &Context::default())
            .unwrap_or_else(|e| panic!("seed {seed}: {e:?}"));
        several += u32::from(cm.num_vars() >= 2);
        subtasks += u32::from(!h.subtasks.is_empty());
        abstract_states += u32::from(h.abstract_states.len() >= 2);
    }
    assert!(
        several >= 2 * n as u32 / 3,
        "{several} of {n} with two variables or more"
    );
    assert!(
        subtasks >= 2 * n as u32 / 3,
        "{subtasks} of {n} with subtasks"
    );
    assert!(
        abstract_states >= 2 * n as u32 / 3,
        "{abstract_states} of {n} with two abstract states or more"
    );
}
