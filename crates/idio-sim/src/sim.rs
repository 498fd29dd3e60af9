//! The step-wise simulation: one robot in one maze, driven one control interval at a time.
//!
//! [`Simulation`] is what the episode runner and the Python bindings drive: reset it with a
//! seed (and optionally a pose), read the sensors without moving, then step one interval
//! with a motor command or an antibody.

use std::sync::Arc;

use idio_core::rng::{Stream, StreamRng, stream_rng, uniform01};
use idio_core::{LaserSummary, MotorCommand, SensorSummary};

use crate::camera::{Camera, CameraConfig};
use crate::error::SimError;
use crate::fan::RayCaster;
use crate::geom::{RobotPose, normalize_angle, projection_parameter, segment_distance};
use crate::laser::{Laser, LaserConfig};
use crate::maze::Maze;
use crate::motion::{ArcStepper, clear_for, substeps};
use crate::robot;
use crate::sonar::RearSonars;
use crate::world::World;

/// A door closes only once every footprint corner is this far beyond its closing wall.
pub const DOOR_CLEARANCE: f64 = 0.01;
/// Start-pose draws that overlap the geometry are redrawn up to this many times before the
/// maze's exact start is used.
const JITTER_ATTEMPTS: usize = 64;

/// The most control iterations a run may take (t_max / interval).
pub const MAX_ITERATIONS: f64 = 1e8;
/// The most physics sub-steps a control interval may take (interval / substep).
pub const MAX_SUBSTEPS: f64 = 1e6;

/// Simulation parameters (the project's defaults are listed in `docs/model.md`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SimParams {
    /// Control interval, seconds.
    pub interval: f64,
    /// Longest physics sub-step, seconds; each interval is cut into equal sub-steps.
    pub substep: f64,
    /// Timeout, seconds: an incomplete run ends here with T = t_max.
    pub t_max: f64,
    /// Laser range noise, Gaussian sigma, metres (0 turns it off).
    pub laser_noise: f64,
    /// Sonar range noise, Gaussian sigma, metres (0 turns it off).
    pub sonar_noise: f64,
    /// Start-pose jitter, uniform +- metres in x and in y.
    pub pose_jitter_xy: f64,
    /// Start-heading jitter, uniform +- radians.
    pub pose_jitter_theta: f64,
    /// Displacement below this over an interval, while commanded to move, is "distance
    /// travelled = 0" (antigen 5), metres. The one setting of a run: the episode runner
    /// hands it to the controller, and [`StepOutcome::stalled`] reports it.
    pub stall_epsilon: f64,
    /// The laser's geometry.
    pub laser: LaserConfig,
    /// The camera's geometry.
    pub camera: CameraConfig,
}

impl SimParams {
    /// Every default of the project (control interval, sub-step, timeout, noise, jitter).
    pub const DEFAULT: SimParams = SimParams {
        interval: idio_core::controller::DEFAULT_INTERVAL,
        substep: 1.0 / 60.0,
        t_max: 1200.0,
        laser_noise: 0.01,
        sonar_noise: 0.01,
        pose_jitter_xy: 0.05,
        pose_jitter_theta: 3f64.to_radians(),
        stall_epsilon: idio_core::controller::DEFAULT_STALL_EPSILON,
        laser: LaserConfig::DEFAULT,
        camera: CameraConfig::DEFAULT,
    };
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams::DEFAULT
    }
}

impl SimParams {
    /// No noise and no jitter: a run is then a function of the maze and the command stream.
    pub fn exact() -> Self {
        SimParams { laser_noise: 0.0, sonar_noise: 0.0, pose_jitter_xy: 0.0, pose_jitter_theta: 0.0, ..Self::default() }
    }

    /// The number of control iterations that fit in `t_max` (the last one may end past it
    /// when `t_max` is not a multiple of the interval).
    pub fn max_iterations(&self) -> u64 {
        let n = self.t_max / self.interval;
        let r = n.round();
        if (n - r).abs() < 1e-9 { r as u64 } else { n.ceil() as u64 }
    }

