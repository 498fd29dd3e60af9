//! Every range rule of the controller's parameters: each boundary accepted, and just past
//! it rejected with an error naming the parameter.

use idio_core::controller::{check_interval, check_stall_epsilon};
use idio_core::rng::{MAX_SEED, check_seed};
use idio_core::{ControllerConfig, Error, NetworkParams, Paratope, RlParams, RlScheme, Selection, System};

/// `f` accepts `ok` and rejects `bad` with a message naming `name`.
fn boundary<T: std::fmt::Debug>(name: &str, ok: f64, bad: f64, f: impl Fn(f64) -> Result<T, Error>) {
    if let Err(e) = f(ok) {
        panic!("{name} = {ok} should be accepted: {e}");
    }
    match f(bad) {
        Ok(v) => panic!("{name} = {bad} should be rejected, got {v:?}"),
        Err(e) => assert!(e.to_string().contains(name), "{name} = {bad}: the message does not name it: {e}"),
    }
}

fn network(b: f64, k1: f64, k2: f64) -> Result<(), Error> {
    NetworkParams { b, k1, k2 }.validate()
}

fn next_up(x: f64) -> f64 {
    x.next_up()
}

fn next_down(x: f64) -> f64 {
    x.next_down()
}

#[test]
fn network_constants() {
    let p = NetworkParams::PAPER;
    boundary("b", 0.0, next_down(0.0), |b| network(b, p.k1, p.k2));
    boundary("b", 1e9, next_up(1e9), |b| network(b, p.k1, p.k2));
    boundary("k1", 0.0, -1e-12, |k1| network(p.b, k1, p.k2));
    boundary("k1", 1e9, next_up(1e9), |k1| network(p.b, k1, p.k2));
    boundary("k2", 0.0, -1e-12, |k2| network(p.b, p.k1, k2));
    boundary("k2", 1.0, next_up(1.0), |k2| network(p.b, p.k1, k2));
    for bad in [f64::NAN, f64::INFINITY] {
        assert!(network(bad, p.k1, p.k2).is_err());
    }
}

#[test]
fn rl_rates() {
    let bounded = |eta| RlParams { scheme: RlScheme::Bounded { eta }, ..RlParams::default() }.validate();
    // eta = 0 switches learning off: allowed.
    boundary("eta", 0.0, next_down(0.0), bounded);
    boundary("eta", 1.0, next_up(1.0), bounded);
    let fixed = |magnitude| RlParams { scheme: RlScheme::Fixed { magnitude }, ..RlParams::default() }.validate();
    boundary("magnitude", 0.0, next_down(0.0), fixed);
    boundary("magnitude", 1000.0, next_up(1000.0), fixed);
    let progress = |progress_fraction| RlParams { progress_fraction, ..RlParams::default() }.validate();
    boundary("progress_fraction", 0.0, next_down(0.0), progress);
}

#[test]
fn stall_mu_rates() {
    let stall = |mu| Selection::with_stall_mu(System::R8, Some(mu), None);
    boundary("mu", 0.0, next_down(0.0), stall);
    boundary("mu", 100.0, next_up(100.0), stall);
    let free = |mu| Selection::with_stall_mu(System::R7, None, Some(mu));
    boundary("mu", 0.0, next_down(0.0), free);
    boundary("mu", 100.0, next_up(100.0), free);
    // Only R7-R9 have them.
    let for_system = |system| move |mu| Selection::with_stall_mu(system, Some(mu), None);
    for system in [System::R7, System::R8, System::R9] {
        assert!(for_system(system)(40.0).is_ok());
    }
    for system in [System::Id, System::R1, System::R2, System::R3, System::R4, System::R5, System::R6, System::Rl] {
        let e = for_system(system)(40.0).unwrap_err().to_string();
        assert!(e.contains("mu_stall") && e.contains(system.name()), "{e}");
    }
}

#[test]
fn controller_interval_and_stall_epsilon() {
    boundary("interval", f64::MIN_POSITIVE, 0.0, check_interval);
    boundary("stall_epsilon", 0.0, next_down(0.0), check_stall_epsilon);
    let config = |interval| {
        let mut c = ControllerConfig::new(System::Id, Paratope::builtin("D1")?);
        c.interval = interval;
        c.validate()
    };
    boundary("interval", 0.5, -0.5, config);
}

#[test]
fn seeds_are_below_two_to_the_63() {
    assert_eq!(MAX_SEED, (1u64 << 63) - 1);
    assert_eq!(check_seed(0), Ok(0));
    assert_eq!(check_seed(MAX_SEED), Ok(MAX_SEED));
    let e = check_seed(MAX_SEED + 1).unwrap_err().to_string();
    assert!(e.contains("seed") && e.contains("2**63"), "{e}");
}

#[test]
fn overflowing_network_inputs_are_refused() {
    let p = Paratope::builtin("D1").unwrap();
    let set = idio_core::AntigenSet::from_indices([0, 4]).unwrap();
    let params = NetworkParams::PAPER;
    let fine = idio_core::network_step(&p, &[1.0; 16], set, &params).unwrap();
    assert!(fine.concentrations.iter().all(|c| c.is_finite()));
    // 1e150 squared is finite; 1e155 squared overflows in C_i C_alpha.
    assert!(idio_core::network_step(&p, &[1e150; 16], set, &params).is_ok());
    let e = idio_core::network_step(&p, &[1e308; 16], set, &params).unwrap_err();
    assert!(matches!(e, Error::Overflow { .. }), "{e}");
    assert!(e.to_string().contains("concentrations"), "{e}");
}
