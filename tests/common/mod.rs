//! The one way the integration tests run the CLI and judge its exit: a
//! success shows what went wrong when it fails; a failure must exit
//! non-zero, name what it was given, and never panic.

#![allow(dead_code)] // each test binary uses some of these

use std::ffi::OsStr;
use std::ops::Deref;
use std::path::{Path, PathBuf};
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

/// A test's scratch folder, `nngtl-NAME-PID` in the system's temporary
/// folder, emptied when made. It is removed when dropped, unless the test is
/// failing (a panic is unwinding), so that a failure leaves its files to look
/// at and a passing run leaves nothing behind.
pub struct Scratch(PathBuf);

impl Scratch {
    /// The folder for `name`, emptied; created when `create` (a test of a
    /// command that creates its output folder passes `false`).
    pub fn new(name: &str, create: bool) -> Scratch {
        let d = std::env::temp_dir().join(format!("nngtl-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        if create {
            std::fs::create_dir_all(&d).expect("temp dir");
        }
        Scratch(d)
    }
}

/// `Deref` to the path and `AsRef` as a path and an `OsStr`, so that a
/// scratch name goes wherever a path does.
macro_rules! path_like {
    ($t:ty) => {
        impl Deref for $t {
            type Target = Path;
            fn deref(&self) -> &Path {
                &self.0
            }
        }

        impl AsRef<Path> for $t {
            fn as_ref(&self) -> &Path {
                &self.0
            }
        }

        impl AsRef<OsStr> for $t {
            fn as_ref(&self) -> &OsStr {
                self.0.as_os_str()
            }
        }
    };
}

path_like!(Scratch);

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A file (or folder) `NAME` in the folder `nngtl-GROUP-PID` that a test
/// binary's tests share. Dropped, it is removed with its `.partial` sibling
/// (a recording's unfinished name; unless the test is failing), and the shared folder too
/// once it is empty.
pub struct ScratchFile(pub PathBuf);

impl ScratchFile {
    /// `NAME` in the group's folder (created), nothing there yet.
    pub fn new(group: &str, name: &str) -> ScratchFile {
        let dir = std::env::temp_dir().join(format!("nngtl-{group}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let f = ScratchFile(dir.join(name));
        f.remove();
        f
    }

    fn remove(&self) {
        let _ = std::fs::remove_file(&self.0);
        let _ = std::fs::remove_dir_all(&self.0);
        let mut partial = self.0.as_os_str().to_owned();
        partial.push(".partial");
        let _ = std::fs::remove_file(PathBuf::from(partial));
    }
}

path_like!(ScratchFile);

impl Drop for ScratchFile {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            self.remove();
            if let Some(dir) = self.0.parent() {
                let _ = std::fs::remove_dir(dir); // only once empty
            }
        }
    }
}
