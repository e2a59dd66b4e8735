//! TIFF volumes on the `tiff` crate (pure Rust: classic and BigTIFF, uncompressed, deflate,
//! LZW, PackBits): a multi-page file (page `k` is slice `z = k`), or a directory or glob of
//! single-page 2-D slices in natural order ([`crate::slices`]).
//!
//! Each page is one grey channel of 8 to 64 bits (unsigned, signed or IEEE float; float16 is
//! widened to float32; 64-bit integers are refused), all pages the same size and type. Row
//! `y` of a page is `y` in the volume, column `x` is `x`.
//!
//! Spacing, in order of trust: OME-TIFF's XML (`<Pixels PhysicalSizeX/Y/Z>`, read with
//! `quick-xml`; with several channels or time points, channel 0 at time 0 is read, its planes
//! found by `DimensionOrder`); ImageJ's description (`spacing=` for z) with the X/Y
//! resolution tags (pixels per unit, so spacing = 1 / resolution); else 1 (said in the
//! notes). TIFF states no origin or anatomical frame.

use std::fs::File;
use std::io::{BufReader, Cursor, Read, Seek};
use std::path::{Path, PathBuf};

use lipvol::{AnyVolume, DType};
use quick_xml::events::Event;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;
use tiff::{ColorType, TiffError};

use crate::error::IoError;
use crate::{ReadOptions, ReadVolume, finish_volume, placement, slices};

/// Whether `head` starts like a TIFF or BigTIFF file.
pub(crate) fn sniff(head: &[u8]) -> bool {
    matches!(
        head.get(..4),
        Some(b"II*\0") | Some(b"MM\0*") | Some(b"II+\0") | Some(b"MM\0+")
    )
}

/// File names read as slices from a directory.
const SLICE_EXTENSIONS: &[&str] = &[".tif", ".tiff"];

pub(crate) fn read(path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    if slices::is_many(path) {
        return read_slices(path, opts);
    }
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    read_stack(path, BufReader::with_capacity(1 << 16, file), opts)
}

/// Reads a multi-page TIFF file held in memory; `path` names it in messages.
pub fn read_tiff_bytes(
    path: &Path,
    bytes: &[u8],
    opts: &ReadOptions,
) -> Result<ReadVolume, IoError> {
    read_stack(path, Cursor::new(bytes), opts)
}

