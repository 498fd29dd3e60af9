//! Maze worlds: the versioned TOML format, its validation and the validated [`Maze`].
//!
//! Every error names the file, the line and the field ([`MazeError`]); a file that is not a
//! maze at all (empty, binary, huge, another TOML file) is rejected before any geometry is
//! looked at, and nothing in here can panic or loop on bad input.

pub mod format;
mod spans;

use std::fs::File;
use std::io::Read;
use std::path::Path;

pub use format::*;
pub use spans::FieldPath;
use spans::SpanIndex;

use crate::error::{MazeError, MazeErrorKind};
use crate::geom::{RobotPose, normalize_angle, signed_distance_to_line};
use crate::grid::Grid;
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

/// One solid shape of the world, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum SolidShape {
    /// A rectangle: centre, half extents along and across `heading` (radians).
    Rect {
        centre: [f64; 2],
        half: [f64; 2],
        heading: f64,
    },
    /// A convex polygon.
    Polygon {
        points: Vec<[f64; 2]>,
    },
    Disc {
        centre: [f64; 2],
        radius: f64,
    },
}

impl SolidShape {
    /// The rectangle a wall segment stands for (square ends, extended by half the thickness).
    pub fn from_wall(w: &WallSpec) -> SolidShape {
        let (dx, dy) = (w.to[0] - w.from[0], w.to[1] - w.from[1]);
        let len = dx.hypot(dy);
        SolidShape::Rect {
            centre: [(w.from[0] + w.to[0]) / 2.0, (w.from[1] + w.to[1]) / 2.0],
            half: [len / 2.0 + w.thickness / 2.0, w.thickness / 2.0],
            heading: dy.atan2(dx),
        }
    }

    /// Area of the shape, square metres.
    pub fn area(&self) -> f64 {
        match self {
            SolidShape::Rect { half, .. } => 4.0 * half[0] * half[1],
            SolidShape::Polygon { points } => polygon_area(points).abs(),
            SolidShape::Disc { radius, .. } => std::f64::consts::PI * radius * radius,
        }
    }
}

/// What a solid was in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolidKind {
    Wall,
    Box,
    Polygon,
    Disc,
}

/// A solid with its origin in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    pub shape: SolidShape,
    pub kind: SolidKind,
    /// Its index among the file's entries of its kind.
    pub index: usize,
}

/// A validated door.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    pub opening: [[f64; 2]; 2],
    /// Direction of the opening, jamb 0 to jamb 1, radians.
    pub heading: f64,
    /// +1 when the far side (the next room) is on the left of jamb 0 -> jamb 1, else -1.
    pub far_sign: f64,
    pub marker_centre: [f64; 2],
    pub marker_size: f64,
    pub closing: SolidShape,
    pub closing_half_thickness: f64,
}

impl Door {
    /// Signed distance of `p` from the opening's line, positive on the far side.
    #[inline]
    pub fn far_distance(&self, p: [f64; 2]) -> f64 {
        self.far_sign * signed_distance_to_line(self.opening[0], self.opening[1], p)
    }

