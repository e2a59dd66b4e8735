//! DICOM series on `dicom-object` and `dicom-pixeldata` (pure Rust): a directory, a glob
//! pattern, or one file, of single-frame slices.
//!
//! - The files are grouped by SeriesInstanceUID; with several series, one is chosen by
//!   [`crate::ReadOptions::series`], else they are listed in the error. Files that are no
//!   DICOM image (DICOMDIR, reports, other files) are skipped with a note.
//! - Geometry (the world is the patient's LPS frame): ImageOrientationPatient gives the unit
//!   row direction `r` (along which the column index grows) and column direction `c`;
//!   PixelSpacing is `[between rows, between columns]`, so axis x is `r * PixelSpacing[1]`
//!   and y is `c * PixelSpacing[0]`. Slices are sorted by `(r x c) . ImagePositionPatient`,
//!   their position along the normal (InstanceNumber is not trusted). Axis z is
//!   `(P_last - P_first) / (n - 1)`, so a tilted gantry gives skewed axes, and the origin is
//!   `P_first`. The gaps between neighbours must agree within 1% of their mean, else the
//!   series is refused naming the gap (a missing slice).
//! - Samples: 8, 16 or 32 bits, PixelRepresentation 0 (unsigned) or 1 (signed), one sample
//!   per pixel. RescaleSlope/RescaleIntercept other than 1 and 0 make the volume float32
//!   (`slope * v + intercept`, per slice); else the stored type is kept.
//! - Transfer syntaxes: those whose pixel data the pure-Rust codecs decode (native and
//!   deflated little/big endian, RLE, JPEG baseline/extended/lossless); any other is refused
//!   with its name and UID.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dicom_dictionary_std::tags;
use dicom_object::{DefaultDicomObject, OpenFileOptions};
use dicom_pixeldata::{ConvertOptions, ModalityLutOption, PixelDecoder};
use dicom_transfer_syntax_registry::{TransferSyntaxIndex, TransferSyntaxRegistry};
use lipvol::DType;

use crate::error::IoError;
use crate::{ReadOptions, ReadVolume, affine, finish_volume, limits, placement, slices};

/// Whether `head` starts like a DICOM Part 10 file (128-byte preamble, then `DICM`).
pub(crate) fn sniff(head: &[u8]) -> bool {
    head.get(128..132) == Some(b"DICM")
}

/// Largest relative difference between two gaps of one series still taken as even.
const GAP_TOLERANCE: f64 = 0.01;
/// Largest difference between the orientations (unit vectors) of two slices of one series.
const ORIENTATION_TOLERANCE: f64 = 1e-4;

/// Where the bytes of one file are.
#[derive(Clone, Copy)]
enum Source<'a> {
    File(&'a Path),
    Bytes(&'a Path, &'a [u8]),
}

impl Source<'_> {
    fn name(&self) -> &Path {
        match self {
            Source::File(p) | Source::Bytes(p, _) => p,
        }
    }

    /// The object up to its pixel data (`header_only`) or all of it.
    fn open(&self, header_only: bool) -> Result<DefaultDicomObject, String> {
        let mut o = OpenFileOptions::new();
        if header_only {
            o = o.read_until(tags::PIXEL_DATA);
        }
        let owned;
        let bytes = match self {
            Source::File(p) => {
                let mut head = [0u8; 132];
                let mut f = std::fs::File::open(p).map_err(|e| e.to_string())?;
                let n = crate::samples::fill(&mut f, &mut head).map_err(|e| e.to_string())?;
                if !sniff(&head[..n]) {
                    return Err(
                        "no DICOM file: it does not have 'DICM' after a 128-byte preamble".into(),
                    );
                }
                owned = std::fs::read(p).map_err(|e| e.to_string())?;
                &owned[..]
            }
            Source::Bytes(_, b) => b,
        };
        crate::dicom_lengths::check(bytes)?;
        o.from_reader(bytes).map_err(|e| e.to_string())
    }
}

