//! NumPy `.npy` files (format versions 1, 2 and 3).
//!
//! A volume is a 3-D array indexed `a[z, y, x]`: in C order its memory is x fastest, which is
//! lipvol's layout, so `nx = shape[2]`, `ny = shape[1]`, `nz = shape[0]`. A Fortran-ordered
//! array of the same shape (z fastest in memory) is reordered into the same logical volume.
//! Both byte orders are read for dtypes `u1 i1 u2 i2 u4 i4 f4 f8` (and `b1`, read as uint8);
//! 64-bit integers, complex, object, string and structured dtypes are refused. `.npy` has no
//! spacing or origin: they come from [`ReadOptions`](crate::ReadOptions) (default 1 and 0).
//!
//! The header is parsed here rather than with the `npyz` crate (0.9): `npyz` multiplies the
//! shape without overflow checks while parsing the header (`NpyHeader::from_parts`), so a
//! crafted header panics (debug) or wraps (release) before a caller can check the size,
//! and it reads element by element through a generic deserializer. The header is a small
//! Python dict literal; the parser below handles the literal forms NumPy writes (strings,
//! ints with an optional `L`, `True`/`False`/`None`, tuples, lists, dicts) with bounded
//! nesting, and nothing else.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom, Write};
use std::path::Path;

use lipvol::{AnyVolume, DType, Voxel};

use crate::atomic::write_atomically;
use crate::error::IoError;
use crate::mapped::{Spot, map_samples};
use crate::samples::{self, Endian, Sample, fill, read_binary, with_dtype, write_le};
use crate::{
    ReadOptions, ReadVolume, finish_volume, finish_volume_store, limits, placement,
    short_read_error,
};

const MAGIC: &[u8; 6] = b"\x93NUMPY";
/// NumPy itself refuses headers over 10 000 bytes by default; this is more lenient.
const MAX_HEADER_LEN: u64 = 1 << 20;

/// What the header of a `.npy` file says.
#[derive(Clone, Debug)]
struct Header {
    /// `descr` as written, for messages.
    descr: String,
    dtype: DType,
    endian: Endian,
    /// `b1`: read as uint8.
    is_bool: bool,
    fortran_order: bool,
    shape: Vec<u64>,
    /// Byte offset of the data in the file.
    data_offset: u64,
}

impl Header {
    fn shape_text(&self) -> String {
        shape_tuple(&self.shape)
    }
}

fn shape_tuple(shape: &[u64]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// Reads a `.npy` volume.
pub(crate) fn read(path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    let file_len = file.metadata().map_err(|e| IoError::io(path, e))?.len();
    let mut r = BufReader::with_capacity(1 << 16, file);
    let h = read_header(path, &mut r)?;
    if h.shape.len() != 3 {
        return Err(IoError::Dimensions {
            path: path.to_path_buf(),
            found: h.shape.len(),
            shape: h.shape.clone(),
        });
    }
    let sizes = [h.shape[2], h.shape[1], h.shape[0]];
    let layout = limits::check_volume(path, &sizes, h.dtype.size(), opts.sample_limit())?;
    if h.fortran_order && layout.bytes.saturating_mul(2) > opts.max_bytes {
        // Reordering needs the file's order and the volume's at once.
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            bytes: layout.bytes.saturating_mul(2),
            limit: opts.max_bytes,
        });
    }
    let (spacing, origin) = placement(path, [1.0; 3], [0.0; 3], opts)?;
    let mut notes = Vec::new();
    let trailing = check_data_len(path, &h, layout.bytes, file_len)?;
    if trailing > 0 {
        notes.push(format!("{trailing} bytes after the array data ignored"));
    }
    if h.is_bool {
        notes.push(BOOL_NOTE.into());
    }
    if h.fortran_order {
        notes.push("Fortran-ordered array reordered to x fastest".into());
    }
    let shape: Vec<usize> = vec![layout.dims[2], layout.dims[1], layout.dims[0]];
    let spot = if h.fortran_order {
        Err("a Fortran-ordered array is reordered")
    } else {
        Ok(Spot {
            file: path,
            offset: h.data_offset,
        })
    };
    let volume = with_dtype!(h.dtype, T => {
        if let Some(store) = map_samples::<T>(path, spot, layout.count, h.endian, opts, &mut notes)? {
            finish_volume_store::<T>(path, layout.dims, (spacing, origin), None, store)?
        } else {
            let data = read_data::<T>(path, &mut r, &h, layout.count, layout.bytes)?;
            let data = if h.fortran_order { fortran_to_c(path, &data, &shape)? } else { data };
            finish_volume::<T>(path, layout.dims, (spacing, origin), None, data)?
        }
    });
    Ok(ReadVolume {
        volume,
        frame: None,
        rescale: None,
        format: "npy",
        comments: Vec::new(),
        notes,
    })
}

