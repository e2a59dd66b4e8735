//! NRRD files (teem's "nearly raw raster data"), read and written by hand on `flate2`.
//!
//! Read: magic `NRRD0001`..`NRRD0005`; fields `type` (every NRRD spelling of the 8-bit to
//! 32-bit integers, `float` and `double`; 64-bit integers and `block` are refused),
//! `dimension` (must be 3), `sizes` (x y z, x fastest), `endian`, `encoding` (`raw`,
//! `gzip`/`gz`, `ascii`/`text`/`txt`), `spacings`, `space`/`space dimension`,
//! `space directions`, `space origin`, `kinds`, `byte skip` (`-1`: the data is the end of
//! the file, raw only), `line skip`, and `data file`/`datafile` for detached headers (one
//! file, `LIST [subdim]` with the names on the following lines, or the format-string form
//! `name%03d.raw min max step [subdim]`; paths are relative to the header's directory).
//! `#` comments are collected and `key:=value` lines ignored; other fields are ignored with
//! a note. Attached data starts after the blank line that ends the header.
//!
//! Spacing: the norms of the `space directions` vectors when given (their directions, when
//! not the world axes, become the grid's direction matrix), else `spacings`, else 1. Origin: `space origin`, else 0. Data shorter than the header says is an error
//! stating both sizes; trailing bytes are ignored (with a note).
//!
//! Write: [`write_nrrd`] writes `NRRD0004`, little-endian, raw or gzip.

mod data;
mod data_files;
mod fields;
mod header;
mod writer;

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use flate2::Compression;
use flate2::write::GzEncoder;
use lipvol::{AnyVolume, DType};

use crate::atomic::write_atomically;
use crate::error::IoError;
use crate::mapped::{Spot, map_samples};
use crate::samples::{
    self, Endian, Sample, ShortRead, read_binary, read_text, with_dtype, write_le,
};
use crate::{
    ReadOptions, ReadVolume, finish_volume, finish_volume_store, limits, placement,
    short_read_error,
};
use data::read_data;
use fields::interpret;
use header::read_lines;
pub(crate) use writer::write_for_table;
pub use writer::write_nrrd;
#[cfg(test)]
use {data_files::*, fields::*};

const AXES: [&str; 3] = ["x", "y", "z"];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Raw,
    Gzip,
    Ascii,
}

impl Encoding {
    fn name(self) -> &'static str {
        match self {
            Encoding::Raw => "raw",
            Encoding::Gzip => "gzip",
            Encoding::Ascii => "ascii",
        }
    }
}

/// The lines of a header, before interpretation.
#[derive(Debug, Default)]
struct HeaderLines {
    /// `(normalized field name, value, line number)`.
    fields: Vec<(String, String, usize)>,
    comments: Vec<String>,
    /// File names following `data file: LIST`.
    list_files: Vec<String>,
    /// Offset of the first byte after the blank line; `None` when the header runs to the
    /// end of the file.
    data_offset: Option<u64>,
}

/// Where the samples are.
#[derive(Debug)]
enum DataFiles {
    Attached(u64),
    /// Detached files, each holding an equal part of the samples.
    Detached(Vec<PathBuf>),
}

/// An interpreted header.
#[derive(Debug)]
struct Header {
    dtype: DType,
    sizes: [u64; 3],
    endian: Endian,
    encoding: Encoding,
    spacing: [f64; 3],
    origin: [f64; 3],
    /// Unit axis directions (columns) when `space directions` are not the world axes.
    direction: Option<[[f64; 3]; 3]>,
    /// `RAS` or `LPS` from `space`.
    frame: Option<&'static str>,
    byte_skip: i64,
    line_skip: u64,
    data: DataFiles,
    /// Samples per data file (all of them for one file).
    per_file: u64,
}

/// Reads a NRRD volume.
pub(crate) fn read(path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    let mut r = BufReader::with_capacity(1 << 16, file);
    let lines = read_lines(path, &mut r)?;
    drop(r);
    let mut notes = Vec::new();
    let comments = lines.comments.clone();
    let h = interpret(path, lines, &mut notes)?;
    let layout = limits::check_volume(path, &h.sizes, h.dtype.size(), opts.sample_limit())?;
    let (spacing, origin) = placement(path, h.spacing, h.origin, opts)?;
    let spot = map_spot(path, &h);
    let volume = with_dtype!(h.dtype, T => {
        if let Some(store) = map_samples::<T>(path, spot, layout.count, h.endian, opts, &mut notes)? {
            finish_volume_store::<T>(path, layout.dims, (spacing, origin), h.direction, store)?
        } else {
            let data = read_data::<T>(path, &h, layout.count, &mut notes)?;
            finish_volume::<T>(path, layout.dims, (spacing, origin), h.direction, data)?
        }
    });
    Ok(ReadVolume {
        volume,
        frame: h.frame,
        rescale: None,
        format: "nrrd",
        comments,
        notes,
    })
}

