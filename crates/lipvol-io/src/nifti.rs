//! NIfTI-1 and NIfTI-2: `.nii`, `.nii.gz`, and `.hdr`/`.img` pairs (either may be gzipped),
//! read by hand (the headers are fixed layouts of 348 and 540 bytes) on `flate2`.
//!
//! Read: either byte order (told by `sizeof_hdr`); `dim[0]` of 3, or more with the extra
//! sizes 1; the types uint8, int8, int16, uint16, int32, uint32, float32, float64 (others
//! refused by name). Placement by the NIfTI rules: the sform (`srow_*`) when `sform_code > 0`,
//! else the qform (quaternion, `qoffset`, `pixdim[1..3]`, `qfac = pixdim[0]`) when
//! `qform_code > 0`, else `pixdim[1..3]` alone (no frame, origin 0), as nibabel chooses.
//! The world of the sform and qform is RAS. `scl_slope` 0 (or not finite) means no scaling;
//! a scaling other than `(1, 0)` makes the volume float32 (`slope * v + inter`), else the
//! stored type is kept.
//!
//! Write: [`write_nifti`] writes a single-file NIfTI-1 (`.nii`, gzipped when the name ends
//! in `.gz`) with the affine as sform and, when the axes are orthonormal, as qform too.

use std::fs::File;
use std::io::{self, BufReader, Read, Write};
use std::path::{Path, PathBuf};

use flate2::Compression;
use flate2::write::GzEncoder;
use lipvol::{AnyVolume, DType};

use crate::atomic::write_atomically;
use crate::error::IoError;
use crate::mapped::{Spot, map_samples};
use crate::samples::{self, Endian, read_binary, with_dtype, write_le};
use crate::{
    ReadOptions, ReadVolume, affine, compressed, finish_volume, finish_volume_store, limits,
    placement,
};

/// What the header says.
#[derive(Debug)]
struct Header {
    version: u8,
    endian: Endian,
    dtype: DType,
    sizes: [u64; 3],
    vox_offset: u64,
    slope: f64,
    inter: f64,
    /// The chosen affine and which rule gave it.
    affine: [[f64; 4]; 3],
    rule: &'static str,
    frame: Option<&'static str>,
    descrip: String,
    notes: Vec<String>,
}

/// Whether `head` starts like a NIfTI-1 or NIfTI-2 header (uncompressed).
pub(crate) fn sniff(head: &[u8]) -> bool {
    let is = |o: usize, m: &[u8]| head.get(o..o + m.len()) == Some(m);
    (is(344, b"n+1\0") || is(344, b"ni1\0")) || is(4, b"n+2\0") || is(4, b"ni2\0")
}

fn gz(p: &Path) -> bool {
    p.to_string_lossy().to_ascii_lowercase().ends_with(".gz")
}

/// `name` with its NIfTI extension (`.hdr`, `.img`, optionally `.gz`) replaced by `to`.
fn sibling(path: &Path, to: &str) -> Vec<PathBuf> {
    let s = path.to_string_lossy();
    let lower = s.to_ascii_lowercase();
    let stem_len = [".hdr.gz", ".img.gz", ".hdr", ".img"]
        .iter()
        .find(|e| lower.ends_with(*e))
        .map(|e| s.len() - e.len())
        .unwrap_or(s.len());
    let stem = &s[..stem_len];
    let upper = s[stem_len..].chars().any(|c| c.is_ascii_uppercase());
    let to = if upper {
        to.to_ascii_uppercase()
    } else {
        to.to_string()
    };
    vec![
        PathBuf::from(format!("{stem}{to}")),
        PathBuf::from(format!("{stem}{to}.gz")),
    ]
}

/// An open stream, decompressed when the name ends in `.gz`.
fn open(path: &Path, file: &Path) -> Result<Box<dyn Read>, IoError> {
    let f = File::open(file).map_err(|e| {
        if file != path && e.kind() == io::ErrorKind::NotFound {
            IoError::MissingDataFile {
                path: path.to_path_buf(),
                data_file: file.to_path_buf(),
            }
        } else {
            IoError::io(path, e)
        }
    })?;
    let r = BufReader::with_capacity(1 << 16, f);
    Ok(if gz(file) {
        Box::new(compressed::GzMembers::new(r))
    } else {
        Box::new(r)
    })
}

