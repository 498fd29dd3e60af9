//! The control systems: the paper's eleven (I_D, the probabilistic R1-R9 of Table 4, and
//! RL-only) and the extension RM (`crate::memory`), which is outside the paper's protocol.

use core::fmt;
use core::str::FromStr;

use crate::error::{Error, Names};
use crate::memory::{MemoryOverrides, MemoryRule};

/// A control system, named as everywhere in the project: `ID` (alias `I_D`), `R1`..`R9`,
/// `RL`, and the extension `RM`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum System {
    /// The idiotypic network (Eqs. 6-13); executes beta.
    Id,
    /// R1 (Table 4): alpha 80%, else a uniformly drawn other antibody.
    R1,
    /// R2 (Table 4): alpha 80%, else another antibody drawn in proportion to P[i, d].
    R2,
    /// R3 (Table 4): alpha 80%, else the second best (20%).
    R3,
    /// R4 (Table 4): alpha 80%, else the second or third best (10% each).
    R4,
    /// R5 (Table 4): alpha 80%, else the second (10%), third or fourth best (5% each).
    R5,
    /// R6 (Table 4): alpha 86% after a successful action, 72% after an unsuccessful one, the
    /// rest ranked 2:1:1.
    R6,
    /// R7 (Table 4): alpha 67% in the stall condition, 85% otherwise, the rest ranked 2:1:1.
    R7,
    /// R8 (Table 4): alpha 50% in the stall condition, 87% otherwise, the rest ranked 2:1:1.
    R8,
    /// R9 (Table 4): alpha 25% in the stall condition, 98% otherwise, the rest ranked 2:1:1.
    R9,
    /// Reinforcement learning only: always executes alpha.
    Rl,
    /// The memory controller the paper's discussion asks for (`crate::memory`): an extension,
    /// in none of the paper's tables.
    Rm,
    /// A controller whose choice of antibody is made outside this crate
    /// ([`crate::selector::Selector`]), every other part of the iteration being the
    /// controller's own. In neither [`SYSTEMS`] nor [`PAPER_SYSTEMS`]: a run names it by its
    /// selector.
    External,
}

/// The paper's systems in its order, RL-only last: the ones its protocol and its tables cover
/// (and the golden runs).
pub const PAPER_SYSTEMS: [System; 11] = [
    System::Id,
    System::R1,
    System::R2,
    System::R3,
    System::R4,
    System::R5,
    System::R6,
    System::R7,
    System::R8,
    System::R9,
    System::Rl,
];

/// Every system a run names: the paper's ([`PAPER_SYSTEMS`]), then the extension RM, which
/// runs like any other but joins none of the paper's tables or its protocol. A system's name
/// is [`System::name`].
pub const SYSTEMS: [System; 12] = {
    let mut all = [System::Rm; 12];
    let mut k = 0;
    while k < PAPER_SYSTEMS.len() {
        all[k] = PAPER_SYSTEMS[k];
        k += 1;
    }
    all
};

/// The names a system is parsed from, for the error naming them: each system's, the alias
/// I_D after ID's.
const ACCEPTED_NAMES: [&str; SYSTEMS.len() + 1] = {
    let mut names = ["I_D"; SYSTEMS.len() + 1];
    names[0] = SYSTEMS[0].name();
    let mut k = 1;
    while k < SYSTEMS.len() {
        names[k + 1] = SYSTEMS[k].name();
        k += 1;
    }
    names
};

impl System {
    /// The canonical name.
    pub const fn name(self) -> &'static str {
        match self {
            System::Id => "ID",
            System::R1 => "R1",
            System::R2 => "R2",
            System::R3 => "R3",
            System::R4 => "R4",
            System::R5 => "R5",
            System::R6 => "R6",
            System::R7 => "R7",
            System::R8 => "R8",
            System::R9 => "R9",
            System::Rl => "RL",
            System::Rm => "RM",
            System::External => "external",
        }
    }

    /// The probabilistic systems, R1-R9: the ones with a row in Table 4.
    pub fn is_probabilistic(self) -> bool {
        self.table4().is_some()
    }

    /// The RL-only baseline: reported beside the paper's tables, outside the systems its
    /// statistics (phi, good and bad runs) are computed over.
    pub const fn is_baseline(self) -> bool {
        matches!(self, System::Rl)
    }

    /// The extensions beyond the paper (RM, and external controllers): outside its protocol
    /// and its tables.
    pub const fn is_extension(self) -> bool {
        matches!(self, System::Rm | System::External)
    }

    /// The selection rule a run of this system follows unless given another: Table 4's for
    /// R1-R9, RM's defaults for RM, none for I_D and RL.
    pub fn default_selection(self) -> Option<Selection> {
        match self {
            System::Rm => Some(Selection::Memory(MemoryRule::DEFAULT)),
            _ => self.table4(),
        }
    }

    /// Table 4's selection rule, for R1-R9 only.
    pub fn table4(self) -> Option<Selection> {
        let row = match self {
            System::R1 => 0,
            System::R2 => 1,
            System::R3 => 2,
            System::R4 => 3,
            System::R5 => 4,
            System::R6 => 5,
            System::R7 => 6,
            System::R8 => 7,
            System::R9 => 8,
            System::Id | System::Rl | System::Rm | System::External => return None,
        };
        Some(TABLE4[row])
    }
}

