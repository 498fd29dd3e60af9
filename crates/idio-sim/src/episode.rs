//! The episode runner: an `idio-core` controller driving the simulated robot through a maze.
//!
//! Each iteration reads the sensors, lets the controller score the previous action (RL)
//! and pick the next, then drives that action for one control interval in fixed physics
//! sub-steps. A run ends when the last door is passed or at the timeout. A run is a pure
//! function of its [`RunSpec`]: the seed drives the start-pose jitter, the sensor noise
//! and the controller's choices, each from its own stream.

use std::sync::Arc;

use idio_core::selector::Scans;
use idio_core::variant::StallCount;
use idio_core::{
    Controller, ControllerConfig, IterationRecord, N, NetworkParams, Paratope, RlOutcome, RlParams, Selection,
    Selector, System, Variants,
};
use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::SimError;
use crate::fan::RayCaster;
use crate::maze::Maze;
use crate::sim::{SimParams, Simulation};

/// Everything one run is a function of. Its serialisation (every field but `log`, the maze
/// as its file's content) is the run's identity: see [`crate::key`].
#[derive(Debug, Clone, Serialize)]
pub struct RunSpec {
    /// The maze, shared between runs.
    #[serde(serialize_with = "maze_content")]
    pub maze: Arc<Maze>,
    /// The system that selects the antibodies (I_D, R1-R9, RL, RM or an external controller).
    pub system: System,
    /// The initial paratope.
    pub paratope: Paratope,
    /// The run's seed: every random draw of the run (start jitter, sensor noise, the
    /// system's choices) derives from it.
    pub seed: u64,
    /// The idiotypic network's parameters (Eqs. 6-13).
    pub network: NetworkParams,
    /// The reinforcement-learning rule's parameters (Eq. 14).
    pub rl: RlParams,
    /// Replaces Table 4's selection rule of an R system (parameter sweeps).
    pub selection: Option<Selection>,
    /// The model's variants (`Variants::DEFAULT`: the documented model).
    pub variants: Variants,
    /// The simulator's parameters.
    pub sim: SimParams,
    /// The selector of a [`System::External`] run: its name and parameters are part of the
    /// run's identity. Absent (and so absent from the serialisation, which keeps every other
    /// run's key) for the built-in systems.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<ExternalController>,
    /// Keep the per-iteration log (with `log_full`, the only fields that do not change the run).
    #[serde(skip)]
    pub log: bool,
    /// Keep the full log: the basic log plus [`FullLog`]'s columns (implies `log`).
    #[serde(skip)]
    pub log_full: bool,
}

/// Makes the selector of one run of an external controller: a fresh one per run, reset
/// with the run's seed, so that a run stays a pure function of its spec.
pub trait SelectorFactory: Send + Sync {
    /// A fresh selector for one run, reset with the run's `seed`.
    fn make(&self, seed: u64) -> Result<Box<dyn Selector>, SimError>;
}

/// An external controller as a run spec holds it: what identifies it (its name, its
/// parameters as JSON and its version, all in the run key) and how to make its selector.
#[derive(Clone, Serialize)]
pub struct ExternalController {
    /// The controller's canonical name (for a Python controller, its import path).
    pub name: String,
    /// The parameters it is built with, a JSON object.
    pub params: serde_json::Value,
    /// The version the controller declares (a change of behaviour without a change of name
    /// should change it), if any.
    pub version: Option<String>,
    /// Makes the selector of each run (not part of the identity).
    #[serde(skip)]
    pub factory: Arc<dyn SelectorFactory>,
}

impl std::fmt::Debug for ExternalController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExternalController")
            .field("name", &self.name)
            .field("params", &self.params)
            .field("version", &self.version)
            .finish_non_exhaustive()
    }
}

/// A maze is identified by its content: what its file says, not where the file was.
fn maze_content<S: Serializer>(maze: &Arc<Maze>, s: S) -> Result<S::Ok, S::Error> {
    maze.spec.serialize(s)
}

