//! Grammar-aware: the input drives a generator of small `.dom` files
//! (`porl_testkit::fuzz::domain`), mostly valid, and each one that compiles goes
//! through every stage: export, exact and sampled decomposition, the
//! renderers, HEXQ, flat and hierarchical solves, episodes of random actions
//! and of the hierarchical policy, and both learning methods. Any panic is a
//! bug.
//!
//! `PORL_FUZZ_SHOW=1` prints each generated domain to standard error, to
//! read the domain of a crashing input, and whether it compiles.
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    porl_fuzz::one_thread();
    let mut u = Unstructured::new(data);
    let Ok(seed) = u.arbitrary::<u64>() else {
        return;
    };
    let Ok(src) = porl_testkit::fuzz::domain(&mut u) else {
        return;
    };
    // Drawn last, from what the domain left over: none in short inputs.
    let Ok(set) = porl_testkit::fuzz::overrides(&mut u) else {
        return;
    };
    let show = std::env::var_os("PORL_FUZZ_SHOW").is_some();
    if show {
        eprintln!("---- generated domain (seed {seed}, --set {set:?}) ----\n{src}----");
    }
    match porl_fuzz::front_end(&src, &set) {
        Ok(cm) => {
            if show {
                eprintln!("compiles: {} states", cm.space.len());
            }
            porl_fuzz::pipeline(&cm, seed);
        }
        Err(report) if show => eprintln!("does not compile:\n{report}"),
        Err(_) => {}
    }
});
