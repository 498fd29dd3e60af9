//! The checks a parsed maze file goes through, in order:
//!
//! 1. [`Validator::fields`]: the number of solids ([`MAX_SOLIDS`]), then every number on its
//!    own (finite, positive, within the f32 range of [`MAX_COORDINATE`]) and every shape
//!    well-formed;
//! 2. [`Validator::extent`]: the whole file's size (the solids' reach, the grid work, the
//!    number of doors), before anything is handed to Rapier or parry;
//! 3. [`Validator::build_world`]: the Rapier world;
//! 4. placement against the built world: [`Validator::start_placement`],
//!    [`Validator::door_overlaps`], [`Validator::door_sides`], [`Validator::door_placement`],
//!    [`Validator::closed_boundary`].
//!
//! Whether the course can be completed is a separate, costlier search
//! ([`super::solvability::course`], [`Maze::check_course`]).

use idio_core::error::Shown;
use std::path::Path;

use super::closure;
use super::format::{DEFAULT_CLOSING_THICKNESS, MazeFile, WallSpec};
use super::limits::{
    BOUNDARY_GRID, JAMB_TOLERANCE, MARKER_MAX_OFFSET, MAX_CLOSURE_QUERIES, MAX_COORDINATE, MAX_DOORS, MAX_GRID_CELLS,
    MAX_SOLIDS, MIN_SIZE,
};
use super::parts::{Door, Maze, Solid, SolidKind, is_strictly_convex};
use super::solvability::SOLVABILITY_GRID;
use super::spans::{FieldPath, SpanIndex};
use crate::error::{MazeError, MazeErrorKind};
use crate::geom::{
    RobotPose, SolidShape, normalize_angle, point_segment_distance, segment_distance, signed_distance_to_line,
};
use crate::grid::Grid;
use crate::robot::CIRCUMSCRIBED_RADIUS;
use crate::world::World;

/// Closing walls farther than this from an opening point do not cover it, metres.
const COVER_TOLERANCE: f64 = 1e-6;

/// The file's numbers, each checked on its own.
struct Fields {
    min: [f64; 2],
    max: [f64; 2],
    start: RobotPose,
    solids: Vec<Solid>,
    /// The doors, their `far_sign` set by [`Validator::door_sides`].
    doors: Vec<Door>,
}

// Here rather than with the other constructors: the importers build their mazes through it,
// and they lie below the face.
impl Maze {
    /// Validates a parsed maze file (no text: errors carry no line). The importers build
    /// their mazes through it.
    pub fn from_spec(spec: MazeFile, name: &str) -> Result<Maze, MazeError> {
        let spans = SpanIndex::new("");
        Validator { name, spans: &spans }.validate(spec)
    }
}

pub(super) struct Validator<'a> {
    pub(super) name: &'a str,
    pub(super) spans: &'a SpanIndex<'a>,
}

