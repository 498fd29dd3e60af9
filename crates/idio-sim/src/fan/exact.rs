//! The exact tests: parry's own arithmetic for boxes and discs, in f32 with the same
//! operations in the same order, and parry itself for polygons, so that each solid reads the
//! bits parry's `Shape::cast_ray` reads (why: the kernel's doc, [`super`]).

use rapier2d::math::Vector;
use rapier2d::parry::query::Ray;

/// What a solid's exact test reads.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Exact {
    pub(super) kind: Kind,
    /// See `FanSolid::radius`.
    pub(super) compact: bool,
    /// The collider's index in the world's set (for the polygon fallback).
    pub(crate) collider: u32,
    /// The collider's translation and rotation (cos, sin), exactly as parry holds them.
    pub(super) tx: f32,
    pub(super) ty: f32,
    pub(super) re: f32,
    pub(super) im: f32,
    /// Cuboid: half extents; disc: (radius, unused).
    pub(super) hx: f32,
    pub(super) hy: f32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Cuboid,
    Ball,
    Polygon,
}

/// Rays are passed over a block at a time where every ray of the block is already nearer
/// than a solid can be. Here with the exact tests, whose vectorised loops run a block wide
/// (a block of rays on one solid, or one ray on a block of boxes).
pub(super) const BLOCK: usize = 8;

/// The exact test of one solid on every ray of a slice, keeping the nearest hit: parry's
/// own arithmetic for boxes and discs, parry itself (`polygon_cast`) for polygons.
#[inline]
pub(super) fn exact(
    s: &Exact,
    o: (f32, f32),
    dx: &[f32],
    dy: &[f32],
    max: f32,
    out: &mut [f32],
    polygon_cast: &impl Fn(&Exact, &Ray) -> Option<f32>,
) {
    match s.kind {
        Kind::Cuboid => cuboid(s, o, dx, dy, max, out),
        Kind::Ball => ball(s, o, dx, dy, max, out),
        Kind::Polygon => {
            for ((t, &x), &y) in out.iter_mut().zip(dx).zip(dy) {
                let ray = Ray::new(Vector::new(o.0, o.1), Vector::new(x, y));
                if let Some(hit) = polygon_cast(s, &ray) {
                    *t = t.min(hit);
                }
            }
        }
    }
}

/// The origin in the solid's frame: parry's `Pose::inverse_transform_point`.
#[inline]
fn local_origin(s: &Exact, o: (f32, f32)) -> (f32, f32) {
    to_frame((s.tx, s.ty), (s.re, s.im), o)
}

/// Point `o` in the frame at translation `t` and rotation `r` (cos, sin).
#[inline(always)]
fn to_frame(t: (f32, f32), (re, im): (f32, f32), o: (f32, f32)) -> (f32, f32) {
    let (vx, vy) = (o.0 - t.0, o.1 - t.1);
    (re * vx + im * vy, -im * vx + re * vy)
}

/// parry's `Cuboid::cast_ray` (the local ray, then `Aabb::cast_local_ray` with `solid`) on
/// every ray of a slice, keeping the nearest hit. The early returns of parry's loop over
/// the two axes become masks: its `tmin` only grows and its `tmax` only shrinks, so testing
/// `tmin > tmax` once at the end decides the same. parry skips an axis the local ray runs
/// parallel to when the origin lies within the slab (bounds included) and misses when it
/// does not; here the division by (+)zero does the same with no test: the slab's bounds
/// become -inf and +inf inside it, both -inf or both +inf outside it, and on one of its
/// planes NaN (0 * inf, which the comparisons below pass over as `f32::max` and `min` do)
/// beside the other's infinity, already in order.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn cuboid(s: &Exact, o: (f32, f32), dx: &[f32], dy: &[f32], max: f32, out: &mut [f32]) {
    let slab = Slab::new(s, o);
    for ((t, &x), &y) in out.iter_mut().zip(dx).zip(dy) {
        let hit = slab.toi(x, y, max);
        *t = if hit < *t { hit } else { *t };
    }
}

/// A box's slab test from one origin: the rotation and the slabs' bounds in the box's frame.
#[derive(Clone, Copy)]
struct Slab {
    re: f32,
    im: f32,
    near: (f32, f32),
    far: (f32, f32),
}

