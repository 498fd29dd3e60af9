//! A uniform grid over a rectangle with a breadth-first flood fill: used to prove a maze
//! closed (no way out of the bounds) and solvable (a path through the doors in order).

use std::collections::VecDeque;

/// Cells of side `cell` covering [min, max].
#[derive(Debug, Clone)]
pub struct Grid {
    pub min: [f64; 2],
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
}

impl Grid {
    pub fn new(min: [f64; 2], max: [f64; 2], cell: f64) -> Grid {
        let nx = (((max[0] - min[0]) / cell).ceil() as usize).max(1);
        let ny = (((max[1] - min[1]) / cell).ceil() as usize).max(1);
        Grid { min, cell, nx, ny }
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The centre of cell `i`.
    #[inline]
    pub fn centre(&self, i: usize) -> [f64; 2] {
        let (ix, iy) = (i % self.nx, i / self.nx);
        [self.min[0] + (ix as f64 + 0.5) * self.cell, self.min[1] + (iy as f64 + 0.5) * self.cell]
    }

    /// The cell holding `p`, if inside the grid.
    pub fn cell_of(&self, p: [f64; 2]) -> Option<usize> {
        let fx = ((p[0] - self.min[0]) / self.cell).floor();
        let fy = ((p[1] - self.min[1]) / self.cell).floor();
        if fx < 0.0 || fy < 0.0 || fx >= self.nx as f64 || fy >= self.ny as f64 {
            return None;
        }
        Some(fy as usize * self.nx + fx as usize)
    }

    /// The 8-neighbours of cell `i`.
    #[inline]
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let (ix, iy) = ((i % self.nx) as isize, (i / self.nx) as isize);
        (-1isize..=1)
            .flat_map(move |dy| (-1isize..=1).map(move |dx| (dx, dy)))
            .filter(|&(dx, dy)| dx != 0 || dy != 0)
            .filter_map(move |(dx, dy)| {
                let (x, y) = (ix + dx, iy + dy);
                (x >= 0 && y >= 0 && (x as usize) < self.nx && (y as usize) < self.ny)
                    .then(|| y as usize * self.nx + x as usize)
            })
    }

    /// Floods from `seeds` through cells whose centre is `free`, stopping at the first cell
    /// whose centre satisfies `goal` (returned). Each cell is tested once.
    pub fn flood_until(
        &self,
        seeds: &[usize],
        free: impl Fn([f64; 2]) -> bool,
        goal: impl Fn([f64; 2]) -> bool,
    ) -> Option<[f64; 2]> {
        let mut seen = vec![false; self.len()];
        let mut queue = VecDeque::new();
        for &s in seeds {
            if s < self.len() && !seen[s] {
                seen[s] = true;
                if free(self.centre(s)) {
                    queue.push_back(s);
                }
            }
        }
        while let Some(i) = queue.pop_front() {
            let c = self.centre(i);
            if goal(c) {
                return Some(c);
            }
            for j in self.neighbours(i) {
                if !seen[j] {
                    seen[j] = true;
                    if free(self.centre(j)) {
                        queue.push_back(j);
                    }
                }
            }
        }
        None
    }

    /// Floods from `seeds` through `free` cells and returns the reached cells as a mask.
    pub fn flood(&self, seeds: &[usize], free: &[bool]) -> Vec<bool> {
        let mut reached = vec![false; self.len()];
        let mut queue = VecDeque::new();
        for &s in seeds {
            if s < self.len() && free[s] && !reached[s] {
                reached[s] = true;
                queue.push_back(s);
            }
        }
        while let Some(i) = queue.pop_front() {
            for j in self.neighbours(i) {
                if free[j] && !reached[j] {
                    reached[j] = true;
                    queue.push_back(j);
                }
            }
        }
        reached
    }
}
