//! What the Stage agreement tests share: the reference scans, and the share of readings that
//! agree within a tolerance.

#![allow(dead_code, clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use serde_json::Value;

/// Rays where either reading is this long or longer are left out: Stage's rays stop short
/// of the 8 m maximum (its README).
pub const NEAR_MAX: f64 = 7.75;

/// The reference scans `file`: the copy in the directory `IDIORUST_STAGE_REFERENCE` names
/// when it holds one, else the one bundled in `bundled_dir`.
pub fn reference(bundled_dir: &Path, file: &str) -> Value {
    let bundled = bundled_dir.join(file);
    let path = match std::env::var_os("IDIORUST_STAGE_REFERENCE").map(|d| PathBuf::from(d).join(file)) {
        Some(p) if p.is_file() => p,
        Some(p) => {
            eprintln!("{} not found; using the bundled copy", p.display());
            bundled
        }
        None => bundled,
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// How many readings agree within a tolerance, of those below [`NEAR_MAX`] on both sides.
#[derive(Debug, Default)]
pub struct Agreement {
    pub n: usize,
    pub within: usize,
}

impl Agreement {
    pub fn add(&mut self, ours: f64, theirs: f64, tol: f64) {
        if ours >= NEAR_MAX || theirs >= NEAR_MAX {
            return;
        }
        self.n += 1;
        if (ours - theirs).abs() <= tol {
            self.within += 1;
        }
    }

    pub fn share(&self) -> f64 {
        self.within as f64 / self.n as f64
    }

    pub fn show(&self) -> String {
        format!("{}/{} = {:.2}%", self.within, self.n, 100.0 * self.share())
    }
}
