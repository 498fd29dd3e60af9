//! Range noise: Gaussian, drawn from the run's sensor-noise stream.
//!
//! A sensor update draws one normal deviate per reading (369 of them), so the sampler is a
//! ziggurat (Marsaglia and Tsang's method with Doornik's 128-layer tables): one 64-bit draw
//! and a multiply for 99% of samples, where Box-Muller's logarithm and cosine took half the
//! time of a whole sensor update. It is exact (not an approximation of the normal law) and,
//! like every stream of a run, a pure function of the seed.

use std::sync::OnceLock;

use rand_chacha::ChaCha8Rng;
use rand_core::Rng;

const LAYERS: usize = 128;
/// Start of the tail (the right edge of the base layer).
const R: f64 = 3.442_619_855_899;
/// Area of every layer.
const V: f64 = 9.912_563_035_262_17e-3;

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

#[inline]
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal deviate.
#[inline]
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let t = tables();
    loop {
        let bits = rng.next_u64();
        let i = (bits & 0x7f) as usize;
        // Uniform in (-1, 1) from the 53 high bits.
        let u = 2.0 * unit(bits) - 1.0;
        if u.abs() < t.ratio[i] {
            return u * t.x[i];
        }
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
    }
}

/// A range reading `t` with Gaussian noise of deviation `sigma`, kept in [0, max]. A zero
/// sigma draws nothing, so turning noise off leaves the stream untouched.
#[inline]
pub fn perturb(t: f64, max: f64, sigma: f64, rng: &mut ChaCha8Rng) -> f64 {
    if sigma > 0.0 { (t + sigma * standard_normal(rng)).clamp(0.0, max) } else { t }
}

#[cfg(test)]
mod tests {
    use super::*;
    use idio_core::rng::{Stream, stream_rng};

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
