//! Writing results: PNG images, JSON statistics and NumPy arrays, each atomically (a
//! temporary file renamed into place), so a failed run leaves no partial file.

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use crate::error::CliError;

pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| CliError::failure(format!("{}: cannot encode JSON: {e}", path.display())))?;
    lipvol_io::write_atomically(path, |w| {
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })?;
    Ok(())
}

pub fn write_png(path: &Path, width: usize, height: usize, rgba: &[u8]) -> Result<(), CliError> {
    lipvol_io::write_png_rgba(path, width, height, rgba)?;
    Ok(())
}

/// Refuses an output path whose directory does not exist, before any work is done.
pub fn check_writable(path: &Path) -> Result<(), CliError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(CliError::input(format!(
            "{}: cannot write there: directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(CliError::input(format!(
            "{}: is a directory, not a file name",
            path.display()
        )));
    }
    Ok(())
}
