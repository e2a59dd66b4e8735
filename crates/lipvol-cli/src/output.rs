//! Writing results: pictures (PNG or JPEG), JSON statistics and NumPy arrays, each atomically (a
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

/// Writes a picture in the format its extension names ([`check_picture`] first).
pub fn write_picture(
    path: &Path,
    width: usize,
    height: usize,
    rgba: &[u8],
) -> Result<(), CliError> {
    lipvol_io::write_image_rgba(path, width, height, rgba)?;
    Ok(())
}

/// Refuses a picture output whose extension names no format lipvol writes (the message
/// lists the choices), before any work is done.
pub fn check_picture(path: &Path, what: &str) -> Result<(), CliError> {
    lipvol_io::ImageFormat::from_path(path)
        .map(|_| ())
        .map_err(|problem| CliError::input(format!("{}: {what}: {problem}", path.display())))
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

/// Refuses an output whose extension names a format other than `allowed` (lowercase,
/// without the dot), before any work is done: a file's name should say what it holds.
pub fn check_extension(path: &Path, allowed: &[&str], what: &str) -> Result<(), CliError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if allowed.contains(&ext.as_str()) {
        return Ok(());
    }
    let list = allowed
        .iter()
        .map(|e| format!(".{e}"))
        .collect::<Vec<_>>()
        .join(" or ");
    let found = if ext.is_empty() {
        "no extension".to_string()
    } else {
        format!("extension .{ext}")
    };
    Err(CliError::input(format!(
        "{}: {found}, but {what} is written as {list}: name the file accordingly",
        path.display()
    )))
}
