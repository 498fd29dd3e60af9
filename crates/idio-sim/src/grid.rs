//! A uniform grid over a rectangle with a breadth-first flood fill: used to prove a maze
//! closed (no way out of the bounds) and solvable (a path through the doors in order).

use std::collections::VecDeque;

/// Cells of side `cell` covering [min, max].
#[derive(Debug, Clone)]
pub struct Grid {
    /// The lower corner of cell 0, metres.
    pub min: [f64; 2],
    /// A cell's side, metres.
    pub cell: f64,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
}

impl Grid {
    /// The grid of cells of side `cell` from `min`, enough of them to cover `max`.
    pub fn new(min: [f64; 2], max: [f64; 2], cell: f64) -> Grid {
        let nx = (((max[0] - min[0]) / cell).ceil() as usize).max(1);
        let ny = (((max[1] - min[1]) / cell).ceil() as usize).max(1);
        Grid { min, cell, nx, ny }
    }

    /// The cells: `nx * ny`.
    #[inline]
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no cell (never: each side has at least one).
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

    /// Floods from `seeds` through cells `free` accepts and returns the reached cells, in
    /// the order reached. `mark` (one entry a cell) records the flood: a cell is reached
    /// once `mark[cell] == stamp`, so consecutive floods with fresh stamps share one buffer
    /// and each costs only the cells it reaches.
    pub fn flood_marked(
        &self,
        seeds: &[usize],
        free: impl Fn(usize) -> bool,
        mark: &mut [u32],
        stamp: u32,
    ) -> Vec<usize> {
        let mut reached = Vec::new();
        for &s in seeds {
            if s < self.len() && s < mark.len() && mark[s] != stamp && free(s) {
                mark[s] = stamp;
                reached.push(s);
            }
        }
        let mut head = 0;
        while let Some(&i) = reached.get(head) {
            head += 1;
            for j in self.neighbours(i) {
                if mark[j] != stamp && free(j) {
                    mark[j] = stamp;
                    reached.push(j);
                }
            }
        }
        reached
    }

    /// The cells whose centres lie in the box [lo, hi].
    pub fn cells_in(&self, lo: [f64; 2], hi: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        let range = |lo: f64, hi: f64, min: f64, n: usize| {
            let a = ((lo - min) / self.cell - 0.5).ceil().max(0.0);
            let b = ((hi - min) / self.cell - 0.5).floor().min(n as f64 - 1.0);
            if a <= b { a as usize..b as usize + 1 } else { 0..0 }
        };
        let xs = range(lo[0], hi[0], self.min[0], self.nx);
        let ys = range(lo[1], hi[1], self.min[1], self.ny);
        ys.flat_map(move |y| xs.clone().map(move |x| y * self.nx + x))
    }
}
