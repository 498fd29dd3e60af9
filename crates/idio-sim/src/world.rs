//! The static world in Rapier: walls and obstacles as fixed colliders, each door's closing
//! wall (inserted up front, queried only once closed) and each door's marker as a sensor
//! collider that only the camera looks at.
//!
//! Queries run through Rapier's [`QueryPipeline`] over one parry [`Bvh`] of the solid
//! colliders that are currently in the world. The tree is built once per maze with a SAH
//! build (better than incremental insertion for a static scene) and rebuilt when a door
//! closes; it holds collider indices, exactly as Rapier's broad phase does, so the
//! pipeline resolves every leaf to its collider.

use std::fmt;

use rapier2d::math::{Pose, Real, Vector};
use rapier2d::parry::bounding_volume::Aabb;
use rapier2d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier2d::parry::query::details::ShapeCastOptions;
use rapier2d::parry::query::{DefaultQueryDispatcher, NonlinearRigidMotion, QueryDispatcher, Ray};
use rapier2d::parry::shape::{Cuboid, Shape};
use rapier2d::prelude::{
    Collider, ColliderBuilder, ColliderHandle, ColliderSet, QueryFilter, QueryFilterFlags,
    QueryPipeline, RigidBodySet,
};

use crate::geom::{RobotPose, vec2};
use crate::maze::{Door, SolidShape};
use crate::robot;

static DISPATCHER: DefaultQueryDispatcher = DefaultQueryDispatcher;
const DISPATCHER_REF: &DefaultQueryDispatcher = &DISPATCHER;

/// A door's marker as the camera sees it: a square, sensor-only.
#[derive(Debug, Clone, Copy)]
pub struct MarkerGeom {
    pub handle: ColliderHandle,
    pub centre: [f64; 2],
    pub half_size: f64,
    /// Orientation of the square (along the door's opening).
    pub heading: f64,
}

/// The colliders of one maze and the query structure over the solid ones.
#[derive(Clone)]
pub struct World {
    colliders: ColliderSet,
    bodies: RigidBodySet,
    bvh: Bvh,
    /// The leaves of `bvh`: (collider index, AABB) of every solid currently in the world.
    leaves: Vec<(usize, Aabb)>,
    closing: Vec<(usize, Aabb)>,
    closed: Vec<bool>,
    markers: Vec<MarkerGeom>,
    footprint: Cuboid,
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
        SolidShape::Rect { centre, half, heading } => {
            ColliderBuilder::cuboid(half[0] as Real, half[1] as Real)
                .position(Pose::new(vec2(centre[0], centre[1]), *heading as Real))
        }
        SolidShape::Polygon { points } => {
            let pts: Vec<Vector> = points.iter().map(|p| vec2(p[0], p[1])).collect();
            ColliderBuilder::convex_hull(&pts)?
        }
        SolidShape::Disc { centre, radius } => ColliderBuilder::ball(*radius as Real)
            .position(Pose::new(vec2(centre[0], centre[1]), 0.0)),
    };
    Some(c.build())
}

