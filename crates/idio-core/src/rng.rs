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
/// Area of every layer (the recurrence's constant: the edges are a constant record of it).
#[cfg(test)]
const V: f64 = 9.912_563_035_262_17e-3;

#[derive(Debug)]
struct Tables {
    /// Layer edges x[0] > x[1] = R > ... > x[128] = 0.
    x: [f64; LAYERS + 1],
    /// x[i + 1] / x[i]: the share of layer i inside the curve for sure.
    ratio: [f64; LAYERS],
}

/// The layer edges' bits, from [`computed_edges`] (a test checks every bit). A constant, not
/// a value built on first use: a process that forks while another thread builds a lazily made
/// table leaves its child waiting forever for a build that stays in the parent.
const EDGE_BITS: [u64; LAYERS + 1] = [
    0x400db4668fe7e4a4,
    0x400b8a7c476d2be8,
    0x4009c8e0c7c8098f,
    0x4008aa73e440ffbc,
    0x4007d45eb36eb842,
    0x4007279dd4ac3f9d,
    0x400695c2be68edc9,
    0x400616dff7c8f54a,
    0x4005a61edf7e8f32,
    0x40054052012a04a4,
    0x4004e3456b0e3a1b,
    0x40048d61806d6010,
    0x40043d75b60bca1d,
    0x4003f29848d3b416,
    0x4003ac11b8e206d6,
    0x4003694f3a3740d9,
    0x400329d9725e32f7,
    0x4002ed4df8099571,
    0x4002b35aa5ebee3e,
    0x40027bba2b5dbc92,
    0x400246317a6b53c0,
    0x4002128dd36bdf09,
    0x4001e0a342cf08f6,
    0x4001b04b731f6bcc,
    0x40018164be0c1c39,
    0x400153d16d45743d,
    0x40012777201834f3,
    0x4000fc3e4d95f278,
    0x4000d211dd28b00f,
    0x4000a8ded0ec371a,
    0x40008093fe3e40e1,
    0x40005921d1c4d769,
    0x4000327a1cc4cf5e,
    0x40000c8fea1720d4,
    0x3fffceaeb2ca5f17,
    0x3fff858aff31cbf0,
    0x3fff3da097460823,
    0x3ffef6dcddc7d392,
    0x3ffeb12e91486bbc,
    0x3ffe6c85a849b015,
    0x3ffe28d331c6723c,
    0x3ffde609397e09b9,
    0x3ffda41aaf79a344,
    0x3ffd62fb52580b86,
    0x3ffd229f9bfeefdb,
    0x3ffce2fcb05f8c34,
    0x3ffca4084e091e34,
    0x3ffc65b8c04dbac2,
    0x3ffc2804d2c6b16f,
    0x3ffbeae3c60cd0e4,
    0x3ffbae4d457ee119,
    0x3ffb72395df5b73b,
    0x3ffb36a075498d64,
    0x3ffafb7b428fe7a1,
    0x3ffac0c2c6fc6382,
    0x3ffa867047516e4f,
    0x3ffa4c7d45d01a31,
    0x3ffa12e37c983369,
    0x3ff9d99cd86b58b4,
    0x3ff9a0a373c73f21,
    0x3ff967f1924c7b06,
    0x3ff92f819c682bf5,
    0x3ff8f74e1b37c6b8,
    0x3ff8bf51b49ef337,
    0x3ff88787278810a6,
    0x3ff84fe9484873b9,
    0x3ff81872fd21db73,
    0x3ff7e11f3adaeb92,
    0x3ff7a9e90168b8ee,
    0x3ff772cb58a39dd6,
    0x3ff73bc14d01a2c9,
    0x3ff704c5ec50cb81,
    0x3ff6cdd4426b88a5,
    0x3ff696e755e16b84,
    0x3ff65ffa248e016d,
    0x3ff62907a0176ebf,
    0x3ff5f20aaa4dfc1a,
    0x3ff5bafe11654817,
    0x3ff583dc8bff3219,
    0x3ff54ca0b4ffd349,
    0x3ff515450720f455,
    0x3ff4ddc3d83a5b84,
    0x3ff4a617543306cc,
    0x3ff46e39778de063,
    0x3ff436240982ad9d,
    0x3ff3fdd09591d2a4,
    0x3ff3c538647ef792,
    0x3ff38c54749b9033,
    0x3ff3531d7146a43e,
    0x3ff3198ba982d911,
    0x3ff2df97057e7efb,
    0x3ff2a536fae30e33,
    0x3ff26a627fb9d120,
    0x3ff22f0ffbaa1e55,
    0x3ff1f335374a10f8,
    0x3ff1b6c7492c9735,
    0x3ff179ba80463fec,
    0x3ff13c024b2c7ec6,
    0x3ff0fd911b97f236,
    0x3ff0be58456ff4ae,
    0x3ff07e47d87a40f6,
    0x3ff03d4e7391c5b7,
    0x3feff6b21fffe31a,
    0x3fef70a5866c8f46,
    0x3feee848e956826f,
    0x3fee5d6909f51b6a,
    0x3fedcfccc51c59f0,
    0x3fed3f340dda611c,
    0x3fecab56ac6a38d3,
    0x3fec13e2b014e85c,
    0x3feb787a7c516f3b,
    0x3fead8b2506a137c,
    0x3fea340d1baf5b18,
    0x3fe989f85c753b2c,
    0x3fe8d9c6a9d35e3d,
    0x3fe822a858af0e7d,
    0x3fe763a1600eec74,
    0x3fe69b7b213f3f69,
    0x3fe5c8afdbf0217b,
    0x3fe4e94c08c0bab7,
    0x3fe3fabee1911cd7,
    0x3fe2f98d6bb4f41f,
    0x3fe1e0ce6b5969b3,
    0x3fe0a936da5e55ad,
    0x3fde8e576e43fbef,
    0x3fdb4c8fece48e83,
    0x3fd73949184db9df,
    0x3fd16db47e193e1a,
    0x0000000000000000,
];

