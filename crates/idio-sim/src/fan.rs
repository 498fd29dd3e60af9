//! The fan kernel: every ray of a fan that shares one origin (the laser's 361, the camera's
//! columns) cast at once, as an angular depth buffer.
//!
//! From the fan's origin, the solids within range are gathered by a linear pass over their
//! bounding boxes. For each one, the contiguous range of rays whose bearings its outline
//! spans is found from the bearings of its vertices (a cheap arctangent, widened by one ray
//! on each side, so the range is conservative). Every ray of the range is then tested
//! against the solid exactly and the depth buffer keeps the nearest hit.
//!
//! The exact test is parry's own: the ray is moved into the solid's frame with the
//! collider's f32 pose and the box's slab test (or the disc's quadratic) runs in f32 with
//! the same operations in the same order, so each solid gives the bits parry's
//! `Shape::cast_ray` gives, and the nearest of them is the reading of parry's tree walk
//! ([`crate::world::World::cast_ray`], kept as the oracle). The arithmetic is f32 for that
//! reason: an f64 kernel would be exact where parry is not, and every reading would move
//! by parry's f32 rounding (a few 1e-7 m), which is enough to change the bits of every run.
//! Convex polygons (a GJK ray cast in parry, not a closed form) are cast with parry's own
//! function, ray by ray over their range.

use rapier2d::math::{Real, Vector};
use rapier2d::parry::bounding_volume::Aabb;
use rapier2d::parry::query::Ray;
use rapier2d::prelude::Collider;

/// How a fan of rays (the laser's, the camera's columns) is cast. Both give the same bits
/// (`tests/fan_oracle.rs`); the tree walk stays as the oracle and for comparisons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RayCaster {
    /// The fan kernel of this module.
    #[default]
    Fan,
    /// One walk of parry's tree per ray ([`crate::world::World::cast_ray`]).
    Parry,
}

/// A solid as the kernel sees it: its collider's f32 pose and size, and an outline whose
/// convex hull holds it (for the ray range).
#[derive(Debug, Clone)]
pub(crate) struct FanSolid {
    kind: Kind,
    /// The collider's translation and rotation (cos, sin), exactly as parry holds them.
    tx: f32,
    ty: f32,
    re: f32,
    im: f32,
    /// Cuboid: half extents; disc: (radius, unused).
    hx: f32,
    hy: f32,
    /// The collider's AABB (f64 copies of parry's f32 bounds).
    lo: [f64; 2],
    hi: [f64; 2],
    /// Points whose convex hull holds the shape: the box's corners, the polygon's vertices,
    /// the disc's bounding square.
    outline: Vec<[f64; 2]>,
    /// A circle about the outline: its centre and radius. A compact solid (a box, a disc, a
    /// polygon: not a long wall) finds its ray range from this circle, with one arctangent
    /// instead of one per vertex.
    centre: [f64; 2],
    radius: f64,
    compact: bool,
    /// The collider's index in the world's set (for the polygon fallback).
    pub(crate) collider: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Cuboid,
    Ball,
    Polygon,
}

impl FanSolid {
    /// The kernel's copy of a collider (`None` for a shape the worlds never hold).
    pub(crate) fn new(collider: usize, co: &Collider, aabb: &Aabb) -> Option<FanSolid> {
        let pos = co.position();
        let (tx, ty, re, im) = (pos.translation.x, pos.translation.y, pos.rotation.re, pos.rotation.im);
        let to_world = |p: Vector| {
            let (x, y) = (f64::from(p.x), f64::from(p.y));
            [
                f64::from(tx) + f64::from(re) * x - f64::from(im) * y,
                f64::from(ty) + f64::from(im) * x + f64::from(re) * y,
            ]
        };
        let shape = co.shape();
        let (kind, hx, hy, outline) = if let Some(c) = shape.as_cuboid() {
            let h = c.half_extents;
            let corners = [(-h.x, -h.y), (h.x, -h.y), (h.x, h.y), (-h.x, h.y)];
            (Kind::Cuboid, h.x, h.y, corners.iter().map(|&(x, y)| to_world(Vector::new(x, y))).collect())
        } else if let Some(b) = shape.as_ball() {
            let (r, c) = (f64::from(b.radius), [f64::from(tx), f64::from(ty)]);
            let square = vec![[c[0] - r, c[1] - r], [c[0] + r, c[1] - r], [c[0] + r, c[1] + r], [c[0] - r, c[1] + r]];
            (Kind::Ball, b.radius, 0.0, square)
        } else if let Some(p) = shape.as_convex_polygon() {
            (Kind::Polygon, 0.0, 0.0, p.points().iter().map(|&v| to_world(v)).collect())
        } else {
            return None;
        };
        let (lo, hi) =
            ([f64::from(aabb.mins.x), f64::from(aabb.mins.y)], [f64::from(aabb.maxs.x), f64::from(aabb.maxs.y)]);
        let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let radius = outline.iter().map(|p| (p[0] - centre[0]).hypot(p[1] - centre[1])).fold(0.0, f64::max);
        let compact = radius <= COMPACT_RADIUS;
        Some(FanSolid { kind, tx, ty, re, im, hx, hy, lo, hi, outline, centre, radius, compact, collider })
    }
}

