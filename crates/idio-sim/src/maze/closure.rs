//! The closed-world check at the cost of the geometry, not of the bounds.
//!
//! The rule is the 5 cm flood of `docs/sim.md`: a cell is free when no solid lies within
//! [`BOUNDARY_PROBE_RADIUS`] of its centre, free cells are 8-connected, and the world is open
//! when the free cells reached from the start's cell include one whose centre lies outside
//! the bounds. Here the grid is never laid out cell by cell: a quadtree of square blocks of
//! cells is refined only where the flood goes. A block whose centre is far enough from every
//! solid that no cell centre in it can be within the probe radius is free as a whole, and a
//! small one whose centre is so near a solid that every cell centre is within the probe
//! radius is blocked as a whole; any other block is cut in four, down to single cells, which
//! take the cell rule itself. Blocks are looked at only when the flood reaches them or their
//! edge (a wall's inside is never visited). A free block's cells are all free and connected
//! to each other, so the flood over blocks reaches a cell outside the bounds exactly when the
//! flood over cells does. Its cost is the free space's edge (cells along the walls the flood
//! reaches), so a 1 km floorplan costs what its walls cost.

use super::limits::{BOUNDARY_GRID, BOUNDARY_PROBE_RADIUS, MAX_CLOSURE_QUERIES};
use crate::world::World;

/// How much further than the exact bound a whole block must be from the solids (or nearer
/// them): far above the f32 rounding of parry's distances within the coordinate range.
const SLACK: f64 = 1e-3;

/// Why the flood stopped without an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooComplex {
    pub queries: usize,
    pub blocks: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Unknown,
    Free,
    Blocked,
    /// Cut in four: the children start at this index (south-west, south-east, north-west,
    /// north-east).
    Split(u32),
}

#[derive(Debug, Clone, Copy)]
struct Node {
    /// The block's first cell and its side (a power of two), cells.
    x0: u32,
    y0: u32,
    side: u32,
    state: State,
}

/// The padded grid of the check: `nx` x `ny` cells of [`BOUNDARY_GRID`] from `min`.
struct Tree<'w> {
    world: &'w World,
    min: [f64; 2],
    nx: u32,
    ny: u32,
    nodes: Vec<Node>,
    queries: usize,
}

impl Tree<'_> {
    fn too_complex(&self) -> TooComplex {
        TooComplex { queries: self.queries, blocks: self.nodes.len() }
    }

    /// The centre of cell (ix, iy), exactly as the uniform grid computes it.
    fn centre(&self, ix: u32, iy: u32) -> [f64; 2] {
        [self.min[0] + (ix as f64 + 0.5) * BOUNDARY_GRID, self.min[1] + (iy as f64 + 0.5) * BOUNDARY_GRID]
    }

    /// The cells of node `n` inside the grid, as [x0, x1) x [y0, y1).
    fn cells(&self, n: &Node) -> (u32, u32, u32, u32) {
        (n.x0, (n.x0 + n.side).min(self.nx), n.y0, (n.y0 + n.side).min(self.ny))
    }

    fn classify(&mut self, i: usize) -> Result<(), TooComplex> {
        let n = self.nodes[i];
        self.queries += 1;
        if self.queries > MAX_CLOSURE_QUERIES {
            return Err(self.too_complex());
        }
        let (x0, x1, y0, y1) = self.cells(&n);
        let state = if x0 + 1 == x1 && y0 + 1 == y1 {
            // One cell: the cell rule itself.
            if self.world.distance_to_solids(self.centre(x0, y0), BOUNDARY_PROBE_RADIUS).is_none() {
                State::Free
            } else {
                State::Blocked
            }
        } else {
            let (a, b) = (self.centre(x0, y0), self.centre(x1 - 1, y1 - 1));
            let c = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let half = ((b[0] - a[0]) / 2.0).hypot((b[1] - a[1]) / 2.0);
            match self.world.distance_to_solids(c, BOUNDARY_PROBE_RADIUS + half + SLACK) {
                None => State::Free,
                // Every cell centre within `half` of `c` has a solid within the probe too.
                Some(d) if d + half + SLACK <= BOUNDARY_PROBE_RADIUS => State::Blocked,
                Some(_) => {
                    // The block cap holds before the push, and the list never grows past it:
                    // a failed allocation would abort the process, not refuse the world.
                    if self.nodes.len() + 4 > 2 * MAX_CLOSURE_QUERIES || self.nodes.try_reserve(4).is_err() {
                        return Err(self.too_complex());
                    }
                    let first = self.nodes.len() as u32;
                    let s = n.side / 2;
                    for (dx, dy) in [(0, 0), (s, 0), (0, s), (s, s)] {
                        // Children wholly outside the grid are never looked up.
                        self.nodes.push(Node { x0: n.x0 + dx, y0: n.y0 + dy, side: s, state: State::Unknown });
                    }
                    State::Split(first)
                }
            }
        };
        self.nodes[i].state = state;
        Ok(())
    }

    /// The leaf holding cell (ix, iy), refining the blocks on the way.
    fn leaf(&mut self, ix: u32, iy: u32) -> Result<usize, TooComplex> {
        let mut i = 0;
        loop {
            if self.nodes[i].state == State::Unknown {
                self.classify(i)?;
            }
            let n = self.nodes[i];
            match n.state {
                State::Split(first) => {
                    let s = n.side / 2;
                    let east = u32::from(ix >= n.x0 + s);
                    let north = u32::from(iy >= n.y0 + s);
                    i = (first + east + 2 * north) as usize;
                }
                _ => return Ok(i),
            }
        }
    }
}

