//! What the end-to-end tests share: running the `gaitlab` binary as a user
//! does, and a scratch folder per test.

#![allow(dead_code)] // each test binary uses its own part

use std::ffi::OsStr;
use std::fmt::Debug;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The binary under test.
pub const GAITLAB: &str = env!("CARGO_BIN_EXE_gaitlab-under-test");

/// `gaitlab ARGS`, its standard input closed and no `GAITLAB_PORT` from the
/// environment.
pub fn gaitlab<S: AsRef<OsStr> + Debug>(args: &[S]) -> Output {
    Command::new(GAITLAB)
        .args(args)
        .env_remove("GAITLAB_PORT")
        .stdin(Stdio::null())
        .output()
        .expect("run gaitlab")
}

/// Bytes as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Runs `gaitlab ARGS`, which must succeed; returns its standard output.
pub fn ok<S: AsRef<OsStr> + Debug>(args: &[S]) -> String {
    let out = gaitlab(args);
    assert!(
        out.status.success(),
        "gaitlab {args:?} failed: {}",
        text(&out.stderr)
    );
    text(&out.stdout)
}

/// Runs `gaitlab ARGS`, which must fail with exactly one `error: ...` line;
/// returns that line.
pub fn fails<S: AsRef<OsStr> + Debug>(args: &[S]) -> String {
    let out = gaitlab(args);
    assert!(!out.status.success(), "gaitlab {args:?} succeeded");
    let stderr = text(&out.stderr);
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(errors.len(), 1, "one error line: {stderr}");
    assert!(errors[0].starts_with("error: "), "{stderr}");
    errors[0].to_owned()
}

/// A fresh, empty folder for one test's files.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(env!("CARGO_CRATE_NAME"))
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create the scratch folder");
    dir
}
