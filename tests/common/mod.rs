//! The one way the integration tests run the CLI and judge its exit: a
//! success shows what went wrong when it fails; a failure must exit
//! non-zero, name what it was given, and never panic.

#![allow(dead_code)] // each test binary uses some of these

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};

/// The crate's root (scenarios, models and recordings are found from there).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `nngtl ARGS...`, run from the crate's root.
pub fn nngtl<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    Command::new(env!("CARGO_BIN_EXE_nngtl"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("run nngtl")
}

/// Asserts that the run succeeded (printing both streams when not); its stdout.
pub fn succeeded(out: &Output) -> String {
    assert!(
        out.status.success(),
        "expected success:\nstdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Asserts that the run failed with a non-zero exit, without a panic, and
/// that its stderr holds every one of `needles`; its stderr.
pub fn fails_with(out: &Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "expected a failure:\nstdout:\n{}\nstderr:\n{err}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(!err.contains("panicked"), "a panic, not a message:\n{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}:\n{err}");
    }
    err
}
