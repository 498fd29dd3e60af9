//! The controller: one call per control iteration, sensor summary in, motor command out.

use alloc::{
    format,
    string::{String, ToString},
};

use crate::antibody::{self, MotorCommand, N};
use crate::antigen::{self, AntigenSet, SensorSummary};
use crate::error::{Error, check_param};
use crate::memory::{self, MemoryRule, UsageMemory};
use crate::network::{self, NetworkParams, NetworkStep, TieBreak};
use crate::paratope::Paratope;
use crate::rl::{self, RlOutcome, RlParams, Selected, Trail};
use crate::rng::{Stream, StreamRng, stream_rng, uniform01};
use crate::selector::{Observation, Scans, Selector};
use crate::systems::{Alternative, Regime, Selection, System};
use crate::variant::Variants;

/// The default control interval (the paper's "time-loop interval"), seconds.
pub const DEFAULT_INTERVAL: f64 = 0.5;
/// Displacement over an interval below this, while commanded to move, is "distance
/// travelled = 0" (antigen 5), metres.
pub const DEFAULT_STALL_EPSILON: f64 = 0.01;

/// Whether the robot is stalled (antigen 5, "distance travelled = 0"): it was commanded to
/// move over the last interval and its displacement stayed below `stall_epsilon`. The one
/// statement of the rule: the controller and the simulator's step outcome both use it.
#[inline]
pub fn is_stalled(moved: bool, distance_travelled: f64, stall_epsilon: f64) -> bool {
    moved && distance_travelled < stall_epsilon
}

/// Everything a controller is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// The control system (I_D, R1-R9, RL, RM, or an external selector's).
    pub system: System,
    /// The initial paratope (D1-D3 or any other); it learns during the run.
    pub paratope: Paratope,
    /// b, k1, k2 (used by I_D).
    pub network: NetworkParams,
    /// The reinforcement learning's scheme and open-space rule (Eq. 14).
    pub rl: RlParams,
    /// The control interval, seconds.
    pub interval: f64,
    /// See [`DEFAULT_STALL_EPSILON`]. The episode runner sets it from the simulator's
    /// `SimParams::stall_epsilon`, the one setting of a run.
    pub stall_epsilon: f64,
    /// Replaces Table 4's rule of an R system (for example to sweep its mu rates), or RM's
    /// default rule ([`Selection::Memory`]).
    pub selection: Option<Selection>,
    /// The model's variants (`Variants::DEFAULT`: the documented model).
    pub variants: Variants,
}

impl ControllerConfig {
    /// A configuration with every default of the paper and `docs/model.md`.
    pub fn new(system: System, paratope: Paratope) -> Self {
        ControllerConfig {
            system,
            paratope,
            network: NetworkParams::PAPER,
            rl: RlParams::default(),
            interval: DEFAULT_INTERVAL,
            stall_epsilon: DEFAULT_STALL_EPSILON,
            selection: None,
            variants: Variants::DEFAULT,
        }
    }

    /// Checks every parameter (and that a selection fits the system).
    pub fn validate(&self) -> Result<(), Error> {
        self.network.validate()?;
        self.rl.validate()?;
        self.variants.validate()?;
        self.paratope.validate(self.rl.bounded())?;
        check_interval(self.interval)?;
        check_stall_epsilon(self.stall_epsilon)?;
        if let Some(sel) = &self.selection {
            if !sel.fits(self.system) {
                // Checked here too, so a hand-made configuration cannot skip it.
                return Err(Error::InvalidParameter {
                    name: "selection",
                    value: f64::NAN,
                    reason: "only R1-R9 take a Table 4 rule, and only RM the memory rule",
                });
            }
            sel.validate()?;
        }
        Ok(())
    }
}

/// The control interval must be positive and finite.
pub fn check_interval(interval: f64) -> Result<(), Error> {
    check_param("interval", interval, true)?;
    if interval <= 0.0 {
        return Err(Error::InvalidParameter { name: "interval", value: interval, reason: "must be positive" });
    }
    Ok(())
}

/// The stall threshold must be finite and not negative (0 never reports a stall).
pub fn check_stall_epsilon(stall_epsilon: f64) -> Result<(), Error> {
    check_param("stall_epsilon", stall_epsilon, true)
}

