//! Helpers shared by the integration tests: small mazes written inline.

#![allow(dead_code, clippy::unwrap_used)]

use std::path::PathBuf;
use std::sync::Arc;

use idio_sim::{Maze, RobotPose, SimParams, Simulation};

pub fn mazes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mazes")
}

pub fn load(name: &str) -> Arc<Maze> {
    Arc::new(Maze::load(mazes_dir().join(name)).unwrap())
}

/// A closed square room [0, size]^2 (walls 0.1 m thick outside it) with extra TOML.
pub fn room(size: f64, start: (f64, f64, f64), extra: &str) -> String {
    let (x, y, h) = start;
    let s = size;
    format!(
        r#"format = "idiorust-maze"
version = 1
[bounds]
min = [0.0, 0.0]
max = [{s}, {s}]
[start]
x = {x}
y = {y}
heading = {h}
[[walls]]
from = [-0.05, -0.05]
to = [{e}, -0.05]
thickness = 0.1
[[walls]]
from = [-0.05, {e}]
to = [{e}, {e}]
thickness = 0.1
[[walls]]
from = [-0.05, -0.05]
to = [-0.05, {e}]
thickness = 0.1
[[walls]]
from = [{e}, -0.05]
to = [{e}, {e}]
thickness = 0.1
{extra}
"#,
        e = s + 0.05
    )
}

pub fn maze(text: &str) -> Arc<Maze> {
    Arc::new(Maze::from_toml_str(text, "test.toml").unwrap_or_else(|e| panic!("{e}")))
}

/// A noise-free simulation placed at `pose`.
pub fn sim_at(maze: &Arc<Maze>, pose: RobotPose) -> Simulation {
    let mut sim = Simulation::new(Arc::clone(maze), SimParams::exact(), 0).unwrap();
    sim.reset(0, Some(pose)).unwrap();
    sim
}