/// Floods the free space of the padded grid (`nx` x `ny` cells from `min`) from cell `seed`
/// and returns the centre of a reached cell for which `outside` holds, if any: the flood over
/// the uniform grid, at the cost of the blocks it needs.
pub(super) fn leak(
    world: &World,
    min: [f64; 2],
    n: [usize; 2],
    seed: [usize; 2],
    outside: impl Fn([f64; 2]) -> bool,
) -> Result<Option<[f64; 2]>, TooComplex> {
    flood(world, min, n, seed, outside).map(|(leak, _)| leak)
}

/// [`leak`], with the number of cells reached (all of the start's free space when there is
/// no leak) and the distance queries made.
fn flood(
    world: &World,
    min: [f64; 2],
    n: [usize; 2],
    seed: [usize; 2],
    outside: impl Fn([f64; 2]) -> bool,
) -> Result<(Option<[f64; 2]>, [usize; 2]), TooComplex> {
    let (nx, ny) = (n[0] as u32, n[1] as u32);
    let side = nx.max(ny).max(1).next_power_of_two();
    let root = Node { x0: 0, y0: 0, side, state: State::Unknown };
    let mut tree = Tree { world, min, nx, ny, nodes: vec![root], queries: 0 };
    let start = tree.leaf(seed[0] as u32, seed[1] as u32)?;
    if tree.nodes[start].state != State::Free {
        return Ok((None, [0, tree.queries]));
    }
    let mut cells = 0;
    let mut seen = vec![false; tree.nodes.len()];
    seen[start] = true;
    let mut queue = std::collections::VecDeque::from([start]);
    // The ring of cells about the block taken: its 8-neighbours (one buffer for every block).
    let mut ring: Vec<usize> = Vec::new();
    while let Some(i) = queue.pop_front() {
        let n = tree.nodes[i];
        let (x0, x1, y0, y1) = tree.cells(&n);
        // Some cell centre of the block is outside the bounds when one of its corners is.
        let (lo, hi) = (tree.centre(x0, y0), tree.centre(x1 - 1, y1 - 1));
        if let Some(p) = [lo, [hi[0], lo[1]], [lo[0], hi[1]], hi].into_iter().find(|&p| outside(p)) {
            return Ok((Some(p), [cells, tree.queries]));
        }
        cells += (x1 - x0) as usize * (y1 - y0) as usize;
        ring.clear();
        let (rx0, rx1) = (x0.saturating_sub(1), (x1 + 1).min(nx));
        for y in [y0.checked_sub(1), (y1 < ny).then_some(y1)].into_iter().flatten() {
            let mut x = rx0;
            while x < rx1 {
                let j = tree.leaf(x, y)?;
                ring.push(j);
                let (_, jx1, _, _) = tree.cells(&tree.nodes[j]);
                x = jx1.max(x + 1);
            }
        }
        for x in [x0.checked_sub(1), (x1 < nx).then_some(x1)].into_iter().flatten() {
            let mut y = y0;
            while y < y1 {
                let j = tree.leaf(x, y)?;
                ring.push(j);
                let (_, _, _, jy1) = tree.cells(&tree.nodes[j]);
                y = jy1.max(y + 1);
            }
        }
        if seen.len() < tree.nodes.len() {
            seen.resize(tree.nodes.len(), false);
        }
        for &j in &ring {
            if !seen[j] && tree.nodes[j].state == State::Free {
                seen[j] = true;
                queue.push_back(j);
            }
        }
    }
    Ok((None, [cells, tree.queries]))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::geom::SolidShape;
    use crate::grid::Grid;
    use crate::maze::Maze;

    fn leak_of(world: &World, grid: &Grid, seed: usize, outside: impl Fn([f64; 2]) -> bool) -> Option<[f64; 2]> {
        leak(world, grid.min, [grid.nx, grid.ny], [seed % grid.nx, seed / grid.nx], outside).unwrap()
    }

    /// The uniform flood's reached cells from `seed` (every cell tested).
    fn uniform(world: &World, grid: &Grid, seed: usize) -> usize {
        let free = |i: usize| world.distance_to_solids(grid.centre(i), BOUNDARY_PROBE_RADIUS).is_none();
        let mut mark = vec![0u32; grid.len()];
        grid.flood_marked(&[seed], free, &mut mark, 1).len()
    }

    /// Both floods from the maze's start over its padded grid: (uniform, blocks, queries).
    fn both(maze: &Maze) -> (usize, usize, usize) {
        let (min, max) = (maze.bounds.min, maze.bounds.max);
        let m = 4.0 * BOUNDARY_GRID;
        let grid = Grid::new([min[0] - m, min[1] - m], [max[0] + m, max[1] + m], BOUNDARY_GRID);
        let seed = grid.cell_of([maze.start.x, maze.start.y]).unwrap();
        let (leak, [cells, queries]) =
            flood(maze.world(), grid.min, [grid.nx, grid.ny], [seed % grid.nx, seed / grid.nx], |_| false).unwrap();
        assert!(leak.is_none());
        (uniform(maze.world(), &grid, seed), cells, queries)
    }

    /// A 12 m x 8 m room with `n` boxes of a seeded draw, its edge in pieces with gaps of
    /// 0.1 m to 0.6 m (some narrower than the probe, some wider: the room leaks) for even
    /// seeds, and of 0.1 m to 0.2 m (all narrower than the probe's 0.24 m: it is closed) for
    /// odd ones.
    fn drawn(seed: u64, n: usize) -> Vec<SolidShape> {
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut next = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let rect = |centre: [f64; 2], size: [f64; 2], heading: f64| SolidShape::Rect {
            centre,
            half: [size[0] / 2.0, size[1] / 2.0],
            heading,
        };
        let mut solids = vec![rect([-0.05, 4.0], [0.1, 8.2], 0.0), rect([12.05, 4.0], [0.1, 8.2], 0.0)];
        let mut x = -0.1;
        while x < 12.1 {
            let to = (x + 0.5 + 3.0 * next()).min(12.1);
            solids.push(rect([(x + to) / 2.0, -0.05], [to - x, 0.1], 0.0));
            solids.push(rect([(x + to) / 2.0, 8.05], [to - x, 0.1], 0.0));
            x = to + 0.1 + if seed % 2 == 0 { 0.5 } else { 0.1 } * next();
        }
        for _ in 0..n {
            let (cx, cy) = (1.0 + 10.0 * next(), 1.0 + 6.0 * next());
            let (w, h) = (0.05 + 2.0 * next(), 0.05 + 2.0 * next());
            solids.push(rect([cx, cy], [w, h], 3.0 * next()));
        }
        solids.push(SolidShape::Disc { centre: [3.0 + 6.0 * next(), 4.0], radius: 0.1 + next() });
        solids
    }

    #[test]
    fn the_block_flood_reaches_exactly_the_cells_of_the_uniform_flood() {
        let mut tested = 0;
        for name in ["m1", "m2", "bench-open20", "bench-open240"] {
            let maze = crate::builtin::builtin(name).unwrap().unwrap();
            let (u, b, q) = both(&maze);
            assert_eq!(u, b, "{name}");
            assert!(q < u, "{name}: {q} queries for {u} cells");
            tested += 1;
        }
        let (mut leaks, mut drawn_worlds) = (0, 0);
        for seed in 0..40 {
            let world = World::build(&drawn(seed, 12), &[]).unwrap();
            let m = 4.0 * BOUNDARY_GRID;
            let grid = Grid::new([-m, -m], [12.0 + m, 8.0 + m], BOUNDARY_GRID);
            let Some(start) = (0..grid.len()).find(|&i| {
                world.distance_to_solids(grid.centre(i), BOUNDARY_PROBE_RADIUS).is_none() && {
                    let c = grid.centre(i);
                    c[0] > 0.0 && c[1] > 0.0
                }
            }) else {
                continue;
            };
            let (leak, [cells, _]) =
                flood(&world, grid.min, [grid.nx, grid.ny], [start % grid.nx, start / grid.nx], |_| false).unwrap();
            assert!(leak.is_none());
            assert_eq!(uniform(&world, &grid, start), cells, "seed {seed}");
            let outside = |c: [f64; 2]| c[0] < 0.0 || c[0] > 12.0 || c[1] < 0.0 || c[1] > 8.0;
            let fine =
                grid.flood_until(&[start], |c| world.distance_to_solids(c, BOUNDARY_PROBE_RADIUS).is_none(), outside);
            let blocks = leak_of(&world, &grid, start, outside);
            assert_eq!(fine.is_some(), blocks.is_some(), "seed {seed}");
            leaks += usize::from(fine.is_some());
            drawn_worlds += 1;
            tested += 1;
        }
        // Both kinds of world were drawn: some leak, some are closed.
        assert!(leaks > 0 && leaks < drawn_worlds, "{leaks} of {drawn_worlds}");
        assert!(tested > 20, "{tested}");
    }
}
