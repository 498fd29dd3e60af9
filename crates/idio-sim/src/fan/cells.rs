//! A uniform grid of cells over the fan kernel's solids ([`crate::fan`]): each cell lists
//! the solids whose bounding box, grown by [`PAD`], overlaps it, so every point of a solid
//! (and every hit parry reports on it, to within its f32 rounding) lies in a cell that lists
//! it.
//!
//! A fan visits the cells nearest first and passes over those whose rays are all nearer
//! already; a single ray (a sonar's) walks the cells it crosses in order and stops in the
//! cell that holds its nearest hit. Neither changes a bit of a reading: a solid is passed
//! over only where none of its hits could be nearer than the hit already found.

use super::boxes::{Boxes, INSIDE_MARGIN};

/// How far beyond its f32 bounding box a solid is listed: far above the few 1e-6 m by which
/// a hit parry reports can lie outside the box.
const PAD: f64 = 1e-3;

/// The grid: `nx` x `ny` square cells of side `size` from `(x0, y0)`, row by row, and the
/// solids of each cell (`items[start[c]..start[c + 1]]`).
#[derive(Debug, Clone)]
pub(super) struct CellGrid {
    x0: f64,
    y0: f64,
    size: f64,
    nx: usize,
    ny: usize,
    /// Each cell's box and its circle, for the fan's bounds pass.
    boxes: Boxes,
    start: Vec<u32>,
    items: Vec<u32>,
    most: usize,
}

