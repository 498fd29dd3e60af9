#![allow(clippy::unwrap_used)]
//! Table 4's selection frequencies, measured through `Controller` itself: crafted sensor
//! summaries with known alpha and 2nd-4th best, learning switched off (eta = 0) so the
//! ranking stays put, 100,000+ seeded iterations per system, and a chi-square test of the
//! executed antibodies' ranks against the table at p = 0.001. Each test also checks that
//! the same counts are rejected against a neighbouring row, so it can fail.

mod common;

use common::{free, stalled, summary};
use idio_core::{
    Controller, ControllerConfig, IterationRecord, Paratope, RlParams, RlScheme, SensorSummary, System, TABLE4,
};

const ITERATIONS: usize = 120_000;

/// Table 4 of the paper, written out again here (percent of alpha, 2nd, 3rd, 4th best) so
/// that a swapped or mistyped row in the code fails these tests.
const R3: [f64; 4] = [80.0, 20.0, 0.0, 0.0];
const R4: [f64; 4] = [80.0, 10.0, 10.0, 0.0];
const R5: [f64; 4] = [80.0, 10.0, 5.0, 5.0];
const R6_UNSUCCESSFUL: [f64; 4] = [72.0, 14.0, 7.0, 7.0];
const R6_SUCCESSFUL: [f64; 4] = [86.0, 7.0, 3.5, 3.5];
const R7_STALL: [f64; 4] = [67.0, 16.5, 8.25, 8.25];
const R7_OTHERWISE: [f64; 4] = [85.0, 7.5, 3.75, 3.75];
const R8_STALL: [f64; 4] = [50.0, 25.0, 12.5, 12.5];
const R8_OTHERWISE: [f64; 4] = [87.0, 6.5, 3.25, 3.25];
const R9_STALL: [f64; 4] = [25.0, 37.5, 18.75, 18.75];
const R9_OTHERWISE: [f64; 4] = [98.0, 1.0, 0.5, 0.5];

/// Chi-square critical values at p = 0.001 for 1..=15 degrees of freedom.
const CHI2_CRIT_0001: [f64; 15] =
    [10.83, 13.82, 16.27, 18.47, 20.52, 22.46, 24.32, 26.12, 27.88, 29.59, 31.26, 32.91, 34.53, 36.12, 37.70];

/// P[i][3] rises with i and P[i][5] falls with i, so for open space (antigen 3 alone) the
/// ranking is 15, 14, 13, ... and for a stall ({3, 5}, S1 = 2 P[i][5] + 0.25 P[i][3]) it
/// is 0, 1, 2, ...
fn paratope() -> Paratope {
    let mut p = [[0.5; 8]; 16];
    for (i, row) in p.iter_mut().enumerate() {
        row[3] = 0.1 + 0.05 * i as f64;
        row[5] = 0.9 - 0.05 * i as f64;
    }
    Paratope::new("table 4 test", p).unwrap()
}

fn controller(system: System) -> Controller {
    let mut cfg = ControllerConfig::new(system, paratope());
    cfg.rl = RlParams { scheme: RlScheme::Bounded { eta: 0.0 }, ..RlParams::default() };
    Controller::new(cfg, 20_091_234).unwrap()
}

/// The rank (0 = alpha) of the executed antibody.
fn rank_of(r: &IterationRecord) -> usize {
    r.ranking.iter().position(|&a| a == r.executed).unwrap()
}

/// Chi-square statistic of counts against expected shares (percent); categories with zero
/// expectation must be empty.
fn chi2(counts: &[u64], shares: &[f64]) -> (f64, usize) {
    let n: u64 = counts.iter().sum();
    let (mut stat, mut df) = (0.0, 0usize);
    for (&c, &s) in counts.iter().zip(shares) {
        if s == 0.0 {
            assert_eq!(c, 0, "a category with zero probability was drawn");
            continue;
        }
        let e = n as f64 * s / 100.0;
        stat += (c as f64 - e).powi(2) / e;
        df += 1;
    }
    (stat, df.saturating_sub(1))
}

fn consistent(counts: &[u64], shares: &[f64]) -> bool {
    let (stat, df) = chi2(counts, shares);
    df == 0 || stat < CHI2_CRIT_0001[df - 1]
}

/// Shares over ranks 0..4 (alpha, 2nd, 3rd, 4th, any other) of a Table 4 row.
fn ranked_shares(row: &[f64; 4]) -> Vec<f64> {
    vec![row[0], row[1], row[2], row[3], 0.0]
}

