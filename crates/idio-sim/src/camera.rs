//! The colour camera (Stage's ptz + blobfinder): a 60 deg, 8 m view that sees the cyan
//! door markers in line of sight. Like Stage's blobfinder it looks through image columns
//! (80 by default): a column sees a marker when its ray meets the marker before any wall
//! or obstacle; each run of such columns is one blob, reported with its bearing, apparent
//! width and range. The columns are cast as one fan with the fan kernel ([`crate::fan`]),
//! or ray by ray on parry's tree (its oracle): both see the same.

use idio_core::MarkerObservation;
use rapier2d::parry::query::Ray;
use rapier2d::prelude::QueryPipeline;

use crate::fan::{FanRays, FanScratch, RayCaster};
use crate::geom::{RobotPose, normalize_angle, vec2};
use crate::world::World;

/// Camera geometry.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CameraConfig {
    /// Mount position ahead of the centre of rotation, metres (the paper: "placed centrally").
    pub mount_x: f64,
    /// Horizontal field of view, radians.
    pub fov: f64,
    /// Maximum range, metres.
    pub range: f64,
    /// Image columns (Stage's blobfinder image is 80 x 60).
    pub columns: usize,
}

impl CameraConfig {
    /// Stage's ptz + blobfinder, set as `docs/model.md` lists.
    pub const DEFAULT: CameraConfig = CameraConfig { mount_x: 0.0, fov: 60f64.to_radians(), range: 8.0, columns: 80 };
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig::DEFAULT
    }
}

/// The camera and its column table.
#[derive(Debug, Clone)]
pub struct Camera {
    config: CameraConfig,
    /// Bearing of each column's centre, radians: column 0 is the leftmost.
    columns: Vec<f64>,
    /// The fan kernel's rays (the columns a marker spans, rightmost first, as the kernel
    /// wants bearings ascending) and scratch.
    dx: Vec<f32>,
    dy: Vec<f32>,
    best: Vec<f32>,
    /// Each of those columns' time of impact on the marker.
    marker: Vec<f32>,
    scratch: FanScratch,
}

impl Camera {
    /// A camera of `config`'s geometry, its columns' bearings computed once.
    pub fn new(config: CameraConfig) -> Camera {
        let n = config.columns.max(1);
        let w = config.fov / n as f64;
        let columns = (0..n).map(|j| config.fov / 2.0 - (j as f64 + 0.5) * w).collect();
        Camera {
            config,
            columns,
            // Room for every column: a marker spanning more than any before allocates nothing.
            dx: Vec::with_capacity(n),
            dy: Vec::with_capacity(n),
            best: Vec::with_capacity(n),
            marker: Vec::with_capacity(n),
            scratch: FanScratch::default(),
        }
    }

    /// The camera's geometry.
    pub fn config(&self) -> &CameraConfig {
        &self.config
    }

    /// Angular width of one column, radians.
    pub fn column_width(&self) -> f64 {
        self.config.fov / self.columns.len() as f64
    }

