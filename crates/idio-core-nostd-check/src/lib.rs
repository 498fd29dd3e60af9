//! A `no_std` crate on idio-core built without its `std` feature: if anything in idio-core
//! (or in its dependencies as it asks for them) needs std, `cargo build -p
//! idio-core-nostd-check` fails. It makes a controller of every paper system and steps it,
//! the way firmware would.

#![no_std]

extern crate alloc;

use alloc::vec::Vec;

use idio_core::{
    Controller, ControllerConfig, Error, LaserSummary, MarkerObservation, MotorCommand, PAPER_SYSTEMS, Paratope,
    SensorSummary, System,
};

/// The error type is an error in core's sense (`core::error::Error`), std or not.
const _: fn() = || {
    fn is_error<E: core::error::Error + core::fmt::Display>() {}
    is_error::<Error>();
};

/// A summary of a wall `z_min` metres away at `bearing` radians, a marker ahead.
fn summary(z_min: f64, bearing: f64, moved: f64) -> SensorSummary {
    SensorSummary {
        laser: LaserSummary { z_min, z_min_bearing: bearing, z_av: 2.0 * z_min, z_max: 8.0, z_max_bearing: 0.0 },
        e_av: 1.0,
        distance_travelled: moved,
        forward_displacement: moved,
        markers: Vec::from([MarkerObservation { bearing: 0.1, width: 0.05, range: 3.0 }]),
        doors_passed: 0,
        position: [0.0, 0.0],
    }
}

/// Steps a controller of `system` (paratope D1, seed `seed`) through three iterations and
/// returns its commands.
pub fn drive(system: System, seed: u64) -> Result<[MotorCommand; 3], Error> {
    let mut controller = Controller::new(ControllerConfig::new(system, Paratope::builtin("D1")?), seed)?;
    let mut commands = [MotorCommand { linear: 0.0, angular: 0.0 }; 3];
    for (k, (z_min, bearing, moved)) in [(2.5, 0.0, 0.0), (0.4, 0.5, 0.4), (0.3, 0.5, 0.0)].into_iter().enumerate() {
        commands[k] = controller.step(&summary(z_min, bearing, moved))?.0;
    }
    Ok(commands)
}

/// [`drive`] for every paper system.
pub fn drive_all(seed: u64) -> Result<Vec<[MotorCommand; 3]>, Error> {
    PAPER_SYSTEMS.iter().map(|&system| drive(system, seed)).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_system_steps_and_commands_are_finite() {
        let commands = super::drive_all(3).expect("every system steps");
        assert_eq!(commands.len(), idio_core::PAPER_SYSTEMS.len());
        assert!(commands.iter().flatten().all(|c| c.linear.is_finite() && c.angular.is_finite()));
        // Seeded: the same seed drives the same way.
        assert_eq!(commands, super::drive_all(3).expect("every system steps"));
    }
}
