#![allow(clippy::unwrap_used)]
//! Every model variant changes the network (or the controller) on a crafted case, and only
//! when selected.

mod common;

use idio_core::network::{NetworkParams, initial_concentrations, network_step, network_step_with};
use idio_core::variant::{Competitors, ConcentrationTotal, IdiotypicSums, OpenSpaceRule, Switch, Ties};
use idio_core::{AntigenSet, Controller, ControllerConfig, Paratope, RlScheme, System, Variants};

/// The worked example of `tests/network.rs`: 0.5 everywhere but P[3][4] = 0.9 (alpha for
/// "crowded"), P[5][4] = 0.8, P[7][4] = 0 and P[9][1] = 1.
fn paratope() -> Paratope {
    let mut p = [[0.5; 8]; 16];
    p[3][4] = 0.9;
    p[5][4] = 0.8;
    p[7][4] = 0.0;
    p[9][1] = 1.0;
    Paratope::new("crafted", p).unwrap()
}

fn set(indices: &[i64]) -> AntigenSet {
    AntigenSet::from_indices(indices.iter().copied()).unwrap()
}

fn with(f: impl Fn(&mut Variants)) -> Variants {
    let mut v = Variants::DEFAULT;
    f(&mut v);
    v
}

fn step(v: &Variants, c: &[f64; 16]) -> idio_core::NetworkStep {
    network_step_with(&paratope(), c, set(&[0, 4]), &NetworkParams::PAPER, v, 0).unwrap()
}

#[test]
fn the_default_variants_are_network_step() {
    let c = initial_concentrations();
    assert_eq!(
        step(&Variants::DEFAULT, &c),
        network_step(&paratope(), &c, set(&[0, 4]), &NetworkParams::PAPER).unwrap()
    );
}

#[test]
fn presenting_sums_drop_the_absent_antigens_from_eqs_7_and_8() {
    let c = initial_concentrations();
    let all = step(&Variants::DEFAULT, &c);
    let presenting = step(&with(|v| v.idiotypic_sums = IdiotypicSums::Presenting), &c);
    // Antibody 1's idiotope is 1 at antigen 2 only, which does not present.
    assert!(all.s2[1] > 0.0);
    assert_eq!(presenting.s2[1], 0.0);
    // Antibody 2's is 1 at antigen 0, which presents: the same S2.
    assert_eq!(presenting.s2[2], all.s2[2]);
}