static TABLES: Tables = {
    let mut x = [0.0; LAYERS + 1];
    let mut ratio = [0.0; LAYERS];
    let mut i = 0;
    while i <= LAYERS {
        x[i] = f64::from_bits(EDGE_BITS[i]);
        i += 1;
    }
    i = 0;
    while i < LAYERS {
        ratio[i] = x[i + 1] / x[i];
        i += 1;
    }
    Tables { x, ratio }
};

fn tables() -> &'static Tables {
    &TABLES
}

/// Doornik's recurrence for the layer edges, of which [`EDGE_BITS`] is the record.
#[cfg(test)]
fn computed_edges() -> [f64; LAYERS + 1] {
    let mut x = [0.0; LAYERS + 1];
    let mut f = (-0.5 * R * R).exp();
    x[0] = V / f;
    x[1] = R;
    for i in 2..LAYERS {
        x[i] = (-2.0 * (V / x[i - 1] + f).ln()).sqrt();
        f = (-0.5 * x[i] * x[i]).exp();
    }
    x[LAYERS] = 0.0;
    x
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
    /// The ziggurat with its tables.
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
                    let a = crate::math::ln(1.0 - unit(rng.next_u64())) / R;
                    let b = crate::math::ln(1.0 - unit(rng.next_u64()));
                    if -2.0 * b >= a * a {
                        return if u < 0.0 { a - R } else { R - a };
                    }
                }
            }
            // The wedge between layer i's rectangle and the curve.
            let x = u * t.x[i];
            let f0 = crate::math::exp(-0.5 * (t.x[i] * t.x[i] - x * x));
            let f1 = crate::math::exp(-0.5 * (t.x[i + 1] * t.x[i + 1] - x * x));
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

    /// Against the host's `exp`, `ln` and `sqrt` (the constants were recorded with glibc's):
    /// a C library whose `exp` or `ln` rounds differently in the last bit fails this without
    /// the constants being wrong.
    #[test]
    fn the_constant_edges_are_the_recurrence_bit_for_bit() {
        let computed = computed_edges();
        for (i, (got, want)) in tables().x.iter().zip(computed).enumerate() {
            assert_eq!(got.to_bits(), want.to_bits(), "edge {i}");
        }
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
