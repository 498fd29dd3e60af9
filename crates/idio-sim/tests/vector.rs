//! The agent's environments: an episode driven by a controller's own choices is the
//! controller's run (poses, antigens, RL verdicts), and a vector of robots gives the bits of
//! the same robots stepped one by one, autoresets included, on any thread count.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use idio_core::{L, Paratope, System};
use idio_sim::vector::{INFO_FIELDS, ObsMut, VectorBuffers};
use idio_sim::{Action, Actions, Env, EnvConfig, Reward, RunSpec, SimParams, VectorEnv, run};

fn observation(env: &Env) -> (Vec<f32>, Vec<i8>, i64) {
    let width = env.config().layout().width();
    let (mut floats, mut antigens, mut stall) = (vec![0.0; width], vec![0; L], 0);
    env.observe(ObsMut { floats: &mut floats, antigens: &mut antigens, stall: &mut stall });
    (floats, antigens, stall)
}

#[test]
fn an_episode_of_a_controllers_choices_is_its_run() {
    let m1 = common::load("m1.toml");
    for (system, seed) in [(System::Id, 3), (System::R8, 5)] {
        let mut spec = RunSpec::new(Arc::clone(&m1), system, Paratope::builtin("D1").unwrap(), seed);
        spec.sim = SimParams { t_max: 120.0, ..SimParams::default() };
        spec.log_full = true;
        let log = run(&spec).unwrap().log.unwrap();
        let full = log.full.as_ref().unwrap();
        let config = EnvConfig { sim: spec.sim, pose: true, ..EnvConfig::default() };
        let mut env = Env::new(Arc::clone(&m1), config, seed).unwrap();
        let mut verdicts = 0;
        for t in 0..log.len() {
            let p = env.simulation().pose();
            assert_eq!((p.x, p.y, p.theta), (log.x[t], log.y[t], log.theta[t]), "{system:?} pose at {t}");
            let (_, antigens, _) = observation(&env);
            let bits = antigens.iter().enumerate().fold(0u8, |b, (k, &a)| b | ((a as u8) << k));
            assert_eq!(bits, log.presenting[t], "{system:?} antigens at {t}");
            if t > 0 {
                // The verdict on the previous action is the one the controller learnt from.
                let mut info = [0.0; INFO_FIELDS.len()];
                env.info(&mut info);
                let verdict = info[INFO_FIELDS.iter().position(|f| f.0 == "verdict").unwrap()];
                let logged = if full.rl_verdict[t] == 1 { 1.0 } else { -1.0 };
                assert_eq!(verdict, logged, "{system:?} verdict at {t}");
                verdicts += 1;
            }
            let r = env.step(Action::Antibody(log.executed[t] as usize)).unwrap();
            assert!(r.reward == 1.0 || r.reward == -1.0);
        }
        assert!(verdicts > 50, "{verdicts}");
    }
}

/// One robot's trajectory of observations, rewards and flags over `steps` steps, with
/// autoresets drawn from `seeds` in order.
type Trace = Vec<(Vec<f32>, Vec<i8>, i64, u64, bool, bool)>;

fn single(config: EnvConfig, seeds: &[u64], actions: &[usize]) -> Trace {
    let mut env = Env::new(common::load("m1.toml"), config, seeds[0]).unwrap();
    let mut next = 1;
    let mut out = Vec::new();
    let mut over = false;
    for &a in actions {
        let (reward, terminated, truncated) = if over {
            env.reset(seeds[next]).unwrap();
            next += 1;
            over = false;
            (0.0f64, false, false)
        } else {
            let r = env.step(Action::Antibody(a)).unwrap();
            over = r.terminated || r.truncated;
            (r.reward, r.terminated, r.truncated)
        };
        let (f, an, s) = observation(&env);
        out.push((f, an, s, reward.to_bits(), terminated, truncated));
    }
    out
}

