//! Runs a system over a range of seeds in one maze (first half of the seeds from one
//! paratope, second half from another, as in the paper) and prints completion, median T
//! and mean sigma: a quick look at a maze's course scale.
//!
//! `cargo run --release -p idio-sim --example course -- MAZE SYSTEM D1 D2 FIRST_SEED COUNT [THREADS]`

use std::process::ExitCode;
use std::sync::Arc;

use idio_core::{Paratope, System};
use idio_sim::{Maze, RunSpec, run_batch};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 6 {
        eprintln!("usage: course MAZE SYSTEM PARATOPE_A PARATOPE_B FIRST_SEED COUNT [THREADS]");
        return ExitCode::from(2);
    }
    match go(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn go(args: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let maze = Arc::new(Maze::load(&args[0])?);
    let system: System = args[1].parse()?;
    let (a, b) = (Paratope::from_name_or_path(&args[2])?, Paratope::from_name_or_path(&args[3])?);
    let first: u64 = args[4].parse()?;
    let count: u64 = args[5].parse()?;
    let threads: usize = args.get(6).map(|t| t.parse()).transpose()?.unwrap_or(2);
    let specs: Vec<RunSpec> = (0..count)
        .map(|k| {
            let p = if k < count.div_ceil(2) { a.clone() } else { b.clone() };
            RunSpec::new(Arc::clone(&maze), system, p, first + k)
        })
        .collect();
    let mut t = Vec::new();
    let (mut done, mut sigma, mut mu, mut seen) = (0, 0.0, 0.0, 0.0);
    for r in run_batch(&specs, threads) {
        let s = r?.summary;
        done += s.completed as usize;
        sigma += s.sigma as f64;
        mu += s.mu_rate;
        seen += s.marker_visible_share;
        t.push(s.t);
    }
    let n = t.len() as f64;
    let mut sorted = t.clone();
    sorted.sort_by(f64::total_cmp);
    let median = if sorted.len() % 2 == 1 {
        sorted[sorted.len() / 2]
    } else {
        0.5 * (sorted[sorted.len() / 2 - 1] + sorted[sorted.len() / 2])
    };
    println!(
        "{{\"maze\":\"{}\",\"system\":\"{}\",\"runs\":{},\"completed\":{},\"median_T\":{:.1},\"mean_T\":{:.1},\"mean_sigma\":{:.1},\"mean_mu\":{:.3},\"marker_visible\":{:.3}}}",
        maze.name,
        system.name(),
        t.len(),
        done,
        median,
        t.iter().sum::<f64>() / n,
        sigma / n,
        mu / n,
        seen / n
    );
    Ok(())
}
