//! Runs one episode and prints its summary as one JSON line.
//!
//! `cargo run --release -p idio-sim --example run -- MAZE SYSTEM PARATOPE SEED`
//! (MAZE: a built-in name such as m1, or a maze file; SYSTEM: ID, R1..R9 or RL;
//! PARATOPE: D1, D2, D3 or a paratope file).

use std::process::ExitCode;
use std::sync::Arc;

use idio_core::{Paratope, System};
use idio_sim::{RunSpec, run};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [maze, system, paratope, seed] = args.as_slice() else {
        eprintln!("usage: run MAZE SYSTEM PARATOPE SEED   (SYSTEM: ID, R1..R9, RL; PARATOPE: D1..D3 or a file)");
        return ExitCode::from(2);
    };
    match go(maze, system, paratope, seed) {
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

fn go(maze: &str, system: &str, paratope: &str, seed: &str) -> Result<String, Box<dyn std::error::Error>> {
    let maze = Arc::new(idio_sim::builtin::load(maze)?);
    let system: System = system.parse()?;
    let paratope = Paratope::from_name_or_path(paratope)?;
    let seed: u64 = seed.parse().map_err(|e| format!("SEED `{seed}`: {e}"))?;
    let out = run(&RunSpec::new(maze, system, paratope, seed))?;
    Ok(serde_json::to_string(&out.summary)?)
}
