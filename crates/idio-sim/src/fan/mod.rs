//! The fan kernel: every ray of a fan that shares one origin (the laser's 361, the camera's
//! columns) cast at once, as an angular depth buffer.
//!
//! From the fan's origin, the solids within range are gathered by a vectorised pass over
//! their bounding boxes (or, in a world of many solids, over the cells of a grid,
//! `cells.rs`) and visited nearest first (with a grid, the cells nearest first and a cell's
//! solids in the cell's order). For each one, the contiguous range of rays
//! whose bearings it spans is found from the bearings of its bounding circle or its corners
//! (a cheap arctangent, widened by one ray on each side, so the range is conservative), less
//! the blocks of rays already nearer than it can be. Every ray of the range is then tested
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

mod cells;

use cells::CellGrid;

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

/// A solid as the kernel sees it: what its exact test reads (32 bytes) and an outline whose
/// convex hull holds it (for the ray range; read only for a solid that is not compact).
#[derive(Debug, Clone)]
pub(crate) struct FanSolid {
    exact: Exact,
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
}

/// What a solid's exact test reads.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Exact {
    kind: Kind,
    /// See [`FanSolid::radius`].
    compact: bool,
    /// The collider's index in the world's set (for the polygon fallback).
    pub(crate) collider: u32,
    /// The collider's translation and rotation (cos, sin), exactly as parry holds them.
    tx: f32,
    ty: f32,
    re: f32,
    im: f32,
    /// Cuboid: half extents; disc: (radius, unused).
    hx: f32,
    hy: f32,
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
        let collider = u32::try_from(collider).ok()?;
        let exact = Exact { kind, compact, collider, tx, ty, re, im, hx, hy };
        Some(FanSolid { exact, lo, hi, outline, centre, radius })
    }
}

/// Boxes and circles in f32, field by field, for the bounds pass (a loop the compiler
/// vectorises): the solids' and the cells' of [`crate::cells::CellGrid`]. The fields are
/// padded to a multiple of [`LANES`] with boxes at infinity, which no fan lists, so the
/// vectorised loop needs no scalar remainder (each of which cost as much as eight boxes).
#[derive(Debug, Clone, Default)]
pub(crate) struct Boxes {
    count: usize,
    pub(crate) lo_x: Vec<f32>,
    pub(crate) lo_y: Vec<f32>,
    pub(crate) hi_x: Vec<f32>,
    pub(crate) hi_y: Vec<f32>,
    centre_x: Vec<f32>,
    centre_y: Vec<f32>,
    /// The circle's radius plus the inside margin (infinite: no circle, see [`bound`]).
    radius: Vec<f32>,
}

/// The bounds pass's unit of work: its vectorised loop handles this many boxes at a time.
const LANES: usize = 16;

/// `v` in f32, rounded down (so an f32 box holds the f64 one).
pub(crate) fn round_down(v: f64) -> f32 {
    let f = v as f32;
    if f64::from(f) > v { f.next_down() } else { f }
}

/// `v` in f32, rounded up.
pub(crate) fn round_up(v: f64) -> f32 {
    let f = v as f32;
    if f64::from(f) < v { f.next_up() } else { f }
}

impl Boxes {
    /// The number of boxes (the fields hold padding beyond it).
    pub(crate) fn len(&self) -> usize {
        self.count
    }

