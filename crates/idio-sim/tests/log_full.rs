//! The full log (`RunSpec::log_full`): its columns' invariants on real runs of I_D and R8,
//! a replay of the controller for the paratope column, and the basic log and run key left
//! as they were.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use idio_core::{Controller, ControllerConfig, N, NetworkParams, Paratope, System, antigen};
use idio_sim::episode::{FullLog, VERDICT_FAILURE, VERDICT_SUCCESS, VERDICT_UNSCORED};
use idio_sim::{RunLog, RunOutput, RunSpec, SimParams, Simulation, run, spec_key};

fn spec(system: System, seed: u64) -> RunSpec {
    let mut spec = RunSpec::new(common::load("m1.toml"), system, Paratope::builtin("D1").unwrap(), seed);
    spec.sim = SimParams { t_max: 120.0, ..SimParams::default() };
    spec
}

fn full_run(system: System, seed: u64) -> (RunOutput, RunLog, FullLog) {
    let mut s = spec(system, seed);
    s.log_full = true;
    let out = run(&s).unwrap();
    let mut log = out.log.clone().unwrap();
    let full = log.full.take().unwrap();
    (out, log, full)
}

fn row(v: &[f64], i: usize) -> &[f64] {
    &v[N * i..N * (i + 1)]
}

/// Every column has one entry (or sixteen) per iteration.
fn check_lengths(log: &RunLog, full: &FullLog) {
    let n = log.len();
    assert!(n > 10, "a run of {n} iterations");
    for len in [full.rank_executed.len(), full.rank_beta.len(), full.rl_verdict.len(), full.stalled.len()] {
        assert_eq!(len, n);
    }
    assert_eq!(full.stalled_previous.len(), n);
    for len in [full.ranking.len(), full.s1.len(), full.s2.len(), full.s3.len(), full.sg.len()] {
        assert_eq!(len, N * n);
    }
    assert_eq!(full.paratope_dominant.len(), N * n);
    assert_eq!((full.linear.len(), full.angular.len()), (n, n));
    // The command is the executed antibody's: its speed, and its turn rate when fixed.
    for (i, &a) in log.executed.iter().enumerate() {
        let info = &idio_core::ANTIBODIES[a as usize];
        assert_eq!(full.linear[i], info.speed.metres_per_second(), "row {i}");
        if let idio_core::antibody::Turn::Fixed(deg) = info.turn {
            assert_eq!(full.angular[i], deg.to_radians(), "row {i}");
        }
    }
}

/// Ranks, the ranking, the RL verdict and the stall flags, for any system.
fn check_common(out: &RunOutput, log: &RunLog, full: &FullLog) {
    let n = log.len();
    let mut onsets = 0;
    for i in 0..n {
        let ranking = &full.ranking[N * i..N * (i + 1)];
        let mut seen = [false; N];
        for &a in ranking {
            seen[a as usize] = true;
        }
        assert!(seen.iter().all(|&s| s), "row {i}: the ranking is a permutation");
        assert_eq!(ranking[0], log.alpha[i], "row {i}: rank 1 is alpha");
        let s1 = row(&full.s1, i);
        for k in 1..N {
            let (a, b) = (ranking[k - 1] as usize, ranking[k] as usize);
            assert!(s1[a] > s1[b] || (s1[a] == s1[b] && a < b), "row {i}: S1 order at rank {k}");
        }
        let r = full.rank_executed[i];
        assert!((1..=16).contains(&r), "row {i}: rank {r}");
        assert_eq!(ranking[r as usize - 1], log.executed[i], "row {i}: the executed antibody's rank");
        assert_eq!(r == 1, log.executed[i] == log.alpha[i], "row {i}: rank 1 exactly when alpha runs");
        let verdict = full.rl_verdict[i];
        if i == 0 {
            assert_eq!(verdict, VERDICT_UNSCORED, "nothing to judge at the first iteration");
        }
        match verdict {
            VERDICT_UNSCORED => assert!(log.tau[i].is_nan(), "row {i}: unscored, no tau"),
            VERDICT_SUCCESS => assert!(log.tau[i] >= 0.0, "row {i}: a success does not lower P"),
            VERDICT_FAILURE => assert!(log.tau[i] <= 0.0, "row {i}: a failure does not raise P"),
            other => panic!("row {i}: verdict {other}"),
        }
        if i > 0 {
            assert_ne!(verdict, VERDICT_UNSCORED, "row {i}: every later iteration judges the previous");
        }
        assert_eq!(full.stalled[i], log.presenting[i] >> antigen::STALLED & 1 == 1, "row {i}: antigen 5");
        assert_eq!(full.stalled_previous[i], i > 0 && full.stalled[i - 1], "row {i}: the previous flag");
        onsets += u32::from(full.stalled[i] && !full.stalled_previous[i]);
        let column = row(&full.paratope_dominant, i);
        assert!(column.iter().all(|p| p.is_finite() && *p >= 0.0), "row {i}: P[:, d] = {column:?}");
    }
    assert_eq!(onsets, out.summary.sigma, "stall onsets are the summary's sigma");
    let stalled = full.stalled.iter().filter(|&&s| s).count() as u32;
    assert_eq!(stalled, out.summary.stalled_iterations);
}

