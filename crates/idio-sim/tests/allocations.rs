//! A summary-only run allocates nothing per step: its allocations (the simulation's setup,
//! the controller, the summary) do not grow with its length.
//!
//! Needs the counting allocator: `cargo test -p idio-sim --features count-allocations --test allocations`
//! (`make test` runs it).
#![cfg(feature = "count-allocations")]
#![allow(clippy::unwrap_used)]

mod common;

use idio_core::{Paratope, System};
use idio_sim::{RunSpec, run};

fn allocations(maze: &str, system: System, t_max: f64) -> (u64, u32) {
    let mut spec = RunSpec::new(common::load(maze), system, Paratope::builtin("D1").unwrap(), 7);
    spec.sim.t_max = t_max;
    let mut iterations = 0;
    let info = allocation_counter::measure(|| {
        iterations = run(&spec).unwrap().summary.iterations;
    });
    (info.count_total, iterations)
}

#[test]
fn summary_only_runs_allocate_nothing_per_step() {
    // bench-open240: the fan kernel casts through its grid of cells.
    let runs = [System::Id, System::R8, System::Rl].map(|s| ("bench-open20.toml", s));
    for (maze, system) in runs.into_iter().chain([("bench-open240.toml", System::Id)]) {
        let (short, n_short) = allocations(maze, system, 50.0);
        let (long, n_long) = allocations(maze, system, 1000.0);
        assert!(n_long >= 10 * n_short, "{n_short} vs {n_long} iterations");
        assert!(short > 0, "the counter saw no allocation at all");
        assert_eq!(short, long, "{system}: {short} allocations in {n_short} iterations, {long} in {n_long}");
    }
}