fn stream_error(path: &Path, e: io::Error, what: &str) -> IoError {
    if e.kind() == io::ErrorKind::UnexpectedEof {
        IoError::format(path, format!("{what}: the gzip stream is cut off ({e})"))
    } else if samples::is_data_error(&e) {
        IoError::format(path, format!("{what}: {e}"))
    } else {
        IoError::io(path, e)
    }
}

pub(crate) fn read(path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let lower = path.to_string_lossy().to_ascii_lowercase();
    let pair = [".hdr", ".img", ".hdr.gz", ".img.gz"]
        .iter()
        .any(|e| lower.ends_with(e));
    let header_path = if pair && (lower.ends_with(".img") || lower.ends_with(".img.gz")) {
        first_existing(sibling(path, ".hdr"))
    } else {
        path.to_path_buf()
    };
    let mut r = open(path, &header_path)?;
    // 348 bytes first: a NIfTI-1 header may be all there is before the data.
    let mut bytes = vec![0u8; 348];
    let got = samples::fill(&mut r, &mut bytes).map_err(|e| stream_error(path, e, "the header"))?;
    bytes.truncate(got);
    if got == 348 && matches!(bytes[..4], [0x1c, 0x02, 0, 0] | [0, 0, 0x02, 0x1c]) {
        bytes.resize(540, 0);
        let more = samples::fill(&mut r, &mut bytes[348..])
            .map_err(|e| stream_error(path, e, "the header"))?;
        bytes.truncate(348 + more);
    }
    let h = parse_header(path, &bytes)?;
    let layout = limits::check_volume(path, &h.sizes, h.dtype.size(), opts.sample_limit())?;
    let header_len = if h.version == 1 { 348 } else { 540 };
    // The data: after the header in a .nii, in the .img of a pair.
    let (mut data, data_path, skip) = if pair {
        drop(r);
        let img = if lower.ends_with(".img") || lower.ends_with(".img.gz") {
            path.to_path_buf()
        } else {
            first_existing(sibling(path, ".img"))
        };
        (open(path, &img)?, img, h.vox_offset)
    } else {
        if h.vox_offset < header_len {
            return Err(IoError::format(
                path,
                format!(
                    "vox_offset {} is inside the {header_len}-byte header of a single-file NIfTI",
                    h.vox_offset
                ),
            ));
        }
        (r, path.to_path_buf(), h.vox_offset - header_len as u64)
    };
    let skipped = io::copy(&mut (&mut data).take(skip), &mut io::sink())
        .map_err(|e| stream_error(path, e, "the data before vox_offset"))?;
    let [nx, ny, nz] = layout.dims;
    let what = format!("header says {nx}x{ny}x{nz} {}", h.dtype);
    if skipped < skip {
        return Err(IoError::DataSize {
            path: path.to_path_buf(),
            what: format!("{what} at vox_offset {}", h.vox_offset),
            expected: layout.bytes,
            place: "the data holds".into(),
            found: 0,
            unit: "bytes",
        });
    }
    let (spacing, origin, direction) = affine::split(path, &h.affine, h.rule)?;
    let place = placement(path, spacing, origin, opts)?;
    let scaled = h.slope.is_finite() && h.slope != 0.0 && !(h.slope == 1.0 && h.inter == 0.0);
    let mut notes = h.notes;
    let spot = if gz(&data_path) {
        Err("the data is gzip-compressed")
    } else if scaled {
        Err("scl_slope/scl_inter values are converted")
    } else {
        Ok(Spot {
            file: &data_path,
            offset: h.vox_offset,
        })
    };
    let mapped = with_dtype!(h.dtype, T => {
        map_samples::<T>(path, spot, layout.count, h.endian, opts, &mut notes)?
            .map(|store| finish_volume_store::<T>(path, layout.dims, place, direction, store))
            .transpose()?
    });
    let volume = if let Some(v) = mapped {
        v
    } else {
        with_dtype!(h.dtype, T => {
            let mut out = samples::alloc::<T>(layout.count)
                .map_err(|s| crate::short_read_error(path, s, &what, layout.bytes, "bytes", ""))?;
            read_binary::<T>(&mut data, layout.count, h.endian, &mut out)
                .map_err(|s| crate::short_read_error(path, s, &what, layout.bytes, "bytes", "the data holds"))?;
            if scaled {
                let f: Vec<f32> = out
                    .iter()
                    .map(|v| (h.slope * lipvol::Voxel::to_f64(*v) + h.inter) as f32)
                    .collect();
                drop(out);
                finish_volume::<f32>(path, layout.dims, place, direction, f)?
            } else {
                finish_volume::<T>(path, layout.dims, place, direction, out)?
            }
        })
    };
    if gz(&data_path) {
        let extra = compressed::finish(path, &mut data, "the gzip data")?;
        if extra > 0 {
            notes.push(format!("{extra} bytes after the data ignored"));
        }
    }
    if scaled {
        notes.push(format!(
            "values scaled by scl_slope {} and scl_inter {}: {} stored, float32 in memory",
            h.slope, h.inter, h.dtype
        ));
    }
    notes.push(format!("NIfTI-{} placement from the {}", h.version, h.rule));
    Ok(ReadVolume {
        volume,
        format: "nifti",
        frame: h.frame,
        rescale: scaled.then_some((h.slope, h.inter)),
        comments: if h.descrip.is_empty() {
            Vec::new()
        } else {
            vec![h.descrip]
        },
        notes,
    })
}

