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

use super::evidence::{ChangedSet, Evidence, PairEvidence, LEFT};
use super::Discovery;
use crate::episode::PROGRESS_EVERY;
use crate::error::Error;
use crate::model::{rng, Compiled, Value};
use crate::numeric::{binomial_cdf, binomial_sf, derive_seed, SeedUse};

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
///
/// Per-context rows are kept only for pairs that have shown two or more
/// projected symbols: a pair with a single symbol is stationary whatever
/// the context. Rows start counting when the second symbol appears; the
/// samples before that are all of one symbol in every context, so leaving
/// them out does not bias a row against the rest.
struct Tally {
    actions: usize,
    pairs: Vec<Vec<PairEvidence>>,
    /// `symbols[i][pair]`: symbols in first-seen order.
    symbols: Vec<Vec<SmallVec<[Value; SYMBOLS]>>>,
    /// `start[i][pair]`: offset of the pair's rows in `arena[i]`, or
    /// `NO_ROWS`. A pair's rows are, for every other variable `j` in order,
    /// `radix_j * SYMBOLS` counts by (value of j, symbol).
    start: Vec<Vec<usize>>,
    arena: Vec<Vec<u32>>,
    /// `offset[i][j]`: where variable j's rows begin inside a pair's block.
    offset: Vec<Vec<usize>>,
    block: Vec<usize>,
    /// `counts[i][pair][k]`: samples of symbol slot `k`, pooled over contexts.
    counts: Vec<Vec<[u32; SYMBOLS]>>,
    /// `internal[i][pair]`: samples that changed no other variable and did
    /// not terminate, and the sum of their rewards.
    internal: Vec<Vec<(u32, f64)>>,
    /// The first variable with a pair that showed too many symbols.
    overflow: Option<usize>,
    /// Context-row counts this stream may hold (its share of the memory
    /// budget), and whether a pair was refused its rows for want of it.
    row_budget: usize,
    rows_refused: bool,
}

const NO_ROWS: usize = usize::MAX;

impl Tally {
    fn new(cm: &Compiled) -> Tally {
        let n = cm.num_vars();
        let actions = cm.num_actions();
        let per = |i: usize| cm.space.radix(i) as usize * actions;
        let mut offset = vec![vec![NO_ROWS; n]; n];
        let mut block = vec![0; n];
        for i in 0..n {
            for j in (0..n).filter(|&j| j != i) {
                offset[i][j] = block[i];
                block[i] += cm.space.radix(j) as usize * SYMBOLS;
            }
        }
        Tally {
            actions,
            pairs: (0..n)
                .map(|i| vec![PairEvidence::default(); per(i)])
                .collect(),
            symbols: (0..n).map(|i| vec![SmallVec::new(); per(i)]).collect(),
            start: (0..n).map(|i| vec![NO_ROWS; per(i)]).collect(),
            arena: vec![Vec::new(); n],
            offset,
            block,
            counts: (0..n).map(|i| vec![[0; SYMBOLS]; per(i)]).collect(),
            internal: (0..n).map(|i| vec![(0, 0.0); per(i)]).collect(),
            overflow: None,
            row_budget: usize::MAX,
            rows_refused: false,
        }
    }

    /// The rows block of pair `idx` of variable `i`, allocated on first use.
    fn rows_of(&mut self, i: usize, idx: usize) -> Option<usize> {
        if self.start[i][idx] == NO_ROWS {
            let held: usize = self.arena.iter().map(Vec::len).sum();
            if held + self.block[i] > self.row_budget {
                self.rows_refused = true;
                return None;
            }
            self.start[i][idx] = self.arena[i].len();
            let len = self.arena[i].len() + self.block[i];
            self.arena[i].resize(len, 0);
        }
        Some(self.start[i][idx])
    }

