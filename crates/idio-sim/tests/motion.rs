//! Stage's collision semantics: stop within one sub-step, stand for the rest of the
//! interval, never slide, never tunnel; and the stall / blocked-behind antigens that
//! follow from them.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use common::{maze, room, sim_at};
use idio_core::{Controller, ControllerConfig, MotorCommand, Paratope, System};
use idio_sim::robot::{self, SKIN};
use idio_sim::{RobotPose, SimParams, Simulation};

fn cmd(linear: f64, angular_deg: f64) -> MotorCommand {
    MotorCommand { linear, angular: angular_deg.to_radians() }
}

/// Largest x of the footprint's corners.
fn front_x(p: &RobotPose) -> f64 {
    robot::footprint_corners(p).iter().map(|c| c[0]).fold(f64::MIN, f64::max)
}

#[test]
fn drives_freely_in_open_space() {
    let m = maze(&room(10.0, (2.0, 5.0, 0.0), ""));
    let mut sim = sim_at(&m, RobotPose::new(2.0, 5.0, 0.0));
    let out = sim.step(cmd(1.0, 0.0)).unwrap();
    assert!(!out.blocked);
    assert!((out.distance - 0.5).abs() < 1e-9 && (out.forward - 0.5).abs() < 1e-9);
    assert!((sim.pose().x - 2.5).abs() < 1e-9);
    assert_eq!(sim.time(), 0.5);
    // A full circle at 0.5 m/s, 0.5 rad/s comes back to the start.
    let mut sim = sim_at(&m, RobotPose::new(5.0, 5.0, 0.0));
    let steps = (std::f64::consts::TAU / 0.5 / 0.5).round() as usize;
    for _ in 0..steps {
        sim.step(cmd(0.5, 0.5f64.to_degrees())).unwrap();
    }
    let p = sim.pose();
    let exact = idio_sim::motion::arc_step(&RobotPose::new(5.0, 5.0, 0.0), 0.5, 0.5, steps as f64 * 0.5);
    assert!((p.x - exact.x).abs() < 1e-9 && (p.y - exact.y).abs() < 1e-9, "{p:?} vs {exact:?}");
    assert!((p.x - 5.0).hypot(p.y - 5.0) < 0.05, "{p:?}");
}

#[test]
fn stops_within_one_substep_and_stands() {
    let m = maze(&room(10.0, (5.0, 5.0, 0.0), ""));
    let mut sim = sim_at(&m, RobotPose::new(5.0, 5.0, 0.0));
    let (_, dt) = sim.substeps();
    let mut blocked_at = None;
    for k in 0..10 {
        let out = sim.step(cmd(2.0, 0.0)).unwrap();
        if out.blocked {
            blocked_at = Some(k);
            break;
        }
    }
    assert!(blocked_at.is_some());
    let gap = 10.0 - front_x(&sim.pose());
    assert!(gap >= SKIN * 0.99 && gap <= 2.0 * dt + SKIN, "gap {gap}");
    // Pushing on: the robot does not move at all, and time still passes.
    let before = sim.pose();
    let t = sim.time();
    let out = sim.step(cmd(2.0, 0.0)).unwrap();
    assert!(out.blocked && out.distance == 0.0);
    assert_eq!(sim.pose(), before);
    assert_eq!(sim.time(), t + 0.5);
    // Backing away is always possible.
    let out = sim.step(cmd(-0.15, 0.0)).unwrap();
    assert!(!out.blocked && (out.distance - 0.075).abs() < 1e-9);
}

#[test]
fn never_slides_along_a_wall() {
    // Heading 30 deg into the east wall: once blocked the robot stays put, although a
    // sliding simulator would let it creep north.
    let m = maze(&room(10.0, (8.5, 5.0, 0.5), ""));
    let mut sim = sim_at(&m, RobotPose::new(8.5, 5.0, 0.5));
    for _ in 0..4 {
        sim.step(cmd(1.0, 0.0)).unwrap();
    }
    let stuck = sim.pose();
    for _ in 0..4 {
        let out = sim.step(cmd(1.0, 0.0)).unwrap();
        assert!(out.blocked && out.distance == 0.0);
    }
    assert_eq!(sim.pose(), stuck);
}