    pub fn width(&self) -> f64 {
        let [a, b] = self.opening;
        (b[0] - a[0]).hypot(b[1] - a[1])
    }
}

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
    /// Reads and validates a maze file.
    pub fn load(path: impl AsRef<Path>) -> Result<Maze, MazeError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let io_err =
            |e: std::io::Error| MazeError::new(MazeErrorKind::Io, &name, None, None, format!("cannot read: {e}"));
        let file = File::open(path).map_err(io_err)?;
        let meta = file.metadata().map_err(io_err)?;
        if meta.is_dir() {
            return Err(MazeError::new(MazeErrorKind::Io, &name, None, None, "is a directory, not a maze file".into()));
        }
        if meta.len() > MAX_MAZE_BYTES {
            return Err(too_large(&name, meta.len()));
        }
        // Read at most one byte past the limit: special files can report a length of 0.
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
                let line = e.span().map(|s| spans.line_of(s.start));
                return Err(MazeError::new(
                    MazeErrorKind::Syntax,
                    name,
                    line,
                    None,
                    format!("not a TOML maze file: {}", e.message().trim()),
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
                return Err(MazeError::new(
                    MazeErrorKind::NotAMaze,
                    name,
                    spans.line_of_path(&root.key("format")),
                    Some("format".into()),
                    format!("must be \"{FORMAT_NAME}\", found {}: not a maze file", describe(other)),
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

/// Twice the signed area... halved: the signed area of a polygon (positive when CCW).
fn polygon_area(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    let mut a = 0.0;
    for i in 0..n {
        let p = points[i];
        let q = points[(i + 1) % n];
        a += p[0] * q[1] - q[0] * p[1];
    }
    a / 2.0
}

fn is_strictly_convex(points: &[[f64; 2]]) -> bool {
    let n = points.len();
    if n < 3 {
        return false;
    }
    let mut sign = 0.0f64;
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        let c = points[(i + 2) % n];
        let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
        if cross.abs() < 1e-12 {
            return false;
        }
        if sign == 0.0 {
            sign = cross.signum();
        } else if cross.signum() != sign {
            return false;
        }
    }
    // A star polygon turns the same way at every vertex but winds more than once.
    (polygon_area(points).abs() > 1e-9)
        && points.iter().enumerate().all(|(i, _)| {
            let a = points[i];
            let b = points[(i + 1) % n];
            points.iter().all(|p| sign * ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])) >= -1e-12)
        })
}

struct Validator<'a> {
    name: &'a str,
    spans: &'a SpanIndex<'a>,
}

