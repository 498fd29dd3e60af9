//! Bindings of idio-sim: mazes, run specs, runs and batches, and the step-wise simulation.

use std::sync::{Arc, Mutex, OnceLock, PoisonError};
use std::time::Duration;

use idio_sim::maze::{SolidKind, SolidShape};
use idio_sim::{Maze as SimMaze, Next, ProcessLocal, RunOutput};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::args::{self, Given, Seed};
use crate::errors::{Error, Kind, guard};

/// A start pose given from Python: `None`, or a sequence (x, y, heading) of three numbers
/// (their values are the maze validation's to check).
fn start_pose(start: Option<&Bound<'_, PyAny>>) -> PyResult<Option<[f64; 3]>> {
    let Some(v) = start.filter(|v| !v.is_none()) else { return Ok(None) };
    let expected = || -> PyErr { Error::config("argument `start`: expected (x, y, heading), three numbers").into() };
    if v.is_instance_of::<pyo3::types::PyString>()
        || v.is_instance_of::<pyo3::types::PyBytes>()
        || v.is_instance_of::<pyo3::types::PyByteArray>()
    {
        return Err(expected());
    }
    // At most one item past the three: an endless iterator is refused, not drained.
    let items: Vec<Bound<'_, PyAny>> = v.try_iter().map_err(|_| expected())?.take(4).collect::<PyResult<_>>()?;
    let [x, y, h] = items.as_slice() else { return Err(expected()) };
    Ok(Some([args::float(x, "start[0]")?, args::float(y, "start[1]")?, args::float(h, "start[2]")?]))
}

/// A validated maze world.
#[pyclass(module = "idiorust._core", frozen)]
#[derive(Debug, Clone)]
pub struct Maze {
    pub inner: Arc<SimMaze>,
}

#[pymethods]
impl Maze {
    /// A built-in maze by name (`builtin_mazes()`) or a path to a maze file. A Stage world's
    /// includes and bitmaps must lie inside its folder unless `allow_outside`. `start`
    /// (x, y, heading in radians) replaces the maze's start pose, validated as the file's is;
    /// a Stage world without a start pose of its own needs it.
    #[staticmethod]
    #[pyo3(signature = (name_or_path, *, allow_outside = false, start = None))]
    fn load(
        py: Python<'_>,
        name_or_path: std::path::PathBuf,
        allow_outside: bool,
        start: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Maze> {
        guard(|| {
            let options = idio_sim::maze::stage::ImportOptions { allow_outside };
            let start = start_pose(start.as_ref())?;
            let maze =
                py.detach(|| idio_sim::builtin::load_with_start(&name_or_path, options, start)).map_err(Error::from)?;
            Ok(Maze { inner: Arc::new(maze) })
        })
    }

    /// A maze from TOML text; `name` stands for the file in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_string(text: &str, name: &str) -> PyResult<Maze> {
        guard(|| Ok(Maze { inner: Arc::new(SimMaze::from_toml_str(text, name).map_err(Error::from)?) }))
    }

