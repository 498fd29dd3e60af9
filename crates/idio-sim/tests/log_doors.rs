//! The full log's `doors_passed` column on real runs that complete the course: the room the
//! robot is in, counted along the course, against the run's summary.

#![allow(clippy::unwrap_used)]

mod common;

use idio_core::{Paratope, System};
use idio_sim::{RunSpec, SimParams, run};

/// `doors_passed` of a full-log run, with the summary's doors passed and whether it completed.
fn doors(system: System, seed: u64) -> (Vec<u16>, u32, u32, bool) {
    let mut spec = RunSpec::new(common::load("m1.toml"), system, Paratope::builtin("D1").unwrap(), seed);
    spec.sim = SimParams { t_max: 300.0, ..SimParams::default() };
    spec.log_full = true;
    let out = run(&spec).unwrap();
    let log = out.log.unwrap();
    let full = log.full.unwrap();
    assert_eq!(full.doors_passed.len(), log.time.len(), "one entry per iteration");
    (full.doors_passed, out.summary.doors_passed, out.summary.doors_total, out.summary.completed)
}

fn check_course(system: System, seed: u64) {
    let (column, passed, total, completed) = doors(system, seed);
    assert!(completed, "{system:?} seed {seed} completes M1 (the test needs a completed course)");
    assert_eq!(passed, total);
    assert_eq!(column.first(), Some(&0), "the first iteration is in the start room");
    for (i, w) in column.windows(2).enumerate() {
        assert!(w[1] >= w[0], "row {}: doors_passed went down ({} -> {})", i + 1, w[0], w[1]);
        assert!(w[1] - w[0] <= 1, "row {}: more than one door in one iteration ({} -> {})", i + 1, w[0], w[1]);
    }
    let last = u32::from(*column.last().unwrap());
    // The last door can be passed by the last step, after the last sensor read.
    assert!(last == passed || last + 1 == passed, "last row {last}, summary {passed}");
    // Every room of the course is visited, in order: each count from 0 to the last appears.
    for k in 0..=last {
        assert!(column.iter().any(|&d| u32::from(d) == k), "no iteration in room {k}");
    }
}

#[test]
fn doors_passed_follows_the_course_of_a_completed_id_run() {
    check_course(System::Id, 1);
}

#[test]
fn doors_passed_follows_the_course_of_a_completed_r8_run() {
    check_course(System::R8, 1);
}

#[test]
fn the_column_leaves_the_run_as_it_was() {
    // (log_full.rs compares the basic columns; here the summary of a run that stops early.)
    let mut spec = RunSpec::new(common::load("m1.toml"), System::Id, Paratope::builtin("D1").unwrap(), 1);
    spec.sim = SimParams { t_max: 30.0, ..SimParams::default() };
    let summary_only = run(&spec).unwrap();
    assert!(summary_only.log.is_none());
    spec.log_full = true;
    let full = run(&spec).unwrap();
    assert_eq!(summary_only.summary, full.summary);
    let column = full.log.unwrap().full.unwrap().doors_passed;
    let last = u32::from(*column.last().unwrap());
    assert!(last <= full.summary.doors_passed && full.summary.doors_passed <= last + 1);
}
