//! Seeded maze generation: rectangular rooms sharing walls (a chain, a ring or a grid), a
//! doorway with a cyan marker in each wall the course crosses, the start in the first room
//! and obstacles of every kind the format has, placed with rejection. Each draw is proved
//! completable with [`Maze::check_course`]; a draw that fails is replaced by the next draw
//! of the seed's stream, at most [`MAX_ATTEMPTS`] times.
//!
//! The same spec gives the same bytes: every number comes from the seed's ChaCha8 stream
//! ([`idio_core::rng`]) and is rounded to a millimetre (angles to a milliradian) before it is
//! written, so the text reloads to the identical maze. The polygons' vertices use `sin` and
//! `cos` (the platform's libm); the rounding absorbs their last-bit differences between
//! platforms unless a value falls on a rounding boundary.

use std::f64::consts::PI;
use std::fmt::Write as _;

use idio_core::rng::{Stream, StreamRng, stream_rng, uniform01};

use crate::error::{MazeError, MazeErrorKind};
use crate::maze::{
    BoundsSpec, BoxSpec, DiscSpec, DoorSpec, FORMAT_NAME, FORMAT_VERSION, MarkerSpec, Maze, MazeFile, PolygonSpec,
    StartSpec, WallSpec,
};
use crate::robot::CIRCUMSCRIBED_RADIUS;

/// Thickness of every generated wall, metres (as in M1 and M2).
pub const WALL_THICKNESS: f64 = 0.1;
/// Side of each doorway's cyan marker, metres (as in M1 and M2).
pub const MARKER_SIZE: f64 = 0.3;
/// The narrowest doorway: the robot's circumscribed disc (0.616 m across) with a margin.
pub const MIN_DOOR_WIDTH: f64 = 0.75;
/// A doorway's jambs keep at least this distance from the corners of its wall, metres.
pub const DOOR_CORNER_MARGIN: f64 = 0.6;
/// The smallest room side accepted, metres.
pub const MIN_ROOM_SIZE: f64 = 3.0;
/// The largest room side accepted, metres.
pub const MAX_ROOM_SIZE: f64 = 20.0;
/// The most rooms a generated maze may have.
pub const MAX_ROOMS: usize = 64;
/// The most obstacles a generated maze may have.
pub const MAX_OBSTACLES: usize = 2000;
/// The largest area of the bounds, square metres (the course check's grid cap, with a margin).
pub const MAX_AREA: f64 = 10_000.0;
/// An obstacle keeps this gap to its room's walls (the robot fits between), metres.
pub const OBSTACLE_WALL_GAP: f64 = 0.7;
/// An obstacle keeps this gap to the start's centre of rotation, beyond its own extent, metres.
pub const START_CLEARANCE: f64 = 1.0;
/// An obstacle keeps this gap to a doorway's half-width around its midpoint, metres.
pub const DOOR_CLEARANCE: f64 = 1.0;
/// The gap between two obstacles' bounding circles, metres.
pub const OBSTACLE_GAP: f64 = 0.1;
/// The start keeps this distance from its room's walls, metres.
pub const START_WALL_GAP: f64 = 0.8;
/// Draws of a whole maze before the generator gives up.
pub const MAX_ATTEMPTS: usize = 32;
/// Draws of one obstacle before it is given up as not fitting.
const PLACE_TRIES: usize = 400;
/// A free-fraction target is met within this tolerance.
pub const FREE_FRACTION_TOLERANCE: f64 = 0.01;
/// Rounds of top-up placement toward a free-fraction target.
const TOP_UP_ROUNDS: usize = 6;

/// How the rooms are arranged and the course runs through them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Layout {
    /// One row of rooms, the course left to right.
    Chain,
    /// Rooms round the rim of a rectangle (its inside, when there is one, solid), the course
    /// round the loop; the last room neighbours the first through a wall without a door.
    Ring,
    /// rows x cols rooms, the course a serpentine: left to right in the bottom row, right to
    /// left in the next, and so on.
    Grid,
}

impl Layout {
    /// Every layout, in the order their names are listed.
    pub const ALL: [Layout; 3] = [Layout::Chain, Layout::Ring, Layout::Grid];