/// The solids the kernel casts against, with f32 copies of their boxes and circles laid
/// out field by field for the bounds pass (a loop the compiler vectorises).
#[derive(Debug, Clone, Default)]
pub(crate) struct FanSet {
    solids: Vec<FanSolid>,
    lo_x: Vec<f32>,
    lo_y: Vec<f32>,
    hi_x: Vec<f32>,
    hi_y: Vec<f32>,
    centre_x: Vec<f32>,
    centre_y: Vec<f32>,
    /// The circle's radius plus the inside margin.
    radius: Vec<f32>,
}

impl FanSet {
    pub(crate) fn push(&mut self, s: FanSolid) {
        // Rounded outward, so the f32 box and circle hold the f64 ones.
        let down = |v: f64| {
            let f = v as f32;
            if f64::from(f) > v { f.next_down() } else { f }
        };
        let up = |v: f64| {
            let f = v as f32;
            if f64::from(f) < v { f.next_up() } else { f }
        };
        self.lo_x.push(down(s.lo[0]));
        self.lo_y.push(down(s.lo[1]));
        self.hi_x.push(up(s.hi[0]));
        self.hi_y.push(up(s.hi[1]));
        self.centre_x.push(s.centre[0] as f32);
        self.centre_y.push(s.centre[1] as f32);
        // The centre's own rounding (a few 1e-7 m) is far inside the margin. A solid that is
        // not compact finds its range from its corners: an infinite circle marks it.
        self.radius.push(if s.compact { up(s.radius + INSIDE_MARGIN) } else { f32::INFINITY });
        self.solids.push(s);
    }
}

impl FromIterator<FanSolid> for FanSet {
    fn from_iter<I: IntoIterator<Item = FanSolid>>(iter: I) -> Self {
        let mut set = FanSet::default();
        for s in iter {
            set.push(s);
        }
        set
    }
}

/// A fan of rays from one origin: ray `i` points at world angle `angle0 + i * step`
/// (`step` > 0), with the f32 directions the rays are cast along.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FanRays<'a> {
    pub origin: [f64; 2],
    pub angle0: f64,
    pub step: f64,
    pub dx: &'a [f32],
    pub dy: &'a [f32],
}

/// The origin closer than this to a solid's bounding box casts every ray against it (the
/// outline's bearings say nothing from inside).
const INSIDE_MARGIN: f64 = 1e-3;
/// Solids within a circle this wide find their ray range from the circle (see
/// [`FanSolid::compact`]); longer ones (walls) from their corners, whose range is tighter.
const COMPACT_RADIUS: f64 = 1.0;

/// The kernel's scratch, kept by its sensor so a scan allocates nothing once it has grown:
/// each solid's bound seen from the origin (see [`cast`]).
#[derive(Debug, Clone, Default)]
pub(crate) struct FanScratch {
    d2: Vec<f32>,
    lo: Vec<f32>,
    hi: Vec<f32>,
    single: Vec<bool>,
    listed: Vec<bool>,
    in_range: Vec<u32>,
    /// The listed solids as (squared box distance's bits << 32 | index).
    order: Vec<u64>,
    /// The largest nearest hit so far of each block of rays.
    block_max: Vec<f32>,
}

/// Rays are passed over a block at a time where every ray of the block is already nearer
/// than a solid can be.
const BLOCK: usize = 8;

