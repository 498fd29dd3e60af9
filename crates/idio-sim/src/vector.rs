//! Reinforcement-learning environments over one maze: an agent, not a controller, chooses
//! each control interval's action (an antibody or a motor command), and the environment
//! returns the robot's sensors, a reward and whether the episode is over.
//!
//! [`Env`] is one robot; [`VectorEnv`] steps many in one call on a rayon pool, with
//! Gymnasium's next-step autoreset. Both write their observations into buffers the caller
//! owns (the Python binding's numpy arrays), one row per robot, so a step allocates no
//! buffers (on a pool, rayon boxes the small job that hands a worker its share).
//! Every robot is a pure function of its seed and its actions, so a vector of robots gives
//! the same bits on any thread count as the same robots stepped one by one.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use idio_core::antibody::{ANTIBODIES, MAX_SPEED, Turn, VARIABLE_TURN_CAP_DEG};
use idio_core::antigen::{self, AntigenSet, L};
use idio_core::{Critic, MotorCommand, RlParams, SensorSummary, Variants};

use crate::episode::StallRuns;
use crate::error::SimError;
use crate::maze::Maze;
use crate::pool::{KeptPool, thread_count};
use crate::sim::{SimParams, Simulation};
use crate::sonar::REAR_SONARS;

/// Camera blobs an observation holds unless asked otherwise: the largest first.
pub const DEFAULT_BLOB_SLOTS: usize = 4;
/// The most blob slots an observation may hold.
pub const MAX_BLOB_SLOTS: usize = 64;
/// Numbers per blob slot: visible (1 or 0), bearing (rad), width (rad), range (m).
pub const BLOB_COLUMNS: usize = 4;
/// Numbers of the optional pose: x (m), y (m), heading (rad).
pub const POSE_LEN: usize = 3;
/// The door bonus of the progress reward unless asked otherwise, per door passed.
pub const DEFAULT_DOOR_BONUS: f64 = 1.0;

/// What an agent's step earns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reward {
    /// The RL rule's verdict on the action (`idio_core::rl`, the paper's learning signal):
    /// +1 success, -1 failure.
    Verdict,
    /// Metres gained toward the midpoint of the next door's opening over the interval, plus
    /// `door_bonus` for each door passed in it.
    Progress {
        /// The reward for each door passed.
        door_bonus: f64,
    },
}

/// One robot's action for one control interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Execute antibody k (0-15, Table 2) on the current sensors.
    Antibody(usize),
    /// Drive this command (linear m/s, angular rad/s) within [`command_limits`].
    Command(MotorCommand),
}

/// The box of motor commands an agent may give: (linear, angular) low and high, the span of
/// Table 2's commands (reversing at the slowest antibody speed, forward up to M, turning up
/// to the variable turns' cap either way).
pub fn command_limits() -> ([f64; 2], [f64; 2]) {
    let cap = VARIABLE_TURN_CAP_DEG;
    let (mut v_lo, mut w_max) = (MAX_SPEED, cap);
    for a in &ANTIBODIES {
        v_lo = v_lo.min(a.speed.metres_per_second());
        if let Turn::Fixed(deg) = a.turn {
            w_max = w_max.max(deg.abs());
        }
    }
    ([v_lo, -w_max.to_radians()], [MAX_SPEED, w_max.to_radians()])
}

/// Everything an environment is made of beside its maze.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvConfig {
    /// The simulator's parameters.
    pub sim: SimParams,
    /// What a step rewards.
    pub reward: Reward,
    /// Camera blobs per observation (the largest first; empty slots are zeros).
    pub blob_slots: usize,
    /// Whether the observation holds the pose (privileged information).
    pub pose: bool,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig { sim: SimParams::DEFAULT, reward: Reward::Verdict, blob_slots: DEFAULT_BLOB_SLOTS, pose: false }
    }
}

impl EnvConfig {
    /// Checks every setting (the simulator's, the blob slots, the door bonus), naming the
    /// first one out of range.
    pub fn validate(&self) -> Result<(), SimError> {
        self.sim.validate()?;
        if self.blob_slots == 0 || self.blob_slots > MAX_BLOB_SLOTS {
            return Err(SimError::InvalidParam {
                name: "blobs",
                value: self.blob_slots as f64,
                reason: "must be an integer in [1, 64]",
            });
        }
        if let Reward::Progress { door_bonus } = self.reward
            && !(door_bonus.is_finite() && door_bonus.abs() <= 1e6)
        {
            return Err(SimError::InvalidParam {
                name: "door_bonus",
                value: door_bonus,
                reason: "must be finite, at most 1e6 either way",
            });
        }
        Ok(())
    }

