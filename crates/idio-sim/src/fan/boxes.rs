//! Boxes in f32 (the solids' and the grid cells') and their bounds seen from a fan's origin:
//! how near each can be and which bearings it spans, in one vectorised pass over every box,
//! from which the fan pass picks what to visit, in what order, over which rays.

/// Boxes and circles in f32, field by field, for the bounds pass (a loop the compiler
/// vectorises): the solids' and the cells' of [`super::cells::CellGrid`]. The fields are
/// padded to a multiple of [`LANES`] with boxes at infinity, which no fan lists, so the
/// vectorised loop needs no scalar remainder (each of which cost as much as eight boxes).
#[derive(Debug, Clone, Default)]
pub(super) struct Boxes {
    count: usize,
    pub(super) lo_x: Vec<f32>,
    pub(super) lo_y: Vec<f32>,
    pub(super) hi_x: Vec<f32>,
    pub(super) hi_y: Vec<f32>,
    centre_x: Vec<f32>,
    centre_y: Vec<f32>,
    /// The circle's radius plus the inside margin (infinite: no circle, see [`bound`]).
    radius: Vec<f32>,
}

/// The bounds pass's unit of work: its vectorised loop handles this many boxes at a time.
const LANES: usize = 16;

/// `v` in f32, rounded down (so an f32 box holds the f64 one).
fn round_down(v: f64) -> f32 {
    let f = v as f32;
    if f64::from(f) > v { f.next_down() } else { f }
}

/// `v` in f32, rounded up.
fn round_up(v: f64) -> f32 {
    let f = v as f32;
    if f64::from(f) < v { f.next_up() } else { f }
}

impl Boxes {
    /// The number of boxes (the fields hold padding beyond it).
    pub(super) fn len(&self) -> usize {
        self.count
    }

    /// A box rounded outward, its circle's centre and radius (`None`: no circle).
    pub(super) fn push(&mut self, lo: [f64; 2], hi: [f64; 2], centre: [f64; 2], radius: Option<f64>) {
        if self.count == self.lo_x.len() {
            // A box at infinity: no distance is within a fan's reach.
            let (inf, ninf) = (f32::INFINITY, f32::NEG_INFINITY);
            for (field, pad) in
                [(&mut self.lo_x, inf), (&mut self.lo_y, inf), (&mut self.hi_x, ninf), (&mut self.hi_y, ninf)]
            {
                field.resize(field.len() + LANES, pad);
            }
            for (field, pad) in [(&mut self.centre_x, 0.0), (&mut self.centre_y, 0.0), (&mut self.radius, inf)] {
                field.resize(field.len() + LANES, pad);
            }
        }
        let k = self.count;
        self.lo_x[k] = round_down(lo[0]);
        self.lo_y[k] = round_down(lo[1]);
        self.hi_x[k] = round_up(hi[0]);
        self.hi_y[k] = round_up(hi[1]);
        // The centre's own rounding (a few 1e-7 m) is far inside the margin.
        self.centre_x[k] = centre[0] as f32;
        self.centre_y[k] = centre[1] as f32;
        self.radius[k] = radius.map_or(f32::INFINITY, |r| round_up(r + INSIDE_MARGIN));
        self.count += 1;
    }
}

/// The origin closer than this to a solid's bounding box casts every ray against it (the
/// outline's bearings say nothing from inside).
pub(super) const INSIDE_MARGIN: f64 = 1e-3;

/// Every box's bound seen from a fan's origin (see [`bounds`]), field by field.
#[derive(Debug, Clone, Default)]
pub(super) struct Bounds {
    pub(super) near: Vec<f32>,
    lo: Vec<f32>,
    hi: Vec<f32>,
    single: Vec<bool>,
    pub(super) listed: Vec<bool>,
}

impl Bounds {
    #[inline]
    pub(super) fn get(&self, k: usize) -> Bound {
        Bound { near: self.near[k], lo: self.lo[k], hi: self.hi[k], single: self.single[k], listed: self.listed[k] }
    }
}

