//! The static world in Rapier: walls and obstacles as fixed colliders, each door's closing
//! wall (inserted up front, queried only once closed) and each door's marker as a sensor
//! collider that only the camera looks at.
//!
//! Queries run through Rapier's [`QueryPipeline`] over one parry [`Bvh`] of the solid
//! colliders that are currently in the world. The tree is built once per maze with a SAH
//! build (better than incremental insertion for a static scene) and rebuilt when a door
//! closes; it holds collider indices, exactly as Rapier's broad phase does, so the
//! pipeline resolves every leaf to its collider.
//!
//! The build is parry's PLOC, which pairs each node with its best neighbour in Morton order,
//! pass after pass. Solids piled on one another (coincident or nested boxes) defeat it: a
//! pass then pairs only a few nodes, the passes grow with the pile, the time grows with its
//! square and the tree's depth with its size (52,000 coincident boxes took 48 s; 55,000
//! overflowed the stack in parry's recursive refit). [`build_strategy`] counts PLOC's passes
//! before building (the same arithmetic, without the tree) and, past [`MAX_PLOC_PASSES`],
//! builds top-down by binned SAH instead, which splits a pile in halves: a shallow tree in
//! `n log n`. Every query returns a nearest distance, a first time of impact or a yes or no,
//! so the tree's shape changes no result; worlds that PLOC builds well keep its tree.

use std::fmt;

use rapier2d::math::{Pose, Real, Vector};
use rapier2d::parry::bounding_volume::Aabb;
use rapier2d::parry::bounding_volume::BoundingVolume;
use rapier2d::parry::partitioning::{Bvh, BvhBuildStrategy, BvhNode};
use rapier2d::parry::query::{DefaultQueryDispatcher, QueryDispatcher, Ray};
use rapier2d::parry::shape::{Cuboid, Shape};
use rapier2d::parry::utils::morton::morton_encode_u64_unorm;
use rapier2d::prelude::{
    Collider, ColliderBuilder, ColliderHandle, ColliderSet, QueryFilter, QueryPipeline, RigidBodySet,
};

use crate::fan::{self, Exact, FanRays, FanScratch, FanSet, FanSolid};
use crate::geom::{RobotPose, SolidShape, normalize_angle, vec2};
use crate::robot;

static DISPATCHER: DefaultQueryDispatcher = DefaultQueryDispatcher;
/// Advancement steps a sweep may take against one collider before it counts as touching.
const MAX_ADVANCEMENT_STEPS: usize = 256;
/// The most passes PLOC may take over a world's solids before the tree is built top-down
/// instead ([`build_strategy`]): a world PLOC builds well takes a few dozen (each of Stage's
/// 21 bitmaps, up to `hospital.png`'s 6,185 boxes, takes 10 to 46; 50,000 boxes strewn at
/// random, 45), a pile of `k` coincident solids about `k`.
pub const MAX_PLOC_PASSES: usize = 96;

/// A door's marker as the camera sees it: a square, sensor-only.
#[derive(Debug, Clone, Copy)]
pub struct MarkerGeom {
    /// The marker's sensor collider.
    pub handle: ColliderHandle,
    /// The square's centre, metres.
    pub centre: [f64; 2],
    /// Half the square's side, metres.
    pub half_size: f64,
    /// Orientation of the square (along the door's opening).
    pub heading: f64,
}

/// What the world needs of a door: its closing wall and its marker square.
#[derive(Debug, Clone, Copy)]
pub struct DoorParts<'a> {
    /// The wall that closes the doorway once the robot is through.
    pub closing: &'a SolidShape,
    /// The marker square's centre, metres.
    pub marker_centre: [f64; 2],
    /// The marker square's side, metres.
    pub marker_size: f64,
    /// Direction of the opening, radians (the marker square's orientation).
    pub heading: f64,
}

