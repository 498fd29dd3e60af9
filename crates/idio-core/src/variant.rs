//! Named model variants: the reconstruction's open choices as explicit options
//! (`docs/model.md`, "Model variants and ablations"). Each default is the reading the model
//! documents; an alternative changes behaviour only when it is selected. [`VARIANTS`] is the
//! one list of them (names, values, defaults, why each alternative is plausible), read by
//! the Python binding and the `idiorust variants` command.

use alloc::string::ToString;

use crate::error::{Error, Names, check_range};

/// A closed set of named values, serialised (and so keyed) by its name.
macro_rules! choice {
    ($(#[$m:meta])* $ty:ident { $(#[$dm:meta])* $dvar:ident = $dtext:literal, $($(#[$vm:meta])* $var:ident = $text:literal),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
        pub enum $ty {
            $(#[$dm])* #[default] #[serde(rename = $dtext)] $dvar,
            $($(#[$vm])* #[serde(rename = $text)] $var),+
        }

        impl $ty {
            /// The accepted names, the default first.
            pub const NAMES: &'static [&'static str] = &[$dtext, $($text),+];

            /// The value's name, as runs and files spell it.
            pub const fn name(self) -> &'static str {
                match self {
                    $ty::$dvar => $dtext,
                    $($ty::$var => $text),+
                }
            }

            /// The value of a name (`None` for no accepted name).
            pub fn from_name(name: &str) -> Option<Self> {
                match name {
                    $dtext => Some($ty::$dvar),
                    $($text => Some($ty::$var),)+
                    _ => None,
                }
            }
        }
    };
}

choice!(
    /// Which antigens the sums of Eqs. (7) and (8) run over.
    IdiotypicSums {
        /// All L antigens, as printed.
        All = "all",
        /// The presenting antigens only.
        Presenting = "presenting",
    }
);

choice!(
    /// The total Eq. (13) rescales the concentrations to.
    ConcentrationTotal {
        /// N = 16 (every concentration starts at 1).
        N = "n",
        /// 1 (every concentration starts at 1/N).
        One = "one",
    }
);

choice!(
    /// Which antibodies compete with alpha (H_i = 1 in Eqs. 7-8).
    Competitors {
        /// Every antibody but alpha with S1 > 0.
        Positive = "positive",
        /// Those of them matching the dominant antigen d: P[i, d] is the largest entry of
        /// row i over the presenting antigens.
        Matching = "matching",
    }
);

choice!(
    /// A network term switched on or off (an ablation).
    Switch {
        /// The term as the model has it.
        On = "on",
        /// The term left out.
        Off = "off",
    }
);

choice!(
    /// How the network's argmaxes (alpha of Eq. 6, beta of Eq. 12) break ties.
    Ties {
        /// The lowest index.
        Lowest = "lowest",
        /// Uniformly among the tied antibodies, from the run's choice stream.
        Random = "random",
    }
);

choice!(
    /// How the variable turns of antibodies 11-13 set their angular speed toward a target
    /// bearing, always within `VARIABLE_TURN_CAP_DEG`.
    Steering {
        /// Face the target by the end of one control interval (bearing / interval).
        Interval = "interval",
        /// gain x bearing (`steer_gain`, 1/s).
        Proportional = "proportional",
        /// Always the cap, toward the target's side (bang-bang).
        Cap = "cap",
    }
);

choice!(
    /// What antibody 12's "away from Z_min" aims at.
    Away {
        /// Directly behind: theta_min + 180 deg.
        Behind = "behind",
        /// Abeam: the obstacle 90 deg to the side (theta_min -+ 90 deg).
        Abeam = "abeam",
    }
);

choice!(
    /// What counts as progress for the open-space RL rule (antigen 3 dominant), besides no
    /// obstacle or stall antigen afterwards.
    OpenSpaceRule {
        /// Forward displacement over the interval of at least the progress distance.
        Forward = "forward",
        /// Net progress: the action took the robot at least the progress distance farther
        /// from where it was `progress_k` intervals before the action.
        Progress = "progress",
        /// Net progress, and the action turned no faster than `turn_limit` deg/s.
        ProgressTurn = "progress_turn",
    }
);

choice!(
    /// What a run's sigma (Table 5's stalls) counts. A measurement, not behaviour: no
    /// controller reads it.
    StallCount {
        /// Stall episodes: maximal runs of consecutive iterations with antigen 5 or 6.
        Episodes = "episodes",
        /// Stalled iterations: every iteration with antigen 5 or 6.
        Iterations = "iterations",
        /// Contact onsets: maximal runs of consecutive intervals in which the robot touched a
        /// wall (a sub-step was blocked).
        Contacts = "contacts",
    }
);

/// The default exploration rate epsilon of I_D (none).
pub const DEFAULT_EPSILON: f64 = 0.0;
/// The default gain of proportional steering, 1/s: what facing the target in one default
/// control interval (0.5 s) asks for.
pub const DEFAULT_STEER_GAIN: f64 = 2.0;
/// The largest steering gain accepted, 1/s (the cap bounds the turn anyway).
pub const MAX_STEER_GAIN: f64 = 1e6;
/// The default look-back of the net-progress rules, control intervals.
pub const DEFAULT_PROGRESS_K: f64 = 4.0;
/// The longest look-back the controller keeps positions for, control intervals.
pub const MAX_PROGRESS_K: usize = 64;
/// The default turn-rate limit of `progress_turn`, deg/s: Table 2's sharpest fixed turn
/// while moving forward (35 deg/s), so only the spins and the variable turns near the cap
/// exceed it.
pub const DEFAULT_TURN_LIMIT_DEG: f64 = 35.0;

/// Every variant of a controller; `Variants::default()` is the documented model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Variants {
    /// Which antigens the sums of Eqs. (7) and (8) run over.
    pub idiotypic_sums: IdiotypicSums,
    /// The total Eq. (13) rescales the concentrations to.
    pub concentration_total: ConcentrationTotal,
    /// Which antibodies compete with alpha (H_i = 1 in Eqs. 7-8).
    pub competitors: Competitors,
    /// S3 of Eq. (8); off is the no-stimulation ablation.
    pub stimulation: Switch,
    /// The concentrations carried between iterations; off resets them every iteration
    /// (beta = argmax Sg), the no-memory ablation.
    pub memory: Switch,
    /// How the network's argmaxes (alpha, beta) break ties.
    pub ties: Ties,
    /// With this probability I_D executes a uniformly drawn antibody instead of beta.
    pub epsilon: f64,
    /// How the variable turns of antibodies 11-13 steer toward a target bearing.
    pub steering: Steering,
    /// The gain of proportional steering, 1/s.
    pub steer_gain: f64,
    /// What antibody 12's "away from Z_min" aims at.
    pub away: Away,
    /// What counts as progress for the open-space RL rule.
    pub open_space: OpenSpaceRule,
    /// The look-back of the net-progress rules, control intervals (an integer in [1, 64]).
    pub progress_k: f64,
    /// The turn-rate limit of `progress_turn`, deg/s.
    pub turn_limit: f64,
    /// What a run's sigma (its stalls) counts: a measurement no controller reads.
    pub stall_count: StallCount,
}

impl Default for Variants {
    fn default() -> Self {
        Variants::DEFAULT
    }
}

impl Variants {
    /// The documented model (every default).
    pub const DEFAULT: Variants = Variants {
        idiotypic_sums: IdiotypicSums::All,
        concentration_total: ConcentrationTotal::N,
        competitors: Competitors::Positive,
        stimulation: Switch::On,
        memory: Switch::On,
        ties: Ties::Lowest,
        epsilon: DEFAULT_EPSILON,
        steering: Steering::Interval,
        steer_gain: DEFAULT_STEER_GAIN,
        away: Away::Behind,
        open_space: OpenSpaceRule::Forward,
        progress_k: DEFAULT_PROGRESS_K,
        turn_limit: DEFAULT_TURN_LIMIT_DEG,
        stall_count: StallCount::Episodes,
    };

    /// epsilon is a probability; the steering gain is finite and not negative.
    pub fn validate(&self) -> Result<(), Error> {
        check_range("epsilon", self.epsilon, 0.0, 1.0, "must be in [0, 1] (a probability)")?;
        check_range("steer_gain", self.steer_gain, 0.0, MAX_STEER_GAIN, "must be in [0, 1e6] (1/s)")?;
        check_range("progress_k", self.progress_k, 1.0, MAX_PROGRESS_K as f64, "must be an integer in [1, 64]")?;
        if crate::math::fract(self.progress_k) != 0.0 {
            return Err(Error::InvalidParameter {
                name: "progress_k",
                value: self.progress_k,
                reason: "must be an integer in [1, 64]",
            });
        }
        check_range("turn_limit", self.turn_limit, 0.0, 1e3, "must be in [0, 1000] (deg/s)")
    }

    /// Sets the categorical variant `name` to `value`. `Ok(false)`: no categorical variant
    /// has that name; an unknown value is an error naming the variant and its values.
    pub fn set(&mut self, name: &str, value: &str) -> Result<bool, Error> {
        fn parse<T>(
            name: &'static str,
            value: &str,
            names: &'static [&'static str],
            f: fn(&str) -> Option<T>,
        ) -> Result<T, Error> {
            f(value).ok_or_else(|| Error::InvalidVariant { name, value: value.to_string(), accepted: Names(names) })
        }
        match name {
            "idiotypic_sums" => {
                self.idiotypic_sums = parse("idiotypic_sums", value, IdiotypicSums::NAMES, IdiotypicSums::from_name)?
            }
            "concentration_total" => {
                self.concentration_total =
                    parse("concentration_total", value, ConcentrationTotal::NAMES, ConcentrationTotal::from_name)?
            }
            "competitors" => {
                self.competitors = parse("competitors", value, Competitors::NAMES, Competitors::from_name)?
            }
            "stimulation" => self.stimulation = parse("stimulation", value, Switch::NAMES, Switch::from_name)?,
            "memory" => self.memory = parse("memory", value, Switch::NAMES, Switch::from_name)?,
            "ties" => self.ties = parse("ties", value, Ties::NAMES, Ties::from_name)?,
            "steering" => self.steering = parse("steering", value, Steering::NAMES, Steering::from_name)?,
            "away" => self.away = parse("away", value, Away::NAMES, Away::from_name)?,
            "open_space" => {
                self.open_space = parse("open_space", value, OpenSpaceRule::NAMES, OpenSpaceRule::from_name)?
            }
            "stall_count" => self.stall_count = parse("stall_count", value, StallCount::NAMES, StallCount::from_name)?,
            _ => return Ok(false),
        }
        Ok(true)
    }
}

