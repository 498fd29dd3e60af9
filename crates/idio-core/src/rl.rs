//! Reinforcement learning of the paratope (Eq. 14). The paper defers its scheme to an
//! earlier paper; this is the project's design (`docs/model.md`): success rules by the
//! dominant antigen at selection time, in one table, and a bounded score.

use crate::antibody::MAX_SPEED;
use crate::antigen::{self, AntigenSet, L, MarkerObservation, SensorSummary};
use crate::error::{Error, check_param};
use crate::variant::{OpenSpaceRule, Variants};

/// How big a reward or penalty is.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum RlScheme {
    /// tau = +eta (1 - P) on success, -eta P on failure: P stays inside (0, 1).
    Bounded {
        /// The learning rate eta, in [0, 1].
        eta: f64,
    },
    /// tau = +magnitude on success, -magnitude on failure. Unbounded above: a prototype's
    /// P grew past 100 and one antibody won every situation. Use with care.
    Fixed {
        /// The score's size, in [0, [`MAX_FIXED_MAGNITUDE`]].
        magnitude: f64,
    },
}

/// The largest score the fixed-magnitude scheme accepts.
pub const MAX_FIXED_MAGNITUDE: f64 = 1e3;

/// The warning every user of the fixed-magnitude scheme should see.
pub const FIXED_SCHEME_WARNING: &str = "the fixed-magnitude RL score has no upper bound: P can grow without limit \
     and one antibody win every situation (a prototype's P grew past 100); the bounded score is the default";

/// The default learning rate eta of the bounded scheme.
pub const DEFAULT_ETA: f64 = 0.1;
/// Open space counts as a success only with forward progress of at least this fraction
/// of the distance the fast antibodies (M/2) cover in one interval.
pub const OPEN_SPACE_PROGRESS_FRACTION: f64 = 0.5;

/// The RL settings of a controller.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RlParams {
    /// How big a reward or penalty is.
    pub scheme: RlScheme,
    /// See [`OPEN_SPACE_PROGRESS_FRACTION`].
    pub progress_fraction: f64,
}

impl Default for RlParams {
    fn default() -> Self {
        RlParams { scheme: RlScheme::Bounded { eta: DEFAULT_ETA }, progress_fraction: OPEN_SPACE_PROGRESS_FRACTION }
    }
}

impl RlParams {
    /// Checks the scheme's number and the progress fraction.
    pub fn validate(&self) -> Result<(), Error> {
        match self.scheme {
            RlScheme::Bounded { eta } => {
                check_param("eta", eta, true)?;
                if eta > 1.0 {
                    return Err(Error::InvalidParameter { name: "eta", value: eta, reason: "must be at most 1" });
                }
            }
            RlScheme::Fixed { magnitude } => {
                check_param("magnitude", magnitude, true)?;
                // Keeps P finite over any run (at most 1e8 intervals): P <= 1e3 x 1e8.
                if magnitude > MAX_FIXED_MAGNITUDE {
                    return Err(Error::InvalidParameter {
                        name: "magnitude",
                        value: magnitude,
                        reason: "must be at most 1000",
                    });
                }
            }
        }
        check_param("progress_fraction", self.progress_fraction, true)
    }

    /// Whether the scheme keeps P in [0, 1] (and so requires it there at the start).
    pub fn bounded(&self) -> bool {
        matches!(self.scheme, RlScheme::Bounded { .. })
    }

    /// The score tau for an action whose paratope entry is `p`.
    pub fn tau(&self, success: bool, p: f64) -> f64 {
        match (self.scheme, success) {
            (RlScheme::Bounded { eta }, true) => eta * (1.0 - p),
            (RlScheme::Bounded { eta }, false) => -eta * p,
            (RlScheme::Fixed { magnitude }, true) => magnitude,
            (RlScheme::Fixed { magnitude }, false) => -magnitude,
        }
    }
}

/// What counts as success after an action chosen under a dominant antigen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SuccessRule {
    /// 0/1/2: Z_min grew and no stall followed.
    ObjectNear,
    /// 3: forward progress of at least `progress_fraction * (M/2) * interval` and no
    /// obstacle or stall antigen afterwards (slow antibodies must not farm rewards).
    OpenSpace,
    /// 4: Z_av grew.
    Crowded,
    /// 5/6: the robot is no longer stalled.
    Stalled,
    /// 7: the marker is still seen and nearer or more central, or its door was passed.
    MarkerSeen,
}

/// The success rule of each dominant antigen: the one table of the project's RL rules.
pub const RL_RULES: [SuccessRule; L] = [
    SuccessRule::ObjectNear,
    SuccessRule::ObjectNear,
    SuccessRule::ObjectNear,
    SuccessRule::OpenSpace,
    SuccessRule::Crowded,
    SuccessRule::Stalled,
    SuccessRule::Stalled,
    SuccessRule::MarkerSeen,
];

/// What the controller remembers of the situation an action was chosen in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Selected {
    pub executed: u8,
    pub dominant: u8,
    pub was_alpha: bool,
    pub in_stall: bool,
    pub z_min: f64,
    pub z_av: f64,
    pub marker: Option<MarkerObservation>,
    pub doors_passed: u32,
    /// The position at selection, and where the robot was `progress_k` intervals before
    /// (the oldest position kept, early in a run).
    pub position: [f64; 2],
    pub origin: [f64; 2],
    /// The executed command's turn rate, rad/s (absolute).
    pub turn_rate: f64,
}

