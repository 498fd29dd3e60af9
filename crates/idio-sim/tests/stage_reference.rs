//! The laser and the rear sonars against Stage 4.3's own scans of the boxes world (which
//! is `mazes/bench-open20.toml`), noise off.
//!
//! The reference file ships in `tests/data/`; `IDIORUST_STAGE_REFERENCE` may point to a
//! directory holding another copy of `stage_scans_boxes.json`.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::sync::Arc;

use idio_sim::{Maze, RobotPose, SimParams, Simulation};
use serde_json::Value;
use stage_common::{Agreement, floats};

mod stage_common;

/// Stage's frame is centred on the map; ours has its corner at the origin.
const SHIFT: f64 = 10.0;

fn reference() -> Value {
    stage_common::reference(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data"), "stage_scans_boxes.json")
}

fn maze() -> Arc<Maze> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mazes/bench-open20.toml");
    Arc::new(Maze::load(path).unwrap())
}

#[test]
fn geometry_matches_the_stage_world() {
    let r = reference();
    let maze = maze();
    let objects = r["geometry"]["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 28);
    assert_eq!(maze.solids.len(), 28);
    for (obj, solid) in objects.iter().zip(&maze.solids) {
        let idio_sim::maze::SolidShape::Rect { centre, half, heading } = solid.shape else {
            panic!("expected rectangles")
        };
        let c = floats(&obj["centre"]);
        let size = floats(&obj["size"]);
        assert!((centre[0] - SHIFT - c[0]).abs() < 1e-9 && (centre[1] - SHIFT - c[1]).abs() < 1e-9, "{obj}");
        // Walls are given along x in Stage and as segments here: compare extents.
        let (along, across) = (2.0 * half[0], 2.0 * half[1]);
        let (sa, sc) = if size[0] >= size[1] || obj["type"] == "box" { (size[0], size[1]) } else { (size[1], size[0]) };
        assert!((along - sa).abs() < 1e-9 && (across - sc).abs() < 1e-9, "{obj}: {along} x {across}");
        if obj["type"] == "box" {
            let h = obj["heading_rad"].as_f64().unwrap();
            assert!((heading - h).abs() < 1e-5, "{obj}: heading {heading}");
        }
    }
}

#[test]
fn laser_and_sonar_agree_with_stage() {
    let r = reference();
    let maze = maze();
    let bearings = floats(&r["laser"]["bearings_rad"]);
    let mut sim = Simulation::new(Arc::clone(&maze), SimParams::exact(), 0).unwrap();
    assert_eq!(sim.laser().bearings().len(), 361);
    for (a, b) in sim.laser().bearings().iter().zip(&bearings) {
        assert!((a - b).abs() < 1e-12);
    }
    let mut exact_1mm = Agreement { n: 0, within: 0 };
    let mut stage_1cm = Agreement { n: 0, within: 0 };
    let mut sonar_exact = Agreement { n: 0, within: 0 };
    let mut sonar_stage = Agreement { n: 0, within: 0 };
    let records = r["records"].as_array().unwrap();
    assert!(records.len() >= 40);
    for rec in records {
        let p = floats(&rec["pose"]);
        sim.reset(0, Some(RobotPose::new(p[0] + SHIFT, p[1] + SHIFT, p[2]))).unwrap();
        sim.sense().unwrap();
        let stage = floats(&rec["laser_ranges"]);
        let exact = floats(&rec["exact_geometry"]["laser_ranges"]);
        for (k, &ours) in sim.laser().ranges().iter().enumerate() {
            exact_1mm.add(ours, exact[k], 1e-3);
            stage_1cm.add(ours, stage[k], 1e-2);
        }
        let exact_sonar = floats(&rec["exact_geometry"]["sonar_ranges_by_index"]);
        for (j, s) in rec["sonar"].as_array().unwrap().iter().enumerate() {
            let index = s["index"].as_u64().unwrap() as usize;
            assert_eq!(index, 8 + j);
            let ours = sim.sonars().ranges()[j];
            sonar_stage.add(ours, s["range"].as_f64().unwrap(), 1e-2);
            sonar_exact.add(ours, exact_sonar[index], 1e-3);
        }
    }
    println!(
        "laser: {}/{} within 1 mm of exact, {}/{} within 1 cm of Stage; sonar: {}/{} exact, {}/{} Stage",
        exact_1mm.within,
        exact_1mm.n,
        stage_1cm.within,
        stage_1cm.n,
        sonar_exact.within,
        sonar_exact.n,
        sonar_stage.within,
        sonar_stage.n
    );
    assert!(exact_1mm.n > 9_000, "only {} rays compared", exact_1mm.n);
    assert!(exact_1mm.share() >= 0.999, "laser vs exact: {}", exact_1mm.share());
    assert!(stage_1cm.share() >= 0.985, "laser vs Stage: {}", stage_1cm.share());
    assert!(sonar_exact.share() >= 0.999, "sonar vs exact: {}", sonar_exact.share());
    assert!(sonar_stage.share() >= 0.985, "sonar vs Stage: {}", sonar_stage.share());
}