fn first_existing(candidates: Vec<PathBuf>) -> PathBuf {
    candidates
        .iter()
        .find(|p| p.exists())
        .cloned()
        .unwrap_or_else(|| candidates[0].clone())
}

/// Fixed-offset reads of a header of known byte order.
struct Fields<'a> {
    b: &'a [u8],
    endian: Endian,
}

impl Fields<'_> {
    fn bytes<const N: usize>(&self, o: usize) -> [u8; N] {
        let mut a = [0u8; N];
        a.copy_from_slice(&self.b[o..o + N]);
        if self.endian == Endian::Big {
            a.reverse();
        }
        a
    }
    fn i16(&self, o: usize) -> i64 {
        i16::from_le_bytes(self.bytes(o)) as i64
    }
    fn i32(&self, o: usize) -> i64 {
        i32::from_le_bytes(self.bytes(o)) as i64
    }
    fn i64(&self, o: usize) -> i64 {
        i64::from_le_bytes(self.bytes(o))
    }
    fn f32(&self, o: usize) -> f64 {
        f32::from_le_bytes(self.bytes(o)) as f64
    }
    fn f64(&self, o: usize) -> f64 {
        f64::from_le_bytes(self.bytes(o))
    }
    fn text(&self, o: usize, n: usize) -> String {
        let s = &self.b[o..o + n];
        let end = s.iter().position(|&c| c == 0).unwrap_or(n);
        String::from_utf8_lossy(&s[..end]).trim().to_string()
    }
}

/// The offsets that differ between the two versions, and how wide their numbers are.
struct Layout {
    dim: usize,
    int: fn(&Fields, usize) -> i64,
    int_size: usize,
    datatype: usize,
    pixdim: usize,
    real: fn(&Fields, usize) -> f64,
    real_size: usize,
    vox_offset: usize,
    scl: usize,
    descrip: usize,
    codes: usize,
    code: fn(&Fields, usize) -> i64,
    code_size: usize,
    quatern: usize,
    srow: usize,
}

const V1: Layout = Layout {
    dim: 40,
    int: |f, o| f.i16(o),
    int_size: 2,
    datatype: 70,
    pixdim: 76,
    real: |f, o| f.f32(o),
    real_size: 4,
    vox_offset: 108,
    scl: 112,
    descrip: 148,
    codes: 252,
    code: |f, o| f.i16(o),
    code_size: 2,
    quatern: 256,
    srow: 280,
};

const V2: Layout = Layout {
    dim: 16,
    int: |f, o| f.i64(o),
    int_size: 8,
    datatype: 12,
    pixdim: 104,
    real: |f, o| f.f64(o),
    real_size: 8,
    vox_offset: 168,
    scl: 176,
    descrip: 240,
    codes: 344,
    code: |f, o| f.i32(o),
    code_size: 4,
    quatern: 352,
    srow: 400,
};

