//! The run parameters: every keyword a run takes besides its maze, system, paratope and seed,
//! listed once ([`RUN_PARAMETERS`]) with its kind, default, unit, range and a one-line doc.
//!
//! The list lives here, not in idio-core, because it is the list of a *run*: the controller's
//! parameters (the network's, RL's, the selection rules', the variants') and the world's
//! (the simulator's), in the one order the bindings take them, with `interval` and
//! `stall_epsilon` read by both sides. Each entry's default is the owning crate's constant
//! (`NetworkParams::PAPER`, `SimParams::DEFAULT`, `Variants::DEFAULT`, ...), so no value is
//! written twice. The ranges are descriptions for people (help texts, docs); the rules
//! themselves are the crates' `validate` functions, and the Python tests check that each
//! range stated here is the one they apply.

use idio_core::memory::{MAX_WEIGHT, MemoryRule};
use idio_core::network::MAX_PARAM_MAGNITUDE;
use idio_core::rl::{DEFAULT_ETA, MAX_FIXED_MAGNITUDE};
use idio_core::variant::{
    Away, Competitors, ConcentrationTotal, IdiotypicSums, MAX_PROGRESS_K, MAX_STEER_GAIN, OpenSpaceRule,
    RL_SCHEME_NAMES, StallCount, Steering, Switch, Ties,
};
use idio_core::{NetworkParams, System, Variants};

use crate::sim::SimParams;

/// One end of a number's range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// The value itself is accepted.
    Closed(f64),
    /// The value itself is refused (an infinite end is always open: numbers are finite).
    Open(f64),
}

impl End {
    /// The end's number, open or closed.
    pub const fn value(self) -> f64 {
        match self {
            End::Closed(v) | End::Open(v) => v,
        }
    }

    /// Whether the end itself is refused.
    pub const fn is_open(self) -> bool {
        matches!(self, End::Open(_))
    }
}

/// What values a parameter takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A real number from `low` to `high`; `integer`: only whole numbers.
    Number {
        /// The lower end.
        low: End,
        /// The upper end.
        high: End,
        /// Whether only whole numbers are accepted.
        integer: bool,
    },
    /// True or false.
    Flag,
    /// One of these names.
    Choice(&'static [&'static str]),
}

/// A parameter's value when it is not given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DefaultValue {
    /// A number's default.
    Number(f64),
    /// A flag's default.
    Flag(bool),
    /// A choice's default name.
    Choice(&'static str),
    /// No one value: what decides it.
    Depends(&'static str),
}

/// Which part of a run reads a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reader {
    /// One step of the idiotypic network (Eqs. 6-13), so the controller too.
    Network,
    /// The controller (RL, the selection rules, the behaviours).
    Controller,
    /// The controller and the simulator: the same setting on both sides.
    Both,
    /// The simulator only.
    Simulator,
    /// The episode's summary only: a measurement no controller or simulator reads.
    Episode,
}

impl Reader {
    /// Whether the idiotypic network reads it.
    pub const fn network(self) -> bool {
        matches!(self, Reader::Network)
    }

    /// Whether the controller reads it (the network's parameters included).
    pub const fn controller(self) -> bool {
        matches!(self, Reader::Network | Reader::Controller | Reader::Both)
    }

    /// Whether the simulator reads it.
    pub const fn simulator(self) -> bool {
        matches!(self, Reader::Both | Reader::Simulator)
    }

    /// The reader's name, as the Python binding's `RunParameter.reads` carries it.
    pub const fn name(self) -> &'static str {
        match self {
            Reader::Network => "network",
            Reader::Controller => "controller",
            Reader::Both => "both",
            Reader::Simulator => "simulator",
            Reader::Episode => "episode",
        }
    }
}

/// One run parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunParameter {
    /// The keyword, as the bindings and the command line take it.
    pub name: &'static str,
    /// What values it takes.
    pub kind: Kind,
    /// Its value when it is not given.
    pub default: DefaultValue,
    /// The unit of a number ("" for none).
    pub unit: &'static str,
    /// Which part of a run reads it.
    pub reads: Reader,
    /// The systems that take it (any other refuses it); empty: every system.
    pub systems: &'static [System],
    /// What it sets, in one line.
    pub doc: &'static str,
}

