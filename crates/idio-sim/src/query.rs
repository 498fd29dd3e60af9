//! Queries at given poses: what the simulator's own sensors, door rule and footprint give at
//! poses it is not stepping to, such as the poses of a run's log (a replay draws from these).
//!
//! Every answer is computed by the code a run uses: the laser's and the camera's casts on the
//! maze's world with the first `k` doors' closing walls in it, exactly as a run's world is
//! after it has closed `k` doors ([`World::close_door`] in course order), without noise;
//! the door rule of [`crate::sim`]; the footprint of [`crate::robot`]. Nothing here changes a
//! run. Each query takes the poses as three equal-length columns (x, y, heading) and checks
//! them first: at most [`MAX_POSES`], finite, the centre of rotation inside the maze's bounds.

use idio_core::MarkerObservation;
use idio_core::rng::{Stream, stream_rng};

use crate::camera::{Camera, CameraConfig};
use crate::error::SimError;
use crate::fan::RayCaster;
use crate::geom::RobotPose;
use crate::laser::{Laser, LaserConfig};
use crate::maze::Maze;
use crate::robot;
use crate::sim::door_rule;
use crate::sonar::{REAR_SONARS, RearSonars};
use crate::world::World;

/// The most poses one query takes (a run of the default 1,200 s logs 2,400).
pub const MAX_POSES: usize = 100_000;

fn invalid(message: String) -> SimError {
    SimError::InvalidQuery(message)
}

/// The poses of three columns, checked: equal lengths, at most [`MAX_POSES`], finite values.
pub fn poses(x: &[f64], y: &[f64], theta: &[f64]) -> Result<Vec<RobotPose>, SimError> {
    if x.len() != y.len() || x.len() != theta.len() {
        return Err(invalid(format!(
            "the pose columns differ in length: x has {}, y {}, theta {}",
            x.len(),
            y.len(),
            theta.len()
        )));
    }
    if x.len() > MAX_POSES {
        return Err(invalid(format!("{} poses, more than the {MAX_POSES} a query takes", x.len())));
    }
    let mut out = Vec::with_capacity(x.len());
    for (i, ((&x, &y), &theta)) in x.iter().zip(y).zip(theta).enumerate() {
        let p = RobotPose::new(x, y, theta);
        if !p.is_finite() {
            return Err(invalid(format!("pose {i} ({x}, {y}, {theta}) is not finite")));
        }
        out.push(p);
    }
    Ok(out)
}

/// `poses` with every centre of rotation inside the maze's bounds (a pose outside is not one
/// of the maze's runs: the wrong maze).
fn inside(maze: &Maze, poses: &[RobotPose]) -> Result<(), SimError> {
    let b = maze.bounds;
    let outside =
        poses.iter().position(|p| !(p.x >= b.min[0] && p.x <= b.max[0] && p.y >= b.min[1] && p.y <= b.max[1]));
    match outside {
        None => Ok(()),
        Some(i) => Err(invalid(format!(
            "pose {i} ({}, {}) is outside the maze {:?}'s bounds [{}, {}] x [{}, {}]: is it the run's maze?",
            poses[i].x, poses[i].y, maze.name, b.min[0], b.max[0], b.min[1], b.max[1]
        ))),
    }
}

/// `doors_closed` matches the poses and names at most the maze's doors.
fn check_doors(maze: &Maze, n: usize, doors_closed: &[u32]) -> Result<(), SimError> {
    if doors_closed.len() != n {
        return Err(invalid(format!("doors_closed has {} values for {n} poses", doors_closed.len())));
    }
    let total = maze.doors.len();
    if let Some(i) = doors_closed.iter().position(|&k| k as usize > total) {
        return Err(invalid(format!(
            "doors_closed[{i}] = {} but the maze {:?} has {total} doors: is it the run's maze?",
            doors_closed[i], maze.name
        )));
    }
    Ok(())
}

/// The maze's world with the first `k` doors closed, kept across poses: closing more doors
/// adds their walls; fewer start again from the maze's world.
struct Doors<'a> {
    maze: &'a Maze,
    world: World,
    closed: u32,
}

impl<'a> Doors<'a> {
    fn new(maze: &'a Maze) -> Self {
        Doors { maze, world: maze.world().clone(), closed: 0 }
    }

