#![allow(clippy::unwrap_used)]
//! One controller step per system (I_D, R1-R9, RL): RL's score of the previous action,
//! the antigens, the network or the probabilistic choice, the command. The input is a fixed
//! sequence of sensor summaries recorded from the robot loop example's fake robot (I_D,
//! seed 1, 200 periods of 0.5 s: open space, walls, pillars, stalls, door markers), replayed
//! in a cycle, so every system meets the same realistic antigens.
//!
//! cargo bench -p idio-core --bench controller_step

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use idio_core::{Controller, ControllerConfig, LaserSummary, PAPER_SYSTEMS, Paratope, System};

#[path = "../examples/robot_loop.rs"]
#[allow(dead_code)]
mod robot_loop;

fn controller_step(c: &mut Criterion) {
    let stream = robot_loop::recorded_summaries(System::Id, 1, 200).unwrap();
    let mut group = c.benchmark_group("controller_step");
    for system in PAPER_SYSTEMS {
        let mut controller =
            Controller::new(ControllerConfig::new(system, Paratope::builtin("D1").unwrap()), 7).unwrap();
        let mut k = 0;
        group.bench_function(system.name(), |b| {
            b.iter(|| {
                k = (k + 1) % stream.len();
                black_box(controller.step(black_box(&stream[k])).unwrap())
            })
        });
    }
    group.finish();
}

/// The step's usual companion on a robot: a 361-reading scan to its `LaserSummary`.
fn laser_summary(c: &mut Criterion) {
    let mut robot = robot_loop::FakeRobot::new();
    robot.pose = [3.0, 3.0, 0.3];
    let (mut ranges, mut bearings) = ([0.0; robot_loop::LASER_READINGS], [0.0; robot_loop::LASER_READINGS]);
    robot.scan(&mut ranges, &mut bearings);
    c.bench_function("laser_summary/from_scan_361", |b| {
        b.iter(|| black_box(LaserSummary::from_scan(black_box(&ranges), black_box(&bearings)).unwrap()))
    });
}

criterion_group! {
    name = benches;
    // Short runs: a step takes about a microsecond, so a second of samples is plenty.
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(1));
    targets = controller_step, laser_summary
}
criterion_main!(benches);