/// What every front-end says of a boolean array: it is read as uint8 0/1 (NumPy's own
/// `array.view(numpy.uint8)`, no copy), the same in the CLI, `lipvol.open` and
/// `Volume.from_numpy`.
pub const BOOL_NOTE: &str = "boolean array read as uint8 (0 and 1)";

/// Reads a `.npy` array of any shape and numeric dtype (integer or float: ray and depth
/// arrays) as `f64` values in C order (last index fastest), whatever the file's order
/// and byte order; a boolean array is refused (it holds truth values, not coordinates,
/// as Python's `Renderer.trace` says too). Returns `(shape, values)`. The limit is [`default_max_bytes`](crate::default_max_bytes).
pub fn read_npy_array_f64(path: impl AsRef<Path>) -> Result<(Vec<usize>, Vec<f64>), IoError> {
    read_npy_array_f64_limited(path.as_ref(), crate::default_max_bytes())
}

/// [`read_npy_array_f64`] with an explicit limit on the bytes of `f64` values allocated.
pub fn read_npy_array_f64_limited(
    path: impl AsRef<Path>,
    max_bytes: u64,
) -> Result<(Vec<usize>, Vec<f64>), IoError> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    let file_len = file.metadata().map_err(|e| IoError::io(path, e))?.len();
    let mut r = BufReader::with_capacity(1 << 16, file);
    let h = read_header(path, &mut r)?;
    if h.is_bool {
        return Err(IoError::Format {
            path: path.to_path_buf(),
            problem: "the array must hold real numbers (an integer or float dtype), got dtype bool"
                .into(),
        });
    }
    // Room for the values as f64, and (for other dtypes or Fortran order) one more copy.
    let (count, bytes) = limits::check_count(path, &h.shape, h.dtype.size(), u64::MAX)?;
    let needed = (count as u64).saturating_mul(8).saturating_add(
        if h.dtype != DType::F64 || h.fortran_order {
            bytes
        } else {
            0
        },
    );
    if needed > max_bytes {
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            bytes: needed,
            limit: max_bytes,
        });
    }
    check_data_len(path, &h, bytes, file_len)?;
    let shape: Vec<usize> = h.shape.iter().map(|&n| n as usize).collect();
    let values: Vec<f64> = with_dtype!(h.dtype, T => {
        let data = read_data::<T>(path, &mut r, &h, count, bytes)?;
        let data = if h.fortran_order { fortran_to_c(path, &data, &shape)? } else { data };
        if T::DTYPE == DType::F64 {
            data.into_iter().map(Voxel::to_f64).collect()
        } else {
            let mut out = samples::alloc::<f64>(count)
                .map_err(|s| short_read_error(path, s, "the array", bytes, "bytes", ""))?;
            out.extend(data.into_iter().map(Voxel::to_f64));
            out
        }
    });
    Ok((shape, values))
}

/// Checks that the file holds the whole array; returns the bytes after it.
fn check_data_len(path: &Path, h: &Header, bytes: u64, file_len: u64) -> Result<u64, IoError> {
    let have = file_len.saturating_sub(h.data_offset);
    if have < bytes {
        return Err(IoError::DataSize {
            path: path.to_path_buf(),
            what: format!("header says shape {} {}", h.shape_text(), h.descr),
            expected: bytes,
            place: "the data holds".into(),
            found: have,
            unit: "bytes",
        });
    }
    Ok(have - bytes)
}