/// One option of the model: its name, accepted values (the default first; empty for a
/// number), default, what it changes and, per alternative, why it is plausible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VariantInfo {
    /// The variant's name (a run parameter).
    pub name: &'static str,
    /// The accepted values, the default first (empty for a number).
    pub values: &'static [&'static str],
    /// The default, the documented model's.
    pub default: &'static str,
    /// What the variant changes.
    pub changes: &'static str,
    /// (alternative, why it is plausible).
    pub alternatives: &'static [(&'static str, &'static str)],
}

/// The RL scheme's names (the variant lives in `RlParams::scheme`).
pub const RL_SCHEME_NAMES: &[&str] = &["bounded", "fixed"];

/// Every variant, in the order `idiorust variants` lists them: the one list.
pub const VARIANTS: &[VariantInfo] = &[
    VariantInfo {
        name: "rl_scheme",
        values: RL_SCHEME_NAMES,
        default: "bounded",
        changes: "Eq. (14)'s score tau: +eta (1 - P) / -eta P, or +-rl_magnitude",
        alternatives: &[(
            "fixed",
            "the earlier paper's scheme may have added a constant reward or penalty; needs rl_magnitude, and P is unbounded above",
        )],
    },
    VariantInfo {
        name: "idiotypic_sums",
        values: IdiotypicSums::NAMES,
        default: "all",
        changes: "the antigens the sums of Eqs. (7)-(8) run over",
        alternatives: &[(
            "presenting",
            "Farmer's idiotope-paratope matching is between molecules present now; only the presenting antigens' entries may be meant",
        )],
    },
    VariantInfo {
        name: "concentration_total",
        values: ConcentrationTotal::NAMES,
        default: "n",
        changes: "the total of Eq. (13)'s normalised concentrations (and the start value, total / N each)",
        alternatives: &[(
            "one",
            "'normalise' usually means a total of 1; it shrinks C_i C_alpha in S2 and S3 against S1 by N^2",
        )],
    },
    VariantInfo {
        name: "competitors",
        values: Competitors::NAMES,
        default: "positive",
        changes: "the set H of antibodies suppressed and stimulated by alpha",
        alternatives: &[(
            "matching",
            "competitors may be only those that recognise the same antigen as alpha: P[i, d] largest in row i over the presenting antigens",
        )],
    },
    VariantInfo {
        name: "stimulation",
        values: Switch::NAMES,
        default: "on",
        changes: "S3 of Eq. (8) (off: S3 = 0, the no-stimulation ablation)",
        alternatives: &[("off", "an ablation: how much of I_D's difference from alpha comes from stimulation")],
    },
    VariantInfo {
        name: "memory",
        values: Switch::NAMES,
        default: "on",
        changes: "the concentrations carried between iterations (off: reset every iteration, so beta = argmax Sg)",
        alternatives: &[("off", "an ablation: whether the concentrations' memory matters, or Sg alone decides")],
    },
    VariantInfo {
        name: "ties",
        values: Ties::NAMES,
        default: "lowest",
        changes: "the tie-break of alpha (Eq. 6's argmax) and beta (Eq. 12)",
        alternatives: &[(
            "random",
            "the paper names no tie-break; the lowest index favours the low antibodies whenever values tie",
        )],
    },
    VariantInfo {
        name: "epsilon",
        values: &[],
        default: "0",
        changes: "with probability epsilon I_D executes a uniformly drawn antibody instead of beta (the run's choice stream)",
        alternatives: &[(
            "> 0",
            "a small exploration rate separates what the network's choice adds from mere deviation from alpha",
        )],
    },
    VariantInfo {
        name: "steering",
        values: Steering::NAMES,
        default: "interval",
        changes: "the angular speed of antibodies 11-13 toward their target, within the 90 deg/s cap",
        alternatives: &[
            (
                "proportional",
                "a P controller with a tunable gain (steer_gain, 1/s) is the usual reading of 'turn toward'",
            ),
            ("cap", "Table 2 gives only the cap: the antibodies may always turn at it toward the target"),
        ],
    },
    VariantInfo {
        name: "steer_gain",
        values: &[],
        default: "2",
        changes: "the gain of proportional steering, 1/s (only with steering = proportional)",
        alternatives: &[("any >= 0", "how hard 'turn toward' turns is not given")],
    },
    VariantInfo {
        name: "away",
        values: Away::NAMES,
        default: "behind",
        changes: "antibody 12's target: Z_min's bearing + 180 deg, or with the obstacle abeam (+-90 deg)",
        alternatives: &[(
            "abeam",
            "'wander away from Z_min' may mean turning until the obstacle is at the side, then wandering along it",
        )],
    },
    VariantInfo {
        name: "open_space",
        values: OpenSpaceRule::NAMES,
        default: "forward",
        changes: "the RL success rule in open space (antigen 3): forward displacement >= 0.25 m, or net progress away from where the robot was progress_k intervals before (progress_turn: and a turn rate <= turn_limit)",
        alternatives: &[
            (
                "progress",
                "forward displacement rewards wide circles; progress away from the recent past rewards only getting somewhere",
            ),
            ("progress_turn", "progress with a turn-rate limit also refuses the spins that reach it by chance"),
        ],
    },
    VariantInfo {
        name: "progress_k",
        values: &[],
        default: "4",
        changes: "the look-back of the net-progress rules, control intervals (an integer in [1, 64])",
        alternatives: &[("other k", "how far back 'progress' is measured from is not given")],
    },
    VariantInfo {
        name: "turn_limit",
        values: &[],
        default: "35",
        changes: "the turn-rate limit of open_space = progress_turn, deg/s",
        alternatives: &[("other limits", "how sharp a turn may still count as progress is not given")],
    },
    VariantInfo {
        name: "stall_count",
        values: StallCount::NAMES,
        default: "episodes",
        changes: "what a run's sigma counts: stall episodes (runs of iterations with antigen 5 or 6), stalled iterations, or contact onsets (runs of intervals touching a wall)",
        alternatives: &[
            ("iterations", "the paper's 'number of stalls' may count every stalled iteration"),
            ("contacts", "a stall may be the robot getting stuck against a wall, counted when it touches"),
        ],
    },
];