    fn world(&mut self, k: u32) -> &World {
        if k < self.closed {
            self.world = self.maze.world().clone();
            self.closed = 0;
        }
        while self.closed < k {
            self.world.close_door(self.closed as usize);
            self.closed += 1;
        }
        &self.world
    }
}

/// The footprint's four corners at each pose (see [`robot::footprint_corners`]).
pub fn footprints(poses: &[RobotPose]) -> Vec<[[f64; 2]; 4]> {
    poses.iter().map(robot::footprint_corners).collect()
}

/// The doors closed at each pose of a sequence: the simulator's door rule (`sim::door_rule`)
/// applied to the moves from each pose to the next, starting with every door open at the
/// first. A run applies it at every sub-step; between poses a control interval apart a door
/// the run closed within the interval closes at the next pose that still satisfies it.
pub fn doors_closed(maze: &Maze, poses: &[RobotPose]) -> Result<Vec<u32>, SimError> {
    inside(maze, poses)?;
    let mut world = maze.world().clone();
    let (mut passed, mut entered) = (0u32, false);
    let mut out = Vec::with_capacity(poses.len());
    for (i, pose) in poses.iter().enumerate() {
        if i > 0 && door_rule(maze, &world, passed as usize, &mut entered, &poses[i - 1], pose) {
            world.close_door(passed as usize);
            passed += 1;
            entered = false;
        }
        out.push(passed);
    }
    Ok(out)
}

/// What the laser reads at each pose, noise-free.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserScans {
    /// The laser's geometry (Stage's SICK, as every run has it).
    pub config: LaserConfig,
    /// Each sample's bearing in the robot frame, radians (sample 0 at the robot's right).
    pub bearings: Vec<f64>,
    /// The ranges, `config.samples` per pose, pose by pose: `config.range` where nothing is hit.
    pub ranges: Vec<f32>,
}

/// The laser's ranges at each pose with the first `doors_closed[i]` doors closed: the scan a
/// run at that pose makes, without its noise.
pub fn laser(maze: &Maze, poses: &[RobotPose], doors_closed: &[u32]) -> Result<LaserScans, SimError> {
    inside(maze, poses)?;
    check_doors(maze, poses.len(), doors_closed)?;
    let config = LaserConfig::DEFAULT;
    let mut laser = Laser::new(config);
    // Noise-free: a zero sigma draws nothing from the stream.
    let mut rng = stream_rng(0, Stream::SensorNoise);
    let mut doors = Doors::new(maze);
    let mut ranges = Vec::with_capacity(poses.len() * config.samples);
    for (pose, &k) in poses.iter().zip(doors_closed) {
        let world = doors.world(k);
        let q = world.query();
        laser.scan(world, &q, pose, &mut rng, 0.0, RayCaster::Fan);
        // The casts are f32: the ranges are f32 values, kept as they are.
        ranges.extend(laser.ranges().iter().map(|&r| r as f32));
    }
    Ok(LaserScans { config, bearings: laser.bearings().to_vec(), ranges })
}

/// The rear sonars' ranges at each pose with the first `doors_closed[i]` doors closed, noise
/// free: [`REAR_SONARS`] per pose, pose by pose (the maximum range where nothing is hit).
pub fn sonar(maze: &Maze, poses: &[RobotPose], doors_closed: &[u32]) -> Result<Vec<f64>, SimError> {
    inside(maze, poses)?;
    check_doors(maze, poses.len(), doors_closed)?;
    let mut sonars = RearSonars::default();
    let mut rng = stream_rng(0, Stream::SensorNoise);
    let mut doors = Doors::new(maze);
    let mut ranges = Vec::with_capacity(poses.len() * REAR_SONARS);
    for (pose, &k) in poses.iter().zip(doors_closed) {
        let world = doors.world(k);
        let q = world.query();
        sonars.scan(world, &q, pose, &mut rng, 0.0, RayCaster::Fan);
        ranges.extend_from_slice(sonars.ranges());
    }
    Ok(ranges)
}

/// The laser's fan at each pose: its origin and where its rays end.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserFan {
    /// The laser's origin (its mount) at each pose.
    pub origins: Vec<[f64; 2]>,
    /// The rays' end points, `rays` per pose, pose by pose.
    pub ends: Vec<[f64; 2]>,
    /// The rays drawn per pose.
    pub rays: usize,
}

