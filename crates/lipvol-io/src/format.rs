//! The table of formats: for each, its name, extensions, how its first bytes look, and its
//! reader and writer. Every choice of format (by `--format`, extension or content) and every
//! list of formats shown to a user comes from [`FORMATS`].

use std::fs::File;
use std::io::Read;
use std::path::Path;

use lipvol::AnyVolume;

use crate::error::IoError;
use crate::{ReadOptions, ReadVolume, dicom, metaimage, nifti, npy, nrrd, raw, slices, tiff, vti};

/// A volume file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    Nrrd,
    Nifti,
    MetaImage,
    Npy,
    Tiff,
    Dicom,
    Vti,
    Raw,
}

/// What the table knows about one format.
pub struct FormatInfo {
    pub format: Format,
    /// The name used by `--format` and in [`ReadVolume::format`].
    pub name: &'static str,
    /// Lowercase file name endings, longest first where one ends another (`.nii.gz`).
    pub extensions: &'static [&'static str],
    /// Whether the first bytes of a file (up to [`SNIFF_BYTES`]) show this format.
    sniff: fn(&[u8]) -> bool,
    read: fn(&Path, &ReadOptions) -> Result<ReadVolume, IoError>,
    /// Writes the volume keeping its type, spacing and affine (`None`: not writable).
    write: Option<WriteFn>,
}