/// The colliders of one maze and the query structure over the solid ones.
#[derive(Clone)]
pub struct World {
    colliders: ColliderSet,
    bodies: RigidBodySet,
    bvh: Bvh,
    /// How `bvh` is built (and rebuilt when a door closes).
    strategy: BvhBuildStrategy,
    /// The leaves of `bvh`: (collider index, AABB) of every solid currently in the world.
    leaves: Vec<(usize, Aabb)>,
    /// The fan kernel's copy of each leaf, in the same order.
    fan_solids: FanSet,
    closing: Vec<(usize, Aabb)>,
    closing_fan: Vec<FanSolid>,
    closed: Vec<bool>,
    markers: Vec<MarkerGeom>,
    /// The fan kernel's copy of each marker (for the camera's columns).
    marker_fan: Vec<FanSolid>,
    footprint: Cuboid,
    /// The footprint grown by [`robot::SKIN`] on every side.
    footprint_skin: Cuboid,
}

impl fmt::Debug for World {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("World")
            .field("colliders", &self.colliders.len())
            .field("solids_in_world", &self.leaves.len())
            .field("doors_closed", &self.closed)
            .field("markers", &self.markers.len())
            .finish()
    }
}

/// A collider for one solid shape (`None` for a degenerate polygon, which validation
/// rejects before a world is built).
pub(crate) fn collider_for(shape: &SolidShape) -> Option<Collider> {
    let c = match shape {
        SolidShape::Rect { centre, half, heading } => ColliderBuilder::cuboid(half[0] as Real, half[1] as Real)
            .position(Pose::new(vec2(centre[0], centre[1]), *heading as Real)),
        SolidShape::Polygon { points } => {
            let pts: Vec<Vector> = points.iter().map(|p| vec2(p[0], p[1])).collect();
            ColliderBuilder::convex_hull(&pts)?
        }
        SolidShape::Disc { centre, radius } => {
            ColliderBuilder::ball(*radius as Real).position(Pose::new(vec2(centre[0], centre[1]), 0.0))
        }
    };
    Some(c.build())
}

/// The number of passes parry's PLOC build ([`BvhBuildStrategy::Ploc`]) makes over `leaves`,
/// or `None` past `cap`: the same Morton sort and the same pairing of each node with the
/// neighbour (16 either side) whose merged box has the least perimeter, mutual pairs merged,
/// on the same f32 boxes, without building the tree. Each pass adds at most one level.
pub fn ploc_passes(leaves: &[(usize, Aabb)], cap: usize) -> Option<usize> {
    const SEARCH_RADIUS: usize = 16;
    let mut nodes: Vec<Aabb> = leaves.iter().map(|&(_, aabb)| aabb).collect();
    if nodes.len() < 2 {
        return Some(0);
    }
    let centres = Aabb::from_points(nodes.iter().map(|a| a.center()));
    let inv_extents = centres.extents().map(|e| 1.0 / e);
    nodes.sort_by_cached_key(|a| morton_encode_u64_unorm((a.center() - centres.mins) * inv_extents));
    let mut candidates = vec![usize::MAX; nodes.len()];
    let mut next = Vec::with_capacity(nodes.len());
    let mut passes = 0;
    while nodes.len() > 1 {
        passes += 1;
        if passes > cap {
            return None;
        }
        let last = nodes.len() - 1;
        for (i, node) in nodes.iter().enumerate() {
            let mut best = (Real::MAX, usize::MAX);
            for (k, other) in
                nodes.iter().enumerate().take((i + SEARCH_RADIUS).min(last) + 1).skip(i.saturating_sub(SEARCH_RADIUS))
            {
                let sah = node.merged(other).half_area_or_perimeter();
                if k != i && sah < best.0 {
                    best = (sah, k);
                }
            }
            candidates[i] = best.1;
        }
        for (i, node) in nodes.iter().enumerate() {
            let k = candidates[i];
            match nodes.get(k) {
                Some(other) if candidates.get(k) == Some(&i) => {
                    if i < k {
                        next.push(node.merged(other));
                    }
                }
                _ => next.push(*node),
            }
        }
        std::mem::swap(&mut nodes, &mut next);
        next.clear();
    }
    Some(passes)
}