/// What happened in one control iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// The antigens presenting at this iteration.
    pub presenting: AntigenSet,
    /// The dominant antigen (the most urgent presenting one).
    pub dominant: u8,
    /// Eq. (6)'s S1 of every antibody (the ranking's key).
    pub s1: [f64; N],
    /// Antibodies by S1 (Eq. 6), best first, ties to the lowest index.
    pub ranking: [u8; N],
    /// Alpha: the antibody with the best S1 (Eq. 6).
    pub alpha: u8,
    /// The antibody executed (beta for I_D, alpha or mu for R1-R9, alpha for RL).
    pub executed: u8,
    /// Whether the executed antibody differs from alpha.
    pub differs: bool,
    /// Whether antigen 5 (and so possibly 6) presents now.
    pub stalled: bool,
    /// Whether the robot is stalled now or was at the previous iteration.
    pub stall_condition: bool,
    /// I_D's normalised concentrations after this iteration.
    pub concentrations: Option<[f64; N]>,
    /// I_D's network iteration in full (S1-S3, Sg, beta; `None` for the other systems).
    pub network: Option<NetworkStep>,
    /// The RL judgement applied in this iteration to the previous action.
    pub rl: Option<RlOutcome>,
    /// The executed antibody's motor command.
    pub command: MotorCommand,
}

/// A controller: one system, its learning paratope, its concentrations and its seeded
/// random stream.
#[derive(Debug, Clone)]
pub struct Controller {
    system: System,
    selection: Option<Selection>,
    network: NetworkParams,
    rl: RlParams,
    interval: f64,
    stall_epsilon: f64,
    variants: Variants,
    paratope: Paratope,
    concentrations: [f64; N],
    /// RM's usage memory (every trace 0 for the other systems).
    memory: UsageMemory,
    rng: StreamRng,
    pending: Option<Selected>,
    /// The positions of the last iterations (the net-progress RL rules' look-back) and the
    /// iterations stepped so far.
    trail: Trail,
    last_moved: bool,
    prev_stalled: bool,
    prev_success: bool,
}

impl Controller {
    /// A controller whose probabilistic choices come from `seed`'s choice stream.
    pub fn new(config: ControllerConfig, seed: u64) -> Result<Self, Error> {
        config.validate()?;
        Ok(Controller {
            system: config.system,
            selection: config.selection.or_else(|| config.system.default_selection()),
            network: config.network,
            rl: config.rl,
            interval: config.interval,
            stall_epsilon: config.stall_epsilon,
            variants: config.variants,
            paratope: config.paratope,
            concentrations: config.variants.initial_concentrations(),
            memory: UsageMemory::new(),
            rng: stream_rng(seed, Stream::Choice),
            pending: None,
            trail: Trail::new(),
            last_moved: false,
            // At the first iteration the previous action counts as successful and not stalled.
            prev_stalled: false,
            prev_success: true,
        })
    }

    /// The controller's system.
    pub fn system(&self) -> System {
        self.system
    }

    /// The paratope as learnt so far.
    pub fn paratope(&self) -> &Paratope {
        &self.paratope
    }

    /// I_D's current concentrations (all 1.0 for the other systems).
    pub fn concentrations(&self) -> &[f64; N] {
        &self.concentrations
    }

    /// RM's usage memory so far: each antibody's decayed count of past executions (`None`
    /// for the other systems).
    pub fn memory(&self) -> Option<&[f64; N]> {
        (self.system == System::Rm).then(|| self.memory.trace())
    }

    /// One control iteration: scores the previous action from these sensors (Eq. 14),
    /// detects the antigens, selects an antibody and returns its command.
    pub fn step(&mut self, summary: &SensorSummary) -> Result<(MotorCommand, IterationRecord), Error> {
        self.step_inner(summary, None)
    }

    /// [`Controller::step`] for [`System::External`]: the same iteration, with the antibody
    /// chosen by `selector` (shown the observation, `scans` included). The selector first
    /// hears the RL verdict on the previous action ([`Selector::learn`]).
    pub fn step_with(
        &mut self,
        summary: &SensorSummary,
        scans: Scans<'_>,
        selector: &mut dyn Selector,
    ) -> Result<(MotorCommand, IterationRecord), Error> {
        self.step_inner(summary, Some((selector, scans)))
    }

