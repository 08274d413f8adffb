//! Helpers shared by the `rigctl` CLI test modules.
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

/// A fresh, empty folder under the system temp dir for one test of the calling module:
/// `rigd-<caller's file stem>-<pid>-<test>`, so two modules' tests of the same name (one
/// test binary, one pid) never share a folder.
#[track_caller]
pub fn temp_dir(test: &str) -> PathBuf {
    let module = Path::new(std::panic::Location::caller().file())
        .file_stem()
        .and_then(|s| s.to_str())
        .expect("the caller's source file has a UTF-8 name");
    let dir = std::env::temp_dir().join(format!("rigd-{module}-{}-{test}", std::process::id()));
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
