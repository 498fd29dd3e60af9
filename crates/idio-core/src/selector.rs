//! External selectors: a controller's choice of antibody made outside this crate.
//!
//! A [`Controller`](crate::Controller) of [`System::External`](crate::System::External)
//! runs every part of the control iteration itself (the stall rule, antigen presentation,
//! S1 and the ranking, the RL judgement of the previous action and Eq. 14) and asks a
//! [`Selector`] only which antibody to execute. The selector sees an [`Observation`]: what
//! the built-in systems decide from, and the raw scans the sensor summary was made from.
//! The Python binding implements [`Selector`] by calling a Python object; nothing of the
//! loop is written twice.

use alloc::string::String;

use crate::antibody::N;
use crate::antigen::{AntigenSet, SensorSummary};
// The cause lives with the error that carries it, so the errors need nothing of the selectors.
pub use crate::error::Cause;
use crate::paratope::Paratope;

/// The raw scans a sensor summary was made from, and the time they were read at: given by
/// whoever drives the robot (the episode runner), passed to the selector unchanged.
#[derive(Debug, Clone, Copy, Default)]
pub struct Scans<'a> {
    /// Simulated time at which the iteration read its sensors, seconds.
    pub time: f64,
    /// The laser's ranges, metres, in the order of `laser_bearings`.
    pub laser_ranges: &'a [f64],
    /// The laser's bearings, radians (robot frame, left positive).
    pub laser_bearings: &'a [f64],
    /// The rear sonars' ranges, metres.
    pub sonar_ranges: &'a [f64],
}

/// What an external selector is shown at one control iteration.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Control iterations before this one (0 at the first).
    pub iteration: usize,
    /// The sensor summary the controller was given.
    pub summary: &'a SensorSummary,
    /// The full laser and sonar scans, for selectors that look beyond the summary.
    pub scans: Scans<'a>,
    /// The presenting antigens.
    pub presenting: AntigenSet,
    /// The dominant antigen.
    pub dominant: u8,
    /// Antigen 5 presents now.
    pub stalled: bool,
    /// Stalled now or at the previous iteration (R7-R9's condition).
    pub stall_condition: bool,
    /// The RL rule judged the previous action a success (R6's condition; true at the first
    /// iteration).
    pub previous_success: bool,
    /// The verdict on the previous action judged at this iteration: `None` at the first.
    pub verdict: Option<bool>,
    /// Eq. (6)'s S1 of every antibody.
    pub s1: &'a [f64; N],
    /// Antibodies by S1, best first.
    pub ranking: &'a [u8; N],
    /// Alpha: the best S1.
    pub alpha: u8,
    /// The paratope as learnt so far (after this iteration's RL update).
    pub paratope: &'a Paratope,
}

/// Why a selector could not answer: a message saying what went wrong (the iteration and
/// the selector's name are added by the controller), and optionally the original error.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// What went wrong.
    pub message: String,
    /// The original error, carried untouched (a Python exception, say).
    pub cause: Option<Cause>,
}

impl Failure {
    /// A failure with a message and no cause.
    pub fn new(message: impl Into<String>) -> Self {
        Failure { message: message.into(), cause: None }
    }
}

/// The choice of antibody of an external controller.
pub trait Selector {
    /// The selector's name in error messages (for a Python controller, its import path).
    fn name(&self) -> &str;

    /// The antibody (0..16) to execute at this iteration. Any other number is refused by
    /// the controller with an error naming the selector and the iteration.
    fn select(&mut self, observation: &Observation<'_>) -> Result<i64, Failure>;

    /// The RL rule's verdict on the previous action (true: success), given before
    /// [`Selector::select`] at every iteration but the first, and once more at the end of a
    /// run for its last action.
    fn learn(&mut self, success: bool) -> Result<(), Failure>;
}
