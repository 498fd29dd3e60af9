//! The laser and the rear sonars against Stage 4.3's own scans of its `cave.png` floorplan,
//! noise off, in the world our importer makes of Stage's `cave.world` (the same file Stage
//! ran, with its includes and bitmap, in `tests/data/stage_cave/`).
//!
//! The import keeps Stage's frame (origin at the map centre), so each record's pose is used
//! as it is. `IDIORUST_STAGE_REFERENCE` may point to a directory holding another copy of
//! `stage_scans_cave.json`.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::sync::Arc;

use idio_sim::maze::stage;
use idio_sim::{Maze, RobotPose, SimParams, Simulation};
use serde_json::Value;
use stage_common::{Agreement, floats};

mod stage_common;

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/stage_cave")
}

fn reference() -> Value {
    stage_common::reference(&data(), "stage_scans_cave.json")
}

#[test]
fn the_import_is_the_bitmap_and_the_boundary() {
    let imported = stage::import_world(data().join("cave.world")).unwrap();
    let r = reference();
    let file = &imported.file;
    assert_eq!(imported.dialect, Some(stage::Dialect::Stage34));
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    assert_eq!(file.bounds.min, [-8.0, -8.0]);
    assert_eq!(file.bounds.max, [8.0, 8.0]);
    // The start is the pioneer's pose in the file ([-2.297782 -0.237976 0 4.697268], degrees).
    assert!((file.start.x + 2.297782).abs() < 1e-12 && (file.start.y + 0.237976).abs() < 1e-12);
    assert!((file.start.heading - 4.697268f64.to_radians()).abs() < 1e-12);
    // Every wall pixel once: the boxes' area is the pixels' plus the four strips'.
    let px = 0.032 * 0.032;
    let strips: f64 = r["geometry"]["boundary_strips"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let (a, b) = (floats(&s[0]), floats(&s[1]));
            (b[0] - a[0]) * (b[1] - a[1])
        })
        .sum();
    let area: f64 = file.boxes.iter().map(|b| b.size[0] * b.size[1]).sum();
    let pixels = r["bitmap"]["occupied_pixels"].as_f64().unwrap();
    assert!((area - pixels * px - strips).abs() < 1e-9, "area {area} vs {}", pixels * px + strips);
    assert!(file.boxes.len() < 2000, "{} boxes: the runs were not merged", file.boxes.len());
    // The last four boxes are Stage's strips, exactly.
    for (b, s) in file.boxes[file.boxes.len() - 4..].iter().zip(r["geometry"]["boundary_strips"].as_array().unwrap()) {
        let (lo, hi) = (floats(&s[0]), floats(&s[1]));
        for k in 0..2 {
            assert!((b.centre[k] - (lo[k] + hi[k]) / 2.0).abs() < 1e-12 && (b.size[k] - (hi[k] - lo[k])).abs() < 1e-12);
        }
    }
    // The exported file reloads to the same maze.
    let maze = imported.to_maze().unwrap();
    let again = Maze::from_toml_str(&imported.to_toml(), "cave.toml").unwrap();
    assert_eq!(again.spec, maze.spec);
    assert_eq!(again.solids, maze.solids);
    assert_eq!(again.start, maze.start);
    // `Maze::load` of the world is the import.
    let loaded = Maze::load(data().join("cave.world")).unwrap();
    assert_eq!(loaded.spec, maze.spec);
    assert!(loaded.doors.is_empty());
    println!("cave: {} boxes", file.boxes.len());
}

#[test]
fn laser_and_sonar_agree_with_stage_in_the_cave() {
    let r = reference();
    let maze = Arc::new(stage::import_world(data().join("cave.world")).unwrap().to_maze().unwrap());
    let bearings = floats(&r["laser"]["bearings_rad"]);
    let mut sim = Simulation::new(Arc::clone(&maze), SimParams::exact(), 0).unwrap();
    for (a, b) in sim.laser().bearings().iter().zip(&bearings) {
        assert!((a - b).abs() < 1e-12);
    }
    let mut laser_stage = Agreement::default();
    let mut laser_exact = Agreement::default();
    let mut stage_exact = Agreement::default();
    let mut sonar_stage = Agreement::default();
    let mut sonar_exact = Agreement::default();
    let records = r["records"].as_array().unwrap();
    assert_eq!(records.len(), 40);
    for rec in records {
        let p = floats(&rec["pose"]);
        sim.reset(0, Some(RobotPose::new(p[0], p[1], p[2]))).unwrap();
        sim.sense().unwrap();
        let stage = floats(&rec["laser_ranges"]);
        let exact = floats(&rec["exact_geometry"]["laser_ranges"]);
        for (k, &ours) in sim.laser().ranges().iter().enumerate() {
            laser_stage.add(ours, stage[k], 1e-2);
            laser_exact.add(ours, exact[k], 1e-3);
            stage_exact.add(stage[k], exact[k], 1e-2);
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
        "cave: laser within 1 cm of Stage {}, within 1 mm of exact {}; Stage within 1 cm of exact {}; \
         rear sonar within 1 cm of Stage {}, within 1 mm of exact {}",
        laser_stage.show(),
        laser_exact.show(),
        stage_exact.show(),
        sonar_stage.show(),
        sonar_exact.show()
    );
    assert!(laser_stage.n > 9_000, "only {} rays compared", laser_stage.n);
    assert!(laser_stage.share() >= 0.99, "laser vs Stage: {}", laser_stage.show());
    assert!(sonar_stage.share() >= 0.99, "rear sonar vs Stage: {}", sonar_stage.show());
    assert!(laser_exact.share() >= 0.999, "laser vs exact: {}", laser_exact.show());
    assert!(sonar_exact.share() >= 0.999, "rear sonar vs exact: {}", sonar_exact.show());
}
