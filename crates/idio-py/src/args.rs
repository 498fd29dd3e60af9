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
use idio_sim::{RobotPose, SimParams};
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

/// The run parameters a `RunSpec`, `Controller`, `Simulation` or `check_params` takes, as
/// given from Python: `None` (or absent) takes the native default.
macro_rules! given {
    ($($name:ident),* $(,)?) => {
        #[derive(Debug, Default)]
        pub struct Given<'py> {
            $(pub $name: Option<Bound<'py, PyAny>>,)*
        }

        impl<'py> Given<'py> {
            /// The parameter names, in signature order.
            pub const NAMES: &'static [&'static str] = &[$(stringify!($name)),*];

            /// Sets parameter `name`; false when there is none of that name.
            fn set(&mut self, name: &str, value: Bound<'py, PyAny>) -> bool {
                $(if name == stringify!($name) {
                    self.$name = Some(value);
                    return true;
                })*
                false
            }
        }
    };
}

given!(
    b,
    k1,
    k2,
    eta,
    rl_magnitude,
    mu_stall,
    mu_free,
    memory_decay,
    memory_weight,
    match_weight,
    similarity_weight,
    interval,
    substep,
    t_max,
    laser_noise,
    sonar_noise,
    pose_jitter_xy,
    pose_jitter_theta,
    stall_epsilon,
    exact,
    rl_scheme,
    idiotypic_sums,
    concentration_total,
    competitors,
    stimulation,
    memory,
    ties,
    epsilon,
    steering,
    steer_gain,
    away,
    open_space,
    progress_k,
    turn_limit,
);

/// The parameters a controller reads (the network's, RL's, the selection rules', the
/// variants', the control interval and the stall threshold): everything but the simulator's.
pub const CONTROLLER_PARAMETERS: &[&str] = &[
    "b",
    "k1",
    "k2",
    "eta",
    "rl_magnitude",
    "rl_scheme",
    "interval",
    "stall_epsilon",
    "mu_stall",
    "mu_free",
    "memory_decay",
    "memory_weight",
    "match_weight",
    "similarity_weight",
    "idiotypic_sums",
    "concentration_total",
    "competitors",
    "stimulation",
    "memory",
    "ties",
    "epsilon",
    "steering",
    "steer_gain",
    "away",
    "open_space",
    "progress_k",
    "turn_limit",
];

/// The parameters one step of the network reads: Eq. (9)'s and the network's variants.
pub const NETWORK_PARAMETERS: &[&str] =
    &["b", "k1", "k2", "idiotypic_sums", "concentration_total", "competitors", "stimulation", "memory", "ties"];