/// How to build the tree over `leaves`: PLOC when it takes at most [`MAX_PLOC_PASSES`]
/// passes, else binned SAH (see the module's notes).
pub fn build_strategy(leaves: &[(usize, Aabb)]) -> BvhBuildStrategy {
    match ploc_passes(leaves, MAX_PLOC_PASSES) {
        Some(_) => BvhBuildStrategy::Ploc,
        None => BvhBuildStrategy::Binned,
    }
}

impl World {
    /// Builds the world: solids first in the given order, then the doors' closing walls,
    /// then the markers, so collider indices are the same on every build.
    pub(crate) fn build(solids: &[SolidShape], doors: &[DoorParts<'_>]) -> Option<World> {
        let mut colliders = ColliderSet::new();
        let mut leaves = Vec::with_capacity(solids.len());
        for s in solids {
            let c = collider_for(s)?;
            let aabb = c.compute_aabb();
            let h = colliders.insert(c);
            leaves.push((h.into_raw_parts().0 as usize, aabb));
        }
        let mut closing = Vec::with_capacity(doors.len());
        for d in doors {
            let c = collider_for(d.closing)?;
            let aabb = c.compute_aabb();
            let h = colliders.insert(c);
            closing.push((h.into_raw_parts().0 as usize, aabb));
        }
        let mut markers = Vec::with_capacity(doors.len());
        for d in doors {
            let half = d.marker_size / 2.0;
            let c = ColliderBuilder::cuboid(half as Real, half as Real)
                .position(Pose::new(vec2(d.marker_centre[0], d.marker_centre[1]), d.heading as Real))
                .sensor(true)
                .build();
            let handle = colliders.insert(c);
            markers.push(MarkerGeom { handle, centre: d.marker_centre, half_size: half, heading: d.heading });
        }
        // Decided once, over every solid a run may hold (all doors closed).
        let all: Vec<(usize, Aabb)> = leaves.iter().chain(&closing).copied().collect();
        let strategy = build_strategy(&all);
        let bvh = Bvh::from_iter(strategy, leaves.iter().copied());
        let fan_solids = leaves
            .iter()
            .map(|&(idx, aabb)| FanSolid::new(idx, colliders.get_unknown_gen(idx as u32)?.0, &aabb))
            .collect::<Option<FanSet>>()?;
        let closing_fan = closing
            .iter()
            .map(|&(idx, aabb)| FanSolid::new(idx, colliders.get_unknown_gen(idx as u32)?.0, &aabb))
            .collect::<Option<Vec<_>>>()?;
        let marker_fan = markers
            .iter()
            .map(|m| {
                let c = colliders.get(m.handle)?;
                FanSolid::new(m.handle.into_raw_parts().0 as usize, c, &c.compute_aabb())
            })
            .collect::<Option<Vec<_>>>()?;
        Some(World {
            colliders,
            bodies: RigidBodySet::new(),
            bvh,
            strategy,
            leaves,
            fan_solids,
            closed: vec![false; doors.len()],
            closing,
            closing_fan,
            markers,
            marker_fan,
            footprint: robot::footprint_shape(),
            footprint_skin: robot::footprint_with_skin(),
        })
    }

    /// The pipeline over the solids in the world. The markers (sensors) and the closing walls
    /// of open doors are never in its tree, so it needs no filter (an empty filter is also
    /// the cheapest per leaf).
    #[inline]
    pub fn query(&self) -> QueryPipeline<'_> {
        QueryPipeline {
            dispatcher: &DISPATCHER,
            bvh: &self.bvh,
            bodies: &self.bodies,
            colliders: &self.colliders,
            filter: QueryFilter::default(),
        }
    }

    /// Every collider: the solids, every door's closing wall (queried once closed) and the markers.
    pub fn colliders(&self) -> &ColliderSet {
        &self.colliders
    }

    /// The doors' markers, in the doors' order.
    pub fn markers(&self) -> &[MarkerGeom] {
        &self.markers
    }

