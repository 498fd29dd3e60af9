//! A fan's pass: the solids (or the grid's cells) within range visited nearest first, each
//! over the rays its bearings span less the blocks of rays already nearer than it can be, so
//! that with a few hundred boxes most are passed over behind the nearest.

use rapier2d::math::Real;
use rapier2d::parry::query::Ray;

use super::boxes::{Bound, Bounds, INSIDE_MARGIN, View, atan2_approx, bounds};
use super::exact::{BLOCK, Exact, exact};
use super::set::{FanSet, FanSolid, Grid};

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

/// The kernel's scratch, kept by its sensor so a scan allocates nothing once it has grown
/// (see [`cast`]).
#[derive(Debug, Clone, Default)]
pub(crate) struct FanScratch {
    /// The solids' bounds (a set without a grid) or the cells' (with one).
    bounds: Bounds,
    in_range: Vec<u32>,
    /// The listed solids or cells, nearest band first.
    order: Vec<u32>,
    counts: [u32; ORDER_BANDS],
    /// The largest nearest hit so far of each block of rays.
    block_max: Vec<f32>,
    /// The scan in which each solid was last visited (its cells share it).
    seen: Vec<u32>,
    scan: u32,
    /// The solids of one cell, with their bounds.
    cell: Vec<(Bound, u32)>,
}

/// The distance bands of the listing's order, over the longest ray.
const ORDER_BANDS: usize = 16;

/// Casts every ray of `fan` against `set` within `max` (f32, as the rays are cast):
/// `best[i]` becomes the nearest parry time of impact of ray `i`, or `f32::INFINITY`. A
/// reading is a hit when `best[i] < max`, as in [`crate::world::World::cast_ray`].
/// `polygon_cast` casts one ray on one polygon solid with parry.
///
/// The solids (or, with a grid, the cells) are visited nearest first, each over the rays
/// its bearings span, less the rays already nearer than it can be. A cell none of whose rays
/// can still meet anything in it is passed over with its solids: with a few hundred boxes
/// most are hidden behind the nearest.
pub(crate) fn cast(
    set: &FanSet,
    fan: &FanRays<'_>,
    max: f32,
    best: &mut [f32],
    scratch: &mut FanScratch,
    polygon_cast: impl Fn(&Exact, &Ray) -> Option<f32>,
) {
    let n = best.len().min(fan.dx.len()).min(fan.dy.len());
    let best = &mut best[..n];
    best.fill(f32::INFINITY);
    if n == 0 {
        return;
    }
    let [ox, oy] = fan.origin;
    // A hit at parry's time `max` can lie a few f32 ulps beyond `max` metres (the f32
    // directions are not exactly unit): the cull keeps a millimetre more.
    let reach = f64::from(max) + 1e-3;
    let span = (n - 1) as f64 * fan.step;
    let (mx, my) = (fan.angle0 + 0.5 * span).sin_cos();
    let view = View {
        o: (ox as Real, oy as Real),
        mid: (my as f32, mx as f32),
        half_span: (0.5 * span) as f32,
        // An interval within this of the middle ray has no copy a turn away within the fan
        // (widened by two rays).
        single_half: (std::f64::consts::PI - 0.5 * span - 2.0 * fan.step) as f32,
        reach2: (reach * reach) as f32,
        window: ((-fan.step) as f32, (span + fan.step) as f32),
    };
    let FanScratch { bounds: b, in_range, order, counts, block_max, seen, scan, cell } = scratch;
    block_max.clear();
    block_max.resize(n.div_ceil(BLOCK), f32::INFINITY);
    let (u0x, u0y) = fan.angle0.sin_cos();
    let mut pass = Pass {
        fan,
        n,
        o: (ox, oy),
        o32: view.o,
        u0: (u0y, u0x),
        span,
        // Ray positions from bearings by a product (the ranges are widened by a ray: a
        // last-bit difference from a division changes nothing).
        per_ray: (1.0 / fan.step) as f32,
        max,
        best,
        block_max,
        polygon_cast,
    };
    let band = ORDER_BANDS as f32 / reach as f32;
    let Some(Grid { cells: grid, .. }) = &set.grid else {
        bounds(&set.boxes, &view, b);
        let listed = band_order(b, band, in_range, counts, order);
        for &k in &order[..listed] {
            pass.solid(set, k as usize, &b.get(k as usize));
        }
        return;
    };
    bounds(grid.boxes(), &view, b);
    let listed = band_order(b, band, in_range, counts, order);
    seen.resize(set.solids.len(), 0);
    // Room for the fullest cell, so a scan meeting more solids in a cell than any before
    // allocates nothing.
    cell.reserve(grid.most_in_a_cell());
    *scan = scan.wrapping_add(1);
    if *scan == 0 {
        seen.fill(0);
        *scan = 1;
    }
    for &c in &order[..listed] {
        if !pass.open(&b.get(c as usize)) {
            continue;
        }
        // The cell's solids not yet visited, bounded first and then cast (in the cell's
        // order: sorting them by distance saves fewer casts than its unpredictable
        // comparisons cost).
        cell.clear();
        for &k in grid.solids_in(c as usize) {
            if seen[k as usize] != *scan {
                seen[k as usize] = *scan;
                let bound = set.boxes.bound(k as usize, &view);
                if bound.listed {
                    cell.push((bound, k));
                }
            }
        }
        for (bound, k) in cell.iter() {
            pass.solid(set, *k as usize, bound);
        }
    }
}