fn read_data<T: Sample>(
    path: &Path,
    r: &mut BufReader<File>,
    h: &Header,
    count: usize,
    bytes: u64,
) -> Result<Vec<T>, IoError> {
    let what = format!("header says shape {} {}", h.shape_text(), h.descr);
    let fail = |s| short_read_error(path, s, &what, bytes, "bytes", "the data holds");
    let mut out = samples::alloc::<T>(count).map_err(fail)?;
    r.seek(SeekFrom::Start(h.data_offset))
        .map_err(|e| IoError::io(path, e))?;
    read_binary::<T>(r, count, h.endian, &mut out).map_err(fail)?;
    Ok(out)
}

/// Reorders a Fortran-ordered array (first index fastest) of `shape` into C order.
fn fortran_to_c<T: Copy>(path: &Path, src: &[T], shape: &[usize]) -> Result<Vec<T>, IoError> {
    let n = shape.len();
    let mut out = samples::alloc::<T>(src.len())
        .map_err(|s| short_read_error(path, s, "reordering the array", 0, "bytes", ""))?;
    if src.is_empty() {
        return Ok(out);
    }
    // Fortran stride of each axis.
    let mut stride = vec![1usize; n];
    for d in 1..n {
        stride[d] = stride[d - 1] * shape[d - 1];
    }
    let mut idx = vec![0usize; n];
    let mut off = 0usize;
    for _ in 0..src.len() {
        out.push(src[off]);
        let mut d = n;
        while d > 0 {
            d -= 1;
            idx[d] += 1;
            off += stride[d];
            if idx[d] < shape[d] {
                break;
            }
            off -= stride[d] * shape[d];
            idx[d] = 0;
        }
    }
    Ok(out)
}

