//! NumPy's `.npy` arrays and `.npz` archives (a zip of `.npy` members, as
//! `numpy.savez_compressed` writes them), written and read without numpy, so
//! that `np.load` reads the data set and Rust reads the golden test files.
//!
//! Only what the data set needs: little-endian C-order arrays of `i1`, `u1`,
//! `i4`, `u8`, `f4`, `f8`; zip members stored or deflated, no zip64.

use std::io::{Read, Write};

use flate2::Compression;
use flate2::read::DeflateDecoder;
use flate2::write::DeflateEncoder;
use thiserror::Error;

/// Why a `.npy` or `.npz` could not be read or written.
#[derive(Debug, Error)]
pub enum NpyError {
    /// Not a file this module can read.
    #[error("{0}")]
    Format(String),
    /// An I/O error.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

fn bad(msg: impl Into<String>) -> NpyError {
    NpyError::Format(msg.into())
}

/// An element type of an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// `int8`.
    I8,
    /// `uint8`.
    U8,
    /// `int32`.
    I32,
    /// `uint64`.
    U64,
    /// `float32`.
    F32,
    /// `float64`.
    F64,
}

impl Dtype {
    fn descr(self) -> &'static str {
        match self {
            Dtype::I8 => "|i1",
            Dtype::U8 => "|u1",
            Dtype::I32 => "<i4",
            Dtype::U64 => "<u8",
            Dtype::F32 => "<f4",
            Dtype::F64 => "<f8",
        }
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Dtype::I8 | Dtype::U8 => 1,
            Dtype::I32 | Dtype::F32 => 4,
            Dtype::U64 | Dtype::F64 => 8,
        }
    }

    fn parse(s: &str) -> Option<Dtype> {
        Some(match s {
            "|i1" | "<i1" | "i1" => Dtype::I8,
            "|u1" | "<u1" | "u1" | "|b1" => Dtype::U8,
            "<i4" => Dtype::I32,
            "<u8" => Dtype::U64,
            "<f4" => Dtype::F32,
            "<f8" => Dtype::F64,
            _ => return None,
        })
    }
}

/// An array: type, shape and little-endian C-order bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// Element type.
    pub dtype: Dtype,
    /// Shape.
    pub shape: Vec<usize>,
    /// The elements' bytes.
    pub data: Vec<u8>,
}

