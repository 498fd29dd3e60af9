//! Stage's polygons (blocks) may be concave; the maze format's polygons are strictly convex.
//! A concave polygon is cut into triangles by ear clipping, which covers exactly its area.

use crate::geom::polygon_area;
use crate::maze::parts::is_strictly_convex;

/// The most points a polygon may have (ear clipping is quadratic in them).
pub const MAX_POLYGON_POINTS: usize = 1000;

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// The points without repeats and without vertices on the line through their neighbours.
fn simplified(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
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
        for i in 0..n {
            let (a, b, c) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
            if cross(a, b, c).abs() <= eps {
                pts.remove(i);
                changed = true;
                break;
            }
        }
    }
    pts
}

/// Convex pieces covering the polygon: itself when it is convex, else triangles. `None` for a
/// polygon with no area or one that crosses itself (no ear can be cut).
pub fn convex_pieces(points: &[[f64; 2]]) -> Option<Vec<Vec<[f64; 2]>>> {
    let mut pts = simplified(points);
    if pts.len() < 3 || polygon_area(&pts).abs() <= 0.0 {
        return None;
    }
    if is_strictly_convex(&pts) {
        return Some(vec![pts]);
    }
    if polygon_area(&pts) < 0.0 {
        pts.reverse();
    }
    let mut pieces = Vec::new();
    while pts.len() > 3 {
        let n = pts.len();
        let ear = (0..n).find(|&i| {
            let (a, b, c) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
            cross(a, b, c) > 0.0
                && (0..n).filter(|&j| j != i && j != (i + 1) % n && j != (i + n - 1) % n).all(|j| {
                    let p = pts[j];
                    !(cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0)
                })
        })?;
        let (a, b, c) = (pts[(ear + n - 1) % n], pts[ear], pts[(ear + 1) % n]);
        pieces.push(vec![a, b, c]);
        pts.remove(ear);
    }
    pieces.push(pts);
    pieces.retain(|t| is_strictly_convex(t));
    (!pieces.is_empty()).then_some(pieces)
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
