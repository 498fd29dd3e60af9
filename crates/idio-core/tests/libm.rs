#![allow(clippy::unwrap_used)]
//! How far a `no_std` build's float functions (`libm`'s) are from a std build's (the
//! platform's), on the arguments the controller and the ziggurat give them: `sqrt` is
//! correctly rounded in both, so equal; `exp`, `ln` and `hypot` are within one unit in the
//! last place. A std build never calls `libm` (`src/math.rs`), so its results are std's;
//! docs/embedding.md reports the shares that differ (`cargo test -p idio-core --test libm
//! -- --nocapture`).

use idio_core::rng::{Stream, stream_rng, uniform01};

const DRAWS: usize = 200_000;

/// The largest difference in units in the last place, and the share of arguments where the
/// two differ at all.
fn compare(
    name: &str,
    args: impl Fn(f64, f64) -> (f64, f64),
    std: impl Fn(f64, f64) -> f64,
    libm: impl Fn(f64, f64) -> f64,
) -> (u64, f64) {
    let mut rng = stream_rng(5, Stream::SensorNoise);
    let (mut worst, mut differ) = (0u64, 0usize);
    for _ in 0..DRAWS {
        let (x, y) = args(uniform01(&mut rng), uniform01(&mut rng));
        let (a, b) = (std(x, y), libm(x, y));
        assert!(a.is_finite() && b.is_finite() && a.signum() == b.signum(), "{name}({x}, {y}): {a} vs {b}");
        let ulps = a.to_bits().abs_diff(b.to_bits());
        worst = worst.max(ulps);
        differ += (ulps != 0) as usize;
    }
    let share = differ as f64 / DRAWS as f64;
    println!("{name}: {differ} of {DRAWS} arguments differ ({:.4}%), by at most {worst} ulp", 100.0 * share);
    (worst, share)
}

#[test]
fn sqrt_is_the_same_and_exp_ln_hypot_are_within_one_ulp() {
    // RM's similarity: the root of a sum of two squares of spans in [0, 1].
    let (worst, _) = compare("sqrt", |u, v| (2.0 * u * u + v, 0.0), |x, _| x.sqrt(), |x, _| libm::sqrt(x));
    assert_eq!(worst, 0);
    // RM's softmax (score - top, at most 0) and the ziggurat's wedge (down to -x0^2 / 2).
    let (worst, _) = compare("exp", |u, _| (-50.0 * u, 0.0), |x, _| x.exp(), |x, _| libm::exp(x));
    assert!(worst <= 1, "exp: {worst} ulp");
    // The ziggurat's tail: ln(1 - u), u uniform in [0, 1).
    let (worst, _) = compare("ln", |u, _| (1.0 - u, 0.0), |x, _| x.ln(), |x, _| libm::log(x));
    assert!(worst <= 1, "ln: {worst} ulp");
    // The net-progress rules' distances, metres.
    let (worst, _) = compare("hypot", |u, v| (40.0 * u - 20.0, 40.0 * v - 20.0), f64::hypot, libm::hypot);
    assert!(worst <= 1, "hypot: {worst} ulp");
}
