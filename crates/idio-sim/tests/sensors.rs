//! The laser, the rear sonars and the camera against hand-placed geometry.

#![allow(clippy::unwrap_used)]

mod common;

use common::{maze, room, sim_at};
use idio_core::antigen::sector;
use idio_sim::RobotPose;
use idio_sim::sonar::REAR_SONAR_MOUNTS_DEG;

/// A thin box whose near face is perpendicular to a ray from `origin` at `bearing`
/// (world frame) and `d` metres away.
fn plate(origin: [f64; 2], bearing: f64, d: f64) -> String {
    let (s, c) = bearing.sin_cos();
    let centre = [origin[0] + (d + 0.05) * c, origin[1] + (d + 0.05) * s];
    format!("[[boxes]]\ncentre = [{}, {}]\nsize = [0.1, 0.3]\nheading = {bearing}\n", centre[0], centre[1])
}

#[test]
fn laser_reads_a_wall_in_each_sector() {
    let pose = RobotPose::new(5.0, 5.0, 0.4);
    let laser_origin = pose.transform([0.13, 0.0]);
    // One bearing inside each sector 1..6 (1-2 left, 3-4 centre, 5-6 right).
    for (k, deg) in [75.0f64, 45.0, 15.0, -15.0, -45.0, -75.0].into_iter().enumerate() {
        let b = deg.to_radians();
        let m = maze(&room(10.0, (5.0, 5.0, 0.4), &plate(laser_origin, pose.theta + b, 0.5)));
        let mut sim = sim_at(&m, pose);
        let summary = sim.sense().unwrap().clone();
        let i = sim.laser().bearings().iter().position(|&x| (x - b).abs() < 1e-9).unwrap();
        let r = sim.laser().ranges()[i];
        assert!((r - 0.5).abs() < 1e-4, "sector {}: range {r} at {deg} deg", k + 1);
        assert!((summary.laser.z_min - 0.5).abs() < 1e-4);
        assert!((summary.laser.z_min_bearing - b).abs() < 1e-9);
        assert_eq!(sector(summary.laser.z_min_bearing) as usize, k + 1, "{deg} deg");
    }
}

