//! Argument extraction: every Python argument becomes a Rust value here. A wrong type, an
//! integer that does not fit or a missing value is a `ConfigError` naming the argument;
//! every range rule is then the Rust crates' own (`NetworkParams::validate`,
//! `RlParams::validate`, `Selection::for_system`, `ControllerConfig::validate`,
//! `SimParams::validate`), so no rule is written here.

use idio_core::controller::{DEFAULT_INTERVAL, DEFAULT_STALL_EPSILON};
use idio_core::rl::DEFAULT_ETA;
use idio_core::{
    ControllerConfig, MemoryOverrides, MemoryRule, MotorCommand, NetworkParams, Paratope, RlParams, RlScheme,
    Selection, System, Variants,
};
use idio_sim::parameters::{self, N_RUN_PARAMETERS, Reader};
use idio_sim::{RUN_PARAMETERS, RobotPose, SimParams};
use pyo3::PyClass;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

use crate::convert;
use crate::errors::Error;

/// The most worker threads a batch may ask for.
pub const MAX_THREADS: usize = 1024;

/// A short description of a Python value for messages: its repr (cut at 40 characters) and
/// its type.
fn shown(value: &Bound<'_, PyAny>) -> String {
    let repr = value.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    let repr =
        if repr.chars().count() > 40 { format!("{}...", repr.chars().take(40).collect::<String>()) } else { repr };
    let kind = value.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    format!("{repr} ({kind})")
}

fn wrong(name: &str, expected: &str, value: &Bound<'_, PyAny>) -> PyErr {
    Error::config(format!("argument `{name}`: expected {expected}, got {}", shown(value))).into()
}

/// An object of the native module (a `Maze`, a `RunSpec`): anything else is a ConfigError
/// naming the argument (not pyo3's TypeError).
pub fn native<'py, T: PyClass>(value: &Bound<'py, PyAny>, name: &str, class: &str) -> PyResult<PyRef<'py, T>> {
    value.extract::<PyRef<'py, T>>().map_err(|_| wrong(name, &format!("a {class}"), value))
}

/// A list (or other iterable, not a string) of native objects, as [`native`] each.
pub fn native_list<'py, T: PyClass>(
    value: &Bound<'py, PyAny>,
    name: &str,
    class: &str,
) -> PyResult<Vec<PyRef<'py, T>>> {
    let expected = format!("an iterable of {class} objects");
    if value.is_instance_of::<PyString>() {
        return Err(wrong(name, &expected, value));
    }
    let items = value.try_iter().map_err(|_| wrong(name, &expected, value))?;
    items.enumerate().map(|(i, item)| native::<T>(&item?, &format!("{name}[{i}]"), class)).collect()
}

/// A real number (int or float, numpy scalars included; not a bool, not a string). Range
/// checks are the crates'; only the conversion is checked here.
pub fn float(value: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if value.is_instance_of::<PyBool>() || value.is_instance_of::<PyString>() {
        return Err(wrong(name, "a number", value));
    }
    if value.is_instance_of::<PyInt>() && !value.is_instance_of::<PyFloat>() {
        // A Python int too large for a float is an overflow, not infinity.
        return value.extract::<f64>().map_err(|_| wrong(name, "a number that fits a float", value));
    }
    value.extract::<f64>().map_err(|_| wrong(name, "a number", value))
}

/// A string (a variant's value name).
pub fn text(value: &Bound<'_, PyAny>, name: &str) -> PyResult<String> {
    if !value.is_instance_of::<PyString>() {
        return Err(wrong(name, "a string", value));
    }
    value.extract::<String>().map_err(|_| wrong(name, "a string", value))
}

/// An optional number: `None` (or absent) is `default`.
pub fn float_or(value: Option<&Bound<'_, PyAny>>, name: &str, default: f64) -> PyResult<f64> {
    match value {
        Some(v) if !v.is_none() => float(v, name),
        _ => Ok(default),
    }
}

