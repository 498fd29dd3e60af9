//! Is a maze solvable by the robot's footprint? A grid search over the free space inflated
//! by the footprint's circumscribed radius (0.308 m about the centre of rotation), through
//! the doors in course order, each door closed once passed, as in a run.
//!
//! Inflating by the circumscribed radius is conservative: a disc of that radius holds the
//! footprint in every heading, so a path found here can be driven with any heading.
//!
//! The grid is bounded by the maze's validation ([`crate::maze::MAX_GRID_CELLS`] cells, and
//! as many again for the doors' closing walls), and the search by [`MAX_COURSE_VISITS`]
//! cell visits over all its stages (a course that crosses one big room again and again,
//! door after door, costs the room at every door), so it takes a few seconds at most or
//! fails saying so.

use super::limits::MAX_GRID_CELLS;
use super::parts::{Door, Maze};
use crate::error::{MazeError, MazeErrorKind};
use crate::geom::projection_parameter;
use crate::grid::Grid;
use crate::robot::CIRCUMSCRIBED_RADIUS;

/// Grid cell of the search, metres.
pub const SOLVABILITY_GRID: f64 = 0.05;

/// Cell visits the search may make over all its stages: six full grids of the largest
/// accepted size (a few seconds on one core). M1 and M2 take well under one grid.
pub const MAX_COURSE_VISITS: usize = 6 * MAX_GRID_CELLS;

/// The search's cell: [`SOLVABILITY_GRID`], or for an open world whose bounds would need
/// more than [`MAX_GRID_CELLS`] of them (its search only measures the free area: there is no
/// door to reach) the smallest multiple of it that keeps within that many. A maze with doors
/// is never that large (its validation refuses it).
fn course_cell(maze: &Maze) -> f64 {
    let b = maze.bounds;
    let cells = |cell: f64| ((b.max[0] - b.min[0]) / cell).ceil() * ((b.max[1] - b.min[1]) / cell).ceil();
    let mut k = 1.0;
    while maze.doors.is_empty() && cells(k * SOLVABILITY_GRID) > MAX_GRID_CELLS as f64 {
        k += 1.0;
    }
    k * SOLVABILITY_GRID
}

/// Why a door stops the search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blocked {
    /// No path from the start (or the previous door) comes to the doorway.
    Unreachable,
    /// The doorway is reached, but there is no room for the robot beyond it.
    NoWayThrough,
}

/// The result of a solvability search.
#[derive(Debug, Clone, PartialEq)]
pub struct Solvability {
    /// Reached cells at each stage: stage k floods from the cells beyond door k-1 (the start
    /// for k = 0) with doors 0..k closed; the last stage is the final room (one stage more
    /// than doors when solvable).
    pub reached: Vec<usize>,
    /// The first door that cannot be passed, if any (`doors.len()` never appears).
    pub blocked_at: Option<usize>,
    /// Why that door stops the search.
    pub reason: Option<Blocked>,
    /// Share of the bounds where the centre of rotation can sit with the circumscribed disc
    /// clear of everything (every door open): the space the robot has to move in.
    pub free_area_fraction: f64,
}

impl Solvability {
    /// Whether every door can be reached and passed in order.
    pub fn solvable(&self) -> bool {
        self.blocked_at.is_none()
    }
}

/// A completable course, as [`course`] found it.
#[derive(Debug, Clone, PartialEq)]
pub struct Course {
    /// The doors the course passes, in order: all of the maze's.
    pub doors: usize,
    /// As in [`Solvability::free_area_fraction`].
    pub free_area_fraction: f64,
}

impl Course {
    /// No doors: the course never completes and a run lasts until `t_max`.
    pub fn open_world(&self) -> bool {
        self.doors == 0
    }

    /// One line for `mazes validate`.
    pub fn describe(&self) -> String {
        match self.doors {
            0 => "an open world (no doors): a run lasts until t_max".to_string(),
            1 => "the course is completable through its 1 door".to_string(),
            n => format!("the course is completable through its {n} doors, in order"),
        }
    }
}