pub(crate) fn read(path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let files = if slices::is_many(path) {
        slices::list(path)?
    } else {
        vec![path.to_path_buf()]
    };
    let sources: Vec<Source> = files.iter().map(|f| Source::File(f)).collect();
    read_series(path, &sources, !slices::is_many(path), opts)
}

/// Reads a DICOM series whose files are held in memory, each `(name, bytes)`; `path` names
/// the whole in messages.
pub fn read_dicom_bytes(
    path: &Path,
    files: &[(PathBuf, &[u8])],
    opts: &ReadOptions,
) -> Result<ReadVolume, IoError> {
    let sources: Vec<Source> = files
        .iter()
        .map(|(n, b)| Source::Bytes(n.as_path(), b))
        .collect();
    read_series(path, &sources, files.len() == 1, opts)
}

/// What one slice's header says.
struct Slice<'a> {
    source: Source<'a>,
    series: String,
    description: String,
    position: [f64; 3],
    orientation: [f64; 6],
    pixel_spacing: [f64; 2],
    rows: u64,
    columns: u64,
    dtype: DType,
    slope: f64,
    intercept: f64,
    transfer_syntax: String,
}

fn header<'a>(source: Source<'a>) -> Result<Slice<'a>, String> {
    let obj = source.open(true)?;
    let get = |tag, what: &str| {
        obj.element_opt(tag)
            .map_err(|e| format!("{what}: {e}"))?
            .ok_or_else(|| format!("it has no {what}"))
    };
    let text = |tag, what: &str| -> Result<String, String> {
        Ok(get(tag, what)?
            .to_str()
            .map_err(|e| format!("{what}: {e}"))?
            .trim_matches(['\0', ' '])
            .to_string())
    };
    let floats = |tag, what: &str, n: usize| -> Result<Vec<f64>, String> {
        let v = get(tag, what)?
            .to_multi_float64()
            .map_err(|e| format!("{what}: {e}"))?;
        if v.len() != n || v.iter().any(|x| !x.is_finite()) {
            return Err(format!("{what} is {v:?}, not {n} finite numbers"));
        }
        Ok(v)
    };
    let int = |tag, what: &str| -> Result<u64, String> {
        get(tag, what)?
            .to_int::<u64>()
            .map_err(|e| format!("{what}: {e}"))
    };
    let optional_float = |tag, what: &str, default: f64| -> Result<f64, String> {
        match obj.element_opt(tag).map_err(|e| format!("{what}: {e}"))? {
            None => Ok(default),
            Some(e) => e
                .to_float64()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{what} is not a finite number")),
        }
    };
    if obj.element_opt(tags::PIXEL_DATA).is_err() {
        return Err("it has no pixel data".into());
    }
    let frames = match obj.element_opt(tags::NUMBER_OF_FRAMES) {
        Ok(Some(e)) => e.to_int::<u64>().unwrap_or(1),
        _ => 1,
    };
    if frames > 1 {
        return Err(format!(
            "it is a multi-frame image ({frames} frames): lipvol reads series of single-frame files"
        ));
    }
    let samples = match obj.element_opt(tags::SAMPLES_PER_PIXEL) {
        Ok(Some(e)) => e.to_int::<u64>().unwrap_or(1),
        _ => 1,
    };
    if samples != 1 {
        return Err(format!(
            "it has {samples} samples per pixel: lipvol reads grey images (1 sample)"
        ));
    }
    let bits = int(tags::BITS_ALLOCATED, "BitsAllocated")?;
    let signed = int(tags::PIXEL_REPRESENTATION, "PixelRepresentation")? == 1;
    let dtype = match (bits, signed) {
        (8, false) => DType::U8,
        (8, true) => DType::I8,
        (16, false) => DType::U16,
        (16, true) => DType::I16,
        (32, false) => DType::U32,
        (32, true) => DType::I32,
        (b, _) => return Err(format!("BitsAllocated {b} is not 8, 16 or 32")),
    };
    let o = floats(
        tags::IMAGE_ORIENTATION_PATIENT,
        "ImageOrientationPatient",
        6,
    )?;
    let p = floats(tags::IMAGE_POSITION_PATIENT, "ImagePositionPatient", 3)?;
    let s = floats(tags::PIXEL_SPACING, "PixelSpacing", 2)?;
    Ok(Slice {
        source,
        series: text(tags::SERIES_INSTANCE_UID, "SeriesInstanceUID")?,
        description: text(tags::SERIES_DESCRIPTION, "SeriesDescription").unwrap_or_default(),
        position: [p[0], p[1], p[2]],
        orientation: [o[0], o[1], o[2], o[3], o[4], o[5]],
        pixel_spacing: [s[0], s[1]],
        rows: int(tags::ROWS, "Rows")?,
        columns: int(tags::COLUMNS, "Columns")?,
        dtype,
        slope: optional_float(tags::RESCALE_SLOPE, "RescaleSlope", 1.0)?,
        intercept: optional_float(tags::RESCALE_INTERCEPT, "RescaleIntercept", 0.0)?,
        transfer_syntax: obj
            .meta()
            .transfer_syntax()
            .trim_matches(['\0', ' '])
            .to_string(),
    })
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The unit row and column directions of an orientation, or why they are not.
fn directions(o: &[f64; 6]) -> Result<([f64; 3], [f64; 3]), String> {
    let r = [o[0], o[1], o[2]];
    let c = [o[3], o[4], o[5]];
    let ok = |v: [f64; 3]| (dot(v, v).sqrt() - 1.0).abs() < 1e-3;
    if !ok(r) || !ok(c) || dot(r, c).abs() > 1e-3 {
        return Err(format!(
            "ImageOrientationPatient {o:?} is not two perpendicular unit vectors"
        ));
    }
    Ok((r, c))
}