#[test]
fn laser_sample_order_and_no_return() {
    // A 20 m room seen from its centre: every wall is beyond 8 m except along the
    // diagonals... none: the nearest wall is 10 m away.
    let m = maze(&room(20.0, (10.0, 10.0, 0.0), ""));
    let mut sim = sim_at(&m, RobotPose::new(10.0, 10.0, 0.0));
    sim.sense().unwrap();
    assert_eq!(sim.laser().ranges().len(), 361);
    assert!(sim.laser().ranges().iter().all(|&r| r == 8.0));
    assert!((sim.laser().bearings()[0] + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!((sim.laser().bearings()[360] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    // A wall 3 m to the robot's right shows in the first samples, not the last.
    let m = maze(&room(20.0, (10.0, 10.0, 0.0), "[[walls]]\nfrom = [2.0, 6.95]\nto = [18.0, 6.95]\nthickness = 0.1\n"));
    let mut sim = sim_at(&m, RobotPose::new(10.0, 10.0, 0.0));
    sim.sense().unwrap();
    let r = sim.laser().ranges();
    assert!((r[0] - 3.0).abs() < 1e-4, "{}", r[0]);
    assert_eq!(r[360], 8.0);
}

#[test]
fn laser_is_mounted_ahead_of_the_centre_of_rotation() {
    // A wall 2 m ahead of the centre of rotation reads 1.87 m straight ahead.
    let m = maze(&room(10.0, (5.0, 5.0, 0.0), "[[walls]]\nfrom = [7.05, 1.0]\nto = [7.05, 9.0]\nthickness = 0.1\n"));
    let mut sim = sim_at(&m, RobotPose::new(5.0, 5.0, 0.0));
    sim.sense().unwrap();
    assert!((sim.laser().ranges()[180] - 1.87).abs() < 1e-4, "{}", sim.laser().ranges()[180]);
}

#[test]
fn each_rear_sonar_sees_its_own_wall() {
    let pose = RobotPose::new(6.0, 6.0, -0.7);
    for (j, mount) in REAR_SONAR_MOUNTS_DEG.iter().enumerate() {
        let p = pose.compose([mount[0], mount[1], mount[2].to_radians()]);
        let m = maze(&room(12.0, (6.0, 6.0, -0.7), &plate([p.x, p.y], p.theta, 0.3)));
        let mut sim = sim_at(&m, pose);
        let summary = sim.sense().unwrap().clone();
        let ranges = *sim.sonars().ranges();
        assert!((ranges[j] - 0.3).abs() < 1e-4, "sonar {}: {}", j + 8, ranges[j]);
        // Neighbours look 20-40 deg away: they miss the 0.3 m plate, the walls are > 5 m off.
        for (i, &r) in ranges.iter().enumerate() {
            if i != j && (i as isize - j as isize).abs() > 1 {
                assert_eq!(r, 5.0, "sonar {} while testing {}", i + 8, j + 8);
            }
        }
        let mean = ranges.iter().sum::<f64>() / 8.0;
        assert!((summary.e_av - mean).abs() < 1e-12);
    }
}

/// A 10 m room split by a wall at x = 6 with a doorway at y 4.5..5.5 and its marker.
fn marker_room(start: (f64, f64, f64), extra: &str) -> String {
    split_room(10.0, 6.0, start, extra)
}

/// A `size` m room split by a wall at x = `wall_x` with a doorway at y 4.5..5.5 and its
/// marker.
fn split_room(size: f64, wall_x: f64, start: (f64, f64, f64), extra: &str) -> String {
    let top = size + 0.05;
    room(
        size,
        start,
        &format!(
            r#"[[walls]]
from = [{wall_x:?}, -0.05]
to = [{wall_x:?}, 4.45]
thickness = 0.1
[[walls]]
from = [{wall_x:?}, 5.55]
to = [{wall_x:?}, {top:?}]
thickness = 0.1
[[doors]]
opening = [[{wall_x:?}, 4.5], [{wall_x:?}, 5.5]]
marker = {{ centre = [{wall_x:?}, 5.0], size = 0.3 }}
{extra}"#
        ),
    )
}

#[test]
fn camera_sees_a_marker_ahead() {
    let m = maze(&marker_room((3.0, 5.0, 0.0), ""));
    let mut sim = sim_at(&m, RobotPose::new(3.0, 5.0, 0.0));
    let s = sim.sense().unwrap();
    assert_eq!(s.markers.len(), 1, "{:?}", s.markers);
    let blob = s.markers[0];
    let col = sim.camera().column_width();
    assert!(blob.bearing.abs() <= col, "{blob:?}");
    assert!((blob.range - 2.85).abs() < 1e-3, "{blob:?}");
    let true_width = 2.0 * (0.15f64 / 2.85).atan();
    assert!((blob.width - true_width).abs() <= 2.0 * col, "{blob:?} vs {true_width}");
    // Turned 0.2 rad left, the marker sits 0.2 rad to the right.
    let mut sim = sim_at(&m, RobotPose::new(3.0, 5.0, 0.2));
    let blob = sim.sense().unwrap().markers[0];
    assert!((blob.bearing + 0.2).abs() <= col, "{blob:?}");
    // Nearer means wider.
    let mut sim = sim_at(&m, RobotPose::new(4.5, 5.0, 0.0));
    let near = sim.sense().unwrap().markers[0];
    assert!(near.width > 1.5 * true_width && (near.range - 1.35).abs() < 1e-3, "{near:?}");
}

#[test]
fn camera_misses_markers_out_of_view_occluded_or_too_far() {
    let m = maze(&marker_room((3.0, 5.0, 0.0), ""));
    // 90 deg to the right of the heading: outside the 60 deg field of view.
    let mut sim = sim_at(&m, RobotPose::new(3.0, 5.0, std::f64::consts::FRAC_PI_2));
    assert!(sim.sense().unwrap().markers.is_empty());
    // 35 deg off: still outside (half the field of view is 30 deg), 25 deg: inside.
    let mut sim = sim_at(&m, RobotPose::new(3.0, 5.0, 35f64.to_radians()));
    assert!(sim.sense().unwrap().markers.is_empty());
    let mut sim = sim_at(&m, RobotPose::new(3.0, 5.0, 25f64.to_radians()));
    assert_eq!(sim.sense().unwrap().markers.len(), 1);
    // A box between the robot and the marker hides it.
    let m = maze(&marker_room((3.0, 5.0, 0.0), "[[boxes]]\ncentre = [4.5, 5.0]\nsize = [0.2, 0.6]\n"));
    let mut sim = sim_at(&m, RobotPose::new(3.0, 5.0, 0.0));
    assert!(sim.sense().unwrap().markers.is_empty());
    // A box hiding half of it halves the blob.
    let m = maze(&marker_room((3.0, 5.0, 0.0), "[[boxes]]\ncentre = [5.0, 5.3]\nsize = [0.2, 0.3]\n"));
    let mut sim = sim_at(&m, RobotPose::new(3.0, 5.0, 0.0));
    let s = sim.sense().unwrap();
    assert_eq!(s.markers.len(), 1);
    assert!(s.markers[0].bearing < 0.0, "the lower half stays visible: {:?}", s.markers);
    // Beyond 8 m: not seen.
    let far = split_room(20.0, 10.0, (1.0, 5.0, 0.0), "");
    let m = maze(&far);
    let mut sim = sim_at(&m, RobotPose::new(1.0, 5.0, 0.0));
    assert!(sim.sense().unwrap().markers.is_empty());
    let mut sim = sim_at(&m, RobotPose::new(2.5, 5.0, 0.0));
    assert_eq!(sim.sense().unwrap().markers.len(), 1);
}

#[test]
fn markers_give_no_laser_or_sonar_return() {
    // The marker straight ahead in the doorway: the laser looks through the doorway.
    let m = maze(&marker_room((3.0, 5.0, 0.0), ""));
    let mut sim = sim_at(&m, RobotPose::new(3.0, 5.0, 0.0));
    sim.sense().unwrap();
    let ahead = sim.laser().ranges()[180];
    assert!((ahead - (10.0 - 3.13)).abs() < 1e-4, "{ahead}");
}

#[test]
fn noise_is_seeded_and_off_when_zero() {
    use idio_sim::{SimParams, Simulation};
    use std::sync::Arc;
    let m = maze(&room(6.0, (3.0, 3.0, 0.0), ""));
    let read = |params: SimParams, seed: u64| {
        let mut sim = Simulation::new(Arc::clone(&m), params, seed).unwrap();
        sim.reset(seed, Some(RobotPose::new(3.0, 3.0, 0.0))).unwrap();
        sim.sense().unwrap();
        (sim.laser().ranges().to_vec(), *sim.sonars().ranges())
    };
    let noisy = SimParams { pose_jitter_xy: 0.0, pose_jitter_theta: 0.0, ..SimParams::default() };
    let exact = read(SimParams::exact(), 1);
    let (a, b) = (read(noisy, 1), read(noisy, 1));
    assert_eq!(a, b);
    assert_ne!(a.0, read(noisy, 2).0);
    let diffs: Vec<f64> = a.0.iter().zip(&exact.0).map(|(x, y)| x - y).collect();
    let sd = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    assert!((0.007..0.013).contains(&sd), "laser noise sd {sd}");
}

#[test]
fn the_fast_ray_cast_matches_the_pipelines() {
    use idio_core::rng::{Stream, stream_rng, uniform01};
    for name in ["m2.toml", "bench-open240.toml"] {
        let m = common::load(name);
        let world = m.world();
        let q = world.query();
        let mut rng = stream_rng(7, Stream::StartPose);
        let b = m.bounds;
        let (mut hits, mut n) = (0, 0);
        while n < 5000 {
            let o = [
                b.min[0] + uniform01(&mut rng) * (b.max[0] - b.min[0]),
                b.min[1] + uniform01(&mut rng) * (b.max[1] - b.min[1]),
            ];
            if world.distance_to_solids(o, 1e-3).is_some() {
                continue;
            }
            n += 1;
            let a = std::f64::consts::TAU * uniform01(&mut rng);
            // Axis-aligned rays too, where an inverse direction is infinite.
            let dir = if n % 10 == 0 {
                [1.0, 0.0]
            } else if n % 10 == 1 {
                [0.0, -1.0]
            } else {
                [a.cos(), a.sin()]
            };
            let ours = world.cast_ray(&q, o, dir, 8.0);
            let ray = rapier2d::parry::query::Ray::new(
                idio_sim::geom::vec2(o[0], o[1]),
                idio_sim::geom::vec2(dir[0], dir[1]),
            );
            let theirs = q.cast_ray(&ray, 8.0, true).map(|(_, t)| t as f64);
            assert_eq!(ours, theirs, "{name}: ray from {o:?} along {dir:?}");
            hits += ours.is_some() as usize;
        }
        assert!(hits > 1000);
    }
}
