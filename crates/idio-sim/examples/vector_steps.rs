//! The vector environment's step in Rust alone: microseconds per step of `ROBOTS` robots on
//! 1 thread and on `THREADS`, `STEPS` steps `REPEATS` times over, the caller busy for `GAP`
//! us between steps (as an agent or a Python wrapper is); prints one JSON line with each
//! count's mean undisturbed step (each step's fastest repeat: the same robots, seeds and
//! actions each time), its median step, and the ratio of the undisturbed steps.
//! `cargo run --release -p idio-sim --example vector_steps -- [ROBOTS] [THREADS] [STEPS] [REPEATS] [GAP]`

use std::sync::Arc;
use std::time::Instant;

use idio_sim::vector::VectorBuffers;
use idio_sim::{Actions, EnvConfig, VectorEnv};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |k: usize, default: usize| std::env::args().nth(k).map_or(Ok(default), |s| s.parse());
    let (n, threads, steps, repeats, gap_us) = (arg(1, 64)?, arg(2, 2)?, arg(3, 300)?, arg(4, 5)?, arg(5, 10)?);
    let maze = Arc::new(idio_sim::builtin::load("m1")?);
    let config = EnvConfig::default();
    let seeds: Vec<u64> = (0..n as u64).collect();
    let counts = [1, threads];
    // Step k of every repeat is the same work (the same seeds and actions), so its fastest
    // time over the repeats is the step undisturbed by other work on the machine.
    let mut fastest = vec![vec![f64::INFINITY; steps]; counts.len()];
    let mut all: Vec<Vec<f64>> = counts.iter().map(|_| Vec::new()).collect();
    for _ in 0..repeats {
        let mut times: Vec<Vec<f64>> = counts.iter().map(|_| Vec::with_capacity(steps)).collect();
        for (&t, times) in counts.iter().zip(&mut times) {
            let mut v = VectorEnv::new(Arc::clone(&maze), config, &seeds, t)?;
            let mut b = VectorBuffers::new(n, &config);
            for k in 0..steps {
                let actions = vec![(k % 16) as i64; n];
                let start = Instant::now();
                v.step(Actions::Antibodies(&actions), &seeds, b.out())?;
                times.push(1e6 * start.elapsed().as_secs_f64());
                // The caller's own work between steps (an agent, a Python wrapper).
                let gap = Instant::now();
                while gap.elapsed().as_secs_f64() * 1e6 < gap_us as f64 {
                    std::hint::spin_loop();
                }
            }
        }
        for ((f, a), t) in fastest.iter_mut().zip(&mut all).zip(times) {
            for (f, us) in f.iter_mut().zip(&t) {
                *f = f.min(*us);
            }
            a.extend(t);
        }
    }
    let mut parts = Vec::new();
    let sums: Vec<f64> = fastest.iter().map(|f| f.iter().sum::<f64>() / steps as f64).collect();
    for ((t, times), sum) in counts.iter().zip(&mut all).zip(&sums) {
        times.sort_by(f64::total_cmp);
        parts.push(format!(
            "\"threads_{t}\":{{\"undisturbed_us\":{sum:.1},\"median_us\":{:.1}}}",
            times[times.len() / 2]
        ));
    }
    println!(
        "{{\"robots\":{n},\"steps\":{steps},\"repeats\":{repeats},{},\"speedup\":{:.2}}}",
        parts.join(","),
        sums[0] / sums[1]
    );
    Ok(())
}