/// The samples of all planes so far, in the type of the first.
enum Planes {
    U8(Vec<u8>),
    I8(Vec<i8>),
    U16(Vec<u16>),
    I16(Vec<i16>),
    U32(Vec<u32>),
    I32(Vec<i32>),
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Planes {
    fn dtype(&self) -> DType {
        match self {
            Planes::U8(_) => DType::U8,
            Planes::I8(_) => DType::I8,
            Planes::U16(_) => DType::U16,
            Planes::I16(_) => DType::I16,
            Planes::U32(_) => DType::U32,
            Planes::I32(_) => DType::I32,
            Planes::F32(_) => DType::F32,
            Planes::F64(_) => DType::F64,
        }
    }

    /// The planes of one decoded page, or why its type cannot be read.
    fn of(page: DecodingResult) -> Result<Planes, String> {
        Ok(match page {
            DecodingResult::U8(v) => Planes::U8(v),
            DecodingResult::I8(v) => Planes::I8(v),
            DecodingResult::U16(v) => Planes::U16(v),
            DecodingResult::I16(v) => Planes::I16(v),
            DecodingResult::U32(v) => Planes::U32(v),
            DecodingResult::I32(v) => Planes::I32(v),
            DecodingResult::F16(v) => Planes::F32(v.into_iter().map(f32::from).collect()),
            DecodingResult::F32(v) => Planes::F32(v),
            DecodingResult::F64(v) => Planes::F64(v),
            DecodingResult::U64(_) | DecodingResult::I64(_) => {
                return Err(
                    "64-bit integer samples are not supported (lipvol reads up to \
                            32-bit integers, float32 and float64)"
                        .into(),
                );
            }
        })
    }

    /// Appends `next`, which must have the same type.
    fn append(&mut self, next: Planes) -> Result<(), (DType, DType)> {
        match (self, next) {
            (Planes::U8(a), Planes::U8(b)) => a.extend(b),
            (Planes::I8(a), Planes::I8(b)) => a.extend(b),
            (Planes::U16(a), Planes::U16(b)) => a.extend(b),
            (Planes::I16(a), Planes::I16(b)) => a.extend(b),
            (Planes::U32(a), Planes::U32(b)) => a.extend(b),
            (Planes::I32(a), Planes::I32(b)) => a.extend(b),
            (Planes::F32(a), Planes::F32(b)) => a.extend(b),
            (Planes::F64(a), Planes::F64(b)) => a.extend(b),
            (a, b) => return Err((a.dtype(), b.dtype())),
        }
        Ok(())
    }

    fn into_volume(
        self,
        path: &Path,
        dims: [usize; 3],
        place: ([f64; 3], [f64; 3]),
    ) -> Result<AnyVolume, IoError> {
        match self {
            Planes::U8(v) => finish_volume(path, dims, place, None, v),
            Planes::I8(v) => finish_volume(path, dims, place, None, v),
            Planes::U16(v) => finish_volume(path, dims, place, None, v),
            Planes::I16(v) => finish_volume(path, dims, place, None, v),
            Planes::U32(v) => finish_volume(path, dims, place, None, v),
            Planes::I32(v) => finish_volume(path, dims, place, None, v),
            Planes::F32(v) => finish_volume(path, dims, place, None, v),
            Planes::F64(v) => finish_volume(path, dims, place, None, v),
        }
    }
}

fn tiff_error(path: &Path, e: TiffError) -> IoError {
    match e {
        TiffError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            IoError::format(path, "the TIFF data is cut off")
        }
        TiffError::IoError(e) => IoError::io(path, e),
        TiffError::UnsupportedError(u) => {
            IoError::unsupported(path, format!("unsupported TIFF: {u}"))
        }
        TiffError::LimitsExceeded => IoError::format(
            path,
            "a TIFF page or tag is larger than the memory limit allows",
        ),
        e => IoError::format(path, format!("broken TIFF: {e}")),
    }
}

/// Opens a decoder whose single-page buffer is bounded by the memory limit.
fn decoder<R: Read + Seek>(path: &Path, r: R, opts: &ReadOptions) -> Result<Decoder<R>, IoError> {
    let mut limits = Limits::default();
    limits.decoding_buffer_size = usize::try_from(opts.max_bytes).unwrap_or(usize::MAX);
    limits.intermediate_buffer_size = limits.decoding_buffer_size;
    Decoder::new(r)
        .map(|d| d.with_limits(limits))
        .map_err(|e| tiff_error(path, e))
}

/// Width, height and bytes per sample of the current page, checked to be one grey channel.
fn page_shape<R: Read + Seek>(
    path: &Path,
    d: &mut Decoder<R>,
    page: usize,
) -> Result<(usize, usize, usize), IoError> {
    let (w, h) = d.dimensions().map_err(|e| tiff_error(path, e))?;
    match d.colortype().map_err(|e| tiff_error(path, e))? {
        ColorType::Gray(bits) if bits % 8 == 0 && (8..=64).contains(&bits) => {
            Ok((w as usize, h as usize, bits as usize / 8))
        }
        c => Err(IoError::unsupported(
            path,
            format!("page {page} is {c:?}: lipvol reads single-channel grey pages of 8 to 64 bits"),
        )),
    }
}

