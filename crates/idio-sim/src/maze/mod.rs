//! Maze worlds: the versioned TOML format, its validation and the validated [`Maze`].
//!
//! Every error names the file, the line and the field ([`MazeError`]); a file that is not a
//! maze at all (empty, binary, huge, another TOML file) is rejected before any geometry is
//! looked at, and nothing in here can panic or loop on bad input. The checks run in the
//! order of [`validate`]; the course check ([`Maze::check_course`]) is separate.

pub mod format;
mod parts;
mod spans;
pub mod stage;
mod validate;

use std::fs::File;
use std::io::Read;
use std::path::Path;

pub use format::*;
pub use parts::{Door, Solid, SolidKind, is_strictly_convex};
pub use spans::FieldPath;
use spans::SpanIndex;
use validate::Validator;

use crate::error::{MazeError, MazeErrorKind};
use crate::geom::RobotPose;
pub use crate::geom::{SolidShape, point_segment_distance};
use crate::solvability::{self, Course};
use crate::world::World;

/// The largest maze file read, bytes. A 10,000-obstacle maze is well under 2 MB.
pub const MAX_MAZE_BYTES: u64 = 8 * 1024 * 1024;
/// A door's jambs must lie within this distance of solid geometry, metres.
pub const JAMB_TOLERANCE: f64 = 0.05;
/// A door's marker centre must lie within this distance of its opening segment, metres.
pub const MARKER_MAX_OFFSET: f64 = 0.5;
/// The closed-boundary check floods the free space with a disc of this radius (below half
/// the robot's width, so any gap the robot could use is found), metres.
pub const BOUNDARY_PROBE_RADIUS: f64 = 0.12;
/// Grid cell of the closed-boundary flood, metres.
pub const BOUNDARY_GRID: f64 = 0.05;
/// Every coordinate, and every point a solid, a marker or a closing wall reaches, lies within
/// this distance of the origin on each axis, metres. Rapier and parry run in f32, whose
/// resolution at 1000 m is 0.06 mm (0.1 mm or better everywhere inside): a world shifted far
/// from the origin is refused by name rather than run with coarse physics, and nothing
/// reaches f32's overflow inside parry.
pub const MAX_COORDINATE: f64 = 1000.0;
/// The smallest size (thickness, box side, radius, marker size) accepted, metres: below it
/// f32 physics cannot tell the shape from nothing.
pub const MIN_SIZE: f64 = 1e-4;
/// The most grid cells the closed-world and course checks may take (each costs a distance
/// query): about 100 m x 100 m at 5 cm, a few seconds of checking at most.
pub const MAX_GRID_CELLS: usize = 1 << 22;
/// The most doors a maze may have.
pub const MAX_DOORS: usize = 256;
/// The most solids (walls, boxes, polygons, discs) a maze may have, checked before anything
/// is built: eight times what the largest of Stage's bundled worlds needs (`hospital.png`,
/// 6,185 boxes), and few enough that any maze of them, however piled, validates in a second
/// or so (`docs/sim.md`).
pub const MAX_SOLIDS: usize = 50_000;

/// A validated maze, with its Rapier world built once and cloned per run.
#[derive(Debug, Clone)]
pub struct Maze {
    pub name: String,
    pub description: String,
    /// The file it came from (or the name given to [`Maze::from_toml_str`]).
    pub file: String,
    pub bounds: BoundsSpec,
    pub start: RobotPose,
    pub solids: Vec<Solid>,
    pub doors: Vec<Door>,
    /// The file's content as parsed.
    pub spec: MazeFile,
    world: World,
}

impl Maze {
    /// Reads and validates a maze file. Only regular files are read: a FIFO, a device or a
    /// socket is refused before it is opened (opening a FIFO would block).
    ///
    /// A `.world` file is a Stage world: it is imported ([`stage::import_world`]) and the
    /// maze it makes is validated. A `.png` needs a scale and is refused with a pointer to
    /// [`stage::import_png`].
    pub fn load(path: impl AsRef<Path>) -> Result<Maze, MazeError> {
        Maze::load_with(path, stage::ImportOptions::default())
    }

