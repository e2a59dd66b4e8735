//! VTK XML ImageData (`.vti`), read by hand on `quick-xml` (the `vtkio` crate is unmaintained).
//!
//! The layout (VTK's "VTK File Formats" document):
//! `<VTKFile type="ImageData" byte_order=.. header_type=.. compressor=..>` holds
//! `<ImageData WholeExtent="x0 x1 y0 y1 z0 z1" Origin Spacing Direction>` with one `<Piece>`
//! whose `<PointData>` lists `<DataArray type Name NumberOfComponents format [offset]>`.
//! Point `(i, j, k)` of the extent is at world `Origin + D S (i, j, k)` (`D` the row-major
//! `Direction`, `S` the diagonal of `Spacing`), x fastest, so sample `(0, 0, 0)` of the volume
//! (extent point `(x0, y0, z0)`) is at `Origin + D S (x0, y0, z0)`.
//!
//! An array's data is `format="ascii"` (numbers in the element), `"binary"` (base64 in the
//! element) or `"appended"` (at byte `offset` after the `_` that opens `<AppendedData>`,
//! raw bytes or base64 as its `encoding` says). Binary data starts with a header of
//! `header_type` integers (UInt32 by default, UInt64): uncompressed, the byte count; with
//! `compressor="vtkZLibDataCompressor"`, `[blocks, block size, last block size (0: full),
//! compressed size of each block]`, then the zlib blocks. In base64 the compressed header is
//! encoded apart from the blocks; an uncompressed header is encoded with its data by VTK and
//! apart by some other writers, which a padding character at the header's end tells.
//!
//! The array read is [`crate::ReadOptions::array`] when given, else the one `PointData`'s
//! `Scalars` names, else the first. VTK states no anatomical frame.

use std::borrow::Cow;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use base64::Engine;
use base64::engine::{DecodePaddingMode, GeneralPurpose, GeneralPurposeConfig};
use flate2::read::ZlibDecoder;
use lipvol::DType;
use quick_xml::events::{BytesStart, Event};

use crate::error::IoError;
use crate::samples::{self, Endian, read_binary, read_text, with_dtype};
use crate::{ReadOptions, ReadVolume, affine, compressed, finish_volume, limits, placement};

/// A `.vti` file larger than this many times the sample limit is refused before reading it
/// (ascii numbers take at most about 25 characters per 8-byte sample).
const FILE_PER_SAMPLE_BYTES: u64 = 32;

/// Whether `head` starts like a VTK XML ImageData file.
pub(crate) fn sniff(head: &[u8]) -> bool {
    let at = find(head, b"<VTKFile");
    at.is_some_and(|i| find(&head[i..], b"ImageData").is_some())
}

pub(crate) fn read(path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    let len = file.metadata().map_err(|e| IoError::io(path, e))?.len();
    let cap = opts
        .max_bytes
        .saturating_mul(FILE_PER_SAMPLE_BYTES)
        .saturating_add(1 << 20);
    if len > cap {
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            bytes: len,
            limit: cap,
        });
    }
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(len as usize)
        .map_err(|_| IoError::TooLarge {
            path: path.to_path_buf(),
            bytes: len,
            limit: cap,
        })?;
    file.take(cap)
        .read_to_end(&mut bytes)
        .map_err(|e| IoError::io(path, e))?;
    read_vti_bytes(path, &bytes, opts)
}

/// One `<DataArray>` of the point data.
struct Array<'a> {
    name: String,
    vtk_type: String,
    components: String,
    format: String,
    offset: Option<u64>,
    text: Vec<Cow<'a, [u8]>>,
}

/// What the XML part of the file says.
#[derive(Default)]
struct Document<'a> {
    file_type: Option<String>,
    byte_order: Option<String>,
    header_type: Option<String>,
    compressor: Option<String>,
    whole_extent: Option<String>,
    origin: Option<String>,
    spacing: Option<String>,
    direction: Option<String>,
    piece_extents: Vec<String>,
    scalars: Option<String>,
    point_arrays: Vec<Array<'a>>,
    cell_arrays: Vec<String>,
}

