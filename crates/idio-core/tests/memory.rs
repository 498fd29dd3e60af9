#![allow(clippy::unwrap_used)]
//! RM's selection, measured through `Controller` itself as `table4.rs` measures R1-R9:
//! crafted sensor summaries with a known alpha, learning switched off (eta = 0) so the
//! ranking stays put, 120,000 seeded iterations, and chi-square tests at p = 0.001 of what
//! was executed against the shares RM's rule gives, computed here again from Table 2's
//! commands (so a wrong term or weight in the code fails). Each test also checks that the
//! same counts are rejected against a neighbouring rule, so it can fail.

mod common;

use common::{free, stalled};
use idio_core::{
    Controller, ControllerConfig, IterationRecord, MemoryRule, N, Paratope, RlParams, RlScheme, Selection,
    SensorSummary, System,
};

const ITERATIONS: usize = 120_000;

/// Chi-square critical values at p = 0.001 for 1..=15 degrees of freedom.
const CHI2_CRIT_0001: [f64; 15] =
    [10.83, 13.82, 16.27, 18.47, 20.52, 22.46, 24.32, 26.12, 27.88, 29.59, 31.26, 32.91, 34.53, 36.12, 37.70];

/// Table 2's (v m/s, w deg/s) on `common::free()` and `common::stalled()` (Z_max and Z_min
/// straight ahead, no marker: 11 and 13 go straight on at M, 12 turns left at the cap).
const COMMANDS: [(f64, f64); N] = [
    (-0.15, -90.0),
    (0.06, -15.0),
    (0.06, 15.0),
    (1.0, 0.0),
    (1.0, 15.0),
    (1.0, -15.0),
    (0.06, -35.0),
    (0.06, 35.0),
    (1.0, 35.0),
    (1.0, -35.0),
    (-0.15, 90.0),
    (2.0, 0.0),
    (1.0, 90.0),
    (2.0, 0.0),
    (-0.15, -25.0),
    (-0.15, 25.0),
];
/// The spans of Table 2: speeds from -0.15 to M = 2 m/s, turns from -90 to 90 deg/s.
const V_SPAN: f64 = 2.15;
const W_SPAN: f64 = 180.0;

/// As `table4.rs`: open space ranks 15, 14, ..., 0 (alpha 15); a stall ranks 0, 1, ... (alpha 0).
fn paratope() -> Paratope {
    let mut p = [[0.5; 8]; 16];
    for (i, row) in p.iter_mut().enumerate() {
        row[3] = 0.1 + 0.05 * i as f64;
        row[5] = 0.9 - 0.05 * i as f64;
    }
    Paratope::new("memory test", p).unwrap()
}

fn rule(mu_stall: f64, mu_free: f64, weights: [f64; 3], decay: f64) -> MemoryRule {
    let [memory_weight, match_weight, similarity_weight] = weights;
    MemoryRule { mu_stall, mu_free, decay, memory_weight, match_weight, similarity_weight }
}

fn controller(rule: MemoryRule, seed: u64) -> Controller {
    let mut cfg = ControllerConfig::new(System::Rm, paratope());
    cfg.rl = RlParams { scheme: RlScheme::Bounded { eta: 0.0 }, ..RlParams::default() };
    cfg.selection = Some(Selection::Memory(rule));
    Controller::new(cfg, seed).unwrap()
}

fn run(rule: MemoryRule, stream: impl Fn(usize) -> SensorSummary, n: usize) -> Vec<IterationRecord> {
    let mut c = controller(rule, 20_091_234);
    (0..n).map(|k| c.step(&stream(k)).unwrap().1).collect()
}

