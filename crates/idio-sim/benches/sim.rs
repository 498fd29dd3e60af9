//! The simulator's speed targets (release build, one core unless stated):
//! - `sensor_update/m1`: one full sensor update (361 laser rays, 8 sonars, camera) in M1,
//!   <= 30 us;
//! - `sensor_update/open20` vs `sensor_update/open240`: the second at most twice the first;
//! - `paper_run/m1_id_d1`: a paper run (I_D, M1, D1) >= 5,000 x real time (the bench prints
//!   the simulated seconds of the run: divide by the time per iteration);
//!   `paper_run/open20_id_d1_1200s` is a run that lasts the whole 1200 s;
//! - `open20_step`: the `bench-open20` scenario step (181-beam laser cast afresh each 0.1 s),
//!   >= 50,000 steps/s (<= 20 us);
//! - `batch24/threads_1` vs `batch24/threads_2`: 24 paper runs, 2 threads >= 1.8 x faster.
//!
//! `cargo bench -p idio-sim --bench sim`

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use idio_core::rng::{Stream, stream_rng, uniform01};
use idio_core::{Paratope, System};
use idio_sim::{Maze, RobotPose, RunSpec, SimParams, Simulation, run, run_batch, scenario};

fn maze(name: &str) -> Arc<Maze> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mazes").join(name);
    Arc::new(Maze::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

/// Seeded poses where the robot fits, anywhere in the bounds.
fn free_poses(m: &Maze, n: usize) -> Vec<RobotPose> {
    let mut rng = stream_rng(2024, Stream::StartPose);
    let b = m.bounds;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let p = RobotPose::new(
            b.min[0] + uniform01(&mut rng) * (b.max[0] - b.min[0]),
            b.min[1] + uniform01(&mut rng) * (b.max[1] - b.min[1]),
            std::f64::consts::TAU * uniform01(&mut rng),
        );
        if m.world().footprint_clear(&p) {
            out.push(p);
        }
    }
    out
}

fn sensor_update(c: &mut Criterion) {
    sensor_group(c, "sensor_update", SimParams::default());
    sensor_group(c, "sensor_update_noiseless", SimParams::exact());
}

fn sensor_group(c: &mut Criterion, name: &str, params: SimParams) {
    let mut g = c.benchmark_group(name);
    for (label, file) in [("m1", "m1.toml"), ("open20", "bench-open20.toml"), ("open240", "bench-open240.toml")] {
        let m = maze(file);
        let poses = free_poses(&m, 256);
        let mut sim = Simulation::new(Arc::clone(&m), params, 1).unwrap_or_else(|e| panic!("{e}"));
        let mut k = 0;
        g.bench_function(label, |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                let _ = sim.place(poses[k]);
                black_box(sim.sense().map(|s| s.laser.z_av).unwrap_or(0.0))
            })
        });
    }
    g.finish();
}

fn paper_spec(m: &Arc<Maze>, seed: u64) -> RunSpec {
    let p = Paratope::builtin(if seed % 2 == 1 { "D1" } else { "D2" }).unwrap_or_else(|e| panic!("{e}"));
    RunSpec::new(Arc::clone(m), System::Id, p, seed)
}

fn paper_run(c: &mut Criterion) {
    let m = maze("m1.toml");
    let spec = paper_spec(&m, 1);
    let t = run(&spec).map(|o| o.summary.t).unwrap_or(f64::NAN);
    eprintln!("paper_run/m1_id_d1: the run simulates {t} s (x real time = {t} s / time per iteration)");
    // A full-length run: bench-open20 has no doors, so I_D drives for all of T_max = 1200 s.
    let open = paper_spec(&maze("bench-open20.toml"), 1);
    let mut g = c.benchmark_group("paper_run");
    g.sample_size(30);
    g.bench_function("m1_id_d1", |b| b.iter(|| black_box(run(&spec).map(|o| o.summary.t).unwrap_or(0.0))));
    g.bench_function("open20_id_d1_1200s", |b| b.iter(|| black_box(run(&open).map(|o| o.summary.t).unwrap_or(0.0))));
    g.finish();
}

fn open20_step(c: &mut Criterion) {
    let mut sim = scenario::open20(maze("bench-open20.toml")).unwrap_or_else(|e| panic!("{e}"));
    c.bench_function("open20_step", |b| b.iter(|| black_box(scenario::step(&mut sim).unwrap_or(0.0))));
}

fn batch24(c: &mut Criterion) {
    let m = maze("m1.toml");
    let specs: Vec<RunSpec> = (1..=24).map(|s| paper_spec(&m, s)).collect();
    let simulated: f64 = run_batch(&specs, 1).iter().filter_map(|r| r.as_ref().ok()).map(|o| o.summary.t).sum();
    eprintln!("batch24: the 24 runs simulate {simulated} s in all");
    let mut g = c.benchmark_group("batch24");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(30));
    for threads in [1, 2] {
        g.bench_function(format!("threads_{threads}"), |b| b.iter(|| black_box(run_batch(&specs, threads).len())));
    }
    g.finish();
}

criterion_group!(benches, sensor_update, paper_run, open20_step, batch24);
criterion_main!(benches);
