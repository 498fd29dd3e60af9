//! Small planar helpers shared by the maze, the world and the sensors, and the solid shapes
//! a world is built from (below both the maze, which validates them, and the world, which
//! turns them into colliders).
//!
//! The simulator keeps poses and sensor readings in `f64`; Rapier and parry run in `f32`,
//! so the conversions live here, in one place.

use rapier2d::math::{Pose, Real, Vector};
use serde::{Deserialize, Serialize};

/// A planar pose of the robot's centre of rotation: metres and radians, heading
/// counter-clockwise from the world's +x axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RobotPose {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians.
    pub theta: f64,
}

impl RobotPose {
    /// The pose (x, y, theta).
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        RobotPose { x, y, theta }
    }

    /// A point given in the robot frame (x forward, y left), in the world frame.
    #[inline]
    pub fn transform(&self, local: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * local[0] - s * local[1], self.y + s * local[0] + c * local[1]]
    }

    /// A world point in the robot frame.
    #[inline]
    pub fn inverse_transform(&self, world: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (world[0] - self.x, world[1] - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// The pose of a frame mounted at `local` (x, y, heading) on the robot.
    #[inline]
    pub fn compose(&self, local: [f64; 3]) -> RobotPose {
        let p = self.transform([local[0], local[1]]);
        RobotPose::new(p[0], p[1], normalize_angle(self.theta + local[2]))
    }

    /// The same pose as a Rapier pose.
    #[inline]
    pub fn to_rapier(&self) -> Pose {
        Pose::new(vec2(self.x, self.y), self.theta as Real)
    }

    /// Whether x, y and theta are all finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

/// An angle wrapped into (-pi, pi].
#[inline]
pub fn normalize_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

/// An `f64` point as a Rapier vector.
#[inline]
pub fn vec2(x: f64, y: f64) -> Vector {
    Vector::new(x as Real, y as Real)
}

/// Signed distance of `p` from the line through `a` and `b`, positive on the left of a->b.
#[inline]
pub fn signed_distance_to_line(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    (dx * (p[1] - a[1]) - dy * (p[0] - a[0])) / len
}

/// Parameter along a->b of the projection of `p` (0 at a, 1 at b).
#[inline]
pub fn projection_parameter(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)
}

/// One solid shape of the world, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum SolidShape {
    /// A rectangle: centre, half extents along and across `heading` (radians).
    Rect {
        /// The centre, metres.
        centre: [f64; 2],
        /// Half the length along `heading` and half the width across it, metres.
        half: [f64; 2],
        /// The direction of the length, radians.
        heading: f64,
    },
    /// A convex polygon.
    Polygon {
        /// The vertices, metres.
        points: Vec<[f64; 2]>,
    },
    /// A disc.
    Disc {
        /// The centre, metres.
        centre: [f64; 2],
        /// The radius, metres.
        radius: f64,
    },
}

impl SolidShape {
    /// The rectangle a wall segment stands for: the centre line `from` -> `to`, square ends
    /// reaching `thickness / 2` past both end points. The one home of that rule: the world's
    /// collider and the drawings ([`SolidShape::rect_corners`]) both come from it.
    pub fn wall(from: [f64; 2], to: [f64; 2], thickness: f64) -> SolidShape {
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        let len = dx.hypot(dy);
        SolidShape::Rect {
            centre: [(from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0],
            half: [len / 2.0 + thickness / 2.0, thickness / 2.0],
            heading: dy.atan2(dx),
        }
    }

    /// The four corners of a rectangle (counter-clockwise, starting behind and right of the
    /// centre along its heading): exactly the cuboid the world builds for it, so a wall's
    /// drawing shows its square ends. `None` for a polygon or a disc.
    pub fn rect_corners(&self) -> Option<[[f64; 2]; 4]> {
        let SolidShape::Rect { centre, half, heading } = self else { return None };
        let (s, c) = heading.sin_cos();
        let corner = |a: f64, b: f64| {
            [centre[0] + a * half[0] * c - b * half[1] * s, centre[1] + a * half[0] * s + b * half[1] * c]
        };
        Some([corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)])
    }

