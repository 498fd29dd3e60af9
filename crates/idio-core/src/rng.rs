//! Seeded, portable random streams.
//!
//! Every random stream is ChaCha8 (`rand_chacha`), keyed by the run's seed through
//! `SeedableRng::seed_from_u64` and separated by ChaCha's stream number, so the same seed
//! gives the same numbers on every platform and adding one use of randomness (say sensor
//! noise) never shifts the draws of another (say the probabilistic choices).

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// The independent uses of randomness in a run. The discriminant is the ChaCha stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u64)]
pub enum Stream {
    /// The probabilistic antibody choices of R1-R9.
    Choice = 0,
    /// The start-pose jitter.
    StartPose = 1,
    /// Laser and sonar noise.
    SensorNoise = 2,
}

/// The generator type of every stream.
pub type StreamRng = ChaCha8Rng;

/// The generator for one stream of one seed.
pub fn stream_rng(seed: u64, stream: Stream) -> StreamRng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream as u64);
    rng
}

/// A uniform draw in [0, 1) with 53 random bits.
#[inline]
pub fn uniform01<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal draw (Box-Muller; one draw per call, the pair's twin is discarded so
/// the stream position depends only on the number of calls).
#[inline]
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = 1.0 - uniform01(rng); // (0, 1]: ln is finite
    let u2 = uniform01(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_independent_and_reproducible() {
        let a: Vec<u64> = (0..4).map(|_| stream_rng(7, Stream::Choice).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let mut c = stream_rng(7, Stream::Choice);
        let mut n = stream_rng(7, Stream::SensorNoise);
        assert_ne!(c.next_u64(), n.next_u64());
    }

    #[test]
    fn uniform_and_normal_are_in_range() {
        let mut r = stream_rng(1, Stream::SensorNoise);
        let mut sum = 0.0;
        let mut sq = 0.0;
        for _ in 0..20_000 {
            let u = uniform01(&mut r);
            assert!((0.0..1.0).contains(&u));
            let z = standard_normal(&mut r);
            assert!(z.is_finite());
            sum += z;
            sq += z * z;
        }
        let mean = sum / 20_000.0;
        let var = sq / 20_000.0 - mean * mean;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "var {var}");
    }
}