/// Where the samples of `h` lie as one run of raw bytes, or why they do not.
fn map_spot<'a>(path: &'a Path, h: &'a Header) -> Result<Spot<'a>, &'static str> {
    if h.encoding != Encoding::Raw {
        return Err("the data is not raw-encoded");
    }
    if h.line_skip > 0 || h.byte_skip < 0 {
        return Err("line skip or byte skip -1");
    }
    let skip = h.byte_skip as u64;
    match &h.data {
        DataFiles::Attached(off) => Ok(Spot {
            file: path,
            offset: off.saturating_add(skip),
        }),
        DataFiles::Detached(files) if files.len() == 1 => Ok(Spot {
            file: &files[0],
            offset: skip,
        }),
        DataFiles::Detached(_) => Err("the samples are split over several data files"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types() {
        let p = Path::new("t.nrrd");
        for (names, d) in [
            (
                &["uchar", "unsigned char", "uint8", "uint8_t"][..],
                DType::U8,
            ),
            (&["signed char", "int8", "int8_t"][..], DType::I8),
            (
                &[
                    "short",
                    "short int",
                    "signed short",
                    "signed short int",
                    "int16",
                    "int16_t",
                ][..],
                DType::I16,
            ),
            (
                &[
                    "ushort",
                    "unsigned short",
                    "unsigned short int",
                    "uint16",
                    "uint16_t",
                ][..],
                DType::U16,
            ),
            (&["int", "signed int", "int32", "int32_t"][..], DType::I32),
            (
                &["uint", "unsigned int", "uint32", "uint32_t"][..],
                DType::U32,
            ),
            (&["float"][..], DType::F32),
            (&["double"][..], DType::F64),
        ] {
            for n in names {
                assert_eq!(parse_type(p, n).unwrap(), d, "{n}");
                assert_eq!(parse_type(p, &n.to_uppercase()).unwrap(), d, "{n}");
            }
        }
        for n in ["int64", "unsigned long long int", "longlong", "uint64_t"] {
            let e = parse_type(p, n).unwrap_err().to_string();
            assert!(e.contains("64-bit"), "{e}");
        }
        assert!(
            parse_type(p, "block")
                .unwrap_err()
                .to_string()
                .contains("block")
        );
        assert!(matches!(
            parse_type(p, "quaternion"),
            Err(IoError::Unsupported { .. })
        ));
    }

    #[test]
    fn vectors() {
        let items = split_vectors("(1,0,0) (0, 1, 0)  none (0,0,1.5)").unwrap();
        assert_eq!(items, ["(1,0,0)", "(0, 1, 0)", "none", "(0,0,1.5)"]);
        assert_eq!(parse_vector("(0, 1.5, -2)").unwrap(), [0.0, 1.5, -2.0]);
        assert!(parse_vector("(1,a,0)").is_err());
        assert!(parse_vector("1,0,0").is_err());
        assert!(split_vectors("(1,0").is_err());
    }

    #[test]
    fn printf() {
        assert_eq!(printf_int("slice%03d.raw", 7).unwrap(), "slice007.raw");
        assert_eq!(printf_int("s%d", -3).unwrap(), "s-3");
        assert_eq!(printf_int("s%4d", 12).unwrap(), "s  12");
        assert_eq!(printf_int("s%-4d|", 12).unwrap(), "s12  |");
        assert_eq!(printf_int("%%%i", 5).unwrap(), "%5");
        assert!(printf_int("s%d%d", 1).is_err());
        assert!(printf_int("s%s", 1).is_err());
        assert!(printf_int("plain", 1).is_err());
        let (names, sub) = data_file_names("f%02d.raw 3 1 -1 2", &[]).unwrap();
        assert_eq!(names, ["f03.raw", "f02.raw", "f01.raw"]);
        assert_eq!(sub, Some(2));
        assert!(data_file_names("f%02d.raw 1 3 0", &[]).is_err());
        let (names, sub) = data_file_names("my data.raw", &[]).unwrap();
        assert_eq!((names, sub), (vec!["my data.raw".to_string()], None));
    }
}