    /// The layout's name: `chain`, `ring` or `grid`.
    pub const fn name(self) -> &'static str {
        match self {
            Layout::Chain => "chain",
            Layout::Ring => "ring",
            Layout::Grid => "grid",
        }
    }

    /// Parses `chain`, `ring` or `grid` (case-insensitive).
    pub fn parse(s: &str) -> Option<Layout> {
        Layout::ALL.into_iter().find(|l| l.name().eq_ignore_ascii_case(s.trim()))
    }
}

/// How many obstacles: a count, or a target free-area fraction (as the course check measures
/// it) that obstacles are added toward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Obstacles {
    /// This many obstacles.
    Count(usize),
    /// Obstacles added toward this free-area fraction, in (0, 1).
    FreeFraction(f64),
}

/// Everything a generated maze is made from.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratorSpec {
    /// The maze's name (and the file name in error messages).
    pub name: String,
    /// How the rooms are laid out and the course runs through them.
    pub layout: Layout,
    /// Number of rooms: chain at least 2, ring an even number at least 4, grid rows x cols.
    pub rooms: usize,
    /// Grid only: the number of rows (`rooms` must be a multiple); `None` picks the most
    /// square factorisation.
    pub rows: Option<usize>,
    /// Smallest and largest room side, metres; each column's width and each row's height is
    /// drawn in this range.
    pub room_size: [f64; 2],
    /// Width of every doorway, metres.
    pub door_width: f64,
    /// How many obstacles the rooms get.
    pub obstacles: Obstacles,
    /// Relative weights of boxes, discs and convex polygons among the obstacles.
    pub kinds: [f64; 3],
    /// The seed of every random draw: the same spec and seed make the same maze.
    pub seed: u64,
}

impl Default for GeneratorSpec {
    fn default() -> Self {
        GeneratorSpec {
            name: "generated".into(),
            layout: Layout::Chain,
            rooms: 4,
            rows: None,
            room_size: [4.0, 6.0],
            door_width: 1.0,
            obstacles: Obstacles::Count(8),
            kinds: [1.0, 1.0, 1.0],
            seed: 0,
        }
    }
}

impl GeneratorSpec {
    fn error(&self, kind: MazeErrorKind, field: &str, message: String) -> MazeError {
        MazeError::new(kind, &self.name, None, Some(field.into()), message)
    }

    /// The grid of cells: (rows, cols).
    pub fn shape(&self) -> Result<(usize, usize), MazeError> {
        self.validate()?;
        Ok(self.shape_unchecked())
    }

    fn shape_unchecked(&self) -> (usize, usize) {
        let n = self.rooms;
        match self.layout {
            Layout::Chain => (1, n),
            Layout::Ring => {
                let half = n / 2 + 2;
                (half / 2, half - half / 2)
            }
            Layout::Grid => {
                let rows = self.rows.unwrap_or_else(|| (1..=n).filter(|r| n % r == 0 && r * r <= n).max().unwrap_or(1));
                (rows, n / rows)
            }
        }
    }

