//! The sonars' rays: a few single rays from origins close together, each cast with the fan
//! kernel's exact tests (so each reads the bits parry's tree walk reads) but without a
//! fan's bearings, which a lone ray has no use for.

use rapier2d::math::Real;
use rapier2d::parry::query::Ray;

use super::exact::{BLOCK, Exact, Kind, cuboids_on_ray, exact};
use super::set::{FanSet, Grid};

/// Rays from a few origins within `radius` of `centre` (the sonars), each cast as the fan
/// kernel casts one ray: `out[i]` becomes the nearest parry time of impact of ray `i`
/// (origin, f32 direction) within `max`, or `f32::INFINITY`.
///
/// With a grid, each ray walks the cells it crosses, nearest first, testing their solids (a
/// cell of boxes eight at a time), until its nearest hit lies within the cell it is in. Without one, the solids whose box
/// lies within `max` of some origin are gathered once, nearest first (in `candidates`,
/// scratch, as squared box distance's bits << 32 | index); each ray then tests those whose
/// box, widened by a millimetre, its slab test meets, until the next box is farther than its
/// nearest hit so far.
#[allow(clippy::too_many_arguments)]
pub(crate) fn cast_rays(
    set: &FanSet,
    centre: [f64; 2],
    radius: f64,
    rays: &[([f64; 2], [f32; 2])],
    max: f32,
    out: &mut [f32],
    candidates: &mut Vec<u64>,
    polygon_cast: impl Fn(&Exact, &Ray) -> Option<f32>,
) {
    if let Some(Grid { cells: grid, lanes, only_cuboids }) = &set.grid {
        for (t, &(origin, [dx, dy])) in out.iter_mut().zip(rays) {
            let o32 = (origin[0] as Real, origin[1] as Real);
            let o = [f64::from(o32.0), f64::from(o32.1)];
            // A hit at parry's time `max` can lie a few f32 ulps beyond it.
            let end = f64::from(max) * (1.0 + 1e-6) + 1e-3;
            let mut ray = OneRay::new(dx, dy);
            grid.walk(o, [f64::from(dx), f64::from(dy)], end, |cell, t_out| {
                if only_cuboids[cell] {
                    ray.keep(cuboids_on_ray(lanes, grid.entries_of(cell), o32, (dx, dy), max));
                } else {
                    for &k in grid.solids_in(cell) {
                        ray.cast(&set.solids[k as usize].exact, o32, max, &polygon_cast);
                    }
                }
                // Done when the nearest hit lies within the cells walked (less f64's
                // rounding of the cell's bounds).
                f64::from(ray.t()) > t_out - 1e-9
            });
            *t = ray.t();
        }
        return;
    }
    let boxes = &set.boxes;
    let reach = f64::from(max) + radius + 1e-3;
    let reach2 = (reach * reach) as f32;
    let (cx, cy) = (centre[0] as f32, centre[1] as f32);
    // Gathered without a branch (which solids are near follows no pattern a branch
    // predictor could learn): every solid's key is written, the count moves past the near.
    let m = boxes.len();
    candidates.resize(m, 0);
    let mut near = 0;
    let (lo_x, lo_y, hi_x, hi_y) = (&boxes.lo_x[..m], &boxes.lo_y[..m], &boxes.hi_x[..m], &boxes.hi_y[..m]);
    for k in 0..m {
        let gx = (lo_x[k] - cx).max(cx - hi_x[k]).max(0.0);
        let gy = (lo_y[k] - cy).max(cy - hi_y[k]).max(0.0);
        let d2 = gx * gx + gy * gy;
        candidates[near] = (u64::from(d2.to_bits()) << 32) | k as u64;
        near += usize::from(d2 <= reach2);
    }
    candidates.truncate(near);
    candidates.sort_unstable();
    // No time of impact from an origin within `radius` of the centre is below the box's
    // distance from the centre less `radius` (and a margin for f32 rounding).
    let radius = radius as f32 + 1e-3;
    for (t, &(origin, [dx, dy])) in out.iter_mut().zip(rays) {
        let o32 = (origin[0] as Real, origin[1] as Real);
        let inv = (1.0 / dx, 1.0 / dy);
        let mut ray = OneRay::new(dx, dy);
        for &key in candidates.iter() {
            if f32::from_bits((key >> 32) as u32).sqrt() - radius > ray.t() {
                break;
            }
            let k = (key & u64::from(u32::MAX)) as usize;
            if boxes.slab_meets(k, o32, (dx, dy), inv, max) {
                ray.cast(&set.solids[k].exact, o32, max, &polygon_cast);
            }
        }
        *t = ray.t();
    }
}

/// One ray as a block of copies, for the exact tests: their vectorised loop then runs
/// without its one-ray remainder, whose selects the compiler makes branches (which go
/// either way with no pattern). Every copy reads the same.
struct OneRay {
    dx: [f32; BLOCK],
    dy: [f32; BLOCK],
    t: [f32; BLOCK],
}

impl OneRay {
    fn new(dx: f32, dy: f32) -> OneRay {
        OneRay { dx: [dx; BLOCK], dy: [dy; BLOCK], t: [f32::INFINITY; BLOCK] }
    }

    /// The nearest time of impact so far.
    fn t(&self) -> f32 {
        self.t[0]
    }

    /// Keeps `hit` if it is nearer.
    fn keep(&mut self, hit: f32) {
        if hit < self.t[0] {
            self.t = [hit; BLOCK];
        }
    }

    fn cast(&mut self, e: &Exact, o: (f32, f32), max: f32, polygon_cast: &impl Fn(&Exact, &Ray) -> Option<f32>) {
        if e.kind == Kind::Polygon {
            // Cast by parry, ray by ray: once, then copied.
            exact(e, o, &self.dx[..1], &self.dy[..1], max, &mut self.t[..1], polygon_cast);
            self.t = [self.t[0]; BLOCK];
        } else {
            exact(e, o, &self.dx, &self.dy, max, &mut self.t, polygon_cast);
        }
    }
}