    /// The float row of one observation: [laser | sonars | blobs | pose], in this order.
    pub fn layout(&self) -> FloatLayout {
        let laser = self.sim.laser.samples;
        let blobs = self.blob_slots * BLOB_COLUMNS;
        let pose = if self.pose { POSE_LEN } else { 0 };
        FloatLayout { laser, sonar: REAR_SONARS, blobs, pose }
    }
}

/// Lengths of the parts of an observation's float row, in row order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FloatLayout {
    /// The laser's ranges: one per sample.
    pub laser: usize,
    /// The rear sonars' ranges.
    pub sonar: usize,
    /// The camera's blob slots, their columns each.
    pub blobs: usize,
    /// The pose (x, y, theta) when the observation holds it, else 0.
    pub pose: usize,
}

impl FloatLayout {
    /// The row's length: every part's.
    pub fn width(&self) -> usize {
        self.laser + self.sonar + self.blobs + self.pose
    }
}

/// One robot's observation buffers: the float row ([`EnvConfig::layout`]), the presenting
/// antigens (1 or 0 each) and the stall flag.
#[derive(Debug)]
pub struct ObsMut<'a> {
    /// The float row.
    pub floats: &'a mut [f32],
    /// The eight antigens, 1 presenting, 0 not.
    pub antigens: &'a mut [i8],
    /// 1 when the robot is stalled now, else 0.
    pub stall: &'a mut i64,
}

/// The info of an episode so far, one number per [`INFO_FIELDS`] entry.
pub const INFO_FIELDS: [(&str, InfoKind); 15] = [
    ("completed", InfoKind::Bool),
    ("T", InfoKind::Float),
    ("iterations", InfoKind::Int),
    ("sigma", InfoKind::Int),
    ("stalled_iterations", InfoKind::Int),
    ("longest_stall", InfoKind::Int),
    ("contacts", InfoKind::Int),
    ("stall_share", InfoKind::Float),
    ("distance", InfoKind::Float),
    ("doors_passed", InfoKind::Int),
    ("doors_total", InfoKind::Int),
    ("marker_visible_share", InfoKind::Float),
    ("rl_success", InfoKind::Float),
    ("verdict", InfoKind::Int),
    ("episode_return", InfoKind::Float),
];

/// How an info number reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InfoKind {
    /// 1 true, 0 false.
    Bool,
    /// A whole number.
    Int,
    /// A real number (NaN when a rate has no sample).
    Float,
}

impl InfoKind {
    /// The kind's name: `bool`, `int` or `float`.
    pub fn name(self) -> &'static str {
        match self {
            InfoKind::Bool => "bool",
            InfoKind::Int => "int",
            InfoKind::Float => "float",
        }
    }
}

/// What a step returns besides the observation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepResult {
    /// The step's reward, as [`EnvConfig::reward`] says.
    pub reward: f64,
    /// The last door was passed.
    pub terminated: bool,
    /// `t_max` was used up without completing the course.
    pub truncated: bool,
}

/// Counts behind the info, as the episode runner's summary counts them: per iteration, on
/// the sensors the action was chosen on.
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    iterations: u32,
    stalls: StallRuns,
    /// Blocked intervals: its `sigma` is the contact onsets.
    contacts: StallRuns,
    marker_seen: u32,
    judged: u32,
    successes: u32,
    verdict: i8,
    episode_return: f64,
}

/// One robot in one maze, stepped by an agent.
#[derive(Debug, Clone)]
pub struct Env {
    sim: Simulation,
    config: EnvConfig,
    critic: Critic,
    /// The antigens of the current sensors (the stall judged from the last interval).
    presenting: AntigenSet,
    stalled: bool,
    tally: Tally,
}

impl Env {
    /// A robot reset with `seed` to the maze's (jittered) start.
    pub fn new(maze: Arc<Maze>, config: EnvConfig, seed: u64) -> Result<Env, SimError> {
        config.validate()?;
        let sim = Simulation::new(maze, config.sim, seed)?;
        let critic = Critic::new(config.sim.interval, RlParams::default(), Variants::DEFAULT);
        let mut env =
            Env { sim, config, critic, presenting: AntigenSet::EMPTY, stalled: false, tally: Tally::default() };
        env.start()?;
        Ok(env)
    }

