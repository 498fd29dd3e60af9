//! The fan kernel against its oracle, parry's tree walk per ray (`World::cast_ray`): random
//! fans in every maze of `mazes/` and in generated mazes (boxes, discs and polygons), rays
//! exactly along walls and from origins on walls' lines, a door closing between scans, and
//! the simulator's sensors with either caster.
//!
//! A reading agrees when its bits are the oracle's. Any other reading must be within
//! `TOLERANCE` of the oracle's, or explained by grazing: the oracle itself, cast from the
//! origin moved `TOLERANCE` to either side of the ray, reads what the kernel read (a ray
//! along a face or through a corner, where parry's tree walk and its shape test can differ).

#![allow(clippy::unwrap_used)]

mod common;

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use idio_core::MarkerObservation;
use idio_core::rng::{Stream, stream_rng, uniform01};
use idio_sim::camera::CameraConfig;
use idio_sim::fan::RayCaster;
use idio_sim::generate::{GeneratorSpec, Layout, Obstacles, generate};
use idio_sim::geom::vec2;
use idio_sim::maze::SolidShape;
use idio_sim::world::World;
use idio_sim::{Maze, RobotPose, SimParams, Simulation};
use rand_chacha::ChaCha8Rng;
use rapier2d::parry::query::Ray;

/// parry computes in f32: its own resolution at 8 m.
const TOLERANCE: f64 = 2e-5;
const RANGE: f64 = 8.0;

#[derive(Debug, Default)]
struct Tally {
    rays: usize,
    identical: usize,
    within: usize,
    grazing: usize,
    hits: usize,
}

impl Tally {
    fn check(&mut self, world: &World, what: &str, o: [f64; 2], dir: [f64; 2], ours: Option<f64>) {
        let q = world.query();
        let theirs = world.cast_ray(&q, o, dir, RANGE);
        self.rays += 1;
        self.hits += usize::from(theirs.is_some());
        if ours.map(f64::to_bits) == theirs.map(f64::to_bits) {
            self.identical += 1;
            return;
        }
        if let (Some(a), Some(b)) = (ours, theirs) {
            if (a - b).abs() <= TOLERANCE {
                self.within += 1;
                return;
            }
        }
        // Grazing: the oracle's own reading jumps by more than the tolerance when the origin
        // moves by the tolerance across the ray, and ours lies within the jump.
        let normal = [-dir[1], dir[0]];
        let reading = |r: Option<f64>| r.unwrap_or(RANGE);
        let around: Vec<f64> = [-TOLERANCE, 0.0, TOLERANCE]
            .iter()
            .map(|s| reading(world.cast_ray(&q, [o[0] + s * normal[0], o[1] + s * normal[1]], dir, RANGE)))
            .collect();
        let (lo, hi) = around.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let grazes = hi - lo > TOLERANCE && (lo - TOLERANCE..=hi + TOLERANCE).contains(&reading(ours));
        assert!(
            grazes,
            "{what}: the ray from {o:?} along {dir:?} reads {ours:?}, the oracle {theirs:?} ({around:?} about it)"
        );
        self.grazing += 1;
    }

    fn fan(&mut self, world: &World, what: &str, o: [f64; 2], dirs: &[[f64; 2]], angle0: f64, step: f64) {
        let mut ours = Vec::new();
        world.cast_fan(o, dirs, angle0, step, RANGE, &mut ours);
        assert_eq!(ours.len(), dirs.len());
        for (d, r) in dirs.iter().zip(ours) {
            self.check(world, what, o, *d, r);
        }
    }
}

fn fan_dirs(angle0: f64, step: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n).map(|i| (angle0 + i as f64 * step).sin_cos()).map(|(s, c)| [c, s]).collect()
}

