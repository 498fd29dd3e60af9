//! The long-lived worker pools (one per thread count, shared by batches and vector
//! environments) and the fork guard: everything that keeps threads across calls lives here.
//!
//! `fork` copies the memory of a process but only its calling thread: a child inherits the
//! pools without their workers, and a job handed to one would wait forever. So whatever
//! stands for threads is held in a [`ProcessLocal`], which knows the process that made it.
//! A forked child finds the pools it inherited foreign: it leaves them alone (leaked, never
//! dropped: dropping a pool signals its workers, and waking a worker that does not exist
//! could wait on a lock a vanished thread held) and builds its own on first use. Which pool
//! runs a job changes none of its bits, so a child's results are the parent's. A process is
//! told by its pid, one `getpid` per batch or vector step: a child's differs from its living
//! parent's.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex, PoisonError, TryLockError};

/// A value that belongs to the process that made it. In a process forked after it was made,
/// it is out of reach ([`ProcessLocal::get`] is `None`) and dropping it leaks it: its
/// destructor would wait for or signal threads that stayed in the parent.
#[derive(Debug)]
pub struct ProcessLocal<T> {
    pid: u32,
    value: Option<T>,
}

impl<T> ProcessLocal<T> {
    /// `value`, belonging to this process.
    pub fn new(value: T) -> ProcessLocal<T> {
        ProcessLocal { pid: std::process::id(), value: Some(value) }
    }

    /// Whether this process forked from the one that made the value.
    pub fn is_inherited(&self) -> bool {
        self.pid != std::process::id()
    }

    /// The value, or `None` in a process forked after it was made.
    pub fn get(&self) -> Option<&T> {
        if self.is_inherited() { None } else { self.value.as_ref() }
    }

    /// The value, or `None` in a process forked after it was made.
    pub fn get_mut(&mut self) -> Option<&mut T> {
        if self.is_inherited() { None } else { self.value.as_mut() }
    }
}

impl<T> Drop for ProcessLocal<T> {
    fn drop(&mut self) {
        if self.is_inherited() {
            std::mem::forget(self.value.take());
        }
    }
}

/// The shared pools of one process, by thread count.
struct Pools {
    pid: u32,
    by_threads: BTreeMap<usize, ProcessLocal<Arc<rayon::ThreadPool>>>,
}

static POOLS: Mutex<Pools> = Mutex::new(Pools { pid: 0, by_threads: BTreeMap::new() });

/// The process whose pools [`POOLS`] holds (its `pid`, readable while the lock is held).
static POOLS_PID: AtomicU32 = AtomicU32::new(0);

/// The shared pool of `threads` threads, built on first use in this process; `None` when the
/// system gives no threads.
pub(crate) fn pool(threads: usize) -> Option<Arc<rayon::ThreadPool>> {
    let me = std::process::id();
    let mut pools = match POOLS.try_lock() {
        Ok(pools) => pools,
        Err(TryLockError::Poisoned(poisoned)) => poisoned.into_inner(),
        // Another thread of this process is looking a pool up (or building one).
        Err(TryLockError::WouldBlock) if POOLS_PID.load(Ordering::Acquire) == me => {
            POOLS.lock().unwrap_or_else(PoisonError::into_inner)
        }
        // Held by a thread of the parent, which will never let go (or by another thread of
        // this process taking the pools over, after a fork or at the very first use): a pool
        // of the caller's own, dropped when it is done with it.
        Err(TryLockError::WouldBlock) => return build(threads),
    };
    if pools.pid != me {
        // Forked since the pools were built: theirs are the parent's (dropping them leaks them).
        pools.by_threads.clear();
        pools.pid = me;
        POOLS_PID.store(me, Ordering::Release);
    }
    if let Some(pool) = pools.by_threads.get(&threads).and_then(ProcessLocal::get) {
        return Some(Arc::clone(pool));
    }
    let built = build(threads)?;
    pools.by_threads.insert(threads, ProcessLocal::new(Arc::clone(&built)));
    Some(built)
}

fn build(threads: usize) -> Option<Arc<rayon::ThreadPool>> {
    // rayon's workers reclaim their deques through crossbeam-epoch's collector, which is made
    // on first use: a fork while a new worker made it would leave a child's workers waiting
    // for ever. Made here, by the caller, before any worker of this process exists, no fork
    // can catch it half made (the same rule as idio-core's constant ziggurat tables).
    drop(crossbeam_epoch::pin());
    let built = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("idio-sim-run-{i}"))
        .build()
        .ok()?;
    Some(Arc::new(built))
}

/// The thread count that 0 stands for: one per core.
pub(crate) fn thread_count(threads: usize) -> usize {
    if threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { threads }
}

/// A shared pool kept by a long-lived value (a vector environment): in a process forked
/// since, [`KeptPool::current`] trades the parent's pool for this process's own.
#[derive(Debug)]
pub(crate) struct KeptPool {
    threads: usize,
    pool: Option<ProcessLocal<Arc<rayon::ThreadPool>>>,
}

impl KeptPool {
    /// The shared pool of `threads` threads.
    pub(crate) fn new(threads: usize) -> KeptPool {
        KeptPool { threads, pool: pool(threads).map(ProcessLocal::new) }
    }

    /// The pool to run on, `None` when the system gives no threads.
    pub(crate) fn current(&mut self) -> Option<&rayon::ThreadPool> {
        if self.pool.as_ref().is_some_and(ProcessLocal::is_inherited) {
            self.pool = pool(self.threads).map(ProcessLocal::new);
        }
        self.pool.as_ref().and_then(ProcessLocal::get).map(|pool| &**pool)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_of_another_process_is_out_of_reach_and_never_dropped() {
        let dropped = Arc::new(());
        let mut mine = ProcessLocal::new(Arc::clone(&dropped));
        assert!(!mine.is_inherited() && mine.get().is_some() && mine.get_mut().is_some());
        drop(mine);
        assert_eq!(Arc::strong_count(&dropped), 1);
        // What a forked child sees: a value made by another pid.
        let mut theirs = ProcessLocal { pid: std::process::id().wrapping_add(1), value: Some(Arc::clone(&dropped)) };
        assert!(theirs.is_inherited() && theirs.get().is_none() && theirs.get_mut().is_none());
        drop(theirs);
        assert_eq!(Arc::strong_count(&dropped), 2, "leaked, not dropped");
    }

    #[test]
    fn pools_are_shared_per_thread_count() {
        let a = pool(2).expect("a pool");
        assert!(Arc::ptr_eq(&a, &pool(2).expect("a pool")));
        assert_eq!(a.current_num_threads(), 2);
        let mut kept = KeptPool::new(2);
        assert!(std::ptr::eq(kept.current().expect("a pool"), &*a));
    }

    #[test]
    fn pools_locked_by_a_thread_of_another_process_are_not_waited_for() {
        let shared = pool(3).expect("a pool");
        let held = POOLS.lock().unwrap_or_else(PoisonError::into_inner);
        // What a child sees when a thread of its parent held the lock at the fork.
        let mine = POOLS_PID.swap(std::process::id().wrapping_add(1), Ordering::AcqRel);
        let own = std::thread::scope(|s| s.spawn(|| pool(3)).join()).expect("no panic").expect("a pool");
        POOLS_PID.store(mine, Ordering::Release);
        drop(held);
        assert!(!Arc::ptr_eq(&own, &shared), "a pool of its own");
        assert_eq!(own.current_num_threads(), 3);
        assert!(Arc::ptr_eq(&pool(3).expect("a pool"), &shared));
    }
}