    /// The environment's settings.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The simulation it steps.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// A new episode from seed `seed`'s streams (start jitter, sensor noise).
    pub fn reset(&mut self, seed: u64) -> Result<(), SimError> {
        self.sim.reset(seed, None)?;
        self.start()
    }

    fn start(&mut self) -> Result<(), SimError> {
        self.critic.reset();
        self.tally = Tally::default();
        self.stalled = false;
        let summary = self.sim.sense()?;
        self.presenting = antigen::detect(summary, false);
        Ok(())
    }

    /// Whether the episode is over (the course completed or `t_max` used up).
    pub fn done(&self) -> bool {
        self.sim.done()
    }

    /// One control interval of `action`.
    pub fn step(&mut self, action: Action) -> Result<StepResult, SimError> {
        let summary = self.sim.summary();
        let (command, executed) = match action {
            Action::Antibody(k) => {
                if k >= idio_core::N {
                    return Err(SimError::InvalidAntibody(k));
                }
                (idio_core::antibody::action(k, summary, self.config.sim.interval), Some(k as u8))
            }
            Action::Command(c) => (check_command(c)?, None),
        };
        let no_marker = summary.markers.is_empty();
        self.critic.chosen(summary, self.presenting, executed, command.angular);
        self.count(no_marker);
        let next_door = self.next_door_distance();
        let outcome = self.sim.step(command)?;
        self.tally.contacts.push(outcome.blocked);
        let summary = self.sim.sense()?;
        self.stalled = outcome.stalled;
        self.presenting = antigen::detect(summary, outcome.stalled);
        let success = self.critic.judge(summary, self.presenting);
        let verdict = match success {
            Some(true) => 1,
            Some(false) => -1,
            None => 0,
        };
        self.tally.verdict = verdict;
        self.tally.judged += success.is_some() as u32;
        self.tally.successes += (success == Some(true)) as u32;
        let reward = match self.config.reward {
            Reward::Verdict => f64::from(verdict),
            Reward::Progress { door_bonus } => {
                let door = next_door.map_or(0.0, |(k, before)| before - self.door_distance(k));
                door + door_bonus * f64::from(outcome.doors_closed)
            }
        };
        self.tally.episode_return += reward;
        let terminated = self.sim.completed();
        Ok(StepResult { reward, terminated, truncated: !terminated && self.sim.done() })
    }

    fn count(&mut self, no_marker: bool) {
        let t = &mut self.tally;
        t.iterations += 1;
        t.stalls.push(self.presenting.stalled());
        t.marker_seen += !no_marker as u32;
    }

    /// The next door and the centre of rotation's distance to its opening's midpoint.
    fn next_door_distance(&self) -> Option<(usize, f64)> {
        let k = self.sim.doors_passed() as usize;
        (k < self.sim.maze().doors.len()).then(|| (k, self.door_distance(k)))
    }

    fn door_distance(&self, k: usize) -> f64 {
        let [a, b] = self.sim.maze().doors[k].opening;
        let p = self.sim.pose();
        (p.x - 0.5 * (a[0] + b[0])).hypot(p.y - 0.5 * (a[1] + b[1]))
    }

    /// Writes the current observation into `out` (sized by [`EnvConfig::layout`]).
    pub fn observe(&self, out: ObsMut<'_>) {
        let layout = self.config.layout();
        let (laser, rest) = out.floats.split_at_mut(layout.laser);
        let (sonar, rest) = rest.split_at_mut(layout.sonar);
        let (blobs, pose) = rest.split_at_mut(layout.blobs);
        for (o, r) in laser.iter_mut().zip(self.sim.laser().ranges()) {
            *o = *r as f32;
        }
        for (o, r) in sonar.iter_mut().zip(self.sim.sonars().ranges()) {
            *o = *r as f32;
        }
        write_blobs(self.sim.summary(), blobs);
        if !pose.is_empty() {
            let p = self.sim.pose();
            pose.copy_from_slice(&[p.x as f32, p.y as f32, p.theta as f32]);
        }
        for (k, o) in out.antigens.iter_mut().enumerate().take(L) {
            *o = self.presenting.contains(k as u8) as i8;
        }
        *out.stall = self.stalled as i64;
    }

