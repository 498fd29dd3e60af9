//! The identity of a run: equal keys, equal runs. Results stores index runs by it, so a rerun
//! of an experiment can tell which runs are already done.
//!
//! The key is derived, not listed: [`RunSpec`] and everything it holds derive `Serialize`,
//! the serialisation is written as canonical JSON ([`spec_json`]: keys sorted at every
//! level, floats in their shortest round-trip form, so every bit of every input shows) and
//! the key holds its SHA-256 beside a few readable fields. A field added to the spec changes
//! the key without anyone remembering to add it; only `RunSpec::log` is left out (it does
//! not change the run). The key also carries two versions:
//!
//! * [`KEY_VERSION`], the layout of the key itself;
//! * [`MODEL_VERSION`], the behaviour of the simulator and the controllers. Bump it with
//!   every change that changes what a spec produces (sensors, physics, controllers, RL); the
//!   golden runs (`tests/golden.rs`) fail while the summaries differ and it is not bumped.
//!
//! A stored key whose versions differ from these is of another model (or another layout):
//! its run is not a run of the current code and must not be reused ([`key_versions`] reads
//! them back).

use serde_json::{Map, Value};
use sha2::{Digest, Sha256};

use crate::episode::RunSpec;

/// The layout of the key. 1: hand-listed fields with content hashes (no model version);
/// 2: the SHA-256 of the spec's canonical JSON, with the model version; 3: the spec holds
/// the model's variants (`RunSpec::variants`).
pub const KEY_VERSION: u32 = 3;

/// The behaviour of the model. Bump it with every change that changes the outcome of some
/// spec (sensors, physics, controllers, RL, the episode loop), then regenerate the golden
/// runs (`IDIORUST_BLESS=1 cargo test --release -p idio-sim --test golden`).
pub const MODEL_VERSION: u32 = 2;

/// The spec's canonical JSON: its whole serialisation (the maze's content, the paratope's
/// values, every parameter; not the `log` flag), keys sorted at every level.
pub fn spec_json(spec: &RunSpec) -> Result<String, serde_json::Error> {
    Ok(canonical_json(&serde_json::to_value(spec)?))
}

/// The run key of a spec: a one-line JSON object with sorted keys,
/// `{"key_version", "maze", "model_version", "paratope", "seed", "spec_sha256", "system"}`,
/// where `spec_sha256` is the SHA-256 (lower-case hex) of [`spec_json`] and the other
/// fields are there to be read.
pub fn spec_key(spec: &RunSpec) -> Result<String, serde_json::Error> {
    Ok(key_of(spec, &spec_json(spec)?))
}

fn key_of(spec: &RunSpec, spec_json: &str) -> String {
    let mut key = Map::new();
    key.insert("key_version".into(), KEY_VERSION.into());
    key.insert("model_version".into(), MODEL_VERSION.into());
    key.insert("maze".into(), spec.maze.name.clone().into());
    // An external controller is read by its own name.
    let system = spec.controller.as_ref().map_or(spec.system.name(), |c| c.name.as_str());
    key.insert("system".into(), system.into());
    key.insert("paratope".into(), spec.paratope.name().into());
    key.insert("seed".into(), spec.seed.into());
    key.insert("spec_sha256".into(), hex(&sha256(spec_json.as_bytes())).into());
    canonical_json(&Value::Object(key))
}

/// The (key version, model version) of a stored key: `None` for text that is no run key.
/// Keys of layout 1 carry no model version: they give `(1, 0)`.
pub fn key_versions(key: &str) -> Option<(u32, u32)> {
    let Ok(Value::Object(map)) = serde_json::from_str::<Value>(key) else {
        return None;
    };
    let version = |name: &str| map.get(name).and_then(Value::as_u64).and_then(|v| u32::try_from(v).ok());
    match (version("key_version"), version("model_version")) {
        (Some(k), Some(m)) => Some((k, m)),
        (Some(_), None) => None,
        (None, _) => version("version").filter(|&v| v == 1).map(|v| (v, 0)),
    }
}

/// JSON with the keys of every object sorted (byte order), no whitespace, numbers as
/// `serde_json` writes them (integers exactly, floats in the shortest form that reads back
/// to the same bits).
pub fn canonical_json(value: &Value) -> String {
    let mut out = String::new();
    write_canonical(value, &mut out);
    out
}