/// The listed boxes of `b`, in `order[..listed]` by distance band (nearest first; the
/// minimum is the same in any order, so a counting sort does instead of a sort).
fn band_order(
    b: &Bounds,
    band: f32,
    in_range: &mut Vec<u32>,
    counts: &mut [u32; ORDER_BANDS],
    order: &mut Vec<u32>,
) -> usize {
    // Listed without a branch: which boxes qualify follows no pattern a branch predictor
    // could learn.
    in_range.resize(b.listed.len(), 0);
    let mut listed = 0;
    for (k, &flag) in b.listed.iter().enumerate() {
        in_range[listed] = k as u32;
        listed += usize::from(flag);
    }
    let band_of = |k: u32| ((b.near[k as usize] * band) as usize).min(ORDER_BANDS - 1);
    counts.fill(0);
    for &k in &in_range[..listed] {
        counts[band_of(k)] += 1;
    }
    let mut sum = 0;
    for c in counts.iter_mut() {
        (*c, sum) = (sum, sum + *c);
    }
    order.resize(in_range.len(), 0);
    for &k in &in_range[..listed] {
        let band = band_of(k);
        order[counts[band] as usize] = k;
        counts[band] += 1;
    }
    listed
}

/// One scan's state: the rays, their nearest hits so far and each block's largest.
struct Pass<'a, 'f, P> {
    fan: &'a FanRays<'f>,
    n: usize,
    o: (f64, f64),
    o32: (f32, f32),
    /// Ray 0's direction.
    u0: (f64, f64),
    span: f64,
    per_ray: f32,
    max: f32,
    best: &'a mut [f32],
    block_max: &'a mut [f32],
    polygon_cast: P,
}

impl<P: Fn(&Exact, &Ray) -> Option<f32>> Pass<'_, '_, P> {
    /// The first and last ray of a single interval's range (empty when first > last),
    /// widened by a ray each side; truncation instead of floor and ceil (a library call
    /// without SSE4.1) widens by up to one more.
    #[inline]
    fn single_range(&self, b: &Bound) -> (usize, usize) {
        let first = ((b.lo * self.per_ray) as i32 - 1).max(0) as usize;
        let last = (((b.hi * self.per_ray) as i32 + 2).max(0) as usize).min(self.n - 1);
        (first, last)
    }

    /// The rays whose bearings a box's bound spans when it is not a single interval (or,
    /// for a solid that is not compact, its outline `wide`), as up to three ranges, less the
    /// rays already nearer than the box can be: (the ranges, how many).
    fn ranges(&self, b: &Bound, wide: Option<&FanSolid>) -> ([(usize, usize); 3], usize) {
        let n = self.n;
        let step = self.fan.step;
        let mut ranges = [(0usize, 0usize); 3];
        let mut count = 0;
        let (ox, oy) = self.o;
        // The bearings relative to ray 0, as an interval [a, b] (radians).
        let interval = match wide {
            Some(s) => {
                let (gx, gy) = s.gap(ox, oy);
                if gx < INSIDE_MARGIN && gy < INSIDE_MARGIN {
                    None
                } else {
                    // Bearings relative to the box's centre (the box, outside the
                    // origin, spans less than pi), then relative to ray 0.
                    let (cx, cy) = (0.5 * (s.lo[0] + s.hi[0]) - ox, 0.5 * (s.lo[1] + s.hi[1]) - oy);
                    let (mut amin, mut amax) = (f64::INFINITY, f64::NEG_INFINITY);
                    for p in &s.outline {
                        let (vx, vy) = (p[0] - ox, p[1] - oy);
                        let a = atan2_approx(cx * vy - cy * vx, cx * vx + cy * vy);
                        amin = amin.min(a);
                        amax = amax.max(a);
                    }
                    let (u0x, u0y) = self.u0;
                    let centre = atan2_approx(u0x * cy - u0y * cx, u0x * cx + u0y * cy);
                    Some((centre + amin, centre + amax))
                }
            }
            None => (b.lo > f32::NEG_INFINITY).then_some((f64::from(b.lo), f64::from(b.hi))),
        };
        match interval {
            None => {
                ranges[0] = (0, n);
                count = 1;
            }
            Some((lo, hi)) => {
                for shift in [-std::f64::consts::TAU, 0.0, std::f64::consts::TAU] {
                    let (a, b) = (lo + shift, hi + shift);
                    if b < -step || a > self.span + step {
                        continue;
                    }
                    let first = ((a / step).max(0.0) as usize).saturating_sub(1);
                    let last = ((b / step).max(0.0) as usize + 2).min(n - 1);
                    if first <= last {
                        ranges[count] = (first, last + 1);
                        count += 1;
                    }
                }
            }
        }
        // Rays already nearer than the box can be keep their minimum: the blocks of them at
        // either end are passed over.
        let mut kept = 0;
        for r in 0..count {
            let (a, z) = trim(ranges[r], b.near, self.block_max);
            if a < z {
                ranges[kept] = (a, z);
                kept += 1;
            }
        }
        (ranges, kept)
    }

