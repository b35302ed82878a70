//! Discovery from samples: exploration through the sampler, as the paper
//! does, then a test of homogeneity for stationarity.
//!
//! **Exploration.** One stream, seeded from `--seed`. Every primitive step
//! is a call of the sampler from a state the explorer stands in, and every
//! one counts against [`SampleOptions::steps`] (spec §10: exploration is
//! experience). The explorer never reads the model's probabilities; it
//! uses the simulator's reset to a chosen valid state, the factored state
//! and what it has sampled. Episodes last at most
//! [`SampleOptions::episode_steps`] steps and start either in a uniformly
//! random valid, non-terminal state (the sampler's reset) or, a quarter of
//! the time once there are any, in a state that a rare outcome led to.
//! Episodes are short (50 steps by default, 1,000 before) so that the
//! contexts the walk itself seldom reaches (a value only the reset gives)
//! still get samples: with 1,000 steps a fifth of the random small domains
//! of `tests/sampled_agreement.rs` missed a context dependence. Four rules
//! direct the walk:
//!
//! - **Untried actions first.** While the state space is small enough to
//!   keep one bit per (state, action) ([`TRIED_STATES`]), the walk takes an
//!   action it has never taken in the current state when there is one, and a
//!   uniformly random action otherwise; an episode ends early when it
//!   reaches a state where every action was tried. The steps thus go to
//!   untried (state, action) pairs until nearly all were tried once, and
//!   after that to uniformly random states.
//! - **Rare outcomes.** An outcome is rare when it gives a pair `(v, a)` of
//!   some variable a projected value or a changed set it had not shown in its
//!   first [`SampleOptions::rare_after`] samples (breakfast: `eat`
//!   succeeding, a move that ends the episode). The state it happened in is
//!   queued for a *revisit*: the explorer returns to it and takes every action
//!   there [`SampleOptions::revisits`] times. The state it led to joins the
//!   restart archive.
//! - **Probes around new exits.** When the rare outcome is a new exit set of
//!   some pair, every valid, non-terminal state that differs in one variable
//!   from the state it happened in, or from the state it led to (terminal or
//!   not), is queued for a *probe*: each action [`SampleOptions::probes`]
//!   times. Breakfast: the bowl slipping into the sink with the milk in the
//!   fridge puts the milk beside the fridge, and the bowl on the sink's
//!   other side, in the queue.
//! - Revisits and probes take at most half of the steps so far.
//!
//! **Stationarity test.** For each pair `(v, a)` of variable `i` that has
//! shown two or more projected values, and for each *context family* — each
//! other variable alone, each two other variables jointly, and all the other
//! variables jointly (the full context) — the samples form a contingency
//! table: rows are the family's context values, columns the projected values.
//! A family with more than [`JOINT_ROWS`] rows is left out (breakfast: the
//! joint bowl–milk context of a cereal pair), so a dependence that only a
//! left-out family shows is missed and counted as a disagreement.
//!
//! The test of homogeneity treats every row as an estimate. It is a
//! sequential likelihood-ratio test in the form of universal inference
//! (Wasserman, Ramdas and Balakrishnan, 2020): as the samples arrive, each is
//! predicted from its own row's counts so far, shrunk towards the pooled
//! counts, `q(x) = (n_rx + β p̄(x)) / (n_r + β)` with `p̄(x) = (N_x + γ) /
//! (N + Kγ)`, `K` the variable's values plus "left the space", `γ = 1/(2K)`,
//! and the product of these predictions is averaged over `β ∈ {1, 8, 64,
//! 512}`. Dividing by the likelihood of all the samples under the single
//! best common distribution (the pooled frequencies) gives a statistic `E`
//! with `P(E ≥ 1/α') ≤ α'` whenever the pair is stationary, at every sample
//! count, however the contexts were visited, and at whatever step the
//! exploration stops (Ville's inequality): no minimum count and no
//! asymptotic distribution are needed, and the directed exploration above
//! does not invalidate it. The counts start when a pair first shows its
//! second value (before that every row holds one value).
//!
//! **Error control.** The pair is not stationary when `E ≥ m/α` for some
//! family, `m` being the number of (pair, family) tests the run could make
//! (every pair of every variable times its families) and `α` =
//! [`SampleOptions::alpha`]: by Bonferroni, the chance that a run calls any
//! stationary pair non-stationary is at most `α` (family-wise). The price is
//! power: a row needs several samples that the pooled counts make unlikely
//! (breakfast's `eat` needs about ten successes beside the thousands of
//! failures, which the revisits supply).
//!
//! Exits and edges come from the sampled outcomes exactly as in the exact
//! path.

