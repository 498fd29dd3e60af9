//! A canonical text key of a run spec: equal keys, equal runs. Results stores index runs by
//! it, so a rerun of an experiment can tell which runs are already done.

use idio_core::{RlScheme, Selection};
use serde_json::{Value, json};

use crate::episode::RunSpec;

/// FNV-1a, 64 bits: stable across platforms and releases (unlike `std`'s hasher).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn selection(s: &Option<Selection>) -> Value {
    match s {
        None => Value::Null,
        Some(sel) => Value::String(format!("{sel:?}")),
    }
}

/// The key: a JSON object with sorted keys holding every input of the run (the maze and
/// the paratope by content hash as well as by name). The `log` flag is left out: it does
/// not change the run.
pub fn spec_key(spec: &RunSpec) -> String {
    let maze_json = serde_json::to_string(&spec.maze.spec).unwrap_or_default();
    let paratope: Vec<String> = spec.paratope.to_vec().iter().map(|v| format!("{v:e}")).collect();
    let (scheme, magnitude) = match spec.rl.scheme {
        RlScheme::Bounded { eta } => ("bounded", eta),
        RlScheme::Fixed { magnitude } => ("fixed", magnitude),
    };
    let s = &spec.sim;
    let key = json!({
        "maze": spec.maze.name,
        "maze_hash": format!("{:016x}", fnv1a(maze_json.as_bytes())),
        "system": spec.system.name(),
        "paratope": spec.paratope.name(),
        "paratope_hash": format!("{:016x}", fnv1a(paratope.join(",").as_bytes())),
        "seed": spec.seed,
        "b": spec.network.b,
        "k1": spec.network.k1,
        "k2": spec.network.k2,
        "rl_scheme": scheme,
        "rl_magnitude": magnitude,
        "rl_progress_fraction": spec.rl.progress_fraction,
        "selection": selection(&spec.selection),
        "interval": s.interval,
        "substep": s.substep,
        "t_max": s.t_max,
        "laser_noise": s.laser_noise,
        "sonar_noise": s.sonar_noise,
        "pose_jitter_xy": s.pose_jitter_xy,
        "pose_jitter_theta": s.pose_jitter_theta,
        "stall_epsilon": s.stall_epsilon,
        "laser": format!("{:?}", s.laser),
        "camera": format!("{:?}", s.camera),
        "version": 1,
    });
    key.to_string()
}
