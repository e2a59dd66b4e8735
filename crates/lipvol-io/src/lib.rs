//! File formats for lipvol volumes: NRRD (`.nrrd`, detached `.nhdr`), NumPy `.npy`, and
//! headerless raw data.
//!
//! Conventions, the same for every format:
//! - A volume has exactly three axes x, y, z with at least 2 samples each. Sample `(i, j, k)`
//!   is at linear index `i + nx*(j + ny*k)` (x fastest), as in [`lipvol::Grid::index`].
//!   NRRD lists `sizes` as x y z with x fastest; a NumPy array is indexed `a[z, y, x]`
//!   (C order; Fortran-ordered arrays are reordered to the same logical volume).
//! - Samples keep the type they were stored in ([`lipvol::AnyVolume`]); nothing is widened.
//!   NaN/Inf samples are not checked here (the core and the CLI do that).
//! - Sizes from a file are checked before anything is allocated, against
//!   [`ReadOptions::max_bytes`] (by default the available memory, see
//!   [`default_max_bytes`]).
//! - [`ReadOptions::spacing`] and [`ReadOptions::origin`] override what the file says (and
//!   are the only source of them for `.npy` and raw data, default spacing 1, origin 0).
//! - Every error names the file ([`IoError`]); no input, however broken, makes a reader
//!   panic.
//! - Writers ([`write_nrrd`], [`write_npy_f32`], [`write_npy_f64`]) write a temporary file
//!   beside the target and rename it into place, so no half-written file is ever left;
//!   [`write_atomically`] offers the same to other outputs.

mod atomic;
pub mod error;
mod limits;
pub mod npy;
pub mod nrrd;
mod png_image;
pub mod raw;
mod samples;

use std::path::Path;

use lipvol::{AnyVolume, Grid, Volume};

pub use atomic::write_atomically;
pub use error::IoError;
pub use limits::{FALLBACK_MAX_BYTES, default_max_bytes};
pub use npy::{read_npy_array_f64, write_npy_f32, write_npy_f64};
pub use nrrd::write_nrrd;
pub use png_image::{encode_png_rgba, write_png_rgba};
pub use raw::RawOptions;
pub use samples::Endian;

/// How to read a volume.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Sizes, type and byte order for raw data. When set, any file whose extension is not
    /// `.nrrd`, `.nhdr` or `.npy` is read as raw.
    pub raw: Option<RawOptions>,
    /// World distance between samples along x, y, z; replaces the file's.
    pub spacing: Option<[f64; 3]>,
    /// World position of sample (0, 0, 0); replaces the file's.
    pub origin: Option<[f64; 3]>,
    /// The most bytes of samples a read may allocate; larger volumes are refused with
    /// [`IoError::TooLarge`] before any allocation.
    pub max_bytes: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            raw: None,
            spacing: None,
            origin: None,
            max_bytes: default_max_bytes(),
        }
    }
}

/// A volume read from a file, with what the file said about it beyond the samples.
#[derive(Clone, Debug)]
pub struct ReadVolume {
    pub volume: AnyVolume,
    /// The full index-to-world direction matrix when the file's axes are not aligned with
    /// the world axes (NRRD `space directions` with off-diagonal terms): `m[r][c]` is world
    /// component `r` of one step along axis `c` (so column `c` is the file's direction vector
    /// for axis `c`, and its norm is the spacing used). The volume itself is rendered
    /// axis-aligned with those spacings. `None` for axis-aligned data.
    pub orientation: Option<[[f64; 3]; 3]>,
    /// `"nrrd"`, `"npy"` or `"raw"`.
    pub format: &'static str,
    /// Comment lines of the header (NRRD `#` lines, without the `#`).
    pub comments: Vec<String>,
    /// Remarks of the reader worth showing to a user: defaults assumed, fields ignored,
    /// flipped axes, trailing bytes.
    pub notes: Vec<String>,
}