    /// A seeded generated maze (`idio_sim::generate`): rooms in a `layout` ("chain", "ring"
    /// or "grid"), a doorway with a cyan marker in each wall the course crosses, `obstacles`
    /// (a count; default two per room) or a target `free_fraction`, `kinds` a list of
    /// "boxes", "discs", "polygons" (each entry weighs 1). Returns `(toml_text, maze)`; the
    /// maze passes `check_course`. A bad argument is a `ConfigError` naming it; a spec no draw
    /// satisfies is a `MazeError`.
    #[staticmethod]
    #[pyo3(signature = (
        layout, rooms, seed, *, rows = None, room_size = None, door_width = None, obstacles = None,
        free_fraction = None, kinds = None, name = None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn generate(
        py: Python<'_>,
        layout: &Bound<'_, PyAny>,
        rooms: &Bound<'_, PyAny>,
        seed: &Bound<'_, PyAny>,
        rows: Option<Bound<'_, PyAny>>,
        room_size: Option<Bound<'_, PyAny>>,
        door_width: Option<Bound<'_, PyAny>>,
        obstacles: Option<Bound<'_, PyAny>>,
        free_fraction: Option<Bound<'_, PyAny>>,
        kinds: Option<Bound<'_, PyAny>>,
        name: Option<Bound<'_, PyAny>>,
    ) -> PyResult<(String, Maze)> {
        use idio_sim::generate::{GeneratorSpec, Layout, MAX_OBSTACLES, MAX_ROOMS, Obstacles};
        guard(|| {
            let bad = |arg: &str, expected: &str, v: &Bound<'_, PyAny>| -> PyErr {
                let repr = v.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
                Error::config(format!("argument `{arg}`: expected {expected}, got {repr}")).into()
            };
            let layout_name: String =
                layout.extract().map_err(|_| bad("layout", "\"chain\", \"ring\" or \"grid\"", layout))?;
            let layout =
                Layout::parse(&layout_name).ok_or_else(|| bad("layout", "\"chain\", \"ring\" or \"grid\"", layout))?;
            let rooms = args::integer(rooms, "rooms", 0, MAX_ROOMS as u64, &format!("[0, {MAX_ROOMS}]"))? as usize;
            let seed = args::seed(seed, "seed")?;
            fn given<'py>(v: &Option<Bound<'py, PyAny>>) -> Option<Bound<'py, PyAny>> {
                v.as_ref().filter(|v| !v.is_none()).cloned()
            }
            let rows = match given(&rows) {
                Some(v) => Some(args::integer(&v, "rows", 0, MAX_ROOMS as u64, &format!("[0, {MAX_ROOMS}]"))? as usize),
                None => None,
            };
            let mut spec = GeneratorSpec { layout, rooms, rows, seed, ..GeneratorSpec::default() };
            spec.obstacles = Obstacles::Count(2 * rooms);
            spec.name = match given(&name) {
                Some(v) => v.extract::<String>().map_err(|_| bad("name", "a str", &v))?,
                None => format!("gen-{}-{rooms}-s{seed}", layout.name()),
            };
            if let Some(v) = given(&room_size) {
                let expected = "a pair (min, max) of numbers";
                let items: Vec<Bound<'_, PyAny>> = match v.try_iter() {
                    Ok(it) if !v.is_instance_of::<pyo3::types::PyString>() => {
                        it.collect::<PyResult<_>>().map_err(|_| bad("room_size", expected, &v))?
                    }
                    _ => return Err(bad("room_size", expected, &v)),
                };
                let [lo, hi] = items.as_slice() else { return Err(bad("room_size", expected, &v)) };
                spec.room_size = [args::float(lo, "room_size")?, args::float(hi, "room_size")?];
            }
            spec.door_width = args::float_or(door_width.as_ref(), "door_width", spec.door_width)?;
            match (given(&obstacles), given(&free_fraction)) {
                (Some(_), Some(_)) => {
                    return Err(Error::config(
                        "argument `free_fraction`: give `obstacles` or `free_fraction`, not both",
                    )
                    .into());
                }
                (Some(n), None) => {
                    let range = format!("[0, {MAX_OBSTACLES}]");
                    spec.obstacles =
                        Obstacles::Count(args::integer(&n, "obstacles", 0, MAX_OBSTACLES as u64, &range)? as usize);
                }
                (None, Some(f)) => spec.obstacles = Obstacles::FreeFraction(args::float(&f, "free_fraction")?),
                (None, None) => {}
            }
            if let Some(v) = given(&kinds) {
                let expected = "a list of \"boxes\", \"discs\", \"polygons\"";
                if v.is_instance_of::<pyo3::types::PyString>() {
                    return Err(bad("kinds", expected, &v));
                }
                let mut weights = [0.0; 3];
                for item in v.try_iter().map_err(|_| bad("kinds", expected, &v))? {
                    let item = item?;
                    let k: String = item.extract().map_err(|_| bad("kinds", expected, &item))?;
                    let i = ["boxes", "discs", "polygons"].iter().position(|n| *n == k.trim().to_ascii_lowercase());
                    let Some(i) = i else { return Err(bad("kinds", expected, &item)) };
                    weights[i] += 1.0;
                }
                spec.kinds = weights;
            }
            spec.validate().map_err(|e| {
                let field = e.field.clone().unwrap_or_default();
                Error::config(format!("argument `{field}`: {}", e.message))
            })?;
            let (text, maze) = py.detach(|| idio_sim::generate(&spec)).map_err(Error::from)?;
            Ok((text, Maze { inner: Arc::new(maze) }))
        })
    }

    /// Imports a Stage world file (`idio_sim::maze::stage`; its includes and bitmaps are
    /// read relative to it). Returns `(maze, toml_text, warnings)`: the validated maze, the
    /// equivalent maze file (it reloads to the same maze) and one line per model not
    /// imported. A malformed world is a `MazeError` naming the file and line. Includes and
    /// bitmaps outside the world's folder are refused (`outside_folder`) unless
    /// `allow_outside`. `start` (x, y, heading in radians) replaces the robot's pose as the
    /// start; a world whose robot's pose overlaps the geometry has no start pose (a warning
    /// says so) and gives `None` for the maze unless `start` is given.
    #[staticmethod]
    #[pyo3(signature = (path, *, allow_outside = false, start = None))]
    fn import_world(
        py: Python<'_>,
        path: std::path::PathBuf,
        allow_outside: bool,
        start: Option<Bound<'_, PyAny>>,
    ) -> PyResult<(Option<Maze>, String, Vec<String>)> {
        guard(|| {
            let options = idio_sim::maze::stage::ImportOptions { allow_outside };
            let start = start_pose(start.as_ref())?;
            let (maze, text, warnings) = py
                .detach(|| {
                    let mut imported = idio_sim::maze::stage::import_world_with(&path, options)?;
                    if let Some(start) = start {
                        imported.set_start(start);
                    }
                    let maze = if imported.no_start.is_some() { None } else { Some(imported.to_maze()?) };
                    Ok::<_, idio_sim::MazeError>((maze, imported.to_toml(), imported.warnings))
                })
                .map_err(Error::from)?;
            Ok((maze.map(|m| Maze { inner: Arc::new(m) }), text, warnings))
        })
    }

    /// Imports a PNG floorplan: `scale` metres per pixel, `origin` the (x, y) of the image's
    /// bottom-left corner. Wall pixels by Stage's rule (first sample at most 127), the
    /// image's edge closed by thin strips, the start at the free point farthest from any
    /// wall (a warning says where). Returns `(maze, toml_text, warnings)`.
    #[staticmethod]
    #[pyo3(signature = (path, scale, origin = None))]
    fn import_png(
        py: Python<'_>,
        path: std::path::PathBuf,
        scale: &Bound<'_, PyAny>,
        origin: Option<Bound<'_, PyAny>>,
    ) -> PyResult<(Maze, String, Vec<String>)> {
        guard(|| {
            let scale = args::float(scale, "scale")?;
            if !(scale.is_finite() && scale > 0.0) {
                return Err(Error::config(format!(
                    "argument `scale`: must be a positive number of metres per pixel, got {scale}"
                ))
                .into());
            }
            let origin = match origin.filter(|o| !o.is_none()) {
                None => [0.0, 0.0],
                Some(o) => {
                    let items: Vec<Bound<'_, PyAny>> = match o.try_iter() {
                        Ok(it) if !o.is_instance_of::<pyo3::types::PyString>() => it.collect::<PyResult<_>>()?,
                        _ => return Err(Error::config("argument `origin`: expected a pair (x, y) of numbers").into()),
                    };
                    let [x, y] = items.as_slice() else {
                        return Err(Error::config("argument `origin`: expected a pair (x, y) of numbers").into());
                    };
                    [args::float(x, "origin")?, args::float(y, "origin")?]
                }
            };
            let (maze, text, warnings) = py
                .detach(|| {
                    let imported = idio_sim::maze::stage::import_png(&path, scale, origin)?;
                    Ok::<_, idio_sim::MazeError>((imported.to_maze()?, imported.to_toml(), imported.warnings))
                })
                .map_err(Error::from)?;
            Ok((Maze { inner: Arc::new(maze) }, text, warnings))
        })
    }

    /// Proves the course completable (a path for the robot through every door in order,
    /// each passed door closed); raises `MazeError` naming the door that cannot be reached or
    /// passed. A maze without doors is an open world and passes. Returns `doors`,
    /// `open_world`, `free_area_fraction` and a one-line `summary`.
    fn check_course<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let course = py.detach(|| self.inner.check_course()).map_err(Error::from)?;
            let d = PyDict::new(py);
            d.set_item("doors", course.doors)?;
            d.set_item("open_world", course.open_world())?;
            d.set_item("free_area_fraction", course.free_area_fraction)?;
            d.set_item("summary", course.describe())?;
            Ok(d)
        })
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }

    #[getter]
    fn doors(&self) -> usize {
        self.inner.doors.len()
    }

    #[getter]
    fn obstacles(&self) -> usize {
        self.inner.obstacle_count()
    }

    /// The geometry for plotting: bounds, walls, obstacles, doors, start. Every wall and
    /// door-closing wall also comes as its outline (`wall_corners`, `closing_corners`): the
    /// four corners of the rectangle the simulator builds, square ends included; each
    /// marker as its square (`marker_corners`, along the opening as the camera sees it). Numbers are
    /// rounded to the nanometre (no `-3e-16` for a zero).
    fn geometry<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.inner;
        let d = PyDict::new(py);
        let b = m.bounds;
        d.set_item("bounds", clean_all([b.min[0], b.min[1], b.max[0], b.max[1]]))?;
        d.set_item("start", clean_all([m.start.x, m.start.y, m.start.theta]))?;
        let walls = PyList::empty(py);
        let wall_corners = PyList::empty(py);
        let obstacles = PyList::empty(py);
        for solid in &m.solids {
            let o = PyDict::new(py);
            match (&solid.shape, solid.kind) {
                (SolidShape::Rect { centre, half, heading }, SolidKind::Wall) => {
                    walls.append(clean_all(rect_as_segment(*centre, *half, *heading)))?;
                    wall_corners.append(corners(&solid.shape))?;
                    continue;
                }
                (SolidShape::Rect { centre, half, heading }, _) => {
                    o.set_item("kind", "box")?;
                    o.set_item("centre", clean_all(*centre))?;
                    o.set_item("size", clean_all([2.0 * half[0], 2.0 * half[1]]))?;
                    o.set_item("heading", clean(*heading))?;
                    o.set_item("corners", corners(&solid.shape))?;
                }
                (SolidShape::Polygon { points }, _) => {
                    o.set_item("kind", "polygon")?;
                    o.set_item("points", points.iter().map(|p| clean_all(*p)).collect::<Vec<_>>())?;
                }
                (SolidShape::Disc { centre, radius }, _) => {
                    o.set_item("kind", "disc")?;
                    o.set_item("centre", clean_all(*centre))?;
                    o.set_item("radius", clean(*radius))?;
                }
            }
            obstacles.append(o)?;
        }
        d.set_item("walls", walls)?;
        d.set_item("wall_corners", wall_corners)?;
        d.set_item("obstacles", obstacles)?;
        let doors = PyList::empty(py);
        for door in &m.doors {
            let o = PyDict::new(py);
            let [a, b] = door.opening;
            o.set_item("opening", clean_all([a[0], a[1], b[0], b[1]]))?;
            o.set_item("marker", clean_all([door.marker_centre[0], door.marker_centre[1], door.marker_size]))?;
            o.set_item("marker_corners", corners(&door.marker_square()))?;
            if let SolidShape::Rect { centre, half, heading } = door.closing {
                o.set_item("closing", clean_all(rect_as_segment(centre, half, heading)))?;
                o.set_item("closing_corners", corners(&door.closing))?;
            }
            doors.append(o)?;
        }
        d.set_item("doors", doors)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Maze(name={:?}, doors={}, obstacles={})",
            self.inner.name,
            self.inner.doors.len(),
            self.inner.obstacle_count()
        )
    }
}

