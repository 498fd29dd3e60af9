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

/// A square room of side `side` split into four quadrants by a cross of walls with
/// `per_arm` doorways (1 m wide, 1.5 m apart) in each of its four arms; the course goes
/// round and round the quadrants, one arm's doorway after the next, so every door's stage
/// of the course search floods a whole quadrant again.
pub fn ring(side: f64, per_arm: usize) -> String {
    let h = side / 2.0;
    let gaps: Vec<f64> = (0..per_arm).map(|k| 1.0 + 1.5 * k as f64).collect();
    assert!(gaps.last().is_some_and(|g| g + 2.0 < h), "the doorways must fit in an arm");
    let mut extra = String::new();
    let mut wall = |a: [f64; 2], b: [f64; 2]| {
        extra
            .push_str(&format!("[[walls]]\nfrom = [{}, {}]\nto = [{}, {}]\nthickness = 0.1\n", a[0], a[1], b[0], b[1]));
    };
    // Each arm runs along one axis from `lo` to `hi` at the cross's centre line.
    let arms: [(bool, f64, f64); 4] = [(false, 0.0, h), (true, h, side), (false, h, side), (true, 0.0, h)];
    let offset = |lo: f64| if lo == 0.0 { 0.0 } else { h };
    let point = |horizontal: bool, t: f64| if horizontal { [t, h] } else { [h, t] };
    for &(horizontal, lo, hi) in &arms {
        let mut from = lo;
        for g in &gaps {
            let g0 = offset(lo) + g;
            wall(point(horizontal, from), point(horizontal, g0 - 0.05));
            from = g0 + 1.0 + 0.05;
        }
        wall(point(horizontal, from), point(horizontal, hi));
    }
    for gap in &gaps {
        for &(horizontal, lo, _) in &arms {
            let g0 = offset(lo) + gap;
            let (a, b) = (point(horizontal, g0), point(horizontal, g0 + 1.0));
            let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            extra.push_str(&format!(
                "[[doors]]\nopening = [[{}, {}], [{}, {}]]\nmarker = {{ centre = [{}, {}], size = 0.3 }}\n",
                a[0], a[1], b[0], b[1], m[0], m[1]
            ));
        }
    }
    room(side, (5.0, 5.0, 0.0), &extra)
}

/// A room just inside the grid-cell cap (`MAX_GRID_CELLS` at 5 cm), with a door in a wall
/// across it: the largest world the checks accept.
pub fn largest_room() -> String {
    let side = ((idio_sim::maze::MAX_GRID_CELLS as f64).sqrt() * 0.05 - 1.0).floor();
    let mid = side / 2.0;
    let extra = format!(
        "[[walls]]\nfrom = [{mid}, 0.0]\nto = [{mid}, {a}]\nthickness = 0.1\n[[walls]]\nfrom = [{mid}, {b}]\nto = [{mid}, {side}]\nthickness = 0.1\n\
         [[doors]]\nopening = [[{mid}, {c}], [{mid}, {d}]]\nmarker = {{ centre = [{mid}, {mid}], size = 0.3 }}\n",
        a = mid - 0.55,
        b = mid + 0.55,
        c = mid - 0.5,
        d = mid + 0.5
    );
    room(side, (1.0, 1.0, 0.0), &extra)
}

/// A 1000 m x 700 m room centred on the origin (beyond the old 5 cm grid of 2^22 cells over
/// the bounds), with `extra` TOML.
pub fn kilometre_room(extra: &str) -> String {
    format!(
        "format = \"idiorust-maze\"\nversion = 1\n[bounds]\nmin = [-500.0, -350.0]\nmax = [500.0, 350.0]\n\
         [start]\nx = -499.0\ny = -349.0\nheading = 0.0\n\
         [[walls]]\nfrom = [-500.05, -350.05]\nto = [500.05, -350.05]\nthickness = 0.1\n\
         [[walls]]\nfrom = [-500.05, 350.05]\nto = [500.05, 350.05]\nthickness = 0.1\n\
         [[walls]]\nfrom = [-500.05, -350.05]\nto = [-500.05, 350.05]\nthickness = 0.1\n\
         [[walls]]\nfrom = [500.05, -350.05]\nto = [500.05, 350.05]\nthickness = 0.1\n{extra}"
    )
}

/// A few walls and a box for [`kilometre_room`].
pub const KILOMETRE_WALLS: &str = "[[walls]]\nfrom = [-490.0, -350.0]\nto = [-490.0, 0.0]\nthickness = 0.1\n\
     [[walls]]\nfrom = [0.0, -150.0]\nto = [400.0, 300.0]\nthickness = 0.5\n\
     [[boxes]]\ncentre = [-200.0, -50.0]\nsize = [120.0, 80.0]\n";