impl CellGrid {
    /// The grid over `solids` with about `per_solid` cells per solid (`None` for an empty
    /// set).
    pub(super) fn build(solids: &Boxes, per_solid: f64) -> Option<CellGrid> {
        let m = solids.len();
        if m == 0 {
            return None;
        }
        let padded = |k: usize| {
            (
                [f64::from(solids.lo_x[k]) - PAD, f64::from(solids.lo_y[k]) - PAD],
                [f64::from(solids.hi_x[k]) + PAD, f64::from(solids.hi_y[k]) + PAD],
            )
        };
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for k in 0..m {
            let (a, b) = padded(k);
            lo = [lo[0].min(a[0]), lo[1].min(a[1])];
            hi = [hi[0].max(b[0]), hi[1].max(b[1])];
        }
        let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
        if !(w.is_finite() && h.is_finite()) {
            return None;
        }
        // About `target` cells, and never more than `target` along a side (a set spread
        // along a line).
        let target = (m as f64 * per_solid).ceil().max(1.0);
        let size = (w * h / target).sqrt().max(w.max(h) / target);
        let nx = ((w / size).ceil() as usize).max(1);
        let ny = ((h / size).ceil() as usize).max(1);
        let mut grid = CellGrid {
            x0: lo[0],
            y0: lo[1],
            size,
            nx,
            ny,
            boxes: Boxes::default(),
            start: Vec::new(),
            items: Vec::new(),
            most: 0,
        };
        let radius = size * std::f64::consts::FRAC_1_SQRT_2 + INSIDE_MARGIN;
        for j in 0..ny {
            for i in 0..nx {
                let (a, b) = grid.cell_box(i, j);
                grid.boxes.push(a, b, [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])], Some(radius));
            }
        }
        // Counted, then placed (compressed rows).
        let spans: Vec<_> = (0..m).map(|k| grid.span(padded(k))).collect();
        let mut count = vec![0u32; nx * ny + 1];
        for &(i0, i1, j0, j1) in &spans {
            for j in j0..=j1 {
                for i in i0..=i1 {
                    count[j * nx + i + 1] += 1;
                }
            }
        }
        for c in 1..count.len() {
            count[c] += count[c - 1];
        }
        let mut next = count.clone();
        grid.items = vec![0; count[nx * ny] as usize];
        for (k, &(i0, i1, j0, j1)) in spans.iter().enumerate() {
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let c = j * nx + i;
                    grid.items[next[c] as usize] = k as u32;
                    next[c] += 1;
                }
            }
        }
        grid.most = count.windows(2).map(|w| (w[1] - w[0]) as usize).max().unwrap_or(0);
        grid.start = count;
        Some(grid)
    }

    /// Cell `(i, j)`'s box (its last row and column reach the grid's far edges exactly).
    fn cell_box(&self, i: usize, j: usize) -> ([f64; 2], [f64; 2]) {
        let x = |i: usize| self.x0 + i as f64 * self.size;
        let y = |j: usize| self.y0 + j as f64 * self.size;
        ([x(i), y(j)], [x(i + 1), y(j + 1)])
    }

    /// The column (`axis` 0) or row (1) holding coordinate `v`, clamped to the grid.
    /// Truncation is the floor here: the argument is clamped to at least 0 first.
    fn index(&self, v: f64, axis: usize) -> usize {
        let (start, n) = if axis == 0 { (self.x0, self.nx) } else { (self.y0, self.ny) };
        (((v - start) / self.size).max(0.0) as usize).min(n - 1)
    }

    /// The cells a box overlaps: (first column, last column, first row, last row).
    fn span(&self, (lo, hi): ([f64; 2], [f64; 2])) -> (usize, usize, usize, usize) {
        (self.index(lo[0], 0), self.index(hi[0], 0), self.index(lo[1], 1), self.index(hi[1], 1))
    }

    pub(super) fn boxes(&self) -> &Boxes {
        &self.boxes
    }

    /// The most solids any cell lists.
    pub(super) fn most_in_a_cell(&self) -> usize {
        self.most
    }

    /// The number of cells.
    pub(super) fn cell_count(&self) -> usize {
        self.nx * self.ny
    }

    /// Every cell's solids, cell by cell.
    pub(super) fn items(&self) -> &[u32] {
        &self.items
    }

    /// Where cell `c`'s solids lie in [`CellGrid::items`].
    pub(super) fn entries_of(&self, c: usize) -> std::ops::Range<usize> {
        self.start[c] as usize..self.start[c + 1] as usize
    }

    /// The solids cell `c` lists.
    pub(super) fn solids_in(&self, c: usize) -> &[u32] {
        &self.items[self.entries_of(c)]
    }

    /// Walks the cells the ray from `o` along `d` crosses up to time `end`, in order:
    /// `visit(cell, t_out)` gets each cell and the ray's time on leaving it, and returns
    /// whether to go on. A ray through a corner of four cells may skip one of them:
    /// it touches it only at the corner, which lies in the cells it visits, and a solid
    /// there (grown by [`PAD`]) is listed by them too.
    pub(super) fn walk(&self, o: [f64; 2], d: [f64; 2], end: f64, mut visit: impl FnMut(usize, f64) -> bool) {
        let far = [self.x0 + self.nx as f64 * self.size, self.y0 + self.ny as f64 * self.size];
        let near = [self.x0, self.y0];
        // The part of the ray within the grid (every solid lies inside it).
        let (mut t0, mut t1) = (0.0f64, end);
        for a in 0..2 {
            if d[a] != 0.0 {
                let (p, q) = ((near[a] - o[a]) / d[a], (far[a] - o[a]) / d[a]);
                t0 = t0.max(p.min(q));
                t1 = t1.min(p.max(q));
            } else if o[a] < near[a] || o[a] > far[a] {
                return;
            }
        }
        // (A NaN, from a direction of NaNs, walks nothing either.)
        if t0.partial_cmp(&t1).is_none_or(|o| o.is_gt()) {
            return;
        }
        let mut i = self.index(o[0] + t0 * d[0], 0);
        let mut j = self.index(o[1] + t0 * d[1], 1);
        // The time the ray leaves cell index `i` along axis `a`.
        let leave = |i: usize, a: usize| {
            if d[a] > 0.0 {
                (near[a] + (i + 1) as f64 * self.size - o[a]) / d[a]
            } else if d[a] < 0.0 {
                (near[a] + i as f64 * self.size - o[a]) / d[a]
            } else {
                f64::INFINITY
            }
        };
        let (mut tx, mut ty) = (leave(i, 0), leave(j, 1));
        loop {
            let t_out = tx.min(ty);
            if !visit(j * self.nx + i, t_out) || t_out >= t1 {
                return;
            }
            if tx <= ty {
                match (d[0] > 0.0, i) {
                    (true, i2) if i2 + 1 < self.nx => i += 1,
                    (false, i2) if i2 > 0 => i -= 1,
                    _ => return,
                }
                tx = leave(i, 0);
            } else {
                match (d[1] > 0.0, j) {
                    (true, j2) if j2 + 1 < self.ny => j += 1,
                    (false, j2) if j2 > 0 => j -= 1,
                    _ => return,
                }
                ty = leave(j, 1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{CellGrid, PAD};
    use crate::fan::boxes::Boxes;

    /// A few boxes of assorted sizes (a long wall among them) over a 10 m x 6 m patch.
    fn boxes() -> Boxes {
        let mut b = Boxes::default();
        let mut seed = 7u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        b.push([-0.05, 0.0], [10.0, 0.1], [5.0, 0.05], None);
        for _ in 0..40 {
            let (x, y, w, h) = (10.0 * next(), 6.0 * next(), 0.1 + next(), 0.1 + 0.5 * next());
            b.push([x, y], [x + w, y + h], [x + w / 2.0, y + h / 2.0], Some(0.5 * w.hypot(h)));
        }
        b
    }

    /// The cell holding `p` (clamped to the grid), as the grid numbers them.
    fn cell_of(g: &CellGrid, p: [f64; 2]) -> usize {
        let i = (((p[0] - g.x0) / g.size).floor().max(0.0) as usize).min(g.nx - 1);
        let j = (((p[1] - g.y0) / g.size).floor().max(0.0) as usize).min(g.ny - 1);
        j * g.nx + i
    }

    #[test]
    fn every_cell_lists_exactly_the_solids_whose_grown_box_overlaps_it() {
        let b = boxes();
        let g = CellGrid::build(&b, 1.0).unwrap();
        assert!(g.nx * g.ny >= 20 && g.nx * g.ny <= 2 * b.len(), "{} x {}", g.nx, g.ny);
        for j in 0..g.ny {
            for i in 0..g.nx {
                let (lo, hi) = g.cell_box(i, j);
                let listed = g.solids_in(j * g.nx + i);
                for k in 0..b.len() {
                    let overlaps = f64::from(b.lo_x[k]) - PAD <= hi[0]
                        && f64::from(b.hi_x[k]) + PAD >= lo[0]
                        && f64::from(b.lo_y[k]) - PAD <= hi[1]
                        && f64::from(b.hi_y[k]) + PAD >= lo[1];
                    // A box touching a cell's edge exactly may be listed by it or not.
                    let strictly = f64::from(b.lo_x[k]) - PAD < hi[0]
                        && f64::from(b.hi_x[k]) + PAD > lo[0]
                        && f64::from(b.lo_y[k]) - PAD < hi[1]
                        && f64::from(b.hi_y[k]) + PAD > lo[1];
                    let here = listed.contains(&(k as u32));
                    assert!(here || !strictly, "cell ({i}, {j}) misses solid {k}");
                    assert!(!here || overlaps, "cell ({i}, {j}) lists solid {k}, which lies outside it");
                }
            }
        }
        assert!(CellGrid::build(&Boxes::default(), 1.0).is_none());
    }

    #[test]
    fn a_ray_walks_every_cell_it_crosses_in_order() {
        let g = CellGrid::build(&boxes(), 1.0).unwrap();
        let mut walks = 0;
        let origins = [[0.3, 0.3], [5.0, 3.0], [-4.0, -2.0], [14.0, 9.0], [g.x0, g.y0], [g.x0 + g.size, 2.0]];
        for o in origins {
            for k in 0..720 {
                // Every half degree, the axes among them.
                let a = f64::from(k) * std::f64::consts::PI / 360.0;
                let d = [a.cos(), a.sin()];
                let d = [if d[0].abs() < 1e-12 { 0.0 } else { d[0] }, if d[1].abs() < 1e-12 { 0.0 } else { d[1] }];
                let end = 20.0;
                let mut visited: Vec<(usize, f64)> = Vec::new();
                g.walk(o, d, end, |cell, t_out| {
                    visited.push((cell, t_out));
                    true
                });
                let cells: Vec<usize> = visited.iter().map(|v| v.0).collect();
                let times: Vec<f64> = visited.iter().map(|v| v.1).collect();
                assert!(times.windows(2).all(|w| w[0] <= w[1]), "from {o:?} along {d:?}: {times:?}");
                // Every point of the ray within the grid lies in a visited cell.
                let (far_x, far_y) = (g.x0 + g.nx as f64 * g.size, g.y0 + g.ny as f64 * g.size);
                for s in 0..4000 {
                    let t = end * f64::from(s) / 4000.0;
                    let p = [o[0] + t * d[0], o[1] + t * d[1]];
                    if p[0] <= g.x0 || p[1] <= g.y0 || p[0] >= far_x || p[1] >= far_y {
                        continue;
                    }
                    let c = cell_of(&g, p);
                    assert!(
                        cells.contains(&c),
                        "from {o:?} along {d:?}: the point at {t} in cell {c} is missed ({cells:?})"
                    );
                }
                walks += usize::from(!visited.is_empty());
            }
        }
        assert!(walks > 2000, "{walks}");
    }

    #[test]
    fn a_walk_stops_when_asked() {
        let g = CellGrid::build(&boxes(), 1.0).unwrap();
        let mut n = 0;
        g.walk([0.2, 0.2], [1.0, 0.0], 20.0, |_, _| {
            n += 1;
            n < 2
        });
        assert_eq!(n, 2);
    }
}