/// Keyword parameters limited to `allowed` (a name outside it, even a run parameter, is an
/// error naming `what` takes, never silently ignored).
pub fn given_only<'py>(params: Option<&Bound<'py, PyDict>>, allowed: &[&str], what: &str) -> PyResult<Given<'py>> {
    if let Some(d) = params {
        for key in d.keys() {
            let key: String = key.extract()?;
            if !allowed.contains(&key.as_str()) {
                return Err(Error::config(format!(
                    "{what} takes no parameter `{key}` (it takes: {})",
                    allowed.join(", ")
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
            } else if !given.set(&key, value) {
                let mut known: Vec<&str> = extra.iter().copied().chain(Given::NAMES.iter().copied()).collect();
                known.sort_unstable();
                return Err(
                    Error::config(format!("unknown parameter `{key}`: expected one of {}", known.join(", "))).into()
                );
            }
        }
        Ok((given, others))
    }

    pub fn network(&self) -> PyResult<NetworkParams> {
        let p = NetworkParams::PAPER;
        let network = NetworkParams {
            b: float_or(self.b.as_ref(), "b", p.b)?,
            k1: float_or(self.k1.as_ref(), "k1", p.k1)?,
            k2: float_or(self.k2.as_ref(), "k2", p.k2)?,
        };
        network.validate().map_err(Error::from)?;
        Ok(network)
    }

    /// The RL settings: the bounded score with `eta`, or the fixed one when `rl_magnitude`
    /// is given (`rl_scheme` names the scheme explicitly; it must agree).
    pub fn rl(&self) -> PyResult<RlParams> {
        let eta = float_or(self.eta.as_ref(), "eta", DEFAULT_ETA)?;
        let magnitude = opt_float(self.rl_magnitude.as_ref(), "rl_magnitude")?;
        let named = match self.rl_scheme.as_ref().filter(|v| !v.is_none()) {
            Some(v) => Some(text(v, "rl_scheme")?),
            None => None,
        };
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
            ("idiotypic_sums", &self.idiotypic_sums),
            ("concentration_total", &self.concentration_total),
            ("competitors", &self.competitors),
            ("stimulation", &self.stimulation),
            ("memory", &self.memory),
            ("ties", &self.ties),
            ("steering", &self.steering),
            ("away", &self.away),
            ("open_space", &self.open_space),
        ];
        for (name, given) in choices {
            if let Some(value) = given.as_ref().filter(|g| !g.is_none()) {
                let known = v.set(name, &text(value, name)?).map_err(Error::from)?;
                debug_assert!(known, "{name} is a variant");
            }
        }
        v.epsilon = float_or(self.epsilon.as_ref(), "epsilon", v.epsilon)?;
        v.steer_gain = float_or(self.steer_gain.as_ref(), "steer_gain", v.steer_gain)?;
        v.progress_k = float_or(self.progress_k.as_ref(), "progress_k", v.progress_k)?;
        v.turn_limit = float_or(self.turn_limit.as_ref(), "turn_limit", v.turn_limit)?;
        v.validate().map_err(Error::from)?;
        Ok(v)
    }

    /// Whether the fixed-magnitude RL score was asked for (it warns).
    pub fn fixed_rl_score(&self) -> bool {
        self.rl_magnitude.as_ref().is_some_and(|v| !v.is_none())
    }

    /// The selection rule with the mu rates and RM's parameters given, for `system` (R7-R9's
    /// rule, RM's); with no system, the values' own ranges only.
    pub fn selection(&self, system: Option<System>) -> PyResult<Option<Selection>> {
        let o = MemoryOverrides {
            mu_stall: opt_float(self.mu_stall.as_ref(), "mu_stall")?,
            mu_free: opt_float(self.mu_free.as_ref(), "mu_free")?,
            decay: opt_float(self.memory_decay.as_ref(), "memory_decay")?,
            memory_weight: opt_float(self.memory_weight.as_ref(), "memory_weight")?,
            match_weight: opt_float(self.match_weight.as_ref(), "match_weight")?,
            similarity_weight: opt_float(self.similarity_weight.as_ref(), "similarity_weight")?,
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
        cfg.interval = float_or(self.interval.as_ref(), "interval", DEFAULT_INTERVAL)?;
        cfg.stall_epsilon = float_or(self.stall_epsilon.as_ref(), "stall_epsilon", DEFAULT_STALL_EPSILON)?;
        cfg.validate().map_err(Error::from)?;
        Ok(cfg)
    }

    /// The simulator's parameters (validated). `exact=True` starts from
    /// `SimParams::exact()` (no sensor noise, no start jitter); a non-zero noise or jitter
    /// given with it contradicts it and is refused.
    pub fn sim(&self) -> PyResult<SimParams> {
        let exact = flag(self.exact.as_ref(), "exact", false)?;
        let base = if exact { SimParams::exact() } else { SimParams::default() };
        let mut p = SimParams {
            interval: float_or(self.interval.as_ref(), "interval", base.interval)?,
            substep: float_or(self.substep.as_ref(), "substep", base.substep)?,
            t_max: float_or(self.t_max.as_ref(), "t_max", base.t_max)?,
            stall_epsilon: float_or(self.stall_epsilon.as_ref(), "stall_epsilon", base.stall_epsilon)?,
            ..base
        };
        let noise = [
            ("laser_noise", &self.laser_noise, &mut p.laser_noise),
            ("sonar_noise", &self.sonar_noise, &mut p.sonar_noise),
            ("pose_jitter_xy", &self.pose_jitter_xy, &mut p.pose_jitter_xy),
            ("pose_jitter_theta", &self.pose_jitter_theta, &mut p.pose_jitter_theta),
        ];
        for (name, given, slot) in noise {
            let value = float_or(given.as_ref(), name, *slot)?;
            if exact && value != 0.0 {
                return Err(Error::config(format!(
                    "argument `{name}` = {value} contradicts exact=True (no sensor noise and no start jitter)"
                ))
                .into());
            }
            *slot = value;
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
