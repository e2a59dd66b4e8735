//! MetaImage (ITK's MetaIO): `.mha` (header and data in one file) and `.mhd` (header beside a
//! raw or zlib-compressed data file), read and written by hand.
//!
//! Read: `Key = Value` lines up to `ElementDataFile`, which ends the header; keys are taken
//! case-insensitively. `NDims` 3; `DimSize`; `ElementType` `MET_UCHAR`, `MET_CHAR`,
//! `MET_USHORT`, `MET_SHORT`, `MET_UINT`, `MET_INT`, `MET_ULONG`, `MET_LONG` (32-bit in
//! MetaIO), `MET_FLOAT`, `MET_DOUBLE`; `ElementNumberOfChannels` 1; `ElementSpacing` (else
//! `ElementSize`, else 1); `Offset` (or `Origin`, `Position`); `TransformMatrix` (or
//! `Rotation`, `Orientation`), whose values list the direction of axis 0, then 1, then 2, as
//! ITK reads them; `BinaryDataByteOrderMSB` (or `ElementByteOrderMSB`); `CompressedData`
//! (zlib, read to its checksum); `HeaderSize` (bytes to skip in each data file, `-1`: the
//! data is the end of the file); `ElementDataFile` `LOCAL`, one file, `LIST [2D|3D]` with
//! the names on the following lines, or `pattern min max step`. The world is ITK's LPS.
//!
//! Write: [`write_metaimage`] writes one file with `ElementDataFile = LOCAL`, raw data,
//! little-endian, with `TransformMatrix`, `Offset` and `ElementSpacing`.

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use flate2::read::ZlibDecoder;
use lipvol::{AnyVolume, DType};

use crate::atomic::write_atomically;
use crate::error::IoError;
use crate::mapped::{Spot, map_samples};
use crate::samples::{self, Endian, read_binary, with_dtype, write_le};
use crate::{
    ReadOptions, ReadVolume, affine, compressed, finish_volume, finish_volume_store, limits,
    placement,
};

/// Longest header accepted, in bytes (a LIST of many slice names included).
const MAX_HEADER: u64 = 16 << 20;

/// Whether `head` starts like a MetaImage header.
pub(crate) fn sniff(head: &[u8]) -> bool {
    let text = String::from_utf8_lossy(&head[..head.len().min(256)]);
    let first = text
        .trim_start()
        .split(['\n', '='])
        .next()
        .unwrap_or("")
        .trim();
    ["ObjectType", "NDims", "ObjectSubType", "Comment"]
        .iter()
        .any(|k| first.eq_ignore_ascii_case(k))
        && text.contains('=')
}

/// Where the data is.
enum DataSource {
    /// In the header's own file, from this offset.
    Local(u64),
    /// In these files, an equal part in each.
    Files(Vec<PathBuf>),
}

struct Header {
    dims: Vec<u64>,
    dtype: DType,
    endian: Endian,
    compressed: bool,
    header_size: i64,
    spacing: [f64; 3],
    origin: [f64; 3],
    /// Axis directions as columns.
    direction: [[f64; 3]; 3],
    source: DataSource,
    comments: Vec<String>,
    notes: Vec<String>,
}

