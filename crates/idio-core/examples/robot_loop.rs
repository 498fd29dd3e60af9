//! A control loop at a fixed period fed by a robot's own sensors: how a Rust robot embeds
//! idio-core (docs/embedding.md walks through it).
//!
//! cargo run -p idio-core --example robot_loop -- [SYSTEM] [SEED] [PERIODS] [--real-time]
//!
//! The robot is the example's own fake: a differential-drive base in a 12 m x 8 m room with
//! two pillars, a 180-degree laser of 361 readings (8 m range), eight rear sonars, odometry
//! and a camera that sees door markers. Every period the loop reads the sensors, fills in a
//! `SensorSummary`, steps the controller and sends the command to the motors, which run it
//! until the next period. `--real-time` paces the loop with the wall clock (a real robot's
//! loop); without it the loop runs as fast as it can (simulated time, as the tests run it).
//!
//! `cargo test -p idio-core` runs this file's tests (`test = true` in Cargo.toml).

use idio_core::{
    Controller, ControllerConfig, Error, IterationRecord, LaserSummary, MarkerObservation, MotorCommand, Paratope,
    SensorSummary, System,
};

/// The control period, seconds: the controller's interval (`ControllerConfig::interval`,
/// the paper's 0.5 s).
pub const PERIOD: f64 = idio_core::controller::DEFAULT_INTERVAL;

/// The laser: 361 readings over 180 degrees, left positive, clipped at 8 m (a SICK LMS200).
pub const LASER_READINGS: usize = 361;
/// The laser's range, metres.
pub const LASER_RANGE: f64 = 8.0;
/// The sonars' range, metres.
pub const SONAR_RANGE: f64 = 5.0;
/// The rear sonars' bearings, degrees (behind the robot, left positive).
pub const SONAR_BEARINGS_DEG: [f64; 8] = [130.0, 145.0, 160.0, 175.0, 185.0, 200.0, 215.0, 230.0];
/// The base's radius, metres: it cannot come closer to a wall.
pub const ROBOT_RADIUS: f64 = 0.25;
/// The camera's field of view, radians (60 degrees).
pub const CAMERA_FOV: f64 = std::f64::consts::FRAC_PI_3;
/// A door marker's width, metres.
pub const MARKER_WIDTH: f64 = 0.5;

/// An axis-aligned box [x0, x1] x [y0, y1], metres.
#[derive(Debug, Clone, Copy)]
struct Aabb {
    lo: [f64; 2],
    hi: [f64; 2],
}