/// RM's shares of the alternatives, written out again: a softmax over every antibody but
/// alpha of w_m m_i / max m + w_s S1_i / max S1 + w_a (1 - |command_i - command_alpha| / sqrt 2).
fn shares(alpha: usize, s1: &[f64; N], trace: &[f64; N], weights: [f64; 3]) -> [f64; N] {
    let candidates = || (0..N).filter(move |&j| j != alpha);
    let top = |v: &[f64; N]| candidates().map(|j| v[j]).fold(0.0, f64::max);
    let (top_m, top_s) = (top(trace), top(s1));
    let (va, wa) = COMMANDS[alpha];
    let score = |i: usize| {
        let (v, w) = COMMANDS[i];
        let distance = (((v - va) / V_SPAN).powi(2) + ((w - wa) / W_SPAN).powi(2)).sqrt();
        let m = if top_m > 0.0 { trace[i] / top_m } else { 0.0 };
        weights[0] * m + weights[1] * s1[i] / top_s + weights[2] * (1.0 - distance / 2f64.sqrt())
    };
    let total: f64 = candidates().map(|j| score(j).exp()).sum();
    std::array::from_fn(|i| if i == alpha { 0.0 } else { score(i).exp() / total })
}

/// Pearson's chi-square of counts against expected counts; categories expected empty must
/// be empty.
fn consistent(counts: &[f64], expected: &[f64]) -> bool {
    let (mut stat, mut df) = (0.0, 0usize);
    for (&c, &e) in counts.iter().zip(expected) {
        if e == 0.0 {
            assert_eq!(c, 0.0, "a category with zero probability was drawn");
            continue;
        }
        stat += (c - e).powi(2) / e;
        df += 1;
    }
    let df = df.saturating_sub(1);
    df == 0 || stat < CHI2_CRIT_0001[df - 1]
}

fn executed_counts<'a>(records: impl Iterator<Item = &'a IterationRecord>) -> Vec<f64> {
    let mut counts = vec![0.0; N];
    for r in records {
        counts[r.executed as usize] += 1.0;
    }
    counts
}

/// Expected counts of `n` draws with alpha at `100 - mu` percent and the alternatives at
/// `mu` times `alternatives`.
fn expected(n: usize, alpha: usize, mu: f64, alternatives: &[f64; N]) -> Vec<f64> {
    (0..N).map(|i| n as f64 * if i == alpha { 1.0 - mu / 100.0 } else { mu / 100.0 * alternatives[i] }).collect()
}

#[test]
fn the_stall_and_free_mu_rates_follow_r7_r9_s_stall_condition() {
    // Stalled, free (stalled only at the previous iteration), free, free: as for R7-R9.
    let pattern = |k: usize| if k % 4 == 0 && k > 0 { stalled() } else { free() };
    let recs = run(rule(40.0, 10.0, [1.0, 1.0, 1.0], 0.95), pattern, 2 * ITERATIONS);
    let recent: Vec<&IterationRecord> = recs.iter().filter(|r| r.stall_condition).collect();
    let calm: Vec<&IterationRecord> = recs.iter().filter(|r| !r.stall_condition).collect();
    assert!(recent.iter().any(|r| !r.stalled) && recent.iter().any(|r| r.stalled));
    for (name, group, mu, other) in [("stall", &recent, 40.0, 10.0), ("free", &calm, 10.0, 40.0)] {
        let differs = group.iter().filter(|r| r.differs).count() as f64;
        let counts = [group.len() as f64 - differs, differs];
        let n = group.len() as f64;
        let share = |mu: f64| [n * (1.0 - mu / 100.0), n * mu / 100.0];
        assert!(consistent(&counts, &share(mu)), "{name}: {counts:?}");
        assert!(!consistent(&counts, &share(other)), "{name} fits the other rate");
    }
    assert!(recs.iter().all(|r| r.differs == (r.executed != r.alpha)));
}

#[test]
fn without_memory_the_alternatives_follow_match_and_similarity() {
    let weights = [0.0, 2.0, 3.0];
    let recs = run(rule(50.0, 30.0, weights, 0.95), |_| free(), ITERATIONS);
    let alpha = recs[0].alpha as usize;
    assert_eq!(alpha, 15);
    let counts = executed_counts(recs.iter());
    let rm = shares(alpha, &recs[0].s1, &[0.0; N], weights);
    assert!(consistent(&counts, &expected(ITERATIONS, alpha, 30.0, &rm)), "{counts:?}");
    // Neither R1's equal shares nor the rule without its similarity term fits.
    let uniform: [f64; N] = std::array::from_fn(|i| if i == alpha { 0.0 } else { 1.0 / 15.0 });
    assert!(!consistent(&counts, &expected(ITERATIONS, alpha, 30.0, &uniform)));
    let no_similarity = shares(alpha, &recs[0].s1, &[0.0; N], [0.0, 2.0, 0.0]);
    assert!(!consistent(&counts, &expected(ITERATIONS, alpha, 30.0, &no_similarity)));
    // Reverse 1 (14) is the second best match and the most similar command to alpha's
    // (reverse 2): it is drawn more often than the fast 13 and 11, good matches too.
    assert!(counts[14] > counts[13] && counts[14] > counts[11], "{counts:?}");
}

