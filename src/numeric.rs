//! porl's numeric policy, in one place: the tolerances, the parallel chunk
//! size, how seeds are derived, and the exact binomial tails that the
//! sampled stationarity test reads.
//!
//! Every other module takes these from here; a number that appears twice
//! in the code is a bug waiting for one copy to change.

/// Two probabilities (or two expected rewards) agree when they differ by at
/// most this. It decides stationarity on the exact model (spec §3), whether
/// an action's projected dynamics are the same in every context (spec §9),
/// and HEXQ's level-by-level stationarity.
pub const SAME: f64 = 1e-9;

/// The default stopping rule of value iteration: the largest Bellman
/// residual of one sweep.
pub const SOLVE_TOLERANCE: f64 = 1e-9;

/// The precision of certified values (`porl solve --precision`): a
/// half-width of at most this, relative or absolute.
pub const SOLVE_PRECISION: f64 = 1e-9;

/// The default cap on value-iteration sweeps.
pub const MAX_SWEEPS: usize = 100_000;

/// States per unit of parallel work in the passes over the state space.
pub const CHUNK: u64 = 1 << 14;

/// Whether two distributions over symbols (projected values, level states),
/// each sorted by symbol, are the same within [`SAME`].
pub fn same_dist<T: PartialEq>(a: &[(T, f64)], b: &[(T, f64)]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.0 == y.0 && (x.1 - y.1).abs() <= SAME)
}

/// What a derived seed is for. Each use has its own odd multiplier, so the
/// streams of one `--seed` never coincide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeedUse {
    /// Stream `k` of the sampled exploration.
    Exploration,
    /// The learning phase of a po-hrl run (after exploration).
    Learning,
    /// Run `k` of a learning session.
    Run,
}

/// The seed of use `purpose`, number `k`, under the user's `seed`.
pub fn derive_seed(seed: u64, purpose: SeedUse, k: u64) -> u64 {
    let mul: u64 = match purpose {
        SeedUse::Exploration => 0x9E37_79B9_7F4A_7C15,
        SeedUse::Learning => 0x5851_F42D_4C95_7F2D,
        SeedUse::Run => 0xD1B5_4A32_D192_ED03,
    };
    seed ^ mul.wrapping_mul(k.wrapping_add(1))
}

/// `ln Γ(x)` for `x > 0`, by the Lanczos approximation (g = 7, 9 terms),
/// accurate to about 15 significant digits.
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (k, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + k as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The continued fraction of the regularized incomplete beta function
/// (modified Lentz), valid for `x < (a + 1) / (a + b + 2)`.
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=10_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// The regularized incomplete beta function `I_x(a, b)`.
fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// `P(X ≤ k)` for `X ~ Binomial(n, q)`.
pub fn binomial_cdf(k: u64, n: u64, q: f64) -> f64 {
    if k >= n || q <= 0.0 {
        return 1.0;
    }
    if q >= 1.0 {
        return 0.0;
    }
    // P(X ≤ k) = I_{1−q}(n − k, k + 1).
    beta_inc((n - k) as f64, (k + 1) as f64, 1.0 - q).clamp(0.0, 1.0)
}

/// `P(X ≥ k)` for `X ~ Binomial(n, q)`.
pub fn binomial_sf(k: u64, n: u64, q: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k > n || q <= 0.0 {
        return 0.0;
    }
    if q >= 1.0 {
        return 1.0;
    }
    // P(X ≥ k) = I_q(k, n − k + 1).
    beta_inc(k as f64, (n - k + 1) as f64, q).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `P(X = j)` by the product formula, for small `n`.
    fn pmf(j: u64, n: u64, q: f64) -> f64 {
        let mut c = 1.0;
        for i in 0..j {
            c = c * (n - i) as f64 / (i + 1) as f64;
        }
        c * q.powi(j as i32) * (1.0 - q).powi((n - j) as i32)
    }

    #[test]
    fn tails_match_direct_sums() {
        for &n in &[1u64, 2, 5, 10, 40, 100] {
            for &q in &[0.01, 0.2, 0.5, 0.73, 0.999] {
                for k in 0..=n {
                    let cdf: f64 = (0..=k).map(|j| pmf(j, n, q)).sum();
                    let sf: f64 = (k..=n).map(|j| pmf(j, n, q)).sum();
                    let (a, b) = (binomial_cdf(k, n, q), binomial_sf(k, n, q));
                    assert!(
                        (a - cdf).abs() <= 1e-10 * cdf.max(1e-300) + 1e-14,
                        "cdf({k}; {n}, {q}) = {a}, direct {cdf}"
                    );
                    assert!(
                        (b - sf).abs() <= 1e-10 * sf.max(1e-300) + 1e-14,
                        "sf({k}; {n}, {q}) = {b}, direct {sf}"
                    );
                }
            }
        }
    }

    #[test]
    fn far_tails_stay_relative() {
        // P(X ≥ 60) for Binomial(100, 0.2): about 1.4e-17; a sum of
        // complements would round it to 0.
        let direct: f64 = (60..=100).map(|j| pmf(j, 100, 0.2)).sum();
        let got = binomial_sf(60, 100, 0.2);
        assert!(direct > 0.0 && direct < 1e-15);
        assert!((got - direct).abs() <= 1e-8 * direct, "{got} vs {direct}");
    }

    #[test]
    fn ln_gamma_of_integers_is_ln_factorial() {
        let mut f = 0.0f64;
        for n in 1..60u32 {
            assert!((ln_gamma(n as f64 + 1.0) - f).abs() < 1e-10 * f.max(1.0));
            f += (n as f64 + 1.0).ln();
        }
    }

    #[test]
    fn seeds_differ_by_use_and_index() {
        let s = [
            derive_seed(7, SeedUse::Exploration, 0),
            derive_seed(7, SeedUse::Exploration, 1),
            derive_seed(7, SeedUse::Learning, 0),
            derive_seed(7, SeedUse::Run, 0),
        ];
        for i in 0..s.len() {
            for j in 0..i {
                assert_ne!(s[i], s[j]);
            }
        }
    }
}