fn parse_header(path: &Path, b: &[u8]) -> Result<Header, IoError> {
    let bad = |p: String| IoError::format(path, p);
    if b.len() < 4 {
        return Err(bad(format!(
            "{} bytes are too short for a NIfTI header",
            b.len()
        )));
    }
    let size_le = i32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    let size_be = i32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let (version, endian) = match (size_le, size_be) {
        (348, _) => (1u8, Endian::Little),
        (_, 348) => (1, Endian::Big),
        (540, _) => (2, Endian::Little),
        (_, 540) => (2, Endian::Big),
        _ => {
            return Err(bad(format!(
                "sizeof_hdr is {size_le}: not a NIfTI header (348 for NIfTI-1, 540 for NIfTI-2)"
            )));
        }
    };
    let need = if version == 1 { 348 } else { 540 };
    if b.len() < need {
        return Err(bad(format!(
            "the NIfTI-{version} header is cut off: {} of {need} bytes",
            b.len()
        )));
    }
    let f = Fields { b, endian };
    let l = if version == 1 { V1 } else { V2 };
    let mut notes = Vec::new();
    if version == 1 {
        let magic = &b[344..348];
        if magic != b"n+1\0" && magic != b"ni1\0" {
            notes.push("no NIfTI-1 magic: read as NIfTI-1 (Analyze 7.5 headers are alike)".into());
        }
    } else if &b[4..8] != b"n+2\0" && &b[4..8] != b"ni2\0" {
        return Err(bad(
            "sizeof_hdr is 540 but the NIfTI-2 magic is missing".into()
        ));
    }
    let int = |i: usize| (l.int)(&f, l.dim + i * l.int_size);
    let ndim = int(0);
    if !(1..=7).contains(&ndim) {
        return Err(bad(format!("dim[0] is {ndim}: it must be 1 to 7")));
    }
    let dims: Vec<i64> = (1..=ndim as usize).map(int).collect();
    if let Some(&n) = dims.iter().find(|&&n| n < 1) {
        return Err(bad(format!(
            "a size in dim is {n}: sizes must be at least 1"
        )));
    }
    let extra: Vec<i64> = dims.iter().skip(3).copied().filter(|&n| n != 1).collect();
    if ndim < 3 || !extra.is_empty() {
        return Err(IoError::Dimensions {
            path: path.to_path_buf(),
            found: ndim as usize,
            shape: dims.iter().map(|&n| n as u64).collect(),
        });
    }
    let sizes = [dims[0] as u64, dims[1] as u64, dims[2] as u64];
    let code = f.i16(l.datatype);
    let dtype = match code {
        2 => DType::U8,
        4 => DType::I16,
        8 => DType::I32,
        16 => DType::F32,
        64 => DType::F64,
        256 => DType::I8,
        512 => DType::U16,
        768 => DType::U32,
        other => {
            let name = match other {
                1 => "binary (1 bit)",
                32 => "complex64",
                128 => "rgb24",
                1024 => "int64",
                1280 => "uint64",
                1536 => "float128",
                1792 => "complex128",
                2048 => "complex256",
                2304 => "rgba32",
                _ => "unknown",
            };
            return Err(IoError::unsupported(
                path,
                format!(
                    "NIfTI datatype {other} ({name}) is not supported: lipvol reads 8- to 32-bit integers, float32 and float64"
                ),
            ));
        }
    };
    let real = |o: usize| (l.real)(&f, o);
    let pixdim = |i: usize| real(l.pixdim + i * l.real_size);
    let vox = real(l.vox_offset);
    let vox = if version == 2 {
        f.i64(l.vox_offset) as f64
    } else {
        vox
    };
    if !(vox.is_finite() && vox >= 0.0 && vox.fract() == 0.0 && vox < 1e15) {
        return Err(bad(format!("vox_offset {vox} is not a byte offset")));
    }
    let slope = real(l.scl);
    let inter = real(l.scl + l.real_size);
    let inter = if inter.is_finite() { inter } else { 0.0 };
    let qcode = (l.code)(&f, l.codes);
    let scode = (l.code)(&f, l.codes + l.code_size);
    let (affine, rule, frame) = if scode > 0 {
        let row = |r: usize| -> [f64; 4] {
            std::array::from_fn(|c| real(l.srow + (4 * r + c) * l.real_size))
        };
        (
            [row(0), row(1), row(2)],
            "sform (srow_x, srow_y, srow_z)",
            Some("RAS"),
        )
    } else if qcode > 0 {
        let q = |i: usize| real(l.quatern + i * l.real_size);
        let (b_, c_, d_) = (q(0), q(1), q(2));
        let qfac = if pixdim(0) < 0.0 { -1.0 } else { 1.0 };
        let rot = quaternion_matrix(b_, c_, d_).ok_or_else(|| {
            bad(format!(
                "qform quaternion ({b_}, {c_}, {d_}) is not a rotation"
            ))
        })?;
        let s = [pixdim(1).abs(), pixdim(2).abs(), pixdim(3).abs() * qfac];
        let mut m = [[0.0; 4]; 3];
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] = rot[r][c] * s[c];
            }
            m[r][3] = q(3 + r);
        }
        (m, "qform (quatern_b/c/d, qoffset, pixdim)", Some("RAS"))
    } else {
        let mut m = [[0.0; 4]; 3];
        for a in 0..3 {
            let p = pixdim(a + 1);
            m[a][a] = if p.is_finite() && p > 0.0 {
                p
            } else {
                notes.push(format!("pixdim[{}] is {p}: using spacing 1", a + 1));
                1.0
            };
        }
        (m, "pixdim alone (qform_code and sform_code are 0)", None)
    };
    Ok(Header {
        version,
        endian,
        dtype,
        sizes,
        vox_offset: vox as u64,
        slope,
        inter,
        affine,
        rule,
        frame,
        descrip: f.text(l.descrip, 80),
        notes,
    })
}