    /// The one statement of every range rule of the simulator's parameters.
    pub fn validate(&self) -> Result<(), SimError> {
        // The interval and the stall threshold are the controller's too: its rules, once.
        idio_core::controller::check_interval(self.interval)?;
        idio_core::controller::check_stall_epsilon(self.stall_epsilon)?;
        let positive = [("substep", self.substep), ("t_max", self.t_max)];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::InvalidParam { name, value, reason: "must be positive and finite" });
            }
        }
        let non_negative = [
            ("laser_noise", self.laser_noise),
            ("sonar_noise", self.sonar_noise),
            ("pose_jitter_xy", self.pose_jitter_xy),
            ("pose_jitter_theta", self.pose_jitter_theta),
            ("laser.mount_x", self.laser.mount_x),
            ("camera.mount_x", self.camera.mount_x),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::InvalidParam { name, value, reason: "must be finite and not negative" });
            }
        }
        if self.t_max / self.interval > MAX_ITERATIONS {
            return Err(SimError::TooManyIterations { t_max: self.t_max, interval: self.interval });
        }
        if self.interval / self.substep > MAX_SUBSTEPS {
            return Err(SimError::TooManySubsteps { interval: self.interval, substep: self.substep });
        }
        for (name, value) in [("laser.fov", self.laser.fov), ("camera.fov", self.camera.fov)] {
            if !(value.is_finite() && value > 0.0 && value <= std::f64::consts::TAU) {
                return Err(SimError::InvalidParam { name, value, reason: "must be in (0, 2 pi]" });
            }
        }
        for (name, value) in [("laser.range", self.laser.range), ("camera.range", self.camera.range)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::InvalidParam { name, value, reason: "must be positive and finite" });
            }
        }
        for (name, value) in [("laser.samples", self.laser.samples), ("camera.columns", self.camera.columns)] {
            if value == 0 || value > 100_000 {
                return Err(SimError::InvalidParam { name, value: value as f64, reason: "must be in 1..=100000" });
            }
        }
        Ok(())
    }
}

/// What one interval did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepOutcome {
    /// A sub-step was rejected: the robot stood for the rest of the interval.
    pub blocked: bool,
    /// |displacement| of the centre of rotation over the interval, metres.
    pub distance: f64,
    /// The displacement projected on the heading at the interval's start, metres.
    pub forward: f64,
    /// Path length of the centre of rotation, metres.
    pub path: f64,
    /// Doors closed behind the robot during the interval.
    pub doors_closed: u32,
    /// The last door was passed in this interval.
    pub completed: bool,
    /// Simulated seconds spent (the interval, or less when the course was completed).
    pub duration: f64,
    /// The robot was commanded to move and its displacement stayed below
    /// [`SimParams::stall_epsilon`]: what the controller sees as antigen 5.
    pub stalled: bool,
}

/// One robot in one maze.
#[derive(Debug, Clone)]
pub struct Simulation {
    maze: Arc<Maze>,
    params: SimParams,
    world: World,
    laser: Laser,
    sonars: RearSonars,
    camera: Camera,
    noise: StreamRng,
    pose: RobotPose,
    time: f64,
    doors_passed: u32,
    /// The centre of rotation has crossed the next door's opening (and not crossed back).
    entered: bool,
    completed_at: Option<f64>,
    path_length: f64,
    last: StepOutcome,
    summary: SensorSummary,
    substeps: usize,
    dt: f64,
    /// Control intervals stepped since the reset.
    iterations: u64,
    /// How the laser's rays and the camera's columns are cast (the same readings either way).
    caster: RayCaster,
    /// Whether the fan kernel casts through a grid of cells (see [`World::set_cell_grid`]).
    cell_grid: Option<bool>,
}

