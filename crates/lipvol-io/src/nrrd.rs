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
//! Spacing: the norms of the `space directions` vectors when given (the full matrix is
//! returned as [`ReadVolume::orientation`] when it has off-diagonal terms), else `spacings`,
//! else 1. Origin: `space origin`, else 0. Data shorter than the header says is an error
//! stating both sizes; trailing bytes are ignored (with a note).
//!
//! Write: [`write_nrrd`] writes `NRRD0004`, little-endian, raw or gzip.

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use flate2::Compression;
use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use lipvol::{AnyVolume, DType};

use crate::atomic::write_atomically;
use crate::error::IoError;
use crate::samples::{
    self, Endian, Sample, ShortRead, read_binary, read_text, with_dtype, write_le,
};
use crate::{ReadOptions, ReadVolume, finish_volume, limits, placement, short_read_error};

/// Longest header line accepted, in bytes.
const MAX_LINE: u64 = 1 << 20;
/// Largest header accepted, in bytes.
const MAX_HEADER: u64 = 16 << 20;
/// Relative size of an off-diagonal term of `space directions` still taken as zero.
const DIAGONAL_TOLERANCE: f64 = 1e-9;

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
    orientation: Option<[[f64; 3]; 3]>,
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
    let layout = limits::check_volume(path, &h.sizes, h.dtype.size(), opts.max_bytes)?;
    let (spacing, origin) = placement(path, h.spacing, h.origin, opts)?;
    let volume = with_dtype!(h.dtype, T => {
        let data = read_data::<T>(path, &h, layout.count, &mut notes)?;
        finish_volume::<T>(path, layout.dims, spacing, origin, data)?
    });
    Ok(ReadVolume {
        volume,
        orientation: h.orientation,
        format: "nrrd",
        comments,
        notes,
    })
}

/// Reads one line (with its `\n`) of at most `MAX_LINE` bytes; `Ok(None)` at the end.
fn next_line(
    path: &Path,
    r: &mut impl BufRead,
    buf: &mut Vec<u8>,
) -> Result<Option<usize>, IoError> {
    buf.clear();
    let n = r
        .by_ref()
        .take(MAX_LINE)
        .read_until(b'\n', buf)
        .map_err(|e| IoError::io(path, e))?;
    if n == 0 {
        return Ok(None);
    }
    if n as u64 == MAX_LINE && buf.last() != Some(&b'\n') {
        return Err(IoError::format(
            path,
            format!("a header line is longer than {MAX_LINE} bytes: this is not a NRRD header"),
        ));
    }
    Ok(Some(n))
}

fn strip_eol(buf: &[u8]) -> String {
    let mut s = buf;
    while let [rest @ .., b'\n' | b'\r'] = s {
        s = rest;
    }
    String::from_utf8_lossy(s).into_owned()
}

/// Lowercase, single spaces: `Space  Directions` -> `space directions`.
fn normalize(name: &str) -> String {
    name.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .to_ascii_lowercase()
}