impl Aabb {
    /// The distance along the unit ray `(o, d)` to this box (from outside), if it is hit.
    fn ray(&self, o: [f64; 2], d: [f64; 2]) -> Option<f64> {
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for k in 0..2 {
            if d[k] == 0.0 {
                if o[k] < self.lo[k] || o[k] > self.hi[k] {
                    return None;
                }
            } else {
                let (a, b) = ((self.lo[k] - o[k]) / d[k], (self.hi[k] - o[k]) / d[k]);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        (t0 <= t1).then_some(t0)
    }

    /// Whether a disc of `radius` at `p` overlaps this box.
    fn touches(&self, p: [f64; 2], radius: f64) -> bool {
        let dx = p[0] - p[0].clamp(self.lo[0], self.hi[0]);
        let dy = p[1] - p[1].clamp(self.lo[1], self.hi[1]);
        dx * dx + dy * dy < radius * radius
    }
}

/// The example's robot: a pose in a room, and the sensors a real base would have.
#[derive(Debug, Clone)]
pub struct FakeRobot {
    /// x, y (metres) and heading (radians, counter-clockwise from +x).
    pub pose: [f64; 3],
    /// The pose at the start of the current period (the odometry's reference).
    period_start: [f64; 3],
    command: MotorCommand,
    room: [f64; 2],
    pillars: Vec<Aabb>,
    /// The door markers in the order the course passes them.
    doors: Vec<[f64; 2]>,
    /// Doors passed so far.
    pub doors_passed: u32,
}

impl Default for FakeRobot {
    fn default() -> Self {
        FakeRobot::new()
    }
}

impl FakeRobot {
    /// The robot at (1, 1) facing +x in its room.
    pub fn new() -> FakeRobot {
        let pose = [1.0, 1.0, 0.0];
        FakeRobot {
            pose,
            period_start: pose,
            command: MotorCommand::default(),
            room: [12.0, 8.0],
            pillars: vec![Aabb { lo: [4.0, 2.5], hi: [5.0, 3.5] }, Aabb { lo: [8.0, 4.5], hi: [9.0, 5.5] }],
            doors: vec![[11.9, 2.0], [11.9, 7.0], [0.1, 7.0], [0.1, 1.0]],
            doors_passed: 0,
        }
    }

    /// The range along bearing `bearing` (radians, robot frame) from the robot's centre to
    /// the nearest wall or pillar, clipped at `max`.
    fn range(&self, bearing: f64, max: f64) -> f64 {
        let [x, y, heading] = self.pose;
        let (s, c) = (heading + bearing).sin_cos();
        // Inside the room: the nearest of its four walls along the ray.
        let wall = |p: f64, d: f64, size: f64| {
            if d > 0.0 {
                (size - p) / d
            } else if d < 0.0 {
                -p / d
            } else {
                f64::INFINITY
            }
        };
        let mut t = wall(x, c, self.room[0]).min(wall(y, s, self.room[1]));
        for pillar in &self.pillars {
            if let Some(hit) = pillar.ray([x, y], [c, s]) {
                t = t.min(hit);
            }
        }
        t.min(max)
    }

    /// One laser scan: `ranges[k]` at `bearings[k]`, bearings ascending (right to left).
    pub fn scan(&self, ranges: &mut [f64; LASER_READINGS], bearings: &mut [f64; LASER_READINGS]) {
        for k in 0..LASER_READINGS {
            bearings[k] = (k as f64 / (LASER_READINGS - 1) as f64 - 0.5) * std::f64::consts::PI;
            ranges[k] = self.range(bearings[k], LASER_RANGE);
        }
    }

    /// The eight rear sonars, metres.
    pub fn sonars(&self) -> [f64; 8] {
        SONAR_BEARINGS_DEG.map(|deg| self.range(deg.to_radians(), SONAR_RANGE))
    }

    /// The next door's marker as the camera sees it (bearing, apparent width, range), if it
    /// is in the field of view and not behind a pillar.
    pub fn camera(&self) -> Option<MarkerObservation> {
        let door = *self.doors.get(self.doors_passed as usize % self.doors.len())?;
        let [x, y, heading] = self.pose;
        let (dx, dy) = (door[0] - x, door[1] - y);
        let range = dx.hypot(dy);
        let bearing = wrap(dy.atan2(dx) - heading);
        let visible = bearing.abs() <= CAMERA_FOV / 2.0 && self.range(bearing, range) >= range - 0.2;
        visible.then(|| MarkerObservation { bearing, width: 2.0 * (MARKER_WIDTH / 2.0).atan2(range), range })
    }

    /// The odometry over the current period: the distance travelled and its projection on
    /// the heading at the period's start, metres.
    pub fn odometry(&self) -> (f64, f64) {
        let (dx, dy) = (self.pose[0] - self.period_start[0], self.pose[1] - self.period_start[1]);
        let heading = self.period_start[2];
        (dx.hypot(dy), dx * heading.cos() + dy * heading.sin())
    }

    /// Sends a command to the motors; it runs until the next one.
    pub fn drive(&mut self, command: MotorCommand) {
        self.command = command;
        self.period_start = self.pose;
    }

    /// Lets `dt` seconds pass: the base follows its command in small steps and stops
    /// against walls and pillars (where it stalls). A door is passed within 1 m of its
    /// marker.
    pub fn advance(&mut self, dt: f64) {
        const SUBSTEPS: usize = 20;
        let h = dt / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let [x, y, heading] = self.pose;
            let heading = wrap(heading + self.command.angular * h);
            let next = [x + self.command.linear * h * heading.cos(), y + self.command.linear * h * heading.sin()];
            let inside = (ROBOT_RADIUS..=self.room[0] - ROBOT_RADIUS).contains(&next[0])
                && (ROBOT_RADIUS..=self.room[1] - ROBOT_RADIUS).contains(&next[1]);
            let free = inside && !self.pillars.iter().any(|p| p.touches(next, ROBOT_RADIUS));
            self.pose = if free { [next[0], next[1], heading] } else { [x, y, heading] };
        }
        let door = self.doors[self.doors_passed as usize % self.doors.len()];
        if (door[0] - self.pose[0]).hypot(door[1] - self.pose[1]) < 1.0 {
            self.doors_passed += 1;
        }
    }
}

/// An angle in (-pi, pi].
fn wrap(angle: f64) -> f64 {
    let a = angle.rem_euclid(std::f64::consts::TAU);
    if a > std::f64::consts::PI { a - std::f64::consts::TAU } else { a }
}

/// The loop's buffers, made once: nothing is allocated per period (the summary's marker Vec
/// is cleared and refilled).
#[derive(Debug)]
pub struct SensorFrame {
    ranges: [f64; LASER_READINGS],
    bearings: [f64; LASER_READINGS],
    /// The summary handed to the controller.
    pub summary: SensorSummary,
}

impl Default for SensorFrame {
    fn default() -> Self {
        SensorFrame::new()
    }
}

impl SensorFrame {
    /// Empty buffers.
    pub fn new() -> SensorFrame {
        let laser = LaserSummary { z_min: 0.0, z_min_bearing: 0.0, z_av: 0.0, z_max: 0.0, z_max_bearing: 0.0 };
        SensorFrame {
            ranges: [0.0; LASER_READINGS],
            bearings: [0.0; LASER_READINGS],
            summary: SensorSummary {
                laser,
                e_av: 0.0,
                distance_travelled: 0.0,
                forward_displacement: 0.0,
                markers: Vec::with_capacity(4),
                doors_passed: 0,
                position: [0.0, 0.0],
            },
        }
    }