impl Simulation {
    /// A simulation reset with `seed` to the maze's (jittered) start.
    pub fn new(maze: Arc<Maze>, params: SimParams, seed: u64) -> Result<Simulation, SimError> {
        params.validate()?;
        let (n, dt) = substeps(params.interval, params.substep);
        let mut sim = Simulation {
            world: maze.world().clone(),
            maze,
            laser: Laser::new(params.laser),
            sonars: RearSonars::default(),
            camera: Camera::new(params.camera),
            noise: stream_rng(seed, Stream::SensorNoise),
            pose: RobotPose::default(),
            time: 0.0,
            doors_passed: 0,
            entered: false,
            completed_at: None,
            path_length: 0.0,
            last: StepOutcome::default(),
            summary: SensorSummary {
                laser: LaserSummary { z_min: 0.0, z_min_bearing: 0.0, z_av: 0.0, z_max: 0.0, z_max_bearing: 0.0 },
                e_av: 0.0,
                distance_travelled: 0.0,
                forward_displacement: 0.0,
                markers: Vec::with_capacity(8),
                doors_passed: 0,
                position: [0.0, 0.0],
            },
            substeps: n,
            dt,
            iterations: 0,
            caster: RayCaster::default(),
            cell_grid: None,
            params,
        };
        sim.reset(seed, None)?;
        Ok(sim)
    }

    /// Back to time 0 with every door open: at `pose` if given (no jitter), else at the
    /// maze's start jittered from `seed`'s start-pose stream. Sensor noise restarts from
    /// `seed`'s own stream.
    pub fn reset(&mut self, seed: u64, pose: Option<RobotPose>) -> Result<(), SimError> {
        self.world = self.maze.world().clone();
        if self.cell_grid.is_some() {
            self.world.set_cell_grid(self.cell_grid);
        }
        self.noise = stream_rng(seed, Stream::SensorNoise);
        self.pose = match pose {
            Some(p) => {
                self.check_pose(&p)?;
                RobotPose { theta: normalize_angle(p.theta), ..p }
            }
            None => self.jittered_start(seed),
        };
        self.time = 0.0;
        self.doors_passed = 0;
        self.entered = false;
        self.completed_at = None;
        self.path_length = 0.0;
        self.last = StepOutcome::default();
        self.iterations = 0;
        Ok(())
    }

    /// Moves the robot to `pose` without touching the clock, the doors or the noise stream
    /// (a teleport: the next summary reports no displacement).
    pub fn place(&mut self, pose: RobotPose) -> Result<(), SimError> {
        self.check_pose(&pose)?;
        self.pose = RobotPose { theta: normalize_angle(pose.theta), ..pose };
        self.entered = false;
        self.last = StepOutcome::default();
        Ok(())
    }

    /// A pose the robot may be put at: finite, its footprint inside the maze's bounds and
    /// at least [`robot::SKIN`] clear of every solid.
    fn check_pose(&self, p: &RobotPose) -> Result<(), SimError> {
        if !p.is_finite() || !self.inside_bounds(p) {
            let b = self.maze.bounds;
            return Err(SimError::PoseOutside {
                x: p.x,
                y: p.y,
                theta: p.theta,
                xmin: b.min[0],
                ymin: b.min[1],
                xmax: b.max[0],
                ymax: b.max[1],
            });
        }
        if !self.world.footprint_clear(p) {
            return Err(SimError::PoseBlocked { x: p.x, y: p.y, theta: p.theta });
        }
        Ok(())
    }

    /// Whether every corner of the footprint at `p` lies inside the maze's bounds.
    fn inside_bounds(&self, p: &RobotPose) -> bool {
        let b = self.maze.bounds;
        robot::footprint_corners(p)
            .iter()
            .all(|c| c[0] > b.min[0] && c[0] < b.max[0] && c[1] > b.min[1] && c[1] < b.max[1])
    }

