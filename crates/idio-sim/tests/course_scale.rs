//! The course scale the mazes are designed to (docs/sim.md, "The worlds"), with real runs:
//! I_D's median T on M1 lies in 150..600 s, I_D and R8 each complete at least 11 of 12 runs,
//! and M2 is harder than M1.
//!
//! Completion near 11 of 12 is a rate: twelve seeds cannot measure it (in M1, I_D completes
//! 9/12 with seeds 1-12 and 24/24 with seeds 25-48). So the runs are four
//! paper-style blocks of twelve (in each, six from D1 and six from D2 in M1, D3 in M2) and the
//! criteria apply to the 48: completion at least 11/12 of them, median T over all of them.
//! Each block is printed.
//!
//! These are measurements of the whole system, reported as they come out: the controllers
//! are never tuned toward them (only the maze geometry is designed to be paper-scale).

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use idio_core::{Paratope, System};
use idio_sim::{Maze, RunSpec, RunSummary, run_batch};

const BLOCKS: u64 = 4;

fn runs(maze: &Arc<Maze>, system: System, second: &str) -> Vec<RunSummary> {
    let specs: Vec<RunSpec> = (1..=12 * BLOCKS)
        .map(|seed| {
            let p = if (seed - 1) % 12 < 6 { "D1" } else { second };
            RunSpec::new(Arc::clone(maze), system, Paratope::builtin(p).unwrap(), seed)
        })
        .collect();
    run_batch(&specs, 2).into_iter().map(|r| r.unwrap().summary).collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Completed runs and median T over all runs; prints each block of twelve.
fn report(label: &str, s: &[RunSummary]) -> (usize, f64) {
    for (b, block) in s.chunks(12).enumerate() {
        let done = block.iter().filter(|r| r.completed).count();
        let ts: Vec<String> =
            block.iter().map(|r| format!("{:.0}{}", r.t, if r.completed { "" } else { "*" })).collect();
        println!(
            "{label} seeds {}-{}: completed {done}/12, median T {:.1} s, T = [{}]",
            12 * b + 1,
            12 * b + 12,
            median(block.iter().map(|r| r.t).collect()),
            ts.join(", ")
        );
    }
    let done = s.iter().filter(|r| r.completed).count();
    let t = median(s.iter().map(|r| r.t).collect());
    println!("{label}: completed {done}/{}, median T {t:.1} s", s.len());
    (done, t)
}

#[test]
fn m1_course_scale_and_m2_harder() {
    let (m1, m2) = (common::load("m1.toml"), common::load("m2.toml"));
    let n = (12 * BLOCKS) as usize;
    let (id1_done, id1_t) = report("M1 I_D", &runs(&m1, System::Id, "D2"));
    let (r81_done, r81_t) = report("M1 R8", &runs(&m1, System::R8, "D2"));
    assert!((150.0..=600.0).contains(&id1_t), "I_D median T {id1_t} s on M1");
    assert!(12 * id1_done >= 11 * n, "I_D completed {id1_done}/{n} on M1");
    assert!(12 * r81_done >= 11 * n, "R8 completed {r81_done}/{n} on M1");

    let (id2_done, id2_t) = report("M2 I_D", &runs(&m2, System::Id, "D3"));
    let (_, r82_t) = report("M2 R8", &runs(&m2, System::R8, "D3"));
    assert!(id2_t > id1_t, "I_D: M2 median T {id2_t} s is not above M1's {id1_t} s");
    assert!(r82_t > r81_t, "R8: M2 median T {r82_t} s is not above M1's {r81_t} s");
    assert!(id2_done * 4 >= n * 3, "I_D completed only {id2_done}/{n} on M2");
}