impl fmt::Display for System {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for System {
    type Err = Error;

    /// Case-insensitive; `I_D` is an alias of `ID`.
    fn from_str(s: &str) -> Result<Self, Error> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("I_D") {
            return Ok(System::Id);
        }
        SYSTEMS
            .iter()
            .copied()
            .find(|sys| sys.name().eq_ignore_ascii_case(t))
            .ok_or_else(|| Error::UnknownSystem { name: s.into(), expected: Names(&ACCEPTED_NAMES) })
    }
}

/// Which antibody replaces alpha when alpha is rejected.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Alternative {
    /// Any antibody but alpha, with equal probability (R1).
    Uniform,
    /// Any antibody but alpha with probability v(x_i) = P[i, d] / sum_j P[j, d],
    /// renormalised without alpha (R2's "redraw until it differs").
    RlWeighted,
    /// The 2nd, 3rd and 4th best by S1, with these percentages.
    Ranked([f64; 3]),
    /// RM's draw: a softmax of usage memory, S1 and similarity to alpha
    /// (`crate::memory::alternative_probabilities`); only inside [`Selection::Memory`].
    Memory,
}

/// One row of Table 4: percent chance of alpha, and how the rest is spent.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Regime {
    /// Probability of executing alpha, percent.
    pub alpha: f64,
    /// How the rest (100 - alpha percent) is spent.
    pub alternative: Alternative,
}

impl Regime {
    /// The mu rate of the regime: percent chance of not executing alpha.
    pub fn mu(&self) -> f64 {
        100.0 - self.alpha
    }

    /// A ranked regime with mu percent split 2:1:1 over the 2nd, 3rd and 4th best, as
    /// Table 4's R5-R9 rows are (useful for sweeping the mu rate).
    pub fn ranked_with_mu(mu: f64) -> Result<Regime, Error> {
        Regime::ranked_with_named_mu("mu", mu)
    }

    /// [`Regime::ranked_with_mu`], an error naming the rate `name` (e.g. `mu_stall`).
    fn ranked_with_named_mu(name: &'static str, mu: f64) -> Result<Regime, Error> {
        crate::error::check_param(name, mu, true)?;
        if mu > 100.0 {
            return Err(Error::InvalidParameter { name, value: mu, reason: "must be at most 100 (percent)" });
        }
        Ok(Regime { alpha: 100.0 - mu, alternative: Alternative::Ranked([mu / 2.0, mu / 4.0, mu / 4.0]) })
    }

    /// Checks the shares are finite, non-negative and add up to 100%.
    pub fn validate(&self) -> Result<(), Error> {
        crate::error::check_param("alpha share", self.alpha, true)?;
        let mut total = self.alpha;
        match self.alternative {
            Alternative::Uniform | Alternative::RlWeighted | Alternative::Memory => total = 100.0,
            Alternative::Ranked(shares) => {
                for s in shares {
                    crate::error::check_param("ranked share", s, true)?;
                    total += s;
                }
            }
        }
        if self.alpha > 100.0 || (total - 100.0).abs() > 1e-9 {
            return Err(Error::InvalidParameter {
                name: "selection shares",
                value: total,
                reason: "alpha and the alternatives must add up to 100 percent",
            });
        }
        Ok(())
    }
}