    /// Whether the straight move `from` -> `to` passes through a doorway, or ends with the
    /// footprint reaching into one past its opening line: a start jittered so would begin
    /// in (or half in) another room.
    fn through_a_doorway(&self, from: &RobotPose, to: &RobotPose) -> bool {
        let (a, b) = ([from.x, from.y], [to.x, to.y]);
        let corners = robot::footprint_corners(to);
        self.maze.doors.iter().any(|door| {
            let [j0, j1] = door.opening;
            let side = door.far_distance(a) > 0.0;
            let across = |q: [f64; 2]| {
                (0.0..=1.0).contains(&projection_parameter(j0, j1, q)) && (door.far_distance(q) > 0.0) != side
            };
            segment_distance(a, b, j0, j1) == 0.0 || across(b) || corners.iter().any(|&c| across(c))
        })
    }

    /// The maze's start jittered: draws are kept only inside the bounds, clear of the
    /// geometry, reachable from the start by a straight move and not through or into a
    /// doorway (so a large jitter never puts the robot behind a wall or in another room); after [`JITTER_ATTEMPTS`] rejected
    /// draws the exact start is used. With the default 5 cm jitter no draw in the shipped
    /// mazes comes near a wall, so the rule changes none of their runs.
    fn jittered_start(&self, seed: u64) -> RobotPose {
        let s = self.maze.start;
        let (jxy, jth) = (self.params.pose_jitter_xy, self.params.pose_jitter_theta);
        if jxy == 0.0 && jth == 0.0 {
            return s;
        }
        let mut rng = stream_rng(seed, Stream::StartPose);
        for _ in 0..JITTER_ATTEMPTS {
            let dx = (2.0 * uniform01(&mut rng) - 1.0) * jxy;
            let dy = (2.0 * uniform01(&mut rng) - 1.0) * jxy;
            let dth = (2.0 * uniform01(&mut rng) - 1.0) * jth;
            let p = RobotPose::new(s.x + dx, s.y + dy, normalize_angle(s.theta + dth));
            if self.inside_bounds(&p)
                && self.world.footprint_clear(&p)
                && !self.world.sweep_hits(&s, &p)
                && !self.through_a_doorway(&s, &p)
            {
                return p;
            }
        }
        s
    }

    /// Chooses how the laser's rays and the camera's columns are cast: the fan kernel (the
    /// default) or parry's tree walk per ray, the oracle it is tested against. The readings,
    /// the noise drawn and so the runs are the same bits either way.
    pub fn set_ray_caster(&mut self, caster: RayCaster) {
        self.caster = caster;
    }

    /// How the laser's rays and the camera's columns are cast (see `set_ray_caster`).
    pub fn ray_caster(&self) -> RayCaster {
        self.caster
    }

    /// Whether the fan kernel casts through a grid of cells over the solids: always, never,
    /// or for a maze of many solids (`None`, the default), from now on and after every
    /// reset. The readings are the same bits every way.
    pub fn set_cell_grid(&mut self, grid: Option<bool>) {
        self.cell_grid = grid;
        self.world.set_cell_grid(grid);
    }

    /// The maze simulated.
    pub fn maze(&self) -> &Arc<Maze> {
        &self.maze
    }

    /// The simulator's parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// The physics world: the maze's colliders and the doors' state.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The robot's current pose.
    pub fn pose(&self) -> RobotPose {
        self.pose
    }

    /// Simulated seconds since the reset.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Doors passed since the reset, in the course's order.
    pub fn doors_passed(&self) -> u32 {
        self.doors_passed
    }

    /// The maze's doors.
    pub fn doors_total(&self) -> u32 {
        self.maze.doors.len() as u32
    }

    /// Whether door `k` has been closed behind the robot.
    pub fn door_closed(&self, k: usize) -> bool {
        self.world.door_closed(k)
    }

    /// The time the last door was passed, once it has been.
    pub fn completed_at(&self) -> Option<f64> {
        self.completed_at
    }

    /// Whether the last door has been passed.
    pub fn completed(&self) -> bool {
        self.completed_at.is_some()
    }

    /// Control intervals stepped since the reset.
    pub fn iterations(&self) -> u64 {
        self.iterations
    }