    /// Checks every field; the error names the field.
    pub fn validate(&self) -> Result<(), MazeError> {
        use MazeErrorKind::{NonFinite, OutOfRange};
        let n = self.rooms;
        if self.name.trim().is_empty() {
            return Err(self.error(OutOfRange, "name", "must not be empty".into()));
        }
        if n > MAX_ROOMS {
            return Err(self.error(OutOfRange, "rooms", format!("{n} rooms; at most {MAX_ROOMS}")));
        }
        match self.layout {
            Layout::Chain if n < 2 => {
                return Err(self.error(OutOfRange, "rooms", format!("{n} rooms; a chain has at least 2")));
            }
            Layout::Ring if n < 4 || n % 2 == 1 => {
                return Err(self.error(
                    OutOfRange,
                    "rooms",
                    format!("{n} rooms; a ring has an even number of rooms, at least 4"),
                ));
            }
            Layout::Grid if n < 2 => {
                return Err(self.error(OutOfRange, "rooms", format!("{n} rooms; a grid has at least 2")));
            }
            _ => {}
        }
        match (self.layout, self.rows) {
            (Layout::Grid, Some(r)) if r == 0 || n % r != 0 => {
                return Err(self.error(
                    OutOfRange,
                    "rows",
                    format!("{r} rows do not divide {n} rooms into whole columns"),
                ));
            }
            (Layout::Chain | Layout::Ring, Some(_)) => {
                return Err(self.error(
                    OutOfRange,
                    "rows",
                    format!("only a grid layout takes rows; a {} sets its own", self.layout.name()),
                ));
            }
            _ => {}
        }
        let [lo, hi] = self.room_size;
        if !lo.is_finite() || !hi.is_finite() {
            return Err(self.error(NonFinite, "room_size", "must be finite".into()));
        }
        if lo < MIN_ROOM_SIZE || hi > MAX_ROOM_SIZE || lo > hi {
            return Err(self.error(
                OutOfRange,
                "room_size",
                format!("[{lo}, {hi}] m; must be a range min <= max within [{MIN_ROOM_SIZE}, {MAX_ROOM_SIZE}] m"),
            ));
        }
        let (rows, cols) = self.shape_unchecked();
        let area = rows as f64 * hi * cols as f64 * hi;
        if area > MAX_AREA {
            return Err(self.error(
                OutOfRange,
                "room_size",
                format!(
                    "{rows} x {cols} rooms of up to {hi} m span up to {area:.0} m^2; at most {MAX_AREA} m^2 \
                     (the course check's grid)"
                ),
            ));
        }
        let w = self.door_width;
        let widest = lo - 2.0 * DOOR_CORNER_MARGIN;
        if !w.is_finite() {
            return Err(self.error(NonFinite, "door_width", "must be finite".into()));
        }
        if w < MIN_DOOR_WIDTH || w > widest {
            return Err(self.error(
                OutOfRange,
                "door_width",
                format!(
                    "{w} m; must lie in [{MIN_DOOR_WIDTH}, {widest}] m (the robot's disc of \
                     {CIRCUMSCRIBED_RADIUS} m must pass, and the jambs keep {DOOR_CORNER_MARGIN} m from the \
                     corners of the smallest room)"
                ),
            ));
        }
        match self.obstacles {
            Obstacles::Count(c) if c > MAX_OBSTACLES => {
                return Err(self.error(OutOfRange, "obstacles", format!("{c}; at most {MAX_OBSTACLES}")));
            }
            Obstacles::FreeFraction(f) if !f.is_finite() => {
                return Err(self.error(NonFinite, "free_fraction", "must be finite".into()));
            }
            Obstacles::FreeFraction(f) if !(f > 0.0 && f < 1.0) => {
                return Err(self.error(OutOfRange, "free_fraction", format!("{f}; must lie in (0, 1)")));
            }
            _ => {}
        }
        if self.kinds.iter().any(|k| !k.is_finite() || *k < 0.0) || self.kinds.iter().sum::<f64>() <= 0.0 {
            return Err(self.error(
                OutOfRange,
                "kinds",
                format!(
                    "weights {:?} (boxes, discs, polygons); each must be finite and >= 0, and one above 0",
                    self.kinds
                ),
            ));
        }
        if self.seed > idio_core::rng::MAX_SEED {
            return Err(self.error(OutOfRange, "seed", format!("{}; must lie in [0, 2**63)", self.seed)));
        }
        Ok(())
    }
}

/// Generates a maze: its TOML text and the maze that text loads to (already course-checked).
pub fn generate(spec: &GeneratorSpec) -> Result<(String, Maze), MazeError> {
    generate_accepting(spec, &|maze| maze.check_course().map(|_| ()))
}