/// Writes a volume whose world is in the given anatomical frame (`None`: unstated).
type WriteFn = fn(&Path, &AnyVolume, Option<&'static str>) -> Result<(), IoError>;

/// Bytes read from the start of a file to tell its format by content.
pub const SNIFF_BYTES: usize = 1024;

fn never(_: &[u8]) -> bool {
    false
}

fn read_raw(path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
    match &opts.raw {
        Some(r) => raw::read(path, r, opts),
        None => Err(IoError::unsupported(
            path,
            "raw data says nothing about itself: give its sizes and sample type (raw options)",
        )),
    }
}

/// Every format lipvol reads.
pub static FORMATS: &[FormatInfo] = &[
    FormatInfo {
        format: Format::Nrrd,
        name: "nrrd",
        extensions: &[".nrrd", ".nhdr"],
        sniff: |b| b.starts_with(b"NRRD000"),
        read: nrrd::read,
        write: Some(nrrd::write_for_table),
    },
    FormatInfo {
        format: Format::Nifti,
        name: "nifti",
        extensions: &[".nii.gz", ".nii", ".hdr", ".img"],
        sniff: nifti::sniff,
        read: nifti::read,
        write: Some(nifti::write_for_table),
    },
    FormatInfo {
        format: Format::MetaImage,
        name: "metaimage",
        extensions: &[".mha", ".mhd"],
        sniff: metaimage::sniff,
        read: metaimage::read,
        write: Some(metaimage::write_for_table),
    },
    FormatInfo {
        format: Format::Npy,
        name: "npy",
        extensions: &[".npy"],
        sniff: |b| b.starts_with(b"\x93NUMPY"),
        read: npy::read,
        write: Some(npy::write_volume),
    },
    FormatInfo {
        format: Format::Tiff,
        name: "tiff",
        extensions: &[".ome.tiff", ".ome.tif", ".tiff", ".tif", ".btf", ".tf8"],
        sniff: tiff::sniff,
        read: tiff::read,
        write: None,
    },
    FormatInfo {
        format: Format::Dicom,
        name: "dicom",
        extensions: &[".dcm", ".dicom"],
        sniff: dicom::sniff,
        read: dicom::read,
        write: None,
    },
    FormatInfo {
        format: Format::Vti,
        name: "vti",
        extensions: &[".vti"],
        sniff: vti::sniff,
        read: vti::read,
        write: None,
    },
    FormatInfo {
        format: Format::Raw,
        name: "raw",
        extensions: &[".raw"],
        sniff: never,
        read: read_raw,
        write: None,
    },
];

impl Format {
    pub fn info(self) -> &'static FormatInfo {
        FORMATS
            .iter()
            .find(|f| f.format == self)
            .expect("every format is in the table")
    }

    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// The format named `name` (case-insensitive), as `--format` takes it.
    pub fn parse(name: &str) -> Option<Format> {
        let n = name.trim().to_ascii_lowercase();
        let n = match n.as_str() {
            "nii" => "nifti",
            "mha" | "mhd" | "meta" => "metaimage",
            "vtk" | "imagedata" => "vti",
            "dcm" => "dicom",
            "tif" | "ome-tiff" | "ometiff" | "bigtiff" => "tiff",
            other => other,
        };
        FORMATS.iter().find(|f| f.name == n).map(|f| f.format)
    }

    /// The format whose extension ends `path`'s name.
    pub fn from_extension(path: &Path) -> Option<Format> {
        let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
        FORMATS
            .iter()
            .find(|f| f.extensions.iter().any(|e| name.ends_with(e)))
            .map(|f| f.format)
    }

    /// The format the first bytes show.
    pub fn from_content(head: &[u8]) -> Option<Format> {
        FORMATS.iter().find(|f| (f.sniff)(head)).map(|f| f.format)
    }

    /// The names of all formats, for messages and `--help`.
    pub fn names() -> String {
        FORMATS
            .iter()
            .map(|f| f.name)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Whether a volume of this format may be a directory or glob pattern of files.
    pub fn reads_many(self) -> bool {
        matches!(self, Format::Tiff | Format::Dicom)
    }

    /// Whether [`Format::write`] can write this format.
    pub fn writable(self) -> bool {
        self.info().write.is_some()
    }

    pub(crate) fn read(self, path: &Path, opts: &ReadOptions) -> Result<ReadVolume, IoError> {
        (self.info().read)(path, opts)
    }

    /// Writes `volume` in this format atomically, keeping type, spacing and affine; `frame`
    /// is the anatomical frame of its world (from [`ReadVolume::frame`]), turned into the
    /// format's own where it has one (RAS for NIfTI, LPS for MetaImage).
    pub fn write(
        self,
        path: &Path,
        volume: &AnyVolume,
        frame: Option<&'static str>,
    ) -> Result<(), IoError> {
        match self.info().write {
            Some(w) => w(path, volume, frame),
            None => Err(IoError::unsupported(
                path,
                format!("lipvol does not write {} files", self.name()),
            )),
        }
    }
}

/// The format to read `path` in: forced, else by extension, else by content, else raw when
/// raw options are given.
pub(crate) fn choose(path: &Path, opts: &ReadOptions) -> Result<Format, IoError> {
    if let Some(f) = opts.format {
        return Ok(f);
    }
    if is_zarr(path) {
        return Err(IoError::unsupported(path, ZARR_REFUSAL));
    }
    if let Some(f) = Format::from_extension(path) {
        // Given raw options, `.raw` and `.img` (also the name of many headerless files) are
        // read as raw; every other extension of the table names its format.
        let yields = matches!(extension(path).as_str(), "raw" | "img");
        if opts.raw.is_none() || !yields {
            return Ok(f);
        }
    }
    if opts.raw.is_some() {
        return Ok(Format::Raw);
    }
    if slices::is_many(path) {
        return many_format(path);
    }
    let mut head = Vec::with_capacity(SNIFF_BYTES);
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    file.take(SNIFF_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|e| IoError::io(path, e))?;
    if let Some(f) = Format::from_content(&head) {
        return Ok(f);
    }
    let ext = path
        .extension()
        .map(|e| format!("'.{}'", e.to_string_lossy()))
        .unwrap_or_else(|| "(none)".into());
    let known: Vec<&str> = FORMATS
        .iter()
        .flat_map(|f| f.extensions.iter().copied())
        .collect();
    Err(IoError::unsupported(
        path,
        format!(
            "cannot tell the format from the extension {ext} or the content: lipvol reads {} \
             files, and raw data when given its sizes and sample type",
            known.join(", ")
        ),
    ))
}

/// Why the CLI and the Rust readers refuse a Zarr store, and where to open it. Zarr is read
/// by the Python package through zarr-python, not here through the `zarrs` crate: that crate
/// brings C codec libraries (blosc, zstd, lz4) and minutes of build to every CLI user, and
/// Zarr's users are in Python already (dask, napari, ome-zarr-py). docs/ARCHITECTURE.md.
pub(crate) const ZARR_REFUSAL: &str = "is a Zarr store (or part of one): lipvol's file readers \
     (the CLI, lipvol.open) do not read Zarr; open it from Python with lipvol.open_zarr(path) \
     (pip install zarr), or render it on Dask with lipvol.dask.render(path, iso)";

/// The metadata files that make a directory a Zarr array or group: v2's `.zarray` and
/// `.zgroup` (with `.zattrs` beside them) and v3's `zarr.json`.
const ZARR_METADATA: [&str; 4] = [".zarray", ".zgroup", ".zattrs", "zarr.json"];

/// Whether `path` is a Zarr store: a directory named `*.zarr` or holding Zarr metadata, or
/// one of those metadata files itself (a path into the store, as a user may give it).
fn is_zarr(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if path.is_dir() {
        name.ends_with(".zarr") || ZARR_METADATA.iter().any(|m| path.join(m).is_file())
    } else {
        ZARR_METADATA.contains(&name.as_str()) && path.is_file()
    }
}

/// The format of the files a directory or glob pattern names: the first file whose extension
/// or content tells.
fn many_format(path: &Path) -> Result<Format, IoError> {
    let files = slices::list(path)?;
    for f in &files {
        if let Some(fmt) = Format::from_extension(f).filter(|f| f.reads_many()) {
            return Ok(fmt);
        }
    }
    for f in files.iter().take(16) {
        let mut head = Vec::with_capacity(SNIFF_BYTES);
        if let Ok(file) = File::open(f)
            && file.take(SNIFF_BYTES as u64).read_to_end(&mut head).is_ok()
            && let Some(fmt) = Format::from_content(&head).filter(|f| f.reads_many())
        {
            return Ok(fmt);
        }
    }
    let kinds: Vec<&str> = FORMATS
        .iter()
        .filter(|f| f.format.reads_many())
        .map(|f| f.name)
        .collect();
    Err(IoError::unsupported(
        path,
        format!(
            "none of its {} file(s) is a slice lipvol reads from a directory or pattern ({})",
            files.len(),
            kinds.join(", ")
        ),
    ))
}

fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}
