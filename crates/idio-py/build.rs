//! The commit the module is built from, for `idiorust.build_info()`: `IDIORUST_COMMIT` when
//! set, else the checkout's `git rev-parse HEAD` (when the crate is in its own checkout), else
//! the `COMMIT` file an sdist carries (`make wheel` writes it), else "unknown".

use std::path::Path;
use std::process::Command;

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git").arg("-C").arg(dir).args(args).output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?;
    let text = text.trim();
    (out.status.success() && !text.is_empty()).then(|| text.to_owned())
}

fn is_commit(text: &str) -> bool {
    text.len() == 40 && text.bytes().all(|b| b.is_ascii_hexdigit())
}

/// Where this crate sits in a checkout, the checkout's top folder: git is asked only then, so
/// an sdist unpacked inside some other repository reads its own `COMMIT`, not that HEAD.
fn in_own_checkout(dir: &Path) -> bool {
    let Some(top) = git(dir, &["rev-parse", "--show-toplevel"]) else { return false };
    let ours = dir.join("../..").canonicalize().ok();
    ours.is_some() && Path::new(&top).canonicalize().ok() == ours
}

/// Watch `path` when it exists: cargo counts a missing watched file as changed, and would
/// run this script (and build the crate again) on every build.
fn watch(path: &Path) {
    if path.exists() {
        println!("cargo:rerun-if-changed={}", path.display());
    }
}

fn main() {
    let dir = std::path::PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    println!("cargo:rerun-if-env-changed=IDIORUST_COMMIT");
    // Without a watched path cargo reruns the script on any change of the crate's files.
    println!("cargo:rerun-if-changed=build.rs");
    watch(&dir.join("COMMIT"));
    let own = in_own_checkout(&dir);
    if own {
        // A new commit or a checkout moves HEAD or the ref it names: build again then.
        for name in ["HEAD", "packed-refs"] {
            if let Some(path) = git(&dir, &["rev-parse", "--git-path", name]) {
                watch(&dir.join(path));
            }
        }
        if let Some(reference) = git(&dir, &["symbolic-ref", "-q", "HEAD"])
            && let Some(path) = git(&dir, &["rev-parse", "--git-path", &reference])
        {
            watch(&dir.join(path));
        }
    }
    let commit = std::env::var("IDIORUST_COMMIT")
        .ok()
        .filter(|c| is_commit(c))
        .or_else(|| own.then(|| git(&dir, &["rev-parse", "HEAD"])).flatten().filter(|c| is_commit(c)))
        .or_else(|| {
            std::fs::read_to_string(dir.join("COMMIT")).ok().map(|c| c.trim().to_owned()).filter(|c| is_commit(c))
        })
        .unwrap_or_else(|| "unknown".to_owned());
    println!("cargo:rustc-env=IDIORUST_COMMIT={commit}");
}
