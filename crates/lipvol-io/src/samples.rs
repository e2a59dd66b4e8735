//! Decoding and encoding samples in their native type: bytes of either endianness, or text.
//!
//! Data is read in bounded chunks straight into a `Vec<T>` of the final type, so a volume
//! costs its own size in memory plus one small buffer, never a byte copy of itself.

use std::io::{self, BufRead, Read, Write};
use std::str::FromStr;

use lipvol::{DType, Voxel};

/// Byte order of multi-byte samples in a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Endian {
    /// Least significant byte first (x86, ARM; the usual case).
    #[default]
    Little,
    /// Most significant byte first.
    Big,
}

impl Endian {
    /// The byte order of this machine.
    pub fn native() -> Endian {
        if cfg!(target_endian = "big") {
            Endian::Big
        } else {
            Endian::Little
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Endian::Little => "little",
            Endian::Big => "big",
        }
    }
}

/// A sample type that can be decoded from bytes or text.
pub(crate) trait Sample: Voxel + FromStr + Default {
    /// Bytes per sample.
    const SIZE: usize;
    /// Decodes one sample from exactly `SIZE` bytes.
    fn decode(bytes: &[u8], endian: Endian) -> Self;
    /// Writes the little-endian bytes of the sample into exactly `SIZE` bytes.
    fn encode_le(self, out: &mut [u8]);
}

macro_rules! sample {
    ($t:ty) => {
        impl Sample for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline(always)]
            fn decode(bytes: &[u8], endian: Endian) -> Self {
                let mut a = [0u8; std::mem::size_of::<$t>()];
                a.copy_from_slice(bytes);
                match endian {
                    Endian::Little => <$t>::from_le_bytes(a),
                    Endian::Big => <$t>::from_be_bytes(a),
                }
            }
            #[inline(always)]
            fn encode_le(self, out: &mut [u8]) {
                out.copy_from_slice(&self.to_le_bytes());
            }
        }
    };
}
sample!(u8);
sample!(i8);
sample!(u16);
sample!(i16);
sample!(u32);
sample!(i32);
sample!(f32);
sample!(f64);

/// Runs `$body` with the type alias `$t` set to the Rust type of `$dtype`.
macro_rules! with_dtype {
    ($dtype:expr, $t:ident => $body:expr) => {
        match $dtype {
            lipvol::DType::U8 => {
                type $t = u8;
                $body
            }
            lipvol::DType::I8 => {
                type $t = i8;
                $body
            }
            lipvol::DType::U16 => {
                type $t = u16;
                $body
            }
            lipvol::DType::I16 => {
                type $t = i16;
                $body
            }
            lipvol::DType::U32 => {
                type $t = u32;
                $body
            }
            lipvol::DType::I32 => {
                type $t = i32;
                $body
            }
            lipvol::DType::F32 => {
                type $t = f32;
                $body
            }
            lipvol::DType::F64 => {
                type $t = f64;
                $body
            }
        }
    };
}
pub(crate) use with_dtype;

/// How a read of samples fell short.
#[derive(Debug)]
pub(crate) enum ShortRead {
    /// The stream ended (or a decoder gave up, with its error) after `found` bytes or values.
    End {
        found: u64,
        cause: Option<io::Error>,
    },
    /// The operating system failed.
    Io(io::Error),
    /// Memory for the samples could not be reserved.
    Alloc,
    /// A text value that is not a number of the sample type.
    BadText { index: u64, token: String },
}

/// Whether an error from a reader means "the data is broken" (rather than "the OS failed").
pub(crate) fn is_data_error(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::UnexpectedEof | io::ErrorKind::InvalidData | io::ErrorKind::InvalidInput
    )
}

/// An empty vector with room for `count` samples, or `ShortRead::Alloc`.
pub(crate) fn alloc<T>(count: usize) -> Result<Vec<T>, ShortRead> {
    let mut v = Vec::new();
    v.try_reserve_exact(count).map_err(|_| ShortRead::Alloc)?;
    Ok(v)
}