/// Reads the magic, version and header dict, leaving nothing assumed about the reader's
/// position afterwards (the data offset is in the result).
fn read_header(path: &Path, r: &mut impl Read) -> Result<Header, IoError> {
    let mut pre = [0u8; 12];
    let got = fill(r, &mut pre[..10]).map_err(|e| IoError::io(path, e))?;
    if got == 0 {
        return Err(IoError::format(path, "the file is empty"));
    }
    if got < MAGIC.len() || &pre[..6] != MAGIC {
        return Err(IoError::format(
            path,
            "not a NumPy .npy file: it does not start with \\x93NUMPY",
        ));
    }
    if got < 10 {
        return Err(IoError::format(path, "the .npy header is cut off"));
    }
    let (major, minor) = (pre[6], pre[7]);
    let (header_len, data_start) = match major {
        1 => (u16::from_le_bytes([pre[8], pre[9]]) as u64, 10u64),
        2 | 3 => {
            if fill(r, &mut pre[10..12]).map_err(|e| IoError::io(path, e))? < 2 {
                return Err(IoError::format(path, "the .npy header is cut off"));
            }
            (
                u32::from_le_bytes([pre[8], pre[9], pre[10], pre[11]]) as u64,
                12u64,
            )
        }
        _ => {
            return Err(IoError::unsupported(
                path,
                format!(
                    ".npy format version {major}.{minor} is not supported (only 1.x, 2.x, 3.x)"
                ),
            ));
        }
    };
    if header_len > MAX_HEADER_LEN {
        return Err(IoError::format(
            path,
            format!("the .npy header claims {header_len} bytes, more than any real header"),
        ));
    }
    let mut text = vec![0u8; header_len as usize];
    let got = fill(r, &mut text).map_err(|e| IoError::io(path, e))?;
    if got < text.len() {
        return Err(IoError::format(
            path,
            format!("the .npy header is cut off: {got} of its {header_len} bytes"),
        ));
    }
    // Versions 1 and 2 are latin-1, version 3 UTF-8.
    let text: String = if major == 3 {
        String::from_utf8_lossy(&text).into_owned()
    } else {
        text.iter().map(|&b| b as char).collect()
    };
    let bad = |problem: String| IoError::format(path, format!("bad .npy header: {problem}"));
    let dict = match Parser::new(&text).parse_all().map_err(bad)? {
        Py::Dict(d) => d,
        _ => return Err(bad("it is not a dict".into())),
    };
    let get = |key: &str| {
        dict.iter()
            .find(|(k, _)| matches!(k, Py::Str(s) if s == key))
            .map(|(_, v)| v)
            .ok_or_else(|| bad(format!("no '{key}' entry")))
    };
    let fortran_order = match get("fortran_order")? {
        Py::Bool(b) => *b,
        _ => return Err(bad("'fortran_order' is not True or False".into())),
    };
    let shape = match get("shape")? {
        Py::Tuple(items) | Py::List(items) => items
            .iter()
            .map(|v| match v {
                Py::Int(n) => u64::try_from(*n).map_err(|_| bad(format!("shape entry {n}"))),
                _ => Err(bad("shape entries must be integers".into())),
            })
            .collect::<Result<Vec<u64>, IoError>>()?,
        Py::Int(n) => vec![u64::try_from(*n).map_err(|_| bad(format!("shape entry {n}")))?],
        _ => return Err(bad("'shape' is not a tuple".into())),
    };
    let (descr, dtype, endian, is_bool) = match get("descr")? {
        Py::Str(s) => {
            let (dtype, endian, is_bool) = parse_descr(path, s)?;
            (s.clone(), dtype, endian, is_bool)
        }
        Py::List(_) | Py::Tuple(_) => {
            return Err(IoError::unsupported(
                path,
                "structured (record) NumPy dtypes are not supported: save a plain numeric array",
            ));
        }
        _ => return Err(bad("'descr' is not a string".into())),
    };
    Ok(Header {
        descr,
        dtype,
        endian,
        is_bool,
        fortran_order,
        shape,
        data_offset: data_start + header_len,
    })
}

/// Maps a NumPy type string (`<f4`, `>u2`, `|u1`, ...) to `(type, byte order, is bool)`.
fn parse_descr(path: &Path, descr: &str) -> Result<(DType, Endian, bool), IoError> {
    let (order, code) = match descr.chars().next() {
        Some('<') => (Some(Endian::Little), &descr[1..]),
        Some('>') => (Some(Endian::Big), &descr[1..]),
        Some('|') | Some('=') => (None, &descr[1..]),
        _ => (None, descr),
    };
    let endian = order.unwrap_or_else(Endian::native);
    let dtype = match code {
        "u1" => DType::U8,
        "b1" => return Ok((DType::U8, endian, true)),
        "i1" => DType::I8,
        "u2" => DType::U16,
        "i2" => DType::I16,
        "u4" => DType::U32,
        "i4" => DType::I32,
        "f4" => DType::F32,
        "f8" => DType::F64,
        // No fallback to `DType::parse`: there `i8` is int8, in NumPy it is int64.
        _ => {
            return Err(IoError::unsupported(
                path,
                format!(
                    "NumPy dtype '{descr}' ({}) is not supported: lipvol reads uint8, int8, \
                     uint16, int16, uint32, int32, float32 and float64 (bool as uint8){}",
                    describe_code(code),
                    if code == "i8" || code == "u8" {
                        "; convert with a.astype(np.int32) or a.astype(np.float64)"
                    } else {
                        ""
                    }
                ),
            ));
        }
    };
    Ok((dtype, endian, false))
}

