//! The validated maze and its parts: its solids (with where they came from in the file) and
//! its doors. The maze's constructors are the face's and the validation's; here is what every
//! check and search reads.

use super::format::{BoundsSpec, MazeFile};
use crate::geom::{RobotPose, SolidShape, polygon_area, signed_distance_to_line};
use crate::world::{DoorParts, World};

/// What a solid was in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolidKind {
    /// An entry of `walls`.
    Wall,
    /// An entry of `boxes`.
    Box,
    /// An entry of `polygons`.
    Polygon,
    /// An entry of `discs`.
    Disc,
}

impl SolidKind {
    /// The file's table of this kind (`walls`, `boxes`, `polygons`, `discs`).
    pub const fn table(self) -> &'static str {
        match self {
            SolidKind::Wall => "walls",
            SolidKind::Box => "boxes",
            SolidKind::Polygon => "polygons",
            SolidKind::Disc => "discs",
        }
    }
}

/// A solid with its origin in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// Its shape in world coordinates.
    pub shape: SolidShape,
    /// The file's table it came from.
    pub kind: SolidKind,
    /// Its index among the file's entries of its kind.
    pub index: usize,
}

impl Solid {
    /// Where the solid is in the file, such as `boxes[3]`.
    pub fn field(&self) -> String {
        format!("{}[{}]", self.kind.table(), self.index)
    }
}

/// A validated door.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    /// The two jambs of the doorway, metres.
    pub opening: [[f64; 2]; 2],
    /// Direction of the opening, jamb 0 to jamb 1, radians.
    pub heading: f64,
    /// +1 when the far side (the next room) is on the left of jamb 0 -> jamb 1, else -1.
    pub far_sign: f64,
    /// The cyan marker's centre, metres.
    pub marker_centre: [f64; 2],
    /// The cyan marker's side, metres.
    pub marker_size: f64,
    /// The wall that closes the doorway once the robot is through.
    pub closing: SolidShape,
    /// Half the closing wall's thickness, metres.
    pub closing_half_thickness: f64,
}

impl Door {
    /// Signed distance of `p` from the opening's line, positive on the far side.
    #[inline]
    pub fn far_distance(&self, p: [f64; 2]) -> f64 {
        self.far_sign * signed_distance_to_line(self.opening[0], self.opening[1], p)
    }

    /// The doorway's width, jamb to jamb, metres.
    pub fn width(&self) -> f64 {
        let [a, b] = self.opening;
        (b[0] - a[0]).hypot(b[1] - a[1])
    }

    /// The midpoint of the opening.
    pub fn midpoint(&self) -> [f64; 2] {
        let [a, b] = self.opening;
        [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
    }

    /// Points along the opening, `margin` metres in from each jamb, about every 2 cm.
    pub fn samples(&self, margin: f64) -> impl Iterator<Item = [f64; 2]> + '_ {
        let [a, b] = self.opening;
        let n = ((self.width() / 0.02).ceil() as usize).clamp(4, 10_000);
        let m = (margin / self.width()).min(0.25);
        (0..=n).map(move |s| {
            let t = m + (1.0 - 2.0 * m) * s as f64 / n as f64;
            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
        })
    }

    /// The marker's square as the world builds it (the camera's target): centred on the
    /// marker, its sides along and across the opening.
    pub fn marker_square(&self) -> SolidShape {
        let half = self.marker_size / 2.0;
        SolidShape::Rect { centre: self.marker_centre, half: [half, half], heading: self.heading }
    }

    /// What the world builder needs of the door.
    pub fn parts(&self) -> DoorParts<'_> {
        DoorParts {
            closing: &self.closing,
            marker_centre: self.marker_centre,
            marker_size: self.marker_size,
            heading: self.heading,
        }
    }
}

/// Whether `points` form a strictly convex polygon with positive area (either winding):
/// every vertex turns the same way, and the turns add up to one full turn (a star polygon
/// turns the same way at every vertex but winds more than once). Linear in the points.
pub fn is_strictly_convex(points: &[[f64; 2]]) -> bool {
    let n = points.len();
    if n < 3 {
        return false;
    }
    let mut sign = 0.0f64;
    let mut turning = 0.0f64;
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        let c = points[(i + 2) % n];
        let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        let cross = u[0] * v[1] - u[1] * v[0];
        if cross.is_nan() || cross.abs() < 1e-12 {
            return false;
        }
        if sign == 0.0 {
            sign = cross.signum();
        } else if cross.signum() != sign {
            return false;
        }
        turning += cross.atan2(u[0] * v[0] + u[1] * v[1]);
    }
    polygon_area(points).abs() > 1e-9 && (turning.abs() - std::f64::consts::TAU).abs() < 1e-6
}

/// A validated maze, with its Rapier world built once and cloned per run.
#[derive(Debug, Clone)]
pub struct Maze {
    /// The maze's name.
    pub name: String,
    /// The file's description ("" when it has none).
    pub description: String,
    /// The file it came from (or the name given to [`Maze::from_toml_str`]).
    pub file: String,
    /// The rectangle the robot must stay in.
    pub bounds: BoundsSpec,
    /// The start pose (before a run's jitter).
    pub start: RobotPose,
    /// Every solid: walls, boxes, polygons and discs, in the file's order of each.
    pub solids: Vec<Solid>,
    /// The doors, in the course's order.
    pub doors: Vec<Door>,
    /// The file's content as parsed.
    pub spec: MazeFile,
    pub(super) world: World,
}

impl Maze {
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
