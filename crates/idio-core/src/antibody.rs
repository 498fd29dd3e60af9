//! Antibodies: the sixteen behaviours of Table 2 and the motor command each one issues.

use crate::antigen::SensorSummary;
use crate::variant::{Away, Steering, Variants};

/// The number of antibodies, N.
pub const N: usize = 16;

/// M: the maximum speed permitted, m/s (Table 2's footnote).
pub const MAX_SPEED: f64 = 2.0;
/// The angular-speed cap of the variable-turn antibodies 11-13, deg/s.
pub const VARIABLE_TURN_CAP_DEG: f64 = 90.0;

/// A differential-drive command in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorCommand {
    /// Linear speed, m/s (forward positive).
    pub linear: f64,
    /// Angular speed, rad/s (counter-clockwise, i.e. left, positive).
    pub angular: f64,
}

impl MotorCommand {
    /// Whether the command asks the robot to move at all.
    pub fn moves(&self) -> bool {
        self.linear != 0.0 || self.angular != 0.0
    }
}

/// How an antibody sets its angular speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Turn {
    /// A fixed angular speed, deg/s (positive is left).
    Fixed(f64),
    /// Toward the bearing of Z_max (antibody 11).
    TowardZmax,
    /// To face directly away from Z_min (antibody 12).
    AwayFromZmin,
    /// Toward the largest visible marker, straight ahead when none is seen (antibody 13).
    TowardMarker,
}

/// How an antibody sets its linear speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Speed {
    /// A fixed speed, m/s.
    Fixed(f64),
    /// A fraction of M.
    OfMax(f64),
}

impl Speed {
    /// The speed in m/s.
    pub fn metres_per_second(self) -> f64 {
        match self {
            Speed::Fixed(v) => v,
            Speed::OfMax(f) => f * MAX_SPEED,
        }
    }
}

/// One row of Table 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AntibodyInfo {
    /// The antibody's index, 0-15 (Table 2's number).
    pub index: u8,
    /// Table 2's name of the behaviour.
    pub name: &'static str,
    /// How it sets the angular speed.
    pub turn: Turn,
    /// How it sets the linear speed.
    pub speed: Speed,
}

const SLOW: Speed = Speed::Fixed(0.06);
const REVERSE: Speed = Speed::Fixed(-0.15);
const HALF_MAX: Speed = Speed::OfMax(0.5);
const FULL_MAX: Speed = Speed::OfMax(1.0);

/// Table 2. Angular speeds follow the robot frame: "left 15" is +15 deg/s.
#[rustfmt::skip]
pub const ANTIBODIES: [AntibodyInfo; N] = [
    AntibodyInfo { index: 0, name: "Reverse spin 1", turn: Turn::Fixed(-90.0), speed: REVERSE },
    AntibodyInfo { index: 1, name: "Slow right 15", turn: Turn::Fixed(-15.0), speed: SLOW },
    AntibodyInfo { index: 2, name: "Slow left 15", turn: Turn::Fixed(15.0), speed: SLOW },
    AntibodyInfo { index: 3, name: "Fast centre", turn: Turn::Fixed(0.0), speed: HALF_MAX },
    AntibodyInfo { index: 4, name: "Fast left 15", turn: Turn::Fixed(15.0), speed: HALF_MAX },
    AntibodyInfo { index: 5, name: "Fast right 15", turn: Turn::Fixed(-15.0), speed: HALF_MAX },
    AntibodyInfo { index: 6, name: "Slow right 35", turn: Turn::Fixed(-35.0), speed: SLOW },
    AntibodyInfo { index: 7, name: "Slow left 35", turn: Turn::Fixed(35.0), speed: SLOW },
    AntibodyInfo { index: 8, name: "Fast left 35", turn: Turn::Fixed(35.0), speed: HALF_MAX },
    AntibodyInfo { index: 9, name: "Fast right 35", turn: Turn::Fixed(-35.0), speed: HALF_MAX },
    AntibodyInfo { index: 10, name: "Reverse spin 2", turn: Turn::Fixed(90.0), speed: REVERSE },
    AntibodyInfo { index: 11, name: "Wander max", turn: Turn::TowardZmax, speed: FULL_MAX },
    AntibodyInfo { index: 12, name: "Wander min", turn: Turn::AwayFromZmin, speed: HALF_MAX },
    AntibodyInfo { index: 13, name: "Track blobs", turn: Turn::TowardMarker, speed: FULL_MAX },
    AntibodyInfo { index: 14, name: "Reverse 1", turn: Turn::Fixed(-25.0), speed: REVERSE },
    AntibodyInfo { index: 15, name: "Reverse 2", turn: Turn::Fixed(25.0), speed: REVERSE },
];

/// The motor command of antibody `index` given the current sensors; the variable turns aim
/// to face their target by the end of one control `interval` (seconds), capped.
pub fn action(index: usize, summary: &SensorSummary, interval: f64) -> MotorCommand {
    action_with(index, summary, interval, &Variants::DEFAULT)
}