/// The rotation of the NIfTI quaternion `(a, b, c, d)` with `a = sqrt(1 - b^2 - c^2 - d^2)`
/// (the standard's `nifti_quatern_to_mat44`): `None` when `b^2 + c^2 + d^2` exceeds 1 by more
/// than rounding, or is not finite.
fn quaternion_matrix(b: f64, c: f64, d: f64) -> Option<[[f64; 3]; 3]> {
    let s = b * b + c * c + d * d;
    if !s.is_finite() || s > 1.0 + 1e-6 {
        return None;
    }
    let (a, b, c, d) = if s > 1.0 - 1e-7 {
        let n = s.sqrt();
        (0.0, b / n, c / n, d / n)
    } else {
        ((1.0 - s).sqrt(), b, c, d)
    };
    Some([
        [
            a * a + b * b - c * c - d * d,
            2.0 * (b * c - a * d),
            2.0 * (b * d + a * c),
        ],
        [
            2.0 * (b * c + a * d),
            a * a + c * c - b * b - d * d,
            2.0 * (c * d - a * b),
        ],
        [
            2.0 * (b * d - a * c),
            2.0 * (c * d + a * b),
            a * a + d * d - c * c - b * b,
        ],
    ])
}

/// The quaternion `(b, c, d)` and `qfac` of an orthonormal direction matrix, or `None` when
/// it is not orthonormal (then only the sform is written).
fn matrix_quaternion(dir: &[[f64; 3]; 3]) -> Option<([f64; 3], f64)> {
    let mut r = *dir;
    let det = lipvol::affine::determinant(&r);
    let qfac = if det < 0.0 { -1.0 } else { 1.0 };
    for row in r.iter_mut() {
        row[2] *= qfac;
    }
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
            if (dot - if i == j { 1.0 } else { 0.0 }).abs() > 1e-6 {
                return None;
            }
        }
    }
    let trace = r[0][0] + r[1][1] + r[2][2];
    let (a, b, c, d);
    if trace > 0.0 {
        let s = (trace + 1.0).sqrt() * 2.0;
        a = 0.25 * s;
        b = (r[2][1] - r[1][2]) / s;
        c = (r[0][2] - r[2][0]) / s;
        d = (r[1][0] - r[0][1]) / s;
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        a = (r[2][1] - r[1][2]) / s;
        b = 0.25 * s;
        c = (r[0][1] + r[1][0]) / s;
        d = (r[0][2] + r[2][0]) / s;
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        a = (r[0][2] - r[2][0]) / s;
        b = (r[0][1] + r[1][0]) / s;
        c = 0.25 * s;
        d = (r[1][2] + r[2][1]) / s;
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        a = (r[1][0] - r[0][1]) / s;
        b = (r[0][2] + r[2][0]) / s;
        c = (r[1][2] + r[2][1]) / s;
        d = 0.25 * s;
    }
    // NIfTI keeps a >= 0.
    let sign = if a < 0.0 { -1.0 } else { 1.0 };
    Some(([sign * b, sign * c, sign * d], qfac))
}

fn datatype_code(d: DType) -> i16 {
    match d {
        DType::U8 => 2,
        DType::I16 => 4,
        DType::I32 => 8,
        DType::F32 => 16,
        DType::F64 => 64,
        DType::I8 => 256,
        DType::U16 => 512,
        DType::U32 => 768,
    }
}