    /// A box rounded outward, its circle's centre and radius (`None`: no circle).
    pub(crate) fn push(&mut self, lo: [f64; 2], hi: [f64; 2], centre: [f64; 2], radius: Option<f64>) {
        if self.count == self.lo_x.len() {
            // A box at infinity: no distance is within a fan's reach.
            let (inf, ninf) = (f32::INFINITY, f32::NEG_INFINITY);
            for (field, pad) in
                [(&mut self.lo_x, inf), (&mut self.lo_y, inf), (&mut self.hi_x, ninf), (&mut self.hi_y, ninf)]
            {
                field.resize(field.len() + LANES, pad);
            }
            for (field, pad) in [(&mut self.centre_x, 0.0), (&mut self.centre_y, 0.0), (&mut self.radius, inf)] {
                field.resize(field.len() + LANES, pad);
            }
        }
        let k = self.count;
        self.lo_x[k] = round_down(lo[0]);
        self.lo_y[k] = round_down(lo[1]);
        self.hi_x[k] = round_up(hi[0]);
        self.hi_y[k] = round_up(hi[1]);
        // The centre's own rounding (a few 1e-7 m) is far inside the margin.
        self.centre_x[k] = centre[0] as f32;
        self.centre_y[k] = centre[1] as f32;
        self.radius[k] = radius.map_or(f32::INFINITY, |r| round_up(r + INSIDE_MARGIN));
        self.count += 1;
    }
}

/// The solids the kernel casts against, their boxes and circles, and (for a set of many
/// solids) a grid of cells over them.
#[derive(Debug, Clone, Default)]
pub(crate) struct FanSet {
    solids: Vec<FanSolid>,
    boxes: Boxes,
    grid: Option<Grid>,
    /// Whether the set keeps a grid: `None`, by its size ([`GRID_MIN_SOLIDS`]).
    keep_grid: Option<bool>,
}

/// A set's grid of cells, and its entries' exact tests laid out for a single ray.
#[derive(Debug, Clone)]
struct Grid {
    cells: CellGrid,
    /// The exact tests of the cells' entries, in the grid's order.
    lanes: CuboidLanes,
    /// Whether each cell lists only cuboids (tested from `lanes`, many at once).
    only_cuboids: Vec<bool>,
}

/// A set of at least this many solids keeps a grid of cells: a scan then visits the solids
/// of the cells its rays may still meet, and the sonars walk the cells along their rays. A
/// smaller set is passed over whole, which costs less than the cells would (M1 and
/// `bench-open20` hold under 40 solids; `bench-open240`, 244).
const GRID_MIN_SOLIDS: usize = 64;

/// Cells per solid of the grid: larger cells than a single ray's alone would want, as
/// visiting a cell costs a fan more (its bearings) than it saves in hidden solids; a single
/// ray (a sonar's) walks the same cells and tests a cell's boxes eight at a time, for which
/// cells as large cost no more than smaller ones (a step of its walk costs about what testing
/// a block of boxes does).
const CELLS_PER_SOLID: f64 = 0.25;

impl FanSet {
    /// Adds a solid (a door's closing wall): the grid, if any, is rebuilt.
    pub(crate) fn push(&mut self, s: FanSolid) {
        self.add(s);
        self.index();
    }

    fn add(&mut self, s: FanSolid) {
        // A solid that is not compact finds its range from its corners: no circle marks it.
        self.boxes.push(s.lo, s.hi, s.centre, s.exact.compact.then_some(s.radius));
        self.solids.push(s);
    }

    fn index(&mut self) {
        let on = self.keep_grid.unwrap_or(self.solids.len() >= GRID_MIN_SOLIDS);
        let exact = |k: &u32| self.solids[*k as usize].exact;
        self.grid = on.then(|| CellGrid::build(&self.boxes, CELLS_PER_SOLID)).flatten().map(|cells| Grid {
            lanes: CuboidLanes::of(cells.items().iter().map(exact)),
            only_cuboids: (0..cells.cell_count())
                .map(|c| cells.solids_in(c).iter().all(|k| exact(k).kind == Kind::Cuboid))
                .collect(),
            cells,
        });
    }

    /// Keeps a grid whatever the set's size (`Some(true)`), none (`Some(false)`), or as
    /// its size says (`None`, the default). Every choice reads the same bits.
    pub(crate) fn set_grid(&mut self, grid: Option<bool>) {
        self.keep_grid = grid;
        self.index();
    }

    pub(crate) fn has_grid(&self) -> bool {
        self.grid.is_some()
    }
}