    /// The episode so far, one number per [`INFO_FIELDS`] entry (NaN for a share without a
    /// sample).
    pub fn info(&self, out: &mut [f64]) {
        let t = &self.tally;
        let rate = |a: u32, b: u32| if b == 0 { f64::NAN } else { f64::from(a) / f64::from(b) };
        let values = [
            f64::from(u8::from(self.sim.completed())),
            self.sim.time(),
            f64::from(t.iterations),
            f64::from(t.stalls.sigma),
            f64::from(t.stalls.stalled),
            f64::from(t.stalls.longest),
            f64::from(t.contacts.sigma),
            rate(t.stalls.stalled, t.iterations),
            self.sim.path_length(),
            f64::from(self.sim.doors_passed()),
            f64::from(self.sim.doors_total()),
            rate(t.marker_seen, t.iterations),
            rate(t.successes, t.judged),
            f64::from(t.verdict),
            t.episode_return,
        ];
        for (o, v) in out.iter_mut().zip(values) {
            *o = v;
        }
    }
}

/// A motor command inside [`command_limits`] (finite), else an error naming the axis.
fn check_command(c: MotorCommand) -> Result<MotorCommand, SimError> {
    let (lo, hi) = command_limits();
    for (name, value, k) in [("linear", c.linear, 0), ("angular", c.angular, 1)] {
        if !(value.is_finite() && value >= lo[k] && value <= hi[k]) {
            return Err(SimError::InvalidParam {
                name,
                value,
                reason: "a command action must lie in the action space's box",
            });
        }
    }
    Ok(c)
}

/// The widest blobs first (ties keep the camera's order, as the controller's largest marker
/// does), as rows of (1, bearing, width, range); unused rows are zeros.
fn write_blobs(summary: &SensorSummary, out: &mut [f32]) {
    out.fill(0.0);
    let slots = out.len() / BLOB_COLUMNS;
    let mut filled = 0;
    for m in &summary.markers {
        // Insertion into the slots by width: strictly wider blobs move ahead.
        let width = m.width as f32;
        let at = (0..filled).find(|&s| out[s * BLOB_COLUMNS + 2] < width);
        let at = match at {
            Some(s) => s,
            None if filled < slots => filled,
            None => continue,
        };
        let end = (filled + 1).min(slots);
        out.copy_within(at * BLOB_COLUMNS..(end - 1) * BLOB_COLUMNS, (at + 1) * BLOB_COLUMNS);
        out[at * BLOB_COLUMNS..(at + 1) * BLOB_COLUMNS].copy_from_slice(&[
            1.0,
            m.bearing as f32,
            width,
            m.range as f32,
        ]);
        filled = end;
    }
}

/// The actions of a vector's robots, one per robot.
#[derive(Debug, Clone, Copy)]
pub enum Actions<'a> {
    /// Antibody indices.
    Antibodies(&'a [i64]),
    /// (linear, angular) pairs, row-major.
    Commands(&'a [f32]),
}

impl Actions<'_> {
    fn len(&self) -> usize {
        match self {
            Actions::Antibodies(a) => a.len(),
            Actions::Commands(c) => c.len() / 2,
        }
    }

    fn get(&self, i: usize) -> Result<Action, SimError> {
        match self {
            Actions::Antibodies(a) => {
                let k = a[i];
                if !(0..idio_core::N as i64).contains(&k) {
                    return Err(SimError::InvalidParam {
                        name: "actions",
                        value: k as f64,
                        reason: "an antibody index must be in 0..16",
                    });
                }
                Ok(Action::Antibody(k as usize))
            }
            Actions::Commands(c) => {
                // The box's float32 bounds are the f64 limits rounded to nearest, so a command
                // on a float32 bound lies up to half an ulp outside the f64 box: it is taken
                // as the limit itself.
                let (lo, hi) = command_limits();
                let mut v = [0.0; 2];
                for (k, name) in ["linear", "angular"].into_iter().enumerate() {
                    let x = c[2 * i + k];
                    if !(x.is_finite() && x >= lo[k] as f32 && x <= hi[k] as f32) {
                        return Err(SimError::InvalidParam {
                            name,
                            value: f64::from(x),
                            reason: "a command action must lie in the action space's box",
                        });
                    }
                    v[k] = f64::from(x).clamp(lo[k], hi[k]);
                }
                Ok(Action::Command(MotorCommand { linear: v[0], angular: v[1] }))
            }
        }
    }
}

