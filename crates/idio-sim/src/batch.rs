//! Many runs in parallel: rayon on a pool of its own, results in input order.
//!
//! Every run is a pure function of its spec (its own world clone, its own seeded streams),
//! so a batch gives the same bits on any number of threads as one run after another.

use rayon::prelude::*;

use crate::episode::{RunOutput, RunSpec, run};
use crate::error::SimError;

/// Runs every spec on `threads` threads (0 means one per core) and returns the results in
/// the order of `specs`.
pub fn run_batch(specs: &[RunSpec], threads: usize) -> Vec<Result<RunOutput, SimError>> {
    if threads == 1 || specs.len() <= 1 {
        return specs.iter().map(run).collect();
    }
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(|| specs.par_iter().with_max_len(1).map(run).collect()),
        // No threads to be had: the same results, one after another.
        Err(_) => specs.iter().map(run).collect(),
    }
}