use std::collections::VecDeque;

use rand::Rng;
use smallvec::SmallVec;

use super::evidence::{ChangedSet, Evidence, PairEvidence, LEFT};
use super::Discovery;
use crate::context::Context;
use crate::episode::PROGRESS_EVERY;
use crate::error::Error;
use crate::model::{rng, Compiled, Rng as ModelRng, State, Value};
use crate::numeric::{derive_seed, SeedUse};

/// Settings of the sampled discovery.
#[derive(Clone, Copy, Debug)]
pub struct SampleOptions {
    /// Total primitive steps of exploration, revisits included.
    pub steps: u64,
    pub seed: u64,
    /// Longest exploration episode before a restart (at least one step).
    pub episode_steps: u64,
    /// Family-wise error bound: the chance that one run calls any
    /// stationary pair non-stationary.
    pub alpha: f64,
    /// How many times a revisit takes each action.
    pub revisits: u32,
    /// Samples a pair must have had before a new outcome of it is rare.
    pub rare_after: u32,
    /// How many times a probe takes each action.
    pub probes: u32,
}

impl SampleOptions {
    /// The defaults, for a budget of `steps`.
    pub fn new(steps: u64, seed: u64) -> SampleOptions {
        SampleOptions {
            steps,
            seed,
            episode_steps: 50,
            alpha: 1e-3,
            revisits: 100,
            rare_after: 64,
            probes: 2,
        }
    }
}

/// Most distinct projected symbols one pair may show under sampling.
const SYMBOLS: usize = 8;

/// The largest context family the test reads, in rows.
pub const JOINT_ROWS: usize = 4096;

/// The largest state space whose (state, action) pairs the explorer marks
/// as tried.
pub const TRIED_STATES: u128 = 1 << 23;

/// Shrinkage weights of a row's prediction towards the pooled counts.
const BETAS: [f64; 4] = [1.0, 8.0, 64.0, 512.0];

/// Most states waiting for a revisit or a probe, and most restart states
/// kept.
const QUEUE_MAX: usize = 1 << 16;
const ARCHIVE_MAX: usize = 4096;

/// One context family of variable `i`: the other variables it reads.
#[derive(Clone, Debug)]
struct Family {
    /// `(variable, stride)`: the row is `Σ value · stride`.
    vars: SmallVec<[(usize, usize); 4]>,
    rows: usize,
    /// Where its rows begin inside a pair's block of cells.
    offset: usize,
}

/// The context families of variable `i` (see the module documentation).
fn families(cm: &Compiled, i: usize) -> Vec<Family> {
    let others: Vec<usize> = (0..cm.num_vars()).filter(|&j| j != i).collect();
    let mut sets: Vec<Vec<usize>> = others.iter().map(|&j| vec![j]).collect();
    if others.len() >= 2 {
        for (x, &j) in others.iter().enumerate() {
            for &k in &others[x + 1..] {
                sets.push(vec![j, k]);
            }
        }
    }
    if others.len() >= 3 {
        sets.push(others.clone());
    }
    let mut offset = 0;
    let mut out = Vec::new();
    for set in sets {
        let mut rows = 1usize;
        let mut vars = SmallVec::new();
        let mut fits = true;
        for &j in set.iter().rev() {
            vars.push((j, rows));
            match rows.checked_mul(cm.space.radix(j) as usize) {
                Some(r) if r <= JOINT_ROWS => rows = r,
                _ => {
                    fits = false;
                    break;
                }
            }
        }
        if fits {
            out.push(Family { vars, rows, offset });
            offset += rows * SYMBOLS;
        }
    }
    out
}

const NO_SLOT: u32 = u32::MAX;

