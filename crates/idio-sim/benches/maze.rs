//! The maze checker's cost (release build, one core): what the tests do not time.
//! - `maze/load/bench-open240`: loading (and validating) the largest shipped maze, well
//!   under a second;
//! - `maze/course/bench-open240` and `maze/course/m2`: the course check alone;
//! - `maze/course/largest-room`: a room just inside the grid cap with one door, a few
//!   seconds at most;
//! - `maze/course/ring-100m-128-doors`: a course that floods big rooms door after door, cut
//!   at the search's budget (`MAX_COURSE_VISITS`), a few seconds at most;
//! - `maze/load/kilometre-room`: a 1000 m x 700 m room with a few walls (an open world the
//!   size of Stage's largest floorplans), whose closed-world check costs what its walls cost.
//!
//! `cargo bench -p idio-sim --bench maze`

#![allow(clippy::unwrap_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use idio_sim::Maze;

fn text(name: &str) -> String {
    std::fs::read_to_string(common::mazes_dir().join(format!("{name}.toml"))).unwrap()
}

fn parse(text: &str) -> Maze {
    Maze::from_toml_str(text, "bench.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("maze");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let open240 = text("bench-open240");
    g.bench_function("load/bench-open240", |b| b.iter(|| black_box(parse(&open240))));
    let kilometre = common::kilometre_room(common::KILOMETRE_WALLS);
    g.bench_function("load/kilometre-room", |b| b.iter(|| black_box(parse(&kilometre))));
    for name in ["bench-open240", "m2"] {
        let m = parse(&text(name));
        g.bench_function(format!("course/{name}"), |b| b.iter(|| black_box(m.check_course().unwrap())));
    }
    let room = parse(&common::largest_room());
    g.bench_function("course/largest-room", |b| b.iter(|| black_box(room.check_course().unwrap())));
    let ring = parse(&common::ring(100.0, 32));
    g.bench_function("course/ring-100m-128-doors", |b| b.iter(|| black_box(ring.check_course().unwrap_err())));
    g.finish();
}

criterion_group!(maze_benches, benches);
criterion_main!(maze_benches);