/// The output buffers of a vector step, one row (or element) per robot.
#[derive(Debug)]
pub struct VectorOut<'a> {
    /// Rows of [`EnvConfig::layout`]'s width.
    pub floats: &'a mut [f32],
    /// Rows of 8.
    pub antigens: &'a mut [i8],
    /// Whether each robot is stalled now (1 or 0).
    pub stall: &'a mut [i64],
    /// Each robot's reward.
    pub reward: &'a mut [f64],
    /// Whether each robot passed its last door at this step.
    pub terminated: &'a mut [bool],
    /// Whether each robot used up `t_max` at this step without completing the course.
    pub truncated: &'a mut [bool],
    /// Rows of [`INFO_FIELDS`]'s length.
    pub info: &'a mut [f64],
}

/// Output buffers a vector step can write into, owned (for Rust callers; the Python binding
/// lends its numpy arrays instead): `n` robots' rows for `config`'s layout.
#[derive(Debug, Clone, PartialEq)]
pub struct VectorBuffers {
    /// As [`VectorOut::floats`].
    pub floats: Vec<f32>,
    /// As [`VectorOut::antigens`].
    pub antigens: Vec<i8>,
    /// As [`VectorOut::stall`].
    pub stall: Vec<i64>,
    /// As [`VectorOut::reward`].
    pub reward: Vec<f64>,
    /// As [`VectorOut::terminated`].
    pub terminated: Vec<bool>,
    /// As [`VectorOut::truncated`].
    pub truncated: Vec<bool>,
    /// As [`VectorOut::info`].
    pub info: Vec<f64>,
}

impl VectorBuffers {
    /// Zeroed buffers for `n` robots of `config`'s layout.
    pub fn new(n: usize, config: &EnvConfig) -> VectorBuffers {
        VectorBuffers {
            floats: vec![0.0; n * config.layout().width()],
            antigens: vec![0; n * L],
            stall: vec![0; n],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            info: vec![0.0; n * INFO_FIELDS.len()],
        }
    }

    /// The buffers as a step's output.
    pub fn out(&mut self) -> VectorOut<'_> {
        VectorOut {
            floats: &mut self.floats,
            antigens: &mut self.antigens,
            stall: &mut self.stall,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            info: &mut self.info,
        }
    }
}

/// An upper estimate of one robot's memory in a vector env: the robot's own state (its
/// physics sets, sensors and controller) and the maze's solids it copies. Measured as 46 KiB
/// (M1) to 174 KiB (bench-open240, 244 solids); the estimate rounds both terms up.
pub fn robot_bytes(maze: &Maze) -> u64 {
    const BASE: u64 = 48 << 10;
    const PER_SOLID: u64 = 1 << 10;
    BASE + PER_SOLID * maze.world().solid_count() as u64
}

/// Refuses a vector env whose estimated memory is more than `available` bytes (none known:
/// no check), before any robot is built.
pub fn check_memory(maze: &Maze, robots: usize, available: Option<u64>) -> Result<(), SimError> {
    let need = (robots as u64).saturating_mul(robot_bytes(maze));
    match available {
        Some(available) if need > available => Err(SimError::TooManyRobots { robots: robots as u64, need, available }),
        _ => Ok(()),
    }
}

/// Many robots in one maze, stepped together.
#[derive(Debug)]
pub struct VectorEnv {
    envs: Vec<Env>,
    /// The robot's episode ended at the last step: the next step resets it.
    needs_reset: Vec<bool>,
    threads: usize,
    /// The `threads - 1` workers that share a step with the calling thread.
    pool: Option<KeptPool>,
}

impl VectorEnv {
    /// `n` robots (at least one), each reset with its seed from `seeds`; `threads` is the
    /// step's thread count (1: the calling thread; 0: one per core).
    pub fn new(maze: Arc<Maze>, config: EnvConfig, seeds: &[u64], threads: usize) -> Result<VectorEnv, SimError> {
        if seeds.is_empty() {
            return Err(SimError::InvalidParam { name: "num_envs", value: 0.0, reason: "must be at least 1" });
        }
        check_memory(&maze, seeds.len(), crate::memory::available())?;
        let envs = seeds.iter().map(|&s| Env::new(Arc::clone(&maze), config, s)).collect::<Result<Vec<_>, _>>()?;
        let threads = thread_count(threads);
        // The calling thread steps robots too (it would only wait otherwise), so the pool
        // holds the other threads.
        let pool = if threads > 1 { Some(KeptPool::new(threads - 1)) } else { None };
        Ok(VectorEnv { needs_reset: vec![false; envs.len()], envs, threads, pool })
    }