/// The counts of the exploration.
///
/// Per-context rows are kept only for pairs that have shown two or more
/// projected symbols: a pair with a single symbol is stationary whatever the
/// context.
struct Tally {
    actions: usize,
    pairs: Vec<Vec<PairEvidence>>,
    /// `symbols[i][pair]`: symbols in first-seen order.
    symbols: Vec<Vec<SmallVec<[Value; SYMBOLS]>>>,
    /// `counts[i][pair][k]`: samples of symbol slot `k`, pooled over contexts.
    counts: Vec<Vec<[u32; SYMBOLS]>>,
    /// `internal[i][pair]`: samples that changed no other variable and did
    /// not terminate, and the sum of their rewards.
    internal: Vec<Vec<(u32, f64)>>,
    fams: Vec<Vec<Family>>,
    /// Cells of one pair's rows, per variable.
    block: Vec<usize>,
    /// `slot[i][pair]`: the pair's index into `rows`, `since` and `evidence`
    /// of variable `i`, or `NO_SLOT`.
    slot: Vec<Vec<u32>>,
    rows: Vec<Vec<u32>>,
    /// Pooled counts of the predicted samples (every sample after the one
    /// that opened the rows).
    since: Vec<Vec<[u32; SYMBOLS]>>,
    /// Log-predictions so far, `BETAS.len()` per family.
    evidence: Vec<Vec<f64>>,
    /// The first variable with a pair that showed too many symbols.
    overflow: Option<usize>,
    /// Bytes the rows may take, bytes they take, and whether a pair was
    /// refused its rows for want of room.
    row_budget: u128,
    row_bytes: u128,
    rows_refused: bool,
}

impl Tally {
    fn new(cm: &Compiled, row_budget: u128) -> Tally {
        let n = cm.num_vars();
        let actions = cm.num_actions();
        let per = |i: usize| cm.space.radix(i) as usize * actions;
        let fams: Vec<Vec<Family>> = (0..n).map(|i| families(cm, i)).collect();
        let block = fams
            .iter()
            .map(|f| f.iter().map(|f| f.rows * SYMBOLS).sum())
            .collect();
        Tally {
            actions,
            pairs: (0..n)
                .map(|i| vec![PairEvidence::default(); per(i)])
                .collect(),
            symbols: (0..n).map(|i| vec![SmallVec::new(); per(i)]).collect(),
            counts: (0..n).map(|i| vec![[0; SYMBOLS]; per(i)]).collect(),
            internal: (0..n).map(|i| vec![(0, 0.0); per(i)]).collect(),
            fams,
            block,
            slot: (0..n).map(|i| vec![NO_SLOT; per(i)]).collect(),
            rows: vec![Vec::new(); n],
            since: vec![Vec::new(); n],
            evidence: vec![Vec::new(); n],
            overflow: None,
            row_budget,
            row_bytes: 0,
            rows_refused: false,
        }
    }

    /// The (state, action) tests one run could make: every pair of every
    /// variable, times its families.
    fn tests(&self) -> u64 {
        (0..self.pairs.len())
            .map(|i| (self.pairs[i].len() * self.fams[i].len()) as u64)
            .sum::<u64>()
            .max(1)
    }

    /// The slot of pair `idx` of variable `i`, allocated on first use.
    fn slot_of(&mut self, i: usize, idx: usize) -> Option<usize> {
        if self.slot[i][idx] == NO_SLOT {
            let nf = self.fams[i].len();
            let bytes = (self.block[i] * 4 + nf * BETAS.len() * 8 + SYMBOLS * 4) as u128;
            if self.row_bytes + bytes > self.row_budget {
                self.rows_refused = true;
                return None;
            }
            self.row_bytes += bytes;
            let k = self.since[i].len();
            self.slot[i][idx] = k as u32;
            self.since[i].push([0; SYMBOLS]);
            let len = self.rows[i].len() + self.block[i];
            self.rows[i].resize(len, 0);
            let len = self.evidence[i].len() + nf * BETAS.len();
            self.evidence[i].resize(len, 0.0);
        }
        Some(self.slot[i][idx] as usize)
    }

    /// Bytes of the fixed per-pair tables.
    fn fixed_bytes(cm: &Compiled) -> u128 {
        let per_pair = std::mem::size_of::<PairEvidence>()
            + std::mem::size_of::<SmallVec<[Value; SYMBOLS]>>()
            + std::mem::size_of::<u32>()
            + std::mem::size_of::<[u32; SYMBOLS]>()
            + std::mem::size_of::<(u32, f64)>();
        super::exact::pair_tables(cm, per_pair)
    }