/// Where the laser's rays end: for each pose, the laser's origin and the end point of every
/// `every`-th ray (rays 0, every, 2 every, ...) of the `ranges` given for it (a row of
/// `samples` readings per pose, as a run senses them or as [`laser`] gives them).
pub fn laser_fan(poses: &[RobotPose], ranges: &[f64], every: usize) -> Result<LaserFan, SimError> {
    let config = LaserConfig::DEFAULT;
    let samples = config.samples;
    if ranges.len() != poses.len() * samples {
        return Err(invalid(format!(
            "ranges has {} values for {} poses of {samples} samples each",
            ranges.len(),
            poses.len()
        )));
    }
    if every == 0 || every > samples {
        return Err(invalid(format!("every must be in 1..={samples}, got {every}")));
    }
    if let Some(i) = ranges.iter().position(|r| !(r.is_finite() && *r >= 0.0)) {
        return Err(invalid(format!(
            "ranges[{}, {}] = {} is not a range (finite, not negative)",
            i / samples,
            i % samples,
            ranges[i]
        )));
    }
    let bearings = Laser::new(config).bearings().to_vec();
    let dirs: Vec<[f64; 2]> = bearings.iter().step_by(every).map(|b| [b.cos(), b.sin()]).collect();
    let mut origins = Vec::with_capacity(poses.len());
    let mut ends = Vec::with_capacity(poses.len() * dirs.len());
    for (pose, row) in poses.iter().zip(ranges.chunks_exact(samples)) {
        let o = pose.transform([config.mount_x, 0.0]);
        let (s, c) = pose.theta.sin_cos();
        for (d, r) in dirs.iter().zip(row.iter().step_by(every)) {
            let (dx, dy) = (c * d[0] - s * d[1], s * d[0] + c * d[1]);
            ends.push([o[0] + r * dx, o[1] + r * dy]);
        }
        origins.push(o);
    }
    Ok(LaserFan { origins, ends, rays: dirs.len() })
}

