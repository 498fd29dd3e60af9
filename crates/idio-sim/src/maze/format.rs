//! The maze file format, version 1: plain serde structs mirroring the TOML text.
//!
//! ```toml
//! format = "idiorust-maze"
//! version = 1
//! name = "example"
//!
//! [bounds]                 # the region the world lives in; the robot must not be able to leave it
//! min = [0.0, 0.0]
//! max = [10.0, 6.0]
//!
//! [start]                  # centre of rotation and heading (radians) of the robot
//! x = 1.0
//! y = 1.0
//! heading = 0.0
//!
//! [[walls]]                # a wall: centre line from -> to, square ends (extended by thickness/2)
//! from = [0.0, 0.0]
//! to = [10.0, 0.0]
//! thickness = 0.1
//!
//! [[boxes]]                # a rectangle: size along, across its heading (radians)
//! centre = [4.0, 3.0]
//! size = [1.0, 0.5]
//! heading = 0.3
//!
//! [[polygons]]             # a convex polygon
//! points = [[6.0, 1.0], [7.0, 1.0], [6.5, 2.0]]
//!
//! [[discs]]
//! centre = [8.0, 4.0]
//! radius = 0.25
//!
//! [[doors]]                # in course order
//! opening = [[5.0, 2.0], [5.0, 3.0]]        # the two jambs of a gap in the walls
//! marker = { centre = [5.0, 2.5], size = 0.3 }
//! closing = { from = [5.0, 1.95], to = [5.0, 3.05], thickness = 0.1 }  # optional
//! ```

use serde::{Deserialize, Deserializer, Serialize};

/// The value of the `format` key of every maze file.
pub const FORMAT_NAME: &str = "idiorust-maze";
/// The format version this crate reads and writes.
pub const FORMAT_VERSION: i64 = 1;

/// A whole maze file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MazeFile {
    /// Always `"idiorust-maze"`.
    pub format: String,
    /// The format's version, [`FORMAT_VERSION`].
    pub version: i64,
    /// The maze's name (the file's stem when omitted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A line about the maze, for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The rectangle the robot must stay in.
    pub bounds: BoundsSpec,
    /// The robot's start pose.
    pub start: StartSpec,
    /// Wall segments.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<WallSpec>,
    /// Rectangular obstacles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub boxes: Vec<BoxSpec>,
    /// Convex polygonal obstacles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub polygons: Vec<PolygonSpec>,
    /// Round obstacles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub discs: Vec<DiscSpec>,
    /// The doors, in the course's order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub doors: Vec<DoorSpec>,
}

/// The maze's bounds: an axis-aligned rectangle, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsSpec {
    /// The lower-left corner.
    #[serde(deserialize_with = "point")]
    pub min: [f64; 2],
    /// The upper-right corner.
    #[serde(deserialize_with = "point")]
    pub max: [f64; 2],
}

/// The start pose of the robot's centre of rotation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Radians, counter-clockwise from +x.
    pub heading: f64,
}

/// A wall: a segment with a thickness, square ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// One end of the centre line, metres.
    #[serde(deserialize_with = "point")]
    pub from: [f64; 2],
    /// The other end of the centre line, metres.
    #[serde(deserialize_with = "point")]
    pub to: [f64; 2],
    /// The wall's thickness, metres.
    pub thickness: f64,
}

/// A rectangular obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// The centre, metres.
    #[serde(deserialize_with = "point")]
    pub centre: [f64; 2],
    /// Length along the heading, width across it.
    #[serde(deserialize_with = "point")]
    pub size: [f64; 2],
    /// Radians; 0 when omitted.
    #[serde(default)]
    pub heading: f64,
}

/// A convex polygonal obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolygonSpec {
    /// The vertices (at least three, strictly convex), metres.
    #[serde(deserialize_with = "points")]
    pub points: Vec<[f64; 2]>,
}

/// A round obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscSpec {
    /// The centre, metres.
    #[serde(deserialize_with = "point")]
    pub centre: [f64; 2],
    /// The radius, metres.
    pub radius: f64,
}

/// A door: a doorway the robot passes, marked by a cyan square, closed behind it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorSpec {
    /// The two jambs of the doorway.
    #[serde(deserialize_with = "segment")]
    pub opening: [[f64; 2]; 2],
    /// The cyan marker in the doorway.
    pub marker: MarkerSpec,
    /// The wall that closes the doorway once the robot is through; by default the opening
    /// itself, 0.1 m thick.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closing: Option<WallSpec>,
}

/// A door's marker: a cyan square the camera sees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerSpec {
    /// The square's centre, metres.
    #[serde(deserialize_with = "point")]
    pub centre: [f64; 2],
    /// Side of the cyan square, metres.
    pub size: f64,
}

/// Thickness of a door's default closing wall, metres.
pub const DEFAULT_CLOSING_THICKNESS: f64 = 0.1;

/// A point must have exactly two coordinates (serde's arrays would ignore a third).
fn to_point<E: serde::de::Error>(v: &[f64]) -> Result<[f64; 2], E> {
    match v {
        [x, y] => Ok([*x, *y]),
        _ => Err(E::invalid_length(v.len(), &"a point [x, y] of two numbers")),
    }
}

fn point<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    to_point(&Vec::<f64>::deserialize(d)?)
}

fn points<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
    Vec::<Vec<f64>>::deserialize(d)?.iter().map(|p| to_point(p)).collect()
}

fn segment<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 2]; 2], D::Error> {
    match Vec::<Vec<f64>>::deserialize(d)?.as_slice() {
        [a, b] => Ok([to_point(a)?, to_point(b)?]),
        other => Err(serde::de::Error::invalid_length(other.len(), &"two jambs [[x, y], [x, y]]")),
    }
}