    /// Count one sample; whether it was rare, and whether it was rare by a
    /// new exit set (see the module docs).
    fn observe(
        &mut self,
        values: &[Value],
        a: usize,
        next: Option<&[Value]>,
        terminal: bool,
        reward: f64,
        rare_after: u32,
    ) -> (bool, bool) {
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
        let mut rare = false;
        let mut rare_exit = false;
        for (i, &v) in values.iter().enumerate() {
            let idx = v as usize * self.actions + a;
            let sym = next.map_or(LEFT, |nx| nx[i]);
            let before: u32 = self.counts[i][idx].iter().sum();
            let ev = &mut self.pairs[i][idx];
            ev.seen = true;
            let mut novel = false;
            if sym != v {
                if sym != LEFT && !ev.next.contains(&sym) {
                    ev.add_next(sym);
                    novel = true;
                }
                if !ev.change_sets.contains(&changed) {
                    ev.add_change(changed);
                    novel = true;
                }
            }
            if changed.has_other_than(i) {
                if !ev.exit_sets.contains(&changed) {
                    ev.add_exit(changed);
                    novel = true;
                    rare_exit |= before >= rare_after;
                }
            } else {
                let e = &mut self.internal[i][idx];
                e.0 += 1;
                e.1 += reward;
            }
            let syms = &mut self.symbols[i][idx];
            let k = match syms.iter().position(|&x| x == sym) {
                Some(k) => k,
                None if syms.len() < SYMBOLS => {
                    novel = true;
                    syms.push(sym);
                    syms.len() - 1
                }
                None => {
                    self.overflow.get_or_insert(i);
                    continue;
                }
            };
            rare |= novel && before >= rare_after;
            self.counts[i][idx][k] += 1;
            if self.symbols[i][idx].len() < 2 {
                continue;
            }
            // The sample that opens the rows is chosen by its own value (the
            // pair's first second symbol): it joins the rows as a past count
            // but is neither predicted nor part of the null likelihood.
            let opens = self.slot[i][idx] == NO_SLOT;
            let Some(slot) = self.slot_of(i, idx) else {
                continue;
            };
            self.count_rows(i, slot, values, k, !opens);
        }
        (rare, rare_exit)
    }

    /// Predict symbol slot `k` in each family's row (when `predict`), then
    /// count it.
    fn count_rows(&mut self, i: usize, slot: usize, values: &[Value], k: usize, predict: bool) {
        let alphabet = self.pairs[i].len() / self.actions + 1;
        let gamma = 0.5 / alphabet as f64;
        let since = &mut self.since[i][slot];
        let pooled: u32 = since.iter().sum();
        let pbar = (since[k] as f64 + gamma) / (pooled as f64 + alphabet as f64 * gamma);
        let base = slot * self.block[i];
        let nf = self.fams[i].len();
        let evidence =
            &mut self.evidence[i][slot * nf * BETAS.len()..(slot + 1) * nf * BETAS.len()];
        for (f, fam) in self.fams[i].iter().enumerate() {
            let row: usize = fam
                .vars
                .iter()
                .map(|&(j, stride)| values[j] as usize * stride)
                .sum();
            let at = base + fam.offset + row * SYMBOLS;
            let cells = &mut self.rows[i][at..at + SYMBOLS];
            let n: u32 = cells.iter().sum();
            let c = cells[k] as f64;
            if predict {
                for (e, &beta) in evidence[f * BETAS.len()..].iter_mut().zip(&BETAS) {
                    *e += ((c + beta * pbar) / (n as f64 + beta)).ln();
                }
            }
            cells[k] += 1;
        }
        if predict {
            since[k] += 1;
        }
    }

    /// Whether pair `idx` of variable `i` shows a context dependence at
    /// the threshold `ln(m/α)`.
    fn depends_on_context(&self, i: usize, idx: usize, threshold: f64) -> bool {
        let slot = self.slot[i][idx];
        if slot == NO_SLOT {
            return false;
        }
        let slot = slot as usize;
        let since = &self.since[i][slot];
        let pooled: f64 = since.iter().map(|&c| c as f64).sum();
        let null: f64 = since
            .iter()
            .filter(|&&c| c > 0)
            .map(|&c| c as f64 * (c as f64 / pooled).ln())
            .sum();
        let nf = self.fams[i].len();
        let evidence = &self.evidence[i][slot * nf * BETAS.len()..(slot + 1) * nf * BETAS.len()];
        evidence
            .chunks(BETAS.len())
            .any(|logs| log_mean_exp(logs) - null >= threshold)
    }
}

/// `ln(mean(exp(x)))`, without overflow.
fn log_mean_exp(xs: &[f64]) -> f64 {
    let m = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let s: f64 = xs.iter().map(|&x| (x - m).exp()).sum();
    m + (s / xs.len() as f64).ln()
}

