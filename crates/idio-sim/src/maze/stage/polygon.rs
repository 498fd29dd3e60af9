//! Stage's polygons (blocks) may be concave; the maze format's polygons are strictly convex.
//! A concave polygon is cut into triangles by ear clipping, which covers exactly its area.

use crate::geom::polygon_area;
use crate::maze::parts::is_strictly_convex;

/// The most points a polygon may have (ear clipping is quadratic in them).
pub const MAX_POLYGON_POINTS: usize = 1000;

/// Work past the budget of [`convex_pieces_within`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OverBudget;

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Counts `n` point tests into `work`, failing past `limit`.
fn spend(work: &mut u64, n: usize, limit: u64) -> Result<(), OverBudget> {
    *work = work.saturating_add(n as u64);
    if *work > limit { Err(OverBudget) } else { Ok(()) }
}

/// The points without repeats and without vertices on the line through their neighbours.
fn simplified(points: &[[f64; 2]], work: &mut u64, limit: u64) -> Result<Vec<[f64; 2]>, OverBudget> {
    let scale = points.iter().fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs())).max(1e-300);
    let eps = 1e-12 * scale * scale;
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(points.len());
    for &p in points {
        if pts.last() != Some(&p) {
            pts.push(p);
        }
    }
    while pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    let mut changed = true;
    while changed && pts.len() >= 3 {
        changed = false;
        let n = pts.len();
        spend(work, n, limit)?;
        for i in 0..n {
            let (a, b, c) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
            if cross(a, b, c).abs() <= eps {
                pts.remove(i);
                changed = true;
                break;
            }
        }
    }
    Ok(pts)
}

/// Convex pieces covering the polygon: itself when it is convex, else triangles. `None` for a
/// polygon with no area or one that crosses itself (no ear can be cut).
pub fn convex_pieces(points: &[[f64; 2]]) -> Option<Vec<Vec<[f64; 2]>>> {
    convex_pieces_within(points, &mut 0, u64::MAX).unwrap_or(None)
}

/// [`convex_pieces`], counting the point tests it makes into `work` (a concave polygon of `n`
/// points takes up to about `n^3`): [`OverBudget`] once `work` passes `limit`, so a world
/// whose polygons would take minutes to cut is refused instead.
pub fn convex_pieces_within(
    points: &[[f64; 2]],
    work: &mut u64,
    limit: u64,
) -> Result<Option<Vec<Vec<[f64; 2]>>>, OverBudget> {
    spend(work, points.len(), limit)?;
    let mut pts = simplified(points, work, limit)?;
    if pts.len() < 3 || polygon_area(&pts).abs() <= 0.0 {
        return Ok(None);
    }
    if is_strictly_convex(&pts) {
        return Ok(Some(vec![pts]));
    }
    if polygon_area(&pts) < 0.0 {
        pts.reverse();
    }
    let mut pieces = Vec::new();
    while pts.len() > 3 {
        let n = pts.len();
        let mut ear = None;
        for i in 0..n {
            let (a, b, c) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
            if cross(a, b, c) <= 0.0 {
                continue;
            }
            spend(work, n, limit)?;
            let empty = (0..n).filter(|&j| j != i && j != (i + 1) % n && j != (i + n - 1) % n).all(|j| {
                let p = pts[j];
                !(cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0)
            });
            if empty {
                ear = Some(i);
                break;
            }
        }
        let Some(ear) = ear else { return Ok(None) };
        let (a, b, c) = (pts[(ear + n - 1) % n], pts[ear], pts[(ear + 1) % n]);
        pieces.push(vec![a, b, c]);
        pts.remove(ear);
    }
    pieces.push(pts);
    pieces.retain(|t| is_strictly_convex(t));
    Ok((!pieces.is_empty()).then_some(pieces))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn an_l_shape_becomes_triangles_of_its_area() {
        let l = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]];
        let pieces = convex_pieces(&l).unwrap();
        let area: f64 = pieces.iter().map(|p| polygon_area(p).abs()).sum();
        assert!((area - 3.0).abs() < 1e-12, "{area}");
        assert!(pieces.iter().all(|p| is_strictly_convex(p)));
    }

    #[test]
    fn convex_stays_whole_and_collinear_points_go() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 2.0]];
        assert_eq!(convex_pieces(&sq).unwrap(), vec![vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]]);
        assert!(convex_pieces(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_none());
        // A bow tie crosses itself.
        assert!(convex_pieces(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]).is_none());
    }
}
