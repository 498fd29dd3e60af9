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

/// A fingerprint of what `system` (paratope D1, seed `seed`) commands over `steps` varied
/// summaries (objects left, centre and right, open space and crowding, stalls, markers): an
/// FNV-1a hash of every command's bits and every executed antibody.
pub fn fingerprint(system: System, seed: u64, steps: usize) -> Result<u64, Error> {
    let mut controller = Controller::new(ControllerConfig::new(system, Paratope::builtin("D1")?), seed)?;
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |bits: u64| {
        for byte in bits.to_le_bytes() {
            hash = (hash ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut s = summary(1.0, 0.0, 0.0);
    for k in 0..steps {
        let kf = k as f64;
        s.laser.z_min = 0.2 + ((k * 37) % 50) as f64 / 25.0;
        s.laser.z_min_bearing = ((k * 53) % 180) as f64 / 180.0 * core::f64::consts::PI - core::f64::consts::FRAC_PI_2;
        s.laser.z_av = 0.3 + ((k * 29) % 40) as f64 / 20.0;
        s.laser.z_max_bearing = ((k * 11) % 7) as f64 / 7.0 - 0.5;
        s.e_av = if k % 7 == 3 { 0.2 } else { 1.5 };
        s.distance_travelled = if k % 5 == 0 { 0.0 } else { 0.3 + kf / 1000.0 };
        s.forward_displacement = s.distance_travelled;
        s.position = [s.position[0] + s.distance_travelled, 0.5 * s.position[1] + 0.01];
        s.markers.clear();
        if k % 3 == 0 {
            s.markers.push(MarkerObservation { bearing: 0.2 - kf / 500.0, width: 0.05, range: 3.0 });
        }
        let (command, record) = controller.step(&s)?;
        eat(command.linear.to_bits());
        eat(command.angular.to_bits());
        eat(record.executed as u64);
    }
    Ok(hash)
}

#[cfg(test)]
mod tests {
    extern crate std;

    use idio_core::System;

    /// The fingerprints of I_D, R1-R9 and RL over 500 steps, the same with and without std:
    /// with the default variants they call none of the float functions `libm` replaces.
    /// `cargo test -p idio-core-nostd-check` checks the `no_std` build (idio-core without
    /// std), `cargo test` the std build (the workspace turns std on).
    #[test]
    fn the_paper_systems_step_the_same_bits_with_and_without_std() {
        let got: [u64; 11] = idio_core::PAPER_SYSTEMS.map(|system| super::fingerprint(system, 5, 500).expect("steps"));
        let expected: [u64; 11] = [
            17196575879649135591,
            2342212380968810034,
            18260993046673465721,
            3521852767561823496,
            1082239117649858597,
            13152223087476067754,
            9314908354041024581,
            16530139596308787892,
            6800934683906620951,
            15363026718479898576,
            11544918175802515426,
        ];
        assert_eq!(got, expected);
    }

    /// RM steps too; its softmax's `exp` is `libm`'s without std, so its fingerprint may
    /// differ between the builds (docs/embedding.md): it is printed, not pinned.
    #[test]
    fn rm_steps_too() {
        let rm = super::fingerprint(System::Rm, 5, 500).expect("steps");
        std::println!("RM fingerprint {rm}");
    }

    #[test]
    fn every_system_steps_and_commands_are_finite() {
        let commands = super::drive_all(3).expect("every system steps");
        assert_eq!(commands.len(), idio_core::PAPER_SYSTEMS.len());
        assert!(commands.iter().flatten().all(|c| c.linear.is_finite() && c.angular.is_finite()));
        // Seeded: the same seed drives the same way.
        assert_eq!(commands, super::drive_all(3).expect("every system steps"));
    }
}