/// Decodes the current page after checking that `pages_before + 1` pages of its size fit in
/// the memory limit.
fn read_page<R: Read + Seek>(
    path: &Path,
    d: &mut Decoder<R>,
    page: usize,
    pages_before: usize,
    opts: &ReadOptions,
) -> Result<(usize, usize, Planes), IoError> {
    let (w, h, size) = page_shape(path, d, page)?;
    let need = (w as u64)
        .checked_mul(h as u64)
        .and_then(|n| n.checked_mul(size as u64))
        .and_then(|n| n.checked_mul(pages_before as u64 + 1))
        .ok_or_else(|| IoError::SizeOverflow {
            path: path.to_path_buf(),
            dims: vec![w as u64, h as u64, pages_before as u64 + 1],
        })?;
    if need > opts.max_bytes {
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            bytes: need,
            limit: opts.max_bytes,
        });
    }
    let data = d.read_image().map_err(|e| tiff_error(path, e))?;
    let planes =
        Planes::of(data).map_err(|m| IoError::unsupported(path, format!("page {page}: {m}")))?;
    Ok((w, h, planes))
}

/// Adds `next` (of size `w x h`) to `acc`, which holds planes of size `shape`.
fn stack(
    path: &Path,
    acc: &mut Option<(usize, usize, Planes)>,
    (w, h, next): (usize, usize, Planes),
    what: &str,
) -> Result<(), IoError> {
    match acc {
        None => *acc = Some((w, h, next)),
        Some((aw, ah, planes)) => {
            if (*aw, *ah) != (w, h) {
                return Err(IoError::format(
                    path,
                    format!(
                        "{what} is {w}x{h}, the first is {aw}x{ah}: all slices must be the same size"
                    ),
                ));
            }
            planes.append(next).map_err(|(a, b)| {
                IoError::format(
                    path,
                    format!(
                        "{what} holds {b} samples, the first {a}: all slices must have one type"
                    ),
                )
            })?;
        }
    }
    Ok(())
}

fn read_stack<R: Read + Seek>(
    path: &Path,
    r: R,
    opts: &ReadOptions,
) -> Result<ReadVolume, IoError> {
    let mut d = decoder(path, r, opts)?;
    let meta = metadata(path, &mut d)?;
    let mut notes = meta.notes.clone();
    let mut acc = None;
    let mut pages = 0usize;
    match &meta.planes {
        Some(indices) => {
            for (z, &ifd) in indices.iter().enumerate() {
                d.seek_to_image(ifd).map_err(|e| tiff_error(path, e))?;
                let page = read_page(path, &mut d, ifd, z, opts)?;
                stack(path, &mut acc, page, &format!("page {ifd}"))?;
                pages += 1;
            }
        }
        None => loop {
            let page = read_page(path, &mut d, pages, pages, opts)?;
            stack(path, &mut acc, page, &format!("page {pages}"))?;
            pages += 1;
            if !d.more_images() {
                break;
            }
            d.next_image().map_err(|e| tiff_error(path, e))?;
        },
    }
    let (w, h, planes) = acc.expect("at least one page was read");
    if pages < 2 {
        return Err(IoError::AxisTooSmall {
            path: path.to_path_buf(),
            axis: 2,
            size: pages as u64,
        });
    }
    if let Some(n) = meta.ome_size
        && n != [w, h, pages]
    {
        return Err(IoError::format(
            path,
            format!(
                "the OME-XML says {}x{}x{} but the pages make {w}x{h}x{pages}",
                n[0], n[1], n[2]
            ),
        ));
    }
    let spacing = meta.spacing.unwrap_or_else(|| {
        notes.push("the file states no spacing: 1 assumed along each axis".into());
        [1.0; 3]
    });
    let place = placement(path, spacing, [0.0; 3], opts)?;
    let volume = planes.into_volume(path, [w, h, pages], place)?;
    Ok(ReadVolume {
        volume,
        format: "tiff",
        frame: None,
        rescale: None,
        comments: Vec::new(),
        notes,
    })
}