/// An optional number: `None` (or absent) is `None`.
pub fn opt_float(value: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<f64>> {
    match value {
        Some(v) if !v.is_none() => float(v, name).map(Some),
        _ => Ok(None),
    }
}

/// An integer (a Python int or anything with `__index__`; not a bool, not a float) in
/// `lo..=hi`; `range` says the range in words.
pub fn integer(value: &Bound<'_, PyAny>, name: &str, lo: u64, hi: u64, range: &str) -> PyResult<u64> {
    let expected = format!("an integer in {range}");
    if value.is_instance_of::<PyBool>() || value.is_instance_of::<PyFloat>() {
        return Err(wrong(name, &expected, value));
    }
    let index = value.call_method0("__index__").map_err(|_| wrong(name, &expected, value))?;
    match index.extract::<u64>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(wrong(name, &expected, value)),
    }
}

/// A seed: an integer in [0, 2**63) (`idio_core::rng::MAX_SEED`).
pub fn seed(value: &Bound<'_, PyAny>, name: &str) -> PyResult<u64> {
    let v = integer(value, name, 0, u64::MAX, "[0, 2**63)")?;
    idio_core::rng::check_seed(v).map_err(|e| Error::config(format!("argument `{name}`: {e}")).into())
}

/// A seed argument, for signatures: `seed = Seed(0)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Seed(pub u64);

impl<'a, 'py> FromPyObject<'a, 'py> for Seed {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        seed(&obj.to_owned(), "seed").map(Seed)
    }
}

/// A worker-thread count: an integer in [1, 1024]; `None` is every available core.
pub fn threads(value: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    match value {
        Some(v) if !v.is_none() => Ok(integer(v, "threads", 1, MAX_THREADS as u64, "[1, 1024]")? as usize),
        _ => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

/// A flag: `True` or `False` (numpy bools too), nothing else.
pub fn flag(value: Option<&Bound<'_, PyAny>>, name: &str, default: bool) -> PyResult<bool> {
    match value {
        Some(v) if !v.is_none() => {
            if v.is_instance_of::<PyInt>() && !v.is_instance_of::<PyBool>() {
                return Err(wrong(name, "True or False", v));
            }
            v.extract::<bool>().map_err(|_| wrong(name, "True or False", v))
        }
        _ => Ok(default),
    }
}

/// A tuple of numbers of length `K`.
fn numbers<const K: usize>(value: &Bound<'_, PyAny>, name: &str, what: &str) -> PyResult<[f64; K]> {
    let items: Vec<Bound<'_, PyAny>> = match value.try_iter() {
        Ok(it) if !value.is_instance_of::<PyString>() => {
            it.collect::<PyResult<_>>().map_err(|_| wrong(name, what, value))?
        }
        _ => return Err(wrong(name, what, value)),
    };
    if items.len() != K {
        return Err(wrong(name, what, value));
    }
    let mut out = [0.0; K];
    for (o, item) in out.iter_mut().zip(&items) {
        *o = float(item, name)?;
    }
    Ok(out)
}

/// A pose (x, y, theta); `None` is none.
pub fn pose(value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<RobotPose>> {
    match value {
        Some(v) if !v.is_none() => {
            let [x, y, theta] = numbers::<3>(v, "pose", "a tuple (x, y, theta) of numbers")?;
            Ok(Some(RobotPose { x, y, theta }))
        }
        _ => Ok(None),
    }
}

/// A motor command (linear m/s, angular rad/s).
pub fn command(value: &Bound<'_, PyAny>) -> PyResult<MotorCommand> {
    let [linear, angular] = numbers::<2>(value, "command", "a tuple (linear, angular) of numbers")?;
    Ok(MotorCommand { linear, angular })
}

/// An antibody index 0-15.
pub fn antibody(value: &Bound<'_, PyAny>) -> PyResult<usize> {
    Ok(integer(value, "antibody", 0, idio_core::N as u64 - 1, "0..16")? as usize)
}

/// A built-in system name, case-insensitive (`I_D` is an alias of `ID`).
pub fn system(value: &Bound<'_, PyAny>) -> PyResult<System> {
    if crate::external::is_external(value) {
        return Err(wrong(
            "system",
            "a built-in system name (a controller written in Python runs through RunSpec and run)",
            value,
        ));
    }
    let name: String = value.extract().map_err(|_| wrong("system", "a system name (str)", value))?;
    Ok(name.parse::<System>().map_err(Error::from)?)
}

/// The system of a run: a built-in one, or a controller written in Python (a `module:Class`
/// name, with parameters, or a class) with its selector.
pub fn run_system(value: &Bound<'_, PyAny>) -> PyResult<(System, Option<idio_sim::ExternalController>)> {
    if crate::external::is_external(value) {
        return Ok((System::External, Some(crate::external::resolve(value)?)));
    }
    Ok((system(value)?, None))
}

/// An error of a run's parameters, in the context of its controller written in Python (the
/// rules name the system "external"; the controller's own name is clearer).
pub fn in_context(e: PyErr, external: Option<&idio_sim::ExternalController>) -> PyErr {
    match external {
        Some(c) => Python::attach(|py| {
            let message = e.value(py).to_string().replace("not to external", "not to a controller written in Python");
            Error::config(format!("controller {}: {message}", c.name)).into()
        }),
        None => e,
    }
}

/// The slot of run parameter `$name` in [`Given`]: its position in
/// `idio_sim::RUN_PARAMETERS`, found when compiled (a name not in the list does not compile).
macro_rules! slot {
    ($name:literal) => {{
        const SLOT: usize = idio_sim::parameters::position($name);
        SLOT
    }};
}

/// The run parameters a `RunSpec`, `Controller`, `Simulation` or `check_params` takes, as
/// given from Python: one slot per entry of `idio_sim::RUN_PARAMETERS` (the one list of their
/// names), `None` (or absent) taking the native default.
#[derive(Debug)]
pub struct Given<'py> {
    slots: [Option<Bound<'py, PyAny>>; N_RUN_PARAMETERS],
}

impl Default for Given<'_> {
    fn default() -> Self {
        Given { slots: std::array::from_fn(|_| None) }
    }
}

/// The names of the run parameters `reads` selects, in the list's order.
pub fn names_read_by(reads: fn(Reader) -> bool) -> Vec<&'static str> {
    RUN_PARAMETERS.iter().filter(|p| reads(p.reads)).map(|p| p.name).collect()
}

