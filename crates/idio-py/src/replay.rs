//! Bindings of `idio_sim::query`: the simulator's sensors, door rule and footprint at given
//! poses (a replay's inputs), one batch per call with the GIL released.

use idio_sim::laser::{Laser, LaserConfig};
use idio_sim::{query, sonar};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args;
use crate::convert::float_array;
use crate::errors::{Error, guard};
use crate::sim::Maze;

/// The poses of three array-likes (each 1-D, finite; `query::poses` checks the rest).
fn poses(x: &Bound<'_, PyAny>, y: &Bound<'_, PyAny>, theta: &Bound<'_, PyAny>) -> PyResult<Vec<idio_sim::RobotPose>> {
    let (x, _) = float_array(x, "x", &[None])?;
    let (y, _) = float_array(y, "y", &[None])?;
    let (theta, _) = float_array(theta, "theta", &[None])?;
    Ok(query::poses(&x, &y, &theta).map_err(Error::from)?)
}

/// Door counts: a 1-D array-like of whole numbers, none negative.
fn door_counts(value: &Bound<'_, PyAny>) -> PyResult<Vec<u32>> {
    let (values, _) = float_array(value, "doors_closed", &[None])?;
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v) {
                Ok(v as u32)
            } else {
                Err(Error::config(format!("doors_closed[{i}] = {v} is not a count of doors")).into())
            }
        })
        .collect()
}

fn maze_of(maze: &Bound<'_, PyAny>) -> PyResult<std::sync::Arc<idio_sim::Maze>> {
    Ok(args::native::<Maze>(maze, "maze", "Maze")?.inner.clone())
}

/// The footprint's corners at each pose: (n, 4, 2) float64, front left, rear left, rear
/// right, front right.
#[pyfunction]
pub fn query_footprints<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    theta: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let poses = poses(x, y, theta)?;
        let n = poses.len();
        let corners = py.detach(|| query::footprints(&poses));
        let flat: Vec<f64> = corners.iter().flatten().flatten().copied().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([n, 4, 2])?.into_any())
    })
}

/// The doors closed at each pose of a sequence by the simulator's door rule: (n,) int64.
#[pyfunction]
pub fn query_doors_closed<'py>(
    py: Python<'py>,
    maze: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    theta: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let maze = maze_of(maze)?;
        let poses = poses(x, y, theta)?;
        let closed = py.detach(|| query::doors_closed(&maze, &poses)).map_err(Error::from)?;
        let closed: Vec<i64> = closed.into_iter().map(i64::from).collect();
        Ok(PyArray1::from_vec(py, closed).into_any())
    })
}

/// The noise-free laser ranges at each pose with the first `doors_closed[i]` doors closed:
/// (n, samples) float32.
#[pyfunction]
pub fn query_laser<'py>(
    py: Python<'py>,
    maze: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    theta: &Bound<'py, PyAny>,
    doors_closed: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let maze = maze_of(maze)?;
        let poses = poses(x, y, theta)?;
        let closed = door_counts(doors_closed)?;
        let scans = py.detach(|| query::laser(&maze, &poses, &closed)).map_err(Error::from)?;
        let samples = scans.config.samples;
        Ok(PyArray1::from_vec(py, scans.ranges).reshape([poses.len(), samples])?.into_any())
    })
}

/// The rear sonars' noise-free ranges at each pose with the first `doors_closed[i]` doors
/// closed: (n, 8) float64.
#[pyfunction]
pub fn query_sonar<'py>(
    py: Python<'py>,
    maze: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    theta: &Bound<'py, PyAny>,
    doors_closed: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let maze = maze_of(maze)?;
        let poses = poses(x, y, theta)?;
        let closed = door_counts(doors_closed)?;
        let ranges = py.detach(|| query::sonar(&maze, &poses, &closed)).map_err(Error::from)?;
        Ok(PyArray1::from_vec(py, ranges).reshape([poses.len(), sonar::REAR_SONARS])?.into_any())
    })
}

/// The sensors' geometry and limits as a run has them (the one home of these numbers):
/// `{"laser": {...}, "sonar": {...}}`, lengths in metres, angles in radians.
#[pyfunction]
pub fn sensor_models(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let config = LaserConfig::DEFAULT;
    let bearings = Laser::new(config).bearings().to_vec();
    let laser = PyDict::new(py);
    laser.set_item("samples", config.samples)?;
    laser.set_item("mount_x", config.mount_x)?;
    laser.set_item("fov", config.fov)?;
    laser.set_item("angle_min", bearings[0])?;
    laser.set_item("angle_max", bearings[bearings.len() - 1])?;
    laser.set_item("angle_increment", config.fov / (config.samples - 1) as f64)?;
    laser.set_item("range_min", idio_sim::laser::LASER_RANGE_MIN)?;
    laser.set_item("range_max", config.range)?;
    let sonars = sonar::RearSonars::default();
    let mounts: Vec<Vec<f64>> = sonars.mounts().iter().map(|m| m.to_vec()).collect();
    let sonar_d = PyDict::new(py);
    sonar_d.set_item("count", sonar::REAR_SONARS)?;
    sonar_d.set_item("mounts", mounts)?;
    sonar_d.set_item("field_of_view", sonar::SONAR_CONE_DEG.to_radians())?;
    sonar_d.set_item("range_min", sonar::SONAR_RANGE_MIN)?;
    sonar_d.set_item("range_max", sonars.range)?;
    let d = PyDict::new(py);
    d.set_item("laser", laser)?;
    d.set_item("sonar", sonar_d)?;
    Ok(d)
}

/// Whether the camera sees each door's marker at each pose with the first
/// `doors_closed[i]` doors closed: (n, doors) bool.
#[pyfunction]
pub fn query_camera<'py>(
    py: Python<'py>,
    maze: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    theta: &Bound<'py, PyAny>,
    doors_closed: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let maze = maze_of(maze)?;
        let poses = poses(x, y, theta)?;
        let closed = door_counts(doors_closed)?;
        let seen = py.detach(|| query::camera(&maze, &poses, &closed)).map_err(Error::from)?;
        Ok(PyArray1::from_vec(py, seen).reshape([poses.len(), maze.doors.len()])?.into_any())
    })
}

/// The laser's fan at each pose from the readings `ranges` ((n, samples)): its origin
/// ((n, 2)) and the end points of rays 0, every, 2 every, ... ((n, rays, 2)), float64;
/// `every` None is 1.
#[pyfunction]
#[pyo3(signature = (x, y, theta, ranges, every = None))]
pub fn query_laser_fan<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    theta: &Bound<'py, PyAny>,
    ranges: &Bound<'py, PyAny>,
    every: Option<Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    guard(|| {
        let poses = poses(x, y, theta)?;
        let samples = idio_sim::laser::LaserConfig::DEFAULT.samples;
        let (ranges, _) = float_array(ranges, "ranges", &[Some(poses.len()), Some(samples)])?;
        let every = match every.filter(|e| !e.is_none()) {
            Some(e) => args::integer(&e, "every", 1, samples as u64, &format!("[1, {samples}]"))? as usize,
            None => 1,
        };
        let fan = py.detach(|| query::laser_fan(&poses, &ranges, every)).map_err(Error::from)?;
        let (n, rays) = (poses.len(), fan.rays);
        let origins: Vec<f64> = fan.origins.into_iter().flatten().collect();
        let ends: Vec<f64> = fan.ends.into_iter().flatten().collect();
        Ok((
            PyArray1::from_vec(py, origins).reshape([n, 2])?.into_any(),
            PyArray1::from_vec(py, ends).reshape([n, rays, 2])?.into_any(),
        ))
    })
}