/// Where a fan is seen from, for the bounds (see [`bound`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct View {
    pub(super) o: (f32, f32),
    /// The fan's middle ray.
    pub(super) mid: (f32, f32),
    pub(super) half_span: f32,
    pub(super) single_half: f32,
    pub(super) reach2: f32,
    /// The bearings, relative to ray 0, within a ray of the fan.
    pub(super) window: (f32, f32),
}

/// A box's bound seen from a fan's origin (see [`bound`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Bound {
    /// No time of impact within the box can be below this: its distance, less a margin for
    /// f32 rounding and for the f32 directions' lengths.
    pub(super) near: f32,
    pub(super) lo: f32,
    pub(super) hi: f32,
    pub(super) single: bool,
    pub(super) listed: bool,
}

/// A box's bound seen from `v.o`: the floor under its times of impact, and the bearings
/// its circle spans relative to ray 0 of the fan, `lo` = -inf when the origin lies within
/// the circle or there is none. The circle's bearing is taken from the middle ray, so an
/// interval that fits within pi - span / 2 of it on either side has no copy a turn away
/// that could meet the fan (`single`). Listed: in range (the box within the longest ray)
/// and, with a single interval, with rays within it. In f32 and without branches, so the
/// pass over every box vectorises: each box's square roots and divisions would otherwise be
/// a long chain of dependent operations. The f32 rounding (a few 1e-6 rad and m) is far
/// inside the ray of widening and the millimetre margins the bounds are used with.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn bound(lo_x: f32, lo_y: f32, hi_x: f32, hi_y: f32, cx: f32, cy: f32, r: f32, v: View) -> Bound {
    let (ox, oy) = v.o;
    let (ux, uy) = v.mid;
    // `f32::max` as plain comparisons (no NaN here), which vectorise to one instruction.
    let max = |a: f32, b: f32| if a > b { a } else { b };
    let gx = max(max(lo_x - ox, ox - hi_x), 0.0);
    let gy = max(max(lo_y - oy, oy - hi_y), 0.0);
    let near2 = gx * gx + gy * gy;
    // The f32 box distance is within a few 1e-6 m of the f64 one: inside the margin.
    let d = (near2.sqrt() - 1e-3) * (1.0 - 1e-6);
    let (vx, vy) = (cx - ox, cy - oy);
    let c2 = vx * vx + vy * vy;
    // tan(asin(r / d)) bounds the circle's half-width from above.
    let half = r / max(c2 - r * r, f32::MIN_POSITIVE).sqrt();
    let centre = atan2_approx_f32(ux * vy - uy * vx, ux * vx + uy * vy) + v.half_span;
    let outside = c2 > r * r;
    let one = outside & (half <= v.single_half);
    let (a, b) = (centre - half, centre + half);
    Bound {
        near: if d > 0.0 { d } else { 0.0 },
        lo: if outside { a } else { f32::NEG_INFINITY },
        hi: b,
        single: one,
        listed: (near2 <= v.reach2) & (!one | ((b >= v.window.0) & (a <= v.window.1))),
    }
}

impl Boxes {
    /// Box `k`'s bound seen from `v.o`.
    pub(super) fn bound(&self, k: usize, v: &View) -> Bound {
        bound(
            self.lo_x[k],
            self.lo_y[k],
            self.hi_x[k],
            self.hi_y[k],
            self.centre_x[k],
            self.centre_y[k],
            self.radius[k],
            *v,
        )
    }
}