impl FromIterator<FanSolid> for FanSet {
    fn from_iter<I: IntoIterator<Item = FanSolid>>(iter: I) -> Self {
        let mut set = FanSet::default();
        for s in iter {
            set.add(s);
        }
        set.index();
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
pub(crate) const INSIDE_MARGIN: f64 = 1e-3;
/// Solids within a circle this wide find their ray range from the circle (see
/// [`Exact::compact`]); longer ones (walls) from their corners, whose range is tighter.
const COMPACT_RADIUS: f64 = 1.0;

/// Every box's bound seen from a fan's origin (see [`bounds`]), field by field.
#[derive(Debug, Clone, Default)]
struct Bounds {
    near: Vec<f32>,
    lo: Vec<f32>,
    hi: Vec<f32>,
    single: Vec<bool>,
    listed: Vec<bool>,
}

impl Bounds {
    #[inline]
    fn get(&self, k: usize) -> Bound {
        Bound { near: self.near[k], lo: self.lo[k], hi: self.hi[k], single: self.single[k], listed: self.listed[k] }
    }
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

/// Rays are passed over a block at a time where every ray of the block is already nearer
/// than a solid can be.
const BLOCK: usize = 8;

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

/// Where a fan is seen from, for the bounds (see [`bound`]).
#[derive(Debug, Clone, Copy)]
struct View {
    o: (f32, f32),
    /// The fan's middle ray.
    mid: (f32, f32),
    half_span: f32,
    single_half: f32,
    reach2: f32,
    /// The bearings, relative to ray 0, within a ray of the fan.
    window: (f32, f32),
}

/// A box's bound seen from a fan's origin (see [`bound`]).
#[derive(Debug, Clone, Copy)]
struct Bound {
    /// No time of impact within the box can be below this: its distance, less a margin for
    /// f32 rounding and for the f32 directions' lengths.
    near: f32,
    lo: f32,
    hi: f32,
    single: bool,
    listed: bool,
}

/// A box's bound seen from `v.o`: the floor under its times of impact, and the bearings
/// its circle spans relative to ray 0 of the fan, `lo` = -inf when the origin lies within
/// the circle or there is none. The circle's bearing is taken from the middle ray, so an
/// interval that fits within pi - span / 2 of it on either side has no copy a turn away
/// that could meet the fan (`single`). Listed: in range (the box within the longest ray)
/// and, with a single interval, with rays within it. In f32 and without branches, so the
/// pass over every box vectorises: each box's square roots and divisions would otherwise be
/// a long chain of dependent operations. The f32 rounding (a few 1e-6 rad and m) is far
/// inside the ray of widening and the millimetre margins the bounds are used with.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn bound(lo_x: f32, lo_y: f32, hi_x: f32, hi_y: f32, cx: f32, cy: f32, r: f32, v: View) -> Bound {
    let (ox, oy) = v.o;
    let (ux, uy) = v.mid;
    // `f32::max` as plain comparisons (no NaN here), which vectorise to one instruction.
    let max = |a: f32, b: f32| if a > b { a } else { b };
    let gx = max(max(lo_x - ox, ox - hi_x), 0.0);
    let gy = max(max(lo_y - oy, oy - hi_y), 0.0);
    let near2 = gx * gx + gy * gy;
    // The f32 box distance is within a few 1e-6 m of the f64 one: inside the margin.
    let d = (near2.sqrt() - 1e-3) * (1.0 - 1e-6);
    let (vx, vy) = (cx - ox, cy - oy);
    let c2 = vx * vx + vy * vy;
    // tan(asin(r / d)) bounds the circle's half-width from above.
    let half = r / max(c2 - r * r, f32::MIN_POSITIVE).sqrt();
    let centre = atan2_approx_f32(ux * vy - uy * vx, ux * vx + uy * vy) + v.half_span;
    let outside = c2 > r * r;
    let one = outside & (half <= v.single_half);
    let (a, b) = (centre - half, centre + half);
    Bound {
        near: if d > 0.0 { d } else { 0.0 },
        lo: if outside { a } else { f32::NEG_INFINITY },
        hi: b,
        single: one,
        listed: (near2 <= v.reach2) & (!one | ((b >= v.window.0) & (a <= v.window.1))),
    }
}

impl Boxes {
    /// Box `k`'s bound seen from `v.o`.
    fn bound(&self, k: usize, v: &View) -> Bound {
        bound(
            self.lo_x[k],
            self.lo_y[k],
            self.hi_x[k],
            self.hi_y[k],
            self.centre_x[k],
            self.centre_y[k],
            self.radius[k],
            *v,
        )
    }
}

/// Every box's bound seen from `v.o`, into `out`: field by field, so the compiler
/// vectorises it.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn bounds(boxes: &Boxes, v: &View, out: &mut Bounds) {
    // The padding too: a multiple of the loop's width.
    let m = boxes.lo_x.len();
    let Bounds { near, lo, hi, single, listed } = out;
    near.resize(m, 0.0);
    lo.resize(m, 0.0);
    hi.resize(m, 0.0);
    single.resize(m, false);
    listed.resize(m, false);
    let (near, lo, hi) = (&mut near[..m], &mut lo[..m], &mut hi[..m]);
    let (single, listed) = (&mut single[..m], &mut listed[..m]);
    let (lo_x, lo_y, hi_x, hi_y) = (&boxes.lo_x[..m], &boxes.lo_y[..m], &boxes.hi_x[..m], &boxes.hi_y[..m]);
    let (cx, cy, radius) = (&boxes.centre_x[..m], &boxes.centre_y[..m], &boxes.radius[..m]);
    let v = *v;
    for i in 0..m {
        let b = bound(lo_x[i], lo_y[i], hi_x[i], hi_y[i], cx[i], cy[i], radius[i], v);
        near[i] = b.near;
        lo[i] = b.lo;
        hi[i] = b.hi;
        single[i] = b.single;
        listed[i] = b.listed;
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

impl Boxes {
    /// Whether the ray from `o` along `d` (`inv` = 1 / `d`) meets box `k`, widened by a
    /// millimetre, within `max`: the slab test, conservative (a hit of the exact test lies
    /// inside the widened box). An axis the ray runs parallel to keeps the whole line when
    /// the origin lies within the slab, none otherwise.
    #[inline]
    fn slab_meets(&self, k: usize, o: (f32, f32), d: (f32, f32), inv: (f32, f32), max: f32) -> bool {
        const WIDEN: f32 = 1e-3;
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
        let (ax, bx) = slab(o.0, d.0, inv.0, self.lo_x[k], self.hi_x[k]);
        let (ay, by) = slab(o.1, d.1, inv.1, self.lo_y[k], self.hi_y[k]);
        ax.max(ay).max(0.0) <= bx.min(by).min(max) * (1.0 + 1e-6) + WIDEN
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
    polygon_cast: &impl Fn(&Exact, &Ray) -> Option<f32>,
) {
    exact(&s.exact, (origin[0] as Real, origin[1] as Real), dx, dy, max, out, polygon_cast);
}

/// The exact test of one solid on every ray of a slice, keeping the nearest hit: parry's
/// own arithmetic for boxes and discs, parry itself (`polygon_cast`) for polygons.
#[inline]
fn exact(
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
pub(crate) struct CuboidLanes {
    tx: Vec<f32>,
    ty: Vec<f32>,
    re: Vec<f32>,
    im: Vec<f32>,
    hx: Vec<f32>,
    hy: Vec<f32>,
}

impl CuboidLanes {
    /// The lanes of `solids` (cuboids: a ball or a polygon's lane is never read).
    fn of(solids: impl Iterator<Item = Exact>) -> CuboidLanes {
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
fn cuboids_on_ray(lanes: &CuboidLanes, range: std::ops::Range<usize>, o: (f32, f32), d: (f32, f32), max: f32) -> f32 {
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
    use super::{CuboidLanes, Exact, Kind, atan2_approx, atan2_approx_f32, cuboid, cuboids_on_ray};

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
