//! Writes attached NRRD (`NRRD0004`, little-endian, raw or gzip).

use super::*;

/// Writes a volume as an attached NRRD file (`NRRD0004`, little-endian, raw or gzip)
/// atomically: a temporary file in the same directory is renamed into place when complete.
///
/// The header has `type`, `dimension: 3`, `sizes` (x y z) and `spacings`; when the origin is
/// not zero or the axes are oblique it uses `space dimension: 3`, `space directions` (the
/// columns of the affine) and `space origin` instead of `spacings`, which NRRD does not
/// allow together with an origin.
pub fn write_nrrd(path: impl AsRef<Path>, volume: &AnyVolume, gzip: bool) -> Result<(), IoError> {
    write_with_frame(path.as_ref(), volume, gzip, None)
}

fn write_with_frame(
    path: &Path,
    volume: &AnyVolume,
    gzip: bool,
    frame: Option<&'static str>,
) -> Result<(), IoError> {
    let header = nrrd_header(volume, gzip, frame);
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

/// The table's writer: gzip-compressed, `space` stated when the frame is known.
pub(crate) fn write_for_table(
    path: &Path,
    volume: &AnyVolume,
    frame: Option<&'static str>,
) -> Result<(), IoError> {
    write_with_frame(path, volume, true, frame)
}

pub(super) fn nrrd_type_name(d: DType) -> &'static str {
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

pub(super) fn nrrd_header(volume: &AnyVolume, gzip: bool, frame: Option<&str>) -> String {
    let g = volume.grid();
    let [nx, ny, nz] = g.dims;
    let [sx, sy, sz] = g.spacing;
    let [ox, oy, oz] = g.origin;
    let mut h = String::from("NRRD0004\n# written by lipvol-io\n");
    h += &format!("type: {}\n", nrrd_type_name(volume.dtype()));
    h += "dimension: 3\n";
    h += &format!("sizes: {nx} {ny} {nz}\n");
    if g.origin == [0.0; 3] && g.is_axis_aligned() && frame.is_none() {
        h += &format!("spacings: {sx} {sy} {sz}\n");
    } else {
        let a = g.affine();
        let col = |c: usize| format!("({},{},{})", a[0][c], a[1][c], a[2][c]);
        // `space` and `space dimension` exclude each other.
        h += &match frame {
            Some("RAS") => "space: right-anterior-superior\n".to_string(),
            Some("LPS") => "space: left-posterior-superior\n".to_string(),
            _ => "space dimension: 3\n".to_string(),
        };
        h += &format!("space directions: {} {} {}\n", col(0), col(1), col(2));
        h += &format!("space origin: ({ox},{oy},{oz})\n");
    }
    h += "kinds: domain domain domain\n";
    h += "endian: little\n";
    let last = format!("encoding: {}\n\n", if gzip { "gzip" } else { "raw" });
    if !gzip {
        // A comment line (`#`, spaces, newline: at least 2 bytes) makes raw samples start
        // aligned, so that a memory map of the file is used in place.
        let pad = match crate::samples::padding_to_align(h.len() + last.len()) {
            1 => 1 + crate::samples::DATA_ALIGN,
            p => p,
        };
        if pad > 0 {
            h += &format!("#{}\n", " ".repeat(pad - 2));
        }
    }
    h + &last
}