impl RunSpec {
    /// A run with every default of the paper.
    pub fn new(maze: Arc<Maze>, system: System, paratope: Paratope, seed: u64) -> RunSpec {
        RunSpec {
            maze,
            system,
            paratope,
            seed,
            network: NetworkParams::PAPER,
            rl: RlParams::default(),
            selection: None,
            variants: Variants::DEFAULT,
            sim: SimParams::default(),
            controller: None,
            log: false,
            log_full: false,
        }
    }
}

/// A run's summary: the one definition of its fields (the Python binding, the stores and the
/// sweeps take the list from [`summary_fields`]). Rates are shares in [0, 1]; a rate without
/// any sample is NaN (null in JSON). "Stall" means antigen 5 or 6 presents at the iteration
/// ("stalled now"); "recent" means stalled now or at the previous iteration (R7-R9's
/// condition); "free" is every iteration not stalled now.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RunSummary {
    /// Whether the robot passed every door before `t_max`.
    pub completed: bool,
    /// Seconds to complete the course; `t_max` when incomplete.
    #[serde(rename = "T")]
    pub t: f64,
    /// The stalls of Table 5, as the `stall_count` variant counts them: by default stall
    /// episodes (maximal runs of consecutive iterations with antigen 5 or 6), else
    /// `stalled_iterations` or `contacts`.
    pub sigma: u32,
    /// Iterations stalled now (antigen 5 or 6 presenting).
    pub stalled_iterations: u32,
    /// The longest run of consecutive stalled iterations.
    pub longest_stall: u32,
    /// Contact onsets: maximal runs of consecutive intervals in which a sub-step was blocked
    /// (the robot touched a wall).
    pub contacts: u32,
    /// Control iterations run.
    pub iterations: u32,
    /// Share of iterations whose executed antibody differs from alpha (for I_D the
    /// idiotypic difference rate).
    #[serde(serialize_with = "nan_as_null")]
    pub mu_rate: f64,
    /// `mu_rate` over the iterations stalled now.
    #[serde(serialize_with = "nan_as_null")]
    pub mu_rate_stall: f64,
    /// `mu_rate` over the iterations stalled now or at the previous iteration (R7-R9's
    /// condition).
    #[serde(serialize_with = "nan_as_null")]
    pub mu_rate_stall_recent: f64,
    /// `mu_rate` over the iterations not stalled now.
    #[serde(serialize_with = "nan_as_null")]
    pub mu_rate_free: f64,
    /// stalled_iterations / iterations.
    #[serde(serialize_with = "nan_as_null")]
    pub stall_share: f64,
    /// RL success rate of the executed antibody when it was alpha.
    #[serde(serialize_with = "nan_as_null")]
    pub rl_success_alpha: f64,
    /// RL success rate of the executed antibody when it was not alpha.
    #[serde(serialize_with = "nan_as_null")]
    pub rl_success_alt: f64,
    /// `rl_success_alt` over the iterations stalled now.
    #[serde(serialize_with = "nan_as_null")]
    pub rl_success_alt_stall: f64,
    /// `rl_success_alt` over the iterations not stalled now.
    #[serde(serialize_with = "nan_as_null")]
    pub rl_success_alt_free: f64,
    /// `rl_success_alpha` over the iterations stalled now.
    #[serde(serialize_with = "nan_as_null")]
    pub rl_success_alpha_stall: f64,
    /// `rl_success_alpha` over the iterations not stalled now.
    #[serde(serialize_with = "nan_as_null")]
    pub rl_success_alpha_free: f64,
    /// Path length of the centre of rotation, metres.
    pub distance: f64,
    /// Doors passed, in the course's order.
    pub doors_passed: u32,
    /// The maze's doors.
    pub doors_total: u32,
    /// Share of iterations at which the camera saw a marker.
    #[serde(serialize_with = "nan_as_null")]
    pub marker_visible_share: f64,
}

