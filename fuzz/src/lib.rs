//! What the fuzz targets share: drawing a report as the CLI does, and the
//! pipeline that sends a domain through every stage of porl. The
//! grammar-aware generator of small `.dom` files that drives the `pipeline`
//! target is `porl_testkit::fuzz` (feature `arbitrary`).

use std::sync::Once;

use porl::decompose::{decompose, Choice, SampleOptions};
use porl::episode::{Limits, RandomController};
use porl::learn::{Init, LearnOptions, Method};
use porl::model::Compiled;
use porl::solve::{solve_flat, solve_hierarchical, SolveOptions};

/// Draw `report` with miette's graphical handler, as `porl` prints it.
pub fn render_report(report: &dyn miette::Diagnostic) -> String {
    let mut out = String::new();
    miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .render_report(&mut out, report)
        .expect("rendering into a String cannot fail");
    out
}

/// Parse, check and compile `src` as `porl compile` does, drawing the
/// errors or warnings it reports: the model, or the drawn errors.
pub fn front_end(src: &str, overrides: &[(String, f64)]) -> std::result::Result<Compiled, String> {
    match porl::compile("fuzz.dom", src, overrides) {
        Ok(cm) => {
            if let Some(w) = &cm.warnings {
                render_report(w);
            }
            Ok(cm)
        }
        Err(report) => Err(render_report(&report)),
    }
}

/// `porl fmt` on `src`: a file that parses is formatted (the formatter's own
/// check of its output never fails), and the formatted text formats to
/// itself.
pub fn formatter(src: &str) {
    match porl::format::format("fuzz.dom", src) {
        Ok(out) => match porl::format::format("fuzz.dom", &out) {
            Ok(again) => assert!(again == out, "formatting is not idempotent:\n{out}"),
            Err(report) => panic!("the formatted text fails:\n{}", render_report(&report)),
        },
        Err(report) => {
            let refused = report
                .errors()
                .iter()
                .any(|e| matches!(e, porl::diagnostics::Error::FormatFailed { .. }));
            assert!(!refused, "{}", render_report(&report));
        }
    }
}

/// rayon's global pool with one thread: a fuzzer process uses one core.
pub fn one_thread() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Fails only if the pool already exists, which is fine.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build_global();
    });
}

/// The state limit of every stage: far above what the generator builds.
const LIMIT: u64 = 100_000;

/// The run context of every stage: the state limit, a memory budget of
/// 1 GiB, no progress.
fn ctx() -> porl::Context<'static> {
    porl::Context::unlimited()
        .with_max_states(LIMIT)
        .with_max_memory(1 << 30)
}

/// Every stage after the front end, on a compiled model. Errors are
/// answers; only a panic (or a sanitizer report, a timeout, an
/// out-of-memory) is a finding. `seed` varies the random streams.
pub fn pipeline(cm: &Compiled, seed: u64) {
    let show = std::env::var_os("PORL_FUZZ_SHOW").is_some();
    let mut t = std::time::Instant::now();
    let mut lap = |stage: &str| {
        if show {
            eprintln!("  {stage}: {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
        }
        t = std::time::Instant::now();
    };
    let size = cm.space.len();
    assert!(size > 0, "a compiled domain has at least one state");
    if size > LIMIT as u128 {
        // The generator never builds one; `decompose` would refuse it.
        return;
    }

    // export: valid JSON, whatever the model.
    let mut json = Vec::new();
    let ctx = ctx();
    if porl::export::write_flat_json(cm, &mut json, &ctx).is_ok() {
        serde_json::from_slice::<serde_json::Value>(&json).expect("the export is valid JSON");
    }

    lap("export");
    let opts = SolveOptions {
        tolerance: 1e-6,
        max_sweeps: 100,
        policy: true,
        precision: Some(1e-6),
    };

    // decompose: exact, then sampled on a tiny budget.
    let exact = decompose(cm, Choice::Exact, &ctx);
    lap("decompose exact");
    let sampled = decompose(cm, Choice::Sample(SampleOptions::new(2_000, seed)), &ctx);
    lap("decompose sampled");
    for h in [&exact, &sampled].into_iter().flatten() {
        let hexq = porl::baseline::hexq::hexq(cm, &h.projections, &ctx).ok();
        porl::render::render_text(cm, h, hexq.as_ref());
        porl::render::render_dot(cm, h);
        let j = porl::render::render_json(cm, h, hexq.as_ref());
        serde_json::from_str::<serde_json::Value>(&j).expect("the hierarchy JSON is valid");
        for m in h.abstract_states.iter().flat_map(|a| &a.actions) {
            porl::render::render_mta(cm, m);
        }
    }

    lap("hexq and render");
    // solve: flat, and hierarchical on the exact hierarchy, as `porl solve`.
    let start = cm.start_states(&ctx);
    if let Ok(fs) = solve_flat(cm, &opts, &ctx) {
        if let Ok(start) = &start {
            fs.mean_value(cm, start);
            for &(s, _) in start.iter().take(8) {
                fs.greedy(s);
                fs.value_of(cm, s);
            }
        }
    }
    lap("solve flat");
    if let Ok(h) = &exact {
        if let Ok(hs) = solve_hierarchical(cm, h, &opts, &ctx) {
            if let Ok(start) = &start {
                hs.policy.mean_value(cm, h, start);
            }
            hs.policy.entries(cm.num_actions());
            let mut g = porl::model::rng(seed);
            let _ = porl::solve::policy::evaluate(cm, h, &hs.policy, (5, 100), &mut g, &ctx);
        }
    }

    lap("solve hierarchical, evaluate");
    // simulate: random actions.
    let mut g = porl::model::rng(seed);
    let _ = porl::episode::run(
        cm,
        &mut RandomController,
        &mut g,
        Limits::steps(300, 100),
        |_| {},
        &ctx,
    );

    lap("simulate");
    // learn: every method, a few thousand steps.
    let lo = LearnOptions {
        steps: 3_000,
        epsilon: 0.1,
        episode_cap: 200,
        explore_steps: 1_000,
        root_alpha: 0.1,
        strict_subtasks: seed % 2 == 1,
        max_records: 1 << 20,
    };
    let flat = |init| Method::Flat { alpha: 0.1, init };
    let sweep = Method::Sweep { backups: 3 };
    for method in [flat(Init::Zero), flat(Init::Bound), sweep, Method::PoHrl] {
        let _ = porl::learn::run(cm, method, 0, seed, &lo, &ctx);
        lap(&format!("learn {method}"));
    }
}