/// [`generate`] with the final acceptance test given (the course check in [`generate`]; the
/// unit tests refuse chosen draws to prove the redraw and its bound).
fn generate_accepting(
    spec: &GeneratorSpec,
    accept: &dyn Fn(&Maze) -> Result<(), MazeError>,
) -> Result<(String, Maze), MazeError> {
    spec.validate()?;
    let mut rng = stream_rng(spec.seed, Stream::Choice);
    let mut last = None;
    for _ in 0..MAX_ATTEMPTS {
        match attempt_once(spec, &mut rng, accept)? {
            Ok(done) => return Ok(done),
            Err(e) => last = Some(e),
        }
    }
    // A blocked course names a door of the draw; the spec's field behind it is the amount.
    let amount = match spec.obstacles {
        Obstacles::Count(_) => "obstacles",
        Obstacles::FreeFraction(_) => "free_fraction",
    };
    let last =
        last.unwrap_or_else(|| MazeError::new(MazeErrorKind::CourseBlocked, &spec.name, None, None, String::new()));
    Err(MazeError::new(
        last.kind,
        &spec.name,
        None,
        Some(match last.field.clone() {
            Some(f) if !f.starts_with("doors") => f,
            _ => amount.into(),
        }),
        format!(
            "no completable maze in {MAX_ATTEMPTS} draws of seed {}; the last: {}; ask for fewer obstacles, a \
             higher free fraction or larger rooms",
            spec.seed, last.message
        ),
    ))
}

/// One rectangular room (a cell of the grid).
#[derive(Debug, Clone, Copy)]
struct Room {
    min: [f64; 2],
    max: [f64; 2],
}

/// An obstacle being placed: its file entry, centre and bounding radius.
#[derive(Debug, Clone)]
enum Shape {
    Box(BoxSpec),
    Disc(DiscSpec),
    Polygon(PolygonSpec),
}

#[derive(Debug, Clone)]
struct Placed {
    shape: Shape,
    centre: [f64; 2],
    radius: f64,
}

fn mm(v: f64) -> f64 {
    let r = (v * 1000.0).round() / 1000.0;
    if r == 0.0 { 0.0 } else { r }
}

fn between(rng: &mut StreamRng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * uniform01(rng)
}

/// The layout drawn for one attempt.
struct Drawn {
    file: MazeFile,
    rooms: Vec<Room>,
}

/// One draw: `Ok(Err(_))` when the draw failed (the course check refused it, the obstacles
/// did not fit, the free-fraction target was out of its reach): the caller draws again. The
/// outer error is for a draw that does not load, which would be a bug of the generator.
fn attempt_once(
    spec: &GeneratorSpec,
    rng: &mut StreamRng,
    accept: &dyn Fn(&Maze) -> Result<(), MazeError>,
) -> Result<Result<(String, Maze), MazeError>, MazeError> {
    let Drawn { mut file, rooms } = draw_layout(spec, rng);
    let mut placed: Vec<Placed> = Vec::new();
    let inflated_area = |p: &Placed| inflated(&p.shape);
    match spec.obstacles {
        Obstacles::Count(n) => {
            for _ in 0..n {
                let Some(p) = place_one(spec, rng, &file, &rooms, &placed) else {
                    return Ok(Err(spec.error(
                        MazeErrorKind::OutOfRange,
                        "obstacles",
                        format!(
                            "{n} obstacles do not fit in these rooms: {} placed, the next found no free place \
                             in {PLACE_TRIES} draws",
                            placed.len()
                        ),
                    )));
                };
                placed.push(p);
            }
        }
        Obstacles::FreeFraction(target) => {
            let empty = load(spec, &file)?;
            let f0 = match empty.check_course() {
                Ok(c) => c.free_area_fraction,
                Err(e) => return Ok(Err(e)),
            };
            if target >= f0 - FREE_FRACTION_TOLERANCE {
                return Ok(Err(spec.error(
                    MazeErrorKind::OutOfRange,
                    "free_fraction",
                    format!(
                        "{target} cannot be reached: these rooms without obstacles have a free-area fraction of {f0:.3}"
                    ),
                )));
            }
            let area = (file.bounds.max[0] - file.bounds.min[0]) * (file.bounds.max[1] - file.bounds.min[1]);
            let mut current = f0;
            for _ in 0..TOP_UP_ROUNDS {
                // Estimate each obstacle's cost as its area inflated by the robot's disc
                // (overlaps make it an over-estimate; the rounds below top it up).
                let mut need = (current - target) * area;
                while need > 0.0 && placed.len() < MAX_OBSTACLES {
                    let Some(p) = place_one(spec, rng, &file, &rooms, &placed) else {
                        return Ok(Err(spec.error(
                            MazeErrorKind::OutOfRange,
                            "free_fraction",
                            format!(
                                "{target} cannot be reached: {} obstacles fill the rooms at a free-area fraction \
                                 of about {:.3}",
                                placed.len(),
                                current - placed.iter().map(inflated_area).sum::<f64>() / area
                            ),
                        )));
                    };
                    need -= inflated_area(&p);
                    placed.push(p);
                }
                set_obstacles(&mut file, &placed);
                let maze = load(spec, &file)?;
                match maze.check_course() {
                    Ok(c) if c.free_area_fraction > target + FREE_FRACTION_TOLERANCE => {
                        current = c.free_area_fraction;
                    }
                    Ok(_) => break,
                    Err(e) => return Ok(Err(e)),
                }
            }
        }
    }
    set_obstacles(&mut file, &placed);
    let text = render(spec, &file, rooms.len());
    let maze = Maze::from_toml_str(&text, &spec.name)?;
    Ok(accept(&maze).map(|()| (text, maze)))
}

