//! One run's settings, passed to every stage: the limits it must respect
//! (states it may enumerate, bytes it may allocate for tables that grow
//! with the domain) and the progress handle it reports to.
//!
//! The command line and the Python package each build one [`Context`] from
//! their options; the library never reads a limit from anywhere else.
//! Reserving memory is the context's job: a stage asks
//! [`Context::reserve`] for every table whose size grows with the domain,
//! before it allocates the table, and is refused with
//! `porl::memory_budget` when the table would not fit.
//!
//! **The default budget comes from the machine** ([`machine_memory`]): the
//! smallest of the physical memory, the cgroup's memory limit and the
//! process's address-space limit (`RLIMIT_AS`), with a quarter kept as
//! headroom for what no estimate counts (code, stacks, the allocator's
//! slack, the smaller tables beside the largest). Where none of them can
//! be read, 8 GiB.
//!
//! **Architecture invariant.** `context` is read by every stage and reads
//! none: it knows the error type and the progress trait only.

use crate::error::Error;
use crate::progress::{Progress, Quiet};

/// The default limit on states a command may enumerate.
pub const DEFAULT_STATE_LIMIT: u64 = 20_000_000;

/// The budget when the machine's memory cannot be read: 8 GiB.
pub const FALLBACK_MEMORY_BUDGET: u64 = 8 << 30;

/// The limits and the progress handle of one run.
#[derive(Clone, Copy)]
pub struct Context<'p> {
    max_states: u64,
    max_memory: u64,
    progress: &'p dyn Progress,
}

impl std::fmt::Debug for Context<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Context")
            .field("max_states", &self.max_states)
            .field("max_memory", &self.max_memory)
            .finish_non_exhaustive()
    }
}

/// Progress that nobody watches, for contexts built without a handle.
static QUIET: Quiet = Quiet;

impl Default for Context<'static> {
    /// The default state limit, the machine's memory budget, no progress.
    fn default() -> Context<'static> {
        Context::new()
    }
}

impl Context<'static> {
    /// The default state limit, the machine's memory budget
    /// ([`machine_memory`]) and no progress.
    pub fn new() -> Context<'static> {
        Context {
            max_states: DEFAULT_STATE_LIMIT,
            max_memory: machine_memory(),
            progress: &QUIET,
        }
    }

    /// No limit at all and no progress: for tests and tools that size their
    /// inputs themselves.
    pub fn unlimited() -> Context<'static> {
        Context {
            max_states: u64::MAX,
            max_memory: u64::MAX,
            progress: &QUIET,
        }
    }
}

impl<'p> Context<'p> {
    /// The same context with at most `n` states enumerated.
    pub fn with_max_states(self, n: u64) -> Context<'p> {
        Context {
            max_states: n,
            ..self
        }
    }

    /// The same context with at most `bytes` per table.
    pub fn with_max_memory(self, bytes: u64) -> Context<'p> {
        Context {
            max_memory: bytes,
            ..self
        }
    }

    /// The same limits, reporting to `progress`.
    pub fn with_progress<'q>(self, progress: &'q dyn Progress) -> Context<'q> {
        Context {
            max_states: self.max_states,
            max_memory: self.max_memory,
            progress,
        }
    }

    /// The same limits, reporting to nobody: for work done many times
    /// inside a stage that reports on its own (the subtasks' solves).
    pub fn quiet(self) -> Context<'static> {
        Context {
            max_states: self.max_states,
            max_memory: self.max_memory,
            progress: &QUIET,
        }
    }

    /// The most states a stage may enumerate.
    pub fn max_states(&self) -> u64 {
        self.max_states
    }

    /// The most bytes a stage may allocate for one table that grows with
    /// the domain.
    pub fn max_memory(&self) -> u64 {
        self.max_memory
    }

    /// Where progress goes.
    pub fn progress(&self) -> &'p dyn Progress {
        self.progress
    }

    /// Reserve `bytes` for `what`, before allocating it: refused with
    /// `porl::memory_budget` unless it fits the budget.
    pub fn reserve(&self, what: &str, bytes: u128) -> Result<(), Error> {
        if bytes > self.max_memory as u128 {
            return Err(Error::MemoryBudget {
                what: what.to_string(),
                needed: bytes,
                budget: self.max_memory,
            });
        }
        Ok(())
    }

    /// Whether `bytes` would fit the budget ([`Context::reserve`] without
    /// the error).
    pub fn fits(&self, bytes: u128) -> bool {
        bytes <= self.max_memory as u128
    }

    /// Fail unless `size` states are within the state limit.
    pub fn enumerate(&self, size: u128) -> Result<(), Error> {
        if size > self.max_states as u128 {
            return Err(Error::StateLimit {
                size,
                limit: self.max_states,
            });
        }
        Ok(())
    }
}