    /// The robots.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there is no robot.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The threads that step the robots (the calling thread among them).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The robots' settings (one for all).
    pub fn config(&self) -> &EnvConfig {
        self.envs[0].config()
    }

    /// Robot `i`'s environment.
    pub fn env(&self, i: usize) -> &Env {
        &self.envs[i]
    }

    fn check(&self, out: &VectorOut<'_>, rows: usize) {
        let n = self.envs.len();
        let width = self.config().layout().width();
        let sizes = [
            (out.floats.len(), n * width),
            (out.antigens.len(), n * L),
            (out.stall.len(), n),
            (out.reward.len(), n),
            (out.terminated.len(), n),
            (out.truncated.len(), n),
            (out.info.len(), n * INFO_FIELDS.len()),
            (rows, n),
        ];
        for (k, (got, want)) in sizes.iter().enumerate() {
            assert_eq!(got, want, "vector buffer {k} has the wrong size");
        }
    }

    /// Resets every robot with its seed and writes the first observations (rewards 0,
    /// nothing terminated or truncated).
    pub fn reset(&mut self, seeds: &[u64], out: VectorOut<'_>) -> Result<(), SimError> {
        self.check(&out, seeds.len());
        self.run(out, |env, reset, i| {
            env.reset(seeds[i])?;
            *reset = false;
            Ok(StepResult::default())
        })
    }

    /// One control interval of every robot. A robot whose episode ended at the last step is
    /// reset instead, with its seed from `next_seeds` (its action is ignored; reward 0,
    /// nothing terminated or truncated): Gymnasium's next-step autoreset.
    pub fn step(&mut self, actions: Actions<'_>, next_seeds: &[u64], out: VectorOut<'_>) -> Result<(), SimError> {
        self.check(&out, actions.len());
        self.check(&out, next_seeds.len());
        for i in 0..self.envs.len() {
            if !self.needs_reset[i] {
                actions.get(i)?;
            }
        }
        self.run(out, |env, reset, i| {
            if *reset {
                env.reset(next_seeds[i])?;
                *reset = false;
                return Ok(StepResult::default());
            }
            let r = env.step(actions.get(i)?)?;
            *reset = r.terminated || r.truncated;
            Ok(r)
        })
    }