/// Keyword parameters limited to those `reads` selects (a name outside them, even a run
/// parameter, is an error naming what `what` takes, never silently ignored).
pub fn given_only<'py>(
    params: Option<&Bound<'py, PyDict>>,
    reads: fn(Reader) -> bool,
    what: &str,
) -> PyResult<Given<'py>> {
    if let Some(d) = params {
        for key in d.keys() {
            let key: String = key.extract()?;
            let known = parameters::find(&key).is_some_and(|i| reads(RUN_PARAMETERS[i].reads));
            if !known {
                return Err(Error::config(format!(
                    "{what} takes no parameter `{key}` (it takes: {})",
                    names_read_by(reads).join(", ")
                ))
                .into());
            }
        }
    }
    Ok(Given::from_kwargs(params, &[])?.0)
}

impl<'py> Given<'py> {
    /// Parameters from keyword arguments; `extra` names the other keywords the caller takes
    /// itself (removed from the dict and returned in that order).
    pub fn from_kwargs(
        kwargs: Option<&Bound<'py, PyDict>>,
        extra: &[&str],
    ) -> PyResult<(Given<'py>, Vec<Option<Bound<'py, PyAny>>>)> {
        let mut given = Given::default();
        let mut others = vec![None; extra.len()];
        let Some(kwargs) = kwargs else { return Ok((given, others)) };
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            if let Some(k) = extra.iter().position(|e| *e == key) {
                others[k] = Some(value);
            } else if let Some(slot) = parameters::find(&key) {
                given.slots[slot] = Some(value);
            } else {
                let mut known: Vec<&str> = extra.iter().copied().chain(RUN_PARAMETERS.iter().map(|p| p.name)).collect();
                known.sort_unstable();
                return Err(
                    Error::config(format!("unknown parameter `{key}`: expected one of {}", known.join(", "))).into()
                );
            }
        }
        Ok((given, others))
    }

    /// The value given for the parameter in `slot` (see [`slot!`]), `None` if none.
    fn get(&self, slot: usize) -> Option<&Bound<'py, PyAny>> {
        self.slots[slot].as_ref().filter(|v| !v.is_none())
    }

    /// The number given for the parameter in `slot`, else `default`.
    fn float_or(&self, slot: usize, default: f64) -> PyResult<f64> {
        float_or(self.get(slot), RUN_PARAMETERS[slot].name, default)
    }

    /// The number given for the parameter in `slot`, if one is.
    fn opt_float(&self, slot: usize) -> PyResult<Option<f64>> {
        opt_float(self.get(slot), RUN_PARAMETERS[slot].name)
    }

    /// The value name given for the parameter in `slot`, if one is.
    fn opt_text(&self, slot: usize) -> PyResult<Option<String>> {
        self.get(slot).map(|v| text(v, RUN_PARAMETERS[slot].name)).transpose()
    }

    pub fn network(&self) -> PyResult<NetworkParams> {
        let p = NetworkParams::PAPER;
        let network = NetworkParams {
            b: self.float_or(slot!("b"), p.b)?,
            k1: self.float_or(slot!("k1"), p.k1)?,
            k2: self.float_or(slot!("k2"), p.k2)?,
        };
        network.validate().map_err(Error::from)?;
        Ok(network)
    }

    /// The RL settings: the bounded score with `eta`, or the fixed one when `rl_magnitude`
    /// is given (`rl_scheme` names the scheme explicitly; it must agree).
    pub fn rl(&self) -> PyResult<RlParams> {
        let eta = self.float_or(slot!("eta"), DEFAULT_ETA)?;
        let magnitude = self.opt_float(slot!("rl_magnitude"))?;
        let named = self.opt_text(slot!("rl_scheme"))?;
        let scheme = match (named.as_deref(), magnitude) {
            (None | Some("fixed"), Some(magnitude)) => RlScheme::Fixed { magnitude },
            (None | Some("bounded"), None) => RlScheme::Bounded { eta },
            (Some("fixed"), None) => {
                return Err(
                    Error::config("argument `rl_scheme` = 'fixed' needs `rl_magnitude` (the score's size)").into()
                );
            }
            (Some("bounded"), Some(_)) => {
                return Err(Error::config(
                    "argument `rl_magnitude` contradicts rl_scheme = 'bounded' (the fixed score's size)",
                )
                .into());
            }
            (Some(other), _) => {
                return Err(Error::from(idio_core::Error::InvalidVariant {
                    name: "rl_scheme",
                    value: other.to_string(),
                    accepted: idio_core::error::Names(idio_core::variant::RL_SCHEME_NAMES),
                })
                .into());
            }
        };
        let rl = RlParams { scheme, ..RlParams::default() };
        rl.validate().map_err(Error::from)?;
        Ok(rl)
    }

    /// The model's variants (validated): each categorical one by name, then the numbers.
    pub fn variants(&self) -> PyResult<Variants> {
        let mut v = Variants::DEFAULT;
        let choices = [
            slot!("idiotypic_sums"),
            slot!("concentration_total"),
            slot!("competitors"),
            slot!("stimulation"),
            slot!("memory"),
            slot!("ties"),
            slot!("steering"),
            slot!("away"),
            slot!("open_space"),
            slot!("stall_count"),
        ];
        for slot in choices {
            if let Some(value) = self.opt_text(slot)? {
                let name = RUN_PARAMETERS[slot].name;
                let known = v.set(name, &value).map_err(Error::from)?;
                debug_assert!(known, "{name} is a variant");
            }
        }
        v.epsilon = self.float_or(slot!("epsilon"), v.epsilon)?;
        v.steer_gain = self.float_or(slot!("steer_gain"), v.steer_gain)?;
        v.progress_k = self.float_or(slot!("progress_k"), v.progress_k)?;
        v.turn_limit = self.float_or(slot!("turn_limit"), v.turn_limit)?;
        v.validate().map_err(Error::from)?;
        Ok(v)
    }

    /// Whether the fixed-magnitude RL score was asked for (it warns).
    pub fn fixed_rl_score(&self) -> bool {
        self.get(slot!("rl_magnitude")).is_some()
    }

    /// The selection rule with the mu rates and RM's parameters given, for `system` (R7-R9's
    /// rule, RM's); with no system, the values' own ranges only.
    pub fn selection(&self, system: Option<System>) -> PyResult<Option<Selection>> {
        let o = MemoryOverrides {
            mu_stall: self.opt_float(slot!("mu_stall"))?,
            mu_free: self.opt_float(slot!("mu_free"))?,
            decay: self.opt_float(slot!("memory_decay"))?,
            memory_weight: self.opt_float(slot!("memory_weight"))?,
            match_weight: self.opt_float(slot!("match_weight"))?,
            similarity_weight: self.opt_float(slot!("similarity_weight"))?,
        };
        let selection = match system {
            Some(system) => Selection::for_system(system, &o),
            None => Selection::stall_with_mu(o.mu_stall.unwrap_or(0.0), o.mu_free.unwrap_or(0.0))
                .and_then(|_| MemoryRule::DEFAULT.with(&o))
                .map(|rule| Some(Selection::Memory(rule))),
        };
        Ok(selection.map_err(Error::from)?)
    }

    /// A controller's configuration (validated): the paratope defaults to D1.
    pub fn controller(&self, system: System, paratope: Option<&Bound<'py, PyAny>>) -> PyResult<ControllerConfig> {
        let selection = self.selection(Some(system))?;
        self.controller_with(system, paratope, selection)
    }

    /// [`Given::controller`] with the selection rule given apart (`check_params` without a
    /// system checks the mu rates' ranges only, not whether the system takes them).
    pub fn controller_with(
        &self,
        system: System,
        paratope: Option<&Bound<'py, PyAny>>,
        selection: Option<Selection>,
    ) -> PyResult<ControllerConfig> {
        let paratope = match paratope {
            Some(p) if !p.is_none() => convert::paratope(p)?,
            _ => Paratope::builtin("D1").map_err(Error::from)?,
        };
        let mut cfg = ControllerConfig::new(system, paratope);
        cfg.network = self.network()?;
        cfg.rl = self.rl()?;
        cfg.selection = selection;
        cfg.variants = self.variants()?;
        cfg.interval = self.float_or(slot!("interval"), DEFAULT_INTERVAL)?;
        cfg.stall_epsilon = self.float_or(slot!("stall_epsilon"), DEFAULT_STALL_EPSILON)?;
        cfg.validate().map_err(Error::from)?;
        Ok(cfg)
    }

    /// The simulator's parameters (validated). `exact=True` starts from
    /// `SimParams::exact()` (no sensor noise, no start jitter); a non-zero noise or jitter
    /// given with it contradicts it and is refused.
    pub fn sim(&self) -> PyResult<SimParams> {
        let exact = flag(self.get(slot!("exact")), "exact", false)?;
        let base = if exact { SimParams::exact() } else { SimParams::default() };
        let mut p = SimParams {
            interval: self.float_or(slot!("interval"), base.interval)?,
            substep: self.float_or(slot!("substep"), base.substep)?,
            t_max: self.float_or(slot!("t_max"), base.t_max)?,
            stall_epsilon: self.float_or(slot!("stall_epsilon"), base.stall_epsilon)?,
            ..base
        };
        let noise = [
            (slot!("laser_noise"), &mut p.laser_noise),
            (slot!("sonar_noise"), &mut p.sonar_noise),
            (slot!("pose_jitter_xy"), &mut p.pose_jitter_xy),
            (slot!("pose_jitter_theta"), &mut p.pose_jitter_theta),
        ];
        for (slot, value) in noise {
            *value = self.float_or(slot, *value)?;
            if exact && *value != 0.0 {
                return Err(Error::config(format!(
                    "argument `{}` = {} contradicts exact=True (no sensor noise and no start jitter)",
                    RUN_PARAMETERS[slot].name, *value
                ))
                .into());
            }
        }
        p.validate().map_err(Error::from)?;
        Ok(p)
    }
}

/// Warns that the fixed-magnitude RL score is unbounded.
pub fn warn_fixed_rl_score(py: Python<'_>) -> PyResult<()> {
    let message = std::ffi::CString::new(idio_core::rl::FIXED_SCHEME_WARNING).unwrap_or_default();
    PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &message, 2)
}
