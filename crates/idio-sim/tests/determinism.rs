//! A run is a pure function of its spec: the same bits on every call and on any number of
//! threads; seeds change the start pose, the noise and the choices.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};

use idio_core::selector::{Failure, Observation};
use idio_core::{Paratope, Selector, System};
use idio_sim::{
    ExternalController, Next, RunOutput, RunSpec, SelectorFactory, SimError, SimParams, run, run_batch, run_stream,
    summary_fields,
};

fn specs() -> Vec<RunSpec> {
    let m1 = common::load("m1.toml");
    let mut out = Vec::new();
    for (k, system) in [System::Id, System::R8, System::R2, System::Rl, System::Rm].into_iter().enumerate() {
        for seed in 1..=3u64 {
            let mut spec = RunSpec::new(Arc::clone(&m1), system, Paratope::builtin("D1").unwrap(), seed);
            spec.sim = SimParams { t_max: 150.0, ..SimParams::default() };
            spec.log = k % 2 == 0;
            out.push(spec);
        }
    }
    out
}

/// Bitwise comparison, NaN included.
fn bits(o: &RunOutput) -> String {
    let mut s = serde_json::to_string(&o.summary).unwrap();
    let f = |v: &[f64]| v.iter().map(|x| x.to_bits().to_string()).collect::<Vec<_>>().join(",");
    s.push_str(&format!("{:x}{:x}", o.summary.t.to_bits(), o.summary.distance.to_bits()));
    if let Some(log) = &o.log {
        s.push_str(&f(&log.x));
        s.push_str(&f(&log.y));
        s.push_str(&f(&log.theta));
        s.push_str(&f(&log.tau));
        s.push_str(&f(&log.concentrations));
        s.push_str(&format!("{:?}{:?}", log.executed, log.presenting));
    }
    s
}

#[test]
fn same_spec_same_bits_on_any_thread_count() {
    let specs = specs();
    let one: Vec<String> = specs.iter().map(|s| bits(&run(s).unwrap())).collect();
    for threads in [1, 2, 3] {
        let batch: Vec<String> = run_batch(&specs, threads).iter().map(|r| bits(r.as_ref().unwrap())).collect();
        assert_eq!(batch, one, "{threads} threads");
    }
    // A second pass is identical too.
    let again: Vec<String> = specs.iter().map(|s| bits(&run(s).unwrap())).collect();
    assert_eq!(again, one);
}

#[test]
fn a_stream_delivers_every_run_once_with_the_same_bits() {
    let specs = specs();
    let one: Vec<String> = specs.iter().map(|s| bits(&run(s).unwrap())).collect();
    for threads in [1, 2, 3, 0] {
        let mut got: Vec<Option<String>> = vec![None; specs.len()];
        let mut stream = run_stream(specs.clone(), threads);
        assert_eq!(stream.remaining(), specs.len());
        loop {
            match stream.next_timeout(std::time::Duration::from_millis(20)) {
                Next::Run(i, r) => {
                    assert!(got[i].is_none(), "run {i} delivered twice");
                    got[i] = Some(bits(&r.unwrap()));
                }
                Next::Waiting => {}
                Next::Done => break,
            }
        }
        assert!(stream.next().is_none());
        let got: Vec<String> = got.into_iter().map(|g| g.expect("every run delivered")).collect();
        assert_eq!(got, one, "{threads} threads");
    }
}

/// Counts the runs that start (each makes its selector) and holds every run but seed 0's at
/// its start until the gate opens; its selector executes alpha, as RL does.
#[derive(Default)]
struct Held {
    started: AtomicUsize,
    open: Mutex<bool>,
    opened: Condvar,
}

impl SelectorFactory for Held {
    fn make(&self, seed: u64) -> Result<Box<dyn Selector>, SimError> {
        self.started.fetch_add(1, Ordering::SeqCst);
        let mut open = self.open.lock().unwrap();
        while seed != 0 && !*open {
            open = self.opened.wait(open).unwrap();
        }
        Ok(Box::new(Alpha))
    }
}

struct Alpha;

impl Selector for Alpha {
    fn name(&self) -> &str {
        "alpha"
    }

    fn select(&mut self, o: &Observation<'_>) -> Result<i64, Failure> {
        Ok(i64::from(o.alpha))
    }

    fn learn(&mut self, _success: bool) -> Result<(), Failure> {
        Ok(())
    }
}