fn load(spec: &GeneratorSpec, file: &MazeFile) -> Result<Maze, MazeError> {
    let text = render(spec, file, 0);
    Maze::from_toml_str(&text, &spec.name)
}

fn set_obstacles(file: &mut MazeFile, placed: &[Placed]) {
    file.boxes.clear();
    file.discs.clear();
    file.polygons.clear();
    for p in placed {
        match &p.shape {
            Shape::Box(b) => file.boxes.push(*b),
            Shape::Disc(d) => file.discs.push(*d),
            Shape::Polygon(q) => file.polygons.push(q.clone()),
        }
    }
}

/// Area of a shape inflated by the robot's disc: A + perimeter x r + pi r^2.
fn inflated(shape: &Shape) -> f64 {
    let r = CIRCUMSCRIBED_RADIUS;
    let (a, p) = match shape {
        Shape::Box(b) => (b.size[0] * b.size[1], 2.0 * (b.size[0] + b.size[1])),
        Shape::Disc(d) => (PI * d.radius * d.radius, 2.0 * PI * d.radius),
        Shape::Polygon(q) => {
            let n = q.points.len();
            let (mut a, mut p) = (0.0, 0.0);
            for i in 0..n {
                let (u, v) = (q.points[i], q.points[(i + 1) % n]);
                a += u[0] * v[1] - v[0] * u[1];
                p += (v[0] - u[0]).hypot(v[1] - u[1]);
            }
            (a.abs() / 2.0, p)
        }
    };
    a + p * r + PI * r * r
}