pub(crate) fn read(path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    let mut r = BufReader::with_capacity(1 << 16, file);
    let h = parse_header(path, &mut r)?;
    drop(r);
    let layout = limits::check_volume(path, &h.dims, h.dtype.size(), opts.sample_limit())?;
    let mut m = [[0.0; 4]; 3];
    for row in 0..3 {
        for c in 0..3 {
            m[row][c] = h.direction[row][c] * h.spacing[c];
        }
        m[row][3] = h.origin[row];
    }
    let (spacing, origin, direction) =
        affine::split(path, &m, "TransformMatrix and ElementSpacing")?;
    let place = placement(path, spacing, origin, opts)?;
    let files: Vec<(PathBuf, u64)> = match &h.source {
        DataSource::Local(off) => vec![(path.to_path_buf(), *off)],
        DataSource::Files(f) => f.iter().map(|p| (p.clone(), 0)).collect(),
    };
    let n = files.len() as u64;
    if !(layout.count as u64).is_multiple_of(n) {
        return Err(IoError::format(
            path,
            format!(
                "{} samples cannot be split evenly over {n} data files",
                layout.count
            ),
        ));
    }
    let per_file = layout.count / n as usize;
    let per_bytes = per_file as u64 * h.dtype.size() as u64;
    let [nx, ny, nz] = layout.dims;
    let what = format!("header says {nx}x{ny}x{nz} {}", h.dtype);
    let mut notes = h.notes;
    let spot = if h.compressed {
        Err("the data is zlib-compressed")
    } else if h.header_size < 0 {
        Err("HeaderSize = -1")
    } else if files.len() > 1 {
        Err("the samples are split over several data files")
    } else {
        Ok(Spot {
            file: &files[0].0,
            offset: files[0].1.saturating_add(h.header_size as u64),
        })
    };
    let volume = with_dtype!(h.dtype, T => {
        if let Some(store) = map_samples::<T>(path, spot, layout.count, h.endian, opts, &mut notes)? {
            finish_volume_store::<T>(path, layout.dims, place, direction, store)?
        } else {
        let mut out = samples::alloc::<T>(layout.count)
            .map_err(|s| crate::short_read_error(path, s, &what, layout.bytes, "bytes", ""))?;
        for (file_path, start) in &files {
            let place = if file_path == path {
                "the data holds".to_string()
            } else {
                format!("data file {} holds", file_path.display())
            };
            let f = File::open(file_path).map_err(|e| {
                if file_path != path && e.kind() == io::ErrorKind::NotFound {
                    IoError::MissingDataFile { path: path.to_path_buf(), data_file: file_path.clone() }
                } else {
                    IoError::io(path, e)
                }
            })?;
            let len = f.metadata().map_err(|e| IoError::io(path, e))?.len();
            let mut r = BufReader::with_capacity(1 << 16, f);
            let begin = if h.header_size == -1 {
                if h.compressed {
                    return Err(IoError::format(path, "HeaderSize = -1 cannot be used with CompressedData"));
                }
                len.checked_sub(per_bytes).ok_or_else(|| IoError::DataSize {
                    path: path.to_path_buf(), what: what.clone(), expected: per_bytes,
                    place: place.clone(), found: len, unit: "bytes",
                })?
            } else {
                start.saturating_add(h.header_size as u64)
            };
            r.seek(SeekFrom::Start(begin)).map_err(|e| IoError::io(path, e))?;
            let have = len.saturating_sub(begin);
            if h.compressed {
                let mut dec = ZlibDecoder::new(r);
                read_binary::<T>(&mut dec, per_file, h.endian, &mut out).map_err(|s| match s {
                    samples::ShortRead::End { cause: Some(e), found } => IoError::format(
                        path,
                        format!("{what}, but the zlib data of {} is corrupt or cut off after {found} bytes: {e}", file_path.display()),
                    ),
                    s => crate::short_read_error(path, s, &what, per_bytes, "bytes", "the zlib data expands to only"),
                })?;
                let extra = compressed::finish(path, &mut dec, "the zlib data")?;
                if extra > 0 {
                    notes.push(format!("{extra} bytes after the data in the zlib stream ignored"));
                }
            } else {
                if have < per_bytes {
                    return Err(IoError::DataSize {
                        path: path.to_path_buf(), what: what.clone(), expected: per_bytes,
                        place, found: have, unit: "bytes",
                    });
                }
                if have > per_bytes {
                    notes.push(format!("{} bytes after the data ignored", have - per_bytes));
                }
                read_binary::<T>(&mut r, per_file, h.endian, &mut out).map_err(|s| {
                    crate::short_read_error(path, s, &what, per_bytes, "bytes", &place)
                })?;
            }
        }
        finish_volume::<T>(path, layout.dims, place, direction, out)?
        }
    });
    Ok(ReadVolume {
        volume,
        format: "metaimage",
        frame: Some("LPS"),
        rescale: None,
        comments: h.comments,
        notes,
    })
}

fn parse_bool(v: &str) -> Option<bool> {
    match v.trim().to_ascii_lowercase().as_str() {
        "true" | "1" | "yes" => Some(true),
        "false" | "0" | "no" => Some(false),
        _ => None,
    }
}

fn parse_numbers(path: &Path, key: &str, v: &str, n: usize) -> Result<Vec<f64>, IoError> {
    let out: Vec<f64> = v
        .split_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            IoError::format(
                path,
                format!("{key}: '{}' is not a list of numbers", v.escape_default()),
            )
        })?;
    if out.len() != n {
        return Err(IoError::format(
            path,
            format!("{key} has {} values, but a 3-D image needs {n}", out.len()),
        ));
    }
    if let Some(bad) = out.iter().find(|x| !x.is_finite()) {
        return Err(IoError::format(
            path,
            format!("{key} holds {bad}, which is not finite"),
        ));
    }
    Ok(out)
}