/// The summary's fields in declaration order, each with its kind: `"bool"`, `"int"` (an
/// unsigned count) or `"float"` (NaN when the rate has no sample), read off the
/// serialisation so the list cannot drift from the struct.
pub fn summary_fields() -> Vec<(String, &'static str)> {
    struct Ordered(Vec<(String, &'static str)>);
    impl<'de> Deserialize<'de> for Ordered {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct Fields;
            impl<'de> Visitor<'de> for Fields {
                type Value = Ordered;
                fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    f.write_str("a summary object")
                }
                fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Ordered, A::Error> {
                    let mut out = Vec::new();
                    while let Some((name, value)) = map.next_entry::<String, serde_json::Value>()? {
                        let kind = match value {
                            serde_json::Value::Bool(_) => "bool",
                            serde_json::Value::Number(n) if n.is_f64() => "float",
                            _ => "int",
                        };
                        out.push((name, kind));
                    }
                    Ok(Ordered(out))
                }
            }
            d.deserialize_map(Fields)
        }
    }
    // Every float of the default is 0.0 (finite, written as a float), every count 0: the
    // text keeps the declaration order that a JSON map would lose.
    let text = serde_json::to_string(&RunSummary::default()).expect("a summary always serialises");
    serde_json::from_str::<Ordered>(&text).expect("a summary's JSON is an object").0
}

fn nan_as_null<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() { s.serialize_f64(*v) } else { s.serialize_none() }
}

/// The per-iteration log, one entry per control iteration, as struct-of-arrays.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct RunLog {
    /// Simulated time at which the iteration read its sensors, seconds.
    pub time: Vec<f64>,
    /// The centre of rotation's x when the sensors were read, m.
    pub x: Vec<f64>,
    /// The centre of rotation's y when the sensors were read, m.
    pub y: Vec<f64>,
    /// The heading when the sensors were read, rad.
    pub theta: Vec<f64>,
    /// Presenting antigens, bit k = antigen k.
    pub presenting: Vec<u8>,
    /// The presenting antigen of highest priority (Table 1).
    pub dominant: Vec<u8>,
    /// The antibody matching the dominant antigen best (Eq. 6's argmax).
    pub alpha: Vec<u8>,
    /// The antibody executed (Table 2).
    pub executed: Vec<u8>,
    /// The RL score applied at this iteration to the previous action (NaN at the first).
    pub tau: Vec<f64>,
    /// I_D's 16 concentrations after the iteration, row-major (empty for other systems).
    pub concentrations: Vec<f64>,
    /// The full log's columns (`RunSpec::log_full`); absent from the basic log, whose
    /// serialisation is unchanged by them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub full: Option<FullLog>,
}

/// [`FullLog::rl_verdict`]: the previous action was judged a success.
pub const VERDICT_SUCCESS: i8 = 1;
/// [`FullLog::rl_verdict`]: the previous action was judged a failure.
pub const VERDICT_FAILURE: i8 = 0;
/// [`FullLog::rl_verdict`]: no previous action to judge (the first iteration).
pub const VERDICT_UNSCORED: i8 = -1;

/// The full log's columns, one entry (or 16, row-major: antibody i at `16 * row + i`) per
/// control iteration. Ranks are 1-based positions in the S1 ranking (best first, ties to
/// the lowest index, as the controller ranks): rank 1 is alpha.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct FullLog {
    /// The 16 antibodies by S1, best first (16 per row).
    pub ranking: Vec<u8>,
    /// The S1 rank of the executed antibody, 1..=16.
    pub rank_executed: Vec<u8>,
    /// The S1 rank of I_D's beta (Eq. 12), 1..=16; 0 for systems without a network. I_D
    /// executes beta, so for I_D it equals `rank_executed`.
    pub rank_beta: Vec<u8>,
    /// Eq. (6)'s S1 per antibody (16 per row), every system.
    pub s1: Vec<f64>,
    /// Eq. (7)'s suppression S2 per antibody (16 per row); NaN for systems without a network.
    pub s2: Vec<f64>,
    /// Eq. (8)'s stimulation S3 per antibody (16 per row); NaN without a network.
    pub s3: Vec<f64>,
    /// Eq. (9)'s Sg = S1 - k1 S2 + S3 per antibody (16 per row); NaN without a network.
    pub sg: Vec<f64>,
    /// The dominant antigen's paratope column P[:, dominant] at selection time (after the
    /// RL update of this iteration, before the next): 16 per row.
    pub paratope_dominant: Vec<f64>,
    /// The RL verdict applied at this iteration to the previous action:
    /// [`VERDICT_SUCCESS`], [`VERDICT_FAILURE`] or [`VERDICT_UNSCORED`].
    pub rl_verdict: Vec<i8>,
    /// Antigen 5 presents now ("stalled now").
    pub stalled: Vec<bool>,
    /// Stalled at the previous iteration (false at the first).
    pub stalled_previous: Vec<bool>,
    /// The doors passed when the iteration read its sensors: 0 in the start room, k after
    /// the k-th door in course order (the course segment the robot is in).
    pub doors_passed: Vec<u16>,
    /// The motor command the iteration drove: its linear speed, m/s.
    pub linear: Vec<f64>,
    /// The motor command's turn rate, rad/s (positive to the left).
    pub angular: Vec<f64>,
}

