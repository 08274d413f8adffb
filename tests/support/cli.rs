//! Helpers shared by the `rigctl` CLI test binaries. Each includes this file with
//! `#[path = "support/cli.rs"] mod cli;` and uses the part it needs.
#![allow(dead_code)] // each binary uses a subset
#![allow(clippy::expect_used)] // test code: a failed step is a failed test

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `rigctl` binary built for this test run with `args`, capturing its output.
pub fn rigctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rigctl"))
        .args(args)
        .output()
        .expect("run rigctl")
}

/// Captured output as text (invalid UTF-8 replaced, so a failure message still shows).
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh, empty folder under the system temp dir for one test of this binary.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "rigd-{}-{}-{test}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create the test's temp dir");
    dir
}

/// A path as a command-line argument (the temp dir and repo paths are UTF-8).
pub fn path_str(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

/// The captured stdout as text, as [`text`].
pub fn stdout(o: &Output) -> String {
    text(&o.stdout)
}

/// The captured stderr as text, as [`text`].
pub fn stderr(o: &Output) -> String {
    text(&o.stderr)
}