/// The default memory budget: three quarters of the smallest of the
/// physical memory, the cgroup's limit and the address-space limit, or
/// [`FALLBACK_MEMORY_BUDGET`] where none is known.
pub fn machine_memory() -> u64 {
    let limits = [physical_memory(), cgroup_memory(), address_space_limit()];
    match limits.into_iter().flatten().min() {
        Some(m) => m / 4 * 3,
        None => FALLBACK_MEMORY_BUDGET,
    }
}

/// `MemTotal` of `/proc/meminfo`, in bytes.
fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_meminfo(&text)
}

fn parse_meminfo(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The memory limit of the process's cgroup (v2 `memory.max`, or v1
/// `memory.limit_in_bytes`), in bytes; none when unlimited.
fn cgroup_memory() -> Option<u64> {
    let v2 = std::fs::read_to_string("/proc/self/cgroup")
        .ok()
        .and_then(|c| {
            let path = c.lines().find_map(|l| l.strip_prefix("0::"))?.to_string();
            std::fs::read_to_string(format!("/sys/fs/cgroup{path}/memory.max")).ok()
        })
        .or_else(|| std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok());
    let v1 = || std::fs::read_to_string("/sys/fs/cgroup/memory/memory.limit_in_bytes").ok();
    parse_cgroup_limit(&v2.or_else(v1)?)
}

fn parse_cgroup_limit(text: &str) -> Option<u64> {
    let t = text.trim();
    // v1 writes a huge number for "unlimited".
    t.parse::<u64>().ok().filter(|&n| n < 1 << 60)
}

/// The soft address-space limit (`ulimit -v`) from `/proc/self/limits`, in
/// bytes; none when unlimited.
fn address_space_limit() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/limits").ok()?;
    parse_address_space(&text)
}

fn parse_address_space(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("Max address space"))?;
    let soft = line["Max address space".len()..]
        .split_whitespace()
        .next()?;
    soft.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_machine_limits_are_read() {
        assert_eq!(
            parse_meminfo("MemTotal:       24591520 kB\nMemFree: 1 kB\n"),
            Some(24591520 * 1024)
        );
        assert_eq!(parse_cgroup_limit("max\n"), None);
        assert_eq!(parse_cgroup_limit("6442450944\n"), Some(6 << 30));
        assert_eq!(parse_cgroup_limit("9223372036854771712\n"), None);
        let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
                      Max cpu time              unlimited            unlimited            seconds   \n\
                      Max address space         6442450944           unlimited            bytes     \n";
        assert_eq!(parse_address_space(limits), Some(6 << 30));
        let unlimited =
            "Max address space         unlimited            unlimited            bytes\n";
        assert_eq!(parse_address_space(unlimited), None);
    }

    #[test]
    fn the_budget_refuses_what_does_not_fit() {
        let ctx = Context::unlimited()
            .with_max_memory(1000)
            .with_max_states(10);
        assert!(ctx.reserve("a table", 1000).is_ok());
        let e = ctx.reserve("a table", 1001).unwrap_err();
        assert!(matches!(
            e,
            Error::MemoryBudget {
                needed: 1001,
                budget: 1000,
                ..
            }
        ));
        assert!(ctx.enumerate(10).is_ok());
        assert!(matches!(
            ctx.enumerate(11),
            Err(Error::StateLimit {
                size: 11,
                limit: 10
            })
        ));
    }

    #[test]
    fn the_default_budget_is_below_the_machine() {
        let m = machine_memory();
        assert!(m > 0);
        if let Some(p) = physical_memory() {
            assert!(m <= p / 4 * 3);
        }
    }
}