/// Casts every ray of `fan` against `set` within `max` (f32, as the rays are cast):
/// `best[i]` becomes the nearest parry time of impact of ray `i`, or `f32::INFINITY`. A
/// reading is a hit when `best[i] < max`, as in [`crate::world::World::cast_ray`].
/// `polygon_cast` casts one ray on one polygon solid with parry.
pub(crate) fn cast(
    set: &FanSet,
    fan: &FanRays<'_>,
    max: f32,
    best: &mut [f32],
    scratch: &mut FanScratch,
    polygon_cast: impl Fn(&FanSolid, &Ray) -> Option<f32>,
) {
    let n = best.len().min(fan.dx.len()).min(fan.dy.len());
    let best = &mut best[..n];
    best.fill(f32::INFINITY);
    if n == 0 {
        return;
    }
    let [ox, oy] = fan.origin;
    let o32 = (ox as Real, oy as Real);
    // A hit at parry's time `max` can lie a few f32 ulps beyond `max` metres (the f32
    // directions are not exactly unit): the cull keeps a millimetre more.
    let reach = f64::from(max) + 1e-3;
    let (u0x, u0y) = fan.angle0.sin_cos();
    let (u0x, u0y) = (u0y, u0x);
    let span = (n - 1) as f64 * fan.step;
    // Ray positions from bearings by a product (the ranges are widened by a ray: a last-bit
    // difference from a division changes nothing).
    let per_ray = 1.0 / fan.step;
    let (mx, my) = (fan.angle0 + 0.5 * span).sin_cos();
    // An interval within this of the middle ray has no copy a turn away within the fan
    // (widened by two rays).
    let single_half = (std::f64::consts::PI - 0.5 * span - 2.0 * fan.step) as f32;
    let reach2 = (reach * reach) as f32;
    let window = ((-fan.step) as f32, (span + fan.step) as f32);
    bounds(set, o32, (my as f32, mx as f32), span as f32, single_half, reach2, window, scratch);
    // The solids that may meet a ray (see `bounds`), listed without a branch: which solids
    // qualify follows no pattern a branch predictor could learn.
    let FanScratch { d2, lo, hi, single, listed: flags, in_range, order, block_max } = scratch;
    block_max.clear();
    block_max.resize(n.div_ceil(BLOCK), f32::INFINITY);
    in_range.resize(flags.len(), 0);
    let mut listed = 0;
    for (k, &flag) in flags.iter().enumerate() {
        in_range[listed] = k as u32;
        listed += usize::from(flag);
    }
    // Nearest box first: a ray whose nearest hit so far is nearer than a solid's box cannot
    // meet that solid first, so the solids behind the near ones keep few rays or none. The
    // minimum is the same in any order: the order changes no bit. Keyed by the squared
    // distance (a non-negative f32's bits order as the number does).
    order.clear();
    // Room for every solid at once, so a scan listing more than any before allocates nothing.
    order.reserve(in_range.len());
    order.extend(in_range[..listed].iter().map(|&k| (u64::from(d2[k as usize].to_bits()) << 32) | u64::from(k)));
    order.sort_unstable();
    for &key in order.iter() {
        let k = (key & u64::from(u32::MAX)) as usize;
        let s = &set.solids[k];
        let mut ranges = [(0usize, 0usize); 3];
        let mut count = 0;
        if single[k] {
            // Widened by a ray each side; truncation instead of floor and ceil (a library
            // call without SSE4.1) widens by up to one more.
            let (a, b) = (f64::from(lo[k]), f64::from(hi[k]));
            let first = ((a * per_ray).max(0.0) as usize).saturating_sub(1);
            let last = ((b * per_ray).max(0.0) as usize + 2).min(n - 1);
            if first <= last {
                ranges[0] = (first, last + 1);
                count = 1;
            }
        } else {
            // The solid's bearings relative to ray 0, as an interval [a, b] (radians).
            let (gx, gy) = s.gap(ox, oy);
            let interval = if s.compact {
                (lo[k] > f32::NEG_INFINITY).then_some((f64::from(lo[k]), f64::from(hi[k])))
            } else if gx < INSIDE_MARGIN && gy < INSIDE_MARGIN {
                None
            } else {
                // Bearings relative to the box's centre (the box, outside the origin, spans
                // less than pi), then relative to ray 0.
                let (cx, cy) = (0.5 * (s.lo[0] + s.hi[0]) - ox, 0.5 * (s.lo[1] + s.hi[1]) - oy);
                let (mut amin, mut amax) = (f64::INFINITY, f64::NEG_INFINITY);
                for p in &s.outline {
                    let (vx, vy) = (p[0] - ox, p[1] - oy);
                    let a = atan2_approx(cx * vy - cy * vx, cx * vx + cy * vy);
                    amin = amin.min(a);
                    amax = amax.max(a);
                }
                let centre = atan2_approx(u0x * cy - u0y * cx, u0x * cx + u0y * cy);
                Some((centre + amin, centre + amax))
            };
            match interval {
                None => {
                    ranges[0] = (0, n);
                    count = 1;
                }
                Some((lo, hi)) => {
                    for shift in [-std::f64::consts::TAU, 0.0, std::f64::consts::TAU] {
                        let (a, b) = (lo + shift, hi + shift);
                        if b < -fan.step || a > span + fan.step {
                            continue;
                        }
                        let first = ((a / fan.step).max(0.0) as usize).saturating_sub(1);
                        let last = ((b / fan.step).max(0.0) as usize + 2).min(n - 1);
                        if first <= last {
                            ranges[count] = (first, last + 1);
                            count += 1;
                        }
                    }
                }
            }
        }
        // Rays already nearer than the solid can be: no time of impact of the solid's can
        // be below its box's distance (less a margin for f32 rounding and for the f32
        // directions' lengths), so those rays keep their minimum. Whole blocks of rays
        // first, then ray by ray.
        // (The f32 box distance is within a few 1e-6 m of the f64 one: inside the margin.)
        let near = (d2[k].sqrt() - 1e-3) * (1.0 - 1e-6);
        let near = if near > 0.0 { near } else { 0.0 };
        for r in &mut ranges[..count] {
            while r.0 < r.1 && block_max[r.0 / BLOCK] < near {
                r.0 = (r.0 / BLOCK + 1) * BLOCK;
            }
            r.0 = r.0.min(r.1);
            while r.0 < r.1 && best[r.0] < near {
                r.0 += 1;
            }
            while r.1 > r.0 && block_max[(r.1 - 1) / BLOCK] < near {
                r.1 = (r.1 - 1) / BLOCK * BLOCK;
            }
            r.1 = r.1.max(r.0);
            while r.1 > r.0 && best[r.1 - 1] < near {
                r.1 -= 1;
            }
        }
        for &(a, b) in &ranges[..count] {
            let (dx, dy, out) = (&fan.dx[a..b], &fan.dy[a..b], &mut best[a..b]);
            exact(s, o32, dx, dy, max, out, &polygon_cast);
            if a < b {
                for blk in a / BLOCK..=(b - 1) / BLOCK {
                    let rays = &best[blk * BLOCK..((blk + 1) * BLOCK).min(n)];
                    block_max[blk] = rays.iter().fold(f32::NEG_INFINITY, |m, &t| if t > m { t } else { m });
                }
            }
        }
    }
}

