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

/// `x` with `digits` decimals, exactly as `format!("{x:.digits$}")` writes
/// it, in a fraction of the time: the text of a recording formats a few
/// numbers per iteration, and Rust's exact float formatting costs more than
/// a planner iteration's arithmetic. The fast path (a scaled integer) is
/// taken only where its rounding provably agrees (|x| 10^digits below 1e9
/// and not within 1e-6 of a rounding tie); elsewhere Rust's own formatting.
#[derive(Clone, Copy, Debug)]
pub struct Fixed(pub f64, pub usize);

impl std::fmt::Display for Fixed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const POW: [f64; 7] = [1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6];
        let Fixed(x, d) = *self;
        if d < POW.len() && x.is_finite() {
            let t = x.abs() * POW[d];
            let frac = t - t.floor();
            if t < 1e9 && (frac - 0.5).abs() > 1e-6 {
                // The digits right to left into a buffer, one write.
                let mut v = t.round() as u64;
                let mut buf = [0u8; 24];
                let mut i = buf.len();
                for k in 0.. {
                    if k == d && d > 0 {
                        i -= 1;
                        buf[i] = b'.';
                    }
                    i -= 1;
                    buf[i] = b'0' + (v % 10) as u8;
                    v /= 10;
                    if v == 0 && k >= d {
                        break;
                    }
                }
                if x.is_sign_negative() {
                    i -= 1;
                    buf[i] = b'-';
                }
                return f.write_str(std::str::from_utf8(&buf[i..]).unwrap_or("?"));
            }
        }
        write!(f, "{x:.d$}")
    }
}

#[cfg(test)]
mod fixed_tests {
    use super::Fixed;

    /// Every value, at every precision used, prints as Rust's `{:.N}`:
    /// ties, near-ties, negatives and negative zero, tiny, large, and
    /// non-finite values, and a deterministic spread of others.
    #[test]
    fn fixed_prints_as_rust_does() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            1.5,
            2.5,
            -2.5,
            0.125,
            0.0625,
            0.12345,
            1.00005,
            0.00049999,
            0.0005,
            -0.00001,
            999_999.999_95,
            1e8,
            1e9,
            1e12,
            -1e15,
            1.234_567,
            2.0f64.sqrt(),
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            1e-300,
        ];
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let unit = (s >> 11) as f64 / (1u64 << 53) as f64;
            let scale = [1.0, 10.0, 1e3, 1e-2, 360.0][(s % 5) as usize];
            xs.push((unit - 0.3) * scale);
            // Values on a decimal grid: ties at every precision.
            xs.push(((s % 200_000) as f64 - 100_000.0) / 20_000.0);
        }
        for &x in &xs {
            for d in 0..=6 {
                assert_eq!(Fixed(x, d).to_string(), format!("{x:.d$}"), "{x:e} at {d}");
            }
        }
    }
}