/// A wall rectangle as its centre line [x0, y0, x1, y1, thickness] (square ends).
fn rect_as_segment(centre: [f64; 2], half: [f64; 2], heading: f64) -> [f64; 5] {
    let along = (half[0] - half[1]).max(0.0);
    let (c, s) = (heading.cos(), heading.sin());
    [centre[0] - along * c, centre[1] - along * s, centre[0] + along * c, centre[1] + along * s, 2.0 * half[1]]
}

/// A length or angle rounded to 1e-9 (a nanometre): drawings and `mazes show` print `0`, not
/// `-3.06e-16`, and `0.3`, not `0.30000000000000004`.
fn clean(v: f64) -> f64 {
    // `+ 0.0` turns a rounded -0.0 into 0.0.
    if v.is_finite() && v.abs() < 1e9 { (v * 1e9).round() / 1e9 + 0.0 } else { v }
}

fn clean_all<const N: usize>(v: [f64; N]) -> [f64; N] {
    v.map(clean)
}

/// The outline of a rectangular solid as the simulator builds it, corners as [x, y].
fn corners(shape: &SolidShape) -> Vec<[f64; 2]> {
    shape.rect_corners().map(|c| c.iter().map(|p| clean_all(*p)).collect()).unwrap_or_default()
}

/// The built-in maze names.
#[pyfunction]
pub fn builtin_mazes() -> Vec<&'static str> {
    idio_sim::builtin::builtin_names().collect()
}