/// Every solid's bound seen from `o`, into `scratch`: its box's squared distance, and the
/// bearings its circle spans relative to ray 0 of a fan of `span` radians (direction `u0`,
/// its middle ray `mid`), `lo` = -inf when `o` lies within the circle or the solid is not
/// compact. The circle's bearing is taken from the middle ray, so an interval that fits
/// within pi - span / 2 of it on either side has no copy a turn away that could meet the
/// fan (`single`). In f32, field by field and without branches, so the compiler vectorises
/// it: each solid's square root and divisions would otherwise be a long chain of
/// dependent operations. The f32 rounding (a few 1e-6 rad and m) is far inside the ray of
/// widening and the millimetre margins the bounds are used with.
#[allow(clippy::too_many_arguments)]
fn bounds(
    set: &FanSet,
    o: (f32, f32),
    mid: (f32, f32),
    span: f32,
    single_half: f32,
    reach2: f32,
    window: (f32, f32),
    scratch: &mut FanScratch,
) {
    let m = set.solids.len();
    let (ox, oy) = o;
    let (ux, uy) = mid;
    let FanScratch { d2, lo, hi, single, listed, .. } = scratch;
    d2.resize(m, 0.0);
    lo.resize(m, 0.0);
    hi.resize(m, 0.0);
    single.resize(m, false);
    listed.resize(m, false);
    let (d2, lo, hi) = (&mut d2[..m], &mut lo[..m], &mut hi[..m]);
    let (single, listed) = (&mut single[..m], &mut listed[..m]);
    let (lo_x, lo_y, hi_x, hi_y) = (&set.lo_x[..m], &set.lo_y[..m], &set.hi_x[..m], &set.hi_y[..m]);
    let (cx, cy, radius) = (&set.centre_x[..m], &set.centre_y[..m], &set.radius[..m]);
    let half_span = 0.5 * span;
    for i in 0..m {
        let gx = (lo_x[i] - ox).max(ox - hi_x[i]).max(0.0);
        let gy = (lo_y[i] - oy).max(oy - hi_y[i]).max(0.0);
        let near2 = gx * gx + gy * gy;
        d2[i] = near2;
        let (vx, vy) = (cx[i] - ox, cy[i] - oy);
        let c2 = vx * vx + vy * vy;
        let r = radius[i];
        // tan(asin(r / d)) bounds the circle's half-width from above.
        let half = r / (c2 - r * r).max(f32::MIN_POSITIVE).sqrt();
        let centre = atan2_approx_f32(ux * vy - uy * vx, ux * vx + uy * vy) + half_span;
        let outside = c2 > r * r;
        lo[i] = if outside { centre - half } else { f32::NEG_INFINITY };
        hi[i] = centre + half;
        let one = outside & (half <= single_half);
        single[i] = one;
        // Listed: in range (the box within the longest ray) and, with a single interval,
        // with rays within it.
        let (a, b) = (centre - half, centre + half);
        listed[i] = (near2 <= reach2) & (!one | ((b >= window.0) & (a <= window.1)));
    }
}