impl Array {
    /// An `f32` array.
    pub fn f32(shape: Vec<usize>, values: &[f32]) -> Array {
        Array {
            dtype: Dtype::F32,
            shape,
            data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }

    /// An `i8` array.
    pub fn i8(shape: Vec<usize>, values: &[i8]) -> Array {
        Array {
            dtype: Dtype::I8,
            shape,
            data: values.iter().map(|&v| v as u8).collect(),
        }
    }

    /// A `u8` array.
    pub fn u8(shape: Vec<usize>, values: Vec<u8>) -> Array {
        Array {
            dtype: Dtype::U8,
            shape,
            data: values,
        }
    }

    /// An `i32` array.
    pub fn i32(shape: Vec<usize>, values: &[i32]) -> Array {
        Array {
            dtype: Dtype::I32,
            shape,
            data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }

    /// A `u64` array.
    pub fn u64(shape: Vec<usize>, values: &[u64]) -> Array {
        Array {
            dtype: Dtype::U64,
            shape,
            data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }

    /// An `f64` array.
    pub fn f64(shape: Vec<usize>, values: &[f64]) -> Array {
        Array {
            dtype: Dtype::F64,
            shape,
            data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether the array has no element.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The elements as `f32` (converted from any numeric type).
    pub fn to_f32(&self) -> Vec<f32> {
        let d = &self.data;
        match self.dtype {
            Dtype::I8 => d.iter().map(|&b| b as i8 as f32).collect(),
            Dtype::U8 => d.iter().map(|&b| b as f32).collect(),
            Dtype::I32 => d
                .chunks_exact(4)
                .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f32)
                .collect(),
            Dtype::F32 => d
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
            Dtype::U64 => d
                .chunks_exact(8)
                .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])) as f32)
                .collect(),
            Dtype::F64 => d
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])) as f32)
                .collect(),
        }
    }

    /// The `.npy` bytes of this array (format version 1.0).
    pub fn to_npy(&self) -> Vec<u8> {
        let shape = match self.shape.len() {
            1 => format!("({},)", self.shape[0]),
            _ => format!(
                "({})",
                self.shape
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let mut header = format!(
            "{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}",
            self.dtype.descr()
        );
        // Magic (6) + version (2) + length (2) + header, a multiple of 64.
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + self.data.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(&self.data);
        out
    }

    /// Parses `.npy` bytes.
    pub fn from_npy(bytes: &[u8]) -> Result<Array, NpyError> {
        if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
            return Err(bad("not a .npy array (no \\x93NUMPY magic)"));
        }
        let (hlen, start) = match bytes[6] {
            1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
            2 | 3 if bytes.len() >= 12 => (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            ),
            v => return Err(bad(format!(".npy format version {v} is not supported"))),
        };
        let header = bytes
            .get(start..start + hlen)
            .and_then(|h| std::str::from_utf8(h).ok())
            .ok_or_else(|| bad(".npy header is truncated or not text"))?;
        let field = |key: &str| -> Option<&str> {
            let at = header.find(&format!("'{key}'"))?;
            let rest = header[at + key.len() + 2..].trim_start();
            rest.strip_prefix(':').map(str::trim_start)
        };
        let descr = field("descr")
            .and_then(|r| r.strip_prefix('\''))
            .and_then(|r| r.split('\'').next())
            .ok_or_else(|| bad(".npy header has no descr"))?;
        let dtype = Dtype::parse(descr)
            .ok_or_else(|| bad(format!(".npy element type {descr} is not supported")))?;
        if field("fortran_order").is_some_and(|r| r.starts_with("True")) {
            return Err(bad(".npy arrays in Fortran order are not supported"));
        }
        let shape_text = field("shape")
            .and_then(|r| r.strip_prefix('('))
            .and_then(|r| r.split(')').next())
            .ok_or_else(|| bad(".npy header has no shape"))?;
        let shape = shape_text
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse::<usize>()
                    .map_err(|_| bad(format!(".npy shape entry '{s}'")))
            })
            .collect::<Result<Vec<usize>, NpyError>>()?;
        let n: usize = shape.iter().product();
        let data = bytes
            .get(start + hlen..start + hlen + n * dtype.size())
            .ok_or_else(|| bad(".npy data is shorter than its shape"))?
            .to_vec();
        Ok(Array { dtype, shape, data })
    }
}

/// Writes an `.npz` archive of `members` (`name` without `.npy`), deflated.
pub fn write_npz(members: &[(&str, &Array)]) -> Result<Vec<u8>, NpyError> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, array) in members {
        let raw = array.to_npy();
        let crc = crc32fast::hash(&raw);
        let mut enc = DeflateEncoder::new(Vec::new(), Compression::new(6));
        enc.write_all(&raw)?;
        let packed = enc.finish()?;
        let file = format!("{name}.npy");
        let (usize32, csize32, offset32) = (
            u32::try_from(raw.len()),
            u32::try_from(packed.len()),
            u32::try_from(out.len()),
        );
        let (Ok(usize32), Ok(csize32), Ok(offset32)) = (usize32, csize32, offset32) else {
            return Err(bad(format!("{file}: over 4 GiB, too large for a shard")));
        };
        // Local file header: deflate, fixed date 1980-01-01 00:00 (reproducible bytes).
        let mut local = Vec::new();
        local.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        local.extend_from_slice(&20u16.to_le_bytes());
        local.extend_from_slice(&0u16.to_le_bytes());
        local.extend_from_slice(&8u16.to_le_bytes());
        local.extend_from_slice(&0u16.to_le_bytes());
        local.extend_from_slice(&33u16.to_le_bytes());
        local.extend_from_slice(&crc.to_le_bytes());
        local.extend_from_slice(&csize32.to_le_bytes());
        local.extend_from_slice(&usize32.to_le_bytes());
        local.extend_from_slice(&(file.len() as u16).to_le_bytes());
        local.extend_from_slice(&0u16.to_le_bytes());
        local.extend_from_slice(file.as_bytes());
        out.extend_from_slice(&local);
        out.extend_from_slice(&packed);
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes());
        central.extend_from_slice(&local[4..30]);
        central.extend_from_slice(&0u16.to_le_bytes()); // comment
        central.extend_from_slice(&0u16.to_le_bytes()); // disk
        central.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        central.extend_from_slice(&0u32.to_le_bytes()); // external attributes
        central.extend_from_slice(&offset32.to_le_bytes());
        central.extend_from_slice(file.as_bytes());
    }
    let cd_offset = out.len() as u32;
    let cd_size = central.len() as u32;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(members.len() as u16).to_le_bytes());
    out.extend_from_slice(&(members.len() as u16).to_le_bytes());
    out.extend_from_slice(&cd_size.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    Ok(out)
}