fn generated() -> Vec<Arc<Maze>> {
    let specs = [
        (Layout::Ring, 4, [1.0, 0.0, 0.0], 3),
        (Layout::Grid, 6, [0.0, 1.0, 1.0], 5),
        (Layout::Chain, 4, [1.0, 1.0, 1.0], 8),
        (Layout::Ring, 8, [0.0, 0.0, 1.0], 2),
    ];
    specs
        .iter()
        .map(|&(layout, rooms, kinds, seed)| {
            let spec = GeneratorSpec {
                name: format!("fan-{}-{rooms}-s{seed}", layout.name()),
                layout,
                rooms,
                obstacles: Obstacles::Count(3 * rooms),
                kinds,
                seed,
                ..GeneratorSpec::default()
            };
            Arc::new(generate(&spec).unwrap().1)
        })
        .collect()
}

fn every_maze() -> Vec<(String, Arc<Maze>)> {
    let mut names: Vec<String> = std::fs::read_dir(common::mazes_dir())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 4, "{names:?}");
    let mut out: Vec<(String, Arc<Maze>)> = names.iter().map(|n| (n.clone(), common::load(n))).collect();
    out.extend(generated().into_iter().map(|m| (m.name.clone(), m)));
    out
}

/// Every maze's world twice, cast through a grid of cells and without one (names marked).
fn every_world() -> Vec<(String, Arc<Maze>, World)> {
    let mut out = Vec::new();
    for (name, m) in every_maze() {
        for grid in [false, true] {
            let mut world = m.world().clone();
            world.set_cell_grid(Some(grid));
            assert_eq!(world.has_cell_grid(), grid);
            out.push((format!("{name}{}", if grid { " (grid)" } else { "" }), Arc::clone(&m), world));
        }
    }
    out
}

fn point_in(m: &Maze, rng: &mut ChaCha8Rng) -> [f64; 2] {
    let b = m.bounds;
    [b.min[0] + uniform01(rng) * (b.max[0] - b.min[0]), b.min[1] + uniform01(rng) * (b.max[1] - b.min[1])]
}

#[test]
fn random_fans_read_the_oracles_bits_in_every_maze() {
    let mut rng = stream_rng(13, Stream::StartPose);
    let mut total = Tally::default();
    for (name, m, world) in every_world() {
        let world = &world;
        let mut t = Tally::default();
        for k in 0..600 {
            // Origins anywhere in the bounds, inside solids too (where every ray reads 0).
            let o = point_in(&m, &mut rng);
            let angle0 = TAU * uniform01(&mut rng) - PI;
            // The laser's half circle, a full circle that wraps, and a narrow fan of many rays.
            let (step, n) = match k % 3 {
                0 => (PI / 360.0, 361),
                1 => (TAU / 360.0, 360),
                _ => (1e-4, 200),
            };
            t.fan(world, &name, o, &fan_dirs(angle0, step, n), angle0, step);
        }
        println!("{name}: {t:?}");
        assert!(t.hits > t.rays / 3, "{name}: {t:?}");
        assert_eq!(t.identical + t.within + t.grazing, t.rays);
        total.rays += t.rays;
        total.identical += t.identical;
        total.within += t.within;
        total.grazing += t.grazing;
        total.hits += t.hits;
    }
    println!("all: {total:?}");
    assert!(total.rays > 1_000_000);
    // Grazing is a corner case, not a habit.
    assert!(total.identical as f64 >= 0.99999 * total.rays as f64, "{total:?}");
}

#[test]
fn rays_from_nearby_origins_read_the_oracles_bits_in_every_maze() {
    // The sonars' kernel: a few rays from origins about a centre, cast at once.
    const SONAR: f64 = 5.0;
    let mut rng = stream_rng(17, Stream::StartPose);
    let mut total = Tally::default();
    for (name, m, world) in every_world() {
        let world = &world;
        let q = world.query();
        let mut t = Tally::default();
        for _ in 0..2000 {
            let c = point_in(&m, &mut rng);
            let radius = 0.3 * uniform01(&mut rng);
            let rays: Vec<([f64; 2], [f64; 2])> = (0..8)
                .map(|_| {
                    let (r, a, h) =
                        (radius * uniform01(&mut rng), TAU * uniform01(&mut rng), TAU * uniform01(&mut rng));
                    ([c[0] + r * a.cos(), c[1] + r * a.sin()], [h.cos(), h.sin()])
                })
                .collect();
            let mut ours = Vec::new();
            world.cast_rays(c, radius, &rays, SONAR, &mut ours);
            for (&(o, d), r) in rays.iter().zip(ours) {
                let theirs = world.cast_ray(&q, o, d, SONAR);
                t.rays += 1;
                t.hits += usize::from(theirs.is_some());
                assert_eq!(r.map(f64::to_bits), theirs.map(f64::to_bits), "{name}: from {o:?} along {d:?}");
                t.identical += 1;
            }
        }
        assert!(t.hits > t.rays / 4, "{name}: {t:?}");
        total.rays += t.rays;
        total.identical += t.identical;
        total.hits += t.hits;
    }
    println!("all: {total:?}");
    assert!(total.rays > 120_000);
}