impl FanSolid {
    /// How far `(ox, oy)` lies outside the solid's box along each axis (0 within its span).
    #[inline]
    fn gap(&self, ox: f64, oy: f64) -> (f64, f64) {
        ((self.lo[0] - ox).max(ox - self.hi[0]).max(0.0), (self.lo[1] - oy).max(oy - self.hi[1]).max(0.0))
    }
}

/// Rays from a few origins within `radius` of `centre` (the sonars), each cast as the fan
/// kernel casts one ray: `out[i]` becomes the nearest parry time of impact of ray `i`
/// (origin, f32 direction) within `max`, or `f32::INFINITY`. The solids whose box lies
/// within `max` of some origin are gathered once, nearest first (in `candidates`, scratch,
/// as squared box distance's bits << 32 | index); each ray then tests exactly those whose
/// box, widened by a millimetre, its slab test meets, until the next box is farther than
/// its nearest hit so far.
#[allow(clippy::too_many_arguments)]
pub(crate) fn cast_rays(
    set: &FanSet,
    centre: [f64; 2],
    radius: f64,
    rays: &[([f64; 2], [f32; 2])],
    max: f32,
    out: &mut [f32],
    candidates: &mut Vec<u64>,
    polygon_cast: impl Fn(&FanSolid, &Ray) -> Option<f32>,
) {
    const WIDEN: f32 = 1e-3;
    let reach = f64::from(max) + radius + 1e-3;
    let reach2 = (reach * reach) as f32;
    let (cx, cy) = (centre[0] as f32, centre[1] as f32);
    // Gathered without a branch (which solids are near follows no pattern a branch
    // predictor could learn): every solid's key is written, the count moves past the near.
    let m = set.solids.len();
    candidates.resize(m, 0);
    let mut near = 0;
    for k in 0..m.min(set.lo_x.len()).min(set.lo_y.len()).min(set.hi_x.len()).min(set.hi_y.len()) {
        let gx = (set.lo_x[k] - cx).max(cx - set.hi_x[k]).max(0.0);
        let gy = (set.lo_y[k] - cy).max(cy - set.hi_y[k]).max(0.0);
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
        *t = f32::INFINITY;
        let o32 = (origin[0] as Real, origin[1] as Real);
        let (ix, iy) = (1.0 / dx, 1.0 / dy);
        // The slab test of a widened box (conservative: a hit of the exact test lies inside
        // the widened box); an axis the ray runs parallel to keeps the whole line when the
        // origin lies within the slab, none otherwise.
        let slab = |o: f32, d: f32, inv: f32, lo: f32, hi: f32| {
            if d != 0.0 {
                let (a, b) = ((lo - WIDEN - o) * inv, (hi + WIDEN - o) * inv);
                if a < b { (a, b) } else { (b, a) }
            } else if o >= lo - WIDEN && o <= hi + WIDEN {
                (f32::NEG_INFINITY, f32::INFINITY)
            } else {
                (f32::INFINITY, f32::NEG_INFINITY)
            }
        };
        for &key in candidates.iter() {
            if f32::from_bits((key >> 32) as u32).sqrt() - radius > *t {
                break;
            }
            let k = (key & u64::from(u32::MAX)) as usize;
            let (ax, bx) = slab(o32.0, dx, ix, set.lo_x[k], set.hi_x[k]);
            let (ay, by) = slab(o32.1, dy, iy, set.lo_y[k], set.hi_y[k]);
            if ax.max(ay).max(0.0) > bx.min(by).min(max) * (1.0 + 1e-6) + WIDEN {
                continue;
            }
            exact(&set.solids[k], o32, &[dx], &[dy], max, std::slice::from_mut(t), &polygon_cast);
        }
    }
}

