//! A hand-written step function for `domains/breakfast.dom`, the yardstick
//! of the compiled sampler. It uses the same state index (bowl, milk,
//! cereal in mixed radix), the same generator and the same mapping from the
//! uniform draw to a direction, so both produce identical trajectories.

use rand::Rng;

const W: u64 = 10;
const CELLS: u64 = 100;
const STOMACH: u64 = 100;
const TABLE: u64 = 4 * W + 4;
const FRIDGE: u64 = 9 * W + 9;
const SINK: u64 = 9;

/// North, east, south, west: `(dx, dy)`.
const DIRS: [(i64, i64); 4] = [(0, 1), (1, 0), (0, -1), (-1, 0)];
/// `up down left right` as indices into [`DIRS`].
const INTENDED: [usize; 4] = [0, 2, 3, 1];

/// Thresholds of the uniform draw, computed as the compiled model does.
pub struct Breakfast {
    cumulative: [[(f64, usize); 4]; 4],
}

impl Breakfast {
    pub fn new(slip: f64) -> Breakfast {
        let mut cumulative = [[(0.0, 0); 4]; 4];
        for (k, &intended) in INTENDED.iter().enumerate() {
            let mut acc = 1.0 - slip;
            cumulative[k][0] = (acc, intended);
            let mut j = 1;
            for d in 0..4 {
                if d != intended {
                    acc += slip / 3.0;
                    cumulative[k][j] = (acc, d);
                    j += 1;
                }
            }
        }
        Breakfast { cumulative }
    }

    /// One step: `(next, reward, terminal)`.
    #[inline]
    pub fn step<R: Rng>(&self, s: u64, a: usize, rng: &mut R) -> (Option<u64>, f64, bool) {
        let u: f64 = rng.gen();
        let (mut bowl, mut milk, mut cereal) = (s / (CELLS * 101), (s / 101) % CELLS, s % 101);
        if a == 12 {
            if bowl == TABLE && milk == TABLE && cereal == TABLE {
                cereal = STOMACH;
            }
        } else {
            let row = &self.cumulative[a % 4];
            let dir = row.iter().find(|&&(acc, _)| u < acc).unwrap_or(&row[3]).1;
            let obj = match a / 4 {
                0 => &mut bowl,
                1 => &mut milk,
                _ => &mut cereal,
            };
            if *obj < CELLS {
                let (x, y) = ((*obj % W) as i64, (*obj / W) as i64);
                let (nx, ny) = (x + DIRS[dir].0, y + DIRS[dir].1);
                if (0..W as i64).contains(&nx) && (0..W as i64).contains(&ny) {
                    *obj = ny as u64 * W + nx as u64;
                }
            }
        }
        let next = (bowl * CELLS + milk) * 101 + cereal;
        if cereal == STOMACH && milk == FRIDGE && bowl == SINK {
            (Some(next), 999.0, true)
        } else {
            (Some(next), -1.0, false)
        }
    }
}

/// The start state: bowl in the cupboard, milk in the fridge, cereal in the pantry.
pub const START: u64 = ((9 * W) * CELLS + FRIDGE) * 101 + (9 * W + 1);