    /// Bytes of one stream's fixed per-pair tables.
    fn fixed_bytes(cm: &Compiled) -> u128 {
        let per_pair = std::mem::size_of::<PairEvidence>()
            + std::mem::size_of::<SmallVec<[Value; SYMBOLS]>>()
            + std::mem::size_of::<usize>()
            + std::mem::size_of::<[u32; SYMBOLS]>()
            + std::mem::size_of::<(u32, f64)>();
        super::exact::pair_tables(cm, per_pair)
    }

    fn observe(
        &mut self,
        values: &[Value],
        a: usize,
        next: Option<&[Value]>,
        terminal: bool,
        reward: f64,
    ) {
        let changed = match (terminal, next) {
            (true, _) | (false, None) => ChangedSet::ALL,
            (false, Some(nx)) => ChangedSet(
                values
                    .iter()
                    .zip(nx)
                    .enumerate()
                    .filter(|(_, (x, y))| x != y)
                    .fold(0u64, |b, (j, _)| b | 1 << j),
            ),
        };
        for (i, &v) in values.iter().enumerate() {
            let idx = v as usize * self.actions + a;
            let sym = next.map_or(LEFT, |nx| nx[i]);
            let ev = &mut self.pairs[i][idx];
            ev.seen = true;
            if sym != v {
                if sym != LEFT {
                    ev.add_next(sym);
                }
                ev.add_change(changed);
            }
            if changed.has_other_than(i) {
                ev.add_exit(changed);
            } else {
                let e = &mut self.internal[i][idx];
                e.0 += 1;
                e.1 += reward;
            }
            let syms = &mut self.symbols[i][idx];
            let k = match syms.iter().position(|&x| x == sym) {
                Some(k) => k,
                None if syms.len() < SYMBOLS => {
                    syms.push(sym);
                    syms.len() - 1
                }
                None => {
                    self.overflow.get_or_insert(i);
                    continue;
                }
            };
            self.counts[i][idx][k] += 1;
            if self.symbols[i][idx].len() < 2 {
                continue;
            }
            let Some(base) = self.rows_of(i, idx) else {
                continue;
            };
            let arena = &mut self.arena[i];
            for (j, &w) in values.iter().enumerate() {
                if j != i {
                    arena[base + self.offset[i][j] + w as usize * SYMBOLS + k] += 1;
                }
            }
        }
    }

    /// The rows of pair `idx` of variable `i`, one slice per other variable.
    fn rows(&self, i: usize, idx: usize) -> Vec<&[u32]> {
        let base = self.start[i][idx];
        if base == NO_ROWS {
            return Vec::new();
        }
        let n = self.offset.len();
        (0..n)
            .filter(|&j| j != i)
            .map(|j| {
                let lo = base + self.offset[i][j];
                let len = if let Some(next) = (j + 1..n).find(|&k| k != i) {
                    self.offset[i][next] - self.offset[i][j]
                } else {
                    self.block[i] - self.offset[i][j]
                };
                &self.arena[i][lo..lo + len]
            })
            .collect()
    }

    /// Fold another stream in: symbol slots are remapped by value.
    fn merge(mut self, other: Tally) -> Tally {
        self.overflow = self.overflow.or(other.overflow);
        self.rows_refused |= other.rows_refused;
        // The merged rows are the union of the streams' rows, which their
        // own shares bound already.
        self.row_budget = usize::MAX;
        for i in 0..self.pairs.len() {
            for idx in 0..self.pairs[i].len() {
                if !other.pairs[i][idx].seen {
                    continue;
                }
                self.pairs[i][idx].absorb(&other.pairs[i][idx]);
                let (n, r) = other.internal[i][idx];
                self.internal[i][idx].0 += n;
                self.internal[i][idx].1 += r;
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
                            self.overflow.get_or_insert(i);
                            usize::MAX
                        }
                    };
                }
                for (k, &c) in other.counts[i][idx].iter().enumerate() {
                    if c > 0 && map[k] != usize::MAX {
                        self.counts[i][idx][map[k]] += c;
                    }
                }
                let theirs = other.start[i][idx];
                if theirs == NO_ROWS {
                    continue;
                }
                let base = self.rows_of(i, idx).expect("no budget while merging");
                for cell in 0..self.block[i] {
                    let count = other.arena[i][theirs + cell];
                    let k = cell % SYMBOLS;
                    if count > 0 && map[k] != usize::MAX {
                        self.arena[i][base + cell - k + map[k]] += count;
                    }
                }
            }
        }
        self
    }
}