impl Validator<'_> {
    pub(super) fn validate(&self, spec: MazeFile) -> Result<Maze, MazeError> {
        let mut f = self.fields(&spec)?;
        self.extent(&f)?;
        let world = self.build_world(&f)?;
        self.start_placement(&f, &world)?;
        self.door_overlaps(&f)?;
        self.door_sides(&spec, &mut f)?;
        self.door_placement(&f, &world)?;
        self.closed_boundary(&f, &world)?;
        Ok(Maze {
            name: spec.name.clone().unwrap_or_else(|| {
                Path::new(self.name).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
            }),
            description: spec.description.clone().unwrap_or_default(),
            file: self.name.to_string(),
            bounds: spec.bounds,
            start: f.start,
            solids: f.solids,
            doors: f.doors,
            spec,
            world,
        })
    }

    fn err(&self, kind: MazeErrorKind, path: &FieldPath, message: String) -> MazeError {
        MazeError::new(kind, self.name, self.spans.line_of_path(path), Some(path.to_string()), message)
    }

    // ---- 1. fields -------------------------------------------------------------------------

    fn finite(&self, path: &FieldPath, v: f64) -> Result<f64, MazeError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(MazeErrorKind::NonFinite, path, format!("must be a finite number, found {}", Shown(v))))
        }
    }

    /// A coordinate: finite and within [`MAX_COORDINATE`] of the origin.
    fn coordinate(&self, path: &FieldPath, v: f64) -> Result<f64, MazeError> {
        self.finite(path, v)?;
        if v.abs() <= MAX_COORDINATE {
            Ok(v)
        } else {
            Err(self.err(MazeErrorKind::OutOfRange, path, out_of_range(&Shown(v).to_string())))
        }
    }

    fn point(&self, path: &FieldPath, p: [f64; 2]) -> Result<[f64; 2], MazeError> {
        self.coordinate(&path.index(0), p[0])?;
        self.coordinate(&path.index(1), p[1])?;
        Ok(p)
    }

    /// A length: at least [`MIN_SIZE`] and at most twice [`MAX_COORDINATE`].
    fn size(&self, path: &FieldPath, v: f64) -> Result<f64, MazeError> {
        self.finite(path, v)?;
        if v <= 0.0 {
            return Err(self.err(MazeErrorKind::NonPositive, path, format!("must be positive, found {}", Shown(v))));
        }
        if v < MIN_SIZE {
            return Err(self.err(
                MazeErrorKind::NonPositive,
                path,
                format!("{} m is below {MIN_SIZE} m, the resolution of the f32 physics", Shown(v)),
            ));
        }
        if v > 2.0 * MAX_COORDINATE {
            return Err(self.err(MazeErrorKind::OutOfRange, path, out_of_range(&format!("a size of {} m", Shown(v)))));
        }
        Ok(v)
    }

    fn wall(&self, path: &FieldPath, w: &WallSpec) -> Result<SolidShape, MazeError> {
        self.point(&path.key("from"), w.from)?;
        self.point(&path.key("to"), w.to)?;
        self.size(&path.key("thickness"), w.thickness)?;
        let len = (w.to[0] - w.from[0]).hypot(w.to[1] - w.from[1]);
        if len <= 0.0 {
            return Err(self.err(
                MazeErrorKind::NonPositive,
                &path.key("to"),
                "a wall must have a positive length (`from` equals `to`)".into(),
            ));
        }
        Ok(SolidShape::wall(w.from, w.to, w.thickness))
    }

    /// At most [`MAX_SOLIDS`] solids, counted before any is looked at: the error names the
    /// table where the count passes the limit.
    fn solid_count(&self, spec: &MazeFile) -> Result<(), MazeError> {
        let tables = [
            ("walls", spec.walls.len()),
            ("boxes", spec.boxes.len()),
            ("polygons", spec.polygons.len()),
            ("discs", spec.discs.len()),
        ];
        let total: usize = tables.iter().map(|(_, n)| n).sum();
        if total <= MAX_SOLIDS {
            return Ok(());
        }
        let mut before = 0;
        let (table, index) = tables
            .iter()
            .find_map(|&(t, n)| {
                let at = (before + n > MAX_SOLIDS).then_some((t, MAX_SOLIDS - before));
                before += n;
                at
            })
            .unwrap_or(("boxes", 0));
        Err(self.err(
            MazeErrorKind::TooComplex,
            &FieldPath::root().key(table).index(index),
            format!(
                "{total} solids (walls, boxes, polygons and discs); a maze has at most {MAX_SOLIDS} (this is solid \
                 number {})",
                MAX_SOLIDS + 1
            ),
        ))
    }

    fn fields(&self, spec: &MazeFile) -> Result<Fields, MazeError> {
        self.solid_count(spec)?;
        let root = FieldPath::root();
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
        let sp = root.key("start");
        let start = RobotPose::new(
            self.coordinate(&sp.key("x"), spec.start.x)?,
            self.coordinate(&sp.key("y"), spec.start.y)?,
            normalize_angle(self.finite(&sp.key("heading"), spec.start.heading)?),
        );
        let solids = self.solids(spec)?;
        let doors = self.doors(spec)?;
        Ok(Fields { min, max, start, solids, doors })
    }

    /// The solids, in a fixed order: walls, boxes, polygons, discs.
    fn solids(&self, spec: &MazeFile) -> Result<Vec<Solid>, MazeError> {
        let root = FieldPath::root();
        let mut solids = Vec::new();
        for (i, w) in spec.walls.iter().enumerate() {
            let shape = self.wall(&root.key("walls").index(i), w)?;
            solids.push(Solid { shape, kind: SolidKind::Wall, index: i });
        }
        for (i, b) in spec.boxes.iter().enumerate() {
            let p = root.key("boxes").index(i);
            let centre = self.point(&p.key("centre"), b.centre)?;
            let sx = self.size(&p.key("size").index(0), b.size[0])?;
            let sy = self.size(&p.key("size").index(1), b.size[1])?;
            // Wrapped into (-pi, pi]: unchanged for any heading already there, and never
            // out of f32's range.
            let heading = normalize_angle(self.finite(&p.key("heading"), b.heading)?);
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
                    format!(
                        "a polygon needs at least 3 points forming a strictly convex shape with positive area (found {} points)",
                        poly.points.len()
                    ),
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
            let radius = self.size(&p.key("radius"), d.radius)?;
            solids.push(Solid { shape: SolidShape::Disc { centre, radius }, kind: SolidKind::Disc, index: i });
        }
        Ok(solids)
    }

    /// The doors' own fields (their sides and placement are checked against the world).
    fn doors(&self, spec: &MazeFile) -> Result<Vec<Door>, MazeError> {
        let root = FieldPath::root();
        if spec.doors.len() > MAX_DOORS {
            return Err(self.err(
                MazeErrorKind::TooComplex,
                &root.key("doors").index(MAX_DOORS),
                format!("{} doors; a maze has at most {MAX_DOORS}", spec.doors.len()),
            ));
        }
        let mut doors = Vec::with_capacity(spec.doors.len());
        for (i, d) in spec.doors.iter().enumerate() {
            let p = root.key("doors").index(i);
            let a = self.point(&p.key("opening").index(0), d.opening[0])?;
            let b = self.point(&p.key("opening").index(1), d.opening[1])?;
            if (b[0] - a[0]).hypot(b[1] - a[1]) <= 0.0 {
                return Err(self.err(
                    MazeErrorKind::NonPositive,
                    &p.key("opening"),
                    "a door's two jambs must differ".into(),
                ));
            }
            let marker_centre = self.point(&p.key("marker").key("centre"), d.marker.centre)?;
            let marker_size = self.size(&p.key("marker").key("size"), d.marker.size)?;
            let closing_spec = d.closing.unwrap_or(WallSpec { from: a, to: b, thickness: DEFAULT_CLOSING_THICKNESS });
            let closing = self.wall(&p.key("closing"), &closing_spec)?;
            doors.push(Door {
                opening: [a, b],
                heading: (b[1] - a[1]).atan2(b[0] - a[0]),
                far_sign: 1.0,
                marker_centre,
                marker_size,
                closing,
                closing_half_thickness: closing_spec.thickness / 2.0,
            });
        }
        Ok(doors)
    }

    // ---- 2. extent -------------------------------------------------------------------------

    /// A shape's reach stays within [`MAX_COORDINATE`] of the origin.
    fn reach(&self, path: &FieldPath, shape: &SolidShape) -> Result<(), MazeError> {
        let (lo, hi) = shape.bounding_box();
        let far = lo.iter().chain(&hi).map(|v| v.abs()).fold(0.0, f64::max);
        if far <= MAX_COORDINATE {
            return Ok(());
        }
        Err(self.err(
            MazeErrorKind::OutOfRange,
            path,
            out_of_range(&format!("a shape reaching from ({}, {}) to ({}, {})", lo[0], lo[1], hi[0], hi[1])),
        ))
    }

    fn extent(&self, f: &Fields) -> Result<(), MazeError> {
        let root = FieldPath::root();
        for s in &f.solids {
            self.reach(&root.key(s.kind.table()).index(s.index), &s.shape)?;
        }
        // The course check's grid, for a maze with doors (the closed-world check costs what
        // the walls cost, and an open world's course check coarsens its grid).
        let (w, h) = (f.max[0] - f.min[0], f.max[1] - f.min[1]);
        let course_cells = (w / SOLVABILITY_GRID).ceil() * (h / SOLVABILITY_GRID).ceil();
        if !f.doors.is_empty() && course_cells > MAX_GRID_CELLS as f64 {
            let side = (MAX_GRID_CELLS as f64).sqrt() * SOLVABILITY_GRID;
            return Err(self.err(
                MazeErrorKind::TooComplex,
                &root.key("bounds"),
                format!(
                    "the bounds are {w} m x {h} m: the course check through the doors needs {course_cells:.3e} grid cells \
                     of {SOLVABILITY_GRID} m, more than the {MAX_GRID_CELLS} allowed (about {side:.0} m x {side:.0} m); \
                     a world without doors may be larger"
                ),
            ));
        }
        let mut closing_cells = 0.0;
        for (i, d) in f.doors.iter().enumerate() {
            let p = root.key("doors").index(i);
            let marker =
                SolidShape::Rect { centre: d.marker_centre, half: [d.marker_size / 2.0; 2], heading: d.heading };
            self.reach(&p.key("marker"), &marker)?;
            self.reach(&p.key("closing"), &d.closing)?;
            let (lo, hi) = d.closing.bounding_box();
            let r = CIRCUMSCRIBED_RADIUS + SOLVABILITY_GRID;
            closing_cells += ((hi[0] - lo[0] + 2.0 * r) / SOLVABILITY_GRID + 1.0).ceil()
                * ((hi[1] - lo[1] + 2.0 * r) / SOLVABILITY_GRID + 1.0).ceil();
            if closing_cells > MAX_GRID_CELLS as f64 {
                return Err(self.err(
                    MazeErrorKind::TooComplex,
                    &p.key("closing"),
                    format!(
                        "the doors' closing walls up to this one span {closing_cells:.3e} grid cells of the course check, \
                         more than the {MAX_GRID_CELLS} allowed"
                    ),
                ));
            }
        }
        Ok(())
    }

    // ---- 3. the world ----------------------------------------------------------------------

    fn build_world(&self, f: &Fields) -> Result<World, MazeError> {
        let shapes: Vec<SolidShape> = f.solids.iter().map(|s| s.shape.clone()).collect();
        let parts: Vec<_> = f.doors.iter().map(Door::parts).collect();
        World::build(&shapes, &parts).ok_or_else(|| {
            self.err(
                MazeErrorKind::BadPolygon,
                &FieldPath::root().key("polygons"),
                "a polygon could not be built".into(),
            )
        })
    }

    // ---- 4. placement ----------------------------------------------------------------------

    /// The solid nearest `p` within `max`, named by its field (`boxes[3]`).
    fn solid_near(&self, f: &Fields, world: &World, p: [f64; 2], max: f64) -> Option<(String, f64)> {
        let (i, d) = world.nearest_solid(p, max)?;
        f.solids.get(i).map(|s| (s.field(), d))
    }

    /// The start pose: inside the bounds and clear of every solid.
    fn start_placement(&self, f: &Fields, world: &World) -> Result<(), MazeError> {
        let (s, min, max) = (f.start, f.min, f.max);
        let sp = FieldPath::root().key("start");
        if !(s.x > min[0] && s.x < max[0] && s.y > min[1] && s.y < max[1]) {
            return Err(self.err(
                MazeErrorKind::StartOutside,
                &sp,
                format!("the start ({}, {}) is outside the bounds", s.x, s.y),
            ));
        }
        if !world.footprint_clear(&s) {
            let what = match self.solid_near(f, world, [s.x, s.y], CIRCUMSCRIBED_RADIUS + 0.01) {
                Some((field, 0.0)) => format!("inside {field}"),
                Some((field, _)) => format!("overlapping {field}"),
                None => "overlapping the geometry".to_string(),
            };
            return Err(self.err(
                MazeErrorKind::StartOverlaps,
                &sp,
                format!(
                    "the start ({}, {}, heading {}) puts the robot's footprint {what} (it must keep 1 mm clear)",
                    s.x, s.y, s.theta
                ),
            ));
        }
        Ok(())
    }

    /// Which side of each door is the far one: away from the start (door 0) or from the
    /// previous doorway.
    fn door_sides(&self, spec: &MazeFile, f: &mut Fields) -> Result<(), MazeError> {
        let start = [f.start.x, f.start.y];
        for i in 0..f.doors.len() {
            let anchor = if i == 0 {
                start
            } else {
                let [pa, pb] = spec.doors[i - 1].opening;
                [(pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0]
            };
            let d = &mut f.doors[i];
            let side = signed_distance_to_line(d.opening[0], d.opening[1], anchor);
            if side.abs() < 0.05 {
                return Err(self.err(
                    MazeErrorKind::DoorOrder,
                    &FieldPath::root().key("doors").index(i).key("opening"),
                    format!(
                        "cannot tell the door's sides apart: the {} lies on the line of its opening",
                        if i == 0 { "start pose" } else { "previous door" }
                    ),
                ));
            }
            d.far_sign = -side.signum();
        }
        Ok(())
    }

    /// Doors lie in gaps: both jambs on geometry, the opening itself free, the closing wall
    /// across it, the marker in it, and no two doors on each other.
    fn door_placement(&self, f: &Fields, world: &World) -> Result<(), MazeError> {
        let doors_path = FieldPath::root().key("doors");
        for (i, d) in f.doors.iter().enumerate() {
            let p = doors_path.index(i);
            for (j, jamb) in d.opening.iter().enumerate() {
                if world.distance_to_solids(*jamb, JAMB_TOLERANCE).is_none() {
                    return Err(self.err(
                        MazeErrorKind::DoorNotInGap,
                        &p.key("opening"),
                        format!(
                            "jamb {j} ({}, {}) is not on a wall or obstacle (none within {JAMB_TOLERANCE} m): a door must lie in a gap",
                            jamb[0], jamb[1]
                        ),
                    ));
                }
            }
            for q in d.samples(JAMB_TOLERANCE) {
                if world.distance_to_solids(q, 1e-4).is_some() {
                    let by = self.solid_near(f, world, q, 1e-4).map_or("geometry".into(), |(field, _)| field);
                    return Err(self.err(
                        MazeErrorKind::DoorNotInGap,
                        &p.key("opening"),
                        format!(
                            "the opening is blocked by {by} at ({:.3}, {:.3}): a door must lie in a gap",
                            q[0], q[1]
                        ),
                    ));
                }
            }
            if let Some((q, off)) =
                d.samples(JAMB_TOLERANCE).map(|q| (q, d.closing.distance_to(q))).find(|&(_, off)| off > COVER_TOLERANCE)
            {
                return Err(self.err(
                    MazeErrorKind::ClosingNotAtDoor,
                    &p.key("closing"),
                    format!(
                        "the closing wall does not close the doorway: the opening's point ({:.3}, {:.3}) is {off:.3} m from it",
                        q[0], q[1]
                    ),
                ));
            }
            let off = point_segment_distance(d.marker_centre, d.opening[0], d.opening[1]);
            if off > MARKER_MAX_OFFSET {
                return Err(self.err(
                    MazeErrorKind::MarkerNotInDoor,
                    &p.key("marker").key("centre"),
                    format!(
                        "the marker is {off:.3} m from its doorway; it must lie within {MARKER_MAX_OFFSET} m of the opening"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// No two doors on each other: openings apart, and no closing wall across another
    /// door's opening (checked before the doors' sides, which a duplicate door would fail).
    fn door_overlaps(&self, f: &Fields) -> Result<(), MazeError> {
        let doors_path = FieldPath::root().key("doors");
        for (k, dk) in f.doors.iter().enumerate() {
            let (lo_k, hi_k) = dk.closing.bounding_box();
            for (j, dj) in f.doors.iter().enumerate().take(k) {
                let (lo_j, hi_j) = dj.closing.bounding_box();
                let apart = lo_k[0] > hi_j[0] + JAMB_TOLERANCE
                    || lo_j[0] > hi_k[0] + JAMB_TOLERANCE
                    || lo_k[1] > hi_j[1] + JAMB_TOLERANCE
                    || lo_j[1] > hi_k[1] + JAMB_TOLERANCE;
                if apart {
                    continue;
                }
                let gap = segment_distance(dk.opening[0], dk.opening[1], dj.opening[0], dj.opening[1]);
                let why = if gap < JAMB_TOLERANCE {
                    Some(format!("their openings are {gap:.3} m apart"))
                } else if dj.samples(JAMB_TOLERANCE).any(|q| dk.closing.distance_to(q) == 0.0) {
                    Some("its closing wall would close that doorway too".to_string())
                } else if dk.samples(JAMB_TOLERANCE).any(|q| dj.closing.distance_to(q) == 0.0) {
                    Some(format!("the closing wall of doors[{j}] would close this doorway too"))
                } else {
                    None
                };
                if let Some(why) = why {
                    return Err(self.err(
                        MazeErrorKind::DoorOverlap,
                        &doors_path.index(k).key("opening"),
                        format!("door {} overlaps door {} (doors[{j}]): {why}", k + 1, j + 1),
                    ));
                }
            }
        }
        Ok(())
    }

    /// A closed world: a probe smaller than the robot flooding from the start never reaches
    /// beyond the bounds.
    fn closed_boundary(&self, f: &Fields, world: &World) -> Result<(), MazeError> {
        let (start, min, max) = (f.start, f.min, f.max);
        let margin = 4.0 * BOUNDARY_GRID;
        let grid = Grid::new([min[0] - margin, min[1] - margin], [max[0] + margin, max[1] + margin], BOUNDARY_GRID);
        let Some(seed) = grid.cell_of([start.x, start.y]) else { return Ok(()) };
        let outside = |c: [f64; 2]| c[0] < min[0] || c[0] > max[0] || c[1] < min[1] || c[1] > max[1];
        let leak = closure::leak(world, grid.min, [grid.nx, grid.ny], [seed % grid.nx, seed / grid.nx], outside)
            .map_err(|e| {
                self.err(
                    MazeErrorKind::TooComplex,
                    &FieldPath::root().key("bounds"),
                    format!(
                        "checking that the world is closed takes more than {MAX_CLOSURE_QUERIES} distance queries \
                         or {} blocks (stopped at {} queries, {} blocks): the free space has too much edge at \
                         {BOUNDARY_GRID} m; simplify the walls",
                        2 * MAX_CLOSURE_QUERIES,
                        e.queries,
                        e.blocks
                    ),
                )
            })?;
        match leak {
            None => Ok(()),
            Some(c) => Err(self.err(
                MazeErrorKind::OpenBoundary,
                &FieldPath::root().key("walls"),
                format!(
                    "the robot could leave the world: free space connects the start to ({:.2}, {:.2}) outside the bounds; close the boundary with walls",
                    c[0], c[1]
                ),
            )),
        }
    }
}

pub(crate) fn out_of_range(what: &str) -> String {
    format!(
        "{what} is beyond {MAX_COORDINATE} m from the origin: the physics runs in f32, which resolves 0.1 mm only \
         within {MAX_COORDINATE} m; move the world nearer the origin"
    )
}
