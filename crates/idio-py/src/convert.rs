//! Conversions between Python values and the core's plain data.

use idio_core::{AntigenSet, IterationRecord, LaserSummary, MarkerObservation, Paratope, RlOutcome, SensorSummary};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::Error;

/// Any array-like as a contiguous float64 array with its shape, checked against `shape` (None = any).
pub fn float_array(value: &Bound<'_, PyAny>, what: &str, shape: &[Option<usize>]) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let py = value.py();
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("ascontiguousarray", (value, "float64"))
        .map_err(|e| Error::config(format!("{what}: cannot be read as an array of floats ({e})")))?;
    let arr = arr.cast_into::<PyArrayDyn<f64>>().map_err(|_| Error::config(format!("{what}: not a float array")))?;
    let dims: Vec<usize> = arr.shape().to_vec();
    let fits = dims.len() == shape.len() && dims.iter().zip(shape).all(|(d, s)| s.is_none_or(|s| s == *d));
    if !fits {
        let want: Vec<String> = shape.iter().map(|s| s.map_or("n".into(), |s| s.to_string())).collect();
        return Err(Error::config(format!("{what}: expected shape ({}), got {dims:?}", want.join(", "))).into());
    }
    // Contiguous by construction, so the slice is always there.
    let data = arr.readonly().as_slice().map_err(|e| Error::config(format!("{what}: {e}")))?.to_vec();
    if let Some((k, v)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::config(format!("{what}: element {k} is {v}, every value must be finite")).into());
    }
    Ok((data, dims))
}

/// A paratope from a name (D1-D3), a path, or a 16 x 8 array.
pub fn paratope(value: &Bound<'_, PyAny>) -> PyResult<Paratope> {
    if let Ok(name) = value.extract::<String>() {
        return Ok(Paratope::from_name_or_path(&name).map_err(Error::from)?);
    }
    if let Ok(path) = value.extract::<std::path::PathBuf>() {
        return Ok(Paratope::load(&path).map_err(Error::from)?);
    }
    let (data, _) = float_array(value, "paratope", &[Some(idio_core::N), Some(idio_core::L)])?;
    Ok(Paratope::from_slice("paratope array", &data, idio_core::N, idio_core::L).map_err(Error::from)?)
}

pub fn paratope_array<'py>(py: Python<'py>, p: &Paratope) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, p.to_vec()).reshape([idio_core::N, idio_core::L])?.into_any())
}

pub fn antigen_set(value: &Bound<'_, PyAny>) -> PyResult<AntigenSet> {
    let items: Vec<i64> = value
        .try_iter()
        .map_err(|_| Error::config("presenting: expected an iterable of antigen indices 0-7"))?
        .map(|item| item.and_then(|i| i.extract::<i64>()))
        .collect::<PyResult<_>>()
        .map_err(|_| Error::config("presenting: every antigen index must be an integer"))?;
    Ok(AntigenSet::from_indices(items).map_err(Error::from)?)
}

pub fn antigen_list<'py>(py: Python<'py>, set: AntigenSet) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, set.iter())
}

const SUMMARY_KEYS: [&str; 13] = [
    "z_min",
    "z_min_bearing",
    "z_av",
    "z_max",
    "z_max_bearing",
    "laser_ranges",
    "laser_bearings",
    "e_av",
    "distance_travelled",
    "forward_displacement",
    "markers",
    "doors_passed",
    "position",
];

fn get_f64(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    let v = d.get_item(key)?.ok_or_else(|| Error::config(format!("sensor summary: missing key {key:?}")))?;
    v.extract::<f64>().map_err(|_| Error::config(format!("sensor summary: {key:?} must be a number")).into())
}