#[test]
fn never_tunnels_through_a_thin_wall() {
    // A 1 cm wall and one sub-step per interval: at 2 m/s the robot would jump 1 m.
    let m = maze(&room(10.0, (4.0, 5.0, 0.0), "[[walls]]\nfrom = [5.0, 1.0]\nto = [5.0, 9.0]\nthickness = 0.01\n"));
    let params = SimParams { substep: 0.5, ..SimParams::exact() };
    let mut sim = Simulation::new(Arc::clone(&m), params, 0).unwrap();
    sim.reset(0, Some(RobotPose::new(4.0, 5.0, 0.0))).unwrap();
    let out = sim.step(cmd(2.0, 0.0)).unwrap();
    assert!(out.blocked);
    assert_eq!(sim.pose(), RobotPose::new(4.0, 5.0, 0.0));
    // Spinning fast next to a wall: the swept corners are caught too.
    let m = maze(&room(10.0, (4.0, 5.0, 0.0), "[[walls]]\nfrom = [4.5, 1.0]\nto = [4.5, 9.0]\nthickness = 0.01\n"));
    let mut sim = Simulation::new(Arc::clone(&m), params, 0).unwrap();
    // A quarter turn in one sub-step: start and end poses clear the wall at x = 4.495, but
    // the front corners (0.244 m from the centre of rotation) sweep through it on the way.
    let start = RobotPose::new(4.28, 5.0, 0.0);
    let end = RobotPose::new(4.28, 5.0, std::f64::consts::FRAC_PI_2);
    assert!(sim.world().footprint_clear(&end));
    sim.reset(0, Some(start)).unwrap();
    let out = sim.step(cmd(0.0, 180.0)).unwrap();
    assert!(out.blocked);
    assert_eq!(sim.pose(), start);
}

#[test]
fn default_substeps_catch_everything_at_full_speed_and_spin() {
    // Random-ish drives at 2 m/s and 90 deg/s in M2 never leave the footprint overlapping.
    let m = common::load("m2.toml");
    let mut sim = Simulation::new(Arc::clone(&m), SimParams::exact(), 3).unwrap();
    for k in 0..400 {
        let w = if k % 7 < 3 { 90.0 } else { -45.0 };
        let v = if k % 11 < 8 { 2.0 } else { -0.15 };
        sim.step(cmd(v, w)).unwrap();
        assert!(sim.world().footprint_clear(&sim.pose()), "step {k}: {:?}", sim.pose());
    }
}

#[test]
fn stall_and_blocked_behind_are_detected() {
    // A dead-end corridor 0.5 m wide: backing into its end leaves every rear sonar short.
    let corridor = room(
        6.0,
        (1.0, 3.0, std::f64::consts::PI),
        r#"[[walls]]
from = [0.5, 2.7]
to = [5.5, 2.7]
thickness = 0.1
[[walls]]
from = [0.5, 3.3]
to = [5.5, 3.3]
thickness = 0.1
[[walls]]
from = [0.5, 2.7]
to = [0.5, 3.3]
thickness = 0.1
"#,
    );
    let m = maze(&corridor);
    // Facing east (out of the dead end), the tail 0.1 m from the end wall.
    let start = RobotPose::new(0.55 + 0.26 + 0.1, 3.0, 0.0);
    let mut sim = sim_at(&m, start);
    let config = ControllerConfig::new(System::Rl, Paratope::builtin("D1").unwrap());
    let mut ctl = Controller::new(config, 0).unwrap();
    let (_, first) = ctl.step(sim.sense().unwrap()).unwrap();
    assert!(!first.stalled, "nothing has moved yet");
    // Reverse into the end wall: blocked after ~0.1 m, then standing.
    let mut out = sim.step(cmd(-0.15, 0.0)).unwrap();
    for _ in 0..4 {
        if out.distance < 0.01 {
            break;
        }
        out = sim.step(cmd(-0.15, 0.0)).unwrap();
    }
    assert!(out.blocked && out.distance < 0.01, "{out:?}");
    let summary = sim.sense().unwrap().clone();
    assert!(summary.e_av < 0.35, "E_av {}", summary.e_av);
    let (_, rec) = ctl.step(&summary).unwrap();
    assert!(rec.stalled);
    assert!(rec.presenting.contains(5) && rec.presenting.contains(6), "{:?}", rec.presenting);

    // A plain stall in the open (front against a wall, the rear free): 5 without 6.
    let m = maze(&room(10.0, (5.0, 5.0, 0.0), ""));
    let mut sim = sim_at(&m, RobotPose::new(10.0 - 0.18 - 0.002, 5.0, 0.0));
    let mut ctl = Controller::new(ControllerConfig::new(System::Rl, Paratope::builtin("D1").unwrap()), 0).unwrap();
    ctl.step(sim.sense().unwrap()).unwrap();
    assert!(sim.step(cmd(1.0, 0.0)).unwrap().blocked);
    let (_, rec) = ctl.step(sim.sense().unwrap()).unwrap();
    assert!(rec.presenting.contains(5) && !rec.presenting.contains(6), "{:?}", rec.presenting);
}
