#![allow(clippy::unwrap_used, clippy::needless_range_loop)]
//! The idiotypic network against numbers computed by hand.
//!
//! The paratope of both worked examples is 0.5 everywhere except:
//!   P[i][3] = 0 for every i   (so antigen 3 alone matches nothing: the reset case)
//!   P[3][4] = 0.9             (antibody 3 is alpha for "crowded")
//!   P[5][4] = 0.8, P[5][1] = 0.1
//!   P[7][4] = 0.0             (the G = 0 branch of Eq. 3)
//!   P[9][1] = 1.0             (no stimulation: 1 - P = 0)
//!
//! Every idiotope row of Table 3 sums to 1 over antigens {0, 1, 2, 5}, where alpha = 3's
//! paratope is 0.5, so S2(i) = 0.5 C_i C_alpha for every competitor; I[3] is 1 at antigen 1
//! only, so S3(i) = (1 - P[i][1]) C_i C_alpha.

use idio_core::network::{NetworkParams, initial_concentrations, network_step};
use idio_core::{AntigenSet, IDIOTOPE, Paratope};

const EPS: f64 = 1e-12;

fn paratope() -> Paratope {
    let mut p = [[0.5; 8]; 16];
    for row in p.iter_mut() {
        row[3] = 0.0;
    }
    p[3][4] = 0.9;
    p[5][4] = 0.8;
    p[5][1] = 0.1;
    p[7][4] = 0.0;
    p[9][1] = 1.0;
    Paratope::new("worked example", p).unwrap()
}

fn set(indices: &[i64]) -> AntigenSet {
    AntigenSet::from_indices(indices.iter().copied()).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= EPS * (1.0 + b.abs())
}

#[test]
fn one_iteration_by_hand() {
    // Antigens 0 (object left) and 4 (crowded) present; 4 dominates (priority 3 > 2).
    let step = network_step(&paratope(), &initial_concentrations(), set(&[0, 4]), &NetworkParams::PAPER).unwrap();
    assert_eq!(step.dominant, 4);
    // S1 = 2 P[i][4] + 0.25 P[i][0]:
    //   generic 2(0.5) + 0.25(0.5) = 1.125; i=3: 2(0.9) + 0.125 = 1.925;
    //   i=5: 2(0.8) + 0.125 = 1.725; i=7: G = 0 for the dominant since P[7][4] = 0,
    //   so only 0.25(0.5) = 0.125.
    let generic = [0, 1, 2, 4, 6, 8, 10, 11, 12, 13, 14, 15];
    for &i in &generic {
        assert!(close(step.s1[i], 1.125), "S1[{i}] = {}", step.s1[i]);
    }
    assert!(close(step.s1[3], 1.925));
    assert!(close(step.s1[5], 1.725));
    assert!(close(step.s1[7], 0.125));
    assert!(close(step.s1[9], 1.125));
    assert_eq!(step.alpha, 3);
    // Competitors (all i != 3, S1 > 0): S2 = 0.5; S3 = 1 - P[i][1].
    assert_eq!(step.s2[3], 0.0);
    assert_eq!(step.s3[3], 0.0);
    for i in (0..16).filter(|&i| i != 3) {
        assert!(close(step.s2[i], 0.5), "S2[{i}]");
    }
    assert!(close(step.s3[5], 0.9));
    assert!(close(step.s3[9], 0.0));
    assert!(close(step.s3[0], 0.5));
    // Sg = S1 - 0.65 S2 + S3: generic 1.125 - 0.325 + 0.5 = 1.3; i=3: 1.925;
    // i=5: 1.725 - 0.325 + 0.9 = 2.3; i=7: 0.125 - 0.325 + 0.5 = 0.3; i=9: 0.8.
    assert!(close(step.sg[0], 1.3));
    assert!(close(step.sg[3], 1.925));
    assert!(close(step.sg[5], 2.3));
    assert!(close(step.sg[7], 0.3));
    assert!(close(step.sg[9], 0.8));
    // C' = 1 + 80 Sg - 0.05: generic 104.95; 3: 154.95; 5: 184.95; 7: 24.95; 9: 64.95.
    // Total 12(104.95) + 154.95 + 184.95 + 24.95 + 64.95 = 1689.2; rescaled to 16.
    let total = 1689.2;
    let c = |raw: f64| raw * 16.0 / total;
    assert!(close(step.concentrations[0], c(104.95)));
    assert!(close(step.concentrations[3], c(154.95)));
    assert!(close(step.concentrations[5], c(184.95)));
    assert!(close(step.concentrations[7], c(24.95)));
    assert!(close(step.concentrations[9], c(64.95)));
    assert!(close(step.concentrations.iter().sum::<f64>(), 16.0));
    // Antibody 5's stimulation lifts it over alpha: an idiotypic difference.
    assert_eq!(step.beta, 5);
}