/// Whether the rows of one pair show a context dependence.
fn depends_on_context(rows: &[&[u32]], symbols: usize, opts: &SampleOptions) -> bool {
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
                let q = (q / (rest_n as f64 + 1.0)).clamp(0.0, 1.0);
                // Within three standard deviations of its expectation a
                // count is never significant at the levels used here: skip
                // the exact tail.
                let mean = n as f64 * q;
                let sd = (mean * (1.0 - q)).sqrt();
                if (kk as f64 - mean).abs() <= 3.0 * sd {
                    continue;
                }
                let upper = binomial_sf(kk, n, q);
                let lower = binomial_cdf(kk, n, q);
                if upper.min(lower) < opts.alpha {
                    return true;
                }
            }
        }
    }
    false
}

/// Explore with the sampler, then derive the evidence.
pub fn discover_sampled(cm: &Compiled, opts: &SampleOptions) -> Result<Evidence, Error> {
    discover_sampled_with_models(cm, opts, &|_| {}).map(|(ev, _)| ev)
}

/// The estimated model of one projected pair `(v, a)` of one variable,
/// pooled over every context the exploration met it in.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairModel {
    /// `(projected next value, samples)` in first-seen order; [`LEFT`] for
    /// an outcome that left the state space.
    pub next: SmallVec<[(Value, u32); 4]>,
    /// Samples of the pair (the sum of the `next` counts).
    pub samples: u32,
    /// Samples that changed no other variable and did not terminate.
    pub internal: u32,
    /// Mean reward of those internal samples (0 with none).
    pub internal_reward: f64,
}

/// The per-variable models that the exploration estimated: what po-hrl
/// builds its subtask policies from.
#[derive(Clone, Debug)]
pub struct VarModels {
    pub actions: usize,
    /// `pairs[i][v * actions + a]`.
    pub pairs: Vec<Vec<PairModel>>,
}

impl VarModels {
    /// The model of pair `(v, a)` of variable `i`.
    pub fn pair(&self, i: usize, v: Value, a: usize) -> &PairModel {
        &self.pairs[i][v as usize * self.actions + a]
    }
}

