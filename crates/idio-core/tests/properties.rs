#![allow(clippy::unwrap_used, clippy::needless_range_loop)]
//! Property tests: the network keeps concentrations finite, non-negative and total N; RL
//! never drives P negative; the same seed replays the same decisions; bad paratopes are
//! rejected with errors that say where.

mod common;

use idio_core::network::{NetworkParams, network_step};
use idio_core::{
    AntigenSet, Controller, ControllerConfig, LaserSummary, MarkerObservation, PAPER_SYSTEMS, Paratope, RlParams,
    RlScheme, SensorSummary, System,
};
use proptest::prelude::*;

fn paratope_strategy() -> impl Strategy<Value = Paratope> {
    proptest::collection::vec(0.0f64..=1.0, 128).prop_map(|v| Paratope::from_slice("random", &v, 16, 8).unwrap())
}

fn summary_strategy() -> impl Strategy<Value = SensorSummary> {
    (
        0.0f64..8.0,
        -1.6f64..1.6,
        0.0f64..8.0,
        0.0f64..5.0,
        prop_oneof![Just(0.0), 0.0f64..0.6],
        proptest::option::of((-0.5f64..0.5, 0.0f64..0.5, 0.1f64..8.0)),
        0u32..3,
    )
        .prop_map(|(z_min, bearing, z_av, e_av, dist, marker, doors)| SensorSummary {
            laser: LaserSummary { z_min, z_min_bearing: bearing, z_av, z_max: 8.0, z_max_bearing: -bearing },
            e_av,
            distance_travelled: dist,
            forward_displacement: dist,
            markers: marker.map(|(b, w, r)| MarkerObservation { bearing: b, width: w, range: r }).into_iter().collect(),
            doors_passed: doors,
            position: [0.0, 0.0],
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn concentrations_stay_finite_non_negative_and_total_n(
        p in paratope_strategy(),
        raw in proptest::collection::vec(0.0f64..50.0, 16),
        bits in 1u8..=255,
        b in 0.0f64..400.0,
        k1 in 0.0f64..3.0,
        k2 in 0.0f64..1.0,
        steps in 1usize..20,
    ) {
        let params = NetworkParams { b, k1, k2 };
        let mut c: [f64; 16] = raw.try_into().unwrap();
        let mut presenting = AntigenSet::from_bits(bits);
        for _ in 0..steps {
            let s = network_step(&p, &c, presenting, &params).unwrap();
            prop_assert!(s.concentrations.iter().all(|x| x.is_finite() && *x >= 0.0));
            let total: f64 = s.concentrations.iter().sum();
            prop_assert!((total - 16.0).abs() < 1e-9, "total {}", total);
            prop_assert_eq!(s.beta as usize, argmax(&s.concentrations));
            c = s.concentrations;
            presenting = AntigenSet::from_bits(presenting.bits().rotate_left(1));
        }
    }

    #[test]
    fn rl_never_drives_p_negative(
        p in paratope_strategy(),
        stream in proptest::collection::vec(summary_strategy(), 1..60),
        system in 0usize..11,
        fixed in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let mut cfg = ControllerConfig::new(PAPER_SYSTEMS[system], p);
        if fixed {
            cfg.rl = RlParams { scheme: RlScheme::Fixed { magnitude: 0.3 }, ..RlParams::default() };
        }
        let mut c = Controller::new(cfg, seed).unwrap();
        for s in &stream {
            let (cmd, rec) = c.step(s).unwrap();
            prop_assert!(cmd.linear.is_finite() && cmd.angular.is_finite());
            prop_assert!(cmd.angular.abs() <= 90f64.to_radians() + 1e-12);
            prop_assert!(c.paratope().rows().iter().flatten().all(|&x| x >= 0.0 && x.is_finite()));
            if !fixed {
                prop_assert!(c.paratope().rows().iter().flatten().all(|&x| x <= 1.0));
            }
            if let Some(conc) = rec.concentrations {
                prop_assert!((conc.iter().sum::<f64>() - 16.0).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn same_seed_same_decisions(
        stream in proptest::collection::vec(summary_strategy(), 1..80),
        system in 0usize..11,
        seed in any::<u64>(),
    ) {
        let make = || Controller::new(ControllerConfig::new(PAPER_SYSTEMS[system], Paratope::builtin("D2").unwrap()), seed).unwrap();
        let (mut a, mut b) = (make(), make());
        for s in &stream {
            prop_assert_eq!(a.step(s).unwrap(), b.step(s).unwrap());
        }
        prop_assert_eq!(a.paratope(), b.paratope());
    }
}

fn argmax(v: &[f64; 16]) -> usize {
    (0..16).fold(0, |best, i| if v[i] > v[best] { i } else { best })
}

#[test]
fn builtin_paratopes_are_in_range() {
    for name in ["D1", "D2", "D3", "d1"] {
        let p = Paratope::builtin(name).unwrap();
        assert!(p.rows().iter().flatten().all(|&x| (0.5..=0.75).contains(&x)), "{name}");
    }
    assert_ne!(Paratope::builtin("D1").unwrap().rows(), Paratope::builtin("D2").unwrap().rows());
    let t = Paratope::builtin("D3").unwrap().to_text();
    assert_eq!(Paratope::parse("round trip", &t).unwrap().rows(), Paratope::builtin("D3").unwrap().rows());
}

#[test]
fn bad_paratopes_say_what_and_where() {
    let e = Paratope::from_slice("m", &[0.5; 120], 15, 8).unwrap_err().to_string();
    assert!(e.contains("16 x 8") && e.contains("15 x 8"), "{e}");
    let mut v = vec![0.5; 128];
    v[8 * 3 + 2] = -0.1;
    let e = Paratope::from_slice("m", &v, 16, 8).unwrap_err().to_string();
    assert!(e.contains("P[3, 2]") && e.contains("negative"), "{e}");
    v[8 * 3 + 2] = f64::NAN;
    assert!(Paratope::from_slice("m", &v, 16, 8).unwrap_err().to_string().contains("finite"));
    let text = "0.5 0.5 0.5\n";
    let e = Paratope::parse("f.txt", text).unwrap_err().to_string();
    assert!(e.contains("f.txt, line 1") && e.contains("3 values"), "{e}");
    let e = Paratope::parse("f.txt", "0.5 x 0.5 0.5 0.5 0.5 0.5 0.5\n").unwrap_err().to_string();
    assert!(e.contains("line 1: value 2 (column 5) is not a number") && !e.contains("\"x\""), "{e}");
    assert!(Paratope::parse("f.txt", "").unwrap_err().to_string().contains("0 rows"));
    let e = Paratope::from_name_or_path("D4").unwrap_err().to_string();
    assert!(e.contains("D4"), "{e}");
    // Entries above 1 are rejected under the bounded RL score, allowed under the fixed one.
    let mut big = [[0.5; 8]; 16];
    big[2][7] = 1.5;
    let p = Paratope::new("big", big).unwrap();
    let e = Controller::new(ControllerConfig::new(System::Id, p.clone()), 0).unwrap_err().to_string();
    assert!(e.contains("P[2, 7]") && e.contains("bounded"), "{e}");
    let mut cfg = ControllerConfig::new(System::Id, p);
    cfg.rl.scheme = RlScheme::Fixed { magnitude: 0.1 };
    assert!(Controller::new(cfg, 0).is_ok());
}

#[test]
fn bad_configuration_and_sensors_are_errors() {
    let mut cfg = ControllerConfig::new(System::Id, Paratope::builtin("D1").unwrap());
    cfg.network.k1 = f64::NAN;
    assert!(Controller::new(cfg.clone(), 0).unwrap_err().to_string().contains("k1"));
    cfg.network.k1 = 0.65;
    cfg.interval = 0.0;
    assert!(Controller::new(cfg.clone(), 0).unwrap_err().to_string().contains("interval"));
    cfg.interval = 0.5;
    cfg.rl.scheme = RlScheme::Bounded { eta: -0.1 };
    assert!(Controller::new(cfg.clone(), 0).unwrap_err().to_string().contains("eta"));
    cfg.rl = RlParams::default();
    cfg.selection = Some(idio_core::TABLE4[0]);
    assert!(Controller::new(cfg.clone(), 0).unwrap_err().to_string().contains("selection"));
    cfg.selection = None;
    let mut c = Controller::new(cfg, 0).unwrap();
    let mut s = common::free();
    s.laser.z_av = f64::NAN;
    assert!(c.step(&s).unwrap_err().to_string().contains("laser.z_av"));
}