/// A human name for a NumPy type code.
fn describe_code(code: &str) -> String {
    let kind = code.chars().next().unwrap_or(' ');
    let size: String = code.chars().skip(1).collect();
    let bits = size.parse::<u32>().ok().and_then(|s| s.checked_mul(8));
    match (kind, bits) {
        ('i', Some(b)) => format!("{b}-bit signed integer"),
        ('u', Some(b)) => format!("{b}-bit unsigned integer"),
        ('f', Some(b)) => format!("{b}-bit float"),
        ('c', Some(b)) => format!("complex{b}"),
        ('O', _) => "Python objects".into(),
        ('U', _) => "unicode strings".into(),
        ('S', _) | ('a', _) => "byte strings".into(),
        ('V', _) => "raw void records".into(),
        ('M', _) => "datetime".into(),
        ('m', _) => "timedelta".into(),
        _ => "unknown type".into(),
    }
}

/// A Python literal, as far as `.npy` headers use them.
#[derive(Clone, Debug, PartialEq)]
enum Py {
    Str(String),
    Int(i128),
    Bool(bool),
    None,
    Tuple(Vec<Py>),
    List(Vec<Py>),
    Dict(Vec<(Py, Py)>),
}

struct Parser {
    chars: Vec<char>,
    pos: usize,
    depth: usize,
}

const MAX_DEPTH: usize = 32;

