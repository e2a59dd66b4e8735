//! The header's fields interpreted: type, sizes, encoding, endianness, placement (spacings,
//! space directions and origin) and where the data is.

use super::data_files::data_file_names;
use super::header::normalize;
use super::*;

/// Relative size of an off-diagonal term of `space directions` still taken as zero.
pub(super) const DIAGONAL_TOLERANCE: f64 = 1e-9;

/// The sample type for a NRRD `type` field.
pub(super) fn parse_type(path: &Path, value: &str) -> Result<DType, IoError> {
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

pub(super) fn parse_encoding(path: &Path, value: &str) -> Result<Encoding, IoError> {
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
pub(super) fn split_vectors(value: &str) -> Result<Vec<String>, String> {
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
pub(super) fn parse_vector(item: &str) -> Result<Vec<f64>, String> {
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
pub(super) fn space_dimension(name: &str) -> Option<usize> {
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

/// The anatomical frame a `space` field names, as `RAS` or `LPS` (`LAS` and the scanner
/// spaces state none of the two).
fn anatomical_frame(name: &str) -> Option<&'static str> {
    match normalize(name).as_str() {
        "right-anterior-superior" | "ras" | "right-anterior-superior-time" | "rast" => Some("RAS"),
        "left-posterior-superior" | "lps" | "left-posterior-superior-time" | "lpst" => Some("LPS"),
        _ => None,
    }
}

/// Kinds that mark an axis as something other than a spatial (domain) axis.
pub(super) fn is_non_spatial_kind(kind: &str) -> bool {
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
pub(super) const KNOWN_FIELDS: &[&str] = &[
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

pub(super) fn interpret(
    path: &Path,
    lines: HeaderLines,
    notes: &mut Vec<String>,
) -> Result<Header, IoError> {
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
    let mut direction = None;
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
        // Exactly the world axes (up to rounding of the file's decimals): kept axis-aligned.
        let aligned = (0..3).all(|c| {
            (0..3).all(|r| {
                if r == c {
                    m[r][c] > 0.0
                } else {
                    m[r][c].abs() <= DIAGONAL_TOLERANCE * spacing[c]
                }
            })
        });
        if !aligned {
            direction = Some(m);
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
        direction,
        frame: get("space").and_then(anatomical_frame),
        byte_skip,
        line_skip,
        data,
        per_file,
    })
}