    /// Whether the run is over: the course is completed, or every control iteration that
    /// fits in `t_max` has been stepped ([`SimParams::max_iterations`]).
    pub fn done(&self) -> bool {
        self.completed() || self.out_of_time()
    }

    fn out_of_time(&self) -> bool {
        self.iterations >= self.params.max_iterations()
    }

    /// Path length of the centre of rotation since the reset, metres.
    pub fn path_length(&self) -> f64 {
        self.path_length
    }

    /// What the last interval did.
    pub fn last_step(&self) -> &StepOutcome {
        &self.last
    }

    /// Sub-steps per interval and their length, seconds.
    pub fn substeps(&self) -> (usize, f64) {
        (self.substeps, self.dt)
    }

    /// Reads every sensor at the current pose without moving (drawing fresh noise) and
    /// returns the controller's summary.
    pub fn sense(&mut self) -> Result<&SensorSummary, SimError> {
        let q = self.world.query();
        let pose = self.pose;
        self.laser.scan(&self.world, &q, &pose, &mut self.noise, self.params.laser_noise, self.caster);
        self.sonars.scan(&self.world, &q, &pose, &mut self.noise, self.params.sonar_noise, self.caster);
        let world = &self.world;
        self.camera.observe(world, &q, &pose, |k| !world.door_closed(k), &mut self.summary.markers, self.caster);
        self.summary.laser = LaserSummary::from_scan(self.laser.ranges(), self.laser.bearings())?;
        self.summary.e_av = self.sonars.mean();
        self.summary.distance_travelled = self.last.distance;
        self.summary.forward_displacement = self.last.forward;
        self.summary.doors_passed = self.doors_passed;
        self.summary.position = [pose.x, pose.y];
        Ok(&self.summary)
    }

    /// Casts the laser alone (no noise drawn for the sonars, no camera): the ranges at the
    /// current pose. For benchmarks and laser-only users.
    pub fn scan_laser(&mut self) -> &[f64] {
        let q = self.world.query();
        self.laser.scan(&self.world, &q, &self.pose, &mut self.noise, self.params.laser_noise, self.caster);
        self.laser.ranges()
    }

    /// The summary of the last [`Simulation::sense`].
    pub fn summary(&self) -> &SensorSummary {
        &self.summary
    }

    /// The last laser scan (robot frame; see [`Laser::bearings`]).
    pub fn laser(&self) -> &Laser {
        &self.laser
    }

    /// The last rear sonar readings.
    pub fn sonars(&self) -> &RearSonars {
        &self.sonars
    }

    /// The marker camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Executes antibody `index`'s action (computed from the last sensed summary) for one
    /// interval.
    pub fn step_antibody(&mut self, index: usize) -> Result<StepOutcome, SimError> {
        if index >= idio_core::N {
            return Err(SimError::InvalidAntibody(index));
        }
        let cmd = idio_core::antibody::action(index, &self.summary, self.params.interval);
        self.step(cmd)
    }