#[test]
fn total_one_rescales_eq_13_to_one() {
    let one = with(|v| v.concentration_total = ConcentrationTotal::One);
    let s = step(&one, &one.initial_concentrations());
    assert!((s.concentrations.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    let n = step(&Variants::DEFAULT, &initial_concentrations());
    assert!((n.concentrations.iter().sum::<f64>() - 16.0).abs() < 1e-9);
    // C_i C_alpha is 1/256 of the default's: S2 shrinks by as much.
    assert!((s.s2[2] * 256.0 - n.s2[2]).abs() < 1e-12);
}

#[test]
fn matching_competitors_leave_out_antibodies_whose_paratope_prefers_another_antigen() {
    let c = initial_concentrations();
    let positive = step(&Variants::DEFAULT, &c);
    let matching = step(&with(|v| v.competitors = Competitors::Matching), &c);
    assert_eq!(positive.alpha, 3);
    // P[7][4] = 0 < P[7][0]: antibody 7 (S1 > 0) competes by default, not when matching.
    assert!(positive.s1[7] > 0.0 && positive.s2[7] > 0.0);
    assert_eq!((matching.s2[7], matching.s3[7]), (0.0, 0.0));
    // P[5][4] = 0.8 >= P[5][0]: antibody 5 matches and competes in both.
    assert_eq!(matching.s2[5], positive.s2[5]);
}

#[test]
fn no_stimulation_zeroes_s3() {
    let c = initial_concentrations();
    assert!(step(&Variants::DEFAULT, &c).s3.iter().any(|&s| s > 0.0));
    let off = step(&with(|v| v.stimulation = Switch::Off), &c);
    assert!(off.s3.iter().all(|&s| s == 0.0));
}

#[test]
fn no_memory_forgets_the_carried_concentrations() {
    let mut carried = initial_concentrations();
    carried[12] = 10.0;
    let remembered = step(&Variants::DEFAULT, &carried);
    let forgetful = with(|v| v.memory = Switch::Off);
    assert_eq!(step(&forgetful, &carried), step(&forgetful, &initial_concentrations()));
    assert_ne!(remembered.concentrations, step(&forgetful, &carried).concentrations);
    assert_eq!(remembered.beta, 12, "the carried concentration wins with memory");
    let sg = step(&forgetful, &carried).sg;
    let best = (0..16).max_by(|&a, &b| sg[a].total_cmp(&sg[b])).unwrap();
    assert_eq!(step(&forgetful, &carried).beta as usize, best, "beta = argmax Sg");
}

#[test]
fn random_ties_draw_among_the_tied_and_the_lowest_index_does_not() {
    let flat = Paratope::new("flat", [[0.5; 8]; 16]).unwrap();
    let random = with(|v| v.ties = Ties::Random);
    let mut alphas = std::collections::BTreeSet::new();
    for seed in 0..40 {
        let c = initial_concentrations();
        let lowest = network_step_with(&flat, &c, set(&[3]), &NetworkParams::PAPER, &Variants::DEFAULT, seed).unwrap();
        assert_eq!(lowest.alpha, 0);
        alphas.insert(network_step_with(&flat, &c, set(&[3]), &NetworkParams::PAPER, &random, seed).unwrap().alpha);
    }
    assert!(alphas.len() > 5, "{alphas:?}");
}

fn controller(system: System, paratope: Paratope, v: Variants) -> Controller {
    let mut cfg = ControllerConfig::new(system, paratope);
    cfg.variants = v;
    Controller::new(cfg, 5).unwrap()
}

#[test]
fn random_ties_put_the_drawn_alpha_first_in_the_ranking() {
    let flat = Paratope::new("flat", [[0.5; 8]; 16]).unwrap();
    let mut c = controller(System::R8, flat, with(|v| v.ties = Ties::Random));
    let mut moved = false;
    for _ in 0..20 {
        let (_, r) = c.step(&common::free()).unwrap();
        assert_eq!(r.ranking[0], r.alpha);
        let mut sorted = r.ranking;
        sorted.sort_unstable();
        assert_eq!(sorted, std::array::from_fn(|i| i as u8));
        moved |= r.alpha != 0;
    }
    assert!(moved);
}

#[test]
fn epsilon_explores_and_zero_never_does() {
    let count = |epsilon: f64| {
        let mut c = controller(System::Id, Paratope::builtin("D1").unwrap(), with(|v| v.epsilon = epsilon));
        (0..200)
            .filter(|_| {
                let (_, r) = c.step(&common::free()).unwrap();
                r.executed != r.network.unwrap().beta
            })
            .count()
    };
    assert_eq!(count(0.0), 0);
    let explored = count(0.5);
    // A uniform draw over 16 antibodies hits beta 1 time in 16.
    assert!((60..=130).contains(&explored), "{explored}");
}

/// The RL verdicts of open-space actions (RL-only executes alpha) along `positions`, each
/// interval with a forward displacement of 0.3 m, and the previous command's turn rate.
fn open_space_verdicts(v: Variants, positions: &[[f64; 2]]) -> Vec<(bool, f64)> {
    let mut c = controller(System::Rl, Paratope::builtin("D1").unwrap(), v);
    let mut out = Vec::new();
    let mut last_turn = 0.0;
    for &p in positions {
        let mut s = common::summary(2.0, 0.0, 2.0, 1.0, 0.3);
        s.position = p;
        let (command, r) = c.step(&s).unwrap();
        if let Some(rl) = r.rl {
            assert_eq!(rl.antigen, 3);
            out.push((rl.success, last_turn));
        }
        last_turn = command.angular.abs();
    }
    out
}

#[test]
fn net_progress_refuses_going_back_and_forth_that_forward_displacement_rewards() {
    let shuttle: Vec<[f64; 2]> = (0..20).map(|k| [0.3 * (k % 2) as f64, 0.0]).collect();
    let line: Vec<[f64; 2]> = (0..20).map(|k| [0.3 * k as f64, 0.0]).collect();
    let progress = |k: f64| {
        with(move |v| {
            v.open_space = OpenSpaceRule::Progress;
            v.progress_k = k;
        })
    };
    assert!(open_space_verdicts(Variants::DEFAULT, &shuttle).iter().all(|&(s, _)| s));
    // The first action has no past to measure from (its origin is where it started).
    assert!(open_space_verdicts(progress(1.0), &shuttle).iter().skip(1).all(|&(s, _)| !s));
    assert!(open_space_verdicts(progress(4.0), &line).iter().all(|&(s, _)| s));
    // The turn-rate limit refuses exactly the progress made while turning faster.
    let limited = with(|v| {
        v.open_space = OpenSpaceRule::ProgressTurn;
        v.turn_limit = 10.0;
    });
    let verdicts = open_space_verdicts(limited, &line);
    assert!(verdicts.iter().any(|&(s, _)| s) && verdicts.iter().any(|&(s, _)| !s), "{verdicts:?}");
    for &(success, turn) in &verdicts {
        assert_eq!(success, turn <= 10f64.to_radians(), "{turn}");
    }
}

#[test]
fn eta_zero_switches_learning_off() {
    let mut cfg = ControllerConfig::new(System::Id, Paratope::builtin("D1").unwrap());
    cfg.rl.scheme = RlScheme::Bounded { eta: 0.0 };
    let mut c = Controller::new(cfg, 1).unwrap();
    let before = c.paratope().clone();
    for k in 0..50 {
        let s = if k % 3 == 0 { common::stalled() } else { common::free() };
        let (_, r) = c.step(&s).unwrap();
        if let Some(rl) = r.rl {
            assert_eq!(rl.tau, 0.0);
        }
    }
    assert_eq!(c.paratope().rows(), before.rows());
}