/// The network ablations and the setting of each (`docs/model.md`).
pub const ABLATIONS: &[(&str, &str, &str)] = &[
    ("no suppression", "k1=0", "S2 has no weight in Eq. (9)"),
    ("no stimulation", "stimulation=off", "S3 = 0"),
    ("no memory", "memory=off", "concentrations reset every iteration: beta = argmax Sg"),
    ("RL off", "eta=0", "the paratope never changes"),
];

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn the_default_is_the_documented_model_and_every_name_sets_and_reads_back() {
        assert_eq!(Variants::default(), Variants::DEFAULT);
        for info in VARIANTS {
            assert_eq!(info.values.first().copied().unwrap_or(info.default), info.default, "{}", info.name);
            if info.name == "rl_scheme" || info.values.is_empty() {
                continue;
            }
            for value in info.values {
                let mut v = Variants::default();
                assert!(v.set(info.name, value).unwrap(), "{}", info.name);
                let json = serde_json::to_value(v).unwrap();
                assert_eq!(json[info.name], *value);
                assert_eq!(v == Variants::default(), *value == info.default, "{}={value}", info.name);
            }
        }
    }

    #[test]
    fn unknown_values_name_the_variant_and_the_accepted_values() {
        let err = Variants::default().set("ties", "highest").unwrap_err();
        assert_eq!(err.to_string(), "variant ties = \"highest\" is unknown: expected one of lowest, random");
        assert!(!Variants::default().set("b", "1").unwrap());
        let mut v = Variants::DEFAULT;
        v.epsilon = 1.5;
        assert!(v.validate().unwrap_err().to_string().contains("epsilon"));
    }
}