    /// [`Maze::load`], a Stage world read with `options` (files outside its folder).
    pub fn load_with(path: impl AsRef<Path>, options: stage::ImportOptions) -> Result<Maze, MazeError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("world") => return stage::import_world_with(path, options)?.to_maze(),
            Some("png") => {
                return Err(MazeError::new(
                    MazeErrorKind::NotAMaze,
                    &name,
                    None,
                    None,
                    "a PNG floorplan needs a scale: import it with `idiorust mazes import FILE.png --scale \
                     M_PER_PX --origin X Y --out maze.toml` (Python: `Maze.import_png`)"
                        .into(),
                ));
            }
            _ => {}
        }
        let io_err =
            |e: std::io::Error| MazeError::new(MazeErrorKind::Io, &name, None, None, format!("cannot read: {e}"));
        let not_regular = |meta: &std::fs::Metadata| {
            let what = if meta.is_dir() { "a directory" } else { "not a regular file (a FIFO, a device or a socket)" };
            MazeError::new(MazeErrorKind::Io, &name, None, None, format!("is {what}, not a maze file"))
        };
        let meta = std::fs::metadata(path).map_err(io_err)?;
        if !meta.is_file() {
            return Err(not_regular(&meta));
        }
        if meta.len() > MAX_MAZE_BYTES {
            return Err(too_large(&name, meta.len()));
        }
        let file = File::open(path).map_err(io_err)?;
        // The path may have been swapped between the two looks: check what was opened.
        let meta = file.metadata().map_err(io_err)?;
        if !meta.is_file() {
            return Err(not_regular(&meta));
        }
        // Read at most one byte past the limit.
        let mut bytes = Vec::new();
        file.take(MAX_MAZE_BYTES + 1).read_to_end(&mut bytes).map_err(io_err)?;
        if bytes.len() as u64 > MAX_MAZE_BYTES {
            return Err(too_large(&name, bytes.len() as u64));
        }
        Maze::from_bytes(&bytes, &name)
    }

    /// Validates a maze held in memory; `name` stands for the file in error messages.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Maze, MazeError> {
        if bytes.len() as u64 > MAX_MAZE_BYTES {
            return Err(too_large(name, bytes.len() as u64));
        }
        if let Some(pos) = bytes.iter().position(|&b| b == 0) {
            return Err(MazeError::new(
                MazeErrorKind::NotText,
                name,
                None,
                None,
                format!("binary data (a NUL byte at offset {pos}); a maze is a TOML text file"),
            ));
        }
        let text = std::str::from_utf8(bytes).map_err(|e| {
            MazeError::new(
                MazeErrorKind::NotText,
                name,
                None,
                None,
                format!("not UTF-8 text (invalid byte at offset {}); a maze is a TOML text file", e.valid_up_to()),
            )
        })?;
        Maze::from_toml_str(text, name)
    }

    /// Validates a maze given as TOML text.
    pub fn from_toml_str(text: &str, name: &str) -> Result<Maze, MazeError> {
        if text.len() as u64 > MAX_MAZE_BYTES {
            return Err(too_large(name, text.len() as u64));
        }
        if text.trim().is_empty() {
            return Err(MazeError::new(MazeErrorKind::Empty, name, None, None, "empty file, not a maze".into()));
        }
        let spans = SpanIndex::new(text);
        let doc = match toml::de::DeTable::parse(text) {
            Ok(doc) => doc,
            Err(e) => {
                // toml's message says what was expected, never what was found: the text may
                // be any file's.
                let line = e.span().map(|s| spans.line_of(s.start));
                let column = e.span().map(|s| format!(" at column {}", spans.column_of(s.start))).unwrap_or_default();
                return Err(MazeError::new(
                    MazeErrorKind::Syntax,
                    name,
                    line,
                    None,
                    format!("not a TOML maze file{column}: {}", e.message().trim()),
                ));
            }
        };
        check_header(doc.get_ref(), &spans, name)?;
        let spec: MazeFile = toml::from_str(text).map_err(|e| {
            let span = e.span();
            let line = span.as_ref().map(|s| spans.line_of(s.start));
            let field = span.as_ref().map(|s| spans.path_at(s)).filter(|f| !f.is_empty());
            let msg = e.message().trim().to_string();
            let kind = if msg.starts_with("unknown field") {
                MazeErrorKind::UnknownField
            } else if msg.starts_with("missing field") {
                MazeErrorKind::MissingField
            } else {
                MazeErrorKind::WrongType
            };
            MazeError::new(kind, name, line, field, msg)
        })?;
        Validator { name, spans: &spans }.validate(spec)
    }

    /// Validates a parsed maze file (no text: errors carry no line). The importers build
    /// their mazes through it.
    pub fn from_spec(spec: MazeFile, name: &str) -> Result<Maze, MazeError> {
        let spans = SpanIndex::new("");
        Validator { name, spans: &spans }.validate(spec)
    }

    /// Proves the course completable: a path for the robot from the start through every
    /// door in order, each passed door closed ([`solvability::course`]). A maze without
    /// doors is an open world (a run lasts until `t_max`) and passes. The error names the
    /// first door that cannot be reached or passed, and the obstacle in the way when there
    /// is one.
    pub fn check_course(&self) -> Result<Course, MazeError> {
        solvability::course(self)
    }

    /// A fresh copy of the maze's world with every door open.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The solid shapes in world order.
    pub fn solid_shapes(&self) -> impl Iterator<Item = &SolidShape> {
        self.solids.iter().map(|s| &s.shape)
    }

    /// Area inside the bounds, square metres.
    pub fn bounds_area(&self) -> f64 {
        (self.bounds.max[0] - self.bounds.min[0]) * (self.bounds.max[1] - self.bounds.min[1])
    }

    /// Number of obstacles (boxes, polygons, discs; walls not counted).
    pub fn obstacle_count(&self) -> usize {
        self.solids.iter().filter(|s| s.kind != SolidKind::Wall).count()
    }
}