/// Eqs. (6)-(13) written out naively, straight from the paper, for the later iterations.
fn reference(
    p: &Paratope,
    c: &[f64; 16],
    presenting: &[usize],
    d: usize,
    b: f64,
    k1: f64,
    k2: f64,
) -> ([f64; 16], usize, usize) {
    let g = |i: usize, j: usize| {
        if !presenting.contains(&j) {
            0.0
        } else if j == d {
            if p.get(i, d).unwrap() > 0.0 { 2.0 } else { 0.0 }
        } else {
            0.25
        }
    };
    let s1: Vec<f64> = (0..16).map(|i| (0..8).map(|j| p.get(i, j).unwrap() * g(i, j)).sum()).collect();
    let mut alpha = 0;
    for i in 0..16 {
        if s1[i] > s1[alpha] {
            alpha = i;
        }
    }
    let mut next = [0.0; 16];
    for i in 0..16 {
        let h = if i != alpha && s1[i] > 0.0 { 1.0 } else { 0.0 };
        let s2: f64 = (0..8).map(|m| p.get(alpha, m).unwrap() * IDIOTOPE[i][m] * h * c[i] * c[alpha]).sum();
        let s3: f64 = (0..8).map(|m| (1.0 - p.get(i, m).unwrap()) * IDIOTOPE[alpha][m] * h * c[i] * c[alpha]).sum();
        next[i] = (c[i] + b * (s1[i] - k1 * s2 + s3) - k2 * c[i]).max(0.0);
    }
    let total: f64 = next.iter().sum();
    if total == 0.0 {
        next = [1.0; 16];
    } else {
        next.iter_mut().for_each(|x| *x *= 16.0 / total);
    }
    let mut beta = 0;
    for i in 0..16 {
        if next[i] > next[beta] {
            beta = i;
        }
    }
    (next, alpha, beta)
}

#[test]
fn several_iterations_with_changing_antigens() {
    // b = 80, k1 = 3, k2 = 1: strong suppression drives some concentrations below zero,
    // and k2 = 1 makes a step with no match at all empty the network.
    let params = NetworkParams { b: 80.0, k1: 3.0, k2: 1.0 };
    let p = paratope();

    // Iteration 1, antigens {0, 4} as above, C = 1: C' = 80 Sg with Sg = S1 - 3(0.5) + S3:
    //   generic 1.125 - 1.5 + 0.5 = 0.125 -> 10; i=3: 1.925 -> 154; i=5: 1.725 - 1.5 + 0.9
    //   = 1.125 -> 90; i=7: 0.125 - 1.5 + 0.5 = -0.875 -> -70, clamped to 0;
    //   i=9: 1.125 - 1.5 + 0 = -0.375 -> -30, clamped to 0. Total 12(10) + 154 + 90 = 364.
    let s = network_step(&p, &initial_concentrations(), set(&[0, 4]), &params).unwrap();
    assert_eq!(s.concentrations[7], 0.0);
    assert_eq!(s.concentrations[9], 0.0);
    assert!(s.sg[7] < 0.0 && s.sg[9] < 0.0);
    assert!(close(s.concentrations[0], 10.0 * 16.0 / 364.0));
    assert!(close(s.concentrations[3], 154.0 * 16.0 / 364.0));
    assert!(close(s.concentrations[5], 90.0 * 16.0 / 364.0));
    assert_eq!((s.alpha, s.beta), (3, 3));

    // Iterations 2-4 with other antigens, against the naive transcription.
    let mut c = s.concentrations;
    for (presenting, dominant) in [(vec![2usize, 3], 2usize), (vec![1, 4, 7], 4), (vec![0, 4, 5, 6], 6)] {
        let idx: Vec<i64> = presenting.iter().map(|&k| k as i64).collect();
        let got = network_step(&p, &c, set(&idx), &params).unwrap();
        let (want, alpha, beta) = reference(&p, &c, &presenting, dominant, params.b, params.k1, params.k2);
        assert_eq!(got.dominant as usize, dominant);
        assert_eq!((got.alpha as usize, got.beta as usize), (alpha, beta));
        for i in 0..16 {
            assert!(close(got.concentrations[i], want[i]), "C[{i}]: {} vs {}", got.concentrations[i], want[i]);
        }
        c = got.concentrations;
    }

    // Iteration 5: antigen 3 alone. P[i][3] = 0 for all i, so S1 = 0 everywhere, no
    // antibody competes, Sg = 0 and C' = C - 1 C = 0 for all: every concentration has
    // reached 0, so all reset to 1 and beta is the lowest index.
    let s = network_step(&p, &c, set(&[3]), &params).unwrap();
    assert_eq!(s.s1, [0.0; 16]);
    assert_eq!(s.concentrations, [1.0; 16]);
    assert_eq!((s.alpha, s.beta), (0, 0));
}

#[test]
fn explicit_inputs_are_validated() {
    let p = paratope();
    let mut c = initial_concentrations();
    c[4] = -1.0;
    let e = network_step(&p, &c, set(&[3]), &NetworkParams::PAPER).unwrap_err().to_string();
    assert!(e.contains("C[4]"), "{e}");
    c[4] = f64::NAN;
    assert!(network_step(&p, &c, set(&[3]), &NetworkParams::PAPER).is_err());
    let bad = NetworkParams { b: f64::INFINITY, ..NetworkParams::PAPER };
    let e = network_step(&p, &initial_concentrations(), set(&[3]), &bad).unwrap_err().to_string();
    assert!(e.contains("parameter b"), "{e}");
    let e = network_step(&p, &initial_concentrations(), AntigenSet::EMPTY, &NetworkParams::PAPER).unwrap_err();
    assert!(e.to_string().contains("no antigen"));
}