fn read_lines(path: &Path, r: &mut impl BufRead) -> Result<HeaderLines, IoError> {
    let mut buf = Vec::new();
    let Some(first_len) = next_line(path, r, &mut buf)? else {
        return Err(IoError::format(path, "the file is empty"));
    };
    let first = strip_eol(&buf);
    let magic = first.trim_end();
    if !buf.starts_with(b"NRRD") {
        return Err(IoError::format(
            path,
            "not a NRRD file: it does not start with the magic NRRD000N",
        ));
    }
    let version_ok = magic.len() == 8
        && magic.starts_with("NRRD000")
        && matches!(magic.as_bytes()[7], b'1'..=b'5');
    if !version_ok {
        let shown: String = magic.chars().take(20).collect();
        return Err(IoError::unsupported(
            path,
            format!(
                "unknown NRRD magic '{}' (lipvol reads NRRD0001 to NRRD0005)",
                shown.escape_default()
            ),
        ));
    }
    let mut out = HeaderLines::default();
    let mut offset = first_len as u64;
    let mut line_no = 1;
    let mut list_mode = false;
    loop {
        if offset > MAX_HEADER {
            return Err(IoError::format(
                path,
                format!("the header goes on past {MAX_HEADER} bytes without a blank line"),
            ));
        }
        let Some(n) = next_line(path, r, &mut buf)? else {
            break;
        };
        offset += n as u64;
        line_no += 1;
        let line = strip_eol(&buf);
        if line.is_empty() {
            out.data_offset = Some(offset);
            break;
        }
        if list_mode {
            out.list_files.push(line.trim().to_string());
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            out.comments
                .push(c.strip_prefix(' ').unwrap_or(c).to_string());
            continue;
        }
        let kv = line.find(":=");
        // `name: value`, leniently also `name:value`; a `:=` before that makes a key/value.
        let field = line.find(": ").or_else(|| line.find(':'));
        match (kv, field) {
            (Some(k), f) if f.is_none_or(|f| k <= f) => continue,
            (_, Some(f)) => {
                let name = normalize(&line[..f]);
                let name = match name.as_str() {
                    "datafile" => "data file".to_string(),
                    "centerings" => "centers".to_string(),
                    _ => name,
                };
                let value = line[f + 1..].trim().to_string();
                if name == "data file" && value.split_whitespace().next() == Some("LIST") {
                    list_mode = true;
                }
                out.fields.push((name, value, line_no));
            }
            _ => {
                let shown: String = line.chars().take(60).collect();
                return Err(IoError::format(
                    path,
                    format!(
                        "header line {line_no} is not a field ('name: value'), a key/value \
                         ('key:=value') or a comment: '{}'",
                        shown.escape_default()
                    ),
                ));
            }
        }
    }
    Ok(out)
}

/// The sample type for a NRRD `type` field.
fn parse_type(path: &Path, value: &str) -> Result<DType, IoError> {
    let n = normalize(value);
    Ok(match n.as_str() {
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => DType::U8,
        "signed char" | "int8" | "int8_t" => DType::I8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            DType::I16
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => DType::U16,
        "int" | "signed int" | "int32" | "int32_t" => DType::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => DType::U32,
        "float" | "float32" => DType::F32,
        "double" | "float64" => DType::F64,
        "longlong"
        | "long long"
        | "long long int"
        | "signed long long"
        | "signed long long int"
        | "int64"
        | "int64_t"
        | "ulonglong"
        | "unsigned long long"
        | "unsigned long long int"
        | "uint64"
        | "uint64_t" => {
            return Err(IoError::unsupported(
                path,
                format!(
                    "sample type '{value}' (64-bit integers) is not supported: convert the data \
                     to int32 or double (e.g. unu convert -t double)"
                ),
            ));
        }
        "block" => {
            return Err(IoError::unsupported(
                path,
                "sample type 'block' (opaque records) is not supported: lipvol needs scalar samples",
            ));
        }
        _ => {
            return Err(IoError::unsupported(
                path,
                format!(
                    "unknown sample type '{}': lipvol reads uchar, signed char, short, ushort, \
                     int, uint, float and double",
                    value.escape_default()
                ),
            ));
        }
    })
}

fn parse_encoding(path: &Path, value: &str) -> Result<Encoding, IoError> {
    match normalize(value).as_str() {
        "raw" => Ok(Encoding::Raw),
        "gzip" | "gz" => Ok(Encoding::Gzip),
        "ascii" | "text" | "txt" => Ok(Encoding::Ascii),
        "bzip2" | "bz2" | "hex" | "zrl" | "zstd" | "zst" => Err(IoError::unsupported(
            path,
            format!(
                "encoding '{value}' is not supported: lipvol reads raw, gzip and ascii NRRD data \
                 (convert with unu save -e gzip)"
            ),
        )),
        _ => Err(IoError::format(
            path,
            format!("unknown encoding '{}'", value.escape_default()),
        )),
    }
}

/// Splits `(1,0,0) (0, 1, 0) none` into items, keeping each parenthesized vector whole.
fn split_vectors(value: &str) -> Result<Vec<String>, String> {
    let mut items = Vec::new();
    let mut chars = value.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
        } else if c == '(' {
            let mut item = String::new();
            loop {
                match chars.next() {
                    Some(')') => {
                        item.push(')');
                        break;
                    }
                    Some(ch) => item.push(ch),
                    None => return Err(format!("unclosed '(' in '{value}'")),
                }
            }
            items.push(item);
        } else {
            let mut item = String::new();
            while let Some(&ch) = chars.peek() {
                if ch.is_whitespace() {
                    break;
                }
                item.push(ch);
                chars.next();
            }
            items.push(item);
        }
    }
    Ok(items)
}

