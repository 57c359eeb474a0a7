//! Small helpers shared by the commands.
//!
//! May import: nothing of the crate (the README's code map; `tests/structure.rs` checks it).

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

/// Writes a picture as PNG through a temporary name (see [`write_atomic`]).
pub fn save_png(img: &image::RgbImage, path: &Path) -> io::Result<()> {
    let mut bytes = Vec::new();
    img.write_to(&mut io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .map_err(io::Error::other)?;
    write_atomic(path, &bytes)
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

/// One slice of a sharded run: `index` in `1..=of`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slice {
    /// This slice, from 1.
    pub index: usize,
    /// Number of slices.
    pub of: usize,
}

impl std::str::FromStr for Slice {
    type Err = String;
    fn from_str(s: &str) -> Result<Slice, String> {
        let err = || format!("'{s}' is not a shard I/N with 1 <= I <= N (e.g. 2/4)");
        let (i, n) = s.split_once('/').ok_or_else(err)?;
        let index: usize = i.trim().parse().map_err(|_| err())?;
        let of: usize = n.trim().parse().map_err(|_| err())?;
        if index == 0 || of == 0 || index > of {
            return Err(err());
        }
        Ok(Slice { index, of })
    }
}

impl Slice {
    /// Whether item `f` (a shard file, a benchmark instance) belongs to this slice.
    pub fn owns(&self, f: usize) -> bool {
        f % self.of == self.index - 1
    }
}