/// A sensor summary from a dict: either the laser metrics (`z_min`, `z_min_bearing`, `z_av`,
/// `z_max`, `z_max_bearing`) or a scan (`laser_ranges`, `laser_bearings`), plus `e_av`,
/// `distance_travelled`, optional `forward_displacement` (defaults to the distance),
/// `markers` (rows of bearing, width, range), `doors_passed` and optional `position` (x, y;
/// defaults to the origin).
pub fn sensor_summary(d: &Bound<'_, PyDict>) -> PyResult<SensorSummary> {
    for key in d.keys() {
        let k: String = key.extract().map_err(|_| Error::config("sensor summary: keys must be strings"))?;
        if !SUMMARY_KEYS.contains(&k.as_str()) {
            return Err(Error::config(format!(
                "sensor summary: unknown key {k:?}; expected some of {}",
                SUMMARY_KEYS.join(", ")
            ))
            .into());
        }
    }
    let laser = if let Some(ranges) = d.get_item("laser_ranges")? {
        let (r, _) = float_array(&ranges, "laser_ranges", &[None])?;
        let bearings = d
            .get_item("laser_bearings")?
            .ok_or_else(|| Error::config("sensor summary: laser_ranges needs laser_bearings"))?;
        let (b, _) = float_array(&bearings, "laser_bearings", &[None])?;
        LaserSummary::from_scan(&r, &b).map_err(Error::from)?
    } else {
        LaserSummary {
            z_min: get_f64(d, "z_min")?,
            z_min_bearing: get_f64(d, "z_min_bearing")?,
            z_av: get_f64(d, "z_av")?,
            z_max: get_f64(d, "z_max")?,
            z_max_bearing: get_f64(d, "z_max_bearing")?,
        }
    };
    let distance_travelled = get_f64(d, "distance_travelled")?;
    let forward_displacement =
        if d.contains("forward_displacement")? { get_f64(d, "forward_displacement")? } else { distance_travelled };
    let mut markers = Vec::new();
    if let Some(m) = d.get_item("markers")? {
        let is_empty = m.len().map(|n| n == 0).unwrap_or(false);
        if !is_empty {
            let (data, _) = float_array(&m, "markers", &[None, Some(3)])?;
            markers =
                data.chunks_exact(3).map(|c| MarkerObservation { bearing: c[0], width: c[1], range: c[2] }).collect();
        }
    }
    let doors_passed = match d.get_item("doors_passed")? {
        Some(v) => v
            .extract::<u32>()
            .map_err(|_| Error::config("sensor summary: doors_passed must be a non-negative integer"))?,
        None => 0,
    };
    let position = match d.get_item("position")? {
        Some(p) => {
            let (xy, _) = float_array(&p, "position", &[Some(2)])?;
            [xy[0], xy[1]]
        }
        None => [0.0, 0.0],
    };
    let s = SensorSummary {
        laser,
        e_av: get_f64(d, "e_av")?,
        distance_travelled,
        forward_displacement,
        markers,
        doors_passed,
        position,
    };
    s.validate().map_err(Error::from)?;
    Ok(s)
}

pub fn summary_dict<'py>(py: Python<'py>, s: &SensorSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("z_min", s.laser.z_min)?;
    d.set_item("z_min_bearing", s.laser.z_min_bearing)?;
    d.set_item("z_av", s.laser.z_av)?;
    d.set_item("z_max", s.laser.z_max)?;
    d.set_item("z_max_bearing", s.laser.z_max_bearing)?;
    d.set_item("e_av", s.e_av)?;
    d.set_item("distance_travelled", s.distance_travelled)?;
    d.set_item("forward_displacement", s.forward_displacement)?;
    let flat: Vec<f64> = s.markers.iter().flat_map(|m| [m.bearing, m.width, m.range]).collect();
    d.set_item("markers", PyArray1::from_vec(py, flat).reshape([s.markers.len(), 3])?)?;
    d.set_item("doors_passed", s.doors_passed)?;
    d.set_item("position", (s.position[0], s.position[1]))?;
    Ok(d)
}

pub fn rl_dict<'py>(py: Python<'py>, o: &RlOutcome) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("antibody", o.antibody)?;
    d.set_item("antigen", o.antigen)?;
    d.set_item("success", o.success)?;
    d.set_item("tau", o.tau)?;
    d.set_item("was_alpha", o.was_alpha)?;
    d.set_item("in_stall", o.in_stall)?;
    Ok(d)
}

pub fn record_dict<'py>(py: Python<'py>, r: &IterationRecord) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("presenting", antigen_list(py, r.presenting)?)?;
    d.set_item("dominant", r.dominant)?;
    d.set_item("ranking", PyList::new(py, r.ranking)?)?;
    d.set_item("alpha", r.alpha)?;
    d.set_item("executed", r.executed)?;
    d.set_item("differs", r.differs)?;
    d.set_item("stalled", r.stalled)?;
    d.set_item("stall_condition", r.stall_condition)?;
    match r.concentrations {
        Some(c) => d.set_item("concentrations", PyArray1::from_slice(py, &c))?,
        None => d.set_item("concentrations", py.None())?,
    }
    match &r.rl {
        Some(o) => d.set_item("rl", rl_dict(py, o)?)?,
        None => d.set_item("rl", py.None())?,
    }
    d.set_item("command", (r.command.linear, r.command.angular))?;
    Ok(d)
}
