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
    arc(p, v, w, dt, f64::sin_cos)
}

/// The exact arc, with the sines and cosines of its start and end headings from `sin_cos`.
#[inline(always)]
fn arc(p: &RobotPose, v: f64, w: f64, dt: f64, mut sin_cos: impl FnMut(f64) -> (f64, f64)) -> RobotPose {
    let dtheta = w * dt;
    let (dx, dy) = if dtheta.abs() < 1e-9 {
        let (s, c) = sin_cos(p.theta);
        (v * dt * c, v * dt * s)
    } else {
        let (s0, c0) = sin_cos(p.theta);
        let (s1, c1) = sin_cos(p.theta + dtheta);
        let r = v / w;
        (r * (s1 - s0), -r * (c1 - c0))
    };
    RobotPose::new(p.x + dx, p.y + dy, normalize_angle(p.theta + dtheta))
}

/// [`arc_step`] over consecutive sub-steps, carrying the sine and cosine of each sub-step's
/// end heading into the next one's start (its heading, unless wrapped at pi, is that very
/// number): the same poses, with one `sin_cos` a sub-step instead of two.
#[derive(Debug, Clone, Copy)]
pub struct ArcStepper {
    /// A heading and its (sin, cos).
    theta: f64,
    sin_cos: (f64, f64),
}

impl Default for ArcStepper {
    fn default() -> Self {
        ArcStepper { theta: 0.0, sin_cos: (0.0, 1.0) }
    }
}

impl ArcStepper {
    #[inline]
    fn sin_cos(&mut self, theta: f64) -> (f64, f64) {
        if theta.to_bits() != self.theta.to_bits() {
            self.theta = theta;
            self.sin_cos = theta.sin_cos();
        }
        self.sin_cos
    }

    /// [`arc_step`]`(p, v, w, dt)`, bit for bit.
    #[inline]
    pub fn step(&mut self, p: &RobotPose, v: f64, w: f64, dt: f64) -> RobotPose {
        arc(p, v, w, dt, |theta| self.sin_cos(theta))
    }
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
    fn the_stepper_gives_arc_steps_bits() {
        // Across the wrap at pi too, turning both ways and straight.
        for (v, w) in [(0.3, 0.7), (0.3, -0.7), (0.4, 0.0), (0.0, 1.5), (0.2, 1e-12)] {
            let mut stepper = ArcStepper::default();
            let (mut a, mut b) = (RobotPose::new(1.0, 2.0, 3.0), RobotPose::new(1.0, 2.0, 3.0));
            for _ in 0..500 {
                a = arc_step(&a, v, w, 1.0 / 60.0);
                b = stepper.step(&b, v, w, 1.0 / 60.0);
                assert_eq!([a.x, a.y, a.theta].map(f64::to_bits), [b.x, b.y, b.theta].map(f64::to_bits));
            }
        }
    }

    #[test]
    fn substeps_divide_the_interval() {
        assert_eq!(substeps(0.5, 1.0 / 60.0).0, 30);
        assert_eq!(substeps(0.5, 0.02).0, 25);
        assert_eq!(substeps(0.5, 0.03).0, 17);
        assert_eq!(substeps(0.1, 1.0).0, 1);
    }
}
