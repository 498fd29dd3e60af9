//! Writes `mazes/bench-open240.toml`: the 20 m x 20 m room of `bench-open20` with 240 boxes
//! 1.0 m x 0.5 m at seeded free positions (no two boxes closer than 0.1 m, none within
//! 1.5 m of the start).
//!
//! `cargo run -p idio-sim --example gen_open240 -- mazes/bench-open240.toml`

use std::process::ExitCode;

use idio_core::rng::{Stream, stream_rng, uniform01};
use idio_sim::maze::{BoxSpec, MazeFile};
use rapier2d::math::Pose;
use rapier2d::parry::query::intersection_test;
use rapier2d::parry::shape::Cuboid;

const SEED: u64 = 240;
const BOXES: usize = 240;
const GAP: f64 = 0.1;

fn main() -> ExitCode {
    let Some(out) = std::env::args().nth(1) else {
        eprintln!("usage: gen_open240 OUT.toml");
        return ExitCode::from(2);
    };
    match generate().and_then(|text| std::fs::write(&out, text).map_err(|e| e.to_string())) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn generate() -> Result<String, String> {
    let base = include_str!("../../../mazes/bench-open20.toml");
    let mut maze: MazeFile = toml::from_str(base).map_err(|e| e.to_string())?;
    maze.name = Some("bench-open240".into());
    maze.description =
        Some(format!("20 m x 20 m room with {BOXES} boxes 1.0 x 0.5 m at seeded free positions (scaling benchmark)"));
    maze.boxes.clear();
    let shape = Cuboid::new(idio_sim::geom::vec2(0.5 + GAP / 2.0, 0.25 + GAP / 2.0));
    let pose = |b: &BoxSpec| Pose::new(idio_sim::geom::vec2(b.centre[0], b.centre[1]), b.heading as f32);
    let mut rng = stream_rng(SEED, Stream::StartPose);
    let mut tries = 0;
    while maze.boxes.len() < BOXES {
        tries += 1;
        if tries > 1_000_000 {
            return Err("could not place every box".into());
        }
        let round = |v: f64| (v * 1000.0).round() / 1000.0;
        let b = BoxSpec {
            centre: [round(0.8 + 18.4 * uniform01(&mut rng)), round(0.8 + 18.4 * uniform01(&mut rng))],
            size: [1.0, 0.5],
            heading: round(std::f64::consts::PI * uniform01(&mut rng)),
        };
        if (b.centre[0] - 2.0).hypot(b.centre[1] - 2.0) < 1.5 {
            continue;
        }
        let clear = maze
            .boxes
            .iter()
            .all(|o| !intersection_test(&pose(&b), &shape, &pose(o), &shape).map(|h| h.intersecting).unwrap_or(true));
        if clear {
            maze.boxes.push(b);
        }
    }
    let body = toml::to_string(&maze).map_err(|e| e.to_string())?;
    Ok(format!(
        "# bench-open240: written by `cargo run -p idio-sim --example gen_open240 -- mazes/bench-open240.toml`\n# (seed {SEED}); the room of bench-open20 with {BOXES} boxes. Do not edit by hand.\n{body}"
    ))
}