fn read_series(
    path: &Path,
    sources: &[Source],
    single: bool,
    opts: &ReadOptions,
) -> Result<ReadVolume, IoError> {
    let mut notes = Vec::new();
    let mut skipped = Vec::new();
    let mut series: BTreeMap<String, Vec<Slice>> = BTreeMap::new();
    for &s in sources {
        match header(s) {
            Ok(h) => {
                check_transfer_syntax(s.name(), &h.transfer_syntax)?;
                series.entry(h.series.clone()).or_default().push(h)
            }
            Err(why) if single => {
                return Err(IoError::format(
                    s.name(),
                    format!("not a DICOM image lipvol reads: {why}"),
                ));
            }
            Err(why) => skipped.push(format!("{} ({why})", s.name().display())),
        }
    }
    if !skipped.is_empty() {
        notes.push(format!(
            "{} file(s) skipped: {}",
            skipped.len(),
            skipped
                .iter()
                .take(5)
                .cloned()
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    let uid = match (&opts.series, series.len()) {
        (_, 0) => {
            return Err(IoError::format(
                path,
                format!(
                    "no DICOM image among its {} file(s){}",
                    sources.len(),
                    notes.first().map(|s| format!("; {s}")).unwrap_or_default()
                ),
            ));
        }
        (Some(want), _) => {
            if !series.contains_key(want) {
                return Err(IoError::format(
                    path,
                    format!("no series {want}; it holds {}", list_series(&series)),
                ));
            }
            want.clone()
        }
        (None, 1) => series.keys().next().expect("one").clone(),
        (None, n) => {
            return Err(IoError::format(
                path,
                format!(
                    "it holds {n} series; choose one by its SeriesInstanceUID (--series UID, \
                     in Python series=UID): {}",
                    list_series(&series)
                ),
            ));
        }
    };
    let mut slices = series.remove(&uid).expect("chosen series exists");
    let first = &slices[0];
    let name0 = first.source.name().to_path_buf();
    let (r, c) = directions(&first.orientation).map_err(|m| IoError::format(&name0, m))?;
    for s in &slices[1..] {
        let differs =
            |a: &[f64], b: &[f64], tol: f64| a.iter().zip(b).any(|(x, y)| (x - y).abs() > tol);
        let what = if differs(&s.orientation, &first.orientation, ORIENTATION_TOLERANCE) {
            Some(format!("ImageOrientationPatient {:?}", s.orientation))
        } else if differs(
            &s.pixel_spacing,
            &first.pixel_spacing,
            1e-6 * first.pixel_spacing[0].abs().max(1.0),
        ) {
            Some(format!("PixelSpacing {:?}", s.pixel_spacing))
        } else if (s.rows, s.columns) != (first.rows, first.columns) {
            Some(format!("{} rows x {} columns", s.rows, s.columns))
        } else if s.dtype != first.dtype {
            Some(format!("{} samples", s.dtype))
        } else {
            None
        };
        if let Some(w) = what {
            return Err(IoError::format(
                s.source.name(),
                format!(
                    "has {w}, unlike {} of the same series: a volume needs slices alike",
                    name0.display()
                ),
            ));
        }
    }
    let normal = cross(r, c);
    slices.sort_by(|a, b| dot(a.position, normal).total_cmp(&dot(b.position, normal)));
    let n = slices.len();
    if n < 2 && !skipped.is_empty() {
        // Say why the other files were not slices: one of them may be the user's.
        return Err(IoError::format(
            path,
            format!(
                "only {n} slice of the series reads, and a volume needs at least 2; {}",
                notes.join("; ")
            ),
        ));
    }
    if n < 2 {
        return Err(IoError::AxisTooSmall {
            path: path.to_path_buf(),
            axis: 2,
            size: n as u64,
        });
    }
    let along: Vec<f64> = slices.iter().map(|s| dot(s.position, normal)).collect();
    let mean = (along[n - 1] - along[0]) / (n - 1) as f64;
    for k in 0..n - 1 {
        let gap = along[k + 1] - along[k];
        if gap <= 1e-6 * mean.abs().max(1e-3) {
            return Err(IoError::format(
                path,
                format!(
                    "{} and {} are at the same position along the slice normal ({:.4})",
                    slices[k].source.name().display(),
                    slices[k + 1].source.name().display(),
                    along[k]
                ),
            ));
        }
        if (gap - mean).abs() > GAP_TOLERANCE * mean {
            return Err(IoError::format(
                path,
                format!(
                    "uneven slice spacing: {} and {} are {gap:.4} apart along the slice normal, \
                     the mean gap is {mean:.4} (a missing slice?)",
                    slices[k].source.name().display(),
                    slices[k + 1].source.name().display(),
                ),
            ));
        }
    }
    let first = &slices[0];
    let (p0, pl) = (first.position, slices[n - 1].position);
    let ps = first.pixel_spacing;
    let mut m = [[0.0; 4]; 3];
    for a in 0..3 {
        m[a][0] = r[a] * ps[1];
        m[a][1] = c[a] * ps[0];
        m[a][2] = (pl[a] - p0[a]) / (n - 1) as f64;
        m[a][3] = p0[a];
    }
    let (spacing, origin, direction) = affine::split(
        path,
        &m,
        "ImageOrientationPatient, PixelSpacing and ImagePositionPatient",
    )?;
    let place = placement(path, spacing, origin, opts)?;
    let rescaled = slices.iter().any(|s| s.slope != 1.0 || s.intercept != 0.0);
    let dtype = if rescaled { DType::F32 } else { first.dtype };
    let sizes = [first.columns, first.rows, n as u64];
    let layout = limits::check_volume(path, &sizes, dtype.size(), opts.max_bytes)?;
    let per_slice = layout.dims[0] * layout.dims[1];

    macro_rules! gather {
        ($t:ty, $convert:expr) => {{
            let mut out: Vec<$t> = Vec::new();
            out.try_reserve_exact(layout.count)
                .map_err(|_| IoError::TooLarge {
                    path: path.to_path_buf(),
                    bytes: layout.bytes,
                    limit: opts.max_bytes,
                })?;
            for s in &slices {
                let vals: Vec<$t> = pixels(s, per_slice, $convert)?;
                out.extend(vals);
            }
            finish_volume(path, layout.dims, place, direction, out)?
        }};
    }
    let volume = if rescaled {
        gather!(f32, |v: Vec<f64>, s: &Slice| v
            .into_iter()
            .map(|x| (s.slope * x + s.intercept) as f32)
            .collect())
    } else {
        match dtype {
            DType::U8 => gather!(u8, |v: Vec<u8>, _: &Slice| v),
            DType::I8 => gather!(i8, |v: Vec<i8>, _: &Slice| v),
            DType::U16 => gather!(u16, |v: Vec<u16>, _: &Slice| v),
            DType::I16 => gather!(i16, |v: Vec<i16>, _: &Slice| v),
            DType::U32 => gather!(u32, |v: Vec<u32>, _: &Slice| v),
            DType::I32 => gather!(i32, |v: Vec<i32>, _: &Slice| v),
            DType::F32 | DType::F64 => unreachable!("DICOM integers"),
        }
    };
    let uniform = slices
        .iter()
        .all(|s| s.slope == first.slope && s.intercept == first.intercept);
    let rescale = (rescaled && uniform).then_some((first.slope, first.intercept));
    if rescaled && !uniform {
        notes.push(
            "RescaleSlope/Intercept differ between slices: each slice rescaled by its own".into(),
        );
    }
    notes.push(format!(
        "{n} slices of series {uid}{} sorted along the slice normal by ImagePositionPatient; \
         slice spacing {mean:.4} from the positions",
        if first.description.is_empty() {
            String::new()
        } else {
            format!(" ({})", first.description)
        }
    ));
    Ok(ReadVolume {
        volume,
        format: "dicom",
        frame: Some("LPS"),
        rescale,
        comments: Vec::new(),
        notes,
    })
}

/// The name and UID of a transfer syntax, for messages.
fn transfer_syntax_name(uid: &str) -> String {
    TransferSyntaxRegistry
        .get(uid)
        .map(|t| format!("{} ({uid})", t.name()))
        .unwrap_or_else(|| format!("unknown ({uid})"))
}

/// Refuses, naming it, a transfer syntax whose pixel data the pure-Rust codecs cannot decode.
fn check_transfer_syntax(name: &Path, uid: &str) -> Result<(), IoError> {
    let ts_name = transfer_syntax_name(uid);
    match TransferSyntaxRegistry.get(uid) {
        None => Err(IoError::unsupported(
            name,
            format!("transfer syntax {ts_name} is not supported"),
        )),
        Some(t) if !t.can_decode_all() => Err(IoError::unsupported(
            name,
            format!(
                "transfer syntax {ts_name} is not supported: lipvol's pure-Rust codecs do \
                 not decode it (convert the series to an uncompressed transfer syntax)"
            ),
        )),
        Some(_) => Ok(()),
    }
}

fn list_series(series: &BTreeMap<String, Vec<Slice>>) -> String {
    series
        .iter()
        .map(|(uid, s)| {
            let d = &s[0].description;
            if d.is_empty() {
                format!("{uid} ({} files)", s.len())
            } else {
                format!("{uid} ({} files, {d})", s.len())
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The stored values of one slice as `T` (through `convert`), `count` of them.
fn pixels<T, S>(
    s: &Slice,
    count: usize,
    convert: impl Fn(Vec<S>, &Slice) -> Vec<T>,
) -> Result<Vec<T>, IoError>
where
    S: num_traits::NumCast + Send + Sync + Copy + 'static,
{
    let name = s.source.name();
    let ts_name = transfer_syntax_name(&s.transfer_syntax);
    let obj = s
        .source
        .open(false)
        .map_err(|e| IoError::format(name, format!("not a readable DICOM file: {e}")))?;
    let decoded = obj.decode_pixel_data().map_err(|e| {
        IoError::format(
            name,
            format!("cannot decode the pixel data ({ts_name}): {e}"),
        )
    })?;
    let options = ConvertOptions::new().with_modality_lut(ModalityLutOption::None);
    let v: Vec<S> = decoded
        .to_vec_with_options(&options)
        .map_err(|e| IoError::format(name, format!("cannot read the pixel values: {e}")))?;
    if v.len() != count {
        return Err(IoError::DataSize {
            path: name.to_path_buf(),
            what: format!("Rows and Columns say {count} pixels"),
            expected: count as u64,
            place: "the pixel data holds".into(),
            found: v.len() as u64,
            unit: "values",
        });
    }
    Ok(convert(v, s))
}
