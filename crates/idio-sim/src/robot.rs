//! The simulated Pioneer of the paper (Stage 2.0.3's `pioneer2dx`): its footprint and the
//! mounts of its sensors. Every pose on the robot is relative to the centre of rotation.

use rapier2d::math::{Pose, Real};
use rapier2d::parry::shape::Cuboid;

use crate::geom::{RobotPose, vec2};

/// Footprint length along the heading, metres.
pub const LENGTH: f64 = 0.44;
/// Footprint width, metres.
pub const WIDTH: f64 = 0.33;
/// Position of the footprint's centre relative to the centre of rotation, metres along the
/// heading: the centre of rotation is 0.04 m ahead of the box centre (Stage's origin
/// `[-0.04 0 0]`).
pub const BODY_OFFSET: f64 = -0.04;
/// Radius of the smallest disc about the centre of rotation that holds the footprint.
pub const CIRCUMSCRIBED_RADIUS: f64 = 0.308;

/// Clearance every accepted pose keeps from the geometry, metres. Sweeps then always start
/// clear of contact, so a robot that has stopped against a wall can always back away.
pub const SKIN: f64 = 1e-3;

/// The footprint grown by [`SKIN`] on every side.
pub fn footprint_with_skin() -> Cuboid {
    Cuboid::new(vec2(LENGTH / 2.0 + SKIN, WIDTH / 2.0 + SKIN))
}

/// The footprint as a parry shape, centred on its own frame.
pub fn footprint_shape() -> Cuboid {
    Cuboid::new(vec2(LENGTH / 2.0, WIDTH / 2.0))
}

/// The pose of the footprint's frame for a robot at `pose`.
#[inline]
pub fn footprint_pose(pose: &RobotPose) -> Pose {
    let c = pose.transform([BODY_OFFSET, 0.0]);
    Pose::new(vec2(c[0], c[1]), pose.theta as Real)
}

/// The four footprint corners in the world frame.
pub fn footprint_corners(pose: &RobotPose) -> [[f64; 2]; 4] {
    let (hx, hy) = (LENGTH / 2.0, WIDTH / 2.0);
    [
        pose.transform([BODY_OFFSET + hx, hy]),
        pose.transform([BODY_OFFSET - hx, hy]),
        pose.transform([BODY_OFFSET - hx, -hy]),
        pose.transform([BODY_OFFSET + hx, -hy]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circumscribed_radius_holds_every_corner() {
        let r = ((LENGTH / 2.0 - BODY_OFFSET).powi(2) + (WIDTH / 2.0).powi(2)).sqrt();
        assert!(r <= CIRCUMSCRIBED_RADIUS && r > CIRCUMSCRIBED_RADIUS - 1e-3, "{r}");
    }
}
