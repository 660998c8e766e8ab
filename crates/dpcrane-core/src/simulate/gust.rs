//! Gusts: a horizontal force on the payload as first-order filtered white noise.
//!
//! The gust g(t) is the stationary Ornstein–Uhlenbeck process
//! dg = −g / τ dt + σ √(2 / τ) dW (standard deviation σ = `plant.gust_intensity`,
//! correlation time τ = `plant.gust_time_constant`: E[g(t) g(t + s)] = σ² e^(−|s|/τ)).
//! It is sampled exactly at the RK4 steps t_n = n h and held over each step:
//!
//! ```text
//! g_0 = σ ξ_0,   g_{n+1} = a g_n + σ √(1 − a²) ξ_{n+1},   a = e^(−h/τ)
//! ```
//!
//! with ξ_n the standard normals of the [`Stream`] keyed by `(plant.seed, GUST_STREAM)`,
//! so a record depends on the seed, σ, τ and h only, and is the same on every platform
//! (a and √(1 − a²) from `libm`, 1 − a² as −expm1(−2h/τ)).

use crate::random::Stream;

/// The stream of a gust record within its seed ("gusts" in ASCII, so that it differs
/// from the small stream indices other users of a seed take).
pub const GUST_STREAM: u64 = u64::from_le_bytes(*b"gusts\0\0\0");

/// A gust record (module docs): [`Gusts::value`] is g_n, [`Gusts::advance`] steps to
/// g_{n+1}.
#[derive(Debug, Clone)]
pub struct Gusts {
    stream: Stream,
    a: f64,
    b: f64,
    value: f64,
}

impl Gusts {
    /// The record of standard deviation `intensity` (N) and correlation time
    /// `time_constant` (s) sampled every `dt` s, from seed `seed`, at its stationary start.
    pub fn new(intensity: f64, time_constant: f64, dt: f64, seed: u64) -> Self {
        let r = dt / time_constant;
        let mut stream = Stream::new(seed, GUST_STREAM);
        let value = intensity * stream.normal();
        Self {
            stream,
            a: libm::exp(-r),
            b: intensity * libm::sqrt(-libm::expm1(-2.0 * r)),
            value,
        }
    }

    /// The gust force held over the current step, N.
    #[inline(always)]
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Steps to the next sample.
    #[inline]
    pub fn advance(&mut self) {
        let xi = self.stream.normal();
        self.value = self.a.mul_add(self.value, self.b * xi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Standard deviation and lag-one correlation of n samples.
    fn moments(g: &mut Gusts, n: usize) -> (f64, f64) {
        let xs: Vec<f64> = (0..n)
            .map(|_| {
                let v = g.value();
                g.advance();
                v
            })
            .collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let cov = xs
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / (n - 1) as f64;
        (var.sqrt(), cov / var)
    }

    #[test]
    fn gusts_have_the_requested_std_and_correlation_time() {
        // 2·10⁶ samples at h = τ/10 span 2·10⁵ correlation times: the standard errors are
        // about 0.2 % on σ and 0.4 % on τ, the bounds 5 %. Two steps h (one coarse) check
        // that the discretization is exact, not a first-order approximation.
        for (sigma, tau, dt) in [(0.5, 1.0, 0.1), (2.0, 0.3, 0.15)] {
            let mut g = Gusts::new(sigma, tau, dt, 7);
            let (sd, rho) = moments(&mut g, 2_000_000);
            let tau_hat = -dt / rho.ln();
            println!("σ {sigma}, τ {tau}, h {dt}: measured σ {sd:.5}, τ {tau_hat:.5}");
            assert!((sd / sigma - 1.0).abs() < 0.05, "σ {sd} vs {sigma}");
            assert!((tau_hat / tau - 1.0).abs() < 0.05, "τ {tau_hat} vs {tau}");
            // Tighter than the contract, to catch a biased formula: within 1 %.
            assert!((sd / sigma - 1.0).abs() < 0.01, "σ {sd} vs {sigma}");
            assert!((tau_hat / tau - 1.0).abs() < 0.02, "τ {tau_hat} vs {tau}");
        }
    }

    #[test]
    fn gusts_are_stationary_from_the_first_sample() {
        // The first sample over many seeds has the stationary standard deviation.
        let n = 20_000;
        let s2: f64 = (0..n)
            .map(|seed| Gusts::new(1.5, 2.0, 1e-3, seed).value().powi(2))
            .sum();
        let sd = (s2 / n as f64).sqrt();
        assert!((sd / 1.5 - 1.0).abs() < 0.03, "{sd}");
    }

    #[test]
    fn the_same_seed_gives_the_same_record() {
        let record = |seed| {
            let mut g = Gusts::new(0.5, 1.0, 1e-3, seed);
            (0..1000)
                .map(|_| {
                    let v = g.value();
                    g.advance();
                    v.to_bits()
                })
                .collect::<Vec<u64>>()
        };
        assert_eq!(record(3), record(3));
        assert_ne!(record(3), record(4));
        // The first samples of seed 1, recorded once: a change of the generator, the
        // stream key or the recurrence shows here.
        let mut g = Gusts::new(0.5, 1.0, 1e-3, 1);
        let first = [g.value(), {
            g.advance();
            g.value()
        }];
        assert_eq!(first.map(f64::to_bits), GOLDEN);
    }
    const GOLDEN: [u64; 2] = [13810379916297541690, 13803089849467362908];
}
