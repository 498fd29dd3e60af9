//! The solids the kernel casts against, each with its exact test, its box and its outline,
//! and for a world of many solids the grid of cells over them (one grid serves the laser's
//! and the camera's fans and the sonars' single rays).

use rapier2d::math::{Real, Vector};
use rapier2d::parry::bounding_volume::Aabb;
use rapier2d::parry::query::Ray;
use rapier2d::prelude::Collider;

use super::boxes::Boxes;
use super::cells::CellGrid;
use super::exact::{CuboidLanes, Exact, Kind, exact};

/// A solid as the kernel sees it: what its exact test reads (32 bytes) and an outline whose
/// convex hull holds it (for the ray range; read only for a solid that is not compact).
#[derive(Debug, Clone)]
pub(crate) struct FanSolid {
    pub(super) exact: Exact,
    /// The collider's AABB (f64 copies of parry's f32 bounds).
    pub(super) lo: [f64; 2],
    pub(super) hi: [f64; 2],
    /// Points whose convex hull holds the shape: the box's corners, the polygon's vertices,
    /// the disc's bounding square.
    pub(super) outline: Vec<[f64; 2]>,
    /// A circle about the outline: its centre and radius. A compact solid (a box, a disc, a
    /// polygon: not a long wall) finds its ray range from this circle, with one arctangent
    /// instead of one per vertex.
    centre: [f64; 2],
    radius: f64,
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

impl FanSolid {
    /// How far `(ox, oy)` lies outside the solid's box along each axis (0 within its span).
    #[inline]
    pub(super) fn gap(&self, ox: f64, oy: f64) -> (f64, f64) {
        ((self.lo[0] - ox).max(ox - self.hi[0]).max(0.0), (self.lo[1] - oy).max(oy - self.hi[1]).max(0.0))
    }
}

/// Solids within a circle this wide find their ray range from the circle (see
/// [`Exact::compact`]); longer ones (walls) from their corners, whose range is tighter.
const COMPACT_RADIUS: f64 = 1.0;

/// The solids the kernel casts against, their boxes and circles, and (for a set of many
/// solids) a grid of cells over them.
#[derive(Debug, Clone, Default)]
pub(crate) struct FanSet {
    pub(super) solids: Vec<FanSolid>,
    pub(super) boxes: Boxes,
    pub(super) grid: Option<Grid>,
    /// Whether the set keeps a grid: `None`, by its size ([`GRID_MIN_SOLIDS`]).
    keep_grid: Option<bool>,
}

/// A set's grid of cells, and its entries' exact tests laid out for a single ray.
#[derive(Debug, Clone)]
pub(super) struct Grid {
    pub(super) cells: CellGrid,
    /// The exact tests of the cells' entries, in the grid's order.
    pub(super) lanes: CuboidLanes,
    /// Whether each cell lists only cuboids (tested from `lanes`, many at once).
    pub(super) only_cuboids: Vec<bool>,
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