fn parse_header(path: &Path, r: &mut impl BufRead) -> Result<Header, IoError> {
    let bad = |p: String| IoError::format(path, p);
    let mut fields: Vec<(String, String)> = Vec::new();
    let mut comments = Vec::new();
    let mut consumed: u64 = 0;
    let mut line = Vec::new();
    let data_file = loop {
        line.clear();
        let n = r
            .by_ref()
            .take(MAX_HEADER.saturating_sub(consumed) + 1)
            .read_until(b'\n', &mut line)
            .map_err(|e| IoError::io(path, e))?;
        if n == 0 {
            return Err(bad(
                "the header ends without ElementDataFile (which must be its last field)".into(),
            ));
        }
        consumed += n as u64;
        if consumed > MAX_HEADER {
            return Err(bad(format!("the header is longer than {MAX_HEADER} bytes")));
        }
        let text = String::from_utf8_lossy(&line);
        let text = text.trim_end_matches(['\n', '\r']);
        if text.trim().is_empty() {
            continue;
        }
        let Some((k, v)) = text.split_once('=') else {
            return Err(bad(format!(
                "header line {} ('{}') is not 'Key = Value'",
                fields.len() + comments.len() + 1,
                text.chars().take(80).collect::<String>().escape_default()
            )));
        };
        let (k, v) = (k.trim().to_ascii_lowercase(), v.trim().to_string());
        if k == "comment" {
            comments.push(v);
            continue;
        }
        if k == "elementdatafile" {
            break v;
        }
        fields.push((k, v));
    };
    let get = |k: &str| {
        fields
            .iter()
            .rev()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    };
    let mut notes = Vec::new();
    if let Some(t) = get("objecttype").filter(|t| !t.eq_ignore_ascii_case("image")) {
        return Err(IoError::unsupported(
            path,
            format!("ObjectType {t} is not an image"),
        ));
    }
    let ndims = get("ndims").ok_or_else(|| bad("NDims is missing".into()))?;
    let ndims: usize = ndims
        .trim()
        .parse()
        .map_err(|_| bad(format!("NDims '{}' is not a count", ndims.escape_default())))?;
    let dim_text = get("dimsize").ok_or_else(|| bad("DimSize is missing".into()))?;
    let dims: Vec<u64> = dim_text
        .split_whitespace()
        .map(|t| t.parse::<u64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            bad(format!(
                "DimSize '{}' is not a list of sizes",
                dim_text.escape_default()
            ))
        })?;
    if dims.len() != ndims {
        return Err(bad(format!(
            "DimSize has {} sizes but NDims is {ndims}",
            dims.len()
        )));
    }
    if ndims != 3 {
        return Err(IoError::Dimensions {
            path: path.to_path_buf(),
            found: ndims,
            shape: dims,
        });
    }
    if let Some(c) = get("elementnumberofchannels").filter(|c| c.trim() != "1") {
        return Err(IoError::unsupported(
            path,
            format!("ElementNumberOfChannels {c}: lipvol reads scalar images (1 channel)"),
        ));
    }
    let et = get("elementtype").ok_or_else(|| bad("ElementType is missing".into()))?;
    let dtype = match et.trim().to_ascii_uppercase().as_str() {
        "MET_UCHAR" => DType::U8,
        "MET_CHAR" => DType::I8,
        "MET_USHORT" => DType::U16,
        "MET_SHORT" => DType::I16,
        "MET_UINT" | "MET_ULONG" => DType::U32,
        "MET_INT" | "MET_LONG" => DType::I32,
        "MET_FLOAT" => DType::F32,
        "MET_DOUBLE" => DType::F64,
        other => {
            return Err(IoError::unsupported(
                path,
                format!(
                    "ElementType {other} is not supported: lipvol reads 8- to 32-bit integers, MET_FLOAT and MET_DOUBLE"
                ),
            ));
        }
    };
    let msb = match get("binarydatabyteordermsb").or(get("elementbyteordermsb")) {
        None => false,
        Some(v) => parse_bool(v).ok_or_else(|| {
            bad(format!(
                "BinaryDataByteOrderMSB '{}' is not True or False",
                v.escape_default()
            ))
        })?,
    };
    if let Some(v) = get("binarydata")
        && parse_bool(v) == Some(false)
    {
        return Err(IoError::unsupported(
            path,
            "BinaryData = False (text data) is not supported",
        ));
    }
    let compressed = match get("compresseddata") {
        None => false,
        Some(v) => parse_bool(v).ok_or_else(|| {
            bad(format!(
                "CompressedData '{}' is not True or False",
                v.escape_default()
            ))
        })?,
    };
    let header_size: i64 = match get("headersize") {
        None => 0,
        Some(v) => match v.trim().parse::<i64>() {
            Ok(n) if n >= -1 => n,
            _ => {
                return Err(bad(format!(
                    "HeaderSize '{}' must be -1 or a count of bytes",
                    v.escape_default()
                )));
            }
        },
    };
    let spacing = match get("elementspacing")
        .map(|v| ("ElementSpacing", v))
        .or(get("elementsize").map(|v| ("ElementSize", v)))
    {
        Some((k, v)) => {
            let s = parse_numbers(path, k, v, 3)?;
            [s[0], s[1], s[2]]
        }
        None => {
            notes.push("the header gives no ElementSpacing: using 1 1 1".into());
            [1.0; 3]
        }
    };
    let origin = match ["offset", "origin", "position"]
        .iter()
        .find_map(|k| get(k).map(|v| (*k, v)))
    {
        Some((k, v)) => {
            let o = parse_numbers(path, k, v, 3)?;
            [o[0], o[1], o[2]]
        }
        None => [0.0; 3],
    };
    let mut direction = lipvol::volume::IDENTITY;
    if let Some((k, v)) = ["transformmatrix", "rotation", "orientation"]
        .iter()
        .find_map(|k| get(k).map(|v| (*k, v)))
    {
        let t = parse_numbers(path, k, v, 9)?;
        // Value 3 * axis + component, as ITK's MetaImageIO reads it.
        for axis in 0..3 {
            for comp in 0..3 {
                direction[comp][axis] = t[3 * axis + comp];
            }
        }
    }
    if let Some(o) = get("anatomicalorientation") {
        notes.push(format!(
            "AnatomicalOrientation {o} (the world is taken as LPS, as ITK does)"
        ));
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let source = data_source(path, r, &data_file, consumed, dir)?;
    Ok(Header {
        dims,
        dtype,
        endian: if msb { Endian::Big } else { Endian::Little },
        compressed,
        header_size,
        spacing,
        origin,
        direction,
        source,
        comments,
        notes,
    })
}