/// Every box's bound seen from `v.o`, into `out`: field by field, so the compiler
/// vectorises it.
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub(super) fn bounds(boxes: &Boxes, v: &View, out: &mut Bounds) {
    // The padding too: a multiple of the loop's width.
    let m = boxes.lo_x.len();
    let Bounds { near, lo, hi, single, listed } = out;
    near.resize(m, 0.0);
    lo.resize(m, 0.0);
    hi.resize(m, 0.0);
    single.resize(m, false);
    listed.resize(m, false);
    let (near, lo, hi) = (&mut near[..m], &mut lo[..m], &mut hi[..m]);
    let (single, listed) = (&mut single[..m], &mut listed[..m]);
    let (lo_x, lo_y, hi_x, hi_y) = (&boxes.lo_x[..m], &boxes.lo_y[..m], &boxes.hi_x[..m], &boxes.hi_y[..m]);
    let (cx, cy, radius) = (&boxes.centre_x[..m], &boxes.centre_y[..m], &boxes.radius[..m]);
    let v = *v;
    for i in 0..m {
        let b = bound(lo_x[i], lo_y[i], hi_x[i], hi_y[i], cx[i], cy[i], radius[i], v);
        near[i] = b.near;
        lo[i] = b.lo;
        hi[i] = b.hi;
        single[i] = b.single;
        listed[i] = b.listed;
    }
}

impl Boxes {
    /// Whether the ray from `o` along `d` (`inv` = 1 / `d`) meets box `k`, widened by a
    /// millimetre, within `max`: the slab test, conservative (a hit of the exact test lies
    /// inside the widened box). An axis the ray runs parallel to keeps the whole line when
    /// the origin lies within the slab, none otherwise.
    #[inline]
    pub(super) fn slab_meets(&self, k: usize, o: (f32, f32), d: (f32, f32), inv: (f32, f32), max: f32) -> bool {
        const WIDEN: f32 = 1e-3;
        let slab = |o: f32, d: f32, inv: f32, lo: f32, hi: f32| {
            if d != 0.0 {
                let (a, b) = ((lo - WIDEN - o) * inv, (hi + WIDEN - o) * inv);
                if a < b { (a, b) } else { (b, a) }
            } else if o >= lo - WIDEN && o <= hi + WIDEN {
                (f32::NEG_INFINITY, f32::INFINITY)
            } else {
                (f32::INFINITY, f32::NEG_INFINITY)
            }
        };
        let (ax, bx) = slab(o.0, d.0, inv.0, self.lo_x[k], self.hi_x[k]);
        let (ay, by) = slab(o.1, d.1, inv.1, self.lo_y[k], self.hi_y[k]);
        ax.max(ay).max(0.0) <= bx.min(by).min(max) * (1.0 + 1e-6) + WIDEN
    }
}

/// [`atan2_approx_f32`] on f64 arguments (the walls' corners): rounded to f32 on the way in,
/// which moves a bearing by a few 1e-7 rad.
#[inline]
pub(super) fn atan2_approx(y: f64, x: f64) -> f64 {
    f64::from(atan2_approx_f32(y as f32, x as f32))
}

/// atan2 within 3e-5 rad (a minimax polynomial on [0, 1] and the octant's symmetries),
/// without branches (the bounds pass is vectorised): only the ray ranges use it, and they
/// are widened by a whole ray.
#[inline]
fn atan2_approx_f32(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ax < ay { (ax, ay) } else { (ay, ax) };
    let a = if hi > 0.0 { lo / hi } else { 0.0 };
    let s = a * a;
    let r = ((((0.020_835_1 * s - 0.085_133) * s + 0.180_141) * s - 0.330_299_5) * s + 0.999_866) * a;
    let r = if ay > ax { FRAC_PI_2 - r } else { r };
    let r = if x < 0.0 { PI - r } else { r };
    if y < 0.0 { -r } else { r }
}

#[cfg(test)]
mod tests {
    use super::{atan2_approx, atan2_approx_f32};

    #[test]
    fn the_arctangent_is_within_its_bound_all_round() {
        let mut worst = 0.0f64;
        for k in 0..100_000 {
            let a = -std::f64::consts::PI + (k as f64 + 0.5) * std::f64::consts::TAU / 100_000.0;
            for r in [1e-3, 1.0, 7.5, 20.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2_approx(y, x) - y.atan2(x)).abs());
                worst = worst.max((f64::from(atan2_approx_f32(y as f32, x as f32)) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 3e-5, "{worst}");
        assert_eq!(atan2_approx(0.0, 0.0), 0.0);
    }
}