/// [`exact`] from an f64 origin (rounded to f32 as the rays are cast).
pub(crate) fn cast_solid(
    s: &FanSolid,
    origin: [f64; 2],
    dx: &[f32],
    dy: &[f32],
    max: f32,
    out: &mut [f32],
    polygon_cast: &impl Fn(&FanSolid, &Ray) -> Option<f32>,
) {
    exact(s, (origin[0] as Real, origin[1] as Real), dx, dy, max, out, polygon_cast);
}

/// The exact test of one solid on every ray of a slice, keeping the nearest hit: parry's
/// own arithmetic for boxes and discs, parry itself (`polygon_cast`) for polygons.
#[inline]
fn exact(
    s: &FanSolid,
    o: (f32, f32),
    dx: &[f32],
    dy: &[f32],
    max: f32,
    out: &mut [f32],
    polygon_cast: &impl Fn(&FanSolid, &Ray) -> Option<f32>,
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
fn local_origin(s: &FanSolid, o: (f32, f32)) -> (f32, f32) {
    let (vx, vy) = (o.0 - s.tx, o.1 - s.ty);
    (s.re * vx + s.im * vy, -s.im * vx + s.re * vy)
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
#[inline]
fn cuboid(s: &FanSolid, o: (f32, f32), dx: &[f32], dy: &[f32], max: f32, out: &mut [f32]) {
    let (ox, oy) = local_origin(s, o);
    let (re, im) = (s.re, s.im);
    let (nx0, fx0) = (-s.hx - ox, s.hx - ox);
    let (ny0, fy0) = (-s.hy - oy, s.hy - oy);
    for ((t, &x), &y) in out.iter_mut().zip(dx).zip(dy) {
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
        let hit = if tmin > tmax { f32::INFINITY } else { tmin };
        *t = if hit < *t { hit } else { *t };
    }
}

/// parry's `Ball::cast_ray` (`ray_toi_with_ball` with `solid`, filtered by `max`) on every
/// ray of a slice, keeping the nearest hit.
#[inline]
fn ball(s: &FanSolid, o: (f32, f32), dx: &[f32], dy: &[f32], max: f32, out: &mut [f32]) {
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

/// [`atan2_approx_f32`] on f64 arguments (the walls' corners): rounded to f32 on the way in,
/// which moves a bearing by a few 1e-7 rad.
#[inline]
fn atan2_approx(y: f64, x: f64) -> f64 {
    f64::from(atan2_approx_f32(y as f32, x as f32))
}

/// atan2 within 3e-5 rad (a minimax polynomial on [0, 1] and the octant's symmetries),
/// without branches (the bounds pass is vectorised): only the ray ranges use it, and they
/// are widened by a whole ray.
#[inline]
fn atan2_approx_f32(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ax < ay { (ax, ay) } else { (ay, ax) };
    let a = if hi > 0.0 { lo / hi } else { 0.0 };
    let s = a * a;
    let r = ((((0.020_835_1 * s - 0.085_133) * s + 0.180_141) * s - 0.330_299_5) * s + 0.999_866) * a;
    let r = if ay > ax { FRAC_PI_2 - r } else { r };
    let r = if x < 0.0 { PI - r } else { r };
    if y < 0.0 { -r } else { r }
}

#[cfg(test)]
mod tests {
    use super::{atan2_approx, atan2_approx_f32};

    #[test]
    fn the_arctangent_is_within_its_bound_all_round() {
        let mut worst = 0.0f64;
        for k in 0..100_000 {
            let a = -std::f64::consts::PI + (k as f64 + 0.5) * std::f64::consts::TAU / 100_000.0;
            for r in [1e-3, 1.0, 7.5, 20.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2_approx(y, x) - y.atan2(x)).abs());
                worst = worst.max((f64::from(atan2_approx_f32(y as f32, x as f32)) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 3e-5, "{worst}");
        assert_eq!(atan2_approx(0.0, 0.0), 0.0);
    }
}
