//! Discovery from samples: random exploration through the sampler, as the
//! paper does, then a significance test for stationarity.
//!
//! **Exploration.** Episodes start in a uniformly random valid, non-terminal
//! state and take uniformly random actions until they terminate or reach
//! [`SampleOptions::episode_steps`]. The walk is split over a fixed number of
//! streams, each with its own generator seeded from `--seed`, so the result
//! does not depend on how many threads run them.
//!
//! **Stationarity test.** For a pair `(v, a)` of variable `i` and every other
//! variable `j`, the samples are split by the value `w` of `s^j` (the
//! context). A row `w` with at least [`SampleOptions::min_count`] samples is
//! compared, symbol by symbol, with the pooled rest of the rows: with `k` of
//! its `n` samples on a symbol whose rate in the rest is `q` (with a half
//! count added to both, so an unseen symbol is never a certainty), the exact
//! binomial tail `P(X >= k)` or `P(X <= k)` under `Binomial(n, q)` is
//! computed. The pair is not stationary when any tail falls below
//! [`SampleOptions::alpha`]. With a deterministic domain a single row whose
//! only symbol never occurs elsewhere fails the test after a handful of
//! samples.
//!
//! Exits and edges come from the sampled outcomes exactly as in the exact
//! path.

use rand::Rng;
use rayon::prelude::*;
use smallvec::SmallVec;
use statrs::distribution::{Binomial, DiscreteCDF};

use super::evidence::{ChangedSet, Evidence, PairEvidence, LEFT};
use super::Discovery;
use crate::model::{rng, Compiled, State, Value};

/// Settings of the sampled discovery.
#[derive(Clone, Copy, Debug)]
pub struct SampleOptions {
    /// Total primitive steps of exploration.
    pub steps: u64,
    pub seed: u64,
    /// Longest exploration episode before a restart.
    pub episode_steps: u64,
    /// Smallest row count the stationarity test reads.
    pub min_count: u32,
    /// Significance level of each binomial tail test.
    pub alpha: f64,
}

impl SampleOptions {
    /// The defaults, for a budget of `steps`.
    pub fn new(steps: u64, seed: u64) -> SampleOptions {
        SampleOptions {
            steps,
            seed,
            episode_steps: 1000,
            min_count: 10,
            alpha: 1e-9,
        }
    }
}

/// Most distinct projected symbols one pair may show under sampling.
const SYMBOLS: usize = 8;

/// Independent exploration streams (fixed, so results do not depend on the
/// number of threads).
const STREAMS: u64 = 8;

/// Counts of one stream.
struct Tally {
    actions: usize,
    pairs: Vec<Vec<PairEvidence>>,
    /// `symbols[i][pair]`: symbols in first-seen order.
    symbols: Vec<Vec<SmallVec<[Value; SYMBOLS]>>>,
    /// `rows[i][pair][j]`: counts by (value of j, symbol), `radix_j * SYMBOLS`.
    rows: Vec<Vec<Vec<Vec<u32>>>>,
    overflow: bool,
}

impl Tally {
    fn new(cm: &Compiled) -> Tally {
        let n = cm.num_vars();
        let actions = cm.num_actions();
        let pairs = (0..n)
            .map(|i| vec![PairEvidence::default(); cm.space.radix(i) as usize * actions])
            .collect();
        let symbols = (0..n)
            .map(|i| vec![SmallVec::new(); cm.space.radix(i) as usize * actions])
            .collect();
        let rows = (0..n)
            .map(|i| vec![Vec::new(); cm.space.radix(i) as usize * actions])
            .collect();
        Tally {
            actions,
            pairs,
            symbols,
            rows,
            overflow: false,
        }
    }

    fn observe(&mut self, cm: &Compiled, s: State, a: usize, next: Option<State>, terminal: bool) {
        let n = cm.num_vars();
        let changed = match (terminal, next) {
            (true, _) | (false, None) => ChangedSet::ALL,
            (false, Some(nx)) => {
                let mut bits = 0u64;
                for j in 0..n {
                    if cm.space.get(nx, j) != cm.space.get(s, j) {
                        bits |= 1 << j;
                    }
                }
                ChangedSet(bits)
            }
        };
        for i in 0..n {
            let v = cm.space.get(s, i);
            let idx = v as usize * self.actions + a;
            let sym = next.map_or(LEFT, |nx| cm.space.get(nx, i));
            let ev = &mut self.pairs[i][idx];
            ev.seen = true;
            if sym != v && sym != LEFT {
                ev.add_next(sym);
            }
            if changed.has_other_than(i) {
                ev.add_exit(changed);
            }
            if sym != v {
                ev.add_change(changed);
            }
            let syms = &mut self.symbols[i][idx];
            let k = match syms.iter().position(|&x| x == sym) {
                Some(k) => k,
                None if syms.len() < SYMBOLS => {
                    syms.push(sym);
                    syms.len() - 1
                }
                None => {
                    self.overflow = true;
                    continue;
                }
            };
            let rows = &mut self.rows[i][idx];
            if rows.is_empty() {
                *rows = (0..n)
                    .map(|j| {
                        if j == i {
                            Vec::new()
                        } else {
                            vec![0; cm.space.radix(j) as usize * SYMBOLS]
                        }
                    })
                    .collect();
            }
            for (j, row) in rows.iter_mut().enumerate() {
                if j != i {
                    row[cm.space.get(s, j) as usize * SYMBOLS + k] += 1;
                }
            }
        }
    }