#[test]
fn with_memory_the_draw_follows_the_usage_memory_and_the_memory_decays() {
    let (weights, decay) = ([3.0, 1.0, 1.0], 0.9);
    let mut c = controller(rule(50.0, 30.0, weights, decay), 7);
    let (mut counts, mut rm, mut forgetful) = (vec![0.0; N], vec![0.0; N], vec![0.0; N]);
    let mut trace = [0.0; N];
    for _ in 0..ITERATIONS {
        assert_eq!(c.memory(), Some(&trace));
        let before = trace;
        let r = c.step(&free()).unwrap().1;
        let alpha = r.alpha as usize;
        counts[r.executed as usize] += 1.0;
        // The expected draw given this iteration's memory, with and without its term.
        let p = shares(alpha, &r.s1, &before, weights);
        let q = shares(alpha, &r.s1, &before, [0.0, 1.0, 1.0]);
        for i in 0..N {
            let a = if i == alpha { 0.7 } else { 0.0 };
            rm[i] += a + 0.3 * p[i];
            forgetful[i] += a + 0.3 * q[i];
        }
        // m <- decay m + [executed], in the order the controller computes it.
        for (i, m) in trace.iter_mut().enumerate() {
            *m = decay * *m + if i == r.executed as usize { 1.0 } else { 0.0 };
        }
    }
    assert!(consistent(&counts, &rm), "{counts:?} against {rm:?}");
    assert!(!consistent(&counts, &forgetful), "the memory term makes no difference");
}

#[test]
fn a_seed_replays_rm_and_another_seed_does_not() {
    let pattern = |k: usize| if k % 5 == 0 { stalled() } else { free() };
    let r = MemoryRule { mu_stall: 40.0, mu_free: 20.0, ..MemoryRule::DEFAULT };
    let replay = |seed: u64| {
        let mut c = controller(r, seed);
        (0..2000).map(|k| c.step(&pattern(k)).unwrap().1).collect::<Vec<_>>()
    };
    let first = replay(3);
    assert_eq!(first, replay(3));
    let other = replay(4);
    assert_ne!(
        first.iter().map(|r| r.executed).collect::<Vec<_>>(),
        other.iter().map(|r| r.executed).collect::<Vec<_>>()
    );
    // RM keeps no concentrations and draws its alternatives; the other systems have no memory.
    assert!(first.iter().all(|r| r.concentrations.is_none() && r.network.is_none()));
    assert!(first.iter().any(|r| r.differs));
    let id = Controller::new(ControllerConfig::new(System::Id, paratope()), 1).unwrap();
    assert_eq!(id.memory(), None);
}

#[test]
fn rm_runs_with_its_default_rule_and_refuses_the_others() {
    let mut c = Controller::new(ControllerConfig::new(System::Rm, paratope()), 5).unwrap();
    assert_eq!(c.memory(), Some(&[0.0; N]));
    let r = c.step(&free()).unwrap().1;
    assert_eq!(c.memory().unwrap()[r.executed as usize], 1.0);
    let mut cfg = ControllerConfig::new(System::Rm, paratope());
    cfg.selection = System::R8.table4();
    assert!(Controller::new(cfg, 1).unwrap_err().to_string().contains("selection"));
    let mut cfg = ControllerConfig::new(System::R8, paratope());
    cfg.selection = Some(Selection::Memory(MemoryRule::DEFAULT));
    assert!(Controller::new(cfg, 1).unwrap_err().to_string().contains("selection"));
    let mut cfg = ControllerConfig::new(System::Rm, paratope());
    cfg.selection = Some(Selection::Memory(MemoryRule { memory_weight: -1.0, ..MemoryRule::DEFAULT }));
    assert!(Controller::new(cfg, 1).unwrap_err().to_string().contains("memory_weight"));
}
