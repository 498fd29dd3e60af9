//! Where an agent's step goes, in Rust alone (no Python): `Env::step` per second on M1 with
//! the defaults, beside a full sensor update alone at the same poses' kind.
//! `cargo run --release -p idio-sim --example gym_steps -- [STEPS]` prints one JSON line.

use std::sync::Arc;
use std::time::Instant;

use idio_sim::{Action, Env, EnvConfig, SimParams, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: usize = std::env::args().nth(1).map_or(Ok(20_000), |s| s.parse())?;
    let maze = Arc::new(idio_sim::builtin::load("m1")?);
    let mut env = Env::new(Arc::clone(&maze), EnvConfig::default(), 0)?;
    let start = Instant::now();
    for k in 0..steps {
        let r = env.step(Action::Antibody(k % 16))?;
        if r.terminated || r.truncated {
            env.reset(k as u64)?;
        }
    }
    let step_s = start.elapsed().as_secs_f64();
    let mut sim = Simulation::new(maze, SimParams::default(), 0)?;
    let start = Instant::now();
    for _ in 0..steps {
        sim.sense()?;
    }
    let sense_s = start.elapsed().as_secs_f64();
    println!(
        "{{\"steps\":{steps},\"us_per_step\":{:.2},\"us_per_sense\":{:.2},\"steps_per_s\":{:.0}}}",
        1e6 * step_s / steps as f64,
        1e6 * sense_s / steps as f64,
        steps as f64 / step_s
    );
    Ok(())
}
