//! Times the `bench-open20` scenario (see `idio_sim::scenario`) and prints one JSON line
//! with the number of steps and the wall-clock seconds they took.
//!
//! `cargo run --release -p idio-sim --example open20 -- STEPS [MAZE]`

use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use idio_sim::{Maze, scenario};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(steps) = args.first().and_then(|s| s.parse::<u64>().ok()) else {
        eprintln!("usage: open20 STEPS [MAZE]");
        return ExitCode::from(2);
    };
    let path = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../../mazes/bench-open20.toml").into());
    match go(steps, &path) {
        Ok(line) => {
            println!("{line}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn go(steps: u64, path: &str) -> Result<String, Box<dyn std::error::Error>> {
    let maze = Arc::new(Maze::load(path)?);
    let mut sim = scenario::open20(maze)?;
    let start = Instant::now();
    let mut checksum = 0.0;
    for _ in 0..steps {
        checksum += scenario::step(&mut sim)?;
    }
    let wall = start.elapsed().as_secs_f64();
    let p = sim.pose();
    eprintln!(
        "final pose ({:.3}, {:.3}, {:.3}), blocked {}, checksum {checksum:.3}",
        p.x,
        p.y,
        p.theta,
        sim.last_step().blocked
    );
    Ok(format!("{{\"steps\":{steps},\"wall_s\":{wall:.6}}}"))
}