/// Column widths, row heights, the walls with their doorways, the doors and the start.
fn draw_layout(spec: &GeneratorSpec, rng: &mut StreamRng) -> Drawn {
    let (rows, cols) = spec.shape_unchecked();
    let [lo, hi] = spec.room_size;
    let mut draw_sides = |k: usize| {
        let mut acc = vec![0.0];
        for _ in 0..k {
            let side = (between(rng, lo, hi) * 10.0).round() / 10.0;
            let side = side.clamp(lo, hi);
            acc.push(mm(acc.last().copied().unwrap_or(0.0) + side));
        }
        acc
    };
    let xs = draw_sides(cols);
    let ys = draw_sides(rows);
    let room = |(r, c): (usize, usize)| Room { min: [xs[c], ys[r]], max: [xs[c + 1], ys[r + 1]] };
    let course = course_cells(spec.layout, rows, cols);
    let w = spec.door_width;
    // Doors: (vertical line?, line index, opening start, opening end).
    let mut doors = Vec::new();
    let mut gaps: Vec<(bool, usize, f64, f64)> = Vec::new();
    for pair in course.windows(2) {
        let ((ra, ca), (rb, cb)) = (pair[0], pair[1]);
        let (vertical, line, lo_e, hi_e) =
            if ra == rb { (true, ca.max(cb), ys[ra], ys[ra + 1]) } else { (false, ra.max(rb), xs[ca], xs[ca + 1]) };
        let start = mm(between(rng, lo_e + DOOR_CORNER_MARGIN, hi_e - DOOR_CORNER_MARGIN - w));
        let end = mm(start + w);
        let mid = mm((start + end) / 2.0);
        let (opening, centre) = if vertical {
            let x = xs[line];
            ([[x, start], [x, end]], [x, mid])
        } else {
            let y = ys[line];
            ([[start, y], [end, y]], [mid, y])
        };
        doors.push(DoorSpec { opening, marker: MarkerSpec { centre, size: MARKER_SIZE }, closing: None });
        gaps.push((vertical, line, start, end));
    }
    let t = WALL_THICKNESS;
    let mut walls = Vec::new();
    let mut line_walls = |vertical: bool, line: usize, from: f64, to: f64, at: f64| {
        let mut cuts: Vec<(f64, f64)> =
            gaps.iter().filter(|g| g.0 == vertical && g.1 == line).map(|g| (g.2, g.3)).collect();
        cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut pos = from;
        let mut push = |a: f64, b: f64| {
            let (a, b) = (mm(a), mm(b));
            let (p, q) = if vertical { ([at, a], [at, b]) } else { ([a, at], [b, at]) };
            walls.push(WallSpec { from: p, to: q, thickness: t });
        };
        for (s, e) in cuts {
            push(pos, s - t / 2.0);
            pos = e + t / 2.0;
        }
        push(pos, to);
    };
    let (w_all, h_all) = (xs[cols], ys[rows]);
    // Boundary first, as in M1 and M2, then the inner lines.
    line_walls(false, 0, 0.0, w_all, 0.0);
    line_walls(true, cols, 0.0, h_all, w_all);
    line_walls(false, rows, 0.0, w_all, h_all);
    line_walls(true, 0, 0.0, h_all, 0.0);
    for (c, &x) in xs.iter().enumerate().take(cols).skip(1) {
        line_walls(true, c, 0.0, h_all, x);
    }
    for (r, &y) in ys.iter().enumerate().take(rows).skip(1) {
        line_walls(false, r, 0.0, w_all, y);
    }
    // A ring's inside (the cells off the loop) is solid: walls filling it.
    if spec.layout == Layout::Ring && rows > 2 && cols > 2 {
        fill(&mut walls, [xs[1], ys[1]], [xs[cols - 1], ys[rows - 1]]);
    }
    let first = room(course[0]);
    let g = START_WALL_GAP;
    let start = StartSpec {
        x: mm(between(rng, first.min[0] + g, first.max[0] - g)),
        y: mm(between(rng, first.min[1] + g, first.max[1] - g)),
        heading: mm(between(rng, -PI, PI)),
    };
    let file = MazeFile {
        format: FORMAT_NAME.into(),
        version: FORMAT_VERSION,
        name: Some(spec.name.clone()),
        description: None,
        bounds: BoundsSpec { min: [0.0, 0.0], max: [w_all, h_all] },
        start,
        walls,
        boxes: Vec::new(),
        polygons: Vec::new(),
        discs: Vec::new(),
        doors,
    };
    Drawn { file, rooms: course.into_iter().map(room).collect() }
}

/// Walls filling the rectangle `lo..hi` (square ends reach thickness/2 past the end points).
fn fill(walls: &mut Vec<WallSpec>, lo: [f64; 2], hi: [f64; 2]) {
    let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
    let (long, short) = if w >= h { (w, h) } else { (h, w) };
    // One wall along the long side when it is clearly longer; otherwise two halves across.
    let pieces = if long - short >= 0.1 { 1 } else { 2 };
    for i in 0..pieces {
        let (a0, a1) = if pieces == 1 {
            (lo, hi)
        } else if w >= h {
            let m = mm(lo[0] + w / 2.0);
            if i == 0 { (lo, [m, hi[1]]) } else { ([m, lo[1]], hi) }
        } else {
            let m = mm(lo[1] + h / 2.0);
            if i == 0 { (lo, [hi[0], m]) } else { ([lo[0], m], hi) }
        };
        let (pw, ph) = (a1[0] - a0[0], a1[1] - a0[1]);
        let (from, to, thickness) = if pw >= ph {
            let y = mm((a0[1] + a1[1]) / 2.0);
            ([mm(a0[0] + ph / 2.0), y], [mm(a1[0] - ph / 2.0), y], mm(ph))
        } else {
            let x = mm((a0[0] + a1[0]) / 2.0);
            ([x, mm(a0[1] + pw / 2.0)], [x, mm(a1[1] - pw / 2.0)], mm(pw))
        };
        walls.push(WallSpec { from, to, thickness });
    }
}

