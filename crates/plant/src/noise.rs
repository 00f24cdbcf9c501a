//! Seeded Gaussian sensor noise shared by the plants: one ChaCha8 generator per plant,
//! drawn from only for the sensors whose standard deviation is above zero, so a noiseless
//! plant draws nothing and gives the exact state, and a given seed gives the same noise
//! on every machine.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A seeded source of zero-mean Gaussian samples.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    rng: ChaCha8Rng,
}

impl NoiseSource {
    /// A source seeded with `seed` (the scenario's `seed(n)`).
    pub fn new(seed: u64) -> Self {
        NoiseSource {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One sample of N(0, std²); exactly 0, without drawing, when `std` is not above 0.
    pub fn sample(&mut self, std: f64) -> f64 {
        if std > 0.0 {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            std * z
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_have_the_asked_moments_and_repeat_with_the_seed() {
        let n = 200_000;
        let std = 0.3;
        let mut a = NoiseSource::new(7);
        let xs: Vec<f64> = (0..n).map(|_| a.sample(std)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // Standard errors: mean std/sqrt(n) = 6.7e-4, std about std/sqrt(2n) = 4.7e-4.
        assert!(mean.abs() < 4.0 * std / (n as f64).sqrt(), "mean {mean}");
        assert!(
            (var.sqrt() - std).abs() < 4.0 * std / (2.0 * n as f64).sqrt(),
            "std {}",
            var.sqrt()
        );
        let mut b = NoiseSource::new(7);
        assert!(xs
            .iter()
            .take(1000)
            .all(|&x| x.to_bits() == b.sample(std).to_bits()));
        let mut c = NoiseSource::new(8);
        assert_ne!(xs[0].to_bits(), c.sample(std).to_bits());
    }

    #[test]
    fn zero_std_draws_nothing() {
        let mut a = NoiseSource::new(3);
        let mut b = NoiseSource::new(3);
        for _ in 0..10 {
            assert_eq!(a.sample(0.0), 0.0);
        }
        assert_eq!(a.sample(1.0).to_bits(), b.sample(1.0).to_bits());
    }
}
