//! Differential-drive motion with Stage's collision semantics.
//!
//! The robot moves in fixed sub-steps along the exact arc of its command. Each sub-step is
//! swept against the world by conservative advancement of the footprint
//! ([`World::sweep_hits`](crate::world::World::sweep_hits): translation and rotation
//! together), so nothing tunnels at any speed; a sub-step that would touch an
//! obstacle is rejected, the robot stays where it was and stands for the rest of the
//! interval. It never slides along a wall.

use crate::geom::{RobotPose, normalize_angle};
use crate::robot::CIRCUMSCRIBED_RADIUS;
use crate::world::World;

/// The pose after driving at (v, w) for `dt` seconds from `p` (the exact arc).
#[inline]
pub fn arc_step(p: &RobotPose, v: f64, w: f64, dt: f64) -> RobotPose {
    let dtheta = w * dt;
    let (dx, dy) = if dtheta.abs() < 1e-9 {
        let (s, c) = p.theta.sin_cos();
        (v * dt * c, v * dt * s)
    } else {
        let (s0, c0) = p.theta.sin_cos();
        let (s1, c1) = (p.theta + dtheta).sin_cos();
        let r = v / w;
        (r * (s1 - s0), -r * (c1 - c0))
    };
    RobotPose::new(p.x + dx, p.y + dy, normalize_angle(p.theta + dtheta))
}

/// The number of sub-steps of one interval and their length.
pub fn substeps(interval: f64, substep: f64) -> (usize, f64) {
    let n = ((interval / substep) - 1e-9).ceil().max(1.0) as usize;
    (n, interval / n as f64)
}

/// Whether driving at (v, w) for `duration` from `p` cannot touch anything: every point of
/// the footprint stays within the circumscribed radius of the centre of rotation, which
/// moves at most |v| x duration, so a clear disc of the sum makes every sweep unnecessary.
/// Skipping the sweeps then gives exactly the poses the sweeps would have accepted.
pub fn clear_for(world: &World, p: &RobotPose, v: f64, duration: f64) -> bool {
    let reach = CIRCUMSCRIBED_RADIUS + v.abs() * duration + 1e-3;
    world.distance_to_solids([p.x, p.y], reach).is_none()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_matches_small_steps() {
        let p = RobotPose::new(1.0, 2.0, 0.3);
        let exact = arc_step(&p, 0.5, 0.5, 2.0);
        let mut q = p;
        for _ in 0..20_000 {
            q = arc_step(&q, 0.5, 0.5, 1e-4);
        }
        assert!((exact.x - q.x).abs() < 1e-9 && (exact.y - q.y).abs() < 1e-9);
        assert!((exact.theta - q.theta).abs() < 1e-9);
        // A full circle of radius v/w comes back.
        let c = arc_step(&p, 0.5, 0.5, std::f64::consts::TAU / 0.5);
        assert!((c.x - p.x).abs() < 1e-9 && (c.y - p.y).abs() < 1e-9);
    }

    #[test]
    fn substeps_divide_the_interval() {
        assert_eq!(substeps(0.5, 1.0 / 60.0).0, 30);
        assert_eq!(substeps(0.5, 0.02).0, 25);
        assert_eq!(substeps(0.5, 0.03).0, 17);
        assert_eq!(substeps(0.1, 1.0).0, 1);
    }
}
