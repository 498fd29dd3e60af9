//! Doors close behind the robot once it is fully through, their markers disappear, the
//! last one completes the course; runs time out at T_max.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use common::{maze, room, sim_at};
use idio_core::{MotorCommand, Paratope, System};
use idio_sim::robot;
use idio_sim::{RobotPose, RunSpec, SimParams, run};

/// A 12 m room with walls at x = 4 and x = 8, a doorway in each at y 4.5..5.5.
fn two_doors() -> String {
    let mut extra = String::new();
    for x in [4.0, 8.0] {
        extra.push_str(&format!(
            "[[walls]]\nfrom = [{x}, -0.05]\nto = [{x}, 4.45]\nthickness = 0.1\n[[walls]]\nfrom = [{x}, 5.55]\nto = [{x}, 12.05]\nthickness = 0.1\n"
        ));
    }
    for x in [4.0, 8.0] {
        extra.push_str(&format!(
            "[[doors]]\nopening = [[{x}, 4.5], [{x}, 5.5]]\nmarker = {{ centre = [{x}, 5.0], size = 0.3 }}\n"
        ));
    }
    room(12.0, (2.0, 5.0, 0.0), &extra)
}

const AHEAD: MotorCommand = MotorCommand { linear: 0.5, angular: 0.0 };

#[test]
fn a_door_closes_only_once_the_footprint_is_through() {
    let m = maze(&two_doors());
    let mut sim = sim_at(&m, RobotPose::new(2.0, 5.0, 0.0));
    assert_eq!(sim.sense().unwrap().markers.len(), 2, "both markers in line through the doorways");
    let mut closed_at = None;
    for k in 0..20 {
        let out = sim.step(AHEAD).unwrap();
        assert!(!out.blocked, "step {k}");
        let rear = robot::footprint_corners(&sim.pose()).iter().map(|c| c[0]).fold(f64::MAX, f64::min);
        if sim.door_closed(0) {
            closed_at.get_or_insert((k, rear));
        } else {
            assert!(rear <= 4.05 + 0.01 + 0.5 * 0.5 + 1e-9, "open although the robot is through: rear {rear}");
        }
    }
    let (_, rear) = closed_at.unwrap();
    assert!(rear > 4.05 + 0.01, "closed while the footprint straddled the doorway: rear {rear}");
    assert_eq!(sim.doors_passed(), 1);
    assert!(!sim.completed());

    sim.reset(0, Some(RobotPose::new(5.5, 5.0, 0.0))).unwrap();
    sim.step(MotorCommand { linear: 0.0, angular: 0.0 }).unwrap();
    assert!(!sim.door_closed(0), "a reset reopens every door");
}

#[test]
fn the_passed_marker_is_hidden_and_the_closing_wall_is_solid() {
    let m = maze(&two_doors());
    let mut sim = sim_at(&m, RobotPose::new(2.0, 5.0, 0.0));
    while !sim.door_closed(0) {
        sim.step(AHEAD).unwrap();
    }
    // Room to turn on the spot.
    for _ in 0..2 {
        sim.step(AHEAD).unwrap();
    }
    // Turn to face door 0 (west), from inside the middle room.
    let p = sim.pose();
    let mut facing_back = sim.clone();
    facing_back.reset(0, Some(RobotPose::new(p.x + 1.0, p.y, std::f64::consts::PI))).unwrap();
    // A reset reopens doors: drive the clone through again to compare.
    let s = facing_back.sense().unwrap();
    assert_eq!(s.markers.len(), 1, "open door 0 seen from the middle room: {:?}", s.markers);
    let seen_open = facing_back.laser().ranges()[180];

    // In the original run, replace the heading by turning on the spot (90 deg/s x 2 s).
    for _ in 0..4 {
        sim.step(MotorCommand { linear: 0.0, angular: std::f64::consts::FRAC_PI_2 }).unwrap();
    }
    assert!((sim.pose().theta.abs() - std::f64::consts::PI).abs() < 1e-6, "{:?}", sim.pose());
    let s = sim.sense().unwrap();
    assert!(s.markers.is_empty(), "door 0's marker must be hidden: {:?}", s.markers);
    // The laser now hits the closing wall at x = 4.05 instead of looking through the door.
    let ahead = sim.laser().ranges()[180];
    let x = sim.pose().x - 0.13;
    assert!((ahead - (x - 4.05)).abs() < 1e-3, "{ahead} vs {}", x - 4.05);
    assert!(seen_open > ahead + 1.0);
    // Driving back is blocked by it.
    let mut blocked = false;
    for _ in 0..10 {
        blocked |= sim.step(MotorCommand { linear: 1.0, angular: 0.0 }).unwrap().blocked;
    }
    assert!(blocked && sim.pose().x > 4.05 + 0.18);
}

#[test]
fn the_last_door_completes_the_course() {
    let m = maze(&two_doors());
    let mut sim = sim_at(&m, RobotPose::new(2.0, 5.0, 0.0));
    let mut steps = 0;
    while !sim.completed() {
        let out = sim.step(AHEAD).unwrap();
        steps += 1;
        assert!(steps < 40);
        if out.completed {
            assert!(out.duration <= 0.5);
        }
    }
    assert_eq!(sim.doors_passed(), 2);
    assert!(sim.door_closed(1));
    let t = sim.completed_at().unwrap();
    // The rear corners pass x = 8.06 at 0.5 m/s from a rear at 1.74: t = 12.64 s.
    assert!((t - (8.06 - 1.74) / 0.5).abs() <= sim.substeps().1 + 1e-9, "T {t}");
    assert_eq!(sim.time(), t);
    // After completion a step does nothing.
    let p = sim.pose();
    let out = sim.step(AHEAD).unwrap();
    assert_eq!(out.distance, 0.0);
    assert_eq!(sim.pose(), p);
}

#[test]
fn runs_time_out_at_t_max() {
    let m = common::load("m1.toml");
    let mut spec = RunSpec::new(Arc::clone(&m), System::Id, Paratope::builtin("D1").unwrap(), 1);
    spec.sim = SimParams { t_max: 5.0, ..SimParams::default() };
    let out = run(&spec).unwrap();
    assert!(!out.summary.completed);
    assert_eq!(out.summary.t, 5.0);
    assert_eq!(out.summary.iterations, 10);
    assert_eq!(out.summary.doors_total, 3);
    let json = serde_json::to_value(out.summary).unwrap();
    assert_eq!(json["T"], 5.0);
    assert_eq!(json["completed"], false);
}

#[test]
fn a_completed_run_reports_its_time() {
    // A corridor through two doors: any system reaches the end soon.
    let m = common::load("m1.toml");
    for seed in 1..=12 {
        let spec = RunSpec::new(Arc::clone(&m), System::R8, Paratope::builtin("D1").unwrap(), seed);
        let s = run(&spec).unwrap().summary;
        if s.completed {
            assert!(s.t < 1200.0 && s.t > 0.0);
            assert_eq!(s.doors_passed, 3);
            assert!(
                (s.iterations as f64 - (s.t / 0.5).ceil()).abs() <= 1.0,
                "{} iterations for T {}",
                s.iterations,
                s.t
            );
            return;
        }
    }
    panic!("no R8 run completed M1 in 12 seeds");
}
