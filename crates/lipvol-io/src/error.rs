//! The one error type of this crate. Every message starts with the path of the file it is
//! about, then says what is wrong with it, e.g.
//! `lobster.nrrd: header says 301x324x56 uint8 (5461344 bytes) but the data holds 12 bytes`.

use std::io;
use std::path::{Path, PathBuf};

use thiserror::Error as ThisError;

const AXES: [&str; 3] = ["x", "y", "z"];

fn axis_name(axis: &usize) -> &'static str {
    AXES.get(*axis).copied().unwrap_or("?")
}

fn shape_text(dims: &[u64]) -> String {
    let parts: Vec<String> = dims.iter().map(|d| d.to_string()).collect();
    parts.join("x")
}

/// Why a volume (or an array) could not be read or written.
#[derive(Debug, ThisError)]
pub enum IoError {
    /// The operating system refused: file missing, unreadable, disk full... `source.kind()`
    /// is kept so that a caller can tell `NotFound` from the rest.
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },

    /// The bytes are not what the format says: garbage, a broken header, corrupt or
    /// truncated compressed data, fields that contradict each other.
    #[error("{}: {problem}", path.display())]
    Format { path: PathBuf, problem: String },

    /// The header (or the options) promise more data than there is.
    #[error("{}: {what} ({expected} {unit}) but {place} {found} {unit}", path.display())]
    DataSize {
        path: PathBuf,
        /// e.g. `header says 301x324x56 uint8`.
        what: String,
        expected: u64,
        /// e.g. `the data holds`, `the gzip data expands to only`.
        place: String,
        found: u64,
        /// `bytes` or `values`.
        unit: &'static str,
    },

    /// A sample type, encoding or file kind this crate does not read.
    #[error("{}: {what}", path.display())]
    Unsupported { path: PathBuf, what: String },

    /// The data does not have exactly three axes.
    #[error("{}: the data has {found} dimension(s) ({}); a volume needs exactly 3", path.display(), shape_text(.shape))]
    Dimensions {
        path: PathBuf,
        found: usize,
        shape: Vec<u64>,
    },

    /// An axis with fewer than two samples (no cell to interpolate in).
    #[error("{}: size {size} along {} is too small: a volume needs at least 2 samples per axis", path.display(), axis_name(.axis))]
    AxisTooSmall {
        path: PathBuf,
        axis: usize,
        size: u64,
    },

    /// The sample count or byte count does not fit in memory addresses.
    #[error("{}: sizes {} overflow the number of addressable bytes", path.display(), shape_text(.dims))]
    SizeOverflow { path: PathBuf, dims: Vec<u64> },

    /// Refused before allocating: the samples would need more memory than `limit`.
    #[error(
        "{}: the data needs {bytes} bytes ({:.2} GiB), more than the {limit}-byte limit ({:.2} GiB, from available memory unless set)",
        path.display(), *bytes as f64 / GIB, *limit as f64 / GIB
    )]
    TooLarge {
        path: PathBuf,
        bytes: u64,
        limit: u64,
    },

    /// A detached header names a data file that does not exist.
    #[error("{}: data file {} does not exist", path.display(), data_file.display())]
    MissingDataFile { path: PathBuf, data_file: PathBuf },

    /// A spacing that is zero, negative, NaN or infinite.
    #[error("{}: spacing along {} is {value}: it must be finite and greater than 0", path.display(), axis_name(.axis))]
    BadSpacing {
        path: PathBuf,
        axis: usize,
        value: f64,
    },

    /// The core library refused the volume built from the file.
    #[error("{}: {source}", path.display())]
    Volume {
        path: PathBuf,
        source: lipvol::Error,
    },
}

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

impl IoError {
    /// Whether the fault lies in the input (exit code 2 in the CLI) rather than in the
    /// system (exit code 1): true for everything except operating-system failures other
    /// than "not found".
    pub fn is_input_error(&self) -> bool {
        match self {
            IoError::Io { source, .. } => source.kind() == io::ErrorKind::NotFound,
            _ => true,
        }
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            IoError::Io { path, .. }
            | IoError::Format { path, .. }
            | IoError::DataSize { path, .. }
            | IoError::Unsupported { path, .. }
            | IoError::Dimensions { path, .. }
            | IoError::AxisTooSmall { path, .. }
            | IoError::SizeOverflow { path, .. }
            | IoError::TooLarge { path, .. }
            | IoError::MissingDataFile { path, .. }
            | IoError::BadSpacing { path, .. }
            | IoError::Volume { path, .. } => path,
        }
    }

    pub(crate) fn io(path: &Path, source: io::Error) -> IoError {
        IoError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn format(path: &Path, problem: impl Into<String>) -> IoError {
        IoError::Format {
            path: path.to_path_buf(),
            problem: problem.into(),
        }
    }

    pub(crate) fn unsupported(path: &Path, what: impl Into<String>) -> IoError {
        IoError::Unsupported {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }

    /// Wraps a core error, mapping the classes this crate names itself to its own variants.
    pub(crate) fn from_core(path: &Path, source: lipvol::Error) -> IoError {
        let path = path.to_path_buf();
        match source {
            lipvol::Error::TooSmall { axis, size } => IoError::AxisTooSmall {
                path,
                axis,
                size: size as u64,
            },
            lipvol::Error::SizeOverflow { dims } => IoError::SizeOverflow {
                path,
                dims: dims.iter().map(|&d| d as u64).collect(),
            },
            lipvol::Error::BadSpacing { axis, value } => IoError::BadSpacing { path, axis, value },
            source => IoError::Volume { path, source },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_file() {
        let e = IoError::DataSize {
            path: "lobster.nrrd".into(),
            what: "header says 301x324x56 uint8".into(),
            expected: 5461344,
            place: "the data holds".into(),
            found: 12,
            unit: "bytes",
        };
        assert_eq!(
            e.to_string(),
            "lobster.nrrd: header says 301x324x56 uint8 (5461344 bytes) but the data holds 12 bytes"
        );
        let e = IoError::Dimensions {
            path: "a.npy".into(),
            found: 2,
            shape: vec![4, 5],
        };
        assert_eq!(
            e.to_string(),
            "a.npy: the data has 2 dimension(s) (4x5); a volume needs exactly 3"
        );
    }

    #[test]
    fn input_errors() {
        let nf = IoError::io(Path::new("x"), io::Error::from(io::ErrorKind::NotFound));
        assert!(nf.is_input_error());
        let pd = IoError::io(
            Path::new("x"),
            io::Error::from(io::ErrorKind::PermissionDenied),
        );
        assert!(!pd.is_input_error());
        assert!(IoError::format(Path::new("x"), "bad").is_input_error());
        let core = IoError::from_core(Path::new("v"), lipvol::Error::TooSmall { axis: 2, size: 1 });
        assert!(matches!(
            core,
            IoError::AxisTooSmall {
                axis: 2,
                size: 1,
                ..
            }
        ));
        assert_eq!(core.path(), Path::new("v"));
    }
}