    /// Drives `cmd` for one control interval (less if the course completes in it). Once
    /// the course is completed a step does nothing; once `t_max` is used up (and the course
    /// not completed) a step is refused with [`SimError::OutOfTime`]: reset to run again.
    pub fn step(&mut self, cmd: MotorCommand) -> Result<StepOutcome, SimError> {
        for (name, value) in [("linear", cmd.linear), ("angular", cmd.angular)] {
            if !value.is_finite() {
                return Err(SimError::InvalidParam { name, value, reason: "a motor command must be finite" });
            }
        }
        let start = self.pose;
        let mut out = StepOutcome::default();
        if self.completed_at.is_some() {
            self.last = out;
            return Ok(out);
        }
        if self.out_of_time() {
            return Err(SimError::OutOfTime { t_max: self.params.t_max, iterations: self.iterations });
        }
        self.iterations += 1;
        let (v, w) = (cmd.linear, cmd.angular);
        let moving = v != 0.0 || w != 0.0;
        let mut clear = moving && clear_for(&self.world, &self.pose, v, self.params.interval);
        let mut steps_done = self.substeps;
        if moving {
            let mut stepper = ArcStepper::default();
            for s in 0..self.substeps {
                let next = stepper.step(&self.pose, v, w, self.dt);
                if !clear && (!self.world.footprint_clear(&next) || self.world.sweep_hits(&self.pose, &next)) {
                    out.blocked = true;
                    break;
                }
                let prev = self.pose;
                self.pose = next;
                out.path += (next.x - prev.x).hypot(next.y - prev.y);
                if self.track_doors(&prev) {
                    out.doors_closed += 1;
                    if self.doors_passed as usize == self.maze.doors.len() {
                        out.completed = true;
                        steps_done = s + 1;
                        break;
                    }
                    let remaining = (self.substeps - s - 1) as f64 * self.dt;
                    clear = clear_for(&self.world, &self.pose, v, remaining);
                }
            }
        }
        out.duration = if out.completed { steps_done as f64 * self.dt } else { self.params.interval };
        self.time += out.duration;
        if out.completed {
            self.completed_at = Some(self.time);
        }
        let (dx, dy) = (self.pose.x - start.x, self.pose.y - start.y);
        out.distance = dx.hypot(dy);
        out.forward = dx * start.theta.cos() + dy * start.theta.sin();
        out.stalled = idio_core::controller::is_stalled(moving, out.distance, self.params.stall_epsilon);
        self.path_length += out.path;
        self.last = out;
        Ok(out)
    }

    /// Door bookkeeping after a sub-step from `prev` to the current pose: notes the centre
    /// crossing the next doorway and closes the door once the footprint is clear of it.
    fn track_doors(&mut self, prev: &RobotPose) -> bool {
        let k = self.doors_passed as usize;
        if !door_rule(&self.maze, &self.world, k, &mut self.entered, prev, &self.pose) {
            return false;
        }
        self.world.close_door(k);
        self.doors_passed += 1;
        self.entered = false;
        true
    }
}

