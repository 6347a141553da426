//! Shared helpers of the integration tests that run the `sbw` binary as a
//! user does: the run itself and a scratch folder per test binary.

#![allow(dead_code)] // each test binary uses its own subset

use std::path::PathBuf;
use std::process::{Command, Output};

/// `sbw args…`, run to completion.
pub fn output(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sbw"))
        .args(args)
        .output()
        .expect("run sbw")
}

/// `sbw args…`: the exit code (−1 when killed by a signal), stdout and
/// stderr.
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = output(args);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `name` in the scratch folder `sbw-{test}-{pid}` of the temp directory
/// (created).
pub fn scratch(test: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sbw-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}
