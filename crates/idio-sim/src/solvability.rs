//! Is a maze solvable by the robot's footprint? A grid search over the free space inflated
//! by the footprint's circumscribed radius (0.308 m about the centre of rotation), through
//! the doors in course order, each door closed once passed, as in a run.
//!
//! Inflating by the circumscribed radius is conservative: a disc of that radius holds the
//! footprint in every heading, so a path found here can be driven with any heading.

use crate::grid::Grid;
use crate::maze::Maze;
use crate::robot::CIRCUMSCRIBED_RADIUS;

/// Grid cell of the search, metres.
pub const SOLVABILITY_GRID: f64 = 0.05;

/// The result of a solvability search.
#[derive(Debug, Clone, PartialEq)]
pub struct Solvability {
    /// Reached cells at each stage: stage k floods from the cells beyond door k-1 (the start
    /// for k = 0) with doors 0..k closed; the last stage is the final room (one stage more
    /// than doors when solvable).
    pub reached: Vec<usize>,
    /// The first door that cannot be passed, if any (`doors.len()` never appears).
    pub blocked_at: Option<usize>,
    /// Share of the bounds where the centre of rotation can sit with the circumscribed disc
    /// clear of everything (every door open): the space the robot has to move in.
    pub free_area_fraction: f64,
}

impl Solvability {
    pub fn solvable(&self) -> bool {
        self.blocked_at.is_none()
    }
}

/// Searches a path from the start through every door in order. Stage k floods with the
/// doors before k closed and the doors after k blocked too, so a path found never uses a
/// later doorway as a shortcut.
pub fn check(maze: &Maze) -> Solvability {
    let b = maze.bounds;
    let grid = Grid::new(b.min, b.max, SOLVABILITY_GRID);
    let world = maze.world();
    let r = CIRCUMSCRIBED_RADIUS;
    let base: Vec<bool> = (0..grid.len()).map(|i| world.distance_to_solids(grid.centre(i), r).is_none()).collect();
    let free_area_fraction = base.iter().filter(|&&f| f).count() as f64 / grid.len().max(1) as f64;
    // Cells each closing wall would take from the inflated free space.
    let door_masks: Vec<Vec<usize>> = (0..maze.doors.len()).map(|k| closing_cells(maze, &grid, k, r)).collect();

    let mut reached_counts = Vec::new();
    let mut seeds: Vec<usize> = grid.cell_of([maze.start.x, maze.start.y]).into_iter().collect();
    for (k, door) in maze.doors.iter().enumerate() {
        let reached = grid.flood(&seeds, &blocked(&base, &door_masks, Some(k)));
        reached_counts.push(reached.iter().filter(|&&x| x).count());
        // Through the door: cells beyond the closing wall far enough for the footprint.
        let beyond = r + door.closing_half_thickness + SOLVABILITY_GRID;
        seeds = (0..grid.len()).filter(|&i| reached[i] && door.far_distance(grid.centre(i)) > beyond).collect();
        if seeds.is_empty() {
            return Solvability { reached: reached_counts, blocked_at: Some(k), free_area_fraction };
        }
    }
    // The last room (the only one when there are no doors).
    reached_counts.push(grid.flood(&seeds, &blocked(&base, &door_masks, None)).iter().filter(|&&x| x).count());
    Solvability { reached: reached_counts, blocked_at: None, free_area_fraction }
}

/// The free cells `base` with every door's closing cells taken away, but door `open`'s.
fn blocked(base: &[bool], door_masks: &[Vec<usize>], open: Option<usize>) -> Vec<bool> {
    let mut free = base.to_vec();
    for (j, cells) in door_masks.iter().enumerate() {
        if Some(j) != open {
            for &c in cells {
                free[c] = false;
            }
        }
    }
    free
}

/// The grid cells within `r` of door `k`'s closing wall.
fn closing_cells(maze: &Maze, grid: &Grid, k: usize, r: f64) -> Vec<usize> {
    let Some(c) = maze.world().closing_collider(k) else { return Vec::new() };
    let aabb = c.compute_aabb();
    let (lo, hi) = (aabb.mins, aabb.maxs);
    let (lo, hi) = ([lo.x as f64 - r, lo.y as f64 - r], [hi.x as f64 + r, hi.y as f64 + r]);
    let mut out = Vec::new();
    for i in 0..grid.len() {
        let p = grid.centre(i);
        if p[0] < lo[0] || p[0] > hi[0] || p[1] < lo[1] || p[1] > hi[1] {
            continue;
        }
        let q = crate::geom::vec2(p[0], p[1]);
        let proj = c.shape().project_point(c.position(), q, true);
        if proj.is_inside || ((proj.point - q).length() as f64) <= r {
            out.push(i);
        }
    }
    out
}
