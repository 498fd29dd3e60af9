//! The sensing targets side by side, the fan kernel and parry's tree walk per ray in the same
//! process, as one JSON line (read by `benchmarks/sensing_speed.py`):
//! the full sensor update (noise on) in M1, bench-open20 and bench-open240; the bench-open20
//! scenario's steps per second; a paper run (I_D, M1, D1) as a multiple of real time.
//!
//! `cargo run --release -p idio-sim --example sensing -- [REPEATS] [ONLY [N]]`: each figure is
//! the best of REPEATS (default 5) short timings, the two casters alternating; ONLY
//! (`sense-m1`, `sense-open20`, `sense-open240`, `open20`, `paper`) runs that one part, N
//! calls a timing, with the fan kernel for a profiler (an instruction counter wants a small
//! N); `sense` prints the sensor updates alone, with both casters; `parts` splits the
//! fan kernel's update into the laser's cast, the noise and the rest; `laser` (or `laser-m1`,
//! `laser-open20`, `laser-open240`) the laser alone without noise: at a new pose each scan,
//! at each pose several times in a row (what a scan costs once the processor's branch
//! predictors have seen it), both again with the cache swept between scans (what it costs
//! once its data are out of the L1 cache), and placing alone.

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use idio_core::{Paratope, System};
use idio_sim::{Maze, RayCaster, RobotPose, RunSpec, SimParams, Simulation, run_with, scenario};

