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

/// A file (or folder) `NAME` alone in a scratch folder of its own,
/// `nngtl-GROUP-NAME-PID` (see [`Scratch`]): nothing there yet, and the
/// folder, with the file and its `.partial` (a recording's unfinished
/// name), removed when dropped (by its [`Scratch`]) unless the test is failing. (Tests run in
/// parallel; a folder shared by several tests' files could be removed,
/// once empty, by one test while another was about to write into it.)
pub struct ScratchFile(pub PathBuf, Scratch);

impl ScratchFile {
    /// `NAME` in its own folder (created).
    pub fn new(group: &str, name: &str) -> ScratchFile {
        let dir = Scratch::new(&format!("{group}-{}", name.replace(['/', '\\'], "_")), true);
        ScratchFile(dir.join(name), dir)
    }
}

path_like!(ScratchFile);