fn write_canonical(value: &Value, out: &mut String) {
    match value {
        Value::Object(map) => {
            let mut entries: Vec<(&String, &Value)> = map.iter().collect();
            entries.sort_unstable_by(|a, b| a.0.cmp(b.0));
            out.push('{');
            for (i, (k, v)) in entries.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                write_canonical(v, out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (i, v) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(v, out);
            }
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 (FIPS 180-4): stable across platforms and releases, and checkable with any
/// `sha256sum`.
pub fn sha256(data: &[u8]) -> [u8; 32] {
    Sha256::digest(data).into()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use std::sync::Arc;

    use idio_core::variant::{
        Away, Competitors, ConcentrationTotal, IdiotypicSums, OpenSpaceRule, Steering, Switch, Ties,
    };
    use idio_core::{Paratope, RlScheme, Selection, System};

    use super::*;
    use crate::maze::Maze;

    fn m1() -> Arc<Maze> {
        Arc::new(crate::builtin::builtin("m1").unwrap().unwrap())
    }

    /// Specs that between them reach every variant the spec's enums serialise.
    fn specs() -> Vec<RunSpec> {
        let maze = m1();
        let d1 = Paratope::builtin("D1").unwrap();
        let plain = RunSpec::new(Arc::clone(&maze), System::Id, d1.clone(), 7);
        let mut swept = RunSpec::new(Arc::clone(&maze), System::R8, d1.clone(), 8);
        swept.selection = Some(Selection::stall_with_mu(40.0, 10.0).unwrap());
        let mut fixed = RunSpec::new(Arc::clone(&maze), System::Rl, d1.clone(), 9);
        fixed.rl.scheme = RlScheme::Fixed { magnitude: 0.3 };
        let mut r6 = RunSpec::new(Arc::clone(&maze), System::R6, d1.clone(), 10);
        r6.selection = System::R6.table4();
        let mut rm = RunSpec::new(Arc::clone(&maze), System::Rm, d1.clone(), 11);
        rm.selection = System::Rm.default_selection();
        let mut variant = RunSpec::new(maze, System::Id, d1, 12);
        variant.variants = idio_core::Variants {
            idiotypic_sums: IdiotypicSums::Presenting,
            concentration_total: ConcentrationTotal::One,
            competitors: Competitors::Matching,
            stimulation: Switch::Off,
            memory: Switch::Off,
            ties: Ties::Random,
            epsilon: 0.05,
            steering: Steering::Proportional,
            steer_gain: 3.0,
            away: Away::Abeam,
            open_space: OpenSpaceRule::Progress,
            progress_k: 6.0,
            turn_limit: 20.0,
            stall_count: idio_core::variant::StallCount::Contacts,
        };
        let mut cap = variant.clone();
        cap.variants.steering = Steering::Cap;
        cap.variants.open_space = OpenSpaceRule::ProgressTurn;
        vec![plain, swept, fixed, r6, rm, variant, cap, external(m1())]
    }

    /// Never asked for a selector: the key does not run anything.
    struct NoFactory;

    impl crate::episode::SelectorFactory for NoFactory {
        fn make(&self, _seed: u64) -> Result<Box<dyn idio_core::Selector>, crate::SimError> {
            Err(idio_core::Error::NoSelector("not made in these tests").into())
        }
    }

    fn external(maze: Arc<Maze>) -> RunSpec {
        let mut spec = RunSpec::new(maze, System::External, Paratope::builtin("D1").unwrap(), 13);
        spec.controller = Some(crate::episode::ExternalController {
            name: "mine.module:Chooser".into(),
            params: serde_json::json!({"epsilon": 0.1, "table": [1, 2], "label": "x", "on": true}),
            version: Some("2".into()),
            factory: Arc::new(NoFactory),
        });
        spec
    }

    #[test]
    fn an_external_controller_is_named_in_its_key_and_absent_from_the_others() {
        let spec = external(m1());
        let key: Value = serde_json::from_str(&spec_key(&spec).unwrap()).unwrap();
        assert_eq!(key["system"], "mine.module:Chooser");
        let json: Value = serde_json::from_str(&spec_json(&spec).unwrap()).unwrap();
        assert_eq!(json["controller"]["params"]["epsilon"], 0.1);
        assert_eq!(json["controller"]["version"], "2");
        for plain in &specs()[..7] {
            assert!(serde_json::to_value(plain).unwrap().get("controller").is_none());
        }
        let mut other = spec.clone();
        other.controller.as_mut().unwrap().version = None;
        assert_ne!(spec_key(&other).unwrap(), spec_key(&spec).unwrap());
    }

    /// Every leaf of a JSON value, as a path of object keys and array indices.
    fn leaves(v: &Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
        match v {
            Value::Object(m) if !m.is_empty() => {
                for (k, child) in m {
                    path.push(k.clone());
                    leaves(child, path, out);
                    path.pop();
                }
            }
            Value::Array(a) if !a.is_empty() => {
                for (i, child) in a.iter().enumerate() {
                    path.push(i.to_string());
                    leaves(child, path, out);
                    path.pop();
                }
            }
            _ => out.push(path.clone()),
        }
    }

    fn leaf_mut<'a>(v: &'a mut Value, path: &[String]) -> &'a mut Value {
        path.iter().fold(v, |v, p| match v {
            Value::Object(m) => m.get_mut(p).unwrap(),
            Value::Array(a) => &mut a[p.parse::<usize>().unwrap()],
            _ => unreachable!("leaves end at scalars"),
        })
    }

    /// The smallest change of a leaf: a float by one bit, an integer by one, a flag flipped.
    fn perturb(v: &mut Value) {
        *v = match v.take() {
            Value::Bool(b) => Value::Bool(!b),
            Value::Number(n) if n.is_u64() => Value::from(n.as_u64().unwrap() ^ 1),
            Value::Number(n) if n.is_i64() => Value::from(n.as_i64().unwrap() ^ 1),
            Value::Number(n) => Value::from(f64::from_bits(n.as_f64().unwrap().to_bits() ^ 1)),
            Value::String(s) => Value::String(s + "x"),
            Value::Null => Value::from(0),
            Value::Array(_) => Value::Array(vec![Value::Null]),
            Value::Object(_) => Value::Object(Map::from_iter([("x".to_string(), Value::Null)])),
        }
    }

    #[test]
    fn every_leaf_of_the_spec_changes_the_key() {
        for spec in specs() {
            let value = serde_json::to_value(&spec).unwrap();
            let base = spec_key(&spec).unwrap();
            assert_eq!(key_of(&spec, &canonical_json(&value)), base);
            let mut paths = Vec::new();
            leaves(&value, &mut Vec::new(), &mut paths);
            // The maze's content and the paratope's 128 values are in it, not just names.
            assert!(paths.len() > 200, "{} leaves", paths.len());
            for field in value.as_object().unwrap().keys() {
                assert!(paths.iter().any(|p| &p[0] == field), "{field} has no leaf");
            }
            let mut keys = std::collections::HashSet::new();
            for path in &paths {
                let mut changed = value.clone();
                perturb(leaf_mut(&mut changed, path));
                let text = canonical_json(&changed);
                assert_ne!(text, canonical_json(&value), "{path:?}");
                let key = key_of(&spec, &text);
                assert!(keys.insert(key.clone()), "{path:?} gives the key of another change");
                assert_ne!(key, base, "{path:?} does not change the key");
            }
        }
    }

    #[test]
    fn the_serialisation_holds_every_input_but_the_log_flag() {
        let spec = &specs()[0];
        let key = spec_key(spec).unwrap();
        let mut logged = spec.clone();
        logged.log = true;
        assert_eq!(spec_key(&logged).unwrap(), key, "the log flag does not change the run");
        type Change = Box<dyn Fn(&mut RunSpec)>;
        let changes: Vec<(&str, Change)> = vec![
            ("seed", Box::new(|s| s.seed += 1)),
            ("system", Box::new(|s| s.system = System::R1)),
            ("b", Box::new(|s| s.network.b += 1e-9)),
            ("eta", Box::new(|s| s.rl.scheme = RlScheme::Bounded { eta: 0.2 })),
            ("progress", Box::new(|s| s.rl.progress_fraction = 0.4)),
            ("selection", Box::new(|s| s.selection = System::R2.table4())),
            ("memory rule", Box::new(|s| s.selection = System::Rm.default_selection())),
            ("ties", Box::new(|s| s.variants.ties = Ties::Random)),
            ("epsilon", Box::new(|s| s.variants.epsilon = 0.01)),
            ("t_max", Box::new(|s| s.sim.t_max = 1200.0 + 1e-10)),
            ("stall_epsilon", Box::new(|s| s.sim.stall_epsilon *= 2.0)),
            ("laser", Box::new(|s| s.sim.laser.samples = 181)),
            ("camera", Box::new(|s| s.sim.camera.columns = 40)),
            ("paratope", Box::new(|s| s.paratope = Paratope::builtin("D2").unwrap())),
            ("maze", Box::new(|s| s.maze = Arc::new(crate::builtin::builtin("m2").unwrap().unwrap()))),
        ];
        for (what, change) in changes {
            let mut changed = spec.clone();
            change(&mut changed);
            assert_ne!(spec_key(&changed).unwrap(), key, "{what}");
        }
    }

    #[test]
    fn a_maze_is_its_content_not_its_file() {
        let text = crate::builtin::BUILTIN_MAZES[0].1;
        let a = Arc::new(Maze::from_toml_str(text, "here/m1.toml").unwrap());
        let b = Arc::new(Maze::from_toml_str(text, "elsewhere/m1.toml").unwrap());
        let d1 = Paratope::builtin("D1").unwrap();
        let key = |m: &Arc<Maze>| spec_key(&RunSpec::new(Arc::clone(m), System::Id, d1.clone(), 1)).unwrap();
        assert_eq!(key(&a), key(&b));
        let moved = Arc::new(Maze::from_toml_str(&text.replacen("\"M1: four", "\"M1, copied: four", 1), "m1").unwrap());
        assert_ne!(key(&moved), key(&a));
    }

    #[test]
    fn the_key_is_readable_versioned_and_checkable() {
        let spec = &specs()[1];
        let key = spec_key(spec).unwrap();
        assert_eq!(key_versions(&key), Some((KEY_VERSION, MODEL_VERSION)));
        let v: Value = serde_json::from_str(&key).unwrap();
        assert_eq!(v["maze"], "m1");
        assert_eq!(v["system"], "R8");
        assert_eq!(v["paratope"], "D1");
        assert_eq!(v["seed"], 8);
        assert_eq!(v["spec_sha256"], hex(&sha256(spec_json(spec).unwrap().as_bytes())));
        assert_eq!(canonical_json(&v), key, "the key is canonical JSON itself");
        assert_eq!(spec_key(&spec.clone()).unwrap(), key);
    }

    #[test]
    fn sha256_matches_the_standard_vectors() {
        assert_eq!(hex(&sha256(b"")), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
        assert_eq!(hex(&sha256(b"abc")), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        assert_eq!(
            hex(&sha256(b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
        );
        // A message whose padding takes a second block.
        assert_eq!(hex(&sha256(&[b'a'; 64])), "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
    }

    #[test]
    fn canonical_json_sorts_keys_at_every_level_and_keeps_float_bits() {
        let v: Value = serde_json::from_str(r#"{"b":{"y":1,"x":[0.1,{"d":2,"c":3}]},"a":-0.0}"#).expect("valid JSON");
        assert_eq!(canonical_json(&v), r#"{"a":-0.0,"b":{"x":[0.1,{"c":3,"d":2}],"y":1}}"#);
        let f = 0.1f64 + 0.2;
        let text = canonical_json(&Value::from(f));
        assert_eq!(text.parse::<f64>().map(f64::to_bits), Ok(f.to_bits()));
    }

    #[test]
    fn key_versions_read_both_layouts_and_nothing_else() {
        assert_eq!(key_versions(r#"{"key_version":2,"model_version":7,"seed":1}"#), Some((2, 7)));
        assert_eq!(key_versions(r#"{"maze":"m1","version":1}"#), Some((1, 0)));
        assert_eq!(key_versions(r#"{"key_version":2}"#), None);
        assert_eq!(key_versions(r#"{"version":3}"#), None);
        assert_eq!(key_versions("not a key"), None);
        assert_eq!(key_versions("[1, 2]"), None);
    }
}