/// The data files `ElementDataFile` names (relative to the header's directory).
fn data_source(
    path: &Path,
    r: &mut impl BufRead,
    value: &str,
    consumed: u64,
    dir: &Path,
) -> Result<DataSource, IoError> {
    let bad = |p: String| IoError::format(path, p);
    let words: Vec<&str> = value.split_whitespace().collect();
    match words.first().map(|w| w.to_ascii_uppercase()) {
        None => Err(bad("ElementDataFile is empty".into())),
        Some(w) if w == "LOCAL" => Ok(DataSource::Local(consumed)),
        Some(w) if w == "LIST" => {
            let mut names = Vec::new();
            let mut text = String::new();
            r.take(MAX_HEADER)
                .read_to_string(&mut text)
                .map_err(|e| IoError::io(path, e))?;
            for l in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
                names.push(dir.join(l));
            }
            if names.is_empty() {
                return Err(bad("ElementDataFile = LIST names no files".into()));
            }
            Ok(DataSource::Files(names))
        }
        Some(_) if words.len() >= 3 && value.contains('%') => {
            let nums: Vec<i64> = words[1..]
                .iter()
                .take(3)
                .map(|t| t.parse::<i64>())
                .collect::<Result<_, _>>()
                .map_err(|_| {
                    bad(format!(
                        "ElementDataFile '{value}': expected 'pattern min max [step]'"
                    ))
                })?;
            let (lo, hi, step) = (nums[0], nums[1], *nums.get(2).unwrap_or(&1));
            if step == 0 || (hi - lo) / step < 0 || (hi - lo) / step > 1 << 20 {
                return Err(bad(format!(
                    "ElementDataFile '{value}': the range {lo}..{hi} step {step} is empty or too long"
                )));
            }
            let mut names = Vec::new();
            let mut i = lo;
            while (step > 0 && i <= hi) || (step < 0 && i >= hi) {
                names.push(dir.join(
                    printf_int(words[0], i).map_err(|e| bad(format!("ElementDataFile: {e}")))?,
                ));
                i += step;
            }
            Ok(DataSource::Files(names))
        }
        Some(_) => Ok(DataSource::Files(vec![dir.join(value)])),
    }
}

/// Widest `%0Nd` field of a file-name pattern taken (a name is at most 255 bytes on common
/// file systems); a wider one is refused, not formatted (Rust's formatter panics past
/// 65535, and a million names of that width would not fit in memory).
const MAX_PATTERN_WIDTH: usize = 64;