fn rank_counts<'a>(records: impl Iterator<Item = &'a IterationRecord>) -> Vec<u64> {
    let mut counts = vec![0u64; 5];
    for r in records {
        counts[rank_of(r).min(4)] += 1;
    }
    counts
}

fn run(system: System, stream: impl Fn(usize) -> SensorSummary, n: usize) -> Vec<IterationRecord> {
    let mut c = controller(system);
    (0..n).map(|k| c.step(&stream(k)).unwrap().1).collect()
}

#[test]
fn crafted_rankings_are_as_designed() {
    let r = run(System::R3, |k| if k == 0 { free() } else { stalled() }, 2);
    let open: Vec<u8> = (0..16).rev().collect();
    let stall: Vec<u8> = (0..16).collect();
    assert_eq!(r[0].ranking.to_vec(), open);
    assert_eq!(r[1].dominant, 5);
    assert_eq!(r[1].ranking.to_vec(), stall);
}

#[test]
fn r1_any_other_with_equal_probability() {
    let recs = run(System::R1, |_| free(), ITERATIONS);
    let alpha = recs[0].alpha;
    let mut counts = vec![0u64; 16];
    for r in &recs {
        counts[r.executed as usize] += 1;
    }
    let shares: Vec<f64> = (0..16).map(|i| if i == alpha as usize { 80.0 } else { 20.0 / 15.0 }).collect();
    assert!(consistent(&counts, &shares), "{counts:?}");
    // R3's row (all 20% on the 2nd best) must be rejected.
    let mut r3 = [0.0; 16];
    r3[alpha as usize] = 80.0;
    r3[recs[0].ranking[1] as usize] = 20.0;
    let swapped: Vec<f64> = r3.iter().map(|&s| if s == 0.0 { 1e-9 } else { s }).collect();
    assert!(!consistent(&counts, &swapped));
}

#[test]
fn r2_follows_v_renormalised_without_alpha() {
    let recs = run(System::R2, |_| free(), ITERATIONS);
    let p = paratope();
    let alpha = recs[0].alpha as usize;
    let total: f64 = (0..16).filter(|&j| j != alpha).map(|j| p.get(j, 3).unwrap()).sum();
    let shares: Vec<f64> =
        (0..16).map(|i| if i == alpha { 80.0 } else { 20.0 * p.get(i, 3).unwrap() / total }).collect();
    let mut counts = vec![0u64; 16];
    for r in &recs {
        counts[r.executed as usize] += 1;
    }
    assert!(consistent(&counts, &shares), "{counts:?}");
    // R1's equal shares must be rejected (P[i][3] ranges over 0.1..0.85).
    let uniform: Vec<f64> = (0..16).map(|i| if i == alpha { 80.0 } else { 20.0 / 15.0 }).collect();
    assert!(!consistent(&counts, &uniform));
}

#[test]
fn the_code_holds_table4() {
    let ranked = |row: [f64; 4]| idio_core::Regime {
        alpha: row[0],
        alternative: idio_core::Alternative::Ranked([row[1], row[2], row[3]]),
    };
    use idio_core::Selection::{Always, PreviousSuccess, Stall};
    assert_eq!(TABLE4[2], Always(ranked(R3)));
    assert_eq!(TABLE4[3], Always(ranked(R4)));
    assert_eq!(TABLE4[4], Always(ranked(R5)));
    assert_eq!(TABLE4[5], PreviousSuccess { unsuccessful: ranked(R6_UNSUCCESSFUL), successful: ranked(R6_SUCCESSFUL) });
    assert_eq!(TABLE4[6], Stall { stalled: ranked(R7_STALL), otherwise: ranked(R7_OTHERWISE) });
    assert_eq!(TABLE4[7], Stall { stalled: ranked(R8_STALL), otherwise: ranked(R8_OTHERWISE) });
    assert_eq!(TABLE4[8], Stall { stalled: ranked(R9_STALL), otherwise: ranked(R9_OTHERWISE) });
}