impl FullLog {
    fn with_capacity(n: usize) -> FullLog {
        FullLog {
            ranking: Vec::with_capacity(N * n),
            rank_executed: Vec::with_capacity(n),
            rank_beta: Vec::with_capacity(n),
            s1: Vec::with_capacity(N * n),
            s2: Vec::with_capacity(N * n),
            s3: Vec::with_capacity(N * n),
            sg: Vec::with_capacity(N * n),
            paratope_dominant: Vec::with_capacity(N * n),
            rl_verdict: Vec::with_capacity(n),
            stalled: Vec::with_capacity(n),
            stalled_previous: Vec::with_capacity(n),
            doors_passed: Vec::with_capacity(n),
            linear: Vec::with_capacity(n),
            angular: Vec::with_capacity(n),
        }
    }

    fn push(&mut self, rec: &IterationRecord, paratope: &Paratope, doors_passed: u16) {
        let rank = |antibody: u8| rec.ranking.iter().position(|&a| a == antibody).map_or(0, |k| k as u8 + 1);
        self.ranking.extend_from_slice(&rec.ranking);
        self.rank_executed.push(rank(rec.executed));
        self.rank_beta.push(rec.network.map_or(0, |step| rank(step.beta)));
        self.s1.extend_from_slice(&rec.s1);
        match &rec.network {
            Some(step) => {
                self.s2.extend_from_slice(&step.s2);
                self.s3.extend_from_slice(&step.s3);
                self.sg.extend_from_slice(&step.sg);
            }
            None => {
                for column in [&mut self.s2, &mut self.s3, &mut self.sg] {
                    column.extend_from_slice(&[f64::NAN; N]);
                }
            }
        }
        let d = rec.dominant as usize;
        self.paratope_dominant.extend(paratope.rows().iter().map(|row| row[d]));
        self.rl_verdict.push(match rec.rl {
            None => VERDICT_UNSCORED,
            Some(o) if o.success => VERDICT_SUCCESS,
            Some(_) => VERDICT_FAILURE,
        });
        self.stalled_previous.push(self.stalled.last().copied().unwrap_or(false));
        self.stalled.push(rec.stalled);
        self.doors_passed.push(doors_passed);
    }
}

impl RunLog {
    fn with_capacity(n: usize, id: bool, full: bool) -> RunLog {
        RunLog {
            time: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
            y: Vec::with_capacity(n),
            theta: Vec::with_capacity(n),
            presenting: Vec::with_capacity(n),
            dominant: Vec::with_capacity(n),
            alpha: Vec::with_capacity(n),
            executed: Vec::with_capacity(n),
            tau: Vec::with_capacity(n),
            concentrations: Vec::with_capacity(if id { 16 * n } else { 0 }),
            full: full.then(|| FullLog::with_capacity(n)),
        }
    }

    /// The iterations logged.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no iteration is logged.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

/// What a run returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunOutput {
    /// The run's summary.
    pub summary: RunSummary,
    /// The per-iteration log, when the spec asked for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log: Option<RunLog>,
}

