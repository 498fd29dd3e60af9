//! Typed errors of the simulator.

use std::fmt;

/// What went wrong with a maze file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MazeErrorKind {
    /// The file could not be read.
    Io,
    /// Larger than [`crate::maze::MAX_MAZE_BYTES`].
    TooLarge,
    /// Empty or only whitespace.
    Empty,
    /// Binary data or not UTF-8.
    NotText,
    /// Not valid TOML.
    Syntax,
    /// Valid TOML, but no `format = "idiorust-maze"`.
    NotAMaze,
    UnsupportedVersion,
    UnknownField,
    MissingField,
    /// A value of the wrong type (a string for a number, three coordinates for two...).
    WrongType,
    NonFinite,
    NonPositive,
    /// A polygon that is not strictly convex or has fewer than three points.
    BadPolygon,
    StartOutside,
    StartOverlaps,
    /// Free space connects the start to the outside of the bounds.
    OpenBoundary,
    /// A door whose jambs are not on geometry, or whose opening is blocked.
    DoorNotInGap,
    /// A door's marker is not in its doorway.
    MarkerNotInDoor,
    /// A door whose sides cannot be told apart from the course order.
    DoorOrder,
}

/// An invalid maze: the file, the line (when known), the field (when known) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct MazeError {
    pub kind: MazeErrorKind,
    pub file: String,
    pub line: Option<usize>,
    pub field: Option<String>,
    pub message: String,
}

impl MazeError {
    pub(crate) fn new(
        kind: MazeErrorKind,
        file: &str,
        line: Option<usize>,
        field: Option<String>,
        message: String,
    ) -> Self {
        MazeError { kind, file: file.to_string(), line, field, message }
    }
}

impl fmt::Display for MazeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        f.write_str(": ")?;
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        f.write_str(&self.message)
    }
}

/// Errors of the simulator and the episode runner.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Maze(#[from] MazeError),
    #[error("controller: {0}")]
    Core(#[from] idio_core::Error),
    #[error("invalid simulation parameter `{name}` = {value}: {reason}")]
    InvalidParam { name: &'static str, value: f64, reason: &'static str },
    #[error("the pose ({x}, {y}, {theta}) overlaps the geometry of the maze")]
    PoseBlocked { x: f64, y: f64, theta: f64 },
    #[error("antibody index {0} is out of range (0..16)")]
    InvalidAntibody(usize),
}
