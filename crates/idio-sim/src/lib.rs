//! # idio-sim
//!
//! A Stage-faithful simulated Pioneer 3 on Rapier2d: the robot of Whitbrook et al. (laser,
//! rear sonars, marker camera), Stage's collision semantics, maze worlds with doors that
//! close behind the robot, and an episode runner that puts an `idio-core` controller in the
//! loop and runs thousands of times faster than real time.

#![deny(missing_docs)]

pub mod batch;
pub mod builtin;
pub mod camera;
pub mod episode;
pub mod error;
pub mod fan;
pub mod generate;
pub mod geom;
pub mod grid;
pub mod key;
pub mod laser;
pub mod maze;
pub mod memory;
pub mod motion;
mod noise;
pub mod parameters;
pub mod pool;
pub mod query;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod sonar;
pub mod vector;
pub mod world;

pub use batch::{Next, RunStream, run_batch, run_stream};
pub use episode::{
    ExternalController, RunLog, RunOutput, RunSpec, RunSummary, SelectorFactory, run, run_with, summary_fields,
};
pub use error::{MazeError, MazeErrorKind, SimError};
pub use fan::RayCaster;
pub use generate::{GeneratorSpec, Layout, Obstacles, generate};
pub use geom::RobotPose;
pub use key::{KEY_VERSION, MODEL_VERSION, key_versions, spec_json, spec_key};
pub use maze::Maze;
pub use parameters::{RUN_PARAMETERS, RunParameter};
pub use pool::ProcessLocal;
pub use sim::{SimParams, Simulation, StepOutcome};
pub use vector::{Action, Actions, Env, EnvConfig, Reward, VectorEnv};