/// The stall antigens' runs over a run's iterations: the iterations stalled, sigma (the
/// number of maximal stalled runs) and the longest run. The run summary and the gym
/// environment's info both count with it, stalls and contacts (blocked intervals) alike.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct StallRuns {
    pub stalled: u32,
    pub sigma: u32,
    current: u32,
    pub longest: u32,
}

impl StallRuns {
    #[inline]
    pub fn push(&mut self, stalled: bool) {
        if stalled {
            self.stalled += 1;
            if self.current == 0 {
                self.sigma += 1;
            }
            self.current += 1;
            self.longest = self.longest.max(self.current);
        } else {
            self.current = 0;
        }
    }
}

/// Running counts behind a [`RunSummary`].
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    iterations: u32,
    stalls: StallRuns,
    /// Blocked intervals (`StepOutcome::blocked`): its `sigma` is the contact onsets.
    contacts: StallRuns,
    differs: u32,
    differs_stall: u32,
    differs_recent: u32,
    recent: u32,
    marker_seen: u32,
    /// [was_alpha][in_stall] -> (successes, judged).
    rl: [[(u32, u32); 2]; 2],
}

impl Tally {
    fn iteration(&mut self, rec: &IterationRecord, marker_seen: bool) {
        self.iterations += 1;
        let stalled = rec.presenting.stalled();
        self.stalls.push(stalled);
        if rec.differs {
            self.differs += 1;
            if stalled {
                self.differs_stall += 1;
            }
            if rec.stall_condition {
                self.differs_recent += 1;
            }
        }
        if rec.stall_condition {
            self.recent += 1;
        }
        if marker_seen {
            self.marker_seen += 1;
        }
        if let Some(o) = rec.rl {
            self.judged(&o);
        }
    }

    fn judged(&mut self, o: &RlOutcome) {
        let cell = &mut self.rl[o.was_alpha as usize][o.in_stall as usize];
        cell.0 += o.success as u32;
        cell.1 += 1;
    }

    fn summary(
        &self,
        count: StallCount,
        completed: bool,
        t: f64,
        distance: f64,
        doors_passed: u32,
        doors_total: u32,
    ) -> RunSummary {
        let rate = |a: u32, b: u32| if b == 0 { f64::NAN } else { a as f64 / b as f64 };
        let sum = |cells: &[(u32, u32)]| cells.iter().fold((0, 0), |acc, c| (acc.0 + c.0, acc.1 + c.1));
        let [alt, alpha] = self.rl;
        let (alt_all, alpha_all) = (sum(&alt), sum(&alpha));
        let stalled = self.stalls.stalled;
        let free = self.iterations - stalled;
        RunSummary {
            completed,
            t,
            sigma: match count {
                StallCount::Episodes => self.stalls.sigma,
                StallCount::Iterations => stalled,
                StallCount::Contacts => self.contacts.sigma,
            },
            stalled_iterations: stalled,
            longest_stall: self.stalls.longest,
            contacts: self.contacts.sigma,
            iterations: self.iterations,
            mu_rate: rate(self.differs, self.iterations),
            mu_rate_stall: rate(self.differs_stall, stalled),
            mu_rate_stall_recent: rate(self.differs_recent, self.recent),
            mu_rate_free: rate(self.differs - self.differs_stall, free),
            stall_share: rate(stalled, self.iterations),
            rl_success_alpha: rate(alpha_all.0, alpha_all.1),
            rl_success_alt: rate(alt_all.0, alt_all.1),
            rl_success_alt_stall: rate(alt[1].0, alt[1].1),
            rl_success_alt_free: rate(alt[0].0, alt[0].1),
            rl_success_alpha_stall: rate(alpha[1].0, alpha[1].1),
            rl_success_alpha_free: rate(alpha[0].0, alpha[0].1),
            distance,
            doors_passed,
            doors_total,
            marker_visible_share: rate(self.marker_seen, self.iterations),
        }
    }
}

/// Runs one episode.
pub fn run(spec: &RunSpec) -> Result<RunOutput, SimError> {
    run_with(spec, RayCaster::default())
}