/// How a probabilistic system chooses between alpha and an alternative, and when it switches
/// between its regimes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Selection {
    /// One regime always (R1-R5).
    Always(Regime),
    /// R6: by whether RL judged the previous action a success.
    PreviousSuccess {
        /// The regime after an unsuccessful action.
        unsuccessful: Regime,
        /// The regime after a successful one (and at the first iteration).
        successful: Regime,
    },
    /// R7-R9: by whether antigen 5 or 6 presents now or presented at the previous iteration.
    Stall {
        /// The regime in the stall condition.
        stalled: Regime,
        /// The regime out of it.
        otherwise: Regime,
    },
    /// RM: R7-R9's stall condition switches between its two mu rates, and the alternative is
    /// drawn by [`Alternative::Memory`].
    Memory(MemoryRule),
}

impl Selection {
    /// The regime in force.
    pub fn regime(&self, previous_success: bool, stall_condition: bool) -> Regime {
        match self {
            Selection::Always(r) => *r,
            Selection::PreviousSuccess { unsuccessful, successful } => {
                if previous_success {
                    *successful
                } else {
                    *unsuccessful
                }
            }
            Selection::Stall { stalled, otherwise } => {
                if stall_condition {
                    *stalled
                } else {
                    *otherwise
                }
            }
            Selection::Memory(rule) => {
                Regime { alpha: 100.0 - rule.mu(stall_condition), alternative: Alternative::Memory }
            }
        }
    }

    /// R7-R9's rule with other stall and free mu rates (percent), each split 2:1:1 over
    /// the 2nd, 3rd and 4th best as in Table 4: for sweeping the stall mu rate.
    pub fn stall_with_mu(mu_stall: f64, mu_free: f64) -> Result<Selection, Error> {
        Ok(Selection::Stall {
            stalled: Regime::ranked_with_named_mu("mu_stall", mu_stall)?,
            otherwise: Regime::ranked_with_named_mu("mu_free", mu_free)?,
        })
    }

    /// The selection rule of `system` with its stall and free mu rates replaced where given
    /// (the other one keeps Table 4's rate, or RM's default): `None` when neither is given.
    /// Only R7, R8, R9 and RM have these rates; giving one for another system is an error
    /// naming it.
    pub fn with_stall_mu(
        system: System,
        mu_stall: Option<f64>,
        mu_free: Option<f64>,
    ) -> Result<Option<Selection>, Error> {
        if mu_stall.is_none() && mu_free.is_none() {
            return Ok(None);
        }
        if system == System::Rm {
            let o = MemoryOverrides { mu_stall, mu_free, ..MemoryOverrides::default() };
            return Ok(Some(Selection::Memory(MemoryRule::DEFAULT.with(&o)?)));
        }
        let Some(Selection::Stall { stalled, otherwise }) = system.table4() else {
            let name = if mu_stall.is_some() { "mu_stall" } else { "mu_free" };
            return Err(Error::NotApplicable { name, applies_to: "R7, R8, R9 and RM", system: system.name() });
        };
        let stall = mu_stall.unwrap_or(stalled.mu());
        let free = mu_free.unwrap_or(otherwise.mu());
        Ok(Some(Selection::stall_with_mu(stall, free)?))
    }

    /// The selection rule of a run of `system` with the run parameters given: RM's rule with
    /// every value given replaced (always a rule, so a run's spec states RM's parameters in
    /// full), [`Selection::with_stall_mu`] for the other systems. The memory parameters apply
    /// to RM only; giving one for another system is an error naming it.
    pub fn for_system(system: System, o: &MemoryOverrides) -> Result<Option<Selection>, Error> {
        if system == System::Rm {
            return Ok(Some(Selection::Memory(MemoryRule::DEFAULT.with(o)?)));
        }
        if let Some(name) = o.first_memory_parameter() {
            return Err(Error::NotApplicable { name, applies_to: "RM", system: system.name() });
        }
        Selection::with_stall_mu(system, o.mu_stall, o.mu_free)
    }

    /// Whether this rule is one `system` can follow: RM's memory rule for RM, a Table 4 rule
    /// (drawing no alternative by memory) for R1-R9.
    pub fn fits(&self, system: System) -> bool {
        let table4 = |r: &Regime| system.is_probabilistic() && !matches!(r.alternative, Alternative::Memory);
        match self {
            Selection::Memory(_) => system == System::Rm,
            Selection::Always(a) => table4(a),
            Selection::PreviousSuccess { unsuccessful: a, successful: b }
            | Selection::Stall { stalled: a, otherwise: b } => table4(a) && table4(b),
        }
    }

