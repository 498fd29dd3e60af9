//! Antigens: the sensed situations of Table 1, their detection from a sensor summary, the
//! dominant antigen and the antigen array G of Eq. (3).

use alloc::{format, string::String, vec::Vec};

use crate::error::Error;

/// The number of antigens, L.
pub const L: usize = 8;

/// Z_min below this is an object near (antigens 0-2), metres.
pub const OBJECT_NEAR_DISTANCE: f64 = 0.55;
/// Z_av at or above this is open space (antigen 3), below it crowded (antigen 4), metres.
pub const ZAV_THRESHOLD: f64 = 0.45;
/// E_av below this while stalled is "blocked behind" (antigen 6), metres.
pub const BLOCKED_BEHIND_DISTANCE: f64 = 0.35;
/// Half-width of the laser's centre sectors 3-4 (degrees). Table 1 prints the centre as
/// -29..29, so a reading at exactly +-30 deg belongs to the outer sector.
pub const CENTRE_HALF_WIDTH_DEG: f64 = 30.0;
/// Width of each of the six laser sectors (degrees).
pub const SECTOR_WIDTH_DEG: f64 = 30.0;

/// One row of Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AntigenInfo {
    /// The antigen's index, 0-7 (Table 1's number).
    pub index: u8,
    /// Table 1's name of the situation.
    pub name: &'static str,
    /// 0 is the least urgent, 5 the most.
    pub priority: u8,
    /// The sensor condition under which it presents, in words.
    pub condition: &'static str,
}

/// Table 1. Sectors use the robot frame (y left): "left" is positive bearings, see
/// `docs/model.md` on the paper's mirrored angle labels.
#[rustfmt::skip]
pub const ANTIGENS: [AntigenInfo; L] = [
    AntigenInfo { index: 0, name: "Object left", priority: 2, condition: "Z_min < 0.55 m and R_min = 1 or 2 (+30..+90 deg)" },
    AntigenInfo { index: 1, name: "Object centre", priority: 2, condition: "Z_min < 0.55 m and R_min = 3 or 4 (-30..+30 deg, exclusive)" },
    AntigenInfo { index: 2, name: "Object right", priority: 2, condition: "Z_min < 0.55 m and R_min = 5 or 6 (-90..-30 deg)" },
    AntigenInfo { index: 3, name: "Z_av >= threshold", priority: 0, condition: "Z_av >= 0.45 m" },
    AntigenInfo { index: 4, name: "Z_av < threshold", priority: 3, condition: "Z_av < 0.45 m" },
    AntigenInfo { index: 5, name: "Robot stalled", priority: 4, condition: "distance travelled = 0" },
    AntigenInfo { index: 6, name: "Robot blocked behind", priority: 5, condition: "distance travelled = 0 and E_av < 0.35 m" },
    AntigenInfo { index: 7, name: "Door marker seen", priority: 1, condition: "a cyan marker is seen by the camera" },
];

/// Antigen 0: an object near on the left.
pub const OBJECT_LEFT: u8 = 0;
/// Antigen 1: an object near in the centre.
pub const OBJECT_CENTRE: u8 = 1;
/// Antigen 2: an object near on the right.
pub const OBJECT_RIGHT: u8 = 2;
/// Antigen 3: open space (Z_av at least the threshold).
pub const OPEN_SPACE: u8 = 3;
/// Antigen 4: crowded (Z_av below the threshold).
pub const CROWDED: u8 = 4;
/// Antigen 5: stalled ("distance travelled = 0").
pub const STALLED: u8 = 5;
/// Antigen 6: stalled and blocked behind (by the rear sonars).
pub const BLOCKED_BEHIND: u8 = 6;
/// Antigen 7: a door marker is seen.
pub const MARKER_SEEN: u8 = 7;

/// A set of presenting antigens, one bit each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct AntigenSet(u8);

impl AntigenSet {
    /// No antigen.
    pub const EMPTY: AntigenSet = AntigenSet(0);

    /// A set from its bit pattern (bit k = antigen k).
    pub const fn from_bits(bits: u8) -> Self {
        AntigenSet(bits)
    }

    /// A set from antigen indices; each must be in 0..8 and appear once.
    pub fn from_indices<I: IntoIterator<Item = i64>>(indices: I) -> Result<Self, Error> {
        let mut set = AntigenSet::EMPTY;
        for index in indices {
            if !(0..L as i64).contains(&index) {
                return Err(Error::InvalidAntigen { index, reason: "must be in 0..=7" });
            }
            if set.contains(index as u8) {
                return Err(Error::InvalidAntigen { index, reason: "appears more than once" });
            }
            set.insert(index as u8);
        }
        Ok(set)
    }

