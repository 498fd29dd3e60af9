//! External controllers: the episode loop drives a selector made outside the crates through
//! the same iteration as the built-in systems.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use idio_core::selector::{Failure, Observation};
use idio_core::{Paratope, Selector, System};
use idio_sim::{ExternalController, RunSpec, SelectorFactory, SimError, SimParams, run};

/// What the selector saw and heard, shared with the test.
#[derive(Default)]
struct Seen {
    selected: AtomicUsize,
    verdicts: Mutex<Vec<bool>>,
    first: Mutex<Option<(usize, usize, usize, f64)>>,
}

/// Executes alpha, as RL does; or `fail_at` answers `answer` at that iteration.
struct Alpha {
    seen: Arc<Seen>,
    fail_at: Option<(usize, i64)>,
}

impl Selector for Alpha {
    fn name(&self) -> &str {
        "alpha"
    }

    fn select(&mut self, o: &Observation<'_>) -> Result<i64, Failure> {
        self.seen.selected.fetch_add(1, Ordering::Relaxed);
        let mut first = self.seen.first.lock().unwrap();
        if first.is_none() {
            *first = Some((
                o.scans.laser_ranges.len(),
                o.scans.laser_bearings.len(),
                o.scans.sonar_ranges.len(),
                o.scans.time,
            ));
            assert_eq!(o.ranking[0], o.alpha);
            assert!(o.verdict.is_none() && o.previous_success);
        }
        match self.fail_at {
            Some((k, _)) if k == o.iteration && o.iteration == 7 => Err(Failure::new("deliberately")),
            Some((k, answer)) if k == o.iteration => Ok(answer),
            _ => Ok(i64::from(o.alpha)),
        }
    }

    fn learn(&mut self, success: bool) -> Result<(), Failure> {
        self.seen.verdicts.lock().unwrap().push(success);
        Ok(())
    }
}

struct Factory {
    seen: Arc<Seen>,
    fail_at: Option<(usize, i64)>,
}

impl SelectorFactory for Factory {
    fn make(&self, _seed: u64) -> Result<Box<dyn Selector>, SimError> {
        Ok(Box::new(Alpha { seen: Arc::clone(&self.seen), fail_at: self.fail_at }))
    }
}

fn spec(system: System, fail_at: Option<(usize, i64)>) -> (RunSpec, Arc<Seen>) {
    let mut spec = RunSpec::new(common::load("m1.toml"), system, Paratope::builtin("D1").unwrap(), 5);
    spec.sim = SimParams { t_max: 120.0, ..SimParams::default() };
    spec.log = true;
    let seen = Arc::new(Seen::default());
    if system == System::External {
        let factory = Arc::new(Factory { seen: Arc::clone(&seen), fail_at });
        spec.controller =
            Some(ExternalController { name: "alpha".into(), params: serde_json::json!({}), version: None, factory });
    }
    (spec, seen)
}

#[test]
fn an_external_alpha_selector_runs_exactly_as_rl() {
    let (rl, _) = spec(System::Rl, None);
    let (external, seen) = spec(System::External, None);
    let (a, b) = (run(&rl).unwrap(), run(&external).unwrap());
    // The same loop: sensing, antigens, RL (Eq. 14), stall handling and the summary.
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
    let n = b.summary.iterations as usize;
    assert_eq!(seen.selected.load(Ordering::Relaxed), n);
    // One verdict per action: n - 1 before the selections, the last at the end.
    let verdicts = seen.verdicts.lock().unwrap();
    assert_eq!(verdicts.len(), n);
    let log = b.log.unwrap();
    let successes = verdicts.iter().filter(|&&v| v).count() as f64;
    assert!((successes / n as f64 - b.summary.rl_success_alpha).abs() < 1e-12);
    assert_eq!(log.tau[1..].iter().filter(|t| **t > 0.0).count(), verdicts[..n - 1].iter().filter(|&&v| v).count());
    let first = seen.first.lock().unwrap().unwrap();
    assert_eq!(first, (361, 361, 8, 0.0));
}

#[test]
fn a_bad_answer_or_a_failure_names_the_controller_and_the_iteration() {
    for (fail_at, expected) in [
        ((3, 16), "controller alpha: select returned antibody 16, expected an index in 0..15, at iteration 3"),
        ((4, -1), "controller alpha: select returned antibody -1, expected an index in 0..15, at iteration 4"),
        ((7, 0), "controller alpha: deliberately, at iteration 7"),
    ] {
        let (spec, _) = spec(System::External, Some(fail_at));
        let e = run(&spec).unwrap_err();
        assert!(matches!(e, SimError::Core(idio_core::Error::Selector { iteration, .. }) if iteration == fail_at.0));
        assert_eq!(e.to_string(), expected);
    }
}

#[test]
fn a_spec_and_its_system_must_agree_on_the_controller() {
    let (mut external, _) = spec(System::External, None);
    let controller = external.controller.take();
    assert!(run(&external).unwrap_err().to_string().contains("needs its controller"));
    let (mut rl, _) = spec(System::Rl, None);
    rl.controller = controller;
    assert!(run(&rl).unwrap_err().to_string().contains("takes no external controller"));
}
