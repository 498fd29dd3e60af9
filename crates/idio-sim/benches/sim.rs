//! The simulator's speed targets (release build, one core unless stated). Each group with
//! a `_parry` twin runs the same work with the laser's and the camera's rays cast by parry's
//! tree walk per ray (the fan kernel's oracle, `RayCaster::Parry`), so the ratio of the two
//! holds on any machine:
//! - `sensor_update/m1`: one full sensor update (361 laser rays, 8 sonars, camera, noise) in
//!   M1, <= 6 us;
//! - `sensor_update/open20` vs `sensor_update/open240`: the second at most 1.5 times the first;
//! - `paper_run/m1_id_d1`: a paper run (I_D, M1, D1) >= 50,000 x real time (the bench prints
//!   the simulated seconds of the run: divide by the time per iteration);
//!   `paper_run/open20_id_d1_1200s` is a run that lasts the whole 1200 s;
//! - `open20_step`: the `bench-open20` scenario step (181-beam laser cast afresh each 0.1 s),
//!   >= 300,000 steps/s (<= 3.3 us);
//! - `batch24/threads_1` vs `batch24/threads_2`: 24 paper runs, 2 threads >= 1.8 x faster.
//!
//! `cargo bench -p idio-sim --bench sim`

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use idio_core::{Paratope, System};
use idio_sim::{Maze, RayCaster, RunSpec, SimParams, Simulation, run_batch, run_with, scenario};

fn maze(name: &str) -> Arc<Maze> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mazes").join(name);
    Arc::new(Maze::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

fn sensor_update(c: &mut Criterion) {
    sensor_group(c, "sensor_update", SimParams::default(), RayCaster::Fan);
    sensor_group(c, "sensor_update_parry", SimParams::default(), RayCaster::Parry);
    sensor_group(c, "sensor_update_noiseless", SimParams::exact(), RayCaster::Fan);
}

fn sensor_group(c: &mut Criterion, name: &str, params: SimParams, caster: RayCaster) {
    let mut g = c.benchmark_group(name);
    for (label, file) in [("m1", "m1.toml"), ("open20", "bench-open20.toml"), ("open240", "bench-open240.toml")] {
        let m = maze(file);
        let poses = scenario::free_poses(&m, 256);
        let mut sim = Simulation::new(Arc::clone(&m), params, 1).unwrap_or_else(|e| panic!("{e}"));
        sim.set_ray_caster(caster);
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
    let t = run_with(&spec, RayCaster::Fan).map(|o| o.summary.t).unwrap_or(f64::NAN);
    eprintln!("paper_run/m1_id_d1: the run simulates {t} s (x real time = {t} s / time per iteration)");
    // A full-length run: bench-open20 has no doors, so I_D drives for all of T_max = 1200 s.
    let open = paper_spec(&maze("bench-open20.toml"), 1);
    for (name, caster) in [("paper_run", RayCaster::Fan), ("paper_run_parry", RayCaster::Parry)] {
        let mut g = c.benchmark_group(name);
        g.sample_size(30);
        let time = |s: &RunSpec| black_box(run_with(s, caster).map(|o| o.summary.t).unwrap_or(0.0));
        g.bench_function("m1_id_d1", |b| b.iter(|| time(&spec)));
        g.bench_function("open20_id_d1_1200s", |b| b.iter(|| time(&open)));
        g.finish();
    }
}

fn open20_step(c: &mut Criterion) {
    for (name, caster) in [("open20_step", RayCaster::Fan), ("open20_step_parry", RayCaster::Parry)] {
        let mut sim = scenario::open20(maze("bench-open20.toml")).unwrap_or_else(|e| panic!("{e}"));
        sim.set_ray_caster(caster);
        c.bench_function(name, |b| b.iter(|| black_box(scenario::step(&mut sim).unwrap_or(0.0))));
    }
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
