//! The SICK laser of Stage's `sick.inc`: 361 samples over 180 degrees, 0-8 m, mounted
//! 0.13 m ahead of the centre of rotation. Sample 0 looks to the robot's right (-90 deg),
//! sample 360 to its left; a ray that hits nothing reads exactly the maximum range.

use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::QueryPipeline;

use crate::fan::{FanRays, FanScratch, RayCaster};
use crate::geom::RobotPose;
use crate::noise;
use crate::world::World;

/// Laser geometry; the defaults are Stage's SICK LMS200 on the Pioneer.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LaserConfig {
    /// Mount position ahead of the centre of rotation, metres.
    pub mount_x: f64,
    /// Samples per scan, evenly spaced over `fov` from right to left.
    pub samples: usize,
    /// Field of view, radians, centred on the heading.
    pub fov: f64,
    /// Maximum range, metres (the reading when nothing is hit).
    pub range: f64,
}

/// Minimum laser reading, metres (noise is clamped to it).
pub const LASER_RANGE_MIN: f64 = 0.0;

impl LaserConfig {
    /// Stage's SICK defaults, mounted as `docs/model.md` lists.
    pub const DEFAULT: LaserConfig = LaserConfig { mount_x: 0.13, samples: 361, fov: std::f64::consts::PI, range: 8.0 };
}

impl Default for LaserConfig {
    fn default() -> Self {
        LaserConfig::DEFAULT
    }
}

/// A laser with its bearing table and its last scan.
#[derive(Debug, Clone)]
pub struct Laser {
    config: LaserConfig,
    bearings: Vec<f64>,
    /// (cos, sin) of each bearing: a scan rotates these instead of calling sin/cos per ray.
    dirs: Vec<[f64; 2]>,
    /// The same, field by field (the fan kernel's directions are computed from these in a
    /// loop the compiler vectorises).
    cos: Vec<f64>,
    sin: Vec<f64>,
    ranges: Vec<f64>,
    /// The fan kernel's scratch: each ray's f32 world direction and nearest hit.
    dx: Vec<f32>,
    dy: Vec<f32>,
    best: Vec<f32>,
    scratch: FanScratch,
}

impl Laser {
    /// A laser of `config`'s geometry, its samples' bearings computed once.
    pub fn new(config: LaserConfig) -> Laser {
        let n = config.samples.max(1);
        let step = if n > 1 { config.fov / (n - 1) as f64 } else { 0.0 };
        let bearings: Vec<f64> =
            (0..n).map(|i| if n > 1 { -config.fov / 2.0 + i as f64 * step } else { 0.0 }).collect();
        let dirs: Vec<[f64; 2]> = bearings.iter().map(|b| [b.cos(), b.sin()]).collect();
        Laser {
            config,
            ranges: vec![config.range; n],
            bearings,
            cos: dirs.iter().map(|d| d[0]).collect(),
            sin: dirs.iter().map(|d| d[1]).collect(),
            dirs,
            dx: vec![0.0; n],
            dy: vec![0.0; n],
            best: vec![f32::INFINITY; n],
            scratch: FanScratch::default(),
        }
    }

    /// The laser's geometry.
    pub fn config(&self) -> &LaserConfig {
        &self.config
    }

    /// Bearings of the samples in the robot frame, radians, ascending (right to left).
    pub fn bearings(&self) -> &[f64] {
        &self.bearings
    }

    /// The last scan, one range per bearing.
    pub fn ranges(&self) -> &[f64] {
        &self.ranges
    }

    /// Casts every ray afresh from `pose`, with Gaussian range noise of deviation `sigma` on
    /// hits (none, and nothing drawn, at 0). Both casters give the same readings and draw
    /// the same noise, ray by ray in sample order.
    pub fn scan(
        &mut self,
        world: &World,
        q: &QueryPipeline<'_>,
        pose: &RobotPose,
        rng: &mut ChaCha8Rng,
        sigma: f64,
        caster: RayCaster,
    ) {
        let origin = pose.transform([self.config.mount_x, 0.0]);
        let (s, c) = pose.theta.sin_cos();
        let max = self.config.range;
        match caster {
            RayCaster::Parry => {
                for (r, d) in self.ranges.iter_mut().zip(&self.dirs) {
                    let dir = [c * d[0] - s * d[1], s * d[0] + c * d[1]];
                    *r = noise::reading(world.cast_ray(q, origin, dir, max), max, sigma, rng);
                }
            }
            RayCaster::Fan => {
                // The same f64 directions as the tree walk's rays, rounded to f32 as they are.
                for (((x, y), &dc), &ds) in self.dx.iter_mut().zip(&mut self.dy).zip(&self.cos).zip(&self.sin) {
                    *x = (c * dc - s * ds) as f32;
                    *y = (s * dc + c * ds) as f32;
                }
                let n = self.bearings.len();
                let step = if n > 1 { (self.bearings[n - 1] - self.bearings[0]) / (n - 1) as f64 } else { 1.0 };
                let rays = FanRays { origin, angle0: pose.theta + self.bearings[0], step, dx: &self.dx, dy: &self.dy };
                world.cast_fan_f32(&rays, max, &mut self.best, &mut self.scratch);
                let max32 = max as f32;
                let hits = self.best.iter().map(|&t| (t < max32).then_some(f64::from(t)));
                noise::readings(&mut self.ranges, hits, max, sigma, rng);
            }
        }
    }
}
