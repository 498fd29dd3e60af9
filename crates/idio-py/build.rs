//! The commit the module is built from, for `idiorust.build_info()`: `IDIORUST_COMMIT` when
//! set, else the checkout's `git rev-parse HEAD`, else the `COMMIT` file an sdist carries
//! (`make wheel` writes it), else "unknown".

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

fn main() {
    let dir = std::path::PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    println!("cargo:rerun-if-env-changed=IDIORUST_COMMIT");
    println!("cargo:rerun-if-changed=COMMIT");
    // A new commit or a checkout moves HEAD or the ref it names: build again then.
    for name in ["HEAD", "packed-refs"] {
        if let Some(path) = git(&dir, &["rev-parse", "--git-path", name]) {
            println!("cargo:rerun-if-changed={}", dir.join(path).display());
        }
    }
    if let Some(reference) = git(&dir, &["symbolic-ref", "-q", "HEAD"])
        && let Some(path) = git(&dir, &["rev-parse", "--git-path", &reference])
    {
        println!("cargo:rerun-if-changed={}", dir.join(path).display());
    }
    let commit = std::env::var("IDIORUST_COMMIT")
        .ok()
        .filter(|c| is_commit(c))
        .or_else(|| git(&dir, &["rev-parse", "HEAD"]).filter(|c| is_commit(c)))
        .or_else(|| {
            std::fs::read_to_string(dir.join("COMMIT")).ok().map(|c| c.trim().to_owned()).filter(|c| is_commit(c))
        })
        .unwrap_or_else(|| "unknown".to_owned());
    println!("cargo:rustc-env=IDIORUST_COMMIT={commit}");
}
