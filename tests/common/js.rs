//! JavaScript packages the tests read pathreel's files with (npm's `gltf-validator` and
//! `three`), installed by the tests into `target/js-tools` from the npm registry, never
//! committed.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// The packages, at the versions the tests were written against.
const PACKAGES: [&str; 2] = ["gltf-validator@2.0.0-dev.3.10", "three@0.187.0"];

/// Where they are installed.
pub fn tools_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/js-tools")
}

fn install() -> Result<PathBuf, String> {
    let dir = tools_dir();
    let have = |name: &str| {
        dir.join("node_modules")
            .join(name)
            .join("package.json")
            .is_file()
    };
    if Command::new("node").arg("--version").output().is_err() {
        return Err("Node.js (Debian's `nodejs`) is not installed".into());
    }
    if !(have("gltf-validator") && have("three")) {
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let out = Command::new("npm")
            .args(["install", "--no-audit", "--no-fund", "--silent", "--prefix"])
            .arg(&dir)
            .args(PACKAGES)
            .output()
            .map_err(|e| format!("npm (Debian's `npm`) could not run: {e}"))?;
        if !(out.status.success() && have("gltf-validator") && have("three")) {
            return Err(format!(
                "npm install {} failed: {}",
                PACKAGES.join(" "),
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    Ok(dir)
}

/// The folder holding `node_modules` with the packages, or `None` after saying plainly that
/// `test` did not run and why; under CI (where `.ci/run` installs Node.js and npm) that fails
/// the test.
pub fn packages_or_skip(test: &str) -> Option<PathBuf> {
    static INSTALLED: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    match INSTALLED.get_or_init(install) {
        Ok(dir) => Some(dir.clone()),
        Err(why) => {
            if std::env::var_os("CI").is_some() {
                panic!("{test}: {why}, and CI is set: this test must run there");
            }
            eprintln!("note: {test} did not run: {why}");
            None
        }
    }
}