/// The rooms in course order, as (row, col).
fn course_cells(layout: Layout, rows: usize, cols: usize) -> Vec<(usize, usize)> {
    match layout {
        Layout::Chain | Layout::Grid => {
            (0..rows).flat_map(|r| (0..cols).map(move |i| (r, if r % 2 == 0 { i } else { cols - 1 - i }))).collect()
        }
        Layout::Ring => {
            let mut cells: Vec<(usize, usize)> = (0..cols).map(|c| (0, c)).collect();
            cells.extend((1..rows).map(|r| (r, cols - 1)));
            cells.extend((0..cols - 1).rev().map(|c| (rows - 1, c)));
            cells.extend((1..rows - 1).rev().map(|r| (r, 0)));
            cells
        }
    }
}

/// An obstacle's shape drawn about the origin, put at a centre once a free place is found.
type MakeShape = Box<dyn Fn([f64; 2]) -> Shape>;

/// Draws one obstacle that keeps clear of the walls, the doorways, the start and the others.
fn place_one(
    spec: &GeneratorSpec,
    rng: &mut StreamRng,
    file: &MazeFile,
    rooms: &[Room],
    placed: &[Placed],
) -> Option<Placed> {
    let total: f64 = spec.kinds.iter().sum();
    for _ in 0..PLACE_TRIES {
        let room = rooms[((uniform01(rng) * rooms.len() as f64) as usize).min(rooms.len() - 1)];
        let pick = uniform01(rng) * total;
        let kind = if pick < spec.kinds[0] {
            0
        } else if pick < spec.kinds[0] + spec.kinds[1] {
            1
        } else {
            2
        };
        let (radius, make): (f64, MakeShape) = match kind {
            0 => {
                let size = [mm(between(rng, 0.4, 1.2)), mm(between(rng, 0.3, 0.6))];
                let heading = mm(between(rng, 0.0, PI - 0.001));
                (size[0].hypot(size[1]) / 2.0, Box::new(move |c| Shape::Box(BoxSpec { centre: c, size, heading })))
            }
            1 => {
                let radius = mm(between(rng, 0.2, 0.4));
                (radius, Box::new(move |c| Shape::Disc(DiscSpec { centre: c, radius })))
            }
            _ => {
                let k = 3 + ((uniform01(rng) * 4.0) as usize).min(3);
                let rho = between(rng, 0.3, 0.6);
                let base = between(rng, 0.0, 2.0 * PI);
                let step = 2.0 * PI / k as f64;
                let offsets: Vec<[f64; 2]> = (0..k)
                    .map(|i| {
                        let a = base + step * (i as f64 + 0.4 * (uniform01(rng) - 0.5));
                        [rho * a.cos(), rho * a.sin()]
                    })
                    .collect();
                (
                    rho + 0.002,
                    Box::new(move |c: [f64; 2]| {
                        Shape::Polygon(PolygonSpec {
                            points: offsets.iter().map(|o| [mm(c[0] + o[0]), mm(c[1] + o[1])]).collect(),
                        })
                    }),
                )
            }
        };
        let m = radius + OBSTACLE_WALL_GAP + WALL_THICKNESS / 2.0;
        let (x0, x1, y0, y1) = (room.min[0] + m, room.max[0] - m, room.min[1] + m, room.max[1] - m);
        if x0 >= x1 || y0 >= y1 {
            continue;
        }
        let centre = [mm(between(rng, x0, x1)), mm(between(rng, y0, y1))];
        let start = [file.start.x, file.start.y];
        let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        if dist(centre, start) < radius + START_CLEARANCE + CIRCUMSCRIBED_RADIUS {
            continue;
        }
        let near_door = file.doors.iter().any(|d| {
            let half = dist(d.opening[0], d.opening[1]) / 2.0;
            dist(centre, d.marker.centre) < radius + half + DOOR_CLEARANCE
        });
        if near_door {
            continue;
        }
        if placed.iter().any(|p| dist(centre, p.centre) < radius + p.radius + OBSTACLE_GAP) {
            continue;
        }
        return Some(Placed { shape: make(centre), centre, radius });
    }
    None
}

