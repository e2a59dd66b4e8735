//! Core and I/O errors as Python exceptions, keeping the core's messages.
//!
//! | error | Python exception |
//! | --- | --- |
//! | bad arguments and data (NaN voxels, NaN iso, bad rays, image sizes, cameras) | `ValueError` |
//! | [`lipvol::Error::Interrupted`] | `KeyboardInterrupt` |
//! | file missing (or a detached header's data file) | `FileNotFoundError` |
//! | other operating-system failures | the matching `OSError` subclass |
//! | a file whose contents are wrong or unsupported | `lipvol.FileFormatError` (an `OSError` and a `ValueError`) |
//! | a file too large for the memory limit | `MemoryError` |

use std::io::ErrorKind;

use lipvol_io::IoError;
use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyIsADirectoryError, PyKeyboardInterrupt,
    PyMemoryError, PyNotADirectoryError, PyOSError, PyPermissionError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

static FILE_FORMAT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// `lipvol.FileFormatError(OSError, ValueError)`: a file that could be read but whose
/// contents lipvol refuses (a broken header, truncated data, an unsupported type). Like
/// `io.UnsupportedOperation`, it derives from both, so `except OSError` and
/// `except ValueError` both catch it.
pub fn file_format_error(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    FILE_FORMAT_ERROR
        .get_or_try_init(py, || {
            let builtins = py.import("builtins")?;
            let bases = PyTuple::new(
                py,
                [
                    builtins.getattr("OSError")?,
                    builtins.getattr("ValueError")?,
                ],
            )?;
            let ns = PyDict::new(py);
            ns.set_item("__module__", "lipvol")?;
            ns.set_item(
                "__doc__",
                "A volume file lipvol cannot use: broken or truncated contents, an unsupported \
                 sample type or encoding, or the wrong number of dimensions. Derives from both \
                 OSError and ValueError. The message names the file.",
            )?;
            let cls = builtins
                .getattr("type")?
                .call1(("FileFormatError", bases, ns))?
                .cast_into::<PyType>()?;
            Ok::<_, PyErr>(cls.unbind())
        })
        .map(|t| t.bind(py))
}

/// A core error as a Python exception; `context` (a file name, an argument) is prefixed.
pub fn core_err(e: lipvol::Error) -> PyErr {
    match e {
        lipvol::Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// A core error about an argument or a file, its message prefixed with `context: `.
pub fn core_err_in(context: &str, e: lipvol::Error) -> PyErr {
    match e {
        lipvol::Error::Interrupted => core_err(e),
        e => PyValueError::new_err(format!("{context}: {e}")),
    }
}

/// An I/O error as the fitting `OSError` subclass (or `FileFormatError`, `MemoryError`),
/// with the message that names the file and, where known, `errno` set.
pub fn io_err(py: Python<'_>, e: IoError) -> PyErr {
    // The raw reader's hint names the CLI option; here it is lipvol.open's argument.
    let message = e.to_string().replace("(--header-skip ", "(header_skip=");
    let (err, errno) = match &e {
        IoError::Io { source, .. } => {
            let err = match source.kind() {
                ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
                ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
                ErrorKind::IsADirectory => PyIsADirectoryError::new_err(message),
                ErrorKind::NotADirectory => PyNotADirectoryError::new_err(message),
                ErrorKind::AlreadyExists => PyFileExistsError::new_err(message),
                ErrorKind::OutOfMemory => PyMemoryError::new_err(message),
                _ => PyOSError::new_err(message),
            };
            (err, source.raw_os_error())
        }
        IoError::MissingDataFile { .. } => (PyFileNotFoundError::new_err(message), Some(2)),
        IoError::TooLarge { .. } => (
            PyMemoryError::new_err(format!(
                "{message}; pass max_bytes=N to lipvol.open to raise the limit"
            )),
            None,
        ),
        IoError::Volume {
            source: lipvol::Error::Interrupted,
            ..
        } => return core_err(lipvol::Error::Interrupted),
        _ => {
            let err = match file_format_error(py) {
                Ok(cls) => PyErr::from_type(cls.clone(), message),
                Err(e) => e,
            };
            (err, None)
        }
    };
    // `errno` only: setting `filename` would make `str(e)` "[Errno n] None: 'path'" instead
    // of the message (which names the file already).
    let value = err.value(py);
    if let (Some(n), true) = (errno, value.is_instance_of::<PyOSError>()) {
        let _ = value.setattr("errno", n);
    }
    err
}