    /// `f` on every robot (with its reset flag and index), then its observation and info
    /// written to its rows. With a pool, the calling thread and the pool's workers take
    /// chunks of robots from one queue until none is left: the caller starts at once instead
    /// of waiting for sleeping workers to wake, and whoever is free takes the next chunk, so
    /// robots that autoreset (cheap) or finish late do not leave a thread idle. The caller
    /// takes from the front and the workers from the back, so from step to step a robot is
    /// mostly stepped by the same thread and its state stays in that core's cache. Which
    /// thread steps a robot changes none of its bits. On an error no further chunk is handed
    /// out, and the error of the lowest-numbered robot that failed is returned.
    fn run<F>(&mut self, out: VectorOut<'_>, f: F) -> Result<(), SimError>
    where
        F: Fn(&mut Env, &mut bool, usize) -> Result<StepResult, SimError> + Sync,
    {
        let n = self.envs.len();
        let width = self.config().layout().width();
        let fields = INFO_FIELDS.len();
        let chunk = chunk_len(n, self.threads);
        let VectorOut { floats, antigens, stall, reward, terminated, truncated, info } = out;
        let chunks = self
            .envs
            .chunks_mut(chunk)
            .zip(self.needs_reset.chunks_mut(chunk))
            .zip(floats.chunks_mut(chunk * width))
            .zip(antigens.chunks_mut(chunk * L))
            .zip(stall.chunks_mut(chunk))
            .zip(reward.chunks_mut(chunk))
            .zip(terminated.chunks_mut(chunk))
            .zip(truncated.chunks_mut(chunk))
            .zip(info.chunks_mut(chunk * fields))
            .enumerate();
        let queue = Mutex::new(chunks);
        let failed: Mutex<Option<(usize, SimError)>> = Mutex::new(None);
        let stop = AtomicBool::new(false);
        let drain = |from_back: bool| {
            while !stop.load(Ordering::Relaxed) {
                let mut queue = queue.lock().unwrap_or_else(PoisonError::into_inner);
                let next = if from_back { queue.next_back() } else { queue.next() };
                drop(queue);
                let Some((
                    k,
                    ((((((((envs, resets), floats), antigens), stall), reward), terminated), truncated), info),
                )) = next
                else {
                    return;
                };
                let rows = envs
                    .iter_mut()
                    .zip(resets.iter_mut())
                    .zip(floats.chunks_mut(width))
                    .zip(antigens.chunks_mut(L))
                    .zip(stall.iter_mut())
                    .zip(reward.iter_mut())
                    .zip(terminated.iter_mut())
                    .zip(truncated.iter_mut())
                    .zip(info.chunks_mut(fields));
                for (j, ((((((((env, reset), floats), antigens), stall), reward), terminated), truncated), info)) in
                    rows.enumerate()
                {
                    let i = k * chunk + j;
                    match f(env, reset, i) {
                        Ok(r) => {
                            env.observe(ObsMut { floats, antigens, stall });
                            env.info(info);
                            (*reward, *terminated, *truncated) = (r.reward, r.terminated, r.truncated);
                        }
                        Err(e) => {
                            stop.store(true, Ordering::Relaxed);
                            let mut failed = failed.lock().unwrap_or_else(PoisonError::into_inner);
                            if failed.as_ref().is_none_or(|(at, _)| i < *at) {
                                *failed = Some((i, e));
                            }
                            return;
                        }
                    }
                }
            }
        };
        match self.pool.as_mut().and_then(KeptPool::current) {
            // On a worker of this pool (a step inside the caller's own parallel work), the
            // helpers' shares may wait in the caller's own queue, which rayon's scope runs
            // when the caller's share is done: watching for them would only delay that, and
            // the workers are awake already.
            Some(pool) if pool.current_thread_index().is_some() => pool.in_place_scope(|s| {
                for _ in 1..self.threads {
                    s.spawn(|_| drain(true));
                }
                drain(false);
            }),
            Some(pool) => {
                let begun = STEPS_BEGUN.fetch_add(1, Ordering::AcqRel) + 1;
                let helping = AtomicUsize::new(self.threads - 1);
                pool.in_place_scope(|s| {
                    for _ in 1..self.threads {
                        s.spawn(|_| {
                            let _done = Helped(&helping);
                            drain(true);
                        });
                    }
                    drain(false);
                    // The workers are finishing their last chunks, a robot's step at most:
                    // waiting for them on the scope's lock would add a wake-up of this thread
                    // about as long, so it watches them finish instead (for a while: a worker
                    // busy elsewhere is waited for on the lock).
                    let deadline = Instant::now() + KEEP_AWAKE;
                    spin_while(|| helping.load(Ordering::Acquire) > 0, Some(deadline));
                });
                // A sleeping worker takes tens of microseconds to wake (on a virtual machine
                // especially), a tenth of a step of 64 robots on two threads: the workers
                // spin until the next step begins, for a while, so that a caller stepping in
                // a loop finds them awake.
                for _ in 1..self.threads {
                    pool.spawn(move || {
                        let deadline = Instant::now() + KEEP_AWAKE;
                        spin_while(|| STEPS_BEGUN.load(Ordering::Acquire) == begun, Some(deadline));
                    });
                }
            }
            None => drain(false),
        }
        match failed.into_inner().unwrap_or_else(PoisonError::into_inner) {
            Some((_, e)) => Err(e),
            None => Ok(()),
        }
    }
}

/// Vector steps (and resets) begun on a pool, by any vector: a worker kept awake after one
/// spins until the next begins.
static STEPS_BEGUN: AtomicU64 = AtomicU64::new(0);

/// How long a pool's workers stay awake after a step, waiting for the next: longer than a
/// loop's Python or agent work between steps usually is, and short enough that a caller
/// that has stopped stepping loses little.
const KEEP_AWAKE: Duration = Duration::from_micros(100);

/// A worker's share of a step is over (even by a panic, which the scope passes on).
struct Helped<'a>(&'a AtomicUsize);

impl Drop for Helped<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Release);
    }
}