impl RunParameter {
    /// The range in words: `[0, 1]`, `(0, inf)`, `an integer in [1, 64]`, `true or false`,
    /// `one of a, b`.
    pub fn range_text(&self) -> String {
        match self.kind {
            Kind::Number { low, high, integer } => {
                // 1e9 reads better than 1000000000.
                let number = |v: f64| match v {
                    v if v.is_infinite() => "inf".to_string(),
                    v if v.abs() >= 1e5 => format!("{v:e}"),
                    v => format!("{v}"),
                };
                let text = format!(
                    "{}{}, {}{}",
                    if low.is_open() { "(" } else { "[" },
                    number(low.value()),
                    number(high.value()),
                    if high.is_open() { ")" } else { "]" },
                );
                if integer { format!("an integer in {text}") } else { text }
            }
            Kind::Flag => "true or false".into(),
            Kind::Choice(names) => format!("one of {}", names.join(", ")),
        }
    }
}

const fn number(low: End, high: End) -> Kind {
    Kind::Number { low, high, integer: false }
}

/// The systems with a stall mu rate: R7-R9's Table 4 rules and RM's.
const STALL_RULES: &[System] = &[System::R7, System::R8, System::R9, System::Rm];
const RM: &[System] = &[System::Rm];

const INF: End = End::Open(f64::INFINITY);
const ZERO: End = End::Closed(0.0);
const ONE: End = End::Closed(1.0);
const PERCENT: End = End::Closed(100.0);