/// The door rule, for a move from `prev` to `pose` while door `k` is the next one: the centre
/// of rotation crossing the opening toward the far side enters the door (`entered`; crossing
/// back un-enters it), and an entered door closes once every footprint corner is more than
/// the closing wall's half thickness + [`DOOR_CLEARANCE`] beyond the opening's line and the
/// closing wall would not touch the footprint. Returns whether door `k` closes at `pose`
/// (the caller closes it in `world`). The simulator applies it at every sub-step; a replay
/// ([`crate::query`]) at the logged poses.
pub(crate) fn door_rule(
    maze: &Maze,
    world: &World,
    k: usize,
    entered: &mut bool,
    prev: &RobotPose,
    pose: &RobotPose,
) -> bool {
    let Some(door) = maze.doors.get(k) else { return false };
    let (a, b) = ([prev.x, prev.y], [pose.x, pose.y]);
    let (da, db) = (door.far_distance(a), door.far_distance(b));
    if (da <= 0.0) != (db <= 0.0) {
        let t = da / (da - db);
        let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        let s = projection_parameter(door.opening[0], door.opening[1], p);
        if (-0.01..=1.01).contains(&s) {
            *entered = db > 0.0;
        }
    }
    if !*entered {
        return false;
    }
    let beyond = door.closing_half_thickness + DOOR_CLEARANCE;
    if robot::footprint_corners(pose).iter().any(|c| door.far_distance(*c) <= beyond) {
        return false;
    }
    world.closing_collider(k).is_some_and(|c| !world.footprint_overlaps_collider(pose, c))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `params` accepts `ok` and rejects `bad` for `name`, with a message naming it.
    fn boundary(name: &str, ok: f64, bad: f64, set: impl Fn(&mut SimParams, f64)) {
        let mut p = SimParams::default();
        set(&mut p, ok);
        if let Err(e) = p.validate() {
            panic!("{name} = {ok} should be accepted: {e}");
        }
        set(&mut p, bad);
        match p.validate() {
            Ok(()) => panic!("{name} = {bad} should be rejected"),
            Err(e) => assert!(e.to_string().contains(name), "{name} = {bad}: the message does not name it: {e}"),
        }
    }

    #[test]
    fn every_range_rule_has_its_boundary() {
        boundary("interval", 1e-3, 0.0, |p, v| p.interval = v);
        boundary("substep", 1e-3, 0.0, |p, v| p.substep = v);
        boundary("t_max", 1e-3, 0.0, |p, v| p.t_max = v);
        boundary("t_max", 1.0, f64::INFINITY, |p, v| p.t_max = v);
        boundary("laser_noise", 0.0, -1e-12, |p, v| p.laser_noise = v);
        boundary("sonar_noise", 0.0, -1e-12, |p, v| p.sonar_noise = v);
        boundary("pose_jitter_xy", 0.0, -1e-12, |p, v| p.pose_jitter_xy = v);
        boundary("pose_jitter_theta", 0.0, -1e-12, |p, v| p.pose_jitter_theta = v);
        boundary("stall_epsilon", 0.0, -1e-12, |p, v| p.stall_epsilon = v);
        boundary("laser.mount_x", 0.0, -1e-12, |p, v| p.laser.mount_x = v);
        boundary("camera.mount_x", 0.0, -1e-12, |p, v| p.camera.mount_x = v);
        boundary("laser.fov", std::f64::consts::TAU, std::f64::consts::TAU.next_up(), |p, v| p.laser.fov = v);
        boundary("camera.fov", std::f64::consts::TAU, 0.0, |p, v| p.camera.fov = v);
        boundary("laser.range", 1e-3, 0.0, |p, v| p.laser.range = v);
        boundary("camera.range", 1e-3, 0.0, |p, v| p.camera.range = v);
        boundary("laser.samples", 100_000.0, 100_001.0, |p, v| p.laser.samples = v as usize);
        boundary("camera.columns", 1.0, 0.0, |p, v| p.camera.columns = v as usize);
        // At most 1e8 control iterations and 1e6 sub-steps an interval; the message names
        // both arguments of the ratio.
        boundary("t_max", 1e8 * 0.5, (1e8 * 0.5f64).next_up(), |p, v| p.t_max = v);
        boundary("interval", 2e-5, 1e-6, |p, v| {
            p.t_max = 1000.0;
            p.interval = v;
            p.substep = v;
        });
        boundary("substep", 0.5e-6, 0.5e-6 * 0.999, |p, v| p.substep = v);
        boundary("interval", 0.5, 0.5 * 1.001, |p, v| {
            p.substep = 0.5e-6;
            p.interval = v;
        });
    }

    #[test]
    fn too_many_iterations_blames_the_ratio_not_t_max() {
        let p = SimParams { interval: 1e-9, t_max: 1.0, ..SimParams::default() };
        let e = p.validate().unwrap_err();
        assert!(matches!(e, SimError::TooManyIterations { .. }), "{e}");
        let text = e.to_string();
        assert!(text.contains("control iterations") && text.contains("raise `interval`"), "{text}");
    }

    #[test]
    fn max_iterations_rounds_as_the_episode_runner_does() {
        let p = |t_max: f64, interval: f64| SimParams { t_max, interval, ..SimParams::default() }.max_iterations();
        assert_eq!(p(1200.0, 0.5), 2400);
        assert_eq!(p(1.0, 0.1), 10);
        assert_eq!(p(1.2, 0.5), 3);
    }

    #[test]
    fn exact_turns_every_noise_off_and_nothing_else() {
        let (e, d) = (SimParams::exact(), SimParams::default());
        assert_eq!((e.laser_noise, e.sonar_noise, e.pose_jitter_xy, e.pose_jitter_theta), (0.0, 0.0, 0.0, 0.0));
        assert_eq!(
            SimParams { laser_noise: 0.0, sonar_noise: 0.0, pose_jitter_xy: 0.0, pose_jitter_theta: 0.0, ..d },
            e
        );
    }
}