    /// Door `door`'s marker collider (`None` for a door the maze does not have).
    pub fn marker_collider(&self, door: usize) -> Option<&Collider> {
        self.colliders.get(self.markers.get(door)?.handle)
    }

    /// Whether door `door` is closed (false for a door the maze does not have).
    pub fn door_closed(&self, door: usize) -> bool {
        self.closed.get(door).copied().unwrap_or(false)
    }

    /// Number of solid colliders currently in the world.
    pub fn solid_count(&self) -> usize {
        self.leaves.len()
    }

    /// Whether the fan kernel keeps a grid of cells over the solids: always (`Some(true)`),
    /// never (`Some(false)`), or for a world of many solids (`None`, the default; a world
    /// with no solids has none either way). Every choice reads the same bits; the tests
    /// cast with both.
    pub fn set_cell_grid(&mut self, grid: Option<bool>) {
        self.fan_solids.set_grid(grid);
    }

    /// Whether the fan kernel casts through a grid of cells (see [`World::set_cell_grid`]).
    pub fn has_cell_grid(&self) -> bool {
        self.fan_solids.has_grid()
    }

    /// Puts a door's closing wall into the world (idempotent).
    pub fn close_door(&mut self, door: usize) {
        if door >= self.closed.len() || self.closed[door] {
            return;
        }
        self.closed[door] = true;
        self.leaves.push(self.closing[door]);
        self.fan_solids.push(self.closing_fan[door].clone());
        self.bvh = Bvh::from_iter(self.strategy, self.leaves.iter().copied());
    }

    /// The closing wall of a door as a collider.
    pub fn closing_collider(&self, door: usize) -> Option<&Collider> {
        let (idx, _) = *self.closing.get(door)?;
        self.colliders.get_unknown_gen(idx as u32).map(|(c, _)| c)
    }

    /// Distance along a ray to the first solid, within `max`.
    ///
    /// The pipeline's tree is walked best-first with parry's `find_best`, as its `cast_ray`
    /// does, but the node test uses the ray's precomputed inverse direction (the slab test
    /// parry uses in 3D): in 2D parry divides by the direction at every node, which was
    /// most of the cost of a scan. Leaves are cast exactly on the colliders' shapes.
    #[inline]
    pub fn cast_ray(&self, q: &QueryPipeline<'_>, origin: [f64; 2], dir: [f64; 2], max: f64) -> Option<f64> {
        let ray = Ray::new(vec2(origin[0], origin[1]), vec2(dir[0], dir[1]));
        let max = max as Real;
        let inv = Vector::new(1.0 / ray.dir.x, 1.0 / ray.dir.y);
        let o = ray.origin;
        let hit = q.bvh.find_best(
            max,
            |node: &BvhNode, _best: Real| {
                let (lo, hi) = (node.mins(), node.maxs());
                let (t1x, t2x) = ((lo.x - o.x) * inv.x, (hi.x - o.x) * inv.x);
                let (t1y, t2y) = ((lo.y - o.y) * inv.y, (hi.y - o.y) * inv.y);
                // Plain comparisons compile to single min/max instructions; a NaN (a ray on
                // a slab's plane) only makes the test conservative, the leaf test is exact.
                let (nx, fx) = if t1x < t2x { (t1x, t2x) } else { (t2x, t1x) };
                let (ny, fy) = if t1y < t2y { (t1y, t2y) } else { (t2y, t1y) };
                let tmin = if nx > ny { nx } else { ny };
                let tmax = if fx < fy { fx } else { fy };
                if tmax >= tmin && tmax >= 0.0 { tmin } else { Real::MAX }
            },
            |leaf: u32, best: Real| {
                let (co, _) = q.colliders.get_unknown_gen(leaf)?;
                co.shape().cast_ray(co.position(), &ray, best, true)
            },
        );
        hit.and_then(|(_, t)| (t < max).then_some(t as f64))
    }

