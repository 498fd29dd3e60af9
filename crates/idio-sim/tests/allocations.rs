//! A summary-only run allocates nothing per step: its allocations (the simulation's setup,
//! the controller, the summary) do not grow with its length. A Stage world's macro instances
//! share their macro's properties: what an import holds grows with its text, not with the
//! copies its macros would make.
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

#[test]
fn macro_instances_share_their_macros_properties() {
    // 12,000 values in a macro, 1,500 instances: 18,000,000 values in the world (within the
    // parser's budget), 430 MB as copies, from 33 KB of text.
    let text = format!("define m model ( big [{}] )\n{}", "1 ".repeat(12_000), "m ( )\n".repeat(1500));
    let tmp = tempfile::Builder::new().prefix("idiorust-alloc-").tempdir().unwrap();
    let dir = tmp.path();
    let path = dir.join("shared.world");
    std::fs::write(&path, &text).unwrap();
    let mut values = 0;
    let info = allocation_counter::measure(|| {
        let doc =
            idio_sim::maze::stage::syntax::parse(&mut idio_sim::maze::stage::syntax::Disk, &path, text.as_bytes())
                .unwrap();
        values = doc.entities.iter().filter_map(|e| e.prop("big")).map(|p| p.values.len()).sum::<usize>();
    });
    assert_eq!(values, 18_000_000);
    assert!(info.bytes_max < 40 << 20, "{} bytes at the peak for {} bytes of text", info.bytes_max, text.len());
}
