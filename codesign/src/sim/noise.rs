//! Sensor noise and the seed discipline.
//!
//! Every trial's random stream derives from `(problem seed, disturbance index, trial index)`
//! alone ([`trial_seed`]), so results do not depend on thread count or order, and every
//! candidate parameter value sees the same noise (common random numbers).

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// Noise of one measured state: additive Gaussian, then quantisation.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StateNoise {
    /// Standard deviation of the additive Gaussian noise (state units).
    pub std: f64,
    /// Quantisation step (state units; `2 pi / counts_per_rev` for an encoder on an angle);
    /// `0` means none.
    pub resolution: f64,
}

/// Noise on every state the controller measures.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct NoiseModel {
    /// Per state; empty means noiseless.
    pub states: Vec<StateNoise>,
}

impl NoiseModel {
    /// Whether there is any noise at all.
    pub fn is_noiseless(&self) -> bool {
        self.states
            .iter()
            .all(|s| s.std == 0.0 && s.resolution == 0.0)
    }

    /// A sampler for one trial.
    pub fn sampler(&self, seed: u64) -> NoiseSampler<'_> {
        NoiseSampler {
            model: self,
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }
}

/// Draws the measurement noise of one trial.
#[derive(Debug)]
pub struct NoiseSampler<'a> {
    model: &'a NoiseModel,
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl NoiseSampler<'_> {
    fn uniform(&mut self) -> f64 {
        // 53 random bits in (0, 1)
        ((self.rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal draw (Box-Muller, both values used).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// Writes the measured state `y = quantise(x + noise)`.
    #[inline]
    pub fn measure(&mut self, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
        if self.model.states.is_empty() {
            return;
        }
        for i in 0..y.len().min(self.model.states.len()) {
            let s = self.model.states[i];
            if s.std > 0.0 {
                y[i] += s.std * self.normal();
            }
            if s.resolution > 0.0 {
                y[i] = (y[i] / s.resolution).round() * s.resolution;
            }
        }
    }
}

/// The golden-ratio increment of SplitMix64.
pub const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function (Steele, Lea and Flood 2014): a bijective 64-bit mixer.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One SplitMix64 step from state `z`.
pub fn splitmix64(z: u64) -> u64 {
    mix64(z.wrapping_add(GOLDEN))
}

/// The seed of trial `trial` of disturbance `disturbance` under problem seed `seed`.
pub fn trial_seed(seed: u64, disturbance: usize, trial: usize) -> u64 {
    splitmix64(splitmix64(splitmix64(seed) ^ disturbance as u64) ^ (trial as u64).rotate_left(32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_and_repeat() {
        assert_eq!(trial_seed(1, 2, 3), trial_seed(1, 2, 3));
        assert_ne!(trial_seed(1, 2, 3), trial_seed(1, 3, 2));
        assert_ne!(trial_seed(1, 0, 0), trial_seed(2, 0, 0));
    }

    #[test]
    fn normal_draws_have_unit_variance() {
        let m = NoiseModel::default();
        let mut s = m.sampler(7);
        let n = 20000;
        let v: Vec<f64> = (0..n).map(|_| s.normal()).collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.05, "{var}");
    }

    #[test]
    fn quantisation_rounds_to_the_step() {
        let m = NoiseModel {
            states: vec![StateNoise {
                std: 0.0,
                resolution: 0.1,
            }],
        };
        let mut s = m.sampler(1);
        let mut y = [0.0];
        s.measure(&[0.26], &mut y);
        assert!((y[0] - 0.3).abs() < 1e-12);
    }
}
