//! The clap types of every subcommand.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// porl: compile factored MDPs into partial-order task hierarchies and solve
/// them with hierarchical reinforcement learning.
#[derive(Parser, Debug)]
#[command(name = "porl", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Validate a domain and summarise its variables, actions and sizes.
    Check(CheckArgs),
    /// Write a generated domain family member as .dom text.
    Generate(GenerateArgs),
    /// The n-room family's flat and decomposed sizes, as a table and a plot.
    Scaling(ScalingArgs),
    /// Run random-policy episodes with the seeded sampler.
    Simulate(SimulateArgs),
    /// Export the model: the flat JSON or npz, PRISM, or Storm's DRN.
    Export(ExportArgs),
    /// Decompose a domain into its partial-order task hierarchy.
    Compile(CompileArgs),
    /// One row of Table 1 statistics per domain.
    Stats(StatsArgs),
    /// The flat optimum (value iteration) against the hierarchical value.
    Solve(SolveArgs),
    /// Learn from experience: flat Q-learning and po-hrl, with curves.
    Learn(LearnArgs),
    /// Draw every grid as SVG, with the hierarchy (and a policy) over it.
    Draw(DrawArgs),
    /// Rewrite domain files in the canonical layout, comments kept.
    Fmt(FmtArgs),
}

/// Options every command that reads a domain shares.
#[derive(Args, Debug, Clone)]
pub struct DomainArgs {
    /// The `.dom` file.
    pub file: PathBuf,
    /// Override a constant: `--set slip=0`.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
    /// The most states a command may enumerate.
    #[arg(long, value_name = "N", default_value_t = porl::context::DEFAULT_STATE_LIMIT)]
    pub max_states: u64,
    /// The most memory a stage's tables may take: bytes, or with K, M, G, T
    /// [default: three quarters of the machine's memory, its cgroup limit or
    /// its address-space limit, whichever is smallest].
    #[arg(long, value_name = "BYTES", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
}

/// `123`, `64K`, `512M`, `8G`, `1T` (powers of 1024).
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let s = s.trim();
    let (digits, shift) = match s.char_indices().last() {
        Some((k, 'K' | 'k')) => (&s[..k], 10),
        Some((k, 'M' | 'm')) => (&s[..k], 20),
        Some((k, 'G' | 'g')) => (&s[..k], 30),
        Some((k, 'T' | 't')) => (&s[..k], 40),
        _ => (s, 0),
    };
    let n: u64 = digits
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a size: write bytes, or a number with K, M, G or T"))?;
    n.checked_mul(1u64 << shift)
        .filter(|&b| b > 0)
        .ok_or_else(|| format!("`{s}` is not a size porl can use (1 byte to 16 EiB)"))
}

fn parse_set(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=VALUE, found `{s}`"))?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{value}` is not a number"))?;
    Ok((name.trim().to_string(), value))
}

/// `porl check`.
#[derive(Args, Debug)]
pub struct CheckArgs {
    #[command(flatten)]
    pub domain: DomainArgs,
}

/// `porl fmt`.
#[derive(Args, Debug)]
pub struct FmtArgs {
    /// The `.dom` files. A directory stands for the `.dom` files in it,
    /// sorted; `-` reads standard input and prints to standard output.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Write nothing: print a diff for each file that is not formatted, and
    /// exit 1 if there is one.
    #[arg(long)]
    pub check: bool,
    /// Print the formatted text to standard output instead of rewriting the
    /// files.
    #[arg(long, conflicts_with = "check")]
    pub stdout: bool,
}

/// `porl simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub domain: DomainArgs,
    /// Primitive steps to run in total.
    #[arg(long, default_value_t = 1_000_000)]
    pub steps: u64,
    /// Seed of the portable generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Cut an episode after this many steps (it then counts as truncated).
    /// Default: the domain's `limit N steps`, else none.
    #[arg(long, value_name = "N")]
    pub episode_cap: Option<u64>,
}

/// Output formats of `export`.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    /// The flat JSON contract (every state, action and outcome).
    Json,
    /// A PRISM MDP written from the rules (no enumeration).
    Prism,
    /// Storm's explicit DRN format, state by state.
    Drn,
    /// The flat model as NumPy arrays (an uncompressed .npz): compact.
    Npz,
}

/// `porl export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(flatten)]
    pub domain: DomainArgs,
    #[arg(long, value_enum, default_value_t = ExportFormat::Json)]
    pub format: ExportFormat,
    /// Write here (whole or not at all) instead of standard output.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Output formats of `compile`.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum HierarchyFormat {
    Text,
    Dot,
    Json,
}

/// Discovery paths.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiscoveryArg {
    /// From the rules (the same as `structure`): never a long run.
    Auto,
    /// Read every state of the compiled model (the reference; bounded by `--max-states`).
    Exact,
    /// Random exploration through the sampler (model-free, as in the paper).
    Sample,
    /// From the compiled rules, by decision diagrams: exactly what `exact` finds.
    Structure,
}

