//! Finds the git commit sphlux is built from, for `run.json` (`SPHLUX_GIT_COMMIT`, with
//! `-dirty` when tracked files have changes). Outside a git checkout, or without git, the
//! variable is empty; nothing here fails the build.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(dir)
        // `git status` must not refresh the index: that would touch it on every build.
        .env("GIT_OPTIONAL_LOCKS", "0")
        .stderr(std::process::Stdio::null())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let manifest_dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    // What the commit and the dirty flag depend on: the checked-out ref, and the files that
    // make up the program. Without these lines cargo would rerun this on any change.
    for p in [
        "build.rs",
        "Cargo.toml",
        "Cargo.lock",
        "src",
        "shaders",
        "assets",
    ] {
        println!("cargo:rerun-if-changed={p}");
    }
    println!("cargo:rerun-if-env-changed=SPHLUX_GIT_COMMIT");
    let commit = commit(&manifest_dir).unwrap_or_default();
    println!("cargo:rustc-env=SPHLUX_GIT_COMMIT={commit}");
}

/// The commit, if `dir` is the top of a git checkout (not a crate inside someone else's).
fn commit(dir: &Path) -> Option<String> {
    if let Some(given) = std::env::var("SPHLUX_GIT_COMMIT")
        .ok()
        .filter(|c| !c.is_empty())
    {
        return Some(given);
    }
    let top = PathBuf::from(git(dir, &["rev-parse", "--show-toplevel"])?);
    if std::fs::canonicalize(&top).ok()? != std::fs::canonicalize(dir).ok()? {
        return None;
    }
    // HEAD, the ref it points to and the packed refs (a worktree's HEAD lies in its own git
    // dir, its refs in the common one).
    let git_dir = absolute(dir, git(dir, &["rev-parse", "--git-dir"])?);
    let common = git(dir, &["rev-parse", "--git-common-dir"]).map(|c| absolute(dir, c));
    println!("cargo:rerun-if-changed={}", git_dir.join("HEAD").display());
    if let Some(common) = &common {
        // Only files that exist: cargo takes a missing one as changed, on every build. A ref
        // that is only packed gets its loose file on the next commit, in `refs/heads`.
        let packed = common.join("packed-refs");
        let ref_file = git(dir, &["symbolic-ref", "-q", "HEAD"]).map(|r| common.join(r));
        let watched = [
            Some(packed),
            ref_file.clone(),
            ref_file
                .filter(|f| !f.exists())
                .map(|_| common.join("refs/heads")),
        ];
        for p in watched.into_iter().flatten().filter(|p| p.exists()) {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
    let hash = git(dir, &["rev-parse", "HEAD"])?;
    if hash.len() < 40 || !hash.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let dirty = git(dir, &["status", "--porcelain"]).is_none_or(|s| !s.is_empty());
    Some(if dirty { format!("{hash}-dirty") } else { hash })
}

fn absolute(base: &Path, p: String) -> PathBuf {
    let p = PathBuf::from(p);
    if p.is_absolute() {
        p
    } else {
        base.join(p)
    }
}
