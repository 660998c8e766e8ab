//! Seeded random numbers that are identical on every platform.
//!
//! A [`Stream`] is a ChaCha8 generator keyed by `(seed, stream)`: the same pair gives the
//! same numbers on every machine, thread count and evaluation order, so a Monte Carlo
//! point or a gust record can be drawn from its own index without drawing the others.
//!
//! - uniform on [0, 1): u = ⌊r / 2¹¹⌋ · 2⁻⁵³ for a 64-bit word r (53 random bits, exact);
//! - standard normal by Box–Muller: z = √(−2 ln u₁) · cos(2π u₂) with u₁ = 1 − u ∈ (0, 1],
//!   the logarithm and cosine from `libm` (a portable implementation, so the last bit does
//!   not depend on the platform's maths library). One normal costs two uniforms; the sine
//!   partner is not kept, so the n-th normal of a stream depends on nothing but n.

use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A bound on |z| of [`Stream::normal`]: u₁ ≥ 2⁻⁵³, so |z| ≤ √(−2 ln 2⁻⁵³) = √(106 ln 2)
/// ≈ 8.5717.
pub const NORMAL_BOUND: f64 = 8.5718;

/// One reproducible stream of random numbers (see the module docs).
#[derive(Debug, Clone)]
pub struct Stream(ChaCha8Rng);

impl Stream {
    /// The stream `stream` of generator `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Self(rng)
    }

    /// 53 random bits: the top bits of the next 64-bit word, an integer below 2⁵³.
    pub fn word53(&mut self) -> u64 {
        self.0.next_u64() >> 11
    }

    /// A uniform number on [0, 1) with 53 random bits ([`Stream::word53`] · 2⁻⁵³).
    pub fn uniform(&mut self) -> f64 {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        self.word53() as f64 * SCALE
    }

    /// A uniform number on [lo, hi) (`lo` itself when `lo == hi`).
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A standard normal number (Box–Muller, module docs).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(std::f64::consts::TAU * u2)
    }

    /// An index uniform on 0..n (`n > 0`), by rejection so that every index is equally
    /// likely.
    pub fn index(&mut self, n: usize) -> usize {
        assert!(n > 0, "index: n must be > 0");
        let n = n as u64;
        // The largest multiple of n that fits: words at or above it are redrawn.
        let zone = u64::MAX - (u64::MAX % n + 1) % n;
        loop {
            let r = self.0.next_u64();
            if r <= zone {
                return (r % n) as usize;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first(seed: u64, stream: u64, n: usize) -> Vec<f64> {
        let mut s = Stream::new(seed, stream);
        (0..n).map(|_| s.uniform()).collect()
    }

    #[test]
    fn same_key_same_numbers_other_key_other_numbers() {
        let a = first(7, 3, 8);
        assert_eq!(a, first(7, 3, 8));
        assert_ne!(a, first(7, 4, 8));
        assert_ne!(a, first(8, 3, 8));
        assert!(a.iter().all(|u| (0.0..1.0).contains(u)));
    }

    #[test]
    fn golden_first_numbers() {
        // The first numbers of stream (1, 0), recorded once: a change of generator,
        // seeding or conversion shows here (Monte Carlo points and gust records are drawn
        // from these streams, and their reproducibility across releases is a contract).
        let mut s = Stream::new(1, 0);
        let got = [s.uniform(), s.uniform(), s.normal(), s.index(10) as f64];
        assert_eq!(got.map(f64::to_bits), GOLDEN);
    }
    const GOLDEN: [u64; 4] = [
        4600922157057517826,
        4590456677328490120,
        4598320954113394175,
        4613937818241073152,
    ];

    #[test]
    fn normal_draws_are_within_the_bound() {
        let smallest = 1.0 / (1u64 << 53) as f64;
        assert!(libm::sqrt(-2.0 * libm::log(smallest)) <= NORMAL_BOUND);
        let mut s = Stream::new(3, 9);
        assert!((0..100_000).all(|_| s.normal().abs() <= NORMAL_BOUND));
    }

    #[test]
    fn moments_of_uniform_and_normal() {
        let mut s = Stream::new(42, 0);
        let n = 200_000;
        let (mut su, mut su2, mut sz, mut sz2, mut sz4) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = s.uniform();
            su += u;
            su2 += u * u;
            let z = s.normal();
            sz += z;
            sz2 += z * z;
            sz4 += z * z * z * z;
        }
        let n = n as f64;
        // Standard errors: mean of U ±0.00065, E[U²] ±0.00067, mean of Z ±0.0022,
        // E[Z²] ±0.0032, E[Z⁴] ±0.022; bounds at about 5 standard errors.
        assert!((su / n - 0.5).abs() < 0.004, "{}", su / n);
        assert!((su2 / n - 1.0 / 3.0).abs() < 0.004, "{}", su2 / n);
        assert!((sz / n).abs() < 0.012, "{}", sz / n);
        assert!((sz2 / n - 1.0).abs() < 0.016, "{}", sz2 / n);
        assert!((sz4 / n - 3.0).abs() < 0.12, "{}", sz4 / n);
    }

    #[test]
    fn index_covers_every_value_evenly() {
        let mut s = Stream::new(5, 1);
        let mut counts = [0usize; 3];
        for _ in 0..30_000 {
            counts[s.index(3)] += 1;
        }
        for c in counts {
            assert!((c as f64 - 10_000.0).abs() < 500.0, "{counts:?}");
        }
    }
}