fn maze(name: &str) -> Arc<Maze> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mazes").join(name);
    Arc::new(Maze::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

/// Seconds per call of `f`, the best of `repeats` timings of `n` calls.
fn best_of(repeats: usize, n: usize, mut f: impl FnMut()) -> f64 {
    (0..repeats)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..n {
                f();
            }
            start.elapsed().as_secs_f64() / n as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Scans in a row at each pose of the "warm" laser timing: after the first, the processor
/// has seen the same scan (its branches, its data) just before.
const WARM: usize = 8;

/// Bytes the cache sweep writes (one store a line): more than the L1 data cache holds.
const SWEEP_BYTES: usize = 64 * 1024;

/// Writes one word a cache line over `sweep`.
fn sweep_cache(sweep: &mut [u64]) {
    for (i, v) in sweep.iter_mut().enumerate().step_by(8) {
        *v = v.wrapping_add(i as u64);
    }
    black_box(&*sweep);
}

/// Seconds per laser scan (placing included, and the sweep) at `poses` in turn, each
/// `in_a_row` times, with the cache swept before each scan when `sweep` is not empty.
fn laser_time(
    sim: &mut Simulation,
    poses: &[RobotPose],
    repeats: usize,
    n: usize,
    in_a_row: usize,
    sweep: &mut [u64],
) -> f64 {
    let mut j = 0;
    best_of(repeats, n, || {
        j += 1;
        if !sweep.is_empty() {
            sweep_cache(sweep);
        }
        let _ = sim.place(poses[(j / in_a_row) % poses.len()]);
        black_box(sim.scan_laser()[0]);
    })
}

fn sense_time(m: &Arc<Maze>, caster: RayCaster, repeats: usize, n: usize) -> f64 {
    sense_time_with(m, SimParams::default(), caster, repeats, n)
}

fn sense_time_with(m: &Arc<Maze>, params: SimParams, caster: RayCaster, repeats: usize, n: usize) -> f64 {
    let poses = scenario::free_poses(m, 256);
    let mut sim = Simulation::new(Arc::clone(m), params, 1).unwrap_or_else(|e| panic!("{e}"));
    sim.set_ray_caster(caster);
    let mut k = 0;
    best_of(repeats, n, || {
        k = (k + 1) % poses.len();
        let _ = sim.place(poses[k]);
        black_box(sim.sense().map(|s| s.laser.z_av).unwrap_or(0.0));
    })
}

fn open20_time(m: &Arc<Maze>, caster: RayCaster, repeats: usize, n: usize) -> f64 {
    let mut sim = scenario::open20(Arc::clone(m)).unwrap_or_else(|e| panic!("{e}"));
    sim.set_ray_caster(caster);
    best_of(repeats, n, || {
        black_box(scenario::step(&mut sim).unwrap_or(0.0));
    })
}

fn paper_spec(m: &Arc<Maze>) -> RunSpec {
    RunSpec::new(Arc::clone(m), System::Id, Paratope::builtin("D1").unwrap_or_else(|e| panic!("{e}")), 1)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let repeats: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(5);
    let only = args.get(2).map(String::as_str);
    let calls = |default: usize| args.get(3).and_then(|a| a.parse().ok()).unwrap_or(default);
    let (m1, open20, open240) = (maze("m1.toml"), maze("bench-open20.toml"), maze("bench-open240.toml"));
    let spec = paper_spec(&m1);
    match only {
        Some("sense-m1") => return println!("{}", sense_time(&m1, RayCaster::Fan, repeats, calls(200_000))),
        Some("sense-open20") => return println!("{}", sense_time(&open20, RayCaster::Fan, repeats, calls(200_000))),
        Some("sense-open240") => return println!("{}", sense_time(&open240, RayCaster::Fan, repeats, calls(100_000))),
        Some("open20") => return println!("{}", open20_time(&open20, RayCaster::Fan, repeats, calls(500_000))),
        Some(part) if part.starts_with("laser") => {
            for (name, m) in [("m1", &m1), ("open20", &open20), ("open240", &open240)] {
                if part != "laser" && part != format!("laser-{name}") {
                    continue;
                }
                let poses = scenario::free_poses(m, 256);
                let params = SimParams { laser_noise: 0.0, ..SimParams::default() };
                let mut sim = Simulation::new(Arc::clone(m), params, 1).unwrap_or_else(|e| panic!("{e}"));
                let n = calls(2000);
                let mut sweep = vec![0u64; SWEEP_BYTES / 8];
                let cold = laser_time(&mut sim, &poses, repeats, n, 1, &mut []);
                let warm = laser_time(&mut sim, &poses, repeats, n, 8, &mut []);
                let cold_swept = laser_time(&mut sim, &poses, repeats, n, 1, &mut sweep);
                let warm_swept = laser_time(&mut sim, &poses, repeats, n, 8, &mut sweep);
                let mut k = 0;
                let t2 = best_of(repeats, n, || {
                    k = (k + 1) % poses.len();
                    let _ = black_box(sim.place(poses[k]));
                });
                let us = |t: f64| t * 1e6;
                println!(
                    "{name}: laser alone, no noise: at a new pose {:.2} us, at each pose {WARM} times in a row \
                     {:.2} us (gap {:.2}); with the cache swept before each scan {:.2} and {:.2} us (gap {:.2}); \
                     place alone {:.2} us",
                    us(cold),
                    us(warm),
                    us(cold - warm),
                    us(cold_swept),
                    us(warm_swept),
                    us(cold_swept - warm_swept),
                    us(t2)
                );
            }
            return;
        }
        Some("sense") => {
            for (name, m) in [("m1", &m1), ("open20", &open20), ("open240", &open240)] {
                let (f, p) =
                    (sense_time(m, RayCaster::Fan, repeats, 1_000), sense_time(m, RayCaster::Parry, repeats, 1_000));
                println!("{name}: fan {:.2} us, parry {:.2} us", f * 1e6, p * 1e6);
            }
            return;
        }
        Some("parts") => {
            for (name, m) in [("m1", &m1), ("open20", &open20), ("open240", &open240)] {
                let noisy = sense_time(m, RayCaster::Fan, repeats, 2_000);
                let quiet = sense_time_with(m, SimParams::exact(), RayCaster::Fan, repeats, 2_000);
                let poses = scenario::free_poses(m, 256);
                let params = SimParams { laser_noise: 0.0, ..SimParams::default() };
                let mut sim = Simulation::new(Arc::clone(m), params, 1).unwrap_or_else(|e| panic!("{e}"));
                let laser = laser_time(&mut sim, &poses, repeats, 2_000, 1, &mut []);
                let us = |t: f64| t * 1e6;
                println!(
                    "{name}: update {:.2} us = the laser's cast {:.2} + the noise {:.2} + the rest (sonars, camera, \
                     summaries) {:.2}",
                    us(noisy),
                    us(laser),
                    us(noisy - quiet),
                    us(quiet - laser)
                );
            }
            return;
        }
        Some("paper") => {
            return println!("{}", best_of(repeats, calls(50), || drop(black_box(run_with(&spec, RayCaster::Fan)))));
        }
        _ => {}
    }
    let simulated = run_with(&spec, RayCaster::Fan).map(|o| o.summary.t).unwrap_or(f64::NAN);
    // The two casters alternate in short timings, so both see the same load of a shared
    // machine; each keeps its best.
    let mut best = [[f64::INFINITY; 5]; 2];
    let mut sims: Vec<Vec<(Simulation, Vec<RobotPose>)>> = Vec::new();
    let mut steppers: Vec<Simulation> = Vec::new();
    for caster in [RayCaster::Fan, RayCaster::Parry] {
        let mut row = Vec::new();
        for m in [&m1, &open20, &open240] {
            let mut sim = Simulation::new(Arc::clone(m), SimParams::default(), 1).unwrap_or_else(|e| panic!("{e}"));
            sim.set_ray_caster(caster);
            row.push((sim, scenario::free_poses(m, 256)));
        }
        sims.push(row);
        let mut step = scenario::open20(Arc::clone(&open20)).unwrap_or_else(|e| panic!("{e}"));
        step.set_ray_caster(caster);
        steppers.push(step);
    }
    for _ in 0..repeats {
        for (c, caster) in [RayCaster::Fan, RayCaster::Parry].into_iter().enumerate() {
            for (j, (sim, poses)) in sims[c].iter_mut().enumerate() {
                let mut k = 0;
                let t = best_of(1, 500, || {
                    k = (k + 1) % poses.len();
                    let _ = sim.place(poses[k]);
                    black_box(sim.sense().map(|s| s.laser.z_av).unwrap_or(0.0));
                });
                best[c][j] = best[c][j].min(t);
            }
            let stepper = &mut steppers[c];
            best[c][3] = best[c][3].min(best_of(1, 2_000, || {
                black_box(scenario::step(stepper).unwrap_or(0.0));
            }));
            best[c][4] = best[c][4].min(best_of(1, 1, || drop(black_box(run_with(&spec, caster)))));
        }
    }
    let mut fields = Vec::new();
    for (label, b) in ["fan", "parry"].iter().zip(best) {
        fields.push(format!(
            "\"{label}\":{{\"sense_m1_us\":{:.3},\"sense_open20_us\":{:.3},\"sense_open240_us\":{:.3},\
             \"open20_steps_per_s\":{:.0},\"paper_run_ms\":{:.3},\"paper_x_real_time\":{:.0}}}",
            b[0] * 1e6,
            b[1] * 1e6,
            b[2] * 1e6,
            1.0 / b[3],
            b[4] * 1e3,
            simulated / b[4]
        ));
    }
    println!("{{\"paper_run_simulated_s\":{simulated},{}}}", fields.join(","));
}