impl Slab {
    #[inline(always)]
    fn new(s: &Exact, o: (f32, f32)) -> Slab {
        Slab::of_box((s.tx, s.ty), (s.re, s.im), (s.hx, s.hy), o)
    }

    /// The box at translation `t`, rotation `r` (cos, sin), half extents `h`, from `o`.
    #[inline(always)]
    fn of_box(t: (f32, f32), r: (f32, f32), (hx, hy): (f32, f32), o: (f32, f32)) -> Slab {
        let (ox, oy) = to_frame(t, r, o);
        Slab { re: r.0, im: r.1, near: (-hx - ox, -hy - oy), far: (hx - ox, hy - oy) }
    }

    /// The time of impact of the ray along `(x, y)` within `max`, or infinity.
    #[inline(always)]
    fn toi(self, x: f32, y: f32, max: f32) -> f32 {
        let Slab { re, im, near: (nx0, ny0), far: (fx0, fy0) } = self;
        // `+ 0.0` turns -0 into +0 (and leaves every other value): a parallel axis then
        // always divides to +inf, for which the bounds below come out as the comment says.
        let lx = (re * x + im * y) + 0.0;
        let ly = (-im * x + re * y) + 0.0;
        let (ix, iy) = (1.0 / lx, 1.0 / ly);
        let (ax, bx) = (nx0 * ix, fx0 * ix);
        let (ay, by) = (ny0 * iy, fy0 * iy);
        let (ax, bx) = if ax > bx { (bx, ax) } else { (ax, bx) };
        let (ay, by) = if ay > by { (by, ay) } else { (ay, by) };
        // `f32::max` and `min` as plain comparisons with the running value (never NaN) on
        // the right: a NaN bound (0 * inf, an origin on a face) leaves it, as `f32::max`
        // does, in two instructions instead of five.
        let tmin = if ax > 0.0 { ax } else { 0.0 };
        let tmin = if ay > tmin { ay } else { tmin };
        let tmax = if bx < max { bx } else { max };
        let tmax = if by < tmax { by } else { tmax };
        if tmin > tmax { f32::INFINITY } else { tmin }
    }
}

/// The exact tests of many boxes laid out field by field (a cell's entries, in the cell's
/// order), so one ray is tested against [`BLOCK`] of them at once: [`Slab::toi`] lane by
/// lane, the same bits as [`cuboid`] solid by solid. Padded with [`BLOCK`] lanes, so the
/// last block of lanes can be read whole (its lanes beyond the range count for nothing).
#[derive(Debug, Clone, Default)]
pub(super) struct CuboidLanes {
    tx: Vec<f32>,
    ty: Vec<f32>,
    re: Vec<f32>,
    im: Vec<f32>,
    hx: Vec<f32>,
    hy: Vec<f32>,
}

impl CuboidLanes {
    /// The lanes of `solids` (cuboids: a ball or a polygon's lane is never read).
    pub(super) fn of(solids: impl Iterator<Item = Exact>) -> CuboidLanes {
        let mut lanes = CuboidLanes::default();
        let pad = Exact {
            kind: Kind::Cuboid,
            compact: true,
            collider: 0,
            tx: 0.0,
            ty: 0.0,
            re: 1.0,
            im: 0.0,
            hx: 0.0,
            hy: 0.0,
        };
        for e in solids.chain(std::iter::repeat_n(pad, BLOCK)) {
            lanes.tx.push(e.tx);
            lanes.ty.push(e.ty);
            lanes.re.push(e.re);
            lanes.im.push(e.im);
            lanes.hx.push(e.hx);
            lanes.hy.push(e.hy);
        }
        lanes
    }
}