/// Everything one run is a function of. Validated when built.
#[pyclass(module = "idiorust._core", frozen)]
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub inner: idio_sim::RunSpec,
    /// The run key, made on first use (a spec only run needs none).
    key: OnceLock<String>,
}

#[pymethods]
impl RunSpec {
    #[new]
    #[pyo3(signature = (maze, system, paratope = None, seed = Seed(0), **params))]
    fn new<'py>(
        py: Python<'py>,
        maze: &Bound<'py, PyAny>,
        system: &Bound<'py, PyAny>,
        paratope: Option<&Bound<'py, PyAny>>,
        seed: Seed,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Self> {
        guard(|| {
            // Argument parsing and every range rule: `args::Given` (the Rust crates' rules);
            // an unknown keyword is a ConfigError listing the known ones.
            let (given, extra) = Given::from_kwargs(params, &["log"])?;
            let log = extra.into_iter().next().flatten();
            let (system, external) = args::run_system(system)?;
            let cfg = given.controller(system, paratope).map_err(|e| args::in_context(e, external.as_ref()))?;
            let sim = given.sim()?;
            let (log, log_full) = log_level(log.as_ref())?;
            if given.fixed_rl_score() {
                args::warn_fixed_rl_score(py)?;
            }
            let seed = seed.0;
            let maze = args::native::<Maze>(maze, "maze", "Maze")?;
            let mut inner = idio_sim::RunSpec::new(maze.inner.clone(), cfg.system, cfg.paratope, seed);
            inner.network = cfg.network;
            inner.rl = cfg.rl;
            inner.selection = cfg.selection;
            inner.variants = cfg.variants;
            inner.sim = sim;
            inner.controller = external;
            inner.log = log;
            inner.log_full = log_full;
            Ok(RunSpec { inner, key: OnceLock::new() })
        })
    }