    /// Casts a fan of rays from one origin with the fan kernel ([`crate::fan`]): `best[i]`
    /// becomes the nearest time of impact of ray `i` (parry's f32 value; `f32::INFINITY`
    /// for none), so ray `i` reads what [`World::cast_ray`] reads: `Some(best[i])` when
    /// `best[i] < max as f32`.
    pub(crate) fn cast_fan_f32(&self, rays: &FanRays<'_>, max: f64, best: &mut [f32], scratch: &mut FanScratch) {
        fan::cast(&self.fan_solids, rays, max as Real, best, scratch, self.polygon_cast(max));
    }

    /// Marker `k`'s square on rays from `origin` along the f32 directions `dx`, `dy` with the
    /// kernel's exact test: `out[i]` becomes ray `i`'s time of impact within `max` (parry's
    /// `Shape::cast_ray` on the marker's collider, bit for bit), or `f32::INFINITY`.
    pub(crate) fn cast_marker_f32(
        &self,
        k: usize,
        origin: [f64; 2],
        dx: &[f32],
        dy: &[f32],
        max: f64,
        out: &mut [f32],
    ) {
        out.fill(f32::INFINITY);
        if let Some(s) = self.marker_fan.get(k) {
            fan::cast_solid(s, origin, dx, dy, max as Real, out, &self.polygon_cast(max));
        }
    }