    /// Fold another stream in: symbol slots are remapped by value.
    fn merge(mut self, other: Tally) -> Tally {
        self.overflow |= other.overflow;
        for i in 0..self.pairs.len() {
            for idx in 0..self.pairs[i].len() {
                if !other.pairs[i][idx].seen {
                    continue;
                }
                self.pairs[i][idx].absorb(&other.pairs[i][idx]);
                let mut map = [usize::MAX; SYMBOLS];
                for (k, &sym) in other.symbols[i][idx].iter().enumerate() {
                    let syms = &mut self.symbols[i][idx];
                    map[k] = match syms.iter().position(|&x| x == sym) {
                        Some(m) => m,
                        None if syms.len() < SYMBOLS => {
                            syms.push(sym);
                            syms.len() - 1
                        }
                        None => {
                            self.overflow = true;
                            usize::MAX
                        }
                    };
                }
                if self.rows[i][idx].is_empty() {
                    self.rows[i][idx] = other.rows[i][idx]
                        .iter()
                        .map(|r| vec![0; r.len()])
                        .collect();
                }
                for (j, theirs) in other.rows[i][idx].iter().enumerate() {
                    let mine = &mut self.rows[i][idx][j];
                    for (cell, &count) in theirs.iter().enumerate() {
                        let (w, k) = (cell / SYMBOLS, cell % SYMBOLS);
                        if count > 0 && map[k] != usize::MAX {
                            mine[w * SYMBOLS + map[k]] += count;
                        }
                    }
                }
            }
        }
        self
    }
}

/// Whether the rows of one pair show a context dependence.
fn depends_on_context(rows: &[Vec<u32>], symbols: usize, opts: &SampleOptions) -> bool {
    for row in rows.iter().filter(|r| !r.is_empty()) {
        let mut total = [0u64; SYMBOLS];
        for (cell, &c) in row.iter().enumerate() {
            total[cell % SYMBOLS] += c as u64;
        }
        let grand: u64 = total.iter().sum();
        for w in 0..row.len() / SYMBOLS {
            let counts = &row[w * SYMBOLS..(w + 1) * SYMBOLS];
            let n: u64 = counts.iter().map(|&c| c as u64).sum();
            if n < opts.min_count as u64 {
                continue;
            }
            let rest_n = grand - n;
            for k in 0..symbols {
                let kk = counts[k] as u64;
                let q = (total[k] - kk) as f64 + 0.5;
                let q = q / (rest_n as f64 + 1.0);
                let Ok(b) = Binomial::new(q.clamp(0.0, 1.0), n) else {
                    continue;
                };
                let upper = if kk == 0 { 1.0 } else { b.sf(kk - 1) };
                let lower = b.cdf(kk);
                if upper.min(lower) < opts.alpha {
                    return true;
                }
            }
        }
    }
    false
}

/// Explore with the sampler, then derive the evidence.
pub fn discover_sampled(cm: &Compiled, opts: &SampleOptions) -> Result<Evidence, String> {
    let per_stream = opts.steps / STREAMS;
    let extra = opts.steps % STREAMS;
    let tally = (0..STREAMS)
        .into_par_iter()
        .map(|k| {
            let mut tally = Tally::new(cm);
            let mut g = rng(opts.seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(k + 1)));
            let budget = per_stream + u64::from(k < extra);
            let mut done = 0u64;
            while done < budget {
                let Some(mut s) = cm.sample_any(&mut g) else {
                    return Err("no valid non-terminal state to explore from".to_string());
                };
                let mut len = 0;
                while done < budget && len < opts.episode_steps {
                    let a = g.gen_range(0..cm.num_actions());
                    let t = cm.step(s, a, &mut g);
                    tally.observe(cm, s, a, t.next, t.terminal);
                    done += 1;
                    len += 1;
                    match (t.terminal, t.next) {
                        (false, Some(nx)) => s = nx,
                        _ => break,
                    }
                }
            }
            Ok(tally)
        })
        .collect::<Result<Vec<Tally>, String>>()?
        .into_iter()
        .reduce(Tally::merge)
        .ok_or_else(|| "no exploration streams".to_string())?;
    if tally.overflow {
        return Err(format!(
            "a projected pair showed more than {SYMBOLS} distinct next values; sampled discovery cannot test it"
        ));
    }
    let mut pairs = tally.pairs;
    pairs.par_iter_mut().enumerate().for_each(|(i, ps)| {
        for (idx, ev) in ps.iter_mut().enumerate() {
            if ev.seen {
                let syms = tally.symbols[i][idx].len();
                ev.stationary = !depends_on_context(&tally.rows[i][idx], syms, opts);
            }
        }
    });
    Ok(Evidence {
        actions: cm.num_actions(),
        pairs,
        present: super::present_values(cm),
        how: Discovery::Sampled {
            steps: opts.steps,
            seed: opts.seed,
        },
    })
}

/// The default exploration budget for `cm`: enough that every projected
/// exit of the bundled domains is seen (see docs/benchmarks.md).
pub fn default_explore_steps(cm: &Compiled) -> u64 {
    let pairs = (super::valid_count(cm) as u64).saturating_mul(cm.num_actions() as u64);
    pairs.saturating_mul(500).clamp(1_000_000, 4_000_000_000)
}