#[test]
fn a_dropped_stream_starts_no_more_runs() {
    let held = Arc::new(Held::default());
    let m1 = common::load("m1.toml");
    let queued: Vec<RunSpec> = (0..64u64)
        .map(|seed| {
            let mut spec = RunSpec::new(Arc::clone(&m1), System::External, Paratope::builtin("D1").unwrap(), seed);
            spec.sim.t_max = 20.0;
            let factory = Arc::clone(&held) as Arc<dyn SelectorFactory>;
            spec.controller =
                Some(ExternalController { name: "held".into(), params: serde_json::json!({}), version: None, factory });
            spec
        })
        .collect();
    let mut stream = run_stream(queued, 2);
    // Only seed 0's run can finish. Before the drop, the other worker may have started seed
    // 1's and the first, once free again, seed 2's: both wait at the gate.
    let (index, first) = stream.next().expect("a first run");
    assert!(index == 0 && first.is_ok());
    drop(stream);
    *held.open.lock().unwrap() = true;
    held.opened.notify_all();
    // A batch on the same pool starts after every run queued before it was taken: the
    // dropped stream's were skipped, not run.
    let out = run_batch(&specs()[..2], 2);
    assert!(out.iter().all(Result::is_ok));
    let started = held.started.load(Ordering::SeqCst);
    assert!((1..=3).contains(&started), "{started} of 64 runs started");
}

#[test]
fn seeds_matter_and_errors_keep_their_place() {
    let specs = specs();
    let a = bits(&run(&specs[0]).unwrap());
    let b = bits(&run(&specs[1]).unwrap());
    assert_ne!(a, b, "I_D with seeds 1 and 2 must differ (start jitter and noise)");
    // A bad spec in the middle of a batch fails alone, in place.
    let mut batch = specs[..3].to_vec();
    batch[1].sim.interval = -1.0;
    let out = run_batch(&batch, 2);
    assert!(out[0].is_ok() && out[1].is_err() && out[2].is_ok());
    assert_eq!(bits(out[2].as_ref().unwrap()), bits(&run(&specs[2]).unwrap()));
}

#[test]
fn logs_are_only_built_when_asked_and_match_the_summary() {
    let specs = specs();
    let with = run(&specs[0]).unwrap();
    let mut no_log = specs[0].clone();
    no_log.log = false;
    let without = run(&no_log).unwrap();
    assert!(without.log.is_none());
    assert_eq!(serde_json::to_string(&with.summary).unwrap(), serde_json::to_string(&without.summary).unwrap());
    let log = with.log.unwrap();
    assert_eq!(log.len(), with.summary.iterations as usize);
    assert_eq!(log.concentrations.len(), 16 * log.len());
    assert!(log.tau[0].is_nan() && log.tau[1].is_finite());
    assert_eq!(log.time[1], 0.5);
    let stalled = log.presenting.iter().filter(|&&b| b & 0b0110_0000 != 0).count();
    assert_eq!(stalled as u32, with.summary.stalled_iterations);
    let differs = log.executed.iter().zip(&log.alpha).filter(|(e, a)| e != a).count();
    assert!((differs as f64 / log.len() as f64 - with.summary.mu_rate).abs() < 1e-12);
    // Other systems log no concentrations.
    let r8 = run(&specs[3]).unwrap();
    assert!(r8.log.is_none());
    let mut r8_spec = specs[3].clone();
    r8_spec.log = true;
    assert!(run(&r8_spec).unwrap().log.unwrap().concentrations.is_empty());
}

#[test]
fn summary_json_has_exactly_the_documented_keys() {
    let out = run(&specs()[0]).unwrap();
    let v = serde_json::to_value(out.summary).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    let mut expected = vec![
        "completed",
        "T",
        "sigma",
        "stalled_iterations",
        "longest_stall",
        "contacts",
        "iterations",
        "mu_rate",
        "mu_rate_stall",
        "mu_rate_stall_recent",
        "mu_rate_free",
        "stall_share",
        "rl_success_alpha",
        "rl_success_alt",
        "rl_success_alt_stall",
        "rl_success_alt_free",
        "rl_success_alpha_stall",
        "rl_success_alpha_free",
        "distance",
        "doors_passed",
        "doors_total",
        "marker_visible_share",
    ];
    expected.sort_unstable();
    assert_eq!(keys, expected);
    // The field list the bindings publish is the serialisation's, in declaration order.
    let fields = summary_fields();
    let mut names: Vec<&str> = fields.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names[..3], ["completed", "T", "sigma"]);
    names.sort_unstable();
    assert_eq!(names, expected);
    let kind = |name: &str| fields.iter().find(|(n, _)| n == name).map(|(_, k)| *k);
    assert_eq!(
        (kind("completed"), kind("T"), kind("sigma"), kind("mu_rate")),
        (Some("bool"), Some("float"), Some("int"), Some("float"))
    );
    assert_eq!(fields.iter().filter(|(_, k)| *k == "int").count(), 7);
    // Rates without a sample are NaN, written as null.
    let mut s = out.summary;
    s.rl_success_alt_stall = f64::NAN;
    assert!(serde_json::to_value(s).unwrap()["rl_success_alt_stall"].is_null());
}
