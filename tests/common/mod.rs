//! What the command-line tests share: running the built binary and reading its input errors.
// Each test binary uses the part it needs.
#![allow(dead_code)]

use std::process::{Command, Output};

/// Runs the `pathreel` binary in the project's root with `args` (Mesa's device-select layer
/// quiet, as `.ci/run` keeps it).
pub fn pathreel(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pathreel"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("the pathreel binary runs")
}

/// Runs a command that must fail with `code`, never with a panic; returns its stderr.
pub fn fails(code: i32, args: &[&str]) -> String {
    let out = pathreel(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "pathreel {args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

/// Runs a command that must fail with exit code 2 (bad input) and returns its error message.
pub fn input_error(args: &[&str]) -> String {
    fails(2, args)
}
pub mod browser;
pub mod js;