/// The explorer: the tally, the tried marks, the revisit queue and the
/// restart archive.
struct Explorer<'a> {
    cm: &'a Compiled,
    opts: &'a SampleOptions,
    tally: Tally,
    /// `tried[s]`: bit `a` set once action `a` was taken in state `s`.
    tried: Option<Vec<u64>>,
    /// States to revisit or probe, each with how often to take each action.
    queue: VecDeque<(State, u32)>,
    archive: Vec<State>,
    values: Vec<Value>,
    next: Vec<Value>,
    done: u64,
}

impl Explorer<'_> {
    /// Queue a probe of every valid, non-terminal state that differs from
    /// `s` in one variable.
    fn probe_around(&mut self, s: State) {
        let space = &self.cm.space;
        for j in 0..self.cm.num_vars() {
            let here = space.get(s, j);
            for w in 0..space.radix(j) as Value {
                if self.queue.len() >= QUEUE_MAX {
                    return;
                }
                let t = space.set(s, j, w);
                if w != here && self.cm.is_valid(t) && !self.cm.is_terminal(t) {
                    self.queue.push_back((t, self.opts.probes));
                }
            }
        }
    }

    /// Whether every action was tried in `s` (never, without tried marks).
    fn all_tried(&self, s: State) -> bool {
        let na = self.cm.num_actions();
        let all = if na == 64 { u64::MAX } else { (1u64 << na) - 1 };
        self.tried
            .as_ref()
            .is_some_and(|tried| tried[s as usize] & all == all)
    }

    /// The action to take in `s`: an untried one when known, else uniform.
    fn pick(&self, s: State, g: &mut ModelRng) -> usize {
        let na = self.cm.num_actions();
        if let Some(tried) = &self.tried {
            let all = if na == 64 { u64::MAX } else { (1u64 << na) - 1 };
            let mut open = all & !tried[s as usize];
            let count = open.count_ones();
            if count > 0 {
                for _ in 0..g.gen_range(0..count) {
                    open &= open - 1;
                }
                return open.trailing_zeros() as usize;
            }
        }
        g.gen_range(0..na)
    }

    /// One primitive step of `a` from non-terminal `s`, counted; the next
    /// state when the episode goes on.
    fn step(&mut self, s: State, a: usize, g: &mut ModelRng) -> Option<State> {
        let cm = self.cm;
        cm.space.decode(s, &mut self.values);
        let d = cm.sample_delta(s, &self.values, a, g);
        let t_next = (!d.left).then(|| cm.apply(s, &self.values, &d.changes));
        if !d.left {
            self.next.copy_from_slice(&self.values);
            for &(j, x) in &d.changes {
                self.next[j] = x;
            }
        }
        let (rare, rare_exit) = self.tally.observe(
            &self.values,
            a,
            (!d.left).then_some(self.next.as_slice()),
            d.terminal,
            d.reward,
            self.opts.rare_after,
        );
        if let Some(tried) = &mut self.tried {
            tried[s as usize] |= 1 << a;
        }
        self.done += 1;
        let going = t_next.filter(|_| !d.terminal);
        if rare {
            if self.queue.len() < QUEUE_MAX {
                self.queue.push_back((s, self.opts.revisits));
            }
            if rare_exit {
                self.probe_around(s);
                if let Some(nx) = t_next {
                    self.probe_around(nx);
                }
            }
            if let Some(nx) = going {
                if self.archive.len() < ARCHIVE_MAX {
                    self.archive.push(nx);
                } else {
                    let k = g.gen_range(0..ARCHIVE_MAX);
                    self.archive[k] = nx;
                }
            }
        }
        going
    }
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

