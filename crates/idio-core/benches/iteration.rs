#![allow(clippy::unwrap_used)]
//! One control iteration (antigens, S1-S3, concentrations, selection, RL update) per system.

use criterion::{Criterion, criterion_group, criterion_main};
use idio_core::{Controller, ControllerConfig, LaserSummary, PAPER_SYSTEMS, Paratope, SensorSummary};
use std::hint::black_box;

fn summaries() -> Vec<SensorSummary> {
    // A varied cycle: open space, near objects, crowded, stalled, blocked, marker seen.
    let mut out = Vec::new();
    for k in 0..16 {
        let kf = k as f64;
        out.push(SensorSummary {
            laser: LaserSummary {
                z_min: 0.3 + 0.1 * kf,
                z_min_bearing: (kf * 23.0 - 90.0).to_radians(),
                z_av: 0.3 + 0.15 * kf,
                z_max: 8.0,
                z_max_bearing: 0.1 * kf - 0.8,
            },
            e_av: if k % 5 == 0 { 0.3 } else { 1.2 },
            distance_travelled: if k % 4 == 0 { 0.0 } else { 0.4 },
            forward_displacement: if k % 4 == 0 { 0.0 } else { 0.4 },
            markers: if k % 3 == 0 {
                vec![idio_core::MarkerObservation { bearing: 0.2, width: 0.1, range: 2.0 }]
            } else {
                vec![]
            },
            doors_passed: 0,
            position: [0.0, 0.0],
        });
    }
    out
}

fn iteration(c: &mut Criterion) {
    let stream = summaries();
    let mut group = c.benchmark_group("control_iteration");
    for system in PAPER_SYSTEMS {
        let mut ctl = Controller::new(ControllerConfig::new(system, Paratope::builtin("D1").unwrap()), 7).unwrap();
        let mut k = 0;
        group.bench_function(system.name(), |b| {
            b.iter(|| {
                k = (k + 1) % stream.len();
                black_box(ctl.step(black_box(&stream[k])).unwrap())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, iteration);
criterion_main!(benches);
