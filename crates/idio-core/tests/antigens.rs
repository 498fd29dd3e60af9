#![allow(clippy::unwrap_used)]
//! Antigen detection: every row of Table 1, its boundaries, the mirrored sectors, several
//! antigens at once and the dominant choice.

mod common;

use common::{summary, with_marker};
use idio_core::antigen::{self, AntigenSet, detect, sector};
use idio_core::{ANTIGENS, LaserSummary};

fn set(indices: &[i64]) -> AntigenSet {
    AntigenSet::from_indices(indices.iter().copied()).unwrap()
}

#[test]
fn table1_priorities() {
    let p: Vec<u8> = ANTIGENS.iter().map(|a| a.priority).collect();
    assert_eq!(p, [2, 2, 2, 0, 3, 4, 5, 1]);
}

#[test]
fn each_row_of_table1() {
    // 0, 1, 2: object left / centre / right (left is positive bearing, robot frame).
    assert_eq!(detect(&summary(0.3, 60.0, 2.0, 1.0, 0.5), false), set(&[0, 3]));
    assert_eq!(detect(&summary(0.3, 0.0, 2.0, 1.0, 0.5), false), set(&[1, 3]));
    assert_eq!(detect(&summary(0.3, -60.0, 2.0, 1.0, 0.5), false), set(&[2, 3]));
    // 3 and 4: Z_av threshold.
    assert_eq!(detect(&summary(1.0, 0.0, 0.44, 1.0, 0.5), false), set(&[4]));
    assert_eq!(detect(&summary(1.0, 0.0, 0.46, 1.0, 0.5), false), set(&[3]));
    // 5: stalled; 6: stalled with E_av < 0.35 m (6 implies 5).
    assert_eq!(detect(&summary(1.0, 0.0, 2.0, 1.0, 0.0), true), set(&[3, 5]));
    assert_eq!(detect(&summary(1.0, 0.0, 2.0, 0.2, 0.0), true), set(&[3, 5, 6]));
    // E_av low but not stalled: neither.
    assert_eq!(detect(&summary(1.0, 0.0, 2.0, 0.2, 0.5), false), set(&[3]));
    // 7: a marker is seen.
    assert_eq!(detect(&with_marker(summary(1.0, 0.0, 2.0, 1.0, 0.5), 5.0, 0.1, 3.0), false), set(&[3, 7]));
}

#[test]
fn boundaries() {
    // Z_min < 0.55 m is near; exactly 0.55 is not.
    assert!(detect(&summary(0.5499, 0.0, 2.0, 1.0, 0.5), false).contains(1));
    assert!(!detect(&summary(0.55, 0.0, 2.0, 1.0, 0.5), false).contains(1));
    // Z_av >= 0.45 m is open space; below is crowded.
    assert!(detect(&summary(1.0, 0.0, 0.45, 1.0, 0.5), false).contains(3));
    assert!(detect(&summary(1.0, 0.0, 0.4499, 1.0, 0.5), false).contains(4));
    // E_av < 0.35 m blocks behind; exactly 0.35 does not.
    assert!(detect(&summary(1.0, 0.0, 2.0, 0.3499, 0.0), true).contains(6));
    assert!(!detect(&summary(1.0, 0.0, 2.0, 0.35, 0.0), true).contains(6));
}

#[test]
fn mirrored_sectors() {
    // Sectors 1-2 are the left (+90..+30), 3-4 the centre, 5-6 the right (-30..-90).
    assert_eq!(sector(89f64.to_radians()), 1);
    assert_eq!(sector(45f64.to_radians()), 2);
    assert_eq!(sector(10f64.to_radians()), 3);
    assert_eq!(sector(-10f64.to_radians()), 4);
    assert_eq!(sector(-45f64.to_radians()), 5);
    assert_eq!(sector(-89f64.to_radians()), 6);
    // Exactly +-30 deg is outer (Table 1 prints the centre as -29..29).
    assert_eq!(sector(30f64.to_radians()), 2);
    assert_eq!(sector(-30f64.to_radians()), 5);
    assert_eq!(sector(29.9f64.to_radians()), 3);
    assert_eq!(sector(-29.9f64.to_radians()), 4);
    assert_eq!(detect(&summary(0.3, 30.0, 2.0, 1.0, 0.5), false), set(&[0, 3]));
    assert_eq!(detect(&summary(0.3, -30.0, 2.0, 1.0, 0.5), false), set(&[2, 3]));
}