impl DiscoveryArg {
    /// The library's name of the path ([`porl::decompose::Choice::NAMES`]).
    pub fn name(self) -> &'static str {
        match self {
            DiscoveryArg::Auto => "auto",
            DiscoveryArg::Exact => "exact",
            DiscoveryArg::Sample => "sample",
            DiscoveryArg::Structure => "structure",
        }
    }
}

/// Options of the discovery.
#[derive(Args, Debug, Clone)]
pub struct DiscoveryArgs {
    #[arg(long, value_enum, default_value_t = DiscoveryArg::Auto)]
    pub discovery: DiscoveryArg,
    /// Exploration steps of sampled discovery (default: scaled to the domain).
    #[arg(long, value_name = "N")]
    pub explore_steps: Option<u64>,
    /// Seed of sampled discovery.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// `porl compile`.
#[derive(Args, Debug)]
pub struct CompileArgs {
    #[command(flatten)]
    pub domain: DomainArgs,
    #[command(flatten)]
    pub discovery: DiscoveryArgs,
    #[arg(long, value_enum, default_value_t = HierarchyFormat::Text)]
    pub format: HierarchyFormat,
    /// Also compute HEXQ's decomposition, the baseline (enumerates states).
    #[arg(long)]
    pub hexq: bool,
    /// Write here (whole or not at all) instead of standard output.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Output formats of `stats`.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatsFormat {
    Text,
    Json,
}

/// `porl stats`.
#[derive(Args, Debug)]
pub struct StatsArgs {
    /// The `.dom` files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Override a constant in every file: `--set slip=0`.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
    #[arg(long, default_value_t = porl::context::DEFAULT_STATE_LIMIT)]
    pub max_states: u64,
    /// The most memory a stage's tables may take: bytes, or with K, M, G, T
    /// [default: three quarters of the machine's memory, its cgroup limit or
    /// its address-space limit, whichever is smallest].
    #[arg(long, value_name = "BYTES", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
    #[command(flatten)]
    pub discovery: DiscoveryArgs,
    #[arg(long, value_enum, default_value_t = StatsFormat::Text)]
    pub format: StatsFormat,
}

/// `porl learn`.
#[derive(Args, Debug)]
pub struct LearnArgs {
    #[command(flatten)]
    pub domain: DomainArgs,
    /// Methods, comma separated: `flat:ALPHA` (tabular Q-learning with
    /// learning rate ALPHA, from 0), `optimistic:ALPHA[:Q0]` (the same
    /// from Q0, by default the return's bound from the rules), `sweep:N`
    /// (prioritized sweeping, N model backups per step) or `po-hrl`.
    /// `METHOD@STEPS` gives that method its own steps per run:
    /// `po-hrl@4e7,flat:0.1@2e9`.
    #[arg(long, value_delimiter = ',', required = true, value_parser = parse_method)]
    pub method: Vec<MethodRun>,
    /// Independent runs of each method.
    #[arg(long, default_value_t = 5)]
    pub runs: u32,
    /// Primitive steps per run (po-hrl's exploration included).
    #[arg(long, default_value_t = 1_000_000)]
    pub steps: u64,
    /// Seed of the portable generator; run k of every method derives its own.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// ε of ε-greedy choices (flat: primitive actions; po-hrl: root actions).
    #[arg(long, default_value_t = 0.1)]
    pub epsilon: f64,
    /// Cut an episode after this many primitive steps. Default: the
    /// domain's `limit N steps`, else 1000.
    #[arg(long, value_name = "N")]
    pub episode_cap: Option<u64>,
    /// po-hrl: primitive steps of random exploration before discovery.
    #[arg(long, value_name = "N", default_value_t = 100_000)]
    pub explore_steps: u64,
    /// po-hrl: learning rate of the root SMDP Q-learning.
    #[arg(long, default_value_t = 0.1)]
    pub root_alpha: f64,
    /// po-hrl: forbid subtask actions whose samples ever terminated.
    #[arg(long)]
    pub strict_subtasks: bool,
    /// Write every episode here as CSV: run,method,episode,steps,return,length.
    #[arg(long, value_name = "OUT")]
    pub csv: Option<PathBuf>,
    /// Draw the learning curves here (SVG).
    #[arg(long, value_name = "OUT.svg")]
    pub plot: Option<PathBuf>,
    /// Skip the flat value iteration for the optimum line.
    #[arg(long)]
    pub no_optimum: bool,
}

/// One `--method` of `porl learn`, with its own steps per run if given.
#[derive(Clone, Copy, Debug)]
pub struct MethodRun {
    pub method: porl::learn::Method,
    pub steps: Option<u64>,
}

fn parse_method(s: &str) -> Result<MethodRun, String> {
    let (m, steps) = match s.split_once('@') {
        None => (s, None),
        Some((m, n)) => (m, Some(parse_steps(n)?)),
    };
    Ok(MethodRun {
        method: m.parse()?,
        steps,
    })
}

/// A count of steps, written as an integer or in scientific notation
/// (`2e9`, `2.5e7`), at least 1.
fn parse_steps(s: &str) -> Result<u64, String> {
    let s = s.trim();
    let bad = || format!("`{s}` is not a number of steps (an integer such as 40000000 or 4e7)");
    let n = match s.parse::<u64>() {
        Ok(n) => n,
        Err(_) => {
            let x: f64 = s.parse().map_err(|_| bad())?;
            if !(x.is_finite() && x.fract() == 0.0 && x >= 1.0 && x <= u64::MAX as f64 / 2.0) {
                return Err(bad());
            }
            x as u64
        }
    };
    if n == 0 {
        return Err(bad());
    }
    Ok(n)
}

/// `porl solve`.
#[derive(Args, Debug)]
pub struct SolveArgs {
    #[command(flatten)]
    pub domain: DomainArgs,
    /// Certify every value to this half-width, relative or absolute: each
    /// printed value comes with bounds that provably enclose it.
    #[arg(long, value_name = "EPS", default_value_t = porl::numeric::SOLVE_PRECISION)]
    pub precision: f64,
    /// Expert option: stop value iteration when the largest Bellman
    /// residual of a sweep is at most this, and print the values
    /// uncertified (a small residual is not a small error).
    #[arg(long, value_name = "TOL")]
    pub tolerance: Option<f64>,
    /// Stop value iteration after this many sweeps (reported as not converged).
    #[arg(long, default_value_t = 100_000)]
    pub max_sweeps: usize,
    /// Write the hierarchical policy here as JSON (whole or not at all).
    #[arg(long, value_name = "OUT.json")]
    pub policy: Option<std::path::PathBuf>,
    /// Skip the flat value iteration (hierarchical value only).
    #[arg(long)]
    pub no_flat: bool,
    /// Also run the hierarchical policy for this many episodes with the
    /// sampler and report its mean return with a 95% confidence interval.
    /// Default: none, or 1000 when the flat model is too large to solve.
    #[arg(long, value_name = "N")]
    pub episodes: Option<u64>,
    /// Seed of those episodes.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Cut an evaluation episode after this many primitive steps. Default:
    /// the domain's `limit N steps`, else 100000.
    #[arg(long, value_name = "N")]
    pub episode_cap: Option<u64>,
    /// Also compute the optimum within N steps, by backward induction over
    /// the flat model (time in the state). The domain's `limit N steps` is
    /// solved this way too, where the flat model fits.
    #[arg(long, value_name = "N")]
    pub horizon: Option<u64>,
}

/// `porl draw`.
#[derive(Args, Debug)]
pub struct DrawArgs {
    #[command(flatten)]
    pub domain: DomainArgs,
    #[command(flatten)]
    pub discovery: DiscoveryArgs,
    /// A policy written by `porl solve --policy`: draw its first primitive
    /// action from each cell.
    #[arg(long, value_name = "P.json")]
    pub policy: Option<PathBuf>,
    /// With `--policy`, the value of a variable that a panel does not draw,
    /// by its label: `--context milk=fridge` (repeatable; the others come
    /// from the first start state that agrees).
    #[arg(long, value_name = "VAR=VALUE", value_parser = parse_context, requires = "policy")]
    pub context: Vec<(String, String)>,
    /// Write the SVG here (whole or not at all) instead of standard output.
    #[arg(short, long, value_name = "OUT.svg")]
    pub output: Option<PathBuf>,
}

fn parse_context(s: &str) -> Result<(String, String), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("expected VAR=VALUE, found `{s}`"))?;
    Ok((name.trim().to_string(), value.trim().to_string()))
}

/// Generated domain families.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// n rooms of 5x5 in the (room, position) representation.
    Rooms,
    /// Breakfast with n objects to put away (n = 3 is breakfast).
    Tidy,
}

/// `porl generate`.
#[derive(Args, Debug)]
pub struct GenerateArgs {
    #[arg(value_enum)]
    pub family: Family,
    /// The family member: the number of rooms (`rooms`) or of objects
    /// (`tidy`).
    pub n: u64,
    /// Write here (whole or not at all) instead of standard output.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// `porl scaling`.
#[derive(Args, Debug)]
pub struct ScalingArgs {
    /// Measure n = 1, 2, 4, ... up to this many rooms.
    #[arg(long, default_value_t = 1024)]
    pub max_n: u32,
    /// Draw the plot here (SVG).
    #[arg(long, value_name = "OUT.svg")]
    pub svg: Option<PathBuf>,
    /// The most states the exact analysis may enumerate.
    #[arg(long, default_value_t = porl::context::DEFAULT_STATE_LIMIT)]
    pub max_states: u64,
    #[arg(long, value_enum, default_value_t = StatsFormat::Text)]
    pub format: StatsFormat,
    /// Also time the front end and the decomposition of each n (one run).
    #[arg(long)]
    pub timings: bool,
}