    /// The set as a bit mask: bit `i` for antigen `i`.
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// Adds an antigen known to be in range (the detection's own constants).
    pub(crate) fn insert(&mut self, antigen: u8) {
        debug_assert!((antigen as usize) < L);
        self.0 |= 1 << (antigen & 7);
    }

    /// Whether antigen `antigen` presents (false outside 0..8).
    pub const fn contains(self, antigen: u8) -> bool {
        antigen < L as u8 && self.0 & (1 << antigen) != 0
    }

    /// Whether no antigen presents.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The number of presenting antigens.
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// The presenting antigens in ascending order.
    pub fn iter(self) -> impl Iterator<Item = u8> {
        (0..L as u8).filter(move |&k| self.contains(k))
    }

    /// The presenting antigen of highest priority (Table 1), ties to the lowest index;
    /// `None` when the set is empty.
    pub fn dominant(self) -> Option<u8> {
        let mut best: Option<u8> = None;
        for k in self.iter() {
            match best {
                Some(b) if ANTIGENS[b as usize].priority >= ANTIGENS[k as usize].priority => {}
                _ => best = Some(k),
            }
        }
        best
    }

    /// Whether either stall antigen (5 or 6) presents.
    pub const fn stalled(self) -> bool {
        self.contains(STALLED) || self.contains(BLOCKED_BEHIND)
    }
}

/// The laser metrics of Section 3, in the robot frame (bearings in radians, left positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserSummary {
    /// Z_min: the smallest laser reading, metres.
    pub z_min: f64,
    /// Bearing of the minimum reading; its sector is R_min.
    pub z_min_bearing: f64,
    /// Z_av: the mean laser reading, metres.
    pub z_av: f64,
    /// Z_max: the largest laser reading, metres.
    pub z_max: f64,
    /// Bearing antibody 11 turns toward: the centre of the widest run of maximal readings,
    /// ties to the run nearest straight ahead.
    pub z_max_bearing: f64,
}

impl LaserSummary {
    /// The metrics of one scan; `ranges[k]` is read at `bearings[k]`, bearings ascending.
    pub fn from_scan(ranges: &[f64], bearings: &[f64]) -> Result<Self, Error> {
        if ranges.len() != bearings.len() || ranges.is_empty() {
            return Err(Error::Shape {
                source_name: "laser scan".into(),
                expected: "as many bearings as ranges, at least one".into(),
                found: format!("{} ranges and {} bearings", ranges.len(), bearings.len()),
            });
        }
        // One pass gathers the minimum (its first index), the maximum and the sum in reading
        // order. The readings are valid when the sums are finite and the minimum is not
        // negative (a NaN or an infinity makes its sum non-finite), so the reading-by-reading
        // check runs only to name the first bad one.
        let (mut z_min, mut i_min, mut z_max) = (f64::INFINITY, 0, f64::NEG_INFINITY);
        let (mut sum, mut bearing_sum) = (0.0, 0.0);
        for (k, (&r, &b)) in ranges.iter().zip(bearings).enumerate() {
            if r < z_min {
                z_min = r;
                i_min = k;
            }
            if r > z_max {
                z_max = r;
            }
            sum += r;
            bearing_sum += b;
        }
        if !(sum.is_finite() && bearing_sum.is_finite() && z_min >= 0.0) {
            for (k, (&r, &b)) in ranges.iter().zip(bearings).enumerate() {
                check_reading(|| format!("laser range [{k}]"), r, true)?;
                check_reading(|| format!("laser bearing [{k}]"), b, false)?;
            }
        }
        // Widest run of maximal readings; equal widths go to the run centred nearest 0.
        let (mut best_len, mut best_centre) = (0usize, 0.0f64);
        let mut k = 0;
        while k < ranges.len() {
            if ranges[k] == z_max {
                let start = k;
                while k < ranges.len() && ranges[k] == z_max {
                    k += 1;
                }
                let len = k - start;
                let centre = 0.5 * (bearings[start] + bearings[k - 1]);
                if len > best_len || (len == best_len && centre.abs() < best_centre.abs()) {
                    best_len = len;
                    best_centre = centre;
                }
            } else {
                k += 1;
            }
        }
        Ok(LaserSummary {
            z_min,
            z_min_bearing: bearings[i_min],
            z_av: sum / ranges.len() as f64,
            z_max,
            z_max_bearing: best_centre,
        })
    }

    /// R_min: the laser sector (1-6) of the minimum reading.
    pub fn r_min(&self) -> u8 {
        sector(self.z_min_bearing)
    }
}