    /// Appends the blobs of every marker `shown` lets through to `out` (which it clears).
    pub fn observe(
        &mut self,
        world: &World,
        q: &QueryPipeline<'_>,
        pose: &RobotPose,
        shown: impl Fn(usize) -> bool,
        out: &mut Vec<MarkerObservation>,
        caster: RayCaster,
    ) {
        out.clear();
        let cam = pose.compose([self.config.mount_x, 0.0, 0.0]);
        let o = [cam.x, cam.y];
        let half_fov = self.config.fov / 2.0;
        let (hy, hx) = cam.theta.sin_cos();
        let (sin_half, cos_half) = half_fov.sin_cos();
        let w = self.column_width();
        for (k, m) in world.markers().iter().enumerate() {
            if !shown(k) {
                continue;
            }
            let (dx, dy) = (m.centre[0] - o[0], m.centre[1] - o[1]);
            let dist = dx.hypot(dy);
            let reach = m.half_size * std::f64::consts::SQRT_2;
            if dist - reach > self.config.range {
                continue;
            }
            // The camera inside the marker square (in the doorway): the blob fills the image.
            let (ms, mc) = m.heading.sin_cos();
            let (lx, ly) = (mc * -dx + ms * -dy, -ms * -dx + mc * -dy);
            if lx.abs() <= m.half_size && ly.abs() <= m.half_size {
                out.push(MarkerObservation { bearing: 0.0, width: self.config.fov, range: 0.0 });
                continue;
            }
            // Out of view whatever the columns: the square's circle lies wholly beyond an edge
            // of the field of view (its distance from the edge's line, on the outer side, is
            // more than its radius). Most markers end here, without the arctangents below.
            let (along, across) = (hx * dx + hy * dy, (hx * dy - hy * dx).abs());
            if across * cos_half - along * sin_half > reach * (1.0 + 1e-9) + 1e-9 {
                continue;
            }
            // Angular extent of the square seen from the camera, relative to the heading.
            let centre_dir = dy.atan2(dx);
            let centre_rel = normalize_angle(centre_dir - cam.theta);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
                let cx = m.centre[0] + m.half_size * (sx * mc - sy * ms);
                let cy = m.centre[1] + m.half_size * (sx * ms + sy * mc);
                let d = normalize_angle((cy - o[1]).atan2(cx - o[0]) - centre_dir);
                lo = lo.min(centre_rel + d);
                hi = hi.max(centre_rel + d);
            }
            let (lo, hi) = (lo.max(-half_fov), hi.min(half_fov));
            if lo > hi {
                continue;
            }
            // Columns whose centre bearing lies in [lo, hi]; bearings fall with the index.
            let n = self.columns.len();
            let first = ((half_fov - hi) / w - 0.5).ceil().max(0.0) as usize;
            let last = ((half_fov - lo) / w - 0.5).floor().min(n as f64 - 1.0);
            if last < first as f64 {
                continue;
            }
            let Some(collider) = world.marker_collider(k) else { continue };
            let last = last as usize;
            let dir = |j: usize| {
                let b = cam.theta + self.columns[j];
                [b.cos(), b.sin()]
            };
            if caster == RayCaster::Fan {
                // The columns' nearest solids at once: ray i is column `last - i`.
                self.dx.clear();
                self.dy.clear();
                for j in (first..=last).rev() {
                    let d = dir(j);
                    self.dx.push(d[0] as f32);
                    self.dy.push(d[1] as f32);
                }
                self.best.resize(self.dx.len(), f32::INFINITY);
                self.marker.resize(self.dx.len(), f32::INFINITY);
                let angle0 = cam.theta + self.columns[last];
                let rays = FanRays { origin: o, angle0, step: w, dx: &self.dx, dy: &self.dy };
                world.cast_fan_f32(&rays, self.config.range, &mut self.best, &mut self.scratch);
                world.cast_marker_f32(k, o, &self.dx, &self.dy, self.config.range, &mut self.marker);
            }
            let mut run: Option<(usize, usize, f64)> = None; // (first col, last col, range)
            for j in first..=last {
                let dir = match caster {
                    RayCaster::Fan => [f64::from(self.dx[last - j]), f64::from(self.dy[last - j])],
                    RayCaster::Parry => dir(j),
                };
                let hit = match caster {
                    RayCaster::Fan => Some(self.marker[last - j]).filter(|t| t.is_finite()),
                    RayCaster::Parry => {
                        let ray = Ray::new(vec2(o[0], o[1]), vec2(dir[0], dir[1]));
                        collider.shape().cast_ray(collider.position(), &ray, self.config.range as f32, true)
                    }
                };
                // Seen when no solid is nearer than the marker (the tree walk's reading
                // within the marker's distance is none, that is, the nearest solid's f32
                // time is not below it).
                let visible = hit.filter(|&t| match caster {
                    RayCaster::Fan => self.best[last - j] >= t,
                    RayCaster::Parry => world.cast_ray(q, o, dir, f64::from(t)).is_none(),
                });
                let visible = visible.map(f64::from);
                match (visible, run.as_mut()) {
                    (Some(t), Some(r)) if r.1 + 1 == j => {
                        r.1 = j;
                        r.2 = r.2.min(t);
                    }
                    (Some(t), _) => {
                        if let Some(r) = run.take() {
                            out.push(self.blob(r));
                        }
                        run = Some((j, j, t));
                    }
                    (None, _) => {
                        if let Some(r) = run.take() {
                            out.push(self.blob(r));
                        }
                    }
                }
            }
            if let Some(r) = run {
                out.push(self.blob(r));
            }
        }
    }

    fn blob(&self, (first, last, range): (usize, usize, f64)) -> MarkerObservation {
        MarkerObservation {
            bearing: 0.5 * (self.columns[first] + self.columns[last]),
            width: (last - first + 1) as f64 * self.column_width(),
            range,
        }
    }
}