/// The nearest time of impact within `max` of the ray from `o` along `d` on the cuboids
/// `range` of `lanes` (infinity for none), [`BLOCK`] at a time.
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub(super) fn cuboids_on_ray(
    lanes: &CuboidLanes,
    range: std::ops::Range<usize>,
    o: (f32, f32),
    d: (f32, f32),
    max: f32,
) -> f32 {
    let mut best = [f32::INFINITY; BLOCK];
    let mut start = range.start;
    while start < range.end {
        let block = |f: &[f32]| -> [f32; BLOCK] {
            let mut b = [0.0; BLOCK];
            b.copy_from_slice(&f[start..start + BLOCK]);
            b
        };
        let (tx, ty, re, im) = (block(&lanes.tx), block(&lanes.ty), block(&lanes.re), block(&lanes.im));
        let (hx, hy) = (block(&lanes.hx), block(&lanes.hy));
        let count = range.end - start;
        for l in 0..BLOCK {
            let hit = Slab::of_box((tx[l], ty[l]), (re[l], im[l]), (hx[l], hy[l]), o).toi(d.0, d.1, max);
            let hit = if l < count { hit } else { f32::INFINITY };
            best[l] = if hit < best[l] { hit } else { best[l] };
        }
        start += BLOCK;
    }
    best.iter().fold(f32::INFINITY, |m, &t| if t < m { t } else { m })
}

/// parry's `Ball::cast_ray` (`ray_toi_with_ball` with `solid`, filtered by `max`) on every
/// ray of a slice, keeping the nearest hit.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn ball(s: &Exact, o: (f32, f32), dx: &[f32], dy: &[f32], max: f32, out: &mut [f32]) {
    let (ox, oy) = local_origin(s, o);
    let (re, im) = (s.re, s.im);
    let r = s.hx;
    let c = (ox * ox + oy * oy) - r * r;
    for ((t, &x), &y) in out.iter_mut().zip(dx).zip(dy) {
        let lx = re * x + im * y;
        let ly = -im * x + re * y;
        let a = lx * lx + ly * ly;
        let b = ox * lx + oy * ly;
        let hit = if a == 0.0 {
            if c > 0.0 { f32::INFINITY } else { 0.0 }
        } else if c > 0.0 && b > 0.0 {
            f32::INFINITY
        } else {
            let delta = b * b - a * c;
            if delta < 0.0 {
                f32::INFINITY
            } else {
                let toi = (-b - delta.sqrt()) / a;
                if toi <= 0.0 { 0.0 } else { toi }
            }
        };
        let hit = if hit <= max { hit } else { f32::INFINITY };
        *t = t.min(hit);
    }
}

#[cfg(test)]
mod tests {
    use super::{CuboidLanes, Exact, Kind, cuboid, cuboids_on_ray};

    /// A stream of numbers in [0, 1) for the tests' boxes and rays.
    fn uniform(seed: &mut u64) -> f32 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Boxes of assorted sizes and headings over a 6 m square.
    fn boxes(count: usize, seed: &mut u64) -> Vec<Exact> {
        (0..count)
            .map(|_| {
                let a = std::f32::consts::TAU * uniform(seed);
                let (tx, ty) = (6.0 * uniform(seed), 6.0 * uniform(seed));
                let (hx, hy) = (0.05 + uniform(seed), 0.05 + 0.5 * uniform(seed));
                Exact { kind: Kind::Cuboid, compact: true, collider: 0, tx, ty, re: a.cos(), im: a.sin(), hx, hy }
            })
            .collect()
    }

    #[test]
    fn a_ray_on_many_boxes_at_once_reads_each_boxs_own_bits() {
        let mut seed = 11;
        let solids = boxes(40, &mut seed);
        let lanes = CuboidLanes::of(solids.iter().copied());
        for _ in 0..2000 {
            let o = (6.0 * uniform(&mut seed), 6.0 * uniform(&mut seed));
            let a = std::f32::consts::TAU * uniform(&mut seed);
            let (dx, dy) = (a.cos(), a.sin());
            let start = (uniform(&mut seed) * 40.0) as usize;
            let end = (start + (uniform(&mut seed) * 20.0) as usize).min(40);
            let got = cuboids_on_ray(&lanes, start..end, o, (dx, dy), 8.0);
            let mut want = [f32::INFINITY];
            for s in &solids[start..end] {
                cuboid(s, o, &[dx], &[dy], 8.0, &mut want);
            }
            assert_eq!(got.to_bits(), want[0].to_bits(), "boxes {start}..{end} from {o:?} along {a}");
        }
    }
}