/// [`discover_sampled`], also returning the estimated per-variable models
/// (pooled next-value counts, mean internal rewards) of the same samples.
pub fn discover_sampled_with_models(
    cm: &Compiled,
    opts: &SampleOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Evidence, VarModels), Error> {
    let per_stream = opts.steps / STREAMS;
    let extra = opts.steps % STREAMS;
    // Every stream's tables are alive until the merge, and one more.
    let fixed = (STREAMS as u128 + 1) * Tally::fixed_bytes(cm);
    Error::check_memory(cm, "sampled discovery's count tables", fixed)?;
    // The streams' rows, then their union in the merge.
    let rows = (cm.memory_budget as u128 - fixed) / (2 * STREAMS as u128) / 4;
    let row_budget = usize::try_from(rows).unwrap_or(usize::MAX);
    let mut tally = (0..STREAMS)
        .into_par_iter()
        .map(|k| {
            let mut tally = Tally::new(cm);
            tally.row_budget = row_budget;
            let mut g = rng(derive_seed(opts.seed, SeedUse::Exploration, k));
            let budget = per_stream + u64::from(k < extra);
            let mut done = 0u64;
            let mut values = vec![0; cm.num_vars()];
            let mut next = vec![0; cm.num_vars()];
            while done < budget {
                let Some(mut s) = cm.sample_any(&mut g) else {
                    return Err(Error::NothingToExplore);
                };
                let mut len = 0;
                while done < budget && len < opts.episode_steps {
                    let a = g.gen_range(0..cm.num_actions());
                    cm.space.decode(s, &mut values);
                    let d = cm.sample_delta(s, &values, a, &mut g);
                    let t_next = (!d.left).then(|| cm.apply(s, &values, &d.changes));
                    if !d.left {
                        next.copy_from_slice(&values);
                        for &(j, x) in &d.changes {
                            next[j] = x;
                        }
                    }
                    tally.observe(
                        &values,
                        a,
                        (!d.left).then_some(next.as_slice()),
                        d.terminal,
                        d.reward,
                    );
                    let t = crate::model::Transition {
                        next: t_next,
                        reward: d.reward,
                        terminal: d.terminal,
                    };
                    done += 1;
                    len += 1;
                    if done.is_multiple_of(PROGRESS_EVERY) {
                        progress(PROGRESS_EVERY);
                    }
                    match (t.terminal, t.next) {
                        (false, Some(nx)) => s = nx,
                        _ => break,
                    }
                }
            }
            progress(done % PROGRESS_EVERY);
            Ok(tally)
        })
        .collect::<Result<Vec<Tally>, Error>>()?
        .into_iter()
        .reduce(Tally::merge)
        .expect("STREAMS > 0");
    if tally.rows_refused {
        return Err(Error::MemoryBudget {
            what: "sampled discovery's per-context counts".to_string(),
            needed: fixed + 2 * STREAMS as u128 * (row_budget as u128 + 1) * 4,
            budget: cm.memory_budget,
        });
    }
    if let Some(i) = tally.overflow {
        return Err(Error::TooManySymbols {
            var: cm.model.vars[i].name.clone(),
            limit: SYMBOLS,
        });
    }
    let models = VarModels {
        actions: cm.num_actions(),
        pairs: (0..tally.pairs.len())
            .map(|i| {
                (0..tally.pairs[i].len())
                    .map(|idx| {
                        let next: SmallVec<[(Value, u32); 4]> = tally.symbols[i][idx]
                            .iter()
                            .zip(&tally.counts[i][idx])
                            .filter(|&(_, &c)| c > 0)
                            .map(|(&v, &c)| (v, c))
                            .collect();
                        let (internal, sum) = tally.internal[i][idx];
                        PairModel {
                            samples: next.iter().map(|&(_, c)| c).sum(),
                            next,
                            internal,
                            internal_reward: if internal == 0 {
                                0.0
                            } else {
                                sum / internal as f64
                            },
                        }
                    })
                    .collect()
            })
            .collect(),
    };
    let mut pairs = std::mem::take(&mut tally.pairs);
    pairs.par_iter_mut().enumerate().for_each(|(i, ps)| {
        for (idx, ev) in ps.iter_mut().enumerate() {
            if ev.seen {
                let syms = tally.symbols[i][idx].len();
                ev.stationary = !depends_on_context(&tally.rows(i, idx), syms, opts);
            }
        }
    });
    let ev = Evidence {
        actions: cm.num_actions(),
        pairs,
        present: super::present_values(cm),
        how: Discovery::Sampled {
            steps: opts.steps,
            seed: opts.seed,
        },
    };
    Ok((ev, models))
}

/// The default exploration budget for `cm`: 100 steps per valid
/// state-action pair, at least 10^6 and at most 4·10^9. That is enough for
/// every bundled domain: breakfast needs between 5·10^8 and 10^9 steps to
/// see its rarest exits (a slip into the sink beside it, with the milk in
/// the fridge and the cereal eaten), and gets 1.313·10^9 (see
/// docs/benchmarks.md).
pub fn default_explore_steps(cm: &Compiled) -> u64 {
    let pairs = (super::valid_count(cm) as u64).saturating_mul(cm.num_actions() as u64);
    pairs.saturating_mul(100).clamp(1_000_000, 4_000_000_000)
}