/// Every run parameter, in the order the bindings take them (`RunSpec`'s keywords).
pub const RUN_PARAMETERS: &[RunParameter] = &[
    RunParameter {
        name: "b",
        kind: number(ZERO, End::Closed(MAX_PARAM_MAGNITUDE)),
        default: DefaultValue::Number(NetworkParams::PAPER.b),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "rate constant b of the concentrations' change (Eq. 11); only I_D has a network",
    },
    RunParameter {
        name: "k1",
        kind: number(ZERO, End::Closed(MAX_PARAM_MAGNITUDE)),
        default: DefaultValue::Number(NetworkParams::PAPER.k1),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "weight k1 of the suppression S2 against the stimulation (Eq. 9)",
    },
    RunParameter {
        name: "k2",
        kind: number(ZERO, ONE),
        default: DefaultValue::Number(NetworkParams::PAPER.k2),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "natural death rate k2 of the antibodies' concentrations (Eq. 11)",
    },
    RunParameter {
        name: "eta",
        kind: number(ZERO, ONE),
        default: DefaultValue::Number(DEFAULT_ETA),
        unit: "",
        reads: Reader::Controller,
        systems: &[],
        doc: "learning rate of the bounded RL score (Eq. 14): +eta (1 - P) on success, -eta P on failure",
    },
    RunParameter {
        name: "rl_magnitude",
        kind: number(ZERO, End::Closed(MAX_FIXED_MAGNITUDE)),
        default: DefaultValue::Depends("none: the bounded score with eta"),
        unit: "",
        reads: Reader::Controller,
        systems: &[],
        doc: "size of the fixed RL score +-rl_magnitude, in place of the bounded one (P is then unbounded)",
    },
    RunParameter {
        name: "mu_stall",
        kind: number(ZERO, PERCENT),
        default: DefaultValue::Depends("the system's: Table 4's for R7-R9, I_D's measured rate for RM"),
        unit: "percent",
        reads: Reader::Controller,
        systems: STALL_RULES,
        doc: "chance of not executing alpha in the stall condition",
    },
    RunParameter {
        name: "mu_free",
        kind: number(ZERO, PERCENT),
        default: DefaultValue::Depends("the system's: Table 4's for R7-R9, I_D's measured rate for RM"),
        unit: "percent",
        reads: Reader::Controller,
        systems: STALL_RULES,
        doc: "chance of not executing alpha outside the stall condition",
    },
    RunParameter {
        name: "memory_decay",
        kind: number(ZERO, ONE),
        default: DefaultValue::Number(MemoryRule::DEFAULT.decay),
        unit: "",
        reads: Reader::Controller,
        systems: RM,
        doc: "share of RM's usage memory kept per iteration",
    },
    RunParameter {
        name: "memory_weight",
        kind: number(ZERO, End::Closed(MAX_WEIGHT)),
        default: DefaultValue::Number(MemoryRule::DEFAULT.memory_weight),
        unit: "",
        reads: Reader::Controller,
        systems: RM,
        doc: "weight of the usage memory in RM's draw of the alternative",
    },
    RunParameter {
        name: "match_weight",
        kind: number(ZERO, End::Closed(MAX_WEIGHT)),
        default: DefaultValue::Number(MemoryRule::DEFAULT.match_weight),
        unit: "",
        reads: Reader::Controller,
        systems: RM,
        doc: "weight of the strength of match S1 in RM's draw of the alternative",
    },
    RunParameter {
        name: "similarity_weight",
        kind: number(ZERO, End::Closed(MAX_WEIGHT)),
        default: DefaultValue::Number(MemoryRule::DEFAULT.similarity_weight),
        unit: "",
        reads: Reader::Controller,
        systems: RM,
        doc: "weight of the similarity to alpha's motor command in RM's draw",
    },
    RunParameter {
        name: "interval",
        kind: number(End::Open(0.0), INF),
        default: DefaultValue::Number(SimParams::DEFAULT.interval),
        unit: "s",
        reads: Reader::Both,
        systems: &[],
        doc: "control interval: the controller decides once per interval",
    },
    RunParameter {
        name: "substep",
        kind: number(End::Open(0.0), INF),
        default: DefaultValue::Number(SimParams::DEFAULT.substep),
        unit: "s",
        reads: Reader::Simulator,
        systems: &[],
        doc: "longest physics sub-step; each interval is cut into equal sub-steps",
    },
    RunParameter {
        name: "t_max",
        kind: number(End::Open(0.0), INF),
        default: DefaultValue::Number(SimParams::DEFAULT.t_max),
        unit: "s",
        reads: Reader::Simulator,
        systems: &[],
        doc: "timeout: an incomplete run ends here with T = t_max",
    },
    RunParameter {
        name: "laser_noise",
        kind: number(ZERO, INF),
        default: DefaultValue::Number(SimParams::DEFAULT.laser_noise),
        unit: "m",
        reads: Reader::Simulator,
        systems: &[],
        doc: "Gaussian sigma of the laser's range noise (0 turns it off)",
    },
    RunParameter {
        name: "sonar_noise",
        kind: number(ZERO, INF),
        default: DefaultValue::Number(SimParams::DEFAULT.sonar_noise),
        unit: "m",
        reads: Reader::Simulator,
        systems: &[],
        doc: "Gaussian sigma of the sonars' range noise (0 turns it off)",
    },
    RunParameter {
        name: "pose_jitter_xy",
        kind: number(ZERO, INF),
        default: DefaultValue::Number(SimParams::DEFAULT.pose_jitter_xy),
        unit: "m",
        reads: Reader::Simulator,
        systems: &[],
        doc: "uniform +- jitter of the start position in x and in y",
    },
    RunParameter {
        name: "pose_jitter_theta",
        kind: number(ZERO, INF),
        default: DefaultValue::Number(SimParams::DEFAULT.pose_jitter_theta),
        unit: "rad",
        reads: Reader::Simulator,
        systems: &[],
        doc: "uniform +- jitter of the start heading",
    },
    RunParameter {
        name: "stall_epsilon",
        kind: number(ZERO, INF),
        default: DefaultValue::Number(SimParams::DEFAULT.stall_epsilon),
        unit: "m",
        reads: Reader::Both,
        systems: &[],
        doc: "a displacement below this over an interval, while moving, is a stall (antigen 5)",
    },
    RunParameter {
        name: "exact",
        kind: Kind::Flag,
        default: DefaultValue::Flag(false),
        unit: "",
        reads: Reader::Simulator,
        systems: &[],
        doc: "switch every source of noise off (sensor noise, start-pose jitter): SimParams::exact()",
    },
    RunParameter {
        name: "rl_scheme",
        kind: Kind::Choice(RL_SCHEME_NAMES),
        default: DefaultValue::Choice(RL_SCHEME_NAMES[0]),
        unit: "",
        reads: Reader::Controller,
        systems: &[],
        doc: "the RL score: bounded (eta), or fixed (rl_magnitude, which alone selects it)",
    },
    RunParameter {
        name: "idiotypic_sums",
        kind: Kind::Choice(IdiotypicSums::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.idiotypic_sums.name()),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "variant: the antigens the sums of Eqs. (7)-(8) run over",
    },
    RunParameter {
        name: "concentration_total",
        kind: Kind::Choice(ConcentrationTotal::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.concentration_total.name()),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "variant: the total Eq. (13) rescales the concentrations to (n: 16, one: 1)",
    },
    RunParameter {
        name: "competitors",
        kind: Kind::Choice(Competitors::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.competitors.name()),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "variant: the antibodies alpha suppresses and stimulates (Eqs. 7-8)",
    },
    RunParameter {
        name: "stimulation",
        kind: Kind::Choice(Switch::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.stimulation.name()),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "variant: S3 of Eq. (8) (off: the no-stimulation ablation)",
    },
    RunParameter {
        name: "memory",
        kind: Kind::Choice(Switch::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.memory.name()),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "variant: the concentrations carried between iterations (off: the no-memory ablation)",
    },
    RunParameter {
        name: "ties",
        kind: Kind::Choice(Ties::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.ties.name()),
        unit: "",
        reads: Reader::Network,
        systems: &[],
        doc: "variant: the tie-break of alpha (Eq. 6) and beta (Eq. 12)",
    },
    RunParameter {
        name: "epsilon",
        kind: number(ZERO, ONE),
        default: DefaultValue::Number(Variants::DEFAULT.epsilon),
        unit: "",
        reads: Reader::Controller,
        systems: &[],
        doc: "variant: the chance that I_D executes a uniformly drawn antibody instead of beta",
    },
    RunParameter {
        name: "steering",
        kind: Kind::Choice(Steering::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.steering.name()),
        unit: "",
        reads: Reader::Controller,
        systems: &[],
        doc: "variant: how antibodies 11-13 turn toward their target",
    },
    RunParameter {
        name: "steer_gain",
        kind: number(ZERO, End::Closed(MAX_STEER_GAIN)),
        default: DefaultValue::Number(Variants::DEFAULT.steer_gain),
        unit: "1/s",
        reads: Reader::Controller,
        systems: &[],
        doc: "variant: the gain of proportional steering (steering = proportional)",
    },
    RunParameter {
        name: "away",
        kind: Kind::Choice(Away::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.away.name()),
        unit: "",
        reads: Reader::Controller,
        systems: &[],
        doc: "variant: antibody 12's target, directly behind Z_min or with it abeam",
    },
    RunParameter {
        name: "open_space",
        kind: Kind::Choice(OpenSpaceRule::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.open_space.name()),
        unit: "",
        reads: Reader::Controller,
        systems: &[],
        doc: "variant: the RL success rule in open space (antigen 3)",
    },
    RunParameter {
        name: "progress_k",
        kind: Kind::Number { low: ONE, high: End::Closed(MAX_PROGRESS_K as f64), integer: true },
        default: DefaultValue::Number(Variants::DEFAULT.progress_k),
        unit: "intervals",
        reads: Reader::Controller,
        systems: &[],
        doc: "variant: the look-back of the net-progress rules (open_space = progress, progress_turn)",
    },
    RunParameter {
        name: "turn_limit",
        kind: number(ZERO, End::Closed(1e3)),
        default: DefaultValue::Number(Variants::DEFAULT.turn_limit),
        unit: "deg/s",
        reads: Reader::Controller,
        systems: &[],
        doc: "variant: the turn-rate limit of open_space = progress_turn",
    },
    RunParameter {
        name: "stall_count",
        kind: Kind::Choice(StallCount::NAMES),
        default: DefaultValue::Choice(Variants::DEFAULT.stall_count.name()),
        unit: "",
        reads: Reader::Episode,
        systems: &[],
        doc: "variant: what sigma counts (stall episodes, stalled iterations or contact onsets)",
    },
];

