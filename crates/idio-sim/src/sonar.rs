//! The eight rear sonars of Stage's `p2dx_sonar` (transducers 8-15): one ray along each
//! transducer's axis (Stage traces one sample; the 15 deg cone is only drawn), 0-5 m.

use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::QueryPipeline;

use crate::geom::RobotPose;
use crate::noise;
use crate::world::World;

/// Number of rear sonars.
pub const REAR_SONARS: usize = 8;

/// Mount poses [x, y, heading deg] of transducers 8-15 relative to the centre of rotation.
pub const REAR_SONAR_MOUNTS_DEG: [[f64; 3]; REAR_SONARS] = [
    [-0.155, -0.130, -90.0],
    [-0.195, -0.115, -130.0],
    [-0.230, -0.080, -150.0],
    [-0.250, -0.025, -170.0],
    [-0.250, 0.025, 170.0],
    [-0.230, 0.080, 150.0],
    [-0.195, 0.115, 130.0],
    [-0.155, 0.130, 90.0],
];

/// Maximum sonar range, metres (the reading when nothing is hit).
pub const SONAR_RANGE: f64 = 5.0;

/// The rear sonar ring and its last readings.
#[derive(Debug, Clone)]
pub struct RearSonars {
    mounts: [[f64; 3]; REAR_SONARS],
    pub range: f64,
    ranges: [f64; REAR_SONARS],
}

impl Default for RearSonars {
    fn default() -> Self {
        let mounts = REAR_SONAR_MOUNTS_DEG.map(|[x, y, h]| [x, y, h.to_radians()]);
        RearSonars { mounts, range: SONAR_RANGE, ranges: [SONAR_RANGE; REAR_SONARS] }
    }
}

impl RearSonars {
    /// Mount poses [x, y, heading rad] in the robot frame.
    pub fn mounts(&self) -> &[[f64; 3]; REAR_SONARS] {
        &self.mounts
    }

    pub fn ranges(&self) -> &[f64; REAR_SONARS] {
        &self.ranges
    }

    /// E_av: the mean of the eight readings.
    pub fn mean(&self) -> f64 {
        self.ranges.iter().sum::<f64>() / REAR_SONARS as f64
    }

    /// Casts the eight rays from `pose`, with Gaussian range noise of deviation `sigma` on
    /// hits (none, and nothing drawn, at 0).
    pub fn scan(&mut self, world: &World, q: &QueryPipeline<'_>, pose: &RobotPose, rng: &mut ChaCha8Rng, sigma: f64) {
        for (r, m) in self.ranges.iter_mut().zip(&self.mounts) {
            let p = pose.compose(*m);
            let (s, c) = p.theta.sin_cos();
            *r = noise::reading(world.cast_ray(q, [p.x, p.y], [c, s], self.range), self.range, sigma, rng);
        }
    }
}