/// Whether the camera sees each door's marker at each pose, with the first `doors_closed[i]`
/// doors closed (a closed door's marker is hidden): the camera of a run at that pose, row
/// by row `maze.doors.len()` flags.
pub fn camera(maze: &Maze, poses: &[RobotPose], doors_closed: &[u32]) -> Result<Vec<bool>, SimError> {
    inside(maze, poses)?;
    check_doors(maze, poses.len(), doors_closed)?;
    let total = maze.doors.len();
    let mut camera = Camera::new(CameraConfig::DEFAULT);
    let mut doors = Doors::new(maze);
    let mut blobs: Vec<MarkerObservation> = Vec::with_capacity(8);
    let mut out = Vec::with_capacity(poses.len() * total);
    for (pose, &k) in poses.iter().zip(doors_closed) {
        let world = doors.world(k);
        let q = world.query();
        for door in 0..total {
            // The camera's own rule, one marker at a time: its blobs come from that marker alone.
            camera.observe(world, &q, pose, |j| j == door && !world.door_closed(j), &mut blobs, RayCaster::Fan);
            out.push(!blobs.is_empty());
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SimParams, Simulation};
    use std::sync::Arc;

    fn m1() -> Arc<Maze> {
        Arc::new(crate::builtin::load("m1").unwrap())
    }

    #[test]
    fn laser_and_camera_are_the_noise_free_simulators() {
        let maze = m1();
        let mut sim = Simulation::new(maze.clone(), SimParams::exact(), 0).unwrap();
        let mut poses = Vec::new();
        let mut sensed = Vec::new();
        let mut seen = Vec::new();
        let mut sonars = Vec::new();
        for i in 0..40 {
            sim.sense().unwrap();
            poses.push(sim.pose());
            sensed.extend(sim.laser().ranges().iter().map(|&r| r as f32));
            seen.push(!sim.summary().markers.is_empty());
            sonars.extend_from_slice(sim.sonars().ranges());
            // A full turn on the spot (the marker of door 1 comes into view and leaves it),
            // then a curve away.
            let cmd = if i < 28 {
                idio_core::MotorCommand { linear: 0.0, angular: 0.5 }
            } else {
                idio_core::MotorCommand { linear: 0.3, angular: 0.3 }
            };
            sim.step(cmd).unwrap();
        }
        let closed = vec![0; poses.len()];
        assert_eq!(laser(&maze, &poses, &closed).unwrap().ranges, sensed);
        assert_eq!(sonar(&maze, &poses, &closed).unwrap(), sonars);
        assert!(sonars.iter().any(|&r| r < crate::sonar::SONAR_RANGE), "some sonar hits a wall");
        let cam = camera(&maze, &poses, &closed).unwrap();
        let any: Vec<bool> = cam.chunks(maze.doors.len()).map(|r| r.iter().any(|&s| s)).collect();
        assert_eq!(any, seen);
        assert!(seen.iter().any(|&s| s) && !seen.iter().all(|&s| s), "both cases compared");
    }

    #[test]
    fn doors_from_the_poses_are_the_logs() {
        use idio_core::{Paratope, System};
        let maze = m1();
        let mut closed_any = 0;
        for (system, seed) in [(System::Id, 1), (System::Id, 2), (System::R8, 1), (System::Id, 4)] {
            let mut spec = crate::RunSpec::new(maze.clone(), system, Paratope::builtin("D1").unwrap(), seed);
            spec.sim = SimParams { t_max: 200.0, ..SimParams::default() };
            spec.log_full = true;
            let log = crate::run(&spec).unwrap().log.unwrap();
            let poses = poses(&log.x, &log.y, &log.theta).unwrap();
            let logged: Vec<u32> = log.full.unwrap().doors_passed.iter().map(|&d| u32::from(d)).collect();
            let inferred = doors_closed(&maze, &poses).unwrap();
            assert_eq!(inferred, logged, "{system:?} seed {seed}");
            closed_any += logged.last().copied().unwrap_or(0);
        }
        assert!(closed_any >= 4, "the runs close doors ({closed_any})");
    }

    #[test]
    fn bad_queries_are_errors() {
        let maze = m1();
        assert!(poses(&[0.0], &[0.0, 1.0], &[0.0]).unwrap_err().to_string().contains("differ in length"));
        assert!(poses(&[f64::NAN], &[0.0], &[0.0]).unwrap_err().to_string().contains("not finite"));
        let far = poses(&[1e6], &[0.0], &[0.0]).unwrap();
        assert!(laser(&maze, &far, &[0]).unwrap_err().to_string().contains("outside the maze"));
        let start = [maze.start];
        let many = maze.doors.len() as u32 + 1;
        assert!(camera(&maze, &start, &[many]).unwrap_err().to_string().contains("is it the run's maze"));
        assert!(laser(&maze, &start, &[]).unwrap_err().to_string().contains("0 values for 1 poses"));
        assert!(laser_fan(&start, &[1.0; 3], 1).unwrap_err().to_string().contains("361 samples"));
        assert!(laser_fan(&start, &[1.0; 361], 0).unwrap_err().to_string().contains("every must be"));
        assert!(laser_fan(&start, &[-1.0; 361], 1).unwrap_err().to_string().contains("ranges[0, 0]"));
        let big = vec![0.0; MAX_POSES + 1];
        assert!(poses(&big, &big, &big).unwrap_err().to_string().contains("more than the 100000"));
    }

    #[test]
    fn fan_ends_lie_at_the_ranges_from_the_mount() {
        let pose = RobotPose::new(1.0, 2.0, 0.7);
        let ranges: Vec<f64> = (0..361).map(|i| 0.5 + i as f64 / 100.0).collect();
        let LaserFan { origins, ends, rays } = laser_fan(&[pose], &ranges, 4).unwrap();
        assert_eq!((ends.len(), rays), (91, 91));
        let o = origins[0];
        assert_eq!(o, pose.transform([0.13, 0.0]));
        for (j, e) in ends.iter().enumerate() {
            let r = (e[0] - o[0]).hypot(e[1] - o[1]);
            assert!((r - ranges[4 * j]).abs() < 1e-12, "{j}: {r}");
        }
        // Ray 0 looks to the robot's right.
        let right = pose.transform([0.13, -1.0]);
        let d0 = [ends[0][0] - o[0], ends[0][1] - o[1]];
        assert!((d0[0] * (right[0] - o[0]) + d0[1] * (right[1] - o[1])) / ranges[0] > 0.999);
    }
}
