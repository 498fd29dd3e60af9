//! # idio-core
//!
//! The science of Whitbrook, Aickelin and Garibaldi, *Mimicking the Behaviour of Idiotypic
//! AIS Robot Controllers Using Probabilistic Systems*: antigens (sensed situations, Table 1),
//! antibodies (behaviours, Table 2), the fixed idiotope (Table 3), the learning paratope,
//! the idiotypic network (Eqs. 6-13), the probabilistic systems R1-R9 (Table 4), RL-only,
//! the reinforcement learning of Eq. (14), and the extension RM (the memory controller the
//! paper's discussion asks for).
//!
//! No physics and no Python: any Rust robot that can fill in a [`SensorSummary`] can run a
//! [`Controller`].
//!
//! ```
//! use idio_core::{Controller, ControllerConfig, LaserSummary, Paratope, SensorSummary, System};
//! let config = ControllerConfig::new(System::Id, Paratope::builtin("D1")?);
//! let mut controller = Controller::new(config, 42)?;
//! let ranges = [2.0; 361];
//! let bearings: Vec<f64> = (0..361).map(|k| (k as f64 - 180.0).to_radians() / 2.0).collect();
//! let summary = SensorSummary {
//!     laser: LaserSummary::from_scan(&ranges, &bearings)?,
//!     e_av: 1.0,
//!     distance_travelled: 0.0,
//!     forward_displacement: 0.0,
//!     markers: vec![],
//!     doors_passed: 0,
//!     position: [0.0, 0.0],
//! };
//! let (command, record) = controller.step(&summary)?;
//! assert_eq!(record.dominant, 3); // open space
//! assert!(command.linear.is_finite());
//! # Ok::<(), idio_core::Error>(())
//! ```

#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

extern crate alloc;

pub mod antibody;
pub mod antigen;
pub mod controller;
pub mod error;
pub mod idiotope;
mod math;
pub mod memory;
pub mod network;
pub mod paratope;
pub mod rl;
pub mod rng;
pub mod selector;
pub mod systems;
pub mod variant;

pub use antibody::{ANTIBODIES, AntibodyInfo, MAX_SPEED, MotorCommand, N};
pub use antigen::{ANTIGENS, AntigenInfo, AntigenSet, L, LaserSummary, MarkerObservation, SensorSummary};
pub use controller::{Controller, ControllerConfig, IterationRecord};
pub use error::Error;
pub use idiotope::IDIOTOPE;
pub use memory::{MemoryOverrides, MemoryRule, UsageMemory};
pub use network::{NetworkParams, NetworkStep, network_step};
pub use paratope::Paratope;
pub use rl::{Critic, RL_RULES, RlOutcome, RlParams, RlScheme, SuccessRule};
pub use selector::{Observation, Scans, Selector};
pub use systems::{Alternative, PAPER_SYSTEMS, Regime, SYSTEMS, Selection, System, TABLE4};
pub use variant::{VARIANTS, VariantInfo, Variants};