impl Parser {
    fn new(text: &str) -> Parser {
        Parser {
            chars: text.chars().collect(),
            pos: 0,
            depth: 0,
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }

    fn skip_ws(&mut self) {
        while matches!(self.peek(), Some(c) if c.is_whitespace()) {
            self.pos += 1;
        }
    }

    fn parse_all(&mut self) -> Result<Py, String> {
        let v = self.value()?;
        self.skip_ws();
        if self.pos != self.chars.len() {
            return Err(format!("unexpected text at character {}", self.pos));
        }
        Ok(v)
    }

    fn value(&mut self) -> Result<Py, String> {
        self.skip_ws();
        let c = self.peek().ok_or("it ends early")?;
        match c {
            '{' | '(' | '[' => {
                if self.depth >= MAX_DEPTH {
                    return Err("nested too deeply".into());
                }
                self.depth += 1;
                self.pos += 1;
                let v = match c {
                    '{' => self.dict(),
                    '(' => self.seq(')').map(|(items, comma)| {
                        // `(x)` is x itself, `(x,)` a 1-tuple.
                        if items.len() == 1 && !comma {
                            items.into_iter().next().unwrap_or(Py::None)
                        } else {
                            Py::Tuple(items)
                        }
                    }),
                    _ => self.seq(']').map(|(items, _)| Py::List(items)),
                };
                self.depth -= 1;
                v
            }
            '\'' | '"' => self.string(c),
            '0'..='9' | '-' | '+' => self.int(),
            c if c.is_alphabetic() || c == '_' => {
                let start = self.pos;
                while matches!(self.peek(), Some(c) if c.is_alphanumeric() || c == '_') {
                    self.pos += 1;
                }
                let word: String = self.chars[start..self.pos].iter().collect();
                match word.as_str() {
                    "True" => Ok(Py::Bool(true)),
                    "False" => Ok(Py::Bool(false)),
                    "None" => Ok(Py::None),
                    _ => Err(format!("unexpected name '{word}'")),
                }
            }
            c => Err(format!("unexpected character '{c}' at {}", self.pos)),
        }
    }

    /// Items up to `close`, and whether a comma followed the last one.
    fn seq(&mut self, close: char) -> Result<(Vec<Py>, bool), String> {
        let mut items = Vec::new();
        let mut comma = false;
        loop {
            self.skip_ws();
            if self.peek() == Some(close) {
                self.pos += 1;
                return Ok((items, comma));
            }
            if !items.is_empty() && !comma {
                return Err(format!("expected ',' or '{close}' at {}", self.pos));
            }
            items.push(self.value()?);
            self.skip_ws();
            comma = self.peek() == Some(',');
            if comma {
                self.pos += 1;
            }
        }
    }

    fn dict(&mut self) -> Result<Py, String> {
        let mut entries = Vec::new();
        loop {
            self.skip_ws();
            match self.peek() {
                Some('}') => {
                    self.pos += 1;
                    return Ok(Py::Dict(entries));
                }
                None => return Err("it ends inside the dict".into()),
                _ => {}
            }
            let key = self.value()?;
            self.skip_ws();
            if self.peek() != Some(':') {
                return Err(format!("expected ':' at {}", self.pos));
            }
            self.pos += 1;
            let val = self.value()?;
            entries.push((key, val));
            self.skip_ws();
            match self.peek() {
                Some(',') => self.pos += 1,
                Some('}') => {}
                _ => return Err(format!("expected ',' or '}}' at {}", self.pos)),
            }
        }
    }

    fn string(&mut self, quote: char) -> Result<Py, String> {
        self.pos += 1;
        let mut s = String::new();
        loop {
            let c = self.peek().ok_or("it ends inside a string")?;
            self.pos += 1;
            if c == quote {
                return Ok(Py::Str(s));
            }
            if c == '\\' {
                let e = self.peek().ok_or("it ends inside a string")?;
                self.pos += 1;
                match e {
                    'n' => s.push('\n'),
                    't' => s.push('\t'),
                    '\\' | '\'' | '"' => s.push(e),
                    _ => {
                        s.push('\\');
                        s.push(e);
                    }
                }
            } else {
                s.push(c);
            }
        }
    }

    fn int(&mut self) -> Result<Py, String> {
        let negative = match self.peek() {
            Some('-') => {
                self.pos += 1;
                true
            }
            Some('+') => {
                self.pos += 1;
                false
            }
            _ => false,
        };
        let mut n: i128 = 0;
        let mut digits = 0;
        while let Some(d) = self.peek().and_then(|c| c.to_digit(10)) {
            n = n
                .checked_mul(10)
                .and_then(|n| n.checked_add(d as i128))
                .ok_or("a number is too large")?;
            digits += 1;
            self.pos += 1;
        }
        if digits == 0 {
            return Err(format!("expected a number at {}", self.pos));
        }
        // Python 2 long suffix, as in old files: `(3L, 4L)`.
        if matches!(self.peek(), Some('L') | Some('l')) {
            self.pos += 1;
        }
        Ok(Py::Int(if negative { -n } else { n }))
    }
}

/// Writes a float32 array of `shape` in C order (last index fastest), atomically.
pub fn write_npy_f32(path: impl AsRef<Path>, shape: &[usize], data: &[f32]) -> Result<(), IoError> {
    write_npy(path.as_ref(), "<f4", shape, data)
}

/// Writes a float64 array of `shape` in C order (last index fastest), atomically.
pub fn write_npy_f64(path: impl AsRef<Path>, shape: &[usize], data: &[f64]) -> Result<(), IoError> {
    write_npy(path.as_ref(), "<f8", shape, data)
}

/// Writes a volume as `a[z, y, x]` in its own sample type, atomically. `.npy` holds no
/// spacing, origin or axis directions: they are lost (the caller says so).
pub fn write_volume(
    path: &Path,
    volume: &AnyVolume,
    _frame: Option<&'static str>,
) -> Result<(), IoError> {
    let [nx, ny, nz] = volume.grid().dims;
    let descr = match volume.dtype() {
        DType::U8 => "|u1",
        DType::I8 => "|i1",
        DType::U16 => "<u2",
        DType::I16 => "<i2",
        DType::U32 => "<u4",
        DType::I32 => "<i4",
        DType::F32 => "<f4",
        DType::F64 => "<f8",
    };
    lipvol::with_volume!(volume, v => write_npy(path, descr, &[nz, ny, nx], v.samples()))
}

/// The header block (magic to padding newline) NumPy would write for this array.
fn header_bytes(descr: &str, shape: &[usize]) -> Vec<u8> {
    let shape_text = match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    };
    let dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_text}, }}");
    // Pad with spaces so the data starts at a multiple of 64 bytes; the header ends in '\n'.
    let padded = |prefix: usize| {
        let unpadded = prefix + dict.len() + 1;
        dict.len() + 1 + (64 - unpadded % 64) % 64
    };
    let (version, prefix) = if padded(10) <= u16::MAX as usize {
        (1u8, 10)
    } else {
        (2u8, 12)
    };
    let len = padded(prefix);
    let mut out = Vec::with_capacity(prefix + len);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[version, 0]);
    if version == 1 {
        out.extend_from_slice(&(len as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&(len as u32).to_le_bytes());
    }
    out.extend_from_slice(dict.as_bytes());
    out.resize(prefix + len - 1, b' ');
    out.push(b'\n');
    out
}

