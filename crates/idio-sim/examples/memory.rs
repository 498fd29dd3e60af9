//! Runs a batch of summary-only runs and prints how many completed, for measuring peak
//! memory from outside, e.g. `/usr/bin/time -v`:
//!
//! `cargo run --release -p idio-sim --example memory -- RUNS THREADS [T_MAX]`
//!
//! With RUNS = 0 it only loads the maze (the baseline).

use std::process::ExitCode;
use std::sync::Arc;

use idio_core::{Paratope, System};
use idio_sim::{Maze, RunSpec, SimParams, run_batch};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parse = |i: usize, d: f64| args.get(i).and_then(|s| s.parse::<f64>().ok()).unwrap_or(d);
    let (runs, threads, t_max) = (parse(0, 10_000.0) as u64, parse(1, 2.0) as usize, parse(2, 1200.0));
    let maze = match Maze::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../mazes/m1.toml")) {
        Ok(m) => Arc::new(m),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (d1, d2) = match (Paratope::builtin("D1"), Paratope::builtin("D2")) {
        (Ok(a), Ok(b)) => (a, b),
        _ => return ExitCode::FAILURE,
    };
    let systems = [System::Id, System::R8, System::R1, System::Rl];
    let specs: Vec<RunSpec> = (0..runs)
        .map(|k| {
            let p = if k % 2 == 0 { d1.clone() } else { d2.clone() };
            let mut s = RunSpec::new(Arc::clone(&maze), systems[(k % 4) as usize], p, k);
            s.sim = SimParams { t_max, ..SimParams::default() };
            s
        })
        .collect();
    let out = run_batch(&specs, threads);
    let done = out.iter().filter(|r| r.as_ref().is_ok_and(|o| o.summary.completed)).count();
    let errors = out.iter().filter(|r| r.is_err()).count();
    println!("{{\"runs\":{runs},\"completed\":{done},\"errors\":{errors}}}");
    ExitCode::SUCCESS
}