    fn step_inner(
        &mut self,
        summary: &SensorSummary,
        external: Option<(&mut dyn Selector, Scans<'_>)>,
    ) -> Result<(MotorCommand, IterationRecord), Error> {
        if external.is_some() != (self.system == System::External) {
            return Err(Error::NoSelector(if external.is_some() {
                "a built-in system chooses its own antibody: only an external controller takes a selector"
            } else {
                "an external controller needs its selector: step it with step_with"
            }));
        }
        summary.validate()?;
        let stalled = is_stalled(self.last_moved, summary.distance_travelled, self.stall_epsilon);
        let presenting = antigen::detect(summary, stalled);
        let stall_condition = stalled || self.prev_stalled;
        let rl = self.pending.take().map(|before| self.learn(&before, summary, presenting));
        if let Some(outcome) = rl {
            self.prev_success = outcome.success;
        }
        // Exactly one of antigens 3 and 4 always presents, so there is a dominant.
        let dominant = presenting.dominant().unwrap_or(antigen::OPEN_SPACE);
        let s1 = network::strength_of_match(&self.paratope, presenting, dominant);
        let mut ranking = network::rank(&s1);
        // The closure captures the stream alone, so the network can read the other fields.
        let mut pick = |count: usize| network::pick_tied(&mut self.rng, count);
        let mut tie = TieBreak::new(self.variants.ties, &mut pick);
        let alpha = tie.argmax(&s1);
        if alpha != ranking[0] {
            // A random tie-break put another of the tied best first: the rest keep their order.
            let at = ranking.iter().position(|&a| a == alpha).unwrap_or(0);
            ranking[..=at].rotate_right(1);
        }
        let network = match self.system {
            System::Id => {
                let step = network::iterate(
                    &self.paratope,
                    &self.concentrations,
                    presenting,
                    dominant,
                    s1,
                    alpha,
                    &self.network,
                    &self.variants,
                    &mut tie,
                );
                self.concentrations = step.concentrations;
                Some(step)
            }
            _ => None,
        };
        let executed = match (self.system, network, external) {
            (System::Id, Some(step), _) => self.explore(step.beta),
            (System::Rl, _, _) => alpha,
            (System::External, _, Some((selector, scans))) => {
                if let Some(outcome) = rl {
                    self.tell(selector, outcome.success)?;
                }
                let observation = Observation {
                    iteration: self.trail.steps(),
                    summary,
                    scans,
                    presenting,
                    dominant,
                    stalled,
                    stall_condition,
                    previous_success: self.prev_success,
                    verdict: rl.map(|o| o.success),
                    s1: &s1,
                    ranking: &ranking,
                    alpha,
                    paratope: &self.paratope,
                };
                let answer = selector.select(&observation).map_err(|f| self.failed(selector, f.message, f.cause))?;
                match u8::try_from(answer) {
                    Ok(a) if (a as usize) < N => a,
                    _ => {
                        let message = format!("select returned antibody {answer}, expected an index in 0..15");
                        return Err(self.failed(selector, message, None));
                    }
                }
            }
            _ => self.choose(&ranking, &s1, dominant, stall_condition, summary),
        };
        if let Some(Selection::Memory(rule)) = self.selection {
            self.memory.record(executed, rule.decay);
        }
        let command = antibody::action_with(executed as usize, summary, self.interval, &self.variants);
        let origin = self.trail.record(summary.position, self.variants.progress_k);
        self.pending = Some(Selected {
            position: summary.position,
            origin,
            turn_rate: command.angular.abs(),
            executed,
            dominant,
            was_alpha: executed == alpha,
            in_stall: stalled,
            z_min: summary.laser.z_min,
            z_av: summary.laser.z_av,
            marker: summary.largest_marker(),
            doors_passed: summary.doors_passed,
        });
        self.last_moved = command.moves();
        self.prev_stalled = stalled;
        let record = IterationRecord {
            presenting,
            dominant,
            s1,
            ranking,
            alpha,
            executed,
            differs: executed != alpha,
            stalled,
            stall_condition,
            concentrations: network.map(|step| step.concentrations),
            network,
            rl,
            command,
        };
        Ok((command, record))
    }

    /// Scores the last action at the end of a run (it has no next iteration).
    pub fn finish(&mut self, summary: &SensorSummary) -> Result<Option<RlOutcome>, Error> {
        summary.validate()?;
        let stalled = is_stalled(self.last_moved, summary.distance_travelled, self.stall_epsilon);
        let presenting = antigen::detect(summary, stalled);
        Ok(self.pending.take().map(|before| self.learn(&before, summary, presenting)))
    }

    /// [`Controller::finish`] for [`System::External`]: the selector hears the verdict on
    /// the last action too.
    pub fn finish_with(
        &mut self,
        summary: &SensorSummary,
        selector: &mut dyn Selector,
    ) -> Result<Option<RlOutcome>, Error> {
        let outcome = self.finish(summary)?;
        if let Some(o) = outcome {
            self.tell(selector, o.success)?;
        }
        Ok(outcome)
    }

    fn tell(&self, selector: &mut dyn Selector, success: bool) -> Result<(), Error> {
        selector.learn(success).map_err(|f| self.failed(selector, f.message, f.cause))
    }

    /// A selector's failure at the current iteration, naming the selector.
    fn failed(&self, selector: &dyn Selector, message: String, cause: Option<crate::error::Cause>) -> Error {
        Error::Selector { controller: selector.name().to_string(), iteration: self.trail.steps(), message, cause }
    }

    fn learn(&mut self, before: &Selected, after: &SensorSummary, presenting: AntigenSet) -> RlOutcome {
        let success = rl::judge(before, after, presenting, self.interval, &self.rl, &self.variants);
        let (e, d) = (before.executed as usize, before.dominant as usize);
        let p = self.paratope.at(e, d);
        let tau = self.rl.tau(success, p);
        self.paratope.set(e, d, (p + tau).max(0.0)); // Eq. (14)
        RlOutcome {
            antibody: before.executed,
            antigen: before.dominant,
            success,
            tau,
            was_alpha: before.was_alpha,
            in_stall: before.in_stall,
        }
    }

    /// R1-R9 and RM: alpha, or an alternative mu, by the regime in force.
    fn choose(
        &mut self,
        ranking: &[u8; N],
        s1: &[f64; N],
        dominant: u8,
        stall_condition: bool,
        summary: &SensorSummary,
    ) -> u8 {
        let alpha = ranking[0];
        let Some(selection) = self.selection else { return alpha };
        let regime: Regime = selection.regime(self.prev_success, stall_condition);
        let u = 100.0 * uniform01(&mut self.rng);
        if u < regime.alpha {
            return alpha;
        }
        match regime.alternative {
            Alternative::Uniform => self.uniform_other(alpha),
            Alternative::RlWeighted => {
                let d = dominant as usize;
                let total: f64 = (0..N).filter(|&j| j != alpha as usize).map(|j| self.paratope.at(j, d)).sum();
                if total <= 0.0 {
                    return self.uniform_other(alpha);
                }
                // Renormalising v(x_i) without alpha draws exactly what "redraw until the
                // pick differs from alpha" draws, in one step that always ends.
                let mut target = uniform01(&mut self.rng) * total;
                let mut last = alpha;
                for j in (0..N).filter(|&j| j != alpha as usize) {
                    let w = self.paratope.at(j, d);
                    if w > 0.0 {
                        last = j as u8;
                        if target < w {
                            return j as u8;
                        }
                        target -= w;
                    }
                }
                last
            }
            Alternative::Ranked(shares) => {
                let mut r = u - regime.alpha;
                let mut last = alpha;
                for (k, &share) in shares.iter().enumerate() {
                    if share > 0.0 {
                        last = ranking[k + 1];
                        if r < share {
                            return last;
                        }
                        r -= share;
                    }
                }
                last // rounding at the top of the range
            }
            Alternative::Memory => {
                let Selection::Memory(rule) = selection else { return self.uniform_other(alpha) };
                self.memory_alternative(alpha, s1, summary, &rule)
            }
        }
    }

    /// RM's alternative: one draw from [`memory::alternative_probabilities`], the commands
    /// compared being those the antibodies would issue on these sensors.
    fn memory_alternative(&mut self, alpha: u8, s1: &[f64; N], summary: &SensorSummary, rule: &MemoryRule) -> u8 {
        let commands: [MotorCommand; N] =
            core::array::from_fn(|i| antibody::action_with(i, summary, self.interval, &self.variants));
        let similarity = memory::similarity(&commands, alpha);
        let p = memory::alternative_probabilities(alpha, s1, self.memory.trace(), &similarity, rule);
        memory::draw(&p, uniform01(&mut self.rng))
    }

    /// I_D's exploration: with probability epsilon a uniformly drawn antibody instead of
    /// beta (no draw at all when epsilon is 0, so the default's stream is untouched).
    fn explore(&mut self, beta: u8) -> u8 {
        if self.variants.epsilon > 0.0 && uniform01(&mut self.rng) < self.variants.epsilon {
            return network::pick_tied(&mut self.rng, N) as u8;
        }
        beta
    }

    fn uniform_other(&mut self, alpha: u8) -> u8 {
        let k = ((uniform01(&mut self.rng) * (N - 1) as f64) as u8).min(N as u8 - 2);
        if k >= alpha { k + 1 } else { k }
    }
}
