//! Runs one episode with the per-iteration log and prints it as CSV (for inspecting runs).
//!
//! `cargo run --release -p idio-sim --example trace -- MAZE SYSTEM PARATOPE SEED > run.csv`

use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;

use idio_core::{Paratope, System};
use idio_sim::{Maze, RunSpec, run};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [maze, system, paratope, seed] = args.as_slice() else {
        eprintln!("usage: trace MAZE SYSTEM PARATOPE SEED");
        return ExitCode::from(2);
    };
    match go(maze, system, paratope, seed) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn go(maze: &str, system: &str, paratope: &str, seed: &str) -> Result<(), Box<dyn std::error::Error>> {
    let maze = Arc::new(Maze::load(maze)?);
    let system: System = system.parse()?;
    let mut spec = RunSpec::new(maze, system, Paratope::from_name_or_path(paratope)?, seed.parse()?);
    spec.log = true;
    let out = run(&spec)?;
    let log = out.log.ok_or("no log")?;
    let mut w = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(w, "time,x,y,theta,presenting,dominant,alpha,executed,tau")?;
    for i in 0..log.len() {
        writeln!(
            w,
            "{},{:.4},{:.4},{:.4},{},{},{},{},{:.4}",
            log.time[i],
            log.x[i],
            log.y[i],
            log.theta[i],
            log.presenting[i],
            log.dominant[i],
            log.alpha[i],
            log.executed[i],
            log.tau[i]
        )?;
    }
    eprintln!("{}", serde_json::to_string(&out.summary)?);
    Ok(())
}