/// Reads until `buf` is full or the stream ends; returns the bytes read.
pub(crate) fn fill(r: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

const CHUNK_BYTES: usize = 1 << 16;

/// Appends exactly `count` binary samples from `r` to `out`. Never reads past them.
pub(crate) fn read_binary<T: Sample>(
    r: &mut impl Read,
    count: usize,
    endian: Endian,
    out: &mut Vec<T>,
) -> Result<(), ShortRead> {
    let per_chunk = (CHUNK_BYTES / T::SIZE).max(1);
    let mut buf = vec![0u8; per_chunk * T::SIZE];
    let mut left = count;
    let mut done_bytes: u64 = 0;
    while left > 0 {
        let n = left.min(per_chunk);
        let want = n * T::SIZE;
        let got = match fill(r, &mut buf[..want]) {
            Ok(g) => g,
            Err(e) if is_data_error(&e) => {
                return Err(ShortRead::End {
                    found: done_bytes,
                    cause: Some(e),
                });
            }
            Err(e) => return Err(ShortRead::Io(e)),
        };
        out.extend(
            buf[..got - got % T::SIZE]
                .chunks_exact(T::SIZE)
                .map(|b| T::decode(b, endian)),
        );
        done_bytes += got as u64;
        if got < want {
            return Err(ShortRead::End {
                found: done_bytes,
                cause: None,
            });
        }
        left -= n;
    }
    Ok(())
}

/// Appends `count` whitespace- (or comma-) separated numbers from `r` to `out`.
/// Values after the first `count` are not read.
pub(crate) fn read_text<T: Sample>(
    r: &mut impl BufRead,
    count: usize,
    out: &mut Vec<T>,
) -> Result<(), ShortRead> {
    let mut token: Vec<u8> = Vec::new();
    let mut n: u64 = 0;
    let target = count as u64;
    let mut push = |token: &mut Vec<u8>, n: &mut u64| -> Result<(), ShortRead> {
        let text = String::from_utf8_lossy(token);
        let v = parse_text::<T>(&text).ok_or_else(|| ShortRead::BadText {
            index: *n,
            token: text.chars().take(40).collect(),
        })?;
        out.push(v);
        *n += 1;
        token.clear();
        Ok(())
    };
    while n < target {
        let buf = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) if is_data_error(&e) => {
                return Err(ShortRead::End {
                    found: n,
                    cause: Some(e),
                });
            }
            Err(e) => return Err(ShortRead::Io(e)),
        };
        if buf.is_empty() {
            if !token.is_empty() {
                push(&mut token, &mut n)?;
            }
            if n < target {
                return Err(ShortRead::End {
                    found: n,
                    cause: None,
                });
            }
            break;
        }
        let mut used = 0;
        for &b in buf {
            used += 1;
            if b.is_ascii_whitespace() || b == b',' {
                if !token.is_empty() {
                    push(&mut token, &mut n)?;
                    if n == target {
                        break;
                    }
                }
            } else if token.len() < 256 {
                token.push(b);
            } else {
                return Err(ShortRead::BadText {
                    index: n,
                    token: String::from_utf8_lossy(&token[..40]).into_owned(),
                });
            }
        }
        r.consume(used);
    }
    Ok(())
}

/// Parses one text value; integers may also be written as integral decimals (`3.0`).
fn parse_text<T: Sample>(text: &str) -> Option<T> {
    if let Ok(v) = text.parse::<T>() {
        return Some(v);
    }
    if T::DTYPE.is_float() {
        return None;
    }
    let v: f64 = text.parse().ok()?;
    let (lo, hi) = int_range(T::DTYPE);
    (v.fract() == 0.0 && v >= lo && v <= hi).then(|| T::from_f64(v))
}

fn int_range(d: DType) -> (f64, f64) {
    match d {
        DType::U8 => (0.0, u8::MAX as f64),
        DType::I8 => (i8::MIN as f64, i8::MAX as f64),
        DType::U16 => (0.0, u16::MAX as f64),
        DType::I16 => (i16::MIN as f64, i16::MAX as f64),
        DType::U32 => (0.0, u32::MAX as f64),
        DType::I32 => (i32::MIN as f64, i32::MAX as f64),
        DType::F32 | DType::F64 => (f64::NEG_INFINITY, f64::INFINITY),
    }
}