/// `pattern` with its one `%d`-style conversion (flags, width) replaced by `value`.
fn printf_int(pattern: &str, value: i64) -> Result<String, String> {
    let start = pattern.find('%').ok_or("no % in the pattern")?;
    let rest = &pattern[start + 1..];
    let end = rest
        .find(|c: char| c.is_ascii_alphabetic())
        .ok_or("no conversion after %")?;
    if !matches!(&rest[end..end + 1], "d" | "i" | "u") {
        return Err(format!(
            "conversion %{} is not an integer one",
            &rest[..=end]
        ));
    }
    let spec = &rest[..end];
    let zero = spec.starts_with('0');
    let digits = spec.trim_start_matches('0');
    let width: usize = if digits.is_empty() {
        0
    } else {
        digits
            .parse()
            .ok()
            .filter(|&w| w <= MAX_PATTERN_WIDTH)
            .ok_or_else(|| {
                format!(
                    "the field width '{digits}' of %{} is not a number up to {MAX_PATTERN_WIDTH}",
                    &rest[..=end]
                )
            })?
    };
    let num = if zero {
        format!("{value:0width$}")
    } else {
        format!("{value:width$}")
    };
    Ok(format!("{}{num}{}", &pattern[..start], &rest[end + 1..]))
}

fn element_type(d: DType) -> &'static str {
    match d {
        DType::U8 => "MET_UCHAR",
        DType::I8 => "MET_CHAR",
        DType::U16 => "MET_USHORT",
        DType::I16 => "MET_SHORT",
        DType::U32 => "MET_UINT",
        DType::I32 => "MET_INT",
        DType::F32 => "MET_FLOAT",
        DType::F64 => "MET_DOUBLE",
    }
}

/// Writes `volume` as MetaImage with its data in the same file (`ElementDataFile = LOCAL`),
/// atomically; `frame` is the world its grid is in (`"RAS"` is turned into MetaImage's LPS).
pub fn write_metaimage(
    path: impl AsRef<Path>,
    volume: &AnyVolume,
    frame: Option<&str>,
) -> Result<(), IoError> {
    let path = path.as_ref();
    let g = volume.grid();
    let m = affine::in_frame(g, frame, "LPS");
    let [nx, ny, nz] = g.dims;
    let mut h = String::new();
    h += "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\n";
    // The unit directions themselves (not the affine over the spacing, which would round).
    let mut dir = *g.direction();
    if matches!(frame, Some(f) if f != "LPS") {
        for row in dir.iter_mut().take(2) {
            for v in row.iter_mut() {
                *v = -*v;
            }
        }
    }
    let tm: Vec<String> = (0..3)
        .flat_map(|axis| (0..3).map(move |comp| (axis, comp)))
        .map(|(axis, comp)| format!("{}", dir[comp][axis]))
        .collect();
    h += &format!("TransformMatrix = {}\n", tm.join(" "));
    h += &format!("Offset = {} {} {}\n", m[0][3], m[1][3], m[2][3]);
    let spacing = format!("{} {} {}\n", g.spacing[0], g.spacing[1], g.spacing[2]);
    let rest = format!(
        "DimSize = {nx} {ny} {nz}\nElementType = {}\nElementDataFile = LOCAL\n",
        element_type(volume.dtype())
    );
    // Spaces before the spacing's numbers (read as whitespace between numbers by MetaIO
    // and by lipvol) make the samples start aligned, so that a memory map is used in place.
    let before = h.len() + "ElementSpacing = ".len() + spacing.len() + rest.len();
    let pad = " ".repeat(crate::samples::padding_to_align(before));
    h += &format!("ElementSpacing = {pad}{spacing}{rest}");
    write_atomically(path, |w| {
        w.write_all(h.as_bytes())?;
        lipvol::with_volume!(volume, v => write_le(&mut *w, v.samples()))
    })
}

pub(crate) fn write_for_table(
    path: &Path,
    volume: &AnyVolume,
    frame: Option<&'static str>,
) -> Result<(), IoError> {
    write_metaimage(path, volume, frame)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns() {
        assert_eq!(printf_int("s%03d.raw", 7).unwrap(), "s007.raw");
        assert_eq!(printf_int("s%d.raw", 12).unwrap(), "s12.raw");
        assert!(printf_int("s%s.raw", 1).is_err());
        // Found by fuzzing: a width past 65535 made the formatter panic.
        assert!(printf_int("s%1111111111112d.raw", 1).is_err());
        assert!(printf_int("s%65d.raw", 1).is_err());
        assert_eq!(printf_int("s%64d", 1).unwrap().len(), 65);
        assert!(printf_int("s%-3d.raw", 1).is_err());
    }
}
