//! The `bench-open20` speed scenario, for timing beside other simulators: the robot
//! starts at (2, 2, 0.5) and drives a scripted 1 m circle (v = 0.5 m/s, w = 0.5 rad/s),
//! stopping only if blocked; every 0.1 s step moves it and casts every ray of a 181-beam,
//! 180 degree, 8 m laser afresh. Also the seeded poses the sensor-update benchmarks place
//! the robot at.

use std::sync::Arc;

use idio_core::MotorCommand;
use idio_core::rng::{Stream, stream_rng, uniform01};

use crate::error::SimError;
use crate::geom::RobotPose;
use crate::laser::LaserConfig;
use crate::maze::Maze;
use crate::sim::{SimParams, Simulation};

/// The scenario's step, seconds (Stage's `interval_sim 100`).
pub const STEP: f64 = 0.1;
/// The scripted command.
pub const COMMAND: MotorCommand = MotorCommand { linear: 0.5, angular: 0.5 };

/// Simulation parameters of the scenario: one motion sub-step per 0.1 s step (as Stage
/// moves once per update), a 181-beam laser, no noise.
pub fn params() -> SimParams {
    SimParams {
        interval: STEP,
        substep: STEP,
        laser: LaserConfig { samples: 181, ..LaserConfig::default() },
        // No real timeout: ten million steps before `Simulation::step` says the run is done.
        t_max: 1e6,
        ..SimParams::exact()
    }
}

/// A simulation set up for the scenario.
pub fn open20(maze: Arc<Maze>) -> Result<Simulation, SimError> {
    let mut sim = Simulation::new(maze, params(), 0)?;
    sim.reset(0, Some(RobotPose::new(2.0, 2.0, 0.5)))?;
    Ok(sim)
}

/// One step: move for 0.1 s, then cast the laser. Returns the sum of the ranges (so the work
/// cannot be optimised away).
#[inline]
pub fn step(sim: &mut Simulation) -> Result<f64, SimError> {
    sim.step(COMMAND)?;
    Ok(sim.scan_laser().iter().sum())
}

/// `n` seeded poses anywhere in `maze`'s bounds where the robot fits (the sensor-update
/// benchmarks'), drawn from the start-pose stream of seed 2024; fewer if `1000 * n` draws do
/// not find them.
pub fn free_poses(maze: &Maze, n: usize) -> Vec<RobotPose> {
    let mut rng = stream_rng(2024, Stream::StartPose);
    let b = maze.bounds;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n.saturating_mul(1000) {
        if out.len() == n {
            break;
        }
        let p = RobotPose::new(
            b.min[0] + uniform01(&mut rng) * (b.max[0] - b.min[0]),
            b.min[1] + uniform01(&mut rng) * (b.max[1] - b.min[1]),
            std::f64::consts::TAU * uniform01(&mut rng),
        );
        if maze.world().footprint_clear(&p) {
            out.push(p);
        }
    }
    out
}