fn write_npy<T: Sample>(
    path: &Path,
    descr: &str,
    shape: &[usize],
    data: &[T],
) -> Result<(), IoError> {
    let count = shape.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
    if count != Some(data.len()) {
        return Err(IoError::from_core(
            path,
            lipvol::Error::Invalid(format!(
                "shape {shape:?} does not hold the {} values given",
                data.len()
            )),
        ));
    }
    let header = header_bytes(descr, shape);
    write_atomically(path, |w| {
        w.write_all(&header)?;
        write_le(w, data)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_numpy_headers() {
        let text = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }          \n";
        let v = Parser::new(text).parse_all().unwrap();
        let Py::Dict(d) = v else { panic!() };
        assert_eq!(d.len(), 3);
        assert_eq!(d[2].1, Py::Tuple(vec![Py::Int(2), Py::Int(3), Py::Int(4)]));
        let v = Parser::new("{\"shape\": (3L,), 'x': [1, (2)], 'y': None}")
            .parse_all()
            .unwrap();
        let Py::Dict(d) = v else { panic!() };
        assert_eq!(d[0].1, Py::Tuple(vec![Py::Int(3)]));
        assert_eq!(d[1].1, Py::List(vec![Py::Int(1), Py::Int(2)]));
        for bad in [
            "",
            "{",
            "{'a' 1}",
            "{'a': (1 2)}",
            "{'a': 'x",
            "{'a': 99999999999999999999999999999999999999999999}",
            "{'a': foo}",
            "{} x",
            &"(".repeat(100),
        ] {
            assert!(Parser::new(bad).parse_all().is_err(), "{bad}");
        }
    }

    #[test]
    fn header_layout_matches_numpy() {
        let h = header_bytes("<f4", &[2, 3]);
        assert_eq!(h.len() % 64, 0);
        assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
        assert_eq!(u16::from_le_bytes([h[8], h[9]]) as usize, h.len() - 10);
        let text = String::from_utf8(h[10..].to_vec()).unwrap();
        assert!(text.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(text.ends_with(" \n"));
        let h1 = header_bytes("<f8", &[7]);
        assert!(String::from_utf8_lossy(&h1).contains("'shape': (7,), }"));
        let h0 = header_bytes("<f8", &[]);
        assert!(String::from_utf8_lossy(&h0).contains("'shape': (), }"));
    }

    #[test]
    fn fortran_reorder() {
        // shape (2, 3): Fortran memory is a[0,0] a[1,0] a[0,1] a[1,1] a[0,2] a[1,2].
        let src = [0, 10, 1, 11, 2, 12];
        let c = fortran_to_c(Path::new("t"), &src, &[2, 3]).unwrap();
        assert_eq!(c, [0, 1, 2, 10, 11, 12]);
    }

    #[test]
    fn descr_codes() {
        let p = Path::new("a.npy");
        assert_eq!(
            parse_descr(p, "<u2").unwrap(),
            (DType::U16, Endian::Little, false)
        );
        assert_eq!(
            parse_descr(p, ">f8").unwrap(),
            (DType::F64, Endian::Big, false)
        );
        assert!(parse_descr(p, "|b1").unwrap().2);
        let e = parse_descr(p, "<c16").unwrap_err().to_string();
        assert!(e.contains("'<c16'") && e.contains("complex128"), "{e}");
        let e = parse_descr(p, "<i8").unwrap_err().to_string();
        assert!(e.contains("64-bit signed integer"), "{e}");
        assert!(parse_descr(p, "").is_err());
        assert!(parse_descr(p, "é").is_err());
    }
}