/// [`action`] under the steering variants (`steering`, `steer_gain`, `away`).
pub fn action_with(index: usize, summary: &SensorSummary, interval: f64, variants: &Variants) -> MotorCommand {
    let info = &ANTIBODIES[index.min(N - 1)];
    let cap = VARIABLE_TURN_CAP_DEG.to_radians();
    let toward = |bearing: f64| steer(bearing, interval, variants).clamp(-cap, cap);
    let angular = match info.turn {
        Turn::Fixed(deg) => deg.to_radians(),
        Turn::TowardZmax => toward(summary.laser.z_max_bearing),
        Turn::AwayFromZmin => {
            // Behind: theta_min + 180 deg, wrapped to (-180, 180]: the far side of an
            // obstacle on the left is reached turning right, and vice versa. Abeam: the
            // obstacle 90 deg to the side, turning the same way.
            let b = summary.laser.z_min_bearing;
            let half_turn = match variants.away {
                Away::Behind => core::f64::consts::PI,
                Away::Abeam => core::f64::consts::FRAC_PI_2,
            };
            let away = if b > 0.0 { b - half_turn } else { b + half_turn };
            toward(away)
        }
        Turn::TowardMarker => toward(summary.largest_marker().map_or(0.0, |m| m.bearing)),
    };
    MotorCommand { linear: info.speed.metres_per_second(), angular }
}

/// The uncapped angular speed toward a target `bearing`, rad/s.
fn steer(bearing: f64, interval: f64, variants: &Variants) -> f64 {
    match variants.steering {
        Steering::Interval => bearing / interval,
        Steering::Proportional => variants.steer_gain * bearing,
        // Straight on when the target is dead ahead; otherwise the cap (clamped by the caller).
        Steering::Cap => {
            if bearing == 0.0 {
                0.0
            } else {
                bearing.signum() * f64::INFINITY
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::antigen::{LaserSummary, MarkerObservation};

    fn summary(z_min_bearing: f64, z_max_bearing: f64, markers: Vec<MarkerObservation>) -> SensorSummary {
        SensorSummary {
            laser: LaserSummary { z_min: 1.0, z_min_bearing, z_av: 2.0, z_max: 8.0, z_max_bearing },
            e_av: 1.0,
            distance_travelled: 0.5,
            forward_displacement: 0.5,
            markers,
            doors_passed: 0,
            position: [0.0, 0.0],
        }
    }

    #[test]
    fn fixed_actions_follow_table_2() {
        let s = summary(0.0, 0.0, vec![]);
        let c = action(4, &s, 0.5);
        assert_eq!(c.linear, 1.0);
        assert!((c.angular - 15f64.to_radians()).abs() < 1e-12);
        assert_eq!(action(0, &s, 0.5).linear, -0.15);
        assert!((action(0, &s, 0.5).angular + 90f64.to_radians()).abs() < 1e-12);
        assert_eq!(action(1, &s, 0.5).linear, 0.06);
        assert_eq!(action(11, &s, 0.5).linear, 2.0);
    }

    #[test]
    fn variable_turns_aim_and_cap() {
        // Z_max 10 deg to the left: 20 deg/s turns onto it within half a second.
        let s = summary(0.3, 10f64.to_radians(), vec![]);
        assert!((action(11, &s, 0.5).angular - 20f64.to_radians()).abs() < 1e-12);
        // Obstacle on the left: wander min turns right at the cap.
        assert!((action(12, &s, 0.5).angular + 90f64.to_radians()).abs() < 1e-12);
        let s = summary(-0.3, 0.0, vec![]);
        assert!((action(12, &s, 0.5).angular - 90f64.to_radians()).abs() < 1e-12);
        // Track blobs: straight with no marker, toward the largest otherwise.
        assert_eq!(action(13, &s, 0.5).angular, 0.0);
        let m = |bearing: f64, width: f64| MarkerObservation { bearing, width, range: 2.0 };
        let s = summary(0.0, 0.0, vec![m(0.1, 0.05), m(-0.05, 0.2)]);
        assert!((action(13, &s, 0.5).angular + 0.1).abs() < 1e-12);
    }

    #[test]
    fn steering_variants_change_the_variable_turns_only() {
        let s = summary(0.3, 10f64.to_radians(), vec![]);
        let with = |f: fn(&mut Variants)| {
            let mut v = Variants::DEFAULT;
            f(&mut v);
            v
        };
        let proportional = with(|v| {
            v.steering = Steering::Proportional;
            v.steer_gain = 0.5;
        });
        // 10 deg x 0.5/s = 5 deg/s, against 20 deg/s by default.
        assert!((action_with(11, &s, 0.5, &proportional).angular - 5f64.to_radians()).abs() < 1e-12);
        let cap = with(|v| v.steering = Steering::Cap);
        assert!((action_with(11, &s, 0.5, &cap).angular - 90f64.to_radians()).abs() < 1e-12);
        assert_eq!(action_with(13, &s, 0.5, &cap).angular, 0.0, "no marker: straight on");
        // Obstacle far on the left (80 deg): behind is beyond the cap, abeam is 10 deg right.
        let s = summary(80f64.to_radians(), 0.0, vec![]);
        assert!((action(12, &s, 0.5).angular + 90f64.to_radians()).abs() < 1e-12);
        let abeam = with(|v| v.away = Away::Abeam);
        assert!((action_with(12, &s, 0.5, &abeam).angular + 20f64.to_radians()).abs() < 1e-12);
        for v in [proportional, cap, abeam] {
            for i in (0..N).filter(|i| !(11..=13).contains(i)) {
                assert_eq!(action_with(i, &s, 0.5, &v), action(i, &s, 0.5));
            }
        }
    }
}