    /// parry's ray cast on a polygon solid of the kernel's, within `max`.
    fn polygon_cast(&self, max: f64) -> impl Fn(&Exact, &Ray) -> Option<f32> + '_ {
        move |s, ray| {
            let (co, _) = self.colliders.get_unknown_gen(s.collider)?;
            co.shape().cast_ray(co.position(), ray, max as Real, true)
        }
    }

    /// Rays from a few origins within `radius` of `centre` (the sonars) with the fan
    /// kernel's exact tests ([`fan::cast_rays`]): `out[i]` becomes ray `i`'s nearest time of
    /// impact, so it reads what [`World::cast_ray`] reads, `Some(out[i])` when that is below
    /// `max as f32`.
    pub(crate) fn cast_rays_f32(
        &self,
        centre: [f64; 2],
        radius: f64,
        rays: &[([f64; 2], [f32; 2])],
        max: f64,
        out: &mut [f32],
        candidates: &mut Vec<u64>,
    ) {
        let cast = self.polygon_cast(max);
        fan::cast_rays(&self.fan_solids, centre, radius, rays, max as Real, out, candidates, cast);
    }

    /// The few-rays kernel on rays from `origins` (within `radius` of `centre`) along
    /// `dirs` (into `out`, one reading per ray, what [`World::cast_ray`] reads for each).
    /// The sonars call the kernel directly; this is the entry point of the oracle's tests.
    pub fn cast_rays(
        &self,
        centre: [f64; 2],
        radius: f64,
        rays: &[([f64; 2], [f64; 2])],
        max: f64,
        out: &mut Vec<Option<f64>>,
    ) {
        let rays32: Vec<([f64; 2], [f32; 2])> = rays.iter().map(|&(o, d)| (o, [d[0] as f32, d[1] as f32])).collect();
        let mut best = vec![f32::INFINITY; rays.len()];
        self.cast_rays_f32(centre, radius, &rays32, max, &mut best, &mut Vec::new());
        let max32 = max as Real;
        out.clear();
        out.extend(best.iter().map(|&t| (t < max32).then_some(f64::from(t))));
    }

    /// The fan kernel on rays from `origin` along `dirs` (into `out`, one reading per ray,
    /// what [`World::cast_ray`] reads for each), where ray `i` points within a few 1e-7 rad of
    /// the world angle `angle0 + i * step` (`step` > 0; the kernel finds each solid's rays
    /// from these angles, widened by a ray). The laser calls the kernel directly; this is
    /// the entry point of the oracle's tests.
    pub fn cast_fan(
        &self,
        origin: [f64; 2],
        dirs: &[[f64; 2]],
        angle0: f64,
        step: f64,
        max: f64,
        out: &mut Vec<Option<f64>>,
    ) {
        let dx: Vec<f32> = dirs.iter().map(|d| d[0] as f32).collect();
        let dy: Vec<f32> = dirs.iter().map(|d| d[1] as f32).collect();
        let mut best = vec![f32::INFINITY; dirs.len()];
        let mut scratch = FanScratch::default();
        self.cast_fan_f32(&FanRays { origin, angle0, step, dx: &dx, dy: &dy }, max, &mut best, &mut scratch);
        let max32 = max as Real;
        out.clear();
        out.extend(best.iter().map(|&t| (t < max32).then_some(f64::from(t))));
    }

    /// Whether the footprint at `pose` overlaps any solid.
    pub fn footprint_overlaps(&self, pose: &RobotPose) -> bool {
        let q = self.query();
        q.intersect_shape(robot::footprint_pose(pose), &self.footprint).next().is_some()
    }

    /// Whether the footprint at `pose` keeps at least [`robot::SKIN`] from every solid: the
    /// invariant of every pose the robot is allowed to take.
    pub fn footprint_clear(&self, pose: &RobotPose) -> bool {
        let q = self.query();
        q.intersect_shape(robot::footprint_pose(pose), &self.footprint_skin).next().is_none()
    }

    /// Distance from `p` to the nearest solid, if one is within `max`.
    pub fn distance_to_solids(&self, p: [f64; 2], max: f64) -> Option<f64> {
        let q = self.query();
        let point = vec2(p[0], p[1]);
        q.project_point(point, max as Real, true)
            .map(|(_, proj)| if proj.is_inside { 0.0 } else { (proj.point - point).length() as f64 })
    }

    /// The solid nearest to `p` within `max`, as (its index in build order, distance).
    /// While every door is open the solids in the tree are exactly those given to
    /// `World::build`, so the index is the solid's.
    pub fn nearest_solid(&self, p: [f64; 2], max: f64) -> Option<(usize, f64)> {
        let q = self.query();
        let point = vec2(p[0], p[1]);
        q.project_point(point, max as Real, true).map(|(h, proj)| {
            let d = if proj.is_inside { 0.0 } else { (proj.point - point).length() as f64 };
            (h.into_raw_parts().0 as usize, d)
        })
    }

    /// Whether moving the footprint from `from` to `to` (the centre of rotation along the
    /// chord while the heading turns at a constant rate) comes within half the skin of any
    /// solid.
    ///
    /// Conservative advancement: no point of the footprint moves faster than
    /// |displacement| + circumscribed radius x |turn| per unit of the motion's time, so the
    /// footprint can advance by its current distance over that bound without touching
    /// anything. This never misses a contact, turning or not (parry's nonlinear shape cast
    /// reports contacts at 1-2 mm separation, which would jam a robot at a wall).
    pub fn sweep_hits(&self, from: &RobotPose, to: &RobotPose) -> bool {
        let dtheta = normalize_angle(to.theta - from.theta);
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        let bound = dx.hypot(dy) + robot::CIRCUMSCRIBED_RADIUS * dtheta.abs();
        if bound == 0.0 {
            return false;
        }
        let hit = 0.5 * robot::SKIN;
        let start = robot::footprint_pose(from);
        let end = robot::footprint_pose(to);
        let sweep = self
            .footprint
            .compute_aabb(&start)
            .merged(&self.footprint.compute_aabb(&end))
            .loosened((robot::CIRCUMSCRIBED_RADIUS * dtheta.abs()) as Real + robot::SKIN as Real);
        let q = self.query();
        for (_, collider) in q.intersect_aabb_conservative(sweep) {
            let mut t = 0.0f64;
            for _ in 0..MAX_ADVANCEMENT_STEPS {
                let p = RobotPose::new(from.x + t * dx, from.y + t * dy, from.theta + t * dtheta);
                let d = DISPATCHER
                    .distance(
                        &robot::footprint_pose(&p).inv_mul(collider.position()),
                        &self.footprint,
                        collider.shape(),
                    )
                    .map_or(0.0, |r| r.distance as f64);
                if d < hit {
                    return true;
                }
                t += d / bound;
                if t >= 1.0 {
                    break;
                }
            }
            if t < 1.0 {
                // Grazing for longer than the step budget: stop, as if touching.
                return true;
            }
        }
        false
    }

    /// Whether the footprint at `pose` overlaps a given collider.
    pub fn footprint_overlaps_collider(&self, pose: &RobotPose, collider: &Collider) -> bool {
        let pos12 = robot::footprint_pose(pose).inv_mul(collider.position());
        DISPATCHER.intersection_test(&pos12, &self.footprint, collider.shape()).map_or(true, |hit| hit.intersecting)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn square(x: f64, y: f64) -> SolidShape {
        SolidShape::Rect { centre: [x, y], half: [0.25, 0.25], heading: 0.0 }
    }

    #[test]
    fn scattered_solids_keep_ploc_and_a_pile_is_built_top_down() {
        // 1,600 boxes on a grid: PLOC, in a few dozen passes.
        let grid: Vec<SolidShape> = (0..1600).map(|i| square((i % 40) as f64, (i / 40) as f64)).collect();
        let world = World::build(&grid, &[]).unwrap();
        assert_eq!(world.strategy, BvhBuildStrategy::Ploc);
        assert!(ploc_passes(&world.leaves, usize::MAX).unwrap() < 40);
        // A pile of 300 coincident boxes: PLOC would pair one node a pass, 299 passes and a
        // tree as deep, the count being the build's own.
        let pile = vec![square(1.0, 1.0); 300];
        let world = World::build(&pile, &[]).unwrap();
        let passes = ploc_passes(&world.leaves, usize::MAX).unwrap();
        assert_eq!(passes, 299);
        assert!(ploc_passes(&world.leaves, MAX_PLOC_PASSES).is_none());
        let ploc = Bvh::from_iter(BvhBuildStrategy::Ploc, world.leaves.iter().copied());
        assert_eq!(ploc.subtree_depth(0) as usize, passes + 1);
        // Built top-down instead: a balanced tree, kept when a door closes.
        assert_eq!(world.strategy, BvhBuildStrategy::Binned);
        assert!(world.bvh.subtree_depth(0) <= 12, "{}", world.bvh.subtree_depth(0));
        let closing = SolidShape::wall([3.0, 0.0], [3.0, 1.0], 0.1);
        let door = DoorParts { closing: &closing, marker_centre: [3.0, 0.5], marker_size: 0.3, heading: 0.0 };
        let mut world = World::build(&pile, &[door]).unwrap();
        world.close_door(0);
        assert_eq!(world.strategy, BvhBuildStrategy::Binned);
        assert!(world.bvh.subtree_depth(0) <= 12, "{}", world.bvh.subtree_depth(0));
        // Every query answers as over PLOC's tree.
        let mut deep = world.clone();
        deep.bvh = Bvh::from_iter(BvhBuildStrategy::Ploc, deep.leaves.iter().copied());
        for i in 0..400 {
            let p = [-1.0 + 0.2 * (i % 20) as f64, -1.0 + 0.2 * (i / 20) as f64];
            assert_eq!(world.distance_to_solids(p, 5.0), deep.distance_to_solids(p, 5.0), "{p:?}");
            assert_eq!(world.nearest_solid(p, 5.0).map(|n| n.1), deep.nearest_solid(p, 5.0).map(|n| n.1));
            let dir = [(i as f64).cos(), (i as f64).sin()];
            assert_eq!(world.cast_ray(&world.query(), p, dir, 8.0), deep.cast_ray(&deep.query(), p, dir, 8.0));
            let pose = RobotPose::new(p[0], p[1], 0.1 * i as f64);
            assert_eq!(world.footprint_overlaps(&pose), deep.footprint_overlaps(&pose), "{p:?}");
        }
    }
}
