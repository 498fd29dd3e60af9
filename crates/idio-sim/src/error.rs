//! Typed errors of the simulator.

use idio_core::error::Shown;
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
    /// A coordinate or size beyond what the physics resolves.
    OutOfRange,
    /// A world whose checks would take more work than the cap allows.
    TooComplex,
    /// A door's closing wall is not at its opening.
    ClosingNotAtDoor,
    /// Two doors overlap.
    DoorOverlap,
    /// The course cannot be completed: a door cannot be reached or passed.
    CourseBlocked,
    /// A Stage world names a model type or macro that is not defined.
    UnknownModel,
    /// A Stage world includes itself, or nests includes too deep.
    IncludeCycle,
    /// A bitmap that cannot be read or is not a usable floorplan.
    BadBitmap,
    /// A Stage world's `include` or `bitmap` names a file outside the world's folder (an
    /// absolute path, a `..` that climbs out, a symbolic link that leads out), not allowed.
    OutsideFolder,
}

impl MazeErrorKind {
    /// The kind's name in snake case, as Python's `MazeError.kind` carries it.
    pub const fn name(self) -> &'static str {
        match self {
            MazeErrorKind::Io => "io",
            MazeErrorKind::TooLarge => "too_large",
            MazeErrorKind::Empty => "empty",
            MazeErrorKind::NotText => "not_text",
            MazeErrorKind::Syntax => "syntax",
            MazeErrorKind::NotAMaze => "not_a_maze",
            MazeErrorKind::UnsupportedVersion => "unsupported_version",
            MazeErrorKind::UnknownField => "unknown_field",
            MazeErrorKind::MissingField => "missing_field",
            MazeErrorKind::WrongType => "wrong_type",
            MazeErrorKind::NonFinite => "non_finite",
            MazeErrorKind::NonPositive => "non_positive",
            MazeErrorKind::BadPolygon => "bad_polygon",
            MazeErrorKind::StartOutside => "start_outside",
            MazeErrorKind::StartOverlaps => "start_overlaps",
            MazeErrorKind::OpenBoundary => "open_boundary",
            MazeErrorKind::DoorNotInGap => "door_not_in_gap",
            MazeErrorKind::MarkerNotInDoor => "marker_not_in_door",
            MazeErrorKind::DoorOrder => "door_order",
            MazeErrorKind::OutOfRange => "out_of_range",
            MazeErrorKind::TooComplex => "too_complex",
            MazeErrorKind::ClosingNotAtDoor => "closing_not_at_door",
            MazeErrorKind::DoorOverlap => "door_overlap",
            MazeErrorKind::CourseBlocked => "course_blocked",
            MazeErrorKind::UnknownModel => "unknown_model",
            MazeErrorKind::IncludeCycle => "include_cycle",
            MazeErrorKind::BadBitmap => "bad_bitmap",
            MazeErrorKind::OutsideFolder => "outside_folder",
        }
    }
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
    /// An error of the controller's parameters or state (its message names the parameter).
    #[error(transparent)]
    Core(#[from] idio_core::Error),
    #[error("invalid simulation parameter `{name}` = {}: {reason}", Shown(*value))]
    InvalidParam { name: &'static str, value: f64, reason: &'static str },
    #[error("the pose ({}, {}, {}) overlaps the geometry of the maze", Shown(*x), Shown(*y), Shown(*theta))]
    PoseBlocked { x: f64, y: f64, theta: f64 },
    #[error("the pose ({}, {}, {}) is outside the maze's bounds [{xmin}, {xmax}] x [{ymin}, {ymax}]", Shown(*x), Shown(*y), Shown(*theta))]
    PoseOutside { x: f64, y: f64, theta: f64, xmin: f64, ymin: f64, xmax: f64, ymax: f64 },
    #[error("antibody index {0} is out of range (0..16)")]
    InvalidAntibody(usize),
    #[error(
        "t_max / interval = {:.0} control iterations (t_max = {t_max}, interval = {interval}), more than 1e8: \
         raise `interval` or lower `t_max`",
        t_max / interval
    )]
    TooManyIterations { t_max: f64, interval: f64 },
    #[error(
        "interval / substep = {:.0} physics sub-steps per control interval (interval = {interval}, substep = \
         {substep}), more than 1e6: raise `substep` or lower `interval`",
        interval / substep
    )]
    TooManySubsteps { interval: f64, substep: f64 },
    /// A query at given poses ([`crate::query`]) with bad input: the message names it.
    #[error("{0}")]
    InvalidQuery(String),
    #[error("the run is done: its {iterations} control iterations have used up t_max = {t_max} s; reset to run again")]
    OutOfTime { t_max: f64, iterations: u64 },
    #[error(
        "num_envs = {robots}: the vector env would need about {} MiB ({} KiB a robot in this maze), more than \
         the {} MiB this process can still allocate; use fewer robots, or several processes",
        need / (1 << 20), need / (*robots).max(1) / 1024, available / (1 << 20)
    )]
    TooManyRobots { robots: u64, need: u64, available: u64 },
}
