//! Small planar helpers shared by the maze, the world and the sensors.
//!
//! The simulator keeps poses and sensor readings in `f64`; Rapier and parry run in `f32`,
//! so the conversions live here, in one place.

use rapier2d::math::{Pose, Real, Vector};
use serde::{Deserialize, Serialize};

/// A planar pose of the robot's centre of rotation: metres and radians, heading
/// counter-clockwise from the world's +x axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RobotPose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl RobotPose {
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
}