    /// The shape's axis-aligned bounding box, (min, max), in f64.
    pub fn bounding_box(&self) -> ([f64; 2], [f64; 2]) {
        let hull = |pts: &mut dyn Iterator<Item = [f64; 2]>| {
            pts.fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
                ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
            })
        };
        match self {
            SolidShape::Rect { .. } => hull(&mut self.rect_corners().into_iter().flatten()),
            SolidShape::Polygon { points } => hull(&mut points.iter().copied()),
            SolidShape::Disc { centre, radius } => {
                ([centre[0] - radius, centre[1] - radius], [centre[0] + radius, centre[1] + radius])
            }
        }
    }

    /// Distance from `p` to the shape in f64 (0 inside). Exact for rectangles and discs;
    /// for a polygon, the distance to its bounding box (a lower bound; used only to name
    /// the obstacle nearest a point).
    pub fn distance_to(&self, p: [f64; 2]) -> f64 {
        match self {
            SolidShape::Rect { centre, half, heading } => {
                let (s, c) = heading.sin_cos();
                let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
                let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
                (u.abs() - half[0]).max(0.0).hypot((v.abs() - half[1]).max(0.0))
            }
            SolidShape::Polygon { .. } => {
                let (lo, hi) = self.bounding_box();
                (lo[0] - p[0]).max(p[0] - hi[0]).max(0.0).hypot((lo[1] - p[1]).max(p[1] - hi[1]).max(0.0))
            }
            SolidShape::Disc { centre, radius } => ((p[0] - centre[0]).hypot(p[1] - centre[1]) - radius).max(0.0),
        }
    }

    /// Area of the shape, square metres.
    pub fn area(&self) -> f64 {
        match self {
            SolidShape::Rect { half, .. } => 4.0 * half[0] * half[1],
            SolidShape::Polygon { points } => polygon_area(points).abs(),
            SolidShape::Disc { radius, .. } => std::f64::consts::PI * radius * radius,
        }
    }
}

/// The signed area of a polygon (positive when counter-clockwise).
pub fn polygon_area(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    let mut a = 0.0;
    for i in 0..n {
        let p = points[i];
        let q = points[(i + 1) % n];
        a += p[0] * q[1] - q[0] * p[1];
    }
    a / 2.0
}

/// Distance from `p` to the segment a-b.
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let t = projection_parameter(a, b, p).clamp(0.0, 1.0);
    let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    (p[0] - q[0]).hypot(p[1] - q[1])
}

/// Distance between the segments a-b and c-d (0 when they cross).
pub fn segment_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    let cross = |o: [f64; 2], p: [f64; 2], q: [f64; 2]| (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
    let (d1, d2) = (cross(a, b, c), cross(a, b, d));
    let (d3, d4) = (cross(c, d, a), cross(c, d, b));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn angles_wrap_into_half_open_interval() {
        assert_eq!(normalize_angle(PI), PI);
        assert!((normalize_angle(-PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(3.0 * PI) - PI).abs() < 1e-9);
        assert!((normalize_angle(0.5 + 4.0 * PI) - 0.5).abs() < 1e-9);
        assert!((normalize_angle(-0.5 - 4.0 * PI) + 0.5).abs() < 1e-9);
    }

    #[test]
    fn transforms_round_trip() {
        let p = RobotPose::new(1.0, -2.0, 0.7);
        let w = p.transform([0.3, -0.2]);
        let l = p.inverse_transform(w);
        assert!((l[0] - 0.3).abs() < 1e-12 && (l[1] + 0.2).abs() < 1e-12);
        let m = p.compose([0.0, 0.0, PI]);
        assert!((m.theta - normalize_angle(0.7 + PI)).abs() < 1e-12);
    }

    #[test]
    fn signed_distance_is_positive_on_the_left() {
        assert!(signed_distance_to_line([0.0, 0.0], [1.0, 0.0], [0.5, 2.0]) > 1.99);
        assert!(signed_distance_to_line([0.0, 0.0], [1.0, 0.0], [0.5, -2.0]) < -1.99);
    }

    #[test]
    fn a_wall_reaches_half_its_thickness_past_its_end_points() {
        let w = SolidShape::wall([0.0, 0.0], [2.0, 0.0], 0.2);
        let c = w.rect_corners().unwrap_or_default();
        let near = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12;
        assert!(near(c[0], [-0.1, -0.1]) && near(c[1], [2.1, -0.1]), "{c:?}");
        assert!(near(c[2], [2.1, 0.1]) && near(c[3], [-0.1, 0.1]), "{c:?}");
        assert!((w.area() - 2.2 * 0.2).abs() < 1e-12);
        assert_eq!(w.distance_to([1.0, 0.05]), 0.0);
        assert!((w.distance_to([2.4, 0.0]) - 0.3).abs() < 1e-12);
        let (lo, hi) = w.bounding_box();
        assert!(near(lo, [-0.1, -0.1]) && near(hi, [2.1, 0.1]), "{lo:?} {hi:?}");
    }

    #[test]
    fn segments_that_cross_are_at_distance_zero() {
        assert_eq!(segment_distance([0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]), 0.0);
        assert!((segment_distance([0.0, 0.0], [1.0, 0.0], [0.0, 0.5], [1.0, 0.5]) - 0.5).abs() < 1e-12);
    }
}
