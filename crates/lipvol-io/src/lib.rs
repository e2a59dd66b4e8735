//! File formats for lipvol volumes: NRRD (`.nrrd`, detached `.nhdr`), NIfTI-1/2 (`.nii`,
//! `.nii.gz`, `.hdr`/`.img`), MetaImage (`.mha`, `.mhd`), NumPy `.npy`, and headerless raw
//! data; [`FORMATS`] is the table of them all.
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
//!   The direction of the axes (NRRD `space directions`, NIfTI sform/qform, MetaImage
//!   `TransformMatrix`) is kept in the grid ([`lipvol::Grid::direction`]): index point `p`
//!   is at world `origin + D S p` in the file's own world frame ([`ReadVolume::frame`]).
//! - Compressed streams are read to their end, so a wrong or missing checksum or length
//!   trailer is refused.
//! - Every error names the file ([`IoError`]); no input, however broken, makes a reader
//!   panic.
//! - Writers ([`write_nrrd`], [`write_npy_f32`], [`write_npy_f64`]) write a temporary file
//!   beside the target and rename it into place, so no half-written file is ever left;
//!   [`write_atomically`] offers the same to other outputs.

// Matrix loops index several arrays at once (rows, columns, spacing), closer to the math.
#![allow(clippy::needless_range_loop)]

mod affine;
mod animation;
mod atomic;
mod compressed;
pub mod dicom;
mod dicom_lengths;
pub mod error;
mod format;
mod fuzzing;
mod image_file;
mod index_file;
mod limits;
pub mod mapped;
pub mod metaimage;
pub mod nifti;
pub mod npy;
pub mod nrrd;
mod png_image;
pub mod raw;
mod samples;
mod slices;
pub mod tiff;
pub mod vti;

use std::path::Path;
use std::sync::Arc;

use lipvol::{AnyVolume, Grid, Volume};

pub use animation::{AnimationFormat, write_animation};
pub use atomic::write_atomically;
pub use dicom::read_dicom_bytes;
pub use error::IoError;
pub use format::{FORMATS, Format, FormatInfo};
pub use fuzzing::{DICOM_SEPARATOR, FUZZ_MAX_BYTES, fuzz_read};
pub use image_file::{
    ImageFormat, JPEG_QUALITY, encode_jpeg_rgba, write_image_rgba, write_jpeg_rgba,
};
pub use index_file::{read_index, write_index};
pub use limits::{FALLBACK_MAX_BYTES, default_max_bytes};
pub use metaimage::write_metaimage;
pub use nifti::write_nifti;
pub use npy::{read_npy_array_f64, write_npy_f32, write_npy_f64};
pub use nrrd::write_nrrd;
pub use png_image::{encode_png_rgba, write_png_rgba};
pub use raw::RawOptions;
pub use samples::Endian;
pub use tiff::read_tiff_bytes;
pub use vti::read_vti_bytes;

/// How to read a volume.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// The format, whatever the extension and content say.
    pub format: Option<Format>,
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
    /// Memory-map the samples instead of reading them, where the file's bytes are native
    /// samples (see [`mapped`]); the samples then do not count against `max_bytes`.
    pub mmap: bool,
    /// The point data array to read from a VTK ImageData file (default: the `Scalars` one,
    /// else the first).
    pub array: Option<String>,
    /// The SeriesInstanceUID to read from a DICOM directory holding several series.
    pub series: Option<String>,
}

impl ReadOptions {
    /// The limit a header's sizes are checked against: `max_bytes`, or only overflow when
    /// the samples will be mapped (a declined map checks `max_bytes` again before reading).
    pub(crate) fn sample_limit(&self) -> u64 {
        if self.mmap { u64::MAX } else { self.max_bytes }
    }
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            format: None,
            raw: None,
            spacing: None,
            origin: None,
            max_bytes: default_max_bytes(),
            mmap: false,
            array: None,
            series: None,
        }
    }
}

/// A volume read from a file, with what the file said about it beyond the samples.
#[derive(Clone, Debug)]
pub struct ReadVolume {
    pub volume: AnyVolume,
    /// The file's format (its [`Format::name`]).
    pub format: &'static str,
    /// The anatomical frame the world coordinates are in, when the file states one: `"RAS"`
    /// (NIfTI; NRRD `space: RAS`) or `"LPS"` (DICOM, MetaImage with `AnatomicalOrientation`
    /// or ITK's convention, NRRD `space: LPS`).
    pub frame: Option<&'static str>,
    /// `(slope, intercept)` applied to the stored values (NIfTI `scl_slope`/`scl_inter`),
    /// when not the identity; the volume is then float32.
    pub rescale: Option<(f64, f64)>,
    /// Comment lines of the header (NRRD `#` lines, without the `#`).
    pub comments: Vec<String>,
    /// Remarks of the reader worth showing to a user: defaults assumed, fields ignored,
    /// flipped axes, trailing bytes.
    pub notes: Vec<String>,
}

/// Reads a volume in the format [`ReadOptions::format`] names, else the one its extension
/// names in [`FORMATS`], else the one its first bytes show; anything else is read as raw
/// when [`ReadOptions::raw`] is given, and refused with [`IoError::Unsupported`] otherwise.
pub fn read_volume(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    let path = path.as_ref();
    format::choose(path, opts)?.read(path, opts)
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

/// Wraps checked samples into a volume whose axes point along the columns of `direction`
/// (the world axes when `None`).
pub(crate) fn finish_volume<T: lipvol::Voxel>(
    path: &Path,
    dims: [usize; 3],
    placement: ([f64; 3], [f64; 3]),
    direction: Option<[[f64; 3]; 3]>,
    samples: Vec<T>,
) -> Result<AnyVolume, IoError>
where
    Volume<T>: Into<AnyVolume>,
{
    finish_volume_store(path, dims, placement, direction, Arc::new(samples))
}

/// [`finish_volume`] over any sample store (a memory map, see [`mapped`]).
pub(crate) fn finish_volume_store<T: lipvol::Voxel>(
    path: &Path,
    dims: [usize; 3],
    (spacing, origin): ([f64; 3], [f64; 3]),
    direction: Option<[[f64; 3]; 3]>,
    store: Arc<dyn lipvol::volume::SampleStore<T>>,
) -> Result<AnyVolume, IoError>
where
    Volume<T>: Into<AnyVolume>,
{
    let mut grid = Grid::new(dims, spacing, origin).map_err(|e| IoError::from_core(path, e))?;
    if let Some(d) = direction {
        grid = grid
            .with_direction(d)
            .map_err(|e| IoError::from_core(path, e))?;
    }
    Volume::from_store(grid, store)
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