#[test]
fn rays_along_walls_and_from_the_lines_of_walls() {
    let mut t = Tally::default();
    for (name, grid) in ["m1.toml", "m2.toml", "bench-open20.toml"].into_iter().flat_map(|n| [(n, false), (n, true)]) {
        let m = common::load(name);
        let mut world = m.world().clone();
        world.set_cell_grid(Some(grid));
        let world = &world;
        for solid in &m.solids {
            let SolidShape::Rect { .. } = solid.shape else { continue };
            let corners = solid.shape.rect_corners().unwrap();
            for k in 0..4 {
                let (a, b) = (corners[k], corners[(k + 1) % 4]);
                let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                let len = ex.hypot(ey);
                let u = [ex / len, ey / len];
                let heading = u[1].atan2(u[0]);
                // On the face's line: at its corners, inside it, and beyond its ends.
                for s in [-2.0, -0.5, -1e-9, 0.0, 0.3, 1.0, 1.0 + 1e-9, 1.5, 3.0] {
                    let o = [a[0] + s * ex, a[1] + s * ey];
                    // Exactly along the line both ways (the axis-aligned walls' directions
                    // are exact), and a fan about it.
                    for d in [u, [-u[0], -u[1]]] {
                        t.check(world, name, o, d, single(world, o, d));
                    }
                    let step = PI / 360.0;
                    let angle0 = heading - 180.0 * step;
                    t.fan(world, name, o, &fan_dirs(angle0, step, 361), angle0, step);
                }
            }
        }
        // Axis-aligned rays, whose f32 directions have an exact zero.
        let mut rng = stream_rng(5, Stream::StartPose);
        for _ in 0..500 {
            let o = point_in(&m, &mut rng);
            let dirs = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
            t.fan(world, name, o, &dirs, 0.0, PI / 2.0);
        }
    }
    println!("{t:?}");
    assert!(t.rays > 100_000 && t.hits > 1000, "{t:?}");
}

/// One ray through the kernel.
fn single(world: &World, o: [f64; 2], d: [f64; 2]) -> Option<f64> {
    let mut out = Vec::new();
    world.cast_fan(o, &[d], d[1].atan2(d[0]), 1.0, RANGE, &mut out);
    out[0]
}

#[test]
fn a_door_closing_between_scans_is_seen_at_once() {
    for grid in [false, true] {
        door_closing_between_scans(grid);
    }
}

fn door_closing_between_scans(grid: bool) {
    let m = common::load("m1.toml");
    let mut world = m.world().clone();
    world.set_cell_grid(Some(grid));
    let door = &m.doors[0];
    let mid = [(door.opening[0][0] + door.opening[1][0]) / 2.0, (door.opening[0][1] + door.opening[1][1]) / 2.0];
    let mut rng = stream_rng(21, Stream::StartPose);
    let origins: Vec<[f64; 2]> = (0..200)
        .map(|_| [mid[0] + 4.0 * uniform01(&mut rng) - 2.0, mid[1] + 4.0 * uniform01(&mut rng) - 2.0])
        .collect();
    let step = TAU / 720.0;
    let dirs = fan_dirs(0.0, step, 720);
    let scan = |world: &World| {
        let mut all = Vec::new();
        for &o in &origins {
            let mut out = Vec::new();
            world.cast_fan(o, &dirs, 0.0, step, RANGE, &mut out);
            all.push(out);
        }
        all
    };
    let open = scan(&world);
    world.close_door(0);
    assert_eq!(world.has_cell_grid(), grid, "the grid is rebuilt with the closing wall");
    let closed = scan(&world);
    let mut t = Tally::default();
    for (o, readings) in origins.iter().zip(&closed) {
        for (d, r) in dirs.iter().zip(readings) {
            t.check(&world, "m1, door 0 closed", *o, *d, *r);
        }
    }
    let changed = open.iter().flatten().zip(closed.iter().flatten()).filter(|(a, b)| a != b).count();
    println!("{t:?}; {changed} readings changed by the closing");
    assert!(changed > 1000, "the closing wall is not seen: {changed} readings changed");
}

