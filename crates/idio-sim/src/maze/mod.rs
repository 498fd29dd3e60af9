//! Maze worlds: the versioned TOML format, its validation and the validated [`Maze`].
//!
//! Every error names the file, the line and the field ([`MazeError`]); a file that is not a
//! maze at all (empty, binary, huge, another TOML file) is rejected before any geometry is
//! looked at, and nothing in here can panic or loop on bad input. The checks run in the
//! order of the validation (`validate.rs`); the course check ([`Maze::check_course`]) is separate.

mod closure;
pub mod format;
mod limits;
mod parts;
pub mod solvability;
mod spans;
pub mod stage;
mod validate;

use std::fs::File;
use std::io::Read;
use std::path::Path;

pub use format::*;
pub use limits::{
    BOUNDARY_GRID, BOUNDARY_PROBE_RADIUS, JAMB_TOLERANCE, MARKER_MAX_OFFSET, MAX_CLOSURE_QUERIES, MAX_COORDINATE,
    MAX_DOORS, MAX_GRID_CELLS, MAX_MAZE_BYTES, MAX_SOLIDS, MIN_SIZE,
};
pub use parts::{Door, Maze, Solid, SolidKind, is_strictly_convex};
use solvability::Course;
pub use spans::FieldPath;
use spans::SpanIndex;
use validate::Validator;

use crate::error::{MazeError, MazeErrorKind};
pub use crate::geom::{SolidShape, point_segment_distance};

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
        Maze::load_with_start(path, options, None)
    }

    /// [`Maze::load_with`] with the start pose `start` (x, y, heading in radians) instead of
    /// the file's: validated as a maze file's start is (finite, inside the bounds, clear of
    /// the geometry). A Stage world without a start pose of its own needs one.
    pub fn load_with_start(
        path: impl AsRef<Path>,
        options: stage::ImportOptions,
        start: Option<[f64; 3]>,
    ) -> Result<Maze, MazeError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("world") => return stage::import_world_with(path, options)?.to_maze_with(start),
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
        let maze = Maze::from_bytes(&bytes, &name)?;
        match start {
            Some(start) => maze.with_start(start),
            None => Ok(maze),
        }
    }

    /// The same maze started at `start` (x, y, heading in radians), validated again: an error
    /// names the file and says the start was the one given.
    pub fn with_start(&self, start: [f64; 3]) -> Result<Maze, MazeError> {
        let mut spec = self.spec.clone();
        spec.start = StartSpec { x: start[0], y: start[1], heading: start[2] };
        Maze::from_spec(spec, &self.file).map_err(|mut e| {
            // The start given has no line in the file.
            e.line = None;
            e.message = format!("{} (the start given)", e.message);
            e
        })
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

    /// Proves the course completable: a path for the robot from the start through every
    /// door in order, each passed door closed ([`solvability::course`]). A maze without
    /// doors is an open world (a run lasts until `t_max`) and passes. The error names the
    /// first door that cannot be reached or passed, and the obstacle in the way when there
    /// is one.
    pub fn check_course(&self) -> Result<Course, MazeError> {
        solvability::course(self)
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