/// The laser sector (1-6) of a bearing in radians: 1-2 left (+90..+30 deg), 3-4 centre,
/// 5-6 right; exactly +-30 deg is outer.
pub fn sector(bearing: f64) -> u8 {
    // Compared in radians so a bearing given as `deg.to_radians()` lands where `deg` says.
    let inner = CENTRE_HALF_WIDTH_DEG.to_radians();
    let outer = (CENTRE_HALF_WIDTH_DEG + SECTOR_WIDTH_DEG).to_radians();
    if bearing >= inner {
        if bearing >= outer { 1 } else { 2 }
    } else if bearing <= -inner {
        if bearing <= -outer { 6 } else { 5 }
    } else if bearing >= 0.0 {
        3
    } else {
        4
    }
}

/// One cyan marker seen by the camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerObservation {
    /// Bearing of the blob's centre, radians, left positive.
    pub bearing: f64,
    /// Apparent angular width, radians.
    pub width: f64,
    /// Range to the marker, metres.
    pub range: f64,
}

/// What the controller needs from the robot each control iteration: a plain summary any
/// Rust robot can fill in.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSummary {
    /// The laser metrics of this iteration's scan.
    pub laser: LaserSummary,
    /// Mean of the eight rear sonar readings, metres.
    pub e_av: f64,
    /// Displacement of the centre of rotation over the last control interval, metres.
    pub distance_travelled: f64,
    /// That displacement projected on the heading at the interval's start, metres.
    pub forward_displacement: f64,
    /// The visible markers (the Vec is meant to be reused between iterations).
    pub markers: Vec<MarkerObservation>,
    /// Doors passed so far in the course.
    pub doors_passed: u32,
    /// The centre of rotation's position (x, y) in any fixed frame (odometry or the world),
    /// metres: only differences are used, by the net-progress RL rules.
    pub position: [f64; 2],
}

impl SensorSummary {
    /// Checks every value is finite and distances are non-negative.
    pub fn validate(&self) -> Result<(), Error> {
        let l = &self.laser;
        check_reading(|| "laser.z_min".into(), l.z_min, true)?;
        check_reading(|| "laser.z_min_bearing".into(), l.z_min_bearing, false)?;
        check_reading(|| "laser.z_av".into(), l.z_av, true)?;
        check_reading(|| "laser.z_max".into(), l.z_max, true)?;
        check_reading(|| "laser.z_max_bearing".into(), l.z_max_bearing, false)?;
        check_reading(|| "e_av".into(), self.e_av, true)?;
        check_reading(|| "distance_travelled".into(), self.distance_travelled, true)?;
        check_reading(|| "forward_displacement".into(), self.forward_displacement, false)?;
        check_reading(|| "position[0]".into(), self.position[0], false)?;
        check_reading(|| "position[1]".into(), self.position[1], false)?;
        for (k, m) in self.markers.iter().enumerate() {
            check_reading(|| format!("markers[{k}].bearing"), m.bearing, false)?;
            check_reading(|| format!("markers[{k}].width"), m.width, true)?;
            check_reading(|| format!("markers[{k}].range"), m.range, true)?;
        }
        Ok(())
    }

    /// The largest visible marker (widest apparent width, ties to the first).
    pub fn largest_marker(&self) -> Option<MarkerObservation> {
        self.markers.iter().copied().fold(None, |best, m| match best {
            Some(b) if b.width >= m.width => Some(b),
            _ => Some(m),
        })
    }
}

fn check_reading(field: impl FnOnce() -> String, value: f64, non_negative: bool) -> Result<(), Error> {
    if !value.is_finite() {
        return Err(Error::InvalidSensor { field: field(), value, reason: "must be finite" });
    }
    if non_negative && value < 0.0 {
        return Err(Error::InvalidSensor { field: field(), value, reason: "must not be negative" });
    }
    Ok(())
}

/// The presenting antigens of one iteration (Table 1 with the project's rules: exactly one
/// of 3/4, at most one of 0/1/2 by R_min, 6 implies 5, 7 when a marker is seen).
/// `stalled` is "distance travelled = 0" as the controller judged it.
pub fn detect(summary: &SensorSummary, stalled: bool) -> AntigenSet {
    let mut set = AntigenSet::EMPTY;
    let laser = &summary.laser;
    if laser.z_min < OBJECT_NEAR_DISTANCE {
        set.insert(match laser.r_min() {
            1 | 2 => OBJECT_LEFT,
            3 | 4 => OBJECT_CENTRE,
            _ => OBJECT_RIGHT,
        });
    }
    set.insert(if laser.z_av >= ZAV_THRESHOLD { OPEN_SPACE } else { CROWDED });
    if stalled {
        set.insert(STALLED);
        if summary.e_av < BLOCKED_BEHIND_DISTANCE {
            set.insert(BLOCKED_BEHIND);
        }
    }
    if !summary.markers.is_empty() {
        set.insert(MARKER_SEEN);
    }
    set
}