/// Reads every member of an `.npz` archive, in archive order, names without `.npy`.
pub fn read_npz(bytes: &[u8]) -> Result<Vec<(String, Array)>, NpyError> {
    let u16_at = |i: usize| -> Result<usize, NpyError> {
        bytes
            .get(i..i + 2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]) as usize)
            .ok_or_else(|| bad("zip archive is truncated"))
    };
    let u32_at = |i: usize| -> Result<usize, NpyError> {
        bytes
            .get(i..i + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .ok_or_else(|| bad("zip archive is truncated"))
    };
    let eocd = (0..bytes.len().saturating_sub(21))
        .rev()
        .find(|&i| bytes[i..i + 4] == 0x0605_4b50u32.to_le_bytes())
        .ok_or_else(|| bad("not a zip archive (no end of central directory)"))?;
    let entries = u16_at(eocd + 10)?;
    let mut at = u32_at(eocd + 16)?;
    let mut out = Vec::with_capacity(entries);
    for _ in 0..entries {
        if u32_at(at)? != 0x0201_4b50 {
            return Err(bad("zip central directory is corrupt"));
        }
        let method = u16_at(at + 10)?;
        let csize = u32_at(at + 20)?;
        let usize_ = u32_at(at + 24)?;
        let nlen = u16_at(at + 28)?;
        let elen = u16_at(at + 30)?;
        let clen = u16_at(at + 32)?;
        let local = u32_at(at + 42)?;
        let name = bytes
            .get(at + 46..at + 46 + nlen)
            .map(|n| String::from_utf8_lossy(n).into_owned())
            .ok_or_else(|| bad("zip archive is truncated"))?;
        at += 46 + nlen + elen + clen;
        let data_at = local + 30 + u16_at(local + 26)? + u16_at(local + 28)?;
        let packed = bytes
            .get(data_at..data_at + csize)
            .ok_or_else(|| bad(format!("{name}: member data is truncated")))?;
        let raw = match method {
            0 => packed.to_vec(),
            8 => {
                let mut raw = Vec::with_capacity(usize_);
                DeflateDecoder::new(packed).read_to_end(&mut raw)?;
                raw
            }
            m => return Err(bad(format!("{name}: zip method {m} is not supported"))),
        };
        let array = Array::from_npy(&raw).map_err(|e| bad(format!("{name}: {e}")))?;
        out.push((name.trim_end_matches(".npy").to_string(), array));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npz_round_trip() {
        let a = Array::f32(vec![2, 3], &[1.0, -2.5, 3.0, 0.0, 1e-3, 7.0]);
        let b = Array::i8(vec![4], &[-1, 0, 1, 1]);
        let c = Array::u64(vec![1], &[u64::MAX]);
        let bytes = write_npz(&[("a", &a), ("b", &b), ("c", &c)]).expect("write");
        let back = read_npz(&bytes).expect("read");
        assert_eq!(back.len(), 3);
        assert_eq!(back[0], ("a".to_string(), a));
        assert_eq!(back[1], ("b".to_string(), b));
        assert_eq!(back[2], ("c".to_string(), c));
    }

    #[test]
    fn npy_header_is_aligned_and_scalar_shapes_print_as_tuples() {
        let a = Array::i32(vec![5], &[1, 2, 3, 4, 5]);
        let bytes = a.to_npy();
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + hlen]).expect("text");
        assert!(header.contains("'shape': (5,)"), "{header}");
        assert_eq!(Array::from_npy(&bytes).expect("parse"), a);
    }

    #[test]
    fn corrupt_input_is_an_error() {
        assert!(Array::from_npy(b"hello").is_err());
        assert!(read_npz(b"PK\x03\x04 short").is_err());
        let a = Array::f32(vec![3], &[1.0, 2.0, 3.0]);
        let mut bytes = a.to_npy();
        bytes.truncate(bytes.len() - 2);
        assert!(Array::from_npy(&bytes).is_err());
    }
}