/// Parses `(a,b,c)` into its numbers.
fn parse_vector(item: &str) -> Result<Vec<f64>, String> {
    let inner = item
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| format!("'{item}' is not a vector like (1,0,0)"))?;
    inner
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{}' in {item} is not a number", t.trim()))
        })
        .collect()
}

/// Space dimension named by a `space` field.
fn space_dimension(name: &str) -> Option<usize> {
    Some(match normalize(name).as_str() {
        "right-anterior-superior"
        | "ras"
        | "left-anterior-superior"
        | "las"
        | "left-posterior-superior"
        | "lps"
        | "scanner-xyz"
        | "3d-right-handed"
        | "3d-left-handed" => 3,
        "right-anterior-superior-time"
        | "rast"
        | "left-anterior-superior-time"
        | "last"
        | "left-posterior-superior-time"
        | "lpst"
        | "scanner-xyz-time"
        | "3d-right-handed-time"
        | "3d-left-handed-time" => 4,
        _ => return None,
    })
}

/// Kinds that mark an axis as something other than a spatial (domain) axis.
fn is_non_spatial_kind(kind: &str) -> bool {
    matches!(
        normalize(kind).as_str(),
        "list"
            | "point"
            | "vector"
            | "covariant-vector"
            | "normal"
            | "stub"
            | "scalar"
            | "complex"
            | "2-vector"
            | "3-color"
            | "rgb-color"
            | "hsv-color"
            | "xyz-color"
            | "4-color"
            | "rgba-color"
            | "3-vector"
            | "3-gradient"
            | "3-normal"
            | "4-vector"
            | "quaternion"
            | "2d-symmetric-matrix"
            | "2d-masked-symmetric-matrix"
            | "2d-matrix"
            | "2d-masked-matrix"
            | "3d-symmetric-matrix"
            | "3d-masked-symmetric-matrix"
            | "3d-matrix"
            | "3d-masked-matrix"
    )
}

/// The fields this reader knows; the ones it does not use are accepted silently.
const KNOWN_FIELDS: &[&str] = &[
    "type",
    "dimension",
    "sizes",
    "endian",
    "encoding",
    "spacings",
    "space",
    "space dimension",
    "space directions",
    "space origin",
    "space units",
    "kinds",
    "byte skip",
    "line skip",
    "data file",
    "content",
    "centers",
    "units",
    "labels",
    "min",
    "max",
    "old min",
    "old max",
    "axis mins",
    "axis maxs",
    "thicknesses",
    "sample units",
    "measurement frame",
    "number",
    "block size",
    "blocksize",
];