/// Reads a volume, choosing the format by extension: `.nrrd`/`.nhdr` as NRRD, `.npy` as
/// NumPy, and anything else as raw when [`ReadOptions::raw`] is given. Any other file is
/// refused with [`IoError::Unsupported`].
pub fn read_volume(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match (ext.as_str(), &opts.raw) {
        ("nrrd" | "nhdr", _) => nrrd::read(path, opts),
        ("npy", _) => npy::read(path, opts),
        (_, Some(raw)) => raw::read(path, raw, opts),
        ("raw", None) => Err(IoError::unsupported(
            path,
            "raw data says nothing about itself: give its sizes and sample type (raw options)",
        )),
        (_, None) => Err(IoError::unsupported(
            path,
            format!(
                "cannot tell the format from the extension {}: lipvol reads .nrrd, .nhdr and \
                 .npy files, and raw data when given its sizes and sample type",
                if ext.is_empty() {
                    "(none)".to_string()
                } else {
                    format!("'.{ext}'")
                }
            ),
        )),
    }
}

/// Reads a NRRD file (attached `.nrrd` or detached `.nhdr` header), whatever its extension.
pub fn read_nrrd(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    nrrd::read(path.as_ref(), opts)
}

/// Reads a NumPy `.npy` file holding a 3-D array `a[z, y, x]`, whatever its extension.
pub fn read_npy(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    npy::read(path.as_ref(), opts)
}

/// Reads headerless raw data as `raw` describes it.
pub fn read_raw(
    path: impl AsRef<Path>,
    raw: &RawOptions,
    opts: &ReadOptions,
) -> Result<ReadVolume, IoError> {
    raw::read(path.as_ref(), raw, opts)
}

/// Spacing and origin after the overrides of `opts`, checked.
pub(crate) fn placement(
    path: &Path,
    spacing: [f64; 3],
    origin: [f64; 3],
    opts: &ReadOptions,
) -> Result<([f64; 3], [f64; 3]), IoError> {
    let spacing = opts.spacing.unwrap_or(spacing);
    let origin = opts.origin.unwrap_or(origin);
    for (axis, &value) in spacing.iter().enumerate() {
        if !(value.is_finite() && value > 0.0) {
            return Err(IoError::BadSpacing {
                path: path.to_path_buf(),
                axis,
                value,
            });
        }
    }
    for (axis, &value) in origin.iter().enumerate() {
        if !value.is_finite() {
            return Err(IoError::from_core(
                path,
                lipvol::Error::BadOrigin { axis, value },
            ));
        }
    }
    Ok((spacing, origin))
}

/// Wraps checked samples into a volume.
pub(crate) fn finish_volume<T: lipvol::Voxel>(
    path: &Path,
    dims: [usize; 3],
    spacing: [f64; 3],
    origin: [f64; 3],
    samples: Vec<T>,
) -> Result<AnyVolume, IoError>
where
    Volume<T>: Into<AnyVolume>,
{
    let grid = Grid::new(dims, spacing, origin).map_err(|e| IoError::from_core(path, e))?;
    Volume::new(grid, samples)
        .map(Into::into)
        .map_err(|e| IoError::from_core(path, e))
}

/// Turns a failed sample read into an error naming both sizes. `what` says what was
/// expected (`header says 4x4x4 uint8`), `expected` how many `unit`s (`bytes`, `values`)
/// that is, `place` where the data was (`the data holds`).
pub(crate) fn short_read_error(
    path: &Path,
    short: samples::ShortRead,
    what: &str,
    expected: u64,
    unit: &'static str,
    place: &str,
) -> IoError {
    use samples::ShortRead;
    match short {
        ShortRead::End { found, cause: None } => IoError::DataSize {
            path: path.to_path_buf(),
            what: what.to_string(),
            expected,
            place: place.to_string(),
            found,
            unit,
        },
        ShortRead::End {
            found,
            cause: Some(cause),
        } => IoError::format(
            path,
            format!(
                "{what} ({expected} {unit}) but the data is corrupt or cut off after \
                 {found} {unit}: {cause}"
            ),
        ),
        ShortRead::Io(e) => IoError::io(path, e),
        ShortRead::Alloc => IoError::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::OutOfMemory,
                format!("cannot allocate memory for the samples ({what})"),
            ),
        ),
        ShortRead::BadText { index, token } => IoError::format(
            path,
            format!(
                "{what}, but text value number {} ('{token}') is not such a number",
                index + 1
            ),
        ),
    }
}