fn read_slices(pattern: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let files: Vec<PathBuf> = slices::list(pattern)?
        .into_iter()
        .filter(|f| {
            slices::is_pattern(pattern) || {
                let n = f.to_string_lossy().to_ascii_lowercase();
                SLICE_EXTENSIONS.iter().any(|e| n.ends_with(e))
            }
        })
        .collect();
    if files.len() < 2 {
        return Err(IoError::format(
            pattern,
            format!(
                "{} TIFF slice file(s) found; a volume of slices needs at least 2",
                files.len()
            ),
        ));
    }
    let mut acc = None;
    let mut spacing = None;
    let mut notes = Vec::new();
    for (z, f) in files.iter().enumerate() {
        let file = File::open(f).map_err(|e| IoError::io(f, e))?;
        let mut d = decoder(f, BufReader::with_capacity(1 << 16, file), opts)?;
        if z == 0 {
            let meta = metadata(f, &mut d)?;
            spacing = meta.spacing;
            notes.extend(meta.notes);
        }
        let page = read_page(f, &mut d, 0, z, opts)?;
        if d.more_images() {
            return Err(IoError::unsupported(
                f,
                "a slice file holds several pages: give either one multi-page file or single-page slices",
            ));
        }
        stack(f, &mut acc, page, &format!("slice {}", f.display()))?;
    }
    let (w, h, planes) = acc.expect("at least two slices were read");
    let spacing = spacing.unwrap_or_else(|| {
        notes.push("the slices state no spacing: 1 assumed along each axis".into());
        [1.0; 3]
    });
    notes.push(format!(
        "{} slices from {} to {} (natural order)",
        files.len(),
        files[0].display(),
        files[files.len() - 1].display()
    ));
    let place = placement(pattern, spacing, [0.0; 3], opts)?;
    let volume = planes.into_volume(pattern, [w, h, files.len()], place)?;
    Ok(ReadVolume {
        volume,
        format: "tiff",
        frame: None,
        rescale: None,
        comments: Vec::new(),
        notes,
    })
}

/// What the first page's tags say about the whole stack.
#[derive(Default)]
struct Metadata {
    spacing: Option<[f64; 3]>,
    /// OME: `[SizeX, SizeY, SizeZ]`.
    ome_size: Option<[usize; 3]>,
    /// OME with several channels or time points: the pages of channel 0 at time 0.
    planes: Option<Vec<usize>>,
    notes: Vec<String>,
}

fn metadata<R: Read + Seek>(path: &Path, d: &mut Decoder<R>) -> Result<Metadata, IoError> {
    let description = match d.find_tag(Tag::ImageDescription) {
        Ok(Some(v)) => v.into_string().ok(),
        Ok(None) => None,
        Err(e) => return Err(tiff_error(path, e)),
    };
    let Some(text) = description else {
        return Ok(Metadata::default());
    };
    if text.contains("<OME") {
        return ome(path, &text);
    }
    if text.starts_with("ImageJ=") {
        let mut m = Metadata::default();
        let z = text
            .lines()
            .find_map(|l| l.strip_prefix("spacing="))
            .and_then(|v| v.trim().parse::<f64>().ok());
        let x = resolution_step(d, Tag::XResolution);
        let y = resolution_step(d, Tag::YResolution);
        if x.is_some() || y.is_some() || z.is_some() {
            m.spacing = Some([x.unwrap_or(1.0), y.unwrap_or(1.0), z.unwrap_or(1.0)]);
            if let Some(u) = text.lines().find_map(|l| l.strip_prefix("unit=")) {
                m.notes.push(format!("spacing in {} (ImageJ)", u.trim()));
            }
        }
        return Ok(m);
    }
    Ok(Metadata::default())
}

/// `1 / resolution` of a resolution tag (pixels per unit), when stated and positive.
fn resolution_step<R: Read + Seek>(d: &mut Decoder<R>, tag: Tag) -> Option<f64> {
    let v = d.find_tag(tag).ok()??;
    let (n, den) = match v {
        tiff::decoder::ifd::Value::Rational(n, den) => (n as f64, den as f64),
        _ => return None,
    };
    (n > 0.0 && den > 0.0).then(|| den / n)
}