#[test]
fn a_vector_steps_the_robots_of_single_environments_on_any_thread_count() {
    let config = EnvConfig {
        sim: SimParams { t_max: 6.0, ..SimParams::default() },
        reward: Reward::Progress { door_bonus: 5.0 },
        ..EnvConfig::default()
    };
    let n = 5;
    let steps = 40;
    // Each robot's seeds: its first episode's, then one per autoreset.
    let seeds: Vec<Vec<u64>> = (0..n as u64).map(|i| (0..8).map(|e| 1000 * i + e).collect()).collect();
    let actions: Vec<Vec<usize>> = (0..n).map(|i| (0..steps).map(|t| (3 * t + i) % 16).collect()).collect();
    let expected: Vec<Trace> = (0..n).map(|i| single(config, &seeds[i], &actions[i])).collect();
    for threads in [1, 2, 3] {
        let first: Vec<u64> = seeds.iter().map(|s| s[0]).collect();
        let mut v = VectorEnv::new(common::load("m1.toml"), config, &first, threads).unwrap();
        let width = config.layout().width();
        let mut b = VectorBuffers::new(n, &config);
        let mut used = vec![1usize; n];
        let mut next_seeds: Vec<u64> = (0..n).map(|i| seeds[i][1]).collect();
        for t in 0..steps {
            let a: Vec<i64> = (0..n).map(|i| actions[i][t] as i64).collect();
            v.step(Actions::Antibodies(&a), &next_seeds, b.out()).unwrap();
            for i in 0..n {
                let e = &expected[i][t];
                assert_eq!(&b.floats[i * width..(i + 1) * width], &e.0[..], "threads {threads} robot {i} step {t}");
                assert_eq!(&b.antigens[i * L..(i + 1) * L], &e.1[..]);
                assert_eq!((b.stall[i], b.reward[i].to_bits(), b.terminated[i], b.truncated[i]), (e.2, e.3, e.4, e.5));
                if b.terminated[i] || b.truncated[i] {
                    used[i] += 1;
                    next_seeds[i] = seeds[i][used[i] - 1];
                }
            }
        }
        // 6 s episodes of 12 steps: every robot was reset at least twice.
        assert!(used.iter().all(|&u| u >= 3), "{used:?}");
    }
}

#[test]
fn a_bad_action_names_itself() {
    let mut env = Env::new(common::load("m1.toml"), EnvConfig::default(), 1).unwrap();
    let e = env.step(Action::Antibody(16)).unwrap_err().to_string();
    assert!(e.contains("16"), "{e}");
    let cmd = idio_core::MotorCommand { linear: 3.0, angular: 0.0 };
    let e = env.step(Action::Command(cmd)).unwrap_err().to_string();
    assert!(e.contains("linear") && e.contains('3'), "{e}");
}

/// Every output of `steps` steps of `n` robots on `threads` threads, step by step.
fn vector_outputs(config: EnvConfig, n: usize, steps: usize, threads: usize) -> Vec<(Vec<u32>, Vec<i8>, Vec<u64>)> {
    let seeds: Vec<u64> = (0..n as u64).map(|i| 7 * i + 1).collect();
    let mut v = VectorEnv::new(common::load("m1.toml"), config, &seeds, threads).unwrap();
    let mut b = VectorBuffers::new(n, &config);
    let mut trace = Vec::new();
    for t in 0..steps {
        let a: Vec<i64> = (0..n).map(|i| ((5 * t + 3 * i) % 16) as i64).collect();
        let next: Vec<u64> = (0..n as u64).map(|i| 1000 * t as u64 + i).collect();
        v.step(Actions::Antibodies(&a), &next, b.out()).unwrap();
        let mut numbers: Vec<u64> = b.reward.iter().chain(&b.info).map(|x| x.to_bits()).collect();
        numbers.extend(b.stall.iter().map(|&s| s as u64));
        numbers.extend(b.terminated.iter().chain(&b.truncated).map(|&x| u64::from(x)));
        trace.push((b.floats.iter().map(|x| x.to_bits()).collect(), b.antigens.clone(), numbers));
    }
    trace
}

#[test]
fn many_robots_in_chunks_give_the_same_bits_on_any_thread_count() {
    // 200 robots: the steps' queue hands them out one at a time on 2 and 3 threads and three
    // at a time on one (a short last chunk), with autoresets every 8 steps.
    let config = EnvConfig { sim: SimParams { t_max: 4.0, ..SimParams::default() }, ..EnvConfig::default() };
    let (n, steps) = (200, 20);
    let one = vector_outputs(config, n, steps, 1);
    for threads in [2, 3] {
        let many = vector_outputs(config, n, steps, threads);
        for (t, (a, b)) in one.iter().zip(&many).enumerate() {
            assert!(a == b, "threads {threads}: step {t} differs from one thread's");
        }
    }
    // 4 s episodes of 8 steps: every robot was truncated at step 7 and reset at step 8.
    let truncated = |t: usize| one[t].2[one[t].2.len() - n..].to_vec();
    assert_eq!(truncated(7), vec![1; n]);
    assert_eq!(truncated(8), vec![0; n]);
}
