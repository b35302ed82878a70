//! `porl-random` writes what the library draws, and refuses what it cannot
//! read.

use std::process::{Command, Output};

use porl_testkit::{random_domain, random_domain_with, RandomOptions};

fn porl_random(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_porl-random"))
        .args(args)
        .output()
        .expect("porl-random runs")
}

#[test]
fn porl_random_writes_the_domain_of_its_seed() {
    let out = porl_random(&["42"]);
    assert!(out.status.success(), "{out:?}");
    assert_eq!(String::from_utf8(out.stdout).unwrap(), random_domain(42));

    let opts = RandomOptions {
        max_states: 64,
        min_probability: 0.05,
    };
    let out = porl_random(&["7", "--max-states", "64", "--min-probability", "0.05"]);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text, random_domain_with(7, &opts));
    assert_ne!(text, random_domain(7));
}

#[test]
fn porl_random_writes_a_file() {
    let dir = std::env::temp_dir().join(format!("porl-random-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("r.dom");
    let out = porl_random(&["-o", file.to_str().expect("UTF-8 path"), "3"]);
    assert!(out.status.success(), "{out:?}");
    assert!(out.stdout.is_empty());
    assert_eq!(
        std::fs::read_to_string(&file).expect("written"),
        random_domain(3)
    );
    std::fs::remove_dir_all(&dir).expect("removed");
}

#[test]
fn porl_random_refuses_what_it_cannot_read() {
    for (args, says) in [
        (&[][..], "a SEED is needed"),
        (&["x"][..], "`x` is not a seed"),
        (&["1", "2"][..], "one seed only"),
        (&["1", "--max-states", "8"][..], "at least 16"),
        (&["1", "--min-probability", "0.5"][..], "not a probability"),
        (&["1", "--fast"][..], "unknown option `--fast`"),
        (&["1", "-o"][..], "-o needs a value"),
    ] {
        let out = porl_random(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    let out = porl_random(&["--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("usage: porl-random SEED"));
}