impl World {
    /// Builds the world: solids first in the given order, then the doors' closing walls,
    /// then the markers, so collider indices are the same on every build.
    pub(crate) fn build(solids: &[SolidShape], doors: &[Door]) -> Option<World> {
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
            let c = collider_for(&d.closing)?;
            let aabb = c.compute_aabb();
            let h = colliders.insert(c);
            closing.push((h.into_raw_parts().0 as usize, aabb));
        }
        let mut markers = Vec::with_capacity(doors.len());
        for d in doors {
            let half = d.marker_size / 2.0;
            let c = ColliderBuilder::cuboid(half as Real, half as Real)
                .position(Pose::new(
                    vec2(d.marker_centre[0], d.marker_centre[1]),
                    d.heading as Real,
                ))
                .sensor(true)
                .build();
            let handle = colliders.insert(c);
            markers.push(MarkerGeom {
                handle,
                centre: d.marker_centre,
                half_size: half,
                heading: d.heading,
            });
        }
        let bvh = Bvh::from_iter(BvhBuildStrategy::Binned, leaves.iter().copied());
        Some(World {
            colliders,
            bodies: RigidBodySet::new(),
            bvh,
            leaves,
            closed: vec![false; doors.len()],
            closing,
            markers,
            footprint: robot::footprint_shape(),
        })
    }

    /// The pipeline over the solids in the world (markers are sensors and never in it).
    #[inline]
    pub fn query(&self) -> QueryPipeline<'_> {
        QueryPipeline {
            dispatcher: &DISPATCHER,
            bvh: &self.bvh,
            bodies: &self.bodies,
            colliders: &self.colliders,
            filter: QueryFilter::from(QueryFilterFlags::EXCLUDE_SENSORS),
        }
    }

    pub fn colliders(&self) -> &ColliderSet {
        &self.colliders
    }

    pub fn markers(&self) -> &[MarkerGeom] {
        &self.markers
    }

    pub fn marker_collider(&self, door: usize) -> Option<&Collider> {
        self.colliders.get(self.markers.get(door)?.handle)
    }

    pub fn door_closed(&self, door: usize) -> bool {
        self.closed.get(door).copied().unwrap_or(false)
    }

    /// Number of solid colliders currently in the world.
    pub fn solid_count(&self) -> usize {
        self.leaves.len()
    }

    /// Puts a door's closing wall into the world (idempotent).
    pub fn close_door(&mut self, door: usize) {
        if door >= self.closed.len() || self.closed[door] {
            return;
        }
        self.closed[door] = true;
        self.leaves.push(self.closing[door]);
        self.bvh = Bvh::from_iter(BvhBuildStrategy::Binned, self.leaves.iter().copied());
    }

    /// The closing wall of a door as a collider.
    pub fn closing_collider(&self, door: usize) -> Option<&Collider> {
        let (idx, _) = *self.closing.get(door)?;
        self.colliders.get_unknown_gen(idx as u32).map(|(c, _)| c)
    }

    /// Distance along a ray to the first solid, within `max`.
    #[inline]
    pub fn cast_ray(&self, q: &QueryPipeline<'_>, origin: [f64; 2], dir: [f64; 2], max: f64) -> Option<f64> {
        let ray = Ray::new(vec2(origin[0], origin[1]), vec2(dir[0], dir[1]));
        q.cast_ray(&ray, max as Real, true).map(|(_, t)| t as f64)
    }

    /// Whether the footprint at `pose` overlaps any solid.
    pub fn footprint_overlaps(&self, pose: &RobotPose) -> bool {
        let q = self.query();
        q.intersect_shape(robot::footprint_pose(pose), &self.footprint).next().is_some()
    }

    /// Distance from `p` to the nearest solid, if one is within `max`.
    pub fn distance_to_solids(&self, p: [f64; 2], max: f64) -> Option<f64> {
        let q = self.query();
        let point = vec2(p[0], p[1]);
        q.project_point(point, max as Real, true).map(|(_, proj)| {
            if proj.is_inside { 0.0 } else { (proj.point - point).length() as f64 }
        })
    }

    /// Whether moving the footprint from `from` to `to` (a straight path of the centre of
    /// rotation while turning at a constant rate) touches any solid.
    pub fn sweep_hits(&self, from: &RobotPose, to: &RobotPose) -> bool {
        let q = self.query();
        let start = robot::footprint_pose(from);
        let dtheta = crate::geom::normalize_angle(to.theta - from.theta);
        let motion = NonlinearRigidMotion::new(
            start,
            // The footprint turns about the centre of rotation, which sits at +0.04 m in the
            // footprint's own frame.
            vec2(-robot::BODY_OFFSET, 0.0),
            vec2(to.x - from.x, to.y - from.y),
            dtheta as Real,
        );
        q.cast_shape_nonlinear(&motion, &self.footprint as &dyn Shape, 0.0, 1.0, true).is_some()
    }

    /// Whether the footprint at `pose` overlaps a given collider.
    pub fn footprint_overlaps_collider(&self, pose: &RobotPose, collider: &Collider) -> bool {
        let pos12 = robot::footprint_pose(pose).inv_mul(collider.position());
        DISPATCHER_REF
            .intersection_test(&pos12, &self.footprint, collider.shape())
            .map_or(true, |hit| hit.intersecting)
    }

    /// Linear shape cast of the footprint (kept for benchmarks against the nonlinear one).
    pub fn linear_sweep_hits(&self, from: &RobotPose, to: &RobotPose) -> bool {
        let q = self.query();
        let opts = ShapeCastOptions::with_max_time_of_impact(1.0);
        q.cast_shape(&robot::footprint_pose(from), vec2(to.x - from.x, to.y - from.y), &self.footprint, opts)
            .is_some()
            || self.footprint_overlaps(to)
    }
}