impl Validator<'_> {
    fn err(&self, kind: MazeErrorKind, path: &FieldPath, message: String) -> MazeError {
        MazeError::new(kind, self.name, self.spans.line_of_path(path), Some(path.to_string()), message)
    }

    fn finite(&self, path: &FieldPath, v: f64) -> Result<f64, MazeError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(MazeErrorKind::NonFinite, path, format!("must be a finite number, found {v}")))
        }
    }

    fn point(&self, path: &FieldPath, p: [f64; 2]) -> Result<[f64; 2], MazeError> {
        self.finite(&path.index(0), p[0])?;
        self.finite(&path.index(1), p[1])?;
        Ok(p)
    }

    fn positive(&self, path: &FieldPath, v: f64) -> Result<f64, MazeError> {
        self.finite(path, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(MazeErrorKind::NonPositive, path, format!("must be positive, found {v}")))
        }
    }

    fn wall(&self, path: &FieldPath, w: &WallSpec) -> Result<SolidShape, MazeError> {
        self.point(&path.key("from"), w.from)?;
        self.point(&path.key("to"), w.to)?;
        self.positive(&path.key("thickness"), w.thickness)?;
        let len = (w.to[0] - w.from[0]).hypot(w.to[1] - w.from[1]);
        if len <= 0.0 {
            return Err(self.err(
                MazeErrorKind::NonPositive,
                &path.key("to"),
                "a wall must have a positive length (`from` equals `to`)".into(),
            ));
        }
        Ok(SolidShape::from_wall(w))
    }

    fn validate(&self, spec: MazeFile) -> Result<Maze, MazeError> {
        let root = FieldPath::root();
        // Bounds.
        let bp = root.key("bounds");
        let min = self.point(&bp.key("min"), spec.bounds.min)?;
        let max = self.point(&bp.key("max"), spec.bounds.max)?;
        if !(max[0] > min[0] && max[1] > min[1]) {
            return Err(self.err(
                MazeErrorKind::NonPositive,
                &bp.key("max"),
                format!("bounds must have a positive size: max {max:?} is not above min {min:?}"),
            ));
        }
        // Start.
        let sp = root.key("start");
        let start = RobotPose::new(
            self.finite(&sp.key("x"), spec.start.x)?,
            self.finite(&sp.key("y"), spec.start.y)?,
            normalize_angle(self.finite(&sp.key("heading"), spec.start.heading)?),
        );
        // Solids, in a fixed order: walls, boxes, polygons, discs.
        let mut solids = Vec::new();
        for (i, w) in spec.walls.iter().enumerate() {
            let shape = self.wall(&root.key("walls").index(i), w)?;
            solids.push(Solid { shape, kind: SolidKind::Wall, index: i });
        }
        for (i, b) in spec.boxes.iter().enumerate() {
            let p = root.key("boxes").index(i);
            let centre = self.point(&p.key("centre"), b.centre)?;
            let sx = self.positive(&p.key("size").index(0), b.size[0])?;
            let sy = self.positive(&p.key("size").index(1), b.size[1])?;
            let heading = self.finite(&p.key("heading"), b.heading)?;
            solids.push(Solid {
                shape: SolidShape::Rect { centre, half: [sx / 2.0, sy / 2.0], heading },
                kind: SolidKind::Box,
                index: i,
            });
        }
        for (i, poly) in spec.polygons.iter().enumerate() {
            let p = root.key("polygons").index(i);
            for (k, q) in poly.points.iter().enumerate() {
                self.point(&p.key("points").index(k), *q)?;
            }
            if !is_strictly_convex(&poly.points) {
                return Err(self.err(
                    MazeErrorKind::BadPolygon,
                    &p.key("points"),
                    format!("a polygon needs at least 3 points forming a strictly convex shape with positive area (found {} points)", poly.points.len()),
                ));
            }
            solids.push(Solid {
                shape: SolidShape::Polygon { points: poly.points.clone() },
                kind: SolidKind::Polygon,
                index: i,
            });
        }
        for (i, d) in spec.discs.iter().enumerate() {
            let p = root.key("discs").index(i);
            let centre = self.point(&p.key("centre"), d.centre)?;
            let radius = self.positive(&p.key("radius"), d.radius)?;
            solids.push(Solid { shape: SolidShape::Disc { centre, radius }, kind: SolidKind::Disc, index: i });
        }
        // Doors (geometry only; placement is checked against the built world below).
        let mut doors = Vec::with_capacity(spec.doors.len());
        for (i, d) in spec.doors.iter().enumerate() {
            let p = root.key("doors").index(i);
            let a = self.point(&p.key("opening").index(0), d.opening[0])?;
            let b = self.point(&p.key("opening").index(1), d.opening[1])?;
            let width = (b[0] - a[0]).hypot(b[1] - a[1]);
            if width <= 0.0 {
                return Err(self.err(
                    MazeErrorKind::NonPositive,
                    &p.key("opening"),
                    "a door's two jambs must differ".into(),
                ));
            }
            let marker_centre = self.point(&p.key("marker").key("centre"), d.marker.centre)?;
            let marker_size = self.positive(&p.key("marker").key("size"), d.marker.size)?;
            let closing_spec = d.closing.unwrap_or(WallSpec { from: a, to: b, thickness: DEFAULT_CLOSING_THICKNESS });
            let closing = self.wall(&p.key("closing"), &closing_spec)?;
            // The side the robot comes from: the start room for the first door, the previous
            // doorway for the others.
            let anchor = if i == 0 {
                [start.x, start.y]
            } else {
                let [pa, pb] = spec.doors[i - 1].opening;
                [(pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0]
            };
            let side = signed_distance_to_line(a, b, anchor);
            if side.abs() < 0.05 {
                return Err(self.err(
                    MazeErrorKind::DoorOrder,
                    &p.key("opening"),
                    format!(
                        "cannot tell the door's sides apart: the {} lies on the line of its opening",
                        if i == 0 { "start pose" } else { "previous door" }
                    ),
                ));
            }
            doors.push(Door {
                opening: [a, b],
                heading: (b[1] - a[1]).atan2(b[0] - a[0]),
                far_sign: -side.signum(),
                marker_centre,
                marker_size,
                closing,
                closing_half_thickness: closing_spec.thickness / 2.0,
            });
        }
        let shapes: Vec<SolidShape> = solids.iter().map(|s| s.shape.clone()).collect();
        let world = World::build(&shapes, &doors).ok_or_else(|| {
            self.err(MazeErrorKind::BadPolygon, &root.key("polygons"), "a polygon could not be built".into())
        })?;

        // The start pose: inside the bounds and clear of every solid.
        if !(start.x > min[0] && start.x < max[0] && start.y > min[1] && start.y < max[1]) {
            return Err(self.err(
                MazeErrorKind::StartOutside,
                &sp,
                format!("the start ({}, {}) is outside the bounds", start.x, start.y),
            ));
        }
        if !world.footprint_clear(&start) {
            return Err(self.err(
                MazeErrorKind::StartOverlaps,
                &sp,
                format!(
                    "the robot's footprint at the start ({}, {}, heading {}) overlaps the geometry",
                    start.x, start.y, start.theta
                ),
            ));
        }

        // Doors lie in gaps: both jambs on geometry, the opening itself free, the marker in it.
        for (i, d) in doors.iter().enumerate() {
            let p = root.key("doors").index(i);
            for (j, jamb) in d.opening.iter().enumerate() {
                let touching = world.distance_to_solids(*jamb, JAMB_TOLERANCE).is_some();
                if !touching {
                    return Err(self.err(
                        MazeErrorKind::DoorNotInGap,
                        &p.key("opening"),
                        format!("jamb {j} ({}, {}) is not on a wall or obstacle (none within {JAMB_TOLERANCE} m): a door must lie in a gap", jamb[0], jamb[1]),
                    ));
                }
            }
            let [a, b] = d.opening;
            let samples = ((d.width() / 0.02).ceil() as usize).clamp(4, 10_000);
            let margin = (JAMB_TOLERANCE / d.width()).min(0.25);
            for s in 0..=samples {
                let t = margin + (1.0 - 2.0 * margin) * s as f64 / samples as f64;
                let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                if world.distance_to_solids(q, 1e-4).is_some() {
                    return Err(self.err(
                        MazeErrorKind::DoorNotInGap,
                        &p.key("opening"),
                        format!(
                            "the opening is blocked by geometry at ({:.3}, {:.3}): a door must lie in a gap",
                            q[0], q[1]
                        ),
                    ));
                }
            }
            let off = point_segment_distance(d.marker_centre, a, b);
            if off > MARKER_MAX_OFFSET {
                return Err(self.err(
                    MazeErrorKind::MarkerNotInDoor,
                    &p.key("marker").key("centre"),
                    format!("the marker is {off:.3} m from its doorway; it must lie within {MARKER_MAX_OFFSET} m of the opening"),
                ));
            }
        }

        // A closed world: a probe smaller than the robot flooding from the start never
        // reaches beyond the bounds.
        let margin = 4.0 * BOUNDARY_GRID;
        let grid = Grid::new([min[0] - margin, min[1] - margin], [max[0] + margin, max[1] + margin], BOUNDARY_GRID);
        if let Some(seed) = grid.cell_of([start.x, start.y]) {
            let leak = grid.flood_until(
                &[seed],
                |c| world.distance_to_solids(c, BOUNDARY_PROBE_RADIUS).is_none(),
                |c| c[0] < min[0] || c[0] > max[0] || c[1] < min[1] || c[1] > max[1],
            );
            if let Some(c) = leak {
                return Err(self.err(
                    MazeErrorKind::OpenBoundary,
                    &root.key("walls"),
                    format!("the robot could leave the world: free space connects the start to ({:.2}, {:.2}) outside the bounds; close the boundary with walls", c[0], c[1]),
                ));
            }
        }

        Ok(Maze {
            name: spec.name.clone().unwrap_or_else(|| {
                Path::new(self.name).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
            }),
            description: spec.description.clone().unwrap_or_default(),
            file: self.name.to_string(),
            bounds: spec.bounds,
            start,
            solids,
            doors,
            spec,
            world,
        })
    }
}

/// Distance from `p` to the segment a-b.
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let t = crate::geom::projection_parameter(a, b, p).clamp(0.0, 1.0);
    let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    (p[0] - q[0]).hypot(p[1] - q[1])
}