    /// Reads every sensor of `robot` into the summary: sensor readings -> what antigens are
    /// detected from.
    pub fn read(&mut self, robot: &FakeRobot) -> Result<&SensorSummary, Error> {
        robot.scan(&mut self.ranges, &mut self.bearings);
        let s = &mut self.summary;
        s.laser = LaserSummary::from_scan(&self.ranges, &self.bearings)?;
        s.e_av = robot.sonars().iter().sum::<f64>() / 8.0;
        (s.distance_travelled, s.forward_displacement) = robot.odometry();
        s.markers.clear();
        s.markers.extend(robot.camera());
        s.doors_passed = robot.doors_passed;
        s.position = [robot.pose[0], robot.pose[1]];
        Ok(s)
    }
}

/// One period of the loop, as the loop reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Period {
    /// The period's number, from 0.
    pub k: usize,
    /// The robot's pose when its sensors were read.
    pub pose: [f64; 3],
    /// What the controller did with them.
    pub record: IterationRecord,
}

/// Runs `periods` control periods of `system` (paratope D1, seed `seed`) on `robot`, calling
/// `each` after every step, then scores the last action (`Controller::finish`). `wait` lets
/// one period pass: simulated (the robot advances) or real (the loop sleeps until the next
/// deadline while the motors run).
pub fn run(
    system: System,
    seed: u64,
    periods: usize,
    robot: &mut FakeRobot,
    mut wait: impl FnMut(&mut FakeRobot),
    mut each: impl FnMut(&Period),
) -> Result<(), Error> {
    let mut controller = Controller::new(ControllerConfig::new(system, Paratope::builtin("D1")?), seed)?;
    let mut frame = SensorFrame::new();
    for k in 0..periods {
        // 1. Sensors: everything the robot measured over the period that just ended.
        // 2. Controller: RL scores the last action, antigens, network, selection.
        let stepped = frame.read(robot).and_then(|summary| controller.step(summary));
        let (command, record) = match stepped {
            Ok(step) => step,
            Err(e) => {
                // A bad reading (a NaN, a negative range) is an error, never a guess: stop.
                robot.drive(MotorCommand::default());
                return Err(e);
            }
        };
        // 3. Command: the motors run it until the next period.
        robot.drive(command);
        each(&Period { k, pose: robot.pose, record });
        wait(robot);
    }
    controller.finish(frame.read(robot)?)?;
    Ok(())
}

/// The summaries the controller of `system` is fed over `periods` periods of the fake
/// robot (the benchmark's fixed input).
pub fn recorded_summaries(system: System, seed: u64, periods: usize) -> Result<Vec<SensorSummary>, Error> {
    let mut controller = Controller::new(ControllerConfig::new(system, Paratope::builtin("D1")?), seed)?;
    let (mut robot, mut frame) = (FakeRobot::new(), SensorFrame::new());
    let mut out = Vec::with_capacity(periods);
    for _ in 0..periods {
        let summary = frame.read(&robot)?;
        out.push(summary.clone());
        robot.drive(controller.step(summary)?.0);
        robot.advance(PERIOD);
    }
    Ok(out)
}