/// Reads a `.vti` file held in memory; `path` names it in messages.
pub fn read_vti_bytes(
    path: &Path,
    bytes: &[u8],
    opts: &ReadOptions,
) -> Result<ReadVolume, IoError> {
    let bad = |p: String| IoError::format(path, p);
    // The appended section holds raw bytes that are no XML: parse only what comes before it.
    let appended_at = find(bytes, b"<AppendedData");
    let xml = &bytes[..appended_at.unwrap_or(bytes.len())];
    let doc = parse_xml(path, xml)?;
    match doc.file_type.as_deref() {
        Some("ImageData") => {}
        Some(t) => {
            return Err(IoError::unsupported(
                path,
                format!("VTK file type '{t}' is not ImageData: lipvol reads only regular grids"),
            ));
        }
        None => return Err(bad("no <VTKFile type=\"ImageData\"> element".into())),
    }
    let endian = match doc.byte_order.as_deref() {
        None | Some("LittleEndian") => Endian::Little,
        Some("BigEndian") => Endian::Big,
        Some(o) => {
            return Err(bad(format!(
                "byte_order '{o}' is neither LittleEndian nor BigEndian"
            )));
        }
    };
    let header_size = match doc.header_type.as_deref() {
        None | Some("UInt32") => 4,
        Some("UInt64") => 8,
        Some(t) => {
            return Err(bad(format!(
                "header_type '{t}' is neither UInt32 nor UInt64"
            )));
        }
    };
    let zlib = match doc.compressor.as_deref() {
        None | Some("") => false,
        Some("vtkZLibDataCompressor") => true,
        Some(c) => {
            return Err(IoError::unsupported(
                path,
                format!(
                    "compressor {c} is not supported: lipvol reads uncompressed and vtkZLibDataCompressor data"
                ),
            ));
        }
    };
    let whole = doc
        .whole_extent
        .as_deref()
        .ok_or_else(|| bad("<ImageData> has no WholeExtent".into()))?;
    let extent = parse_extent(path, "WholeExtent", whole)?;
    match doc.piece_extents.as_slice() {
        [] => return Err(bad("<ImageData> has no <Piece>".into())),
        [one] => {
            if parse_extent(path, "Piece Extent", one)? != extent {
                return Err(IoError::unsupported(
                    path,
                    format!(
                        "the piece's Extent '{one}' is not the WholeExtent '{whole}': lipvol reads single-piece files"
                    ),
                ));
            }
        }
        many => {
            return Err(IoError::unsupported(
                path,
                format!("{} pieces: lipvol reads single-piece files", many.len()),
            ));
        }
    }
    let sizes: Vec<u64> = (0..3)
        .map(|a| (extent[2 * a + 1] - extent[2 * a] + 1) as u64)
        .collect();

    let array = choose_array(path, &doc, opts.array.as_deref())?;
    if array.components.trim() != "1" {
        return Err(IoError::unsupported(
            path,
            format!(
                "array '{}' has {} components: lipvol reads scalar arrays (NumberOfComponents 1)",
                array.name, array.components
            ),
        ));
    }
    let dtype = vtk_dtype(path, &array.vtk_type)?;
    let layout = limits::check_volume(path, &sizes, dtype.size(), opts.max_bytes)?;
    let [nx, ny, nz] = layout.dims;
    let what = format!("WholeExtent says {nx}x{ny}x{nz} {dtype}");

    let spacing = parse_reals(path, "Spacing", doc.spacing.as_deref(), 3)?.unwrap_or(vec![1.0; 3]);
    let origin = parse_reals(path, "Origin", doc.origin.as_deref(), 3)?.unwrap_or(vec![0.0; 3]);
    let d = parse_reals(path, "Direction", doc.direction.as_deref(), 9)?
        .unwrap_or(vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    let mut m = [[0.0; 4]; 3];
    for r in 0..3 {
        m[r][3] = origin[r];
        for c in 0..3 {
            m[r][c] = d[3 * r + c] * spacing[c];
            m[r][3] += m[r][c] * extent[2 * c] as f64;
        }
    }
    let (spacing, origin, direction) = affine::split(path, &m, "Direction and Spacing")?;
    let place = placement(path, spacing, origin, opts)?;

    let mut notes = Vec::new();
    if doc.point_arrays.len() > 1 {
        let names: Vec<&str> = doc.point_arrays.iter().map(|a| a.name.as_str()).collect();
        notes.push(format!(
            "read point array '{}' of {} ({}); choose another by name",
            array.name,
            names.len(),
            names.join(", ")
        ));
    }
    let enc = Encoding {
        path,
        endian,
        header_size,
        zlib,
        expected: layout.bytes,
        what: &what,
    };
    let volume = with_dtype!(dtype, T => {
        let mut out = samples::alloc::<T>(layout.count)
            .map_err(|s| crate::short_read_error(path, s, &what, layout.bytes, "bytes", ""))?;
        match array.format.as_str() {
            "ascii" => {
                let text: Vec<u8> = array.text.concat();
                read_text::<T>(&mut &text[..], layout.count, &mut out).map_err(|s| {
                    crate::short_read_error(path, s, &what, layout.count as u64, "values", "the ascii array holds")
                })?;
            }
            "binary" => {
                let chars: Vec<u8> = array
                    .text
                    .iter()
                    .flat_map(|t| t.iter().copied())
                    .filter(|b| !b.is_ascii_whitespace())
                    .collect();
                let data = enc.base64_payload(&chars, "the base64 array")?;
                decode_samples(&enc, &data, layout.count, &mut out)?;
            }
            "appended" => {
                let at = appended_at.ok_or_else(|| bad(format!(
                    "array '{}' is appended but the file has no <AppendedData>", array.name
                )))?;
                let (raw, section) = appended_section(path, &bytes[at..])?;
                let offset = array.offset.ok_or_else(|| bad(format!(
                    "appended array '{}' has no offset", array.name
                )))?;
                let from = usize::try_from(offset).ok().filter(|&o| o <= section.len()).ok_or_else(|| bad(format!(
                    "appended array '{}' starts at offset {offset}, past the end of the appended data ({} bytes)",
                    array.name, section.len()
                )))?;
                let data = if raw {
                    enc.raw_payload(&section[from..])?
                } else {
                    Cow::Owned(enc.base64_payload(&section[from..], "the appended base64 data")?)
                };
                decode_samples(&enc, &data, layout.count, &mut out)?;
            }
            f => {
                return Err(bad(format!(
                    "array '{}' has format '{f}', none of ascii, binary, appended", array.name
                )));
            }
        }
        finish_volume::<T>(path, layout.dims, place, direction, out)?
    });
    Ok(ReadVolume {
        volume,
        format: "vti",
        frame: None,
        rescale: None,
        comments: Vec::new(),
        notes,
    })
}

fn decode_samples<T: samples::Sample>(
    enc: &Encoding,
    data: &[u8],
    count: usize,
    out: &mut Vec<T>,
) -> Result<(), IoError> {
    read_binary::<T>(&mut &data[..], count, enc.endian, out).map_err(|s| {
        crate::short_read_error(
            enc.path,
            s,
            enc.what,
            enc.expected,
            "bytes",
            "the array holds",
        )
    })
}

fn parse_xml<'a>(path: &Path, xml: &'a [u8]) -> Result<Document<'a>, IoError> {
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut doc = Document::default();
    let mut in_point = false;
    let mut in_cell = false;
    let mut current: Option<Array<'a>> = None;
    loop {
        let event = reader.read_event().map_err(|e| {
            IoError::format(
                path,
                format!(
                    "the XML is broken near byte {}: {e}",
                    reader.error_position()
                ),
            )
        })?;
        let (start, empty) = match &event {
            Event::Start(e) => (Some(e), false),
            Event::Empty(e) => (Some(e), true),
            _ => (None, false),
        };
        if let Some(e) = start {
            let tag = e.local_name();
            match tag.as_ref() {
                b"VTKFile" => {
                    doc.file_type = attr(path, e, "type")?;
                    doc.byte_order = attr(path, e, "byte_order")?;
                    doc.header_type = attr(path, e, "header_type")?;
                    doc.compressor = attr(path, e, "compressor")?;
                }
                b"ImageData" => {
                    doc.whole_extent = attr(path, e, "WholeExtent")?;
                    doc.origin = attr(path, e, "Origin")?;
                    doc.spacing = attr(path, e, "Spacing")?;
                    doc.direction = attr(path, e, "Direction")?;
                }
                b"Piece" => doc
                    .piece_extents
                    .push(attr(path, e, "Extent")?.unwrap_or_default()),
                b"PointData" => {
                    doc.scalars = attr(path, e, "Scalars")?;
                    in_point = !empty;
                }
                b"CellData" => in_cell = !empty,
                b"DataArray" if in_point => {
                    let offset = match attr(path, e, "offset")? {
                        None => None,
                        Some(o) => Some(o.trim().parse::<u64>().map_err(|_| {
                            IoError::format(
                                path,
                                format!("DataArray offset '{o}' is not a byte count"),
                            )
                        })?),
                    };
                    let a = Array {
                        name: attr(path, e, "Name")?.unwrap_or_default(),
                        vtk_type: attr(path, e, "type")?.unwrap_or_default(),
                        components: attr(path, e, "NumberOfComponents")?
                            .unwrap_or_else(|| "1".into()),
                        format: attr(path, e, "format")?.unwrap_or_else(|| "ascii".into()),
                        offset,
                        text: Vec::new(),
                    };
                    if empty {
                        doc.point_arrays.push(a);
                    } else {
                        current = Some(a);
                    }
                }
                b"DataArray" if in_cell => {
                    doc.cell_arrays
                        .push(attr(path, e, "Name")?.unwrap_or_default());
                }
                _ => {}
            }
            continue;
        }
        match event {
            Event::Text(t) => {
                if let Some(a) = current.as_mut() {
                    a.text.push(t.into_inner());
                }
            }
            Event::CData(t) => {
                if let Some(a) = current.as_mut() {
                    a.text.push(t.into_inner());
                }
            }
            Event::End(e) => match e.local_name().as_ref() {
                b"DataArray" => {
                    if let Some(a) = current.take() {
                        doc.point_arrays.push(a);
                    }
                }
                b"PointData" => in_point = false,
                b"CellData" => in_cell = false,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    Ok(doc)
}

fn attr(path: &Path, e: &BytesStart, name: &str) -> Result<Option<String>, IoError> {
    for a in e.attributes() {
        let a = a.map_err(|err| IoError::format(path, format!("a broken XML attribute: {err}")))?;
        if a.key.as_ref() == name.as_bytes() {
            let v = a
                .unescape_value()
                .map_err(|err| IoError::format(path, format!("attribute {name}: {err}")))?;
            return Ok(Some(v.trim().to_string()));
        }
    }
    Ok(None)
}

fn choose_array<'d, 'a>(
    path: &Path,
    doc: &'d Document<'a>,
    wanted: Option<&str>,
) -> Result<&'d Array<'a>, IoError> {
    let names = || {
        doc.point_arrays
            .iter()
            .map(|a| format!("'{}'", a.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if doc.point_arrays.is_empty() {
        let cells = if doc.cell_arrays.is_empty() {
            String::new()
        } else {
            format!(
                " (cell data arrays {} are not read: lipvol needs samples at the points)",
                doc.cell_arrays.join(", ")
            )
        };
        return Err(IoError::format(
            path,
            format!("the piece has no point data array{cells}"),
        ));
    }
    if let Some(w) = wanted {
        return doc
            .point_arrays
            .iter()
            .find(|a| a.name == w)
            .ok_or_else(|| {
                IoError::format(
                    path,
                    format!(
                        "no point data array is named '{w}'; the file has {}",
                        names()
                    ),
                )
            });
    }
    let by_scalars = doc
        .scalars
        .as_deref()
        .and_then(|s| doc.point_arrays.iter().find(|a| a.name == s));
    Ok(by_scalars.unwrap_or(&doc.point_arrays[0]))
}

fn vtk_dtype(path: &Path, t: &str) -> Result<DType, IoError> {
    Ok(match t {
        "UInt8" | "UnsignedChar" => DType::U8,
        "Int8" | "Char" => DType::I8,
        "UInt16" | "UnsignedShort" => DType::U16,
        "Int16" | "Short" => DType::I16,
        "UInt32" | "UnsignedInt" => DType::U32,
        "Int32" | "Int" => DType::I32,
        "Float32" | "Float" => DType::F32,
        "Float64" | "Double" => DType::F64,
        other => {
            return Err(IoError::unsupported(
                path,
                format!(
                    "DataArray type '{other}' is not supported: lipvol reads UInt8, Int8, UInt16, \
                     Int16, UInt32, Int32, Float32 and Float64{}",
                    if other.contains("64") {
                        " (write the array as Int32 or Float64)"
                    } else {
                        ""
                    }
                ),
            ));
        }
    })
}

/// `x0 x1 y0 y1 z0 z1` with `x0 <= x1` and so on.
fn parse_extent(path: &Path, what: &str, text: &str) -> Result<[i64; 6], IoError> {
    let v: Vec<i64> = text
        .split_whitespace()
        .map(|t| t.parse::<i64>())
        .collect::<Result<_, _>>()
        .map_err(|_| IoError::format(path, format!("{what} '{text}' is not six integers")))?;
    let e: [i64; 6] = v
        .try_into()
        .map_err(|_| IoError::format(path, format!("{what} '{text}' is not six integers")))?;
    for a in 0..3 {
        let n = e[2 * a + 1]
            .checked_sub(e[2 * a])
            .and_then(|d| d.checked_add(1));
        if n.is_none_or(|n| n < 1) || e[2 * a].unsigned_abs() > 1 << 40 {
            return Err(IoError::format(
                path,
                format!(
                    "{what} '{text}': axis {a} runs from {} to {}",
                    e[2 * a],
                    e[2 * a + 1]
                ),
            ));
        }
    }
    Ok(e)
}

fn parse_reals(
    path: &Path,
    what: &str,
    text: Option<&str>,
    n: usize,
) -> Result<Option<Vec<f64>>, IoError> {
    let Some(text) = text else { return Ok(None) };
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| IoError::format(path, format!("{what} '{text}' is not a list of numbers")))?;
    if v.len() != n || v.iter().any(|x| !x.is_finite()) {
        return Err(IoError::format(
            path,
            format!("{what} '{text}' is not {n} finite numbers"),
        ));
    }
    Ok(Some(v))
}

/// Whether the appended data is raw (else base64), and its bytes after the `_`.
fn appended_section<'b>(path: &Path, from_tag: &'b [u8]) -> Result<(bool, &'b [u8]), IoError> {
    let close = find(from_tag, b">")
        .ok_or_else(|| IoError::format(path, "the <AppendedData> tag is not closed"))?;
    let tag = &from_tag[..close];
    let raw = if find(tag, b"\"raw\"").is_some() || find(tag, b"'raw'").is_some() {
        true
    } else if find(tag, b"base64").is_some() {
        false
    } else {
        return Err(IoError::format(
            path,
            "<AppendedData> has no encoding of raw or base64",
        ));
    };
    let mut rest = &from_tag[close + 1..];
    // The data ends where the element does (the last closing tag: raw bytes may hold any).
    if let Some(end) = rfind(rest, b"</AppendedData>") {
        rest = &rest[..end];
    }
    let underscore = rest
        .iter()
        .position(|&b| b == b'_')
        .ok_or_else(|| IoError::format(path, "<AppendedData> does not start with '_'"))?;
    Ok((raw, &rest[underscore + 1..]))
}

/// How an array's binary data is laid out.
struct Encoding<'p> {
    path: &'p Path,
    endian: Endian,
    /// Bytes per header integer: 4 or 8.
    header_size: usize,
    zlib: bool,
    /// Bytes of samples the extent needs.
    expected: u64,
    what: &'p str,
}

impl Encoding<'_> {
    fn bad(&self, p: String) -> IoError {
        IoError::format(self.path, p)
    }

    fn header_int(&self, b: &[u8]) -> u64 {
        let mut a = [0u8; 8];
        match (self.header_size, self.endian) {
            (4, Endian::Little) => u32::from_le_bytes(b[..4].try_into().expect("4")) as u64,
            (4, Endian::Big) => u32::from_be_bytes(b[..4].try_into().expect("4")) as u64,
            (_, e) => {
                a.copy_from_slice(&b[..8]);
                match e {
                    Endian::Little => u64::from_le_bytes(a),
                    Endian::Big => u64::from_be_bytes(a),
                }
            }
        }
    }

    /// The sizes of a compressed header held in `b` (which starts with it), or the bytes it
    /// needs when `b` is too short: `(uncompressed size of each block, compressed sizes)`.
    fn block_header(&self, b: &[u8]) -> Result<(Vec<u64>, Vec<u64>), IoError> {
        let hs = self.header_size;
        if b.len() < 3 * hs {
            return Err(self.bad(format!(
                "the compressed array's header is cut off ({} bytes, at least {} needed)",
                b.len(),
                3 * hs
            )));
        }
        let blocks = self.header_int(b);
        let block_size = self.header_int(&b[hs..]);
        let last = self.header_int(&b[2 * hs..]);
        let need = blocks
            .checked_add(3)
            .and_then(|n| n.checked_mul(hs as u64))
            .filter(|&n| n <= b.len() as u64)
            .ok_or_else(|| {
                self.bad(format!(
                    "the compressed array's header lists {blocks} blocks, more than the data holds"
                ))
            })?;
        let _ = need;
        let compressed: Vec<u64> = (0..blocks as usize)
            .map(|i| self.header_int(&b[(3 + i) * hs..]))
            .collect();
        let mut sizes = vec![block_size; blocks as usize];
        if let (Some(l), true) = (sizes.last_mut(), last != 0) {
            *l = last;
        }
        let total = sizes
            .iter()
            .try_fold(0u64, |a, &s| a.checked_add(s))
            .ok_or_else(|| self.bad("the compressed array's block sizes overflow".into()))?;
        if total != self.expected {
            return Err(IoError::DataSize {
                path: self.path.to_path_buf(),
                what: self.what.to_string(),
                expected: self.expected,
                place: "the compressed array's header gives".into(),
                found: total,
                unit: "bytes",
            });
        }
        Ok((sizes, compressed))
    }

    /// Inflates the zlib blocks in `data`, each checked to its trailer.
    fn inflate(
        &self,
        sizes: &[u64],
        compressed_sizes: &[u64],
        data: &[u8],
    ) -> Result<Vec<u8>, IoError> {
        let mut out = Vec::new();
        out.try_reserve_exact(self.expected as usize).map_err(|_| {
            crate::short_read_error(
                self.path,
                samples::ShortRead::Alloc,
                self.what,
                self.expected,
                "bytes",
                "",
            )
        })?;
        let mut at = 0usize;
        for (i, (&size, &csize)) in sizes.iter().zip(compressed_sizes).enumerate() {
            let end = usize::try_from(csize)
                .ok()
                .and_then(|c| at.checked_add(c))
                .filter(|&e| e <= data.len())
                .ok_or_else(|| {
                    self.bad(format!(
                        "zlib block {i} of the array ({csize} bytes) runs past the end of the data ({} bytes left)",
                        data.len() - at
                    ))
                })?;
            let mut dec = ZlibDecoder::new(&data[at..end]);
            let before = out.len();
            dec.by_ref()
                .take(size)
                .read_to_end(&mut out)
                .map_err(|e| self.bad(format!("zlib block {i} of the array is corrupt: {e}")))?;
            let got = (out.len() - before) as u64;
            if got != size {
                return Err(self.bad(format!(
                    "zlib block {i} of the array expands to {got} bytes, its header says {size}"
                )));
            }
            let extra =
                compressed::finish(self.path, &mut dec, &format!("zlib block {i} of the array"))?;
            if extra > 0 {
                return Err(self.bad(format!(
                    "zlib block {i} of the array expands to more than the {size} bytes its header says"
                )));
            }
            at = end;
        }
        Ok(out)
    }

    /// The sample bytes of a raw appended array that starts at `b`.
    fn raw_payload<'b>(&self, b: &'b [u8]) -> Result<Cow<'b, [u8]>, IoError> {
        let hs = self.header_size;
        if self.zlib {
            let (sizes, cs) = self.block_header(b)?;
            let data = &b[(3 + sizes.len()) * hs..];
            return Ok(Cow::Owned(self.inflate(&sizes, &cs, data)?));
        }
        if b.len() < hs {
            return Err(self.bad("the appended array's byte count is cut off".into()));
        }
        let n = self.header_int(b);
        self.uncompressed(n, &b[hs..]).map(Cow::Borrowed)
    }

    /// The first `n` bytes of `data` after checking `n` against the extent.
    fn uncompressed<'b>(&self, n: u64, data: &'b [u8]) -> Result<&'b [u8], IoError> {
        if n < self.expected {
            return Err(IoError::DataSize {
                path: self.path.to_path_buf(),
                what: self.what.to_string(),
                expected: self.expected,
                place: "the array's byte count is".into(),
                found: n,
                unit: "bytes",
            });
        }
        let take = (self.expected as usize).min(data.len());
        Ok(&data[..take])
    }

    /// The sample bytes of a base64 array whose characters start at `chars` (and may run on
    /// into further arrays, for appended data).
    fn base64_payload(&self, chars: &[u8], what: &str) -> Result<Vec<u8>, IoError> {
        let hs = self.header_size;
        // Characters that encode the first `bytes` bytes of a stream.
        let span = |bytes: u64| -> Option<usize> {
            usize::try_from(bytes.div_ceil(3).checked_mul(4)?).ok()
        };
        let first = span(hs as u64).expect("small");
        let head = decode(self.path, chars.get(..first).unwrap_or(chars), what)?;
        if head.len() < hs {
            return Err(self.bad(format!("{what}'s header is cut off")));
        }
        if self.zlib {
            let blocks = self.header_int(&head);
            let header_bytes = blocks
                .checked_add(3)
                .and_then(|n| n.checked_mul(hs as u64))
                .ok_or_else(|| self.bad(format!("{what}'s header lists {blocks} blocks")))?;
            let hchars = span(header_bytes)
                .filter(|&c| c <= chars.len())
                .ok_or_else(|| {
                    self.bad(format!(
                        "{what}'s header lists {blocks} blocks, more than the data holds"
                    ))
                })?;
            let header = decode(self.path, &chars[..hchars], what)?;
            let (sizes, cs) = self.block_header(&header)?;
            let total = cs
                .iter()
                .try_fold(0u64, |a, &c| a.checked_add(c))
                .ok_or_else(|| self.bad(format!("{what}'s compressed sizes overflow")))?;
            let rest = &chars[hchars..];
            let dchars = span(total).map_or(rest.len(), |c| c.min(rest.len()));
            let data = decode(self.path, &rest[..dchars], what)?;
            return self.inflate(&sizes, &cs, &data);
        }
        let n = self.header_int(&head);
        if chars.len() > first && chars[first - 1] == b'=' {
            // Header encoded on its own, the data after it.
            let rest = &chars[first..];
            let dchars = span(n).map_or(rest.len(), |c| c.min(rest.len()));
            let data = decode(self.path, &rest[..dchars], what)?;
            return Ok(self.uncompressed(n, &data)?.to_vec());
        }
        let all = n
            .checked_add(hs as u64)
            .and_then(span)
            .map_or(chars.len(), |c| c.min(chars.len()));
        let data = decode(self.path, &chars[..all], what)?;
        Ok(self.uncompressed(n, &data[hs.min(data.len())..])?.to_vec())
    }
}

/// Base64 (standard alphabet, padding optional) of `chars`.
fn decode(path: &Path, chars: &[u8], what: &str) -> Result<Vec<u8>, IoError> {
    const LENIENT: GeneralPurpose = GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        GeneralPurposeConfig::new()
            .with_decode_padding_mode(DecodePaddingMode::Indifferent)
            .with_decode_allow_trailing_bits(true),
    );
    LENIENT
        .decode(chars)
        .map_err(|e| IoError::format(path, format!("{what} is not valid base64: {e}")))
}

fn rfind(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).rposition(|w| w == needle)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}