/// Spins (yielding the core now and then, so other threads of the machine can run) while
/// `busy` holds, until `deadline` if there is one.
fn spin_while(busy: impl Fn() -> bool, deadline: Option<Instant>) {
    let mut spins = 0u32;
    while busy() {
        spins = spins.wrapping_add(1);
        if spins % 64 == 0 {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return;
            }
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Robots per chunk of a step's queue: one while the robots are few, so the threads end
/// within one robot's step of each other; more when there are many, so taking a chunk costs
/// nothing beside stepping it.
fn chunk_len(robots: usize, threads: usize) -> usize {
    (robots / (64 * threads.max(1))).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use idio_core::MarkerObservation;

    #[test]
    fn a_step_from_inside_its_own_pool_finishes_with_the_same_bits() {
        // A vector of 2 threads uses the pool of 1 worker: stepped from that worker, the
        // helper's share waits in the caller's own queue until the caller runs it itself.
        let maze = Arc::new(crate::builtin::load("m1").expect("m1 loads"));
        let config = EnvConfig::default();
        let n = 6;
        let seeds: Vec<u64> = (0..n as u64).collect();
        let step = |v: &mut VectorEnv| {
            let mut buffers = VectorBuffers::new(n, &config);
            v.step(Actions::Antibodies(&[3; 6]), &seeds, buffers.out()).expect("a step");
            buffers.floats
        };
        let mut alone = VectorEnv::new(Arc::clone(&maze), config, &seeds, 1).expect("a vector");
        let mut shared = VectorEnv::new(maze, config, &seeds, 2).expect("a vector");
        let pool = crate::pool::pool(1).expect("a pool");
        let inside = pool.install(|| {
            assert!(pool.current_thread_index().is_some());
            step(&mut shared)
        });
        assert_eq!(inside, step(&mut alone));
    }

    #[test]
    fn a_vector_env_larger_than_the_memory_left_is_refused_before_it_is_built() {
        let maze = crate::builtin::load("m1").expect("m1 loads");
        let per_robot = robot_bytes(&maze);
        assert!(per_robot >= 46 << 10, "below the measured 46 KiB a robot in M1");
        assert!(check_memory(&maze, 1000, Some(1000 * per_robot)).is_ok());
        let err = check_memory(&maze, 1001, Some(1000 * per_robot)).expect_err("over the memory left");
        assert!(matches!(err, SimError::TooManyRobots { robots: 1001, .. }));
        assert!(err.to_string().starts_with("num_envs = 1001: the vector env would need about"), "{err}");
        assert!(check_memory(&maze, usize::MAX, None).is_ok(), "nothing known: no refusal");
        let busy = crate::builtin::load("bench-open240").expect("bench-open240 loads");
        assert!(robot_bytes(&busy) > per_robot + (200 << 10), "its solids are counted");
    }

    #[test]
    fn the_command_box_spans_table_2() {
        let (lo, hi) = command_limits();
        assert_eq!(lo[0], -0.15);
        assert_eq!(hi[0], 2.0);
        assert_eq!(hi[1], 90f64.to_radians());
        assert_eq!(lo[1], -hi[1]);
    }

    #[test]
    fn blobs_are_written_widest_first_and_ties_keep_the_camera_order() {
        let m = |bearing: f64, width: f64| MarkerObservation { bearing, width, range: 1.0 };
        let mut s =
            crate::sim::Simulation::new(Arc::new(crate::builtin::load("m1").expect("m1 loads")), SimParams::exact(), 0)
                .expect("a simulation")
                .summary()
                .clone();
        s.markers = vec![m(0.1, 0.2), m(0.2, 0.5), m(0.3, 0.2), m(0.4, 0.7), m(0.5, 0.1)];
        let mut out = [9.0f32; 3 * BLOB_COLUMNS];
        write_blobs(&s, &mut out);
        let bearings: Vec<f32> = out.chunks(BLOB_COLUMNS).map(|r| r[1]).collect();
        assert_eq!(bearings, vec![0.4, 0.2, 0.1]);
        assert!(out.chunks(BLOB_COLUMNS).all(|r| r[0] == 1.0));
        s.markers.truncate(1);
        write_blobs(&s, &mut out);
        assert_eq!(&out[BLOB_COLUMNS..], &[0.0; 2 * BLOB_COLUMNS]);
    }
}