#[test]
fn the_sensors_read_the_same_bits_with_either_caster() {
    let mazes = ["m1.toml", "m2.toml", "bench-open240.toml"].map(|n| (n.to_string(), common::load(n)));
    for (name, m) in mazes.into_iter().chain(generated().into_iter().map(|m| (m.name.clone(), m))) {
        let name = name.as_str();
        let mut fan = Simulation::new(Arc::clone(&m), SimParams::default(), 3).unwrap();
        // The other way from the default: the grid in the small mazes, none in the large.
        let mut gridded = Simulation::new(Arc::clone(&m), SimParams::default(), 3).unwrap();
        gridded.set_cell_grid(Some(!fan.world().has_cell_grid()));
        let mut parry = Simulation::new(Arc::clone(&m), SimParams::default(), 3).unwrap();
        parry.set_ray_caster(RayCaster::Parry);
        assert_eq!(fan.ray_caster(), RayCaster::Fan, "the kernel is the default");
        assert_eq!(fan.world().has_cell_grid(), m.solids.len() >= 64, "{name}: the grid by the maze's size");
        let mut rng = stream_rng(9, Stream::StartPose);
        let (mut placed, mut seen) = (0, 0);
        while placed < 400 {
            let p = point_in(&m, &mut rng);
            let pose = RobotPose::new(p[0], p[1], TAU * uniform01(&mut rng));
            if fan.place(pose).is_err() {
                continue;
            }
            parry.place(pose).unwrap();
            gridded.place(pose).unwrap();
            placed += 1;
            // Noise on: the same readings draw the same noise, in the same order.
            let a = fan.sense().unwrap().clone();
            let b = parry.sense().unwrap().clone();
            let c = gridded.sense().unwrap().clone();
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "{name} at {pose:?}");
            assert_eq!(format!("{c:?}"), format!("{b:?}"), "{name} at {pose:?}, the other way about the grid");
            assert_eq!(fan.laser().ranges(), parry.laser().ranges(), "{name} at {pose:?}");
            assert_eq!(fan.sonars().ranges(), parry.sonars().ranges(), "{name} at {pose:?}");
            seen += usize::from(!a.markers.is_empty());
        }
        println!("{name}: {placed} poses, markers seen at {seen}");
        if !m.doors.is_empty() {
            assert!(seen > 10, "{name}: markers seen at only {seen} poses");
        }
    }
}