/// The number of run parameters.
pub const N_RUN_PARAMETERS: usize = RUN_PARAMETERS.len();

/// The position of parameter `name` in [`RUN_PARAMETERS`]; none of that name panics, which in a
/// constant (`const B: usize = position("b")`) is a compile error.
pub const fn position(name: &str) -> usize {
    match find(name) {
        Some(i) => i,
        None => panic!("no run parameter of that name"),
    }
}

/// The position of parameter `name`, if there is one.
pub const fn find(name: &str) -> Option<usize> {
    let mut i = 0;
    while i < RUN_PARAMETERS.len() {
        if same(RUN_PARAMETERS[i].name.as_bytes(), name.as_bytes()) {
            return Some(i);
        }
        i += 1;
    }
    None
}

const fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use idio_core::VARIANTS;

    #[test]
    fn names_are_unique_and_found() {
        for (i, p) in RUN_PARAMETERS.iter().enumerate() {
            assert_eq!(find(p.name), Some(i), "{} is listed twice", p.name);
        }
        assert_eq!(find("nothing"), None);
    }

    #[test]
    fn every_variant_is_a_parameter_with_its_default_and_values() {
        // `VARIANTS` states each default as text for `idiorust variants`: the same value.
        for v in VARIANTS {
            let p = &RUN_PARAMETERS[find(v.name).unwrap()];
            match (p.kind, p.default) {
                (Kind::Choice(names), DefaultValue::Choice(default)) => {
                    assert_eq!(names, v.values, "{}", v.name);
                    assert_eq!(default, v.default, "{}", v.name);
                    assert_eq!(names[0], default, "{}: the default is listed first", v.name);
                }
                (Kind::Number { .. }, DefaultValue::Number(default)) => {
                    assert!(v.values.is_empty(), "{}", v.name);
                    assert_eq!(default, v.default.parse::<f64>().unwrap(), "{}", v.name);
                }
                other => panic!("{}: {other:?}", v.name),
            }
        }
    }

    #[test]
    fn defaults_are_in_their_ranges_and_of_their_kind() {
        for p in RUN_PARAMETERS {
            match (p.kind, p.default) {
                (Kind::Number { low, high, integer }, DefaultValue::Number(v)) => {
                    let above = if low.is_open() { v > low.value() } else { v >= low.value() };
                    let below = if high.is_open() { v < high.value() } else { v <= high.value() };
                    assert!(above && below, "{}: {v} outside {}", p.name, p.range_text());
                    assert!(!integer || v.fract() == 0.0, "{}", p.name);
                }
                (Kind::Number { .. }, DefaultValue::Depends(_)) | (Kind::Flag, DefaultValue::Flag(_)) => {}
                (Kind::Choice(names), DefaultValue::Choice(v)) => assert!(names.contains(&v), "{}", p.name),
                other => panic!("{}: {other:?}", p.name),
            }
            assert!(p.doc.len() <= 100 && !p.doc.contains('\n') && !p.doc.ends_with('.'), "{}", p.name);
            assert!(p.unit.is_empty() || matches!(p.kind, Kind::Number { .. }), "{}", p.name);
        }
    }

    #[test]
    fn the_settings_of_both_sides_default_alike() {
        // interval and stall_epsilon are the controller's and the simulator's: one default.
        let number = |name: &str| match RUN_PARAMETERS[find(name).unwrap()].default {
            DefaultValue::Number(v) => v,
            other => panic!("{name}: {other:?}"),
        };
        assert_eq!(number("interval"), idio_core::controller::DEFAULT_INTERVAL);
        assert_eq!(number("stall_epsilon"), idio_core::controller::DEFAULT_STALL_EPSILON);
    }

    #[test]
    fn ranges_read_as_intervals() {
        let text = |name: &str| RUN_PARAMETERS[find(name).unwrap()].range_text();
        assert_eq!(text("k2"), "[0, 1]");
        assert_eq!(text("b"), "[0, 1e9]");
        assert_eq!(text("interval"), "(0, inf)");
        assert_eq!(text("laser_noise"), "[0, inf)");
        assert_eq!(text("progress_k"), "an integer in [1, 64]");
        assert_eq!(text("ties"), "one of lowest, random");
        assert_eq!(text("exact"), "true or false");
    }
}