/// The 352 bytes (header and empty extension flag) of a single-file NIfTI-1 for `volume`,
/// whose world is `frame` (`None`: taken as RAS).
fn header_bytes(volume: &AnyVolume, frame: Option<&str>) -> Vec<u8> {
    let g = volume.grid();
    let mut h = vec![0u8; 352];
    let put = |h: &mut Vec<u8>, o: usize, b: &[u8]| h[o..o + b.len()].copy_from_slice(b);
    put(&mut h, 0, &348i32.to_le_bytes());
    put(&mut h, 38, b"r");
    let dims = [
        3i16,
        g.dims[0] as i16,
        g.dims[1] as i16,
        g.dims[2] as i16,
        1,
        1,
        1,
        1,
    ];
    for (i, d) in dims.iter().enumerate() {
        put(&mut h, 40 + 2 * i, &d.to_le_bytes());
    }
    put(&mut h, 70, &datatype_code(volume.dtype()).to_le_bytes());
    put(
        &mut h,
        72,
        &((volume.dtype().size() * 8) as i16).to_le_bytes(),
    );
    let m = affine::in_frame(g, frame, "RAS");
    // Directions in RAS: the LPS ones with x and y negated.
    let mut dir_ras = *g.direction();
    if matches!(frame, Some(f) if f != "RAS") {
        for row in dir_ras.iter_mut().take(2) {
            for v in row.iter_mut() {
                *v = -*v;
            }
        }
    }
    let quat = matrix_quaternion(&dir_ras);
    let qfac = quat.map(|q| q.1).unwrap_or(1.0);
    let pixdim = [
        qfac,
        g.spacing[0],
        g.spacing[1],
        g.spacing[2],
        1.0,
        1.0,
        1.0,
        1.0,
    ];
    for (i, p) in pixdim.iter().enumerate() {
        put(&mut h, 76 + 4 * i, &(*p as f32).to_le_bytes());
    }
    put(&mut h, 108, &352f32.to_le_bytes());
    put(&mut h, 112, &1f32.to_le_bytes());
    put(&mut h, 123, &[2u8]); // xyzt_units: mm
    put(&mut h, 148, b"written by lipvol-io");
    if let Some((q, _)) = quat {
        put(&mut h, 252, &1i16.to_le_bytes());
        for i in 0..3 {
            put(&mut h, 256 + 4 * i, &(q[i] as f32).to_le_bytes());
            put(&mut h, 268 + 4 * i, &(m[i][3] as f32).to_le_bytes());
        }
    }
    put(&mut h, 254, &1i16.to_le_bytes());
    for r in 0..3 {
        for c in 0..4 {
            put(
                &mut h,
                280 + 16 * r + 4 * c,
                &(m[r][c] as f32).to_le_bytes(),
            );
        }
    }
    put(&mut h, 344, b"n+1\0");
    h
}

/// Writes `volume` as a single-file NIfTI-1 atomically (gzipped when the name ends in
/// `.gz`), its affine as sform and qform; `frame` is the world its grid is in (`"LPS"` is
/// turned into NIfTI's RAS; `None` is taken as RAS). The affine is stored in float32, as
/// NIfTI-1 holds it. Sizes above 32767 per axis are refused.
pub fn write_nifti(
    path: impl AsRef<Path>,
    volume: &AnyVolume,
    frame: Option<&str>,
) -> Result<(), IoError> {
    let path = path.as_ref();
    if let Some(&n) = volume.grid().dims.iter().find(|&&n| n > i16::MAX as usize) {
        return Err(IoError::unsupported(
            path,
            format!("size {n} does not fit NIfTI-1's 16-bit dim fields"),
        ));
    }
    let header = header_bytes(volume, frame);
    write_atomically(path, |w| {
        if gz(path) {
            let mut enc = GzEncoder::new(&mut *w, Compression::new(6));
            enc.write_all(&header)?;
            lipvol::with_volume!(volume, v => write_le(&mut enc, v.samples()))?;
            enc.finish()?;
        } else {
            w.write_all(&header)?;
            lipvol::with_volume!(volume, v => write_le(&mut *w, v.samples()))?;
        }
        Ok(())
    })
}

pub(crate) fn write_for_table(
    path: &Path,
    volume: &AnyVolume,
    frame: Option<&'static str>,
) -> Result<(), IoError> {
    write_nifti(path, volume, frame)
}
