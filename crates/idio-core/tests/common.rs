#![allow(dead_code)]
#![allow(clippy::unwrap_used)]
//! Helpers shared by the integration tests.

use idio_core::{LaserSummary, MarkerObservation, SensorSummary};

/// A summary with chosen laser metrics (bearings in degrees) and rear sonar mean.
pub fn summary(z_min: f64, z_min_deg: f64, z_av: f64, e_av: f64, distance: f64) -> SensorSummary {
    SensorSummary {
        laser: LaserSummary { z_min, z_min_bearing: z_min_deg.to_radians(), z_av, z_max: 8.0, z_max_bearing: 0.0 },
        e_av,
        distance_travelled: distance,
        forward_displacement: distance,
        markers: Vec::new(),
        doors_passed: 0,
        position: [0.0, 0.0],
    }
}

pub fn with_marker(mut s: SensorSummary, bearing_deg: f64, width: f64, range: f64) -> SensorSummary {
    s.markers.push(MarkerObservation { bearing: bearing_deg.to_radians(), width, range });
    s
}

/// Open space, moving freely.
pub fn free() -> SensorSummary {
    summary(2.0, 0.0, 2.0, 1.0, 0.5)
}

/// Open space, but the robot did not move over the last interval.
pub fn stalled() -> SensorSummary {
    summary(2.0, 0.0, 2.0, 1.0, 0.0)
}