#[test]
fn id_full_log_holds_the_network_iteration() {
    let p = NetworkParams::PAPER;
    let mut differs = 0;
    for seed in [1, 2] {
        let (out, log, full) = full_run(System::Id, seed);
        check_lengths(&log, &full);
        check_common(&out, &log, &full);
        assert_eq!(full.rank_beta, full.rank_executed, "I_D executes beta");
        let mut before = [1.0; N];
        for i in 0..log.len() {
            let (s1, s2, s3, sg) = (row(&full.s1, i), row(&full.s2, i), row(&full.s3, i), row(&full.sg, i));
            let alpha = log.alpha[i] as usize;
            let after = row(&log.concentrations, i);
            let mut next = [0.0; N];
            for a in 0..N {
                // Eq. (9), in the network's own order of operations.
                assert_eq!(sg[a], s1[a] - p.k1 * s2[a] + s3[a], "row {i}, antibody {a}: Sg");
                if a == alpha || s1[a] <= 0.0 {
                    assert_eq!((s2[a], s3[a]), (0.0, 0.0), "row {i}, antibody {a}: not competing");
                }
                assert!(s2[a] >= 0.0 && s3[a] >= 0.0, "row {i}, antibody {a}: S2 {} S3 {}", s2[a], s3[a]);
                next[a] = (before[a] + p.b * sg[a] - p.k2 * before[a]).max(0.0); // Eq. (11)
            }
            let total: f64 = next.iter().sum();
            for a in 0..N {
                let expect = if total > 0.0 { next[a] * N as f64 / total } else { 1.0 }; // Eq. (13)
                assert!((after[a] - expect).abs() <= 1e-9 * (1.0 + expect), "row {i}, antibody {a}: C");
            }
            // Eq. (12): beta has the highest concentration, ties to the lowest index.
            let beta = log.executed[i] as usize;
            assert!(after.iter().enumerate().all(|(a, &c)| c < after[beta] || (c == after[beta] && a >= beta)));
            before.copy_from_slice(after);
            differs += usize::from(full.rank_executed[i] != 1);
        }
    }
    assert!(differs > 0, "some iteration executes an antibody other than alpha");
}

#[test]
fn r8_full_log_has_ranks_and_no_network() {
    let mut alternatives = 0;
    for seed in [1, 2] {
        let (out, log, full) = full_run(System::R8, seed);
        check_lengths(&log, &full);
        check_common(&out, &log, &full);
        assert!(full.rank_beta.iter().all(|&r| r == 0), "no beta without a network");
        assert!(full.s1.iter().all(|v| v.is_finite()), "S1 exists for every system");
        for column in [&full.s2, &full.s3, &full.sg] {
            assert!(column.iter().all(|v| v.is_nan()), "S2, S3, Sg are NaN without a network");
        }
        assert!(log.concentrations.is_empty());
        alternatives += full.rank_executed.iter().filter(|&&r| r > 1).count();
    }
    assert!(alternatives > 0, "R8 picks alternatives");
}

/// The paratope column and S1 against a controller replayed by hand on the same simulation.
#[test]
fn paratope_column_matches_a_replayed_controller() {
    for system in [System::Id, System::R8] {
        let s = spec(system, 3);
        let (_, log, full) = full_run(system, 3);
        let mut sim = Simulation::new(Arc::clone(&s.maze), s.sim, s.seed).unwrap();
        let mut config = ControllerConfig::new(s.system, s.paratope.clone());
        config.interval = s.sim.interval;
        config.stall_epsilon = s.sim.stall_epsilon;
        let mut controller = Controller::new(config, s.seed).unwrap();
        for i in 0..log.len() {
            let (command, rec) = controller.step(sim.sense().unwrap()).unwrap();
            assert_eq!(rec.executed, log.executed[i], "{system:?} row {i}: the same run");
            let d = rec.dominant as usize;
            let column: Vec<f64> = controller.paratope().rows().iter().map(|r| r[d]).collect();
            assert_eq!(row(&full.paratope_dominant, i), column.as_slice(), "{system:?} row {i}: P[:, d]");
            assert_eq!(row(&full.s1, i), rec.s1.as_slice(), "{system:?} row {i}: S1");
            sim.step(command).unwrap();
        }
    }
}

/// The full log adds columns and nothing else: the summary, the basic columns and their
/// serialisation (which the golden runs hash) are those of a basic log; the key is the same.
#[test]
fn full_log_leaves_the_basic_log_and_the_key_alone() {
    for system in [System::Id, System::R8, System::Rl] {
        let mut basic = spec(system, 4);
        basic.log = true;
        let basic_out = run(&basic).unwrap();
        let basic_log = basic_out.log.clone().unwrap();
        assert!(basic_log.full.is_none(), "a basic log has no full columns");
        let basic_json = serde_json::to_value(&basic_log).unwrap();
        assert!(basic_json.get("full").is_none(), "nor a key for them");

        let (out, mut log, _) = full_run(system, 4);
        assert_eq!(serde_json::to_string(&out.summary).unwrap(), serde_json::to_string(&basic_out.summary).unwrap());
        log.full = None;
        assert_eq!(serde_json::to_value(&log).unwrap(), basic_json, "{system:?}: the basic columns");

        let mut full = spec(system, 4);
        full.log_full = true;
        let plain = spec(system, 4);
        assert_eq!(spec_key(&full).unwrap(), spec_key(&plain).unwrap(), "logging does not change the run");
        assert_eq!(spec_key(&basic).unwrap(), spec_key(&plain).unwrap());
    }
}