/// Runs one episode with the laser's and the camera's rays cast by `caster`: the same run,
/// bit for bit, with either ([`Simulation::set_ray_caster`]); for the oracle's tests and the
/// benchmarks.
pub fn run_with(spec: &RunSpec, caster: RayCaster) -> Result<RunOutput, SimError> {
    let mut sim = Simulation::new(Arc::clone(&spec.maze), spec.sim, spec.seed)?;
    sim.set_ray_caster(caster);
    let mut config = ControllerConfig::new(spec.system, spec.paratope.clone());
    config.network = spec.network;
    config.rl = spec.rl;
    config.selection = spec.selection;
    config.variants = spec.variants;
    config.interval = spec.sim.interval;
    config.stall_epsilon = spec.sim.stall_epsilon;
    let mut controller = Controller::new(config, spec.seed)?;
    let mut selector = match (&spec.controller, spec.system) {
        (Some(external), System::External) => Some(external.factory.make(spec.seed)?),
        (None, System::External) => {
            return Err(idio_core::Error::NoSelector("an external controller's run spec needs its controller").into());
        }
        (Some(_), _) => {
            return Err(idio_core::Error::NoSelector("a run of a built-in system takes no external controller").into());
        }
        (None, _) => None,
    };

    let limit = spec.sim.max_iterations();
    let mut log = (spec.log || spec.log_full)
        .then(|| RunLog::with_capacity(limit.min(1 << 20) as usize, spec.system == System::Id, spec.log_full));
    let mut tally = Tally::default();
    for _ in 0..limit {
        let pose = sim.pose();
        let time = sim.time();
        let doors_passed = sim.doors_passed();
        sim.sense()?;
        let summary = sim.summary();
        let marker_seen = !summary.markers.is_empty();
        let (command, rec) = match selector.as_deref_mut() {
            None => controller.step(summary)?,
            Some(selector) => {
                let scans = Scans {
                    time,
                    laser_ranges: sim.laser().ranges(),
                    laser_bearings: sim.laser().bearings(),
                    sonar_ranges: sim.sonars().ranges(),
                };
                controller.step_with(summary, scans, selector)?
            }
        };
        tally.iteration(&rec, marker_seen);
        if let Some(log) = log.as_mut() {
            log.time.push(time);
            log.x.push(pose.x);
            log.y.push(pose.y);
            log.theta.push(pose.theta);
            log.presenting.push(rec.presenting.bits());
            log.dominant.push(rec.dominant);
            log.alpha.push(rec.alpha);
            log.executed.push(rec.executed);
            log.tau.push(rec.rl.map_or(f64::NAN, |o| o.tau));
            if let Some(c) = rec.concentrations {
                log.concentrations.extend_from_slice(&c);
            }
            if let Some(full) = log.full.as_mut() {
                // Learning happens at the start of a step: the paratope now is the one that
                // selected this iteration's antibody.
                // No maze comes near u16::MAX doors; should one, the column saturates
                // rather than panic.
                full.push(&rec, controller.paratope(), u16::try_from(doors_passed).unwrap_or(u16::MAX));
                full.linear.push(command.linear);
                full.angular.push(command.angular);
            }
        }
        let outcome = sim.step(command)?;
        tally.contacts.push(outcome.blocked);
        if outcome.completed {
            break;
        }
    }
    // The last action is scored too: it has no next iteration to do it.
    let summary = sim.sense()?;
    let last = match selector.as_deref_mut() {
        None => controller.finish(summary)?,
        Some(selector) => controller.finish_with(summary, selector)?,
    };
    if let Some(o) = last {
        tally.judged(&o);
    }
    let completed = sim.completed();
    let t = sim.completed_at().unwrap_or(spec.sim.t_max);
    let count = spec.variants.stall_count;
    let summary = tally.summary(count, completed, t, sim.path_length(), sim.doors_passed(), sim.doors_total());
    Ok(RunOutput { summary, log })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_onsets_are_the_maximal_blocked_runs() {
        let mut contacts = StallRuns::default();
        for blocked in [false, true, true, false, true] {
            contacts.push(blocked);
        }
        assert_eq!((contacts.sigma, contacts.stalled, contacts.longest), (2, 3, 2));
    }
}
