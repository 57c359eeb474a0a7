//! Small helpers shared by the commands.

use std::io;
use std::path::{Path, PathBuf};

/// The temporary name an output is written under before it is renamed into place.
pub fn temp_name(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(format!(".tmp-{}", std::process::id()));
    path.with_file_name(name)
}

/// Writes `bytes` to `path` through a temporary name in the same folder,
/// then renames it into place: an interrupted run never leaves a half-written
/// file under `path` and never destroys the previous one. (No `fsync`: a power
/// loss right after the rename may still lose the new content.)
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let tmp = temp_name(path);
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Lower-case hexadecimal of `bytes` (e.g. a SHA-256 digest).
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