#[test]
fn r3_r4_r5_ranked_alternatives() {
    for (system, row, wrong) in [(System::R3, R3, R4), (System::R4, R4, R5), (System::R5, R5, R4)] {
        let counts = rank_counts(run(system, |_| free(), ITERATIONS).iter());
        assert!(consistent(&counts, &ranked_shares(&row)), "{system}: {counts:?}");
        // The neighbouring row must not fit.
        let wrong: Vec<f64> = ranked_shares(&wrong).iter().map(|&s| s.max(1e-9)).collect();
        assert!(!consistent(&counts, &wrong), "{system} fits the neighbouring row");
    }
}

#[test]
fn r6_by_previous_success() {
    let (unsuccessful, successful) = (R6_UNSUCCESSFUL, R6_SUCCESSFUL);
    // Open space with full forward progress: every previous action was a success.
    let ok = run(System::R6, |_| free(), ITERATIONS);
    assert!(ok.iter().skip(1).all(|r| r.rl.unwrap().success));
    let counts = rank_counts(ok.iter());
    assert!(consistent(&counts, &ranked_shares(&successful)), "{counts:?}");
    assert!(!consistent(&counts, &ranked_shares(&unsuccessful)));
    // Moving but without progress: every previous action failed (the first iteration
    // counts as after a success and is left out).
    let poor = |_| summary(2.0, 0.0, 2.0, 1.0, 0.1);
    let fail = run(System::R6, poor, ITERATIONS + 1);
    assert!(fail.iter().skip(1).all(|r| !r.rl.unwrap().success && !r.stalled));
    let counts = rank_counts(fail.iter().skip(1));
    assert!(consistent(&counts, &ranked_shares(&unsuccessful)), "{counts:?}");
    assert!(!consistent(&counts, &ranked_shares(&successful)));
}

#[test]
fn r7_r8_r9_by_stall_now_or_at_the_previous_iteration() {
    // Pattern: stalled, free (stalled only at the previous iteration), free, free.
    let pattern = |k: usize| if k % 4 == 0 && k > 0 { stalled() } else { free() };
    let rows = [
        (System::R7, R7_STALL, R7_OTHERWISE, R8_STALL),
        (System::R8, R8_STALL, R8_OTHERWISE, R9_STALL),
        (System::R9, R9_STALL, R9_OTHERWISE, R8_STALL),
    ];
    for (system, st, otherwise, neighbour) in rows {
        let recs = run(system, pattern, 4 * ITERATIONS / 2);
        let now: Vec<&IterationRecord> = recs.iter().filter(|r| r.stalled).collect();
        let previous: Vec<&IterationRecord> = recs.iter().filter(|r| !r.stalled && r.stall_condition).collect();
        let calm: Vec<&IterationRecord> = recs.iter().filter(|r| !r.stall_condition).collect();
        assert!(now.iter().all(|r| r.dominant == 5));
        assert!(previous.iter().all(|r| r.dominant == 3));
        assert!(now.len() > 50_000 / 2 && previous.len() > 50_000 / 2);
        for (name, group, shares, wrong) in [
            ("stalled now", &now, &st, &otherwise),
            ("stalled at the previous iteration only", &previous, &st, &otherwise),
            ("free", &calm, &otherwise, &st),
        ] {
            let counts = rank_counts(group.iter().copied());
            assert!(consistent(&counts, &ranked_shares(shares)), "{system} {name}: {counts:?}");
            assert!(!consistent(&counts, &ranked_shares(wrong)), "{system} {name} fits the other regime");
        }
        // And the neighbouring system's stall row must not fit this one's stall counts.
        let counts = rank_counts(now.iter().copied());
        assert!(!consistent(&counts, &ranked_shares(&neighbour)), "{system} fits a neighbour's stall row");
    }
}

#[test]
fn rl_only_and_id_are_deterministic_systems() {
    let recs = run(System::Rl, |_| free(), 1000);
    assert!(recs.iter().all(|r| r.executed == r.alpha && !r.differs));
    let stream = |k: usize| if k % 3 == 0 { stalled() } else { free() };
    let recs = run(System::Id, stream, 1000);
    assert!(recs.iter().all(|r| r.concentrations.is_some()));
    // No random choice in I_D: another seed replays the same decisions.
    let mut cfg = ControllerConfig::new(System::Id, paratope());
    cfg.rl = RlParams { scheme: RlScheme::Bounded { eta: 0.0 }, ..RlParams::default() };
    let mut other = Controller::new(cfg, 99).unwrap();
    let again: Vec<IterationRecord> = (0..1000).map(|k| other.step(&stream(k)).unwrap().1).collect();
    assert_eq!(recs, again);
}