#[allow(dead_code)] // The benchmark includes this file as a module and never calls `main`.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let real_time = args.iter().any(|a| a == "--real-time");
    let positional: Vec<&str> = args.iter().map(String::as_str).filter(|a| !a.starts_with("--")).collect();
    let system: System = positional.first().copied().unwrap_or("ID").parse()?;
    let seed: u64 = positional.get(1).map_or(Ok(1), |s| s.parse())?;
    let periods: usize = positional.get(2).map_or(Ok(40), |s| s.parse())?;

    let period = std::time::Duration::from_secs_f64(PERIOD);
    let mut deadline = std::time::Instant::now();
    let wait = |robot: &mut FakeRobot| {
        if real_time {
            // Absolute deadlines: a late period shortens the next wait, so the loop keeps
            // its rate instead of drifting by each period's work.
            deadline += period;
            std::thread::sleep(deadline.saturating_duration_since(std::time::Instant::now()));
        }
        robot.advance(PERIOD);
    };
    let mut robot = FakeRobot::new();
    println!("system {system}, seed {seed}, {periods} periods of {PERIOD} s");
    run(system, seed, periods, &mut robot, wait, |p| {
        let r = &p.record;
        println!(
            "{:3}: x {:5.2} y {:5.2} antigens {:<9} executed {:2} v {:+.2} m/s w {:+6.1} deg/s",
            p.k,
            p.pose[0],
            p.pose[1],
            format!("{:?}", r.presenting.iter().collect::<Vec<_>>()),
            r.executed,
            r.command.linear,
            r.command.angular.to_degrees()
        );
    })?;
    println!("doors passed: {}", robot.doors_passed);
    println!("a controller is {} bytes, its paratope's name aside", std::mem::size_of::<Controller>());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The periods of a simulated run of `system`.
    fn trace(system: System, seed: u64, periods: usize) -> Vec<Period> {
        let mut out = Vec::new();
        let mut robot = FakeRobot::new();
        run(system, seed, periods, &mut robot, |r| r.advance(PERIOD), |p| out.push(*p)).expect("the loop runs");
        out
    }

    #[test]
    fn every_system_drives_the_robot_around_the_room() {
        for system in idio_core::PAPER_SYSTEMS {
            let t = trace(system, 1, 120);
            assert_eq!(t.len(), 120, "{system}");
            let start = t[0].pose;
            let far = t.iter().map(|p| (p.pose[0] - start[0]).hypot(p.pose[1] - start[1])).fold(0.0, f64::max);
            assert!(far > 2.0, "{system} stayed within {far} m of its start");
            // More than one situation came up: the robot met walls as well as open space.
            let mut seen = idio_core::AntigenSet::EMPTY.bits();
            t.iter().for_each(|p| seen |= p.record.presenting.bits());
            assert!(seen.count_ones() >= 3, "{system} saw only antigens {seen:08b}");
        }
    }

    #[test]
    fn the_loop_is_a_function_of_system_and_seed() {
        assert_eq!(trace(System::R5, 9, 60), trace(System::R5, 9, 60));
        assert_ne!(trace(System::R5, 9, 60), trace(System::R5, 10, 60));
    }

    #[test]
    fn a_bad_reading_stops_the_robot_with_an_error() {
        let mut robot = FakeRobot::new();
        // After two periods the pose (and so every sensor) reads NaN: a broken encoder.
        let mut waited = 0;
        let wait = |r: &mut FakeRobot| {
            r.advance(PERIOD);
            waited += 1;
            if waited == 2 {
                r.pose[0] = f64::NAN;
            }
        };
        let mut steps = 0;
        let err = run(System::Id, 1, 10, &mut robot, wait, |_| steps += 1).unwrap_err();
        assert!(err.to_string().contains("is invalid: must be finite"), "{err}");
        assert_eq!(steps, 2);
        assert_eq!(robot.command, MotorCommand::default());
    }

    #[test]
    fn recorded_summaries_replay_the_loop() {
        let summaries = recorded_summaries(System::Id, 1, 30).expect("recorded");
        let mut positions = Vec::new();
        let mut robot = FakeRobot::new();
        run(System::Id, 1, 30, &mut robot, |r| r.advance(PERIOD), |p| positions.push([p.pose[0], p.pose[1]]))
            .expect("the loop runs");
        let recorded: Vec<[f64; 2]> = summaries.iter().map(|s| s.position).collect();
        assert_eq!(recorded, positions);
    }
}
