//! Contact onsets: a robot driven into a wall touches it, in the run summary and in the
//! environment's info alike.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use common::{maze, room};
use idio_core::selector::{Failure, Observation};
use idio_core::{Paratope, Selector, System};
use idio_sim::vector::INFO_FIELDS;
use idio_sim::{Action, Env, EnvConfig, ExternalController, RunSpec, SelectorFactory, SimError, SimParams, run};

/// "Fast centre" (antibody 3), whatever the sensors say.
const STRAIGHT: usize = 3;

struct Straight;

impl Selector for Straight {
    fn name(&self) -> &str {
        "straight"
    }

    fn select(&mut self, _o: &Observation<'_>) -> Result<i64, Failure> {
        Ok(STRAIGHT as i64)
    }

    fn learn(&mut self, _success: bool) -> Result<(), Failure> {
        Ok(())
    }
}

struct Factory;

impl SelectorFactory for Factory {
    fn make(&self, _seed: u64) -> Result<Box<dyn Selector>, SimError> {
        Ok(Box::new(Straight))
    }
}

/// A doorless 4 m room: the run lasts `t_max`, which at half speed reaches the wall ahead
/// in a few seconds and then presses against it.
fn spec() -> RunSpec {
    let m = maze(&room(4.0, (2.0, 2.0, 0.0), ""));
    let mut spec = RunSpec::new(m, System::External, Paratope::builtin("D1").unwrap(), 1);
    spec.sim = SimParams { t_max: 30.0, ..SimParams::exact() };
    spec.controller = Some(ExternalController {
        name: "straight".into(),
        params: serde_json::json!({}),
        version: None,
        factory: Arc::new(Factory),
    });
    spec
}

#[test]
fn a_run_driven_into_a_wall_counts_its_contact() {
    let summary = run(&spec()).unwrap().summary;
    // Pressing on without turning is one unbroken contact.
    assert_eq!(summary.contacts, 1, "{summary:?}");
    assert!(summary.distance < 2.0, "{summary:?}");
}

#[test]
fn the_environments_info_counts_contacts_as_the_run_does() {
    let spec = spec();
    let mut env = Env::new(Arc::clone(&spec.maze), EnvConfig { sim: spec.sim, ..EnvConfig::default() }, 1).unwrap();
    let contacts = INFO_FIELDS.iter().position(|f| f.0 == "contacts").unwrap();
    let mut info = [0.0; INFO_FIELDS.len()];
    let mut onsets = Vec::new();
    while !env.done() {
        env.step(Action::Antibody(STRAIGHT)).unwrap();
        env.info(&mut info);
        onsets.push(info[contacts]);
    }
    assert_eq!(onsets.first(), Some(&0.0));
    assert_eq!(onsets.last(), Some(&f64::from(run(&spec).unwrap().summary.contacts)));
}

#[test]
fn the_stall_count_variant_chooses_what_sigma_counts() {
    use idio_core::variant::StallCount;
    let m = maze(&room(4.0, (2.0, 2.0, 0.0), ""));
    let mut spec = RunSpec::new(m, System::Id, Paratope::builtin("D1").unwrap(), 3);
    spec.sim.t_max = 120.0;
    let base = run(&spec).unwrap().summary;
    assert!(base.stalled_iterations > base.sigma, "a stall lasting one iteration only: {base:?}");
    for (count, expected) in [
        (StallCount::Episodes, base.sigma),
        (StallCount::Iterations, base.stalled_iterations),
        (StallCount::Contacts, base.contacts),
    ] {
        spec.variants.stall_count = count;
        let got = run(&spec).unwrap().summary;
        assert_eq!(got.sigma, expected, "{count:?}");
        // A measurement only: everything else is the same run.
        assert_eq!(RunSummaryRest::of(&got), RunSummaryRest::of(&base), "{count:?}");
    }
}

/// A summary without sigma.
#[derive(Debug, PartialEq)]
struct RunSummaryRest(f64, u32, u32, u32, f64);

impl RunSummaryRest {
    fn of(s: &idio_sim::RunSummary) -> Self {
        RunSummaryRest(s.t, s.stalled_iterations, s.contacts, s.iterations, s.distance)
    }
}