/// The camera's blobs by brute force: every column cast on its own (the marker's shape,
/// then parry's tree walk within the marker's distance), runs of seeing columns grouped.
fn camera_by_brute_force(world: &World, pose: &RobotPose, config: &CameraConfig) -> Vec<MarkerObservation> {
    let q = world.query();
    let cam = pose.compose([config.mount_x, 0.0, 0.0]);
    let w = config.fov / config.columns as f64;
    let bearing = |j: usize| config.fov / 2.0 - (j as f64 + 0.5) * w;
    let mut out = Vec::new();
    for (k, m) in world.markers().iter().enumerate() {
        if world.door_closed(k) {
            continue;
        }
        let (dx, dy) = (m.centre[0] - cam.x, m.centre[1] - cam.y);
        let (ms, mc) = m.heading.sin_cos();
        let (lx, ly) = (mc * -dx + ms * -dy, -ms * -dx + mc * -dy);
        if lx.abs() <= m.half_size && ly.abs() <= m.half_size {
            out.push(MarkerObservation { bearing: 0.0, width: config.fov, range: 0.0 });
            continue;
        }
        let collider = world.marker_collider(k).unwrap();
        let mut run: Option<(usize, usize, f64)> = None;
        let mut blobs = Vec::new();
        for j in 0..config.columns {
            let b = cam.theta + bearing(j);
            let dir = [b.cos(), b.sin()];
            let ray = Ray::new(vec2(cam.x, cam.y), vec2(dir[0], dir[1]));
            let seen = collider
                .shape()
                .cast_ray(collider.position(), &ray, config.range as f32, true)
                .filter(|&t| world.cast_ray(&q, [cam.x, cam.y], dir, f64::from(t)).is_none());
            match (seen, run.as_mut()) {
                (Some(t), Some(r)) => {
                    r.1 = j;
                    r.2 = r.2.min(f64::from(t));
                }
                (Some(t), None) => run = Some((j, j, f64::from(t))),
                (None, _) => blobs.extend(run.take()),
            }
        }
        blobs.extend(run);
        out.extend(blobs.into_iter().map(|(a, b, range)| MarkerObservation {
            bearing: 0.5 * (bearing(a) + bearing(b)),
            width: (b - a + 1) as f64 * w,
            range,
        }));
    }
    out
}

#[test]
fn the_camera_sees_what_every_column_cast_alone_sees() {
    let mazes = ["m1.toml", "m2.toml"].map(|n| (n.to_string(), common::load(n)));
    let mut seen = 0;
    let mazes = mazes.into_iter().chain(generated().into_iter().map(|m| (m.name.clone(), m)));
    for (k, (name, m)) in mazes.enumerate() {
        if m.doors.is_empty() {
            continue;
        }
        let mut sim = Simulation::new(Arc::clone(&m), SimParams::default(), 5).unwrap();
        // Every other maze through a grid of cells (the camera's columns are a fan).
        sim.set_cell_grid(Some(k % 2 == 1));
        let config = *sim.camera().config();
        let mut rng = stream_rng(21, Stream::StartPose);
        let mut placed = 0;
        while placed < 1500 {
            let p = point_in(&m, &mut rng);
            let pose = RobotPose::new(p[0], p[1], TAU * uniform01(&mut rng));
            if sim.place(pose).is_err() {
                continue;
            }
            placed += 1;
            let ours = sim.sense().unwrap().markers.clone();
            let theirs = camera_by_brute_force(m.world(), &pose, &config);
            assert_eq!(format!("{ours:?}"), format!("{theirs:?}"), "{name} at {pose:?}");
            seen += usize::from(!ours.is_empty());
        }
    }
    println!("markers seen at {seen} poses");
    assert!(seen > 500, "{seen}");
}

#[test]
fn whole_runs_are_the_same_bits_with_either_caster() {
    use idio_core::{Paratope, System};
    use idio_sim::{RunSpec, run_with};
    let mut doors = 0;
    for (name, system, seed) in [("m1.toml", System::Id, 1), ("m1.toml", System::R8, 2), ("m2.toml", System::Id, 3)] {
        let m = common::load(name);
        let mut spec = RunSpec::new(Arc::clone(&m), system, Paratope::builtin("D1").unwrap(), seed);
        spec.log = true;
        let fan = run_with(&spec, RayCaster::Fan).unwrap();
        let parry = run_with(&spec, RayCaster::Parry).unwrap();
        // Compared as text: the logs hold NaN (the first iteration's tau), which is not equal
        // to itself.
        let same = format!("{:?}", fan.log) == format!("{:?}", parry.log);
        assert!(same, "{name} {system} seed {seed}: the logs differ");
        assert_eq!(format!("{:?}", fan.summary), format!("{:?}", parry.summary), "{name} {system} seed {seed}");
        doors += fan.summary.doors_passed;
    }
    // Doors closed during the runs: the kernel saw their closing walls as the tree walk did.
    assert!(doors >= 3, "only {doors} doors passed");
}
