//! Many runs in parallel on one long-lived pool, delivered as they finish.
//!
//! [`run_stream`] hands every spec to a rayon pool (one per thread count, built on first
//! use and kept for the life of the process; a forked child builds its own: [`crate::pool`])
//! and returns a [`RunStream`] that yields `(index, result)` in the order the runs finish.
//! [`run_batch`] is the same stream put back in input order. Every run is a pure function of
//! its spec (its own world clone, its own seeded streams), so the results are the same bits
//! on any number of threads as one run after another.

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::Duration;

use crate::episode::{RunOutput, RunSpec, run};
use crate::error::SimError;
use crate::pool::{ProcessLocal, pool, thread_count};

/// One finished run: its index in the specs, and its result (or the panic it raised).
type Finished = (usize, std::thread::Result<Result<RunOutput, SimError>>);

/// Runs in flight on the pool, delivered as each finishes. Dropping the stream cancels the
/// runs that have not started (the ones running finish and are discarded).
#[derive(Debug)]
pub struct RunStream {
    /// The runs' results arrive here from the pool of the process that started them.
    rx: ProcessLocal<Receiver<Finished>>,
    remaining: usize,
    cancelled: Arc<AtomicBool>,
}

/// What [`RunStream::next_timeout`] found.
// Returned by value once per run and matched at once: boxing the result would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Next {
    /// A run finished: its index in the specs and its result.
    Run(usize, Result<RunOutput, SimError>),
    /// Nothing finished within the timeout.
    Waiting,
    /// Every run has been delivered.
    Done,
}

impl RunStream {
    /// Runs not delivered yet.
    pub fn remaining(&self) -> usize {
        self.remaining
    }

    /// Whether this process forked after the stream started: its runs stay with the parent's
    /// pool, and [`RunStream::next_timeout`] and [`Iterator::next`] panic.
    pub fn is_inherited(&self) -> bool {
        self.rx.is_inherited()
    }

    fn rx(&self) -> &Receiver<Finished> {
        self.rx.get().expect("a RunStream is used in a process forked after it started: its runs stay in the parent")
    }

    /// The next run to finish, waiting at most `timeout` (so a caller can check for an
    /// interrupt between waits). A run that panicked re-raises its panic here.
    pub fn next_timeout(&mut self, timeout: Duration) -> Next {
        if self.remaining == 0 {
            return Next::Done;
        }
        match self.rx().recv_timeout(timeout) {
            Ok(finished) => self.deliver(finished),
            Err(RecvTimeoutError::Timeout) => Next::Waiting,
            // Every job holds a sender until it has sent: this needs a job lost by the pool.
            Err(RecvTimeoutError::Disconnected) => {
                self.remaining = 0;
                Next::Done
            }
        }
    }

    fn deliver(&mut self, (index, outcome): Finished) -> Next {
        self.remaining -= 1;
        match outcome {
            Ok(result) => Next::Run(index, result),
            Err(panic) => resume_unwind(panic),
        }
    }
}

impl Iterator for RunStream {
    type Item = (usize, Result<RunOutput, SimError>);

    /// The next run to finish (blocking).
    fn next(&mut self) -> Option<Self::Item> {
        if self.remaining == 0 {
            return None;
        }
        let finished = self.rx().recv().ok()?;
        match self.deliver(finished) {
            Next::Run(index, result) => Some((index, result)),
            Next::Waiting | Next::Done => None,
        }
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.remaining, Some(self.remaining))
    }
}

impl Drop for RunStream {
    fn drop(&mut self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }
}

fn job(index: usize, spec: RunSpec, tx: Sender<Finished>, cancelled: Arc<AtomicBool>) {
    if cancelled.load(Ordering::Relaxed) {
        return;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| run(&spec)));
    // A dropped stream no longer wants the result.
    let _ = tx.send((index, outcome));
}

/// Starts every spec on the pool of `threads` threads (0 means one per core) and returns the
/// stream of their results, in the order they finish. Runs start in input order.
pub fn run_stream(specs: Vec<RunSpec>, threads: usize) -> RunStream {
    let (tx, rx) = channel();
    let cancelled = Arc::new(AtomicBool::new(false));
    let stream = RunStream { rx: ProcessLocal::new(rx), remaining: specs.len(), cancelled: Arc::clone(&cancelled) };
    match pool(thread_count(threads)) {
        Some(pool) => {
            for (index, spec) in specs.into_iter().enumerate() {
                let (tx, cancelled) = (tx.clone(), Arc::clone(&cancelled));
                pool.spawn_fifo(move || job(index, spec, tx, cancelled));
            }
        }
        // No pool to be had: the same runs, one after another on a thread of their own.
        None => {
            let spawned = std::thread::Builder::new().name("idio-sim-run".into()).spawn({
                let (tx, cancelled) = (tx.clone(), Arc::clone(&cancelled));
                let specs = specs.clone();
                move || {
                    for (index, spec) in specs.into_iter().enumerate() {
                        job(index, spec, tx.clone(), Arc::clone(&cancelled));
                    }
                }
            });
            if spawned.is_err() {
                for (index, spec) in specs.into_iter().enumerate() {
                    job(index, spec, tx.clone(), Arc::clone(&cancelled));
                }
            }
        }
    }
    stream
}

/// Runs every spec on `threads` threads (0 means one per core) and returns the results in
/// the order of `specs`.
pub fn run_batch(specs: &[RunSpec], threads: usize) -> Vec<Result<RunOutput, SimError>> {
    if thread_count(threads) == 1 || specs.len() <= 1 {
        return specs.iter().map(run).collect();
    }
    let mut out: Vec<Option<Result<RunOutput, SimError>>> = specs.iter().map(|_| None).collect();
    for (index, result) in run_stream(specs.to_vec(), threads) {
        out[index] = Some(result);
    }
    // Every index is delivered exactly once; a lost one can only come from a lost job.
    out.into_iter().zip(specs).map(|(r, spec)| r.unwrap_or_else(|| run(spec))).collect()
}