/// Largest number of planes an OME header may describe (it is checked against the pages).
const MAX_OME_PLANES: u64 = 1 << 24;

fn ome(path: &Path, text: &str) -> Result<Metadata, IoError> {
    let bad = |p: String| IoError::format(path, format!("OME-XML: {p}"));
    let mut reader = quick_xml::Reader::from_str(text);
    let mut images = 0;
    let mut pixels: Option<Vec<(String, String)>> = None;
    loop {
        match reader.read_event() {
            Err(e) => return Err(bad(format!("broken XML: {e}"))),
            Ok(Event::Eof) => break,
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) => match e.local_name().as_ref() {
                b"Image" => images += 1,
                b"Pixels" if pixels.is_none() => {
                    let mut attrs = Vec::new();
                    for a in e.attributes() {
                        let a = a.map_err(|err| bad(format!("broken attribute: {err}")))?;
                        let v = a
                            .unescape_value()
                            .map_err(|err| bad(format!("broken attribute: {err}")))?;
                        attrs.push((
                            String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned(),
                            v.into_owned(),
                        ));
                    }
                    pixels = Some(attrs);
                }
                _ => {}
            },
            Ok(_) => {}
        }
    }
    let attrs = pixels.ok_or_else(|| bad("no <Pixels> element".into()))?;
    let get = |k: &str| attrs.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
    let size = |k: &str| -> Result<u64, IoError> {
        match get(k) {
            None => Ok(1),
            Some(v) => v
                .trim()
                .parse::<u64>()
                .ok()
                .filter(|&n| (1..=MAX_OME_PLANES).contains(&n))
                .ok_or_else(|| bad(format!("{k} '{v}' is not a size"))),
        }
    };
    let (sx, sy, sz, sc, st) = (
        size("SizeX")?,
        size("SizeY")?,
        size("SizeZ")?,
        size("SizeC")?,
        size("SizeT")?,
    );
    let mut m = Metadata::default();
    if images > 1 {
        m.notes.push(format!(
            "the OME-XML describes {images} images: the first is read"
        ));
    }
    let mut step = [1.0f64; 3];
    let mut stated = false;
    let mut units = Vec::new();
    for (a, k) in ["PhysicalSizeX", "PhysicalSizeY", "PhysicalSizeZ"]
        .iter()
        .enumerate()
    {
        if let Some(v) = get(k) {
            let s: f64 = v
                .trim()
                .parse()
                .ok()
                .filter(|s: &f64| s.is_finite() && *s > 0.0)
                .ok_or_else(|| bad(format!("{k} '{v}' is not a positive number")))?;
            step[a] = s;
            stated = true;
            units.push(get(&format!("{k}Unit")).unwrap_or("µm").to_string());
        }
    }
    if stated {
        m.spacing = Some(step);
        units.dedup();
        m.notes.push(format!(
            "spacing in {} (OME PhysicalSize)",
            units.join(", ")
        ));
    }
    m.ome_size = Some([sx as usize, sy as usize, sz as usize]);
    if sc * st > 1 {
        let order = get("DimensionOrder").unwrap_or("XYZCT");
        let rest = order.strip_prefix("XY").unwrap_or("");
        let mut stride = 1u64;
        let mut z_stride = None;
        for c in rest.chars() {
            let n = match c {
                'Z' => {
                    z_stride = Some(stride);
                    sz
                }
                'C' => sc,
                'T' => st,
                _ => 0,
            };
            stride = stride.saturating_mul(n);
        }
        let z_stride = z_stride
            .filter(|_| rest.len() == 3 && stride == sz * sc * st)
            .ok_or_else(|| {
                bad(format!(
                    "DimensionOrder '{order}' is not XY followed by Z, C, T"
                ))
            })?;
        m.planes = Some((0..sz).map(|z| (z * z_stride) as usize).collect());
        m.notes.push(format!(
            "{sc} channel(s) and {st} time point(s): channel 0 at time 0 is read"
        ));
    }
    Ok(m)
}
