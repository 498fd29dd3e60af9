//! The eight rear sonars of Stage's `p2dx_sonar` (transducers 8-15): one ray along each
//! transducer's axis (Stage traces one sample; the 15 deg cone is only drawn), 0-5 m.

use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::QueryPipeline;

use crate::fan::RayCaster;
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
/// Minimum sonar reading, metres (noise is clamped to it).
pub const SONAR_RANGE_MIN: f64 = 0.0;
/// The transducer's cone, degrees: Stage draws it; the reading is the one ray on its axis.
pub const SONAR_CONE_DEG: f64 = 15.0;

/// The rear sonar ring and its last readings.
#[derive(Debug, Clone)]
pub struct RearSonars {
    mounts: [[f64; 3]; REAR_SONARS],
    /// The farthest mount from the centre of rotation (the rays' origins lie within it).
    reach: f64,
    /// The sonars' maximum range, metres (a ray that hits nothing reads it).
    pub range: f64,
    ranges: [f64; REAR_SONARS],
    /// The fan kernel's scratch.
    candidates: Vec<u64>,
}

impl Default for RearSonars {
    fn default() -> Self {
        let mounts = REAR_SONAR_MOUNTS_DEG.map(|[x, y, h]| [x, y, h.to_radians()]);
        let reach = mounts.iter().map(|m| m[0].hypot(m[1])).fold(0.0, f64::max);
        RearSonars { mounts, reach, range: SONAR_RANGE, ranges: [SONAR_RANGE; REAR_SONARS], candidates: Vec::new() }
    }
}

impl RearSonars {
    /// Mount poses [x, y, heading rad] in the robot frame.
    pub fn mounts(&self) -> &[[f64; 3]; REAR_SONARS] {
        &self.mounts
    }

    /// The last readings, metres, in the mounts' order.
    pub fn ranges(&self) -> &[f64; REAR_SONARS] {
        &self.ranges
    }

    /// E_av: the mean of the eight readings.
    pub fn mean(&self) -> f64 {
        self.ranges.iter().sum::<f64>() / REAR_SONARS as f64
    }

    /// Casts the eight rays from `pose`, with Gaussian range noise of deviation `sigma` on
    /// hits (none, and nothing drawn, at 0). Both casters give the same readings and draw
    /// the same noise, sonar by sonar.
    pub fn scan(
        &mut self,
        world: &World,
        q: &QueryPipeline<'_>,
        pose: &RobotPose,
        rng: &mut ChaCha8Rng,
        sigma: f64,
        caster: RayCaster,
    ) {
        let rays = self.mounts.map(|m| {
            let p = pose.compose(m);
            let (s, c) = p.theta.sin_cos();
            ([p.x, p.y], [c, s])
        });
        match caster {
            RayCaster::Parry => {
                for (r, (o, d)) in self.ranges.iter_mut().zip(rays) {
                    *r = noise::reading(world.cast_ray(q, o, d, self.range), self.range, sigma, rng);
                }
            }
            RayCaster::Fan => {
                // The f32 directions the tree walk's rays are cast along.
                let rays32 = rays.map(|(o, d)| (o, [d[0] as f32, d[1] as f32]));
                let mut best = [f32::INFINITY; REAR_SONARS];
                let reach = self.reach + 1e-6;
                world.cast_rays_f32([pose.x, pose.y], reach, &rays32, self.range, &mut best, &mut self.candidates);
                let max32 = self.range as f32;
                for (r, t) in self.ranges.iter_mut().zip(best) {
                    *r = noise::reading((t < max32).then_some(f64::from(t)), self.range, sigma, rng);
                }
            }
        }
    }
}