    /// The run's identity (the results stores' key): a one-line JSON object with sorted keys,
    /// the key and model versions, the readable maze / system / paratope / seed and the
    /// SHA-256 of [`RunSpec::spec_json`]. Equal keys, equal runs.
    fn key(&self) -> PyResult<String> {
        if let Some(key) = self.key.get() {
            return Ok(key.clone());
        }
        let key = idio_sim::spec_key(&self.inner).map_err(|e| Error::config(format!("run key: {e}")))?;
        Ok(self.key.get_or_init(|| key).clone())
    }

    /// The canonical JSON of the whole spec (maze content, paratope values, every
    /// parameter; not the log flag): what the key's `spec_sha256` is the SHA-256 of.
    fn spec_json(&self) -> PyResult<String> {
        idio_sim::spec_json(&self.inner).map_err(|e| Error::config(format!("run spec: {e}")).into())
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// The system's canonical name (a controller written in Python: its canonical name).
    #[getter]
    fn system(&self) -> &str {
        self.inner.controller.as_ref().map_or(self.inner.system.name(), |c| c.name.as_str())
    }

    fn __repr__(&self) -> String {
        format!(
            "RunSpec(maze={:?}, system={:?}, paratope={:?}, seed={})",
            self.inner.maze.name,
            self.system(),
            self.inner.paratope.name(),
            self.inner.seed
        )
    }
}

/// `log`: False, None or "off" (no log), True or "basic" (the basic log), "full" (the basic
/// log and the full columns): (log, log_full).
fn log_level(value: Option<&Bound<'_, PyAny>>) -> PyResult<(bool, bool)> {
    if let Some(v) = value.filter(|v| v.is_instance_of::<pyo3::types::PyString>()) {
        return match v.extract::<String>()?.as_str() {
            "off" => Ok((false, false)),
            "basic" => Ok((true, false)),
            "full" => Ok((true, true)),
            other => Err(Error::config(format!(
                "argument `log`: expected True, False, 'off', 'basic' or 'full', got {other:?}"
            ))
            .into()),
        };
    }
    Ok((args::flag(value, "log", false)?, false))
}

/// The outcome of one run: its summary (the fields of [`SUMMARY_FIELDS`]) and, when asked
/// for, its per-iteration log.
#[pyclass(module = "idiorust._core", frozen)]
#[derive(Debug)]
pub struct RunResult {
    summary: Py<PyDict>,
    log: Option<Py<PyDict>>,
}

#[pymethods]
impl RunResult {
    #[getter]
    fn summary(&self, py: Python<'_>) -> Py<PyDict> {
        self.summary.clone_ref(py)
    }