fn interpret(path: &Path, lines: HeaderLines, notes: &mut Vec<String>) -> Result<Header, IoError> {
    let bad = |problem: String| IoError::format(path, problem);
    // One value per field.
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for (name, value, line) in &lines.fields {
        if !KNOWN_FIELDS.contains(&name.as_str()) {
            notes.push(format!(
                "ignored unknown header field '{name}' (line {line})"
            ));
            continue;
        }
        if seen.iter().any(|(n, _)| n == name) {
            return Err(bad(format!(
                "field '{name}' appears twice (again on line {line})"
            )));
        }
        seen.push((name, value));
    }
    let get = |name: &str| seen.iter().find(|(n, _)| *n == name).map(|(_, v)| *v);
    let require =
        |name: &str| get(name).ok_or_else(|| bad(format!("the header has no '{name}' field")));

    let dtype = parse_type(path, require("type")?)?;
    let sizes: Vec<u64> = require("sizes")?
        .split_whitespace()
        .map(|t| {
            t.parse::<u64>().map_err(|_| {
                bad(format!(
                    "sizes: '{}' is not a whole number",
                    t.escape_default()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let dimension_text = require("dimension")?;
    let dimension: usize = dimension_text.trim().parse().map_err(|_| {
        bad(format!(
            "dimension: '{}' is not a whole number",
            dimension_text.escape_default()
        ))
    })?;
    if dimension != sizes.len() {
        return Err(bad(format!(
            "dimension says {dimension} but sizes lists {} values",
            sizes.len()
        )));
    }
    if dimension != 3 {
        return Err(IoError::Dimensions {
            path: path.to_path_buf(),
            found: dimension,
            shape: sizes,
        });
    }
    let sizes3 = [sizes[0], sizes[1], sizes[2]];
    // Axis sizes and overflow (the memory limit is checked later); after this every partial
    // product of the sizes fits.
    limits::check_volume(path, &sizes3, dtype.size(), u64::MAX)?;
    let encoding = parse_encoding(path, require("encoding")?)?;
    let endian = match get("endian").map(normalize).as_deref() {
        Some("little") => Some(Endian::Little),
        Some("big") => Some(Endian::Big),
        Some(other) => {
            return Err(bad(format!(
                "endian: '{}' is neither little nor big",
                other.escape_default()
            )));
        }
        None => None,
    };
    if endian.is_none() && dtype.size() > 1 && encoding != Encoding::Ascii {
        return Err(bad(format!(
            "the header has no 'endian' field, which {dtype} data in {} encoding needs",
            encoding.name()
        )));
    }
    let endian = endian.unwrap_or(Endian::Little);

    let per_axis = |name: &str| -> Result<Option<Vec<String>>, IoError> {
        let Some(v) = get(name) else { return Ok(None) };
        let items = split_vectors(v).map_err(|e| bad(format!("{name}: {e}")))?;
        if items.len() != 3 {
            return Err(bad(format!(
                "{name} has {} entries but dimension is 3",
                items.len()
            )));
        }
        Ok(Some(items))
    };

    if let Some(kinds) = per_axis("kinds")? {
        for (axis, k) in kinds.iter().enumerate() {
            if is_non_spatial_kind(k) {
                return Err(bad(format!(
                    "kinds says axis {} is '{k}', not a spatial axis: a volume needs 3 spatial axes",
                    AXES[axis]
                )));
            }
        }
    }

    // Space dimension, from `space` or `space dimension`.
    let mut space_dim: Option<usize> = None;
    if let Some(s) = get("space") {
        space_dim = Some(
            space_dimension(s)
                .ok_or_else(|| bad(format!("unknown space '{}'", s.escape_default())))?,
        );
    }
    if let Some(s) = get("space dimension") {
        let n: usize = s.trim().parse().map_err(|_| {
            bad(format!(
                "space dimension: '{}' is not a whole number",
                s.escape_default()
            ))
        })?;
        if space_dim.is_some_and(|d| d != n) {
            return Err(bad(format!(
                "space dimension {n} contradicts space '{}'",
                get("space").unwrap_or("")
            )));
        }
        space_dim = Some(n);
    }
    if let Some(d) = space_dim.filter(|&d| d != 3) {
        return Err(IoError::unsupported(
            path,
            format!("space dimension {d} is not supported: lipvol needs a 3-D space"),
        ));
    }
    let check_len = |name: &str, v: &[f64]| -> Result<(), IoError> {
        if v.len() != 3 {
            return Err(bad(format!(
                "{name}: vector has {} components but the space is 3-D",
                v.len()
            )));
        }
        Ok(())
    };

    let mut spacing = [1.0f64; 3];
    let mut orientation = None;
    if let Some(items) = per_axis("space directions")? {
        let mut m = [[0.0f64; 3]; 3];
        for (c, item) in items.iter().enumerate() {
            if item.eq_ignore_ascii_case("none") {
                return Err(bad(format!(
                    "space directions gives 'none' for axis {}: a volume needs 3 spatial axes",
                    AXES[c]
                )));
            }
            let v = parse_vector(item).map_err(|e| bad(format!("space directions: {e}")))?;
            check_len("space directions", &v)?;
            for r in 0..3 {
                m[r][c] = v[r];
            }
            spacing[c] = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        }
        let diagonal = (0..3)
            .all(|c| (0..3).all(|r| r == c || m[r][c].abs() <= DIAGONAL_TOLERANCE * spacing[c]));
        if diagonal {
            for c in 0..3 {
                if m[c][c] < 0.0 {
                    notes.push(format!(
                        "axis {} points along -{} in the file's space; rendered axis-aligned",
                        AXES[c], AXES[c]
                    ));
                }
            }
        } else {
            notes.push(
                "non-diagonal orientation (space directions); rendered axis-aligned with \
                 spacing = direction norms"
                    .into(),
            );
            orientation = Some(m);
        }
        if get("spacings").is_some() {
            notes.push("both spacings and space directions given: using space directions".into());
        }
    } else if let Some(items) = per_axis("spacings")? {
        for (axis, t) in items.iter().enumerate() {
            spacing[axis] = t.parse::<f64>().map_err(|_| {
                bad(format!(
                    "spacings: '{}' is not a number",
                    t.escape_default()
                ))
            })?;
        }
    } else {
        notes.push("the header gives no spacing: using 1 1 1".into());
    }

    let mut origin = [0.0f64; 3];
    if let Some(v) = get("space origin") {
        let v = parse_vector(v.trim()).map_err(|e| bad(format!("space origin: {e}")))?;
        check_len("space origin", &v)?;
        origin = [v[0], v[1], v[2]];
    }

    let byte_skip: i64 = match get("byte skip") {
        None => 0,
        Some(s) => match s.trim().parse::<i64>() {
            Ok(n) if n >= -1 => n,
            _ => {
                return Err(bad(format!(
                    "byte skip: '{}' must be -1 or a count of bytes",
                    s.escape_default()
                )));
            }
        },
    };
    if byte_skip == -1 && encoding != Encoding::Raw {
        return Err(bad(format!(
            "byte skip -1 (data at the end of the file) works only with raw encoding, not {}",
            encoding.name()
        )));
    }
    let line_skip: u64 = match get("line skip") {
        None => 0,
        Some(s) => s.trim().parse().map_err(|_| {
            bad(format!(
                "line skip: '{}' is not a count of lines",
                s.escape_default()
            ))
        })?,
    };

    let total: u64 = sizes3.iter().product();
    let dir = path.parent().unwrap_or(Path::new(""));
    let (data, per_file) = match get("data file") {
        None => match lines.data_offset {
            Some(off) => (DataFiles::Attached(off), total),
            None => {
                return Err(bad(
                    "the header names no 'data file' and no data follows it (no blank line \
                     after the header)"
                        .into(),
                ));
            }
        },
        Some(v) => {
            let (names, subdim) = data_file_names(v, &lines.list_files).map_err(bad)?;
            let subdim = match subdim {
                Some(d) if (1..=3).contains(&d) => d,
                Some(d) => {
                    return Err(bad(format!("data file: subdimension {d} is not 1, 2 or 3")));
                }
                None if names.len() == 1 => 3,
                None => 2,
            };
            let per_file: u64 = sizes3[..subdim].iter().product();
            let files_needed: u64 = sizes3[subdim..].iter().product();
            if names.len() as u64 != files_needed {
                return Err(bad(format!(
                    "data file lists {} file(s) but {}x{}x{} {} in {}-D parts needs {}",
                    names.len(),
                    sizes3[0],
                    sizes3[1],
                    sizes3[2],
                    dtype,
                    subdim,
                    files_needed
                )));
            }
            if let Some(n) = names.iter().find(|n| n.contains('\0')) {
                return Err(bad(format!(
                    "data file name '{}' contains a NUL byte",
                    n.escape_default()
                )));
            }
            let paths = names
                .iter()
                .map(|n| {
                    let p = Path::new(n);
                    if p.is_absolute() {
                        p.to_path_buf()
                    } else {
                        dir.join(p)
                    }
                })
                .collect();
            (DataFiles::Detached(paths), per_file)
        }
    };
    Ok(Header {
        dtype,
        sizes: sizes3,
        endian,
        encoding,
        spacing,
        origin,
        orientation,
        byte_skip,
        line_skip,
        data,
        per_file,
    })
}

/// The data file names of a `data file` field, and its subdimension if given.
fn data_file_names(value: &str, list: &[String]) -> Result<(Vec<String>, Option<usize>), String> {
    let parts: Vec<&str> = value.split_whitespace().collect();
    let parse_subdim = |s: &str| {
        s.parse::<usize>()
            .map_err(|_| format!("data file: subdimension '{s}' is not a whole number"))
    };
    if parts.first() == Some(&"LIST") {
        let subdim = match parts.get(1) {
            Some(s) => Some(parse_subdim(s)?),
            None => None,
        };
        let names: Vec<String> = list.iter().filter(|n| !n.is_empty()).cloned().collect();
        if names.is_empty() {
            return Err("data file: LIST is followed by no file names".into());
        }
        return Ok((names, subdim));
    }
    if (4..=5).contains(&parts.len()) && parts[0].contains('%') {
        let nums: Vec<Option<i64>> = parts[1..4].iter().map(|s| s.parse().ok()).collect();
        if let [Some(min), Some(max), Some(step)] = nums[..] {
            let subdim = match parts.get(4) {
                Some(s) => Some(parse_subdim(s)?),
                None => None,
            };
            if step == 0 || (step > 0 && min > max) || (step < 0 && min < max) {
                return Err(format!(
                    "data file: the range {min} to {max} in steps of {step} is empty or endless"
                ));
            }
            let count = (max as i128 - min as i128) / step as i128 + 1;
            if count > 1_000_000 {
                return Err(format!(
                    "data file: {count} files is more than any real volume"
                ));
            }
            let mut names = Vec::with_capacity(count as usize);
            let mut i = min as i128;
            for _ in 0..count {
                names.push(printf_int(parts[0], i)?);
                i += step as i128;
            }
            return Ok((names, subdim));
        }
    }
    Ok((vec![value.trim().to_string()], None))
}

/// Formats one integer into a printf pattern with a single `%d`/`%i`/`%u` conversion
/// (flags `0` and `-`, a width); `%%` is a percent sign.
fn printf_int(pattern: &str, value: i128) -> Result<String, String> {
    let mut out = String::new();
    let mut chars = pattern.chars().peekable();
    let mut used = false;
    while let Some(c) = chars.next() {
        if c != '%' {
            out.push(c);
            continue;
        }
        if chars.peek() == Some(&'%') {
            chars.next();
            out.push('%');
            continue;
        }
        let (mut zero, mut left) = (false, false);
        while let Some(&f) = chars.peek() {
            match f {
                '0' => zero = true,
                '-' => left = true,
                '+' | ' ' => {}
                _ => break,
            }
            chars.next();
        }
        let mut width = 0usize;
        while let Some(d) = chars.peek().and_then(|c| c.to_digit(10)) {
            width = (width * 10 + d as usize).min(64);
            chars.next();
        }
        match chars.next() {
            Some('d' | 'i' | 'u') if !used => used = true,
            _ => {
                return Err(format!(
                    "data file: '{pattern}' is not a pattern with one %d"
                ));
            }
        }
        let digits = value.unsigned_abs().to_string();
        let sign = if value < 0 { "-" } else { "" };
        let len = sign.len() + digits.len();
        let pad = width.saturating_sub(len);
        if left {
            out.push_str(sign);
            out.push_str(&digits);
            out.push_str(&" ".repeat(pad));
        } else if zero {
            out.push_str(sign);
            out.push_str(&"0".repeat(pad));
            out.push_str(&digits);
        } else {
            out.push_str(&" ".repeat(pad));
            out.push_str(sign);
            out.push_str(&digits);
        }
    }
    if !used {
        return Err(format!("data file: '{pattern}' has no %d"));
    }
    Ok(out)
}

/// Skips one line; returns the bytes skipped, or `None` at the end of the data.
fn skip_line(r: &mut impl BufRead) -> io::Result<Option<u64>> {
    let mut n = 0u64;
    loop {
        let buf = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buf.is_empty() {
            return Ok(None);
        }
        match buf.iter().position(|&b| b == b'\n') {
            Some(p) => {
                r.consume(p + 1);
                return Ok(Some(n + p as u64 + 1));
            }
            None => {
                let len = buf.len();
                r.consume(len);
                n += len as u64;
            }
        }
    }
}

/// Reads and discards `n` bytes; returns how many there were.
fn skip_bytes(r: &mut impl Read, n: u64) -> io::Result<u64> {
    io::copy(&mut r.take(n), &mut io::sink())
}

fn read_data<T: Sample>(
    path: &Path,
    h: &Header,
    count: usize,
    notes: &mut Vec<String>,
) -> Result<Vec<T>, IoError> {
    let [nx, ny, nz] = h.sizes;
    let sources: Vec<(PathBuf, u64, bool)> = match &h.data {
        DataFiles::Attached(off) => vec![(path.to_path_buf(), *off, false)],
        DataFiles::Detached(files) => files.iter().map(|f| (f.clone(), 0, true)).collect(),
    };
    let nfiles = sources.len();
    let what = if nfiles == 1 {
        format!("header says {nx}x{ny}x{nz} {}", h.dtype)
    } else {
        format!(
            "header says {nx}x{ny}x{nz} {}, one part in each of {nfiles} data files",
            h.dtype
        )
    };
    // `per_file` divides the checked total count, so it fits in usize.
    let per_file = h.per_file as usize;
    let per_bytes = h.per_file * T::SIZE as u64;
    let mut out = samples::alloc::<T>(count)
        .map_err(|s| short_read_error(path, s, &what, per_bytes, "bytes", ""))?;
    for (file_path, start, detached) in &sources {
        let place = if *detached {
            format!("data file {} holds", file_path.display())
        } else {
            "the data holds".to_string()
        };
        let file = File::open(file_path).map_err(|e| {
            if *detached && e.kind() == io::ErrorKind::NotFound {
                IoError::MissingDataFile {
                    path: path.to_path_buf(),
                    data_file: file_path.clone(),
                }
            } else {
                data_io(path, file_path, e)
            }
        })?;
        let len = file
            .metadata()
            .map_err(|e| data_io(path, file_path, e))?
            .len();
        let mut r = BufReader::with_capacity(1 << 16, file);
        r.seek(SeekFrom::Start(*start))
            .map_err(|e| data_io(path, file_path, e))?;
        let mut pos = *start;
        for done in 0..h.line_skip {
            match skip_line(&mut r).map_err(|e| data_io(path, file_path, e))? {
                Some(n) => pos += n,
                None => {
                    return Err(IoError::format(
                        path,
                        format!(
                            "line skip {} passes the end of the data ({place} only {done} lines)",
                            h.line_skip
                        ),
                    ));
                }
            }
        }
        let size_error = |found: u64| IoError::DataSize {
            path: path.to_path_buf(),
            what: what.clone(),
            expected: per_bytes,
            place: place.clone(),
            found,
            unit: "bytes",
        };
        let fail =
            |s: ShortRead, place: &str| short_read_error(path, s, &what, per_bytes, "bytes", place);
        match h.encoding {
            Encoding::Raw => {
                let have = len.saturating_sub(pos);
                if h.byte_skip == -1 {
                    if have < per_bytes {
                        return Err(size_error(have));
                    }
                    r.seek(SeekFrom::Start(len - per_bytes))
                        .map_err(|e| data_io(path, file_path, e))?;
                } else {
                    let skip = h.byte_skip as u64;
                    let have = have.saturating_sub(skip);
                    if have < per_bytes {
                        return Err(IoError::DataSize {
                            path: path.to_path_buf(),
                            what: if skip > 0 {
                                format!("{what} after a byte skip of {skip}")
                            } else {
                                what.clone()
                            },
                            expected: per_bytes,
                            place: place.clone(),
                            found: have,
                            unit: "bytes",
                        });
                    }
                    if have > per_bytes {
                        notes.push(format!(
                            "{} bytes after the data ignored{}",
                            have - per_bytes,
                            if *detached {
                                format!(" in {}", file_path.display())
                            } else {
                                String::new()
                            }
                        ));
                    }
                    r.seek(SeekFrom::Start(pos + skip))
                        .map_err(|e| data_io(path, file_path, e))?;
                }
                read_binary::<T>(&mut r, per_file, h.endian, &mut out)
                    .map_err(|s| fail(s, &place))?;
            }
            Encoding::Gzip => {
                let mut dec = MultiGzDecoder::new(r);
                let skip = h.byte_skip as u64;
                if skip > 0 {
                    let skipped =
                        skip_bytes(&mut dec, skip).map_err(|e| gzip_error(path, file_path, e))?;
                    if skipped < skip {
                        return Err(IoError::format(
                            path,
                            format!(
                                "byte skip {skip} passes the end of the gzip data ({skipped} bytes)"
                            ),
                        ));
                    }
                }
                read_binary::<T>(&mut dec, per_file, h.endian, &mut out).map_err(|s| match s {
                    ShortRead::End {
                        cause: Some(e),
                        found,
                    } if e.kind() == io::ErrorKind::InvalidInput && found == 0 => {
                        gzip_error(path, file_path, e)
                    }
                    s => fail(s, "the gzip data expands to only"),
                })?;
            }
            Encoding::Ascii => {
                let skip = h.byte_skip as u64;
                if skip > 0 {
                    let skipped =
                        skip_bytes(&mut r, skip).map_err(|e| data_io(path, file_path, e))?;
                    if skipped < skip {
                        return Err(size_error(0));
                    }
                }
                read_text::<T>(&mut r, per_file, &mut out).map_err(|s| {
                    short_read_error(
                        path,
                        s,
                        &what,
                        h.per_file,
                        "values",
                        &format!("{place} only"),
                    )
                })?;
            }
        }
    }
    Ok(out)
}

/// An OS error on data file `file` of header `path`: the message names both, the kind is kept.
fn data_io(path: &Path, file: &Path, e: io::Error) -> IoError {
    if file == path {
        IoError::io(path, e)
    } else {
        IoError::io(
            path,
            io::Error::new(e.kind(), format!("data file {}: {e}", file.display())),
        )
    }
}

/// A gzip stream that could not even start.
fn gzip_error(path: &Path, file: &Path, e: io::Error) -> IoError {
    if samples::is_data_error(&e) {
        IoError::format(path, format!("the data is not valid gzip: {e}"))
    } else {
        data_io(path, file, e)
    }
}

/// Writes a volume as an attached NRRD file (`NRRD0004`, little-endian, raw or gzip)
/// atomically: a temporary file in the same directory is renamed into place when complete.
///
/// The header has `type`, `dimension: 3`, `sizes` (x y z) and `spacings`; when the origin is
/// not zero it uses `space dimension: 3`, `space directions` (diagonal) and `space origin`
/// instead of `spacings`, which NRRD does not allow together with an origin.
pub fn write_nrrd(path: impl AsRef<Path>, volume: &AnyVolume, gzip: bool) -> Result<(), IoError> {
    let path = path.as_ref();
    let header = nrrd_header(volume, gzip);
    write_atomically(path, |w| {
        w.write_all(header.as_bytes())?;
        if gzip {
            let mut enc = GzEncoder::new(&mut *w, Compression::new(6));
            lipvol::with_volume!(volume, v => write_le(&mut enc, v.samples()))?;
            enc.finish()?;
        } else {
            lipvol::with_volume!(volume, v => write_le(&mut *w, v.samples()))?;
        }
        Ok(())
    })
}

fn nrrd_type_name(d: DType) -> &'static str {
    match d {
        DType::U8 => "uint8",
        DType::I8 => "int8",
        DType::U16 => "uint16",
        DType::I16 => "int16",
        DType::U32 => "uint32",
        DType::I32 => "int32",
        DType::F32 => "float",
        DType::F64 => "double",
    }
}

fn nrrd_header(volume: &AnyVolume, gzip: bool) -> String {
    let g = volume.grid();
    let [nx, ny, nz] = g.dims;
    let [sx, sy, sz] = g.spacing;
    let [ox, oy, oz] = g.origin;
    let mut h = String::from("NRRD0004\n# written by lipvol-io\n");
    h += &format!("type: {}\n", nrrd_type_name(volume.dtype()));
    h += "dimension: 3\n";
    h += &format!("sizes: {nx} {ny} {nz}\n");
    if g.origin == [0.0; 3] {
        h += &format!("spacings: {sx} {sy} {sz}\n");
    } else {
        h += "space dimension: 3\n";
        h += &format!("space directions: ({sx},0,0) (0,{sy},0) (0,0,{sz})\n");
        h += &format!("space origin: ({ox},{oy},{oz})\n");
    }
    h += "kinds: domain domain domain\n";
    h += "endian: little\n";
    h += &format!("encoding: {}\n\n", if gzip { "gzip" } else { "raw" });
    h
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