/// Whether the action taken in `before` succeeded, judged from the sensors after it.
pub(crate) fn judge(
    before: &Selected,
    after: &SensorSummary,
    after_antigens: AntigenSet,
    interval: f64,
    params: &RlParams,
    variants: &Variants,
) -> bool {
    let stalled_after = after_antigens.stalled();
    match RL_RULES[before.dominant as usize] {
        SuccessRule::ObjectNear => after.laser.z_min > before.z_min && !stalled_after,
        SuccessRule::OpenSpace => {
            let needed = params.progress_fraction * (MAX_SPEED / 2.0) * interval;
            let obstacle = [antigen::OBJECT_LEFT, antigen::OBJECT_CENTRE, antigen::OBJECT_RIGHT]
                .iter()
                .any(|&k| after_antigens.contains(k));
            let progressed = match variants.open_space {
                OpenSpaceRule::Forward => after.forward_displacement >= needed,
                OpenSpaceRule::Progress => net_progress(before, after) >= needed,
                OpenSpaceRule::ProgressTurn => {
                    net_progress(before, after) >= needed && before.turn_rate <= variants.turn_limit.to_radians()
                }
            };
            progressed && !obstacle && !stalled_after
        }
        SuccessRule::Crowded => after.laser.z_av > before.z_av,
        SuccessRule::Stalled => !stalled_after,
        SuccessRule::MarkerSeen => {
            if after.doors_passed > before.doors_passed {
                return true;
            }
            match (before.marker, after.largest_marker()) {
                (Some(b), Some(a)) => a.range < b.range || a.bearing.abs() < b.bearing.abs(),
                _ => false,
            }
        }
    }
}

/// How much farther from its look-back origin the action took the robot, metres.
fn net_progress(before: &Selected, after: &SensorSummary) -> f64 {
    let from = |p: [f64; 2]| crate::math::hypot(p[0] - before.origin[0], p[1] - before.origin[1]);
    from(after.position) - from(before.position)
}

/// The RL judgement of one action, as applied by Eq. (14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlOutcome {
    /// The antibody whose paratope entry was scored.
    pub antibody: u8,
    /// The dominant antigen at its selection.
    pub antigen: u8,
    /// Whether the action was judged a success.
    pub success: bool,
    /// The score tau applied.
    pub tau: f64,
    /// Whether the antibody was alpha when selected.
    pub was_alpha: bool,
    /// Whether the robot was stalled (antigen 5 or 6) when it was selected.
    pub in_stall: bool,
}

/// The RL rules as a judge of actions chosen by someone else (an agent stepping the robot
/// through an environment): the verdict the controller's Eq. (14) would learn from, with no
/// paratope to update. It keeps what [`Controller`](crate::Controller) keeps of the situation
/// an action was chosen in, the positions of the last iterations included (the net-progress
/// rules' look-back), so its verdicts are the controller's for the same sensors and actions.
#[derive(Debug, Clone)]
pub struct Critic {
    interval: f64,
    params: RlParams,
    variants: Variants,
    pending: Option<Selected>,
    trail: Trail,
}

/// The robot's positions at the last iterations, a ring: the net-progress rules' look-back,
/// kept the same way by the [`Controller`](crate::Controller) and the [`Critic`].
#[derive(Debug, Clone)]
pub struct Trail {
    positions: [[f64; 2]; crate::variant::MAX_PROGRESS_K + 1],
    steps: usize,
}

impl Trail {
    /// An empty trail, before the first iteration.
    pub const fn new() -> Trail {
        Trail { positions: [[0.0; 2]; crate::variant::MAX_PROGRESS_K + 1], steps: 0 }
    }

    /// Records this iteration's `position` and returns where the robot was `progress_k`
    /// iterations before (where it started, early in a run). `progress_k` is validated as an
    /// integer in [1, MAX_PROGRESS_K].
    pub fn record(&mut self, position: [f64; 2], progress_k: f64) -> [f64; 2] {
        let ring = self.positions.len();
        self.positions[self.steps % ring] = position;
        let back = (progress_k as usize).min(self.steps);
        let origin = self.positions[(self.steps - back) % ring];
        self.steps += 1;
        origin
    }

    /// Iterations recorded so far.
    pub const fn steps(&self) -> usize {
        self.steps
    }
}

impl Default for Trail {
    fn default() -> Self {
        Trail::new()
    }
}

impl Critic {
    /// A critic with nothing to judge; `interval` is the control interval, seconds.
    pub fn new(interval: f64, params: RlParams, variants: Variants) -> Critic {
        Critic { interval, params, variants, pending: None, trail: Trail::new() }
    }

    /// Forgets every action: the start of a new run.
    pub fn reset(&mut self) {
        self.pending = None;
        self.trail = Trail::new();
    }

    /// Notes the action `executed` (an antibody, or none for a bare motor command) whose
    /// command turns at `angular` rad/s, chosen on `summary` with the antigens `presenting`.
    pub fn chosen(&mut self, summary: &SensorSummary, presenting: AntigenSet, executed: Option<u8>, angular: f64) {
        let dominant = presenting.dominant().unwrap_or(antigen::OPEN_SPACE);
        let origin = self.trail.record(summary.position, self.variants.progress_k);
        self.pending = Some(Selected {
            executed: executed.unwrap_or(0),
            dominant,
            was_alpha: false,
            in_stall: presenting.stalled(),
            z_min: summary.laser.z_min,
            z_av: summary.laser.z_av,
            marker: summary.largest_marker(),
            doors_passed: summary.doors_passed,
            position: summary.position,
            origin,
            turn_rate: angular.abs(),
        });
    }

    /// The verdict on the pending action from the sensors after it (`presenting` their
    /// antigens): `Some(true)` a success, `Some(false)` a failure, `None` when no action is
    /// pending. The action is judged once.
    pub fn judge(&mut self, after: &SensorSummary, presenting: AntigenSet) -> Option<bool> {
        let before = self.pending.take()?;
        Some(judge(&before, after, presenting, self.interval, &self.params, &self.variants))
    }
}
