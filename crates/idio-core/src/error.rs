//! Typed errors: every message says what was wrong and where.

use alloc::string::String;

use alloc::sync::Arc;
use core::any::Any;
use core::fmt;

/// Everything that can go wrong in idio-core. No input makes the crate panic; bad input
/// comes back as one of these.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A paratope (or other matrix) has the wrong number of rows or columns.
    #[error("{source_name}: wrong shape: expected {expected}, found {found}")]
    Shape {
        /// What was read (a file, "laser scan").
        source_name: String,
        /// The shape expected.
        expected: String,
        /// The shape found.
        found: String,
    },
    /// A paratope entry is negative, non-finite or outside the RL scheme's range.
    #[error("{source_name}: paratope entry P[{antibody}, {antigen}] = {} is invalid: {reason}", Shown(*value))]
    ParatopeValue {
        /// The paratope's name or file.
        source_name: String,
        /// The row.
        antibody: usize,
        /// The column.
        antigen: usize,
        /// The entry.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A paratope text file could not be parsed.
    #[error("{source_name}, line {line}: {message}")]
    Parse {
        /// The paratope's name or file.
        source_name: String,
        /// The line, from 1.
        line: usize,
        /// What is wrong there.
        message: String,
    },
    /// A paratope file could not be read.
    #[error("cannot read paratope file {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// Why it could not be read.
        message: String,
    },
    /// A paratope name that is neither built in nor a readable file.
    #[error("unknown paratope {name:?}: expected one of D1, D2, D3 or a path to a 16 x 8 text file")]
    UnknownParatope {
        /// The name given.
        name: String,
    },
    /// A system name outside ID (I_D), R1..R9, RL.
    #[error("unknown system {name:?}: expected one of {expected}")]
    UnknownSystem {
        /// The name given.
        name: String,
        /// The names accepted.
        expected: Names,
    },
    /// A parameter that is non-finite or out of its range.
    #[error("parameter {name} = {} is invalid: {reason}", Shown(*value))]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its range, in words.
        reason: &'static str,
    },
    /// A model variant given a value it does not have.
    #[error("variant {name} = {value:?} is unknown: expected one of {accepted}")]
    InvalidVariant {
        /// The variant.
        name: &'static str,
        /// The value given.
        value: String,
        /// The values accepted.
        accepted: Names,
    },
    /// A concentration that is negative or non-finite.
    #[error("concentration C[{index}] = {} is invalid: {reason}", Shown(*value))]
    InvalidConcentration {
        /// The antibody.
        index: usize,
        /// Its concentration.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A sensor reading that is non-finite or out of its range.
    #[error("sensor value {field} = {} is invalid: {reason}", Shown(*value))]
    InvalidSensor {
        /// The summary's field (`laser range [3]`, `e_av`).
        field: String,
        /// The reading.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// An antigen index outside 0..8, or a repeated one.
    #[error("antigen index {index} is invalid: {reason}")]
    InvalidAntigen {
        /// The index given.
        index: i64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The network was asked to iterate with no presenting antigen.
    #[error("no antigen is presenting: the network needs at least one (and a dominant) antigen")]
    NoAntigen,
    /// A parameter given to a system it does not apply to (mu_stall to R1, say).
    #[error("parameter {name} applies to {applies_to} only, not to {system}")]
    NotApplicable {
        /// The parameter.
        name: &'static str,
        /// The systems it applies to.
        applies_to: &'static str,
        /// The system it was given to.
        system: &'static str,
    },
    /// A seed outside [0, 2**63).
    #[error("seed {seed} is out of range: seeds are integers in [0, 2**63)")]
    InvalidSeed {
        /// The seed given.
        seed: u64,
    },
    /// Inputs so large that a network quantity overflows f64.
    #[error(
        "{quantity}[{index}] overflows: the concentrations (or paratope entries) are too large for f64 \
         (a controller's concentrations stay at most 16)"
    )]
    Overflow {
        /// The quantity (S1, S2, ...).
        quantity: &'static str,
        /// The antibody.
        index: usize,
    },
    /// An external selector (`crate::selector`) failed or answered what is no antibody.
    #[error("controller {controller}: {message}, at iteration {iteration}")]
    Selector {
        /// The selector's name.
        controller: String,
        /// The control iteration, from 0.
        iteration: usize,
        /// What went wrong.
        message: String,
        /// The selector's own error, if it gave one.
        cause: Option<Cause>,
    },
    /// A controller of `System::External` stepped without its selector, or a built-in
    /// system given one.
    #[error("{0}")]
    NoSelector(&'static str),
}

/// The original error behind a selector's failure (the Python exception, for the binding),
/// carried through the crates untouched. Two causes are equal only when they are the same.
#[derive(Clone)]
pub struct Cause(pub Arc<dyn Any + Send + Sync>);

impl PartialEq for Cause {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl fmt::Debug for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Cause(..)")
    }
}

/// The list of valid names, printed in error messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Names(pub &'static [&'static str]);

/// A number as error messages show it: plainly in the everyday range, in scientific
/// notation outside it (so 1e308 is not printed as 309 digits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v == 0.0 || !v.is_finite() || (1e-4..1e7).contains(&v.abs()) { write!(f, "{v}") } else { write!(f, "{v:e}") }
    }
}

impl fmt::Display for Names {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0.join(", "))
    }
}

/// Checks that a parameter is finite and in [`lo`, `hi`]; `reason` says the range in words.
pub(crate) fn check_range(name: &'static str, value: f64, lo: f64, hi: f64, reason: &'static str) -> Result<(), Error> {
    check_param(name, value, false)?;
    if value < lo || value > hi {
        return Err(Error::InvalidParameter { name, value, reason });
    }
    Ok(())
}

/// Checks that a parameter is finite (and, if `non_negative`, at least zero).
pub(crate) fn check_param(name: &'static str, value: f64, non_negative: bool) -> Result<(), Error> {
    if !value.is_finite() {
        return Err(Error::InvalidParameter { name, value, reason: "must be finite" });
    }
    if non_negative && value < 0.0 {
        return Err(Error::InvalidParameter { name, value, reason: "must not be negative" });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::Shown;

    #[test]
    fn numbers_are_shown_short() {
        let shown = |v: f64| Shown(v).to_string();
        assert_eq!(shown(0.5), "0.5");
        assert_eq!(shown(-1.0), "-1");
        assert_eq!(shown(150.0), "150");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(2e9), "2e9");
        assert_eq!(shown(1e308), "1e308");
        assert_eq!(shown(-1e-9), "-1e-9");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::INFINITY), "inf");
    }
}