/// Searches a path from the start through every door in order. Stage k floods with the
/// doors before k closed and the doors after k blocked too, so a path found never uses a
/// later doorway as a shortcut. A search that would pass [`MAX_COURSE_VISITS`] stops with
/// a [`MazeErrorKind::TooComplex`] error.
pub fn check(maze: &Maze) -> Result<Solvability, MazeError> {
    let b = maze.bounds;
    let grid = Grid::new(b.min, b.max, course_cell(maze));
    let world = maze.world();
    let r = CIRCUMSCRIBED_RADIUS;
    let base: Vec<bool> = (0..grid.len()).map(|i| world.distance_to_solids(grid.centre(i), r).is_none()).collect();
    let free_area_fraction = base.iter().filter(|&&f| f).count() as f64 / grid.len().max(1) as f64;
    // Cells each closing wall would take from the inflated free space, and how many closing
    // walls take each cell.
    let door_masks: Vec<Vec<usize>> = (0..maze.doors.len()).map(|k| closing_cells(maze, &grid, k, r)).collect();
    let mut covered = vec![0u16; grid.len()];
    for cells in &door_masks {
        for &c in cells {
            covered[c] = covered[c].saturating_add(1);
        }
    }
    let mut mark = vec![0u32; grid.len()];
    let mut reached_counts = Vec::new();
    let mut seeds: Vec<usize> = grid.cell_of([maze.start.x, maze.start.y]).into_iter().collect();
    let beyond_of = |door: &Door| r + door.closing_half_thickness + SOLVABILITY_GRID;
    for (k, door) in maze.doors.iter().enumerate() {
        // Door k open: its cells count once less.
        for &c in &door_masks[k] {
            covered[c] -= 1;
        }
        let reached = grid.flood_marked(&seeds, |i| base[i] && covered[i] == 0, &mut mark, k as u32 + 1);
        for &c in &door_masks[k] {
            covered[c] += 1;
        }
        reached_counts.push(reached.len());
        let visits: usize = reached_counts.iter().sum();
        if visits > MAX_COURSE_VISITS && k + 1 < maze.doors.len() {
            return Err(MazeError::new(
                MazeErrorKind::TooComplex,
                &maze.file,
                None,
                Some(format!("doors[{}]", k + 1)),
                format!(
                    "the course check stopped at door {} of {}: it has visited {visits} grid cells, \
                     more than the {MAX_COURSE_VISITS} allowed (the rooms are crossed again at every \
                     door); skip it with --no-course-check",
                    k + 2,
                    maze.doors.len()
                ),
            ));
        }
        // Through the door: cells beyond the closing wall far enough for the footprint.
        let beyond = beyond_of(door);
        seeds = reached.iter().copied().filter(|&i| door.far_distance(grid.centre(i)) > beyond).collect();
        if seeds.is_empty() {
            let at_door = reached.iter().any(|&i| in_doorway(door, grid.centre(i), beyond));
            let reason = if at_door { Blocked::NoWayThrough } else { Blocked::Unreachable };
            return Ok(Solvability {
                reached: reached_counts,
                blocked_at: Some(k),
                reason: Some(reason),
                free_area_fraction,
            });
        }
    }
    // The last room (the only one when there are no doors).
    let stamp = maze.doors.len() as u32 + 1;
    reached_counts.push(grid.flood_marked(&seeds, |i| base[i] && covered[i] == 0, &mut mark, stamp).len());
    Ok(Solvability { reached: reached_counts, blocked_at: None, reason: None, free_area_fraction })
}

/// The course check of `mazes validate`: [`check`], with the first door that stops it named
/// in a [`MazeError`] (and the obstacle in the way, when one is).
pub fn course(maze: &Maze) -> Result<Course, MazeError> {
    let s = check(maze)?;
    let (Some(k), Some(reason)) = (s.blocked_at, s.reason) else {
        return Ok(Course { doors: maze.doors.len(), free_area_fraction: s.free_area_fraction });
    };
    let door = &maze.doors[k];
    let beyond = CIRCUMSCRIBED_RADIUS + door.closing_half_thickness + SOLVABILITY_GRID;
    let (sn, cs) = (door.heading.sin(), door.heading.cos());
    // The unit normal of the opening toward the far side.
    let normal = [-sn * door.far_sign, cs * door.far_sign];
    let m = door.midpoint();
    let from = if k == 0 { "the start".to_string() } else { format!("door {k} (doors[{}])", k - 1) };
    let (what, probe) = match reason {
        Blocked::Unreachable => (
            format!(
                "cannot be reached from {from}: no path wide enough for the robot (a disc of {CIRCUMSCRIBED_RADIUS} m) leads to it"
            ),
            [m[0] - beyond * normal[0], m[1] - beyond * normal[1]],
        ),
        Blocked::NoWayThrough => (
            "cannot be passed: there is no room for the robot beyond its doorway".to_string(),
            [m[0] + beyond * normal[0], m[1] + beyond * normal[1]],
        ),
    };
    let obstacle = nearest_solid(maze, probe, CIRCUMSCRIBED_RADIUS)
        .map(|(field, d)| {
            if d == 0.0 {
                format!("; {field} is in the way, at ({:.2}, {:.2})", probe[0], probe[1])
            } else {
                format!("; {field} is in the way, {d:.2} m from ({:.2}, {:.2})", probe[0], probe[1])
            }
        })
        .unwrap_or_default();
    Err(MazeError::new(
        MazeErrorKind::CourseBlocked,
        &maze.file,
        None,
        Some(format!("doors[{k}]")),
        format!("the course cannot be completed: door {} of {} {what}{obstacle}", k + 1, maze.doors.len()),
    ))
}

/// The solid nearest `p` within `max`, by its field in the file (`boxes[3]`).
fn nearest_solid(maze: &Maze, p: [f64; 2], max: f64) -> Option<(String, f64)> {
    maze.solids
        .iter()
        .map(|s| (s, s.shape.distance_to(p)))
        .filter(|&(_, d)| d <= max)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(s, d)| (s.field(), d))
}

/// Whether `p` lies in the doorway's strip: between the jambs, within `depth` of the opening.
fn in_doorway(door: &Door, p: [f64; 2], depth: f64) -> bool {
    let t = projection_parameter(door.opening[0], door.opening[1], p);
    (0.0..=1.0).contains(&t) && door.far_distance(p).abs() <= depth
}

/// The grid cells within `r` of door `k`'s closing wall.
fn closing_cells(maze: &Maze, grid: &Grid, k: usize, r: f64) -> Vec<usize> {
    let Some(c) = maze.world().closing_collider(k) else { return Vec::new() };
    let aabb = c.compute_aabb();
    let (lo, hi) = (aabb.mins, aabb.maxs);
    let (lo, hi) = ([lo.x as f64 - r, lo.y as f64 - r], [hi.x as f64 + r, hi.y as f64 + r]);
    grid.cells_in(lo, hi)
        .filter(|&i| {
            let p = grid.centre(i);
            let q = crate::geom::vec2(p[0], p[1]);
            let proj = c.shape().project_point(c.position(), q, true);
            proj.is_inside || ((proj.point - q).length() as f64) <= r
        })
        .collect()
}