/// Writes samples as little-endian bytes.
/// The alignment lipvol's writers give the samples of an uncompressed file: that of the
/// widest sample type (f64), so that a memory map of the file can be used in place
/// (`mapped.rs` declines samples at an offset that is not a multiple of their alignment).
pub(crate) const DATA_ALIGN: usize = 8;

/// How many bytes to add to a header of `len` bytes for the samples after it to start at a
/// multiple of [`DATA_ALIGN`] (0 to `DATA_ALIGN - 1`).
pub(crate) fn padding_to_align(len: usize) -> usize {
    (DATA_ALIGN - len % DATA_ALIGN) % DATA_ALIGN
}

pub(crate) fn write_le<T: Sample>(w: &mut impl Write, samples: &[T]) -> io::Result<()> {
    let per_chunk = (CHUNK_BYTES / T::SIZE).max(1);
    let mut buf = vec![0u8; per_chunk * T::SIZE];
    for chunk in samples.chunks(per_chunk) {
        let bytes = &mut buf[..chunk.len() * T::SIZE];
        for (s, out) in chunk.iter().zip(bytes.chunks_exact_mut(T::SIZE)) {
            s.encode_le(out);
        }
        w.write_all(bytes)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_both_endians() {
        let bytes = [0x01u8, 0x02, 0x03, 0x04];
        let mut v: Vec<u16> = Vec::new();
        read_binary(&mut &bytes[..], 2, Endian::Little, &mut v).unwrap();
        assert_eq!(v, [0x0201, 0x0403]);
        let mut v: Vec<u16> = Vec::new();
        read_binary(&mut &bytes[..], 2, Endian::Big, &mut v).unwrap();
        assert_eq!(v, [0x0102, 0x0304]);
    }

    #[test]
    fn binary_short_reports_bytes() {
        let bytes = [0u8; 7];
        let mut v: Vec<u32> = Vec::new();
        match read_binary(&mut &bytes[..], 2, Endian::Little, &mut v) {
            Err(ShortRead::End { found: 7, .. }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn binary_reads_no_more_than_asked() {
        let bytes: Vec<u8> = (0..=255).collect();
        let mut r = &bytes[..];
        let mut v: Vec<u8> = Vec::new();
        read_binary(&mut r, 10, Endian::Little, &mut v).unwrap();
        assert_eq!(r.len(), 246);
    }

    #[test]
    fn large_binary_in_chunks() {
        let n = 100_000usize;
        let vals: Vec<f64> = (0..n).map(|i| i as f64 * 0.5).collect();
        let mut bytes = Vec::new();
        write_le(&mut bytes, &vals).unwrap();
        let mut out: Vec<f64> = Vec::new();
        read_binary(&mut &bytes[..], n, Endian::Little, &mut out).unwrap();
        assert_eq!(out, vals);
    }

    #[test]
    fn text_values() {
        let text = b"1 2,3\n\t-4 5.0 junk";
        let mut v: Vec<i16> = Vec::new();
        read_text(&mut &text[..], 5, &mut v).unwrap();
        assert_eq!(v, [1, 2, 3, -4, 5]);
        let mut v: Vec<i16> = Vec::new();
        assert!(matches!(
            read_text(&mut &text[..], 6, &mut v),
            Err(ShortRead::BadText { index: 5, .. })
        ));
        let mut v: Vec<u8> = Vec::new();
        assert!(matches!(
            read_text(&mut &b"1 300"[..], 2, &mut v),
            Err(ShortRead::BadText { index: 1, .. })
        ));
        let mut v: Vec<f32> = Vec::new();
        assert!(matches!(
            read_text(&mut &b"1.5 nan"[..], 3, &mut v),
            Err(ShortRead::End { found: 2, .. })
        ));
    }
}
