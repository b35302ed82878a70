//! The compiled model: state space, exact outcomes and the seeded sampler.

mod compiled;
mod index;
mod space;
mod types;

pub use compiled::{
    Compiled, Delta, DeltaRef, Outcome, Overlay, Transition, EVALUATION_BUDGET, START_DRAWS,
};
pub use space::{Packed, Space, State, Values};
pub use types::*;

/// The portable, seedable generator every command uses: the same `--seed`
/// gives the same run on every machine.
pub type Rng = rand_chacha::ChaCha8Rng;

/// A generator seeded with `seed`.
pub fn rng(seed: u64) -> Rng {
    use rand::SeedableRng;
    Rng::seed_from_u64(seed)
}
