//! Seeded, portable random streams.
//!
//! Every random stream is ChaCha8 (`rand_chacha`), keyed by the run's seed through
//! `SeedableRng::seed_from_u64` and separated by ChaCha's stream number, so the same seed
//! gives the same numbers on every platform and adding one use of randomness (say sensor
//! noise) never shifts the draws of another (say the probabilistic choices).

use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;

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

/// The largest seed: seeds are integers in [0, 2**63), so that every seed is also a signed
/// 64-bit integer (the results store keeps seeds as SQLite INTEGER).
pub const MAX_SEED: u64 = i64::MAX as u64;

/// Checks that `seed` is at most [`MAX_SEED`].
pub fn check_seed(seed: u64) -> Result<u64, crate::error::Error> {
    if seed > MAX_SEED {
        return Err(crate::error::Error::InvalidSeed { seed });
    }
    Ok(seed)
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
    unit(rng.next_u64())
}

/// The top 53 bits of `bits` as a uniform value in [0, 1).
#[inline]
fn unit(bits: u64) -> f64 {
    // Through i64: 53 bits are exact either way, and a signed conversion is one instruction
    // on x86-64 where an unsigned one is several.
    ((bits >> 11) as i64) as f64 * (1.0 / (1u64 << 53) as f64)
}

const LAYERS: usize = 128;
/// Start of the tail (the right edge of the base layer).
const R: f64 = 3.442_619_855_899;
/// Area of every layer.
const V: f64 = 9.912_563_035_262_17e-3;

#[derive(Debug)]
struct Tables {
    /// Layer edges x[0] > x[1] = R > ... > x[128] = 0.
    x: [f64; LAYERS + 1],
    /// x[i + 1] / x[i]: the share of layer i inside the curve for sure.
    ratio: [f64; LAYERS],
}

fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut x = [0.0; LAYERS + 1];
        let mut f = (-0.5 * R * R).exp();
        x[0] = V / f;
        x[1] = R;
        for i in 2..LAYERS {
            x[i] = (-2.0 * (V / x[i - 1] + f).ln()).sqrt();
            f = (-0.5 * x[i] * x[i]).exp();
        }
        x[LAYERS] = 0.0;
        let mut ratio = [0.0; LAYERS];
        for i in 0..LAYERS {
            ratio[i] = x[i + 1] / x[i];
        }
        Tables { x, ratio }
    })
}

/// A standard normal deviate: a ziggurat (Marsaglia and Tsang's method with Doornik's
/// 128-layer tables), one 64-bit draw and a multiply for 99% of samples (sensor noise draws
/// one per reading, where Box-Muller's logarithm and cosine cost half a sensor update). It
/// is exact, not an approximation of the normal law.
#[inline]
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    Ziggurat::new().sample(rng)
}

/// The ziggurat of [`standard_normal`] with its tables fetched once, for loops of many draws
/// (a scan's readings): the common case inlines to a draw, a compare and a multiply, the
/// rest (about 1% of draws) is out of line. The same draws as [`standard_normal`].
#[derive(Debug, Clone, Copy)]
pub struct Ziggurat {
    t: &'static Tables,
}

impl Default for Ziggurat {
    fn default() -> Self {
        Ziggurat::new()
    }
}

/// One draw's layer (the low 7 bits) and point in it, uniform in (-1, 1) from the 53 high
/// bits.
#[inline(always)]
fn layer_and_point<R: Rng + ?Sized>(rng: &mut R) -> (usize, f64) {
    let bits = rng.next_u64();
    ((bits & 0x7f) as usize, 2.0 * unit(bits) - 1.0)
}

impl Ziggurat {
    pub fn new() -> Ziggurat {
        Ziggurat { t: tables() }
    }

    /// One standard normal deviate.
    #[inline(always)]
    pub fn sample<R: Rng + ?Sized>(self, rng: &mut R) -> f64 {
        let (i, u) = layer_and_point(rng);
        if u.abs() < self.t.ratio[i] {
            return u * self.t.x[i];
        }
        self.beyond_the_rectangle(i, u, rng)
    }

    /// A draw `(i, u)` outside layer `i`'s sure rectangle: the tail or the wedge, and a fresh
    /// draw whenever those reject.
    #[cold]
    #[inline(never)]
    fn beyond_the_rectangle<R: Rng + ?Sized>(self, mut i: usize, mut u: f64, rng: &mut R) -> f64 {
        let t = self.t;
        loop {
            if i == 0 {
                // The tail beyond R (Marsaglia's method).
                loop {
                    let a = (1.0 - unit(rng.next_u64())).ln() / R;
                    let b = (1.0 - unit(rng.next_u64())).ln();
                    if -2.0 * b >= a * a {
                        return if u < 0.0 { a - R } else { R - a };
                    }
                }
            }
            // The wedge between layer i's rectangle and the curve.
            let x = u * t.x[i];
            let f0 = (-0.5 * (t.x[i] * t.x[i] - x * x)).exp();
            let f1 = (-0.5 * (t.x[i + 1] * t.x[i + 1] - x * x)).exp();
            if f1 + unit(rng.next_u64()) * (f0 - f1) < 1.0 {
                return x;
            }
            (i, u) = layer_and_point(rng);
            if u.abs() < t.ratio[i] {
                return u * t.x[i];
            }
        }
    }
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
    fn uniform_is_in_range() {
        let mut r = stream_rng(1, Stream::SensorNoise);
        for _ in 0..20_000 {
            assert!((0.0..1.0).contains(&uniform01(&mut r)));
        }
    }

    #[test]
    fn the_ziggurat_is_standard_normal() {
        let mut rng = stream_rng(11, Stream::SensorNoise);
        let n = 400_000;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        let (mut beyond1, mut beyond2, mut beyond3) = (0, 0, 0);
        for _ in 0..n {
            let z = standard_normal(&mut rng);
            assert!(z.is_finite());
            s1 += z;
            s2 += z * z;
            s4 += z * z * z * z;
            beyond1 += (z.abs() > 1.0) as usize;
            beyond2 += (z.abs() > 2.0) as usize;
            beyond3 += (z.abs() > 3.0) as usize;
        }
        let nf = n as f64;
        let mean = s1 / nf;
        let var = s2 / nf - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        assert!((s4 / nf - 3.0).abs() < 0.06, "fourth moment {}", s4 / nf);
        // Two-sided tail shares of the normal law: 0.3173, 0.0455, 0.0027.
        assert!((beyond1 as f64 / nf - 0.3173).abs() < 0.004);
        assert!((beyond2 as f64 / nf - 0.0455).abs() < 0.0015);
        assert!((beyond3 as f64 / nf - 0.0027).abs() < 0.0004);
    }

    #[test]
    fn the_tables_close_at_zero() {
        let t = tables();
        assert!((t.x[1] - R).abs() < 1e-12);
        // The top layer ends at the mode: x[127] is small and positive.
        assert!(t.x[LAYERS - 1] > 0.0 && t.x[LAYERS - 1] < 0.3, "{}", t.x[LAYERS - 1]);
        assert!(t.x.windows(2).all(|w| w[0] > w[1]));
    }
}