/// Explore with the sampler, then derive the evidence, with the estimated
/// per-variable models (pooled next-value counts, mean internal rewards) of
/// the same samples.
pub fn discover_sampled(
    cm: &Compiled,
    opts: &SampleOptions,
    ctx: &Context,
) -> Result<(Evidence, VarModels), Error> {
    let fixed = Tally::fixed_bytes(cm);
    ctx.reserve("sampled discovery's count tables", fixed)?;
    let na = cm.num_actions();
    let tried_bytes = cm.space.len() * 8;
    let tried = (na <= 64 && cm.space.len() <= TRIED_STATES && ctx.fits(fixed + tried_bytes))
        .then(|| vec![0u64; cm.space.len() as usize]);
    let used = fixed + if tried.is_some() { tried_bytes } else { 0 };
    let mut ex = Explorer {
        cm,
        opts,
        tally: Tally::new(cm, ctx.max_memory() as u128 - used),
        tried,
        queue: VecDeque::new(),
        archive: Vec::new(),
        values: vec![0; cm.num_vars()],
        next: vec![0; cm.num_vars()],
        done: 0,
    };
    ex.explore(ctx)?;
    let mut tally = ex.tally;
    if tally.rows_refused {
        return Err(Error::MemoryBudget {
            what: "sampled discovery's per-context counts".to_string(),
            needed: used + tally.row_bytes + 1,
            budget: ctx.max_memory(),
        });
    }
    if let Some(i) = tally.overflow {
        return Err(Error::TooManySymbols {
            var: cm.model.vars[i].name.clone(),
            limit: SYMBOLS,
        });
    }
    let models = tally.models(cm.num_actions());
    let threshold = (tally.tests() as f64 / opts.alpha).ln();
    let mut pairs = std::mem::take(&mut tally.pairs);
    for (i, ps) in pairs.iter_mut().enumerate() {
        for (idx, ev) in ps.iter_mut().enumerate() {
            if ev.seen {
                ev.stationary = !tally.depends_on_context(i, idx, threshold);
            }
        }
    }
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

impl Explorer<'_> {
    /// The exploration: revisits of states where a rare outcome occurred
    /// (at most half the steps), else walks from a restart, until the
    /// budget is spent, telling the context's progress of the steps.
    fn explore(&mut self, ctx: &Context) -> Result<(), Error> {
        let (cm, opts) = (self.cm, self.opts);
        let na = cm.num_actions();
        let progress = ctx.progress();
        progress.phase("exploring", opts.steps);
        let mut g = rng(derive_seed(opts.seed, SeedUse::Exploration, 0));
        let mut revisit_steps = 0u64;
        let mut reported = 0u64;
        let mut report = |done: u64| {
            while done - reported >= PROGRESS_EVERY {
                progress.advance(PROGRESS_EVERY);
                reported += PROGRESS_EVERY;
            }
        };
        while self.done < opts.steps {
            if revisit_steps * 2 <= self.done {
                if let Some((s, reps)) = self.queue.pop_front() {
                    let before = self.done;
                    'revisit: for _ in 0..reps {
                        for a in 0..na {
                            if self.done >= opts.steps {
                                break 'revisit;
                            }
                            self.step(s, a, &mut g);
                        }
                    }
                    revisit_steps += self.done - before;
                    report(self.done);
                    continue;
                }
            }
            let start = if !self.archive.is_empty() && g.gen_bool(0.25) {
                self.archive[g.gen_range(0..self.archive.len())]
            } else {
                cm.sample_any(&mut g).ok_or(Error::NothingToExplore)?
            };
            let mut s = start;
            let mut len = 0;
            while self.done < opts.steps && len < opts.episode_steps.max(1) {
                let a = self.pick(s, &mut g);
                len += 1;
                match self.step(s, a, &mut g) {
                    Some(nx) if !self.all_tried(nx) => s = nx,
                    _ => break,
                }
            }
            report(self.done);
        }
        progress.advance(self.done - reported);
        Ok(())
    }
}

impl Tally {
    /// The estimated per-variable models of the samples counted.
    fn models(&self, actions: usize) -> VarModels {
        VarModels {
            actions,
            pairs: (0..self.pairs.len())
                .map(|i| {
                    (0..self.pairs[i].len())
                        .map(|idx| {
                            let next: SmallVec<[(Value, u32); 4]> = self.symbols[i][idx]
                                .iter()
                                .zip(&self.counts[i][idx])
                                .filter(|&(_, &c)| c > 0)
                                .map(|(&v, &c)| (v, c))
                                .collect();
                            let (internal, sum) = self.internal[i][idx];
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
        }
    }
}

/// The default exploration budget for `cm`: 100 steps per valid
/// state-action pair, at least 10^6 and at most 4·10^9.
pub fn default_explore_steps(cm: &Compiled) -> u64 {
    let pairs = (super::valid_count(cm) as u64).saturating_mul(cm.num_actions() as u64);
    pairs.saturating_mul(100).clamp(1_000_000, 4_000_000_000)
}
