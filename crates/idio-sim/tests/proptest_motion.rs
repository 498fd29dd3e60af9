//! Property: random command sequences, at up to 2 m/s and 90 deg/s, in every maze, never
//! leave the robot overlapping anything nor outside the world.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::{Arc, OnceLock};

use idio_core::MotorCommand;
use idio_sim::{Maze, SimParams, Simulation, robot};
use proptest::prelude::*;

fn mazes() -> &'static Vec<Arc<Maze>> {
    static MAZES: OnceLock<Vec<Arc<Maze>>> = OnceLock::new();
    MAZES.get_or_init(|| {
        // Every maze in mazes/, so a new world is covered without touching this test.
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../mazes");
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.ends_with(".toml"))
            .collect();
        names.sort();
        names.iter().map(|n| common::load(n)).collect()
    })
}

fn command() -> impl Strategy<Value = MotorCommand> {
    prop_oneof![
        // Anything up to the limits...
        (-2.0f64..=2.0, -90f64..=90.0).prop_map(|(v, w)| MotorCommand { linear: v, angular: w.to_radians() }),
        // ...and the extremes the antibodies use.
        prop::sample::select(vec![(2.0, 0.0), (1.0, 90.0), (-0.15, -90.0), (-0.15, 90.0), (2.0, -90.0), (0.0, 90.0)])
            .prop_map(|(v, w): (f64, f64)| MotorCommand { linear: v, angular: w.to_radians() }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn never_overlapping_never_outside(
        maze in 0usize..64,
        seed in 0u64..1000,
        commands in prop::collection::vec(command(), 1..120),
    ) {
        let m = &mazes()[maze % mazes().len()];
        let mut sim = Simulation::new(Arc::clone(m), SimParams::default(), seed).unwrap();
        let b = m.bounds;
        for c in commands {
            sim.step(c).unwrap();
            let p = sim.pose();
            prop_assert!(!sim.world().footprint_overlaps(&p), "{}: overlap at {:?}", m.name, p);
            for corner in robot::footprint_corners(&p) {
                prop_assert!(corner[0] > b.min[0] && corner[0] < b.max[0] && corner[1] > b.min[1] && corner[1] < b.max[1],
                    "{}: outside at {:?}", m.name, p);
            }
        }
    }
}
