//! The fan kernel: every ray of a fan that shares one origin (the laser's 361, the camera's
//! columns) cast at once, as an angular depth buffer.
//!
//! From the fan's origin, the solids within range are gathered by a vectorised pass over
//! their bounding boxes (or, in a world of many solids, over the cells of a grid,
//! `cells`) and visited nearest first (with a grid, the cells nearest first and a cell's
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
//!
//! Its parts, each built only on those before it: `exact`, the exact tests; `boxes`, the
//! boxes and their bounds from an origin; `cells`, the grid; `set`, the solids and their
//! grid; `pass`, a fan's pass; `ray`, the sonars' single rays. This face re-exports what
//! the sensors and the world use.

mod boxes;
mod cells;
mod exact;
mod pass;
mod ray;
mod set;

pub(crate) use exact::Exact;
pub(crate) use pass::{FanRays, FanScratch, cast};
pub(crate) use ray::cast_rays;
pub(crate) use set::{FanSet, FanSolid, cast_solid};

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