/// The maze file's text: a comment saying how it was made, then the TOML.
fn render(spec: &GeneratorSpec, file: &MazeFile, rooms: usize) -> String {
    let mut file = file.clone();
    let (rows, cols) = spec.shape_unchecked();
    let obstacles = file.boxes.len() + file.discs.len() + file.polygons.len();
    file.description = Some(format!(
        "generated {}: {rooms} rooms ({rows} x {cols} cells), {} doorways of {} m with cyan markers, {obstacles} obstacles",
        spec.layout.name(),
        file.doors.len(),
        spec.door_width
    ));
    let mut text = String::new();
    let rooms_arg = match (spec.layout, spec.rows) {
        (Layout::Grid, Some(r)) => format!("{r}x{}", spec.rooms / r.max(1)),
        _ => spec.rooms.to_string(),
    };
    let amount = match spec.obstacles {
        Obstacles::Count(n) => format!("--obstacles {n}"),
        Obstacles::FreeFraction(f) => format!("--free-fraction {f}"),
    };
    let _ = writeln!(
        text,
        "# Generated by `idiorust mazes generate --layout {} --rooms {rooms_arg} --seed {} {amount}`\n\
         # (room size {} to {} m, doorway {} m, kinds boxes:discs:polygons = {}:{}:{}).",
        spec.layout.name(),
        spec.seed,
        spec.room_size[0],
        spec.room_size[1],
        spec.door_width,
        spec.kinds[0],
        spec.kinds[1],
        spec.kinds[2],
    );
    // `toml::to_string` of the format's own structs cannot fail (no maps with non-string
    // keys, no unsupported values); an empty body would fail to load and be reported.
    text.push_str(&toml::to_string(&file).unwrap_or_default());
    text
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;

    use super::*;

    fn refuse(n: usize, seen: &Cell<usize>) -> impl Fn(&Maze) -> Result<(), MazeError> + '_ {
        move |maze: &Maze| {
            seen.set(seen.get() + 1);
            if seen.get() <= n {
                return Err(MazeError::new(
                    MazeErrorKind::CourseBlocked,
                    &maze.file,
                    None,
                    Some("doors[0]".into()),
                    format!("refused draw {}", seen.get()),
                ));
            }
            maze.check_course().map(|_| ())
        }
    }

    #[test]
    fn a_refused_draw_is_replaced_by_the_next_draw_of_the_stream() {
        let spec =
            GeneratorSpec { layout: Layout::Ring, rooms: 6, obstacles: Obstacles::Count(10), ..Default::default() };
        let (first, _) = generate(&spec).unwrap();
        let seen = Cell::new(0);
        let (third, maze) = generate_accepting(&spec, &refuse(2, &seen)).unwrap();
        assert_eq!(seen.get(), 3);
        assert_ne!(third, first, "the redraw repeated the refused maze");
        maze.check_course().unwrap();
        // Deterministic: the same refusals give the same third draw.
        let again = Cell::new(0);
        assert_eq!(generate_accepting(&spec, &refuse(2, &again)).unwrap().0, third);
    }

    #[test]
    fn draws_are_bounded_and_the_error_names_the_amount() {
        let spec = GeneratorSpec { obstacles: Obstacles::FreeFraction(0.5), ..Default::default() };
        let seen = Cell::new(0);
        let e = generate_accepting(&spec, &refuse(usize::MAX, &seen)).unwrap_err();
        assert_eq!(seen.get(), MAX_ATTEMPTS);
        assert_eq!(e.kind, MazeErrorKind::CourseBlocked);
        assert_eq!(e.field.as_deref(), Some("free_fraction"));
        assert!(e.message.contains("no completable maze in 32 draws of seed 0; the last: refused draw 32"), "{e}");
    }
}