#[test]
fn several_at_once_and_dominant() {
    let s = with_marker(summary(0.3, 45.0, 0.4, 0.2, 0.0), 0.0, 0.1, 1.0);
    let a = detect(&s, true);
    assert_eq!(a, set(&[0, 4, 5, 6, 7]));
    assert_eq!(a.dominant(), Some(6));
    assert_eq!(set(&[0, 4, 5, 7]).dominant(), Some(5));
    assert_eq!(set(&[0, 4, 7]).dominant(), Some(4));
    assert_eq!(set(&[1, 3, 7]).dominant(), Some(1));
    assert_eq!(set(&[3, 7]).dominant(), Some(7));
    assert_eq!(set(&[3]).dominant(), Some(3));
    // Equal priorities (only possible through the explicit-input API) go to the lowest index.
    assert_eq!(set(&[2, 0]).dominant(), Some(0));
    assert_eq!(AntigenSet::EMPTY.dominant(), None);
}

#[test]
fn antigen_sets_reject_bad_indices() {
    assert!(AntigenSet::from_indices([8]).unwrap_err().to_string().contains("antigen index 8"));
    assert!(AntigenSet::from_indices([-1]).is_err());
    assert!(AntigenSet::from_indices([3, 3]).unwrap_err().to_string().contains("more than once"));
}

#[test]
fn laser_summary_from_scan() {
    let bearings: Vec<f64> = (0..361).map(|k| (k as f64 / 2.0 - 90.0).to_radians()).collect();
    let mut ranges = vec![3.0; 361];
    ranges[300] = 0.4; // +60 deg, left
    for r in &mut ranges[10..20] {
        *r = 8.0; // a narrow run of maximal readings on the right
    }
    for r in &mut ranges[170..200] {
        *r = 8.0; // a wider one around straight ahead
    }
    let l = LaserSummary::from_scan(&ranges, &bearings).unwrap();
    assert_eq!(l.z_min, 0.4);
    assert!((l.z_min_bearing - 60f64.to_radians()).abs() < 1e-12);
    assert_eq!(l.r_min(), 1);
    assert_eq!(l.z_max, 8.0);
    let centre = 0.5 * (bearings[170] + bearings[199]);
    assert!((l.z_max_bearing - centre).abs() < 1e-12);
    let mean = ranges.iter().sum::<f64>() / 361.0;
    assert!((l.z_av - mean).abs() < 1e-12);
    // Equal widths: the run nearest straight ahead wins.
    let mut r2 = vec![3.0; 361];
    r2[0..5].fill(8.0);
    r2[200..205].fill(8.0);
    let l2 = LaserSummary::from_scan(&r2, &bearings).unwrap();
    assert!((l2.z_max_bearing - 0.5 * (bearings[200] + bearings[204])).abs() < 1e-12);
}

#[test]
fn bad_scans_are_errors() {
    let e = LaserSummary::from_scan(&[1.0, f64::NAN], &[0.0, 0.1]).unwrap_err().to_string();
    assert!(e.contains("laser range [1]") && e.contains("finite"), "{e}");
    assert!(LaserSummary::from_scan(&[1.0], &[0.0, 0.1]).is_err());
    assert!(LaserSummary::from_scan(&[], &[]).is_err());
    assert!(LaserSummary::from_scan(&[-1.0], &[0.0]).is_err());
    let mut s = summary(1.0, 0.0, 2.0, 1.0, 0.5);
    s.e_av = f64::INFINITY;
    assert!(s.validate().unwrap_err().to_string().contains("e_av"));
    let s = with_marker(summary(1.0, 0.0, 2.0, 1.0, 0.5), f64::NAN, 0.1, 1.0);
    assert!(s.validate().unwrap_err().to_string().contains("markers[0].bearing"));
    let _ = antigen::MARKER_SEEN;
}