    /// Whether some ray a cell's bound spans may still meet something in the cell: a block
    /// of them with a nearest hit so far not nearer than the cell (conservative: the block's
    /// other rays count too).
    fn open(&self, b: &Bound) -> bool {
        if !b.single {
            return true;
        }
        let (first, last) = self.single_range(b);
        first <= last && self.block_max[first / BLOCK..=last / BLOCK].iter().any(|&m| m >= b.near)
    }

    /// Casts the rays solid `k`'s bound leaves exactly on the solid (its outline read only
    /// for a solid that is not compact).
    #[inline]
    fn solid(&mut self, set: &FanSet, k: usize, b: &Bound) {
        let s = &set.solids[k].exact;
        if b.single {
            // The common case (a compact solid seen from outside its circle): one range,
            // without the general case's arrays.
            let (first, last) = self.single_range(b);
            let (a, z) = trim((first, last + 1), b.near, self.block_max);
            if a < z {
                self.cast_range(s, a, z);
            }
        } else {
            self.solid_in_ranges(set, k, b);
        }
    }

    /// [`Pass::solid`] for a bound that is not a single interval (walls, solids close
    /// around the origin): out of line, so the common case keeps its registers.
    #[inline(never)]
    fn solid_in_ranges(&mut self, set: &FanSet, k: usize, b: &Bound) {
        let s = &set.solids[k].exact;
        let (ranges, kept) = self.ranges(b, (!s.compact).then_some(&set.solids[k]));
        for &(a, z) in &ranges[..kept] {
            self.cast_range(s, a, z);
        }
    }

    /// Casts rays `a..z`, widened to whole blocks, exactly on `s`, and updates the blocks'
    /// largest nearest hits.
    #[inline]
    fn cast_range(&mut self, s: &Exact, a: usize, z: usize) {
        // Whole blocks: the exact test's vectorised loop then runs without its one-ray
        // remainder, whose selects the compiler makes branches (which go either way with no
        // pattern). The block's other rays only add times no smaller than their nearest.
        let (a, z) = (a / BLOCK * BLOCK, z.div_ceil(BLOCK).saturating_mul(BLOCK).min(self.n));
        let (dx, dy, out) = (&self.fan.dx[a..z], &self.fan.dy[a..z], &mut self.best[a..z]);
        exact(s, self.o32, dx, dy, self.max, out, &self.polygon_cast);
        for blk in a / BLOCK..=(z - 1) / BLOCK {
            self.block_max[blk] = block_max_of(&self.best[blk * BLOCK..((blk + 1) * BLOCK).min(self.n)]);
        }
    }
}

/// The largest of a block's nearest hits (a full block as eight lanes at once).
#[inline]
fn block_max_of(rays: &[f32]) -> f32 {
    let max = |m: f32, t: f32| if t > m { t } else { m };
    match <&[f32; 8]>::try_from(rays) {
        Ok(r) => {
            let h: [f32; 4] = std::array::from_fn(|i| max(r[i], r[i + 4]));
            max(max(h[0], h[2]), max(h[1], h[3]))
        }
        Err(_) => rays.iter().fold(f32::NEG_INFINITY, |m, &t| max(m, t)),
    }
}

/// The part of the rays `a..b` whose nearest hit so far is not nearer than `near`, to
/// within a block of rays at either end.
#[inline]
fn trim((mut a, mut b): (usize, usize), near: f32, block_max: &[f32]) -> (usize, usize) {
    while a < b && block_max[a / BLOCK] < near {
        a = (a / BLOCK + 1) * BLOCK;
    }
    a = a.min(b);
    while b > a && block_max[(b - 1) / BLOCK] < near {
        b = (b - 1) / BLOCK * BLOCK;
    }
    (a, b.max(a))
}
