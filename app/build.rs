//! Records the git commit the binary is built from, for `spgcrack --version`,
//! `summary.json` and recordings.
//!
//! The commit comes from `SPGCRACK_GIT_COMMIT` when set (a packager's build),
//! else from `git rev-parse` in the source tree; a build from a source tarball
//! without git says "unknown commit".

use std::process::Command;

/// The package folder, read when the script runs: `env!` would bake in the
/// folder the script was compiled in, and a build script compiled in one clone
/// is reused by another that shares the target folder (CI's).
fn manifest_dir() -> std::path::PathBuf {
    std::env::var_os("CARGO_MANIFEST_DIR").map_or_else(|| ".".into(), Into::into)
}

fn git(args: &[&str]) -> Option<String> {
    let out = match Command::new("git").args(args).current_dir(manifest_dir()).output() {
        Ok(out) => out,
        Err(e) => {
            println!("cargo:warning=git {}: {e}", args.join(" "));
            return None;
        }
    };
    if !out.status.success() {
        let why = String::from_utf8_lossy(&out.stderr);
        println!("cargo:warning=git {}: {}", args.join(" "), why.trim());
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_owned();
    (!s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-env-changed=SPGCRACK_GIT_COMMIT");
    let commit = match std::env::var("SPGCRACK_GIT_COMMIT") {
        Ok(c) if !c.trim().is_empty() => c.trim().to_owned(),
        _ => {
            // Rebuild when HEAD moves: HEAD itself, the branch it names, packed refs.
            if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
                println!("cargo:rerun-if-changed={dir}/HEAD");
                let common = git(&["rev-parse", "--git-common-dir"]).unwrap_or_else(|| dir.clone());
                let common = manifest_dir().join(common);
                println!("cargo:rerun-if-changed={}", common.join("packed-refs").display());
                if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
                    println!("cargo:rerun-if-changed={}", common.join(branch).display());
                }
            }
            git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown commit".to_owned())
        }
    };
    println!("cargo:rustc-env=SPGCRACK_GIT_COMMIT={commit}");
}