fn too_large(name: &str, size: u64) -> MazeError {
    MazeError::new(
        MazeErrorKind::TooLarge,
        name,
        None,
        None,
        format!("{size} bytes or more; a maze file is at most {MAX_MAZE_BYTES} bytes"),
    )
}

fn check_header(doc: &toml::de::DeTable<'_>, spans: &SpanIndex<'_>, name: &str) -> Result<(), MazeError> {
    use toml::de::DeValue;
    let get = |k: &str| doc.iter().find(|(key, _)| key.get_ref().as_ref() == k).map(|(_, v)| v);
    let root = FieldPath::root();
    match get("format") {
        None => {
            return Err(MazeError::new(
                MazeErrorKind::NotAMaze,
                name,
                Some(1),
                Some("format".into()),
                format!("no `format = \"{FORMAT_NAME}\"` key: not a maze file"),
            ));
        }
        Some(v) => match v.get_ref() {
            DeValue::String(s) if s.as_ref() == FORMAT_NAME => {}
            other => {
                // Some other file's: its value is not shown.
                let found = match other {
                    DeValue::String(_) => "another string".to_string(),
                    other => {
                        let t = other.type_str();
                        format!("{} {t}", if t.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" })
                    }
                };
                return Err(MazeError::new(
                    MazeErrorKind::NotAMaze,
                    name,
                    spans.line_of_path(&root.key("format")),
                    Some("format".into()),
                    format!("must be \"{FORMAT_NAME}\", found {found}: not a maze file"),
                ));
            }
        },
    }
    match get("version").map(|v| v.get_ref()) {
        None => Err(MazeError::new(
            MazeErrorKind::MissingField,
            name,
            Some(1),
            Some("version".into()),
            format!("missing field `version` (this reader knows version {FORMAT_VERSION})"),
        )),
        Some(DeValue::Integer(i)) if i.as_str() == FORMAT_VERSION.to_string() => Ok(()),
        Some(other) => Err(MazeError::new(
            MazeErrorKind::UnsupportedVersion,
            name,
            spans.line_of_path(&root.key("version")),
            Some("version".into()),
            format!("version {} is not supported; this reader knows version {FORMAT_VERSION}", describe(other)),
        )),
    }
}

fn describe(v: &toml::de::DeValue<'_>) -> String {
    use toml::de::DeValue;
    match v {
        DeValue::String(s) => format!("\"{}\"", s.as_ref()),
        DeValue::Integer(i) => i.as_str().to_string(),
        DeValue::Float(f) => f.as_str().to_string(),
        other => format!("a {}", other.type_str()),
    }
}