    /// Checks every regime (and the memory rule).
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            Selection::Always(r) => r.validate(),
            Selection::PreviousSuccess { unsuccessful: a, successful: b }
            | Selection::Stall { stalled: a, otherwise: b } => {
                a.validate()?;
                b.validate()
            }
            Selection::Memory(rule) => rule.validate(),
        }
    }
}

const fn ranked(alpha: f64, second: f64, third: f64, fourth: f64) -> Regime {
    Regime { alpha, alternative: Alternative::Ranked([second, third, fourth]) }
}

/// Table 4, rows R1-R9 (percent). The mu column is 100 - alpha.
#[rustfmt::skip]
pub const TABLE4: [Selection; 9] = [
    /* R1 */ Selection::Always(Regime { alpha: 80.0, alternative: Alternative::Uniform }),
    /* R2 */ Selection::Always(Regime { alpha: 80.0, alternative: Alternative::RlWeighted }),
    /* R3 */ Selection::Always(ranked(80.0, 20.0, 0.0, 0.0)),
    /* R4 */ Selection::Always(ranked(80.0, 10.0, 10.0, 0.0)),
    /* R5 */ Selection::Always(ranked(80.0, 10.0, 5.0, 5.0)),
    /* R6 */ Selection::PreviousSuccess { unsuccessful: ranked(72.0, 14.0, 7.0, 7.0), successful: ranked(86.0, 7.0, 3.5, 3.5) },
    /* R7 */ Selection::Stall { stalled: ranked(67.0, 16.5, 8.25, 8.25), otherwise: ranked(85.0, 7.5, 3.75, 3.75) },
    /* R8 */ Selection::Stall { stalled: ranked(50.0, 25.0, 12.5, 12.5), otherwise: ranked(87.0, 6.5, 3.25, 3.25) },
    /* R9 */ Selection::Stall { stalled: ranked(25.0, 37.5, 18.75, 18.75), otherwise: ranked(98.0, 1.0, 0.5, 0.5) },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_alias() {
        for s in SYSTEMS {
            assert_eq!(s.name().parse::<System>(), Ok(s));
        }
        assert_eq!("I_D".parse::<System>(), Ok(System::Id));
        assert_eq!("r8".parse::<System>(), Ok(System::R8));
        let e = "R10".parse::<System>().unwrap_err().to_string();
        assert!(e.contains("R10") && e.contains("R9") && e.contains("I_D"), "{e}");
        assert!(e.ends_with("expected one of ID, I_D, R1, R2, R3, R4, R5, R6, R7, R8, R9, RL, RM"), "{e}");
    }

    #[test]
    fn the_probabilistic_systems_are_r1_to_r9_and_the_baseline_is_rl() {
        let names =
            |f: fn(&System) -> bool| PAPER_SYSTEMS.iter().filter(|s| f(s)).map(|s| s.name()).collect::<Vec<_>>();
        assert_eq!(names(|s| s.is_probabilistic()), ["R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9"]);
        assert_eq!(names(|s| s.is_baseline()), ["RL"]);
        // RM is an extension: none of the paper's categories, not in its list.
        assert_eq!(SYSTEMS[..11], PAPER_SYSTEMS);
        assert_eq!(SYSTEMS[11], System::Rm);
        let all = |f: fn(&System) -> bool| SYSTEMS.iter().filter(|s| f(s)).map(|s| s.name()).collect::<Vec<_>>();
        assert_eq!(all(|s| s.is_extension()), ["RM"]);
        assert!(!System::Rm.is_probabilistic() && !System::Rm.is_baseline());
        assert_eq!("rm".parse::<System>(), Ok(System::Rm));
    }

    #[test]
    fn rm_takes_the_memory_rule_and_the_others_refuse_it() {
        let default = Some(Selection::Memory(MemoryRule::DEFAULT));
        assert_eq!(System::Rm.default_selection(), default);
        assert_eq!(Selection::for_system(System::Rm, &MemoryOverrides::default()), Ok(default));
        let o = MemoryOverrides { memory_weight: Some(2.0), mu_stall: Some(40.0), ..MemoryOverrides::default() };
        let Ok(Some(Selection::Memory(rule))) = Selection::for_system(System::Rm, &o) else { panic!("no rule") };
        assert_eq!((rule.memory_weight, rule.mu_stall, rule.mu_free), (2.0, 40.0, MemoryRule::DEFAULT.mu_free));
        // mu_stall and mu_free are R7-R9's and RM's.
        let Ok(Some(Selection::Memory(rule))) = Selection::with_stall_mu(System::Rm, None, Some(5.0)) else {
            panic!("no rule")
        };
        assert_eq!(rule.mu_free, 5.0);
        for system in [System::Id, System::R1, System::R8, System::Rl] {
            let e = Selection::for_system(system, &o).unwrap_err().to_string();
            assert!(e.contains("memory_weight") && e.contains("RM") && e.contains(system.name()), "{e}");
        }
        assert_eq!(Selection::for_system(System::R8, &MemoryOverrides::default()), Ok(None));
        let e = Selection::for_system(System::Rm, &MemoryOverrides { decay: Some(2.0), ..Default::default() });
        assert!(e.unwrap_err().to_string().contains("memory_decay"));
        // Each rule fits its own systems only.
        let memory = Selection::Memory(MemoryRule::DEFAULT);
        assert!(memory.fits(System::Rm) && !memory.fits(System::R8) && !memory.fits(System::Id));
        assert!(TABLE4[7].fits(System::R8) && !TABLE4[7].fits(System::Rm) && !TABLE4[7].fits(System::Rl));
        let smuggled = Selection::Always(Regime { alpha: 80.0, alternative: Alternative::Memory });
        assert!(!smuggled.fits(System::R1) && !smuggled.fits(System::Rm));
        // RM's regime: alpha at 100 - mu, by R7-R9's stall condition.
        let r = MemoryRule { mu_stall: 30.0, mu_free: 10.0, ..MemoryRule::DEFAULT };
        assert_eq!(Selection::Memory(r).regime(true, true).alpha, 70.0);
        assert_eq!(Selection::Memory(r).regime(false, false).alpha, 90.0);
        assert_eq!(Selection::Memory(r).regime(true, false).alternative, Alternative::Memory);
    }

    #[test]
    fn stall_with_mu_matches_table4_r8() {
        assert_eq!(Selection::stall_with_mu(50.0, 13.0), Ok(TABLE4[7]));
        assert!(Selection::stall_with_mu(101.0, 13.0).is_err());
        assert!(Selection::stall_with_mu(f64::NAN, 13.0).is_err());
        // The error names the rate that is wrong.
        let stall = Selection::stall_with_mu(101.0, 13.0).unwrap_err().to_string();
        let free = Selection::stall_with_mu(50.0, -1.0).unwrap_err().to_string();
        assert!(stall.contains("mu_stall") && !stall.contains("mu_free"), "{stall}");
        assert!(free.contains("mu_free") && !free.contains("mu_stall"), "{free}");
    }

    #[test]
    fn stall_mu_overrides_apply_to_r7_r9_only() {
        assert_eq!(Selection::with_stall_mu(System::R8, None, None), Ok(None));
        assert_eq!(Selection::with_stall_mu(System::R8, Some(50.0), None), Ok(Some(TABLE4[7])));
        assert_eq!(Selection::with_stall_mu(System::R8, None, Some(13.0)), Ok(Some(TABLE4[7])));
        let both = Selection::stall_with_mu(40.0, 10.0).unwrap();
        assert_eq!(Selection::with_stall_mu(System::R7, Some(40.0), Some(10.0)), Ok(Some(both)));
        for system in [System::Id, System::R1, System::R6, System::Rl] {
            let e = Selection::with_stall_mu(system, Some(40.0), None).unwrap_err().to_string();
            assert!(e.contains("mu_stall") && e.contains(system.name()), "{e}");
            let e = Selection::with_stall_mu(system, None, Some(1.0)).unwrap_err().to_string();
            assert!(e.contains("mu_free"), "{e}");
        }
        // The boundaries of a percentage.
        assert!(Selection::with_stall_mu(System::R9, Some(0.0), Some(100.0)).is_ok());
        let e = Selection::with_stall_mu(System::R9, Some(100.0 + 1e-9), None).unwrap_err().to_string();
        assert!(e.contains("mu"), "{e}");
        assert!(Selection::with_stall_mu(System::R9, None, Some(-1e-9)).is_err());
    }

    #[test]
    fn the_paper_lists_its_systems_in_its_order() {
        let names = PAPER_SYSTEMS.map(System::name);
        assert_eq!(names, ["ID", "R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9", "RL"]);
        assert!(!PAPER_SYSTEMS.contains(&System::Rm) && !SYSTEMS.contains(&System::External));
    }

    #[test]
    fn every_table4_row_adds_up_to_100() {
        for sel in TABLE4 {
            sel.validate().unwrap_or_else(|e| panic!("{e}"));
        }
    }
}
