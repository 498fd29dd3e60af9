//! Golden runs: a few specs of every system with their exact summaries (and a digest of their
//! logs), checked in with the MODEL_VERSION they were made with. A change of behaviour
//! (sensors, physics, controllers, RL) fails here until MODEL_VERSION is bumped, so a
//! results store never mixes the runs of two models under one key.
//!
//! Regenerate after a deliberate change (and a bump of `MODEL_VERSION` in `src/key.rs`):
//! `IDIORUST_BLESS=1 cargo test --release -p idio-sim --test golden`.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::sync::Arc;

use idio_core::{Paratope, RlScheme, Selection, System};
use idio_sim::key::{canonical_json, sha256};
use idio_sim::{MODEL_VERSION, Maze, RunSpec, SimParams, run_batch};
use serde_json::{Value, json};

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/summaries.json")
}

fn builtin(name: &str) -> Arc<Maze> {
    Arc::new(idio_sim::builtin::builtin(name).unwrap().unwrap())
}

/// The golden specs, each with a name that says what it is.
fn specs() -> Vec<(String, RunSpec)> {
    let (m1, m2) = (builtin("m1"), builtin("m2"));
    let short = SimParams { t_max: 100.0, ..SimParams::default() };
    let spec = |maze: &Arc<Maze>, system: System, paratope: &str, seed: u64| {
        let mut s = RunSpec::new(Arc::clone(maze), system, Paratope::builtin(paratope).unwrap(), seed);
        s.sim = short;
        s.log = true;
        s
    };
    let mut out = Vec::new();
    for system in idio_core::PAPER_SYSTEMS {
        for seed in [1, 2] {
            out.push((format!("m1 {} D1 seed {seed}", system.name()), spec(&m1, system, "D1", seed)));
        }
    }
    let mut s = spec(&m2, System::Id, "D3", 3);
    s.sim.t_max = 200.0;
    out.push(("m2 ID D3 seed 3, t_max 200".into(), s));
    let mut s = spec(&m1, System::Id, "D2", 4);
    s.rl.scheme = RlScheme::Bounded { eta: 0.2 };
    out.push(("m1 ID D2 seed 4, eta 0.2".into(), s));
    let mut s = spec(&m1, System::R8, "D1", 5);
    s.selection = Some(Selection::stall_with_mu(40.0, 10.0).unwrap());
    out.push(("m1 R8 D1 seed 5, mu 40 / 10".into(), s));
    let mut s = spec(&m1, System::Rl, "D1", 6);
    s.rl.scheme = RlScheme::Fixed { magnitude: 0.05 };
    out.push(("m1 RL D1 seed 6, fixed magnitude 0.05".into(), s));
    let mut s = spec(&m1, System::Id, "D1", 7);
    s.sim = SimParams { t_max: 100.0, ..SimParams::exact() };
    out.push(("m1 ID D1 seed 7, exact (no noise, no jitter)".into(), s));
    out
}

/// What each golden spec gives today.
fn outcomes() -> Vec<Value> {
    let specs = specs();
    let plain: Vec<RunSpec> = specs.iter().map(|(_, s)| s.clone()).collect();
    let results = run_batch(&plain, 0);
    specs
        .iter()
        .zip(results)
        .map(|((name, _), r)| {
            let out = r.unwrap();
            let log = serde_json::to_value(out.log.as_ref().unwrap()).unwrap();
            let digest: String = sha256(canonical_json(&log).as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
            json!({ "spec": name, "summary": out.summary, "log_sha256": digest })
        })
        .collect()
}

/// The golden file's text: compared as text, since serde_json's default float parsing may
/// miss the last bit (the text itself is exact: shortest round-trip form).
fn render(model_version: u64, runs: &[Value]) -> String {
    serde_json::to_string_pretty(&json!({ "model_version": model_version, "runs": runs })).unwrap() + "\n"
}

#[test]
fn golden_runs_are_reproduced_or_the_model_version_is_bumped() {
    let now = outcomes();
    let path = golden_path();
    if std::env::var_os("IDIORUST_BLESS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, render(u64::from(MODEL_VERSION), &now)).unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; make it with IDIORUST_BLESS=1", path.display()));
    let golden: Value = serde_json::from_str(&text).unwrap();
    let version = golden["model_version"].as_u64().unwrap();
    assert!(
        version == u64::from(MODEL_VERSION),
        "{}: made with model version {version}, the code is version {MODEL_VERSION}: regenerate it with \
         IDIORUST_BLESS=1 cargo test --release -p idio-sim --test golden",
        path.display()
    );
    let ours = render(version, &now);
    if ours == text {
        return;
    }
    // Name the runs that differ (both sides parsed the same way).
    let ours: Value = serde_json::from_str(&ours).unwrap();
    let (theirs, ours) = (golden["runs"].as_array().unwrap(), ours["runs"].as_array().unwrap());
    let name = |v: &Value| v["spec"].as_str().unwrap_or("?").to_string();
    let mut differing: Vec<String> = ours.iter().zip(theirs).filter(|(a, b)| a != b).map(|(a, _)| name(a)).collect();
    differing.extend(ours.iter().skip(theirs.len()).map(name));
    differing.extend(theirs.iter().skip(ours.len()).map(|v| format!("{} (gone)", name(v))));
    panic!(
        "behaviour changed under MODEL_VERSION {MODEL_VERSION} ({} of {} golden runs differ: {}): stored runs \
         of the old behaviour would be reused as runs of this code. If the change is meant, bump MODEL_VERSION \
         in crates/idio-sim/src/key.rs and regenerate {} with IDIORUST_BLESS=1 cargo test --release -p \
         idio-sim --test golden; if not, find what changed the runs.",
        differing.len(),
        ours.len(),
        if differing.is_empty() { "the file's text".to_string() } else { differing.join("; ") },
        path.display()
    );
}

#[test]
fn golden_specs_cover_every_system_and_differ_from_each_other() {
    let specs = specs();
    for system in idio_core::PAPER_SYSTEMS {
        assert!(specs.iter().any(|(_, s)| s.system == system), "{system} has no golden run");
    }
    let keys: std::collections::HashSet<String> = specs.iter().map(|(_, s)| idio_sim::spec_key(s).unwrap()).collect();
    assert_eq!(keys.len(), specs.len());
    // Each system's two seeds give two different runs: the golden file sees noise and choices.
    let now = outcomes();
    for pair in now[..2 * idio_core::PAPER_SYSTEMS.len()].chunks(2) {
        assert_ne!(pair[0]["log_sha256"], pair[1]["log_sha256"], "{}", pair[0]["spec"]);
    }
}
