//! Range noise: Gaussian, drawn from the run's sensor-noise stream with the core's
//! ziggurat sampler (`idio_core::rng::Ziggurat`).

use idio_core::rng::Ziggurat;
use rand_chacha::ChaCha8Rng;

/// A range reading `t` with Gaussian noise of deviation `sigma`, kept in [0, max]. A zero
/// sigma draws nothing, so turning noise off leaves the stream untouched.
#[inline]
pub fn perturb(t: f64, max: f64, sigma: f64, rng: &mut ChaCha8Rng) -> f64 {
    perturb_with(Ziggurat::new(), t, max, sigma, rng)
}

#[inline(always)]
fn perturb_with(z: Ziggurat, t: f64, max: f64, sigma: f64, rng: &mut ChaCha8Rng) -> f64 {
    if sigma > 0.0 {
        // `f64::clamp(0.0, max)` without its check that 0 <= max (the ranges are positive).
        let r = t + sigma * z.sample(rng);
        let r = if r < 0.0 { 0.0 } else { r };
        if r > max { max } else { r }
    } else {
        t
    }
}

/// One range reading: the hit distance `hit` with noise (see [`perturb`]), or `max` when the
/// ray hit nothing.
#[inline]
pub fn reading(hit: Option<f64>, max: f64, sigma: f64, rng: &mut ChaCha8Rng) -> f64 {
    hit.map_or(max, |t| perturb(t, max, sigma, rng))
}

/// The readings of many rays in ray order, as [`reading`] gives them one by one (the same
/// draws), into `out`.
#[inline]
pub fn readings(
    out: &mut [f64],
    hits: impl IntoIterator<Item = Option<f64>>,
    max: f64,
    sigma: f64,
    rng: &mut ChaCha8Rng,
) {
    let z = Ziggurat::new();
    for (r, hit) in out.iter_mut().zip(hits) {
        *r = match hit {
            Some(t) => perturb_with(z, t, max, sigma, rng),
            None => max,
        };
    }
}
