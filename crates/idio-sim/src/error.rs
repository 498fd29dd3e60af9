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
    /// A `version` this build does not read.
    UnsupportedVersion,
    /// A field the format does not define (a misspelling, say).
    UnknownField,
    /// A required field is absent.
    MissingField,
    /// A value of the wrong type (a string for a number, three coordinates for two...).
    WrongType,
    /// A number that is NaN or infinite.
    NonFinite,
    /// A size, thickness or radius that is zero or negative.
    NonPositive,
    /// A polygon that is not strictly convex or has fewer than three points.
    BadPolygon,
    /// The start pose is outside the bounds.
    StartOutside,
    /// The robot's footprint at the start overlaps the geometry.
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
    /// What went wrong.
    pub kind: MazeErrorKind,
    /// The file as named to the loader (or the name a maze from text stands for).
    pub file: String,
    /// The 1-based line, when the error has one.
    pub line: Option<usize>,
    /// The field's dotted path (`doors[1].marker.centre`), when the error has one.
    pub field: Option<String>,
    /// Why, in one line.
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
    /// An invalid maze.
    #[error(transparent)]
    Maze(#[from] MazeError),
    /// An error of the controller's parameters or state (its message names the parameter).
    #[error(transparent)]
    Core(#[from] idio_core::Error),
    /// A simulator parameter out of its range.
    #[error("invalid simulation parameter `{name}` = {}: {reason}", Shown(*value))]
    InvalidParam {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// A pose (m, m, rad) at which the robot's footprint overlaps the maze's geometry.
    #[error("the pose ({}, {}, {}) overlaps the geometry of the maze", Shown(*x), Shown(*y), Shown(*theta))]
    PoseBlocked {
        /// The centre of rotation's x, m.
        x: f64,
        /// The centre of rotation's y, m.
        y: f64,
        /// The heading, rad.
        theta: f64,
    },
    /// A pose (m, m, rad) outside the maze's bounds `[xmin, xmax] x [ymin, ymax]` (m).
    #[error("the pose ({}, {}, {}) is outside the maze's bounds [{xmin}, {xmax}] x [{ymin}, {ymax}]", Shown(*x), Shown(*y), Shown(*theta))]
    PoseOutside {
        /// The centre of rotation's x, m.
        x: f64,
        /// The centre of rotation's y, m.
        y: f64,
        /// The heading, rad.
        theta: f64,
        /// The bounds' lower x, m.
        xmin: f64,
        /// The bounds' lower y, m.
        ymin: f64,
        /// The bounds' upper x, m.
        xmax: f64,
        /// The bounds' upper y, m.
        ymax: f64,
    },
    /// An antibody index outside Table 2's 0..16.
    #[error("antibody index {0} is out of range (0..16)")]
    InvalidAntibody(usize),
    /// A run of more than 1e8 control iterations (`t_max / interval`).
    #[error(
        "t_max / interval = {:.0} control iterations (t_max = {t_max}, interval = {interval}), more than 1e8: \
         raise `interval` or lower `t_max`",
        t_max / interval
    )]
    TooManyIterations {
        /// The run's length, s.
        t_max: f64,
        /// The control interval, s.
        interval: f64,
    },
    /// More than 1e6 physics sub-steps per control interval (`interval / substep`).
    #[error(
        "interval / substep = {:.0} physics sub-steps per control interval (interval = {interval}, substep = \
         {substep}), more than 1e6: raise `substep` or lower `interval`",
        interval / substep
    )]
    TooManySubsteps {
        /// The control interval, s.
        interval: f64,
        /// The physics sub-step, s.
        substep: f64,
    },
    /// A query at given poses ([`crate::query`]) with bad input: the message names it.
    #[error("{0}")]
    InvalidQuery(String),
    /// A step asked of a simulation whose `t_max` is used up.
    #[error("the run is done: its {iterations} control iterations have used up t_max = {t_max} s; reset to run again")]
    OutOfTime {
        /// The run's length, s.
        t_max: f64,
        /// The control iterations stepped.
        iterations: u64,
    },
    /// A vector environment whose robots would need more memory than the process can allocate.
    #[error(
        "num_envs = {robots}: the vector env would need about {} MiB ({} KiB a robot in this maze), more than \
         the {} MiB this process can still allocate; use fewer robots, or several processes",
        need / (1 << 20), need / (*robots).max(1) / 1024, available / (1 << 20)
    )]
    TooManyRobots {
        /// The robots asked for.
        robots: u64,
        /// The bytes they would need.
        need: u64,
        /// The bytes the process can still allocate.
        available: u64,
    },
}