    #[getter]
    fn log(&self, py: Python<'_>) -> Option<Py<PyDict>> {
        self.log.as_ref().map(|l| l.clone_ref(py))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("RunResult(summary={})", self.summary.bind(py).repr().map(|r| r.to_string()).unwrap_or_default())
    }
}

/// The module's constants of run identity and of the summary: `KEY_VERSION`,
/// `MODEL_VERSION`, `SUMMARY_FIELDS` (a tuple of (name, kind) pairs in declaration order,
/// kind one of "bool", "int", "float", read off the Rust struct) and `RunSummary`, the
/// `TypedDict` of those fields (made here from the same list).
pub fn add_constants(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("KEY_VERSION", idio_sim::KEY_VERSION)?;
    m.add("MODEL_VERSION", idio_sim::MODEL_VERSION)?;
    let fields: Vec<(String, &str)> = idio_sim::summary_fields();
    let builtins = py.import("builtins")?;
    let annotations = PyDict::new(py);
    for (name, kind) in &fields {
        // The kinds are the names of Python's own types.
        annotations.set_item(name, builtins.getattr(*kind)?)?;
    }
    let typed = py.import("typing")?.getattr("TypedDict")?.call1(("RunSummary", annotations))?;
    typed.setattr("__module__", "idiorust._core")?;
    typed.setattr("__doc__", "A run's summary (the Rust RunSummary): see SUMMARY_FIELDS.")?;
    m.add("RunSummary", typed)?;
    m.add("SUMMARY_FIELDS", pyo3::types::PyTuple::new(py, fields)?)?;
    Ok(())
}

/// What made this module: `version` (the package's), `commit` (the git commit it was built
/// from, "unknown" when the build saw none), `model_version` and `key_version` (the run
/// identity's, [`idio_sim::MODEL_VERSION`] and [`idio_sim::KEY_VERSION`]).
#[pyfunction]
pub fn build_info(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let info = PyDict::new(py);
    info.set_item("version", env!("CARGO_PKG_VERSION"))?;
    info.set_item("commit", env!("IDIORUST_COMMIT"))?;
    info.set_item("model_version", idio_sim::MODEL_VERSION)?;
    info.set_item("key_version", idio_sim::KEY_VERSION)?;
    Ok(info)
}

/// The (key version, model version) of a stored run key; keys of layout 1 (before model
/// versions) give model version 0. Text that is no run key is a `ConfigError`.
#[pyfunction]
pub fn key_versions(key: &str) -> PyResult<(u32, u32)> {
    guard(|| {
        idio_sim::key_versions(key).ok_or_else(|| {
            let shown: String = key.chars().take(60).collect();
            Error::config(format!("not a run key: {shown:?}")).into()
        })
    })
}

fn result(py: Python<'_>, out: RunOutput) -> PyResult<RunResult> {
    let summary = PyDict::new(py);
    let value = serde_json::to_value(out.summary).map_err(|e| Error::config(e.to_string()))?;
    if let serde_json::Value::Object(map) = value {
        for (k, v) in map {
            match v {
                serde_json::Value::Bool(b) => summary.set_item(k, b)?,
                serde_json::Value::Number(n) if n.is_u64() => summary.set_item(k, n.as_u64())?,
                serde_json::Value::Number(n) => summary.set_item(k, n.as_f64())?,
                // Rates without a sample serialise as null; Python gets NaN.
                _ => summary.set_item(k, f64::NAN)?,
            }
        }
    }
    let log = match out.log {
        None => None,
        Some(l) => {
            // The columns are documented in `_core.pyi` (`RunLog`) and docs/experiments.md.
            let d = PyDict::new(py);
            let n = l.len();
            d.set_item("t", PyArray1::from_vec(py, l.time))?;
            d.set_item("x", PyArray1::from_vec(py, l.x))?;
            d.set_item("y", PyArray1::from_vec(py, l.y))?;
            d.set_item("theta", PyArray1::from_vec(py, l.theta))?;
            d.set_item("presenting", PyArray1::from_vec(py, l.presenting))?;
            d.set_item("dominant", PyArray1::from_vec(py, l.dominant))?;
            d.set_item("alpha", PyArray1::from_vec(py, l.alpha))?;
            d.set_item("executed", PyArray1::from_vec(py, l.executed))?;
            d.set_item("tau", PyArray1::from_vec(py, l.tau))?;
            let c = l.concentrations;
            if c.len() == n * idio_core::N && n > 0 {
                d.set_item("concentrations", PyArray1::from_vec(py, c).reshape([n, idio_core::N])?)?;
            } else {
                d.set_item("concentrations", py.None())?;
            }
            if let Some(f) = l.full {
                // Moved into numpy (no copy); 16-per-row columns reshaped to (n, 16) views.
                let rows = [n, idio_core::N];
                d.set_item("ranking", PyArray1::from_vec(py, f.ranking).reshape(rows)?)?;
                d.set_item("rank_executed", PyArray1::from_vec(py, f.rank_executed))?;
                d.set_item("rank_beta", PyArray1::from_vec(py, f.rank_beta))?;
                d.set_item("s1", PyArray1::from_vec(py, f.s1).reshape(rows)?)?;
                d.set_item("s2", PyArray1::from_vec(py, f.s2).reshape(rows)?)?;
                d.set_item("s3", PyArray1::from_vec(py, f.s3).reshape(rows)?)?;
                d.set_item("sg", PyArray1::from_vec(py, f.sg).reshape(rows)?)?;
                d.set_item("paratope_dominant", PyArray1::from_vec(py, f.paratope_dominant).reshape(rows)?)?;
                d.set_item("rl_verdict", PyArray1::from_vec(py, f.rl_verdict))?;
                d.set_item("stalled", PyArray1::from_vec(py, f.stalled))?;
                d.set_item("stalled_previous", PyArray1::from_vec(py, f.stalled_previous))?;
                d.set_item("doors_passed", PyArray1::from_vec(py, f.doors_passed))?;
                d.set_item("linear", PyArray1::from_vec(py, f.linear))?;
                d.set_item("angular", PyArray1::from_vec(py, f.angular))?;
            }
            Some(d.unbind())
        }
    };
    Ok(RunResult { summary: summary.unbind(), log })
}

/// One run (GIL released).
#[pyfunction]
pub fn run(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<RunResult> {
    guard(|| {
        let spec = args::native::<RunSpec>(spec, "spec", "RunSpec")?;
        let inner = &spec.inner;
        let out = py.detach(|| idio_sim::run(inner)).map_err(Error::from)?;
        result(py, out)
    })
}

/// How long a waiting stream sleeps between looks at Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs in flight on the native pool; iterate for `(index, RunResult)` as each finishes.
#[pyclass(module = "idiorust._core", frozen)]
#[derive(Debug)]
pub struct RunStream {
    /// Out of reach in a process forked after the stream started (its runs stay in the
    /// parent, and its lock may be held by a thread that stayed there too).
    inner: ProcessLocal<Mutex<idio_sim::RunStream>>,
}

#[pymethods]
impl RunStream {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next run to finish: waits with the GIL released, checks for Ctrl-C every 50 ms.
    /// A run that failed raises its error here (the stream goes on with the others).
    fn __next__(&self, py: Python<'_>) -> PyResult<Option<(usize, RunResult)>> {
        guard(|| {
            let inner = self.inner()?;
            loop {
                py.check_signals()?;
                let next = py.detach(|| inner.lock().unwrap_or_else(PoisonError::into_inner).next_timeout(SIGNAL_POLL));
                match next {
                    Next::Run(index, out) => return Ok(Some((index, result(py, out.map_err(Error::from)?)?))),
                    Next::Waiting => crate::hooks::waited(py)?,
                    Next::Done => return Ok(None),
                }
            }
        })
    }

    /// Runs not delivered yet.
    fn __len__(&self) -> PyResult<usize> {
        Ok(self.inner()?.lock().unwrap_or_else(PoisonError::into_inner).remaining())
    }
}

impl RunStream {
    fn inner(&self) -> PyResult<&Mutex<idio_sim::RunStream>> {
        self.inner.get().ok_or_else(|| {
            Error::new(
                Kind::Simulation,
                "this run stream was started before the process forked and its runs stay in the parent: \
                 start the runs again in this process",
            )
            .into()
        })
    }
}

/// Starts every spec on the native pool (one long-lived pool per thread count; `threads`
/// None = one per core) and returns a [`RunStream`] of their results in the order they
/// finish. Dropping the stream cancels the runs not yet started.
#[pyfunction]
#[pyo3(signature = (specs, threads = None))]
pub fn run_stream(specs: &Bound<'_, PyAny>, threads: Option<Bound<'_, PyAny>>) -> PyResult<RunStream> {
    guard(|| stream_of(&args::native_list::<RunSpec>(specs, "specs", "RunSpec")?, threads.as_ref()))
}

fn stream_of(specs: &[PyRef<'_, RunSpec>], threads: Option<&Bound<'_, PyAny>>) -> PyResult<RunStream> {
    let threads = args::threads(threads)?;
    let specs: Vec<idio_sim::RunSpec> = specs.iter().map(|s| s.inner.clone()).collect();
    Ok(RunStream { inner: ProcessLocal::new(Mutex::new(idio_sim::run_stream(specs, threads))) })
}

/// Many runs in parallel (GIL released); results in input order, identical to running them
/// one by one. Ctrl-C is honoured while waiting.
#[pyfunction]
#[pyo3(signature = (specs, threads = None))]
pub fn run_batch(
    py: Python<'_>,
    specs: &Bound<'_, PyAny>,
    threads: Option<Bound<'_, PyAny>>,
) -> PyResult<Vec<RunResult>> {
    guard(|| {
        let specs = args::native_list::<RunSpec>(specs, "specs", "RunSpec")?;
        let n = specs.len();
        let stream = stream_of(&specs, threads.as_ref())?;
        let mut out: Vec<Option<RunResult>> = (0..n).map(|_| None).collect();
        while let Some((index, r)) = stream.__next__(py)? {
            out[index] = Some(r);
        }
        out.into_iter()
            .enumerate()
            .map(|(i, r)| r.ok_or_else(|| Error::new(Kind::Internal, format!("run {i} gave no result")).into()))
            .collect()
    })
}
