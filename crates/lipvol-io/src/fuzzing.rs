//! The entry point of the fuzz targets (fuzz/) and of their regression replay
//! (tests/fuzz_regressions.rs): reads `data` as one format, under a small memory limit.
//! Readers with an in-memory entry point (VTK ImageData, TIFF, DICOM) read the bytes
//! themselves; the others read them from a file in the temporary directory, written anew
//! for each input, through the same path as any user's file.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::{Format, IoError, ReadOptions, ReadVolume};

/// The memory limit of a fuzzed read: large enough for real headers, small enough that a
/// forged size is refused rather than allocated.
pub const FUZZ_MAX_BYTES: u64 = 64 << 20;

fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("lipvol-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("a scratch directory for fuzz inputs");
        d
    })
}

/// Separates the files of a fuzzed DICOM series.
pub const DICOM_SEPARATOR: &[u8] = b"\0LIPVOL-NEXT-FILE\0";

fn split<'a>(data: &'a [u8], sep: &'a [u8]) -> impl Iterator<Item = &'a [u8]> + 'a {
    let mut rest = Some(data);
    std::iter::from_fn(move || {
        let r = rest?;
        match r.windows(sep.len()).position(|w| w == sep) {
            Some(i) => {
                rest = Some(&r[i + sep.len()..]);
                Some(&r[..i])
            }
            None => {
                rest = None;
                Some(r)
            }
        }
    })
}

/// Reads `data` as `format`; any outcome but a panic or an abort is a pass.
#[doc(hidden)]
pub fn fuzz_read(format: Format, data: &[u8]) -> Result<ReadVolume, IoError> {
    // Every field named: `ReadOptions::default()` would read /proc/meminfo on each input.
    let opts = ReadOptions {
        format: Some(format),
        raw: None,
        spacing: None,
        origin: None,
        max_bytes: FUZZ_MAX_BYTES,
        mmap: false,
        array: None,
        series: None,
    };
    let name = Path::new("fuzz-input");
    match format {
        Format::Vti => crate::vti::read_vti_bytes(name, data, &opts),
        Format::Tiff => crate::tiff::read_tiff_bytes(name, data, &opts),
        Format::Dicom => {
            // Several files, separated by DICOM_SEPARATOR, so that a series (and its pixel
            // data, read only for two slices or more) is reached.
            let files: Vec<(std::path::PathBuf, &[u8])> = split(data, DICOM_SEPARATOR)
                .enumerate()
                .map(|(i, b)| (format!("slice{i}.dcm").into(), b))
                .collect();
            crate::dicom::read_dicom_bytes(name, &files, &opts)
        }
        _ => {
            // The single-file form of each format (`.nii` rather than `.nii.gz` or `.hdr`).
            let ext = match format {
                Format::Nrrd => ".nrrd",
                Format::Nifti => ".nii",
                Format::MetaImage => ".mha",
                _ => format.info().extensions.first().copied().unwrap_or(""),
            };
            let path = scratch().join(format!("input{ext}"));
            std::fs::write(&path, data).map_err(|e| IoError::io(&path, e))?;
            crate::read_volume(&path, &opts)
        }
    }
}
